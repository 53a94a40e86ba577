"""The thesis arm on the mock bus in simulated time, and a helper to run the CLI."""

from __future__ import annotations

import pytest

from helpers import make_controller, make_sim, run_cli as _run_cli
from servokin.sim.servo import ManualClock


@pytest.fixture
def controller(thesis, calibration):
    clock = ManualClock(100.0)
    ctl = make_controller(thesis, calibration, make_sim(calibration, clock, thesis.rest_deg),
                          clock)
    yield ctl
    ctl.close()


@pytest.fixture
def run_cli(capsys):
    """Run ``servokin ARGS``; returns (exit code, stdout, stderr)."""
    return lambda *argv: _run_cli(capsys, argv)
