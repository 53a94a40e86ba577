"""A thesis arm on the mock bus, running in simulated time (moves take no wall time)."""

from __future__ import annotations

import pytest

from helpers import make_controller, make_sim
from servokin.calibration import load_calibration


@pytest.fixture(params=["calibration/thesis-arm-xl430.toml", "calibration/thesis-arm-sts3215.toml"],
                ids=["xl430", "sts3215"])
def calibration(request, thesis):
    return load_calibration(request.param, thesis)


@pytest.fixture
def sim(calibration, clock):
    """The simulated servos, every joint at 0 degrees."""
    return make_sim(calibration, clock)


@pytest.fixture
def controller(thesis, calibration, sim, clock):
    ctl = make_controller(thesis, calibration, sim, clock)
    yield ctl
    ctl.close()
