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
descent, joint by joint from the tip inward; ``dls`` as Levenberg-Marquardt with accepted steps
only), each from the start pose and then from the chain's restart seeds after a stall.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidTargetError, KinematicsError
from .chain import Chain
from .checks import check_point
from .constants import (APPROACH_TOLERANCE_RAD, MAX_STEP_RAD, PINV_RCOND, STALL_IMPROVEMENT,
                        STALL_WINDOW)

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
    """The stacked residual and Jacobian of one goal on one chain."""

    def __init__(self, chain: Chain, goal: PoseGoal) -> None:
        self.chain = chain
        self.goal = goal
        self.weight = max(chain.reach, 1e-12)
        lower, upper = list(chain.lower), list(chain.upper)
        if goal.roll_index is not None:
            lower[goal.roll_index] = upper[goal.roll_index] = goal.roll_rad
        self.lower, self.upper = lower, upper
        self.revolute = chain.revolute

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

    def score(self, distance: float, angle: float) -> float:
        """Both errors against their tolerances; at most 1 is converged."""
        return max(distance / self.goal.tol, angle / self.goal.approach_tol_rad)

    def free_columns(self, q, rows, e) -> np.ndarray:
        """The Jacobian with the columns of joints held on a limit (or fixed) zeroed: a joint
        on a limit that the descent direction pushes further out does not move."""
        gradient = rows.T @ e
        out = rows
        for i, (v, lo, hi) in enumerate(zip(q, self.lower, self.upper)):
            if lo == hi or (gradient[i] < 0.0 and v <= lo) or (gradient[i] > 0.0 and v >= hi):
                if out is rows:
                    out = rows.copy()
                out[:, i] = 0.0
        return out

    def take(self, q, step) -> list[float]:
        """q + step with revolute steps capped at MAX_STEP_RAD, clamped into the limits."""
        biggest = max((abs(d) for d, r in zip(step, self.revolute) if r), default=0.0)
        scale = MAX_STEP_RAD / biggest if biggest > MAX_STEP_RAD else 1.0
        return self.clamp([v + d * scale for v, d in zip(q, step)])


def _step_direction(method: str, rows, e, gain: float) -> np.ndarray:
    if method == "transpose":
        g = rows.T @ e
        f = rows @ g
        den = float(f @ f)
        return g * (gain * float(e @ f) / den) if den > 0.0 else g * 0.0
    if method == "jacobian" and rows.shape[1] == 6:
        try:
            if abs(np.linalg.det(rows)) > 1e-9 * np.prod(np.linalg.norm(rows, axis=0)):
                return np.linalg.solve(rows, gain * e)
        except np.linalg.LinAlgError:
            pass
    return np.linalg.pinv(rows, rcond=PINV_RCOND) @ (gain * e)


def run(chain: Chain, goal: PoseGoal, method: str, start, max_iter: int, gain: float,
        keep_path: bool = False, seeds=None) -> PoseSearch:
    """Searches from ``start`` and then each of ``seeds`` (default: the chain's restart
    seeds) until the goal is met within both tolerances or ``max_iter`` iterations are spent.

    ``method``: one of ``ccd``, ``jacobian``, ``pinv``, ``transpose``, ``dls``.
    """
    problem = _Problem(chain, goal)
    result = PoseSearch(keep_path)
    order = [start] + list(chain.seeds if seeds is None else seeds)
    for seed in order:
        if result.iterations >= max_iter:
            break
        result.searches += 1
        q = problem.clamp(seed)
        if result.path is not None:
            result.path.append(tuple(q))
        _search(problem, method, q, max_iter - result.iterations, gain, result)
        if result.converged:
            break
    return result


def _keep(problem: _Problem, result: PoseSearch, q, tip, axis, distance, angle) -> float:
    score = problem.score(distance, angle)
    if score < result._score:
        result._score = score
        result.q, result.tip, result.axis = tuple(q), tip, axis
        result.error, result.approach_error = distance, angle
        result.converged = score <= 1.0
    return score


def _search(problem: _Problem, method: str, q, budget: int, gain: float,
            result: PoseSearch) -> None:
    tip, axis, distance, angle, e, rows = problem.evaluate(q)
    score = _keep(problem, result, q, tip, axis, distance, angle)
    history = [score]
    lam = 1e-3 * problem.weight ** 2
    used = 0
    while used < budget and score > 1.0:
        used += 1
        result.iterations += 1
        if method == "ccd":
            q = list(q)
            for i in range(len(q) - 1, -1, -1):
                if problem.lower[i] == problem.upper[i]:
                    continue
                column = rows[:, i]
                norm = float(column @ column)
                if norm > 0.0:
                    q[i] += gain * float(column @ e) / norm
                    q = problem.clamp(q)
                    tip, axis, distance, angle, e, rows = problem.evaluate(q)
        elif method == "dls":
            free = problem.free_columns(q, rows, e)
            gram = free.T @ free
            rhs = free.T @ e
            accepted = False
            while lam < 1e12 * problem.weight ** 2:
                step = np.linalg.solve(gram + lam * np.eye(len(q)), rhs)
                trial = problem.take(q, gain * step)
                t_tip, t_axis, t_dist, t_angle, t_e, t_rows = problem.evaluate(trial)
                if float(t_e @ t_e) < float(e @ e):
                    q, tip, axis, distance, angle, e, rows = (trial, t_tip, t_axis, t_dist,
                                                              t_angle, t_e, t_rows)
                    lam = max(lam / 3.0, 1e-12 * problem.weight ** 2)
                    accepted = True
                    break
                lam *= 4.0
            if not accepted:
                break                    # a minimum inside the limits: stalled
        else:
            free = problem.free_columns(q, rows, e)
            q = problem.take(q, _step_direction(method, free, e, gain))
            tip, axis, distance, angle, e, rows = problem.evaluate(q)
        if result.path is not None:
            result.path.append(tuple(q))
        score = _keep(problem, result, q, tip, axis, distance, angle)
        history.append(score)
        if len(history) > STALL_WINDOW and \
                min(history[-STALL_WINDOW:]) > (1.0 - STALL_IMPROVEMENT) * min(
                    history[:-STALL_WINDOW]):
            break


# -- the closed form: a base yaw, three parallel pitch joints, a roll joint ---------------------

def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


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


def _rotate2(x, angle: float):
    c, s = math.cos(angle), math.sin(angle)
    return (c * x[0] - s * x[1], s * x[0] + c * x[1])


#: The roll that moves the tip onto the plane is found with the yaw of the start's roll; near
#: the roll's extreme the other yaw can ask a little more than the offset gives: up to this
#: fraction more counts as the extreme (the polish then does the rest).
ROLL_SLACK = 0.05
#: Below this sine of its angle to the yaw axis an approach leaves the yaw to the position.
NEAR_VERTICAL = 0.05
#: A decomposed pose within this many tolerances of the goal is polished; worse ones dropped.
CANDIDATE_SCORE = 100.0


class YawPlanarRoll:
    """The pose closed form of a five-joint chain whose first joint turns the rest about an
    axis u (the base yaw), whose next three axes are parallel to each other and perpendicular
    to u (a planar three-link chain) and whose last joint turns the tool about its axis (the
    SO-101). For a goal (position, direction, and optionally the roll value):

    1. the yaw puts the planar chain's plane where the direction and the target are, and a
       free roll is the one that moves the tip (off the roll axis) onto that plane;
    2. the direction within the plane fixes the sum of the three pitch angles, which fixes
       the wrist point; a two-link solution (two elbow branches) reaches it.

    Every candidate within the limits is ranked by its distance from the start pose; the
    nearest gets a few Levenberg-Marquardt steps on the full problem to wipe out the rounding
    of the decomposition, and is kept only if it then meets both tolerances.
    """

    #: Levenberg-Marquardt steps that polish a closed-form candidate.
    POLISH_ITER = 8

    def __init__(self, chain: Chain, roll_index: int, signs, plane_normal) -> None:
        self.chain = chain
        self.roll_index = roll_index
        self.signs = signs               # per pitch joint: +1 if its axis is +v, else -1
        self.v0 = plane_normal           # the pitch axes' direction at yaw 0
        _, axes = chain.tip_and_axes([0.0] * chain.size)
        self.u = axes[0][:3]
        self.p0 = axes[0][3:6]
        self.side = _cross(self.u, self.v0)
        # λ_tip(r) and a_v(r) (the tip's and the tool axis's components along v) are
        # c0 + c1 cos r + c2 sin r: a fixed offset turned about the roll axis, projected.
        samples = [self._reference(r) for r in (0.0, math.pi / 2.0, math.pi)]
        lam = [_dot(_sub(tip, self.p0), self.v0) for _, tip, _ in samples]
        along = [_dot(axis, self.v0) for _, _, axis in samples]
        self.lambda_coef = ((lam[0] + lam[2]) / 2.0, (lam[0] - lam[2]) / 2.0,
                            lam[1] - (lam[0] + lam[2]) / 2.0)
        self.along_coef = ((along[0] + along[2]) / 2.0, (along[0] - along[2]) / 2.0,
                           along[1] - (along[0] + along[2]) / 2.0)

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

    def _reference(self, roll: float):
        """(axis points of the pitch joints, tip, tool axis) at yaw and pitches 0, roll r."""
        q = [0.0, 0.0, 0.0, 0.0, roll]
        tip, axes = self.chain.tip_and_axes(q)
        point = self.chain.axis_point(q)
        return [a[3:6] for a in axes[1:4]], tip, _sub(point, tip)

    def _lambda_tip(self, r: float) -> float:
        c0, c1, c2 = self.lambda_coef
        return c0 + c1 * math.cos(r) + c2 * math.sin(r)

    def _along(self, r: float) -> float:
        c0, c1, c2 = self.along_coef
        return c0 + c1 * math.cos(r) + c2 * math.sin(r)

    def _yaws_for_position(self, target, lam: float) -> list[float]:
        # (T − p0)·v(θ) with v(θ) = v0 turned about u: cos θ (T·v0) + sin θ (T·(u × v0)).
        d = _sub(target, self.p0)
        return _cos_sin_roots(_dot(d, self.v0), _dot(d, self.side), lam)

    def _yaws_for_direction(self, direction, along: float) -> list[float]:
        return _cos_sin_roots(_dot(direction, self.v0), _dot(direction, self.side), along)

    def candidates(self, goal: PoseGoal, start) -> list[list[float]]:
        """Every pose of the decomposition within the limits, nearest the start first."""
        chain = self.chain
        target, direction = goal.target, goal.approach
        across = (math.inf if direction is None else
                  math.hypot(_dot(direction, self.v0), _dot(direction, self.side)))
        pairs = []                       # (yaw, roll)
        rolls = [goal.roll_rad] if goal.roll_index is not None else None
        if across < NEAR_VERTICAL or rolls is not None or direction is None:
            # The direction hardly fixes the yaw (it is nearly along the yaw axis), or the
            # roll is given: the yaw that puts the plane through the target.
            for r in rolls or [start[4]]:
                for yaw in self._yaws_for_position(target, self._lambda_tip(r)):
                    pairs.append((yaw, r))
        if direction is not None and across >= NEAR_VERTICAL * 1e-3:
            c0, c1, c2 = self.lambda_coef
            for yaw in self._yaws_for_direction(direction, self._along(start[4])):
                lam = _dot(_sub(target, self.p0), _turn(self.u, yaw, self.v0))
                for r in (rolls or _cos_sin_roots(c1, c2, lam - c0, ROLL_SLACK)):
                    # the direction's yaw shifts a little with the roll (a_v(r)): once more
                    for again in self._yaws_for_direction(direction, self._along(r)):
                        if abs(math.remainder(again - yaw, 2.0 * math.pi)) < 0.1:
                            yaw = again
                    pairs.append((yaw, r))
        lower, upper = chain.lower, chain.upper
        out = []
        for yaw, roll in pairs:
            # a yaw or roll no turn of which lies within its limits needs no planar solve
            if _fits(yaw, lower[0], upper[0]) and _fits(roll, lower[4], upper[4]):
                out.extend(self._planar(target, direction, yaw, roll))
        inside = []
        for q in out:
            fitted = []
            for v, lo, hi, s in zip(q, lower, upper, start):
                # the nearest turn of v (by whole turns) to the start that lies within limits
                v = s + math.remainder(v - s, 2.0 * math.pi)
                for w in (v, v - 2.0 * math.pi, v + 2.0 * math.pi):
                    if lo - 1e-9 <= w <= hi + 1e-9:
                        fitted.append(min(max(w, lo), hi))
                        break
                else:
                    break
            if len(fitted) == len(q):
                inside.append(fitted)
        # Keep the ones that nearly meet the goal (the polish does the rest), nearest first.
        problem = _Problem(chain, goal)
        near = []
        for q in inside:
            tip = chain.tip_position(q)
            distance = math.dist(tip, target)
            angle = 0.0 if direction is None else angle_between(
                _sub(chain.axis_point(q), tip), direction)
            if problem.score(distance, angle) <= CANDIDATE_SCORE:
                near.append(q)
        near.sort(key=lambda q: sum((a - b) ** 2 for a, b in zip(q, start)))
        return near

    def _planar(self, target, direction, yaw: float, roll: float) -> list[list[float]]:
        points, tip0, axis0 = self._reference(roll)
        u, v = self.u, self.v0
        p1, p2, p3 = points
        # Into the yaw-0 frame: turn the target and the direction back about u through p0.
        local = _turn(u, -yaw, _sub(target, self.p0))
        local = (local[0] + self.p0[0], local[1] + self.p0[1], local[2] + self.p0[2])
        e1 = _cross(v, u)                # in-plane basis: e1, e2 = u
        e2 = u

        def flat(x):
            return (_dot(x, e1), _dot(x, e2))

        def angle_of(x) -> float:
            return math.atan2(x[1], x[0])

        if direction is None:
            return []
        # Angles below are in the plane's basis (e1, e2); a joint turning by θ about its axis
        # s·v turns in-plane vectors by o·s·θ (o: whether a turn about v carries e1 to e2).
        want = flat(_turn(u, -yaw, direction))
        have = flat(axis0)
        psi = math.atan2(have[0] * want[1] - have[1] * want[0],
                         have[0] * want[0] + have[1] * want[1])
        d1 = flat(_sub(p2, p1))
        d2 = flat(_sub(p3, p2))
        w = _rotate2(flat(_sub(tip0, p3)), psi)
        goal = flat(_sub(local, p1))
        wrist = (goal[0] - w[0], goal[1] - w[1])
        l1, l2 = math.hypot(*d1), math.hypot(*d2)
        cos_bend = (wrist[0] ** 2 + wrist[1] ** 2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        if abs(cos_bend) > 1.0 + 1e-12:
            return []
        bend = math.acos(max(-1.0, min(1.0, cos_bend)))
        o = 1.0 if _dot(_turn(v, 0.1, e1), e2) > 0.0 else -1.0
        s1, s2, s3 = self.signs
        out = []
        for b in ((bend, -bend) if bend > 1e-12 else (bend,)):
            t2 = b - (angle_of(d2) - angle_of(d1))
            reach = _rotate2(d2, t2)
            t1 = angle_of(wrist) - angle_of((d1[0] + reach[0], d1[1] + reach[1]))
            t3 = psi - t1 - t2
            out.append([yaw, o * s1 * t1, o * s2 * t2, o * s3 * t3, roll])
        return out

    def solve(self, goal: PoseGoal, start) -> PoseSearch:
        """The nearest closed-form pose, polished; ``converged`` says whether it meets both
        tolerances (a goal it does not cover, such as a position-only one, is not met)."""
        result = PoseSearch(False)
        problem = _Problem(self.chain, goal)
        for q in self.candidates(goal, list(start))[:2]:
            result.searches += 1
            _search(problem, "dls", problem.clamp(q), self.POLISH_ITER, 1.0, result)
            if result.converged:
                break
        if result.q is None:
            tip, axis, distance, angle, _, _ = problem.evaluate(list(start))
            _keep(problem, result, start, tip, axis, distance, angle)
        # the decomposition itself counts as one step (as the position closed form's does)
        result.iterations += 1
        return result
