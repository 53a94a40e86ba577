"""What the controller reports: a move's outcome (:class:`MoveReport`), an instant of a move
for plots and logs (:class:`Sample`), and one goal of a stream (:class:`StreamStep`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Callable, NamedTuple, Sequence

Vector3 = tuple[float, float, float]


@dataclass(frozen=True)
class Sample:
    """One instant of a move, for plots and logs.

    Parameters
    ----------
    time_s : float
        On the controller's clock, seconds.
    goal_deg : tuple of float
        The goal sent last, degrees, arm order.
    present_deg : tuple of float or None
        The pose read (degrees, arm order); None for a sample that only says a goal went out.
    target : (float, float, float) or None
        Where the tip is going (arm units); None for a move to joint angles.
    tip : (float, float, float) or None
        Where the tip is at ``present_deg`` (arm units).
    """

    time_s: float
    goal_deg: tuple[float, ...]
    present_deg: tuple[float, ...] | None
    target: Vector3 | None
    tip: Vector3 | None


# What the controller tells its observers (the live plot); callbacks must not block.
Observer = Callable[[Sample], None]


class StreamStep(NamedTuple):
    """What :meth:`ArmController.stream_goal <servokin.controller.ArmController.stream_goal>`
    with ``read=True`` returns: the goal it sent (degrees, arm order) and the present pose
    read after the *previous* goal went out (degrees; None on the first call of a stream, or
    when that read failed).

    Parameters
    ----------
    goal_deg : tuple of float
        The goal sent, degrees, arm order.
    present_deg : tuple of float or None
        The pose read after the previous goal, degrees, arm order.
    """

    goal_deg: tuple[float, ...]
    present_deg: tuple[float, ...] | None


@dataclass(frozen=True)
class MoveReport:
    """What a move asked for, what was commanded and what was achieved.

    Parameters
    ----------
    target : (float, float, float) or None
        Where the tip was sent (arm units); None for a move to joint angles.
    requested_deg : tuple of float
        The joint angles asked for, degrees, arm order.
    commanded_deg : tuple of float
        The last goal sent, after clamping into the calibrated range and rounding to ticks.
    commanded_ticks : dict of int to int
        That goal in ticks, by servo id.
    clamped : tuple of str
        The joints whose request was outside their range.
    achieved_deg, achieved_ticks
        The present pose when the move ended (degrees, arm order; ticks by id).
    achieved_tip : (float, float, float)
        Where the tip is then (arm units; ``"achieved"`` in the JSON).
    error : float or None
        Distance from the target to the achieved tip (arm units); None without a target.
    reached : bool
        Every joint arrived before the timeout and, with a target, ``error <= tolerance``.
    converged : bool
        The solver converged (True for joint moves).
    solver : str or None
        The solver that answered, and ``iterations`` its iterations (a line: its waypoints).
    iterations : int or None
    duration_s : float
        How long the move took, seconds.
    goals_sent : int
        Goal packets this move sent.
    arrived : bool
        Every joint arrived before the timeout.
    tolerance : float or None
        The error that counted as reached at the achieved pose (arm units).
    approach : (float, float, float) or None
        Pose goals: the tool axis at the achieved pose (unit, base frame).
    approach_error_deg : float or None
        Pose goals: its angle to the goal direction, degrees.
    max_line_deviation : float or None
        A straight-line move: the farthest the tip was seen from the line (arm units).
    tip_name : str or None
        The end effector the move placed (a move to a target).
    orientation : (float, float, float, float) or None
        Full-orientation goals: the tip frame's orientation at the achieved pose, a unit
        quaternion (w, x, y, z), base frame.
    orientation_error_deg : float or None
        Full-orientation goals: its angle from the goal orientation, degrees.
    corrections : int
        Under a load, with sag compensation: how many times the goals were corrected from
        the encoder readings after the joints stopped.
    compensation_clamped : tuple of str
        The joints whose goal, offset for the sag, the calibrated range cut short: they end
        lower than compensation would have put them.
    why_not : str or None
        When the joints did not arrive: why, in words, as far as it is known.
    """

    target: Vector3 | None
    requested_deg: tuple[float, ...]
    commanded_deg: tuple[float, ...]
    commanded_ticks: dict[int, int]
    clamped: tuple[str, ...]
    achieved_deg: tuple[float, ...]
    achieved_ticks: dict[int, int]
    achieved_tip: Vector3
    error: float | None
    reached: bool
    converged: bool
    solver: str | None = None
    iterations: int | None = None
    duration_s: float = 0.0
    goals_sent: int = 0
    arrived: bool = True
    tolerance: float | None = None
    approach: Vector3 | None = None
    approach_error_deg: float | None = None
    max_line_deviation: float | None = None
    tip_name: str | None = None
    orientation: tuple[float, float, float, float] | None = None
    orientation_error_deg: float | None = None
    corrections: int = 0
    compensation_clamped: tuple[str, ...] = ()
    why_not: str | None = None

    @property
    def achieved(self) -> Vector3:
        """Where the tip is after the move (``achieved_tip``; ``"achieved"`` in the JSON)."""
        return self.achieved_tip

    def to_json(self) -> dict[str, Any]:
        """The ``servokin move --json`` object (fields relied on by scripts).

        Returns
        -------
        dict
            ``target``, ``angles_deg``, ``ticks``, ``achieved``, ``error``, ``converged``,
            ``reached``, ``achieved_deg``, ``requested_deg``, ``clamped``, ``solver``,
            ``iterations``, ``duration_s``, ``goals_sent``, ``arrived``, ``tolerance``; and
            ``approach``, ``approach_error_deg`` for pose goals, ``tip_name`` for a move
            to a target, ``orientation`` (a quaternion w, x, y, z) and
            ``orientation_error_deg`` for full-orientation goals, ``max_line_deviation`` and
            ``waypoints`` for a line; ``corrections`` when the goals were corrected from the
            encoders, ``compensation_clamped`` when the range cut an offset goal short,
            ``why_not`` when the joints did not arrive.
        """
        data: dict[str, Any] = {
            "target": list(self.target) if self.target is not None else None,
            "angles_deg": list(self.commanded_deg),
            "ticks": {str(i): t for i, t in self.commanded_ticks.items()},
            "achieved": list(self.achieved_tip),
            "error": self.error,
            "converged": self.converged,
        }
        data.update(reached=self.reached, achieved_deg=list(self.achieved_deg),
                    requested_deg=list(self.requested_deg), clamped=list(self.clamped),
                    solver=self.solver, iterations=self.iterations,
                    duration_s=round(self.duration_s, 4), goals_sent=self.goals_sent,
                    arrived=self.arrived, tolerance=self.tolerance)
        if self.approach is not None:
            data.update(approach=list(self.approach),
                        approach_error_deg=self.approach_error_deg)
        if self.tip_name is not None:
            data.update(tip_name=self.tip_name)
        if self.orientation is not None:
            data.update(orientation=list(self.orientation),
                        orientation_error_deg=self.orientation_error_deg)
        if self.max_line_deviation is not None:
            # a line: iterations counts its waypoints
            data.update(max_line_deviation=self.max_line_deviation, waypoints=self.iterations)
        if self.corrections:
            data.update(corrections=self.corrections)
        if self.compensation_clamped:
            data.update(compensation_clamped=list(self.compensation_clamped))
        if self.why_not is not None:
            data["why_not"] = self.why_not
        return data


def with_solver(report: MoveReport, solver: str, iterations: int) -> MoveReport:
    """``report`` naming the solver that planned the move and its iterations."""
    return replace(report, solver=solver, iterations=iterations)


def distance(a: Sequence[float], b: Sequence[float]) -> float:
    """The Euclidean distance between two points."""
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))
