"""Motion: goals planned, driven, settled and streamed, each inside the calibrated range.

Every goal goes through :meth:`Motion.goal_ticks` (:meth:`Calibration.angles_to_ticks
<servokin.calibration.Calibration.angles_to_ticks>`), so it is inside the calibrated range
whatever the input, and each tick is checked once more right before it is written (a broken
invariant is a :class:`~servokin.errors.SafetyError`, never a wild servo). Moves are
interpolated in joint space so that no joint moves faster than ``speed_deg_s``; goals are sent
at the control rate. A goal that failed to go out is left to the next one, which supersedes it;
the last one is read back and sent again (the recovery policy's ``goal_confirm_attempts``).

Where a move's rules live: what a goal in ticks is for a pose (:meth:`Motion.goal_ticks`,
offset by the sag predicted under the load when compensating), when a joint has arrived
(:meth:`Motion.arrived`: stopped where its servo can hold it under the load), the corrections
from the encoders after arrival (:meth:`Motion.correct`), all three as :mod:`.sag` works them
out, and what is looked at while driving (:meth:`Motion.drive` reads the present positions
every :data:`OBSERVE_PERIOD_S` or so, and a reading whose status packets report a hardware
fault ends the move there: see :meth:`Motion.stop_if_faulted`). A move too heavy for a servo
is refused before anything moves (:class:`~servokin.errors.OverloadError`).
"""

from __future__ import annotations

import math
import operator
from typing import Any, Iterable, Mapping, Sequence, cast

from ..buses.interface import PreparedWrite
from ..calibration import Calibration
from ..arguments import flag, numbers, real_number, shown_value
from ..errors import CommunicationError, InvalidTargetError, RefusedError, SafetyError, UsageError
from . import faultstop
from .holding import Holding
from .link import Link
from .planning import Planner
from .reports import MoveReport, Observer, Sample, Vector3, distance, with_solver
from .sag import CORRECTION_TICKS, Sag
from .settling import correct, naming_the_joint, settle

DEFAULT_SPEED_DEG_S = 30.0      # gentle for a hobby arm; users raise it with --speed
MAX_SPEED_DEG_S = 360.0         # beyond this hobby servos cannot follow anyway
MIN_SPEED_DEG_S = 0.1           # below, a move across a joint's range takes half an hour
DEFAULT_RATE_HZ = 50.0          # goal updates per second while moving
MAX_RATE_HZ = 1000.0            # more goals a second than any serial bus can carry
#: What move_to passes on to the solver (servokin.kinematics.solve) besides the target, the
#: tip, the solver and the start: its tolerances, budget, gain and the pose goal.
SOLVE_OPTIONS = frozenset({"tol", "max_iter", "gain", "best_effort", "approach",
                           "pitch_deg", "roll_deg", "approach_tol_deg", "orientation",
                           "orientation_tol_deg", "priority", "weights"})
DEFAULT_SETTLE_TICKS = 3        # a joint this close to its goal has arrived
SETTLE_MARGIN_S = 2.0           # how long past the planned duration a move may take
OBSERVE_PERIOD_S = 1 / 30       # present positions read while driving (faults, the live
OBSERVE_COST_FACTOR = 10        # plot): 30 Hz, or less often, so that those reads take
                                # <= 1/10 of the time


def check_rate(rate_hz, name: str = "rate_hz") -> float:
    """``rate_hz`` as a float, or InvalidTargetError: not a number, not above 0, or above
    :data:`MAX_RATE_HZ` (a rate of 1e12 cut each move into steps without end)."""
    rate = real_number(rate_hz, name, error=InvalidTargetError)
    if not (math.isfinite(rate) and 0.0 < rate <= MAX_RATE_HZ):
        raise InvalidTargetError(f"{name} {rate_hz!r} Hz must be a positive number of at most "
                                 f"{MAX_RATE_HZ:g}")
    return rate


def check_angles(calibration: Calibration, angles_deg) -> tuple[float, ...]:
    """One finite angle per joint of ``calibration``, or InvalidTargetError saying what is
    wrong (a string or bytes is no sequence of angles, whatever its characters)."""
    values = numbers(angles_deg, "the joint angles")
    if len(values) != len(calibration.joints):
        raise InvalidTargetError(
            f"{len(values)} angles given; the arm has {len(calibration.joints)} joints "
            f"({', '.join(calibration.joint_names)})")
    bad = [n for n, a in zip(calibration.joint_names, values) if not math.isfinite(a)]
    if bad:
        raise InvalidTargetError(f"joint angle of {', '.join(bad)} is not a finite number; "
                                 "the arm did not move")
    return values


def check_settle_ticks(value) -> int:
    """A whole number of ticks from 0 to 100, or InvalidTargetError."""
    try:
        ticks = -1 if isinstance(value, bool) else operator.index(value)
    except TypeError:
        ticks = -1
    if not 0 <= ticks <= 100:
        raise InvalidTargetError(f"settle_ticks must be a whole number of ticks from 0 to "
                                 f"100, not {shown_value(value)}")
    return ticks


def check_speed(speed_deg_s) -> float:
    """``speed_deg_s`` as a float, or InvalidTargetError outside
    :data:`MIN_SPEED_DEG_S`..:data:`MAX_SPEED_DEG_S` (or not a number at all)."""
    speed = real_number(speed_deg_s, "speed_deg_s", error=InvalidTargetError)
    if not (math.isfinite(speed) and MIN_SPEED_DEG_S <= speed <= MAX_SPEED_DEG_S):
        raise InvalidTargetError(f"the speed must be from {MIN_SPEED_DEG_S:g} to "
                                 f"{MAX_SPEED_DEG_S:g} degrees per second, not "
                                 f"{speed_deg_s!r}")
    return speed


class Motion(Holding):
    """Goals for the servos of ``link``: plans from ``planner``, at up to ``speed_deg_s``;
    a joint within ``settle_ticks`` of its goal (of where the load holds it) has arrived;
    ``compensation`` and ``payload_kg`` as :class:`~servokin.controller.sag.Sag` takes them."""

    def __init__(self, link: Link, planner: Planner, *, speed_deg_s: float,
                 settle_ticks: int, compensation: bool | None = None,
                 payload_kg: float | None = None) -> None:
        self.link = link
        self.planner = planner
        self.calibration: Calibration = link.calibration
        self.bus = link.bus
        self.speed_deg_s = speed_deg_s
        self.settle_ticks = settle_ticks
        self.observers: list[Observer] = []
        #: the last goal written (degrees, arm order); None when the servos hold none of ours
        self.goal_deg: tuple[float, ...] | None = None
        #: goal packets the moves have sent so far (each MoveReport counts its own)
        self.goals_driven = 0
        #: final goals sent again because a servo did not hold them when read back
        self.goals_resent = 0
        self._last_observed = float("-inf")
        self._observe_every = OBSERVE_PERIOD_S
        #: the load the moves meet and how their goals allow for it
        self.sag = Sag(planner.arm, self.calibration, compensation=compensation,
                       payload_kg=payload_kg)
        self._goals: dict[int, int] | None = None     # the last goals written

    @property
    def speed_deg_s(self) -> float:
        """The top joint speed of moves, degrees per second (checked when set)."""
        return self._speed_deg_s

    @speed_deg_s.setter
    def speed_deg_s(self, value: float) -> None:
        self._speed_deg_s = check_speed(value)

    @property
    def settle_ticks(self) -> int:
        """A joint this close to its goal, in ticks, has arrived (checked when set)."""
        return self._settle_ticks

    @settle_ticks.setter
    def settle_ticks(self, value: int) -> None:
        self._settle_ticks = check_settle_ticks(value)

    # -- what may be asked -------------------------------------------------------------------

    def check_angles(self, angles_deg) -> tuple[float, ...]:
        """One finite angle per joint (:func:`check_angles`)."""
        return check_angles(self.calibration, angles_deg)

    def clamp(self, angles_deg: Sequence[float]) -> tuple[tuple[float, ...], tuple[str, ...]]:
        """The pose clamped into every joint's range, and the joints that were clamped."""
        return self.calibration.clamp_angles(angles_deg)

    def goal_ticks(self, pose_deg: Sequence[float]) -> dict[int, int]:
        """The goal ticks, by servo id, that put the joints at ``pose_deg`` (degrees, arm
        order): the one place where a pose becomes what the servos are sent (offset by the
        predicted sag when compensating, inside the calibrated range)."""
        return self.sag.goal_ticks(pose_deg, self.calibration.angles_to_ticks(pose_deg)[0])

    # -- moves -------------------------------------------------------------------------------

    def move_joints(self, angles_deg: Sequence[float], *, speed_deg_s: float | None = None,
                    wait: bool = True, timeout_s: float | None = None,
                    target: Sequence[float] | None = None) -> MoveReport:
        """Move to joint angles, clamped into each joint's range.

        Parameters
        ----------
        angles_deg : sequence of float
            One angle per joint, degrees, arm order.
        speed_deg_s : float, optional
            The top joint speed, degrees per second (default the controller's).
        wait : bool
            Wait until the servos arrive (or the time is up).
        timeout_s : float, optional
            Bounds the whole move, sending and waiting, seconds (default: the planned
            duration and :data:`SETTLE_MARGIN_S` more to arrive).
        target : sequence of float, optional
            Where the tip should end (arm units), for the report's error.

        Returns
        -------
        MoveReport
        """
        requested = self.check_angles(angles_deg)
        if target is not None:
            target = numbers(target, "target", 3)
        goal, clamped = self.clamp(requested)
        return self.run([goal], requested=requested, clamped=clamped, speed=speed_deg_s,
                        wait=wait, timeout_s=timeout_s, target=target)

    def move_to(self, target: Sequence[float], *, solver: str = "auto", tip: str | None = None,
                speed_deg_s: float | None = None, wait: bool = True,
                timeout_s: float | None = None, stream: bool = False,
                stream_rate_hz: float | None = None, **solve_options: Any) -> MoveReport:
        """Move the tip to ``target`` through the named solver, within the calibrated range;
        an unreachable target raises :class:`~servokin.errors.UnreachableError` and moves
        nothing.

        Parameters
        ----------
        target : sequence of float
            (x, y, z), arm units, base frame.
        solver : str
            A solver of :func:`~servokin.kinematics.solve` (default ``"auto"``).
        tip : str, optional
            The end effector (default: on a tree, the one whose arm reaches the target).
        speed_deg_s, wait, timeout_s
            As for :meth:`move_joints`.
        stream : bool
            Send every solver iteration as a goal (the study's animation of the
            iterations), at ``stream_rate_hz`` (default the controller's rate).
        stream_rate_hz : float, optional
        **solve_options
            For :func:`~servokin.kinematics.solve`, among them the pose goals ``approach``
            (a direction), ``pitch_deg`` and ``roll_deg``: the report then carries the tool
            axis at the achieved pose and its angle to the goal; ``orientation`` (a full
            orientation) likewise the achieved orientation.

        Returns
        -------
        MoveReport
        """
        target = numbers(target, "target", 3)
        if tip is not None and not isinstance(tip, str):
            raise InvalidTargetError(f"tip must be the name of an end effector, not "
                                     f"{shown_value(tip)}")
        unknown = sorted(set(solve_options) - SOLVE_OPTIONS)
        if unknown:
            raise UsageError(f"move_to takes no argument {unknown[0]!r}",
                             hint="the solver's options: " + ", ".join(sorted(SOLVE_OPTIONS)))
        planner = self.planner
        start = self.start_rad()
        result = planner.solve_for_move(target, start, solver=solver, tip=tip,
                                        keep_path=stream, **solve_options)
        waypoints = planner.waypoints(result, start, stream)
        plan = []
        clamped: set[str] = set()
        for pose in waypoints:
            goal, hit = self.clamp(pose)
            plan.append(goal)
            clamped.update(hit)
        report = self.run(plan, requested=waypoints[-1], clamped=tuple(sorted(clamped)),
                          speed=speed_deg_s, wait=wait, timeout_s=timeout_s,
                          target=result.target, rate_hz=stream_rate_hz if stream else None,
                          # the tip the solver went for: on a tree without --tip, the one
                          # whose arm reaches the target, not the first one in the file
                          tip=result.tip_name)
        report = with_solver(report, result.solver, result.iterations)
        return planner.with_goal(report, result)

    def follow(self, poses_deg: Sequence[Sequence[float]], *, rate_hz: float,
               speed_deg_s: float | None = None, target: Sequence[float] | None = None,
               tip: str | None = None, wait: bool = True,
               timeout_s: float | None = None) -> MoveReport:
        """Send a planned sequence of joint poses, one every 1/``rate_hz`` seconds, each
        clamped into the calibrated range; no joint goes faster than ``speed_deg_s`` (a pose
        farther away is reached in several goals).

        Parameters
        ----------
        poses_deg : sequence of sequences of float
            Joint poses, degrees, arm order.
        rate_hz : float
            Poses per second.
        target : sequence of float, optional
            Where the tip should end (arm units), for the report's error; ``tip`` which tip.
        tip : str, optional
        speed_deg_s, wait, timeout_s
            As for :meth:`move_joints`.

        Returns
        -------
        MoveReport
        """
        rate = check_rate(rate_hz)
        if isinstance(poses_deg, (str, bytes)):
            raise InvalidTargetError(f"poses_deg must be a sequence of poses, not "
                                     f"{shown_value(poses_deg)}")
        plan = []
        clamped: set[str] = set()
        for pose in poses_deg:
            goal, hit = self.clamp(self.check_angles(pose))
            plan.append(goal)
            clamped.update(hit)
        if not plan:
            raise InvalidTargetError("no poses to follow")
        return self.run(plan, requested=plan[-1], clamped=tuple(sorted(clamped)),
                        speed=speed_deg_s, wait=wait, timeout_s=timeout_s, target=target,
                        rate_hz=rate, tip=tip)

    def start_rad(self) -> list[float]:
        """Where a plan starts: the last goal, else the present pose (radians)."""
        if self.goal_deg is not None:
            current = self.goal_deg
        else:
            current = self.calibration.ticks_to_angles(self.link.present_ticks())
        return [math.radians(a) for a in current]

    def run(self, plan: list[tuple[float, ...]], *, requested: Sequence[float],
            clamped: Sequence[str], speed: float | None, wait: bool, timeout_s: float | None,
            target: Sequence[float] | None, rate_hz: float | None = None,
            tip: str | None = None) -> MoveReport:
        """Drive ``plan`` (joint poses, degrees, clamped), settle, and report."""
        link = self.link
        speed = self.speed_deg_s if speed is None else check_speed(speed)
        rate = link.rate_hz if rate_hz is None else check_rate(rate_hz, "stream_rate_hz")
        wait = flag(wait, "wait")
        if timeout_s is not None:
            timeout_s = real_number(timeout_s, "timeout_s", error=InvalidTargetError)
            if not (math.isfinite(timeout_s) and timeout_s > 0):
                raise InvalidTargetError(f"the timeout must be a positive number of seconds, "
                                         f"not {timeout_s!r}")
        t0 = link.clock()
        link.refuse_if_torque_lost()
        start = self.goal_deg if self.goal_deg is not None else \
            self.calibration.ticks_to_angles(link.present_ticks())
        self.sag.check(plan, start)            # too heavy: refused before anything moves
        self.sag.start(start, plan[-1])
        if not link.torque_on:
            self.enable()
        # --timeout bounds the whole move: sending the goals as well as waiting for them
        deadline = None if timeout_s is None else t0 + timeout_s
        sent, complete = self.drive(plan, speed, rate, target, deadline)
        goal_deg = self.last_goal()
        goal_ticks = self.goal_ticks(goal_deg)
        # The last goal has no later one to supersede it if it was lost: read it back.
        # (A move cut short by its timeout has not sent its last goal: nothing to confirm.)
        expired, why_not = (faultstop.when_unheld(self, self.unheld_goals(goal_ticks))
                            if complete else
                            (False, "the timeout came before the last goal was sent"))
        planned = link.clock() - t0
        reached = complete and not expired
        if wait and reached:
            limit = planned + SETTLE_MARGIN_S if timeout_s is None else float(timeout_s)
            self.sag.expect(goal_deg, goal_ticks, self.settle_ticks)
            reached = self.settle(goal_ticks, t0, limit, target)
            if reached and self.sag.compensation and self.sag.active:
                goal_ticks = self.correct(goal_deg, goal_ticks, t0, limit, target)
        self.sag.idle()
        if wait and not reached:
            self.raise_reported_faults()
        achieved_ticks = link.present_ticks()
        if wait and not reached and why_not is None:
            why_not = faultstop.still_away(self, achieved_ticks, goal_ticks, link.clock() - t0)
        achieved_deg = self.calibration.ticks_to_angles(achieved_ticks)
        tip_now = self.planner.tip_at(achieved_deg, tip)
        arrived = reached
        error = tolerance = None
        if target is not None:
            error = distance(tip_now, target)
            # compensating, the joints were corrected until they read their targets
            slack = (CORRECTION_TICKS if self.sag.compensation and self.sag.active
                     else self.settle_ticks)
            tolerance = self.planner.tip_tolerance(achieved_deg, tip, slack)
            reached = arrived and error <= tolerance
        return MoveReport(
            target=None if target is None else cast(Vector3, tuple(float(v) for v in target)),
            requested_deg=tuple(requested), commanded_deg=goal_deg,
            commanded_ticks=goal_ticks, clamped=tuple(clamped),
            achieved_deg=achieved_deg, achieved_ticks=achieved_ticks, achieved_tip=tip_now,
            error=error, reached=reached, converged=True, duration_s=link.clock() - t0,
            goals_sent=sent, arrived=arrived, tolerance=tolerance,
            corrections=self.sag.corrections,
            compensation_clamped=tuple(sorted(self.sag.clamped)),
            why_not=None if arrived else why_not)

    def stop_if_faulted(self) -> None:
        """:func:`.faultstop.stop_if_faulted`: a hardware fault a reading reported ends the
        move, every servo that answers held where it is."""
        faultstop.stop_if_faulted(self)

    def last_goal(self) -> tuple[float, ...]:
        """The last goal written (degrees, arm order)."""
        if self.goal_deg is None:       # cannot happen after enable(); never trust it
            raise SafetyError("no goal was sent to the servos")
        return self.goal_deg

    def drive(self, plan: Iterable[tuple[float, ...]], speed: float, rate: float,
              target: Sequence[float] | None,
              deadline: float | None = None) -> tuple[int, bool]:
        """Send interpolated goals along ``plan`` (joint poses, degrees, already clamped);
        returns the number of goal packets sent and whether the whole plan was sent (False:
        ``deadline`` passed first, and the arm holds the last goal sent)."""
        clock = self.link.clock
        sent = 0
        period = 1.0 / rate
        max_step = speed * period
        next_time = clock()
        for waypoint in plan:
            start = self.last_goal()
            delta = [b - a for a, b in zip(start, waypoint)]
            steps = max(1, math.ceil(max(abs(d) for d in delta) / max_step - 1e-9))
            for k in range(1, steps + 1):
                if deadline is not None and clock() > deadline:
                    return sent, False
                pose = tuple(a + d * k / steps for a, d in zip(start, delta))
                self.send_goals(self.goal_ticks(pose))
                self.goal_deg = pose
                sent += 1
                self.goals_driven += 1
                self.notify(pose, None, target)         # the goal, as soon as it is sent
                present = self._reading()
                if present is not None and self.observers:
                    self.notify(pose, self.calibration.ticks_to_angles(present), target)
                next_time += period
                pause = next_time - clock()
                if pause > 0:
                    self.link.sleep(pause)
                elif pause < 0:
                    # Fell behind (a slow read, the scheduler): start the schedule afresh
                    # instead of sending the missed goals back to back, which would drive
                    # the joints faster than the speed limit.
                    next_time = clock()
        return sent, True

    def _reading(self) -> dict[int, int] | None:
        """The present positions (ticks by id) read while driving, None between readings:
        at most OBSERVE_PERIOD_S apart, further when a reading is slow, so that they take no
        more than 1/OBSERVE_COST_FACTOR of the loop's time. Each is where a hardware fault
        is seen (:meth:`stop_if_faulted`) and what the observers get; a failed one costs
        nothing else (the next reading, or the settling, reads again)."""
        clock = self.link.clock
        now = clock()
        if now - self._last_observed < self._observe_every:
            return None
        self._last_observed = now
        ticks = None
        try:
            ticks = self.link.present_ticks(patient=False)
        except RefusedError:
            raise
        except CommunicationError:
            self.link.faults_absorbed += 1
        finally:
            cost = max(0.0, clock() - now)
            self._observe_every = max(OBSERVE_PERIOD_S, OBSERVE_COST_FACTOR * cost)
        self.stop_if_faulted()
        return ticks

    def arrived(self, ticks: Mapping[int, int], goal_ticks: Mapping[int, int]) -> bool:
        """Whether the servos at ``ticks`` have arrived at ``goal_ticks``: every one within
        the settle tolerance of its goal or, under a load, of anywhere between its goal and
        where the load holds it (:meth:`Sag.within <servokin.controller.sag.Sag.within>`)."""
        return self.sag.within(ticks, goal_ticks, self.settle_ticks)

    def settle(self, goal_ticks: Mapping[int, int], t0: float, limit_s: float,
               target: Sequence[float] | None) -> bool:
        """:func:`.settling.settle`: wait until the servos have arrived at ``goal_ticks``
        (a reading that reports a hardware fault ends the move: :meth:`stop_if_faulted`)."""
        return settle(self, goal_ticks, t0, limit_s, target)

    def correct(self, goal_deg: Sequence[float], goal_ticks: Mapping[int, int], t0: float,
                limit_s: float, target: Sequence[float] | None) -> dict[int, int]:
        """:func:`.settling.correct`: the goals corrected from the encoders after arrival."""
        return correct(self, goal_deg, goal_ticks, t0, limit_s, target)

    def raise_reported_faults(self) -> None:
        """A move that did not arrive, with a servo whose status packets report a hardware
        fault (overload, heat, voltage: a shutdown cuts its torque): that fault is the
        reason, raised as :class:`ServoHardwareError` naming the servo."""
        bus = self.bus
        for servo_id in bus.alerted_ids:
            if servo_id in self.calibration.ids:
                with naming_the_joint(self.calibration, servo_id):
                    bus.check_healthy(servo_id)

    # -- goals on the wire ---------------------------------------------------------------------

    def check_goals(self, goals: Mapping[int, int]) -> None:
        """SafetyError for a goal (ticks by id, all servos or some) outside its range."""
        for joint in self.calibration.joints:
            tick = goals.get(joint.servo_id, joint.min_tick)
            if not joint.min_tick <= tick <= joint.max_tick:  # cannot happen; never trust it
                raise SafetyError(f"refused goal {tick} for servo {joint.servo_id}: outside "
                                  f"{joint.min_tick}..{joint.max_tick}")

    def write_goals(self, goals: Mapping[int, int]) -> None:
        """Check and write goals (ticks by id) at once; failures raise."""
        self.link.end_stream_read()
        self.check_goals(goals)
        self.bus.write_goals(goals)
        self._goals = dict(goals)

    def prepare_goals(self, goals: Mapping[int, int]) -> PreparedWrite | None:
        """The goals' sync write checked and framed, to be sent by :meth:`send_goals`
        (a stream works it out while the previous reply is on the wire)."""
        self.check_goals(goals)
        return self.bus.prepare_sync_write("Goal_Position", goals)

    def send_goals(self, goals: Mapping[int, int],
                   prepared: PreparedWrite | None = None) -> None:
        """Write goals inside a move or stream (``prepared``: as :meth:`prepare_goals`
        made them): a goal that failed to go out (the adapter did not take the packet) is
        counted and left to the next goal, which supersedes it. Refusals and a vanished port
        still raise."""
        try:
            if prepared is None:
                self.write_goals(goals)
            else:
                self.bus.send_prepared(prepared)
                self._goals = dict(goals)
        except RefusedError:
            raise
        except CommunicationError:
            self.link.faults_absorbed += 1

    def confirm_goals(self, goals: Mapping[int, int]) -> bool:
        """Read the goals back and send them again where a servo does not hold them (a goal
        packet that was lost or garbled on the way): True once every servo holds its goal,
        False after the recovery policy's ``goal_confirm_attempts`` sendings did not take."""
        return not self.unheld_goals(goals)

    def unheld_goals(self, goals: Mapping[int, int]) -> dict[int, int]:
        """:meth:`confirm_goals`, returning the goals (ticks by id) that some servo still
        does not hold after the last sending ({} once every servo holds its goal)."""
        ids = list(goals)
        attempts = self.link.recovery.goal_confirm_attempts
        missing: dict[int, int] = {}
        for attempt in range(attempts + 1):
            held = self.link.read_each("Goal_Position", ids)
            missing = {i: goals[i] for i in ids if held[i] != goals[i]}
            if not missing or attempt == attempts:
                return missing
            self.goals_resent += 1
            self.send_goals(goals)
        return missing

    def notify(self, goal_deg: Sequence[float], present_deg: Sequence[float] | None,
               target: Sequence[float] | None) -> None:
        if not self.observers:
            return
        sample = Sample(time_s=self.link.clock(), goal_deg=tuple(goal_deg),
                        present_deg=None if present_deg is None else tuple(present_deg),
                        target=None if target is None else cast(Vector3, tuple(target)),
                        tip=None if present_deg is None else self.planner.tip_at(present_deg))
        for observer in self.observers:
            observer(sample)
