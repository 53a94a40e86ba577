"""A simulated bus: servos on one wire, the protocol engine they speak, the faults injected.

    bus = SimBus("dxl2", [SimServo(tables.XL430_W250, i) for i in (1, 2, 3)])
    chunks = bus.transact(instruction_bytes)    # [(delay_s, reply_bytes), ...]

The transports (the ``sim://`` port, the pty bridge) feed it the host's bytes and deliver the
chunks it returns; tests reach the servos through ``bus.servo(id)`` and the counters through
``bus.counts``.

What the wire does, and how it is simulated:

* Baud rate: a servo hears the host only when their rates differ by at most 3 % (what a UART
  tolerates); otherwise it sees noise and does not answer. (It does not answer garbage: a
  mismatched servo simply never answers, which is what scanning at the wrong rate shows.)
* Several servos at one id (new servos all ship as id 1): each of them carries out what is
  addressed to that id, and their replies go out at the same moment and collide. The host
  receives the bytewise AND of the replies (a 0 bit driven by either side wins on the line;
  the longer reply's tail comes through alone). Identical replies (a ping of identical servos)
  therefore arrive intact; different ones (positions, ids) arrive corrupt, so the SDK reports
  a bad CRC/checksum. Each collision is counted (``counts["collision"]``).
* A partial packet left without its end for more than 50 ms is discarded (servos resync on
  the inter-byte gap).
"""

from __future__ import annotations

import time
from typing import Iterable

from .faults import FaultConfig, FaultInjector
from .servo import SimServo

BAUD_TOLERANCE = 0.03
_STALE_PARTIAL_S = 0.05


class PortVanished(Exception):
    """The simulated adapter was unplugged (``unplug-after``)."""


class SimBus:
    """Servos, one protocol engine (``"dxl2"``, ``"dxl1"``, ``"feetech"``) and faults.

    ``host_baud`` is the rate the host's port is set to; the transports keep it up to date.
    """

    def __init__(self, protocol: str, servos: Iterable[SimServo] = (), *,
                 faults: FaultConfig | None = None, host_baud: int = 1_000_000,
                 name: str | None = None) -> None:
        from .engines import make_engine

        self.protocol = protocol
        self.engine = make_engine(protocol)
        self.servos: list[SimServo] = []
        for servo in servos:
            self.add(servo)
        self.faults = FaultInjector(faults or FaultConfig())
        self.host_baud = host_baud
        self.name = name
        self.unplugged = False
        self.transactions = 0
        self.bytes_in = 0
        self.bytes_out = 0
        self.collisions = 0
        self.anomalies: dict[str, int] = {}
        self._rx = bytearray()
        self._rx_time = 0.0
        self._apply_hw_errors()
        if self.faults.unplug_now(0):
            self.faults.counts["unplug"] += 1
            self.unplugged = True

    # -- servos ----------------------------------------------------------------------------

    def add(self, servo: SimServo) -> SimServo:
        if servo.spec.protocol != self.protocol:
            raise ValueError(f"{servo.spec.name} speaks {servo.spec.protocol}, "
                             f"this bus {self.protocol}")
        self.servos.append(servo)
        return servo

    def remove(self, servo: SimServo) -> None:
        self.servos.remove(servo)

    def servo(self, servo_id: int) -> SimServo:
        """The (first) servo at ``servo_id``."""
        for servo in self.servos:
            if servo.id == servo_id:
                return servo
        raise KeyError(f"no simulated servo at id {servo_id}; ids: "
                       + ", ".join(str(s.id) for s in self.servos))

    def servos_at(self, servo_id: int) -> list[SimServo]:
        return [servo for servo in self.servos if servo.id == servo_id]

    @property
    def ids(self) -> list[int]:
        return [servo.id for servo in self.servos]

    def hears(self, servo: SimServo) -> bool:
        rate = servo.baud
        return abs(self.host_baud - rate) <= BAUD_TOLERANCE * rate

    def listeners(self, servo_id: int) -> list[SimServo]:
        """The servos at ``servo_id`` that understand the host at its present rate."""
        return [s for s in self.servos if s.id == servo_id and self.hears(s)]

    def hearing(self) -> list[SimServo]:
        """Every servo that understands the host, in id order (stable for equal ids)."""
        return sorted((s for s in self.servos if self.hears(s)), key=lambda s: s.id)

    # -- the wire --------------------------------------------------------------------------

    @property
    def return_delay_s(self) -> float:
        """The longest Return Delay Time of the servos, in seconds (how long a reply takes
        to start after its instruction)."""
        return max((servo.return_delay_s for servo in self.servos), default=0.0)

    def collide(self, replies: list[bytes]) -> bytes:
        """What the host receives when ``replies`` go out at the same moment."""
        if len(replies) == 1:
            return replies[0]
        self.collisions += 1
        merged = bytearray(b"\xff" * max(len(r) for r in replies))
        for reply in replies:
            for i, byte in enumerate(reply):
                merged[i] &= byte
        return bytes(merged)

    def note(self, anomaly: str) -> None:
        self.anomalies[anomaly] = self.anomalies.get(anomaly, 0) + 1

    def transact(self, data: bytes) -> list[tuple[float, bytes]]:
        """Feed the host's bytes; return what comes back as (delay in seconds, bytes) chunks,
        in order. Raises :class:`PortVanished` once the adapter is unplugged."""
        if self.unplugged:
            raise PortVanished("the simulated adapter was unplugged")
        now = time.monotonic()
        if self._rx and now - self._rx_time > _STALE_PARTIAL_S:
            self._rx.clear()
        self._rx_time = now
        self._rx += data
        self.bytes_in += len(data)
        out: list[tuple[float, bytes]] = []
        echo = self.faults.config.echo
        for packet in self.engine.extract(self._rx):
            self.transactions += 1
            if echo:
                self.faults.counts["echo"] += 1
                out.append((0.0, packet.raw))
            self.instruction_heard()
            for reply in self.engine.execute(packet, self):
                shaped = self.faults.shape(reply)
                if shaped is not None:
                    out.append(shaped)
                    self.bytes_out += len(shaped[1])
            self._apply_hw_errors()
            if self.faults.unplug_now(self.transactions):
                self.faults.counts["unplug"] += 1
                self.unplugged = True
                break
        return out

    def instruction_heard(self) -> None:
        """An instruction packet went out on the wire: every servo that understands the host
        received it (what their Bus Watchdog counts)."""
        for servo in self.servos:
            if self.hears(servo):
                servo.heard_packet()

    def plug_in(self) -> None:
        """Plug the adapter back in after ``unplug-after`` fired (the servos kept their state)."""
        self.unplugged = False
        self._rx.clear()

    def _apply_hw_errors(self) -> None:
        for plan in self.faults.due_hw_errors(self.transactions):
            for servo in self.servos_at(plan.servo_id):
                servo.inject_fault(plan.kind)
                self.faults.counts["hw-error"] += 1

    @property
    def counts(self) -> dict[str, int]:
        """Fault counters plus ``transactions``, ``collision``, ``bytes-in``, ``bytes-out``."""
        return {**self.faults.counts, "collision": self.collisions,
                "transactions": self.transactions, "bytes-in": self.bytes_in,
                "bytes-out": self.bytes_out}

    def __repr__(self) -> str:
        return (f"SimBus({self.protocol!r}, servos={self.servos!r}, "
                f"host_baud={self.host_baud})")
