"""What the controller says of the torque is what the servos read: a stream stops when a
servo's torque goes off behind its back, and close() reports the torque it reads, not the
one it believes."""

from __future__ import annotations

import pytest

from servokin.controller import ArmController
from servokin.errors import SafetyError
from servokin.controller.stream import TORQUE_CHECK_S


def _streaming(controller, clock, seconds: float, turned_off=None):
    """Stream a slow sweep at 50 Hz for ``seconds``; ``turned_off()`` runs after 1 s."""
    start = list(controller.enable())
    t0 = clock()
    while clock() - t0 < seconds:
        if turned_off is not None and clock() - t0 >= 1.0:
            turned_off()
            turned_off = None
        controller.stream_goal([start[0] + 5 * (clock() - t0), start[1], start[2]], read=True)
        clock.advance(0.02)


def test_a_stream_stops_when_a_servos_torque_goes_off(controller, sim, clock):
    off_at = {}

    def another_program():
        sim.servo(2).write("Torque_Enable", 0)
        off_at["t"] = clock()

    with pytest.raises(SafetyError) as caught:
        _streaming(controller, clock, 5.0, another_program)
    assert "servo(s) 2" in str(caught.value) and "went off" in str(caught.value)
    assert clock() - off_at["t"] <= TORQUE_CHECK_S + 0.05
    assert controller.lost_torque == (2,) and not controller.torque_on
    assert not sim.servo(2).torque                      # nothing turned it on again
    with pytest.raises(SafetyError):
        controller.stream_goal(list(controller.goal_deg))


def test_close_reports_the_torque_it_reads(controller, sim, clock):
    controller.move_joints([10.0, 5.0, 80.0])
    for servo in sim.servos:                            # another program: all limp
        servo.write("Torque_Enable", 0)
    state = controller.close()
    assert "torque off on every servo" in state and "outside" in state
    assert not any(s.torque for s in sim.servos)


def test_close_names_the_servos_that_went_limp(controller, sim, clock):
    controller.move_joints([10.0, 5.0, 80.0])
    sim.servo(3).write("Torque_Enable", 0)
    state = controller.close()
    assert state.startswith("holding") and "except servo(s) 3" in state
