"""The demo: the study's ball floats along a closed path and the arm reaches for it, each
target solved by each named solver in turn, moving the servos.

This module holds the parts that do not need a terminal: the ball's path, the loop that
solves and moves, one :class:`DemoRow` per (target, solver) and the per-solver comparison.
``servokin demo`` (``servokin.cli.demo``) prints them.

The path
    An ellipse with a radial wobble around the tip of a *centre pose* (each joint in the middle
    of the angles it may be commanded to: the arm's limits ∩ the calibrated range), in the plane
    that faces the chain's root, so that every joint has to work: for the thesis arm a loop
    about 1.4 units wide and 0.95 high in front of and below the shoulder. Every point is
    checked with :meth:`Arm.reachable` (the closed form where there is one); when one is not,
    the whole loop shrinks towards its centre until all are.

A fair comparison
    For each target every solver starts from the same pose (where the arm was before the
    target), so their iteration counts and times compare like with like; the arm moves to each
    solver's answer in turn. A solver that does not converge moves nothing (as in
    ``servokin move``) and its row says so.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

from ..errors import ConfigError

Point = tuple[float, float, float]

DEFAULT_SOLVERS = ("ccd", "jacobian")
DEFAULT_TARGETS = 24
# Semi-axes of the loop as fractions of the distance root -> centre: across, up/down, radial.
PATH_SHAPE = (0.30, 0.20, 0.10)
_SHRINK = 0.6
_SHRINK_TRIES = 8


# -- the path ---------------------------------------------------------------------------------

def _unit(v: Sequence[float]) -> tuple[float, float, float]:
    n = math.sqrt(sum(c * c for c in v))
    return (v[0] / n, v[1] / n, v[2] / n)


def _cross(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def centre_pose_deg(arm, calibration=None) -> tuple[float, ...]:
    """Each joint in the middle of the angles it may be commanded to (arm order, degrees)."""
    if calibration is not None:
        ranges = [j.angle_range_deg for j in calibration.joints]
    else:
        ranges = list(arm.limits_deg)
    return tuple((lo + hi) / 2.0 for lo, hi in ranges)


def ball_path(arm, count: int = DEFAULT_TARGETS, *, tip: str | None = None, laps: int = 1,
              calibration=None) -> list[Point]:
    """``count`` targets per lap along the demo's closed loop (see the module docstring).

    Parameters
    ----------
    arm : Arm
    count : int
        Targets per lap, at least 3.
    tip : str, optional
        End effector (default the arm's first).
    laps : int
        How many times round the loop.
    calibration : Calibration, optional
        Bound to the arm; narrows the centre pose to the calibrated ranges.

    Returns
    -------
    list of (x, y, z)
        ``count * laps`` points in the arm's units and base frame, each reachable.
    """
    if count < 3:
        raise ValueError(f"the path needs at least 3 targets, not {count}")
    if laps < 1:
        raise ValueError(f"laps must be at least 1, not {laps}")
    tip_name = tip or arm.tips[0]
    centre_deg = centre_pose_deg(arm, calibration)
    q_centre = [math.radians(a) if r else a for a, r in zip(centre_deg, arm.revolute)]
    centre = arm.fk(q_centre).tips[tip_name]
    root = arm.workspace(tip_name).center
    offset = tuple(c - r for c, r in zip(centre, root))
    radius = math.sqrt(sum(c * c for c in offset))
    if radius < 1e-9:
        raise ConfigError("the demo path needs the tip away from the chain's root at the centre "
                          "pose", path=arm.path, field="joints")
    radial = _unit(offset)
    # "Across": the world axis least aligned with the radial direction, made orthogonal to it.
    axis = min(range(3), key=lambda i: abs(radial[i]))
    world = [0.0, 0.0, 0.0]
    world[axis] = 1.0
    dot = sum(w * r for w, r in zip(world, radial))
    across = _unit([w - dot * r for w, r in zip(world, radial)])
    up = _cross(radial, across)
    a, b, c = (f * radius for f in PATH_SHAPE)
    for _ in range(_SHRINK_TRIES + 1):
        lap = []
        for k in range(count):
            t = 2.0 * math.pi * k / count
            ca, sb, s2 = a * math.cos(t), b * math.sin(t), c * math.sin(2.0 * t)
            lap.append(tuple(centre[i] + ca * across[i] + sb * up[i] + s2 * radial[i]
                             for i in range(3)))
        if all(arm.reachable(p, tip_name) for p in lap):
            return [p for _ in range(laps) for p in lap]
        a, b, c = a * _SHRINK, b * _SHRINK, c * _SHRINK
    raise ConfigError("found no closed demo path the arm can reach around its centre pose",
                      path=arm.path, field="joints")


# -- one row per (target, solver) ---------------------------------------------------------------

@dataclass(frozen=True)
class DemoRow:
    """One solver's answer for one target, and what the arm then did."""

    index: int                      # target number, from 1
    target: Point
    solver: str                     # as asked for (``auto`` included)
    iterations: int
    error: float                    # the solver's residual: |tip(solution) - target|
    converged: bool
    solve_s: float                  # wall time of the solve alone
    restarts: int
    angles_deg: tuple[float, ...]   # the solution over every joint of the arm
    moved: bool                     # the arm was sent there (only when converged)
    reached: bool                   # the servos arrived before the timeout
    achieved: Point                 # tip from the present positions after the move
    achieved_error: float           # |achieved - target|, after quantisation to ticks
    clamped: tuple[str, ...] = ()
    message: str = ""
    method: str = ""                # what ran (``auto`` runs ``analytic`` or ``dls``)

    def to_json(self) -> dict:
        return {"type": "row", "index": self.index, "target": list(self.target),
                "solver": self.solver, "method": self.method, "iterations": self.iterations, "error": self.error,
                "converged": self.converged, "time_ms": round(self.solve_s * 1e3, 4),
                "restarts": self.restarts, "angles_deg": [round(a, 4) for a in self.angles_deg],
                "moved": self.moved, "reached": self.reached, "achieved": list(self.achieved),
                "achieved_error": self.achieved_error, "clamped": list(self.clamped),
                "message": self.message}


def _full_pose(arm_joint_names, base_deg, chain_names, chain_deg) -> tuple[float, ...]:
    full = list(base_deg)
    index = {n: i for i, n in enumerate(arm_joint_names)}
    for name, value in zip(chain_names, chain_deg):
        full[index[name]] = value
    return tuple(full)


class TimeLapse:
    """A clock for a simulated arm nobody watches live: each sleep of the controller passes
    in ``1 / factor`` of the time (the simulated servos, given this clock, move by it), so
    a demo whose moves take 48 s runs in 48 / factor s and its rows still come one by one.
    Call it for the time (seconds); :meth:`sleep` waits."""

    def __init__(self, factor: float, *, wall: Callable[[], float] = time.monotonic,
                 wait: Callable[[float], object] = time.sleep) -> None:
        if not factor >= 1.0:
            raise ValueError(f"a time lapse speeds time up: factor >= 1, not {factor!r}")
        self.factor = float(factor)
        self._wall, self._wait = wall, wait
        self._start = wall()
        self._skipped = 0.0             # simulated seconds not waited for in wall time

    def __call__(self) -> float:
        return self._wall() - self._start + self._skipped

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            self._wait(seconds / self.factor)
            self._skipped += seconds * (1.0 - 1.0 / self.factor)


def run_demo(controller, targets: Iterable[Sequence[float]], *,
             solvers: Sequence[str] = DEFAULT_SOLVERS, tip: str | None = None,
             on_row: Callable[[DemoRow], None] | None = None, tol: float | None = None,
             max_iter: int | None = None, gain: float | None = None,
             timer: Callable[[], float] = time.perf_counter) -> list[DemoRow]:
    """Solve each target with each solver in turn from the same start pose, move the arm to
    each converged answer, and return (and pass to ``on_row``) one row per solve.

    ``controller`` is a connected :class:`~servokin.controller.ArmController`; its clock paces the
    moves (inject one to run in simulated time); ``timer`` times the solves only.
    """
    arm = controller.arm
    names = arm.joint_names
    pose_deg = tuple(controller.present_deg())
    rows: list[DemoRow] = []
    for index, given in enumerate(targets, start=1):
        x, y, z = given
        target: Point = (float(x), float(y), float(z))
        start_deg = pose_deg
        start_rad = [math.radians(a) if r else a for a, r in zip(start_deg, arm.revolute)]
        for solver in solvers:
            t0 = timer()
            result = controller.solve(target, tip=tip, start_rad=start_rad, solver=solver,
                                      tol=tol, max_iter=max_iter, gain=gain)
            solve_s = timer() - t0
            angles = _full_pose(names, start_deg, result.joint_names, result.angles_deg)
            if result.converged:
                report = controller.move_joints(angles, target=target)
                pose_deg = tuple(report.commanded_deg)
                achieved = tuple(report.achieved_tip)
                if tip is not None:
                    achieved = _tip_of(arm, report.achieved_deg, tip)
                moved, reached, clamped = True, report.reached, tuple(report.clamped)
            else:
                present = controller.present_deg()
                achieved = _tip_of(arm, present, tip or arm.tips[0])
                moved, reached, clamped = False, False, ()
            row = DemoRow(index=index, target=target, solver=solver, method=result.solver,
                          iterations=result.iterations, error=float(result.error),
                          converged=bool(result.converged), solve_s=solve_s,
                          restarts=result.restarts, angles_deg=angles, moved=moved,
                          reached=reached, achieved=achieved,
                          achieved_error=math.dist(achieved, target), clamped=clamped,
                          message=result.message)
            rows.append(row)
            if on_row is not None:
                on_row(row)
    return rows


def _tip_of(arm, angles_deg, tip: str) -> Point:
    q = [math.radians(a) if r else a for a, r in zip(angles_deg, arm.revolute)]
    return tuple(arm.fk(q).tips[tip])


# -- the comparison -------------------------------------------------------------------------------

def summarise(rows: Sequence[DemoRow], solvers: Sequence[str] | None = None) -> dict:
    """Per solver: runs, converged, success rate, median and mean iterations, median solve time
    (ms), worst residual and worst achieved error. Solvers in first-seen order."""
    order = list(solvers) if solvers else []
    for row in rows:
        if row.solver not in order:
            order.append(row.solver)
    out: dict[str, dict[str, float | None]] = {}
    for solver in order:
        mine = [r for r in rows if r.solver == solver]
        if not mine:
            out[solver] = {"runs": 0, "converged": 0, "success_rate": None,
                           "median_iterations": None, "mean_iterations": None,
                           "median_time_ms": None, "worst_error": None,
                           "worst_achieved_error": None}
            continue
        iterations = [r.iterations for r in mine]
        converged = sum(1 for r in mine if r.converged)
        out[solver] = {
            "runs": len(mine), "converged": converged,
            "success_rate": converged / len(mine),
            "median_iterations": statistics.median(iterations),
            "mean_iterations": statistics.fmean(iterations),
            "median_time_ms": statistics.median(r.solve_s for r in mine) * 1e3,
            "worst_error": max(r.error for r in mine),
            "worst_achieved_error": max(r.achieved_error for r in mine),
        }
    return out
