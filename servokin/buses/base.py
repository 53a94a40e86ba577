"""The bus interface: one abstract :class:`Bus`, one subclass per vendor, plus the mock.

A bus knows protocols and control tables, not arms: it reads and writes registers *by name*
(the names of :mod:`servokin.buses.tables`, the same on every model) on servos by id. What is
common to every vendor lives here: retries, turning failures into one clear error, scanning,
status decoding, the order of steps for changing an id or a baud rate. A subclass provides
the few primitives (``_open``, ``_close``, ``_ping``, ``_read``, ``_write`` and, where the
protocol has them, ``_sync_read``, ``_sync_write``, ``_reboot``).

Failures of one transaction are reported by the primitives as

* :class:`TransientFault`: no reply, a garbled or late reply. Retried ``retries`` times
  (default 2); what is left becomes a :class:`~servokin.errors.NoReplyError` or
  :class:`~servokin.errors.CommunicationError` naming the servo, the port, the instruction and
  the cause, with a hint at the likely reasons.
* :class:`Refused`: the servo answered with an error (e.g. an EEPROM write while torque is on).
  Not retried: the same request would be refused again.
* :class:`~servokin.errors.PortError`: the port is gone (adapter unplugged). Not retried; the
  bus is marked closed so that later calls fail at once instead of hanging.

Hardware faults a servo reports *in its status packets* (the Protocol 2.0 alert bit, the
Protocol 1.0 error flags for voltage, heat and load, the Feetech status byte) do not make a
transaction fail: the driver records them with :meth:`Bus._note_faults`, :meth:`reported_faults`
gives them back in words, and :meth:`hardware_error` / :meth:`status` / :meth:`check_healthy`
report them (reading the servo's error register where the model has one).

:class:`SdkBus` is the common ground of the two drivers over the vendor SDKs (whose port
handlers are the same code): opening through :mod:`servokin.buses.ports`, the SDK's
``LATENCY_TIMER``, and the guard around every SDK call (a vanished port becomes a
:class:`~servokin.errors.PortError`, the SDK's sticky busy flag is reset). It imports no SDK.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Callable, ClassVar, Iterable, Mapping

from ..errors import (BusError, CommunicationError, NoReplyError, PortError, PortURLError,
                      ServoHardwareError, UsageError)
from . import tables

DEFAULT_RETRIES = 2
DEFAULT_BAUD = 1_000_000

Progress = Callable[[int, int], None]  # (done, total)


class TransientFault(Exception):
    """A transaction failed in a way worth retrying; ``cause`` says how, in words.
    ``servo_id`` names the servo that failed when the transaction addressed several (a sync
    read), so that the final error can name it."""

    def __init__(self, cause: str, *, servo_id: int | None = None) -> None:
        super().__init__(cause)
        self.cause = cause
        self.servo_id = servo_id


class Refused(Exception):
    """The servo answered, with an error status; ``cause`` says which, in words."""

    def __init__(self, cause: str) -> None:
        super().__init__(cause)
        self.cause = cause


@dataclass(frozen=True)
class ServoInfo:
    """What a ping tells: who answered, and how."""

    servo_id: int
    model_number: int
    model: str | None  # the table's name, or None for a model servokin does not know
    firmware: int | None
    protocol: str
    baud: int


@dataclass(frozen=True)
class ServoStatus:
    """A servo's health and position, decoded into units and words."""

    servo_id: int
    model: str
    position_ticks: int
    temperature_c: float
    voltage_v: float
    load_pct: float | None  # None where the model reports current instead of load
    torque_on: bool
    moving: bool
    hardware_error: int  # raw bits
    faults: tuple[str, ...]  # the bits in words

    @property
    def ok(self) -> bool:
        return not self.hardware_error


#: What a Protocol 2.0 status packet with the alert bit set reports (the bit says only that
#: there is a hardware error): the Dynamixel driver and the mock bus record these words.
P2_ALERT_WORDS = "hardware error (alert bit set; Hardware_Error_Status says which)"


def no_reply_hint(servo_id: int, baud: int) -> str:
    return (f"check that the servo has power, that it is at id {servo_id} and {baud} bps "
            "(`servokin scan --baud all --protocol all` finds it at any id, rate and protocol), "
            "and the cable")


class Bus(abc.ABC):
    """A serial bus of servos of one protocol.

    ``port`` is a device path or pyserial URL (opened through ``serial.serial_for_url``:
    ``/dev/ttyUSB0``, ``COM3``, ``sim://...``, ``socket://host:port``, ``spy://...``).
    ``models`` tells which model sits at which id (``{1: "XL430-W250"}``); a servo that is
    not named there is taken to be the protocol's default model until a ping says otherwise.
    """

    #: the protocols a subclass can speak
    protocols: ClassVar[tuple[str, ...]] = tables.PROTOCOLS

    def __init__(self, port: str, *, protocol: str, baud: int = DEFAULT_BAUD,
                 retries: int = DEFAULT_RETRIES,
                 models: Mapping[int, str | tables.ModelSpec] | None = None) -> None:
        if protocol not in self.protocols:
            raise UsageError(f"{type(self).__name__} speaks {', '.join(self.protocols)}, "
                             f"not {protocol!r}")
        self.protocol = protocol
        if retries < 0:
            raise UsageError(f"retries must be 0 or more, not {retries}")
        self.port = str(port)
        self.baud = int(baud)
        self.retries = int(retries)
        self._models: dict[int, tables.ModelSpec] = {}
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

    # -- lifecycle ----------------------------------------------------------------------

    def open(self) -> "Bus":
        if not self._open_now:
            self._open()
            self._open_now = True
        return self

    def close(self) -> None:
        """Close the port. Safe to call twice, and after the port vanished."""
        if self._open_now:
            self._open_now = False
            self._close()

    def reopen(self, *, baud: int | None = None) -> "Bus":
        """Close and open again, at ``baud`` when given (after :meth:`change_baud`, or after
        the adapter was plugged back in)."""
        if baud is not None:
            self._check_baud(int(baud))
        self.close()
        if baud is not None:
            self.baud = int(baud)
        return self.open()

    @property
    def is_open(self) -> bool:
        return self._open_now

    def __enter__(self) -> "Bus":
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

    def set_model(self, servo_id: int, spec: str | tables.ModelSpec) -> None:
        spec = tables.model(spec) if isinstance(spec, str) else spec
        if spec.protocol != self.protocol:
            raise UsageError(f"servo {servo_id}: a {spec.name} speaks {spec.protocol}, "
                             f"not {self.protocol}")
        self._models[servo_id] = spec

    def spec(self, servo_id: int) -> tables.ModelSpec:
        spec = self._models.get(servo_id)
        if spec is None:
            spec = tables.model(tables.DEFAULT_MODELS[self.protocol])
        return spec

    def register(self, servo_id: int, name: str) -> tables.Register:
        spec = self.spec(servo_id)
        if name not in spec:
            raise UsageError(f"servo {servo_id} ({spec.name}) has no register {name!r}")
        return spec.register(name)

    # -- the retry and error policy -----------------------------------------------------

    def _check_open(self) -> None:
        if not self._open_now:
            raise PortError(f"{self.port} is not open", port=self.port,
                            hint="it was closed, or the adapter was unplugged; reconnect")

    def _transact(self, servo_id: int | None, instruction: str, call: Callable[[], object], *,
                  retries: int | None = None):
        """Run one transaction with the retry policy; returns what ``call`` returns."""
        self._check_open()
        attempts = 1 + (self.retries if retries is None else retries)
        faults: list[TransientFault] = []
        stats = self.stats
        for attempt in range(attempts):
            stats["transactions"] += 1
            if attempt:
                stats["retried"] += 1
            try:
                result = call()
            except TransientFault as fault:
                stats["transient"] += 1
                faults.append(fault)
                continue
            except Refused as refusal:
                stats["failed"] += 1
                raise CommunicationError(servo_id=servo_id, port=self.port,
                                         instruction=instruction,
                                         cause=f"the servo refused: {refusal.cause}") from None
            except PortError:
                stats["failed"] += 1
                self._open_now = False
                try:
                    self._close()
                except Exception:  # noqa: BLE001 - the port is already gone; closing is best effort
                    pass
                raise
            if faults:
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
                               else None)
        raise CommunicationError(servo_id=servo_id, port=self.port, instruction=instruction,
                                 cause="; ".join(dict.fromkeys(causes)) + tries,
                                 hint="a noisy or loose cable, two servos at the same id, or "
                                      "a return delay too long for the timeout")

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
            spec = tables.model_by_number(model_number, self.protocol)
        except KeyError:
            name = None
        else:
            self._models.setdefault(servo_id, spec)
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

    def sync_write(self, name: str, values: Mapping[int, int]) -> None:
        if not values:
            return
        reg = self._group_register(name, list(values))
        for servo_id, value in values.items():
            self._check_value(servo_id, reg, value)
        values = {i: int(v) for i, v in values.items()}
        self._transact(None, f"sync write {name}", lambda: self._sync_write(reg, values),
                       retries=0)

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

    def _group_register(self, name: str, ids: list[int]) -> tables.Register:
        regs = {self.register(i, name) for i in ids}
        if len(regs) > 1:
            raise UsageError(f"{name} is not at the same address on servos {ids}: "
                             "read them one at a time")
        return regs.pop()

    def _check_value(self, servo_id: int, reg: tables.Register, value: int) -> None:
        if not reg.writable:
            raise UsageError(f"{reg.name} is read-only on servo {servo_id}")
        low, high = reg.value_range
        if (isinstance(value, bool) or int(value) != value or not reg.accepts(int(value))
                or not low <= int(value) <= high):
            raise UsageError(f"{value!r} is not a valid {reg.name} for servo {servo_id} "
                             f"({self.spec(servo_id).name})")

    # -- conveniences every caller wants ----------------------------------------------------

    def read_positions(self, ids: Iterable[int]) -> dict[int, int]:
        return self.sync_read("Present_Position", ids)

    def write_goals(self, goals: Mapping[int, int]) -> None:
        self.sync_write("Goal_Position", goals)

    def set_torque(self, ids: Iterable[int], on: bool) -> None:
        """Torque on or off for each id (one write each: the servo confirms every one)."""
        for servo_id in ids:
            self.write(servo_id, "Torque_Enable", 1 if on else 0)

    def hardware_error(self, servo_id: int) -> int:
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
        return ServoStatus(
            servo_id=servo_id, model=spec.name,
            position_ticks=self.read(servo_id, "Present_Position"),
            temperature_c=round(temp.to_physical(self.read(servo_id, "Present_Temperature")),
                                3),
            voltage_v=round(volts.to_physical(self.read(servo_id, "Present_Voltage")), 3),
            load_pct=None if raw_load is None else round(load_reg.to_physical(raw_load), 3),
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
                hint=("once the cause is gone, `servokin doctor --fix` reboots it to clear it"
                      if self.can_reboot
                      else "power-cycle the servo once the cause is gone"))

    # -- setting up servos ----------------------------------------------------------------

    @property
    def can_reboot(self) -> bool:
        return type(self)._reboot is not Bus._reboot

    def reboot(self, servo_id: int) -> None:
        self._transact(servo_id, "reboot", lambda: self._reboot(servo_id))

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

    # -- primitives -------------------------------------------------------------------------

    @abc.abstractmethod
    def _open(self) -> None: ...

    @abc.abstractmethod
    def _close(self) -> None: ...

    @abc.abstractmethod
    def _ping(self, servo_id: int) -> tuple[int, int | None]:
        """(model number, firmware or None); TransientFault when nobody answers."""

    @abc.abstractmethod
    def _read(self, servo_id: int, reg: tables.Register) -> int:
        """The decoded value of ``reg``."""

    @abc.abstractmethod
    def _write(self, servo_id: int, reg: tables.Register, value: int) -> None:
        """Write ``value`` (already validated) and wait for the servo's confirmation."""

    def _sync_read(self, reg: tables.Register, ids: list[int]) -> dict[int, int]:
        """Protocols without a group read fall back to one read per servo."""
        return {servo_id: self._read(servo_id, reg) for servo_id in ids}

    def _sync_write(self, reg: tables.Register, values: dict[int, int]) -> None:
        for servo_id, value in values.items():
            self._write(servo_id, reg, value)

    def _reboot(self, servo_id: int) -> None:
        raise BusError(f"{self.protocol} servos cannot be rebooted over the bus: "
                       "power-cycle them instead")

    def _reg_write(self, servo_id: int, reg: tables.Register, value: int) -> None:
        raise BusError(f"{type(self).__name__} has no Reg Write")

    def _action(self, servo_id: int | None) -> None:
        raise BusError(f"{type(self).__name__} has no Action")



# -- the common ground of the SDK drivers ---------------------------------------------------

#: The SDKs' own LATENCY_TIMER (ms): their timeout per reply is 2 x this + 2 ms + the bytes.
SDK_LATENCY_MS = 16
#: What sim:// gets: the in-process simulator answers before ``write`` returns, so a reply
#: that is not there at once never comes (a dropped reply then costs ~3 ms, not 34). A URL
#: with ``latency-ms=N`` (a simulated adapter's latency timer) gets N, as a real adapter whose
#: latency timer the kernel reports.
SIM_LATENCY_MS = 0.5

#: The SDK defects of reference §5 that :class:`SdkBus` subclasses work around. Each can be
#: switched off (``workarounds=...``) only so that a test can show the defect it prevents.
WORKAROUNDS = {
    "flush-input": "discard stale input before every transaction (the Feetech SDK's "
                   "clearPort only flushes output, so a late reply is taken as the next answer)",
    "busy-flag": "reset the SDK's is_using flag after every transaction (an exception "
                 "inside one leaves it set: 'port is in use' for ever after)",
    "sync-read-check": "a sync read raises unless every servo answered with all its bytes "
                       "(GroupSyncRead reports 0 for a servo it never heard)",
    "byte-order": "set the Feetech SDK's process-wide byte order (SCS_END) before every "
                  "transaction (any PacketHandler created elsewhere flips it)",
    "error-decoding": "decode the whole status error byte (getRxPacketError names only the "
                      "first bit, and on Protocol 2.0 hides the error number behind the "
                      "alert bit)",
    "action-status": "read the status of a unicast Protocol 2.0 Action (the SDK never does, "
                     "and the reply is then taken as the answer to the next request)",
}


def _port_errors() -> tuple[type[BaseException], ...]:
    """The exceptions that mean the port itself failed (not a servo)."""
    import serial

    errors: list[type[BaseException]] = [serial.SerialException, OSError]
    try:
        import termios
    except ImportError:  # Windows
        pass
    else:
        errors.append(termios.error)  # tcflush on a pty whose other side is gone
    return tuple(errors)


def usb_latency_ms(port: str) -> int | None:
    """The kernel's latency timer of a Linux USB serial adapter (FTDI, U2D2: ``ttyUSB*``),
    in ms, or None when the port is not one (or it cannot be read)."""
    import os

    if not port.startswith("/dev/"):
        return None
    name = os.path.basename(os.path.realpath(port))
    try:
        with open(f"/sys/bus/usb-serial/devices/{name}/latency_timer") as handle:
            return int(handle.read().strip())
    except (OSError, ValueError):
        return None


def _sim_adapter_latency_ms(url: str) -> float | None:
    """The ``latency-ms`` option of a ``sim://`` URL (0 when absent), read by the sim://
    handler's own parser; None for a URL it refuses (it says why when the port opens)."""
    from ..sim.options import OptionError
    from ..sim.protocol_sim import parse_url

    try:
        return parse_url(url)[1].faults.latency_ms
    except OptionError:
        return None


def default_latency_ms(port: str) -> float:
    """What ``latency_ms`` a bus on ``port`` gets when nobody says: the adapter's own latency
    timer when the kernel tells it (1..16 ms); for ``sim://`` :data:`SIM_LATENCY_MS`, or its
    ``latency-ms`` option; else the SDKs' 16 ms."""
    if port.lower().startswith("sim://"):
        adapter = _sim_adapter_latency_ms(port)
        return SIM_LATENCY_MS if adapter is None else max(SIM_LATENCY_MS, min(adapter, 1000.0))
    usb = usb_latency_ms(port)
    if usb is not None:
        return float(max(1, min(SDK_LATENCY_MS, usb)))
    return float(SDK_LATENCY_MS)


def open_hint(port: str) -> str:
    if port.lower().startswith(("sim://", "socket://", "rfc2217://", "loop://")):
        return "check the URL"
    return ("check that the adapter is plugged in and the path is right (ls /dev/ttyUSB* "
            "/dev/ttyACM* on Linux; COM ports in the Device Manager on Windows), that you may "
            "use it (Linux: the dialout group), and that no other program (brltty grabs CH340 "
            "adapters) has it open")


class SdkBus(Bus):
    """A bus over a vendor SDK (``dynamixel_sdk``, ``scservo_sdk``): the parts both drivers
    share. Their ``PortHandler`` is the same code in both SDKs.

    ``latency_ms`` is what the SDK's module-global ``LATENCY_TIMER`` is set to before every
    transaction of this bus (it is read at call time; the SDK waits 2 x it + 2 ms + the bytes'
    time for a reply; default :func:`default_latency_ms`). ``workarounds`` are the names of
    :data:`WORKAROUNDS` to apply (default: all that concern the subclass's SDK).

    Subclasses set ``WORKAROUNDS`` and ``supported_bauds``, provide ``_make_port_handler``,
    ``_sdk_module``, ``_sdk_port_module``, ``_comm``, ``packets`` (the SDK's packet handler) and
    ``_status`` (the vendor's status byte); every exchange with the SDK goes through
    :meth:`_guarded`. The primitives the two packet handlers share (ping, read, write, Reg
    Write, sync read and write) are here, with hooks for where the vendors differ.
    """

    WORKAROUNDS: ClassVar[tuple[str, ...]] = ()

    def __init__(self, port: str, *, protocol: str, baud: int = DEFAULT_BAUD,
                 retries: int = DEFAULT_RETRIES,
                 models: Mapping[int, str | tables.ModelSpec] | None = None,
                 latency_ms: float | None = None,
                 workarounds: Iterable[str] | None = None) -> None:
        super().__init__(port, protocol=protocol, baud=baud, retries=retries, models=models)
        if latency_ms is None:
            latency_ms = default_latency_ms(self.port)
        try:
            latency_ms = float(latency_ms)
        except (TypeError, ValueError):
            raise UsageError(f"latency_ms must be a number of milliseconds, "
                             f"not {latency_ms!r}") from None
        if not 0 <= latency_ms <= 1000:
            raise UsageError(f"latency_ms must be 0..1000 ms, not {latency_ms}")
        self.latency_ms = latency_ms
        wanted = set(self.WORKAROUNDS if workarounds is None else workarounds)
        unknown = wanted - set(self.WORKAROUNDS)
        if unknown:
            raise UsageError(f"{type(self).__name__} has no workaround "
                             f"{', '.join(sorted(unknown))}; it has: {', '.join(self.WORKAROUNDS)}")
        self.workarounds = frozenset(wanted)
        self._reset_busy = "busy-flag" in self.workarounds
        self._port_failures = _port_errors()
        self._handler = None

    # -- for subclasses -------------------------------------------------------------------

    def _make_port_handler(self, port: str):
        """A ``PortHandler`` of the SDK for ``port`` (through :mod:`servokin.buses.ports`)."""
        raise NotImplementedError

    _sdk_module = None       # the SDK's package (dynamixel_sdk, scservo_sdk)
    _sdk_port_module = None  # the SDK's port_handler module (it holds LATENCY_TIMER)

    def _before(self, handler, servo_id: int | None) -> Callable[[], None] | None:
        """Hook run right before each transaction (Feetech: byte order, stale input); may
        return a function that undoes it, run after the transaction."""
        return None

    # -- what the two SDKs' packet handlers share (same calls, same replies) -----------------

    #: the SDK's communication results in words (a :class:`_CommWords` of the subclass's SDK)
    _comm: ClassVar["_CommWords"]
    #: arguments of the SDK's ``syncReadTx`` after the id list (dynamixel-sdk: fast_option)
    _sync_read_tx_extra: ClassVar[tuple] = ()

    def _status(self, servo_id: int, error: int) -> None:
        """Decode the error byte of a status packet from ``servo_id`` (per vendor)."""
        raise NotImplementedError

    def _sdk_error_words(self, error: int) -> str:
        """What the SDK's ``getRxPacketError`` says of a status error byte (the workaround
        "error-decoding" off), without its ``[RxPacketError]`` prefix."""
        return self.packets.getRxPacketError(error).replace("[RxPacketError] ", "").strip()

    def _refuse_unsendable(self, reg: tables.Register, data: list[int], *,
                           sync: bool = False) -> None:
        """Hook: raise :class:`Refused` for a write the SDK would send mangled (Dynamixel
        Protocol 2.0: no byte stuffing). ``data`` is the encoded value, or for a sync write
        (``sync``) the id-and-bytes parameters."""

    def _group_guard_id(self, ids: list[int]) -> int | None:
        """The servo id a group transaction is run under (what :meth:`_before` is given)."""
        return None

    def _has_sync_read(self, ids: list[int]) -> bool:
        """Whether the servos ``ids`` answer one sync read (else one read per servo)."""
        return True

    def _ping(self, servo_id: int) -> tuple[int, int | None]:
        def exchange(port):
            model_number, result, error = self.packets.ping(port, servo_id)
            self._comm.check(result, servo_id)
            self._status(servo_id, error)
            return model_number

        model_number = self._guarded(servo_id, exchange)
        try:
            spec = tables.model_by_number(model_number, self.protocol)
        except KeyError:
            return model_number, None
        return model_number, self._read_with(servo_id, spec, spec.register("Firmware_Version"))

    def _read(self, servo_id: int, reg: tables.Register) -> int:
        return self._read_with(servo_id, self.spec(servo_id), reg)

    def _read_with(self, servo_id: int, spec: tables.ModelSpec, reg: tables.Register) -> int:
        def exchange(port):
            data, result, error = self.packets.readTxRx(port, servo_id, reg.address, reg.size)
            self._comm.check(result, servo_id)
            self._status(servo_id, error)
            return data

        data = self._guarded(servo_id, exchange)
        if len(data) != reg.size:
            raise TransientFault(f"short reply ({len(data)} of {reg.size} bytes)",
                                 servo_id=servo_id)
        return reg.decode(data, spec.byteorder)

    def _encode(self, servo_id: int, reg: tables.Register, value: int) -> list[int]:
        try:
            return list(reg.encode(value, self.spec(servo_id).byteorder))
        except ValueError as error:
            raise UsageError(f"servo {servo_id}: {error}") from None

    def _write(self, servo_id: int, reg: tables.Register, value: int) -> None:
        self._write_with(servo_id, reg, value, self.packets.writeTxRx)

    def _reg_write(self, servo_id: int, reg: tables.Register, value: int) -> None:
        self._write_with(servo_id, reg, value, self.packets.regWriteTxRx)

    def _write_with(self, servo_id: int, reg: tables.Register, value: int, send) -> None:
        # ``send``: the packet handler's writeTxRx or regWriteTxRx (the same arguments).
        data = self._encode(servo_id, reg, value)
        self._refuse_unsendable(reg, data)

        def exchange(port):
            result, error = send(port, servo_id, reg.address, reg.size, data)
            self._comm.check(result, servo_id)
            self._status(servo_id, error)

        self._guarded(servo_id, exchange)

    def _sync_write(self, reg: tables.Register, values: dict[int, int]) -> None:
        params: list[int] = []
        for servo_id, value in values.items():
            params.append(servo_id)
            params += self._encode(servo_id, reg, value)
        self._refuse_unsendable(reg, params, sync=True)

        def exchange(port):
            self._comm.check(self.packets.syncWriteTxOnly(port, reg.address, reg.size, params,
                                                          len(params)), None)

        self._guarded(self._group_guard_id(list(values)), exchange)

    def _sync_read(self, reg: tables.Register, ids: list[int]) -> dict[int, int]:
        if not self._has_sync_read(ids):
            return super()._sync_read(reg, ids)     # one read per servo
        if "sync-read-check" not in self.workarounds:
            return self._sync_read_trusting_the_sdk(reg, ids)
        packets = self.packets
        size = reg.size
        comm = self._comm

        def exchange(port):
            comm.check(packets.syncReadTx(port, reg.address, size, ids, len(ids),
                                          *self._sync_read_tx_extra), None)
            replies = []
            for servo_id in ids:
                data, result, error = packets.readRx(port, servo_id, size)
                comm.check(result, servo_id, "to the sync read")
                replies.append((servo_id, data, error))
            return replies

        values = {}
        for servo_id, data, error in self._guarded(self._group_guard_id(ids), exchange):
            self._status(servo_id, error)
            if len(data) != size:
                raise TransientFault(f"short reply from servo {servo_id} to the sync read "
                                     f"({len(data)} of {size} bytes)", servo_id=servo_id)
            values[servo_id] = reg.decode(data, self.spec(servo_id).byteorder)
        return values

    def _sync_read_trusting_the_sdk(self, reg: tables.Register, ids: list[int]) -> dict[int, int]:
        # The unpatched path (workaround "sync-read-check" off): GroupSyncRead as its
        # examples use it, the result printed and the data taken.
        group_sync_read = self._sdk_module.GroupSyncRead

        def exchange(port):
            group = group_sync_read(port, self.packets, reg.address, reg.size)
            for servo_id in ids:
                group.addParam(servo_id)
            group.txRxPacket()
            return {i: group.getData(i, reg.address, reg.size) for i in ids}

        raw = self._guarded(self._group_guard_id(ids), exchange)
        return {i: reg.from_raw(value) for i, value in raw.items()}

    # -- opening --------------------------------------------------------------------------

    def _open(self) -> None:
        self._check_baud(self.baud)
        failures = self._port_failures + (ValueError,)
        if self._handler is None:
            self._handler = self._make_port_handler(self.port)
        handler = self._handler
        if self._reset_busy:
            handler.is_using = False
        try:
            opened = handler.setBaudRate(self.baud)
        except ValueError as error:
            # A malformed URL (an unknown scheme, a bad sim:// option) is bad input (exit 2),
            # not an adapter to go and check.
            raise PortURLError(f"cannot open {self.port}: {error}", port=self.port,
                               hint="a port is a device path (/dev/ttyUSB0, COM3) or a pyserial "
                                    "URL (sim://..., socket://host:port, spy://...)") from None
        except failures as error:
            raise PortError(f"cannot open {self.port}: {error}", port=self.port,
                            hint=open_hint(self.port)) from None
        if not opened:
            raise UsageError(f"the SDK cannot open {self.port} at {self.baud} bps")

    def _close(self) -> None:
        handler = self._handler
        if handler is None or getattr(handler, "ser", None) is None:
            return
        try:
            handler.closePort()
        except self._port_failures:
            pass  # the port is gone already

    # -- every exchange with the SDK ---------------------------------------------------------

    def _guarded(self, servo_id: int | None, exchange: Callable[[object], object]):
        """Run ``exchange(port_handler)`` (one transaction: one or a few SDK calls) with the
        SDK's latency timer set for this bus, and the failures of the port turned into
        :class:`~servokin.errors.PortError`."""
        handler = self._handler
        if handler is None:
            raise PortError(f"{self.port} is not open", port=self.port)
        # The SDK's timer is a module global: set for this transaction, then put back, so
        # that other users of the SDK in the process (another bus, a test) keep theirs.
        module = self._sdk_port_module
        latency_before = module.LATENCY_TIMER
        module.LATENCY_TIMER = self.latency_ms
        undo = None
        try:
            undo = self._before(handler, servo_id)
            return exchange(handler)
        except self._port_failures as error:
            raise PortError(f"lost the port {self.port}: {error}", port=self.port,
                            hint="the adapter was unplugged, lost power or was taken by "
                                 "another program; plug it back in and run the command "
                                 "again") from None
        except IndexError:
            # The SDKs index into a status packet without checking its length (reference
            # §1.8): a reply shorter than the request (e.g. another transaction's) lands here.
            raise TransientFault("malformed reply (a status packet too short for the "
                                 "request)", servo_id=servo_id) from None
        finally:
            module.LATENCY_TIMER = latency_before
            if undo is not None:
                undo()
            if self._reset_busy:
                handler.is_using = False


def open_bus(port: str, protocol: str, *, baud: int = DEFAULT_BAUD,
             retries: int = DEFAULT_RETRIES,
             models: Mapping[int, str | tables.ModelSpec] | None = None, **options) -> Bus:
    """A bus of the right class for ``port`` and ``protocol``, opened.

    ``mock://`` gives the in-memory :class:`~servokin.buses.mock.MockBus`; anything else goes
    through the vendor SDK (``dxl1``/``dxl2``: Dynamixel, ``feetech``: Feetech). The vendor
    modules are imported here, not at import time, so ``import servokin`` stays light.
    """
    if protocol not in tables.PROTOCOLS:
        raise UsageError(f"unknown protocol {protocol!r}; use one of {', '.join(tables.PROTOCOLS)}")
    if str(port).startswith("mock://"):
        from .mock import MockBus as cls
    elif protocol in ("dxl1", "dxl2"):
        from .dynamixel import DynamixelBus as cls
    else:
        from .feetech import FeetechBus as cls
    bus = cls(port, protocol=protocol, baud=baud, retries=retries, models=models, **options)
    return bus.open()


class _CommWords:
    """An SDK's communication result codes, in words (both SDKs: 0 is success)."""

    def __init__(self, sdk) -> None:
        self.transient = {
            sdk.COMM_RX_TIMEOUT: "no reply (there is no status packet)",
            sdk.COMM_RX_CORRUPT: "corrupt reply (bad checksum, or cut short)",
            sdk.COMM_RX_FAIL: "no complete status packet",
            sdk.COMM_RX_WAITING: "no complete status packet",
            sdk.COMM_TX_FAIL: "the adapter did not take the whole instruction packet",
            sdk.COMM_PORT_BUSY: "the port is in use (the SDK's busy flag is set)",
        }
        self.too_long = sdk.COMM_TX_ERROR
        self.not_available = sdk.COMM_NOT_AVAILABLE

    def check(self, result: int, servo_id: int | None, what: str = "") -> None:
        """Raise what an unsuccessful ``result`` means; return for success."""
        if result == 0:
            return
        words = self.transient.get(result)
        if words is not None:
            if servo_id is not None and what:
                words = f"{words} from servo {servo_id} {what}"
            raise TransientFault(words, servo_id=servo_id)
        if result == self.too_long:
            raise UsageError("the instruction packet is too long for the SDK: address fewer "
                             "servos at once")
        if result == self.not_available:
            raise BusError("the SDK does not offer this instruction for this protocol")
        raise TransientFault(f"unknown SDK result {result}", servo_id=servo_id)
