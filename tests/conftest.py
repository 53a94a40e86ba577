"""Shared test options.

``--port URL`` points the hardware-safe subset (tests marked ``hardware``) at a real bus; without
it those tests are skipped and everything runs against the simulator.
"""

from __future__ import annotations

import os

import pytest

from helpers import THESIS_ARM, THESIS_XL430
from servokin.calibration import load_calibration
from servokin.kinematics import load_arm
from servokin.sim.servo import ManualClock

# Qt (the live plot's process, and its tests) draws without a screen; the plot's child
# processes inherit this. CI machines have no display.
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--port", default=None,
                     help="serial port of a real arm; enables tests marked 'hardware'")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("--port"):
        return
    skip = pytest.mark.skip(reason="needs a real arm: pass --port /dev/ttyUSB0 (or similar)")
    for item in items:
        # the marker, not the keyword: a test under tests/hardware/ has "hardware" among its
        # keywords (the folder name) without needing an arm
        if item.get_closest_marker("hardware") is not None:
            item.add_marker(skip)


# The thesis arm with its XL430 calibration, in simulated time: what most folders' tests drive
# (a folder's conftest overrides what it needs otherwise).

@pytest.fixture
def thesis():
    return load_arm(THESIS_ARM)


@pytest.fixture
def calibration(thesis):
    return load_calibration(THESIS_XL430, thesis)


@pytest.fixture
def clock():
    return ManualClock(1000.0)


@pytest.fixture
def hardware_port(request: pytest.FixtureRequest) -> str:
    port = request.config.getoption("--port")
    if not port:
        pytest.skip("needs --port")
    return port
