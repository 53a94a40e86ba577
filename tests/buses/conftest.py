"""Fixtures for the driver tests: simulated buses published as ``sim://NAME``, drivers opened
on them through the unmodified SDKs, with short timeouts.

``latency_ms=1`` makes the SDKs wait ~4 ms for a missing reply instead of ~34 ms
(2 x LATENCY_TIMER + 2 ms), so tests of drops and timeouts stay fast.
"""

from __future__ import annotations

import itertools

import pytest

from servokin import servos as tables
from servokin.buses.factory import open_bus
from servokin.sim import BUSES, FaultConfig, SimBus, SimServo

FAST_MS = 1
PROTOCOLS = ("dxl2", "dxl1", "feetech")
_names = itertools.count()


@pytest.fixture(autouse=True)
def _fresh_registry():
    """Named sim:// buses never leak from one test into another."""
    BUSES.reset()
    yield
    BUSES.reset()


def publish(sim: SimBus) -> str:
    """``sim://NAME`` for a simulated bus built in Python."""
    name = f"bus{next(_names)}"
    BUSES.add(name, sim)
    return f"sim://{name}"


def make_sim(protocol: str, ids=(1, 2, 3), *, model: str | tables.ModelSpec | None = None,
             faults: FaultConfig | None = None, clock=None, baud: int = 1_000_000,
             servo_class=SimServo) -> SimBus:
    spec = model if isinstance(model, tables.ModelSpec) else tables.model(
        model or tables.DEFAULT_MODELS[protocol])
    extra = {} if clock is None else {"clock": clock}
    servos = [servo_class(spec, i, baud=baud, **extra) for i in ids]
    return SimBus(protocol, servos, faults=faults, host_baud=baud)


def driver(sim: SimBus, **options):
    """A driver (DynamixelBus or FeetechBus) on ``sim``, opened, with short timeouts."""
    options.setdefault("latency_ms", FAST_MS)
    options.setdefault("baud", sim.host_baud)
    return open_bus(publish(sim), sim.protocol, **options)


@pytest.fixture(params=PROTOCOLS)
def protocol(request) -> str:
    return request.param


@pytest.fixture
def sim(protocol) -> SimBus:
    return make_sim(protocol)


@pytest.fixture
def bus(sim):
    bus = driver(sim)
    yield bus
    bus.close()
