"""Faults injected into a simulated bus, on demand and seeded, each kind counted.

Per reply packet (a sync read has one per servo): ``drop`` (probability: the reply never comes),
``corrupt`` (probability: one byte of it is changed), ``late`` (probability: it comes
``late_ms`` milliseconds late, after the host has given up; the Feetech SDK then takes it as
the answer to its next request). Per instruction: ``echo`` (the adapter returns the host's own
bytes first, as half-duplex adapters without echo cancellation do). Per bus: ``unplug_after``
(the port vanishes after that many transactions) and ``hw_errors`` (a hardware fault latched in
a servo at the start, or after a number of transactions).

Not a fault but the adapter's nature: ``latency_ms`` delays every reply (a USB adapter whose
latency timer is 16 ms, the FTDI default, makes every read take about that long); it is not
counted.

Counters (:attr:`FaultInjector.counts`): ``drop``, ``corrupt``, ``late``, ``echo``,
``hw-error``, ``unplug``.
"""

from __future__ import annotations

import os
import random
from dataclasses import dataclass, field

FAULT_COUNTERS = ("drop", "corrupt", "late", "echo", "hw-error", "unplug")


@dataclass(frozen=True)
class HardwareErrorPlan:
    """Latch fault ``kind`` (``"overload"``, ``"overheating"``, ...) in the servo at
    ``servo_id`` once ``after`` transactions have been served (0: from the start)."""

    servo_id: int
    kind: str
    after: int = 0


@dataclass(frozen=True)
class FaultConfig:
    drop: float = 0.0
    corrupt: float = 0.0
    late: float = 0.0
    late_ms: float = 50.0
    unplug_after: int | None = None
    echo: bool = False
    hw_errors: tuple[HardwareErrorPlan, ...] = ()
    seed: int | None = None
    latency_ms: float = 0.0

    def __post_init__(self) -> None:
        for name in ("drop", "corrupt", "late"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} is a probability between 0 and 1, not {value}")
        if self.late_ms < 0:
            raise ValueError(f"late-ms must not be negative, not {self.late_ms}")
        if self.latency_ms < 0:
            raise ValueError(f"latency-ms must not be negative, not {self.latency_ms}")
        if self.unplug_after is not None and self.unplug_after < 0:
            raise ValueError(f"unplug-after must not be negative, not {self.unplug_after}")


@dataclass
class FaultInjector:
    """Applies a :class:`FaultConfig` with its own random generator. ``seed`` is the seed
    actually used (drawn at random when the config has none), so any run can be repeated."""

    config: FaultConfig = field(default_factory=FaultConfig)

    def __post_init__(self) -> None:
        self.seed = (self.config.seed if self.config.seed is not None
                     else int.from_bytes(os.urandom(4), "little"))
        self._rng = random.Random(self.seed)
        self.counts = {name: 0 for name in FAULT_COUNTERS}
        self._hw_pending = sorted(self.config.hw_errors, key=lambda plan: plan.after)
        c = self.config
        self._per_reply = c.drop > 0 or c.corrupt > 0 or c.late > 0 or c.latency_ms > 0
        self._unplug_after = c.unplug_after

    def due_hw_errors(self, transactions: int) -> list[HardwareErrorPlan]:
        """The hardware errors to latch now that ``transactions`` have been served."""
        due = [plan for plan in self._hw_pending if plan.after <= transactions]
        if due:
            self._hw_pending = [plan for plan in self._hw_pending if plan.after > transactions]
        return due

    def unplug_now(self, transactions: int) -> bool:
        """True once, when the adapter is to vanish after ``transactions``."""
        after = self._unplug_after
        if after is not None and transactions >= after:
            self._unplug_after = None
            return True
        return False

    def shape(self, reply: bytes) -> tuple[float, bytes] | None:
        """(delay in seconds, bytes) for one reply packet, or None when it is dropped."""
        if not self._per_reply:
            return 0.0, reply
        c = self.config
        rng = self._rng
        if c.drop and rng.random() < c.drop:
            self.counts["drop"] += 1
            return None
        if c.corrupt and reply and rng.random() < c.corrupt:
            self.counts["corrupt"] += 1
            data = bytearray(reply)
            data[rng.randrange(len(data))] ^= rng.randrange(1, 256)
            reply = bytes(data)
        delay = c.latency_ms / 1000.0
        if c.late and rng.random() < c.late:
            self.counts["late"] += 1
            delay += c.late_ms / 1000.0
        return delay, reply
