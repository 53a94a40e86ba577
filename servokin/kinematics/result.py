"""What :func:`~servokin.kinematics.solve` returns: :class:`SolveResult`.

A named tuple: a solve that takes a few microseconds must not spend as long again building its
answer (a frozen dataclass's ``__init__`` sets each field through ``object.__setattr__``).
"""

from __future__ import annotations

import math
from typing import NamedTuple


class FrameOutcome(NamedTuple):
    """What a full-orientation solve adds to its :class:`SolveResult` (see there)."""

    orientation: tuple[float, float, float, float]
    orientation_goal: tuple[float, float, float, float]
    orientation_error_deg: float
    orientation_tolerance_deg: float
    met: tuple[str, ...]
    priority: str


class SolveResult(NamedTuple):
    """What a solve did (immutable).

    Parameters
    ----------
    angles_rad : tuple of float, shape (n,)
        The pose, over ``joint_names``: radians for revolute joints, arm units for prismatic
        ones (``revolute`` False), within the joint limits.
    joint_names : tuple of str, shape (n,)
        The chain's joints, root first (for a single-chain arm exactly ``arm.joint_names``).
    tip_name : str
        The end effector solved for.
    tip_position : tuple of 3 floats
        Where the pose puts the tip (the chain's forward kinematics), arm units, base frame.
    target : tuple of 3 floats
        The goal's point, arm units, base frame.
    iterations : int
        Steps over all searches (1 for a closed form).
    error : float
        |tip_position − target|, arm units.
    converged : bool
        Whether the goal was met within the tolerances.
    solver : str
        The method that ran (``analytic`` for a closed form).
    tolerance : float
        The position tolerance, arm units.
    units : str
        The arm's length unit.
    revolute : tuple of bool, shape (n,)
        Per joint, whether it turns (else it slides).
    restarts : int
        Seeded restarts (``searches`` = restarts + 1).
    path : list of tuple, optional
        None unless asked for; else the start pose followed by every pose the solver
        visited, each within the limits (a restart shows as a jump to its seed pose), ending
        with the returned pose.
    note : str, optional
        When set, replaces the generated :attr:`message`.
    approach : tuple of 3 floats, optional
        Pose goals: the achieved unit tool axis, base frame.
    approach_goal : tuple of 3 floats, optional
        Pose goals: the goal direction (unit).
    approach_error_deg : float, optional
        Pose goals: the angle between ``approach`` and ``approach_goal``, degrees.
    roll_deg : float, optional
        Pose goals with a roll: the roll joint's value, degrees.
    orientation : tuple of 4 floats, optional
        Full-orientation goals: the tip frame's achieved orientation, a unit quaternion
        (w, x, y, z) in the base frame (``w >= 0``).
    orientation_goal : tuple of 4 floats, optional
        Full-orientation goals: the goal orientation, likewise.
    orientation_error_deg : float, optional
        Full-orientation goals: the angle of the turn between the two, degrees.
    orientation_tolerance_deg : float, optional
        Full-orientation goals: the angle that counts as reached, degrees.
    met : tuple of str, optional
        Full-orientation goals: the parts met within their tolerances (``"position"``,
        ``"orientation"``), position first; both when converged.
    priority : str, optional
        Full-orientation goals: which part was met first where both could not be
        (``"position"``, ``"orientation"``), or ``"weighted"`` (a compromise by weights).

    The six full-orientation attributes are read from ``frame``, a :class:`FrameOutcome`.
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
    approach: tuple[float, float, float] | None = None
    approach_goal: tuple[float, float, float] | None = None
    approach_error_deg: float | None = None
    roll_deg: float | None = None
    #: Full-orientation goals: what the properties below read (None otherwise: one field
    #: where six would make every result's tuple longer).
    frame: FrameOutcome | None = None

    @property
    def orientation(self) -> tuple[float, float, float, float] | None:
        """Full-orientation goals: the achieved orientation (see the class docstring)."""
        return None if self.frame is None else self.frame.orientation

    @property
    def orientation_goal(self) -> tuple[float, float, float, float] | None:
        """Full-orientation goals: the goal orientation, a quaternion (w, x, y, z)."""
        return None if self.frame is None else self.frame.orientation_goal

    @property
    def orientation_error_deg(self) -> float | None:
        """Full-orientation goals: the angle between achieved and goal, degrees."""
        return None if self.frame is None else self.frame.orientation_error_deg

    @property
    def orientation_tolerance_deg(self) -> float | None:
        """Full-orientation goals: the angle that counts as reached, degrees."""
        return None if self.frame is None else self.frame.orientation_tolerance_deg

    @property
    def met(self) -> tuple[str, ...] | None:
        """Full-orientation goals: the parts met, position first."""
        return None if self.frame is None else self.frame.met

    @property
    def priority(self) -> str | None:
        """Full-orientation goals: the part met first, or ``"weighted"``."""
        return None if self.frame is None else self.frame.priority

    @property
    def angles_deg(self) -> tuple[float, ...]:
        """The pose in degrees (prismatic joints in arm units), over ``joint_names``."""
        return tuple(math.degrees(v) if r else v for v, r in zip(self.angles_rad, self.revolute))

    @property
    def searches(self) -> int:
        """Searches run: the first one and every restart."""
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
        text = (f"{what} did not converge: {self.iterations} iteration"
                f"{'s' if self.iterations != 1 else ''} in {self.searches} "
                f"search{'es' if self.searches != 1 else ''}, error {self.error:.3g} "
                f"{self.units} {'>' if self.error > self.tolerance else '<='} tolerance "
                f"{self.tolerance:g}")
        if self.orientation_error_deg is not None and self.orientation_tolerance_deg:
            off = self.orientation_error_deg > self.orientation_tolerance_deg
            text += (f", orientation {self.orientation_error_deg:.3g}° "
                     f"{'>' if off else '<='} tolerance {self.orientation_tolerance_deg:g}°")
        return text

    def as_dict(self, *, path: bool = False) -> dict:
        """The JSON form the command line prints (``servokin ik --json``).

        Parameters
        ----------
        path : bool
            Add ``path_deg``, the path in degrees, where one was kept.

        Returns
        -------
        dict
            ``target``, ``angles_deg``, ``tip``, ``error``, ``iterations``, ``converged``,
            ``solver``, ``joint_names``, ``tip_name``, ``restarts``, ``searches``,
            ``tolerance``, ``units``, ``message``; the pose-goal and full-orientation
            fields where set (``orientation``, ``orientation_goal`` as quaternions w, x, y,
            z; ``orientation_error_deg``, ``orientation_tolerance_deg``, ``met``,
            ``priority``).
        """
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
        if self.orientation_goal is not None:
            out.update(orientation=list(self.orientation or ()),
                       orientation_goal=list(self.orientation_goal),
                       orientation_error_deg=self.orientation_error_deg,
                       orientation_tolerance_deg=self.orientation_tolerance_deg,
                       met=list(self.met or ()), priority=self.priority)
        if path and self.path is not None:
            out["path_deg"] = [[math.degrees(v) if r else v for v, r in zip(q, self.revolute)]
                               for q in self.path]
        return out

    def __repr__(self) -> str:
        angles = ", ".join(f"{n}={v:.4g}" for n, v in zip(self.joint_names, self.angles_deg))
        return (f"SolveResult({self.solver}, converged={self.converged}, error={self.error:.3g}, "
                f"iterations={self.iterations}, {angles})")
