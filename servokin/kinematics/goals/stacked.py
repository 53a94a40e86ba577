"""What every goal with more than a position has in common: a stacked residual (the position's
three rows over the orientation's rows, those weighted by a length), its normal equations, the
joints held on their limits, the capped and clamped step, and the shape the search driver
takes (see :mod:`~servokin.kinematics.search`).

:class:`StackedProblem` is that part; a goal's problem (:class:`~.pose.PoseProblem` for a tool
axis, :class:`~.frame.FrameProblem` for a full orientation) adds what it measures:
``evaluate`` (the numpy rows, the reference), ``system`` and ``gradient`` (the normal
equations, generated per chain where there is code), ``tip_axes_and_tool`` (what a CCD sweep
reads), ``errors`` (distance and angle), ``cost`` (what a CCD sweep lowers), ``stepper`` (the
method's step for this kind of goal) and ``restarts``.

The state at a pose is ``(score, stalled, tip, orientation, distance, angle, eᵀe, G, g, joint
axes)``: the score is both errors against their tolerances (at most 1: met); ``stalled``
whether the search has stalled, judged on its scores so far; ``orientation`` the tool axis or
the tip's rotation (row-major); ``G`` (rows) and ``g`` the normal equations, or None where
the method does not read them; the joint axes for CCD (else None).
"""

from __future__ import annotations

import math
from operator import add as _plus
from typing import Any

import numpy as np

from ..constants import MAX_STEP_RAD, PINV_RCOND, STALL_IMPROVEMENT, STALL_WINDOW
from .position import AXES


class StackedProblem:
    """The generic part of a stacked goal on one chain (see the module docstring).

    Subclasses set ``chain``, ``goal``, ``weight`` (the orientation rows' scale, a length),
    ``lower``/``upper`` (the limits the goal solves within), ``revolute``, ``code`` (the
    chain's generated functions for this kind of goal, or None), ``spd_solve`` and
    ``newton_step`` (generated, or None), ``tol`` and ``angle_tol`` (arm units, radians)."""

    chain: Any
    goal: Any
    weight: float
    lower: list[float]
    upper: list[float]
    revolute: tuple[bool, ...]
    code: Any
    spd_solve: Any
    newton_step: Any
    tol: float
    angle_tol: float

    # -- what a subclass supplies ---------------------------------------------------------------

    def evaluate(self, q):
        """(tip, orientation, distance, angle, residual e (m,), Jacobian J (m, n))."""
        raise NotImplementedError

    def system(self, q):
        """(tip, orientation, distance, angle, eᵀe, G as rows, g) at ``q``."""
        raise NotImplementedError

    def gradient(self, q):
        """:meth:`system` without G (None in its place), for gradient steps."""
        return self.system(q)

    def tip_axes_and_tool(self, q):
        """(tip, joint axes, orientation) at ``q``: what a CCD sweep reads."""
        raise NotImplementedError

    def errors(self, tip, orientation) -> tuple[float, float]:
        """(distance from the target, angle from the goal's orientation)."""
        raise NotImplementedError

    def stepper(self, method, gain: float):
        """The method's step for this kind of goal."""
        raise NotImplementedError

    def restarts(self, method):
        """Where later searches start (see :mod:`~servokin.kinematics.restarts`)."""
        raise NotImplementedError

    # -- shared ---------------------------------------------------------------------------------

    def clamp(self, q) -> list[float]:
        return [lo if v < lo else hi if v > hi else v
                for v, lo, hi in zip(q, self.lower, self.upper)]

    def score(self, distance: float, angle: float) -> float:
        """Both errors against their tolerances; at most 1 is converged."""
        return max(distance / self.tol, angle / self.angle_tol)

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
        else numpy's truncated SVD of the reference Jacobian."""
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

    # -- what the search driver asks (see servokin.kinematics.search) -----------------------

    stops_when_unmoved = False
    met_at = 1.0

    def begin(self, method, gain: float):
        """(evaluate, step) for one search by ``method``: the states of this search, made by
        ``evaluate`` or by the step (:meth:`state_of`), are judged by one stall window."""
        self._stalled = PoseStall(method.pose_stall_window).stalled
        tol, atol = self.tol, self.angle_tol
        if method.reads == AXES:
            tip_axes_and_tool, errors = self.tip_axes_and_tool, self.errors

            def sweep_state(q, steps, last):
                tip, axes, axis = tip_axes_and_tool(q)
                distance, angle = errors(tip, axis)
                score = max(distance / tol, angle / atol)
                return (score, self._stalled(score), tip, axis, distance, angle, None, None,
                        None, axes)

            return sweep_state, self.stepper(method, gain)
        system = self.system

        def state(q, steps, last):
            return self.state_of(system(q))

        return state, self.stepper(method, gain)

    def state_of(self, out) -> tuple:
        """The state from :meth:`system` or :meth:`gradient`'s tuple ``out``, judged by this
        search's stall window."""
        tip, axis, distance, angle, ee, gram, gradient = out
        score = max(distance / self.tol, angle / self.angle_tol)
        return (score, self._stalled(score), tip, axis, distance, angle, ee, gram, gradient,
                None)

    def run_unrolled(self, method, q, budget: int, gain: float, result) -> bool:
        """False: no stacked search is unrolled (the driver runs its loop)."""
        return False

    def start(self, seed) -> list[float]:
        return self.clamp(seed)

    def finish(self, result, q, state, best_q, best_state) -> None:
        """The best pose into the record (a stacked search reports no last pose)."""
        if best_q is not None:
            result.q, result.tip, result.axis = tuple(best_q), best_state[2], best_state[3]
            result.error, result.approach_error = best_state[4], best_state[5]

    def offer(self, result, q, tip, axis, distance: float, angle: float) -> None:
        """Keep pose ``q`` (its tip, orientation and errors given) in ``result`` if it scores
        better than the best so far."""
        score = self.score(distance, angle)
        if score < result.measure:
            result.measure = score
            result.q, result.tip, result.axis = tuple(q), tip, axis
            result.error, result.approach_error = distance, angle
            result.converged = score <= 1.0


class PoseStall:
    """A stacked search's scores: it has stalled when the best of the last ``size`` is not
    STALL_IMPROVEMENT (relative) better than the best before them."""

    __slots__ = ("window", "before", "size")

    def __init__(self, size: int = STALL_WINDOW) -> None:
        self.window: list[float] = []
        self.before = math.inf
        self.size = size

    def stalled(self, score: float) -> bool:
        """Record one more score; whether the search has stalled."""
        window = self.window
        window.append(score)
        if len(window) <= self.size:
            return False
        oldest = window.pop(0)
        if oldest < self.before:
            self.before = oldest
        return min(window) > (1.0 - STALL_IMPROVEMENT) * self.before
