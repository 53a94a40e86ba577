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


def test_a_stalled_stream_finds_the_expiry_and_goes_on_from_where_the_arm_stopped(thesis,
                                                                                  clock):
    controller, sim = rig(thesis, clock, "dxl2", FaultConfig())
    controller.connect()
    pose = list(controller.enable())
    controller.arm_watchdog(0.2)
    for _ in range(10):
        pose[0] += 0.5
        controller.stream_goal(pose)
        clock.advance(0.01)
    clock.advance(1.0)                             # the stream stalls: the servos stop
    stopped = {s.id: s.position for s in sim.servos}
    sent = controller.stream_goal([pose[0] + 0.5, *pose[1:]])
    assert controller.watchdog_expiries == 1
    assert all(s.read("Bus_Watchdog") == 10 for s in sim.servos)          # armed again
    ticks, _ = controller.calibration.angles_to_ticks(sent)
    assert {s.id: s.goal for s in sim.servos} == ticks                     # goals accepted
    assert all(abs(s.goal - stopped[s.id]) <= 20 for s in sim.servos)      # from there
    controller.close()


def test_stream_goal_keeps_to_the_speed_limit(thesis, clock):
    controller, sim = rig(thesis, clock, "dxl2", FaultConfig())
    controller.connect()
    controller.speed_deg_s = 30.0
    start = controller.enable()
    sent = controller.stream_goal([start[0] + 40.0, start[1], start[2]])
    assert sent[0] - start[0] == pytest.approx(30.0 / controller.rate_hz)
    clock.advance(5.0)                             # a stall allows at most three periods
    again = controller.stream_goal([start[0] + 40.0, start[1], start[2]])
    assert again[0] - sent[0] == pytest.approx(3 * 30.0 / controller.rate_hz)
    controller.close()
