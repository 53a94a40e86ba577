"""The common ground of the two drivers over the vendor SDKs (``dynamixel_sdk``,
``scservo_sdk``), whose port handlers are the same code: opening through
:mod:`servokin.buses.ports`, the SDK's ``LATENCY_TIMER``, the guard around every SDK call (a
vanished port becomes a :class:`~servokin.errors.PortError`, the SDK's sticky busy flag is
reset), and the SDK defects worked around (:data:`WORKAROUNDS`). It imports no SDK.
"""

from __future__ import annotations

from typing import Any, Callable, ClassVar, Iterable, Mapping, cast

from .. import servos
from ..errors import BusError, PortError, PortURLError, UsageError
from ..portspec import scheme_of
from . import ports
from .interface import DEFAULT_BAUD, DEFAULT_RETRIES, Bus, PreparedWrite, TransientFault
from .lateness import DEFAULT_LATE_REPLY_MS, MAX_LATE_REPLY_MS, LateReplies
from .replies import ReplyChecks
from .timing import SDK_LATENCY_MS, default_latency_ms

#: The vendor SDKs' defects that :class:`SdkBus` subclasses work around. Each can be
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
    "quiet-line": "after a transaction that failed, wait until the line has been quiet for as "
                  "long as a late reply can take and discard what came (the SDKs send the "
                  "next request at once and take the late reply as its answer)",
    "reply-check": "check every status packet against its request: servo id, parameter "
                   "length, a value the register can hold (the SDKs check only the id, and "
                   "slice the bytes they want out of any status packet)",
}


def port_errors() -> tuple[type[BaseException], ...]:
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



#: How much longer than the adapter's latency and the reply's own bytes a late reply may take
#: to land (the servo's return delay, the host's scheduler), in ms; the margin is at least
#: one more latency, as the SDKs' own timeout allows two.
QUIET_MARGIN_MS = 5.0
#: The longest reply the drivers ask for (a sync read of a few servos' positions), in bytes:
#: how long the line must stay quiet after a failure covers this much at the baud rate.
LONGEST_REPLY_BYTES = 64
#: A line that never goes quiet (noise, an echoing adapter) is given up on after this many
#: quiet windows; the reply checks then stop whatever is left from being taken as an answer.
QUIET_GIVE_UP_WINDOWS = 10
#: URL schemes of ports with nothing to plug in: a failure to open them is the URL's
URL_ONLY_SCHEMES = ("sim", "socket", "rfc2217", "loop")


def open_hint(port: str) -> str:
    if scheme_of(port) in URL_ONLY_SCHEMES:
        return "check the URL"
    return ("check that the adapter is plugged in and the path is right (ls /dev/ttyUSB* "
            "/dev/ttyACM* on Linux; COM ports in the Device Manager on Windows), that you may "
            "use it (Linux: the dialout group), and that no other program (brltty grabs CH340 "
            "adapters) has it open")


class Framer:
    """Stands in for an SDK's port handler while its packet handler frames a packet: keeps
    the bytes instead of sending them (and the reply length the SDK would time out for),
    so that a packet framed by the SDK can go out later, at once (:meth:`SdkBus._send_frame`).
    Only the calls the packet handlers make when they send are here."""

    def __init__(self) -> None:
        self.is_using = False
        self.packet = b""
        self.timeout_length: int | None = None

    def clearPort(self) -> None:  # noqa: N802 - the SDKs' name
        pass

    def writePort(self, packet) -> int:  # noqa: N802
        self.packet = bytes(packet)
        return len(self.packet)

    def setPacketTimeout(self, packet_length: int) -> None:  # noqa: N802
        self.timeout_length = packet_length


class SdkBus(Bus, ReplyChecks):
    """A bus over a vendor SDK (``dynamixel_sdk``, ``scservo_sdk``): the parts both drivers
    share. Their ``PortHandler`` is the same code in both SDKs.

    ``latency_ms`` is what the SDK's module-global ``LATENCY_TIMER`` is set to before every
    transaction of this bus (it is read at call time; the SDK waits 2 x it + 2 ms + the bytes'
    time for a reply; default :func:`default_latency_ms`). ``quiet_margin_ms`` is the margin
    of the quiet-line wait after a failure (:meth:`quiet_window_ms`; at least the latency).
    ``late_reply_ms`` is the port's worst lateness: how much later than its timeout a reply
    may still come (default: what the open port states, else
    :data:`~servokin.buses.lateness.DEFAULT_LATE_REPLY_MS`; it grows to what is seen: see
    :mod:`servokin.buses.lateness`). ``workarounds`` are the names of :data:`WORKAROUNDS` to
    apply (default: all that concern the subclass's SDK).

    Subclasses set ``WORKAROUNDS`` and ``supported_bauds``, provide ``_make_port_handler``,
    ``_sdk_module``, ``_sdk_port_module``, ``_comm``, ``packets`` (the SDK's packet handler) and
    ``_status`` (the vendor's status byte); every exchange with the SDK goes through
    :meth:`_guarded`. The primitives the two packet handlers share (ping, read, write, Reg
    Write, sync read and write) are here, with hooks for where the vendors differ.
    """

    WORKAROUNDS: ClassVar[tuple[str, ...]] = ()

    def __init__(self, port: str, *, protocol: str, baud: int = DEFAULT_BAUD,
                 retries: int = DEFAULT_RETRIES,
                 models: Mapping[int, str | servos.ModelSpec] | None = None,
                 latency_ms: float | None = None,
                 workarounds: Iterable[str] | None = None,
                 quiet_margin_ms: float = QUIET_MARGIN_MS,
                 late_reply_ms: float | None = None) -> None:
        super().__init__(port, protocol=protocol, baud=baud, retries=retries, models=models)
        if not (isinstance(quiet_margin_ms, (int, float)) and 0 <= quiet_margin_ms <= 1000):
            raise UsageError(f"quiet_margin_ms must be 0..1000 ms, not {quiet_margin_ms!r}")
        self.quiet_margin_ms = float(quiet_margin_ms)
        if late_reply_ms is not None and not (isinstance(late_reply_ms, (int, float))
                                              and 0 <= late_reply_ms <= MAX_LATE_REPLY_MS):
            raise UsageError(f"late_reply_ms must be 0..{MAX_LATE_REPLY_MS:g} ms, "
                             f"not {late_reply_ms!r}")
        self._late_given = late_reply_ms
        #: the port's late replies: its worst lateness, the servos heard, the wait after a
        #: failure (see :mod:`servokin.buses.lateness`)
        self.late_replies = LateReplies(DEFAULT_LATE_REPLY_MS if late_reply_ms is None
                                        else late_reply_ms)
        if latency_ms is not None:
            try:
                latency_ms = float(latency_ms)
            except (TypeError, ValueError):
                raise UsageError(f"latency_ms must be a number of milliseconds, "
                                 f"not {latency_ms!r}") from None
            if not 0 <= latency_ms <= 1000:
                raise UsageError(f"latency_ms must be 0..1000 ms, not {latency_ms}")
        # None: decided when the port is open (the port may know its adapter's latency).
        self._latency_given = latency_ms
        self.latency_ms = latency_ms if latency_ms is not None else float(SDK_LATENCY_MS)
        wanted = set(self.WORKAROUNDS if workarounds is None else workarounds)
        unknown = wanted - set(self.WORKAROUNDS)
        if unknown:
            raise UsageError(f"{type(self).__name__} has no workaround "
                             f"{', '.join(sorted(unknown))}; it has: {', '.join(self.WORKAROUNDS)}")
        self.workarounds = frozenset(wanted)
        self._reset_busy = "busy-flag" in self.workarounds
        self._quiet_line = "quiet-line" in self.workarounds
        self._reply_checks = "reply-check" in self.workarounds
        self._port_failures = port_errors()
        self._handler: Any = None      # the SDK's port handler, made when opened
        self._read_frames: dict[tuple, tuple[bytes, int | None]] = {}

    # -- for subclasses -------------------------------------------------------------------

    def _make_port_handler(self, port: str):
        """A ``PortHandler`` of the SDK for ``port`` (through :mod:`servokin.buses.ports`)."""
        raise NotImplementedError

    _sdk_module: Any = None       # the SDK's package (dynamixel_sdk, scservo_sdk)
    _sdk_port_module: Any = None  # the SDK's port_handler module (it holds LATENCY_TIMER)
    #: the SDK's packet handler (the subclass makes it)
    packets: Any

    def _before(self, handler, servo_id: int | None) -> Callable[[], None] | None:
        """Hook run right before each transaction (Feetech: byte order, stale input); may
        return a function that undoes it, run after the transaction."""
        return None

    # -- what the two SDKs' packet handlers share (same calls, same replies) -----------------

    #: the SDK's communication results in words (a :class:`CommWords` of the subclass's SDK)
    _comm: ClassVar["CommWords"]
    #: parameter bytes of the last status packet of the SDK's ping (Protocol 2.0: model
    #: number and firmware; Protocol 1.0 and Feetech: the read of the model number after it)
    _ping_reply_params: int = 2     # per bus: one driver class may speak two protocols
    #: arguments of the SDK's ``syncReadTx`` after the id list (dynamixel-sdk: fast_option)
    _sync_read_tx_extra: ClassVar[tuple] = ()

    def _status(self, servo_id: int, error: int) -> None:
        """Decode the error byte of a status packet from ``servo_id`` (per vendor)."""
        raise NotImplementedError

    def _sdk_error_words(self, error: int) -> str:
        """What the SDK's ``getRxPacketError`` says of a status error byte (the workaround
        "error-decoding" off), without its ``[RxPacketError]`` prefix."""
        return self.packets.getRxPacketError(error).replace("[RxPacketError] ", "").strip()

    def _refuse_unsendable(self, reg: servos.Register, data: list[int], *,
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
            self._check_reply(servo_id, self._ping_reply_params)
            self._status(servo_id, error)
            return model_number

        model_number = self._guarded(servo_id, exchange)
        try:
            spec = servos.model_by_number(model_number, self.protocol)
        except KeyError:
            return model_number, None
        try:
            firmware = self._read_with(servo_id, spec, spec.register("Firmware_Version"))
        except TransientFault as fault:
            # It answered the ping: it is there. A servo whose Status_Return_Level is 0
            # answers pings only; calling it absent would send the user to its cable.
            self._absorbed(fault)
            self._line_unsettled = True
            return model_number, None
        return model_number, firmware

    def _read(self, servo_id: int, reg: servos.Register) -> int:
        return self._read_with(servo_id, self.spec(servo_id), reg)

    def _read_with(self, servo_id: int, spec: servos.ModelSpec, reg: servos.Register) -> int:
        def exchange(port):
            if not self._reply_checks:
                data, result, error = self.packets.readTxRx(port, servo_id, reg.address,
                                                            reg.size)
                self._comm.check(result, servo_id)
                self._status(servo_id, error)
                return data
            self._comm.check(self.packets.readTx(port, servo_id, reg.address, reg.size),
                             servo_id)
            data, error = self._receive(port, servo_id, reg.size)
            self._status(servo_id, error)
            return data

        data = self._guarded(servo_id, exchange)
        if len(data) != reg.size:
            raise TransientFault(f"short reply ({len(data)} of {reg.size} bytes)",
                                 servo_id=servo_id)
        return self._check_plausible(servo_id, reg,
                                     self._decode(servo_id, reg, data, spec.byteorder))

    def _encode(self, servo_id: int, reg: servos.Register, value: int) -> list[int]:
        try:
            return list(reg.encode(value, self.spec(servo_id).byteorder))
        except ValueError as error:
            raise UsageError(f"servo {servo_id}: {error}") from None

    def _write(self, servo_id: int, reg: servos.Register, value: int) -> None:
        self._write_with(servo_id, reg, value, self.packets.writeTxRx)

    def _reg_write(self, servo_id: int, reg: servos.Register, value: int) -> None:
        self._write_with(servo_id, reg, value, self.packets.regWriteTxRx)

    def _write_with(self, servo_id: int, reg: servos.Register, value: int, send) -> None:
        # ``send``: the packet handler's writeTxRx or regWriteTxRx (the same arguments).
        data = self._encode(servo_id, reg, value)
        self._refuse_unsendable(reg, data)

        def exchange(port):
            result, error = send(port, servo_id, reg.address, reg.size, data)
            self._comm.check(result, servo_id)
            self._check_reply(servo_id, 0)
            self._status(servo_id, error)

        self._guarded(servo_id, exchange)

    def _sync_write(self, reg: servos.Register, values: dict[int, int]) -> None:
        self._send_sync_write(PreparedWrite(reg, values, self._frame_sync_write(reg, values)))

    def _frame_sync_write(self, reg: servos.Register, values: dict[int, int]) -> bytes:
        params: list[int] = []
        for servo_id, value in values.items():
            params.append(servo_id)
            params += self._encode(servo_id, reg, value)
        self._refuse_unsendable(reg, params, sync=True)
        framer = Framer()
        self._comm.check(self.packets.syncWriteTxOnly(framer, reg.address, reg.size, params,
                                                      len(params)), None)
        return framer.packet

    def _send_sync_write(self, prepared: PreparedWrite) -> None:
        frame = cast(bytes, prepared.frame)
        self._guarded(self._group_guard_id(list(prepared.values)),
                      lambda port: self._comm.check(self._send_frame(port, frame), None))

    def _read_frame(self, reg: servos.Register, ids: list[int],
                    extra: tuple) -> tuple[bytes, int | None]:
        """The request of a sync read as the SDK frames it, and the length its reply timeout
        is counted for: the same for every cycle of a loop, so framed once."""
        key = (reg.address, reg.size, tuple(ids), extra)
        frame = self._read_frames.get(key)
        if frame is None:
            framer = Framer()
            self._comm.check(self.packets.syncReadTx(framer, reg.address, reg.size, ids,
                                                     len(ids), *extra), None)
            if len(self._read_frames) >= 64:
                self._read_frames.clear()
            frame = self._read_frames[key] = (framer.packet, framer.timeout_length)
        return frame

    def _send_frame(self, port, frame: bytes, timeout_length: int | None = None) -> int:
        """Send a packet the SDK framed (:class:`Framer`) as its ``txPacket`` would: refused
        while the SDK's busy flag is set, the SDK's ``clearPort`` first; with
        ``timeout_length`` a reply is due (the SDK's timeout for that many bytes starts now,
        the busy flag stays until it is received), else the port is free again."""
        sdk = self._sdk_module
        if port.is_using:
            return sdk.COMM_PORT_BUSY
        port.is_using = True
        port.clearPort()
        if port.writePort(frame) != len(frame):
            port.is_using = False
            return sdk.COMM_TX_FAIL
        if timeout_length is None:
            port.is_using = False
        else:
            port.setPacketTimeout(timeout_length)
        return sdk.COMM_SUCCESS

    def _sync_read(self, reg: servos.Register, ids: list[int]) -> dict[int, int]:
        if not self._has_sync_read(ids):
            return super()._sync_read(reg, ids)     # one read per servo
        if "sync-read-check" not in self.workarounds:
            return self._sync_read_trusting_the_sdk(reg, ids)
        send, receive = self._sync_read_halves(reg, ids)

        def exchange(port):
            send(port)
            return receive(port)

        return self._sync_read_values(reg, self._guarded(self._group_guard_id(ids), exchange))

    def _start_sync_read(self, reg: servos.Register, ids: list[int]):
        if not self._has_sync_read(ids) or "sync-read-check" not in self.workarounds:
            return None
        send, receive = self._sync_read_halves(reg, ids)
        guard_id = self._group_guard_id(ids)
        self._guarded(guard_id, send, reply_due=True)
        return lambda: self._sync_read_values(
            reg, self._guarded(guard_id, receive, prepare=False))

    def _sync_read_halves(self, reg: servos.Register, ids: list[int]):
        """(send, receive) of a checked sync read, each a function of the port handler:
        the request, and one status packet per servo as (id, data, error byte)."""
        size = reg.size
        comm = self._comm
        extra = self._sync_read_tx_extra

        frame, timeout_length = self._read_frame(reg, ids, extra)

        def send(port):
            comm.check(self._send_frame(port, frame, timeout_length), None)

        def receive(port):
            replies = []
            for servo_id in ids:
                data, error = self._receive(port, servo_id, size, " to the sync read")
                replies.append((servo_id, data, error))
            return replies

        return send, receive

    def _sync_read_values(self, reg: servos.Register, replies) -> dict[int, int]:
        size = reg.size
        values = {}
        for servo_id, data, error in replies:
            self._status(servo_id, error)
            if len(data) != size:
                raise TransientFault(f"short reply from servo {servo_id} to the sync read "
                                     f"({len(data)} of {size} bytes)", servo_id=servo_id)
            values[servo_id] = self._check_plausible(
                servo_id, reg,
                self._decode(servo_id, reg, data, self.spec(servo_id).byteorder,
                             " in the sync read"), " in the sync read")
        return values

    def _sync_read_trusting_the_sdk(self, reg: servos.Register, ids: list[int]) -> dict[int, int]:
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
        return {i: self._value(i, reg, value, " in the sync read") for i, value in raw.items()}

    # -- the line after a failure ------------------------------------------------------------

    def quiet_window_ms(self) -> float:
        """How long the line must stay quiet before no reply can still be on its way (ms):
        the adapter's latency, the longest reply at the baud rate, a margin."""
        margin_ms = max(self.quiet_margin_ms, self.latency_ms)
        return self.latency_ms + LONGEST_REPLY_BYTES * 10_000.0 / self.baud + margin_ms

    def _note_failure(self, servo_id: int | None) -> None:
        handler = self._handler
        self.late_replies.failed(servo_id, getattr(handler, "request_started_s", None),
                                 getattr(handler, "request_timeout_s", None))

    def _settle_line(self) -> None:
        """Wait until the reply of the transaction that failed can no longer come (its whole
        packet timeout and the port's worst lateness, :mod:`servokin.buses.lateness`) and
        the line has been quiet for :meth:`quiet_window_ms`, discarding what arrives
        meanwhile; a reply that arrives tells how late replies come on this port."""
        super()._settle_line()
        ser = getattr(self._handler, "ser", None)
        if ser is None or not self._quiet_line:
            self.late_replies.settled()
            return
        try:
            discarded = self.late_replies.wait_out(ser, self.quiet_window_ms() / 1000.0,
                                                   QUIET_GIVE_UP_WINDOWS)
        except self._port_failures as error:
            raise self._lost(error) from None
        if discarded:
            self.stats["discarded_bytes"] = self.stats.get("discarded_bytes", 0) + discarded

    def _lost(self, error: BaseException) -> PortError:
        return PortError(f"lost the port {self.port}: {error}", port=self.port,
                         hint="the adapter was unplugged, lost power or was taken by "
                              "another program; plug it back in and run the command again")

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
        if self._latency_given is None:
            self.latency_ms = default_latency_ms(self.port, getattr(handler, "ser", None))
        if self._late_given is None:
            stated = getattr(getattr(handler, "ser", None), "late_reply_ms", None)
            if stated is not None:
                self.late_replies.worst_ms = max(0.0, min(float(stated), MAX_LATE_REPLY_MS))
        if self.usb_serial_number is None:
            self.usb_serial_number = ports.usb_serial_number(self.port)

    def _forget_port(self) -> None:
        self._handler = None

    def _close(self) -> None:
        handler = self._handler
        if handler is None or getattr(handler, "ser", None) is None:
            return
        try:
            handler.closePort()
        except self._port_failures:
            pass  # the port is gone already

    # -- every exchange with the SDK ---------------------------------------------------------

    def _guarded(self, servo_id: int | None, exchange: Callable[[object], object], *,
                 prepare: bool = True, reply_due: bool = False):
        """Run ``exchange(port_handler)`` (one transaction: one or a few SDK calls) with the
        SDK's latency timer set for this bus, and the failures of the port turned into
        :class:`~servokin.errors.PortError`. For a split read, the request is run with
        ``reply_due`` (its reply is not a stray byte) and the collect without ``prepare``
        (no :meth:`_before` hook: it would discard the reply)."""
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
            if prepare:
                undo = self._before(handler, servo_id)
            result = exchange(handler)
            if self._quiet_line and not reply_due and handler.ser.in_waiting:
                # bytes beyond the reply (a duplicate, another's late reply): the next
                # request waits for the line to go quiet instead of reading them; and with
                # a reply checked against its request, the one taken may be the stray one
                # (of the same shape): no answer is taken from a line that carried two
                self._line_unsettled = True
                if self._reply_checks and servo_id is not None:
                    self.stats["stray"] = self.stats.get("stray", 0) + 1
                    raise TransientFault("two replies came for one request: one of them is "
                                         "a late reply to an earlier one", servo_id=servo_id)
            return result
        except self._port_failures as error:
            raise self._lost(error) from None
        except IndexError:
            # The SDKs index into a status packet without checking its length (the packet
            # handlers' read2ByteTxRx and read4ByteTxRx): a reply shorter than the request
            # (e.g. another transaction's) lands here.
            raise TransientFault("malformed reply (a status packet too short for the "
                                 "request)", servo_id=servo_id) from None
        finally:
            module.LATENCY_TIMER = latency_before
            if undo is not None:
                undo()
            if self._reset_busy:
                handler.is_using = False


class CommWords:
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
