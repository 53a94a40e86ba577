"""``ccd``: cyclic coordinate descent, joint by joint from the tip inward.

Position goals: each joint turned about its own axis by ``g`` times the angle that points the
tip at the target (:func:`position_sweep`); one iteration is one sweep over the chain.

Pose goals: each joint turned to where the weighted sum |target − tip|² + w²|goal − tool
axis|² is least, in closed form (:func:`pose_sweep`, the reference of the chain's generated
``ccd_sweep``), and after every PATTERN_EVERY-th sweep a pattern move (see PATTERN_LIMIT).
Full-orientation goals: the same with the tool axis's term summed over the three axes of the
tip frame (:func:`frame_sweep`), and the same pattern moves.
"""

from __future__ import annotations

import math

from ..goals.position import AXES
from .base import Method

_atan2 = math.atan2
_cos = math.cos
_sin = math.sin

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


class CCD(Method):
    """Cyclic coordinate descent (see the module docstring)."""

    name = "ccd"
    gain = 1.0
    max_iter = 1000
    pose_gain = 1.0
    #: Its progress on each part of a pose goal follows the part's share of the gradient: at
    #: the full reach the tool axis takes it all and the tip crawls the last millimetres (0.03,
    #: 0.1, 0.3, 1 and 3 tried on 100 SO-101 goals; 0.1 met the most, and fastest).
    pose_weight = 0.1
    #: Full orientations: 0.1, 0.3 and 1 tried on 30 random reachable goals of the UR10 and of
    #: Unitree's Z1 each (from rest, 0.1 mm and 0.1°); 0.3 met all 60, 0.1 and 1 missed some.
    orientation_weight = 0.3
    #: With pattern moves it makes its progress in few sweeps or not at all, and the ranked
    #: restarts then cost less than the crawl: on 300 SO-101 pose goals from the zero pose, at
    #: 12, 8, 6, 5 steps the median took 1.76, 1.61, 1.53, 1.50 ms (every goal met).
    pose_stall_window = 6
    #: First order: its searches end near the goal but short of it, and a hop gets there.
    pose_hops = True
    reads = AXES

    def position_stepper(self, problem, gain):
        return position_sweep(problem.chain, problem.target, gain)

    def pose_stepper(self, problem, gain):
        goal = problem.goal
        target, direction = goal.target, goal.approach
        w2 = problem.weight * problem.weight
        # the generated sweep and trial have the chain's limits written in: not for a roll
        # goal's
        compiled = problem.newton_step is not None
        sweep = problem.code.ccd_sweep if compiled else None
        pattern_trial = problem.code.pattern_trial if compiled else None
        cost, clamp, tip_and_tool = problem.cost, problem.clamp, problem.chain.tip_and_tool
        start_factor = 2.0                # the pattern move's factor that served last

        def step(q, state, steps):
            nonlocal start_factor
            tip, axis, axes = state[2], state[3], state[9]
            if sweep is not None:
                swept, carried_tip, carried_axis = sweep(q, tip, axes, axis, target, direction,
                                                         w2, gain)
            else:
                swept, carried_tip, carried_axis = pose_sweep(problem, q, tip, axes, axis, gain)
            leap = None
            if direction is not None and (steps + 1) % PATTERN_EVERY == 0:
                delta = [b - a for a, b in zip(q, swept)]
                if pattern_trial is not None:
                    def trial_of(factor):
                        return pattern_trial(swept, delta, factor, target, direction, w2)
                else:
                    def trial_of(factor):
                        trial = clamp([v + factor * d for v, d in zip(swept, delta)])
                        out = tip_and_tool(trial)
                        return cost(out, out[3:]), trial
                leap, start_factor = pattern_move(trial_of, cost(carried_tip, carried_axis),
                                                  start_factor)
            return (swept if leap is None else leap), None

        return step


    def orientation_stepper(self, problem, gain):
        w2 = 0.5 * problem.weight * problem.weight
        cost, clamp, tip_frame = problem.cost, problem.clamp, problem.code.tip_frame
        start_factor = 2.0                # the pattern move's factor that served last

        def step(q, state, steps):
            nonlocal start_factor
            swept, tip, rotation = frame_sweep(problem, q, state[2], state[9], state[3], w2,
                                               gain)
            if (steps + 1) % PATTERN_EVERY:
                return swept, None
            delta = [b - a for a, b in zip(q, swept)]

            def trial_of(factor):
                trial = clamp([v + factor * d for v, d in zip(swept, delta)])
                frame = tip_frame(trial)
                return cost(frame[:3], frame[3:]), trial

            leap, start_factor = pattern_move(trial_of, cost(tip, rotation), start_factor)
            return (swept if leap is None else leap), None

        return step


def pattern_move(trial_of, best: float, factor: float):
    """A pattern move after a sweep: ``trial_of(f)`` is ``(cost, pose)`` of the sweep's change
    taken f times over; the factor that served last time (``factor``) first, then doubling
    while it pays, or halving (to 2) until one does. Returns (the pose taken or None, the
    factor to start from next time)."""
    leap, growing = None, None
    start = factor
    while 2.0 <= factor <= PATTERN_LIMIT:
        # a trial needs the tip and the tool axis (or frame) only: the chain's tip-inward
        # pass (the joint axes are worked out for the one taken)
        trial_cost, trial = trial_of(factor)
        if trial_cost < best:
            best, leap, start = trial_cost, trial, factor
            if growing is False:
                break
            growing = True
            factor *= 2.0
        elif growing:
            break
        else:
            growing = False
            factor /= 2.0
    return leap, start


def frame_sweep(problem, q, tip, axes, rotation, w2: float, gain: float):
    """One CCD sweep on a full-orientation goal from pose ``q`` (whose tip, joint axes and
    rotation are given), from the tip inward: each joint turned to where |target − tip|² +
    w2·Σ|g_j − c_j|² is least (c_j the tip frame's axes, g_j the goal's), in closed form as in
    :func:`pose_sweep`, the rotation's three axes turned with each joint. Returns the new pose,
    its tip and its rotation (row-major)."""
    goal = problem.goal
    # the frame's axes (the columns of R) and the goal's
    pairs = [([rotation[j], rotation[3 + j], rotation[6 + j]],
              (goal.rotation[j], goal.rotation[3 + j], goal.rotation[6 + j])) for j in range(3)]
    q, tip = _sweep(problem, q, tip, axes, pairs, w2, gain)
    c = [axis for axis, _ in pairs]
    return q, tip, (c[0][0], c[1][0], c[2][0], c[0][1], c[1][1], c[2][1],
                    c[0][2], c[1][2], c[2][2])


def _sweep(problem, q, tip, axes, pairs, w2: float, gain: float):
    """The sweep of :func:`pose_sweep` and :func:`frame_sweep` over the direction ``pairs``
    ([present direction, turned in place], goal direction), their term weighted by ``w2``:
    (new pose, its tip)."""
    tx, ty, tz = tip
    gx, gy, gz = problem.goal.target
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
        big_a = bx * rx + by * ry + bz * rz - kb * kr
        big_b = bx * (ky * rz - kz * ry) + by * (kz * rx - kx * rz) + bz * (kx * ry - ky * rx)
        for (ax, ay, az), (dx, dy, dz) in pairs:
            ka = kx * ax + ky * ay + kz * az
            kd = kx * dx + ky * dy + kz * dz
            big_a += w2 * (dx * ax + dy * ay + dz * az - kd * ka)
            big_b += w2 * (dx * (ky * az - kz * ay) + dy * (kz * ax - kx * az)
                           + dz * (kx * ay - ky * ax))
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
        for axis, _ in pairs:
            ax, ay, az = axis
            k = (kx * ax + ky * ay + kz * az) * (1.0 - c)
            axis[0] = ax * c + (ky * az - kz * ay) * s + kx * k
            axis[1] = ay * c + (kz * ax - kx * az) * s + ky * k
            axis[2] = az * c + (kx * ay - ky * ax) * s + kz * k
    return q, (tx, ty, tz)


def position_sweep(chain, target, gain: float):
    """The CCD step for one search on a position goal, ``step(q, state, steps) -> (new,
    None)``: one sweep from the tip inward, from the tip and the joint axes of the state.

    A joint's axis and position do not depend on the joints after it, so one forward pass
    gives every axis; only the tip moves as the sweep goes inward, and it is turned with
    each joint (Rodrigues) instead of recomputed.
    """
    gx, gy, gz = target
    lower, upper = chain.lower, chain.upper
    atan2, cos, sin = _atan2, _cos, _sin

    def step(q, state, steps):
        tx, ty, tz = state[8]
        axes = state[9]
        q = list(q)
        for i in range(len(q) - 1, -1, -1):
            wx, wy, wz, px, py, pz, revolute = axes[i]
            if not revolute:
                delta = gain * (wx * (gx - tx) + wy * (gy - ty) + wz * (gz - tz))
                new = q[i] + delta
                new = lower[i] if new < lower[i] else upper[i] if new > upper[i] else new
                delta = new - q[i]
                q[i] = new
                tx += wx * delta
                ty += wy * delta
                tz += wz * delta
                continue
            ax, ay, az = tx - px, ty - py, tz - pz
            bx, by, bz = gx - px, gy - py, gz - pz
            wa = wx * ax + wy * ay + wz * az
            wb = wx * bx + wy * by + wz * bz
            sin_t = (wx * (ay * bz - az * by) + wy * (az * bx - ax * bz)
                     + wz * (ax * by - ay * bx))
            cos_t = ax * bx + ay * by + az * bz - wa * wb
            if sin_t == 0.0 and cos_t == 0.0:
                continue                  # tip or target on the axis: this joint cannot help
            new = q[i] + gain * atan2(sin_t, cos_t)
            new = lower[i] if new < lower[i] else upper[i] if new > upper[i] else new
            delta = new - q[i]
            if delta == 0.0:
                continue
            q[i] = new
            c, s = cos(delta), sin(delta)
            # a turned about w by delta: a c + (w × a) s + w (w·a)(1 − c)
            k = wa * (1.0 - c)
            tx = px + ax * c + (wy * az - wz * ay) * s + wx * k
            ty = py + ay * c + (wz * ax - wx * az) * s + wy * k
            tz = pz + az * c + (wx * ay - wy * ax) * s + wz * k
        return q, None

    return step


def pose_sweep(problem, q, tip, axes, axis, gain: float):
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
    if goal.approach is None:
        q, tip = _sweep(problem, q, tip, axes, (), 0.0, gain)
        return q, tip, (0.0, 0.0, 0.0)
    pairs = [(list(axis), goal.approach)]
    q, tip = _sweep(problem, q, tip, axes, pairs, problem.weight * problem.weight, gain)
    ax, ay, az = pairs[0][0]
    return q, tip, (ax, ay, az)
