"""One call for every IK method: :func:`solve` returns a :class:`SolveResult`.

Which pose comes back:

* converged: the pose within tolerance;
* the budget ran out during the first search (e.g. ``max_iter=1``, the jog UI's single step):
  the pose the method reached, even if it is worse than the start, because the method runs
  as itself;
* otherwise (several searches, none converged): the best pose of all searches.

Reachability: a target outside the chain's workspace shell, or (for a shoulder-elbow chain,
where the closed form decides it exactly) outside what the limits allow, raises
:class:`~servokin.errors.UnreachableError` with the nearest reachable point, whatever the
solver, unless ``best_effort`` (then the closest pose comes back with ``converged=False``).
On other chains an iterative solve that ends without converging on its own budget asks the
nearest-point search: if no pose lies within tolerance the same UnreachableError (or best
effort) follows, whatever the solver; if one does, ``auto`` returns it and a named method
returns its own unconverged answer, saying that the target is reachable. With an explicit
``max_iter`` (a partial run, such as the jog UI's single steps) a named method's
unconverged answer comes back as it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import KinematicsError, Remedy, UnreachableError, UsageError
from . import iterative, pose as pose_goals
from .armmodel import Arm
from .checks import check_count, check_point, check_positive
from .constants import MAX_GAIN, MAX_ITERATIONS

SOLVERS = ("auto", "analytic", "ccd", "jacobian", "pinv", "transpose", "dls")
_SOLVER_SET = frozenset(SOLVERS)

#: the solver that always has an answer where one exists
CHOOSE_SOLVER = Remedy("choose_solver", "the solver auto")

#: The iterative method ``auto`` uses where there is no closed form, and its budget.
AUTO_ITERATIVE = "dls"
AUTO_MAX_ITER = 3000


@dataclass(frozen=True, repr=False)
class SolveResult:
    """What a solve did.

    ``angles_rad`` are over ``joint_names`` (the chain's joints, root first; for a
    single-chain arm exactly ``arm.joint_names``); prismatic joints (``revolute`` False) are in
    the arm's units in both ``angles_rad`` and ``angles_deg``. ``tip_position`` is where the
    pose puts the tip and ``error`` its distance from ``target``, in ``units``. ``restarts``
    is the number of seeded restarts (``searches`` = restarts + 1); ``path`` is None unless
    asked for, else the start pose followed by every pose the solver visited, each within the
    limits (a restart shows as a jump to its seed pose), ending with the returned pose.
    ``note``, when set, replaces the generated :attr:`message`.
    """

    angles_rad: tuple[float, ...]
    joint_names: tuple[str, ...]
    tip_name: str
    tip_position: tuple[float, float, float]
    target: tuple[float, float, float]
    iterations: int
    error: float
    converged: bool
    solver: str
    tolerance: float
    units: str
    revolute: tuple[bool, ...]
    restarts: int = 0
    path: list | None = None
    note: str | None = None
    #: pose goals: the achieved tool axis, the goal direction, the angle between them
    #: (degrees) and the roll joint's value (degrees) where a roll was asked for
    approach: tuple[float, float, float] | None = None
    approach_goal: tuple[float, float, float] | None = None
    approach_error_deg: float | None = None
    roll_deg: float | None = None

    @property
    def angles_deg(self) -> tuple[float, ...]:
        return tuple(math.degrees(v) if r else v for v, r in zip(self.angles_rad, self.revolute))

    @property
    def searches(self) -> int:
        return self.restarts + 1

    @property
    def message(self) -> str:
        """One line: what happened."""
        if self.note:
            return self.note
        return self._generated_message()

    def _generated_message(self) -> str:
        what = "closed form" if self.solver == "analytic" else self.solver
        if self.converged:
            if self.solver == "analytic":
                return ("closed form: exact solution within the joint limits, "
                        "the one nearest the start pose")
            text = f"{what} converged in {self.iterations} iteration" + (
                "s" if self.iterations != 1 else "")
            if self.restarts:
                text += f" ({self.searches} searches: {self.restarts} seeded restart" + (
                    "s" if self.restarts != 1 else "") + " after stalls)"
            return text
        return (f"{what} did not converge: {self.iterations} iteration"
                f"{'s' if self.iterations != 1 else ''} in {self.searches} "
                f"search{'es' if self.searches != 1 else ''}, error {self.error:.3g} "
                f"{self.units} > tolerance {self.tolerance:g}")

    def as_dict(self, *, path: bool = False) -> dict:
        """The JSON form the command line prints (``servokin ik --json``)."""
        out = {"target": list(self.target), "angles_deg": list(self.angles_deg),
               "tip": list(self.tip_position), "error": self.error,
               "iterations": self.iterations, "converged": self.converged, "solver": self.solver,
               "joint_names": list(self.joint_names), "tip_name": self.tip_name,
               "restarts": self.restarts, "searches": self.searches,
               "tolerance": self.tolerance, "units": self.units,
               "message": self.message}
        if self.approach is not None:
            out["approach"] = list(self.approach)
        if self.approach_goal is not None:
            out["approach_goal"] = list(self.approach_goal)
            out["approach_error_deg"] = self.approach_error_deg
        if self.roll_deg is not None:
            out["roll_deg"] = self.roll_deg
        if path and self.path is not None:
            out["path_deg"] = [[math.degrees(v) if r else v for v, r in zip(q, self.revolute)]
                               for q in self.path]
        return out

    def __repr__(self) -> str:
        angles = ", ".join(f"{n}={v:.4g}" for n, v in zip(self.joint_names, self.angles_deg))
        return (f"SolveResult({self.solver}, converged={self.converged}, error={self.error:.3g}, "
                f"iterations={self.iterations}, {angles})")


def solve(arm: Arm, target, *, tip: str | None = None, start_rad=None, solver: str = "auto",
          tol: float | None = None, max_iter: int | None = None, gain: float | None = None,
          best_effort: bool = False, keep_path: bool = False,
          path: bool | None = None, limits=None, approach=None,
          pitch_deg: float | None = None, roll_deg: float | None = None,
          approach_tol_deg: float | None = None) -> SolveResult:
    """Joint angles that put a tip at ``target``.

    Parameters
    ----------
    arm : Arm
    target : sequence of 3 floats
        In the arm's units and base frame.
    tip : str, optional
        End effector; default the only one, or on a multi-tip arm the one whose workspace holds
        the target (nearest chain root first).
    start_rad : sequence of float, optional
        Start pose, over the chain's joints or over every joint; default the rest pose.
        Values outside the limits are clamped onto them (and the message says so).
    solver : one of SOLVERS
        ``auto``: the closed form where the chain has one, else ``dls`` with restarts.
    tol : float, optional
        Tip-to-target distance that counts as reached; default ``arm.tolerance``.
    max_iter : int, optional
        Iteration budget over all searches; ``max_iter=1`` is exactly one step from the start.
    gain : float, optional
        Step gain (the study's convergence coefficient for ``jacobian``: default 0.1 there
        on a position goal, the study's, and 0.5 on a pose goal; 1 for the others).
    best_effort : bool
        For an unreachable target return the closest pose (``converged=False``) instead of
        raising UnreachableError.
    keep_path : bool
        Record every intermediate pose in ``SolveResult.path``.
    path : bool, optional
        Another name for ``keep_path``.
    limits : sequence of (lower, upper), shape (len(arm.joint_names), 2), optional
        Narrower joint limits to solve within (radians; the arm's units for prismatic
        joints), intersected with the arm's own: e.g. the range the servos are calibrated to,
        so the answer is a pose the arm can really take. Reachability, the nearest reachable
        point and every returned pose then respect them. Default: the arm's limits.
    approach : sequence of 3 floats, optional
        Pose goal: the tip's tool axis should point along this direction (base frame; any
        length but zero).
    pitch_deg : float, optional
        Pose goal, instead of ``approach``: the tool axis in the vertical plane through the
        chain's root and the target, pointing away from the root, this many degrees above the
        horizontal (-90: straight down).
    roll_deg : float, optional
        Pose goal: the value of the joint that turns the tool about its axis (the SO-101's
        wrist_roll), held there during the solve.
    approach_tol_deg : float, optional
        Angle between tool axis and goal that counts as reached (default 0.5 degrees).

    Returns
    -------
    SolveResult
        ``angles_deg`` (degrees, over ``joint_names``), ``converged``, ``error`` (arm units),
        ``iterations``.

    Raises
    ------
    InvalidTargetError
        NaN, inf or not three numbers (also for a bad start pose).
    UnreachableError
        See the module docstring; carries ``nearest``.
    UsageError
        Unknown solver or a bad tol/gain/max_iter.
    KinematicsError
        ``analytic`` on a chain without a closed form, or an unknown tip; a pose goal for a
        tip without a tool axis (or a roll for a tip no joint turns).
    """
    if limits is not None:
        arm = arm.with_limits(limits)
    keep_path = keep_path or bool(path)
    if approach is not None or pitch_deg is not None or roll_deg is not None:
        return _solve_pose(arm, target, tip, start_rad, solver, tol, max_iter, gain,
                           best_effort, keep_path, approach, pitch_deg, roll_deg,
                           approach_tol_deg)
    target = check_point(target)
    if solver not in _SOLVER_SET:
        raise UsageError(f"unknown solver {solver!r}", hint="one of " + ", ".join(SOLVERS))
    tol = arm.tolerance if tol is None else check_positive(tol, "tolerance")

    tip_name = _tip_for(arm, target, tip)
    if tip_name is None:
        # No tip's workspace holds the target: the nearest pose over all of them decides.
        found = _unreachable(arm, target, _solvable_tips(arm), None, best_effort, solver, tol,
                             keep_path)
        if isinstance(found, SolveResult):
            return found
        tip_name = found[0]
    chain, closed = arm.parts(tip_name)
    start, clamped = _start_pose(arm, chain, start_rad)
    method = _method(solver, closed, chain, tip_name)
    if method != "analytic":
        # Check the parameters before any work, so a bad one fails the same way everywhere.
        gain, max_iter, budget_given = _budget(method, solver, gain, max_iter)
    note = "start pose clamped into the joint limits; " if clamped else ""

    # Reachability first: a target nobody can reach gets the same answer from every solver.
    exact = closed.solve(target, start) if closed is not None else None
    if exact is None and (closed is not None
                          or not arm.workspace(tip_name).contains(target, tol)):
        found = _unreachable(arm, target, (tip_name,), start, best_effort, solver, tol,
                             keep_path)
        if isinstance(found, SolveResult):
            return found
        if method == "analytic":
            return _edge_result(arm, chain, tip_name, target, start, found, tol, keep_path,
                                note)
    if method == "analytic":
        return _analytic_result(arm, chain, tip_name, target, start, exact, tol, keep_path,
                                note)
    return _iterative_result(arm, chain, tip_name, target, start, method, solver, tol,
                             max_iter, gain, budget_given, keep_path, best_effort, note)


# -- the steps of solve(), in the order it takes them -------------------------------------------

def _tip_for(arm: Arm, target, tip: str | None) -> str | None:
    """The tip to solve for: the named one; else the only one; else, nearest chain root
    first, the first whose workspace holds the target (the study's two-arm behaviour);
    None when no tip can reach it."""
    if tip is not None or len(arm.tips) == 1 or arm.default_tip is not None:
        return arm._tip_name(tip)
    order = sorted(_solvable_tips(arm),
                   key=lambda name: math.dist(arm.workspace(name).center, target))
    for name in order:
        if arm._reachable_by(target, name):
            return name
    return None


def _solvable_tips(arm: Arm) -> tuple[str, ...]:
    """The tips inverse kinematics can solve for (some joint moves them, no mimic joint)."""
    return tuple(name for name in arm.tips if arm.has_chain(name))


def _start_pose(arm: Arm, chain, start_rad) -> tuple[list[float], bool]:
    """(start pose over the chain, whether it had to be clamped into the limits)."""
    if start_rad is None:
        return chain.rest, False
    values = arm.chain_pose(start_rad, chain.tip_name, "start pose")
    clamped = chain.clamp(values)
    return clamped, clamped != list(values)


def _method(solver: str, closed, chain, tip_name: str) -> str:
    """The method that runs: ``auto`` is the closed form where there is one."""
    if solver == "auto":
        return "analytic" if closed is not None else AUTO_ITERATIVE
    if solver == "analytic" and closed is None:
        raise KinematicsError(
            f"the closed form needs a two-axis shoulder and an elbow; the chain to "
            f"{tip_name!r} ({', '.join(chain.joint_names)}) is not one",
            hint=f"use {CHOOSE_SOLVER.words} or an iterative solver (ccd, jacobian, pinv, "
                 "transpose, dls)", remedies=(CHOOSE_SOLVER,))
    return solver


def _budget(method: str, solver: str, gain, max_iter) -> tuple[float, int, bool]:
    """(gain, iteration budget, whether the budget was given) of an iterative method."""
    gain = (iterative.DEFAULT_GAIN[method] if gain is None
            else check_positive(gain, "gain", MAX_GAIN))
    if max_iter is None:
        default = AUTO_MAX_ITER if solver == "auto" else iterative.DEFAULT_MAX_ITER[method]
        return gain, default, False
    return gain, check_count(max_iter, "max_iter", MAX_ITERATIONS), True


def _unreachable(arm: Arm, target, tips, start, best_effort: bool, solver: str, tol: float,
                 keep_path: bool):
    """The nearest pose over ``tips``: ``(tip, pose, point, distance)`` when it is within
    tolerance; else a best-effort result, or an UnreachableError."""
    best = None
    for name in tips:
        pose, at, distance = arm.nearest_pose(target, name, start if len(tips) == 1 else None)
        if best is None or distance < best[3]:
            best = (name, pose, at, distance)
    name, pose, at, distance = best
    if distance <= tol:
        return name, pose, at, distance
    units = arm.units
    where = "of " + (f"{name!r}" if len(tips) == 1 else "every end effector")
    message = (f"target {_fmt(target)} is out of reach {where}: the nearest reachable point is "
               f"{_fmt(at)}, {distance:.3g} {units} away")
    if not best_effort:
        space = arm.workspace(name)
        # the shell ignores the joint limits (the thesis arm's elbow stops at 150 degrees,
        # so its hand never reaches the shoulder): say so rather than "within the limits"
        hint = (f"{name} reaches {space.r_min:.3g} to {'' if space.exact else 'at most '}"
                f"{space.r_max:.3g} {units} from {_fmt(space.center)} before joint limits, "
                "which rule out part of that")
        raise UnreachableError(message, target=target, nearest=at, distance=distance, hint=hint)
    chain = arm.chain(name)
    path = [tuple(chain.rest if start is None else start), tuple(pose)] if keep_path else None
    return _result(arm, chain, name, tuple(pose), at, target, iterations=0, error=distance,
                   converged=False, solver=solver, tol=tol, path=path,
                   note=f"best effort: target out of reach; closest pose found is "
                        f"{distance:.3g} {units} away")


def _edge_result(arm: Arm, chain, tip_name, target, start, found, tol, keep_path, note):
    """Within tolerance of the workspace edge, where the closed form has no exact solution:
    the nearest pose is the answer."""
    _, pose, at, distance = found
    path = [tuple(start), tuple(pose)] if keep_path else None
    return _result(arm, chain, tip_name, tuple(pose), at, target, iterations=1,
                   error=distance, converged=True, solver="analytic", tol=tol, path=path,
                   note=note + "closed form: the target is on the workspace edge; nearest "
                        "pose, within tolerance")


def _analytic_result(arm: Arm, chain, tip_name, target, start, exact, tol, keep_path, note):
    at = chain.tip_position(exact)
    error = math.dist(at, target)
    path = [tuple(start), exact] if keep_path else None
    return _result(arm, chain, tip_name, exact, at, target, iterations=1, error=error,
                   converged=error <= tol, solver="analytic", tol=tol, path=path,
                   note=note or None)


def _iterative_result(arm: Arm, chain, tip_name, target, start, method, solver, tol,
                      max_iter, gain, budget_given, keep_path, best_effort, note):
    run = iterative.run(chain, method, target, start, tol, max_iter, gain, keep_path=keep_path)
    if run.converged or run.searches > 1:
        q, at, error = tuple(run.q), run.tip, run.error
    else:
        q, at, error = tuple(run.last_q), run.last_tip, run.last_error
    path = run.path
    if path is not None and path[-1] != q:
        path.append(q)
    if not run.converged and (solver == "auto" or not budget_given):
        # The method gave up on its own budget: is the target out of reach? The nearest-point
        # search decides (a bounded least-squares minimisation from many seeds), so an
        # unreachable target gets the same answer from every solver, as on closed-form arms.
        found = _unreachable(arm, target, (tip_name,), q, best_effort, solver, tol, False)
        if isinstance(found, SolveResult):
            # Best effort: the closest pose, after the method's own path and iterations.
            return replace(found, iterations=run.iterations, restarts=run.searches - 1,
                           path=None if path is None else path + [found.angles_rad])
        if solver == "auto":
            _, pose, at, error = found
            q = tuple(pose)
            if path is not None:
                path.append(q)
            note += "converged only in the nearest-point search; "
        else:
            # Reachable, and the named method did not get there: say so, keep its answer.
            note += (f"the target is reachable (a pose {found[3]:.3g} {arm.units} away "
                     f"exists) but ")
    result = _result(arm, chain, tip_name, q, at, target, iterations=run.iterations,
                     error=error, converged=error <= tol, solver=method, tol=tol,
                     restarts=run.searches - 1, path=path)
    return replace(result, note=note + result.message) if note else result


def _result(arm: Arm, chain, tip_name, angles_rad, at, target, *, iterations, error,
            converged, solver, tol, restarts=0, path=None, note=None) -> SolveResult:
    return SolveResult(angles_rad=angles_rad, joint_names=chain.joint_names, tip_name=tip_name,
                       tip_position=at, target=target, iterations=iterations, error=error,
                       converged=converged, solver=solver, tolerance=tol, units=arm.units,
                       revolute=chain.revolute, restarts=restarts, path=path, note=note)


def analytic_batch(arm: Arm, targets, start_rad=None, tip: str | None = None):
    """The closed form for many targets at once (numpy; millions per second).

    Parameters
    ----------
    targets : array_like, shape (N, 3)
    start_rad : array_like, shape (n,) or (N, n), optional
        Start pose(s) (default rest): the valid solution nearest it is chosen per target.

    Returns
    -------
    angles_rad : array, shape (N, 3)
        NaN rows where the target is out of reach of the limits.
    converged : array of bool, shape (N,)
    """
    name = arm._tip_name(tip)
    closed = arm.closed_form(name)
    if closed is None:
        raise KinematicsError(f"the chain to {name!r} has no closed form")
    targets = np.asarray(targets, dtype=float)
    if targets.ndim != 2 or targets.shape[1] != 3:
        raise UsageError(f"targets must have shape (N, 3), not {targets.shape}")
    start = np.asarray(arm.chain(name).rest if start_rad is None else start_rad, dtype=float)
    angles, found = closed.solve_batch(targets, start)
    return angles, found & np.isfinite(targets).all(axis=1)


def _fmt(point) -> str:
    # Rounding residue (1e-8 of a coordinate) would print as noise such as -5.049e-08.
    # The scale is capped: next to a huge coordinate (a target of 1e20) a 1 is no residue.
    scale = min(max(1.0, *(abs(v) for v in point)), 1e3)
    return "(" + ", ".join(f"{(v if abs(v) > 1e-9 * scale else 0.0):.4g}" for v in point) + ")"


def _fmt_direction(direction) -> str:
    """A unit vector to 4 decimals (rounding residue such as 1.6e-08 shown as 0)."""
    return _fmt(tuple(round(v, 6) + 0.0 for v in direction or ()))


def _pitch_words(chain, target, axis, pitch_deg) -> str:
    """" (pitch P°)" for the pitch of ``axis`` when the goal was a pitch and the axis points
    away from the root in the plane through the target (where a pitch names it); else ""."""
    if pitch_deg is None or axis is None:
        return ""
    level = pose_goals.approach_from_pitch(chain, target, 0.0)
    if level[0] * axis[0] + level[1] * axis[1] < 0.0:
        return ""
    return f" (pitch {math.degrees(math.asin(max(-1.0, min(1.0, axis[2])))):.3g}°)"


def _solve_pose(arm: Arm, target, tip, start_rad, solver, tol, max_iter, gain, best_effort,
                keep_path, approach, pitch_deg, roll_deg, approach_tol_deg) -> SolveResult:
    """:func:`solve` with a pose goal (see :mod:`~servokin.kinematics.pose`)."""
    if solver not in _SOLVER_SET:
        raise UsageError(f"unknown solver {solver!r}", hint="one of " + ", ".join(SOLVERS))
    tol = arm.tolerance if tol is None else check_positive(tol, "tolerance")
    if approach_tol_deg is not None:
        approach_tol_deg = check_positive(approach_tol_deg, "approach tolerance")
    tip_name = arm._tip_name(tip)
    chain, _ = arm.parts(tip_name)
    goal = pose_goals.make_goal(chain, target, approach=approach, pitch_deg=pitch_deg,
                                roll_deg=roll_deg, tol=tol, approach_tol_deg=approach_tol_deg)
    target = goal.target                 # checked there
    if start_rad is None:
        start, clamped = list(chain.rest), False
    else:
        start, clamped = _start_pose(arm, chain, start_rad)
    closed = arm.pose_closed_form(tip_name) if solver in ("auto", "analytic") else None
    if solver == "analytic" and closed is None:
        raise KinematicsError(
            f"pose goals have a closed form only on a chain of a base yaw, three parallel "
            f"pitch joints and a roll joint; the chain to {tip_name!r} "
            f"({', '.join(chain.joint_names)}) is not one",
            hint=f"use {CHOOSE_SOLVER.words} or an iterative solver (ccd, jacobian, pinv, "
                 "transpose, dls)", remedies=(CHOOSE_SOLVER,))
    method = "analytic" if closed is not None else (AUTO_ITERATIVE if solver == "auto"
                                                     else solver)
    if method == "analytic":
        found = closed.solve(goal, start)
        if found.converged or solver == "analytic":
            run = found
        else:
            # The closed form covers pitch goals; anything else (or a miss) goes on to dls.
            method = AUTO_ITERATIVE
    budget_given = max_iter is not None
    if method != "analytic":
        gain = (pose_goals.DEFAULT_GAIN[method] if gain is None
                else check_positive(gain, "gain", MAX_GAIN))
        # Pose goals take every method more steps than positions: one budget for all.
        max_iter = AUTO_MAX_ITER if max_iter is None else check_count(max_iter, "max_iter")
        run = pose_goals.run(chain, goal, method, start, max_iter, gain, keep_path)
    note = "start pose clamped into the joint limits; " if clamped else ""
    if not run.converged and solver not in ("auto", "analytic") and not budget_given:
        # The method gave up on its own budget: does auto meet the goal? Then it is reachable
        # and the method's own answer comes back, saying so; else the same refusal as auto's.
        try:
            solve(arm, target, tip=tip_name, start_rad=start, tol=tol, approach=approach,
                  pitch_deg=pitch_deg, roll_deg=roll_deg, approach_tol_deg=approach_tol_deg)
        except UnreachableError:
            if not best_effort:
                raise
            note += "best effort: out of reach; "
        else:
            note += "the goal is reachable (auto meets it) but "
    elif not run.converged and (solver == "auto" or method == "analytic"):
        # Out of reach: the position itself (the same answer as without a pose goal), or the
        # approach at that point (the nearest found is named).
        try:
            solve(arm, target, tip=tip_name, start_rad=start, tol=tol)
        except UnreachableError:
            if not best_effort:
                raise
            note += "best effort: target out of reach; "
        else:
            nearest = pose_goals.nearest_approach(chain, goal, start, closed, run)
            if nearest is not None and nearest.converged:
                # the edge of what the arm can take there is within the goal's tolerance
                run = nearest
            else:
                if nearest is not None:
                    run = nearest
                    what = (f"the nearest it can take there is {_fmt_direction(run.axis)}"
                            f"{_pitch_words(chain, target, run.axis, pitch_deg)}, "
                            f"{math.degrees(run.approach_error):.3g}° off")
                else:
                    what = (f"the nearest found is {_fmt_direction(run.axis)}, "
                            f"{math.degrees(run.approach_error):.3g}° off, with the tip "
                            f"{run.error:.3g} {arm.units} from the target")
                if not best_effort:
                    raise UnreachableError(
                        f"approach {_fmt_direction(goal.approach)} cannot be taken at "
                        f"{_fmt(target)}" + (f" with roll {roll_deg:g}°"
                                              if roll_deg is not None else "") + f": {what}",
                        target=target, nearest=run.tip, distance=run.error,
                        nearest_approach=run.axis,
                        approach_error_deg=math.degrees(run.approach_error))
                note += "best effort: approach out of reach at the target; "
    path = run.path
    if path is not None and path[-1] != run.q:
        path.append(run.q)
    axis = run.axis if run.axis is not None else pose_goals.tool_axis(chain, run.q)
    result = SolveResult(
        angles_rad=run.q, joint_names=chain.joint_names, tip_name=tip_name,
        tip_position=run.tip, target=target, iterations=run.iterations, error=run.error,
        converged=run.converged, solver=method, tolerance=tol, units=arm.units,
        revolute=chain.revolute, restarts=max(run.searches - 1, 0), path=path,
        approach=tuple(axis),
        approach_goal=None if goal.approach is None else tuple(goal.approach),
        approach_error_deg=(None if goal.approach is None
                            else math.degrees(run.approach_error)),
        roll_deg=None if goal.roll_index is None else math.degrees(run.q[goal.roll_index]))
    return replace(result, note=note + result.message) if note else result
