"""Garbage in, servokin's errors out: the drivers (over the unmodified SDKs) fed random,
truncated, duplicated and bit-flipped replies raise nothing but :class:`ServokinError`, and
are never left broken; the simulator fed random frames raises nothing at all."""

from __future__ import annotations

import itertools
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from servokin import servos as tables
from servokin.buses.factory import open_bus
from servokin.errors import ServokinError
from servokin.sim import BUSES, SimBus, SimServo
from servokin.sim.faults import FaultInjector
from servokin.sim.framing import p1_packet, p2_packet

PROTOCOLS = ("dxl2", "dxl1", "feetech")
IDS = (1, 2, 3)
_names = itertools.count()


class Garbler(FaultInjector):
    """Every reply replaced by what ``garble(reply)`` makes of it (set per example)."""

    def __init__(self) -> None:
        super().__init__()
        self.garble = None

    def shape(self, reply: bytes):
        return 0.0, (reply if self.garble is None else self.garble(reply))


@pytest.fixture(scope="module", params=PROTOCOLS)
def rig(request):
    protocol = request.param
    spec = tables.model(tables.DEFAULT_MODELS[protocol])
    sim = SimBus(protocol, [SimServo(spec, i, baud=1_000_000) for i in IDS])
    garbler = Garbler()
    sim.faults = garbler
    name = f"garbage{next(_names)}"
    BUSES.add(name, sim)
    bus = open_bus(f"sim://{name}", protocol, retries=0, latency_ms=0, quiet_margin_ms=0.2,
                   models={i: spec.name for i in IDS})
    yield bus, sim, garbler
    bus.close()
    BUSES.remove(name)


def garbling(data):
    kind = data.draw(st.sampled_from(["random", "truncated", "duplicated", "bitflip"]))

    def garble(reply: bytes) -> bytes:
        if kind == "random":
            return data.draw(st.binary(max_size=40))
        if kind == "truncated":
            return reply[:data.draw(st.integers(0, max(0, len(reply) - 1)))]
        if kind == "duplicated":
            return reply + reply[:data.draw(st.integers(0, len(reply)))]
        flipped = bytearray(reply)
        for _ in range(data.draw(st.integers(1, 3))):
            if flipped:
                at = data.draw(st.integers(0, len(flipped) - 1))
                flipped[at] ^= 1 << data.draw(st.integers(0, 7))
        return bytes(flipped)

    return garble


OPERATIONS = {
    "ping": lambda bus, i: bus.ping(i),
    "read position": lambda bus, i: bus.read(i, "Present_Position"),
    "read temperature": lambda bus, i: bus.read(i, "Present_Temperature"),
    "read torque": lambda bus, i: bus.read(i, "Torque_Enable"),
    "sync read": lambda bus, i: bus.read_positions(IDS),
    "write goal": lambda bus, i: bus.write(i, "Goal_Position", 2000),
    "status": lambda bus, i: bus.status(i),
}


@settings(max_examples=100, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), operation=st.sampled_from(sorted(OPERATIONS)),
       servo_id=st.sampled_from(IDS))
def test_mangled_replies_raise_only_servokin_errors(rig, data, operation, servo_id):
    bus, sim, garbler = rig
    garbler.garble = garbling(data)
    try:
        OPERATIONS[operation](bus, servo_id)
    except ServokinError:
        pass
    finally:
        garbler.garble = None
    # never left broken: within three clean reads the truth comes back
    for _ in range(3):
        try:
            assert bus.read(1, "Present_Position") == sim.servo(1).position
            break
        except ServokinError:
            time.sleep(0.001)
    else:
        pytest.fail("the driver is left broken after a mangled reply")


@pytest.mark.parametrize("protocol", PROTOCOLS)
@settings(max_examples=300, deadline=None)
@given(frames=st.lists(st.one_of(
    st.binary(max_size=64),
    st.tuples(st.integers(0, 255), st.integers(0, 255), st.binary(max_size=12))),
    max_size=4))
def test_the_simulator_takes_any_frame(protocol, frames):
    spec = tables.model(tables.DEFAULT_MODELS[protocol])
    sim = SimBus(protocol, [SimServo(spec, i, baud=1_000_000) for i in IDS])
    for frame in frames:
        if isinstance(frame, tuple):                     # well framed, random instruction
            servo_id, instruction, params = frame
            frame = (p2_packet(servo_id, bytes([instruction]) + params) if protocol == "dxl2"
                     else p1_packet(servo_id, instruction, params))
        for delay, chunk in sim.transact(frame):
            assert delay >= 0 and isinstance(chunk, bytes)


def test_a_raw_value_its_register_cannot_encode_is_a_fault_not_a_crash():
    # A well-formed Feetech reply (checksum right) whose Present_Load bytes are 0x80 0x80:
    # bits above the sign-magnitude sign bit (10), which no STS3215 sends. Found by the
    # bit-flip case above once in four runs: it raised ValueError.
    spec = tables.model(tables.DEFAULT_MODELS["feetech"])
    sim = SimBus("feetech", [SimServo(spec, 1, baud=1_000_000)])
    garbler = Garbler()
    sim.faults = garbler
    name = f"garbage{next(_names)}"
    BUSES.add(name, sim)
    bus = open_bus(f"sim://{name}", "feetech", retries=0, latency_ms=0, quiet_margin_ms=0.2,
                   models={1: spec.name})
    try:
        def forge(reply: bytes) -> bytes:
            if len(reply) != 8:                # FF FF id length error P1 P2 checksum
                return reply
            body = reply[2:5] + b"\x80\x80"
            return reply[:2] + body + bytes([~sum(body) & 0xFF])

        garbler.garble = forge
        with pytest.raises(ServokinError, match="Present_Load"):
            bus.read(1, "Present_Load")
        garbler.garble = None
        assert bus.read(1, "Present_Position") == sim.servo(1).position
    finally:
        bus.close()
        BUSES.remove(name)
