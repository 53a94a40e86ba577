"""The options of a simulated bus, shared by the ``sim://`` URL and ``servokin sim-port`` (the
same names, the same checks, the same defaults), and building the bus from them.

Defaults: ids 1,2,3; the model XL430-W250 for ``dxl2``, AX-12A for ``dxl1``, STS3215 for
``feetech``; every servo at 1,000,000 bps (the SDKs' default rate; ``factory`` gives a model's
factory rate, e.g. 57600 for new X-series servos); no faults.

Value forms: ``ids`` a comma list (repeats allowed: ``1,1,1`` are three new servos colliding);
``model`` and ``baud`` one value for all servos or one per id; ``voltage`` and ``temperature``
one value for all or ``ID:VALUE`` pairs; ``position`` the present position in ticks at power-on,
one value for all servos or one per servo in the order of ``ids`` (default the centre tick; two
servos at one id with different positions give colliding, garbled position reads, as real
ones do); ``hw-error`` ``ID:KIND`` or ``ID:KIND@N`` (after N
transactions), comma separated; probabilities 0..1; ``echo`` 0/1; ``latency-ms`` the
adapter's reply latency in ms (16 emulates an FTDI adapter's default latency timer);
``wire-timing`` 0/1: replies no earlier than the bytes' time on the wire and the servos' Return
Delay Time allow (see :mod:`servokin.sim.bus`). Its default depends on the port: off for
``sim://`` (in-process tests stay fast), on for ``servokin sim-port`` (a pty stands in for a
real adapter); :func:`build_bus` takes the port's default.
``object`` ``ID:TICK`` pairs: an object the servo's shaft cannot pass at that present position
(what a gripper closes on; the servo presses against it with a load that grows with its goal
beyond it); ``homing-offset`` one value for all or ``ID:VALUE`` pairs: the servos' Homing_Offset
register (as a LeRobot calibration leaves it; ``position`` is then what they read, the offset
applied); ``secondary-id`` ``ID:N`` pairs: the servo's Secondary_ID register (it then follows
id N, as a joint's second servo does; see :mod:`servokin.sim.bus`); ``drive-mode`` ``ID:VALUE``
pairs: its Drive_Mode register (bit 0: Reverse mode). ``position`` is what such servos read.

Physics (:mod:`.actuation`, :mod:`.armload`): ``arm`` names an arm registered in
:data:`~servokin.sim.armload.ARMS` (servokin's own opening of an unnamed ``sim://`` port adds
it; ``servokin sim-port`` takes ``--arm`` instead): its weight pulls on the servos that drive
it. ``physics`` 0/1: the servos as their firmware runs them (position loop, motor, friction,
backlash, heating, protections) or ideal; default 1 whenever the arm has masses (or a payload
is given), else 0. ``payload`` kg: a mass at the arm's default tip (default the arm file's
``payload_kg``).
"""

from __future__ import annotations

import math

from dataclasses import dataclass, field

from .. import servos as tables
from .faults import FaultConfig, HardwareErrorPlan

OPTION_NAMES = ("protocol", "ids", "model", "baud", "drop", "corrupt", "late", "late-ms",
                "unplug-after", "seed", "echo", "hw-error", "voltage", "temperature",
                "latency-ms", "position", "wire-timing", "object", "homing-offset",
                "secondary-id", "drive-mode", "physics", "payload", "arm")
#: the options that set a register of the servo at power-on, by ID:VALUE pairs
REGISTER_OPTIONS = {"secondary-id": "Secondary_ID", "drive-mode": "Drive_Mode"}

#: the heaviest payload the options take, kg
MAX_PAYLOAD_KG = 1000.0

DEFAULT_IDS = (1, 2, 3)
DEFAULT_BAUD = 1_000_000
FACTORY = "factory"


class OptionError(ValueError):
    """A bad option value; the message names the option."""


@dataclass(frozen=True)
class SimOptions:
    protocol: str = "dxl2"
    ids: tuple[int, ...] = DEFAULT_IDS
    models: tuple[str, ...] = ()                  # empty: the protocol's default model
    bauds: tuple[int | str, ...] = (DEFAULT_BAUD,)
    voltages: tuple[tuple[int | None, float], ...] = ()      # (id or None for all, volts)
    temperatures: tuple[tuple[int | None, float], ...] = ()
    positions: tuple[float, ...] = ()                          # empty: every servo at centre
    objects: tuple[tuple[int, float], ...] = ()                # (id, tick) of an object
    homing_offsets: tuple[tuple[int | None, float], ...] = ()  # (id or None for all, value)
    # (option name, id, value) of the registers REGISTER_OPTIONS set
    registers: tuple[tuple[str, int, int], ...] = ()
    faults: FaultConfig = field(default_factory=FaultConfig)
    wire_timing: bool | None = None                            # None: the port's default
    physics: bool | None = None                                # None: whether the arm pulls
    payload_kg: float | None = None                            # None: the arm file's
    arm: str | None = None                                     # a name in ARMS

    def __post_init__(self) -> None:
        if self.protocol not in tables.PROTOCOLS:
            raise OptionError(f"protocol must be one of {', '.join(tables.PROTOCOLS)}, "
                              f"not {self.protocol!r}")
        if not self.ids:
            raise OptionError("ids: at least one servo id")
        for servo_id in self.ids:
            if not 0 <= servo_id <= 253:
                raise OptionError(f"ids: {servo_id} is not a servo id (0..253)")
        for name, values in (("model", self.models), ("baud", self.bauds),
                             ("position", self.positions)):
            if len(values) not in (0, 1, len(self.ids)):
                raise OptionError(f"{name}: give one value for all servos or one per id "
                                  f"({len(self.ids)}), not {len(values)}")
        for model_name in self.models:
            spec = _model(model_name)
            if spec.protocol != self.protocol:
                raise OptionError(f"model: {spec.name} speaks {spec.protocol}, "
                                  f"not {self.protocol}")
        for i, servo_id in enumerate(self.ids):
            spec = self.spec_for(i)
            baud = self.baud_for(i)
            if baud != FACTORY:
                try:
                    spec.baud_code(int(baud))
                except ValueError as error:
                    raise OptionError(f"baud: {error}") from None
        for i, _ in enumerate(self.ids):
            ticks = self.position_for(i)
            spec = self.spec_for(i)
            if ticks is not None and not spec.min_tick <= ticks <= spec.max_tick:
                raise OptionError(f"position: {ticks:g} is outside {spec.name}'s ticks "
                                  f"{spec.min_tick}..{spec.max_tick}")
        known = set(self.ids)
        for plan in self.faults.hw_errors:
            if plan.servo_id not in known:
                raise OptionError(f"hw-error: no servo at id {plan.servo_id}")
            spec = self.spec_for(self.ids.index(plan.servo_id))
            if plan.kind not in spec.fault_table:
                raise OptionError(f"hw-error: {spec.name} has no fault {plan.kind!r}; it has "
                                  + ", ".join(spec.fault_table))
        for object_id, _ in self.objects:
            if object_id not in known:
                raise OptionError(f"object: no servo at id {object_id}")
        for offset_id, value in self.homing_offsets:
            if offset_id is not None and offset_id not in known:
                raise OptionError(f"homing-offset: no servo at id {offset_id}")
            for i, other in enumerate(self.ids):
                spec = self.spec_for(i)
                if offset_id in (None, other) and (
                        "Homing_Offset" not in spec
                        or not spec.register("Homing_Offset").accepts(int(value))
                        or value != int(value)):
                    raise OptionError(f"homing-offset: {value:g} is not a Homing_Offset a "
                                      f"{spec.name} can hold")
        for option, servo_id, value in self.registers:
            if servo_id not in known:
                raise OptionError(f"{option}: no servo at id {servo_id}")
            spec = self.spec_for(self.ids.index(servo_id))
            name = REGISTER_OPTIONS[option]
            if name not in spec or not spec.register(name).accepts(value):
                raise OptionError(f"{option}: {value} is not a {name} a {spec.name} can hold")
        for name, pairs in (("voltage", self.voltages), ("temperature", self.temperatures)):
            for pair_id, _ in pairs:
                if pair_id is not None and pair_id not in known:
                    raise OptionError(f"{name}: no servo at id {pair_id}")
        if self.arm is not None:
            from .armload import ARMS

            if self.arm not in ARMS:
                raise OptionError(f"arm: no arm {self.arm!r} is registered (servokin names the "
                                  "arm of a port it opens itself; sim-port is given the arm "
                                  "file)")

    def spec_for(self, index: int) -> tables.ModelSpec:
        if not self.models:
            return tables.model(tables.DEFAULT_MODELS[self.protocol])
        return _model(_for_servo(self.models, index))

    def baud_for(self, index: int) -> int | str:
        return _for_servo(self.bauds, index) if self.bauds else DEFAULT_BAUD

    def position_for(self, index: int) -> float | None:
        return _for_servo(self.positions, index) if self.positions else None

    def describe(self) -> str:
        """One line for people: what is on the bus."""
        parts = []
        for i, servo_id in enumerate(self.ids):
            baud = self.baud_for(i)
            parts.append(f"{servo_id}:{self.spec_for(i).name}@{baud}")
        return f"{self.protocol} bus, servos " + ", ".join(parts)


def _model(name: str) -> tables.ModelSpec:
    try:
        return tables.model(name)
    except KeyError as error:
        raise OptionError(f"model: {error.args[0]}") from None


# -- parsing (the URL query and the command line use the same functions) ---------------------

def parse_ids(text: str) -> tuple[int, ...]:
    try:
        ids = tuple(int(part) for part in text.split(",") if part.strip())
    except ValueError:
        raise OptionError(f"ids: expected a comma list of ids like 1,2,3, not {text!r}") from None
    if not ids:
        raise OptionError("ids: at least one servo id")
    return ids


def parse_models(text: str) -> tuple[str, ...]:
    models = tuple(part.strip() for part in text.split(",") if part.strip())
    for name in models:
        _model(name)
    return models


def parse_bauds(text: str) -> tuple[int | str, ...]:
    out: list[int | str] = []
    for part in text.split(","):
        part = part.strip().lower()
        if part == FACTORY:
            out.append(FACTORY)
            continue
        try:
            out.append(int(part))
        except ValueError:
            raise OptionError(f"baud: expected bits per second (e.g. 1000000) or 'factory', "
                              f"not {part!r}") from None
    return tuple(out)


def parse_probability(name: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise OptionError(f"{name}: expected a probability 0..1, not {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise OptionError(f"{name}: expected a probability 0..1, not {text!r}")
    return value


def _for_servo(values: tuple, index: int):
    """The value of servo ``index`` from one value for all servos or one per servo."""
    return values[0] if len(values) == 1 else values[index]


#: the longest delay (ms) a simulated reply may be given: a latency of 1e308 ms hung a command
MAX_DELAY_MS = 10_000.0


def parse_number(name: str, text: str, kind=float, minimum: float = 0,
                 maximum: float = math.inf):
    try:
        value = kind(text)
    except ValueError:
        raise OptionError(f"{name}: expected a number, not {text!r}") from None
    if not math.isfinite(value):  # NaN passed every check below and then timed nothing
        raise OptionError(f"{name}: expected a finite number, not {text!r}")
    if value < minimum:
        raise OptionError(f"{name}: must be at least {minimum}, not {text!r}")
    if value > maximum:
        raise OptionError(f"{name}: must be at most {maximum:g}, not {text!r}")
    return value


def parse_positions(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(part) for part in text.split(",") if part.strip())
    except ValueError:
        raise OptionError(f"position: expected ticks, one for all servos or a comma list with "
                          f"one per servo (e.g. 2048,2100), not {text!r}") from None


def parse_flag(name: str, text: str) -> bool:
    value = text.strip().lower()
    if value in ("", "1", "true", "yes", "on"):
        return True
    if value in ("0", "false", "no", "off"):
        return False
    raise OptionError(f"{name}: expected 0 or 1, not {text!r}")


def parse_hw_errors(text: str) -> tuple[HardwareErrorPlan, ...]:
    plans = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            servo_id, rest = part.split(":", 1)
            kind, _, after = rest.partition("@")
            plans.append(HardwareErrorPlan(int(servo_id), kind.strip().lower(),
                                           int(after) if after else 0))
        except ValueError:
            raise OptionError(f"hw-error: expected ID:KIND or ID:KIND@N (e.g. 2:overload), "
                              f"not {part!r}") from None
    return tuple(plans)


#: What a simulated servo may be given: its voltage and temperature registers are one unsigned
#: byte (0.1 V and 1 °C units), so a negative or huge value cannot be reported truthfully.
READING_RANGES = {"voltage": (0.0, 25.5, "V"), "temperature": (0.0, 150.0, "°C")}


def parse_per_servo(name: str, text: str) -> tuple[tuple[int | None, float], ...]:
    pairs: list[tuple[int | None, float]] = []
    low, high, unit = READING_RANGES.get(name, (-math.inf, math.inf, ""))
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        servo_id, sep, value = part.rpartition(":")
        try:
            number = float(value)
            if not math.isfinite(number):  # a NaN reading crashed the simulated servo
                raise ValueError
            pairs.append((int(servo_id) if sep else None, number))
        except ValueError:
            raise OptionError(f"{name}: expected a finite number or ID:NUMBER pairs, "
                              f"not {part!r}") from None
        if not low <= pairs[-1][1] <= high:
            raise OptionError(f"{name}: {pairs[-1][1]:g} is outside {low:g} to {high:g} {unit}")
    return tuple(pairs)


def parse_objects(text: str) -> tuple[tuple[int, float], ...]:
    pairs = parse_per_servo("object", text)
    if any(servo_id is None for servo_id, _ in pairs):
        raise OptionError(f"object: expected ID:TICK pairs (e.g. 6:2500), not {text!r}")
    return tuple((servo_id, ticks) for servo_id, ticks in pairs if servo_id is not None)


def parse_registers(pairs: dict[str, str]) -> tuple[tuple[str, int, int], ...]:
    """(option, id, value) of every ``secondary-id`` and ``drive-mode`` pair given."""
    out = []
    for option in REGISTER_OPTIONS:
        for servo_id, value in parse_per_servo(option, pairs.get(option, "")):
            if servo_id is None or value != int(value):
                raise OptionError(f"{option}: expected ID:VALUE pairs of integers (e.g. 3:2), "
                                  f"not {pairs[option]!r}")
            out.append((option, servo_id, int(value)))
    return tuple(out)


def from_pairs(pairs: dict[str, str], *, protocol_default: str | None = "dxl2") -> SimOptions:
    """Options from name -> text (URL query or command line); unknown names are an error."""
    unknown = [name for name in pairs if name not in OPTION_NAMES]
    if unknown:
        raise OptionError(f"unknown option {unknown[0]!r}; options: " + ", ".join(OPTION_NAMES))
    get = pairs.get
    physics, payload = get("physics"), get("payload")
    protocol = get("protocol", protocol_default)
    if protocol is None:
        raise OptionError("protocol is required (dxl2, dxl1 or feetech)")
    faults = FaultConfig(
        drop=parse_probability("drop", get("drop", "0")),
        corrupt=parse_probability("corrupt", get("corrupt", "0")),
        late=parse_probability("late", get("late", "0")),
        late_ms=parse_number("late-ms", get("late-ms", "50"), maximum=MAX_DELAY_MS),
        unplug_after=(parse_number("unplug-after", pairs["unplug-after"], int)
                      if get("unplug-after") not in (None, "") else None),
        echo=parse_flag("echo", get("echo", "0")),
        hw_errors=parse_hw_errors(get("hw-error", "")),
        seed=parse_number("seed", pairs["seed"], int) if get("seed") not in (None, "") else None,
        latency_ms=parse_number("latency-ms", get("latency-ms", "0"), maximum=MAX_DELAY_MS),
    )
    return SimOptions(
        protocol=protocol.strip().lower(),
        ids=parse_ids(get("ids", "1,2,3")),
        models=parse_models(get("model", "")),
        bauds=parse_bauds(get("baud", str(DEFAULT_BAUD))),
        voltages=parse_per_servo("voltage", get("voltage", "")),
        temperatures=parse_per_servo("temperature", get("temperature", "")),
        positions=parse_positions(get("position", "")),
        objects=parse_objects(get("object", "")),
        homing_offsets=parse_per_servo("homing-offset", get("homing-offset", "")),
        registers=parse_registers(pairs),
        faults=faults,
        wire_timing=(parse_flag("wire-timing", pairs["wire-timing"])
                     if get("wire-timing") is not None else None),
        physics=parse_flag("physics", physics) if physics is not None else None,
        payload_kg=(parse_number("payload", payload, maximum=MAX_PAYLOAD_KG)
                    if payload else None),
        arm=(get("arm") or "").strip() or None,
    )


#: how far apart (ticks) servos that share an id start, when no position is given
DUPLICATE_OFFSET_TICKS = 7


def arm_load_for(options: SimOptions, arm_load=None):
    """(the arm's load on the servos or None, whether the servos are physical): ``arm_load``
    (an :class:`~servokin.sim.armload.ArmLoad` the caller built, e.g. sim-port's from
    ``--arm``), else the one the ``arm`` option names, with the ``payload`` option."""
    from .armload import ARMS, ArmLoad

    if arm_load is None and options.arm is not None:
        arm, calibration = ARMS.get(options.arm)
        arm_load = ArmLoad(arm, calibration, options.payload_kg)
    if arm_load is None and options.payload_kg:
        raise OptionError("payload: a payload needs the arm whose tip carries it (the arm "
                          "option, or sim-port's arm file)")
    physics = options.physics
    if physics is None:
        physics = arm_load is not None and arm_load.has_masses
    return arm_load, physics


def build_bus(options: SimOptions, *, clock=None, name: str | None = None,
              wire_timing: bool = False, servo_class=None, arm_load=None):
    """A fresh :class:`~servokin.sim.bus.SimBus` as the options say; ``wire_timing`` is the
    port's default, used when the options do not say; ``servo_class`` a
    :class:`~servokin.sim.servo.SimServo` subclass for the servos (e.g. one that records);
    ``arm_load`` the arm whose weight the servos carry (see :func:`arm_load_for`)."""
    from .actuation import PhysicalMotion
    from .bus import SimBus
    from .motion import IdealMotion
    from .servo import SimServo, offset_servo

    arm_load, physics = arm_load_for(options, arm_load)
    motion_class = PhysicalMotion if physics else IdealMotion
    servo_class = servo_class or SimServo
    extra = {} if clock is None else {"clock": clock}
    servos = []
    for i, servo_id in enumerate(options.ids):
        spec = options.spec_for(i)
        baud = options.baud_for(i)
        position = options.position_for(i)
        earlier = options.ids[:i].count(servo_id)
        if position is None and earlier:
            # Real servos sharing an id never rest at exactly the same tick (each sits where
            # its horn was left, and the ADC is not that exact): without a position given,
            # the 2nd, 3rd ... servo at an id sits a few ticks off centre, so that reading
            # their positions collides on the wire as it does on a real bus.
            position = spec.positions // 2 + DUPLICATE_OFFSET_TICKS * earlier
        offset = None
        for target, value in options.homing_offsets:
            if target in (None, servo_id):
                offset = int(value)
        registers = {REGISTER_OPTIONS[option]: value
                     for option, target, value in options.registers if target == servo_id}
        servo = offset_servo(spec, servo_id, baud=None if baud == FACTORY else int(baud),
                             position=position, homing_offset=offset,
                             servo_class=servo_class, motion_class=motion_class,
                             registers=registers, **extra)
        for target, volts in options.voltages:
            if target in (None, servo_id):
                servo.set_voltage(volts)
        for target, celsius in options.temperatures:
            if target in (None, servo_id):
                servo.set_temperature(celsius)
        for target, ticks in options.objects:
            if target == servo_id:
                servo.place_object(ticks)
        servos.append(servo)
    if physics and arm_load is not None:
        arm_load.attach(servos)
    if options.wire_timing is not None:
        wire_timing = options.wire_timing
    return SimBus(options.protocol, servos, faults=options.faults, name=name,
                  wire_timing=wire_timing)
