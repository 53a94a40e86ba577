"""Feetech servos over ``feetech-servo-sdk`` 1.0 (module ``scservo_sdk``): STS/SMS (STS3215),
and SCS where it differs.

    bus = FeetechBus("/dev/ttyUSB0", protocol="feetech").open()
    bus.read(1, "Present_Position"); bus.write_goals({1: 2048, 2: 1024})

The port is opened through :mod:`servokin.buses.ports` (device paths and pyserial URLs alike).
Register values are encoded and decoded here from the typed tables, sign-magnitude included
(Goal/Present_Position carry their sign in bit 15, Present_Load in bit 10, Homing_Offset in
bit 11); the SDK frames packets and checks checksums.

**Byte order is process-wide in this SDK, and this driver owns it.** ``scservo_sdk`` keeps the
byte order of 2-byte items in the module global ``SCS_END`` (0: little-endian STS/SMS,
1: big-endian SCS), and every ``PacketHandler(end)`` created anywhere in the process sets it
for every bus. This driver sets ``SCS_END`` to the byte order of the servo it addresses before
*every* transaction (the SDK's ping decodes the model number with it) and puts the previous
value back afterwards, and encodes and decodes
register values itself from the model's byte order, so another handler in the process (another
bus, another library) cannot flip what it reads or writes, and this driver does not flip
theirs (except during its own transactions: the SDK is not thread-safe anyway).

The other defects of ``scservo_sdk`` (1.0) it works around:

* Stale replies: the SDK's ``clearPort`` only flushes output, so a reply that came after the
  SDK gave up waiting is taken as the answer to the next request. This driver discards the
  input before every transaction (``reset_input_buffer``).
* ``GroupSyncRead`` stops at the first missing reply and ``getData`` then gives 0 for the
  servos it did not hear (and the previous cycle's bytes for those after): the sync read is
  driven with the packet handler's ``syncReadTx``/``readRx`` and raises unless every servo
  answered with all its bytes. Sync read exists for STS/SMS only; SCS models read each servo.
* The status byte is the servo's status bits (voltage, angle sensor, overheating,
  over-current, overload): never a refusal (Feetech servos have no error codes; they clamp), it
  is recorded for :meth:`~servokin.buses.interface.Bus.reported_faults`, all of its bits
  (``getRxPacketError`` names only the first).
* The ``is_using`` busy flag is reset after every transaction (an exception inside one leaves
  it set: "port is in use" for ever after).
* Timeouts: the SDK's ``LATENCY_TIMER`` is set to this bus's ``latency_ms`` before every
  transaction (2 x it + 2 ms + the bytes is how long the SDK waits; a timed-out read busy-waits
  on one core for that long).

Also: EEPROM writes made while Lock (55) = 1 act at once but are lost at power-off, so
:meth:`FeetechBus.change_id` and :meth:`FeetechBus.change_baud` clear Lock first. Reboot
(instruction 0x08) is in Feetech's protocol documentation but not wrapped by the SDK; it is
sent with the SDK's ``txRxPacket`` (not verified on real servos).
"""

from __future__ import annotations

import scservo_sdk as sdk
from scservo_sdk import port_handler as sdk_port
from scservo_sdk import scservo_def

from . import ports
from .. import servos as tables
from .interface import DEFAULT_BAUD, DEFAULT_RETRIES
from .replies import P1_REPLY, recording_packet_handler
from .sdk import QUIET_MARGIN_MS, SdkBus, CommWords

BROADCAST_ID = 0xFE
_INST_REBOOT = 0x08

# scservo_sdk 1.0 PortHandler.getCFlagBaud
FEETECH_SDK_BAUDS = (4800, 9600, 14400, 19200, 38400, 57600, 115200, 128000, 250000, 500000,
                     1000000)

_COMM = CommWords(sdk)
_END = {"little": 0, "big": 1}


class FeetechBus(SdkBus):
    """Feetech servos through ``scservo_sdk`` (``protocol="feetech"``).

    Options beyond :class:`~servokin.buses.interface.Bus`: ``latency_ms`` and ``workarounds``
    (see :class:`~servokin.buses.sdk.SdkBus`).
    """

    protocols = ("feetech",)
    supported_bauds = FEETECH_SDK_BAUDS
    WORKAROUNDS = ("flush-input", "busy-flag", "sync-read-check", "byte-order",
                   "error-decoding", "quiet-line", "reply-check")
    _sdk_module = sdk
    _sdk_port_module = sdk_port
    _comm = _COMM
    _reply_layout = P1_REPLY

    def __init__(self, port: str, *, protocol: str = "feetech", baud: int = DEFAULT_BAUD,
                 retries: int = DEFAULT_RETRIES, models=None, latency_ms: float | None = None,
                 workarounds=None, quiet_margin_ms: float = QUIET_MARGIN_MS,
                 late_reply_ms: float | None = None) -> None:
        super().__init__(port, protocol=protocol, baud=baud, retries=retries, models=models,
                         latency_ms=latency_ms, workarounds=workarounds,
                         quiet_margin_ms=quiet_margin_ms, late_reply_ms=late_reply_ms)
        self._flush = "flush-input" in self.workarounds
        self._own_byte_order = "byte-order" in self.workarounds
        self._decode_all = "error-decoding" in self.workarounds
        # What sdk.PacketHandler(end) does (it sets the process-wide SCS_END), with the
        # handler keeping the last status packet for the reply checks.
        scservo_def.SCS_SETEND(self._end(None))
        self.packets = recording_packet_handler(sdk.protocol_packet_handler)()

    def _make_port_handler(self, port: str):
        return ports.feetech_port_handler(port)

    def _end(self, servo_id: int | None) -> int:
        spec = self.spec(servo_id) if servo_id is not None else self._default_spec()
        return _END[spec.byteorder]

    def _default_spec(self) -> tables.ModelSpec:
        specs = list(self._models.values())
        return specs[0] if specs else tables.model(tables.DEFAULT_MODELS["feetech"])

    def _before(self, handler, servo_id: int | None):
        undo = None
        if self._own_byte_order:
            before = scservo_def.SCS_END
            scservo_def.SCS_SETEND(self._end(servo_id))
            if before != scservo_def.SCS_END:
                undo = lambda: scservo_def.SCS_SETEND(before)  # noqa: E731
        if self._flush:
            try:
                handler.ser.reset_input_buffer()
            except BaseException:
                if undo is not None:
                    undo()
                raise
        return undo

    def _ping(self, servo_id: int) -> tuple[int, int | None]:
        model_number, firmware = super()._ping(servo_id)
        if firmware is not None:
            return model_number, firmware
        # The model number was read in the byte order of the model the bus expects at this
        # id; a servo of the other byte order (an SCS among STS) reads with its bytes swapped.
        swapped = int.from_bytes(model_number.to_bytes(2, "little"), "big")
        try:
            spec = tables.model_by_number(swapped, self.protocol)
        except KeyError:
            return model_number, firmware
        if spec.byteorder == self.spec(servo_id).byteorder:
            return model_number, firmware
        return swapped, self._read_with(servo_id, spec, spec.register("Firmware_Version"))

    # -- status byte ------------------------------------------------------------------------

    def _status(self, servo_id: int, error: int) -> None:
        if not error:
            if self._reported:
                self._note_faults(servo_id, ())
            return
        if self._decode_all:
            self._note_faults(servo_id, self.spec(servo_id).fault_words(error & 0x7F))
        else:
            self._note_faults(servo_id, (self._sdk_error_words(error),))

    # -- primitives (the shared ones are in SdkBus) -------------------------------------------

    def _group_guard_id(self, ids: list[int]) -> int | None:
        return ids[0]       # the byte order set for a group is the first servo's

    def _has_sync_read(self, ids: list[int]) -> bool:
        # SCS (big-endian) models have no sync read: one read per servo.
        return all(self.spec(i).byteorder == "little" for i in ids)

    def _action(self, servo_id: int | None) -> None:
        target = BROADCAST_ID if servo_id is None else servo_id
        self._guarded(servo_id, lambda port: _COMM.check(self.packets.action(port, target),
                                                         servo_id))

    # -- reboot, and EEPROM writes that last ---------------------------------------------------

    @property
    def can_reboot(self) -> bool:
        return True

    def _reboot(self, servo_id: int) -> None:
        # Feetech's protocol ("Restart instruction") documents no status frame: the servo
        # restarts (about 1.8 s) instead of answering, so nothing is waited for.
        def exchange(port):
            packet = [0, 0, servo_id, 2, _INST_REBOOT, 0]
            _COMM.check(self.packets.txPacket(port, packet), servo_id)

        self._guarded(servo_id, exchange)

    def change_id(self, servo_id: int, new_id: int) -> None:
        """Give the servo at ``servo_id`` the id ``new_id``, kept over power-off (Lock is
        cleared for the write and set again at the new id)."""
        self.write(servo_id, "Lock", 0)
        try:
            super().change_id(servo_id, new_id)
        except BaseException:
            try:
                self.write(servo_id, "Lock", 1)
            except Exception:  # noqa: BLE001 - the first error is the one to report
                pass
            raise
        self.write(new_id, "Lock", 1)

    def change_baud(self, servo_id: int, bps: int) -> None:
        """Set the servo's baud rate, kept over power-off. Lock stays 0 (EEPROM writes
        persist) because the servo no longer hears this rate; reopen the bus at ``bps``."""
        self._check_baud(int(bps))
        self.write(servo_id, "Lock", 0)
        super().change_baud(servo_id, bps)
