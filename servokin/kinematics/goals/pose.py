"""Pose goals: a tip at a point with its tool axis along a direction, optionally with the joint
that turns the tool about that axis (its roll joint) at a given angle.

A direction is two constraints, so a position plus an approach is five (the SO-101's five arm
joints, exactly); a roll adds the sixth. The residual stacks the position error (three rows)
with the rotation that carries the present tool axis onto the goal (three rows, two of them
independent), the latter scaled by the chain's reach times the method's weight so that both
are lengths; its Jacobian stacks the position Jacobian with each joint's axis projected off
the tool axis (a turn about the tool axis does not move it). A roll goal holds the roll joint
at that value (its limits shrink to the value), so every method keeps the limits at every step
as it does for positions.

:class:`PoseProblem` is such a goal on one chain, in the shape the search driver takes (see
:mod:`~servokin.kinematics.search`); the methods work on its normal equations (JᵀJ, Jᵀe),
which the chain's generated code gives in one pass; the numpy rows of
:meth:`PoseProblem.evaluate` are the reference, and the path where the generated code
declines. Its state is a stacked goal's (see :mod:`~servokin.kinematics.goals.stacked`),
the tool axis in its orientation slot. A full orientation is the same shape with three
rotation rows in place of the tool axis's (:mod:`~servokin.kinematics.goals.frame`).
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import InvalidTargetError, KinematicsError
from ..chain import Chain
from ..checks import check_point
from ..constants import APPROACH_TOLERANCE_RAD, RESTART_SEEDS
from ..restarts import SeedsThenHops
from ..vec3 import angle_between
from .stacked import StackedProblem

#: A joint is the roll joint of a tip when its axis is this close to parallel to the tool axis
#: (|cos| of the angle between them) at the rest pose.
ROLL_AXIS_COS = 0.999
#: Restart seeds are ranked by |target - tip|² + (RANK_WEIGHT · reach)² |direction - axis|²
#: (150 goals: 0.3, 1 and 3 alike at the median; 0.3 the shortest tails for ccd, transpose
#: and jacobian).
RANK_WEIGHT = 0.3


def tool_axis(chain: Chain, q) -> tuple[float, float, float]:
    """The unit tool axis in the base frame at pose ``q`` (the chain's joint values).

    Raises
    ------
    KinematicsError
        The tip has no tool axis.
    """
    axis_point = chain.axis_point
    if axis_point is None:
        raise KinematicsError(f"tip {chain.tip_name!r} has no tool axis",
                              hint="give the tip a tool_axis in the arm file")
    tx, ty, tz = chain.tip_position(q)
    ux, uy, uz = axis_point(q)
    return (ux - tx, uy - ty, uz - tz)


def roll_joint(chain: Chain) -> int | None:
    """Index of the joint that turns the tool about its axis (the last revolute joint whose
    axis is parallel to the tool axis at the rest pose), or None when no joint does."""
    if chain.tool_axis is None:
        return None
    ax, ay, az = tool_axis(chain, chain.rest)
    _, axes = chain.tip_and_axes(chain.rest)
    for i in range(chain.size - 1, -1, -1):
        wx, wy, wz, _, _, _, revolute = axes[i]
        if revolute and abs(wx * ax + wy * ay + wz * az) >= ROLL_AXIS_COS:
            return i
    return None


def approach_from_pitch(chain: Chain, target, pitch_rad: float) -> tuple[float, float, float]:
    """The tool axis in the vertical plane through the chain's root and ``target``, pointing
    away from the root, ``pitch_rad`` above the horizontal (-pi/2: straight down)."""
    rx, ry, _ = chain.root_position()
    hx, hy = target[0] - rx, target[1] - ry
    h = math.hypot(hx, hy)
    if h < 1e-9 * max(chain.reach, 1e-12):
        hx, hy, h = 1.0, 0.0, 1.0       # above the root: any heading; take the base x axis
    c = math.cos(pitch_rad)
    return (c * hx / h, c * hy / h, math.sin(pitch_rad))


class PoseGoal:
    """A resolved pose goal: the target (arm units, base frame), the unit approach (base
    frame; None: a position with a held roll), the roll joint's index and value (both None
    without a roll goal), and the tolerances (arm units, radians)."""

    __slots__ = ("target", "approach", "roll_index", "roll_rad", "tol", "approach_tol_rad")

    def __init__(self, target, approach, roll_index, roll_rad, tol, approach_tol_rad):
        self.target = target
        self.approach = approach
        self.roll_index = roll_index
        self.roll_rad = roll_rad
        self.tol = tol
        self.approach_tol_rad = approach_tol_rad

    def problem(self, chain: Chain, method) -> PoseProblem:
        """This goal on ``chain``, its tool axis weighted by ``method.pose_weight``."""
        return PoseProblem(chain, self, method.pose_weight)


def make_goal(chain: Chain, target, *, approach=None, pitch_deg=None, roll_deg=None,
              tol: float, approach_tol_deg: float | None = None) -> PoseGoal:
    """Check and resolve a pose goal for ``chain``.

    Raises
    ------
    KinematicsError
        The tip has no tool axis, or a roll is asked of a tip no joint turns.
    InvalidTargetError
        A bad direction (zero, NaN), approach and pitch both given, a roll outside the roll
        joint's limits.
    """
    target = check_point(target)
    if chain.tool_axis is None:
        raise KinematicsError(f"tip {chain.tip_name!r} has no tool axis, so it takes no "
                              "approach, pitch or roll goal",
                              hint="give the tip a tool_axis in the arm file")
    if approach is not None and pitch_deg is not None:
        raise InvalidTargetError("give an approach direction or a pitch, not both")
    if pitch_deg is not None:
        pitch = float(pitch_deg)
        if not math.isfinite(pitch) or not -90.0 <= pitch <= 90.0:
            raise InvalidTargetError(f"pitch {pitch_deg!r} must be a finite angle in degrees "
                                     "from -90 (straight down) to 90 (straight up)")
        direction = approach_from_pitch(chain, target, math.radians(pitch))
    elif approach is not None:
        x, y, z = check_point(approach, "approach direction")
        norm = math.sqrt(x * x + y * y + z * z)
        if not norm > 1e-12:
            raise InvalidTargetError("the approach direction must be a non-zero vector")
        direction = (x / norm, y / norm, z / norm)
    else:
        direction = None
    roll_index = roll_rad = None
    if roll_deg is not None:
        roll_index = roll_joint(chain)
        if roll_index is None:
            raise KinematicsError(f"no joint of the chain to {chain.tip_name!r} turns the tool "
                                  "about its axis, so it takes no roll goal")
        roll = float(roll_deg)
        lo, hi = chain.lower[roll_index], chain.upper[roll_index]
        if not math.isfinite(roll) or not lo <= math.radians(roll) <= hi:
            raise InvalidTargetError(
                f"roll {roll_deg!r}° is outside the limits of {chain.joint_names[roll_index]} "
                f"({math.degrees(lo):.4g}° to {math.degrees(hi):.4g}°)")
        roll_rad = math.radians(roll)
    atol = (APPROACH_TOLERANCE_RAD if approach_tol_deg is None
            else math.radians(float(approach_tol_deg)))
    return PoseGoal(target, direction, roll_index, roll_rad, tol, atol)


class PoseProblem(StackedProblem):
    """The stacked residual and Jacobian of one pose goal on one chain.

    The methods work on the normal equations: the Gram matrix G = JᵀJ and the gradient
    g = Jᵀe, which the chain's generated ``pose_system`` gives in one pass (``system``);
    :meth:`evaluate` is the interpreted reference (numpy rows), also the path for goals
    without a direction and for the rare cases the generated code hands back. The rest (held
    joints, the solves, the step, the driver's questions) is
    :class:`~servokin.kinematics.goals.stacked.StackedProblem`'s.
    """

    def __init__(self, chain: Chain, goal: PoseGoal, weight: float = 1.0) -> None:
        self.chain = chain
        self.goal = goal
        self.weight = weight * max(chain.reach, 1e-12)
        self.tol, self.angle_tol = goal.tol, goal.approach_tol_rad
        lower, upper = list(chain.lower), list(chain.upper)
        if goal.roll_index is not None:
            lower[goal.roll_index] = upper[goal.roll_index] = goal.roll_rad
        self.lower, self.upper = lower, upper
        self.revolute = chain.revolute
        code = chain.pose_code if goal.approach is not None else None
        self.code = code
        self.spd_solve = code.spd_solve if code is not None else None
        # the generated step has the chain's limits written in: not for a roll goal's
        self.newton_step = (code.newton_step if code is not None and goal.roll_index is None
                            else None)
        self._args = (*goal.target, *goal.approach, self.weight) if code is not None else ()

    def stepper(self, method, gain: float):
        return method.pose_stepper(self, gain)

    def evaluate(self, q):
        """(tip, tool axis, position error, approach error, residual e (6,), Jacobian J (6, n))."""
        chain, goal = self.chain, self.goal
        tip, axes = chain.tip_and_axes(q)
        tx, ty, tz = tip
        gx, gy, gz = goal.target
        ex, ey, ez = gx - tx, gy - ty, gz - tz
        w = self.weight
        rx = ry = rz = 0.0
        angle = 0.0
        axis = None
        if goal.approach is not None:
            ux, uy, uz = chain.axis_point(q)
            ax, ay, az = ux - tx, uy - ty, uz - tz
            axis = (ax, ay, az)
            bx, by, bz = goal.approach
            cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
            s = math.sqrt(cx * cx + cy * cy + cz * cz)
            angle = math.atan2(s, ax * bx + ay * by + az * bz)
            if s > 1e-15:
                k = w * angle / s
                rx, ry, rz = cx * k, cy * k, cz * k
            elif angle > 1.0:
                # Pointing exactly away: turn about any axis across the tool axis.
                px, py, pz = (0.0, -az, ay) if abs(ax) < 0.9 else (-ay, ax, 0.0)
                k = w * angle / math.sqrt(px * px + py * py + pz * pz)
                rx, ry, rz = px * k, py * k, pz * k
        r0, r1, r2, r3, r4, r5 = [], [], [], [], [], []
        for wx, wy, wz, px, py, pz, revolute in axes:
            if revolute:
                dx, dy, dz = tx - px, ty - py, tz - pz
                r0.append(wy * dz - wz * dy)
                r1.append(wz * dx - wx * dz)
                r2.append(wx * dy - wy * dx)
                if axis is None:
                    r3.append(0.0)
                    r4.append(0.0)
                    r5.append(0.0)
                else:
                    along = wx * ax + wy * ay + wz * az
                    r3.append(w * (wx - along * ax))
                    r4.append(w * (wy - along * ay))
                    r5.append(w * (wz - along * az))
            else:
                r0.append(wx)
                r1.append(wy)
                r2.append(wz)
                r3.append(0.0)
                r4.append(0.0)
                r5.append(0.0)
        e = np.array((ex, ey, ez, rx, ry, rz))
        rows = np.array((r0, r1, r2, r3, r4, r5))
        return tip, axis, math.sqrt(ex * ex + ey * ey + ez * ez), angle, e, rows

    def system(self, q):
        """(tip, tool axis, position error, approach error, eᵀe, G as rows, g) at ``q``."""
        if self.code is not None:
            out = self.code.pose_system(q, *self._args)
            if out is not None:
                return out
        tip, axis, distance, angle, e, rows = self.evaluate(q)
        return (tip, axis, distance, angle, float(e @ e), (rows.T @ rows).tolist(),
                (rows.T @ e).tolist())

    def gradient(self, q):
        """:meth:`system` without G (None in its place), for gradient steps."""
        if self.code is not None:
            out = self.code.pose_gradient(q, *self._args)
            if out is not None:
                return out[:5] + (None,) + out[5:]
        return self.system(q)

    def tip_axes_and_tool(self, q):
        """(tip, joint axes, tool axis or None) at ``q``, in one pass where compiled."""
        if self.code is not None:
            return self.code.tip_axes_and_tool(q)
        tip, axes = self.chain.tip_and_axes(q)
        return tip, axes, (tool_axis(self.chain, q) if self.goal.approach is not None
                           else None)

    def errors(self, tip, axis) -> tuple[float, float]:
        """(distance from the target, angle from the goal direction) of a tip and tool axis."""
        gx, gy, gz = self.goal.target
        distance = math.sqrt((tip[0] - gx) ** 2 + (tip[1] - gy) ** 2 + (tip[2] - gz) ** 2)
        if self.goal.approach is None:
            return distance, 0.0
        return distance, angle_between(axis, self.goal.approach)

    def cost(self, tip, axis) -> float:
        """|target − tip|² + w²|goal direction − tool axis|²: what a CCD sweep lowers."""
        gx, gy, gz = self.goal.target
        total = (tip[0] - gx) ** 2 + (tip[1] - gy) ** 2 + (tip[2] - gz) ** 2
        if self.goal.approach is not None:
            bx, by, bz = self.goal.approach
            total += self.weight * self.weight * (
                (axis[0] - bx) ** 2 + (axis[1] - by) ** 2 + (axis[2] - bz) ** 2)
        return total

    def restarts(self, method) -> SeedsThenHops:
        chain, goal = self.chain, self.goal
        return SeedsThenHops(lambda: ranked_seeds(chain, goal), self.lower, self.upper,
                             method.pose_hops)


def ranked_seeds(chain: Chain, goal: PoseGoal, count: int = RESTART_SEEDS):
    """The chain's probe poses nearest the goal first, ``count`` of them: ranked by
    |target − tip|² + (RANK_WEIGHT·reach)²·|goal direction − tool axis|² over the tips and
    tool axes worked out once per chain (the chain's own seeds, in order, for a goal without
    a direction). A restart from a pose already near the goal, and pointing the right way, is
    the one most likely to end in the goal's basin."""
    code = chain.pose_code
    if code is None or goal.approach is None:
        return iter(chain.seeds[:count])
    gap = code.probe_tips - np.array(goal.target)
    turn = code.probe_axes - np.array(goal.approach)
    cost = (gap * gap).sum(axis=1) + (RANK_WEIGHT * chain.reach) ** 2 * (turn * turn).sum(axis=1)
    nearest = np.argpartition(cost, count)[:count] if count < len(cost) else np.arange(len(cost))
    probes = chain.probes
    return iter([probes[k] for k in nearest[np.argsort(cost[nearest])]])
