"""solve(..., limits=...) keeps every method inside the narrower limits, and says unreachable
what only the arm file's wider limits could reach."""

from __future__ import annotations

import math
import random

import pytest

from servokin.errors import KinematicsError, UnreachableError
from servokin.kinematics import load_arm, solve
from servokin.kinematics.solve import SOLVERS

NARROW_DEG = ((-40.0, 40.0), (-60.0, 30.0), (10.0, 120.0))


@pytest.fixture(scope="module")
def arm():
    return load_arm("calibration/thesis-arm.toml")


def _limits_rad():
    return tuple((math.radians(lo), math.radians(hi)) for lo, hi in NARROW_DEG)


@pytest.mark.parametrize("solver", [s for s in SOLVERS])
def test_every_solver_stays_inside_the_limits_it_is_given(arm, solver):
    rng = random.Random(7)
    limits = _limits_rad()
    for _ in range(8):
        pose = [rng.uniform(lo, hi) for lo, hi in limits]
        target = arm.fk(pose).tip
        result = solve(arm, target, solver=solver, limits=limits)
        for value, (lo, hi) in zip(result.angles_rad, limits):
            assert lo - 1e-9 <= value <= hi + 1e-9
        if result.converged:
            assert math.dist(arm.fk(result.angles_rad).tip, target) <= arm.tolerance


def test_a_target_only_the_wider_limits_reach_is_unreachable(arm):
    wide_pose = [math.radians(80.0), 0.0, math.radians(20.0)]   # shoulder_ud past 40°
    target = arm.fk(wide_pose).tip
    assert solve(arm, target).converged
    with pytest.raises(UnreachableError) as caught:
        solve(arm, target, limits=_limits_rad())
    nearest = caught.value.nearest
    # the nearest point is reachable within the narrow limits
    assert solve(arm, nearest, limits=_limits_rad()).converged


def test_limits_are_intersected_and_checked(arm):
    same = arm.with_limits(arm.limits_rad)
    assert same is arm
    narrowed = arm.with_limits([(-10.0, 10.0), None, None])      # wider than the arm's
    assert narrowed.limits_rad == arm.limits_rad
    assert arm.with_limits(_limits_rad()) is arm.with_limits(_limits_rad())   # reused
    with pytest.raises(KinematicsError, match="do not overlap"):
        arm.with_limits([(3.0, 3.1), None, None])
    with pytest.raises(KinematicsError, match="3 joints"):
        arm.with_limits([(0.0, 1.0)])
    with pytest.raises(KinematicsError, match="finite"):
        arm.with_limits([(float("nan"), 1.0), None, None])
