"""6-D goals (position + full orientation) on held-out arms, checked against pinocchio's
numbers without pinocchio.

The arms are URDFs written for these tests (tests/kinematics/data: a 6-DOF arm with UR-like
offsets, one with a spherical wrist, a 7-DOF one), used to tune nothing. The goals are
pinocchio 3.8.0's forward kinematics of seeded random joint values inside the limits, stored
in data/pinocchio_frames.json by ``tools/pinocchio_frames.py`` (seed 23, 12 poses per arm):
so the goals and the check of servokin's forward kinematics come from an independent
implementation, and every answer is checked by another independent one, the numpy reading of
the URDF in test_urdf.py. The full campaign on example-robot-data's arms is
``tools/ik6d_campaign.py``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from servokin.kinematics import load_arm, solve

from .test_urdf import reference_link_frames

DATA = Path(__file__).resolve().parent / "data"
STORED = json.loads((DATA / "pinocchio_frames.json").read_text(encoding="utf-8"))
TOL_M = 1e-4
TOL_DEG = 0.1


def _angle_deg(a, b) -> float:
    turn = np.asarray(a) @ np.asarray(b).T
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(turn) - 1.0) / 2.0))))


@pytest.mark.parametrize("name", sorted(STORED["arms"]))
def test_forward_kinematics_is_pinocchios(name):
    arm = load_arm(DATA / f"{name}.urdf")
    stored = STORED["arms"][name]
    chain = arm.chain(stored["tip"])
    for pose in stored["poses"]:
        frame = chain.frame_code.tip_frame(pose["q"])
        np.testing.assert_allclose(frame[:3], pose["position"], atol=1e-12)
        np.testing.assert_allclose(np.reshape(frame[3:], (3, 3)), pose["rotation"], atol=1e-12)


@pytest.mark.parametrize("name", sorted(STORED["arms"]))
@pytest.mark.parametrize("solver", ["auto", "dls", "pinv", "jacobian"])
def test_6d_goals_converge_and_every_claim_holds(name, solver):
    path = DATA / f"{name}.urdf"
    text = path.read_text(encoding="utf-8")
    arm = load_arm(path)
    stored = STORED["arms"][name]
    chain = arm.chain(stored["tip"])
    met = 0
    for pose in stored["poses"]:
        result = solve(arm, pose["position"], tip=stored["tip"], orientation=pose["rotation"],
                       tol=TOL_M, orientation_tol_deg=TOL_DEG, solver=solver)
        if not result.converged:
            continue
        met += 1
        q = result.angles_rad
        assert all(lo <= v <= hi for v, lo, hi in zip(q, chain.lower, chain.upper))
        frame = reference_link_frames(text, dict(zip(result.joint_names, q)))[stored["tip"]]
        assert np.linalg.norm(frame[:3, 3] - pose["position"]) <= TOL_M
        assert _angle_deg(frame[:3, :3], pose["rotation"]) <= TOL_DEG
        assert result.met == ("position", "orientation")
        assert result.orientation_error_deg <= TOL_DEG
    assert met == len(stored["poses"])


def test_the_spherical_wrist_is_solved_in_closed_form():
    arm = load_arm(DATA / "six_spherical.urdf")
    assert arm.frame_closed_form(arm.default_tip) is not None
    offset = load_arm(DATA / "six_offset.urdf")
    assert offset.frame_closed_form(offset.default_tip) is None
    stored = STORED["arms"]["six_spherical"]
    for pose in stored["poses"]:
        result = solve(arm, pose["position"], orientation=pose["rotation"], tol=TOL_M,
                       solver="analytic")
        assert result.converged and result.solver == "analytic"
        assert result.iterations == 1
