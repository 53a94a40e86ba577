"""A simulated bus: servos on one wire, the protocol engine they speak, the faults injected.

    bus = SimBus("dxl2", [SimServo(tables.XL430_W250, i) for i in (1, 2, 3)])
    chunks = bus.transact(instruction_bytes)    # [(delay_s, reply_bytes), ...]
    deliveries = bus.exchange(instruction_bytes, time.monotonic())   # with the wire's times

The transports (the ``sim://`` port, the pty bridge) feed it the host's bytes through
:meth:`SimBus.exchange` and deliver the replies when it says; tests reach the servos through
``bus.servo(id)`` and the counters through ``bus.counts``.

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
* Secondary ID (ROBOTIS e-Manual, X series control table, "Secondary(Shadow) ID" (12)): a
  servo whose Secondary_ID holds N (0..252) also carries out writes, registered writes and
  Actions addressed to id N, and the entries for N of a Sync or Bulk Write, without ever
  replying, and only in its RAM area (an EEPROM write through N is ignored); its own ID comes
  first. Reads and pings through N get nothing from it. What the e-Manual does not say
  (reboot, factory reset, clear, backup through N) it does not do here.
* A partial packet left without its end for more than 50 ms is discarded (servos resync on
  the inter-byte gap).
* Wire time (``wire_timing``): the line carries 10 bits per byte (8N1) at the host's rate, one
  sender at a time. A request goes out once the line is free (the bytes written before it
  first); each servo that answers waits its Return Delay Time after the end of what it heard
  (the request, or in a Sync/Bulk Read the previous servo's reply), then sends its reply. A
  reply is delivered whole when its last byte has arrived; a Fast Sync Read's one combined
  packet waits one Return Delay Time. Without ``wire_timing`` replies are delivered at once
  (the transports still use the wire's times to decide what a flush of the host's input
  discards: what has arrived).
"""

from __future__ import annotations

import time
from typing import Iterable, NamedTuple

from .faults import FaultConfig, FaultInjector
from .servo import Refused, SimServo

BAUD_TOLERANCE = 0.03
_STALE_PARTIAL_S = 0.05
BITS_PER_BYTE = 10                 # 8N1: start bit, 8 data bits, stop bit
SECONDARY_ID_OFF = 253             # Secondary_ID 253..255: the function is off


class PortVanished(Exception):
    """The simulated adapter was unplugged (``unplug-after``)."""


class Delivery(NamedTuple):
    """One reply packet on its way to the host (times in ``time.monotonic()`` seconds).

    ``arrives_s``: when its last byte reaches the host's adapter on the wire (plus any delay a
    fault or the adapter's latency adds). ``readable_s``: when the transport hands it to the
    host: ``arrives_s`` with wire timing; without, at once (or after the fault's delay)."""

    readable_s: float
    arrives_s: float
    data: bytes


class SimBus:
    """Servos, one protocol engine (``"dxl2"``, ``"dxl1"``, ``"feetech"``) and faults.

    ``host_baud`` is the rate the host's port is set to; the transports keep it up to date.
    ``wire_timing``: replies are delivered no earlier than real servos' would be (see the
    module's notes); off, they are delivered at once.
    """

    def __init__(self, protocol: str, servos: Iterable[SimServo] = (), *,
                 faults: FaultConfig | None = None, host_baud: int = 1_000_000,
                 name: str | None = None, wire_timing: bool = False) -> None:
        from .engines import make_engine

        self.protocol = protocol
        self.engine = make_engine(protocol)
        self.servos: list[SimServo] = []
        for servo in servos:
            self.add(servo)
        self.faults = FaultInjector(faults or FaultConfig())
        self.host_baud = host_baud
        self.name = name
        self.wire_timing = wire_timing
        self._line_free_s = 0.0           # when the last byte scheduled on the wire has gone
        self.unplugged = False
        self.transactions = 0
        self.bytes_in = 0
        self.bytes_out = 0
        self.collisions = 0
        #: replies (wire timing on) that the transport could hand over only after their time
        #: on the wire, because the simulator's own compute ran past it: a real servo works
        #: in parallel with the host, so a non-zero count means the simulator made them late
        self.late_by_compute = 0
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
        host = self.host_baud
        return [s for s in self.servos if s.id == servo_id
                and abs(host - s.baud) <= BAUD_TOLERANCE * s.baud]     # self.hears(s), inlined

    def listening(self) -> dict[int, list[SimServo]]:
        """The servos that understand the host at its present rate, by id (in bus order at
        one id): who takes part in a group instruction, as they stand when it arrives (a
        servo that a sync write gives another id takes no second part of the same packet)."""
        host = self.host_baud
        by_id: dict[int, list[SimServo]] = {}
        for servo in self.servos:
            rate = servo.baud
            if abs(host - rate) <= BAUD_TOLERANCE * rate:
                by_id.setdefault(servo.id, []).append(servo)
        return by_id

    def shadows(self, servo_id: int) -> list[SimServo]:
        """The servos that follow ``servo_id`` through their Secondary ID and understand the
        host (see the module's notes); never one whose own id it is."""
        if servo_id >= SECONDARY_ID_OFF:
            return []
        host = self.host_baud
        return [s for s in self.servos if s.id != servo_id and "Secondary_ID" in s.spec
                and s.image_value("Secondary_ID") == servo_id
                and abs(host - s.baud) <= BAUD_TOLERANCE * s.baud]

    def shadow_write(self, servo_id: int, address: int, data: bytes, *,
                     registered: bool = False) -> None:
        """What a (registered) write addressed to ``servo_id`` does to the servos that follow
        it: stored in RAM where they accept it, silently; nothing in EEPROM."""
        for servo in self.shadows(servo_id):
            if address < servo.spec.eeprom_size:
                continue
            try:
                if registered:
                    servo.reg_write(address, data)
                else:
                    servo.write_bytes(address, data)
            except Refused:
                pass

    def shadow_action(self, servo_id: int) -> None:
        """An Action addressed to ``servo_id``: the servos that follow it carry out what they
        have registered, silently."""
        for servo in self.shadows(servo_id):
            servo.action()

    def hearing(self) -> list[SimServo]:
        """Every servo that understands the host, in id order (stable for equal ids)."""
        return sorted((s for s in self.servos if self.hears(s)), key=lambda s: s.id)

    # -- the wire --------------------------------------------------------------------------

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

    def _replier_delay_s(self, reply: bytes) -> float:
        """The Return Delay Time of the servo that sends ``reply`` (read from its id byte;
        for a Fast Sync Read's packet, id FE, the longest of the servos on the line)."""
        at = 4 if self.protocol == "dxl2" else 2
        servos = self.listeners(reply[at]) if len(reply) > at else []
        return max((s.return_delay_s for s in servos or self.hearing()), default=0.0)

    def _serve(self, data: bytes, now: float) -> list[tuple[float, bytes, float | None]]:
        """(fault delay, bytes, the sender's return delay or None for an echo) per chunk;
        ``now`` is when the bytes came (the inter-byte gap is measured between arrivals, not
        between the moments a busy transport gets round to them)."""
        if self.unplugged:
            raise PortVanished("the simulated adapter was unplugged")
        if self._rx and now - self._rx_time > _STALE_PARTIAL_S:
            self._rx.clear()
        self._rx_time = now
        self._rx += data
        self.bytes_in += len(data)
        out: list[tuple[float, bytes, float | None]] = []
        echo = self.faults.config.echo
        for packet in self.engine.extract(self._rx):
            self.transactions += 1
            if echo:
                self.faults.counts["echo"] += 1
                out.append((0.0, packet.raw, None))
            self.instruction_heard()
            for reply in self.engine.execute(packet, self):
                return_delay_s = self._replier_delay_s(reply)
                shaped = self.faults.shape(reply)
                if shaped is not None:
                    out.append((*shaped, return_delay_s))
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

    def transact(self, data: bytes) -> list[tuple[float, bytes]]:
        """Feed the host's bytes; return what comes back as (delay in seconds, bytes) chunks,
        in order. Raises :class:`PortVanished` once the adapter is unplugged."""
        return [(delay, chunk) for delay, chunk, _ in self._serve(data, time.monotonic())]

    def exchange(self, data: bytes, now: float) -> list[Delivery]:
        """Feed the host's bytes, handed to the adapter at ``now`` (``time.monotonic()``);
        return the replies with their times on the wire, in order.

        Raises :class:`PortVanished` once the adapter is unplugged."""
        chunks = self._serve(data, now)
        byte_s = BITS_PER_BYTE / self.host_baud
        start = max(now, self._line_free_s) if self.wire_timing else now
        sent = start + len(data) * byte_s          # the request's last byte is out
        line = sent
        out = []
        for delay, chunk, return_delay_s in chunks:
            if return_delay_s is None:             # an echo comes back as it goes out
                arrives = sent
            else:
                line += return_delay_s + len(chunk) * byte_s
                arrives = line
            if self.wire_timing:
                out.append(Delivery(arrives + delay, arrives + delay, chunk))
            else:
                out.append(Delivery(now + delay, arrives + delay, chunk))
        if self.wire_timing:
            self._line_free_s = line
        return out

    def plug_in(self) -> None:
        """Plug the adapter back in after ``unplug-after`` fired (the servos kept their state)."""
        self.unplugged = False
        self._rx.clear()
        self._line_free_s = 0.0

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
                f"host_baud={self.host_baud}, wire_timing={self.wire_timing})")
