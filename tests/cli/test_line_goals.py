"""``move --line`` and ``path`` check a pose goal as ``move`` does: a tip without a tool axis,
an approach of (0, 0, 0) or a coordinate of 1e308 is one clear error, never a traceback; and
``--timeout`` counts the planning of a line."""

from __future__ import annotations

import pytest

from helpers import run_cli
from servokin.workflows import path as paths

CASES = [
    # (arm, target, options, words of the error, exit code)
    ("thesis-arm.toml", ["2", "5.5", "2"], ["--approach", "0", "0", "-1"], "no tool axis", 2),
    ("thesis-arm.toml", ["2", "5.5", "2"], ["--pitch", "10"], "no tool axis", 2),
    ("thesis-arm.toml", ["2", "5.5", "2"], ["--approach", "0", "0", "0"], "no tool axis", 2),
    ("so101-arm.toml", ["0.2", "0", "0.1"], ["--approach", "0", "0", "0"], "non-zero", 2),
    ("thesis-arm.toml", ["1e308", "5.5", "2"], [], "out of reach", 1),
    ("so101-arm.toml", ["1e308", "0", "0.1"], ["--pitch", "-90"], "out of reach", 1),
]


@pytest.mark.parametrize("arm, target, options, words, exit_code", CASES)
def test_a_bad_pose_goal_of_a_line_is_the_error_a_move_gives(capsys, arm, target, options,
                                                             words, exit_code):
    code, out, err = run_cli(capsys, ["--arm", arm, "move", *target, "--line", *options])
    # one line, or the message and its hint on two (a long error)
    assert "Traceback" not in err and err.count("\n") in (1, 2), err
    assert words in err and code == exit_code
    # the same goal without --line: the same kind of error
    plain, _, plain_err = run_cli(capsys, ["--arm", arm, "move", *target, *options])
    assert plain == code, plain_err


def test_a_path_file_with_a_bad_pose_goal_is_one_error(capsys, tmp_path):
    file = tmp_path / "bad.csv"
    file.write_text("2,5.5,2,0,0,0\n", encoding="utf-8")       # x,y,z,ax,ay,az: a zero axis
    code, _, err = run_cli(capsys, ["--arm", "so101-arm.toml", "path", str(file)])
    assert code == 2 and "non-zero" in err and "Traceback" not in err
    code, _, err = run_cli(capsys, ["path", str(file)])            # thesis arm: no tool axis
    assert code == 2 and "no tool axis" in err


def test_a_path_file_far_out_is_refused_before_anything_moves(capsys, tmp_path):
    file = tmp_path / "far.csv"
    file.write_text("2,5.5,2\n1e308,5.5,2\n", encoding="utf-8")
    code, _, err = run_cli(capsys, ["path", str(file)])
    assert code == 1 and "ends out of reach" in err and "nothing moved" in err


def test_the_timeout_of_a_line_counts_its_planning(controller, monkeypatch):
    real = paths.plan_path

    def slow_plan(*args, **kwargs):
        controller.clock.advance(5.0)          # planning that takes 5 s
        return real(*args, **kwargs)

    monkeypatch.setattr(paths, "plan_path", slow_plan)
    start = controller.present_deg()
    report = paths.move_line(controller, (2.0, 5.5, 2.0), timeout_s=3.0)
    assert not report.arrived and not report.reached
    assert controller.present_deg() == pytest.approx(start, abs=0.2)   # nothing moved
    # with time left after the planning, the same line arrives
    report = paths.move_line(controller, (2.0, 5.5, 2.0), timeout_s=30.0)
    assert report.reached
