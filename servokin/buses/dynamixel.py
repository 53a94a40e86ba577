"""DYNAMIXEL servos over ``dynamixel-sdk`` (4.x): Protocol 2.0 (X series) and 1.0 (AX).

    bus = DynamixelBus("/dev/ttyUSB0", protocol="dxl2").open()    # or sim://..., socket://...
    bus.read(1, "Present_Position"); bus.write_goals({1: 2048, 2: 1024})

The port is opened through :mod:`servokin.buses.ports`, so a device path and any pyserial URL
work the same way. Register values are encoded and decoded here, from the typed tables
(:mod:`servokin.servos`); the SDK frames packets and checks CRCs/checksums.

What this driver does around the SDK (dynamixel-sdk 4.x's ``port_handler.py`` and
``packet_handler``, checked against the ROBOTIS e-Manual, DYNAMIXEL Protocol 2.0 and 1.0):

* Timeouts: before every transaction the SDK's module-global ``LATENCY_TIMER`` is set to this
  bus's ``latency_ms`` (see :func:`~servokin.buses.timing.default_latency_ms`: the adapter's
  kernel latency timer for a USB adapter; 0.5 ms for ``sim://``, or its ``latency-ms``; else
  the SDK's 16 ms). The SDK waits 2 x that + 2 ms + the bytes' time for a reply, so a missing
  servo costs ~34 ms at 16.
* Status error byte (Protocol 2.0): bit 7 is the alert bit (a hardware error is latched:
  recorded, see :meth:`Bus.reported_faults`; :meth:`Bus.hardware_error` reads which), bits 0-6
  an error *number* (result fail, instruction, CRC, data range, data length, data limit,
  access). Decoded here in full: ``getRxPacketError`` reports "hardware error" alone when the
  alert bit is set and hides the number (0x87: an EEPROM write with torque on, on a servo in
  alert). A CRC error (the servo got a garbled instruction) is retried; the others are refusals.
* Error flags (Protocol 1.0): voltage, overheating and overload are hardware conditions
  (recorded; the instruction was carried out); angle limit, range and instruction errors are
  refusals; a checksum error is retried. All flags are decoded (the SDK names only the first).
* Sync read (Protocol 2.0): driven with the packet handler's ``syncReadTx``/``readRx`` so that
  every servo's status is checked (its error byte too, which ``GroupSyncRead`` throws away);
  unless every listed servo answered with all its bytes, it raises. ``GroupSyncRead``
  returns 0 (a valid position) for a servo that did not answer and keeps the previous cycle's
  data for the servos after it. Protocol 1.0 has no sync read (and the SDK's P1
  ``GroupBulkRead`` raises ``TypeError``): it reads each servo in turn.
* Fast Sync Read (Protocol 2.0, instruction 0x8A): when every listed servo is an X-series model
  whose firmware has it (45 and later; ROBOTIS e-Manual, DYNAMIXEL Protocol 2.0, Fast Sync
  Read), several servos are read with one combined status packet instead of one status each
  (4 bytes of each reply's header and CRC are saved per servo, and the servos answer back to
  back). Each servo's error byte and id in the packet are checked. If the packet does not come
  whole (a servo missing), the plain Sync Read is sent, which says which servo did not answer.
  ``fast_sync_read = False`` on a bus turns it off.
* Unicast Action (Protocol 2.0): the SDK sends it and never reads the servo's status, which
  then arrives after the next transaction's input flush and is taken as that transaction's
  answer. This driver reads that status itself; ``action()`` with no id is a broadcast that
  nobody answers.
* The SDK's ``is_using`` flag is reset after every transaction (an exception inside one, e.g.
  Ctrl-C during its busy wait, leaves it set and every later call fails with "port is in use").
* The SDK does not byte-stuff instruction packets (ROBOTIS e-Manual, DYNAMIXEL Protocol 2.0,
  Byte Stuffing): a Protocol 2.0 write whose bytes contain ``FF FF FD`` is refused before it
  is sent instead of reaching the servo mangled.
* Scan (Protocol 2.0): one broadcast ping (which always waits ~0.8 s at 1 Mbps) when that is
  faster than pinging each id in turn.

Each workaround can be switched off (``workarounds=...``, names in
:data:`~servokin.buses.sdk.WORKAROUNDS`) for the tests that show the defect it prevents.
"""

from __future__ import annotations

import dynamixel_sdk as sdk
from dynamixel_sdk import port_handler as sdk_port

from ..errors import UsageError
from . import ports
from .. import servos
from .interface import DEFAULT_BAUD, DEFAULT_RETRIES, Refused, TransientFault
from .status import P2_ALERT_WORDS, ServoInfo
from .replies import P1_REPLY, P2_REPLY, recording_packet_handler
from .sdk import QUIET_MARGIN_MS, SdkBus, CommWords

BROADCAST_ID = 0xFE
_INST_ACTION = 0x05
_P1_HEADER_SIZE = 6          # FF FF ID LEN INST/ERR ... CHK

# Protocol 2.0 status error numbers (bits 0-6), in words.
P2_ALERT = 0x80
P2_CRC_ERROR = 0x03
P2_ERRORS = {
    0x01: "result fail (the servo could not carry out the instruction)",
    0x02: "instruction error (an unknown instruction, or Action without a Reg Write)",
    0x03: "CRC error (the servo received a garbled instruction)",
    0x04: "data range error (the value is outside the item's range)",
    0x05: "data length error (fewer bytes than the item is wide)",
    0x06: "data limit error (the value is beyond a limit, e.g. a goal outside the position "
          "limits)",
    0x07: "access error (a read-only or undefined address, or an EEPROM item written while "
          "torque is on)",
}

# Protocol 1.0 error flags: which are hardware conditions, which mean "not done".
P1_HARDWARE = 0x01 | 0x04 | 0x20      # input voltage, overheating, overload
P1_CHECKSUM = 0x10

# Fast Sync Read: X-series servos from firmware 45 (ROBOTIS e-Manual, DYNAMIXEL Protocol 2.0,
# "Fast Sync Read"); models not listed here get the plain Sync Read.
FAST_SYNC_READ_MODELS = ("XL430-W250", "XL330-M288", "XL330-M077", "XM430-W350",
                         "XM430-W210", "XC430-W150", "XC430-W240", "XM540-W270")
FAST_SYNC_READ_FIRMWARE = 45

# dynamixel-sdk 4.1 PortHandler.getCFlagBaud
DXL_SDK_BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600,
                 1000000, 1152000, 2000000, 2500000, 3000000, 3500000, 4000000)

_COMM = CommWords(sdk)


class DynamixelBus(SdkBus):
    """DYNAMIXEL servos through ``dynamixel_sdk``; ``protocol`` is ``"dxl2"`` or ``"dxl1"``.

    Options beyond :class:`~servokin.buses.interface.Bus`: ``latency_ms`` and ``workarounds``
    (see :class:`~servokin.buses.sdk.SdkBus`).
    """

    protocols = ("dxl1", "dxl2")
    supported_bauds = DXL_SDK_BAUDS
    WORKAROUNDS = ("busy-flag", "sync-read-check", "error-decoding", "action-status",
                   "quiet-line", "reply-check")
    _sdk_module = sdk
    _sdk_port_module = sdk_port
    _comm = _COMM
    _sync_read_tx_extra = (False,)      # fast_option: the plain Sync Read
    #: read several servos with Fast Sync Read where their models have it
    fast_sync_read = True

    def __init__(self, port: str, *, protocol: str, baud: int = DEFAULT_BAUD,
                 retries: int = DEFAULT_RETRIES, models=None, latency_ms: float | None = None,
                 workarounds=None, quiet_margin_ms: float = QUIET_MARGIN_MS,
                 late_reply_ms: float | None = None) -> None:
        super().__init__(port, protocol=protocol, baud=baud, retries=retries, models=models,
                         latency_ms=latency_ms, workarounds=workarounds,
                         quiet_margin_ms=quiet_margin_ms, late_reply_ms=late_reply_ms)
        self._p2 = protocol == "dxl2"
        # The SDK's own packet handler, keeping the last status packet for the reply checks.
        handler = sdk.Protocol2PacketHandler if self._p2 else sdk.Protocol1PacketHandler
        self.packets = recording_packet_handler(handler)()
        self._reply_layout = P2_REPLY if self._p2 else P1_REPLY
        self._ping_reply_params = 3 if self._p2 else 2
        self._decode_all = "error-decoding" in self.workarounds
        self._p1_flags: dict[int, int] = {}

    def _make_port_handler(self, port: str):
        return ports.dynamixel_port_handler(port)

    # -- status error byte --------------------------------------------------------------------

    def _status(self, servo_id: int, error: int) -> None:
        """Decode the error byte of a status packet from ``servo_id``: record hardware faults,
        raise :class:`Refused` / :class:`TransientFault` for an instruction not carried out."""
        if not error:
            if self._reported or self._p1_flags:
                self._note_faults(servo_id, ())
                self._p1_flags.pop(servo_id, None)
            return
        if not self._decode_all:
            self._status_as_the_sdk_says(servo_id, error)
            return
        if self._p2:
            self._note_faults(servo_id, (P2_ALERT_WORDS,) if error & P2_ALERT else ())
            number = error & 0x7F
            if not number:
                return
            words = P2_ERRORS.get(number, f"unknown error number {number}")
            if error & P2_ALERT:
                words += "; the alert bit is set too: a hardware error is latched"
            if number == P2_CRC_ERROR:
                raise TransientFault(words, servo_id=servo_id)
            raise Refused(words)
        spec = self.spec(servo_id)
        hardware = error & P1_HARDWARE
        self._p1_flags[servo_id] = hardware
        self._note_faults(servo_id, spec.fault_words(hardware))
        if error & P1_CHECKSUM:
            raise TransientFault("the servo received a garbled instruction (checksum error)",
                                 servo_id=servo_id)
        other = error & ~P1_HARDWARE & 0x7F
        if other:
            words = ", ".join(spec.fault_words(other))
            if hardware:
                words += "; and it reports " + ", ".join(spec.fault_words(hardware))
            raise Refused(words)

    def _status_as_the_sdk_says(self, servo_id: int, error: int) -> None:
        # The unpatched path (workaround "error-decoding" off): only what getRxPacketError
        # says, which is the first flag on Protocol 1.0 and "hardware error" alone on 2.0
        # whenever the alert bit is set.
        words = self._sdk_error_words(error)
        if self._p2:
            self._note_faults(servo_id, (words,) if error & P2_ALERT else ())
            if error & 0x7F:
                raise Refused(words)
            return
        first = error & -error
        hardware = first & P1_HARDWARE
        self._p1_flags[servo_id] = hardware
        self._note_faults(servo_id, (words,) if hardware else ())
        if not hardware:
            raise Refused(words)

    # -- primitives -----------------------------------------------------------------------------

    def _check_stuffing(self, body: list[int]) -> None:
        if self._p2 and b"\xff\xff\xfd" in bytes(body):
            raise Refused("the packet would need byte stuffing (it holds FF FF FD), which "
                          "dynamixel-sdk does not do for instruction packets; send another "
                          "value")

    def _refuse_unsendable(self, reg: servos.Register, data: list[int], *,
                           sync: bool = False) -> None:
        # The instruction's parameters as they go on the wire: address (and for a sync
        # write the data length), then the data.
        head = [reg.address & 0xFF, reg.address >> 8]
        if sync:
            head += [reg.size, 0]
        self._check_stuffing([*head, *data])

    def _has_sync_read(self, ids: list[int]) -> bool:
        return self._p2     # Protocol 1.0: one read per servo

    def _has_fast_sync_read(self, ids: list[int]) -> bool:
        if not (self._p2 and self.fast_sync_read and len(ids) > 1
                and "sync-read-check" in self.workarounds):
            return False
        specs = [self.spec(i) for i in ids]
        return all(spec.name in FAST_SYNC_READ_MODELS
                   and spec.firmware >= FAST_SYNC_READ_FIRMWARE for spec in specs)

    def _sync_read(self, reg: servos.Register, ids: list[int]) -> dict[int, int]:
        if self._has_fast_sync_read(ids):
            try:
                return self._fast_sync_read(reg, ids)
            except TransientFault as fault:
                self._absorbed(fault)   # the plain Sync Read tells which servo does not answer
        return super()._sync_read(reg, ids)

    def _start_sync_read(self, reg: servos.Register, ids: list[int]):
        if not self._has_fast_sync_read(ids):
            return super()._start_sync_read(reg, ids)
        plain = super()._sync_read
        send, receive = self._fast_sync_read_halves(reg, ids)
        guard_id = self._group_guard_id(ids)
        try:
            self._guarded(guard_id, send, reply_due=True)
        except TransientFault as fault:
            def instead(lost: TransientFault = fault):  # as _sync_read: the plain Sync Read
                self._absorbed(lost)
                return plain(reg, ids)
            return instead

        def collect():
            try:
                return self._fast_sync_read_values(
                    reg, ids, self._guarded(guard_id, receive, prepare=False))
            except TransientFault as fault:
                self._absorbed(fault)
                return plain(reg, ids)
        return collect

    def _fast_sync_read(self, reg: servos.Register, ids: list[int]) -> dict[int, int]:
        """One Fast Sync Read: per servo [error, id, data, CRC] in one status packet."""
        send, receive = self._fast_sync_read_halves(reg, ids)

        def exchange(port):
            send(port)
            return receive(port)

        return self._fast_sync_read_values(reg, ids,
                                           self._guarded(self._group_guard_id(ids), exchange))

    def _fast_sync_read_halves(self, reg: servos.Register, ids: list[int]):
        """(send, receive) of a Fast Sync Read, each a function of the port handler; receive
        returns the combined packet's parameters."""
        size = reg.size
        length = (size + 4) * len(ids)
        packets = self.packets

        frame, timeout_length = self._read_frame(reg, ids, (True,))

        def send(port):
            _COMM.check(self._send_frame(port, frame, timeout_length), None)

        def receive(port):
            data, result, _ = packets.fastSyncReadRx(port, BROADCAST_ID, length)
            _COMM.check(result, None)
            return bytes(data)

        return send, receive

    def _fast_sync_read_values(self, reg: servos.Register, ids: list[int],
                               raw: bytes) -> dict[int, int]:
        size = reg.size
        block = size + 4
        values = {}
        for k, servo_id in enumerate(ids):
            part = raw[k * block:(k + 1) * block]
            if len(part) < size + 2 or part[1] != servo_id:
                raise TransientFault(f"the fast sync read's reply holds no data of servo "
                                     f"{servo_id} at its place", servo_id=servo_id)
            self._status(servo_id, part[0])
            values[servo_id] = self._decode(servo_id, reg, part[2:2 + size],
                                            self.spec(servo_id).byteorder,
                                            " in the fast sync read")
        return values

    def _action(self, servo_id: int | None) -> None:
        target = BROADCAST_ID if servo_id is None else servo_id

        def exchange(port):
            if not self._p2 and servo_id is not None:
                # P1 action() waits for the status but drops its error byte: keep it.
                packet = [0, 0, target, 2, _INST_ACTION, 0]
                _, result, error = self.packets.txRxPacket(port, packet)
                _COMM.check(result, servo_id)
                self._check_reply(servo_id, 0, " to the Action")
                self._status(servo_id, error)
                return
            _COMM.check(self.packets.action(port, target), servo_id)
            if self._p2 and servo_id is not None and "action-status" in self.workarounds:
                port.setPacketTimeout(11)     # an empty status packet
                _, result, error = self.packets.readRx(port, servo_id, 0)
                _COMM.check(result, servo_id, "to the Action")
                self._check_reply(servo_id, 0, " to the Action")
                self._status(servo_id, error)

        self._guarded(servo_id, exchange)

    # -- rebooting and scanning -------------------------------------------------------------------

    @property
    def can_reboot(self) -> bool:
        return self._p2

    def _reboot(self, servo_id: int) -> None:
        if not self._p2:
            super()._reboot(servo_id)

        def exchange(port):
            result, error = self.packets.reboot(port, servo_id)
            _COMM.check(result, servo_id)
            self._check_reply(servo_id, 0, " to the Reboot")
            self._status(servo_id, error)

        self._guarded(servo_id, exchange)

    def _factory_reset(self, servo_id: int, keep_id: bool, keep_baud: bool) -> None:
        # ROBOTIS e-Manual, Protocol 2.0, Factory Reset (0x06): 0xFF resets everything,
        # 0x01 all but the ID, 0x02 all but the ID and the baud rate. Protocol 1.0's Reset
        # has no option: it always resets the ID (to 1) and the baud rate too.
        if not self._p2 and (keep_id or keep_baud):
            raise UsageError("a Protocol 1.0 factory reset also resets the servo's id to 1 "
                             "and its baud rate: it cannot keep them")
        option = 0x02 if keep_baud and keep_id else 0x01 if keep_id else 0xFF
        if self._p2 and keep_baud and not keep_id:
            raise UsageError("Protocol 2.0's factory reset can keep the baud rate only "
                             "together with the id")

        def exchange(port):
            if self._p2:
                result, error = self.packets.factoryReset(port, servo_id, option)
            else:
                result, error = self.packets.factoryReset(port, servo_id)
            _COMM.check(result, servo_id)
            self._status(servo_id, error)

        self._guarded(servo_id, exchange)

    def broadcast_ping_ms(self) -> float:
        """How long the SDK's broadcast ping takes (it always waits its whole window)."""
        byte_ms = 10000.0 / self.baud
        return 3528 * byte_ms + 3.0 * 252 + 16.0

    def unicast_ping_ms(self) -> float:
        """How long a ping of an empty id takes (the SDK's timeout window)."""
        byte_ms = 10000.0 / self.baud
        return 2 * 11 * byte_ms + 2.0 * self.latency_ms + 2.0

    def scan(self, ids, *, progress=None, retries: int = 0) -> list[ServoInfo]:
        """Protocol 2.0: one broadcast ping when that is faster than pinging each id (more
        than ~24 ids at the SDK's 16 ms latency), else (and on Protocol 1.0) one ping per id.
        A broadcast whose replies came back garbled is repeated once; if it is garbled again,
        the ids not found are pinged one by one."""
        ids = list(ids)
        if not self._p2 or len(ids) * self.unicast_ping_ms() <= self.broadcast_ping_ms():
            return super().scan(ids, progress=progress, retries=retries)
        wanted = set(ids)
        heard: dict[int, tuple[int, int]] = {}
        clean = False
        for _ in range(2):
            answers, clean = self._transact(None, "broadcast ping", self._broadcast_ping,
                                            retries=0)
            heard.update({i: a for i, a in answers.items() if i in wanted})
            if clean:
                break
        if progress:
            progress(len(ids), len(ids))
        found = [self._info(i, model, firmware) for i, (model, firmware) in sorted(heard.items())]
        if not clean:
            rest = [i for i in ids if i not in heard]
            found += super().scan(rest, retries=retries)
            found.sort(key=lambda info: info.servo_id)
        return found

    def _broadcast_ping(self) -> tuple[dict[int, tuple[int, int]], bool]:
        def exchange(port):
            return self.packets.broadcastPing(port)

        answers, result = self._guarded(None, exchange)
        if result == sdk.COMM_RX_TIMEOUT:
            return {}, True                       # nobody there: not a fault
        if result not in (sdk.COMM_SUCCESS, sdk.COMM_RX_CORRUPT):
            _COMM.check(result, None)
        return ({i: (model, firmware) for i, (model, firmware) in answers.items()},
                result == sdk.COMM_SUCCESS)

    def _last_error_flags(self, servo_id: int) -> int:
        """Protocol 1.0: the hardware flags of a fresh status packet (a read of the
        temperature, which every AX answers)."""
        self.read(servo_id, "Present_Temperature")
        return self._p1_flags.get(servo_id, 0)
