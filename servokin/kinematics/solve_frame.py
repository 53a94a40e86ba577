""":func:`~servokin.kinematics.solve` with a full-orientation goal (``orientation=``).

Which answer comes back, in order:

1. ``auto``: the spherical wrist's closed form where the chain has one (Pieper's decoupling,
   :class:`~servokin.kinematics.closed.SphericalWrist`), else (or where it finds no pose)
   damped least squares with restarts; a named method runs as itself;
2. ``auto`` whose search does not meet the goal tries every other registered method, each as
   ``solve(solver=NAME)`` would run it, so that ``auto`` never refuses a goal another solver
   meets;
3. a goal no search meets: the part named first by ``priority`` (the position by default)
   is met and the other comes as near as the arm allows with it held
   (:func:`~servokin.kinematics.priority.prioritized`): within both tolerances after all, the
   answer; else an :class:`~servokin.errors.UnreachableError` naming the nearest found (a
   chain with fewer than six joints meets only the orientations of its own poses there), or
   with ``best_effort`` that pose, ``converged`` False and ``met`` naming the part met;
4. a named method that does not meet the goal on its own budget asks ``auto``: where
   ``auto`` meets it the method's answer comes back saying the goal is reachable, else the
   same refusal (or best effort) as ``auto``'s. With an explicit ``max_iter`` its answer
   comes back as it is.

With ``weights`` the two parts are traded against each other instead
(:func:`~servokin.kinematics.priority.weighted`): the pose of least weighted error comes
back, ``converged`` only when both are within tolerance, and nothing is refused.
"""

from __future__ import annotations

import math

from ..errors import UnreachableError, UsageError
from .armmodel import Arm
from .checks import check_count, check_positive
from .constants import MAX_GAIN
from .goals.frame import FrameGoal, make_frame_goal
from .methods import METHODS
from .priority import POSITION, PRIORITIES, WEIGHTED, met_parts, prioritized, weighted
from .result import FrameOutcome, SolveResult
from .rotations import aligned, quaternion_from_matrix
from .search import Search, run


def _fmt_quaternion(rotation) -> str:
    return "(" + ", ".join(f"{round(v, 4) + 0.0:.4g}" for v in quaternion_from_matrix(rotation)) + ")"


#: The default iteration budget of a full-orientation search on a chain of fewer than six
#: joints: the goal has a solution only where the orientation is one of the chain's own poses
#: at that point, and a search that meets such a goal does so in its first few searches (the
#: task-priority search then finds the nearest where none does).
UNDERACTUATED_MAX_ITER = 300


def frame_budget(chain, budget: int) -> int:
    """The default budget of a full-orientation search on ``chain`` (``budget`` on six
    joints or more)."""
    return budget if chain.size >= 6 else min(budget, UNDERACTUATED_MAX_ITER)


def check_weights(weights) -> tuple[float, float] | None:
    """``(position_weight, orientation_weight)`` as two positive finite floats, or None."""
    if weights is None:
        return None
    try:
        wp, wo = weights
    except (TypeError, ValueError):
        raise UsageError(f"weights must be two numbers (position, orientation), not "
                         f"{weights!r}") from None
    return (check_positive(wp, "position weight"), check_positive(wo, "orientation weight"))


def solve_frame(arm: Arm, target, *, tip, start_rad, solver, tol, max_iter, gain,
                best_effort: bool, keep_path: bool, orientation, orientation_tol_deg,
                priority: str, weights) -> SolveResult:
    """:func:`~servokin.kinematics.solve` with ``orientation`` (see the module docstring)."""
    from .solve import AUTO_MAX_ITER, _AUTO, _fmt, _named_method, _no_closed_form, _start_pose

    if priority not in PRIORITIES:
        raise UsageError(f"priority must be one of {', '.join(PRIORITIES)}, not {priority!r}")
    weights = check_weights(weights)
    named = _named_method(solver)
    tol = arm.tolerance if tol is None else check_positive(tol, "tolerance")
    tip_name = arm._tip_name(tip)
    chain, _ = arm.parts(tip_name)
    goal = make_frame_goal(target, orientation, tol=tol, orientation_tol_deg=orientation_tol_deg)
    start, clamped = _start_pose(arm, chain, start_rad)
    start = list(start)
    note = "start pose clamped into the joint limits; " if clamped else ""
    context = _Context(arm, chain, tip_name, goal, priority)
    if weights is not None:
        found = weighted(chain, goal, [start], weights)
        met = met_parts(found.error, found.approach_error, goal)
        return context.result(found, WEIGHTED, note + (
            f"weighted compromise (position {weights[0]:g} per {arm.units}, orientation "
            f"{weights[1]:g} per radian): met {' and '.join(met) or 'neither part'}; error "
            f"{found.error:.3g} {arm.units}, orientation "
            f"{math.degrees(found.approach_error):.3g}°"), WEIGHTED, final=True)
    closed = arm.frame_closed_form(tip_name) if named is None else None
    if solver == "analytic" and closed is None:
        _no_closed_form(chain, tip_name, "full orientations have a closed form only on a chain "
                        "of six revolute joints whose last three axes meet in one point (a "
                        "spherical wrist) and whose first two meet too")
    method = None if closed is not None else (_AUTO if named is None else named)
    outcome = Search()
    if closed is not None:
        outcome = closed.solve(goal, start)
        if not outcome.converged and solver != "analytic":
            method = _AUTO
    budget_given = max_iter is not None
    if method is not None:
        gain = method.pose_gain if gain is None else check_positive(gain, "gain", MAX_GAIN)
        budget = (frame_budget(chain, AUTO_MAX_ITER) if max_iter is None
                  else check_count(max_iter, "max_iter"))
        searched = run(chain, goal, method, start, budget, gain, keep_path=keep_path)
        searched.iterations += outcome.iterations
        outcome = searched
    name = "analytic" if method is None else method.name
    if outcome.converged or (named is not None and budget_given) or solver == "analytic":
        return context.result(outcome, name, note or None)
    if named is not None:
        # Does auto meet it? Then it is reachable; else the same answer as auto's (its refusal
        # raised here, or its best effort).
        answer = solve_frame(arm, goal.target, tip=tip_name, start_rad=start, solver="auto",
                            tol=tol, max_iter=None, gain=None, best_effort=best_effort,
                            keep_path=False, orientation=goal.rotation,
                            orientation_tol_deg=math.degrees(goal.angle_tol_rad),
                            priority=priority, weights=None)
        if answer.converged:
            return context.result(outcome, name, note + "the goal is reachable (auto meets "
                                  "it) but ")
        return answer._replace(note=note + f"{name} did not meet the goal; " + answer.message)
    # auto: every other method, as it runs on its own
    for other in METHODS.values():
        if other is _AUTO:
            continue
        tried = run(chain, goal, other, start, frame_budget(chain, AUTO_MAX_ITER),
                    other.pose_gain)
        outcome.iterations += tried.iterations
        if tried.converged:
            tried.iterations = outcome.iterations
            return context.result(tried, other.name,
                                  note + f"{_AUTO.name} did not meet the goal; {other.name} "
                                  f"did in {outcome.iterations} iterations over all")
    return context.nearest(outcome, start, best_effort, note, _fmt)


class _Context:
    """What the answers of one solve share: the arm, the chain, the goal, the priority."""

    def __init__(self, arm: Arm, chain, tip_name: str, goal: FrameGoal, priority: str) -> None:
        self.arm, self.chain, self.tip_name, self.goal = arm, chain, tip_name, goal
        self.priority = priority

    def result(self, found: Search, solver: str, note: str | None,
               priority: str | None = None, final: bool = False) -> SolveResult:
        """The SolveResult of the pose ``found`` holds (its tip, rotation and errors);
        ``note`` goes before the generated message, or with ``final`` replaces it."""
        chain, goal = self.chain, self.goal
        q = found.q if found.q is not None else tuple(chain.rest)
        frame = chain.frame_code.tip_frame(list(q))
        tip, rotation = frame[:3], frame[3:]
        distance = math.dist(tip, goal.target)
        from .goals.frame import rotation_angle

        angle = rotation_angle(goal.rotation, rotation)
        met = met_parts(distance, angle, goal)
        converged = len(met) == 2
        path = found.path
        if path is not None and (not path or path[-1] != tuple(q)):
            path.append(tuple(q))
        result = SolveResult(
            angles_rad=tuple(q), joint_names=chain.joint_names, tip_name=self.tip_name,
            tip_position=tip, target=goal.target, iterations=found.iterations,
            error=distance, converged=converged, solver=solver, tolerance=goal.tol,
            units=self.arm.units, revolute=chain.revolute,
            restarts=max(found.searches - 1, 0), path=path,
            frame=FrameOutcome(aligned(quaternion_from_matrix(rotation),
                                       quaternion_from_matrix(goal.rotation)),
                               quaternion_from_matrix(goal.rotation), math.degrees(angle),
                               math.degrees(goal.angle_tol_rad), met,
                               self.priority if priority is None else priority))
        if not note:
            return result
        return result._replace(note=note if final else note + result.message)

    def nearest(self, outcome: Search, start, best_effort: bool, note: str, fmt) -> SolveResult:
        """No search met the goal: the part the priority names first met, the other as near
        as found; the answer if both are within tolerance, else a refusal (or best effort)."""
        from .solve import solve

        arm, chain, goal, units = self.arm, self.chain, self.goal, self.arm.units
        seeds = [outcome.q, start]
        if self.priority == POSITION:
            try:
                solve(arm, goal.target, tip=self.tip_name, start_rad=start, tol=goal.tol)
            except UnreachableError:
                if not best_effort:
                    raise
                found = prioritized(chain, goal, seeds, POSITION)
                found.iterations += outcome.iterations
                return self.result(found, "priority", note + "best effort: target out of "
                                   "reach; ")
        found = prioritized(chain, goal, seeds, self.priority)
        found.iterations += outcome.iterations
        if found.converged:
            return self.result(found, "priority", note + "met by the task-priority search "
                           f"(in {found.iterations} iterations over all)", final=True)
        assert found.axis is not None and found.tip is not None   # every seed is measured
        wanted = fmt_rotation(goal.rotation)
        near = fmt_rotation(found.axis)
        off = math.degrees(found.approach_error)
        if self.priority == POSITION:
            message = (f"orientation {wanted} cannot be taken at {fmt(goal.target)}: the "
                       f"nearest found there is {near}, {off:.3g}° off"
                       + ("" if chain.size >= 6 else
                          f" ({chain.size} joints take only some orientations at a point)"))
        else:
            message = (f"target {fmt(goal.target)} cannot be reached with orientation "
                       f"{wanted}: the nearest found with it is {fmt(found.tip)}, "
                       f"{found.error:.3g} {units} away")
        if not best_effort:
            raise UnreachableError(
                message, target=goal.target, nearest=found.tip, distance=found.error,
                nearest_orientation=quaternion_from_matrix(found.axis),
                orientation_error_deg=off)
        met = " and ".join(met_parts(found.error, found.approach_error, goal)) or "neither part"
        return self.result(found, "priority", note + f"best effort: {message}; {met} met",
                           final=True)


def fmt_rotation(rotation) -> str:
    """A rotation as its quaternion (w, x, y, z) to 4 decimals."""
    return _fmt_quaternion(rotation)
