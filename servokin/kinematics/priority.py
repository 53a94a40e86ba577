"""What a full-orientation goal gets when it cannot be met in full: one part met first and
the other as nearly as the arm allows with it held (task priorities, as placo's hard and soft
tasks), or a weighted compromise of the two (task weights, as mink's).

Priorities (:func:`prioritized`): the primary task's rows (the position's three, or the
orientation's three) are met, and the secondary's error is lowered only in the null space of
the primary's Jacobian (the classic task-priority step of Nakamura and of Siciliano and
Slotine):

    Δq = J₁⁺e₁ + N₁ (J₂N₁)⁺ (e₂ − J₂J₁⁺e₁),   N₁ = I − J₁⁺J₁,

both pseudo-inverses damped, joints held on a limit that a step pushes further (their columns
zeroed), each step accepted only where it keeps the primary within its tolerance (or brings it
nearer) and lowers the secondary. Weights (:func:`weighted`): Levenberg-Marquardt on
wp²|e_p|² + wo²|ω|², ω the rotation vector to the goal orientation.

Both are local searches from several seeds (the caller's poses, then the chain's probe poses
nearest the goal), numpy on the 6 x n Jacobian: they run only where the fast searches have
found the goal cannot be met, so "nearest" means the nearest found.
"""

from __future__ import annotations

import math

import numpy as np

from .chain import Chain
from .goals.frame import FrameGoal, ranked_frame_seeds, rotation_angle
from .rotations import rotation_vector, times, transposed
from .search import Search

#: The parts of a full-orientation goal, in the names results use.
POSITION = "position"
ORIENTATION = "orientation"
WEIGHTED = "weighted"
PRIORITIES = (POSITION, ORIENTATION)

#: Seeds a prioritized or weighted search starts from: the caller's, then this many of the
#: chain's probe poses nearest the goal.
PRIORITY_SEEDS = 8
#: Steps per seed at most, and the relative gain of the secondary error under which a search
#: stops.
PRIORITY_ITER = 200
PRIORITY_REL_GAIN = 1e-9
#: Corrector steps (the primary alone) after each step of the second phase.
CORRECTIONS = 2
#: Damping of both pseudo-inverses, relative to the largest squared singular value.
PRIORITY_DAMPING = 1e-8


def _errors(chain: Chain, goal: FrameGoal, q):
    """(tip, rotation, position residual (3,), rotation vector (3,), Jacobian (6, n))."""
    code = chain.frame_code
    tip, axes, rotation = code.tip_axes_and_frame(q)
    tx, ty, tz = tip
    columns = []
    for wx, wy, wz, px, py, pz, revolute in axes:
        if revolute:
            dx, dy, dz = tx - px, ty - py, tz - pz
            columns.append((wy * dz - wz * dy, wz * dx - wx * dz, wx * dy - wy * dx,
                            wx, wy, wz))
        else:
            columns.append((wx, wy, wz, 0.0, 0.0, 0.0))
    position = np.array(goal.target) - np.array(tip)
    omega = np.array(rotation_vector(times(goal.rotation, transposed(rotation))))
    return tip, rotation, position, omega, np.array(columns).T


def _damped_pinv(matrix: np.ndarray) -> np.ndarray:
    """Aᵀ(AAᵀ + λI)⁻¹, λ a tiny fraction of the largest squared singular value: the
    pseudo-inverse, bounded where A is rank deficient."""
    gram = matrix @ matrix.T
    scale = float(np.trace(gram)) or 1.0
    return matrix.T @ np.linalg.inv(gram + PRIORITY_DAMPING * scale * np.eye(len(gram)))


def _held(q, lower, upper, step) -> np.ndarray:
    """Per joint, whether a step pushes it past the limit it rests on (or it is fixed)."""
    return np.array([lo == hi or (d < 0.0 and v <= lo) or (d > 0.0 and v >= hi)
                     for v, lo, hi, d in zip(q, lower, upper, step)])


def _priority_step(q, lower, upper, e1, j1, e2, j2):
    """The task-priority step from ``q``, joints pushed past a limit held (recomputed without
    them, up to n times)."""
    n = len(q)
    held = np.zeros(n, dtype=bool)
    step = np.zeros(n)
    for _ in range(n + 1):
        a1, a2 = j1.copy(), j2.copy()
        a1[:, held] = 0.0
        a2[:, held] = 0.0
        p1 = _damped_pinv(a1)
        first = p1 @ e1
        null = np.eye(n) - p1 @ a1
        step = first + null @ (_damped_pinv(a2 @ null) @ (e2 - a2 @ first))
        step[held] = 0.0
        more = _held(q, lower, upper, step) & ~held
        if not more.any():
            break
        held |= more
    return step


def _measure(primary: str, distance: float, angle: float) -> tuple[float, float]:
    """(primary error, secondary error) of a pose."""
    return (distance, angle) if primary == POSITION else (angle, distance)


def _seeds(chain: Chain, goal: FrameGoal, seeds) -> list:
    ranked = ranked_frame_seeds(chain, goal, PRIORITY_SEEDS)
    return [list(s) for s in (*seeds, *ranked) if s is not None]


def prioritized(chain: Chain, goal: FrameGoal, seeds, primary: str = POSITION) -> Search:
    """The pose that meets the ``primary`` part of ``goal`` (the position or the orientation)
    and comes nearest it on the other, by the task-priority search from every seed (see the
    module docstring): from each seed the primary part is met first (damped least squares on
    its rows alone), then the secondary lowered in its null space.

    Parameters
    ----------
    chain : Chain
    goal : FrameGoal
    seeds : sequence of poses (or None)
        Where the searches start, before the chain's probe poses nearest the goal.
    primary : str
        ``"position"`` or ``"orientation"``.

    Returns
    -------
    Search
        ``q``, ``tip``, ``axis`` (the rotation), ``error``, ``approach_error`` (the
        orientation's angle, radians), ``converged`` when both parts are within their
        tolerances, ``iterations``, ``searches``; the pose whose primary error is within its
        tolerance and whose secondary error is least (where none is, the least primary
        error).
    """
    lower, upper = chain.lower, chain.upper
    primary_tol = goal.tol if primary == POSITION else goal.angle_tol_rad
    first = slice(0, 3) if primary == POSITION else slice(3, 6)
    second = slice(3, 6) if primary == POSITION else slice(0, 3)
    result = Search()
    best = (math.inf, math.inf)             # (primary over its tolerance, secondary)

    def measured(q):
        tip, rotation, ep, eo, jac = _errors(chain, goal, q)
        e = np.concatenate((ep, eo))
        errors = (float(np.linalg.norm(e[first])), float(np.linalg.norm(e[second])))
        return (tip, rotation, e, jac), errors

    for seed in _seeds(chain, goal, seeds):
        result.searches += 1
        q = np.clip(np.array(seed, dtype=float), lower, upper)
        state, now = measured(q)
        # the primary part alone, to a tenth of its tolerance (room for the second phase)
        for _ in range(PRIORITY_ITER):
            if now[0] <= 0.1 * primary_tol:
                break
            e, jac = state[2], state[3]
            step = _priority_step(q, lower, upper, e[first], jac[first],
                                  np.zeros(3), np.zeros_like(jac[second]))
            moved = False
            for scale in (1.0, 0.5, 0.25, 0.125):
                trial = np.clip(q + scale * step, lower, upper)
                t_state, after = measured(trial)
                if after[0] < now[0]:
                    moved = after[0] < (1.0 - 1e-6) * now[0]
                    q, state, now = trial, t_state, after
                    break
            result.iterations += 1
            if not moved:
                break
        # then the secondary in the primary's null space, the primary kept within tolerance
        if now[0] <= primary_tol:
            for _ in range(PRIORITY_ITER):
                e, jac = state[2], state[3]
                step = _priority_step(q, lower, upper, e[first], jac[first], e[second],
                                      jac[second])
                moved = False
                for scale in (1.0, 0.5, 0.25, 0.125, 0.0625):
                    trial = np.clip(q + scale * step, lower, upper)
                    t_state, after = measured(trial)
                    for _ in range(CORRECTIONS):
                        # back onto the primary's solutions (a corrector step)
                        if after[0] <= 0.1 * primary_tol:
                            break
                        fix = _priority_step(trial, lower, upper, t_state[2][first],
                                             t_state[3][first], np.zeros(3),
                                             np.zeros_like(jac[second]))
                        trial = np.clip(trial + fix, lower, upper)
                        t_state, after = measured(trial)
                    if after[0] <= primary_tol and after[1] < now[1]:
                        moved = now[1] - after[1] > PRIORITY_REL_GAIN * max(now[1], 1e-300)
                        q, state, now = trial, t_state, after
                        break
                result.iterations += 1
                if not moved:
                    break
        key = (max(now[0] / primary_tol, 1.0), now[1])
        if key < best:
            best = key
            distance, angle = (now if primary == POSITION else (now[1], now[0]))
            _keep(result, q, state[0], state[1], distance, angle, goal)
            if result.converged:
                break
    return result


def weighted(chain: Chain, goal: FrameGoal, seeds, weights) -> Search:
    """The pose of least wp²|target − tip|² + wo²θ² (θ the orientation's angle from the goal,
    radians) found from every seed: the weighted compromise of both parts.

    Parameters
    ----------
    chain : Chain
    goal : FrameGoal
    seeds : sequence of poses (or None)
    weights : (float, float)
        (wp, wo): per arm unit and per radian.

    Returns
    -------
    Search
        As :func:`prioritized`'s; the pose of least weighted cost.
    """
    wp, wo = weights
    lower, upper = chain.lower, chain.upper
    rows = np.array([wp] * 3 + [wo] * 3)
    result = Search()
    best = math.inf
    for seed in _seeds(chain, goal, seeds):
        result.searches += 1
        q = np.clip(np.array(seed, dtype=float), lower, upper)
        tip, rotation, ep, eo, jac = _errors(chain, goal, q)
        e = rows * np.concatenate((ep, eo))
        cost = float(e @ e)
        mu = 1e-3 * (float(np.trace((rows[:, None] * jac) @ (rows[:, None] * jac).T)) or 1.0)
        for _ in range(PRIORITY_ITER):
            a = rows[:, None] * jac
            gradient = a.T @ e
            held = _held(q, lower, upper, gradient)
            a[:, held] = 0.0
            moved = False
            while mu < 1e12:
                step = np.linalg.solve(a.T @ a + mu * np.eye(len(q)), a.T @ e)
                trial = np.clip(q + step, lower, upper)
                t_tip, t_rotation, t_ep, t_eo, t_jac = _errors(chain, goal, trial)
                t_e = rows * np.concatenate((t_ep, t_eo))
                t_cost = float(t_e @ t_e)
                if t_cost < cost:
                    moved = cost - t_cost > PRIORITY_REL_GAIN * cost
                    q, tip, rotation, ep, eo, jac, e, cost = (trial, t_tip, t_rotation, t_ep,
                                                              t_eo, t_jac, t_e, t_cost)
                    mu = max(mu / 3.0, 1e-12)
                    break
                mu *= 4.0
            result.iterations += 1
            if not moved:
                break
        if cost < best:
            best = cost
            _keep(result, q, tip, rotation, float(np.linalg.norm(ep)),
                  rotation_angle(goal.rotation, rotation), goal)
    return result


def _keep(result: Search, q, tip, rotation, distance: float, angle: float,
          goal: FrameGoal) -> None:
    result.q = tuple(float(v) for v in q)
    result.tip = tuple(tip)
    result.axis = tuple(rotation)
    result.error, result.approach_error = distance, angle
    result.measure = max(distance / goal.tol, angle / goal.angle_tol_rad)
    result.converged = result.measure <= 1.0


def met_parts(distance: float, angle: float, goal: FrameGoal) -> tuple[str, ...]:
    """The parts of ``goal`` a pose with these errors meets, position first."""
    return tuple(name for name, ok in ((POSITION, distance <= goal.tol),
                                       (ORIENTATION, angle <= goal.angle_tol_rad)) if ok)
