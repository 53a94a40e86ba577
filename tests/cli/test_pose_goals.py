"""ik and move with --approach, --pitch and --roll."""

from __future__ import annotations

import json
import math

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
