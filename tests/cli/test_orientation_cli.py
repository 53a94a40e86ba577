"""ik, move, lines and paths with a full orientation (--quat, --rpy, --orientation-tol,
--priority, --weights); arm convert keeping tool axes; every output naming the tip used."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from helpers import run_cli

from servokin.kinematics import load_arm
from servokin.kinematics.rotations import (angle_between_rotations, matrix_from_quaternion,
                                           orientation_from_rpy_deg, quaternion_from_matrix)

DATA = Path(__file__).resolve().parents[1] / "kinematics" / "data"
SPHERICAL = ["--arm", str(DATA / "six_spherical.urdf")]
MOCK = [*SPHERICAL, "--calibration", str(DATA / "six_spherical-xl430.toml"), "--port",
        "mock://"]
TARGET = ["0.35", "0.1", "0.45"]


def test_rpy_and_quat_of_the_same_rotation_agree(capsys):
    rotation = orientation_from_rpy_deg(10.0, 80.0, -20.0)
    quaternion = quaternion_from_matrix(rotation)
    _, by_rpy, _ = run_cli(capsys, [*SPHERICAL, "ik", *TARGET, "--rpy", "10", "80", "-20",
                                    "--json"])
    code, by_quat, _ = run_cli(capsys, [*SPHERICAL, "ik", *TARGET, "--quat",
                                        *(repr(v) for v in quaternion), "--json"])
    assert code == 0
    a, b = json.loads(by_rpy), json.loads(by_quat)
    assert a["converged"] and b["converged"]
    np.testing.assert_allclose(a["angles_deg"], b["angles_deg"], atol=1e-9)
    assert a["orientation_error_deg"] <= 0.1 and a["met"] == ["position", "orientation"]
    np.testing.assert_allclose(a["orientation_goal"], quaternion, atol=1e-12)
    # the achieved orientation, by the arm's own forward kinematics
    arm = load_arm(DATA / "six_spherical.urdf")
    _, reached = arm.tip_frames([math.radians(v) for v in a["angles_deg"]])["tcp"]
    assert math.degrees(angle_between_rotations(
        reached, matrix_from_quaternion(a["orientation"]))) < 1e-6


def test_orientation_tol_is_the_tolerance_and_the_text_names_the_orientation(capsys):
    code, out, _ = run_cli(capsys, [*SPHERICAL, "ik", *TARGET, "--rpy", "0", "90", "0",
                                    "--orientation-tol", "0.5", "--json"])
    assert code == 0 and json.loads(out)["orientation_tolerance_deg"] == 0.5
    code, out, _ = run_cli(capsys, [*SPHERICAL, "ik", *TARGET, "--rpy", "0", "90", "0"])
    assert code == 0
    assert out.startswith("tcp reached")
    assert "orientation (" in out and "from the goal" in out and "met: position, orientation" \
        in out


@pytest.mark.parametrize("argv, words", [
    (["--quat", "1", "0", "0", "0", "--rpy", "0", "0", "0"], "--quat or --rpy, not both"),
    (["--orientation-tol", "1"], "--orientation-tol goes with a full orientation"),
    (["--priority", "orientation"], "--priority goes with a full orientation"),
    (["--rpy", "0", "0", "0", "--pitch", "-90"], "not both"),
    (["--quat", "0", "0", "0", "0"], "must not be zero"),
    (["--rpy", "0", "0", "0", "--priority", "orientation", "--weights", "1", "1"],
     "--priority or --weights, not both"),
])
def test_bad_orientation_options_are_one_line_and_exit_2(capsys, argv, words):
    code, _, err = run_cli(capsys, [*SPHERICAL, "ik", *TARGET, *argv])
    assert code == 2 and words in err and err.strip().count("\n") == 0


def test_an_orientation_five_joints_cannot_take_there_exits_1_naming_the_nearest(capsys):
    # the SO-101's tool pointing sideways, across the plane of the arm
    code, out, err = run_cli(capsys, ["--arm", "so101-arm.toml", "ik", "0.25", "0", "0.1",
                                      "--rpy", "90", "0", "0", "--json"])
    data = json.loads(out)
    assert code == 1 and not data["converged"] and data["reachable"] is False
    assert data["met"] == ["position"] and len(data["nearest_orientation"]) == 4
    assert "cannot be taken at" in err


def test_move_with_a_full_orientation_on_mock(capsys):
    code, out, _ = run_cli(capsys, [*MOCK, "move", *TARGET, "--rpy", "0", "90", "0", "--json"])
    data = json.loads(out)
    assert code == 0 and data["reached"] and data["tip_name"] == "tcp"
    assert data["orientation_error_deg"] < 0.5          # the servos' ticks, not the solve
    code, out, _ = run_cli(capsys, [*MOCK, "move", *TARGET, "--quat", "0.7071", "0", "0.7071",
                                    "0"])
    assert code == 0 and "(tcp)" in out and "orientation (" in out


def test_a_line_turns_to_the_orientation(capsys):
    code, out, _ = run_cli(capsys, [*MOCK, "move", "0.3", "0.0", "0.55", "--rpy", "0", "45",
                                    "0", "--line", "--speed-units-s", "1", "--json"])
    data = json.loads(out)
    assert code == 0 and data["reached"] and data["orientation_error_deg"] < 0.5
    assert data["waypoints"] >= 2 and data["tip_name"] == "tcp"


def test_every_output_names_the_tip(capsys, tmp_path):
    targets = tmp_path / "t.csv"
    targets.write_text("0.25,0,0.1\n")
    code, out, _ = run_cli(capsys, ["--arm", "so101.urdf", "ik", "--from-file", str(targets)])
    assert code == 0 and "gripper_frame_link" in out
    code, out, _ = run_cli(capsys, ["--arm", "so101.urdf", "ik", "0.25", "0", "0.1"])
    assert code == 0 and out.startswith("gripper_frame_link reached")
    code, out, _ = run_cli(capsys, ["move", "2", "5.5", "2", "--json"])
    assert code == 0 and json.loads(out)["tip_name"] == "hand"


def test_arm_convert_keeps_every_tool_axis(capsys, tmp_path):
    out = tmp_path / "so101-own.toml"
    code, stdout, _ = run_cli(capsys, ["arm", "convert", "so101.urdf", "-o", str(out),
                                       "--json"])
    data = json.loads(stdout)
    assert code == 0 and data["frame_difference"] <= 1e-12
    assert out.read_text().count("tool_axis = [0.0, 0.0, 1.0]") == data["tips"]
    # the pose goals the URDF took, the converted file takes
    for arm in ("so101.urdf", str(out)):
        code, stdout, _ = run_cli(capsys, ["--arm", arm, "ik", "0.25", "0", "0.05", "--pitch",
                                           "-90", "--tip", "gripper_frame_link", "--json"])
        assert code == 0 and json.loads(stdout)["converged"], arm


def test_arm_convert_refuses_a_conversion_that_drops_a_tool_axis(monkeypatch):
    from servokin.cli import arm as cli_arm
    from servokin.errors import ConfigError
    from servokin.kinematics.armfile import read_arm_spec
    from servokin.kinematics.description import arm_to_toml

    spec = read_arm_spec("so101.urdf")
    text = "\n".join(line for line in arm_to_toml(spec).splitlines()
                     if not line.startswith("tool_axis"))
    with pytest.raises(ConfigError, match="loses the tool axis"):
        cli_arm._round_trip_error(spec, text)
