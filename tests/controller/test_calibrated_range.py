"""Cartesian moves solve within the joint limits ∩ the calibrated range (the range a
calibrated arm's servos may really go to), refuse what needs more before anything moves,
and say ``reached`` only when the tip is within tolerance of the target."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from helpers import THESIS_XL430, run_cli
from servokin.calibration import load_calibration, save_calibration
from servokin.errors import UnreachableError
from servokin.kinematics import solve

# What calibrating a real arm produces: shoulder_ud goes only from tick 1500 to 2600
# (about -48° .. +48°), narrower than the arm file's -90..90°.
NARROW_UD = (1500, 2600)
# Reachable within the arm file's limits (shoulder_ud ≈ 70.8°), not within that range.
NEEDS_MORE = (1.2, 3.5, 0.268)
# Reachable within the narrowed range (shoulder_ud ≈ 31.7°).
INSIDE = (1.2, 4.5, 0.268)


def _narrow(calibration, thesis):
    joints = tuple(replace(j, min_tick=NARROW_UD[0], max_tick=NARROW_UD[1])
                   if j.joint == "shoulder_ud" else j for j in calibration.joints)
    return replace(calibration, joints=joints).bind(thesis)


@pytest.fixture
def calibration(calibration, thesis):
    """The folder's calibrations (XL430, STS3215) narrowed as above: the folder's sim and
    controller are built on it."""
    return _narrow(calibration, thesis)


def test_a_target_needing_more_than_the_calibrated_range_moves_nothing(controller, sim):
    before = {s.id: (s.goal, s.position, s.torque) for s in sim.servos}
    with pytest.raises(UnreachableError) as caught:
        controller.move_to(NEEDS_MORE)
    error = caught.value
    assert "within the calibrated range" in str(error)
    assert "shoulder_ud -48" in str(error)                  # the hint names the range
    assert error.nearest is not None and error.distance > controller.arm.tolerance
    # the nearest point named is one the calibrated arm can take
    lo, hi = controller.calibration.joint("shoulder_ud").angle_range_deg
    pose = solve(controller.arm, error.nearest, limits=controller.commandable_limits_rad)
    assert lo - 1e-6 <= pose.angles_deg[0] <= hi + 1e-6
    assert {s.id: (s.goal, s.position, s.torque) for s in sim.servos} == before


def test_a_target_inside_the_calibrated_range_is_reached_within_tolerance(controller, sim):
    report = controller.move_to(INSIDE)
    assert report.reached and report.arrived and not report.clamped
    assert report.error <= report.tolerance
    assert math.dist(controller.tip_at(report.achieved_deg), INSIDE) == pytest.approx(report.error)
    ud = sim.servo(controller.calibration.joint("shoulder_ud").servo_id)
    assert NARROW_UD[0] <= ud.goal <= NARROW_UD[1]
    assert NARROW_UD[0] <= ud.position <= NARROW_UD[1]


def test_reached_means_the_tip_is_at_the_target_not_only_that_servos_arrived(controller, sim):
    # joint angles that the range clamps, sent with the target they were solved for (what
    # the demo and the jog do): the servos arrive at the clamped goals, the tip is far away
    wide = solve(controller.arm, NEEDS_MORE)
    report = controller.move_joints(wide.angles_deg, target=NEEDS_MORE)
    assert report.arrived and report.clamped == ("shoulder_ud",)
    assert report.error > report.tolerance
    assert not report.reached
    data = report.to_json()
    assert data["reached"] is False and data["arrived"] is True


def test_the_jog_solves_within_the_calibrated_range(controller, sim):
    from servokin.tui.session import JogSession

    session = JogSession(controller, step=0.1)
    before = {s.id: s.goal for s in sim.servos}
    session.target = NEEDS_MORE
    session._solve(max_iter=None)
    assert session.last.reachable is False
    assert "within the calibrated range" in session.last.message
    assert {s.id: s.goal for s in sim.servos} == before


@pytest.mark.parametrize("json_flag", [False, True])
def test_cli_move_refuses_with_the_nearest_point_in_the_range(tmp_path, capsys, thesis,
                                                              json_flag):
    narrow = _narrow(load_calibration(THESIS_XL430, thesis), thesis)
    path = save_calibration(replace(narrow, arm="thesis-arm.toml"), tmp_path / "narrow.toml")
    argv = ["--calibration", str(path), "move", *map(str, NEEDS_MORE)]
    code, out, err = run_cli(capsys, argv + (["--json"] if json_flag else []))
    assert code == 1
    if json_flag:
        import json
        data = json.loads(out)
        assert data["converged"] is False and data["angles_deg"] is None
        assert data["nearest"] and "within the calibrated range" in data["message"]
    else:
        assert "within the calibrated range" in err and "nearest reachable point" in err
