"""Fixtures for the simulator tests: a clean bus registry, short SDK timeouts, SDK handles."""

from __future__ import annotations

import pytest

from servokin.sim import BUSES


@pytest.fixture(autouse=True)
def _fresh_registry():
    """Named sim:// buses never leak from one test into another."""
    BUSES.reset()
    yield
    BUSES.reset()


@pytest.fixture
def short_timeouts(monkeypatch):
    """The SDKs busy-wait ~34 ms per missing reply (2 x LATENCY_TIMER + 2 ms); with 1 ms a
    missing reply costs ~4 ms, so tests of drops and timeouts stay fast."""
    import dynamixel_sdk.port_handler
    import scservo_sdk.port_handler

    monkeypatch.setattr(dynamixel_sdk.port_handler, "LATENCY_TIMER", 1)
    monkeypatch.setattr(scservo_sdk.port_handler, "LATENCY_TIMER", 1)


def dxl(url: str, protocol: float = 2.0, baud: int = 1_000_000):
    """(PortHandler, PacketHandler) of the unmodified dynamixel_sdk on ``url``."""
    import dynamixel_sdk

    from servokin.buses import ports

    port = ports.dynamixel_port_handler(url)
    assert port.setBaudRate(baud)
    return port, dynamixel_sdk.PacketHandler(protocol)


def scs(url: str, baud: int = 1_000_000):
    """(PortHandler, PacketHandler) of the unmodified scservo_sdk (STS, little-endian)."""
    import scservo_sdk

    from servokin.buses import ports

    port = ports.feetech_port_handler(url)
    assert port.setBaudRate(baud)
    return port, scservo_sdk.PacketHandler(0)
