"""ik and move with --approach, --pitch and --roll."""

from __future__ import annotations

import json
import math

import pytest

from helpers import run_cli

from servokin.kinematics import load_arm
from servokin.kinematics.pose import angle_between

SO101 = ["--arm", "so101-arm.toml"]


def test_ik_pitch_json_names_the_achieved_tool_axis(capsys):
    code, stdout, _ = run_cli(capsys, [*SO101, "ik", "0.25", "0", "0.05", "--pitch", "-90",
                                       "--json"])
    assert code == 0
    out = json.loads(stdout)
    assert out["converged"] and out["solver"] == "analytic"
    assert angle_between(out["approach"], (0, 0, -1)) <= math.radians(0.5)
    assert out["approach_error_deg"] <= 0.5
    arm = load_arm("so101-arm.toml")
    q = [math.radians(v) for v in out["angles_deg"]]
    assert math.degrees(angle_between(arm.tool_axis(q), (0, 0, -1))) == \
        __import__("pytest").approx(out["approach_error_deg"], abs=1e-9)


def test_ik_approach_out_of_reach_exits_1_with_the_nearest(capsys):
    code, stdout, err = run_cli(capsys, [*SO101, "ik", "0.25", "0.05", "0.1",
                                         "--approach", "1", "0", "0", "--json"])
    assert code == 1 and "cannot be taken" in err
    out = json.loads(stdout)
    assert out["reachable"] is False and len(out["nearest_approach"]) == 3


def test_approach_and_pitch_together_are_bad_input(capsys):
    code, _, err = run_cli(capsys, [*SO101, "ik", "0.25", "0", "0.1", "--approach", "1", "0",
                                    "0", "--pitch", "10"])
    assert code == 2 and "not both" in err


def test_move_with_pitch_points_the_simulated_gripper_down(capsys):
    code, stdout, _ = run_cli(capsys, [*SO101, "move", "0.22", "0.0", "0.05", "--pitch",
                                       "-90", "--roll", "20", "--json"])
    assert code == 0
    report = json.loads(stdout.splitlines()[-1])
    arm = load_arm("so101-arm.toml")
    # the tool axis of the pose the servos report, not the solver's
    q = [math.radians(v) for v in report["achieved_deg"]]
    assert math.degrees(angle_between(arm.tool_axis(q), (0, 0, -1))) < 1.0
    assert abs(report["achieved_deg"][4] - 20.0) < 0.5
    assert report["approach_error_deg"] < 1.0


def test_ik_pitch_the_arm_cannot_take_there_names_the_nearest_pitch(capsys):
    # straight down at (0.25, 0, 0.15) needs the wrist past its limit
    code, stdout, err = run_cli(capsys, [*SO101, "ik", "0.25", "0", "0.15", "--pitch", "-90",
                                         "--json"])
    assert code == 1 and "cannot be taken" in err and "pitch -" in err
    out = json.loads(stdout)
    assert out["reachable"] is False
    # the nearest keeps the tip on the target and says how far its tool axis is off
    assert math.dist(out["nearest"], (0.25, 0.0, 0.15)) <= out["tolerance"]
    assert out["approach"] == out["nearest_approach"]
    assert math.degrees(angle_between(out["approach"], (0, 0, -1))) == \
        __import__("pytest").approx(out["approach_error_deg"], abs=1e-6)
    assert 1.0 < out["approach_error_deg"] < 90.0


def test_move_refusing_a_pitch_names_the_nearest_in_its_json(capsys):
    code, stdout, err = run_cli(capsys, [*SO101, "move", "0.25", "0", "0.15", "--pitch", "-90",
                                         "--json"])
    assert code == 1
    out = json.loads(stdout.splitlines()[-1])
    assert "cannot be taken" in out["message"] and "nearest it can take" in out["message"]
    assert out["angles_deg"] is None              # nothing moved
    # where the arm is (the rest pose, pointing level): its tip, its distance from the
    # target, its tool axis and that axis's angle from straight down
    assert out["error"] == pytest.approx(math.dist(out["achieved"], (0.25, 0.0, 0.15)))
    assert out["error"] > 0.1
    assert math.degrees(angle_between(out["approach"], (0, 0, -1))) == \
        pytest.approx(out["approach_error_deg"], abs=1e-9)
    assert out["approach_error_deg"] == pytest.approx(90.0, abs=1.0)
    # the nearest pose the arm can take there: the tip on the target, the axis some way off
    assert out["nearest_distance"] <= 1e-4
    assert math.dist(out["nearest"], (0.25, 0.0, 0.15)) <= 1e-4
    assert len(out["nearest_approach"]) == 3
    assert math.degrees(angle_between(out["nearest_approach"], (0, 0, -1))) == \
        pytest.approx(out["nearest_approach_error_deg"], abs=1e-6)
    assert 1.0 < out["nearest_approach_error_deg"] < 90.0


def test_move_refusing_a_position_out_of_reach_says_where_the_arm_is(capsys):
    code, stdout, err = run_cli(capsys, [*SO101, "move", "0.25", "0", "0.95", "--json"])
    assert code == 1
    out = json.loads(stdout.splitlines()[-1])
    assert out["error"] == pytest.approx(math.dist(out["achieved"], (0.25, 0.0, 0.95)))
    assert out["nearest_distance"] == pytest.approx(math.dist(out["nearest"], (0.25, 0.0, 0.95)),
                                                    abs=1e-6)
    assert out["nearest_distance"] < out["error"]
