"""Which arm a LeRobot calibration file belongs to, without --arm: LeRobot names the SO-101's
and the Koch's motors alike, so the folder LeRobot keeps the file in tells them apart."""

from __future__ import annotations

from pathlib import Path

import pytest

from servokin.cli.session import _robot_hint

FOUND = [(Path("/x/so101-arm.toml"), Path("/x/so101-arm-sts3215.toml")),
         (Path("/x/koch-arm.toml"), Path("/x/koch-arm-xl430-xl330.toml"))]


@pytest.mark.parametrize("folder, arm", [
    ("robots/so101_follower", "so101-arm.toml"),
    ("robots/so_follower", "so101-arm.toml"),
    ("teleoperators/so101_leader", "so101-arm.toml"),
    ("robots/koch_follower", "koch-arm.toml"),
    ("teleoperators/koch_leader", "koch-arm.toml"),
])
def test_lerobots_folder_names_the_arm(tmp_path, folder, arm):
    source = tmp_path / "calibration" / folder / "my_arm.json"
    assert _robot_hint(FOUND, source)[0].name == arm


def test_no_folder_no_guess(tmp_path):
    assert _robot_hint(FOUND, tmp_path / "my_arm.json") is None
    assert _robot_hint(FOUND, tmp_path / "some_follower" / "my_arm.json") is None
