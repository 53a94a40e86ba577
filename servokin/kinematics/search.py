"""The one search driver: a goal's error, a method's step, repeated until the goal is met.

The driver knows neither goals nor methods by name. A *problem* (a goal on one chain, see
:mod:`~servokin.kinematics.goals`) says what is measured, when it is met and when a search
has stalled; a *method* (see :mod:`~servokin.kinematics.methods`) says how to step. The
driver asks the problem for

* ``begin(method, gain)``: ``(evaluate, step)`` for one search. ``evaluate(q, steps, last)``
  is the state at pose ``q`` after ``steps`` steps, a tuple whose first item is the goal's
  measure (smaller is better) and second whether the search has stalled (the goal's
  judgement on the states so far, with the method's stall parameters); ``last`` when no step
  follows, so the state may leave out what only a step needs. ``step(q, state, steps)`` is
  the method's step for this kind of goal, ``(new pose or None, state at it or None)``: None
  for the pose when no step can be taken, None for the state when the driver is to evaluate
  (a step that works the state out anyway hands it over, made by the problem);
* ``run_unrolled(method, q, budget, gain, result)`` (asked by :func:`run`): run the search
  with this loop unrolled for the chain where there is such a copy (damped least squares on
  a position goal, the default solver's: see :mod:`~servokin.kinematics.codegen.searches`),
  and say whether it did;
* ``met_at``: the measure at or under which the goal is met;
* ``stops_when_unmoved``: whether a step that moves nothing ends the search;
* ``finish(result, q, state, best_q, best_state)``: write the search's last pose and its best
  (None when it found nothing better than the record's) into the record;
* ``start(seed)``: a pose to search from, within the goal's limits;
* ``restarts(method)``: where later searches start (see :mod:`~servokin.kinematics.restarts`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence


class Search:
    """What one or more searches found: the best pose (``q``), its tip, tool axis (pose
    goals) or rotation (full orientations), errors and measure, the last pose of the last search (position goals), and the
    bookkeeping (``iterations`` over all searches, ``searches``, ``stalls``, ``path``)."""

    __slots__ = ("q", "tip", "axis", "error", "approach_error", "measure", "last_q",
                 "last_tip", "last_error", "iterations", "searches", "converged", "stalls",
                 "path")

    def __init__(self, keep_path: bool = False) -> None:
        self.q: Sequence[float] | None = None
        self.tip: tuple[float, float, float] | None = None
        # the tool axis (pose goals) or the tip's rotation, row-major (full orientations)
        self.axis: tuple[float, ...] | None = None
        self.error = math.inf
        self.approach_error = math.inf
        self.measure = math.inf
        self.last_q: Sequence[float] | None = None
        self.last_tip: tuple[float, float, float] | None = None
        self.last_error = math.inf
        self.iterations = 0
        self.searches = 0
        self.converged = False
        self.stalls = 0
        self.path: list | None = [] if keep_path else None


def search(problem, method, q: list[float], budget: int, gain: float, result: Search) -> None:
    """One search from ``q``: step until the goal is met, the search stalls, or ``budget``
    steps are taken. Updates ``result`` in place (best pose, iterations, path, stalls). The
    reference for the unrolled copies :func:`run` takes where there is one.

    Parameters
    ----------
    problem
        A goal on a chain (see the module docstring).
    method : Method
        The method that steps.
    q : list of float, shape (n,)
        The start pose, within the goal's limits.
    budget : int
        Steps at most.
    gain : float
        The step gain.
    result : Search
        The record of the searches so far.
    """
    evaluate, step = problem.begin(method, gain)
    met_at = problem.met_at
    unmoved_stops = problem.stops_when_unmoved
    path = result.path
    best_measure = result.measure
    best_q = best_state = None
    steps = 0
    state = evaluate(q, 0, budget <= 0)
    while True:
        measure = state[0]
        if measure < best_measure:
            best_q, best_state, best_measure = q, state, measure
        if measure <= met_at:
            result.converged = True
            break
        if steps >= budget:
            break
        if state[1]:
            result.stalls += 1            # the goal's verdict on the search's progress
            break
        new, after = step(q, state, steps)
        steps += 1
        if new is None:
            result.stalls += 1            # no step lowers the error: a minimum
            break
        if path is not None:
            path.append(tuple(new))
        if unmoved_stops and new == q:
            # Nothing moved (a singular direction, or every joint on a limit).
            result.stalls += 1
            break
        q = new
        state = evaluate(q, steps, steps >= budget) if after is None else after
    result.iterations += steps
    if best_q is not None:
        result.measure = best_measure
    problem.finish(result, q, state, best_q, best_state)


def run(chain, goal, method, start, max_iter: int, gain: float, *, keep_path: bool = False,
        restarts: bool = True) -> Search:
    """Searches from ``start``, then from the goal's restarts, until the goal is met or
    ``max_iter`` steps are spent in all. With ``max_iter=1`` this is exactly one step.

    Parameters
    ----------
    chain : Chain
    goal : PositionGoal or PoseGoal
        What to meet (see :mod:`~servokin.kinematics.goals`).
    method : Method
        The iterative method (see :mod:`~servokin.kinematics.methods`).
    start : sequence of float, shape (n,)
        The first search's start pose.
    max_iter : int
        Steps over all searches.
    gain : float
    keep_path : bool
        Record every pose visited in ``path`` (each search's start, then its steps).
    restarts : bool
        False: the first search alone.

    Returns
    -------
    Search
    """
    return run_problem(goal.problem(chain, method), method, start, max_iter, gain, keep_path,
                       restarts)


def run_problem(problem, method, start, max_iter: int, gain: float, keep_path: bool = False,
                restarts: bool = True) -> Search:
    """:func:`run` for a goal already on its chain (``goal.problem(chain, method)``)."""
    result = Search(keep_path)
    policy = None
    seed = start
    while True:
        result.searches += 1
        q = problem.start(seed)
        if result.path is not None:
            result.path.append(tuple(q))
        before = result.measure
        budget = max_iter - result.iterations
        if not problem.run_unrolled(method, q, budget, gain, result):
            search(problem, method, q, budget, gain, result)
        if result.converged or not restarts or result.iterations >= max_iter:
            break
        if policy is None:
            policy = problem.restarts(method)
        seed = policy.next(result, before)
        if seed is None:
            break
    return result
