"""Full-orientation goals: a tip at a point with its whole frame turned to a given rotation.

An orientation is three constraints, so a position plus an orientation is six: a 6-DOF chain
meets it at isolated poses, a 7-DOF one along a curve of them, and a chain with fewer joints
only where the goal happens to be one of its poses (elsewhere the nearest it can take, with
the position met first: see :mod:`~servokin.kinematics.priority`).

The residual stacks the position error (three rows) with the rotation vector of G·Rᵀ (three
rows: the turn, in the base frame, that carries the tip's orientation R onto the goal's G),
the latter scaled by the chain's reach times the method's ``orientation_weight`` so that both
are lengths; its Jacobian stacks the position Jacobian with each revolute joint's axis (a
prismatic joint turns nothing). The methods work on its normal equations, which the chain's
generated ``frame_system`` gives in one pass (see
:func:`~servokin.kinematics.codegen.compile_frame_system`); :meth:`FrameProblem.evaluate` is
the reference, and the path near a half turn where the generated code hands back.
"""

from __future__ import annotations

import math

import numpy as np

from ..chain import Chain
from ..checks import check_point, check_positive
from ..constants import ORIENTATION_TOLERANCE_RAD, RESTART_SEEDS
from ..restarts import SeedsThenHops
from ..rotations import check_orientation, rotation_vector, times, transposed
from .pose import RANK_WEIGHT
from .stacked import StackedProblem


def rotation_angle(goal, rotation) -> float:
    """The angle in radians (in [0, π]) of the turn between two row-major rotations."""
    g00, g01, g02, g10, g11, g12, g20, g21, g22 = goal
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation
    # E = G Rᵀ: 2 sin θ from its skew part, 1 + 2 cos θ its trace
    sx = (g20 * r10 + g21 * r11 + g22 * r12) - (g10 * r20 + g11 * r21 + g12 * r22)
    sy = (g00 * r20 + g01 * r21 + g02 * r22) - (g20 * r00 + g21 * r01 + g22 * r02)
    sz = (g10 * r00 + g11 * r01 + g12 * r02) - (g00 * r10 + g01 * r11 + g02 * r12)
    trace = (g00 * r00 + g01 * r01 + g02 * r02 + g10 * r10 + g11 * r11 + g12 * r12
             + g20 * r20 + g21 * r21 + g22 * r22)
    return math.atan2(math.sqrt(sx * sx + sy * sy + sz * sz), trace - 1.0)


class FrameGoal:
    """A resolved full-orientation goal: the target (arm units, base frame), the goal rotation
    (row-major, base frame) and the tolerances (arm units, radians)."""

    __slots__ = ("target", "rotation", "tol", "angle_tol_rad")

    def __init__(self, target, rotation, tol: float, angle_tol_rad: float) -> None:
        self.target = target
        self.rotation = rotation
        self.tol = tol
        self.angle_tol_rad = angle_tol_rad

    def problem(self, chain: Chain, method) -> FrameProblem:
        """This goal on ``chain``, its orientation weighted by ``method.orientation_weight``."""
        return FrameProblem(chain, self, method.orientation_weight)


def make_frame_goal(target, orientation, *, tol: float,
                    orientation_tol_deg: float | None = None) -> FrameGoal:
    """Check and resolve a full-orientation goal.

    Parameters
    ----------
    target : sequence of 3 floats
        Arm units, base frame.
    orientation : array_like, shape (3, 3) or (4,)
        A rotation matrix or a quaternion (w, x, y, z): the tip frame's orientation in the
        base frame (see :func:`~servokin.kinematics.rotations.check_orientation`).
    tol : float
        Position tolerance, arm units.
    orientation_tol_deg : float, optional
        Orientation tolerance, degrees (default 0.1).

    Raises
    ------
    InvalidTargetError
        A bad target or orientation.
    UsageError
        A tolerance that is not a positive number.
    """
    target = check_point(target)
    rotation = check_orientation(orientation)
    angle_tol = (ORIENTATION_TOLERANCE_RAD if orientation_tol_deg is None else
                 math.radians(check_positive(orientation_tol_deg, "orientation tolerance",
                                             180.0)))
    return FrameGoal(target, rotation, tol, angle_tol)


class FrameProblem(StackedProblem):
    """The stacked residual and Jacobian of one full-orientation goal on one chain (see the
    module docstring); the rest is :class:`~servokin.kinematics.goals.stacked.StackedProblem`'s.
    """

    def __init__(self, chain: Chain, goal: FrameGoal, weight: float = 1.0) -> None:
        self.chain = chain
        self.goal = goal
        self.weight = weight * max(chain.reach, 1e-12)
        self.tol, self.angle_tol = goal.tol, goal.angle_tol_rad
        self.lower, self.upper = list(chain.lower), list(chain.upper)
        self.revolute = chain.revolute
        code = chain.frame_code
        self.code = code
        self.spd_solve = code.spd_solve
        self.newton_step = code.newton_step
        self._args = (*goal.target, *goal.rotation, self.weight)

    def evaluate(self, q):
        """(tip, rotation, position error, orientation error, residual e (6,), Jacobian J
        (6, n)), in numpy: the reference of the generated ``frame_system``."""
        chain, goal = self.chain, self.goal
        tip, axes = chain.tip_and_axes(q)
        rotation = chain.reference_tip_frame(q)[3:]
        tx, ty, tz = tip
        gx, gy, gz = goal.target
        w = self.weight
        omega = rotation_vector(times(goal.rotation, transposed(rotation)))
        angle = math.sqrt(sum(v * v for v in omega))
        rows = []
        for wx, wy, wz, px, py, pz, revolute in axes:
            if revolute:
                dx, dy, dz = tx - px, ty - py, tz - pz
                rows.append((wy * dz - wz * dy, wz * dx - wx * dz, wx * dy - wy * dx,
                             w * wx, w * wy, w * wz))
            else:
                rows.append((wx, wy, wz, 0.0, 0.0, 0.0))
        e = np.array((gx - tx, gy - ty, gz - tz, w * omega[0], w * omega[1], w * omega[2]))
        jacobian = np.array(rows).T
        return tip, rotation, float(np.linalg.norm(e[:3])), angle, e, jacobian

    def system(self, q):
        """(tip, rotation, position error, orientation error, eᵀe, G as rows, g) at ``q``."""
        out = self.code.frame_system(q, *self._args)
        if out is not None:
            return out
        tip, rotation, distance, angle, e, rows = self.evaluate(q)
        return (tip, rotation, distance, angle, float(e @ e), (rows.T @ rows).tolist(),
                (rows.T @ e).tolist())

    def gradient(self, q):
        """:meth:`system` without G (None in its place), for gradient steps."""
        out = self.code.frame_gradient(q, *self._args)
        if out is not None:
            return out[:5] + (None,) + out[5:]
        return self.system(q)

    def tip_axes_and_tool(self, q):
        """(tip, joint axes, rotation) at ``q`` in one pass: what a CCD sweep reads."""
        return self.code.tip_axes_and_frame(q)

    def errors(self, tip, rotation) -> tuple[float, float]:
        """(distance from the target, angle from the goal orientation) of a tip and its
        rotation."""
        gx, gy, gz = self.goal.target
        distance = math.sqrt((tip[0] - gx) ** 2 + (tip[1] - gy) ** 2 + (tip[2] - gz) ** 2)
        return distance, rotation_angle(self.goal.rotation, rotation)

    def cost(self, tip, rotation) -> float:
        """|target − tip|² + w²·|G − R|²/2 (the Frobenius norm: 4(1 − cos θ)/2, θ² near the
        goal): what a CCD sweep lowers."""
        gx, gy, gz = self.goal.target
        total = (tip[0] - gx) ** 2 + (tip[1] - gy) ** 2 + (tip[2] - gz) ** 2
        turn = sum((a - b) ** 2 for a, b in zip(self.goal.rotation, rotation))
        return total + 0.5 * self.weight * self.weight * turn

    def stepper(self, method, gain: float):
        return method.orientation_stepper(self, gain)

    def restarts(self, method) -> SeedsThenHops:
        chain, goal = self.chain, self.goal
        return SeedsThenHops(lambda: ranked_frame_seeds(chain, goal), self.lower, self.upper,
                             method.pose_hops)


def ranked_frame_seeds(chain: Chain, goal: FrameGoal, count: int = RESTART_SEEDS):
    """The chain's probe poses nearest the goal first, ``count`` of them: ranked by
    |target − tip|² + (RANK_WEIGHT·reach)²·|G − R|²/2 over the tips and rotations worked out
    once per chain."""
    code = chain.frame_code
    gap = code.probe_tips - np.array(goal.target)
    turn = code.probe_rotations - np.array(goal.rotation)
    cost = (gap * gap).sum(axis=1) + 0.5 * (RANK_WEIGHT * chain.reach) ** 2 * (
        turn * turn).sum(axis=1)
    nearest = np.argpartition(cost, count)[:count] if count < len(cost) else np.arange(len(cost))
    probes = chain.probes
    return iter([probes[k] for k in nearest[np.argsort(cost[nearest])]])
