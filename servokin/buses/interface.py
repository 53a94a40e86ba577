"""The bus interface: one abstract :class:`Bus`, one subclass per vendor (and the simulator's
mock bus, found through :mod:`servokin.buses.factory`).

A bus knows protocols and control tables, not arms: it reads and writes registers *by name*
(the names of :mod:`servokin.servos`, the same on every model) on servos by id. What is
common to every vendor lives here: retries, turning failures into one clear error, scanning,
status decoding, the order of steps for changing an id or a baud rate. A subclass provides
the few primitives (``_open``, ``_close``, ``_ping``, ``_read``, ``_write`` and, where the
protocol has them, ``_sync_read``, ``_sync_write``, ``_reboot``).

Failures of one transaction are reported by the primitives as

* :class:`TransientFault`: no reply, a garbled or late reply. Retried ``retries`` times
  (default 2; a controller gives its recovery policy's, and rides out what is left within
  its patience); what is left becomes a :class:`~servokin.errors.NoReplyError` or
  :class:`~servokin.errors.CommunicationError` naming the servo, the port, the instruction and
  the cause, with a hint at the likely reasons.
* :class:`Refused`: the servo answered with an error (e.g. an EEPROM write while torque is on).
  Not retried: the same request would be refused again.
* :class:`~servokin.errors.PortError`: the port is gone (adapter unplugged). Not retried; the
  bus is marked closed so that later calls fail at once instead of hanging.

A sync read can be split in two (:meth:`Bus.start_sync_read`, :meth:`Bus.finish_sync_read`):
the request goes out at once and its reply is collected later, so that a control loop works on
its next cycle while the bytes are on the wire. The line stays half-duplex: until the reply is
collected, any other transaction raises :class:`~servokin.errors.BusError`. The collect is the
transaction's first attempt; the retry policy above applies to it unchanged.

Hardware faults a servo reports *in its status packets* (the Protocol 2.0 alert bit, the
Protocol 1.0 error flags for voltage, heat and load, the Feetech status byte) do not make a
transaction fail (the instruction was carried out): they are recorded
(:meth:`Bus.reported_faults`, :attr:`Bus.alerted_ids`), and :meth:`Bus.check_healthy` raises
for them.

:class:`RegisterBus` is that ground (registers, the retry policy, the primitives a driver
provides); :class:`Bus` adds what every caller wants of servos on it (finding them, their
status, torque, the watchdog, setting them up).
"""

from __future__ import annotations

import abc
import math
from typing import Callable, ClassVar, Iterable, Mapping, Self

from .. import servos
from ..errors import (BusError, CommunicationError, NoReplyError, PortError, RefusedError,
                      Remedy, ServoHardwareError, UsageError)
from .status import ServoInfo, ServoStatus
# the words of one transaction, importable from here as they always were
from .transaction import PendingRead, PreparedWrite, Refused, TransientFault, raising


DEFAULT_RETRIES = 2
DEFAULT_BAUD = 1_000_000

Progress = Callable[[int, int], None]  # (done, total)


#: a reboot over the bus clears a servo's latched hardware error
REBOOT = Remedy("reboot", "a reboot over the bus")
#: a scan of every id, rate and protocol finds a servo wherever it is
FIND_SERVO = Remedy("find_servo", "a full scan")


def no_reply_hint(servo_id: int, baud: int) -> str:
    return (f"check that the servo has power, that it is at id {servo_id} and {baud} bps "
            f"({FIND_SERVO.words} finds it at any id, rate and protocol), and the cable")


class RegisterBus(abc.ABC):
    """Registers by name on servos by id, over one port, with the retry and error policy:
    the ground :class:`Bus` stands on. A driver provides the primitives at the end.

    ``port`` is a device path or pyserial URL; ``models`` tells which model sits at which id
    (see :class:`Bus`); ``retries`` is how often a failed transaction is tried again at once.
    """

    #: the protocols a subclass can speak
    protocols: ClassVar[tuple[str, ...]] = servos.PROTOCOLS

    def __init__(self, port: str, *, protocol: str, baud: int = DEFAULT_BAUD,
                 retries: int = DEFAULT_RETRIES,
                 models: Mapping[int, str | servos.ModelSpec] | None = None) -> None:
        if protocol not in self.protocols:
            raise UsageError(f"{type(self).__name__} speaks {', '.join(self.protocols)}, "
                             f"not {protocol!r}")
        self.protocol = protocol
        if retries < 0:
            raise UsageError(f"retries must be 0 or more, not {retries}")
        self.port = str(port)
        self.baud = int(baud)
        self.retries = int(retries)
        self._models: dict[int, servos.ModelSpec] = {}
        # (register, lowest, highest value) of a group write, by (name, ids): the checks a
        # stream of goals repeats every cycle; forgotten whenever a model changes.
        self._write_plans: dict[tuple[str, tuple[int, ...]],
                                tuple[servos.Register, int, int]] = {}
        for servo_id, spec in (models or {}).items():
            self.set_model(servo_id, spec)
        self._open_now = False
        # Hardware faults seen in the latest status packet of each servo (see _note_faults).
        self._reported: dict[int, tuple[str, ...]] = {}
        # Counters for campaigns and `status`: transactions (attempts), retried (attempts
        # after the first), recovered (transactions that succeeded after a transient fault),
        # transient (transient faults seen), failed (transactions that ended in an error).
        self.stats = {"transactions": 0, "retried": 0, "recovered": 0, "transient": 0,
                      "failed": 0}
        # Set when a transaction was cut short: the line is settled before the next one.
        self._line_unsettled = False
        # Transient faults recovered inside the attempt now running (see _absorbed).
        self._absorbed_now = 0
        # A split sync read whose reply is still due (start_sync_read .. finish_sync_read).
        self._pending: PendingRead | None = None

    # -- lifecycle ----------------------------------------------------------------------

    def open(self) -> Self:
        if not self._open_now:
            self._open()
            self._open_now = True
        return self

    def close(self) -> None:
        """Close the port. Safe to call twice, and after the port vanished."""
        self._drop_pending()
        if self._open_now:
            self._open_now = False
            self._close()

    def reopen(self, *, baud: int | None = None) -> Self:
        """Close and open again, at ``baud`` when given (after :meth:`change_baud`, or after
        the adapter was plugged back in)."""
        if baud is not None:
            self._check_baud(int(baud))
        self.close()
        if baud is not None:
            self.baud = int(baud)
        return self.open()

    def use_port(self, port: str) -> None:
        """Close, and open ``port`` from now on (the same adapter on another path, after it
        was plugged back in)."""
        self.close()
        self.port = str(port)
        self._forget_port()

    def _forget_port(self) -> None:
        """Hook: drop what was made for the previous port (SdkBus: its port handler)."""

    #: the USB serial number of the adapter, where the system tells it (set when opened)
    usb_serial_number: str | None = None

    @property
    def is_open(self) -> bool:
        return self._open_now

    def __enter__(self) -> Self:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.port!r}, protocol={self.protocol}, baud={self.baud})"

    #: Bit rates the bus can be opened at (None: any the servos have).
    supported_bauds: ClassVar[tuple[int, ...] | None] = None

    def _check_baud(self, bps: int) -> None:
        if self.supported_bauds is not None and bps not in self.supported_bauds:
            raise UsageError(f"{type(self).__name__} cannot open a port at {bps} bps; it can: "
                             + ", ".join(str(b) for b in self.supported_bauds))

    # -- models -------------------------------------------------------------------------

    def set_model(self, servo_id: int, spec: str | servos.ModelSpec) -> None:
        spec = servos.model(spec) if isinstance(spec, str) else spec
        if spec.protocol != self.protocol:
            raise UsageError(f"servo {servo_id}: a {spec.name} speaks {spec.protocol}, "
                             f"not {self.protocol}")
        self._models[servo_id] = spec
        self._write_plans.clear()

    def spec(self, servo_id: int) -> servos.ModelSpec:
        spec = self._models.get(servo_id)
        if spec is None:
            spec = servos.model(servos.DEFAULT_MODELS[self.protocol])
        return spec

    def register(self, servo_id: int, name: str) -> servos.Register:
        spec = self.spec(servo_id)
        if name not in spec:
            raise UsageError(f"servo {servo_id} ({spec.name}) has no register {name!r}")
        return spec.register(name)

    # -- the retry and error policy -----------------------------------------------------

    def _check_open(self) -> None:
        if not self._open_now:
            raise PortError(f"{self.port} is not open", port=self.port,
                            hint="it was closed, or the adapter was unplugged; reconnect")

    def _refuse_while_pending(self) -> None:
        if self._pending is not None:
            raise BusError(f"a reply is due on {self.port} (a sync read of "
                           f"{self._pending.reg.name} was started): finish_sync_read() "
                           "collects it before anything else is sent")

    def _port_gone(self) -> None:
        """The port vanished in a transaction: closed, so that later calls fail at once."""
        self.stats["failed"] += 1
        self._open_now = False
        self._drop_pending()
        try:
            self._close()
        except Exception:  # noqa: BLE001 - the port is already gone; closing is best effort
            pass

    def _transact(self, servo_id: int | None, instruction: str, call: Callable[[], object], *,
                  retries: int | None = None, first: Callable[[], object] | None = None):
        """Run one transaction with the retry policy; returns what ``call`` returns.
        ``first``: the first attempt's own call (the collect of a split read, whose request
        went out already); the retries run ``call``."""
        self._check_open()
        if first is None:
            self._refuse_while_pending()
        attempts = 1 + (self.retries if retries is None else retries)
        faults: list[TransientFault] = []
        stats = self.stats
        self._absorbed_now = 0
        for attempt in range(attempts):
            stats["transactions"] += 1
            if attempt:
                stats["retried"] += 1
            try:
                if attempt == 0 and first is not None:
                    result = first()
                else:
                    if self._line_unsettled:
                        self._settle_line()
                    result = call()
            except TransientFault as fault:
                stats["transient"] += 1
                faults.append(fault)
                # The reply that did not come (or came garbled) may still be on its way:
                # once it lands it would be taken as the answer to the next request, so the
                # next request waits until it can no longer come.
                self._line_unsettled = True
                self._note_failure(servo_id if fault.servo_id is None else fault.servo_id)
                continue
            except Refused as refusal:
                stats["failed"] += 1
                raise RefusedError(servo_id=servo_id, port=self.port, instruction=instruction,
                                   cause=f"the servo refused: {refusal.cause}") from None
            except PortError:
                self._port_gone()
                raise
            except BaseException:
                # Interrupted inside a transaction (Ctrl-C, SIGTERM): its reply may still
                # come. Whoever sends next waits for the line to go quiet first.
                self._line_unsettled = True
                raise
            if faults or self._absorbed_now:
                stats["recovered"] += 1
            return result
        stats["failed"] += 1
        # A group transaction names the servo that failed, when it was always the same one.
        culprits = {fault.servo_id for fault in faults}
        if servo_id is None and len(culprits) == 1:
            servo_id = culprits.pop()
        causes = [fault.cause for fault in faults]
        tries = f" ({attempts} tries)" if attempts > 1 else ""
        if all(c == causes[0] for c in causes) and causes[0].startswith("no reply"):
            raise NoReplyError(servo_id=servo_id, port=self.port, instruction=instruction,
                               cause=causes[0] + tries,
                               hint=no_reply_hint(servo_id, self.baud) if servo_id is not None
                               else None,
                               remedies=(FIND_SERVO,) if servo_id is not None else ())
        raise CommunicationError(servo_id=servo_id, port=self.port, instruction=instruction,
                                 cause="; ".join(dict.fromkeys(causes)) + tries,
                                 hint="a noisy or loose cable, two servos at the same id, or "
                                      "a return delay too long for the timeout")

    def _settle_line(self) -> None:
        """Wait until no reply can still be on its way and discard whatever arrived, so that
        a late reply is never taken as the answer to the next request. Buses over a real
        line override this (:meth:`SdkBus._settle_line`); the default has nothing to wait for."""
        self._line_unsettled = False

    def _absorbed(self, fault: TransientFault) -> None:
        """A transient fault the driver recovered from inside one attempt (another way of
        reading, a stray reply skipped): counted like a failed attempt, and the transaction
        as recovered when it succeeds."""
        self.stats["transient"] += 1
        self._absorbed_now += 1

    def _note_failure(self, servo_id: int | None) -> None:
        """Hook: a transaction to ``servo_id`` (None: a group) failed; its reply may still
        come (:class:`SdkBus` works out until when)."""

    # -- hardware faults reported in status packets ---------------------------------------

    def _note_faults(self, servo_id: int, words: tuple[str, ...]) -> None:
        """Record the hardware faults the latest status packet of ``servo_id`` reported
        (empty: none). Drivers call this for every status packet they decode."""
        if words:
            self._reported[servo_id] = tuple(words)
        elif servo_id in self._reported:
            del self._reported[servo_id]

    def reported_faults(self, servo_id: int) -> tuple[str, ...]:
        """The hardware faults, in words, that the latest status packet from ``servo_id``
        reported (the alert bit on Protocol 2.0 says only that there is one: read
        :meth:`hardware_error` for which)."""
        return self._reported.get(servo_id, ())

    @property
    def alerted_ids(self) -> tuple[int, ...]:
        """The servos whose latest status packet reported a hardware fault: a cheap check
        for a control loop, with no transaction."""
        return tuple(sorted(self._reported))

    # -- registers ------------------------------------------------------------------------

    def read(self, servo_id: int, name: str) -> int:
        reg = self.register(servo_id, name)
        return self._transact(servo_id, f"read {name}", lambda: self._read(servo_id, reg))

    def write(self, servo_id: int, name: str, value: int) -> None:
        reg = self.register(servo_id, name)
        self._check_value(servo_id, reg, value)
        self._transact(servo_id, f"write {name}={value}",
                       lambda: self._write(servo_id, reg, int(value)))

    def sync_read(self, name: str, ids: Iterable[int]) -> dict[int, int]:
        """``{id: value}`` for every id; raises unless *every* servo answered (a missing servo
        is never reported as a value)."""
        ids = list(ids)
        if not ids:
            return {}
        reg = self._group_register(name, ids)
        return self._transact(ids[0] if len(ids) == 1 else None, f"sync read {name} {ids}",
                              lambda: self._sync_read(reg, ids))

    def start_sync_read(self, name: str, ids: Iterable[int]) -> None:
        """Send the request of a :meth:`sync_read` and return at once; its reply is collected
        by :meth:`finish_sync_read`. Until then the line is the servos': any other
        transaction raises :class:`~servokin.errors.BusError` (a second request would collide
        with the reply). A bus that cannot split the read sends nothing here and does all of
        it in :meth:`finish_sync_read`. A request that failed to go out is that read's first
        failed attempt (retried at the collect); a vanished port raises here.

        Parameters
        ----------
        name : str
            The register, e.g. ``"Present_Position"``.
        ids : iterable of int
            The servos, at least one.
        """
        ids = list(ids)
        if not ids:
            raise UsageError("a sync read needs at least one servo id")
        reg = self._group_register(name, ids)
        self._check_open()
        self._refuse_while_pending()
        try:
            if self._line_unsettled:
                self._settle_line()
            collect = self._start_sync_read(reg, ids)
        except TransientFault as fault:
            self._line_unsettled = True
            self._note_failure(fault.servo_id)
            collect = raising(fault)
        except PortError:
            self.stats["transactions"] += 1
            self._port_gone()
            raise
        except BaseException:
            self._line_unsettled = True
            raise
        self._pending = PendingRead(reg, ids, collect)

    @property
    def read_pending(self) -> bool:
        """Whether a split sync read waits for :meth:`finish_sync_read`."""
        return self._pending is not None

    def finish_sync_read(self) -> dict[int, int]:
        """Collect the reply of the read :meth:`start_sync_read` sent: ``{id: value}`` for
        every id, with the retry policy of :meth:`sync_read` (a failed collect is the first
        attempt; the retries are whole sync reads). Raises as :meth:`sync_read` does, and
        :class:`~servokin.errors.BusError` when no read was started.

        Returns
        -------
        dict of int to int
            Servo id -> the register's value, for every id of the request.
        """
        pending = self._pending
        if pending is None:
            raise BusError(f"no sync read was started on {self.port}")
        self._pending = None
        reg, ids = pending.reg, pending.ids
        return self._transact(ids[0] if len(ids) == 1 else None,
                              f"sync read {reg.name} {ids}", lambda: self._sync_read(reg, ids),
                              first=pending.collect)

    def _drop_pending(self) -> None:
        """Forget a started read without collecting it: its reply may still come, so the
        next transaction waits for a quiet line."""
        if self._pending is not None:
            self._pending = None
            self._line_unsettled = True

    def sync_write(self, name: str, values: Mapping[int, int]) -> None:
        prepared = self.prepare_sync_write(name, values)
        if prepared is not None:
            self.send_prepared(prepared)

    def prepare_sync_write(self, name: str, values: Mapping[int, int]) -> PreparedWrite | None:
        """Check (and where the bus can, frame) a :meth:`sync_write` without sending it, so
        that a loop can do it while a reply is on the wire; :meth:`send_prepared` sends it.
        Raises for a bad value as :meth:`sync_write` does; None for no values.

        Parameters
        ----------
        name : str
            The register, e.g. ``"Goal_Position"``.
        values : mapping of int to int
            Servo id -> value (register units).

        Returns
        -------
        PreparedWrite or None
            The checked, framed write; None when ``values`` is empty.
        """
        if not values:
            return None
        ids = tuple(values)
        plan = self._write_plans.get((name, ids))
        if plan is None:
            reg = self._group_register(name, list(ids))
            if not reg.writable:
                self._check_value(ids[0], reg, 0)         # raises: read-only
            plan = self._write_plans[(name, ids)] = (reg, *reg.value_range)
        reg, low, high = plan
        for servo_id, value in values.items():
            if type(value) is not int or not low <= value <= high or not reg.accepts(value):
                self._check_value(servo_id, reg, value)   # raises unless it is a valid int
        values = {i: int(v) for i, v in values.items()}
        try:
            frame = self._frame_sync_write(reg, values)
        except Refused as refusal:
            self.stats["transactions"] += 1
            self.stats["failed"] += 1
            raise RefusedError(servo_id=None, port=self.port, instruction=f"sync write {name}",
                               cause=f"the servo refused: {refusal.cause}") from None
        return PreparedWrite(reg, values, frame)

    def send_prepared(self, prepared: PreparedWrite) -> None:
        """Send a write :meth:`prepare_sync_write` made (as :meth:`sync_write`: not retried,
        since nobody confirms it).

        Parameters
        ----------
        prepared : PreparedWrite
            What :meth:`prepare_sync_write` returned, on this bus.
        """
        self._transact(None, f"sync write {prepared.reg.name}",
                       lambda: self._send_sync_write(prepared), retries=0)

    def reg_write(self, servo_id: int, name: str, value: int) -> None:
        """Store a write in the servo without carrying it out (Reg Write); :meth:`action`
        carries it out. The servo confirms the stored write as it does a write."""
        reg = self.register(servo_id, name)
        self._check_value(servo_id, reg, value)
        self._transact(servo_id, f"reg write {name}={value}",
                       lambda: self._reg_write(servo_id, reg, int(value)))

    def action(self, servo_id: int | None = None) -> None:
        """Carry out the registered writes: of one servo, or (``None``) of every servo at
        once, with a broadcast that nobody answers. Not retried: a lost confirmation of an
        Action that was carried out would make the retry fail."""
        what = "action" if servo_id is None else f"action (servo {servo_id})"
        self._transact(servo_id, what, lambda: self._action(servo_id), retries=0)

    def _group_register(self, name: str, ids: list[int]) -> servos.Register:
        regs = {self.register(i, name) for i in ids}
        if len(regs) > 1:
            raise UsageError(f"{name} is not at the same address on servos {ids}: "
                             "read them one at a time")
        return regs.pop()

    def _check_value(self, servo_id: int, reg: servos.Register, value: int) -> None:
        if not reg.writable:
            raise UsageError(f"{reg.name} is read-only on servo {servo_id}")
        low, high = reg.value_range
        if (isinstance(value, bool) or int(value) != value or not reg.accepts(int(value))
                or not low <= int(value) <= high):
            raise UsageError(f"{value!r} is not a valid {reg.name} for servo {servo_id} "
                             f"({self.spec(servo_id).name})")

    # -- primitives -------------------------------------------------------------------------

    @abc.abstractmethod
    def _open(self) -> None: ...

    @abc.abstractmethod
    def _close(self) -> None: ...

    @abc.abstractmethod
    def _ping(self, servo_id: int) -> tuple[int, int | None]:
        """(model number, firmware or None); TransientFault when nobody answers."""

    @abc.abstractmethod
    def _read(self, servo_id: int, reg: servos.Register) -> int:
        """The decoded value of ``reg``."""

    @abc.abstractmethod
    def _write(self, servo_id: int, reg: servos.Register, value: int) -> None:
        """Write ``value`` (already validated) and wait for the servo's confirmation."""

    def _sync_read(self, reg: servos.Register, ids: list[int]) -> dict[int, int]:
        """Protocols without a group read fall back to one read per servo."""
        return {servo_id: self._read(servo_id, reg) for servo_id in ids}

    def _start_sync_read(self, reg: servos.Register,
                         ids: list[int]) -> Callable[[], dict[int, int]] | None:
        """Send a sync read's request; return what collects its reply (raising
        :class:`TransientFault` as :meth:`_sync_read` does). None: this bus cannot split the
        read, and :meth:`finish_sync_read` does all of it."""
        return None

    def _sync_write(self, reg: servos.Register, values: dict[int, int]) -> None:
        for servo_id, value in values.items():
            self._write(servo_id, reg, value)

    def _frame_sync_write(self, reg: servos.Register, values: dict[int, int]) -> object:
        """The packet of a sync write in the bus's own form (None: framed when sent); may
        raise :class:`Refused` for a packet that cannot be sent."""
        return None

    def _send_sync_write(self, prepared: PreparedWrite) -> None:
        self._sync_write(prepared.reg, prepared.values)

    def _reboot(self, servo_id: int) -> None:
        raise BusError(f"{self.protocol} servos cannot be rebooted over the bus: "
                       "power-cycle them instead")

    def _factory_reset(self, servo_id: int, keep_id: bool, keep_baud: bool) -> None:
        raise BusError(f"{type(self).__name__} has no factory reset")

    def _reg_write(self, servo_id: int, reg: servos.Register, value: int) -> None:
        raise BusError(f"{type(self).__name__} has no Reg Write")

    def _action(self, servo_id: int | None) -> None:
        raise BusError(f"{type(self).__name__} has no Action")


class Bus(RegisterBus):
    """A serial bus of servos of one protocol.

    ``port`` is a device path or pyserial URL (opened through ``serial.serial_for_url``:
    ``/dev/ttyUSB0``, ``COM3``, ``sim://...``, ``socket://host:port``, ``spy://...``).
    ``models`` tells which model sits at which id (``{1: "XL430-W250"}``); a servo that is
    not named there is taken to be the protocol's default model until a ping says otherwise.
    Make one with :func:`servokin.open_bus`.

    Parameters
    ----------
    port : str
        The device path or URL.
    protocol : {"dxl2", "dxl1", "feetech"}
        One of the subclass's ``protocols``.
    baud : int
        The bus's rate, bits per second.
    retries : int
        How often a failed transaction is tried again.
    models : mapping of int to str or ModelSpec, optional
        Which model sits at which id.
    """

    # -- discovery ------------------------------------------------------------------------

    def ping(self, servo_id: int, *, retries: int | None = None) -> ServoInfo | None:
        """Who is at ``servo_id``, or None when nobody answers. A known model number also
        teaches the bus which table to use for that id."""
        try:
            model_number, firmware = self._transact(
                servo_id, "ping", lambda: self._ping(servo_id), retries=retries)
        except NoReplyError:
            return None
        return self._info(servo_id, model_number, firmware)

    def _info(self, servo_id: int, model_number: int, firmware: int | None) -> ServoInfo:
        try:
            spec = servos.model_by_number(model_number, self.protocol)
        except KeyError:
            name = None
        else:
            self._models.setdefault(servo_id, spec)
            self._write_plans.clear()
            name = spec.name
        return ServoInfo(servo_id=servo_id, model_number=model_number, model=name,
                         firmware=firmware, protocol=self.protocol, baud=self.baud)

    def scan(self, ids: Iterable[int], *, progress: Progress | None = None,
             retries: int = 0) -> list[ServoInfo]:
        """Ping each id once (no retries by default: a scan is many pings of empty ids).
        A garbled answer means somebody is there: that id is pinged again with the bus's
        retries before the scan gives up on it (and then raises, naming the id)."""
        ids = list(ids)
        found = []
        for done, servo_id in enumerate(ids, 1):
            try:
                info = self.ping(servo_id, retries=retries)
            except CommunicationError:
                info = self.ping(servo_id)
            if info is not None:
                found.append(info)
            if progress:
                progress(done, len(ids))
        return found

    # -- conveniences every caller wants ----------------------------------------------------

    def read_positions(self, ids: Iterable[int]) -> dict[int, int]:
        return self.sync_read("Present_Position", ids)

    def write_goals(self, goals: Mapping[int, int]) -> None:
        self.sync_write("Goal_Position", goals)

    def set_torque(self, ids: Iterable[int], on: bool) -> None:
        """Torque on or off for each id (one write each: the servo confirms every one)."""
        for servo_id in ids:
            self.write(servo_id, "Torque_Enable", 1 if on else 0)

    def has_watchdog(self, servo_id: int) -> bool:
        """Whether the servo's model has its own bus watchdog (DYNAMIXEL X: Bus_Watchdog)."""
        return "Bus_Watchdog" in self.spec(servo_id)

    def set_watchdog(self, servo_id: int, timeout_s: float | None) -> None:
        """Arm the servo's bus watchdog for ``timeout_s`` (rounded up to its unit, 20 ms on
        DYNAMIXEL X, within 1..127 units), or clear it (None): an expired watchdog is cleared
        too. ROBOTIS e-Manual, X series, Bus Watchdog (98): with torque on, a servo that
        hears no instruction packet for that long stops and refuses goals until cleared."""
        reg = self.register(servo_id, "Bus_Watchdog")
        if timeout_s is None:
            self.write(servo_id, "Bus_Watchdog", 0)
            return
        units = math.ceil(float(timeout_s) * 1000.0 / reg.scale - 1e-9)
        highest = reg.maximum if reg.maximum is not None else units
        self.write(servo_id, "Bus_Watchdog", max(1, min(highest, units)))

    def watchdog_expired(self, servo_id: int) -> bool:
        """Whether the servo's bus watchdog expired (it then reads -1)."""
        return self.read(servo_id, "Bus_Watchdog") < 0

    def hardware_error(self, servo_id: int) -> int:
        """The servo's hardware error bits (the model's layout), 0 when it reports none. A
        value other than 0 is believed only when a second read says so too (its bits are
        the second read's): one reading may be a late or stray reply (another item's value,
        a firmware version) taken for this one."""
        errors = self._hardware_error_once(servo_id)
        if errors:
            errors = self._hardware_error_once(servo_id)
        return errors

    def _hardware_error_once(self, servo_id: int) -> int:
        spec = self.spec(servo_id)
        if "Hardware_Error_Status" in spec:
            return self.read(servo_id, "Hardware_Error_Status")
        return self._last_error_flags(servo_id)

    def _last_error_flags(self, servo_id: int) -> int:
        """Protocol 1.0 has no error register: the error flags of the latest status packet.
        Subclasses that can see them override this."""
        return 0

    def status(self, servo_id: int) -> ServoStatus:
        spec = self.spec(servo_id)
        raw_load = None
        if "Present_Load" in spec:
            raw_load = self.read(servo_id, "Present_Load")
        errors = self.hardware_error(servo_id)
        volts = spec.register("Present_Voltage")
        temp = spec.register("Present_Temperature")
        load_reg = spec.registers.get("Present_Load")
        load_pct = (None if raw_load is None or load_reg is None
                    else round(load_reg.to_physical(raw_load), 3))
        return ServoStatus(
            servo_id=servo_id, model=spec.name,
            position_ticks=self.read(servo_id, "Present_Position"),
            temperature_c=round(temp.to_physical(self.read(servo_id, "Present_Temperature")),
                                3),
            voltage_v=round(volts.to_physical(self.read(servo_id, "Present_Voltage")), 3),
            load_pct=load_pct,
            torque_on=bool(self.read(servo_id, "Torque_Enable")),
            moving=bool(self.read(servo_id, "Moving")),
            hardware_error=errors, faults=spec.fault_words(errors))

    def check_healthy(self, servo_id: int) -> None:
        """Raise :class:`ServoHardwareError` when the servo reports a hardware fault."""
        errors = self.hardware_error(servo_id)
        if errors:
            spec = self.spec(servo_id)
            words = spec.fault_words(errors)
            raise ServoHardwareError(
                f"servo {servo_id} on {self.port} reports: {', '.join(words)}",
                servo_id=servo_id, faults=words,
                hint=(f"once the cause is gone, {REBOOT.words} reboots it to clear it"
                      if self.can_reboot
                      else "power-cycle the servo once the cause is gone"),
                remedies=(REBOOT,) if self.can_reboot else ())

    # -- setting up servos ----------------------------------------------------------------

    @property
    def can_reboot(self) -> bool:
        return type(self)._reboot is not Bus._reboot

    def reboot(self, servo_id: int) -> None:
        self._transact(servo_id, "reboot", lambda: self._reboot(servo_id))

    @property
    def can_factory_reset(self) -> bool:
        return type(self)._factory_reset is not Bus._factory_reset

    def factory_reset(self, servo_id: int, *, keep_id: bool = True,
                      keep_baud: bool = True) -> None:
        """The servo's EEPROM back to its factory values (it reboots), keeping its ID and
        baud rate unless told otherwise (without them it answers at the factory id and rate,
        where it may collide with other new servos)."""
        self._transact(servo_id, "factory reset",
                       lambda: self._factory_reset(servo_id, keep_id, keep_baud), retries=0)

    def change_id(self, servo_id: int, new_id: int) -> None:
        """Give the servo at ``servo_id`` the id ``new_id`` (torque goes off: ID is EEPROM)."""
        reg = self.register(servo_id, "ID")
        if not reg.accepts(new_id):
            raise UsageError(f"{new_id} is not a valid id for a {self.spec(servo_id).name}")
        if new_id != servo_id and self.ping(new_id) is not None:
            raise UsageError(f"id {new_id} is already taken on {self.port}: "
                             "connect only the servo you are setting up")
        self.set_torque([servo_id], False)
        self.write(servo_id, "ID", new_id)
        self._models[new_id] = self._models.pop(servo_id, self.spec(servo_id))
        self._write_plans.clear()

    def change_baud(self, servo_id: int, bps: int) -> None:
        """Set the servo's baud rate. It answers at the new rate afterwards: reopen the bus at
        ``bps`` to talk to it again."""
        spec = self.spec(servo_id)
        try:
            code = spec.baud_code(bps)
        except ValueError as error:
            raise UsageError(str(error)) from None
        # A rate this bus cannot open would leave the servo unreachable from here.
        self._check_baud(int(bps))
        self.set_torque([servo_id], False)
        # No reply is expected to be reliable at the old rate once the servo switched.
        self._transact(servo_id, f"write Baud_Rate={code}",
                       lambda: self._write(servo_id, spec.register("Baud_Rate"), code),
                       retries=0)
