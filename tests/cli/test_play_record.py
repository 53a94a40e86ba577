"""Playing and recording on the mock bus in simulated time."""

from __future__ import annotations

import math

import pytest

from servokin.workflows.keyframes import Keyframe, KeyframeFile, Recorder, load_keyframes, play


def frames_of(*poses, smooth=False, **timing):
    return KeyframeFile(joints=("shoulder_ud", "shoulder_lr", "elbow"), smooth=smooth,
                        keyframes=tuple(Keyframe(tuple(p), **timing) for p in poses))


def test_play_reaches_every_keyframe_and_no_joint_outruns_the_speed(controller):
    samples = []
    controller.observers.append(samples.append)
    frames = frames_of((30, 10, 40), (-20, 45, 100), (0, 0, 10))
    played = play(controller, frames, speed_deg_s=45.0)
    assert [p.index for p in played] == [1, 2, 3]
    for p in played:
        assert p.reached and p.waited and not p.clamped
        assert p.achieved_deg == pytest.approx(p.requested_deg, abs=0.5)
    goals = samples     # every sample carries the goal last sent (settling repeats it)
    period = 1.0 / controller.rate_hz
    worst = max(max(abs(a - b) for a, b in zip(g1.goal_deg, g2.goal_deg))
                for g1, g2 in zip(goals, goals[1:]))
    assert worst <= 45.0 * period + 1e-6
    assert worst > 0.9 * 45.0 * period            # and it does go at the speed
    assert controller.present_deg() == pytest.approx((0, 0, 10), abs=0.5)


def test_time_s_slows_a_move_and_hold_s_waits(controller):
    clock = controller.clock
    play(controller, frames_of((0, 0, 10)), speed_deg_s=90.0)
    t0 = clock()
    played = play(controller, KeyframeFile(
        joints=("shoulder_ud", "shoulder_lr", "elbow"),
        keyframes=(Keyframe((9, 0, 10), time_s=2.0), Keyframe((0, 0, 10), hold_s=1.5))),
        speed_deg_s=90.0)
    assert played[0].duration_s == pytest.approx(2.0, abs=0.1)   # 9° at 90°/s alone: 0.1 s
    assert played[0].speed_deg_s == pytest.approx(4.5)
    assert played[1].duration_s >= 1.5 + 0.1 - 1e-9
    assert clock() - t0 >= 3.6 - 1e-9


def test_loops_and_smooth_passes_through(controller):
    frames = frames_of((10, 0, 20), (20, 0, 30), (10, 0, 20), smooth=True)
    played = play(controller, frames, speed_deg_s=60.0, loops=3)
    assert [(p.loop, p.index) for p in played] == [(l, i) for l in (1, 2, 3) for i in (1, 2, 3)]
    # Smooth: only the very last keyframe is waited for.
    assert [p.waited for p in played] == [False] * 8 + [True]
    assert played[-1].reached


def test_the_shipped_walk_cycle_plays(controller):
    frames = load_keyframes("thesis-arm-walk.keyframes.toml", controller.arm)
    played = play(controller, frames, speed_deg_s=30.0, loops=2)
    assert len(played) == 8 and all(p.reached for p in played)
    assert [p.waited for p in played] == [False, True, False, True] * 2   # holds at the ends


def test_ctrl_c_during_play_propagates_and_the_arm_can_hold(controller):
    calls = []

    def stop_on_second(record):
        calls.append(record)
        if len(calls) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        play(controller, frames_of((10, 0, 20), (20, 0, 30), (30, 0, 40)), speed_deg_s=60,
             on_keyframe=stop_on_second)
    assert controller.close() == "holding its position"
    assert not controller.bus.is_open


def test_record_on_enter_captures_the_present_pose(controller):
    sim = controller.bus.sim
    controller.disable()
    lines = iter(["", "", "q"])
    poses = iter([(2100, 2000, 1500), (2300, 1900, 1700)])

    def hand():
        for servo_id, tick in zip((1, 2, 3), next(poses)):
            sim.servo(servo_id).set_position(tick)

    recorder = Recorder(controller)
    recorder.on_enter(lambda: next(lines), before_capture=hand)
    assert len(recorder.frames) == 2
    expected = controller.calibration.ticks_to_angles({1: 2300, 2: 1900, 3: 1700})
    assert recorder.frames[1].pose_deg == pytest.approx(expected, abs=0.006)
    assert recorder.keyframe_file().smooth is False


def test_record_at_a_rate_keeps_the_pace(controller):
    controller.disable()
    recorder = Recorder(controller)
    t0 = controller.clock()
    recorder.at_rate(20.0, duration_s=1.0)
    assert len(recorder.frames) == 21
    assert recorder.frames[0].time_s is None
    assert all(f.time_s == pytest.approx(0.05) for f in recorder.frames[1:])
    assert controller.clock() - t0 == pytest.approx(1.0)
    assert recorder.keyframe_file().smooth is True


def test_ctrl_c_while_recording_keeps_what_was_captured(controller):
    controller.disable()
    recorder = Recorder(controller)
    seen = []

    def count(n, frame):
        seen.append(n)
        if n == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        recorder.at_rate(10.0, on_capture=count)
    assert len(recorder.frames) == 3


@pytest.mark.parametrize("rate", [0.0, -1.0, math.nan, math.inf])
def test_record_refuses_a_bad_rate(controller, rate):
    with pytest.raises(ValueError):
        Recorder(controller).at_rate(rate)
