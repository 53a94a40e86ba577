"""The controller end to end on ``sim://``: the real drivers, the unmodified SDKs and the
byte-level simulator, for both shipped calibrations (XL430 on Protocol 2.0, STS3215 on
Feetech).

The simulated servos run on a manual clock that the controller's sleeps advance, so moves take
no wall time; the SDKs' own timeouts still run on the wall clock. What the servos received is
taken from the simulator's side (each servo records the goal bytes it was sent, decoded with
the control table), never from what the driver says it sent.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from servokin.controller import ArmController
from servokin import servos as tables
from servokin.calibration import load_calibration
from servokin.errors import InvalidTargetError, UnreachableError
from servokin.kinematics import SOLVERS
from servokin.sim import BUSES, SimBus
from servokin.sim.recording import RecordingServo
from servokin.sim.servo import ManualClock

CALIBRATIONS = ["calibration/thesis-arm-xl430.toml", "calibration/thesis-arm-sts3215.toml"]


@pytest.fixture(params=CALIBRATIONS, ids=["xl430-dxl2", "sts3215-feetech"])
def calibration(request, thesis):
    return load_calibration(request.param, thesis)


@pytest.fixture
def rig(thesis, calibration):
    """(controller on sim://NAME, the simulated bus); closed afterwards."""
    BUSES.reset()
    clock = ManualClock(1000.0)
    servos = [RecordingServo(tables.model(j.model), j.servo_id, clock=clock,
                             baud=calibration.baud, position=j.angle_to_ticks(0.0).ticks)
              for j in calibration.joints]
    sim = SimBus(calibration.protocol, servos, host_baud=calibration.baud)
    BUSES.add("arm", sim)
    controller = ArmController.open("sim://arm", thesis, calibration,
                                    bus_options={"latency_ms": 1},
                                    clock=clock, sleep=clock.advance, speed_deg_s=180.0)
    yield controller, sim
    controller.close()
    BUSES.reset()


def test_the_bus_is_the_sdk_driver_on_sim(rig, calibration):
    controller, _ = rig
    assert type(controller.bus).__name__ == (
        "FeetechBus" if calibration.protocol == "feetech" else "DynamixelBus")


@pytest.mark.parametrize("target", [(2.0, 5.5, 2.0), (1.2, 6.4, 3.0), (0.5, 5.0, 1.8)])
def test_target_reached_within_the_arm_tolerance_after_quantisation(rig, thesis, target):
    controller, sim = rig
    report = controller.move_to(target)
    assert report.converged and report.reached
    # the achieved tip is the FK of the positions the servos report, in ticks
    assert report.error <= thesis.tolerance
    for servo_id, ticks in report.commanded_ticks.items():
        assert sim.servo(servo_id).goal == ticks
        assert abs(sim.servo(servo_id).position - ticks) <= controller.settle_ticks


def test_joint_move_ends_where_the_servos_are(rig, calibration):
    controller, sim = rig
    report = controller.move_joints([20.0, -30.0, 45.0])
    assert report.reached
    for joint, wanted in zip(calibration.joints, (20.0, -30.0, 45.0)):
        present = joint.ticks_to_angle(sim.servo(joint.servo_id).position)
        assert present == pytest.approx(wanted, abs=controller.settle_ticks / joint.ticks_per_deg)


def test_unreachable_target_moves_nothing(rig):
    controller, sim = rig
    before = {s.id: len(s.goals_received) for s in sim.servos}
    with pytest.raises(UnreachableError):
        controller.move_to((40.0, 40.0, 40.0))
    assert {s.id: len(s.goals_received) for s in sim.servos} == before


def test_close_leaves_the_arm_holding_and_the_port_closed(rig):
    controller, sim = rig
    controller.move_joints([10.0, 10.0, 30.0])
    assert controller.close() == "holding its position"
    assert all(s.torque for s in sim.servos)
    assert not controller.bus.is_open


# -- no input ever puts a goal outside the calibrated range on the wire -------------------------

anything = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e6, max_value=1e6),
    st.sampled_from([0.0, -0.0, 1e308, -1e308, 1e-308, 90.0, -90.0, 150.0, 151.0, 720.0]),
)
joint_input = st.lists(anything, min_size=3, max_size=3)
target_input = st.tuples(anything, anything, anything)


def check_wire(controller, sim) -> None:
    for joint in controller.calibration.joints:
        received = sim.servo(joint.servo_id).goals_received
        outside = [g for g in received if not joint.min_tick <= g <= joint.max_tick]
        assert not outside, (f"servo {joint.servo_id} received goals {outside} outside "
                             f"{joint.min_tick}..{joint.max_tick}")


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(kind=st.sampled_from(["joints", "target"]), angles=joint_input, target=target_input,
       solver=st.sampled_from(SOLVERS), stream=st.booleans(),
       speed=st.sampled_from([None, 360.0, 90.0]))
def test_no_input_puts_a_goal_outside_the_calibrated_range_on_the_wire(
        rig, kind, angles, target, solver, stream, speed):
    controller, sim = rig
    try:
        if kind == "joints":
            controller.move_joints(angles, speed_deg_s=speed, timeout_s=1.0)
        else:
            controller.move_to(target, solver=solver, stream=stream, speed_deg_s=speed,
                               timeout_s=1.0)
    except (InvalidTargetError, UnreachableError):
        pass                      # refused: fine, as long as nothing wild reached the wire
    check_wire(controller, sim)
    assert any(s.goals_received for s in sim.servos) or not controller.torque_on


def test_the_wire_check_can_fail(rig):
    """The property's check sees a goal the controller would never send (written past the
    controller, straight through the bus)."""
    controller, sim = rig
    joint = controller.calibration.joints[0]
    controller.bus.write_goals({joint.servo_id: max(0, joint.min_tick - 50)})
    with pytest.raises(AssertionError, match="outside"):
        check_wire(controller, sim)


# -- defined states under faults (found by tools/fault_campaign.py) ---------------------------

def test_close_holds_the_last_goal_when_the_position_cannot_be_read(rig):
    from servokin.sim import FaultConfig
    from servokin.sim.faults import FaultInjector

    controller, sim = rig
    report = controller.move_joints([15.0, -20.0, 40.0])
    sim.faults = FaultInjector(FaultConfig(drop=1.0))     # no reply gets through any more
    state = controller.close()
    assert state.startswith("holding its last goal")
    for servo in sim.servos:
        assert servo.torque and servo.goal == report.commanded_ticks[servo.id]
    assert not controller.bus.is_open


def test_a_move_stopped_by_a_hardware_shutdown_names_the_servo_and_fault(rig):
    from servokin.errors import ServoHardwareError

    controller, sim = rig
    controller.move_joints([10.0, 10.0, 30.0])
    sim.servo(2).inject_fault("overload")                   # in Shutdown: torque is cut
    with pytest.raises(ServoHardwareError, match="servo 2.*overload"):
        controller.move_joints([-30.0, 40.0, 90.0], timeout_s=1.0)


def test_one_wrong_position_reading_never_becomes_the_goal_at_torque_on(rig):
    # A late reply of an earlier read, or a misframed Protocol 1.0 packet, can hand the
    # controller one wrong position; the first goal after torque-on must still be where the
    # servos are (no jump).
    controller, sim = rig
    controller.disable()
    real = controller.bus.read_positions
    calls = []

    def one_wrong(ids):
        ticks = real(ids)
        calls.append(1)
        if len(calls) == 1:
            ticks = {**ticks, 1: ticks[1] + 300}
        return ticks

    controller.bus.read_positions = one_wrong
    before = len(sim.servo(1).goals_received)
    controller.enable()
    assert sim.servo(1).goals_received[before:] == [sim.servo(1).position]
