"""Pose goals: a position plus a tool-axis direction (and a roll), for every solver."""

from __future__ import annotations

import math
import random

import pytest

from servokin.errors import ConfigError, InvalidTargetError, KinematicsError, UnreachableError
from servokin.kinematics import load_arm, parse_arm, solve
from servokin.kinematics.pose import angle_between, approach_from_pitch, roll_joint, tool_axis

SO101 = "calibration/so101-arm.toml"
TOL_M = 1e-4
APPROACH_TOL_DEG = 0.5


@pytest.fixture(scope="module")
def so101():
    return load_arm(SO101)


def _random_goals(arm, count, seed, spread=None):
    """(pose, tip, tool axis) of random poses within the limits (near the rest pose when
    ``spread`` radians is given)."""
    chain = arm.chain()
    rng = random.Random(seed)
    out = []
    for _ in range(count):
        if spread is None:
            q = [rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)]
        else:
            q = [min(max(r + rng.uniform(-spread, spread), lo), hi)
                 for r, lo, hi in zip(chain.rest, chain.lower, chain.upper)]
        out.append((q, chain.tip_position(q), tool_axis(chain, q)))
    return out


def _check(arm, result, target, direction):
    chain = arm.chain(result.tip_name)
    q = result.angles_rad
    assert all(lo <= v <= hi for v, lo, hi in zip(q, chain.lower, chain.upper))
    # independent of what the solver says: the pose's own forward kinematics
    assert math.dist(chain.tip_position(q), target) <= TOL_M
    assert math.degrees(angle_between(tool_axis(chain, q), direction)) <= APPROACH_TOL_DEG
    assert result.approach_error_deg <= APPROACH_TOL_DEG


def test_the_so101_tip_points_along_its_z_axis_and_wrist_roll_turns_it(so101):
    chain = so101.chain()
    # at zero the gripper points forward (+x of the base), and wrist_roll turns about that
    assert angle_between(tool_axis(chain, chain.rest), (1.0, 0.0, 0.0)) < 1e-4
    assert chain.joint_names[roll_joint(chain)] == "wrist_roll"


@pytest.mark.parametrize("solver", ["auto", "analytic", "dls", "pinv", "jacobian", "ccd",
                                    "transpose"])
def test_random_reachable_approach_goals_are_met(so101, solver):
    for q, target, direction in _random_goals(so101, 12, seed=7):
        result = solve(so101, target, approach=direction, solver=solver, tol=TOL_M)
        assert result.converged, (q, result.message)
        _check(so101, result, target, direction)


def test_jacobian_takes_half_steps_on_a_pose_goal_and_the_studys_tenth_on_a_position(so101):
    q, target, direction = _random_goals(so101, 1, seed=11)[0]
    pose = {g: solve(so101, target, approach=direction, solver="jacobian", tol=TOL_M, gain=g)
            for g in (None, 0.5, 0.1)}
    assert all(r.converged for r in pose.values())
    assert pose[None].angles_rad == pose[0.5].angles_rad
    assert pose[None].iterations == pose[0.5].iterations
    # the study's step is still there when asked for, and takes n ≈ ln(e0/tol)/-ln(1-g)
    # steps: about 4.6 times as many at 0.1 as at 0.5 on a goal met by the first search
    assert pose[0.1].iterations > 2 * pose[0.5].iterations
    position = {g: solve(so101, target, solver="jacobian", tol=TOL_M, gain=g)
                for g in (None, 0.1)}
    assert position[None].iterations == position[0.1].iterations
    assert position[None].angles_rad == position[0.1].angles_rad


def test_ccd_meets_goals_near_the_start(so101):
    for q, target, direction in _random_goals(so101, 6, seed=3, spread=0.4):
        result = solve(so101, target, approach=direction, solver="ccd", tol=TOL_M)
        assert result.converged, (q, result.message)
        _check(so101, result, target, direction)


def test_transpose_gets_closer_and_says_the_goal_is_reachable(so101):
    # Whether or not it gets there, transpose must only ever improve and tell the truth.
    chain = so101.chain()
    for q, target, direction in _random_goals(so101, 3, seed=3, spread=0.4):
        result = solve(so101, target, approach=direction, solver="transpose", tol=TOL_M)
        start_error = math.dist(chain.tip_position(chain.rest), target)
        assert result.error < start_error
        assert all(lo <= v <= hi for v, lo, hi in zip(result.angles_rad, chain.lower,
                                                       chain.upper))
        assert result.converged or "reachable (auto meets it)" in result.message


def test_auto_uses_the_closed_form_for_a_pitch_goal(so101):
    result = solve(so101, (0.25, 0.0, 0.05), pitch_deg=-90)
    assert result.converged and result.solver == "analytic"
    down = tool_axis(so101.chain(), result.angles_rad)
    assert math.degrees(angle_between(down, (0.0, 0.0, -1.0))) <= APPROACH_TOL_DEG


def test_pitch_points_in_the_vertical_plane_through_the_target(so101):
    chain = so101.chain()
    direction = approach_from_pitch(chain, (0.2, 0.1, 0.1), math.radians(-30))
    root = chain.root_position()
    heading = math.atan2(0.1 - root[1], 0.2 - root[0])
    assert direction[2] == pytest.approx(-0.5)
    assert math.atan2(direction[1], direction[0]) == pytest.approx(heading)


def test_a_roll_goal_holds_the_roll_joint_there(so101):
    chain = so101.chain()
    q = [0.3, 0.2, 0.4, -0.3, 0.7]
    target, direction = chain.tip_position(q), tool_axis(chain, q)
    for solver in ("auto", "dls"):
        result = solve(so101, target, approach=direction, roll_deg=math.degrees(0.7),
                       solver=solver, tol=TOL_M)
        assert result.converged
        assert result.angles_rad[4] == pytest.approx(0.7, abs=1e-12)
        assert result.roll_deg == pytest.approx(math.degrees(0.7))
        _check(so101, result, target, direction)


def test_an_approach_the_arm_cannot_take_there_is_refused_with_the_nearest_found(so101):
    # level along +x, but 5 cm to the side: the plane of the arm cannot hold both
    with pytest.raises(UnreachableError) as caught:
        solve(so101, (0.25, 0.05, 0.1), approach=(1, 0, 0))
    error = caught.value
    assert "cannot be taken" in str(error)
    assert len(error.nearest_approach) == 3 and error.nearest is not None
    best = solve(so101, (0.25, 0.05, 0.1), approach=(1, 0, 0), best_effort=True)
    assert not best.converged and best.approach_error_deg > APPROACH_TOL_DEG


def test_a_position_out_of_reach_is_refused_as_without_a_pose_goal(so101):
    with pytest.raises(UnreachableError) as caught:
        solve(so101, (2.0, 0.0, 0.0), pitch_deg=0)
    assert "out of reach" in str(caught.value)


def test_bad_pose_goals_are_refused(so101):
    with pytest.raises(InvalidTargetError):
        solve(so101, (0.25, 0, 0.1), approach=(0, 0, 0))
    with pytest.raises(InvalidTargetError):
        solve(so101, (0.25, 0, 0.1), approach=(1, 0, 0), pitch_deg=10)
    with pytest.raises(InvalidTargetError, match="wrist_roll"):
        solve(so101, (0.25, 0, 0.1), pitch_deg=0, roll_deg=400)
    with pytest.raises(InvalidTargetError):
        solve(so101, (0.25, 0, 0.1), pitch_deg=float("nan"))


def test_a_tip_without_a_tool_axis_takes_no_pose_goal():
    arm = load_arm("calibration/thesis-arm.toml")
    with pytest.raises(KinematicsError, match="no tool axis"):
        solve(arm, (2.0, 5.5, 2.0), pitch_deg=0)


ARM = """
name = "planar"
units = "m"
tolerance = 0.0001
[[joints]]
name = "yaw"
axis = [0, 0, 1]
limits_deg = [-170, 170]
[[joints]]
name = "pitch"
parent = "yaw"
axis = [0, 1, 0]
origin = [0, 0, 1]
limits_deg = [-170, 170]
[[tips]]
name = "hand"
parent = "pitch"
origin = [1, 0, 0]
"""


def test_a_toml_tip_takes_a_tool_axis_scaled_to_unit_length():
    arm = load_arm_text(ARM + "tool_axis = [2, 0, 0]\n")
    chain = arm.chain()
    assert chain.tool_axis == (1.0, 0.0, 0.0)
    result = solve(arm, (0.0, 1.0, 1.0), approach=(0, 1, 0))
    assert result.converged and result.approach_error_deg < APPROACH_TOL_DEG
    with pytest.raises(ConfigError, match="tool_axis"):
        load_arm_text(ARM + "tool_axis = [0, 0, 0]\n")


def load_arm_text(text):
    import tomllib

    from servokin.kinematics import Arm

    return Arm(parse_arm(tomllib.loads(text), "planar.toml"))


def test_a_pitch_the_arm_cannot_take_there_names_the_nearest_one_it_can(so101):
    target = (0.25, 0.0, 0.15)
    with pytest.raises(UnreachableError) as caught:
        solve(so101, target, pitch_deg=-90)
    error = caught.value
    chain = so101.chain()
    # the nearest has the tip at the target and a tool axis in the vertical plane through it
    assert math.dist(error.nearest, target) <= so101.tolerance
    axis = error.nearest_approach
    assert abs(axis[1]) < 1e-6
    assert math.degrees(angle_between(axis, (0, 0, -1))) == pytest.approx(
        error.approach_error_deg, abs=1e-9)
    nearest_pitch = math.degrees(math.asin(axis[2]))
    # it can be taken, within the 0.5° tolerance nearer the goal too, and beyond that not
    assert solve(so101, target, pitch_deg=nearest_pitch, approach_tol_deg=0.01).converged
    assert solve(so101, target, pitch_deg=nearest_pitch - 0.45).converged
    # Beyond it the plane's directions cannot be taken, but one a little out of the plane may
    # come within the tolerance of the goal (CCD finds some): auto's verdict is then every
    # solver's (it never refuses a goal another meets), and far beyond it all refuse.
    for pitch in (nearest_pitch - 0.55, nearest_pitch - 1.0):
        verdicts = {}
        for solver in ("auto", "dls", "pinv", "jacobian", "ccd", "transpose"):
            try:
                verdicts[solver] = solve(so101, target, pitch_deg=pitch,
                                         solver=solver).converged
            except UnreachableError:
                verdicts[solver] = None
        assert verdicts["auto"] == any(verdicts.values()), verdicts
        assert (None in verdicts.values()) == (verdicts["auto"] is None), verdicts
    with pytest.raises(UnreachableError):
        solve(so101, target, pitch_deg=-90.0 + 1e-3)
    # best effort comes back with that pose
    best = solve(so101, target, pitch_deg=-90, best_effort=True)
    assert not best.converged
    assert best.approach_error_deg == pytest.approx(error.approach_error_deg, abs=1e-9)
    assert math.dist(chain.tip_position(best.angles_rad), target) <= so101.tolerance


def test_the_closed_form_meets_random_pitch_goals_by_its_own_forward_kinematics(so101):
    chain = so101.chain()
    rng = random.Random(11)
    met = 0
    while met < 60:
        q = [rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)]
        q[4] = 0.0
        target, axis = chain.tip_position(q), tool_axis(chain, q)
        pitch = math.degrees(math.asin(max(-1.0, min(1.0, axis[2]))))
        if angle_between(axis, approach_from_pitch(chain, target, math.radians(pitch))) > 1e-3:
            continue                       # not a pitch goal: the arm points back over itself
        start = [rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)]
        result = solve(so101, target, pitch_deg=pitch, solver="analytic", tol=TOL_M,
                       start_rad=start)
        assert result.converged and result.iterations == 1, result.message
        _check(so101, result, target, approach_from_pitch(chain, target, math.radians(pitch)))
        met += 1


def test_the_closed_form_and_its_nearest_keep_narrower_limits(so101):
    # wrist_flex held to ±60° (a calibrated range narrower than the arm's ±95°): straight down
    # at (0.22, 0, 0.05) needs about 79°, so it is refused, and the nearest stays inside
    narrow = [(-math.pi, math.pi)] * len(so101.joint_names)
    index = so101.joint_names.index("wrist_flex")
    narrow[index] = (math.radians(-60), math.radians(60))
    assert solve(so101, (0.22, 0.0, 0.05), pitch_deg=-90).converged
    with pytest.raises(UnreachableError) as caught:
        solve(so101, (0.22, 0.0, 0.05), pitch_deg=-90, limits=narrow)
    assert "cannot be taken" in str(caught.value)
    best = solve(so101, (0.22, 0.0, 0.05), pitch_deg=-90, limits=narrow, best_effort=True)
    chain = so101.chain()
    assert abs(best.angles_rad[chain.joint_names.index("wrist_flex")]) <= math.radians(60) + 1e-12
    assert math.dist(chain.tip_position(best.angles_rad), (0.22, 0.0, 0.05)) <= so101.tolerance
    assert best.approach_error_deg == pytest.approx(caught.value.approach_error_deg, abs=1e-9)


def test_straight_down_where_the_start_roll_has_no_pose_takes_the_nearest_roll_that_has(so101):
    # At (0.29, 0, 0.05) straight down, wrist_flex would pass its 95° limit with wrist_roll at
    # the start's 0. The tip sits 7.9 mm off the roll axis, so with the tool axis vertical the
    # roll moves the wrist in the plane of the arm (the base yaw following), and some rolls fit.
    target, down = (0.29, 0.0, 0.05), (0.0, 0.0, -1.0)
    result = solve(so101, target, approach=down, tol=TOL_M)
    assert result.converged and result.solver == "analytic" and result.iterations == 1
    _check(so101, result, target, down)
    roll = result.angles_rad[4]
    assert abs(math.degrees(roll)) > 30.0
    chain = so101.chain()
    wrist = chain.joint_names.index("wrist_flex")
    assert result.angles_rad[wrist] == pytest.approx(chain.upper[wrist], abs=1e-6)
    # no roll nearer the start has a pose there (each one asked as a roll goal, any solver)
    for fraction in (0.95, 0.9, 0.5, 0.0):
        with pytest.raises(UnreachableError):
            solve(so101, target, approach=down, roll_deg=math.degrees(fraction * roll),
                  tol=TOL_M, approach_tol_deg=0.01)


def test_straight_down_from_a_start_roll_that_fits_keeps_it(so101):
    chain = so101.chain()
    start = [0.0, 0.0, 0.0, 0.0, math.radians(40.0)]
    result = solve(so101, (0.24, 0.03, 0.06), approach=(0, 0, -1), start_rad=start, tol=TOL_M)
    assert result.converged and result.solver == "analytic"
    assert result.angles_rad[4] == pytest.approx(start[4], abs=1e-12)
    _check(so101, result, (0.24, 0.03, 0.06), (0.0, 0.0, -1.0))
    assert chain.joint_names[4] == "wrist_roll"


def test_the_closed_form_refuses_a_roll_alone_in_a_sentence(so101):
    # it takes goals with a direction; a roll alone once ended in a TypeError
    with pytest.raises(KinematicsError, match="a roll alone"):
        solve(so101, (0.2371, 0.3029, 0.2511), roll_deg=10.0, solver="analytic")
    assert solve(so101, (0.2371, 0.3029, 0.2511), roll_deg=10.0).converged
