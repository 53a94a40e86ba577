"""servokin move --line and servokin path on the simulated arms."""

from __future__ import annotations

import json
import math

import pytest

from helpers import run_cli

from servokin.kinematics import load_arm


def test_move_line_on_the_simulated_so101_stays_near_the_line(capsys):
    # ideal servos (physics=0, and so no sag to compensate): the bound is what reading while
    # moving costs (ticks and lag); servos that carry the arm's weight also trail the line by
    # their tracking error
    code, stdout, _ = run_cli(capsys, ["--arm", "so101-arm.toml", "--port", "mock://?physics=0",
                                       "move", "0.25", "0.05", "0.1", "--no-compensation",
                                       "--line", "--speed-units-s", "0.2", "--json"])
    assert code == 0
    report = json.loads(stdout.splitlines()[-1])
    assert math.dist(report["achieved"], (0.25, 0.05, 0.1)) < 0.002
    # measured from the servos' present positions while moving: ticks and lag, not metres
    assert 0.0 < report["max_line_deviation"] < 0.005


def test_move_line_with_a_pitch_reports_how_far_the_tool_axis_is_from_it(capsys):
    code, stdout, _ = run_cli(capsys, ["--arm", "so101-arm.toml", "move", "0.25", "0", "0.05",
                                       "--line", "--pitch", "-90", "--json"])
    assert code == 0
    report = json.loads(stdout.splitlines()[-1])
    axis = report["approach"]
    # straight down, as asked, and the error is the angle of that axis to (0, 0, -1)
    assert report["approach_error_deg"] == pytest.approx(math.degrees(math.atan2(
        math.hypot(axis[0], axis[1]), -axis[2])), rel=1e-6)
    assert report["approach_error_deg"] < 0.5


def test_move_line_out_of_reach_moves_nothing(capsys):
    arm = load_arm("so101-arm.toml")
    rest_tip = arm.fk(list(arm.rest_rad)).tip
    code, stdout, err = run_cli(capsys, ["--arm", "so101-arm.toml", "move", "0.7", "0", "0.2",
                                         "--line", "--json"])
    assert code == 1
    report = json.loads(stdout.splitlines()[-1])
    assert math.dist(report["achieved"], rest_tip) < 0.002
    assert "nothing moved" in report["message"]


def test_line_options_are_checked(capsys):
    code, _, err = run_cli(capsys, ["move", "2", "5.5", "2", "--line", "--stream"])
    assert code == 2 and "--line and --stream" in err
    code, _, err = run_cli(capsys, ["move", "2", "5.5", "2", "--speed-units-s", "1"])
    assert code == 2 and "--line" in err


def test_path_follows_the_thesis_rectangle(capsys):
    code, stdout, _ = run_cli(capsys, ["path", "thesis-rectangle.csv", "--speed-units-s", "2",
                                       "--json"])
    assert code == 0
    report = json.loads(stdout.splitlines()[-1])
    assert report["segments"] == 5 and report["reached"]
    assert math.dist(report["achieved"], (0.6, 5.0, 1.6)) < 0.02
    assert report["max_path_deviation"] < 0.05
    # the whole round: the rectangle's four sides alone are 3.6 units at 2 units/s
    assert report["duration_s"] >= 3.6 / 2


def test_path_with_a_missing_file_is_bad_input(capsys):
    code, _, err = run_cli(capsys, ["path", "no-such-path.csv"])
    assert code == 2 and "not found" in err
