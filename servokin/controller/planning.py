"""Planning a move: targets solved within what the servos may really reach, and the geometry
the controller reports (where the tip is, where its tool axis points, how far from a target
it may end).

Every solve is within the commandable limits, the arm's joint limits ∩ the calibrated range,
so an answer is a pose the arm can take; a target that needs more is an
:class:`~servokin.errors.UnreachableError` naming the nearest point reachable within that range.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

from ..calibration import Calibration
from ..arguments import numbers, shown_value
from ..errors import InvalidTargetError, UnreachableError
from .reports import Vector3


class Planner:
    """Solves and measures for ``arm`` within ``calibration`` (bound to the arm)."""

    def __init__(self, arm, calibration: Calibration) -> None:
        self.arm = arm
        self.calibration = calibration

    @property
    def commandable_limits_rad(self) -> tuple[tuple[float, float], ...]:
        """Per joint (arm order), the angles it may be commanded to in radians: its limits ∩
        its calibrated range."""
        return tuple((math.radians(lo), math.radians(hi))
                     for lo, hi in (j.angle_range_deg for j in self.calibration.joints))

    def solve(self, target: Sequence[float], **options: Any):
        """:func:`servokin.kinematics.solve` for this arm within
        :attr:`commandable_limits_rad`.

        Parameters
        ----------
        target : sequence of float
            (x, y, z), arm units, base frame.
        **options
            As for :func:`~servokin.kinematics.solve`, but ``limits``.

        Returns
        -------
        SolveResult
            An unreachable target raises :class:`UnreachableError` naming the nearest point
            reachable within the calibrated range.
        """
        from ..kinematics import solve

        limits = self.commandable_limits_rad
        narrower = any(lo > a + 1e-12 or hi < b - 1e-12
                       for (lo, hi), (a, b) in zip(limits, self.arm.limits_rad))
        try:
            return solve(self.arm, target, limits=limits, **options)
        except UnreachableError as error:
            if not narrower:
                raise
            raise UnreachableError(
                error.message.replace(": the nearest reachable point",
                                      " within the calibrated range: the nearest reachable point",
                                      1),
                target=error.target, nearest=error.nearest, distance=error.distance,
                hint="the calibration allows " + ", ".join(
                    f"{j.joint} {j.angle_range_deg[0]:.1f}..{j.angle_range_deg[1]:.1f}°"
                    for j in self.calibration.joints)) from None

    def solve_for_move(self, target: Sequence[float], start_rad: Sequence[float], *,
                       solver: str, tip: str | None, keep_path: bool, **options):
        """The converged solution a move to ``target`` goes by, from ``start_rad``; anything
        else (no convergence, a target whose coordinates overflow the solvers' arithmetic)
        is an :class:`UnreachableError` saying the arm did not move."""
        try:
            result = self.solve(target, tip=tip, start_rad=start_rad, solver=solver,
                                keep_path=keep_path, **options)
        except OverflowError:
            # A finite but enormous target (1e154) overflows the solvers' arithmetic: it is
            # out of reach, and must be one clear error, not a traceback.
            raise UnreachableError(
                f"the target {tuple(target)} is far out of reach (its coordinates overflow "
                f"the solver's arithmetic); the arm did not move", target=tuple(target)) from None
        if not result.converged:
            raise UnreachableError(
                f"the {result.solver} solver did not reach {tuple(result.target)}: "
                f"{result.message}; the arm did not move",
                target=result.target, nearest=result.tip_position, distance=result.error)
        return result

    def waypoints(self, result, start_rad: Sequence[float],
                  stream: bool) -> list[tuple[float, ...]]:
        """The poses over every joint (degrees) a move to ``result`` goes through: with
        ``stream``, every iteration the solver kept, then its answer."""
        poses = []
        if stream and result.path:
            poses = [self.full_pose(start_rad, result.joint_names, pose) for pose in result.path]
        poses.append(self.full_pose(start_rad, result.joint_names, result.angles_rad))
        return poses

    def full_pose(self, start_rad: Sequence[float], joint_names: Sequence[str],
                  pose_rad: Sequence[float]) -> tuple[float, ...]:
        """A pose over all arm joints (degrees) from a chain pose (radians)."""
        names = list(self.arm.joint_names)
        full = [math.degrees(a) for a in start_rad]
        for name, angle in zip(joint_names, pose_rad):
            full[names.index(name)] = math.degrees(angle)
        return tuple(full)

    def tip_tolerance(self, angles_deg: Sequence[float], tip: str | None,
                      settle_ticks: int) -> float:
        """How far from a target the tip may end and the move still count as reached, at
        ``angles_deg``: the arm's tolerance plus how far the tip moves when every joint is off
        by ``settle_ticks`` and half a tick (first order, from the Jacobian)."""
        chain = self.arm.chain(tip)
        q_rad = [math.radians(a) for a in numbers(angles_deg, "angles_deg",
                                                  len(self.arm.joint_names))]
        _, jx, jy, jz = chain.tip_and_jacobian(self.arm.chain_pose(q_rad, chain.tip_name))
        slack = 0.0
        for k, index in enumerate(chain.indices):
            joint = self.calibration.joints[index]
            step_rad = math.radians((settle_ticks + 0.5) / joint.ticks_per_deg)
            slack += math.sqrt(jx[k] ** 2 + jy[k] ** 2 + jz[k] ** 2) * step_rad
        return self.arm.tolerance + slack

    def tip_at(self, angles_deg: Sequence[float], tip: str | None = None) -> Vector3:
        """Where a tip is for a pose over every joint.

        Parameters
        ----------
        angles_deg : sequence of float
            One angle per joint, degrees, arm order.
        tip : str, optional
            The end effector (default: the arm's first).

        Returns
        -------
        (float, float, float)
            Arm units, base frame.
        """
        angles_deg = numbers(angles_deg, "angles_deg", len(self.arm.joint_names))
        fk = self.arm.fk([math.radians(a) for a in angles_deg])
        if tip is not None and tip not in fk.tips:
            raise InvalidTargetError(f"the arm has no tip {shown_value(tip)}",
                                     hint="its tips: " + ", ".join(fk.tips))
        x, y, z = fk.tip if tip is None else fk.tips[tip]
        return (x, y, z)

    def tool_axis_at(self, angles_deg: Sequence[float], tip: str | None = None) -> Vector3:
        """Where a tip's tool axis points for a pose over every joint (as :meth:`tip_at`).

        Returns
        -------
        (float, float, float)
            A unit vector, base frame.
        """
        return self.arm.tool_axis([math.radians(a) for a in angles_deg], tip)

    def approach_at(self, angles_deg: Sequence[float], tip: str | None, target,
                    goal: Mapping[str, Any]) -> tuple[Vector3, float | None]:
        """The tool axis at a pose and its angle to the direction of a pose goal.

        Parameters
        ----------
        angles_deg : sequence of float
            One angle per joint, degrees, arm order.
        tip : str or None
            The end effector.
        target : sequence of float
            Where the goal puts the tip (arm units).
        goal : mapping
            ``approach``, ``pitch_deg``, ``roll_deg``, as
            :func:`~servokin.kinematics.solve` takes them.

        Returns
        -------
        ((float, float, float), float or None)
            The tool axis (unit, base frame) and its angle to the goal's direction in
            degrees; None for a goal without a direction (a roll alone).
        """
        from ..kinematics.pose import angle_between, make_goal

        axis = self.tool_axis_at(angles_deg, tip)
        wanted = make_goal(self.arm.chain(tip), target, tol=self.arm.tolerance, **goal).approach
        return axis, None if wanted is None else math.degrees(angle_between(axis, wanted))

    def orientation_at(self, angles_deg: Sequence[float], tip: str | None,
                       orientation) -> tuple[tuple[float, float, float, float], float]:
        """The tip frame's orientation at a pose over every joint (a unit quaternion w, x, y,
        z, base frame) and its angle to a goal orientation (a 3 x 3 matrix or a quaternion),
        degrees."""
        from ..kinematics.goals.frame import rotation_angle
        from ..kinematics.rotations import aligned, check_orientation, quaternion_from_matrix

        name = self.arm.chain(tip).tip_name
        _, rotation = self.arm.tip_frames([math.radians(a) for a in angles_deg])[name]
        goal = check_orientation(orientation)
        return (aligned(quaternion_from_matrix(rotation), quaternion_from_matrix(goal)),
                math.degrees(rotation_angle(goal, rotation)))

    def with_goal(self, report, result):
        """``report`` of a move to ``result``'s target (a MoveReport), with the tip it placed
        and, for a pose goal, the tool axis at the achieved pose and its angle to the goal;
        for a full orientation, the achieved orientation and its angle to the goal."""
        from dataclasses import replace

        from ..kinematics.rotations import matrix_from_quaternion

        report = replace(report, tip_name=result.tip_name)
        approach = self.approach_error(result, report.achieved_deg)
        if approach is not None:
            report = replace(report, approach=approach[0], approach_error_deg=approach[1])
        if result.orientation_goal is not None:
            quaternion, off = self.orientation_at(
                report.achieved_deg, result.tip_name,
                matrix_from_quaternion(result.orientation_goal))
            report = replace(report, orientation=quaternion, orientation_error_deg=off)
        return report

    def approach_error(self, result, achieved_deg: Sequence[float]
                       ) -> tuple[Vector3, float | None] | None:
        """For a solve with a pose goal: (the tool axis at ``achieved_deg``, its angle to the
        goal direction in degrees, None for a roll alone); None for a position goal."""
        if result.approach_goal is None and result.roll_deg is None:
            return None
        from ..kinematics.pose import angle_between

        axis = self.tool_axis_at(achieved_deg, result.tip_name)
        error = (None if result.approach_goal is None
                 else math.degrees(angle_between(axis, result.approach_goal)))
        return axis, error
