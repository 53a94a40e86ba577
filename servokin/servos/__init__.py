"""Control tables as typed data, shared by the drivers and the simulator (and nothing else).

One frozen :class:`Register` per item, one :class:`ModelSpec` per servo model, with the
datasheet cited above each. The encodings of register values (unsigned, two's complement,
Feetech sign-magnitude) are pure functions here because they are part of what a table *means*;
wire framing (headers, CRC, checksums) is not: the drivers and the simulator each do that on
their own, so a framing bug cannot cancel itself out.

Register names are the same for the same thing on every model (``Present_Position``,
``Torque_Enable``, ``Present_Voltage``, ``Min_Position_Limit``...), so code that reads a status
does not care which vendor it talks to; where a datasheet uses another name, the comment beside
the entry gives it. Items that differ in meaning keep their own names (``Profile_Velocity`` on
X series, ``Moving_Speed`` on AX, ``Goal_Speed`` on STS).

Lookups::

    spec = model("XL430-W250")               # by name, case and "-"/"_" insensitive
    spec = model_by_number(777, "feetech")   # by model number (per protocol)
    reg = spec.register("Present_Position")
    raw = reg.encode(-300, spec.byteorder)   # bytes; ValueError when it does not fit
    value = reg.decode(raw, spec.byteorder)

Model numbers and firmware bytes differ between sources for some models; a spec is frozen, so
make a variant with ``dataclasses.replace(spec, model_number=..., firmware=...)``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType
from typing import Iterable, Mapping

PROTOCOLS = ("dxl2", "dxl1", "feetech")
ENCODINGS = ("unsigned", "signed", "sign-magnitude")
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

    @property
    def value_range(self) -> tuple[int, int]:
        """Smallest and largest value the encoding can represent."""
        bits = 8 * self.size
        if self.encoding == "unsigned":
            return 0, (1 << bits) - 1
        if self.encoding == "signed":
            return -(1 << (bits - 1)), (1 << (bits - 1)) - 1
        top = (1 << self.sign_bit) - 1
        return -top, top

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
            return encode_sign_magnitude(value, self.sign_bit)
        return value & ((1 << (8 * self.size)) - 1)

    def from_raw(self, raw: int) -> int:
        """Inverse of :meth:`to_raw`."""
        raw = int(raw)
        if not 0 <= raw < 1 << (8 * self.size):
            raise ValueError(f"{self.name}: raw {raw} does not fit in {self.size} bytes")
        if self.encoding == "signed" and raw >> (8 * self.size - 1):
            return raw - (1 << (8 * self.size))
        if self.encoding == "sign-magnitude":
            return decode_sign_magnitude(raw, self.sign_bit)
        return raw

    def encode(self, value: int, byteorder: str = "little") -> bytes:
        return self.to_raw(value).to_bytes(self.size, byteorder)

    def decode(self, data: bytes | bytearray | Iterable[int], byteorder: str = "little") -> int:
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
    ``0..eeprom_size-1``; the table image is ``memory_size`` bytes. ``baud_codes`` maps the
    Baud_Rate item's values to bits per second. ``fault_bits`` names the bits of the hardware
    error byte (Hardware_Error_Status on X/STS, the status error flags on AX).
    """

    name: str
    protocol: str
    model_number: int
    firmware: int
    byteorder: str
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

    def __post_init__(self) -> None:
        if self.protocol not in PROTOCOLS:
            raise ValueError(f"{self.name}: protocol must be one of {PROTOCOLS}")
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


def _regs(*rows: tuple, **common) -> tuple[Register, ...]:
    """Registers from compact rows: (name, address, size, access, default, **extra)."""
    out = []
    for row in rows:
        name, address, size, access, default, *rest = row
        extra = dict(rest[0]) if rest else {}
        out.append(Register(name, address, size, access=access, default=default,
                            **{**common, **extra}))
    return tuple(out)


def _indirect(count: int, address_start: int, data_start: int, first: int = 1) -> tuple:
    rows = []
    for i in range(count):
        rows.append((f"Indirect_Address_{first + i}", address_start + 2 * i, 2, "RW",
                     data_start + i, {"minimum": 64, "maximum": 661}))
    for i in range(count):
        rows.append((f"Indirect_Data_{first + i}", data_start + i, 1, "RW", 0))
    return tuple(rows)


_S = {"encoding": "signed"}


def _x_series(*, name: str, model_number: int, firmware: int, baud_max: int, drive_max: int,
              modes: tuple[int, ...], protocol_type: tuple[int, int], temp_limit: int,
              voltage: tuple[int, int, int, int], velocity_limit: tuple[int, int],
              shutdown: int, gains: tuple[int, ...], current_126: bool,
              extra: tuple = (), indirect: tuple = (), memory_size: int,
              max_speed_rpm: float, nominal_voltage: float, datasheet: str) -> ModelSpec:
    max_v, min_v, v_low, v_high = voltage
    vel_default, vel_max = velocity_limit
    vi, vp, pd, pi, pp = gains
    rows = (
        ("Model_Number", 0, 2, "R", model_number),
        ("Model_Information", 2, 4, "R", 0),
        ("Firmware_Version", 6, 1, "R", firmware),
        ("ID", 7, 1, "RW", 1, {"minimum": 0, "maximum": 252}),
        ("Baud_Rate", 8, 1, "RW", 1, {"minimum": 0, "maximum": baud_max}),
        ("Return_Delay_Time", 9, 1, "RW", 250, {"minimum": 0, "maximum": 254, "unit": "us",
                                                  "scale": 2.0}),
        ("Drive_Mode", 10, 1, "RW", 0, {"minimum": 0, "maximum": drive_max}),
        ("Operating_Mode", 11, 1, "RW", 3, {"choices": modes}),
        ("Secondary_ID", 12, 1, "RW", 255, {"minimum": 0, "maximum": 255}),
        ("Protocol_Type", 13, 1, "RW", 2, {"minimum": protocol_type[0],
                                           "maximum": protocol_type[1]}),
        ("Homing_Offset", 20, 4, "RW", 0, {**_S, "minimum": -1_044_479, "maximum": 1_044_479}),
        ("Moving_Threshold", 24, 4, "RW", 10, {"minimum": 0, "maximum": 1023}),
        ("Temperature_Limit", 31, 1, "RW", temp_limit, {"minimum": 0, "maximum": 100,
                                                          "unit": "C"}),
        ("Max_Voltage_Limit", 32, 2, "RW", max_v, {"minimum": v_low, "maximum": v_high,
                                                    "unit": "V", "scale": 0.1}),
        ("Min_Voltage_Limit", 34, 2, "RW", min_v, {"minimum": v_low, "maximum": v_high,
                                                    "unit": "V", "scale": 0.1}),
        ("PWM_Limit", 36, 2, "RW", 885, {"minimum": 0, "maximum": 885}),
        *extra,
        ("Velocity_Limit", 44, 4, "RW", vel_default, {"minimum": 0, "maximum": vel_max}),
        ("Max_Position_Limit", 48, 4, "RW", 4095, {"minimum": 0, "maximum": 4095}),
        ("Min_Position_Limit", 52, 4, "RW", 0, {"minimum": 0, "maximum": 4095}),
        ("Startup_Configuration", 60, 1, "RW", 0, {"minimum": 0, "maximum": 3}),
        ("Shutdown", 63, 1, "RW", shutdown),
        ("Torque_Enable", 64, 1, "RW", 0, {"minimum": 0, "maximum": 1}),
        ("LED", 65, 1, "RW", 0, {"minimum": 0, "maximum": 1}),
        ("Status_Return_Level", 68, 1, "RW", 2, {"minimum": 0, "maximum": 2}),
        ("Registered_Instruction", 69, 1, "R", 0),
        ("Hardware_Error_Status", 70, 1, "R", 0),
        ("Velocity_I_Gain", 76, 2, "RW", vi, {"minimum": 0, "maximum": 16383}),
        ("Velocity_P_Gain", 78, 2, "RW", vp, {"minimum": 0, "maximum": 16383}),
        ("Position_D_Gain", 80, 2, "RW", pd, {"minimum": 0, "maximum": 16383}),
        ("Position_I_Gain", 82, 2, "RW", pi, {"minimum": 0, "maximum": 16383}),
        ("Position_P_Gain", 84, 2, "RW", pp, {"minimum": 0, "maximum": 16383}),
        ("Feedforward_2nd_Gain", 88, 2, "RW", 0, {"minimum": 0, "maximum": 16383}),
        ("Feedforward_1st_Gain", 90, 2, "RW", 0, {"minimum": 0, "maximum": 16383}),
        # 1..127 x 20 ms, 0 = off; the servo sets -1 when it expired (Bus Watchdog Error)
        ("Bus_Watchdog", 98, 1, "RW", 0, {"encoding": "signed", "minimum": -1, "maximum": 127,
                                          "unit": "ms", "scale": 20.0}),
        ("Goal_PWM", 100, 2, "RW", 885, {**_S, "minimum": -885, "maximum": 885}),
        *(() if not current_126 else
          (("Goal_Current", 102, 2, "RW", 1750, {**_S, "minimum": -1750, "maximum": 1750,
                                                 "unit": "mA"}),)),
        ("Goal_Velocity", 104, 4, "RW", 0, {**_S, "minimum": -vel_max, "maximum": vel_max,
                                            "unit": "rpm", "scale": 0.229}),
        ("Profile_Acceleration", 108, 4, "RW", 0, {"minimum": 0, "maximum": 32767}),
        ("Profile_Velocity", 112, 4, "RW", 0, {"minimum": 0, "maximum": 32767,
                                               "unit": "rpm", "scale": 0.229}),
        # Range in position mode: Min..Max_Position_Limit (checked by whoever writes);
        # extended position mode: +-256 turns.
        ("Goal_Position", 116, 4, "RW", None, {**_S, "minimum": -1_048_575,
                                               "maximum": 1_048_575}),
        ("Realtime_Tick", 120, 2, "R", 0, {"unit": "ms"}),
        ("Moving", 122, 1, "R", 0),
        ("Moving_Status", 123, 1, "R", 0),
        ("Present_PWM", 124, 2, "R", 0, _S),
        # XL430: "Present Load" (0.1 %); XL330: "Present Current" (mA) at the same address.
        (("Present_Current", 126, 2, "R", 0, {**_S, "unit": "mA"}) if current_126 else
         ("Present_Load", 126, 2, "R", 0, {**_S, "unit": "%", "scale": 0.1})),
        ("Present_Velocity", 128, 4, "R", 0, {**_S, "unit": "rpm", "scale": 0.229}),
        ("Present_Position", 132, 4, "R", None, _S),
        ("Velocity_Trajectory", 136, 4, "R", 0, _S),
        ("Position_Trajectory", 140, 4, "R", 0, _S),
        # datasheet: "Present Input Voltage"
        ("Present_Voltage", 144, 2, "R", None, {"unit": "V", "scale": 0.1}),
        ("Present_Temperature", 146, 1, "R", None, {"unit": "C"}),
        ("Backup_Ready", 147, 1, "R", 0),
        *indirect,
    )
    return ModelSpec(
        name=name, protocol="dxl2", model_number=model_number, firmware=firmware,
        byteorder="little", positions=4096, range_deg=360.0, center_tick=2048, min_tick=0,
        max_tick=4095, velocity_unit_rpm=0.229,
        # 214.577 rev/min^2 per unit
        acceleration_unit_deg_s2=214.577 * 360.0 / 3600.0,
        max_speed_rpm=max_speed_rpm, nominal_voltage=nominal_voltage,
        eeprom_size=64, memory_size=memory_size,
        baud_codes=tuple((c, b) for c, b in ((0, 9600), (1, 57600), (2, 115200), (3, 1_000_000),
                                             (4, 2_000_000), (5, 3_000_000), (6, 4_000_000),
                                             (7, 4_500_000)) if c <= baud_max),
        # Hardware Error Status (70) bits; bits 1, 6, 7 unused.
        fault_bits=(("voltage", 0), ("overheating", 2), ("encoder", 3), ("shock", 4),
                    ("overload", 5)),
        table=_regs(*rows), datasheet=datasheet)


# ROBOTIS e-manual, docs/en/dxl/x/xl430-w250.md (control table, firmware 45+), and
# dynamixel_easy_sdk/control_table/xl430_w250.model. Model number 1060. No-load speed 57 rpm at
# 11.1 V (e-manual specifications). Firmware byte: product/version specific, 46 chosen here.
XL430_W250 = _x_series(
    name="XL430-W250", model_number=1060, firmware=46, baud_max=7, drive_max=13,
    modes=(1, 3, 4, 16), protocol_type=(1, 2), temp_limit=72, voltage=(140, 60, 60, 140),
    velocity_limit=(265, 1023), shutdown=0x34, gains=(1000, 100, 4000, 0, 640),
    current_126=False,
    indirect=_indirect(28, 168, 224) + _indirect(28, 578, 634, first=29),
    memory_size=662, max_speed_rpm=57.0, nominal_voltage=11.1,
    datasheet="ROBOTIS e-manual XL430-W250 (docs/en/dxl/x/xl430-w250.md)")

# ROBOTIS e-manual, docs/en/dxl/x/xl330-m288.md (firmware 52 table: Indirect Data 1 at 208;
# older dynamixel_easy_sdk files list 224), and dynamixel_easy_sdk xl330_m288_fw52.model.
# Model number 1200. No-load speed 103 rpm at 5.0 V. Firmware byte 52 chosen here.
XL330_M288 = _x_series(
    name="XL330-M288", model_number=1200, firmware=52, baud_max=6, drive_max=5,
    modes=(0, 1, 3, 4, 5, 16), protocol_type=(2, 22), temp_limit=70, voltage=(70, 35, 31, 70),
    velocity_limit=(445, 2047), shutdown=0x35, gains=(1600, 180, 0, 0, 400),
    current_126=True,
    extra=(("Current_Limit", 38, 2, "RW", 1750, {"minimum": 0, "maximum": 1750, "unit": "mA"}),
           ("PWM_Slope", 62, 1, "RW", 140, {"minimum": 1, "maximum": 255})),
    indirect=_indirect(20, 168, 208),
    memory_size=228, max_speed_rpm=103.0, nominal_voltage=5.0,
    datasheet="ROBOTIS e-manual XL330-M288 (docs/en/dxl/x/xl330-m288.md)")

# ROBOTIS e-manual, docs/en/dxl/ax/ax-12a.md (Protocol 1.0). Model number 12. 1024 positions
# over 300 degrees, 512 = centre. Speed unit 0.111 rpm; no-load 59 rpm at 12 V. Baud: any value
# n gives 2,000,000 / (n + 1) bps; the documented codes are listed. Firmware byte 24 chosen.
AX_12A = ModelSpec(
    name="AX-12A", protocol="dxl1", model_number=12, firmware=24, byteorder="little",
    positions=1024, range_deg=300.0, center_tick=512, min_tick=0, max_tick=1023,
    velocity_unit_rpm=0.111, acceleration_unit_deg_s2=None, max_speed_rpm=59.0,
    nominal_voltage=12.0, eeprom_size=24, memory_size=50,
    baud_codes=((1, 1_000_000), (3, 500_000), (4, 400_000), (7, 250_000), (9, 200_000),
                (16, 115200), (34, 57600), (103, 19200), (207, 9600)),
    # The status packet's error flags (there is no error register on AX).
    fault_bits=(("voltage", 0), ("angle", 1), ("overheating", 2), ("range", 3),
                ("checksum", 4), ("overload", 5), ("instruction", 6)),
    table=_regs(
        ("Model_Number", 0, 2, "R", 12),
        ("Firmware_Version", 2, 1, "R", 24),
        ("ID", 3, 1, "RW", 1, {"minimum": 0, "maximum": 253}),
        ("Baud_Rate", 4, 1, "RW", 1, {"minimum": 0, "maximum": 254}),
        ("Return_Delay_Time", 5, 1, "RW", 250, {"minimum": 0, "maximum": 254, "unit": "us",
                                                  "scale": 2.0}),
        # datasheet: "CW Angle Limit" / "CCW Angle Limit" (both 0: wheel mode)
        ("Min_Position_Limit", 6, 2, "RW", 0, {"minimum": 0, "maximum": 1023}),
        ("Max_Position_Limit", 8, 2, "RW", 1023, {"minimum": 0, "maximum": 1023}),
        ("Temperature_Limit", 11, 1, "RW", 70, {"minimum": 0, "maximum": 99, "unit": "C"}),
        ("Min_Voltage_Limit", 12, 1, "RW", 60, {"minimum": 50, "maximum": 160, "unit": "V",
                                                "scale": 0.1}),
        ("Max_Voltage_Limit", 13, 1, "RW", 140, {"minimum": 50, "maximum": 160, "unit": "V",
                                                 "scale": 0.1}),
        ("Max_Torque", 14, 2, "RW", 1023, {"minimum": 0, "maximum": 1023}),
        ("Status_Return_Level", 16, 1, "RW", 2, {"minimum": 0, "maximum": 2}),
        ("Alarm_LED", 17, 1, "RW", 36, {"minimum": 0, "maximum": 127}),
        # datasheet: "Shutdown" (called "Alarm Shutdown" in older manuals)
        ("Shutdown", 18, 1, "RW", 36, {"minimum": 0, "maximum": 127}),
        ("Torque_Enable", 24, 1, "RW", 0, {"minimum": 0, "maximum": 1}),
        ("LED", 25, 1, "RW", 0, {"minimum": 0, "maximum": 1}),
        ("CW_Compliance_Margin", 26, 1, "RW", 1),
        ("CCW_Compliance_Margin", 27, 1, "RW", 1),
        ("CW_Compliance_Slope", 28, 1, "RW", 32),
        ("CCW_Compliance_Slope", 29, 1, "RW", 32),
        ("Goal_Position", 30, 2, "RW", None, {"minimum": 0, "maximum": 1023}),
        # 0 = the motor's maximum speed without speed control; 0.111 rpm per unit
        ("Moving_Speed", 32, 2, "RW", 0, {"minimum": 0, "maximum": 1023, "unit": "rpm",
                                          "scale": 0.111}),
        ("Torque_Limit", 34, 2, "RW", 1023, {"minimum": 0, "maximum": 1023}),
        ("Present_Position", 36, 2, "R", None),
        # datasheet: "Present Speed"; bit 10 = direction (1 = CW, i.e. decreasing position)
        ("Present_Velocity", 38, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 10,
                                             "unit": "rpm", "scale": 0.111}),
        ("Present_Load", 40, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 10,
                                         "unit": "%", "scale": 0.1}),
        ("Present_Voltage", 42, 1, "R", None, {"unit": "V", "scale": 0.1}),
        ("Present_Temperature", 43, 1, "R", None, {"unit": "C"}),
        # datasheet: "Registered"
        ("Registered_Instruction", 44, 1, "R", 0),
        ("Moving", 46, 1, "R", 0),
        ("Lock", 47, 1, "RW", 0, {"minimum": 0, "maximum": 1}),
        ("Punch", 48, 2, "RW", 32, {"minimum": 32, "maximum": 1023}),
    ),
    datasheet="ROBOTIS e-manual AX-12A (docs/en/dxl/ax/ax-12a.md)")

# Feetech STS/SMS memory table (ftservo-wiki docs/en/reference/parameter/memory-sts.md), the
# official sms_sts.py and LeRobot feetech/tables.py. Little-endian (SCS_END 0), sign-magnitude.
# Model number 777 (bytes 09 03; LeRobot and a public emulator; other values are reported for
# real units, so make a variant when yours differs). Speed registers count steps/s
# (50 steps/s = 0.732 rpm), acceleration 100 steps/s^2 per unit. No-load 45 rpm
# (0.222 s/60 deg at 7.4 V). Baud codes: Feetech's table (LeRobot's differs from code 5 on).
# Firmware major 3 chosen. Default voltage limits 4.0..14.0 V are an assumption that covers both
# the 7.4 V and the 12 V versions (the reference's sync-read example reports 12.1 V, no error).
STS3215 = ModelSpec(
    name="STS3215", protocol="feetech", model_number=777, firmware=3, byteorder="little",
    positions=4096, range_deg=360.0, center_tick=2048, min_tick=0, max_tick=4095,
    velocity_unit_rpm=60.0 / 4096.0, acceleration_unit_deg_s2=100.0 * 360.0 / 4096.0,
    max_speed_rpm=45.0, nominal_voltage=7.4, eeprom_size=40, memory_size=87,
    baud_codes=((0, 1_000_000), (1, 500_000), (2, 250_000), (3, 128_000), (4, 115200),
                (5, 76800), (6, 57600), (7, 38400)),
    # Servo status (65) / the status byte of every reply; bits 4, 6, 7 unused.
    fault_bits=(("voltage", 0), ("sensor", 1), ("overheating", 2), ("overcurrent", 3),
                ("overload", 5)),
    table=_regs(
        # datasheet: firmware main / sub version
        ("Firmware_Version", 0, 1, "R", 3),
        ("Firmware_Minor", 1, 1, "R", 0),
        # datasheet: "END" (0 on little-endian parts)
        ("Byte_Order", 2, 1, "R", 0),
        ("Model_Number", 3, 2, "R", 777),
        ("ID", 5, 1, "RW", 1, {"minimum": 0, "maximum": 253}),
        ("Baud_Rate", 6, 1, "RW", 0, {"minimum": 0, "maximum": 7}),
        # LeRobot/SMS: return delay (2 us units); the STS table calls it reserved.
        ("Return_Delay_Time", 7, 1, "RW", 0, {"minimum": 0, "maximum": 254, "unit": "us",
                                                "scale": 2.0}),
        # datasheet: "response status level"; 0 = only Read and Ping are answered
        ("Status_Return_Level", 8, 1, "RW", 1, {"minimum": 0, "maximum": 1}),
        # datasheet: "min / max angle limit"
        ("Min_Position_Limit", 9, 2, "RW", 0, {"minimum": 0, "maximum": 4094}),
        ("Max_Position_Limit", 11, 2, "RW", 4095, {"minimum": 1, "maximum": 4095}),
        ("Temperature_Limit", 13, 1, "RW", 70, {"minimum": 0, "maximum": 100, "unit": "C"}),
        ("Max_Voltage_Limit", 14, 1, "RW", 140, {"minimum": 0, "maximum": 254, "unit": "V",
                                                "scale": 0.1}),
        ("Min_Voltage_Limit", 15, 1, "RW", 40, {"minimum": 0, "maximum": 254, "unit": "V",
                                                "scale": 0.1}),
        ("Max_Torque", 16, 2, "RW", 1000, {"minimum": 0, "maximum": 1000, "unit": "%",
                                           "scale": 0.1}),
        ("Phase", 18, 1, "RW", 0),
        # datasheet: "unload condition": which status bits cut the torque
        ("Shutdown", 19, 1, "RW", 44),
        ("Alarm_LED", 20, 1, "RW", 47),
        ("Position_P_Gain", 21, 1, "RW", 32),
        ("Position_D_Gain", 22, 1, "RW", 32),
        ("Position_I_Gain", 23, 1, "RW", 0),
        # 1 byte in Feetech's table, 2 in LeRobot's
        ("Minimum_Startup_Force", 24, 1, "RW", 16),
        ("CW_Dead_Zone", 26, 1, "RW", 1),
        ("CCW_Dead_Zone", 27, 1, "RW", 1),
        ("Protection_Current", 28, 2, "RW", 511, {"unit": "mA", "scale": 6.5}),
        ("Angular_Resolution", 30, 1, "RW", 1),
        ("Homing_Offset", 31, 2, "RW", 0, {"encoding": "sign-magnitude", "sign_bit": 11,
                                           "minimum": -2047, "maximum": 2047}),
        ("Operating_Mode", 33, 1, "RW", 0, {"minimum": 0, "maximum": 3}),
        ("Protective_Torque", 34, 1, "RW", 20),
        ("Protection_Time", 35, 1, "RW", 200),
        ("Overload_Torque", 36, 1, "RW", 80),
        ("Velocity_P_Gain", 37, 1, "RW", 10),
        ("Over_Current_Protection_Time", 38, 1, "RW", 200),
        ("Velocity_I_Gain", 39, 1, "RW", 10),
        # 0 off, 1 on, 2 damping, 128 = make the present position read 2048
        ("Torque_Enable", 40, 1, "RW", 0, {"choices": (0, 1, 2, 128)}),
        # 0 = maximum acceleration
        ("Acceleration", 41, 1, "RW", 0, {"minimum": 0, "maximum": 254}),
        ("Goal_Position", 42, 2, "RW", None, {"encoding": "sign-magnitude", "sign_bit": 15}),
        # SDK and LeRobot: "goal time"; Feetech table: PWM open-loop value (bit 10 sign)
        ("Goal_Time", 44, 2, "RW", 0),
        # datasheet: "goal speed", steps/s, 0 = maximum
        ("Goal_Speed", 46, 2, "RW", 0, {"encoding": "sign-magnitude", "sign_bit": 15,
                                        "unit": "step/s"}),
        ("Torque_Limit", 48, 2, "RW", 1000, {"minimum": 0, "maximum": 1000, "unit": "%",
                                             "scale": 0.1}),
        # 0 = EEPROM writes persist over power-off, 1 = they do not
        ("Lock", 55, 1, "RW", 1, {"minimum": 0, "maximum": 1}),
        ("Present_Position", 56, 2, "R", None, {"encoding": "sign-magnitude", "sign_bit": 15}),
        # datasheet: "present speed"
        ("Present_Velocity", 58, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 15,
                                             "unit": "step/s"}),
        ("Present_Load", 60, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 10,
                                         "unit": "%", "scale": 0.1}),
        ("Present_Voltage", 62, 1, "R", None, {"unit": "V", "scale": 0.1}),
        ("Present_Temperature", 63, 1, "R", None, {"unit": "C"}),
        # datasheet: "async write flag"
        ("Registered_Instruction", 64, 1, "R", 0),
        # datasheet: "servo status" (the same bits as every reply's status byte)
        ("Hardware_Error_Status", 65, 1, "R", 0),
        ("Moving", 66, 1, "R", 0),
        ("Present_Current", 69, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 15,
                                            "unit": "mA", "scale": 6.5}),
    ),
    datasheet="Feetech STS memory table (ftservo-wiki memory-sts.md), sms_sts.py")


MODELS: Mapping[str, ModelSpec] = MappingProxyType(
    {spec.name: spec for spec in (XL430_W250, XL330_M288, AX_12A, STS3215)})

# The model a protocol's servos are when nobody says otherwise.
DEFAULT_MODELS: Mapping[str, str] = MappingProxyType(
    {"dxl2": "XL430-W250", "dxl1": "AX-12A", "feetech": "STS3215"})


def _key(name: str) -> str:
    return name.upper().replace("_", "-").replace(" ", "-")


def model(name: str) -> ModelSpec:
    """The spec of a model by name (``"XL430-W250"``, ``"xl430_w250"``, ``"sts3215"``)."""
    for spec in MODELS.values():
        if _key(spec.name) == _key(name):
            return spec
    raise KeyError(f"unknown servo model {name!r}; known: " + ", ".join(MODELS))


def model_by_number(number: int, protocol: str | None = None) -> ModelSpec:
    """The spec whose model number is ``number`` (within ``protocol`` when given: numbers of
    different vendors are independent)."""
    for spec in MODELS.values():
        if spec.model_number == number and protocol in (None, spec.protocol):
            return spec
    where = f" for {protocol}" if protocol else ""
    raise KeyError(f"unknown model number {number}{where}; known: "
                   + ", ".join(f"{s.name}={s.model_number}" for s in MODELS.values()))


def models_for(protocol: str) -> tuple[ModelSpec, ...]:
    if protocol not in PROTOCOLS:
        raise ValueError(f"unknown protocol {protocol!r}; known: {', '.join(PROTOCOLS)}")
    return tuple(spec for spec in MODELS.values() if spec.protocol == protocol)


def variant(spec: ModelSpec, **changes) -> ModelSpec:
    """A copy of ``spec`` with some fields changed (e.g. ``model_number``, ``firmware``)."""
    return dataclasses.replace(spec, **changes)
