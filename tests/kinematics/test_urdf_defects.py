"""Defects found against published URDFs, each reproduced on a file written here: narrower
limits on an arm with mimic joints, the specification's defaults (a joint without an axis, a
joint whose range is empty), solvers whose verdicts on a goal differed, and a best effort
worse than a pose the search had reached."""

from __future__ import annotations

import math

import numpy as np
import pytest

from servokin.errors import KinematicsError, UnreachableError
from servokin.kinematics import Arm, load_arm, solve
from servokin.kinematics.pose import tool_axis
from servokin.kinematics.urdf import parse_urdf

from .test_urdf import MIMIC, reference_link_frames

SOLVERS = ("auto", "dls", "pinv", "jacobian", "ccd", "transpose")


def test_narrower_limits_on_an_arm_with_mimic_joints():
    arm = Arm(parse_urdf(MIMIC, "mimic.urdf"))
    narrow = [(lo / 2, hi / 2) if lo < 0 < hi else (lo, hi) for lo, hi in arm.limits_rad]
    narrowed = arm.with_limits(narrow)                 # a bare KeyError before
    assert narrowed.limits_rad == tuple(narrow)
    q = [0.2, 0.3, -0.4, 0.01, 0.1]
    assert narrowed.fk(q).tips == arm.fk(q).tips       # the mimic finger still follows
    target = arm.fk([0.3, 0.4, 0.2, 0.0, 0.0]).tips["palm"]
    result = solve(arm, target, tip="palm", limits=narrow)
    assert result.converged
    assert all(lo <= v <= hi for v, (lo, hi) in zip(result.angles_rad, narrow))


_NO_AXIS = """<robot name="no_axis">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1" rpy="0 0.3 0"/>AXIS
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0 0.1 0"/>
    <limit lower="0" upper="0.1" effort="1" velocity="1"/></joint>
</robot>"""


def test_a_moving_joint_without_an_axis_turns_or_slides_along_x():
    arm = Arm(parse_urdf(_NO_AXIS.replace("AXIS", ""), "no_axis.urdf"))
    assert [j.axis for j in arm.joints] == [(1.0, 0.0, 0.0), (1.0, 0.0, 0.0)]
    explicit = _NO_AXIS.replace("AXIS", '<axis xyz="1 0 0"/>').replace(
        '<origin xyz="0 0.1 0"/>', '<origin xyz="0 0.1 0"/><axis xyz="1 0 0"/>')
    for q in ([0.5, 0.05], [-0.7, 0.02]):
        frames = reference_link_frames(explicit, {"j1": q[0], "j2": q[1]})
        np.testing.assert_allclose(arm.fk(q).tips["b"], frames["b"][:3, 3], atol=1e-12)


# A leg whose knee gives no limits (lower and upper default to 0) and a second branch whose
# joint gives the same value twice, beside an arm that can move.
_EMPTY = """<robot name="empty">
  <link name="base"/><link name="thigh"/><link name="shank"/><link name="arm"/><link name="tool"/>
  <link name="flap"/>
  <joint name="hip" type="revolute"><parent link="base"/><child link="thigh"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="knee" type="revolute"><parent link="thigh"/><child link="shank"/>
    <origin xyz="0 0 -0.2"/><axis xyz="0 1 0"/><limit effort="1" velocity="1"/></joint>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="arm"/><child link="tool"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="flap" type="revolute"><parent link="base"/><child link="flap"/>
    <origin xyz="0 0.1 0"/><axis xyz="1 0 0"/>
    <limit lower="0.5" upper="0.5" effort="1" velocity="1"/></joint>
</robot>"""


def test_an_empty_range_refuses_only_the_chains_through_it_naming_what_the_file_gives():
    arm = Arm(parse_urdf(_EMPTY, "empty.urdf"))      # refused whole before
    knee = next(j for j in arm.joints if j.name == "knee")
    assert (knee.lower, knee.upper) == (0.0, 0.0)
    target = arm.fk([0.0, 0.0, 0.5, 0.4, 0.5]).tips["tool"]
    assert solve(arm, target, tip="tool").converged
    assert arm.has_chain("thigh") and not arm.has_chain("shank")
    with pytest.raises(KinematicsError) as caught:
        solve(arm, (0.1, 0, -0.2), tip="shank")
    message = str(caught.value)
    assert "'knee'" in message and "neither lower nor upper" in message
    assert "below upper" not in message                 # no limits the file does not give
    with pytest.raises(KinematicsError, match="lower = upper = 0.5"):
        solve(arm, (0, 0.1, 0), tip="flap")
    # narrower limits leave a joint that cannot move as it is
    narrowed = arm.with_limits([(-0.5, 0.5)] * len(arm.joints))
    assert next(j for j in narrowed.joints if j.name == "flap").lower == 0.5


def test_a_reversed_range_is_still_refused():
    with pytest.raises(Exception, match="lower 1 must be below upper -1"):
        parse_urdf(_EMPTY.replace('lower="-2" upper="2"', 'lower="1" upper="-1"', 1), "r.urdf")


@pytest.fixture(scope="module")
def so101():
    return load_arm("calibration/so101-arm.toml")


def _verdicts(arm, target, **goal) -> dict:
    out = {}
    for solver in SOLVERS:
        try:
            out[solver] = "met" if solve(arm, target, solver=solver, **goal).converged else \
                "reachable"
        except UnreachableError:
            out[solver] = "refused"
    return out


def test_a_pitch_goal_with_the_roll_at_its_limit_is_met_by_auto(so101):
    # auto and dls refused this goal, which pinv, jacobian, ccd and transpose met
    chain = so101.chain()
    q = [math.radians(v) for v in (-50.47, 57.4, -90.26, 86.94)] + [chain.lower[4]]
    q = chain.clamp(q)
    target = chain.tip_position(q)
    pitch = math.degrees(math.asin(tool_axis(chain, q)[2]))
    verdicts = _verdicts(so101, target, pitch_deg=pitch)
    assert verdicts["auto"] == "met"
    assert "refused" not in verdicts.values(), verdicts


def test_a_target_with_joints_at_their_limits_is_not_refused_by_one_solver(so101):
    # ccd refused this target (naming a nearest point 2 cm away) that every other solver met
    chain = so101.chain()
    q = chain.clamp([math.radians(v) for v in (8.22, -100.0, -96.83, -95.0, -137.4)])
    verdicts = _verdicts(so101, chain.tip_position(q))
    assert "refused" not in verdicts.values(), verdicts
    assert verdicts["auto"] == "met"


def test_best_effort_never_returns_a_pose_worse_than_one_the_search_reached(so101):
    chain = so101.chain()
    target = (0.1127803666058858, 0.06400155530930661, 0.11245909518198967)
    result = solve(so101, target, solver="jacobian", best_effort=True, keep_path=True,
                   max_iter=40)
    reached = min(math.dist(chain.tip_position(p), target) for p in result.path)
    assert result.error <= reached + 1e-12
    assert math.dist(chain.tip_position(result.angles_rad), target) == pytest.approx(
        result.error, abs=1e-12)
    assert "best effort" in result.message and f"{result.error:.3g}" in result.message
