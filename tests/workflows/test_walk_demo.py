"""``servokin demo --arm human.toml``: the walking figure, the ball crossing from the left
hand's workspace into the right's and back; which hand took each target is what
forward kinematics then shows."""

from __future__ import annotations

import json
import math

import pytest

from helpers import json_lines, run_cli
from servokin.kinematics import load_arm
from servokin.workflows.walk import Walk, crossing_path, figure_demo, load_skeletons


@pytest.fixture(scope="module")
def human():
    return load_arm("calibration/human.toml")


def test_the_ball_crosses_and_each_hand_takes_its_side(human):
    poses, names = load_skeletons(human, "calibration/human-walk.keyframes.toml")
    path = crossing_path(12)
    walk = Walk(human, poses, skeleton_names=names, ball_path=path, hold_frames=40)
    rows = figure_demo(walk, ["ccd", "jacobian"])
    assert len(rows) == 24
    for row in rows:
        # the figure's left is +x: the left hand takes the targets on that side
        assert row.hand == ("left_hand" if row.target[0] > 0.01 else "right_hand") \
            or abs(row.target[0]) <= 0.01
        assert row.converged and row.error <= human.tolerance
        assert row.held_error <= human.tolerance
    hands = [r.hand for r in rows if r.solver == "ccd"]
    assert hands.count("left_hand") >= 4 and hands.count("right_hand") >= 4
    assert walk.frame == 12 * 40


def test_the_held_hand_is_at_the_ball_by_forward_kinematics(human):
    poses, names = load_skeletons(human, "calibration/human-walk.keyframes.toml")
    walk = Walk(human, poses, skeleton_names=names, ball_path=crossing_path(4), hold_frames=80)
    for index, hand in enumerate(("left_hand", "right_hand", "right_hand", "left_hand")):
        walk.step(80)
        assert walk.target_index == index
        fk = human.fk([math.radians(a) for a in walk.pose_deg])
        target = walk.ball_path[index]
        if abs(target[0]) > 0.01:
            assert walk.active == hand
            assert math.dist(fk.tips[hand], target) <= human.tolerance


def test_demo_with_the_figure_on_the_command_line(capsys):
    code, out, err = run_cli(capsys, ["demo", "--arm", "human.toml", "--targets", "8",
                                      "--json"])
    assert code == 0, err
    lines = json_lines(out)
    rows = [line for line in lines if line["type"] == "row"]
    summary = lines[-1]
    assert summary["type"] == "summary" and summary["targets"] == 8
    assert sorted(summary["taken"]) == ["left_hand", "right_hand"]
    assert len(rows) == 16 and {r["solver"] for r in rows} == {"ccd", "jacobian"}
    assert all(r["converged"] for r in rows)
    assert summary["solvers"]["ccd"]["converged"] == 8


def test_demo_text_says_which_arm_took_which_targets(capsys):
    code, out, _ = run_cli(capsys, ["demo", "--arm", "human.toml", "--targets", "8"])
    assert code == 0
    assert "left_hand took targets" in out and "right_hand took targets" in out
    assert "kinematics only: no servos" in out


@pytest.mark.parametrize("argv,message", [
    (["--port", "sim://xl430?ids=1", "demo", "--arm", "human.toml"], "no servos"),
    (["demo", "--arm", "human.toml", "--speed", "30"], "--speed does not apply"),
    (["demo", "--arm", "human.toml", "--targets", "2"], "at least 3"),
])
def test_figure_demo_refuses_what_does_not_apply(capsys, argv, message):
    code, _, err = run_cli(capsys, argv)
    assert code == 2 and message in err


def test_the_ordinary_demo_is_unchanged(capsys):
    code, out, _ = run_cli(capsys, ["demo", "--targets", "3", "--json"])
    assert code == 0
    assert json.loads(out.strip().splitlines()[-1])["arm"] == "thesis-arm"
