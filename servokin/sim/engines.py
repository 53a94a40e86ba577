"""Protocol engines: what the servos on a simulated bus answer to each instruction packet.

One engine per protocol, each with its own rules (replies in the order real servos send them,
status return levels, broadcast rules, error codes); framing and checksums come from
:mod:`servokin.sim.framing`, the servo behaviour from :class:`~servokin.sim.servo.SimServo`.
``execute(packet, bus)`` returns the reply packets, in order, each already merged when
several servos at one id answered at once (``bus.collide``).

Protocol 2.0 (ROBOTIS e-Manual, "DYNAMIXEL Protocol 2.0"): ping, broadcast ping, read, write, reg write, action, reboot,
factory reset, clear, sync read, sync write, bulk read, bulk write, fast sync read, fast bulk
read. The error byte is the enumerated result (1 result fail, 2 instruction, 3 CRC, 4 data
range, 5 data length, 6 data limit, 7 access) OR-ed with the alert bit 0x80 while a hardware
error is set. Unicast Action is answered (status return level 2) although dynamixel_sdk 4.1.0
never reads that reply: the simulator does what the servo does.

Protocol 1.0 (ROBOTIS e-Manual, "DYNAMIXEL Protocol 1.0"): ping, read, write, reg write, action, factory reset, sync write;
error flags (input voltage, angle limit, overheating, range, checksum, overload, instruction).
No broadcast ping; bulk read is MX-only, so an AX ignores it.

Feetech (Feetech's SCS communication protocol and SMS/STS memory table): ping (answered even
to the broadcast id: all servos at once), read, write, reg write, action, reboot, sync read,
sync write. The status byte mirrors the
servo status bits; a bad checksum or an unknown instruction gets no reply.
"""

from __future__ import annotations

from typing import Callable

from .framing import (BROADCAST_ID, P1_MAX_LENGTH, P2_MAX_LENGTH, Packet, crc16, extract_p1, extract_p2,
                      p1_packet, p2_packet)
from .servo import Refused, SimServo

# Protocol 2.0 error numbers
P2_RESULT_FAIL = 0x01
P2_INSTRUCTION = 0x02
P2_CRC = 0x03
P2_DATA_RANGE = 0x04
P2_DATA_LENGTH = 0x05
P2_DATA_LIMIT = 0x06
P2_ACCESS = 0x07
P2_ALERT = 0x80
_P2_REFUSAL = {"access": P2_ACCESS, "length": P2_DATA_LENGTH, "range": P2_DATA_RANGE,
               "limit": P2_DATA_LIMIT, "angle": P2_DATA_LIMIT, "locked": P2_ACCESS}

# Protocol 1.0 error flags
P1_ANGLE = 0x02
P1_RANGE = 0x08
P1_CHECKSUM = 0x10
P1_INSTRUCTION = 0x40
_P1_REFUSAL = {"access": P1_RANGE, "length": P1_RANGE, "range": P1_RANGE, "limit": P1_ANGLE,
               "angle": P1_ANGLE, "locked": P1_RANGE}

_CLEAR_MULTI_TURN = bytes((0x01, 0x44, 0x58, 0x4C, 0x22))
# what a servo carries out through its Secondary ID: write, reg write, action (Protocol 2.0)
_FOLLOWED = frozenset((0x03, 0x04, 0x05))
_CTRL = b"CTRL"                 # 43 54 52 4C, after the Control Table Backup option


def _u16(data: bytes, at: int) -> int:
    return data[at] | data[at + 1] << 8


class _Engine:
    protocol = ""

    def __init__(self) -> None:
        self._handlers: dict[int, Callable[[Packet, object], list[bytes]]] = {}

    @staticmethod
    def extract(buffer: bytearray) -> list[Packet]:
        raise NotImplementedError

    @property
    def instruction_codes(self) -> frozenset[int]:
        """The instruction codes this engine carries out (any other gets the protocol's
        answer to an unknown instruction)."""
        return frozenset(self._handlers)

    def execute(self, packet: Packet, bus) -> list[bytes]:
        raise NotImplementedError

    @staticmethod
    def _unicast(bus, servo_id: int, reply_of: Callable[[SimServo], bytes | None]) -> list[bytes]:
        replies = []
        for servo in bus.listeners(servo_id):
            reply = reply_of(servo)
            if reply is not None:
                replies.append(reply)
        return [bus.collide(replies)] if replies else []

    # -- what the protocols' rules have in common ------------------------------------------

    #: the error of a unicast Action with no registered write to carry out
    _NOTHING_REGISTERED = 0

    def status(self, servo: SimServo, error: int = 0, params: bytes = b"",
               servo_id: int | None = None) -> bytes:
        raise NotImplementedError

    @staticmethod
    def _answers(servo: SimServo) -> bool:
        """Whether ``servo`` confirms instructions other than ping and read (its status
        return level; the protocols count the levels differently)."""
        return servo.status_return_level == 2

    def _refusal(self, reason: str) -> int:
        """The status error for a refused write (``Refused.reason``)."""
        raise NotImplementedError

    def _to_each(self, packet: Packet, bus, do: Callable[[SimServo], object],
                 answer: Callable[[SimServo], bytes | None]) -> list[bytes]:
        """To the broadcast id: ``do`` on every servo that hears it, and nobody answers;
        else ``answer`` from each servo at the id."""
        if packet.servo_id == BROADCAST_ID:
            for servo in bus.hearing():
                do(servo)
            return []
        return self._unicast(bus, packet.servo_id, answer)

    def _status_then(self, packet: Packet, bus, act: Callable[[SimServo], object]) -> list[bytes]:
        """An instruction the servo confirms *before* carrying it out (reboot, reset)."""
        def answer(servo: SimServo) -> bytes | None:
            reply = self.status(servo) if self._answers(servo) else None
            act(servo)
            return reply

        return self._to_each(packet, bus, act, answer)

    def _write_to_each(self, packet: Packet, bus, apply: Callable[[SimServo, int, bytes], None],
                       address: int, data: bytes) -> list[bytes]:
        """A (reg) write of well-formed parameters: a broadcast is applied where it can be
        (refusals ignored); a servo at the id confirms it when its level says so, with the
        error of a refusal."""
        def quietly(servo: SimServo) -> None:
            try:
                apply(servo, address, data)
            except Refused:
                pass

        def answer(servo: SimServo) -> bytes | None:
            old_id, answers = servo.id, self._answers(servo)
            try:
                apply(servo, address, data)
                error = 0
            except Refused as refused:
                error = self._refusal(refused.reason)
            # the status goes out before a new id or baud rate takes effect
            return self.status(servo, error, servo_id=old_id) if answers else None

        return self._to_each(packet, bus, quietly, answer)

    def _writer(self, packet: Packet, bus, apply: Callable[[SimServo, int, bytes], None]):
        raise NotImplementedError

    def _write(self, packet: Packet, bus) -> list[bytes]:
        return self._writer(packet, bus, lambda s, a, d: s.write_bytes(a, d))

    def _reg_write(self, packet: Packet, bus) -> list[bytes]:
        return self._writer(packet, bus, lambda s, a, d: s.reg_write(a, d))

    def _action(self, packet: Packet, bus) -> list[bytes]:
        def answer(servo: SimServo) -> bytes | None:
            done = servo.action()
            if not self._answers(servo):
                return None
            return self.status(servo, 0 if done else self._NOTHING_REGISTERED)

        return self._to_each(packet, bus, lambda s: s.action(), answer)

    def _reboot(self, packet: Packet, bus) -> list[bytes]:
        return self._status_then(packet, bus, lambda s: s.reboot())

    @staticmethod
    def _sync_write_header(params: bytes) -> tuple[int, int, bytes] | None:
        """(address, data length, the id-and-data body) of a sync write, or None."""
        raise NotImplementedError

    @staticmethod
    def _write_each(bus, writes) -> None:
        listening = bus.listening()
        for servo_id, address, data in writes:
            for servo in listening.get(servo_id, ()):
                try:
                    servo.write_bytes(address, data)
                except Refused:
                    pass
            bus.shadow_write(servo_id, address, data)

    def _sync_write(self, packet: Packet, bus) -> list[bytes]:
        header = self._sync_write_header(packet.params)
        if packet.servo_id != BROADCAST_ID or header is None:
            return []
        address, length, body = header
        step = length + 1
        if length == 0 or len(body) % step:
            return []
        self._write_each(bus, [(body[i], address, body[i + 1:i + step])
                               for i in range(0, len(body), step)])
        return []


# --------------------------------------------------------------------------------------------
# Protocol 2.0
# --------------------------------------------------------------------------------------------

class Dxl2Engine(_Engine):
    protocol = "dxl2"
    extract = staticmethod(extract_p2)
    _NOTHING_REGISTERED = P2_INSTRUCTION

    def __init__(self) -> None:
        super().__init__()
        self._handlers = {
            0x01: self._ping, 0x02: self._read, 0x03: self._write, 0x04: self._reg_write,
            0x05: self._action, 0x06: self._factory_reset, 0x08: self._reboot,
            0x10: self._clear, 0x20: self._backup, 0x82: self._sync_read, 0x83: self._sync_write,
            0x8A: self._fast_sync_read, 0x92: self._bulk_read, 0x93: self._bulk_write,
            0x9A: self._fast_bulk_read,
        }

    @staticmethod
    def status(servo: SimServo, error: int = 0, params: bytes = b"",
               servo_id: int | None = None) -> bytes:
        if servo.fault_bits:
            error |= P2_ALERT
        return p2_packet(servo.id if servo_id is None else servo_id,
                         bytes((0x55, error)) + params)

    def execute(self, packet: Packet, bus) -> list[bytes]:
        if packet.stuffing_anomaly:
            bus.note("unstuffed FF FF FD in an instruction")
        sid = packet.servo_id
        if not packet.intact:
            if sid == BROADCAST_ID:
                return []
            return self._unicast(bus, sid, lambda s: self.status(s, P2_CRC))
        handler = self._handlers.get(packet.instruction)
        if handler is None:
            if sid == BROADCAST_ID:
                return []
            return self._unicast(bus, sid, lambda s: self.status(s, P2_INSTRUCTION))
        replies = handler(packet, bus)
        if sid != BROADCAST_ID and packet.instruction in _FOLLOWED:
            self._secondaries(packet, bus)
        return replies

    @staticmethod
    def _secondaries(packet: Packet, bus) -> None:
        """What the servos following ``packet.servo_id`` through their Secondary ID do with a
        (reg) write or an Action addressed to it (see :mod:`servokin.sim.bus`)."""
        if packet.instruction == 0x05:
            bus.shadow_action(packet.servo_id)
        elif len(packet.params) >= 3:
            bus.shadow_write(packet.servo_id, _u16(packet.params, 0), packet.params[2:],
                             registered=packet.instruction == 0x04)

    # -- single servo instructions -------------------------------------------------------------

    def _ping(self, packet: Packet, bus) -> list[bytes]:
        def pong(servo: SimServo) -> bytes:
            memory = servo.memory
            model = servo.spec.registers["Model_Number"]
            firmware = servo.spec.registers["Firmware_Version"]
            return self.status(servo, 0, bytes(memory[model.address:model.end])
                               + bytes(memory[firmware.address:firmware.end]))

        if packet.servo_id != BROADCAST_ID:
            return self._unicast(bus, packet.servo_id, pong)
        # every servo answers, in id order; servos sharing an id answer at the same moment
        replies: list[bytes] = []
        group: list[bytes] = []
        last = None
        for servo in bus.hearing():
            if servo.id != last and group:
                replies.append(bus.collide(group))
                group = []
            last = servo.id
            group.append(pong(servo))
        if group:
            replies.append(bus.collide(group))
        return replies

    def _read(self, packet: Packet, bus) -> list[bytes]:
        if packet.servo_id == BROADCAST_ID:
            return []
        params = packet.params
        if len(params) != 4:
            return self._unicast(bus, packet.servo_id,
                                 lambda s: self.status(s, P2_DATA_LENGTH))
        address, length = _u16(params, 0), _u16(params, 2)

        def answer(servo: SimServo) -> bytes | None:
            if servo.status_return_level < 1:
                return None
            try:
                return self.status(servo, 0, servo.read_bytes(address, length))
            except Refused as refused:
                return self.status(servo, _P2_REFUSAL[refused.reason])

        return self._unicast(bus, packet.servo_id, answer)

    def _writer(self, packet: Packet, bus, apply: Callable[[SimServo, int, bytes], None]):
        params = packet.params
        if len(params) < 3:
            if packet.servo_id == BROADCAST_ID:
                return []
            return self._unicast(bus, packet.servo_id, lambda s: self.status(s, P2_DATA_LENGTH))
        return self._write_to_each(packet, bus, apply, _u16(params, 0), params[2:])

    def _refusal(self, reason: str) -> int:
        return _P2_REFUSAL[reason]

    def _factory_reset(self, packet: Packet, bus) -> list[bytes]:
        option = packet.params[0] if packet.params else 0xFF
        keep = {"keep_id": option in (0x01, 0x02), "keep_baud": option == 0x02}
        if packet.servo_id == BROADCAST_ID and option == 0xFF:
            return []                   # broadcast reset-everything is ignored (fw >= 42)
        return self._status_then(packet, bus, lambda s: s.factory_reset(**keep))

    def _clear(self, packet: Packet, bus) -> list[bytes]:
        clear = packet.params == _CLEAR_MULTI_TURN

        def answer(servo: SimServo) -> bytes | None:
            if not clear:
                error = P2_DATA_RANGE
            else:
                error = 0 if servo.clear_multi_turn() else P2_RESULT_FAIL
            return self.status(servo, error) if self._answers(servo) else None

        return self._to_each(packet, bus, lambda s: s.clear_multi_turn() if clear else None,
                             answer)

    def _backup(self, packet: Packet, bus) -> list[bytes]:
        """Control Table Backup: 01 "CTRL" stores the EEPROM, 02 "CTRL" restores it (Result
        Fail without a backup or while the torque is on); models without Backup Ready do not
        know the instruction."""
        option = packet.params[:1]
        valid = packet.params[1:] == _CTRL and option in (b"\x01", b"\x02")

        def carry_out(servo: SimServo) -> int:
            if "Backup_Ready" not in servo.spec:
                return P2_INSTRUCTION
            if not valid:
                return P2_DATA_RANGE
            if servo.torque:
                return P2_RESULT_FAIL
            if option == b"\x01":
                return 0 if servo.backup_parameters() else P2_RESULT_FAIL
            if not servo.has_backup:
                return P2_RESULT_FAIL
            servo.restore_parameters(keep_id=False)
            return 0

        def answer(servo: SimServo) -> bytes | None:
            error = carry_out(servo)
            if error == P2_INSTRUCTION or self._answers(servo):
                return self.status(servo, error)
            return None

        return self._to_each(packet, bus, carry_out, answer)

    # -- group instructions (broadcast id) -----------------------------------------------------

    def _read_reply(self, servo: SimServo, address: int, length: int) -> tuple[int, bytes]:
        try:
            return 0, servo.read_bytes(address, length)
        except Refused as refused:
            return _P2_REFUSAL[refused.reason], b""

    def _group_replies(self, bus, requests: list[tuple[int, int, int]]) -> list[bytes]:
        replies = []
        listening = bus.listening()
        for servo_id, address, length in requests:
            group = []
            for servo in listening.get(servo_id, ()):
                if servo.status_return_level < 1:
                    continue
                error, data = self._read_reply(servo, address, length)
                group.append(self.status(servo, error, data))
            if group:
                replies.append(bus.collide(group))
        return replies

    def _fast_reply(self, bus, requests: list[tuple[int, int, int]]) -> list[bytes]:
        """One combined packet, ID FE: 55, then per servo [error, id, data, CRC], where each
        CRC field holds the running CRC so far and the last one is the packet's CRC. The chain
        breaks at the first servo that does not answer (the rest never comes). A servo whose
        read is refused sends its error and zeros. A reply longer than the largest packet
        (LEN 1024) cannot be framed: nobody answers, and the bus notes it."""
        length = 1 + sum(n + 4 for _, _, n in requests)
        if length > P2_MAX_LENGTH:
            bus.note("fast read reply longer than a packet")
            return []
        packet = bytearray(b"\xff\xff\xfd\x00\xfe") + bytes((length & 0xFF, length >> 8, 0x55))
        crc = crc16(packet)          # running, over every byte so far (CRC fields too)
        complete = True
        listening = bus.listening()
        for servo_id, address, n in requests:
            blocks = []
            for servo in listening.get(servo_id, ()):
                if servo.status_return_level < 1:
                    continue
                error, data = self._read_reply(servo, address, n)
                if servo.fault_bits:
                    error |= P2_ALERT
                blocks.append(bytes((error, servo.id)) + data.ljust(n, b"\x00"))
            if not blocks:
                complete = False
                break
            block = bus.collide(blocks)
            crc = crc16(block, crc)
            field = bytes((crc & 0xFF, crc >> 8))
            crc = crc16(field, crc)
            packet += block + field
        if len(packet) == 8:
            return []
        return [bytes(packet)] if complete or len(packet) > 8 else []

    @staticmethod
    def _sync_requests(params: bytes) -> list[tuple[int, int, int]] | None:
        if len(params) < 5:
            return None
        address, length = _u16(params, 0), _u16(params, 2)
        return [(servo_id, address, length) for servo_id in params[4:]]

    @staticmethod
    def _bulk_requests(params: bytes) -> list[tuple[int, int, int]] | None:
        if not params or len(params) % 5:
            return None
        return [(params[i], _u16(params, i + 1), _u16(params, i + 3))
                for i in range(0, len(params), 5)]

    def _sync_read(self, packet: Packet, bus) -> list[bytes]:
        requests = self._sync_requests(packet.params)
        if packet.servo_id != BROADCAST_ID or requests is None:
            return []
        return self._group_replies(bus, requests)

    def _fast_sync_read(self, packet: Packet, bus) -> list[bytes]:
        requests = self._sync_requests(packet.params)
        if packet.servo_id != BROADCAST_ID or requests is None:
            return []
        return self._fast_reply(bus, requests)

    def _bulk_read(self, packet: Packet, bus) -> list[bytes]:
        requests = self._bulk_requests(packet.params)
        if packet.servo_id != BROADCAST_ID or requests is None:
            return []
        return self._group_replies(bus, requests)

    def _fast_bulk_read(self, packet: Packet, bus) -> list[bytes]:
        requests = self._bulk_requests(packet.params)
        if packet.servo_id != BROADCAST_ID or requests is None:
            return []
        return self._fast_reply(bus, requests)

    @staticmethod
    def _sync_write_header(params: bytes) -> tuple[int, int, bytes] | None:
        if len(params) < 4:
            return None
        return _u16(params, 0), _u16(params, 2), params[4:]

    def _bulk_write(self, packet: Packet, bus) -> list[bytes]:
        params = packet.params
        if packet.servo_id != BROADCAST_ID:
            return []
        writes = []
        i = 0
        while i + 5 <= len(params):
            servo_id, address, length = params[i], _u16(params, i + 1), _u16(params, i + 3)
            data = params[i + 5:i + 5 + length]
            if len(data) != length:
                return []
            writes.append((servo_id, address, data))
            i += 5 + length
        self._write_each(bus, writes)
        return []


# --------------------------------------------------------------------------------------------
# Protocol 1.0 (AX) and Feetech share the frame, not the rules
# --------------------------------------------------------------------------------------------

class Dxl1Engine(_Engine):
    protocol = "dxl1"
    extract = staticmethod(extract_p1)
    _NOTHING_REGISTERED = P1_INSTRUCTION

    def __init__(self) -> None:
        super().__init__()
        self._handlers = {0x01: self._ping, 0x02: self._read, 0x03: self._write,
                          0x04: self._reg_write, 0x05: self._action, 0x06: self._factory_reset,
                          0x83: self._sync_write, 0x92: self._ignore}

    @staticmethod
    def status(servo: SimServo, flags: int = 0, params: bytes = b"",
               servo_id: int | None = None) -> bytes:
        return p1_packet(servo.id if servo_id is None else servo_id,
                         (flags | servo.fault_bits) & 0x7F, params)

    def execute(self, packet: Packet, bus) -> list[bytes]:
        sid = packet.servo_id
        if not packet.intact:
            if sid == BROADCAST_ID:
                return []
            return self._unicast(bus, sid, lambda s: self.status(s, P1_CHECKSUM)
                                 if s.status_return_level > 0 else None)
        handler = self._handlers.get(packet.instruction)
        if handler is None:
            if sid == BROADCAST_ID:
                return []
            return self._unicast(bus, sid, lambda s: self.status(s, P1_INSTRUCTION)
                                 if s.status_return_level == 2 else None)
        return handler(packet, bus)

    @staticmethod
    def _ignore(packet: Packet, bus) -> list[bytes]:
        return []

    def _ping(self, packet: Packet, bus) -> list[bytes]:
        if packet.servo_id == BROADCAST_ID:
            return []                    # no broadcast ping in Protocol 1.0
        return self._unicast(bus, packet.servo_id, lambda s: self.status(s))

    def _read(self, packet: Packet, bus) -> list[bytes]:
        if packet.servo_id == BROADCAST_ID:
            return []
        params = packet.params

        def answer(servo: SimServo) -> bytes | None:
            if servo.status_return_level < 1:
                return None
            if len(params) != 2:
                return self.status(servo, P1_RANGE)
            try:
                return self.status(servo, 0, servo.read_bytes(params[0], params[1]))
            except Refused:
                return self.status(servo, P1_RANGE)

        return self._unicast(bus, packet.servo_id, answer)

    def _writer(self, packet: Packet, bus, apply) -> list[bytes]:
        params = packet.params
        if len(params) < 2:
            if packet.servo_id == BROADCAST_ID:
                return []
            return self._unicast(bus, packet.servo_id,
                                 lambda s: self.status(s, P1_RANGE) if self._answers(s) else None)
        return self._write_to_each(packet, bus, apply, params[0], params[1:])

    def _refusal(self, reason: str) -> int:
        return _P1_REFUSAL[reason]

    def _factory_reset(self, packet: Packet, bus) -> list[bytes]:
        return self._status_then(packet, bus, lambda s: s.factory_reset())

    @staticmethod
    def _sync_write_header(params: bytes) -> tuple[int, int, bytes] | None:
        if len(params) < 2:
            return None
        return params[0], params[1], params[2:]


class FeetechEngine(Dxl1Engine):
    """Feetech SCS/STS: the Protocol 1.0 frame with Feetech's rules (see the module text)."""

    protocol = "feetech"
    _NOTHING_REGISTERED = 0         # Feetech servos have no error codes

    def __init__(self) -> None:
        super().__init__()
        self._handlers = {0x01: self._ping, 0x02: self._read, 0x03: self._write,
                          0x04: self._reg_write, 0x05: self._action,
                          0x06: self._parameter_recovery, 0x08: self._restart,
                          0x09: self._parameter_backup, 0x0A: self._reset_turns,
                          0x0B: self._position_calibration,
                          0x82: self._sync_read, 0x83: self._sync_write}

    @staticmethod
    def status(servo: SimServo, flags: int = 0, params: bytes = b"",
               servo_id: int | None = None) -> bytes:
        return p1_packet(servo.id if servo_id is None else servo_id,
                         servo.fault_bits & 0x7F, params)

    def execute(self, packet: Packet, bus) -> list[bytes]:
        if not packet.intact:
            return []
        handler = self._handlers.get(packet.instruction)
        return handler(packet, bus) if handler is not None else []

    def _ping(self, packet: Packet, bus) -> list[bytes]:
        if packet.servo_id == BROADCAST_ID:
            replies = [self.status(servo) for servo in bus.hearing()]
            return [bus.collide(replies)] if replies else []
        return self._unicast(bus, packet.servo_id, lambda s: self.status(s))

    # The most data one status packet can carry: its LEN byte counts the error byte and the
    # checksum too. Feetech's servos answer reads past their table with zeros, but a length
    # no status packet can hold gets no reply at all (a malformed request, like any other).
    MAX_READ = P1_MAX_LENGTH - 2

    def _read_data(self, servo: SimServo, address: int, length: int) -> bytes:
        end = min(address + length, len(servo.memory))
        data = servo.read_bytes(address, max(0, end - address)) if address < end else b""
        return data.ljust(length, b"\x00")

    def _read(self, packet: Packet, bus) -> list[bytes]:
        params = packet.params
        if packet.servo_id == BROADCAST_ID or len(params) != 2 or params[1] > self.MAX_READ:
            return []
        # reads are answered whatever the response status level
        return self._unicast(bus, packet.servo_id,
                             lambda s: self.status(s, 0, self._read_data(s, params[0], params[1])))

    @staticmethod
    def _answers(servo: SimServo) -> bool:
        return servo.status_return_level >= 1      # level 1 already confirms writes

    def _refusal(self, reason: str) -> int:
        return 0                 # read-only or undefined: ignored, no error code

    def _writer(self, packet: Packet, bus, apply) -> list[bytes]:
        params = packet.params
        if len(params) < 2:
            return []
        return self._write_to_each(packet, bus, apply, params[0], params[1:])

    def _restart(self, packet: Packet, bus) -> list[bytes]:
        """Restart: no status frame (the servo is rebooting)."""
        targets = bus.hearing() if packet.servo_id == BROADCAST_ID \
            else bus.listeners(packet.servo_id)
        for servo in targets:
            servo.reboot()
        return []

    def _confirmed(self, packet: Packet, bus, act: Callable[[SimServo], bool]) -> list[bytes]:
        """Carry out ``act`` and confirm it with a plain status (level 1), as the Feetech
        protocol's examples show for reset, calibration, recovery and backup; a servo that
        cannot carry it out (``act`` False: no such feature) stays silent, having no error code
        to say so."""
        def answer(servo: SimServo) -> bytes | None:
            done = act(servo)
            return self.status(servo) if done and self._answers(servo) else None

        return self._to_each(packet, bus, act, answer)

    def _parameter_recovery(self, packet: Packet, bus) -> list[bytes]:
        if packet.params:
            return []
        def recover(servo: SimServo) -> bool:
            servo.restore_parameters(keep_id=True)
            return True

        return self._confirmed(packet, bus, recover)

    def _parameter_backup(self, packet: Packet, bus) -> list[bytes]:
        if packet.params:
            return []
        # acknowledged even when locked (nothing kept then): the protocol shows no failure
        return self._confirmed(packet, bus, lambda s: s.backup_parameters() or True)

    def _reset_turns(self, packet: Packet, bus) -> list[bytes]:
        if packet.params:
            return []
        return self._confirmed(packet, bus, lambda s: s.clear_multi_turn() or True)

    def _position_calibration(self, packet: Packet, bus) -> list[bytes]:
        params = packet.params
        if len(params) not in (0, 2):
            return []

        def calibrate(servo: SimServo) -> bool:
            target = int.from_bytes(params, servo.spec.byteorder) if params else None
            return servo.calibrate_position(target)

        return self._confirmed(packet, bus, calibrate)

    def _sync_read(self, packet: Packet, bus) -> list[bytes]:
        params = packet.params
        if packet.servo_id != BROADCAST_ID or len(params) < 3:
            return []
        address, length = params[0], params[1]
        if length > self.MAX_READ:
            return []
        replies = []
        for servo_id in params[2:]:
            group = [self.status(s, 0, self._read_data(s, address, length))
                     for s in bus.listeners(servo_id)]
            if group:
                replies.append(bus.collide(group))
        return replies


def make_engine(protocol: str) -> _Engine:
    engines = {"dxl2": Dxl2Engine, "dxl1": Dxl1Engine, "feetech": FeetechEngine}
    try:
        return engines[protocol]()
    except KeyError:
        raise ValueError(f"unknown protocol {protocol!r}; known: dxl2, dxl1, feetech") from None
