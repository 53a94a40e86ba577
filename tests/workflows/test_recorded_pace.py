"""A recording (keyframes with time_s, as record --rate writes them) plays at the pace it was
taken unless a speed is given; a speed is the top speed, and time_s only slows a move."""

from __future__ import annotations

import pytest

from helpers import make_controller, make_sim
from servokin.workflows.keyframes import Keyframe, KeyframeFile, play

JOINTS = ("shoulder_ud", "shoulder_lr", "elbow")
# a hand swing of 20° in 0.2 s: 100°/s, faster than play's default 30°/s
SWING = KeyframeFile(joints=JOINTS, keyframes=(
    Keyframe(pose_deg=(0.0, 0.0, 10.0)),
    Keyframe(pose_deg=(20.0, 0.0, 10.0), time_s=0.2),
    Keyframe(pose_deg=(0.0, 0.0, 10.0), time_s=0.2)), smooth=True)


@pytest.fixture
def controller(thesis, calibration, clock):
    ctl = make_controller(thesis, calibration, make_sim(calibration, clock), clock)
    yield ctl
    ctl.close()


def _move_times(played):
    return [round(p.duration_s, 2) for p in played[1:-1]]   # the timed moves, not the last


def test_a_recording_plays_at_its_recorded_pace(controller):
    played = play(controller, SWING, speed_deg_s=30.0, recorded_pace=True)
    assert played[1].speed_deg_s == pytest.approx(100.0)
    assert _move_times(played) == [pytest.approx(0.2, abs=0.03)]
    # and the servos really went there (assert on the simulated servos)
    assert played[-1].reached


def test_a_given_speed_caps_the_recording(controller):
    played = play(controller, SWING, speed_deg_s=30.0)
    assert played[1].speed_deg_s == pytest.approx(30.0)
    assert _move_times(played) == [pytest.approx(20 / 30, abs=0.05)]


def test_the_cli_keeps_the_pace_unless_speed_is_given(tmp_path, capsys):
    import json

    from helpers import run_cli
    from servokin.workflows.keyframes import save_keyframes

    path = save_keyframes(SWING, tmp_path / "swing.toml")
    code, out, _ = run_cli(capsys, ["play", str(path), "--json"])
    assert code == 0
    rows = [json.loads(line) for line in out.splitlines()]
    assert rows[-1]["recorded_pace"] is True and rows[1]["speed_deg_s"] == pytest.approx(100)
    code, out, _ = run_cli(capsys, ["play", str(path), "--json", "--speed", "45"])
    rows = [json.loads(line) for line in out.splitlines()]
    assert rows[-1]["recorded_pace"] is False and rows[1]["speed_deg_s"] == pytest.approx(45)
