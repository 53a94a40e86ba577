"""Arms shared by the kinematics tests (loaded once per session: they are immutable)."""

from __future__ import annotations

import math
import random

import pytest

from servokin.kinematics import load_arm


@pytest.fixture(scope="session")
def thesis():
    return load_arm("calibration/thesis-arm.toml")


@pytest.fixture(scope="session")
def so100():
    return load_arm("calibration/so100-arm.toml")


@pytest.fixture(scope="session")
def upper_body():
    return load_arm("calibration/upper-body.toml")


def random_pose(chain, rng: random.Random) -> list[float]:
    return [rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)]


def study_tip(alpha: float, beta: float, gamma: float) -> tuple[float, float, float]:
    """The study's closed forms for the left arm's hand."""
    x = 1.2 + (1.5 + 1.5 * math.cos(gamma)) * math.sin(beta)
    y = (6.4 - (1.5 + 1.5 * math.cos(gamma)) * math.cos(beta) * math.sin(alpha)
         - 1.5 * math.sin(gamma) * math.cos(alpha))
    z = (1.5 * math.cos(alpha) * math.cos(beta) - 1.5 * math.sin(gamma) * math.sin(alpha)
         + 1.5 * math.cos(gamma) * math.cos(alpha) * math.cos(beta))
    return x, y, z
