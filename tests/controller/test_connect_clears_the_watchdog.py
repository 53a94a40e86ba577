"""A Bus_Watchdog left tripped by a process that died, or armed by another program, is
cleared at the next connect (the arm held where it stopped, and a notice says so); a move
whose goals do not take says why instead of a bare "did not arrive"."""

from __future__ import annotations

import pytest

from servokin.errors import GoalNotHeldError
from servokin.sim import FaultConfig

from .test_patience import rig


def _tripped_by_a_dead_process(thesis, clock):
    """The servos after a process armed their watchdog, moved, and died without a word."""
    first, sim = rig(thesis, clock, "dxl2", FaultConfig())
    first.connect()
    first.arm_watchdog()
    first.move_joints([20.0, 10.0, 60.0])
    first.bus.close()                  # killed: no close(), nobody clears anything
    clock.advance(2.0)                 # longer than the watchdog: it expires
    assert all(s.watchdog_tripped_at is not None for s in sim.servos)
    return sim


def test_the_next_connect_clears_an_expired_watchdog_and_the_arm_moves(thesis, clock):
    sim = _tripped_by_a_dead_process(thesis, clock)
    stopped = {s.id: s.position for s in sim.servos}
    from servokin.buses.factory import open_bus
    from servokin.controller import ArmController

    bus = open_bus(f"sim://{sim.name}", "dxl2", latency_ms=1,
                   models={i: "XL430-W250" for i in (1, 2, 3)})
    second = ArmController(thesis, _calibration(thesis), bus, clock=clock, sleep=clock.advance)
    second.connect()
    assert [s.read("Bus_Watchdog") for s in sim.servos] == [0, 0, 0]
    assert any("expired" in n and "cleared" in n for n in second.notices)
    # held where they stopped: nothing moved at the connect
    assert {s.id: s.position for s in sim.servos} == stopped
    assert all(s.goal == s.position for s in sim.servos)
    report = second.move_joints([-10.0, 0.0, 90.0])
    assert report.reached
    second.close()


def test_a_watchdog_armed_by_another_program_is_cleared_and_said(thesis, clock):
    controller, sim = rig(thesis, clock, "dxl2", FaultConfig())
    for servo in sim.servos:
        servo.write("Bus_Watchdog", 10)
    controller.connect()
    assert [s.read("Bus_Watchdog") for s in sim.servos] == [0, 0, 0]
    assert any("another program" in n for n in controller.notices)
    controller.close()


def test_goals_that_do_not_take_say_why(thesis, clock):
    controller, sim = rig(thesis, clock, "dxl2", FaultConfig())
    controller.connect()
    controller.enable()
    # another program narrows servo 3's own limits behind servokin's back (torque off for
    # the EEPROM, then on again)
    servo = sim.servo(3)
    servo.write("Torque_Enable", 0)
    servo.write("Max_Position_Limit", servo.position + 10)
    servo.write("Torque_Enable", 1)
    with pytest.raises(GoalNotHeldError) as caught:
        controller.move_joints([0.0, 0.0, 120.0])
    text = str(caught.value)
    assert "elbow" in text and "position limits" in text and caught.value.exit_code == 3
    controller.close()


def test_goals_refused_by_an_expired_watchdog_say_so(thesis, clock):
    controller, sim = rig(thesis, clock, "dxl2", FaultConfig())
    controller.connect()
    controller.enable()
    # a watchdog this process did not arm (another program armed it while servokin was
    # connected: nothing of servokin's would clear it), expired
    for servo in sim.servos:
        servo.write("Bus_Watchdog", 1)
    clock.advance(0.5)
    with pytest.raises(GoalNotHeldError) as caught:
        controller.move_joints([30.0, 0.0, 90.0])
    assert "Bus_Watchdog expired" in str(caught.value)
    controller.close()


def _calibration(thesis):
    from servokin.calibration import load_calibration

    return load_calibration("calibration/thesis-arm-xl430.toml", thesis)
