"""Moves that real servos can finish: arrival under load, sag compensation, and the torque
check before a move.

A position servo holding a load settles short of its goal (:mod:`.torque`). :class:`Sag`
keeps what a move's goals, arrival and corrections need to know of that:

* **compensation** (on by default when the arm has masses): every goal is offset by the
  deflection predicted at its pose, for the direction each joint is moving in (friction holds
  a joint that moves against its load further back than one that moves with it), and the
  offset goal is clamped into the calibrated range (``clamped`` names the joints where that
  cost accuracy); once the joints stop, they are corrected from the encoder readings until
  each reads its target within :data:`CORRECTION_TICKS` and, for a target point, the tip
  read from them is within the arm's tolerance (at most :data:`MAX_CORRECTIONS` times): where a joint did not move at a correction (friction held it on the far side of
  its band), the next goals go across the band, half of it at a time;
* **arrival**: a joint has arrived when it has stopped (two readings a control period apart
  agree within a tick) anywhere between its goal and where the predicted load would hold it,
  widened by friction, the dead band and the settle tolerance; without masses this is the
  plain settle tolerance, as before;
* **the torque check**: a move whose path needs more than a safe share of a servo's stall
  torque, with the payload given, is refused before anything moves
  (:meth:`LoadModel.check <servokin.controller.torque.LoadModel.check>`).
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

from ..errors import InvalidTargetError
from .torque import LoadModel

#: a joint within this many ticks of its target needs no correction
CORRECTION_TICKS = 1
#: corrections of a move at most
MAX_CORRECTIONS = 8
#: readings a control period apart that differ by at most this (ticks) mean a joint stopped
STOPPED_TICKS = 1


class Sag:
    """The load a move meets and how its goals allow for it (see the module).

    Parameters
    ----------
    arm, calibration
        The arm (its masses) and its calibration (bound to it).
    compensation : bool, optional
        Offset goals by the predicted deflection and correct them from the encoders
        (default: when the arm has masses).
    payload_kg : float, optional
        The mass at the tip (default: the arm file's ``payload_kg``).
    """

    def __init__(self, arm, calibration, *, compensation: bool | None = None,
                 payload_kg: float | None = None) -> None:
        self.load = LoadModel(arm, calibration)
        self.calibration = calibration
        self.compensation = self.load.has_masses if compensation is None else bool(compensation)
        self.payload_kg = check_payload(getattr(arm, "payload_kg", 0.0)
                                        if payload_kg is None else payload_kg)
        self._direction: dict[int, int] = {}
        self._pushed: dict[int, float] = {}     # a stuck joint's goal pushed since it stopped
        self._stuck: dict[int, int] = {}        # corrections in a row that did not move it
        self._window: dict[int, tuple[float, float]] = {}
        #: the joints whose offset goal the calibrated range cut short in the last move
        self.clamped: set[str] = set()
        #: corrections made by the last move, and by every move so far
        self.corrections = 0
        self.corrections_total = 0

    @property
    def active(self) -> bool:
        """Whether anything pulls on the arm (masses or a payload): arrival waits for the
        joints to stop rather than to be at their goals."""
        return self.load.has_masses or self.payload_kg > 0.0

    # -- a move --------------------------------------------------------------------------

    def start(self, start_deg: Sequence[float], end_deg: Sequence[float]) -> None:
        """A move from ``start_deg`` to ``end_deg`` begins (degrees, arm order): the
        direction each joint goes, for the friction the goals allow for."""
        self.clamped = set()
        self.corrections = 0
        self._pushed = {}
        self._stuck = {}
        self._direction = {}
        for joint, a, b in zip(self.calibration.joints, start_deg, end_deg):
            ticks = (b - a) * joint.direction * joint.ticks_per_deg
            self._direction[joint.servo_id] = 0 if abs(ticks) < 0.5 else (1 if ticks > 0 else -1)

    def idle(self) -> None:
        """The move is over: goals from now on (a stream, a hold) go nowhere in particular."""
        self._direction = {}

    def check(self, poses_deg: Sequence[Sequence[float]], start_deg: Sequence[float]) -> None:
        """Refuse a move too heavy for a servo (see the module)."""
        self.load.check(poses_deg, self.payload_kg, start_deg)

    def goal_ticks(self, pose_deg: Sequence[float], nominal: Mapping[int, int]) -> dict[int, int]:
        """The goals for ``pose_deg`` given its ``nominal`` ticks: offset by the predicted
        deflection when compensating, clamped into the calibrated range."""
        if not self.compensation or not self.active:
            return dict(nominal)
        short, spread = self.load.deflection(pose_deg, self.payload_kg)
        goals = {}
        for joint, drive in zip(self.calibration.joints, self.load.drives):
            i = joint.servo_id
            offset = short[i]
            moving = self._direction.get(i, 0)
            if moving and drive.stiffness_nm_per_tick:
                # friction stops a moving joint short of where the loop alone would hold it
                offset += moving * (spread[i] - drive.deadband_ticks)
            goals[i] = self._inside(joint, nominal[i] + offset)
        return goals

    def _inside(self, joint, tick: float) -> int:
        """``tick`` rounded into the joint's calibrated range; a clamp is remembered (the
        joint will end short of its target)."""
        tick = round(tick)
        if not joint.min_tick <= tick <= joint.max_tick:
            self.clamped.add(joint.joint)
            tick = min(max(tick, joint.min_tick), joint.max_tick)
        return tick

    def expect(self, pose_deg: Sequence[float], goals: Mapping[int, int],
               settle_ticks: int) -> None:
        """Where each joint may stop for ``goals`` at ``pose_deg``: between its goal and
        where the load holds it, widened by friction, dead band and ``settle_ticks``."""
        if not self.active:
            self._window = {}
            return
        short, spread = self.load.deflection(pose_deg, self.payload_kg)
        self._window = {}
        for i, goal in goals.items():
            held = goal - short.get(i, 0.0)
            low, high = min(goal, held), max(goal, held)
            slack = spread.get(i, 0.0) + settle_ticks
            self._window[i] = (low - slack, high + slack)

    def within(self, ticks: Mapping[int, int], goals: Mapping[int, int],
               settle_ticks: int) -> bool:
        """Whether every servo reads where it may stop for ``goals`` (the plain settle
        tolerance for a servo the load model says nothing of)."""
        window = self._window
        for i, goal in goals.items():
            bounds = window.get(i)
            if bounds is None:
                if abs(ticks[i] - goal) > settle_ticks:
                    return False
            elif not bounds[0] <= ticks[i] <= bounds[1]:
                return False
        return True

    # -- corrections from the encoders ------------------------------------------------------

    def hold_goals(self, ticks: Mapping[int, int], last_goals: Mapping[int, int] | None
                   ) -> dict[int, int]:
        """Goals that hold the joints where ``ticks`` reads them: the last goals where the
        joints stand where those hold them, else (compensating) the reading plus the
        predicted deflection there."""
        if last_goals is not None and self.active and self._window \
                and self.within(ticks, last_goals, CORRECTION_TICKS):
            return dict(last_goals)
        if not self.compensation or not self.active:
            return dict(ticks)
        pose = self.calibration.ticks_to_angles(ticks)
        self._direction = {}
        return self.goal_ticks(pose, ticks)

    def residuals(self, ticks: Mapping[int, int], targets: Mapping[int, int],
                  goals: Mapping[int, int], within: int = CORRECTION_TICKS) -> dict[int, int]:
        """Targets minus readings of the joints off by more than ``within`` ticks, but
        those whose goal the calibrated range already holds at its end (a correction could
        not move them further that way)."""
        out = {}
        for joint in self.calibration.joints:
            i = joint.servo_id
            r = targets[i] - ticks[i]
            if abs(r) <= within:
                continue
            if (r > 0 and goals[i] >= joint.max_tick) or (r < 0 and goals[i] <= joint.min_tick):
                continue
            out[i] = r
        return out

    def corrected(self, pose_deg: Sequence[float], goals: Mapping[int, int],
                  residuals: Mapping[int, int], stuck: set[int]) -> dict[int, int]:
        """``goals`` moved by the ``residuals``, inside the calibrated range. A joint in
        ``stuck`` did not move at the last correction: friction holds it within its band,
        so its goal goes half the band (the friction and dead band predicted at
        ``pose_deg``) further each time, up to all of it, beyond the residual, counting what
        was pushed since it stopped."""
        out = dict(goals)
        self.corrections += 1
        self.corrections_total += 1
        _, spread = self.load.deflection(pose_deg, self.payload_kg)
        for joint in self.calibration.joints:
            i = joint.servo_id
            r = residuals.get(i)
            if r is None:
                continue
            if i in stuck:
                # friction holds it somewhere in its band: push across it half a band at a
                # time (all of it at once overshoots a joint held near the middle)
                count = self._stuck.get(i, 0) + 1
                self._stuck[i] = count
                wanted = math.copysign(min(count, 2) * spread.get(i, 0.0) + abs(r), r)
                step = wanted - self._pushed.get(i, 0.0)
                self._pushed[i] = wanted
            else:
                step = float(r)
                self._pushed[i] = step
                self._stuck[i] = 0
            out[i] = self._inside(joint, out[i] + step)
        return out


def check_payload(payload_kg) -> float:
    """A payload as a float, or InvalidTargetError for anything but a mass of 0..1000 kg."""
    try:
        value = float(payload_kg)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and 0.0 <= value <= 1000.0):
        raise InvalidTargetError(f"the payload must be a mass from 0 to 1000 kg, not "
                                 f"{payload_kg!r}")
    return value


def stopped(before: Mapping[int, int] | None, now: Mapping[int, int]) -> bool:
    """Whether two readings a control period apart show every joint standing."""
    return before is not None and all(abs(now[i] - before[i]) <= STOPPED_TICKS for i in now)
