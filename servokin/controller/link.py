"""The link: the servos at the far end of the bus, as the controller talks to them.

Opening a bus for an arm (through the port layer, which says how simulated servos start),
the checks at connect (every servo answers, is the calibration's model, is healthy, and its
settings fit the calibration: :mod:`.settings`; a tripped or foreign Bus_Watchdog is
cleared), patience with transient faults (the :class:`~.recovery.RecoveryPolicy`), reading
positions, torque, the servos' own watchdog, a stream's read in flight, and coming back
after the adapter was unplugged. What the link believes (torque on, servos that lost it) is
what the servos last said. What a connect did that the user should know (a watchdog
cleared) is kept in :attr:`Link.notices`.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping, Sequence, TypeVar

from ..buses.factory import open_bus
from ..buses.interface import FIND_SERVO, Bus
from ..buses.ports import find_by_serial_number as ports_by_serial
from ..calibration import Calibration
from ..errors import (CommunicationError, HomingOffsetMismatchError, InvalidTargetError,
                      ModelMismatchError, NoReplyError, PortError, RefusedError, SafetyError,
                      ServokinError)
from ..portspec import port_spec
from . import settings
from .recovery import RecoveryPolicy, Silence, until_back
from .secondaries import refuse_unless_followed

OUT_OF_RANGE_SLACK_TICKS = 3    # a joint this far outside its range is only round-off

T = TypeVar("T")


def homing_offset_mismatches(bus: Bus, calibration: Calibration) -> dict[str, tuple[int, int, int]]:
    """The joints whose servo's Homing_Offset register is not the calibration's
    ``homing_offset``: ``{joint: (servo_id, expected, found)}``. Joints without a
    ``homing_offset`` in the calibration are not checked."""
    found = {}
    for joint in calibration.joints:
        if joint.homing_offset is None:
            continue
        value = bus.read(joint.servo_id, "Homing_Offset")
        if value != joint.homing_offset:
            found[joint.joint] = (joint.servo_id, joint.homing_offset, value)
    return found


def describe_offsets(mismatches: Mapping[str, tuple[int, int, int]]) -> str:
    """The mismatches in words: "wrist_flex (servo 4) holds 12, the calibration says -1470"."""
    return "; ".join(f"{name} (servo {servo_id}) holds {found}, the calibration says {expected}"
                     for name, (servo_id, expected, found) in mismatches.items())


def open_arm_bus(port: str, arm, calibration: Calibration, *, retries: int,
                 bus_options: Mapping[str, Any] | None = None) -> Bus:
    """The bus of ``calibration`` (bound to ``arm``) on ``port``, open; simulated servos
    this opening creates start at the arm's rest pose (:meth:`PortSpec.start_at_rest
    <servokin.portspec.PortSpec.start_at_rest>`); ``retries`` (the recovery policy's) goes
    to the bus whatever ``bus_options`` say. Messages name the port as given."""
    url, options = port_spec(port).start_at_rest(arm, calibration, bus_options or {})
    options["retries"] = retries
    bus = open_bus(url, calibration.protocol, baud=calibration.baud,
                   models=calibration.models, **options)
    bus.port = str(port)
    return bus


class Link:
    """The servos of ``calibration`` on the open ``bus``, within the ``recovery`` policy.

    ``rate_hz`` is the control rate (a patient retry waits one period of it); ``clock`` and
    ``sleep`` are the controller's (injectable, so that tests run in simulated time).
    """

    def __init__(self, bus: Bus, calibration: Calibration, recovery: RecoveryPolicy, *,
                 rate_hz: float, clock: Callable[[], float],
                 sleep: Callable[[float], object]) -> None:
        self.bus = bus
        self.calibration = calibration
        self.recovery = recovery
        self.rate_hz = rate_hz
        self.clock = clock
        self.sleep = sleep
        #: transient faults absorbed (a failed transaction tried again instead of failing)
        self.faults_absorbed = 0
        #: times a servo's own watchdog was found expired (the host went silent too long)
        self.watchdog_expiries = 0
        self.connected = False
        self.torque_on = False
        #: servos found with torque off after a reconnect that had it on
        self.lost_torque: tuple[int, ...] = ()
        self.verified: list[int] = []   # ids whose model the connect checks have confirmed
        self.watchdog_ids: tuple[int, ...] = ()
        self.watchdog_s: float | None = None
        self._read_in_flight = False
        self._stream_silence: Silence | None = None
        #: what the last connect did or found that the user should know, in words
        self.notices: list[str] = []
        #: servos whose position limits the connect found not to be the calibrated range,
        #: with the limits found (written when the torque goes on:
        #: :meth:`write_position_limits`)
        self.limits_to_write: dict[int, tuple[int, ...]] = {}

    # -- connecting ----------------------------------------------------------------------

    def check_servos(self, *, require_healthy: bool = True) -> None:
        """Every servo answers and is the calibration's model; with ``require_healthy``, it
        reports no hardware fault and its settings fit the calibration (Homing_Offset,
        Drive_Mode, Operating_Mode, Status_Return_Level: :mod:`.settings`), and each joint's
        second servo follows its joint's servo (:mod:`.secondaries`). A Bus_Watchdog that
        expired or that another program armed is cleared (the servo would refuse every goal),
        and :attr:`notices` says so. Then whether torque is on is read (:attr:`torque_on`)."""
        self.verified = []
        self.notices = []
        for joint in self.calibration.per_servo:        # a joint's second servo too
            self.check_servo(joint)
            self.verified.append(joint.servo_id)
            try:
                if require_healthy:
                    self.patiently("read Hardware_Error_Status",
                                   lambda: self.bus.check_healthy(joint.servo_id))
                else:
                    self.torque_enabled(joint.servo_id)
            except NoReplyError as error:
                raise NoReplyError(
                    servo_id=joint.servo_id, port=self.bus.port, instruction=error.instruction,
                    cause=f"it answers a ping but not a read ({error.cause})",
                    hint="its Status_Return_Level may be 0 (it then answers pings only): "
                         "power-cycle it where that setting is kept in RAM (DYNAMIXEL X), or "
                         f"set it back to {settings.needed_status_return_level(joint.spec)} "
                         "with the vendor's tool") from None
        self.clear_foreign_watchdogs()
        if require_healthy:
            self._check_settings()
        # A servo whose Homing_Offset is not the file's reads every position shifted by the
        # difference, so the calibrated range would sit somewhere else on the joint: nothing
        # may be commanded through such a calibration, hence an error rather than a warning.
        mismatches = homing_offset_mismatches(self.bus, self.calibration) if require_healthy \
            else {}
        if mismatches:
            raise HomingOffsetMismatchError(
                f"the Homing_Offset of {len(mismatches)} servo(s) on {self.bus.port} is not the "
                f"calibration's: {describe_offsets(mismatches)}; their positions would mean "
                "other angles than the file says", mismatches=mismatches,
                hint="the servos were calibrated again since this file was written, or it is "
                     "another arm's file: use the file of the last calibration, or calibrate "
                     "again")
        if require_healthy:
            refuse_unless_followed(self.bus, self.calibration)
        self.torque_on = all(self.torque_enabled(i) for i in self.calibration.servo_ids)
        self.connected = True

    def _check_settings(self) -> None:
        settings.check_link_settings(self)

    def clear_foreign_watchdogs(self) -> tuple[int, ...]:
        """Clear every Bus_Watchdog that is not 0 (expired, or armed by another program),
        saying so in :attr:`notices` (:func:`.settings.clear_foreign_watchdogs`). Returns
        the ids cleared."""
        return settings.clear_foreign_watchdogs(self)

    def torque_enabled(self, servo_id: int) -> bool:
        return self.patiently("read Torque_Enable",
                              lambda: self.bus.read(servo_id, "Torque_Enable")) == 1

    def inside_range(self, ticks: Mapping[int, int]) -> bool:
        """Every joint within its calibrated range (give or take round-off)."""
        return all(j.min_tick - OUT_OF_RANGE_SLACK_TICKS <= ticks[j.servo_id]
                   <= j.max_tick + OUT_OF_RANGE_SLACK_TICKS for j in self.calibration.joints)

    def check_servo(self, joint) -> None:
        """The servo of ``joint`` answers and is the calibration's model."""
        info = self.patiently("ping", lambda: self._ping_joint(joint))
        if info.model_number != joint.spec.model_number:
            found = info.model or f"an unknown model (number {info.model_number})"
            raise ModelMismatchError(
                f"servo {joint.servo_id} on {self.bus.port} is {found}, but the "
                f"calibration says joint {joint.joint} is a {joint.model}",
                hint="fix the model in the calibration file, or connect the right servo")
        self.bus.set_model(joint.servo_id, joint.spec)

    def _ping_joint(self, joint):
        info = self.bus.ping(joint.servo_id)
        if info is None:
            raise NoReplyError(
                servo_id=joint.servo_id, port=self.bus.port, instruction="ping",
                cause=f"no reply from the servo of joint {joint.joint}",
                hint=f"check its power and cable, and that it is at id {joint.servo_id} "
                     f"and {self.bus.baud} bps ({FIND_SERVO.words} finds it at any id, "
                     "rate and protocol)", remedies=(FIND_SERVO,))
        return info

    # -- patience with transient faults ------------------------------------------------------

    def patiently(self, what: str, call: Callable[[], T]) -> T:
        """``call()``, tried again a control period later whenever it fails with a fault the
        recovery policy absorbs, until the failing servo has used up the patience: then
        :class:`ServoSilentError`. Anything else propagates at once."""
        self.end_stream_read()
        silence = Silence(self.recovery, self.clock)
        while True:
            try:
                return call()
            except CommunicationError as error:
                if not self.recovery.absorbs(error):
                    raise
                if silence.failed():
                    raise silence.error(what, error, self.bus.port,
                                        1 + self.bus.retries) from None
                self.faults_absorbed += 1
                self.sleep(self.recovery.pause_s(silence.silent_s, 1.0 / self.rate_hz))

    def read_each(self, name: str, ids: Sequence[int]) -> dict[int, int]:
        """``{id: value}`` of register ``name``: one group read, and when that fails (one
        late reply spoils it for all), one patient read per servo, so that each servo is
        given the whole patience and the one that stays silent is the one named."""
        self.end_stream_read()
        try:
            return self.bus.sync_read(name, ids)
        except RefusedError:
            raise
        except CommunicationError:
            self.faults_absorbed += 1
        return {i: self.patiently(f"read {name}", lambda: self.bus.read(i, name))
                for i in ids}

    def present_ticks(self, *, patient: bool = True) -> dict[int, int]:
        """The servos' present positions.

        Parameters
        ----------
        patient : bool
            Transient faults are absorbed within the recovery policy's patience; False: the
            first failed transaction raises.

        Returns
        -------
        dict of int to int
            Ticks by servo id.
        """
        self.end_stream_read()
        if not patient:
            return self.bus.read_positions(self.calibration.ids)
        return self.read_each("Present_Position", self.calibration.ids)

    def confirmed_ticks(self, attempts: int, tolerance_ticks: float) -> dict[int, int]:
        """Present positions that two readings in a row agree on (within ``tolerance_ticks``
        plus what the servo can move between them); CommunicationError when they never do."""
        return self._agreeing(self.present_ticks, self.calibration.joints, attempts,
                              tolerance_ticks, None)

    def confirmed_ticks_of(self, servo_id: int, attempts: int, tolerance_ticks: float) -> int:
        """The present position of one servo, as :meth:`confirmed_ticks` (each read of it
        patient)."""
        def read() -> dict[int, int]:
            return {servo_id: self.patiently(
                "read Present_Position", lambda: self.bus.read(servo_id, "Present_Position"))}

        joint = self.calibration.by_id(servo_id)
        return self._agreeing(read, (joint,), attempts, tolerance_ticks, servo_id)[servo_id]

    def _agreeing(self, read: Callable[[], dict[int, int]], joints, attempts: int,
                  tolerance_ticks: float, servo_id: int | None) -> dict[int, int]:
        before, t_before = read(), self.clock()
        for _ in range(attempts):
            now, t_now = read(), self.clock()
            elapsed = max(0.0, t_now - t_before)
            if all(abs(now[j.servo_id] - before[j.servo_id])
                   <= tolerance_ticks + 1.5 * elapsed * j.spec.max_speed_ticks_s
                   for j in joints):
                return now
            before, t_before = now, t_now
        raise CommunicationError(
            servo_id=servo_id, port=self.bus.port, instruction="read Present_Position",
            cause=f"{attempts + 1} readings in a row disagree (late or garbled replies)",
            hint="a noisy or loose cable, or a return delay too long for the timeout")

    # -- a stream's read in flight -------------------------------------------------------------

    def start_stream_read(self) -> None:
        """Send the request for the present positions and return at once (the reply is
        collected by :meth:`stream_collect`, or by whatever talks to the servos next)."""
        self.bus.start_sync_read("Present_Position", self.calibration.ids)
        self._read_in_flight = True

    def stream_collect(self) -> tuple[float, ...] | None:
        """The present pose read after the last goal that :meth:`stream_goal` sent with
        ``read=True``, waiting for its reply if it is still on the wire.

        Returns
        -------
        tuple of float or None
            Degrees, arm order; None when no such read is in flight, or when it failed (a
            transient fault, counted in :attr:`faults_absorbed`). The stream's reads share
            the patience: once they have failed for it in a row,
            :class:`~servokin.errors.ServoSilentError`.
        """
        if not self._read_in_flight:
            return None
        self._read_in_flight = False
        if not self.bus.read_pending:
            return None         # dropped with the port (closed, reopened)
        try:
            ticks = self.bus.finish_sync_read()
        except CommunicationError as error:
            if not self.recovery.absorbs(error):
                raise
            now = self.clock()
            if self._stream_silence is None:
                self._stream_silence = Silence(self.recovery, self.clock, started=now)
            silence = self._stream_silence
            if silence.failed(now):
                self._stream_silence = None
                raise silence.error("read Present_Position", error, self.bus.port,
                                    1 + self.bus.retries) from None
            self.faults_absorbed += 1
            return None
        self._stream_silence = None
        return self.calibration.ticks_to_angles(ticks)

    def end_stream_read(self) -> None:
        """Before anything else goes on the bus: collect a stream's read still in flight
        (the line is half-duplex), keeping nothing of it."""
        if self._read_in_flight:
            self.stream_collect()

    # -- torque --------------------------------------------------------------------------

    def set_torque(self, on: bool) -> None:
        """Torque on or off on every servo, one patient write each. Off: each servo is tried
        even when another one fails, and the first failure is raised after all were tried."""
        first: ServokinError | None = None
        for servo_id in self.calibration.servo_ids:
            try:
                self.patiently("write Torque_Enable",
                               lambda: self.bus.set_torque([servo_id], on))
            except ServokinError as error:
                if on:
                    raise
                first = first or error
        if first is not None:
            raise first

    def write_position_limits(self) -> tuple[int, ...]:
        """Write the calibrated range into the servos' own position limits where the
        connect found them otherwise and the EEPROM can be written now
        (:func:`.settings.write_link_limits`). Returns the ids written."""
        return settings.write_link_limits(self)

    def refuse_if_torque_lost(self) -> None:
        """SafetyError while servos that lost torque (a brown-out, a reboot) are still limp."""
        if self.lost_torque:
            ids = ", ".join(str(i) for i in self.lost_torque)
            raise SafetyError(
                f"servo(s) {ids} on {self.bus.port} lost torque while the adapter was away "
                "(a brown-out or a reboot) and stay limp until torque is turned on again; "
                "the arm did not move", hint="turn torque on again once the arm is safe")

    # -- the servos' own watchdog -------------------------------------------------------------

    def arm_watchdog(self, timeout_s: float | None = None) -> tuple[int, ...]:
        """Arm the servos' own bus watchdog where the model has one (DYNAMIXEL X, ROBOTIS
        e-Manual: Bus Watchdog), so that they stop if this process freezes or dies. The
        caller must keep talking to the servos (a stream, a poll, :meth:`pause`) more often
        than that; :meth:`close` clears it.

        Parameters
        ----------
        timeout_s : float, optional
            Seconds (default: the recovery policy's
            :attr:`~servokin.controller.RecoveryPolicy.watchdog_s`, the patience and a
            margin, so that a fault being ridden out never trips it).

        Returns
        -------
        tuple of int
            The ids armed.
        """
        timeout = self.recovery.watchdog_s if timeout_s is None else timeout_s
        if not (math.isfinite(timeout) and timeout > 0):
            raise InvalidTargetError(f"the watchdog time must be above 0 s, not {timeout_s!r}")
        ids = tuple(i for i in self.calibration.ids if self.bus.has_watchdog(i))
        for servo_id in ids:
            self.patiently("write Bus_Watchdog",
                           lambda: self.bus.set_watchdog(servo_id, timeout))
        self.watchdog_ids = ids
        self.watchdog_s = timeout
        return ids

    def disarm_watchdog(self) -> None:
        """Clear the servos' watchdog (expired or not); each servo armed is tried, and the
        first failure is raised after."""
        first: ServokinError | None = None
        for servo_id in self.watchdog_ids:
            try:
                self.patiently("write Bus_Watchdog",
                               lambda: self.bus.set_watchdog(servo_id, None))
            except ServokinError as error:
                first = first or error
        self.watchdog_ids = ()
        self.watchdog_s = None
        if first is not None:
            raise first

    def watchdog_due(self, since_s: float | None, now: float) -> bool:
        """Whether the host, silent since ``since_s``, was silent about as long as the armed
        watchdog waits (so that it may have expired)."""
        return bool(self.watchdog_ids and self.watchdog_s is not None and since_s is not None
                    and now - since_s >= 0.8 * self.watchdog_s)

    def pause(self, seconds: float) -> None:
        """Wait on the controller's clock; with the servos' watchdog armed, in steps of a
        third of its time, each followed by a read of the present positions, so that a pause
        (a keyframe's hold) never lets it expire. A read that fails still fed it (the servos
        heard the request) and costs nothing else.

        Parameters
        ----------
        seconds : float
            How long.
        """
        end = self.clock() + max(0.0, float(seconds))
        while True:
            left = end - self.clock()
            if left <= 0:
                return
            if not self.watchdog_ids or self.watchdog_s is None:
                self.sleep(left)
                return
            self.sleep(min(left, self.watchdog_s / 3))
            try:
                self.present_ticks(patient=False)
            except RefusedError:
                raise
            except CommunicationError:
                self.faults_absorbed += 1

    def recover_watchdog(self, hold: Callable[[], object]) -> bool:
        """After goals were not held: when a servo's watchdog expired (this process was
        silent too long, and the servo stopped where it was), clear it, ``hold()`` every
        servo where it is now and arm it again. True when that happened."""
        if not self.watchdog_ids:
            return False
        expired = [i for i in self.watchdog_ids
                   if self.patiently("read Bus_Watchdog",
                                     lambda: self.bus.watchdog_expired(i))]
        if not expired:
            return False
        self.watchdog_expiries += 1
        timeout = self.watchdog_s
        for servo_id in expired:
            self.patiently("write Bus_Watchdog",
                           lambda: self.bus.set_watchdog(servo_id, None))
        hold()
        for servo_id in expired:
            self.patiently("write Bus_Watchdog",
                           lambda: self.bus.set_watchdog(servo_id, timeout))
        return True

    # -- after the adapter vanished -----------------------------------------------------------

    def reconnect(self, hold: Callable[[], object], *, retry_s: float | None = None,
                  timeout_s: float | None = None,
                  keep_waiting: Callable[[], bool] = lambda: True) -> dict[int, bool]:
        """Reopen the port once the adapter is back (see :meth:`ArmController.reconnect
        <servokin.controller.ArmController.reconnect>`), check the servos, ``hold()`` where
        torque is on and re-arm the watchdog; returns whether each servo has torque on.
        ``retry_s`` and ``timeout_s`` default to the recovery policy's."""
        watchdog_s = self.watchdog_s if self.watchdog_ids else None
        self.watchdog_ids = ()
        was_on = self.torque_on

        def back() -> dict[int, bool]:
            # a PortError: not back yet, or gone again while its servos were being checked
            # or held
            self._reopen_the_adapter()
            on = self._check_after_replug(watchdog_s is not None)
            if any(on.values()):
                hold()                     # goal = where each servo is now
            if watchdog_s is not None and any(on.values()):
                self.arm_watchdog(watchdog_s)
            return on

        policy = self.recovery
        on = until_back(back, clock=self.clock, sleep=self.sleep,
                        retry_s=policy.replug_retry_s if retry_s is None else retry_s,
                        timeout_s=policy.replug_timeout_s if timeout_s is None else timeout_s,
                        keep_waiting=keep_waiting)
        self.lost_torque = tuple(i for i in self.calibration.servo_ids if was_on and not on[i])
        self.torque_on = all(on.values())
        self.connected = True
        return on

    def _reopen_the_adapter(self) -> None:
        """Open the port again: the same path, or where the adapter with the same USB serial
        number is now (PortError while it is not there)."""
        bus = self.bus
        try:
            bus.reopen()
        except PortError:
            moved = ports_by_serial(bus.usb_serial_number) if bus.usb_serial_number else None
            if moved is None or moved == bus.port:
                raise
            bus.use_port(moved)
            bus.reopen()

    def _check_after_replug(self, clear_watchdog: bool) -> dict[int, bool]:
        """The servos after a replug: each answers and is the calibration's model; their
        expired watchdog cleared (``clear_watchdog``). Returns whether each has torque on."""
        for joint in self.calibration.per_servo:
            self.check_servo(joint)
        on = {i: self.torque_enabled(i) for i in self.calibration.servo_ids}
        if clear_watchdog:
            for servo_id in self.calibration.ids:
                if self.bus.has_watchdog(servo_id):  # expired while nobody talked: clear
                    self.patiently("write Bus_Watchdog",
                                   lambda: self.bus.set_watchdog(servo_id, None))
        return on
