"""Full-orientation goals: the rotation conventions, the generated system against its
reference, every solver, the spherical wrist's closed form, arms with fewer than six joints,
priorities and weights."""

from __future__ import annotations

import math
import random
from pathlib import Path

import numpy as np
import pytest

from servokin.errors import InvalidTargetError, KinematicsError, UnreachableError, UsageError
from servokin.kinematics import load_arm, solve
from servokin.kinematics.goals.frame import FrameProblem, make_frame_goal, rotation_angle
from servokin.kinematics.methods.ccd import frame_sweep
from servokin.kinematics.rotations import (angle_between_rotations, check_orientation,
                                           matrix_from_quaternion, orientation_from_rpy_deg,
                                           quaternion_from_matrix, rotation_vector, rpy_deg,
                                           slerp)

DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="module")
def offset():
    return load_arm(DATA / "six_offset.urdf")


@pytest.fixture(scope="module")
def so101():
    return load_arm("calibration/so101-arm.toml")


def _axis_angle(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def _random_rotation(rng):
    return matrix_from_quaternion([rng.gauss(0, 1) for _ in range(4)])


def _reachable(arm, rng, tip=None):
    chain = arm.chain(tip)
    q = [rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)]
    frame = chain.frame_code.tip_frame(q)
    return frame[:3], frame[3:]


# -- conventions ------------------------------------------------------------------------------

def test_a_quaternion_turns_about_its_axis_scalar_first():
    # (cos θ/2, sin θ/2 k): θ = 90° about z takes x to y
    half = math.sqrt(0.5)
    r = np.reshape(matrix_from_quaternion((half, 0.0, 0.0, half)), (3, 3))
    np.testing.assert_allclose(r @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    rng = random.Random(1)
    for _ in range(50):
        axis = [rng.gauss(0, 1) for _ in range(3)]
        angle = rng.uniform(-math.pi, math.pi)
        k = np.asarray(axis) / np.linalg.norm(axis)
        q = (math.cos(angle / 2), *(math.sin(angle / 2) * k))
        np.testing.assert_allclose(np.reshape(matrix_from_quaternion(q), (3, 3)),
                                   _axis_angle(axis, angle), atol=1e-12)
        back = quaternion_from_matrix(matrix_from_quaternion(q))
        assert back[0] >= 0.0
        np.testing.assert_allclose(np.abs(back), np.abs(q), atol=1e-12)


def test_rpy_is_the_urdf_fixed_axis_convention():
    rng = random.Random(2)
    for _ in range(50):
        r, p, y = (rng.uniform(-180, 180), rng.uniform(-89, 89), rng.uniform(-180, 180))
        expected = (_axis_angle((0, 0, 1), math.radians(y)) @ _axis_angle((0, 1, 0), math.radians(p))
                    @ _axis_angle((1, 0, 0), math.radians(r)))
        got = orientation_from_rpy_deg(r, p, y)
        np.testing.assert_allclose(np.reshape(got, (3, 3)), expected, atol=1e-12)
        np.testing.assert_allclose(rpy_deg(got), (r, p, y), atol=1e-9)


def test_rotation_vector_angle_and_slerp():
    rng = random.Random(3)
    for _ in range(50):
        a, b = _random_rotation(rng), _random_rotation(rng)
        turn = np.reshape(a, (3, 3)) @ np.reshape(b, (3, 3)).T
        expected = math.acos(max(-1, min(1, (np.trace(turn) - 1) / 2)))
        assert angle_between_rotations(a, b) == pytest.approx(expected, abs=1e-7)
        assert rotation_angle(a, b) == pytest.approx(expected, abs=1e-7)
        omega = rotation_vector(tuple(turn.ravel()))
        np.testing.assert_allclose(_axis_angle(omega, np.linalg.norm(omega)), turn, atol=1e-9)
        qa, qb = quaternion_from_matrix(a), quaternion_from_matrix(b)
        middle = matrix_from_quaternion(slerp(qa, qb, 0.5))
        assert angle_between_rotations(middle, a) == pytest.approx(expected / 2, abs=1e-7)
        assert angle_between_rotations(middle, b) == pytest.approx(expected / 2, abs=1e-7)
    # near a half turn the axis still comes out
    half = tuple(_axis_angle((1, 2, 2), math.pi - 1e-6).ravel())
    assert np.linalg.norm(rotation_vector(half)) == pytest.approx(math.pi - 1e-6, abs=1e-9)


@pytest.mark.parametrize("value, words", [
    ((0, 0, 0, 0), "must not be zero"),
    ((1, 0, 0), "quaternion of 4 numbers"),
    ((1, float("nan"), 0, 0), "not finite"),
    ([[1, 0, 0], [0, 1, 0], [0, 0, 2]], "not a rotation matrix"),
    ([[1, 0, 0], [0, 1, 0]], "3 rows of 3"),
    ("abcd", "must be numbers"),
    ([[1, 0, 0], [0, 0, 1], [0, 1, 0]], "not a rotation matrix"),      # det -1
])
def test_bad_orientations_are_refused_naming_the_value(value, words):
    with pytest.raises(InvalidTargetError, match=words):
        check_orientation(value)


def test_a_matrix_a_quaternion_and_an_array_give_the_same_goal(offset):
    rng = random.Random(4)
    target, rotation = _reachable(offset, rng)
    rows = [rotation[0:3], rotation[3:6], rotation[6:9]]
    by_rows = solve(offset, target, orientation=rows)
    by_array = solve(offset, target, orientation=np.array(rows))
    by_quaternion = solve(offset, target,
                          orientation=[2.0 * v for v in quaternion_from_matrix(rotation)])
    assert by_rows.converged and by_rows.angles_rad == by_array.angles_rad
    assert by_quaternion.converged
    np.testing.assert_allclose(by_rows.angles_rad, by_quaternion.angles_rad, atol=1e-9)


# -- the generated system against its reference ------------------------------------------------

@pytest.mark.parametrize("path, tip", [(DATA / "six_offset.urdf", None),
                                       (DATA / "seven.urdf", None),
                                       ("calibration/so101-arm.toml", None)])
def test_the_generated_frame_system_is_the_reference(path, tip):
    arm = load_arm(path)
    chain = arm.chain(tip)
    rng = random.Random(5)
    for _ in range(20):
        target, _ = _reachable(arm, rng, tip)
        goal = make_frame_goal(target, _random_rotation(rng), tol=1e-4)
        problem = FrameProblem(chain, goal, rng.choice((0.3, 1.0, 3.0)))
        q = [rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)]
        fast = chain.frame_code.frame_system(q, *problem._args)
        if fast is None:
            continue                              # near a half turn: the reference's
        tip_, rotation, distance, angle, e, rows = problem.evaluate(q)
        np.testing.assert_allclose(fast[0], tip_, atol=1e-12)
        np.testing.assert_allclose(fast[1], rotation, atol=1e-12)
        assert fast[2] == pytest.approx(distance, abs=1e-12)
        assert fast[3] == pytest.approx(angle, abs=1e-9)
        assert fast[4] == pytest.approx(float(e @ e), rel=1e-9)
        np.testing.assert_allclose(fast[5], rows.T @ rows, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(fast[6], rows.T @ e, rtol=1e-9, atol=1e-12)
        gradient = chain.frame_code.frame_gradient(q, *problem._args)
        np.testing.assert_allclose(gradient[5], fast[6], atol=1e-15)


def test_the_ccd_frame_sweep_lowers_its_cost_and_keeps_the_limits(offset):
    chain = offset.chain()
    rng = random.Random(6)
    for _ in range(20):
        target, rotation = _reachable(offset, rng)
        problem = FrameProblem(chain, make_frame_goal(target, rotation, tol=1e-4), 0.3)
        q = [rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)]
        tip, axes, frame = chain.frame_code.tip_axes_and_frame(q)
        swept, carried_tip, carried = frame_sweep(problem, q, tip, axes, frame,
                                                  0.5 * problem.weight ** 2, 1.0)
        again = chain.frame_code.tip_frame(swept)
        # what the sweep carried along is the forward kinematics of where it ended
        np.testing.assert_allclose(carried_tip, again[:3], atol=1e-9)
        np.testing.assert_allclose(carried, again[3:], atol=1e-9)
        assert problem.cost(again[:3], again[3:]) <= problem.cost(tip, frame) + 1e-12
        assert all(lo <= v <= hi for v, lo, hi in zip(swept, chain.lower, chain.upper))


# -- solving ----------------------------------------------------------------------------------

@pytest.mark.parametrize("solver", ["auto", "dls", "pinv", "jacobian", "transpose", "ccd"])
def test_every_solver_meets_reachable_6d_goals(offset, solver):
    rng = random.Random(7)
    chain = offset.chain()
    for _ in range(4):
        target, rotation = _reachable(offset, rng)
        result = solve(offset, target, orientation=rotation, solver=solver, tol=1e-4)
        assert result.converged, result.message
        frame = chain.frame_code.tip_frame(result.angles_rad)
        assert math.dist(frame[:3], target) <= 1e-4
        assert math.degrees(angle_between_rotations(frame[3:], rotation)) <= 0.1
        assert result.orientation_error_deg <= 0.1 and result.met == ("position", "orientation")


def test_analytic_needs_a_spherical_wrist(offset):
    target, rotation = _reachable(offset, random.Random(8))
    with pytest.raises(KinematicsError, match="spherical wrist"):
        solve(offset, target, orientation=rotation, solver="analytic")


def test_an_orientation_does_not_go_with_an_approach(so101):
    with pytest.raises(InvalidTargetError, match="not both"):
        solve(so101, (0.25, 0, 0.1), orientation=(1, 0, 0, 0), pitch_deg=-90)
    with pytest.raises(UsageError, match="priority"):
        solve(so101, (0.25, 0, 0.1), orientation=(1, 0, 0, 0), priority="both")
    with pytest.raises(UsageError, match="orientation too"):
        solve(so101, (0.25, 0, 0.1), weights=(1, 1))


def test_limits_hold_for_orientation_goals(offset):
    chain = offset.chain()
    narrow = [(lo / 2, hi / 2) for lo, hi in offset.limits_rad]
    rng = random.Random(9)
    for _ in range(4):
        q = [rng.uniform(lo, hi) for lo, hi in narrow]
        frame = chain.frame_code.tip_frame(q)
        result = solve(offset, frame[:3], orientation=frame[3:], limits=narrow, tol=1e-4)
        assert result.converged
        assert all(lo <= v <= hi for v, (lo, hi) in zip(result.angles_rad, narrow))


def test_five_joints_meet_their_own_orientations_and_refuse_others_naming_the_nearest(so101):
    rng = random.Random(10)
    target, rotation = _reachable(so101, rng)
    met = solve(so101, target, orientation=rotation)
    assert met.converged and met.met == ("position", "orientation")
    # the tool pointing sideways, across the vertical plane through the base and the target:
    # the arm points its tool only within that plane
    side = (-math.sin(math.atan2(target[1], target[0])), math.cos(math.atan2(target[1],
                                                                              target[0])), 0.0)
    up = (0.0, 0.0, 1.0)
    across = np.cross(side, up)
    sideways = tuple(np.column_stack((up, across, side)).ravel())
    with pytest.raises(UnreachableError) as caught:
        solve(so101, target, orientation=sideways)
    error = caught.value
    assert "cannot be taken at" in str(error) and "5 joints" in str(error)
    assert math.dist(error.nearest, target) <= so101.tolerance
    assert error.orientation_error_deg > 0.1
    best = solve(so101, target, orientation=sideways, best_effort=True)
    assert not best.converged and best.met == ("position",) and best.priority == "position"
    assert best.orientation_error_deg == pytest.approx(error.orientation_error_deg, abs=1e-6)
    # every named solver gives the same verdict
    for solver in ("dls", "pinv", "ccd"):
        with pytest.raises(UnreachableError):
            solve(so101, target, orientation=sideways, solver=solver)


def test_orientation_first_meets_the_orientation_and_comes_as_near_the_position(so101):
    rng = random.Random(11)
    target, rotation = _reachable(so101, rng)
    away = (target[0] + 0.03, target[1] - 0.02, target[2])
    best = solve(so101, away, orientation=rotation, priority="orientation", best_effort=True)
    assert best.priority == "orientation"
    assert best.orientation_error_deg <= 0.1 and best.met in (("orientation",),
                                                               ("position", "orientation"))
    assert best.error <= math.dist(target, away) + 1e-9
    with pytest.raises(UnreachableError, match="cannot be reached with orientation"):
        solve(so101, (target[0], target[1], target[2] + 0.3), orientation=rotation,
              priority="orientation")


def test_weights_trade_the_two_parts_and_are_never_refused(so101):
    target, rotation = _reachable(so101, random.Random(12))
    level = quaternion_from_matrix(orientation_from_rpy_deg(0.0, 0.0, 90.0 + math.degrees(
        math.atan2(target[1], target[0]))))
    heavy_position = solve(so101, target, orientation=level, weights=(1000.0, 0.01))
    heavy_turn = solve(so101, target, orientation=level, weights=(0.01, 1000.0))
    assert heavy_position.priority == heavy_turn.priority == "weighted"
    assert heavy_position.error < heavy_turn.error
    assert heavy_turn.orientation_error_deg < heavy_position.orientation_error_deg
