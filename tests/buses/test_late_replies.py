"""No late reply is ever data: after a failure the bus waits until the failed request's
reply can no longer come (its timeout and the port's worst lateness), a status packet of
another request's shape is skipped instead of failing the transaction (so that retries do not
feed on each other), and a hardware error is believed only when a second read says so."""

from __future__ import annotations

import pytest

from servokin.errors import CommunicationError
from servokin.sim import FaultConfig

from helpers import make_protocol_sim as make_sim
from .conftest import driver

#: one-byte items of a resting servo and what they hold: a late reply of one taken for
#: another shows as a wrong value
ONE_BYTE = {"dxl2": ("Present_Temperature", "Torque_Enable", "Moving", "Return_Delay_Time",
                     "Status_Return_Level", "Present_Input_Voltage"),
            "feetech": ("Present_Temperature", "Torque_Enable", "Moving", "Present_Voltage",
                        "Status_Return_Level", "Return_Delay_Time")}


@pytest.mark.parametrize("protocol", ["dxl2", "feetech"])
def test_reads_with_often_late_replies_are_never_another_reads_value(protocol):
    sim = make_sim(protocol, ids=(1,), faults=FaultConfig(late=0.3, late_ms=60, seed=11))
    names = [n for n in ONE_BYTE[protocol] if n in sim.servo(1).spec]
    truth = {name: sim.servo(1).read(name) for name in names}
    assert len(set(truth.values())) >= 4        # different values: a mix-up would show
    bus = driver(sim)
    wrong, failed = [], 0
    try:
        for k in range(120):
            name = names[k % len(names)]
            try:
                value = bus.read(1, name)
            except CommunicationError:
                failed += 1
                continue
            if value != truth[name]:
                wrong.append((k, name, value, truth[name]))
    finally:
        bus.close()
    assert sim.counts["late"] > 20
    assert wrong == []
    assert failed < 12             # said, not wrong: three late replies in a row


def test_a_stray_reply_of_another_shape_is_skipped_not_a_failure(monkeypatch):
    sim = make_sim("dxl2", ids=(1,))
    delays = iter([0.2, 0.1])         # the first reply 200 ms late, the second 100 ms

    def shape(reply):
        return next(delays, 0.0), reply

    monkeypatch.setattr(sim.faults, "shape", shape)
    monkeypatch.setattr(sim.faults, "_per_reply", True)
    # the SDK waits ~130 ms (2 x 64 + 2): the second read waits long enough for both
    bus = driver(sim, latency_ms=64, retries=0,
                 workarounds=[w for w in type_of(sim).WORKAROUNDS if w != "quiet-line"])
    try:
        with pytest.raises(CommunicationError):
            bus.read(1, "Present_Position")          # times out (the first, 4 bytes)
        bus.late_replies.worst_ms = 0.0
        # its reply lands first (at 200 ms), during the next read (1 byte, sent at once at
        # about 130 ms, its own reply at 230 ms): skipped, and the next packet is the answer
        assert bus.read(1, "Present_Temperature") == round(sim.servo(1).temperature)
        assert bus.stats.get("stray", 0) == 1 and bus.stats["failed"] == 1
    finally:
        bus.close()


def test_a_hardware_error_read_once_is_not_believed(monkeypatch):
    sim = make_sim("dxl2", ids=(1,))
    bus = driver(sim)
    real = bus.read
    phantom = iter([0x20])            # a stray reply's byte taken for the error status

    def read(servo_id, name):
        if name == "Hardware_Error_Status":
            value = next(phantom, None)
            if value is not None:
                return value
        return real(servo_id, name)

    monkeypatch.setattr(bus, "read", read)
    try:
        bus.check_healthy(1)                         # the second read says 0: healthy
        assert bus.hardware_error(1) == 0
    finally:
        bus.close()


def test_the_wait_after_a_failure_learns_how_late_replies_come(monkeypatch):
    sim = make_sim("dxl2", ids=(1,))
    # the ping (and its read of the firmware) on time; then a reply 60 ms late, after the
    # SDK's ~42 ms (2 x 20 + 2): only a servo that answered before can answer late
    delays = iter([0.0, 0.0, 0.06])
    monkeypatch.setattr(sim.faults, "shape", lambda reply: (next(delays, 0.0), reply))
    monkeypatch.setattr(sim.faults, "_per_reply", True)
    bus = driver(sim, latency_ms=20, late_reply_ms=5.0)
    try:
        assert bus.ping(1) is not None
        assert bus.read(1, "Present_Temperature") == round(sim.servo(1).temperature)
        # the retry's wait met the first attempt's reply, about 18 ms past its timeout
        assert bus.late_replies.seen_count == 1
        assert bus.late_replies.worst_ms > 5.0 + 10.0
        assert bus.stats["transient"] == 1 and bus.stats["recovered"] == 1
    finally:
        bus.close()


def type_of(sim):
    from servokin.buses.dynamixel import DynamixelBus
    from servokin.buses.feetech import FeetechBus

    return FeetechBus if sim.protocol == "feetech" else DynamixelBus
