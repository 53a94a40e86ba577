"""Shared test options.

``--port URL`` points the hardware-safe subset (tests marked ``hardware``) at a real bus; without
it those tests are skipped and everything runs against the simulator.
"""

from __future__ import annotations

import os

import pytest

from helpers import THESIS_ARM, THESIS_XL430, make_controller, make_sim, run_cli as _run_cli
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
        # the marker, not the keyword: a keyword can also come from a folder's or a test's name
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
def controller(thesis, calibration):
    """A controller on the thesis arm's simulated servos (mock bus), starting at the arm's rest
    pose, in simulated time of its own (sleeping advances it)."""
    clock = ManualClock(100.0)
    ctl = make_controller(thesis, calibration, make_sim(calibration, clock, thesis.rest_deg),
                          clock, speed_deg_s=90.0)
    yield ctl
    ctl.close()


@pytest.fixture
def run_cli(capsys):
    """Run ``servokin ARGS`` in-process; returns (exit code, stdout, stderr)."""
    return lambda *argv: _run_cli(capsys, argv)


@pytest.fixture
def hardware_port(request: pytest.FixtureRequest) -> str:
    port = request.config.getoption("--port")
    if not port:
        pytest.skip("needs --port")
    return port
