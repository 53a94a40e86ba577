"""The arm controller: a target point -> inverse kinematics -> calibration -> servo goals.

This is the one layer that knows both the kinematics and the servos. :class:`ArmController`
is a façade over its parts, each in its own module:

* :mod:`.link` - the servos on the far side of the bus: opening, the checks at connect,
  patience with transient faults, torque, the servos' own watchdog, reconnecting;
* :mod:`.motion` - goals planned, driven, settled and streamed (:mod:`.planning` solves
  targets within the calibrated range and measures the tip);
* :mod:`.recovery` - the one recovery policy (:class:`RecoveryPolicy`) that the link and the
  motion apply, and :mod:`.replug`, riding a motion out across an adapter replugged;
* :mod:`.reports` - :class:`MoveReport`, :class:`Sample`, :class:`StreamStep`.

Its safety rules, on every path:

* Every goal written goes through :meth:`Calibration.angles_to_ticks`, so it is inside the
  calibrated range whatever the input; each tick is checked once more right before it is
  written (a broken invariant is a :class:`SafetyError`, never a wild servo).
* Moves are interpolated in joint space so that no joint moves faster than ``speed_deg_s``;
  goals are sent at ``rate_hz``.
* Torque is enabled with the goal set to the present position first, so nothing jumps; a
  joint found outside its calibrated range refuses torque instead (moving it back would be
  a jump the user did not ask for).
* Cartesian targets are solved within the joint limits ∩ the calibrated range (the range
  the servos may really go to), so the answer is a pose the arm can take; a target that
  needs more moves nothing (:class:`UnreachableError` with the nearest point reachable
  within that range). ``reached`` means the servos arrived *and*, for a Cartesian target, the
  tip is within tolerance of it (the arm's tolerance plus what the servos' settle tolerance
  moves the tip), never only that the servos reached their goals.
* :meth:`ArmController.close` (also on Ctrl-C, through ``with``) stops sending, leaves the
  arm holding where it is (torque on, goal = present position) or, when asked, with torque
  off, and closes the port; stop signals wait until it is done (:mod:`.signals`: a third
  one abandons it), and an e-stop from another process makes it torque off. Nothing is ever
  written to the arm or calibration files here.

Transient faults (a lost, garbled or late reply that survived the bus's retries) never abort
a move: a read that fails is tried again a control period later (the sample is skipped and
counted in :attr:`ArmController.faults_absorbed`), torque writes are idempotent and sent
again, and the final goal is read back and sent again when a servo does not hold it. A move
fails only when a servo has given no good reply for the recovery policy's patience
(``fault_patience_s``, or ``fault_patience_tries`` failed transactions in a row):
:class:`ServoSilentError`, naming the servo, since when and how many tries. A servo's
refusal, a vanished port and a hardware fault still stop the move at once.
"""

from __future__ import annotations

import functools
import time
from dataclasses import replace
from typing import (Any, Callable, Concatenate, Generic, Mapping, ParamSpec, Sequence, TypeVar,
                    overload)

from ..buses.interface import Bus
from ..calibration import Calibration
from ..arguments import flag, shown_value
from ..errors import ConfigError, UsageError
from ..portspec import port_spec, rest_ticks
from .link import (OUT_OF_RANGE_SLACK_TICKS, Link, describe_offsets, homing_offset_mismatches,
                   open_arm_bus)
from .motion import (DEFAULT_RATE_HZ, DEFAULT_SETTLE_TICKS, DEFAULT_SPEED_DEG_S,
                     MAX_RATE_HZ, MAX_SPEED_DEG_S, MIN_SPEED_DEG_S, OBSERVE_COST_FACTOR,
                     OBSERVE_PERIOD_S, SETTLE_MARGIN_S, Motion, check_rate, check_speed)
from .planning import Planner
from .recovery import (DEFAULT_FAULT_PATIENCE_S, GOAL_CONFIRM_ATTEMPTS, WATCHDOG_MARGIN_S,
                       RecoveryPolicy, until_back)
from .replug import AdapterEvent, AdapterTimeout, ride_out, wait_for_adapter
from .reports import MoveReport, Observer, Sample, StreamStep
from . import signals
from .stopping import leave, stop_now, torque_off_verified
from .stream import Streamer

__all__ = [
    "ArmController", "MoveReport", "Sample", "StreamStep", "Observer", "RecoveryPolicy",
    "AdapterEvent", "AdapterTimeout", "ride_out", "wait_for_adapter", "until_back",
    "homing_offset_mismatches", "describe_offsets", "rest_ticks", "mock_bus_options",
    "start_simulated_at_rest", "DEFAULT_SPEED_DEG_S", "MAX_SPEED_DEG_S", "MIN_SPEED_DEG_S",
    "DEFAULT_RATE_HZ", "MAX_RATE_HZ", "DEFAULT_SETTLE_TICKS", "SETTLE_MARGIN_S", "OBSERVE_PERIOD_S",
    "OBSERVE_COST_FACTOR", "OUT_OF_RANGE_SLACK_TICKS", "DEFAULT_FAULT_PATIENCE_S",
    "GOAL_CONFIRM_ATTEMPTS", "WATCHDOG_MARGIN_S",
]


def mock_bus_options(arm, calibration: Calibration, port: str = "mock://") -> dict[str, Any]:
    """The options of the mock bus that simulates ``calibration``'s servos on ``arm`` for the
    ``mock://`` URL ``port`` (see :mod:`servokin.sim.port_mock`); ``{}`` for other ports."""
    return port_spec(port).rest_options(arm, calibration)


def start_simulated_at_rest(port: str, arm, calibration: Calibration,
                            bus_options: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
    """(port, bus options) under which the simulated servos an opening creates start at the
    arm's rest pose: :meth:`servokin.portspec.PortSpec.start_at_rest`."""
    return port_spec(port).start_at_rest(arm, calibration, bus_options)


T = TypeVar("T")
P = ParamSpec("P")
R = TypeVar("R")


class _Joined(Generic[T]):
    """An attribute of the façade that one of its parts keeps (``field`` of ``part``, by
    default of the same name): read and written through, so that each piece of state has
    one owner."""

    def __init__(self, part: str, doc: str, field: str | None = None) -> None:
        self.part = part
        self.field = field
        self.__doc__ = doc

    def __set_name__(self, owner: type, name: str) -> None:
        self.field = self.field or name

    @overload
    def __get__(self, obj: None, objtype: type | None = None) -> "_Joined[T]": ...

    @overload
    def __get__(self, obj: object, objtype: type | None = None) -> T: ...

    def __get__(self, obj: object | None, objtype: type | None = None) -> "T | _Joined[T]":
        if obj is None:
            return self
        return getattr(getattr(obj, self.part), str(self.field))

    def __set__(self, obj: object, value: T) -> None:
        setattr(getattr(obj, self.part), str(self.field), value)


class _PolicyField(_Joined[T]):
    """A field of the façade's recovery policy, which is frozen: setting it puts a changed
    copy in force."""

    def __set__(self, obj: object, value: T) -> None:
        policy = getattr(obj, self.part)
        setattr(obj, self.part, replace(policy, **{str(self.field): value}))


def _by(part: str, method: Callable[Concatenate[Any, P], R]) -> Callable[Concatenate[Any, P], R]:
    """A method of the façade that is ``method`` of its part ``part``: the same signature and
    documentation, one place for each."""
    name = method.__name__

    @functools.wraps(method)
    def call(self: Any, *args: P.args, **kwargs: P.kwargs) -> R:
        return getattr(getattr(self, part), name)(*args, **kwargs)

    return call


class ArmController:
    """Joins an :class:`~servokin.kinematics.Arm`, its :class:`Calibration` (bound to the
    arm) and an open :class:`Bus`.

    Parameters
    ----------
    arm : Arm
        Revolute joints only.
    calibration : Calibration
        The arm's calibration (bound to the arm here when it is not).
    bus : Bus
        Open, on the calibration's protocol and rate.
    speed_deg_s : float
        The top joint speed of moves, degrees per second (0.1 to 360).
    rate_hz : float
        Goals per second while moving; also the pace of patient retries.
    settle_ticks : int
        A joint this close to its goal, in ticks, has arrived.
    torque_off_on_exit : bool
        :meth:`close` leaves the arm limp instead of holding.
    fault_patience_s, fault_patience_tries : float, int, optional
        Shortcuts for the recovery policy's ``patience_s`` and ``patience_tries``.
    recovery : RecoveryPolicy, optional
        How transient faults and a vanished adapter are ridden out (default
        ``RecoveryPolicy()``).
    clock, sleep : callable
        Seconds, and how to wait: injectable, so that tests run moves in simulated time.
    compensation : bool, optional
        Offset goals by the sag the arm's weight predicts and correct them from the encoders
        (default: when the arm has masses; :mod:`.sag`).
    payload_kg : float, optional
        What the tip carries, kg (default: the arm file's ``payload_kg``): for the
        compensation, the arrival and the torque check of every move.
    """

    def __init__(self, arm, calibration: Calibration, bus: Bus, *,
                 speed_deg_s: float = DEFAULT_SPEED_DEG_S, rate_hz: float = DEFAULT_RATE_HZ,
                 settle_ticks: int = DEFAULT_SETTLE_TICKS, torque_off_on_exit: bool = False,
                 fault_patience_s: float | None = None,
                 fault_patience_tries: int | None = None,
                 recovery: RecoveryPolicy | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], object] = time.sleep,
                 compensation: bool | None = None, payload_kg: float | None = None) -> None:
        if not all(getattr(arm, "revolute", ())):
            raise ConfigError("servokin drives revolute joints only; the arm has a prismatic "
                              "joint", path=getattr(arm, "path", None), field="joints")
        if tuple(calibration.joint_names) != tuple(arm.joint_names) or any(
                j.lower_deg is None for j in calibration.joints):
            calibration = calibration.bind(arm)
        self.arm = arm
        self.calibration = calibration
        self.bus = bus
        check_speed(speed_deg_s)
        rate_hz = check_rate(rate_hz)
        if recovery is not None and not isinstance(recovery, RecoveryPolicy):
            raise UsageError(f"recovery must be a RecoveryPolicy, not {shown_value(recovery)}")
        recovery = _with_patience(recovery or RecoveryPolicy(), fault_patience_s,
                                  fault_patience_tries)
        self.torque_off_on_exit = flag(torque_off_on_exit, "torque_off_on_exit")
        self.link = Link(bus, calibration, recovery, rate_hz=rate_hz, clock=clock,
                         sleep=sleep)
        self.planner = Planner(arm, calibration)
        self.motion = Motion(self.link, self.planner, speed_deg_s=speed_deg_s,
                             settle_ticks=settle_ticks, compensation=compensation,
                             payload_kg=payload_kg)
        self.streamer = Streamer(self.motion)
        self.left_state = "closed"      # what close() left the arm in, in words
        self._closed = False

    # What the parts keep, as the controller's own attributes (read and written through).
    clock = _Joined[Callable[[], float]]("link", "The controller's clock, seconds.")
    sleep = _Joined[Callable[[float], object]]("link", "How the controller waits.")
    rate_hz = _Joined[float]("link", "Goals per second while moving.")
    recovery = _Joined[RecoveryPolicy]("link", "The :class:`RecoveryPolicy` in force.")
    connected = _Joined[bool]("link", "Whether the servos were checked and found.")
    torque_on = _Joined[bool]("link", "Whether every servo has torque on.")
    lost_torque = _Joined[tuple[int, ...]](
        "link", "Servos found with torque off after a reconnect that had it on (a brown-out "
                "or a reboot): not re-enabled until :meth:`enable`.")
    faults_absorbed = _Joined[int](
        "link", "Transient faults absorbed (a failed transaction tried again).")
    watchdog_expiries = _Joined[int]("link", "Times a servo's own watchdog was found expired.")
    watchdog_s = _Joined[float | None]("link", "The armed watchdog's time (s), or None.")
    notices = _Joined[list[str]](
        "link", "What the last connect did or found that the user should know, in words "
                "(a tripped Bus_Watchdog cleared, position limits to be written).")
    speed_deg_s = _Joined[float]("motion", "The top joint speed, degrees per second.")
    settle_ticks = _Joined[int]("motion", "A joint this close (ticks) has arrived.")
    observers = _Joined[list[Observer]](
        "motion", "Callbacks given each :class:`Sample` of a move; they must not block.")
    goals_driven = _Joined[int]("motion", "Goal packets the moves have sent.")
    goals_resent = _Joined[int](
        "motion", "Final goals sent again because a servo did not hold them.")
    goal_deg = _Joined[tuple[float, ...] | None](
        "motion", "The last goal written (degrees, arm order), or None.")

    fault_patience_s = _PolicyField[float](
        "recovery", "How long a servo may give no good reply before a move fails, s.",
        "patience_s")
    fault_patience_tries = _PolicyField[int | None](
        "recovery", "Or after this many failed transactions in a row.", "patience_tries")

    @property
    def payload_kg(self) -> float:
        """What the tip carries, kg: every move's compensation and torque check count it."""
        return self.motion.sag.payload_kg

    @payload_kg.setter
    def payload_kg(self, value: float) -> None:
        from .sag import check_payload

        self.motion.sag.payload_kg = check_payload(value)

    @property
    def compensation(self) -> bool:
        """Whether goals are offset by the predicted sag and corrected from the encoders."""
        return self.motion.sag.compensation

    @compensation.setter
    def compensation(self, value: bool) -> None:
        self.motion.sag.compensation = bool(value)

    def holding_torques(self, angles_deg: Sequence[float] | None = None
                        ) -> tuple[float, ...]:
        """The torque each joint holds against gravity (and the payload) at ``angles_deg``
        (default: the present pose), N·m, arm order.

        Parameters
        ----------
        angles_deg : sequence of float, optional
            A pose, degrees, arm order.

        Returns
        -------
        tuple of float
            N·m per joint (0 for an arm without masses).
        """
        pose = self.present_deg() if angles_deg is None else angles_deg
        return tuple(self.motion.sag.load.joint_torques(pose, self.payload_kg))

    @property
    def commandable_limits_rad(self) -> tuple[tuple[float, float], ...]:
        """Per joint (arm order), the angles it may be commanded to in radians: its limits ∩
        its calibrated range. What every solve for this arm must stay inside."""
        return self.planner.commandable_limits_rad

    # -- opening -----------------------------------------------------------------------------

    @classmethod
    def open(cls, port: str, arm, calibration: Calibration, *, retries: int | None = None,
             bus_options: Mapping[str, Any] | None = None, require_healthy: bool = True,
             recovery: RecoveryPolicy | None = None, **options: Any) -> "ArmController":
        """Open the bus the calibration describes on ``port`` and connect.

        Parameters
        ----------
        port : str
            A device path or a URL (``mock://``, ``sim://...``, ``socket://...``). Simulated
            servos that this opening creates start at the arm's rest pose unless
            ``bus_options`` give ``positions`` (or the URL ``position``).
        arm, calibration
            As for the constructor.
        retries : int, optional
            Shortcut for the recovery policy's ``retries`` (the bus's, per transaction).
        bus_options : mapping, optional
            Extra keywords for the bus (:func:`servokin.buses.factory.open_bus`).
        require_healthy : bool
            See :meth:`connect`.
        recovery : RecoveryPolicy, optional
            How faults and a vanished adapter are ridden out.
        **options
            For the constructor (``speed_deg_s``, ``fault_patience_s``, ...).

        Returns
        -------
        ArmController
            Connected; a context manager that closes it.
        """
        if recovery is not None and not isinstance(recovery, RecoveryPolicy):
            raise UsageError(f"recovery must be a RecoveryPolicy, not {shown_value(recovery)}")
        calibration = calibration.bind(arm)
        policy = recovery or RecoveryPolicy()
        if retries is not None:
            policy = replace(policy, retries=retries)
        bus = open_arm_bus(port, arm, calibration, retries=policy.retries,
                           bus_options=bus_options)
        try:
            controller = cls(arm, calibration, bus, recovery=policy, **options)
        except BaseException:
            bus.close()
            raise
        try:
            controller.connect(require_healthy=require_healthy)
        except KeyboardInterrupt:
            # Ctrl-C or SIGTERM while connecting: the servos may hold with torque on from an
            # earlier command; with torque off asked for (or an e-stop), the servos verified
            # so far get it.
            if controller.torque_off_on_exit or signals.emergency_stop_requested():
                with signals.holding():
                    torque_off_verified(controller.link)
            bus.close()
            raise
        except BaseException:
            bus.close()
            raise
        return controller

    def connect(self, *, require_healthy: bool = True) -> tuple[float, ...]:
        """Ping every servo of the arm and check its model and, with ``require_healthy``,
        its health and Homing_Offset.

        Parameters
        ----------
        require_healthy : bool
            False: a servo that reports a hardware fault is connected anyway (to turn its
            torque off), and offsets are not checked.

        Returns
        -------
        tuple of float
            The present pose, degrees, arm order (where torque is on, the arm is held there).
        """
        self.link.check_servos(require_healthy=require_healthy)
        ticks = self.present_ticks()
        pose = self.calibration.ticks_to_angles(ticks)
        self.goal_deg = pose if self.torque_on else None
        if self.torque_on and self.link.inside_range(ticks):
            # The servos may still be on their way to a goal this controller never sent (a
            # session that ended with the port lost mid-move): hold where they are, so that
            # the last goal it believes in is the one they have. (Outside the range, holding
            # would be a move back into it: left as it is.)
            self.hold()
            return self.motion.last_goal()
        return pose

    def reconnect(self, *, retry_s: float | None = None, timeout_s: float | None = None,
                  keep_waiting: Callable[[], bool] = lambda: True) -> tuple[int, ...]:
        """After the adapter vanished (a :class:`PortError`): open the port again once it is
        back (the same path, or the same USB serial number on another path) and check the
        servos (ids, models); where torque was on, the arm is held where it is now (no
        jump), and the servos' watchdog cleared and armed again. An adapter that vanishes
        again while its servos are checked is waited for again (within ``timeout_s``).

        Parameters
        ----------
        retry_s : float, optional
            Seconds between tries (default: the recovery policy's ``replug_retry_s``).
        timeout_s : float, optional
            How long to wait (default: the policy's ``replug_timeout_s``; None: for ever).
        keep_waiting : callable
            Asked after each try; False gives up (the last PortError is raised).

        Returns
        -------
        tuple of int
            The servos that had torque on and were found with it off (a brown-out or a
            reboot): not re-enabled; moves are refused (:class:`SafetyError`) until
            :meth:`enable` is called.
        """
        on = self.link.reconnect(self.hold, retry_s=retry_s, timeout_s=timeout_s,
                                 keep_waiting=keep_waiting)
        if not any(on.values()):
            self.goal_deg = None
        return self.lost_torque

    # -- what the parts do, under the controller's name (their signatures and documents) --

    present_ticks = _by("link", Link.present_ticks)
    stream_collect = _by("link", Link.stream_collect)
    confirmed_ticks = _by("motion", Motion.confirmed_ticks)
    solve = _by("planner", Planner.solve)
    tip_at = _by("planner", Planner.tip_at)
    tool_axis_at = _by("planner", Planner.tool_axis_at)
    approach_at = _by("planner", Planner.approach_at)
    orientation_at = _by("planner", Planner.orientation_at)
    enable = _by("motion", Motion.enable)
    disable = _by("motion", Motion.disable)
    arm_watchdog = _by("link", Link.arm_watchdog)
    disarm_watchdog = _by("link", Link.disarm_watchdog)
    pause = _by("link", Link.pause)
    move_joints = _by("motion", Motion.move_joints)
    move_to = _by("motion", Motion.move_to)
    follow = _by("motion", Motion.follow)
    hold = _by("motion", Motion.hold)
    step_toward = _by("streamer", Streamer.step_toward)
    stream_goal = _by("streamer", Streamer.stream_goal)

    def present_deg(self, *, patient: bool = True) -> tuple[float, ...]:
        """The present pose.

        Parameters
        ----------
        patient : bool
            As for :meth:`present_ticks`.

        Returns
        -------
        tuple of float
            Degrees, arm order.
        """
        return self.calibration.ticks_to_angles(
            self.present_ticks(patient=flag(patient, "patient")))

    def tip_tolerance(self, angles_deg: Sequence[float], tip: str | None = None) -> float:
        """How far from a target the tip may end and the move still count as reached.

        Parameters
        ----------
        angles_deg : sequence of float
            The pose, one angle per joint in degrees, arm order.
        tip : str, optional
            The end effector (default: the arm's first).

        Returns
        -------
        float
            Arm units: the arm's tolerance plus how far the tip moves when every joint is
            off by the settle tolerance and half a tick (first order, from the Jacobian).
        """
        return self.planner.tip_tolerance(angles_deg, tip, self.settle_ticks)

    # -- stopping ----------------------------------------------------------------------------

    def close(self, *, torque_off: bool | None = None, keep_goal: bool = False) -> str:
        """Leave the arm in a defined state and close the port; safe to call twice (a bus
        that already failed is just closed).

        Parameters
        ----------
        torque_off : bool, optional
            Leave it limp (default: ``torque_off_on_exit``).
        keep_goal : bool
            With torque on, the servos keep the last goal sent instead of holding where they
            are: a gripper closed on an object keeps pressing it.

        Returns
        -------
        str
            The state the arm was left in, in words (also :attr:`left_state`).
        """
        torque_off = None if torque_off is None else flag(torque_off, "torque_off")
        keep_goal = flag(keep_goal, "keep_goal")
        if self._closed:
            return self.left_state
        self._closed = True
        torque_off = self.torque_off_on_exit if torque_off is None else torque_off
        state = "unknown (the clean-up was cut short)"
        # Stop signals wait until the arm is left (a third one abandons it, saying so); an
        # e-stop asked by another process turns the torque off whatever was asked here.
        with signals.holding():
            try:
                state = leave(self.link, self.motion, keep_goal=keep_goal,
                              torque_off=torque_off or signals.emergency_stop_requested())
                if signals.emergency_stop_requested() and not state.startswith("torque off"):
                    state = stop_now(self.link, self.motion)     # it came during the leave
            finally:
                self.bus.close()
                self.left_state = state
        return state

    def __enter__(self) -> "ArmController":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _with_patience(policy: RecoveryPolicy, patience_s: float | None,
                   tries: int | None) -> RecoveryPolicy:
    """``policy`` with the patience the constructor's shortcuts give."""
    changes: dict[str, Any] = {}
    if patience_s is not None:
        changes["patience_s"] = patience_s
    if tries is not None:
        changes["patience_tries"] = tries
    return replace(policy, **changes) if changes else policy
