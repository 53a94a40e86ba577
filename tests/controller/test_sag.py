"""Moves on servos that sag under the arm's weight: arrival, compensation, the torque check
and a protection that trips, on the SO-101 with its published masses (simulated time)."""

from __future__ import annotations

import math
import random

import pytest

from helpers import make_controller
from servokin import servos as tables
from servokin.calibration import load_calibration
from servokin.errors import OverloadError, ServoHardwareError
from servokin.kinematics import load_arm
from servokin.sim.actuation import PhysicalMotion
from servokin.sim.armload import ArmLoad
from servokin.sim.bus import SimBus
from servokin.sim.servo import ManualClock, SimServo


@pytest.fixture(scope="module")
def so101():
    return load_arm("calibration/so101-arm.toml")


@pytest.fixture(scope="module")
def so101_cal(so101):
    return load_calibration("calibration/so101-arm-sts3215.toml", so101)


def physical_sim(arm, calibration, clock, payload_kg=None) -> SimBus:
    """The calibration's servos as their firmware runs them, carrying the arm (at rest)."""
    rest = calibration.angles_to_ticks(arm.rest_deg)[0]
    servos = [SimServo(tables.model(j.model), j.servo_id, clock=clock, baud=calibration.baud,
                       position=rest[j.servo_id], motion_class=PhysicalMotion)
              for j in calibration.joints]
    ArmLoad(arm, calibration, payload_kg).attach(servos)
    return SimBus(calibration.protocol, servos, host_baud=calibration.baud)


def targets(arm, n: int, seed: int = 22, calibration=None):
    """Seeded reachable targets across the workspace, each from a pose within 80 % of the
    limits (of the calibrated range, given one): the tip's position at that pose."""
    rng = random.Random(seed)
    chain_limits = arm.limits_rad if calibration is None else [
        (math.radians(lo), math.radians(hi)) for lo, hi in
        (j.angle_range_deg for j in calibration.joints)]
    out = []
    while len(out) < n:
        q = [rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)) for lo, hi in chain_limits]
        tip = arm.fk(q).tip
        if tip[2] > 0.05:                     # above the table
            out.append(tip)
    return out


@pytest.fixture
def controller(so101, so101_cal):
    clock = ManualClock(10.0)
    ctl = make_controller(so101, so101_cal, physical_sim(so101, so101_cal, clock), clock)
    yield ctl
    ctl.close()


def test_compensated_moves_arrive_within_a_millimetre_across_the_workspace(controller,
                                                                           so101):
    corrected = 0
    for target in targets(so101, 12):
        report = controller.move_to(target)
        assert report.arrived and report.reached, report
        assert report.error <= 0.001, (target, report.error)
        corrected += report.corrections > 0
    assert controller.motion.sag.corrections_total >= corrected


def test_without_compensation_the_tip_ends_low_and_says_so(controller, so101):
    controller.compensation = False
    low = 0
    for target in targets(so101, 6, seed=5):
        report = controller.move_to(target)
        assert report.arrived                 # stopped where the load holds them
        assert report.achieved_tip[2] < target[2]        # gravity pulls it down
        assert report.reached == (report.error <= report.tolerance)
        low += report.error > 0.001
    assert low >= 4


def test_arrival_waits_for_the_load_not_for_an_error_the_servo_cannot_remove(controller):
    controller.compensation = False
    pose = (0.0, 60.0, -60.0, 0.0, 0.0, 0.0)      # the arm held out: 0.84 N·m on the shoulder
    report = controller.move_joints(pose)
    assert report.arrived
    # the shoulder reads short of its goal by the sag, far more than the settle tolerance
    short = abs(report.commanded_ticks[2] - report.achieved_ticks[2])
    assert short > 3 * controller.settle_ticks
    # and the move did not wait out its margin for it
    assert report.duration_s < 2.0 + 60.0 / controller.speed_deg_s


def test_a_move_too_heavy_is_refused_before_anything_moves(controller):
    before = controller.present_ticks()
    sent = controller.goals_driven
    controller.payload_kg = 0.35
    with pytest.raises(OverloadError, match=r"shoulder_lift.*N·m.*stall") as caught:
        controller.move_to((0.25, 0.0, 0.15))
    assert caught.value.joint == "shoulder_lift" and caught.value.torque_nm > 0.7 * 1.91
    assert controller.goals_driven == sent
    assert controller.present_ticks() == before


def test_a_payload_named_is_compensated(so101, so101_cal):
    clock = ManualClock(10.0)
    sim = physical_sim(so101, so101_cal, clock, payload_kg=0.15)
    ctl = make_controller(so101, so101_cal, sim, clock, payload_kg=0.15)
    try:
        report = ctl.move_to((0.22, 0.05, 0.18))
        assert report.reached and report.error <= 0.001
    finally:
        ctl.close()


def test_a_protection_that_trips_ends_the_move_naming_the_joint(so101, so101_cal):
    clock = ManualClock(10.0)
    sim = physical_sim(so101, so101_cal, clock, payload_kg=0.6)   # the controller is not told
    ctl = make_controller(so101, so101_cal, sim, clock)
    try:
        with pytest.raises(ServoHardwareError, match=r"joint shoulder_lift.*overload"):
            ctl.move_to((0.25, 0.0, 0.15))
        assert "overload" in sim.servo(2).faults
    finally:
        ctl.close()


def test_holding_keeps_the_compensated_goals(controller):
    report = controller.move_to((0.24, -0.04, 0.16))
    assert report.reached
    controller.hold()
    assert controller.motion._goals == report.commanded_ticks
    assert controller.present_ticks() == report.achieved_ticks


def test_holding_torques_are_the_arms_gravity(controller, so101):
    pose = (10.0, -40.0, 30.0, 20.0, 0.0, 0.0)
    torques = controller.holding_torques(pose)
    expected = so101.gravity_torques([math.radians(a) for a in pose])
    assert torques == pytest.approx(tuple(expected))
