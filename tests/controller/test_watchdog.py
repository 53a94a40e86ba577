"""The servos' own watchdog while streaming: armed by the controller, fed by its traffic,
cleared on close; an expiry (the host was silent too long) stops the arm where it was and
the next move goes on from there."""

from __future__ import annotations

import pytest

from servokin.calibration import load_calibration
from servokin.sim import FaultConfig

from .test_patience import rig


def test_armed_fed_and_cleared(thesis, clock):
    controller, sim = rig(thesis, clock, "dxl2", FaultConfig(drop=0.1, seed=4))
    controller.connect()
    assert controller.arm_watchdog() == (1, 2, 3)
    units = sim.servo(1).read("Bus_Watchdog")
    assert units * 0.02 == pytest.approx(controller.fault_patience_s + 0.3, abs=0.02)
    for angles in ([20.0, 10.0, 60.0], [-20.0, -10.0, 100.0], [0.0, 0.0, 90.0]):
        report = controller.move_joints(angles)
        assert report.reached
    controller.pause(3.0)                          # a long hold: the pause feeds it
    assert all(s.watchdog_tripped_at is None for s in sim.servos)
    assert controller.move_joints([10.0, 0.0, 80.0]).reached
    state = controller.close()
    assert state.startswith("holding")
    assert [s.read("Bus_Watchdog") for s in sim.servos] == [0, 0, 0]


def test_an_expiry_stops_the_arm_and_the_next_move_starts_there(thesis, clock):
    controller, sim = rig(thesis, clock, "dxl2", FaultConfig())
    controller.connect()
    controller.arm_watchdog(0.1)
    controller.move_joints([0.0, 0.0, 90.0])
    controller.sleep(1.0)                          # the host freezes: nothing is sent
    assert all(s.watchdog_tripped_at is not None for s in sim.servos)
    report = controller.move_joints([30.0, 0.0, 90.0])
    assert not report.reached and controller.watchdog_expiries == 1
    for servo in sim.servos:                       # held where they are, watchdog re-armed
        assert servo.goal == servo.position and servo.read("Bus_Watchdog") == 5
    assert controller.move_joints([30.0, 0.0, 90.0]).reached
    controller.close()


def test_models_without_a_watchdog_are_left_alone(thesis, clock):
    controller, sim = rig(thesis, clock, "feetech", FaultConfig())
    controller.connect()
    assert controller.arm_watchdog() == ()
    assert controller.move_joints([10.0, 0.0, 80.0]).reached
    controller.close()
