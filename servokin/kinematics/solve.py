"""One call for every IK method: :func:`solve` returns a :class:`SolveResult`.

Which pose comes back:

* converged: the pose within tolerance;
* the budget ran out during the first search (e.g. ``max_iter=1``, the jog UI's single step):
  the pose the method reached, even if it is worse than the start, because the method runs
  as itself;
* otherwise (several searches, none converged): the best pose of all searches.

With ``best_effort`` the pose that comes back is never worse than one the search reached.

Reachability: a target outside the chain's workspace shell, or (for a shoulder-elbow chain,
where the closed form decides it exactly) outside what the limits allow, raises
:class:`~servokin.errors.UnreachableError` with the nearest reachable point, whatever the
solver, unless ``best_effort`` (then the closest pose comes back with ``converged=False``).
On other chains an iterative solve that ends without converging on its own budget asks the
nearest-point search: if one pose lies within tolerance, ``auto`` returns it and a named
method returns its own unconverged answer, saying that the target is reachable; if none
does, ``auto`` first runs every other registered method as it runs alone and returns the
first that meets the goal, and a named method asks ``auto`` (reachable if ``auto`` meets
it), so that ``auto`` never refuses a goal another solver meets and every solver gives the
same verdict; only then the same UnreachableError (or best effort) follows. Pose goals and
full orientations (:mod:`~servokin.kinematics.solve_frame`) keep the same rule. With an
explicit ``max_iter`` (a partial run, such as the jog UI's single steps) a named method's
unconverged answer comes back as it is.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NoReturn

import numpy as np

from ..errors import InvalidTargetError, KinematicsError, Remedy, UnreachableError, UsageError
from .armmodel import Arm
from .checks import check_count, check_point, check_positive
from .constants import MAX_GAIN, MAX_ITERATIONS
from .goals.pose import PoseGoal, PoseProblem, approach_from_pitch, make_goal, tool_axis
from .goals.position import PositionProblem
from .methods import METHODS, Method
from .result import SolveResult
from .search import Search, run, run_problem, search
from .vec3 import angle_between

#: The names ``solve(solver=...)`` and ``--solver`` take: ``auto`` (the closed form where the
#: chain has one, else ``dls`` with restarts), ``analytic`` (the closed form only), then every
#: registered iterative method (:data:`~servokin.kinematics.methods.METHODS`: ``ccd``,
#: ``jacobian``, ``pinv``, ``transpose``, ``dls``).
SOLVERS: tuple[str, ...] = ("auto", "analytic", *METHODS)
_SOLVER_SET = frozenset(SOLVERS)

#: the solver that always has an answer where one exists
CHOOSE_SOLVER = Remedy("choose_solver", "the solver auto")

#: The iterative method ``auto`` uses where there is no closed form, and its budget.
AUTO_ITERATIVE = "dls"
AUTO_MAX_ITER = 3000
_AUTO = METHODS[AUTO_ITERATIVE]

#: Damped least-squares steps that bring the tip onto a target from the pose nearest a
#: pose goal, when naming the nearest approach (see :func:`nearest_approach`).
NEAREST_POSITION_ITER = 200

# SolveResult's fields in order, without the generated keyword __new__ (the hot paths)
_new = tuple.__new__
_dist = math.dist
_CLAMPED = "start pose clamped into the joint limits; "


def solve(arm: Arm, target, *, tip: str | None = None, start_rad=None,
          solver: str | Method = "auto",
          tol: float | None = None, max_iter: int | None = None, gain: float | None = None,
          best_effort: bool = False, keep_path: bool = False,
          path: bool | None = None, limits=None, approach=None,
          pitch_deg: float | None = None, roll_deg: float | None = None,
          approach_tol_deg: float | None = None, orientation=None,
          orientation_tol_deg: float | None = None, priority: str = "position",
          weights=None) -> SolveResult:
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
    solver : str (one of SOLVERS) or Method
        ``auto``: the closed form where the chain has one, else ``dls`` with restarts;
        ``analytic``: the closed form; else an iterative method, by name or as an object
        (see :mod:`~servokin.kinematics.methods`).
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
    orientation : array_like, shape (3, 3) or (4,), optional
        Full-orientation goal: the tip frame's orientation in the base frame, a rotation
        matrix (its columns the tip frame's axes) or a quaternion (w, x, y, z, scalar first,
        any non-zero length); not with ``approach``, ``pitch_deg`` or ``roll_deg``. See
        :mod:`~servokin.kinematics.solve_frame` for which answer comes back.
    orientation_tol_deg : float, optional
        Angle of the turn between the tip's orientation and the goal's that counts as
        reached (default 0.1 degrees).
    priority : str
        Where a full-orientation goal cannot be met in full: ``"position"`` (default) meets
        the position and comes as near the orientation as the arm allows there;
        ``"orientation"`` the other way round. The result's ``met`` names what was met.
    weights : (float, float), optional
        Instead of a priority, trade the two off: the pose of least wp²|error|² + wo²θ²
        (per arm unit and per radian) comes back, refused never, converged only when both
        are within tolerance.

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
    if path:
        keep_path = True
    if (approach is not None or pitch_deg is not None or roll_deg is not None
            or orientation is not None or weights is not None):
        if orientation is None and weights is None:
            return _solve_pose(arm, target, tip, start_rad, solver, tol, max_iter, gain,
                               best_effort, keep_path, approach, pitch_deg, roll_deg,
                               approach_tol_deg)
        if approach is not None or pitch_deg is not None or roll_deg is not None:
            raise InvalidTargetError("give a full orientation or an approach, pitch or roll, "
                                     "not both (an orientation holds the tool axis too)")
        if orientation is None:
            raise UsageError("weights trade a position against an orientation: give the "
                             "orientation too")
        from .solve_frame import solve_frame

        return solve_frame(arm, target, tip=tip, start_rad=start_rad, solver=solver, tol=tol,
                           max_iter=max_iter, gain=gain, best_effort=best_effort,
                           keep_path=keep_path, orientation=orientation,
                           orientation_tol_deg=orientation_tol_deg, priority=priority,
                           weights=weights)
    target = check_point(target)
    if solver == "auto" or solver == "analytic":
        named = None
    else:
        named = METHODS.get(solver) if type(solver) is str else None
        if named is None:
            named = _named_method(solver)   # a Method itself, else UsageError
    tol = arm.tolerance if tol is None else check_positive(tol, "tolerance")

    parts = arm.default_parts if tip is None else None
    if parts is not None:
        tip_name, chain, closed, _ = parts
    else:
        found_tip = _tip_for(arm, target, tip)
        if found_tip is None:
            # No tip's workspace holds the target: the nearest pose over all of them decides.
            found = _unreachable(arm, target, _solvable_tips(arm), None, best_effort,
                                 _name(solver), tol, keep_path)
            if isinstance(found, SolveResult):
                return found
            found_tip = found[0]
        tip_name = found_tip
        chain, closed = arm.parts(tip_name)
    start: Sequence[float]
    if start_rad is None:
        start, clamped = chain.rest, False
    else:
        start, clamped = _start_pose(arm, chain, start_rad)
    if named is None and closed is not None:
        # the closed form (auto's choice where there is one); it decides reachability exactly
        exact = closed.solve(target, start)
        if exact is None:
            return _closed_form_miss(arm, chain, tip_name, target, start, solver, tol,
                                     best_effort, keep_path, clamped)
        at = chain.tip_position(exact)
        error = _dist(at, target)
        return _new(SolveResult, (exact, chain.joint_names, tip_name, at, target, 1, error,
                                  error <= tol, "analytic", tol, arm.units, chain.revolute, 0,
                                  [tuple(start), exact] if keep_path else None,
                                  _CLAMPED if clamped else None, None, None, None, None, None))
    if named is None:
        if solver != "auto":
            _no_closed_form(chain, tip_name)
        named = _AUTO
    # Check the parameters before any work, so a bad one fails the same way everywhere.
    gain = named.gain if gain is None else check_positive(gain, "gain", MAX_GAIN)
    budget_given = max_iter is not None
    if budget_given:
        max_iter = check_count(max_iter, "max_iter", MAX_ITERATIONS)
    else:
        max_iter = AUTO_MAX_ITER if solver == "auto" else named.max_iter
    note = _CLAMPED if clamped else ""
    # Reachability first: a target nobody can reach gets the same answer from every solver
    # (the closed form needs only to find whether there is an exact solution).
    if (closed.solve(target, start, True) is None if closed is not None
            else not (parts[3] if parts is not None else arm.workspace(tip_name)).contains(
                target, tol)):
        found = _unreachable(arm, target, (tip_name,), start, best_effort, _name(solver), tol,
                             keep_path)
        if isinstance(found, SolveResult):
            return found
    return _iterative_result(arm, chain, tip_name, target, start, named, solver, tol,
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


def _named_method(solver) -> Method | None:
    """The iterative method ``solver`` names or is; None for ``auto`` and ``analytic``."""
    if isinstance(solver, Method):
        return solver
    if not isinstance(solver, str) or solver not in _SOLVER_SET:
        raise UsageError(f"unknown solver {solver!r}", hint="one of " + ", ".join(SOLVERS))
    return METHODS.get(solver)


def _name(solver) -> str:
    return solver.name if isinstance(solver, Method) else solver


def _no_closed_form(chain, tip_name: str,
                    needs: str = "the closed form needs a two-axis shoulder and an elbow"
                    ) -> NoReturn:
    """``analytic`` asked of a chain without the closed form ``needs`` describes."""
    raise KinematicsError(
        f"{needs}; the chain to {tip_name!r} ({', '.join(chain.joint_names)}) is not one",
        hint=f"use {CHOOSE_SOLVER.words} or an iterative solver (ccd, jacobian, pinv, "
             "transpose, dls)", remedies=(CHOOSE_SOLVER,))


def _unreachable(arm: Arm, target, tips, start, best_effort: bool, solver: str, tol: float,
                 keep_path: bool):
    """The nearest pose over ``tips``: ``(tip, pose, point, distance)`` when it is within
    tolerance; else a best-effort result, or an UnreachableError."""
    # the first of the nearest, where several tips come as near
    name, pose, at, distance = min(
        ((name, *arm.nearest_pose(target, name, start if len(tips) == 1 else None))
         for name in tips), key=lambda found: found[3])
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


def _closed_form_miss(arm: Arm, chain, tip_name, target, start, solver, tol, best_effort,
                      keep_path, clamped) -> SolveResult:
    """No exact solution: out of reach (best effort or UnreachableError), or within tolerance
    of the workspace edge, where the nearest pose is the answer."""
    found = _unreachable(arm, target, (tip_name,), start, best_effort, _name(solver), tol,
                         keep_path)
    if isinstance(found, SolveResult):
        return found
    _, pose, at, distance = found
    path = [tuple(start), tuple(pose)] if keep_path else None
    return _result(arm, chain, tip_name, tuple(pose), at, target, iterations=1,
                   error=distance, converged=True, solver="analytic", tol=tol, path=path,
                   note=(_CLAMPED if clamped else "") + "closed form: the target is on the "
                        "workspace edge; nearest pose, within tolerance")


def _iterative_result(arm: Arm, chain, tip_name, target, start, method: Method, solver, tol,
                      max_iter, gain, budget_given, keep_path, best_effort, note):
    found_run = run_problem(PositionProblem(chain, target, tol), method, start, max_iter, gain,
                            keep_path)
    if found_run.converged or found_run.searches > 1 or best_effort:
        # (best effort asks for the closest pose: never one worse than the search reached)
        best, at, error = found_run.q, found_run.tip, found_run.error
    else:
        best, at, error = found_run.last_q, found_run.last_tip, found_run.last_error
    assert best is not None               # every search starts from a pose it measures
    q = tuple(best)
    path = found_run.path
    if path is not None and path[-1] != q:
        path.append(q)
    if not found_run.converged and (solver == "auto" or not budget_given):
        # The method gave up on its own budget: is the target out of reach? The nearest-point
        # search decides (a bounded least-squares minimisation from many seeds), so an
        # unreachable target gets the same answer from every solver, as on closed-form arms;
        # and where it finds no pose, a target that another method meets is still reachable.
        refusal = None
        try:
            found = _unreachable(arm, target, (tip_name,), q, best_effort, _name(solver), tol,
                                 False)
        except UnreachableError as out_of_reach:
            found, refusal = None, out_of_reach
        if refusal is not None or isinstance(found, SolveResult):
            if solver == "auto":
                # auto never refuses a target another method meets: each, as it runs alone
                other = _other_methods(method, lambda m: run_problem(
                    PositionProblem(chain, target, tol), m, start, m.max_iter, m.gain))
                if other is not None:
                    name, met, spent = other
                    result = _new(SolveResult, (tuple(met.q), chain.joint_names, tip_name,
                                                met.tip, target, found_run.iterations + spent,
                                                met.error, True, name, tol, arm.units,
                                                chain.revolute, met.searches - 1, path, None,
                                                None, None, None, None, None))
                    return result._replace(note=note + f"{method.name} did not converge; "
                                           + result.message)
            elif _auto_meets(arm, target, tip_name, start, tol):
                # Reachable (auto meets it), and the named method did not get there: say so.
                result = _new(SolveResult, (q, chain.joint_names, tip_name, at, target,
                                            found_run.iterations, error, error <= tol,
                                            method.name, tol, arm.units, chain.revolute,
                                            found_run.searches - 1, path, None, None, None,
                                            None, None, None))
                return result._replace(note=note + "the target is reachable (auto meets it) "
                                       "but " + result.message)
            if refusal is not None:
                raise refusal
        if isinstance(found, SolveResult):
            # Best effort: the closest pose, after the method's own path and iterations; the
            # method's own best where it came closer than the nearest-point search did.
            if error < found.error and at is not None:
                found = found._replace(angles_rad=q, tip_position=at, error=error,
                                       note=f"best effort: target out of reach; closest pose "
                                            f"found is {error:.3g} {arm.units} away")
            return found._replace(iterations=found_run.iterations,
                                  restarts=found_run.searches - 1,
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
    result = _new(SolveResult, (q, chain.joint_names, tip_name, at, target,
                                found_run.iterations, error, error <= tol, method.name, tol,
                                arm.units, chain.revolute, found_run.searches - 1, path, None,
                                None, None, None, None, None))
    if best_effort and not result.converged and "best effort" not in note:
        note += "best effort: the closest pose the search reached; "
    return result._replace(note=note + result.message) if note else result


def _other_methods(ran: Method, attempt):
    """``(name, search, iterations spent)`` of the first registered method other than ``ran``
    whose run (``attempt(method)``, as the method runs alone) meets the goal, or None."""
    spent = 0
    for other in METHODS.values():
        if other is ran:
            continue
        found = attempt(other)
        spent += found.iterations
        if found.converged:
            return other.name, found, spent
    return None


def _auto_meets(arm: Arm, target, tip_name: str, start, tol: float) -> bool:
    """Whether ``auto`` meets a position goal (it never refuses what another method meets)."""
    try:
        return solve(arm, target, tip=tip_name, start_rad=start, tol=tol).converged
    except UnreachableError:
        return False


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
    level = approach_from_pitch(chain, target, 0.0)
    if level[0] * axis[0] + level[1] * axis[1] < 0.0:
        return ""
    return f" (pitch {math.degrees(math.asin(max(-1.0, min(1.0, axis[2])))):.3g}°)"


def _solve_pose(arm: Arm, target, tip, start_rad, solver, tol, max_iter, gain, best_effort,
                keep_path, approach, pitch_deg, roll_deg, approach_tol_deg) -> SolveResult:
    """:func:`solve` with a pose goal (see :mod:`~servokin.kinematics.goals.pose`)."""
    named = _named_method(solver)
    tol = arm.tolerance if tol is None else check_positive(tol, "tolerance")
    if approach_tol_deg is not None:
        approach_tol_deg = check_positive(approach_tol_deg, "approach tolerance")
    tip_name = arm._tip_name(tip)
    chain, _ = arm.parts(tip_name)
    goal = make_goal(chain, target, approach=approach, pitch_deg=pitch_deg, roll_deg=roll_deg,
                     tol=tol, approach_tol_deg=approach_tol_deg)
    target = goal.target                 # checked there
    if start_rad is None:
        start, clamped = list(chain.rest), False
    else:
        start, clamped = _start_pose(arm, chain, start_rad)
    closed = arm.pose_closed_form(tip_name) if named is None else None
    if solver == "analytic" and closed is None:
        _no_closed_form(chain, tip_name, "pose goals have a closed form only on a chain of a "
                        "base yaw, three parallel pitch joints and a roll joint")
    if solver == "analytic" and goal.approach is None:
        raise KinematicsError(
            "the pose closed form takes a goal with a direction (an approach or a pitch); a "
            "roll alone is not one",
            hint=f"give an approach or a pitch too, or use {CHOOSE_SOLVER.words} or an "
                 "iterative solver", remedies=(CHOOSE_SOLVER,))
    # the method that runs; None: the closed form
    method = None if closed is not None else (_AUTO if named is None else named)
    if closed is not None:
        outcome = closed.solve(goal, start)
        if not outcome.converged and solver != "analytic":
            # The closed form covers pitch goals; anything else (or a miss) goes on to dls.
            method = _AUTO
    budget_given = max_iter is not None
    if method is not None:
        gain = method.pose_gain if gain is None else check_positive(gain, "gain", MAX_GAIN)
        # Pose goals take every method more steps than positions: one budget for all.
        max_iter = AUTO_MAX_ITER if max_iter is None else check_count(max_iter, "max_iter")
        outcome = run(chain, goal, method, start, max_iter, gain, keep_path=keep_path)
    note = _CLAMPED if clamped else ""
    if not outcome.converged and named is not None and not budget_given:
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
    elif not outcome.converged and named is None:
        # Out of reach: the position itself (the same answer as without a pose goal), or the
        # approach at that point (the nearest found is named).
        try:
            solve(arm, target, tip=tip_name, start_rad=start, tol=tol)
        except UnreachableError:
            if not best_effort:
                raise
            note += "best effort: target out of reach; "
        else:
            nearest = nearest_approach(chain, goal, start, closed, outcome)
            # auto never refuses a goal another method meets: each of them, as it runs alone
            other = (None if nearest is not None and nearest.converged else
                     _other_methods(_AUTO, lambda m: run(chain, goal, m, start, AUTO_MAX_ITER,
                                                         m.pose_gain)))
            if nearest is not None and nearest.converged:
                # the edge of what the arm can take there is within the goal's tolerance
                outcome = nearest
            elif other is not None:
                name, met, spent = other
                met.iterations = outcome.iterations + spent      # over every method tried
                outcome, method = met, METHODS[name]
                note += f"{_AUTO.name} did not meet the goal; "
            else:
                if nearest is not None:
                    outcome = nearest
                    what = (f"the nearest it can take there is "
                            f"{_fmt_direction(outcome.axis)}"
                            f"{_pitch_words(chain, target, outcome.axis, pitch_deg)}, "
                            f"{math.degrees(outcome.approach_error):.3g}° off")
                else:
                    what = (f"the nearest found is {_fmt_direction(outcome.axis)}, "
                            f"{math.degrees(outcome.approach_error):.3g}° off, with the tip "
                            f"{outcome.error:.3g} {arm.units} from the target")
                if not best_effort:
                    raise UnreachableError(
                        f"approach {_fmt_direction(goal.approach)} cannot be taken at "
                        f"{_fmt(target)}" + (f" with roll {roll_deg:g}°"
                                              if roll_deg is not None else "") + f": {what}",
                        target=target, nearest=outcome.tip, distance=outcome.error,
                        nearest_approach=outcome.axis,
                        approach_error_deg=math.degrees(outcome.approach_error))
                note += "best effort: approach out of reach at the target; "
    path = outcome.path
    q, tip = outcome.q, outcome.tip
    assert q is not None and tip is not None     # every pose search keeps its best pose
    if path is not None and path[-1] != q:
        path.append(q)
    ax, ay, az = outcome.axis if outcome.axis is not None else tool_axis(chain, q)
    result = SolveResult(
        angles_rad=tuple(q), joint_names=chain.joint_names, tip_name=tip_name,
        tip_position=tip, target=target, iterations=outcome.iterations,
        error=outcome.error, converged=outcome.converged,
        solver="analytic" if method is None else method.name, tolerance=tol, units=arm.units,
        revolute=chain.revolute, restarts=max(outcome.searches - 1, 0), path=path,
        approach=(ax, ay, az),
        approach_goal=None if goal.approach is None else tuple(goal.approach),
        approach_error_deg=(None if goal.approach is None
                            else math.degrees(outcome.approach_error)),
        roll_deg=(None if goal.roll_index is None else math.degrees(q[goal.roll_index])))
    return result._replace(note=note + result.message) if note else result


def nearest_approach(chain, goal: PoseGoal, start, closed, found: Search) -> Search | None:
    """With the tip at the goal's target (within its tolerance), the tool axis nearest the
    goal's direction that the arm can take there, as a Search (``approach_error`` against the
    goal; ``converged`` when that is within the goal's tolerance after all), or None when
    none was found.

    On a chain with the closed form the directions of the vertical plane through the target
    are searched (see :meth:`~servokin.kinematics.closed.YawPlanarRoll.nearest_in_plane`);
    elsewhere, or where that finds none, the position alone is solved from ``found`` (the pose
    that came nearest to both), which keeps its tool axis as near as the position allows: a
    direction the arm can take there, not proven the nearest one.
    """
    if closed is not None:
        near = closed.nearest_in_plane(goal, start)
        if near is not None:
            return near
    if found.q is None or goal.approach is None:
        return None
    position = PoseGoal(goal.target, None, goal.roll_index, goal.roll_rad, goal.tol,
                        goal.approach_tol_rad)
    problem = PoseProblem(chain, position)
    result = Search()
    search(problem, METHODS["dls"], problem.clamp(found.q), NEAREST_POSITION_ITER, 1.0, result)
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
