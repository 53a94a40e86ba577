"""A LeRobot calibration of the shipped SO-101 and Koch, as their owners have it: found by its
joint names and LeRobot's folder, angles LeRobot's, the gripper in 0..100."""

from __future__ import annotations

import json

import pytest

from helpers import LEROBOT_FOLLOWER, run_cli


def _lerobot_file(tmp_path, folder: str, name="my_arm.json"):
    path = tmp_path / "calibration" / folder / name
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(LEROBOT_FOLLOWER, indent=4))
    return path


@pytest.mark.parametrize("folder, arm, model", [
    ("robots/so101_follower", "so101-arm", "STS3215"),
    ("teleoperators/so101_leader", "so101-arm", "STS3215"),
    ("robots/koch_follower", "koch-arm", "XL430-W250"),
])
def test_the_file_finds_its_arm(tmp_path, capsys, folder, arm, model):
    file = _lerobot_file(tmp_path, folder)
    code, out, err = run_cli(capsys, ["--calibration", str(file), "status", "--json"])
    assert code == 0, err
    servos = {s["joint"]: s for s in json.loads(out)["servos"]}
    assert servos["shoulder_pan"]["model"] == model
    assert servos["gripper"]["unit"] == "percent"
    low, high = 758, 3292
    tick = servos["shoulder_pan"]["position_ticks"]
    assert servos["shoulder_pan"]["position_deg"] == pytest.approx(
        (tick - (low + high) / 2) * 360 / 4095, abs=5e-4)


def test_elsewhere_it_asks_for_the_arm(tmp_path, capsys):
    file = tmp_path / "my_arm.json"
    file.write_text(json.dumps(LEROBOT_FOLLOWER))
    code, out, err = run_cli(capsys, ["--calibration", str(file), "status"])
    assert code == 2
    assert "--arm koch-arm.toml" in err and "--arm so101-arm.toml" in err


def test_so101_round_trip_and_grip(tmp_path, capsys, monkeypatch):
    file = _lerobot_file(tmp_path, "robots/so101_follower")
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(capsys, ["calibrate", "--from-lerobot", str(file), "-o",
                                      "mine.toml", "--json"])
    assert code == 0, err
    converted = json.loads(out)
    assert converted["arm"] == "so101-arm"
    assert (tmp_path / "mine.toml").read_text().count('arm = "so101-arm.toml"') == 1
    code, out, err = run_cli(capsys, ["--calibration", "mine.toml", "calibrate",
                                      "--to-lerobot", "back.json"])
    assert code == 0, err
    assert json.loads((tmp_path / "back.json").read_text()) == LEROBOT_FOLLOWER
    code, out, err = run_cli(capsys, ["--port", "mock://?object=gripper:45", "--calibration",
                                      "mine.toml", "gripper", "close", "--speed", "300",
                                      "--json"])
    assert code == 0, err
    assert json.loads(out)["holding"] is True
