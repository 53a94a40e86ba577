"""Fixtures for the driver tests: simulated buses published as ``sim://NAME``, drivers opened
on them through the unmodified SDKs, with short timeouts.

``latency_ms=1`` makes the SDKs wait ~4 ms for a missing reply instead of ~34 ms
(2 x LATENCY_TIMER + 2 ms), so tests of drops and timeouts stay fast.
"""

from __future__ import annotations

import itertools

import pytest

from servokin.buses.factory import open_bus
from helpers import make_protocol_sim
from servokin.sim import BUSES, SimBus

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
    return make_protocol_sim(protocol)


@pytest.fixture
def bus(sim):
    bus = driver(sim)
    yield bus
    bus.close()
