"""close() cannot be cut short: stop signals that come while it leaves the arm wait until it
is done (the first says so), the third abandons it, saying that the arm's state is unknown;
an e-stop noted meanwhile turns the torque off whatever close() was asked to leave."""

from __future__ import annotations

import os
import signal

import pytest

from servokin.controller import signals
from servokin.controller import stopping


@pytest.fixture
def recorded(monkeypatch):
    """SIGTERM delivered to a recorder (what a caller's own handler would be)."""
    seen = []
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: seen.append(signum))
    said = []
    monkeypatch.setattr(signals.POLICY, "notify", said.append)
    yield seen, said
    signal.signal(signal.SIGTERM, previous)


def _leave_with_signals(monkeypatch, count: int):
    real = stopping.leave

    def leave(link, motion, **kwargs):
        for _ in range(count):
            os.kill(os.getpid(), signal.SIGTERM)     # delivered at once, in this thread
        return real(link, motion, **kwargs)

    import servokin.controller as package

    monkeypatch.setattr(package, "leave", leave)


def test_a_signal_during_close_waits_until_the_arm_is_left(controller, sim, monkeypatch,
                                                           recorded):
    seen, said = recorded
    controller.move_joints([10.0, 5.0, 80.0])
    _leave_with_signals(monkeypatch, 1)
    state = controller.close(torque_off=True)
    assert state == "torque off" and not any(s.torque for s in sim.servos)
    assert seen == [signal.SIGTERM]                # delivered after, to the caller's handler
    assert said and "being left in a safe state" in said[0]


def test_the_third_signal_abandons_the_clean_up_and_says_so(controller, monkeypatch,
                                                            recorded):
    _, said = recorded
    controller.move_joints([10.0, 5.0, 80.0])
    _leave_with_signals(monkeypatch, 3)
    with pytest.raises(signals.CleanupAbandoned):
        controller.close(torque_off=True)
    assert any("abandoned" in words for words in said)
    assert controller.left_state.startswith("unknown") and not controller.bus.is_open


def test_an_estop_noted_meanwhile_turns_the_torque_off(controller, sim, monkeypatch):
    controller.move_joints([10.0, 5.0, 80.0])
    monkeypatch.setattr(signals.POLICY, "estop", True)
    monkeypatch.setattr(signals, "acknowledge", lambda: None)
    state = controller.close()                     # asked to hold: the e-stop wins
    assert state.startswith("torque off") and not any(s.torque for s in sim.servos)


def test_the_policy_maps_every_stop_signal_to_its_exit_code():
    assert signals.EXIT_CODES == {"SIGINT": 130, "SIGTERM": 143, "SIGHUP": 129,
                                  "SIGQUIT": 131, "SIGUSR1": 138}
    assert signals.Interrupted("SIGHUP").exit_code == 129
