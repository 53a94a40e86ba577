"""The words of one bus transaction: how a primitive reports a failure worth retrying
(:class:`TransientFault`) or a servo's refusal (:class:`Refused`), a split sync read still to
be collected (:class:`PendingRead`) and a sync write framed ahead (:class:`PreparedWrite`).
Re-exported by :mod:`servokin.buses.interface`."""

from __future__ import annotations

from typing import Callable, NamedTuple

from .. import servos


class TransientFault(Exception):
    """A transaction failed in a way worth retrying; ``cause`` says how, in words.
    ``servo_id`` names the servo that failed when the transaction addressed several (a sync
    read), so that the final error can name it."""

    def __init__(self, cause: str, *, servo_id: int | None = None) -> None:
        super().__init__(cause)
        self.cause = cause
        self.servo_id = servo_id


class PendingRead(NamedTuple):
    """A sync read whose request went out and whose reply is still to be collected.

    ``collect`` runs the first attempt's receiving half (None: nothing was sent, the whole
    read is done at the collect, as on a bus that cannot split it)."""

    reg: servos.Register
    ids: list[int]
    collect: Callable[[], dict[int, int]] | None


class PreparedWrite(NamedTuple):
    """A sync write checked and framed, not yet sent (:meth:`Bus.prepare_sync_write`).

    ``frame``: the bus's own form of the packet (:class:`~servokin.buses.sdk.SdkBus`: the
    bytes its SDK framed), or None where the bus frames it when it sends."""

    reg: servos.Register
    values: dict[int, int]
    frame: object


class Refused(Exception):
    """The servo answered, with an error status; ``cause`` says which, in words."""

    def __init__(self, cause: str) -> None:
        super().__init__(cause)
        self.cause = cause


def raising(fault: TransientFault) -> Callable[[], dict[int, int]]:
    """A collect that fails with ``fault`` (a split read whose request did not go out)."""
    def collect() -> dict[int, int]:
        raise fault
    return collect
