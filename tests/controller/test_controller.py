"""The controller end to end on the mock bus: reach, safety, no jumps, defined exit state."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from servokin.controller import ArmController
from servokin.errors import (InvalidTargetError, ModelMismatchError, NoReplyError, SafetyError,
                             ServoHardwareError, UnreachableError)


class GoalLog:
    """Records every goal the controller puts on the bus."""

    def __init__(self, bus):
        self.goals = []
        real = bus.write_goals

        def spy(goals):
            self.goals.append(dict(goals))
            real(goals)

        bus.write_goals = spy


def test_reaches_a_cartesian_target_within_tolerance(controller, thesis):
    report = controller.move_to((2.0, 5.5, 2.0))
    assert report.converged and report.reached
    assert report.error <= thesis.tolerance  # after quantisation to ticks
    assert report.solver == "analytic"
    assert set(report.commanded_ticks) == {1, 2, 3}


def test_first_goal_after_torque_on_is_the_present_position(controller, sim):
    log = GoalLog(controller.bus)
    present = controller.present_ticks()
    controller.move_joints([30.0, 20.0, 60.0])
    assert log.goals[0] == present


def test_no_joint_moves_faster_than_the_speed(controller, calibration):
    log = GoalLog(controller.bus)
    controller.move_joints([60.0, -45.0, 120.0], speed_deg_s=20.0)
    step_limit = 20.0 / controller.rate_hz
    for before, after in zip(log.goals, log.goals[1:]):
        for joint in calibration.joints:
            moved = abs(after[joint.servo_id] - before[joint.servo_id]) / joint.ticks_per_deg
            assert moved <= step_limit + 1 / joint.ticks_per_deg  # one tick of rounding


def test_move_takes_the_time_the_speed_implies(controller, clock):
    t0 = clock()
    report = controller.move_joints([0.0, 0.0, 90.0], speed_deg_s=45.0)
    assert report.reached
    assert clock() - t0 == pytest.approx(2.0, abs=0.3)


def test_out_of_limits_angles_are_clamped_and_reported(controller, calibration):
    report = controller.move_joints([120.0, 0.0, -30.0])
    assert set(report.clamped) == {"shoulder_ud", "elbow"}
    assert report.commanded_deg[0] == pytest.approx(90.0, abs=0.1)
    assert report.commanded_deg[2] == pytest.approx(0.0, abs=0.1)


@pytest.mark.parametrize("bad", [[math.nan, 0, 0], [0, math.inf, 0], [0, 0], ["x", 0, 0]])
def test_bad_joint_angles_move_nothing(controller, bad):
    log = GoalLog(controller.bus)
    with pytest.raises(InvalidTargetError):
        controller.move_joints(bad)
    assert log.goals == []


@pytest.mark.parametrize("target", [(50.0, 0.0, 0.0), (math.nan, 1.0, 1.0), (1.2, 6.4, 0.0)])
def test_unreachable_targets_move_nothing(controller, target):
    log = GoalLog(controller.bus)
    with pytest.raises((UnreachableError, InvalidTargetError)):
        controller.move_to(target)
    assert log.goals == []


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(angles=st.lists(st.floats(allow_nan=True, allow_infinity=True) | st.floats(-1e6, 1e6),
                       min_size=3, max_size=3))
def test_no_input_puts_a_goal_outside_the_calibrated_range(controller, calibration, angles):
    log = GoalLog(controller.bus)
    try:
        controller.move_joints(angles, speed_deg_s=360.0, wait=False)
    except InvalidTargetError:
        pass
    for goals in log.goals:
        for joint in calibration.joints:
            assert joint.min_tick <= goals[joint.servo_id] <= joint.max_tick


def test_stream_sends_every_solver_iteration(controller):
    report = controller.move_to((2.0, 5.5, 2.0), solver="ccd", stream=True)
    assert report.converged and report.reached
    assert report.goals_sent >= report.iterations


def test_close_holds_by_default_and_can_leave_torque_off(controller, sim, calibration):
    controller.move_joints([10.0, 10.0, 10.0])
    assert controller.close() == "holding its position"
    assert all(s.torque for s in sim.servos)
    assert not controller.bus.is_open


def test_close_with_torque_off(controller, sim):
    controller.move_joints([10.0, 10.0, 10.0])
    assert controller.close(torque_off=True) == "torque off"
    assert not any(s.torque for s in sim.servos)


def test_ctrl_c_mid_move_stops_where_the_arm_is(controller, sim, clock):
    calls = {"n": 0}
    real_sleep = controller.sleep

    def interrupting_sleep(seconds):
        calls["n"] += 1
        if calls["n"] == 20:
            raise KeyboardInterrupt
        real_sleep(seconds)

    controller.sleep = interrupting_sleep
    with pytest.raises(KeyboardInterrupt):
        with controller:
            controller.move_joints([80.0, 0.0, 0.0])
    # holding: torque on, each goal equal to where the servo is
    for servo in sim.servos:
        assert servo.torque
        assert abs(servo.read("Goal_Position") - servo.read("Present_Position")) <= 1


def test_torque_refused_when_a_joint_is_outside_its_range(controller, sim, calibration):
    joint = calibration.joints[0]
    sim.servo(joint.servo_id).set_position(joint.max_tick + 200)
    with pytest.raises(SafetyError, match="outside its calibrated range"):
        controller.move_joints([0.0, 0.0, 0.0])
    assert not any(s.torque for s in sim.servos)


def test_connect_reports_a_missing_servo(thesis, calibration, sim, clock):
    from servokin.sim.mockbus import MockBus

    sim.remove(sim.servo(2))
    bus = MockBus(protocol=calibration.protocol, baud=calibration.baud, sim_bus=sim).open()
    ctl = ArmController(thesis, calibration, bus, clock=clock, sleep=clock.advance)
    with pytest.raises(NoReplyError, match="servo 2.*shoulder_lr.*scan"):
        ctl.connect()


def test_connect_reports_a_model_mismatch(thesis, calibration, sim, clock):
    from servokin import servos as tables
    from servokin.sim.mockbus import MockBus
    from servokin.sim.servo import SimServo

    if calibration.protocol == "dxl2":
        other, expect = tables.model("XL330-M288"), "is XL330-M288.*says.*XL430-W250"
    else:  # one known Feetech model: another one is a model number servokin does not know
        other = tables.variant(tables.model("STS3215"), model_number=2825)
        expect = "unknown model \\(number 2825\\).*says.*STS3215"
    sim.remove(sim.servo(1))
    sim.add(SimServo(other, 1, clock=clock, baud=calibration.baud))
    bus = MockBus(protocol=calibration.protocol, baud=calibration.baud, sim_bus=sim).open()
    ctl = ArmController(thesis, calibration, bus, clock=clock, sleep=clock.advance)
    with pytest.raises(ModelMismatchError, match="servo 1 .*" + expect):
        ctl.connect()


def test_connect_reports_a_hardware_fault(thesis, calibration, sim, clock):
    from servokin.sim.mockbus import MockBus

    sim.servo(3).inject_fault("overload")
    bus = MockBus(protocol=calibration.protocol, baud=calibration.baud, sim_bus=sim).open()
    ctl = ArmController(thesis, calibration, bus, clock=clock, sleep=clock.advance)
    with pytest.raises(ServoHardwareError, match="servo 3 .*overload"):
        ctl.connect()


def test_a_stall_does_not_make_the_controller_send_missed_goals_back_to_back(controller, clock):
    """One write that takes half a second (a slow adapter, the scheduler) must not be made up
    for by sending the missed goals without pauses: the joints would outrun the speed limit."""
    writes = []
    real_write = controller.bus.write_goals

    def slow_once(goals):
        writes.append((clock(), dict(goals)))
        if len(writes) == 5:
            clock.advance(0.5)
        return real_write(goals)

    controller.bus.write_goals = slow_once
    controller.move_joints((0.0, 30.0, 0.0), speed_deg_s=30.0)
    controller.bus.write_goals = real_write
    period = 1.0 / controller.rate_hz
    drive = writes[1:]      # the first write is enable's goal = present position
    gaps = [b[0] - a[0] for a, b in zip(drive, drive[1:])]
    assert len(writes) > 10
    assert min(gaps) >= period - 1e-9


def test_observers_see_the_achieved_pose_while_the_arm_moves_not_only_at_the_end(controller):
    samples = []
    controller.observers.append(samples.append)
    controller.move_joints((0.0, 40.0, 0.0), speed_deg_s=40.0)      # about a second of driving
    moving = [s for s in samples if s.present_deg is not None and s.goal_deg[1] < 39.0]
    assert len(moving) >= 20                                        # ~30 Hz over ~1 s
    assert all(s.tip is not None for s in moving)
    # the achieved angle follows the goal during the move
    assert max(s.present_deg[1] for s in moving) > 20.0


def test_slow_reads_for_the_observers_are_spaced_out_so_they_cost_little(controller, clock):
    """With a USB adapter's 16 ms latency a position read takes 16 ms: reading at 30 Hz for
    the plot would eat half the loop. The controller spaces those reads out instead."""
    real_read = controller.bus.read_positions
    reads = []

    def slow_read(ids):
        reads.append(clock())
        clock.advance(0.016)
        return real_read(ids)

    controller.observers.append(lambda sample: None)
    controller.enable()
    controller.bus.read_positions = slow_read
    t0 = clock()
    controller.move_joints((0.0, 30.0, 0.0), speed_deg_s=30.0, wait=False)   # ~1 s of goals
    controller.bus.read_positions = real_read
    driving = clock() - t0
    assert 0.9 < driving < 1.3
    # a tenth of the time at most, plus the first reading and the report's
    assert 3 <= len(reads) <= 0.1 * driving / 0.016 + 2
