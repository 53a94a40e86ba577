"""The typed data every control table is made of: :class:`Register`, :class:`ModelSpec`,
the value encodings, and the checks that run when a table is built (at import).

The encodings of register values (unsigned, two's complement, Feetech sign-magnitude) are pure
functions here because they are part of what a table *means*; wire framing (headers, CRC,
checksums) is not: the drivers and the simulator each do that on their own, so a framing bug
cannot cancel itself out.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType
from typing import Iterable, Literal, Mapping

from .actuator import Actuator

PROTOCOLS = ("dxl2", "dxl1", "feetech")
# Servo families: servos of one family share a table layout and the rules their firmware
# enforces (x: DYNAMIXEL X series and MX(2.0); xl320; ax: DYNAMIXEL Protocol 1.0 AX; sts:
# Feetech STS/SMS; scs: Feetech SCS).
FAMILIES = ("x", "xl320", "ax", "sts", "scs")
DEFAULT_FAMILIES = MappingProxyType({"dxl2": "x", "dxl1": "ax", "feetech": "sts"})
ENCODINGS = ("unsigned", "signed", "sign-magnitude")
#: the order of a multi-byte item's bytes (``int.to_bytes``'s names)
ByteOrder = Literal["little", "big"]
ACCESSES = ("R", "RW")

# Hardware fault names, shared by every protocol; which bit each one is depends on the protocol
# (ModelSpec.fault_bits). WORDS is what a status or an error message prints.
FAULT_WORDS = MappingProxyType({
    "voltage": "input voltage out of range",
    "angle": "goal outside the angle limits",
    "overheating": "overheating",
    "range": "command out of range",
    "checksum": "bad instruction checksum",
    "overload": "overload",
    "instruction": "bad instruction",
    "encoder": "motor encoder fault",
    "shock": "electrical shock",
    "sensor": "angle sensor fault",
    "overcurrent": "over-current",
})


# --- value encodings: pure functions, ValueError instead of wrapping ----------------------------

def encode_sign_magnitude(value: int, sign_bit: int) -> int:
    """Feetech sign-magnitude: |value| in the bits below ``sign_bit``, the sign in ``sign_bit``.

    >>> hex(encode_sign_magnitude(-300, 15)), hex(encode_sign_magnitude(-1000, 11))
    ('0x812c', '0xbe8')
    """
    value = int(value)
    magnitude = abs(value)
    if magnitude >= 1 << sign_bit:
        raise ValueError(f"{value} does not fit in sign-magnitude with the sign at bit {sign_bit}")
    return magnitude | (1 << sign_bit) if value < 0 else magnitude


def decode_sign_magnitude(raw: int, sign_bit: int) -> int:
    """Inverse of :func:`encode_sign_magnitude`; bits above the sign bit are an error."""
    raw = int(raw)
    if raw < 0 or raw >> (sign_bit + 1):
        raise ValueError(f"raw value {raw:#x} has bits above the sign bit {sign_bit}")
    magnitude = raw & ((1 << sign_bit) - 1)
    return -magnitude if raw & (1 << sign_bit) else magnitude


@dataclass(frozen=True)
class Register:
    """One control-table item.

    ``encoding`` is ``"unsigned"``, ``"signed"`` (two's complement of the item's own width) or
    ``"sign-magnitude"`` (``sign_bit`` says where the sign is). ``default`` is the power-on
    value (``None``: set from the servo's state at power-on, e.g. a goal = the present position).
    ``minimum``/``maximum``/``choices`` are the values the servo accepts. A physical value is
    ``raw * scale`` in ``unit``.
    """

    name: str
    address: int
    size: int
    encoding: str = "unsigned"
    access: str = "RW"
    default: int | None = 0
    minimum: int | None = None
    maximum: int | None = None
    choices: tuple[int, ...] | None = None
    sign_bit: int | None = None
    unit: str = ""
    scale: float = 1.0

    def __post_init__(self) -> None:
        if self.size not in (1, 2, 4):
            raise ValueError(f"{self.name}: size must be 1, 2 or 4, not {self.size}")
        if self.encoding not in ENCODINGS:
            raise ValueError(f"{self.name}: encoding must be one of {ENCODINGS}")
        if self.access not in ACCESSES:
            raise ValueError(f"{self.name}: access must be one of {ACCESSES}")
        if (self.encoding == "sign-magnitude") != (self.sign_bit is not None):
            raise ValueError(f"{self.name}: sign_bit is required for sign-magnitude, only there")
        if self.sign_bit is not None and not 0 < self.sign_bit < 8 * self.size:
            raise ValueError(f"{self.name}: sign bit {self.sign_bit} outside {self.size} bytes")

    @property
    def end(self) -> int:
        """First address after the item."""
        return self.address + self.size

    @property
    def writable(self) -> bool:
        return self.access == "RW"

    @cached_property
    def value_range(self) -> tuple[int, int]:
        """Smallest and largest value the encoding can represent."""
        bits = 8 * self.size
        if self.encoding == "unsigned":
            return 0, (1 << bits) - 1
        if self.encoding == "signed":
            return -(1 << (bits - 1)), (1 << (bits - 1)) - 1
        top = (1 << self._sign_bit) - 1
        return -top, top

    @cached_property
    def _sign_bit(self) -> int:
        # a sign-magnitude item always has one (checked when the table is built)
        assert self.sign_bit is not None, self.name
        return self.sign_bit

    def accepts(self, value: int) -> bool:
        """Whether the servo accepts ``value`` (range and choices; limits in other items
        such as the position limits are the caller's business)."""
        if self.choices is not None and value not in self.choices:
            return False
        if self.minimum is not None and value < self.minimum:
            return False
        if self.maximum is not None and value > self.maximum:
            return False
        return True

    def to_raw(self, value: int) -> int:
        """The unsigned integer the item holds for ``value``; ValueError when it cannot."""
        value = int(value)
        low, high = self.value_range
        if not low <= value <= high:
            raise ValueError(f"{self.name}: {value} outside {low}..{high} ({self.encoding}, "
                             f"{self.size} byte{'s' if self.size > 1 else ''})")
        if self.encoding == "sign-magnitude":
            return encode_sign_magnitude(value, self._sign_bit)
        return value & ((1 << (8 * self.size)) - 1)

    def from_raw(self, raw: int) -> int:
        """Inverse of :meth:`to_raw`."""
        raw = int(raw)
        if not 0 <= raw < 1 << (8 * self.size):
            raise ValueError(f"{self.name}: raw {raw} does not fit in {self.size} bytes")
        if self.encoding == "signed" and raw >> (8 * self.size - 1):
            return raw - (1 << (8 * self.size))
        if self.encoding == "sign-magnitude":
            return decode_sign_magnitude(raw, self._sign_bit)
        return raw

    def encode(self, value: int, byteorder: ByteOrder = "little") -> bytes:
        return self.to_raw(value).to_bytes(self.size, byteorder)

    def decode(self, data: bytes | bytearray | Iterable[int],
               byteorder: ByteOrder = "little") -> int:
        data = bytes(data)
        if len(data) != self.size:
            raise ValueError(f"{self.name}: expected {self.size} bytes, got {len(data)}")
        return self.from_raw(int.from_bytes(data, byteorder))

    def to_physical(self, value: int) -> float:
        """``value`` (decoded) in ``unit``."""
        return value * self.scale


@dataclass(frozen=True)
class ModelSpec:
    """Everything servokin knows about one servo model.

    Positions: ``positions`` distinct ticks ``min_tick..max_tick`` cover ``range_deg``
    (4096 over 360° for X series and STS3215, 1024 over 300° for AX-12A); ``center_tick`` is
    the middle. Velocity registers count ``velocity_unit_rpm`` per unit, acceleration registers
    ``acceleration_unit_deg_s2`` per unit; ``max_speed_rpm`` is the no-load speed at
    ``nominal_voltage`` (what a move runs at when no speed is set). EEPROM is the address range
    ``0..eeprom_size-1``; the table image is ``memory_size`` bytes. ``family`` (one of
    :data:`FAMILIES`) says which firmware rules the model follows. ``baud_codes`` maps the
    Baud_Rate item's values to bits per second. ``fault_bits`` names the bits of the hardware
    error byte (Hardware_Error_Status on X/STS, the status error flags on AX). ``actuator``
    holds the motor's figures (:mod:`~servokin.servos.actuator`) where they are known.
    """

    name: str
    protocol: str
    model_number: int
    firmware: int
    byteorder: ByteOrder
    positions: int
    range_deg: float
    center_tick: int
    min_tick: int
    max_tick: int
    velocity_unit_rpm: float
    acceleration_unit_deg_s2: float | None
    max_speed_rpm: float
    nominal_voltage: float
    eeprom_size: int
    memory_size: int
    baud_codes: tuple[tuple[int, int], ...]
    fault_bits: tuple[tuple[str, int], ...]
    table: tuple[Register, ...]
    datasheet: str = ""
    family: str = ""
    #: the motor, gearbox and loop figures (stall torque, friction, ...); None: not known
    actuator: Actuator | None = None

    def __post_init__(self) -> None:
        if self.protocol not in PROTOCOLS:
            raise ValueError(f"{self.name}: protocol must be one of {PROTOCOLS}")
        if not self.family:
            object.__setattr__(self, "family", DEFAULT_FAMILIES[self.protocol])
        if self.family not in FAMILIES:
            raise ValueError(f"{self.name}: family must be one of {', '.join(FAMILIES)}")
        if self.byteorder not in ("little", "big"):
            raise ValueError(f"{self.name}: byteorder must be 'little' or 'big'")
        names: set[str] = set()
        taken: dict[int, str] = {}
        for reg in self.table:
            if reg.name in names:
                raise ValueError(f"{self.name}: register {reg.name} listed twice")
            names.add(reg.name)
            if reg.end > self.memory_size:
                raise ValueError(f"{self.name}: {reg.name} ends beyond the table image")
            for address in range(reg.address, reg.end):
                if address in taken:
                    raise ValueError(f"{self.name}: {reg.name} overlaps {taken[address]}")
                taken[address] = reg.name
        for required in ("Model_Number", "Firmware_Version", "ID", "Baud_Rate", "Torque_Enable",
                         "Goal_Position", "Present_Position", "Status_Return_Level"):
            if required not in names:
                raise ValueError(f"{self.name}: table lacks {required}")

    # -- lookups ---------------------------------------------------------------------------

    @cached_property
    def registers(self) -> Mapping[str, Register]:
        """Name -> Register, in address order."""
        return MappingProxyType({r.name: r for r in sorted(self.table, key=lambda r: r.address)})

    @cached_property
    def _by_address(self) -> Mapping[int, Register]:
        return MappingProxyType({r.address: r for r in self.table})

    def register(self, name: str) -> Register:
        try:
            return self.registers[name]
        except KeyError:
            raise KeyError(f"{self.name} has no register {name!r}; it has: "
                           + ", ".join(self.registers)) from None

    def __contains__(self, name: object) -> bool:
        return name in self.registers

    def register_at(self, address: int) -> Register | None:
        """The register that starts at ``address``, or None."""
        return self._by_address.get(address)

    def is_eeprom(self, register: Register | str) -> bool:
        reg = self.register(register) if isinstance(register, str) else register
        return reg.address < self.eeprom_size

    # -- positions and units ---------------------------------------------------------------

    @property
    def ticks_per_rev(self) -> float:
        """Ticks in a full turn (4096.0; 1228.8 for AX-12A, whose 1024 ticks span 300°)."""
        return self.positions * 360.0 / self.range_deg

    @property
    def deg_per_tick(self) -> float:
        return self.range_deg / self.positions

    def velocity_to_ticks_s(self, units: float) -> float:
        """A velocity register value in ticks per second."""
        return units * self.velocity_unit_rpm / 60.0 * self.ticks_per_rev

    @property
    def max_speed_ticks_s(self) -> float:
        return self.max_speed_rpm / 60.0 * self.ticks_per_rev

    # -- baud rates ------------------------------------------------------------------------

    @cached_property
    def baud_table(self) -> Mapping[int, int]:
        """Baud_Rate value -> bits per second (the documented codes)."""
        return MappingProxyType(dict(self.baud_codes))

    def baud_rate(self, code: int) -> int:
        """Bits per second for a Baud_Rate value. Protocol 1.0 servos accept any value
        (2,000,000 / (code + 1)); the documented codes give their nominal rate."""
        if code in self.baud_table:
            return self.baud_table[code]
        if self.protocol == "dxl1" and 0 <= code <= 254:
            return round(2_000_000 / (code + 1))
        raise ValueError(f"{self.name}: baud code {code} is not defined; codes: "
                         + ", ".join(f"{c}={b}" for c, b in self.baud_codes))

    def baud_code(self, bps: int) -> int:
        """The Baud_Rate value for ``bps`` (a documented rate)."""
        for code, rate in self.baud_codes:
            if rate == bps:
                return code
        raise ValueError(f"{self.name} cannot run at {bps} bps; it can: "
                         + ", ".join(str(b) for _, b in self.baud_codes))

    # -- hardware faults -------------------------------------------------------------------

    @cached_property
    def fault_table(self) -> Mapping[str, int]:
        """Fault name -> bit number."""
        return MappingProxyType(dict(self.fault_bits))

    def fault_mask(self, names: Iterable[str]) -> int:
        mask = 0
        for name in names:
            if name not in self.fault_table:
                raise ValueError(f"{self.name} has no fault {name!r}; it has: "
                                 + ", ".join(self.fault_table))
            mask |= 1 << self.fault_table[name]
        return mask

    def fault_names(self, bits: int) -> tuple[str, ...]:
        """The fault names of the bits set in ``bits``, in bit order (unknown bits: "bit N")."""
        known = {bit: name for name, bit in self.fault_bits}
        return tuple(known.get(bit, f"bit {bit}") for bit in range(8) if bits >> bit & 1)

    def fault_words(self, bits: int) -> tuple[str, ...]:
        """Like :meth:`fault_names`, in words for people."""
        return tuple(FAULT_WORDS.get(name, name) for name in self.fault_names(bits))


def table_rows(*rows: tuple, **common) -> tuple[Register, ...]:
    """Registers from compact rows ``(name, address, size, access, default[, extra])``, where
    ``extra`` is a dict of further :class:`Register` fields; ``common`` applies to every row."""
    out = []
    for row in rows:
        name, address, size, access, default, *rest = row
        extra = dict(rest[0]) if rest else {}
        out.append(Register(name, address, size, access=access, default=default,
                            **{**common, **extra}))
    return tuple(out)




def variant(spec: ModelSpec, **changes) -> ModelSpec:
    """A copy of ``spec`` with some fields changed (e.g. ``name``, ``model_number``,
    ``firmware``); a simulated servo of the copy reports its ``model_number`` and
    ``firmware``."""
    return dataclasses.replace(spec, **changes)
