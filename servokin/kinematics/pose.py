"""Pose goals: a tip at a point with its tool axis along a direction, optionally with the joint
that turns the tool about that axis (its roll joint) at a given angle.

A direction is two constraints, so a position plus an approach is five (the SO-101's five arm
joints, exactly); a roll adds the sixth. The residual stacks the position error with the
rotation that carries the present tool axis onto the goal, the latter scaled by the chain's
reach so that both are lengths; its Jacobian stacks the position Jacobian with each joint's
axis projected off the tool axis (a turn about the tool axis does not move it). A roll goal
holds the roll joint at that value (its limits shrink to the value), so every method keeps
the limits at every step as it does for positions.

The methods are the position methods' rules on the stacked system (``ccd`` as coordinate
descent, joint by joint from the tip inward, with pattern moves; ``dls`` as
Levenberg-Marquardt with accepted steps only), each from the start pose and then, after a
stall, from the chain's probe poses nearest the goal. They work on the normal equations
(JᵀJ, Jᵀe), which the chain's generated code gives in one pass; the numpy rows of
:meth:`_Problem.evaluate` are the reference, and the path where the generated code declines.
"""

from __future__ import annotations

import math
from operator import add as _plus
from operator import mul as _times
from operator import sub as _minus

import numpy as np

from ..errors import InvalidTargetError, KinematicsError
from . import iterative
from .analytic import _cross, _dot, _sub
from .chain import Chain
from .checks import check_point
from .constants import (APPROACH_TOLERANCE_RAD, MAX_STEP_RAD, PINV_RCOND, RESTART_SEEDS,
                        STALL_IMPROVEMENT, STALL_WINDOW)

#: A joint is the roll joint of a tip when its axis is this close to parallel to the tool axis
#: (|cos| of the angle between them) at the rest pose.
ROLL_AXIS_COS = 0.999


def tool_axis(chain: Chain, q) -> tuple[float, float, float]:
    """The unit tool axis in the base frame at pose ``q`` (the chain's joint values)."""
    tx, ty, tz = chain.tip_position(q)
    ux, uy, uz = chain.axis_point(q)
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
    """A resolved pose goal: the unit approach (base frame), the roll joint's index and value
    (both None without a roll goal), and the tolerances (length, radians)."""

    __slots__ = ("target", "approach", "roll_index", "roll_rad", "tol", "approach_tol_rad")

    def __init__(self, target, approach, roll_index, roll_rad, tol, approach_tol_rad):
        self.target = target
        self.approach = approach
        self.roll_index = roll_index
        self.roll_rad = roll_rad
        self.tol = tol
        self.approach_tol_rad = approach_tol_rad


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


def angle_between(a, b) -> float:
    """The angle in radians between two unit vectors (accurate near 0 and pi)."""
    cx = a[1] * b[2] - a[2] * b[1]
    cy = a[2] * b[0] - a[0] * b[2]
    cz = a[0] * b[1] - a[1] * b[0]
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz),
                      a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


class PoseSearch:
    """What the searches found: the best pose, its tip, tool axis and errors, bookkeeping."""

    __slots__ = ("q", "tip", "axis", "error", "approach_error", "iterations", "searches",
                 "converged", "path", "_score")

    def __init__(self, keep_path: bool) -> None:
        self.q = None
        self.tip = None
        self.axis = None
        self.error = math.inf
        self.approach_error = math.inf
        self.iterations = 0
        self.searches = 0
        self.converged = False
        self.path = [] if keep_path else None
        self._score = math.inf


class _Problem:
    """The stacked residual and Jacobian of one goal on one chain.

    The methods work on the normal equations: the Gram matrix G = JᵀJ and the gradient
    g = Jᵀe, which the chain's generated ``pose_system`` gives in one pass (``system``);
    :meth:`evaluate` is the interpreted reference (numpy rows), also the path for goals
    without a direction and for the rare cases the generated code hands back.
    """

    def __init__(self, chain: Chain, goal: PoseGoal, weight: float = 1.0) -> None:
        self.chain = chain
        self.goal = goal
        self.weight = weight * max(chain.reach, 1e-12)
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

    def clamp(self, q) -> list[float]:
        return [lo if v < lo else hi if v > hi else v
                for v, lo, hi in zip(q, self.lower, self.upper)]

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

    def score(self, distance: float, angle: float) -> float:
        """Both errors against their tolerances; at most 1 is converged."""
        return max(distance / self.goal.tol, angle / self.goal.approach_tol_rad)

    def held_joints(self, q, gradient) -> list[bool] | None:
        """Per joint, whether it is held: fixed, or on a limit that the descent direction
        (the gradient Jᵀe) pushes further out; None when none is."""
        held = [lo == hi or (gi < 0.0 and v <= lo) or (gi > 0.0 and v >= hi)
                for v, lo, hi, gi in zip(q, self.lower, self.upper, gradient)]
        return held if any(held) else None

    def free_columns(self, q, rows, e) -> np.ndarray:
        """The Jacobian with the columns of the held joints zeroed: they do not move."""
        held = self.held_joints(q, rows.T @ e)
        if held is None:
            return rows
        out = rows.copy()
        out[:, held] = 0.0
        return out

    def held(self, q, gradient, gram):
        """G and g with the rows and columns of the held joints replaced by identity rows
        and a zero gradient, so that every solve leaves them where they are: the normal
        equations of :meth:`free_columns`. ``gram`` may be None (a gradient step)."""
        held = self.held_joints(q, gradient)
        if held is None:
            return gram, gradient
        if gram is not None:
            n = len(gradient)
            gram = [[(1.0 if i == j else 0.0) if held[i] or held[j] else gram[i][j]
                     for j in range(n)] for i in range(n)]
        return gram, [0.0 if h else gi for h, gi in zip(held, gradient)]

    def solve(self, gram, gradient, lam: float) -> list[float] | None:
        """(G + lam·I)⁻¹ g by the generated Cholesky; numpy's solve where that declines (a
        pivot near zero), None where numpy finds the matrix singular."""
        if self.spd_solve is not None:
            x = self.spd_solve(gram, gradient, lam)
            if x is not None:
                return x
        try:
            return np.linalg.solve(np.array(gram) + lam * np.eye(len(gradient)),
                                   np.array(gradient)).tolist()
        except np.linalg.LinAlgError:
            return None

    def pinv_direction(self, q, gram, gradient) -> list[float]:
        """J⁺e over the free joints: the normal equations while they are well conditioned,
        else numpy's truncated SVD of the reference Jacobian (as before the fast path)."""
        if self.spd_solve is not None:
            x = self.spd_solve(gram, gradient, 0.0)
            if x is not None:
                return x
        _, _, _, _, e, rows = self.evaluate(q)
        return (np.linalg.pinv(self.free_columns(q, rows, e), rcond=PINV_RCOND) @ e).tolist()

    def take(self, q, step) -> list[float]:
        """q + step with revolute steps capped at MAX_STEP_RAD, clamped into the limits."""
        biggest = 0.0
        for d, revolute in zip(step, self.revolute):
            if revolute and (d > biggest or -d > biggest):
                biggest = d if d > 0.0 else -d
        if biggest > MAX_STEP_RAD:
            scale = MAX_STEP_RAD / biggest
            step = [d * scale for d in step]
        return self.clamp(map(_plus, q, step))


def _ccd_sweep(problem: _Problem, q, tip, axes, axis, gain: float):
    """One CCD sweep on a pose goal from pose ``q`` (whose tip, joint axes and tool axis are
    given), from the tip inward: each joint turned to where the weighted sum
    |target − tip|² + w²|goal − tool axis|² is least, in closed form. Returns the new pose
    and the tip and tool axis the sweep carried along (equal to its forward kinematics but
    for rounding).

    A turn θ about the unit axis k through p takes x·(p + R(θ) r) for fixed x, r to
    (x·r − (k·x)(k·r)) cos θ + x·(k × r) sin θ + const, so the sum to minimise is
    −(A cos θ + B sin θ) + const and θ = atan2(B, A). The tip and the tool axis are turned
    with each joint (Rodrigues) instead of recomputed; one forward pass gives every axis.
    """
    goal = problem.goal
    tx, ty, tz = tip
    gx, gy, gz = goal.target
    if goal.approach is not None:
        ax, ay, az = axis
        dx, dy, dz = goal.approach
        w2 = problem.weight * problem.weight
    else:
        ax = ay = az = dx = dy = dz = 0.0
        w2 = 0.0
    q = list(q)
    lower, upper = problem.lower, problem.upper
    for i in range(len(q) - 1, -1, -1):
        lo, hi = lower[i], upper[i]
        if lo == hi:
            continue
        kx, ky, kz, px, py, pz, revolute = axes[i]
        if not revolute:
            delta = gain * (kx * (gx - tx) + ky * (gy - ty) + kz * (gz - tz))
            new = min(max(q[i] + delta, lo), hi)
            delta = new - q[i]
            q[i] = new
            tx += kx * delta
            ty += ky * delta
            tz += kz * delta
            continue
        rx, ry, rz = tx - px, ty - py, tz - pz
        bx, by, bz = gx - px, gy - py, gz - pz
        kr = kx * rx + ky * ry + kz * rz
        kb = kx * bx + ky * by + kz * bz
        ka = kx * ax + ky * ay + kz * az
        kd = kx * dx + ky * dy + kz * dz
        big_a = (bx * rx + by * ry + bz * rz - kb * kr) + w2 * (
            dx * ax + dy * ay + dz * az - kd * ka)
        big_b = (bx * (ky * rz - kz * ry) + by * (kz * rx - kx * rz) + bz * (kx * ry - ky * rx)
                 + w2 * (dx * (ky * az - kz * ay) + dy * (kz * ax - kx * az)
                         + dz * (kx * ay - ky * ax)))
        if big_a == 0.0 and big_b == 0.0:
            continue
        new = min(max(q[i] + gain * math.atan2(big_b, big_a), lo), hi)
        delta = new - q[i]
        if delta == 0.0:
            continue
        q[i] = new
        c, s = math.cos(delta), math.sin(delta)
        k = kr * (1.0 - c)
        tx = px + rx * c + (ky * rz - kz * ry) * s + kx * k
        ty = py + ry * c + (kz * rx - kx * rz) * s + ky * k
        tz = pz + rz * c + (kx * ry - ky * rx) * s + kz * k
        k = ka * (1.0 - c)
        ax, ay, az = (ax * c + (ky * az - kz * ay) * s + kx * k,
                      ay * c + (kz * ax - kx * az) * s + ky * k,
                      az * c + (kx * ay - ky * ax) * s + kz * k)
    return q, (tx, ty, tz), (ax, ay, az)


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


def run(chain: Chain, goal: PoseGoal, method: str, start, max_iter: int, gain: float,
        keep_path: bool = False, seeds=None) -> PoseSearch:
    """Searches from ``start``, then restarts, until the goal is met within both tolerances
    or ``max_iter`` iterations are spent.

    ``method``: one of ``ccd``, ``jacobian``, ``pinv``, ``transpose``, ``dls``. The restarts
    are the next of ``seeds`` (default: the chain's probe poses nearest the goal, see
    :func:`ranked_seeds`, worked out only when the first search falls short); for the
    first-order methods (ccd, transpose), which end their searches near the goal but short of
    it, each seed is followed by hops around the best pose so far, as the position methods'
    (:func:`~servokin.kinematics.iterative.run`), POSE_HOP_CYCLE - 1 of them.
    """
    first_order = method in ("ccd", "transpose")
    problem = _Problem(chain, goal, DIRECTION_WEIGHT[method])
    result = PoseSearch(keep_path)
    order = None if seeds is None else iter(seeds)
    spans = [iterative.HOP_FRACTION * (hi - lo) for lo, hi in zip(problem.lower, problem.upper)]
    seed = start
    hops = turn = 0
    while seed is not None and result.iterations < max_iter:
        result.searches += 1
        q = problem.clamp(seed)
        if result.path is not None:
            result.path.append(tuple(q))
        _search(problem, method, q, max_iter - result.iterations, gain, result)
        if result.converged:
            break
        if (first_order and result.q is not None
                and turn % POSE_HOP_CYCLE != 0):
            hops += 1
            seed = [v + d * span for v, d, span in
                    zip(result.q, iterative.hop_offsets(hops, len(spans)), spans)]
        else:
            if order is None:
                order = ranked_seeds(chain, goal)
            seed = next(order, None)
        turn += 1
    return result


#: The direction part of the stacked residual is scaled by the chain's reach times this, per
#: method: the share of each part in a step, which decides the path a search takes (whether
#: it is met is judged on both tolerances alone). Measured on the SO-101, 100 reachable
#: position + pitch goals from the zero pose (``tools/bench_ik.py --only pose`` gives the
#: figures for the defaults):
#:
#: - ccd, transpose: their progress on each part follows its share of the gradient; at the
#:   full reach the direction takes it all and the tip crawls the last millimetres (0.03, 0.1,
#:   0.3, 1 and 3 tried; 0.1 met the most goals for both, and fastest).
#: - pinv, jacobian: a direction weighted as heavily as the position lets the step turn the
#:   tool with the base yaw while the tip's sideways error, which the yaw's linear model
#:   underestimates far from the goal, goes to the roll joint's short lever, and the roll runs
#:   onto its limit; weighted lightly the yaw follows the tip (0.03 to 3 tried; at 0.1 the
#:   first search met 62 % of goals, at 1 only 42 %).
#: - dls: its damping grows with the weight (see ``_search``), and heavy damping of the first
#:   steps keeps the roll off its limit (at 10 the first search met 73 %, at 1 47 %; 3 to 30
#:   were alike).
#: First-order restarts: a ranked seed, then POSE_HOP_CYCLE - 1 hops, then the next seed...
#: The seed comes first: near the goal and pointing its way, it beats a hop around a search
#: that has just stalled (100 SO-101 goals: ccd median 55 iterations with hops first, 44.5
#: with the seed first; transpose alike, 75 and 74.5).
POSE_HOP_CYCLE = 6
#: Restart seeds are ranked by |target - tip|² + (RANK_WEIGHT · reach)² |direction - axis|²
#: (150 goals: 0.3, 1 and 3 alike at the median; 0.3 the shortest tails for ccd, transpose
#: and jacobian).
RANK_WEIGHT = 0.3
DIRECTION_WEIGHT = {"ccd": 0.1, "transpose": 0.1, "pinv": 0.1, "jacobian": 0.1, "dls": 10.0}

#: Default gain per method on a pose goal: the position goals' (iterative.DEFAULT_GAIN), but
#: 0.5 for ``jacobian``. The study defines its 10 % step on position goals, and they keep it
#: (its Table 1 rests on it); pose goals are servokin's own. At gain g the scheme takes
#: n ≈ ln(e₀/tol) / −ln(1 − g) steps, and a pose step costs about 28 µs here: at 0.1 the
#: median SO-101 goal takes 95 of them. Measured on 300 SO-101 position + pitch goals from
#: the zero pose (0.1 mm, 0.5°), median per goal: gain 0.1 2.73 ms (95 steps), 0.2 1.53,
#: 0.3 1.07, 0.5 0.82 (33.5 steps), 1 0.64 (pinv's full step); every goal met but one at 0.1
#: to 0.3, all at 0.4 and up, the first search alone 64-66 % at every gain. 0.5 keeps the
#: scheme a damped one, half of each step's linear prediction, and is 16 to 19 times faster
#: than placo in ``tools/bench_ik.py``; ``--gain 0.1`` gives the study's step on a pose goal.
DEFAULT_GAIN = {**iterative.DEFAULT_GAIN, "jacobian": 0.5}

#: After every PATTERN_EVERY-th CCD sweep on a pose goal, the sweep's whole change is tried
#: again at 2, 4, 8 ... up to PATTERN_LIMIT times its length while that lowers the sum the
#: sweep lowers (a pattern move, as in Hooke and Jeeves' search), starting from the factor
#: that served last. Coordinate descent on a narrow curved valley takes short zig-zag sweeps
#: that all point along it. Measured on 300 SO-101 goals from the zero pose, the first search
#: alone: median 266 sweeps without, 26 with, and 51 % of the goals met instead of 38 %.
#: Every second sweep rather than every one, and 256 rather than 64: each trial is a forward
#: pass, and on 150 goals the median went from 2.65 ms (every sweep, 64) to 2.12 (every
#: second) and 1.89 (every second, 256).
PATTERN_LIMIT = 256.0
PATTERN_EVERY = 2
#: How many steps without STALL_IMPROVEMENT end a search, where it is not STALL_WINDOW:
#: CCD with pattern moves makes its progress in few sweeps or not at all, and the ranked
#: restarts then cost less than the crawl; Barzilai-Borwein steps do not lower the error at
#: every step, and a search that looks stalled over 12 of them is often on its way. Measured
#: on 300 SO-101 pose goals from the zero pose: ccd at 12, 8, 6, 5 took median 1.76, 1.61,
#: 1.53, 1.50 ms (every goal met); transpose at 8, 12, 20, 30, 45 met 96, 99, 99, 99, 99.7 %
#: with medians 2.78, 1.48, 1.32, 1.30, 1.28 ms and the first search alone 32, 60, 77, 88,
#: 90 %.
STALL_WINDOWS = {"ccd": 6, "transpose": 30}


def _keep(problem: _Problem, result: PoseSearch, q, tip, axis, distance, angle) -> float:
    score = problem.score(distance, angle)
    if score < result._score:
        result._score = score
        result.q, result.tip, result.axis = tuple(q), tip, axis
        result.error, result.approach_error = distance, angle
        result.converged = score <= 1.0
    return score


class _Stall:
    """A search's scores: it has stalled when the best of the last STALL_WINDOW is not
    STALL_IMPROVEMENT (relative) better than the best before them."""

    __slots__ = ("window", "before", "size")

    def __init__(self, score: float, size: int = STALL_WINDOW) -> None:
        self.window = [score]
        self.before = math.inf
        self.size = size

    def add(self, score: float) -> bool:
        """Record one more score; whether the search has stalled."""
        window = self.window
        window.append(score)
        if len(window) <= self.size:
            return False
        oldest = window.pop(0)
        if oldest < self.before:
            self.before = oldest
        return min(window) > (1.0 - STALL_IMPROVEMENT) * self.before


def _ccd_search(problem: _Problem, q, budget: int, gain: float, result: PoseSearch) -> None:
    """CCD sweeps, each followed by a pattern move (see PATTERN_LIMIT)."""
    tip_axes_and_tool = problem.tip_axes_and_tool
    tip, axes, axis = tip_axes_and_tool(q)
    distance, angle = problem.errors(tip, axis)
    score = _keep(problem, result, q, tip, axis, distance, angle)
    stall = _Stall(score, STALL_WINDOWS["ccd"])
    used = 0
    directed = problem.goal.approach is not None
    start_factor = 2.0
    # the generated sweep and trial have the chain's limits written in: not for a roll goal's
    sweep = problem.code.ccd_sweep if problem.newton_step is not None else None
    pattern_trial = problem.code.pattern_trial if problem.newton_step is not None else None
    target, direction = problem.goal.target, problem.goal.approach
    w2 = problem.weight * problem.weight
    tip_and_tool = problem.chain.tip_and_tool
    while used < budget and score > 1.0:
        used += 1
        result.iterations += 1
        if sweep is None:
            swept, carried_tip, carried_axis = _ccd_sweep(problem, q, tip, axes, axis, gain)
        else:
            swept, carried_tip, carried_axis = sweep(q, tip, axes, axis, target, direction,
                                                     w2, gain)
        leap = None
        if directed and used % PATTERN_EVERY == 0:
            # the factor that served last time first, then doubling while it pays, or
            # halving (to 2) until one does
            best = problem.cost(carried_tip, carried_axis)
            delta = [b - a for a, b in zip(q, swept)]
            factor, growing = start_factor, None
            while 2.0 <= factor <= PATTERN_LIMIT:
                # a trial needs the tip and the tool axis only: the chain's tip-inward pass
                # (the joint axes are worked out for the one taken)
                if pattern_trial is None:
                    trial = problem.clamp([v + factor * d for v, d in zip(swept, delta)])
                    out = tip_and_tool(trial)
                    trial_cost = problem.cost(out, out[3:])
                else:
                    trial_cost, trial = pattern_trial(swept, delta, factor, target, direction,
                                                      w2)
                if trial_cost < best:
                    best, leap, start_factor = trial_cost, trial, factor
                    if growing is False:
                        break
                    growing = True
                    factor *= 2.0
                elif growing:
                    break
                else:
                    growing = False
                    factor /= 2.0
        q = swept if leap is None else leap
        tip, axes, axis = tip_axes_and_tool(q)
        distance, angle = problem.errors(tip, axis)
        if result.path is not None:
            result.path.append(tuple(q))
        score = _keep(problem, result, q, tip, axis, distance, angle)
        if stall.add(score):
            break


def _search(problem: _Problem, method: str, q, budget: int, gain: float,
            result: PoseSearch) -> None:
    if method == "ccd":
        _ccd_search(problem, q, budget, gain, result)
        return
    system = problem.system
    newton_step = problem.newton_step
    gradient_step = problem.code.gradient_step if newton_step is not None else None
    tip, axis, distance, angle, ee, gram, gradient = system(q)
    score = _keep(problem, result, q, tip, axis, distance, angle)
    stall = _Stall(score, STALL_WINDOWS.get(method, STALL_WINDOW))
    lam = 1e-3 * problem.weight ** 2
    used = 0
    previous = None                      # transpose: (q, Jᵀe) of the last step
    while used < budget and score > 1.0:
        used += 1
        result.iterations += 1
        if method == "transpose":
            _, free = problem.held(q, gradient, None)
            # Jᵀe on the stacked system; Buss's length on a search's first step, then the
            # Barzilai-Borwein lengths in turn (as the position method does)
            alpha = None
            if previous is not None:
                s_step = list(map(_minus, q, previous[0]))
                y_step = list(map(_minus, previous[1], free))
                sy = sum(map(_times, s_step, y_step))
                if sy > 0.0:
                    alpha = gain * (sum(map(_times, s_step, s_step)) / sy if used % 2
                                    else sy / sum(map(_times, y_step, y_step)))
            previous = (q, free)
            if alpha is None:
                # Buss: α = <e, J Jᵀe> / |J Jᵀe|², with J Jᵀe = J g: <e, Jg> = g·g and
                # |Jg|² = gᵀ G g
                if gram is None:
                    gram = system(q)[5]
                den = sum(gi * sum(map(_times, row, free)) for gi, row in zip(free, gram))
                alpha = gain * sum(map(_times, free, free)) / den if den > 0.0 else 0.0
            new = gradient_step(q, free, alpha) if newton_step is not None else None
            q = new if new is not None else problem.take(q, [alpha * g for g in free])
            # Barzilai-Borwein steps need no G
            tip, axis, distance, angle, ee, gram, gradient = problem.gradient(q)
        elif method == "dls":
            accepted = False
            free_gram = None
            while lam < 1e12 * problem.weight ** 2:
                trial = newton_step(q, gram, gradient, lam, gain) if newton_step else None
                if trial is None:
                    if free_gram is None:
                        free_gram, free = problem.held(q, gradient, gram)
                    step = problem.solve(free_gram, free, lam)
                    trial = None if step is None else problem.take(q, [gain * d for d in step])
                if trial is not None:
                    out = system(trial)
                    if out[4] < ee:
                        q = trial
                        tip, axis, distance, angle, ee, gram, gradient = out
                        lam = max(lam / 3.0, 1e-12 * problem.weight ** 2)
                        accepted = True
                        break
                lam *= 4.0
            if not accepted:
                break                    # a minimum inside the limits: stalled
        else:
            new = newton_step(q, gram, gradient, 0.0, gain) if newton_step else None
            if new is None:
                free_gram, free = problem.held(q, gradient, gram)
                step = problem.pinv_direction(q, free_gram, free)
                new = problem.take(q, [gain * d for d in step])
            q = new
            tip, axis, distance, angle, ee, gram, gradient = system(q)
        if result.path is not None:
            result.path.append(tuple(q))
        score = _keep(problem, result, q, tip, axis, distance, angle)
        if stall.add(score):
            break


# -- the closed form: a base yaw, three parallel pitch joints, a roll joint ---------------------

def _turn(axis, angle: float, v):
    """v turned by ``angle`` about the unit ``axis`` (Rodrigues)."""
    c, s = math.cos(angle), math.sin(angle)
    k = _dot(axis, v) * (1.0 - c)
    x = _cross(axis, v)
    return (v[0] * c + x[0] * s + axis[0] * k, v[1] * c + x[1] * s + axis[1] * k,
            v[2] * c + x[2] * s + axis[2] * k)


def _cos_sin_roots(a: float, b: float, c: float, slack: float = 1e-12) -> list[float]:
    """Every x with a cos x + b sin x = c (none, or two; one when tangent); a |c| up to
    (1 + slack) times the amplitude counts as tangent."""
    r = math.hypot(a, b)
    if r < 1e-15 or abs(c) > r * (1.0 + slack):
        return []
    base = math.atan2(b, a)
    spread = math.acos(max(-1.0, min(1.0, c / r)))
    return [base + spread, base - spread] if spread > 1e-12 else [base]


def _fits(angle: float, lo: float, hi: float) -> bool:
    """Whether some whole-turn shift of ``angle`` lies within [lo, hi] (with rounding)."""
    shifted = lo + (angle - lo) % (2.0 * math.pi)
    return shifted <= hi + 1e-9 or shifted >= lo + 2.0 * math.pi - 1e-9


def _nearest_turn(v: float, s: float, lo: float, hi: float) -> float | None:
    """The turn of angle ``v`` (v + k·2π) nearest ``s`` where it lies within [lo, hi] (up to
    rounding, then put onto the limit), else the other neighbouring turn if that does; None
    when neither does."""
    v = s + _remainder(v - s, _TAU)
    if not lo - 1e-9 <= v <= hi + 1e-9:
        v += _TAU if v < lo else -_TAU
        if not lo - 1e-9 <= v <= hi + 1e-9:
            return None
    return lo if v < lo else hi if v > hi else v


def _bisect_edge(good: float, result, bad: float, probe, times: int):
    """``times`` bisections of [good, bad], where ``probe`` gives ``result`` at ``good`` and
    nothing (None, empty) at ``bad``: the point nearest ``bad`` where it gives something,
    and what it gives there."""
    for _ in range(times):
        middle = (good + bad) / 2.0
        found = probe(middle)
        if found:
            good, result = middle, found
        else:
            bad = middle
    return good, result


def _rotate2(x, angle: float):
    c, s = math.cos(angle), math.sin(angle)
    return (c * x[0] - s * x[1], s * x[0] + c * x[1])


#: Near the extreme of the roll's sideways offset of the tip, the yaw the direction asks can
#: need a little more offset than the roll gives: up to this fraction more counts as the
#: extreme (the candidate is then near, not exact, and the polish does the rest).
ROLL_SLACK = 0.05
#: Below this sine of its angle to the yaw axis an approach leaves the yaw to the position.
NEAR_VERTICAL = 0.05
#: Where the direction leaves the roll free and the start's roll has no pose within the
#: limits, the roll range is scanned outward from it every ROLL_SCAN_RAD, and the edge of the
#: rolls that have one is bisected ROLL_BISECTIONS times (to about 1e-7 rad).
ROLL_SCAN_RAD = math.radians(2.0)
ROLL_BISECTIONS = 18
#: A decomposed pose within this many tolerances of the goal is polished; worse ones dropped.
CANDIDATE_SCORE = 100.0
#: The yaw (fixed by the direction) and a free roll (fixed by the position) are coupled only
#: through the tool axis's tiny lean off the plane (the file's rounding of its axes): a
#: fixed-point iteration settles in two or three rounds. It stops when the roll's cosine and
#: sine change by less than COUPLING_EPS in all (the yaw's next change is smaller by the
#: coupling, ~1e-4 on the SO-101), after COUPLING_ITER rounds at most; the forward check of
#: every answer is what decides.
COUPLING_EPS = 1e-10
COUPLING_ITER = 8
#: The nearest approach that can be taken at a point: the plane's directions are tried every
#: NEAREST_SCAN_RAD, then the edge of the reachable ones is bisected NEAREST_BISECTIONS times
#: (to about 1e-9 rad).
NEAREST_SCAN_RAD = math.radians(0.5)
NEAREST_BISECTIONS = 24
#: ... each direction counting as taken when the tool axis comes within this of it.
NEAREST_APPROACH_TOL_RAD = 1e-4


def _coefficients(f0, f_quarter, f_half) -> tuple[float, float, float]:
    """(c0, c1, c2) of f(r) = c0 + c1 cos r + c2 sin r from f(0), f(pi/2), f(pi)."""
    c0 = (f0 + f_half) / 2.0
    return c0, (f0 - f_half) / 2.0, f_quarter - c0


def _root(a: float, b: float, k: float, sign: float, slack: float):
    """The root x of a cos x + b sin x = k on the ``sign`` branch, or None (a |k| up to
    (1 + slack) times the amplitude counts as the tangent)."""
    r = _hypot(a, b)
    if r < 1e-15:
        return None
    ratio = k / r
    if ratio > 1.0:
        if ratio > 1.0 + slack:
            return None
        ratio = 1.0
    elif ratio < -1.0:
        if ratio < -1.0 - slack:
            return None
        ratio = -1.0
    return _atan2(b, a) + sign * _acos(ratio)


def _clip(ratio: float, slack: float):
    """``ratio`` within [-1, 1], where a ratio up to 1 + ``slack`` in size counts as ±1;
    else None."""
    if ratio > 1.0:
        return 1.0 if ratio <= 1.0 + slack else None
    if ratio < -1.0:
        return -1.0 if ratio >= -1.0 - slack else None
    return ratio


_acos = math.acos
_atan2 = math.atan2
_hypot = math.hypot
_sqrt = math.sqrt
_cos = math.cos
_sin = math.sin
_remainder = math.remainder
_TAU = 2.0 * math.pi


class YawPlanarRoll:
    """The pose closed form of a five-joint chain whose first joint turns the rest about an
    axis u (the base yaw), whose next three axes are parallel to each other and perpendicular
    to u (a planar three-link chain) and whose last joint turns the tool about its axis (the
    SO-101). For a goal (position, direction, and optionally the roll value):

    1. the yaw puts the planar chain's plane where the direction and the target are, and a
       free roll is the one that moves the tip (off the roll axis) onto that plane;
    2. the direction within the plane fixes the sum of the three pitch angles, which fixes
       the wrist point; a two-link solution (two elbow branches) reaches it.

    Everything that does not depend on the goal (the wrist's offsets as functions of the
    roll, the links in the plane) is worked out once per chain, so a solve is scalar
    arithmetic on a few dozen floats. Every candidate within the limits is ranked by its
    distance from the start pose, and the nearest that the chain's own forward kinematics
    puts within both tolerances is the answer. Where none does (a candidate from the edge of
    the roll's reach), the nearest get a few Levenberg-Marquardt steps on the full problem
    and count only if they then meet both tolerances.
    """

    #: Levenberg-Marquardt steps that polish a closed-form candidate that misses.
    POLISH_ITER = 8

    def __init__(self, chain: Chain, roll_index: int, signs, plane_normal) -> None:
        self.chain = chain
        self.roll_index = roll_index
        self.signs = signs               # per pitch joint: +1 if its axis is +v, else -1
        _, axes = chain.tip_and_axes([0.0] * chain.size)
        u = axes[0][:3]
        p0 = axes[0][3:6]
        v0 = plane_normal
        e1 = _cross(v0, u)               # in the plane, across the yaw axis; e2 = u
        self.u, self.p0, self.v0 = u, p0, v0

        def flat(x):
            return (_dot(x, e1), _dot(x, u))

        # The wrist at yaw and pitches 0 and roll r: the tip and the tool axis are a fixed
        # offset turned about the roll axis, so each component is c0 + c1 cos r + c2 sin r.
        samples = []
        for r in (0.0, math.pi / 2.0, math.pi):
            q = [0.0] * chain.size
            q[roll_index] = r
            tx, ty, tz, ax, ay, az = chain.tip_and_tool(q)
            _, joint_axes = chain.tip_and_axes(q)
            samples.append(((tx, ty, tz), (ax, ay, az), [a[3:6] for a in joint_axes[1:4]]))
        p1, p2, p3 = samples[0][2]
        rows = []
        for tip, axis, _ in samples:
            w = flat(_sub(tip, p3))
            h = flat(axis)
            rows.append((_dot(_sub(tip, p0), v0), _dot(axis, v0), w[0], w[1], h[0], h[1]))
        coef = [_coefficients(*(row[k] for row in rows)) for k in range(6)]
        self.lambda_coef, self.along_coef = coef[0], coef[1]
        d1 = flat(_sub(p2, p1))
        d2 = flat(_sub(p3, p2))
        base = flat(_sub(p1, p0))
        # a joint turning by t about its axis s*v turns in-plane vectors by o*s*t
        o = 1.0 if _dot(_turn(v0, 0.1, e1), u) > 0.0 else -1.0
        s1, s2, s3 = signs
        l1, l2 = math.hypot(*d1), math.hypot(*d2)
        lower, upper = chain.lower, chain.upper
        bend0 = math.atan2(d2[1], d2[0]) - math.atan2(d1[1], d1[0])
        # Everything solve() reads, in one tuple: one attribute look-up per call.
        self._hot = (
            *p0, *u, *v0, *e1, *coef[0], *coef[1], *coef[2], *coef[3], *coef[4], *coef[5],
            base[0], base[1], d2[0], d2[1], d1[0], d1[1], l1 * l1 + l2 * l2, 2.0 * l1 * l2,
            bend0, math.cos(bend0), math.sin(bend0), o * s1, o * s2, o * s3,
            tuple(zip(lower, upper)))

    @classmethod
    def for_chain(cls, chain: Chain) -> YawPlanarRoll | None:
        if chain.size != 5 or not all(chain.revolute) or chain.tool_axis is None:
            return None
        if roll_joint(chain) != 4:
            return None
        _, axes = chain.tip_and_axes([0.0] * chain.size)
        u = axes[0][:3]
        v = axes[1][:3]
        if abs(_dot(u, v)) > 1e-9:
            return None
        signs = []
        for i in (1, 2, 3):
            c = _dot(axes[i][:3], v)
            if abs(abs(c) - 1.0) > 1e-9:
                return None
            signs.append(1.0 if c > 0.0 else -1.0)
        return cls(chain, 4, tuple(signs), v)

    def _lambda_tip(self, r: float) -> float:
        c0, c1, c2 = self.lambda_coef
        return c0 + c1 * math.cos(r) + c2 * math.sin(r)

    def _along(self, r: float) -> float:
        c0, c1, c2 = self.along_coef
        return c0 + c1 * math.cos(r) + c2 * math.sin(r)

    def candidates(self, goal: PoseGoal, start) -> list[list[float]]:
        """Every pose of the decomposition within the limits, nearest the start first."""
        return [q for _, q in self._ranked(goal, start)]

    def _ranked(self, goal: PoseGoal, start) -> list[tuple[float, list[float]]]:
        """(squared distance from ``start``, pose) of every candidate within the limits,
        nearest first."""
        direction = goal.approach
        if direction is None:
            return []
        (p0x, p0y, p0z, ux, uy, uz, vx, vy, vz, ex, ey, ez,
         l0, l1, l2, a0, a1, a2, wx0, wx1, wx2, wy0, wy1, wy2, hx0, hx1, hx2, hy0, hy1, hy2,
         bx, by, d2x, d2y, d1x, d1y, ll_sum, ll_two, bend0, cb0, sb0, m1, m2, m3,
         limits) = self._hot
        tx, ty, tz = goal.target
        dx, dy, dz = tx - p0x, ty - p0y, tz - p0z
        t_v = dx * vx + dy * vy + dz * vz
        t_e = dx * ex + dy * ey + dz * ez
        t_u = dx * ux + dy * uy + dz * uz
        gx, gy, gz = direction
        g_v = gx * vx + gy * vy + gz * vz
        g_e = gx * ex + gy * ey + gz * ez
        g_u = gx * ux + gy * uy + gz * uz
        start_roll = start[4]
        cos, sin = _cos, _sin
        # (yaw, roll) pairs. In the plane of yaw y the target's offset off the plane is
        # t_v cos y - t_e sin y, the direction's g_v cos y - g_e sin y.
        pairs = []
        across = _hypot(g_v, g_e)
        if goal.roll_index is not None or across < NEAR_VERTICAL:
            # The roll is given, or the direction hardly fixes the yaw (it is nearly along the
            # yaw axis): the yaws that put the plane through the target at that roll (the
            # start's, where none is given).
            r = goal.roll_rad if goal.roll_index is not None else start_roll
            cr, sr = cos(r), sin(r)
            k = l0 + l1 * cr + l2 * sr
            for sign in (1.0, -1.0):
                yaw = _root(t_v, -t_e, k, sign, 0.0)
                if yaw is not None:
                    pairs.append((yaw, r, cos(yaw), sin(yaw), cr, sr))
        if goal.roll_index is None:
            if across >= NEAR_VERTICAL * 1e-3:
                (yaw_lo, yaw_hi), (roll_lo, roll_hi) = limits[0], limits[4]
                # g_v cos y - g_e sin y = across cos(y - yaw_base), and the roll's offset
                # l1 cos r + l2 sin r = spread cos(r - roll_base): each root is one acos.
                # Angles are carried as (cos, sin) pairs through the iteration.
                cyb, syb = g_v / across, -g_e / across
                spread = _hypot(l1, l2)
                crb, srb = l1 / spread, l2 / spread
                sqrt = _sqrt
                lean = a0 + a1 * cos(start_roll) + a2 * sin(start_roll)
                for yaw_sign in (1.0, -1.0):
                    k = lean / across
                    if not -1.0 <= k <= 1.0:
                        continue
                    h = yaw_sign * sqrt(1.0 - k * k)
                    cy0, sy0 = cyb * k - syb * h, syb * k + cyb * h
                    # the roll shifts the yaw by the lean's change only (~1e-5 rad): a yaw
                    # no turn of which comes near its limits needs no roll
                    if not _fits(_atan2(sy0, cy0), yaw_lo - 1e-3, yaw_hi + 1e-3):
                        continue
                    offset = (t_v * cy0 - t_e * sy0 - l0) / spread
                    for roll_sign in (1.0, -1.0):
                        k = _clip(offset, ROLL_SLACK)
                        if k is None:
                            break
                        h = roll_sign * sqrt(1.0 - k * k)
                        cr, sr = crb * k - srb * h, srb * k + crb * h
                        if not _fits(_atan2(sr, cr), roll_lo - 1e-3, roll_hi + 1e-3):
                            continue
                        cy, sy = cy0, sy0
                        for _ in range(COUPLING_ITER):
                            k = (a0 + a1 * cr + a2 * sr) / across
                            if not -1.0 <= k <= 1.0:
                                cy = None
                                break
                            h = yaw_sign * sqrt(1.0 - k * k)
                            cy, sy = cyb * k - syb * h, syb * k + cyb * h
                            k = _clip((t_v * cy - t_e * sy - l0) / spread, ROLL_SLACK)
                            if k is None:
                                cy = None
                                break
                            h = roll_sign * sqrt(1.0 - k * k)
                            new_cr, new_sr = crb * k - srb * h, srb * k + crb * h
                            # the yaw follows the roll to within the coupling (~1e-4) of
                            # the roll's change: a settled roll is a settled pair
                            settled = (abs(new_cr - cr) + abs(new_sr - sr)) < COUPLING_EPS
                            cr, sr = new_cr, new_sr
                            if settled:
                                break
                        if cy is not None:
                            k = (a0 + a1 * cr + a2 * sr) / across
                            h = yaw_sign * sqrt(max(0.0, 1.0 - k * k))
                            cy, sy = cyb * k - syb * h, syb * k + cyb * h
                            pairs.append((_atan2(sy, cy), _atan2(sr, cr), cy, sy, cr, sr))
        out = []
        s0, s1, s2, s3, s4 = start
        (lo0, hi0), (lo1, hi1), (lo2, hi2), (lo3, hi3), (lo4, hi4) = limits
        fit = _nearest_turn
        atan2 = _atan2
        for yaw, r, cy, sy, cr, sr in pairs:
            # each joint: the turn of it nearest the start that lies within its limits (the
            # yaw and the roll first: they are the same for both bends)
            f0 = fit(yaw, s0, lo0, hi0)
            f4 = None if f0 is None else fit(r, s4, lo4, hi4)
            if f4 is None:
                continue
            ends = (f0 - s0) ** 2 + (f4 - s4) ** 2
            # the target and the direction in the plane (e1 turned by the yaw, u)
            px = t_e * cy + t_v * sy - bx
            py = t_u - by
            fx = g_e * cy + g_v * sy
            fy = g_u
            hx = hx0 + hx1 * cr + hx2 * sr
            hy = hy0 + hy1 * cr + hy2 * sr
            sp = hx * fy - hy * fx
            cp = hx * fx + hy * fy
            psi = atan2(sp, cp)
            norm = _hypot(sp, cp)
            cp /= norm
            sp /= norm
            wx = wx0 + wx1 * cr + wx2 * sr
            wy = wy0 + wy1 * cr + wy2 * sr
            # the wrist: the target less the wrist-to-tip offset turned by the pitch sum
            qx = px - (cp * wx - sp * wy)
            qy = py - (sp * wx + cp * wy)
            cos_bend = (qx * qx + qy * qy - ll_sum) / ll_two
            if cos_bend > 1.0:
                if cos_bend > 1.0 + 1e-12:
                    continue
                cos_bend = 1.0
            elif cos_bend < -1.0:
                if cos_bend < -1.0 - 1e-12:
                    continue
                cos_bend = -1.0
            bend = _acos(cos_bend)
            sin_bend = _sqrt(1.0 - cos_bend * cos_bend)
            wrist_angle = atan2(qy, qx)
            for b, sb in ((bend, sin_bend), (-bend, -sin_bend)) if bend > 1e-12 else (
                    (bend, sin_bend),):
                t2 = b - bend0
                # cos and sin of b - bend0 from those of b and bend0
                c2 = cos_bend * cb0 + sb * sb0
                s2_ = sb * cb0 - cos_bend * sb0
                rx = d1x + c2 * d2x - s2_ * d2y
                ry = d1y + s2_ * d2x + c2 * d2y
                t1 = wrist_angle - atan2(ry, rx)
                f1 = fit(m1 * t1, s1, lo1, hi1)
                f2 = None if f1 is None else fit(m2 * t2, s2, lo2, hi2)
                f3 = None if f2 is None else fit(m3 * (psi - t1 - t2), s3, lo3, hi3)
                if f3 is not None:
                    out.append((ends + (f1 - s1) ** 2 + (f2 - s2) ** 2 + (f3 - s3) ** 2,
                                [f0, f1, f2, f3, f4]))
        if across < NEAR_VERTICAL and goal.roll_index is None:
            # The roll is free here: where the start's roll leaves no pose within the limits,
            # the roll nearest it that does keeps the yaw/roll pair continuous.
            if not any(abs(q[4] - start_roll) <= 1e-9 for _, q in out):
                out += self._nearest_roll(goal, start)
        out.sort(key=_first)
        return out

    def _nearest_roll(self, goal: PoseGoal, start) -> list[tuple[float, list[float]]]:
        """The candidates at the roll values nearest the start's roll, one on each side, at
        which the decomposition has a pose within the limits (for a direction that leaves
        the roll free): the roll range is scanned outward from the start's roll every
        ROLL_SCAN_RAD, and the first step that has a pose is bisected back to the edge."""
        roll_lo, roll_hi = self.chain.lower[self.roll_index], self.chain.upper[self.roll_index]
        start_roll = min(max(start[self.roll_index], roll_lo), roll_hi)
        target, approach, tol, atol = goal.target, goal.approach, goal.tol, goal.approach_tol_rad

        def at(roll: float):
            return self._ranked(PoseGoal(target, approach, self.roll_index, roll, tol, atol),
                                start)

        out = []
        for side, end in ((1.0, roll_hi), (-1.0, roll_lo)):
            inside = start_roll             # the last roll that had no pose
            while side * (end - inside) > 0.0:
                trial = inside + side * min(ROLL_SCAN_RAD, side * (end - inside))
                found = at(trial)
                if found:
                    out += _bisect_edge(trial, found, inside, at, ROLL_BISECTIONS)[1]
                    break
                inside = trial
        return out

    def solve(self, goal: PoseGoal, start) -> PoseSearch:
        """The nearest closed-form pose the chain's forward kinematics puts within both
        tolerances; ``converged`` says whether there is one (a goal the form does not cover,
        such as a position-only one, is not met)."""
        ranked = self._ranked(goal, start)
        result = self._checked(goal, ranked)
        if result.converged:
            return result
        # None meets the goal exactly: polish the nearest that come close.
        problem = _Problem(self.chain, goal)
        near = [q for _, q in ranked if _score_of(problem, q) <= CANDIDATE_SCORE][:2]
        for q in near:
            result.searches += 1
            _search(problem, "dls", problem.clamp(q), self.POLISH_ITER, 1.0, result)
            if result.converged:
                break
        if result.q is None:
            tip, axis, distance, angle, _, _ = problem.evaluate(list(start))
            _keep(problem, result, start, tip, axis, distance, angle)
        return result

    def _checked(self, goal: PoseGoal, ranked) -> PoseSearch:
        """The first of ``ranked`` that the chain's forward kinematics puts within both
        tolerances (``converged``), else the one that comes nearest (None when empty)."""
        result = PoseSearch(False)
        result.iterations = 1            # the decomposition counts as one step
        result.searches = 1
        tip_and_tool = self.chain.tip_and_tool
        gx, gy, gz = goal.target
        bx, by, bz = goal.approach or (0.0, 0.0, 0.0)
        tol, atol = goal.tol, goal.approach_tol_rad
        best = math.inf
        for _, q in ranked:
            tx, ty, tz, ax, ay, az = tip_and_tool(q)
            distance = math.sqrt((tx - gx) ** 2 + (ty - gy) ** 2 + (tz - gz) ** 2)
            cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
            angle = _atan2(math.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)
            score = max(distance / tol, angle / atol)
            if score < best:
                best = score
                result.q, result.tip, result.axis = tuple(q), (tx, ty, tz), (ax, ay, az)
                result.error, result.approach_error = distance, angle
                result._score = score
                if score <= 1.0:
                    result.converged = True
                    break
        return result

    def nearest_in_plane(self, goal: PoseGoal, start) -> PoseSearch | None:
        """With the tip exactly at the goal's target, the tool axis nearest the goal's
        direction among those in the vertical plane through the root and the target (the
        plane a free roll lets the arm's plane take): a pose within the position tolerance
        whose ``approach_error`` is the least found, or None when no direction of that plane
        can be taken there (or a roll is given).

        The plane's directions are scanned every NEAREST_SCAN_RAD (each one solved exactly),
        and the edge of the reachable ones next to the best is then found by bisection.
        """
        if goal.roll_index is not None or goal.approach is None:
            return None
        target, wanted = goal.target, goal.approach

        def attempt(pitch: float):
            # a tight angle: the edge found is that of the directions taken exactly
            trial = PoseGoal(target, approach_from_pitch(self.chain, target, pitch), None, None,
                             goal.tol, min(goal.approach_tol_rad, NEAREST_APPROACH_TOL_RAD))
            found = self._checked(trial, self._ranked(trial, start))
            if not found.converged:
                return None
            return found

        count = int(round(2.0 * math.pi / NEAREST_SCAN_RAD))
        pitches = [-math.pi + k * 2.0 * math.pi / count for k in range(count)]
        off = [angle_between(approach_from_pitch(self.chain, target, p), wanted)
               for p in pitches]
        feasible = [attempt(p) is not None for p in pitches]
        if not any(feasible):
            return None
        best = min((k for k in range(count) if feasible[k]), key=off.__getitem__)
        pitch = pitches[best]
        # the neighbour towards the goal, if it cannot be taken: the edge lies between them
        for step in (1, -1):
            k = (best + step) % count
            if not feasible[k] and off[k] < off[best]:
                beyond = pitches[best] + step * 2.0 * math.pi / count
                pitch, _ = _bisect_edge(pitches[best], True, beyond, attempt, NEAREST_BISECTIONS)
                break
        found = attempt(pitch)
        found.approach_error = angle_between(found.axis, wanted)
        # at the edge of what it can take, the arm may still be within the goal's tolerance
        found.converged = found.approach_error <= goal.approach_tol_rad
        return found

def nearest_approach(chain: Chain, goal: PoseGoal, start, closed, found: PoseSearch):
    """With the tip at the goal's target (within its tolerance), the tool axis nearest the
    goal's direction that the arm can take there, as a PoseSearch (``approach_error`` against
    the goal; ``converged`` when that is within the goal's tolerance after all), or None when
    none was found.

    On a chain with the closed form the directions of the vertical plane through the target
    are searched (see :meth:`YawPlanarRoll.nearest_in_plane`); elsewhere, or where that finds
    none, the position alone is solved from ``found`` (the pose that came nearest to both),
    which keeps its tool axis as near as the position allows: a direction the arm can take
    there, not proven the nearest one.
    """
    if closed is not None:
        near = closed.nearest_in_plane(goal, start)
        if near is not None:
            return near
    if found.q is None or goal.approach is None:
        return None
    position = PoseGoal(goal.target, None, goal.roll_index, goal.roll_rad, goal.tol,
                        goal.approach_tol_rad)
    problem = _Problem(chain, position)
    result = PoseSearch(False)
    _search(problem, "dls", problem.clamp(found.q), NEAREST_POSITION_ITER, 1.0, result)
    if not result.converged:
        return None
    tip = chain.tip_position(result.q)
    result.tip = tip
    result.axis = tool_axis(chain, result.q)
    result.approach_error = angle_between(result.axis, goal.approach)
    result.converged = result.approach_error <= goal.approach_tol_rad
    result.iterations += found.iterations
    result.searches = found.searches + 1
    return result


#: Damped least-squares steps that bring the tip onto a target from the pose nearest a
#: pose goal, when naming the nearest approach (see :func:`nearest_approach`).
NEAREST_POSITION_ITER = 200


def _first(item):
    return item[0]


def _score_of(problem: _Problem, q) -> float:
    tip, axis, distance, angle, _, _ = problem.evaluate(q)
    return problem.score(distance, angle)
