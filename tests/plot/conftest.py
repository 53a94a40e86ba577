"""The live plot's tests run Qt on its offscreen platform: no display is needed.

``stream`` is a known run of samples (what the controller's observers receive): each joint
follows its own sine wave at its own level, so every curve has a place of its own on the plot,
and the present position lags the goal by ``LAG_S``.
"""

from __future__ import annotations

import math
import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")   # before anything imports Qt

import pytest  # noqa: E402

from servokin.controller import Sample  # noqa: E402
from servokin.kinematics import load_arm  # noqa: E402

ARM_FILE = "calibration/thesis-arm.toml"
RATE_HZ = 100.0
DURATION_S = 4.0
LAG_S = 0.5                            # a quarter period: goal and present curves apart
LEVELS_DEG = (-40.0, 20.0, 100.0)      # each joint's mean angle: far apart on the plot
SWING_DEG = (10.0, 10.0, 10.0)


def goal_at(t: float, joints: int = 3) -> tuple[float, ...]:
    return tuple(LEVELS_DEG[k] + SWING_DEG[k] * math.sin(2 * math.pi * 0.5 * t + k)
                 for k in range(joints))


def make_stream(arm, *, duration_s: float = DURATION_S, rate_hz: float = RATE_HZ,
                t0: float = 500.0, with_target: bool = True) -> list[Sample]:
    samples = []
    for i in range(int(duration_s * rate_hz)):
        t = i / rate_hz
        goal = goal_at(t)
        present = goal_at(t - LAG_S)
        tip = tuple(arm.fk([math.radians(a) for a in present]).tip)
        target = tuple(arm.fk([math.radians(a) for a in goal]).tip) if with_target else None
        samples.append(Sample(time_s=t0 + t, goal_deg=goal, present_deg=present,
                              target=target, tip=tip))
    return samples


@pytest.fixture(scope="session")
def arm():
    return load_arm(ARM_FILE)


@pytest.fixture(scope="session")
def stream(arm):
    return make_stream(arm)
