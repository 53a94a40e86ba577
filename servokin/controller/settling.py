"""The end of a move: waiting until the servos have arrived, and correcting the goals from
the encoders when a load holds them short (:mod:`.sag` says where they may stop and by how
much to correct). Parts of :class:`~servokin.controller.motion.Motion`, kept here so that the
motion reads as its plan, drive and report."""

from __future__ import annotations

import contextlib
from typing import TYPE_CHECKING, Iterator, Mapping, Sequence

from ..errors import ServoHardwareError
from .reports import distance
from .sag import MAX_CORRECTIONS, stopped

if TYPE_CHECKING:
    from .motion import Motion


def settle(motion: "Motion", goal_ticks: Mapping[int, int], t0: float, limit_s: float,
           target: Sequence[float] | None) -> bool:
    """Read the positions every control period until the servos have arrived at
    ``goal_ticks`` (True) or ``limit_s`` has passed since ``t0`` (False); under a load they
    must also have stopped (two readings in a row agree)."""
    link = motion.link
    period = 1.0 / link.rate_hz
    goal = motion.last_goal()
    loaded = motion.sag.active
    previous = None
    while True:
        ticks = link.present_ticks()
        motion.stop_if_faulted()
        if motion.arrived(ticks, goal_ticks) and (not loaded or stopped(previous, ticks)):
            motion.notify(goal, motion.calibration.ticks_to_angles(ticks), target)
            return True
        if link.clock() - t0 > limit_s:
            return False
        motion.notify(goal, motion.calibration.ticks_to_angles(ticks), target)
        previous = ticks
        link.sleep(period)


def correct(motion: "Motion", goal_deg: Sequence[float], goal_ticks: Mapping[int, int],
            t0: float, limit_s: float, target: Sequence[float] | None) -> dict[int, int]:
    """After arrival under a load: move the goals by what the encoders say each joint is
    short of its target, until every one reads it within a tick and, with a ``target``
    point, the tip is within the arm's tolerance of it (or :data:`~.sag.MAX_CORRECTIONS` are
    spent, or ``limit_s`` since ``t0``); a servo that reports a fault meanwhile ends the move
    (:class:`~servokin.errors.ServoHardwareError`). Returns the goals in force."""
    link, sag, calibration = motion.link, motion.sag, motion.calibration
    targets = calibration.angles_to_ticks(goal_deg)[0]
    goals = dict(goal_ticks)
    ticks = link.present_ticks()
    stuck: set[int] = set()
    tolerance = motion.planner.arm.tolerance
    for _ in range(MAX_CORRECTIONS):
        residuals = sag.residuals(ticks, targets, goals)
        if not residuals and target is not None and distance(
                motion.planner.tip_at(calibration.ticks_to_angles(ticks)), target) > tolerance:
            residuals = sag.residuals(ticks, targets, goals, within=0)      # the last tick
        if not residuals or link.clock() - t0 > limit_s:
            break
        motion.raise_reported_faults()
        goals = sag.corrected(goal_deg, goals, residuals, stuck)
        motion.write_goals(goals)
        sag.expect(goal_deg, goals, motion.settle_ticks)
        before = ticks
        settle(motion, goals, t0, limit_s, target)
        ticks = link.present_ticks()
        stuck = {i for i in residuals if abs(ticks[i] - before[i]) < 1}
    return goals


@contextlib.contextmanager
def naming_the_joint(calibration, servo_id: int) -> Iterator[None]:
    """A :class:`ServoHardwareError` of servo ``servo_id`` raised inside, with the joint it
    drives named first ("joint shoulder_lift: servo 2 ... reports: overload")."""
    try:
        yield
    except ServoHardwareError as error:
        joint = next((j.joint for j in calibration.joints if j.servo_id == servo_id), None)
        if joint is None:
            raise
        raise ServoHardwareError(f"joint {joint}: {error.message}", servo_id=servo_id,
                                 faults=error.faults, hint=error.hint,
                                 remedies=error.remedies) from None
