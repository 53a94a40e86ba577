"""The Python API refuses wrong types with servokin's own errors, naming the argument: a
string or bytes is never a sequence of angles (``"123"`` is not three angles, ``b"abc"`` not
the point (97, 98, 99)), text is never a number, and an unknown keyword is named."""

from __future__ import annotations

import pytest

from servokin import (calibration_for_arm, diagnose, follow_path, load_arm,
                      load_arm_and_calibration, load_calibration, load_keyframes, move_line,
                      open_arm, play, read_path, save_keyframes)
from servokin.errors import ServokinError

OPENING = [
    (lambda: open_arm(123), "port"),
    (lambda: open_arm(arm=5), "arm"),
    (lambda: open_arm(calibration=5), "calibration"),
    (lambda: open_arm(speed_deg_s="x"), "speed_deg_s"),
    (lambda: open_arm(speed_deg_s=None), "speed_deg_s"),
    (lambda: open_arm(rate_hz="x"), "rate_hz"),
    (lambda: open_arm(rate_hz=1e12), "rate_hz"),
    (lambda: open_arm(bogus=1), "'bogus'"),
    (lambda: open_arm(recovery=5), "recovery"),
    (lambda: open_arm(torque_off_on_exit="no"), "torque_off_on_exit"),
    (lambda: open_arm(settle_ticks="3"), "settle_ticks"),
    (lambda: load_arm_and_calibration(arm=5), "arm"),
    (lambda: calibration_for_arm(5), "arm_file"),
    (lambda: calibration_for_arm("calibration/thesis-arm.toml", protocol=5), "protocol"),
    (lambda: load_arm(5), "arm description"),
    (lambda: load_calibration(5), "calibration file"),
    (lambda: read_path(5), "path"),
    (lambda: load_keyframes(5), "keyframe file"),
    (lambda: diagnose(5, None), "port"),
]


@pytest.mark.parametrize("call, named", OPENING, ids=[n for _, n in OPENING])
def test_opening_and_files(call, named):
    with pytest.raises(ServokinError) as caught:
        call()
    assert named in str(caught.value)


@pytest.fixture(scope="module")
def arm():
    with open_arm() as controller:
        yield controller


MOVING = [
    (lambda a: a.move_to("abc"), "target"),
    (lambda a: a.move_to(b"abc"), "target"),
    (lambda a: a.move_to(("1", "2", "3")), "target"),
    (lambda a: a.move_joints("123"), "joint angles"),
    (lambda a: a.move_joints(b"\x00\x00\x00"), "joint angles"),
    (lambda a: a.move_joints([True, 0, 0]), "joint angles"),
    (lambda a: a.move_to((2, 5.5, 2), tip=5), "tip"),
    (lambda a: a.move_to((2, 5.5, 2), timeout_s="x"), "timeout_s"),
    (lambda a: a.move_to((2, 5.5, 2), speed_deg_s="x"), "speed_deg_s"),
    (lambda a: a.move_joints((0, 0, 10), speed_deg_s="x"), "speed_deg_s"),
    (lambda a: a.move_to((2, 5.5, 2), wait="no"), "wait"),
    (lambda a: a.move_to((2, 5.5, 2), bogus=1), "'bogus'"),
    (lambda a: a.follow("abc", rate_hz=10), "poses_deg"),
    (lambda a: a.follow([(0, 0, 10)], rate_hz="x"), "rate_hz"),
    (lambda a: a.follow([(0, 0, 10)], rate_hz=1e12), "rate_hz"),
    (lambda a: setattr(a, "speed_deg_s", "x"), "speed_deg_s"),
    (lambda a: a.tip_at("abc"), "angles_deg"),
    (lambda a: a.tip_tolerance("abc"), "angles_deg"),
    (lambda a: a.present_deg(patient="x"), "patient"),
    (lambda a: a.stream_goal("abc"), "joint angles"),
    (lambda a: move_line(a, "abc"), "target"),
    (lambda a: move_line(a, (2, 5.5, 2), speed_units_s="x"), "speed_units_s"),
    (lambda a: move_line(a, (2, 5.5, 2), bogus=1), "'bogus'"),
    (lambda a: follow_path(a, "abc"), "waypoints"),
    (lambda a: follow_path(a, [(2, 5.5, 2)]), "Waypoint"),
    (lambda a: play(a, "abc", speed_deg_s=30), "frames"),
    (lambda a: play(a, load_keyframes("thesis-arm-walk.keyframes.toml"), speed_deg_s="x"),
     "speed_deg_s"),
    (lambda a: play(a, load_keyframes("thesis-arm-walk.keyframes.toml"), speed_deg_s=30,
                    loops="x"), "loops"),
    (lambda a: save_keyframes("abc", "x.toml"), "frames"),
    (lambda a: save_keyframes(load_keyframes("thesis-arm-walk.keyframes.toml"), 5), "path"),
]


@pytest.mark.parametrize("call, named", MOVING, ids=[n for _, n in MOVING])
def test_a_connected_arm(arm, call, named):
    before = arm.present_deg()
    with pytest.raises(ServokinError) as caught:
        call(arm)
    assert named in str(caught.value)
    assert arm.present_deg() == pytest.approx(before, abs=0.2)       # nothing moved
    arm.motion.speed_deg_s = 30.0


def test_open_arm_passes_on_every_option_the_controller_takes():
    # open_arm names an unknown keyword itself, so its list must hold every keyword of
    # ArmController.open and of the constructor it passes the rest to (compensation and
    # payload_kg were refused once, which broke move --no-compensation)
    import inspect

    from servokin.api import OPEN_OPTIONS
    from servokin.controller import ArmController

    taken = set()
    for function in (ArmController.open, ArmController.__init__):
        taken |= {name for name, p in inspect.signature(function).parameters.items()
                  if p.kind is p.KEYWORD_ONLY}
    assert taken - {"recovery"} == set(OPEN_OPTIONS)
    with open_arm(compensation=False, payload_kg=0.1) as controller:
        assert controller.compensation is False and controller.payload_kg == 0.1


def test_move_to_passes_on_every_goal_option_of_solve():
    # move_to names an unknown keyword itself; every keyword of solve() that it does not set
    # itself must pass (the full orientation's were refused once, which broke move --rpy)
    import inspect

    from servokin.controller.motion import SOLVE_OPTIONS
    from servokin.kinematics import solve

    own = {"tip", "start_rad", "solver", "keep_path", "path", "limits"}
    goal = {name for name, p in inspect.signature(solve).parameters.items()
            if p.kind is p.KEYWORD_ONLY} - own
    assert goal == set(SOLVE_OPTIONS)
