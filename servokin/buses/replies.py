"""Every reply checked against its request, for the drivers over the vendor SDKs.

The SDKs take any status packet from the right servo id as the answer, and slice the bytes
they want out of it: a late reply to another request of that servo (another length), or a
garbled one, would be data. :class:`ReplyChecks` (a part of :class:`~servokin.buses.sdk.
SdkBus`) keeps the last status packet the SDK decoded (:func:`recording_packet_handler`),
skips one that does not answer the request while the request's timeout lasts
(:meth:`ReplyChecks._receive`), and refuses values the register cannot hold.
"""

from __future__ import annotations

import functools
import time
from typing import Any, ClassVar, Literal, NamedTuple, cast

from .. import servos
from .interface import TransientFault
from .lateness import LateReplies

#: Status packets that do not answer the request (late replies to earlier ones) skipped
#: while waiting for the one that does, before the transaction counts as failed.
MAX_STRAY_REPLIES = 2


class ReplyLayout(NamedTuple):
    """Where a protocol's status packet keeps the servo id and the length field, and how
    many bytes the length counts beyond the parameters (error byte, checksum or CRC, and on
    Protocol 2.0 the instruction byte)."""

    id_at: int
    length_at: tuple[int, ...]      # little-endian bytes of the length field
    overhead: int


#: ROBOTIS e-Manual, Protocol 2.0, Status Packet: FF FF FD 00 ID LEN_L LEN_H 0x55 ERR P.. CRC CRC
P2_REPLY = ReplyLayout(id_at=4, length_at=(5, 6), overhead=4)
#: ROBOTIS e-Manual, Protocol 1.0, Status Packet (and Feetech's, the same frame):
#: FF FF ID LEN ERR P.. CHECKSUM
P1_REPLY = ReplyLayout(id_at=2, length_at=(3,), overhead=2)


@functools.cache
def recording_packet_handler(handler_class: type) -> type:
    """``handler_class`` (an SDK's packet handler) with the last status packet it decoded
    kept in ``last_reply`` (None after a failed one), so that the driver can check every
    reply against its request: the SDKs check only the id, and slice the data they were
    asked for out of any status packet that has it."""

    class Recording(handler_class):
        last_reply: list[int] | None = None

        def rxPacket(self, port, *args):   # noqa: N802 - the SDK's name
            packet, result = super().rxPacket(port, *args)
            self.last_reply = packet if result == 0 else None
            return packet, result

    Recording.__name__ = Recording.__qualname__ = "Recording" + handler_class.__name__
    return Recording



class ReplyChecks:
    """The reply checks of :class:`~servokin.buses.sdk.SdkBus` (workaround
    ``"reply-check"``): see the module docstring. The bus provides what is declared here."""

    _reply_checks: bool
    packets: Any
    _comm: ClassVar[Any]
    stats: dict[str, int]
    late_replies: LateReplies

    def _absorbed(self, fault: TransientFault) -> None:
        raise NotImplementedError      # the bus's (RegisterBus._absorbed)

    #: the status packet's layout (subclasses: :data:`P2_REPLY` or :data:`P1_REPLY`)
    _reply_layout: ReplyLayout = P1_REPLY

    def _receive(self, port, servo_id: int, params: int, what: str = "") -> tuple[list, int]:
        """The status packet from ``servo_id`` that answers the request just sent (its data
        and error byte): a packet that does not answer it (a late reply to an earlier
        request, its shape another's) is skipped and the wait goes on within the request's
        timeout, so that one stray reply costs no failed transaction, nor the retries and
        waits after one, which would feed the next."""
        stray: TransientFault | None = None
        for _ in range(1 + MAX_STRAY_REPLIES):
            data, result, error = self.packets.readRx(port, servo_id, params)
            self._comm.check(result, servo_id, what.strip())
            try:
                self._check_reply(servo_id, params, what)
            except TransientFault as fault:
                stray = fault
                self.stats["stray"] = self.stats.get("stray", 0) + 1
                self._absorbed(fault)
                self.late_replies.seen(time.time())
                continue
            return data, error
        assert stray is not None
        raise stray

    def _check_reply(self, servo_id: int, params: int, what: str = "") -> None:
        """Raise :class:`TransientFault` unless the status packet the SDK just decoded comes
        from ``servo_id`` and carries ``params`` bytes of parameters: anything else is a late
        or stray reply to another request (the SDKs take any status packet from the right id,
        and slice the bytes they want out of it). Called before the error byte is looked at,
        so that a hardware fault is believed only from a reply that answers its request."""
        if not self._reply_checks:
            return
        reply = getattr(self.packets, "last_reply", None)
        layout = self._reply_layout
        if reply is None or len(reply) <= max(layout.length_at):
            raise TransientFault(f"no complete status packet{what}", servo_id=servo_id)
        got_id = reply[layout.id_at]
        got = sum(reply[i] << (8 * k) for k, i in enumerate(layout.length_at)) - layout.overhead
        if got_id != servo_id or got != params:
            raise TransientFault(
                f"a reply that does not answer the request{what} (from id {got_id} with {got} "
                f"parameter bytes; servo {servo_id} was asked for {params}): a late or stray "
                "reply", servo_id=servo_id)
        self.late_replies.answered(servo_id)

    @classmethod
    def _decode(cls, servo_id: int, reg: servos.Register, data, byteorder: str,
                what: str = "") -> int:
        """The value of the bytes ``data`` read from ``reg`` (see :meth:`_value`); the
        callers have checked that there are ``reg.size`` of them."""
        order = cast(Literal["little", "big"], byteorder)
        return cls._value(servo_id, reg, int.from_bytes(bytes(data), order), what)

    @staticmethod
    def _value(servo_id: int, reg: servos.Register, raw: int, what: str = "") -> int:
        """The value of the raw ``raw`` read from ``reg``. Raw bits the register's encoding
        cannot hold (a sign-magnitude item with bits above its sign bit) are no reading a
        servo sends: a garbled or stray reply, a transient fault like an implausible value."""
        try:
            return reg.from_raw(raw)
        except ValueError as error:
            raise TransientFault(f"an undecodable {reg.name}{what} ({error}): a garbled or "
                                 "stray reply", servo_id=servo_id) from None

    def _check_plausible(self, servo_id: int, reg: servos.Register, value: int,
                         what: str = "") -> int:
        """``value`` when the model says a servo can hold it in ``reg``; else the reply is
        garbled or another request's (e.g. a Torque_Enable of 25): a transient fault."""
        if not self._reply_checks:
            return value
        stated = reg.minimum is not None or reg.maximum is not None or reg.choices is not None
        if stated and not reg.accepts(value):
            raise TransientFault(f"an implausible {reg.name} of {value}{what} (the model "
                                 "cannot hold it): a garbled or stray reply", servo_id=servo_id)
        return value
