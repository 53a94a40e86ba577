"""The WidowX-250's dual-servo shoulder and elbow under the controller, on the mock bus in
simulated time: goals go to the joints' ids and the second servos follow by Secondary ID;
both servos of a joint are checked and torqued by their own ids; a second servo that would
not follow (or would fight) keeps the arm from being driven, naming the write that mends it."""

from __future__ import annotations

import pytest

from servokin.calibration import load_calibration
from servokin.cli.hints import error_text
from servokin.controller import ArmController
from servokin.errors import SafetyError
from servokin.kinematics import load_arm
from servokin.portspec import port_spec
from servokin.sim.mockbus import MockBus
from servokin.sim.servo import ManualClock

PAIRS = ((2, 3), (4, 5))        # (joint's servo, its second servo): shoulder, elbow


@pytest.fixture
def widowx():
    arm = load_arm("wx250s-arm.toml")
    return arm, load_calibration("wx250s-arm-xm430-xl430.toml", arm)


def rig(widowx, change=None):
    """(controller, simulated bus) of the WidowX at rest in simulated time; ``change(sim)``
    runs before connecting. The controller is not connected yet."""
    arm, calibration = widowx
    clock = ManualClock(50.0)
    # what mock:// makes of the calibration: nine servos at rest, the second ones set up
    options = port_spec("mock://").rest_options(arm, calibration)
    bus = MockBus(protocol="dxl2", models=calibration.models, clock=clock, **options)
    if change is not None:
        change(bus.sim)
    bus.open()
    return ArmController(arm, calibration, bus, clock=clock, sleep=clock.advance), bus.sim


def test_the_arm_starts_set_up_at_rest_and_a_move_turns_both_servos_of_a_joint(widowx):
    controller, sim = rig(widowx)
    controller.connect()
    try:
        assert controller.link.verified == list(range(1, 10))      # all nine pinged
        for own, second in PAIRS:
            assert sim.servo(second).read("Secondary_ID") == own
            assert sim.servo(second).position == sim.servo(own).position
        report = controller.move_joints([10, -20, 30, 0, 40, 0, 0], timeout_s=20)
        assert report.reached
        assert set(report.commanded_ticks) == {1, 2, 4, 6, 7, 8, 9}   # goals: joints' ids
        for own, second in PAIRS:
            assert sim.servo(second).goal == sim.servo(own).goal
            assert abs(sim.servo(second).position - sim.servo(own).position) <= 1
            assert sim.servo(second).torque
    finally:
        controller.close()


def test_torque_goes_to_every_servo_by_its_own_id(widowx):
    controller, sim = rig(widowx)
    controller.connect()
    controller.enable()
    assert all(s.torque for s in sim.servos)
    # a second servo that stopped following still goes limp: torque off is sent to its id
    sim.servo(3).poke("Secondary_ID", 255)
    controller.disable()
    assert not any(s.torque for s in sim.servos)
    controller.close()


@pytest.mark.parametrize("register,value,words,command", [
    ("Secondary_ID", 255, "does not follow servo 2: its Secondary_ID is 255 (off)",
     "`servokin write 3 Secondary_ID 2`"),
    ("Drive_Mode", 0, "is in Normal mode (Drive_Mode 0) where the calibration says Reverse",
     "`servokin write 3 Drive_Mode 1`"),
])
def test_a_second_servo_that_would_not_follow_keeps_the_arm_still(widowx, register, value,
                                                                  words, command):
    controller, sim = rig(widowx, lambda s: s.servo(3).poke(register, value))
    before = [s.position for s in sim.servos]
    with pytest.raises(SafetyError) as caught:
        controller.connect()
    assert words in str(caught.value)
    assert command in error_text(caught.value)          # the CLI names the write
    assert [s.position for s in sim.servos] == before and not any(s.torque for s in sim.servos)
    controller.close()


def test_two_servos_reading_apart_are_refused_and_the_named_offset_aligns_them(widowx):
    def shift(sim):
        servo = sim.servo(5)
        servo.set_position(servo.position + 60)          # a horn mounted 60 ticks off
    controller, sim = rig(widowx, shift)
    with pytest.raises(SafetyError) as caught:
        controller.connect()
    assert "servo 5, the second servo of elbow, reads" in str(caught.value)
    assert "60 ticks apart" in str(caught.value)
    assert "`servokin write 5 Homing_Offset -60`" in error_text(caught.value)
    controller.close()
    # what the hint says to write mends it
    sim.servo(5).poke("Homing_Offset", -60)
    assert sim.servo(5).position == sim.servo(4).position
    arm, calibration = widowx
    bus = MockBus(protocol="dxl2", sim_bus=sim, models=calibration.models).open()
    again = ArmController(arm, calibration, bus, clock=ManualClock(0.0))
    again.connect()
    again.close()


def test_an_unlinked_second_servo_may_still_be_turned_off(widowx):
    controller, sim = rig(widowx, lambda s: s.servo(3).poke("Secondary_ID", 255))
    controller.connect(require_healthy=False)           # what `torque off` does
    controller.disable()
    assert not any(s.torque for s in sim.servos)
    controller.close()
