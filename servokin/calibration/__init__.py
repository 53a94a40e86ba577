"""Joint angle <-> servo ticks, per joint, within limits; calibration files.

A joint's calibration says which servo drives it and how: the servo ``id`` and ``model``, the
tick at joint angle 0 (``zero_tick``), the ``direction`` (+1: ticks grow with the angle, -1:
they shrink) and the calibrated range ``min_tick..max_tick`` (where the joint can physically
go: found by moving it through its range). Ticks per degree come from the model (4096 over
360° for X series and STS3215, 1024 over 300° for AX-12A).

Safety rule, whatever the input: :meth:`JointCalibration.angle_to_ticks` only ever returns a
tick inside ``min_tick..max_tick``. The angle is first clamped to the intersection of the
joint's limits (from the arm description) and the angles of the calibrated range, then rounded
to the nearest tick; ``clamped`` says when the clamp changed the angle. Rounding can put the
commanded angle up to half a tick (0.044° on X series) past a joint limit, never past the
calibrated range. NaN and infinite angles are refused (``InvalidTargetError``), not clamped:
there is no sensible tick for them. ``ticks_to_angle`` inverts ``angle_to_ticks`` within half
a tick.

File format (TOML, beside the arm description in ``calibration/``)::

    arm = "thesis-arm.toml"        # the arm description this calibrates (informational)
    protocol = "dxl2"              # dxl1, dxl2 or feetech
    baud = 1000000                 # bits per second of the bus

    [joints.shoulder_ud]
    id = 1
    model = "XL430-W250"
    zero_tick = 2048
    direction = 1
    min_tick = 1024
    max_tick = 3072

Optional keys of a joint: ``ticks_per_deg`` (default: the model's, 4096/360 for X series and
STS3215), ``unit = "percent"`` for a tool joint measured in percent of its range instead of
degrees (a gripper: 100 units span ``min_tick..max_tick``), ``homing_offset`` (the value the
servo's Homing_Offset register must hold for these ticks to mean what they say: checked at
connect) and ``drive_mode`` (LeRobot's, kept so that the file can be written back). A fractional
``zero_tick`` (the middle of a range, 2047.5) is allowed.

A joint driven by two servos on one shaft (the dual-servo shoulder of Interbotix arms) names
its second servo: ``secondary = { id = 3, model = "XM430-W350", reverse = true }`` (``model``
defaults to the joint's). The second servo answers at its own id and follows the joint's
servo through the DYNAMIXEL Secondary ID (ROBOTIS e-Manual, X series control table,
"Secondary(Shadow) ID" (12)): its Secondary_ID register holds the joint's ``id``, so every
instruction to that id reaches it too and it sends no reply, and ``reverse`` (default true)
is the Normal/Reverse bit 0 of its Drive_Mode, which turns it the other way round, as its
mirrored mount needs. Goals go to the joint's ``id`` only; :attr:`Calibration.per_servo`
and :attr:`Calibration.servo_ids` list every servo (pings, health, torque),
:attr:`Calibration.ids` the joints' own.

LeRobot calibration files (JSON) are read and written by :mod:`.lerobot`
(:func:`~servokin.calibration.lerobot.parse_lerobot`,
:func:`~servokin.calibration.lerobot.lerobot_json`), whose docstring says how their angles
map to ticks.

Saving is atomic: the file is written to a temporary file in the same folder, flushed to disk
and renamed over the old one, so an interrupted save never leaves a broken calibration.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping, Sequence

from .. import servos
from ..errors import ConfigError, InvalidTargetError
from ..fileio import atomic_write_text, read_toml, toml_comment
from ..fileio import toml_key as _toml_key
from ..fileio import toml_string as _toml_string
from ..resources import resolve
from ..secondary import SecondaryServo, check_servo_id, parse_secondary, spec_of

PROTOCOLS = servos.PROTOCOLS
DIRECTIONS = (1, -1)
UNITS = ("deg", "percent")
PERCENT_SPAN = 100.0      # a percent joint's range, min_tick..max_tick, is 100 units
# A joint's calibrated range must span at least this many ticks to be usable (≈ 5.6° on X
# series): anything smaller is almost certainly a calibration taken without moving the joint.
MIN_RANGE_TICKS = 64
# Angles closer than this to a limit count as inside it (no "clamped" report for round-off).
ANGLE_EPS_DEG = 1e-9
#: what names a joint's second servo after the joint's name ("shoulder (secondary)")
SECONDARY_SUFFIX = " (secondary)"


class BaudError(ValueError):
    """A calibration's baud rate is not one every servo model in it can run at."""


@dataclass(frozen=True)
class TickGoal:
    """The result of mapping one angle: the tick to command and whether the angle was clamped."""

    ticks: int
    clamped: bool
    angle_deg: float  # the angle that ``ticks`` stands for (after clamping and rounding)


@dataclass(frozen=True)
class JointCalibration:
    """How one joint maps to one servo (and to its second servo, ``secondary``, when two
    turn it). See the module docstring."""

    joint: str
    servo_id: int
    model: str
    zero_tick: float
    direction: int
    min_tick: int
    max_tick: int
    # Joint limits from the arm description, in degrees; None = only the calibrated range counts.
    lower_deg: float | None = None
    upper_deg: float | None = None
    unit: str = "deg"
    # Ticks per unit of angle; None = the model's ticks per degree (or 1/100 of the range for
    # a percent joint).
    scale_ticks: float | None = None
    homing_offset: int | None = None
    drive_mode: int | None = None
    secondary: SecondaryServo | None = None
    spec: servos.ModelSpec = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        spec = spec_of(self.model)
        object.__setattr__(self, "spec", spec)
        object.__setattr__(self, "model", spec.name)
        check_servo_id(spec, self.servo_id)
        if self.direction not in DIRECTIONS:
            raise ValueError(f"direction must be 1 or -1, not {self.direction}")
        if self.unit not in UNITS:
            raise ValueError(f"unit must be one of {', '.join(UNITS)}, not {self.unit!r}")
        if self.scale_ticks is not None:
            if self.unit == "percent":
                raise ValueError("a percent joint's ticks per unit is its range / 100; "
                                 "give no ticks_per_deg")
            if not (math.isfinite(self.scale_ticks) and self.scale_ticks > 0):
                raise ValueError(f"ticks_per_deg must be a positive number, not "
                                 f"{self.scale_ticks!r}")
        if not math.isfinite(self.zero_tick):
            raise ValueError(f"zero_tick must be a finite number, not {self.zero_tick!r}")
        if self.homing_offset is not None:
            if "Homing_Offset" not in spec:
                raise ValueError(f"a {spec.name} has no Homing_Offset register; give no "
                                 "homing_offset")
            offset_register = spec.register("Homing_Offset")
            if not offset_register.accepts(self.homing_offset):
                low, high = offset_register.value_range
                raise ValueError(f"homing_offset {self.homing_offset} is outside the "
                                 f"{spec.name}'s {low}..{high}")
        if self.drive_mode not in (None, 0, 1):
            raise ValueError(f"drive_mode must be 0 or 1, not {self.drive_mode!r}")
        second = self.secondary
        if second is not None:
            if "Secondary_ID" not in spec:
                raise ValueError(f"a {spec.name} cannot be followed through a Secondary ID: "
                                 "a joint with two servos needs DYNAMIXEL X-series or MX(2.0)")
            if second.servo_id == self.servo_id:
                raise ValueError(f"the secondary servo needs an id of its own, not the "
                                 f"joint's {self.servo_id}")
            if (second.spec.positions, second.spec.range_deg) != (spec.positions,
                                                                  spec.range_deg):
                raise ValueError(f"the secondary {second.spec.name} counts its turn "
                                 f"differently from the {spec.name}: both take the same goal")
        for name in ("zero_tick", "min_tick", "max_tick"):
            value = getattr(self, name)
            if not spec.min_tick <= value <= spec.max_tick:
                raise ValueError(f"{name} {value} is outside the {spec.name}'s ticks "
                                 f"{spec.min_tick}..{spec.max_tick}")
        if self.min_tick >= self.max_tick:
            raise ValueError(f"min_tick {self.min_tick} must be below max_tick {self.max_tick}")
        if self.max_tick - self.min_tick < MIN_RANGE_TICKS:
            raise ValueError(f"calibrated range {self.min_tick}..{self.max_tick} spans only "
                             f"{self.max_tick - self.min_tick} ticks (at least "
                             f"{MIN_RANGE_TICKS} needed): move the joint through its whole "
                             "range while calibrating")
        if (self.lower_deg is None) != (self.upper_deg is None):
            raise ValueError("give both joint limits or neither")
        lo, hi = self.angle_range_deg
        if lo > hi:
            raise ValueError(
                f"the joint limits {self.lower_deg:g}..{self.upper_deg:g}° and the calibrated "
                f"range ({self._range_angles()[0]:.1f}..{self._range_angles()[1]:.1f}°) do not "
                "overlap: check zero_tick and direction")

    # -- the map ------------------------------------------------------------------------

    @property
    def ticks_per_deg(self) -> float:
        """Ticks per unit of the joint's angle (per degree, or per percent of its range)."""
        if self.scale_ticks is not None:
            return self.scale_ticks
        if self.unit == "percent":
            return (self.max_tick - self.min_tick) / PERCENT_SPAN
        return self.spec.positions / self.spec.range_deg

    def _range_angles(self) -> tuple[float, float]:
        a = self.ticks_to_angle(self.min_tick)
        b = self.ticks_to_angle(self.max_tick)
        return (a, b) if a <= b else (b, a)

    @property
    def angle_range_deg(self) -> tuple[float, float]:
        """The angles the joint may be commanded to: joint limits ∩ calibrated range."""
        lo, hi = self._range_angles()
        if self.lower_deg is not None and self.upper_deg is not None:   # both or neither
            lo, hi = max(lo, self.lower_deg), min(hi, self.upper_deg)
        return lo, hi

    def ticks_to_angle(self, ticks: float) -> float:
        """Joint angle in degrees for a tick reading (no clamping: a reading is a fact)."""
        return self.direction * (ticks - self.zero_tick) / self.ticks_per_deg

    def angle_to_ticks(self, angle_deg: float) -> TickGoal:
        """The tick to command for ``angle_deg``; always inside ``min_tick..max_tick``."""
        angle = float(angle_deg)
        if not math.isfinite(angle):
            raise InvalidTargetError(f"joint {self.joint}: angle {angle_deg!r} is not a finite "
                                     "number; no goal was sent")
        lo, hi = self.angle_range_deg
        clamped = angle < lo - ANGLE_EPS_DEG or angle > hi + ANGLE_EPS_DEG
        angle = min(max(angle, lo), hi)
        ticks = round(self.zero_tick + self.direction * angle * self.ticks_per_deg)
        # The clamp above already keeps the tick in range up to round-off; this makes it a
        # guarantee rather than a consequence of floating point.
        ticks = min(max(ticks, self.min_tick), self.max_tick)
        return TickGoal(ticks=ticks, clamped=clamped, angle_deg=self.ticks_to_angle(ticks))

    def with_limits(self, lower_deg: float, upper_deg: float) -> "JointCalibration":
        return replace(self, lower_deg=float(lower_deg), upper_deg=float(upper_deg))

    def of_secondary(self) -> "JointCalibration":
        """The second servo's own calibration: this joint's map and range at its id and
        model (it reads the joint's ticks), named "JOINT (secondary)"."""
        if self.secondary is None:
            raise ValueError(f"joint {self.joint} has no secondary servo")
        return replace(self, joint=self.joint + SECONDARY_SUFFIX,
                       servo_id=self.secondary.servo_id, model=self.secondary.model,
                       homing_offset=None, drive_mode=None, secondary=None)


@dataclass(frozen=True)
class Calibration:
    """The calibration of a whole arm: one :class:`JointCalibration` per joint, in the arm's
    joint order, plus the bus settings. Usually read with :func:`load_calibration`.

    Parameters
    ----------
    joints : tuple of JointCalibration
        One per joint: servo id and model, the angle <-> tick map and the calibrated range.
    protocol : {"dxl2", "dxl1", "feetech"}
        What the bus speaks; every joint's model must speak it.
    baud : int
        The bus's rate, bits per second (one the models support).
    arm : str, optional
        The arm file this calibration is for (as the file names it).
    path : str, optional
        The file it was read from.

    Raises
    ------
    ValueError
        A servo id used twice, a model of another protocol, or a rate the models lack.
    """

    joints: tuple[JointCalibration, ...]
    protocol: str
    baud: int
    arm: str | None = None
    path: str | None = None

    def __post_init__(self) -> None:
        if self.protocol not in PROTOCOLS:
            raise ValueError(f"protocol must be one of {', '.join(PROTOCOLS)}, "
                             f"not {self.protocol!r}")
        seen: dict[int, str] = {}
        for joint in self.per_servo:
            if joint.servo_id in seen:
                raise ValueError(f"servo id {joint.servo_id} is used by both "
                                 f"{seen[joint.servo_id]} and {joint.joint}")
            seen[joint.servo_id] = joint.joint
            if joint.spec.protocol != self.protocol:
                raise ValueError(f"joint {joint.joint}: a {joint.model} speaks "
                                 f"{joint.spec.protocol}, but the bus is {self.protocol}")
        for joint in self.per_servo:
            # checked here, not when a command opens the bus: a typo (100000) is bad input
            rates = sorted(rate for _, rate in joint.spec.baud_codes)
            if self.baud not in rates:
                raise BaudError(f"{self.baud} bps is not a rate the {joint.model} of joint "
                                f"{joint.joint} can run at; it can: "
                                + ", ".join(str(r) for r in rates))

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.joint for j in self.joints)

    @property
    def ids(self) -> tuple[int, ...]:
        """The joints' own servo ids, arm order: where goals go and positions are read."""
        return tuple(j.servo_id for j in self.joints)

    @property
    def per_servo(self) -> tuple[JointCalibration, ...]:
        """One calibration per servo on the bus, arm order: each joint's, and right after it
        its second servo's (:meth:`JointCalibration.of_secondary`)."""
        out = []
        for j in self.joints:
            out.append(j)
            if j.secondary is not None:
                out.append(j.of_secondary())
        return tuple(out)

    @property
    def servo_ids(self) -> tuple[int, ...]:
        """Every servo's id (:attr:`per_servo`): the joints' own and their second servos'."""
        return tuple(j.servo_id for j in self.per_servo)

    @property
    def models(self) -> dict[int, str]:
        """Model name by servo id, for every servo (:attr:`per_servo`)."""
        return {j.servo_id: j.model for j in self.per_servo}

    @property
    def secondaries(self) -> tuple[tuple[JointCalibration, SecondaryServo], ...]:
        """(joint, its second servo) for each joint that two servos turn."""
        return tuple((j, j.secondary) for j in self.joints if j.secondary is not None)

    @property
    def percent_joints(self) -> tuple[str, ...]:
        """The joints measured in percent of their range rather than degrees."""
        return tuple(j.joint for j in self.joints if j.unit == "percent")

    def joint(self, name: str) -> JointCalibration:
        for j in self.joints:
            if j.joint == name:
                return j
        raise KeyError(f"no joint {name!r} in the calibration; it has {', '.join(self.joint_names)}")

    def by_id(self, servo_id: int) -> JointCalibration:
        for j in self.joints:
            if j.servo_id == servo_id:
                return j
        raise KeyError(f"no servo id {servo_id} in the calibration; it has {self.ids}")

    def angles_to_ticks(self, angles_deg: Sequence[float]) -> tuple[dict[int, int], tuple[str, ...]]:
        """Goals for all joints: ``({servo_id: tick}, names of the joints that were clamped)``.
        Every angle is checked before anything is returned, so a NaN anywhere means no goals."""
        if len(angles_deg) != len(self.joints):
            raise InvalidTargetError(f"{len(angles_deg)} angles given for "
                                     f"{len(self.joints)} joints ({', '.join(self.joint_names)})")
        goals = [j.angle_to_ticks(a) for j, a in zip(self.joints, angles_deg)]
        return ({j.servo_id: g.ticks for j, g in zip(self.joints, goals)},
                tuple(j.joint for j, g in zip(self.joints, goals) if g.clamped))

    def clamp_angles(self, angles_deg: Sequence[float]) -> tuple[tuple[float, ...], tuple[str, ...]]:
        """The pose moved into each joint's commandable range (its limits ∩ the calibrated
        range), and the names of the joints that had to move (by more than 1e-9°)."""
        pose, clamped = [], []
        for joint, angle in zip(self.joints, angles_deg):
            lo, hi = joint.angle_range_deg
            inside = min(max(angle, lo), hi)
            if abs(inside - angle) > 1e-9:
                clamped.append(joint.joint)
            pose.append(inside)
        return tuple(pose), tuple(clamped)

    def ticks_to_angles(self, ticks: Mapping[int, float]) -> tuple[float, ...]:
        """Joint angles (degrees, arm order) for a reading ``{servo_id: tick}``."""
        return tuple(j.ticks_to_angle(ticks[j.servo_id]) for j in self.joints)

    def bind(self, arm) -> "Calibration":
        """This calibration with the arm's joint limits attached, checked against the arm:
        every joint of the arm must be calibrated (order taken from the arm). A percent joint
        keeps its calibrated range as its limits (the arm's are in degrees)."""
        names = tuple(arm.joint_names)
        mismatch = joints_mismatch(self.joint_names, names)
        if mismatch:
            raise ConfigError(f"joints do not match the arm {getattr(arm, 'name', '')}: "
                              + mismatch, path=self.path, field="joints")
        joints = []
        # the tool joints: the arm file's, and the one LeRobot reads in percent by its name
        tools = tuple(getattr(arm, "tools", ()) or ()) + (LEROBOT_GRIPPER,)
        for name, (lo, hi) in zip(names, arm.limits_deg):
            joint = self.joint(name)
            if joint.unit == "percent":
                if name not in tools:
                    # its own range would be its limit: the arm's limits would not bind
                    raise ConfigError(
                        f'unit = "percent" on {name}, a joint of the arm that places the tip '
                        f"(its limits are {lo:g}..{hi:g}°): a percent joint is held only to "
                        "its calibrated range, which would let it past those limits",
                        path=self.path, field=f"joints.{name}.unit",
                        hint="percent is for the arm file's tool joints (tools = [...]) and "
                             "a joint named gripper; give this joint degrees")
                # the arm's limits are degrees; a percent joint's own range is its limit
                lo, hi = joint._range_angles()
            try:
                bound = joint.with_limits(lo, hi)
            except ValueError as error:
                raise ConfigError(str(error), path=self.path, field=f"joints.{name}") from None
            if bound.unit == "deg":
                _check_scale(bound, lo, hi, path=self.path)
            joints.append(bound)
        return replace(self, joints=tuple(joints))


def _check_scale(joint: JointCalibration, lower_deg: float, upper_deg: float, *,
                 path: str | None) -> None:
    """ConfigError when the joint's ``ticks_per_deg`` is so far above its model's that the
    shaft, commanded to the ends of its range, would turn past the arm's limits
    ``lower_deg..upper_deg`` (by more than a tick)."""
    model = joint.spec.positions / joint.spec.range_deg      # the model's ticks per degree
    scale = joint.ticks_per_deg / model
    lo, hi = joint.angle_range_deg
    slack = 1.0 / model + ANGLE_EPS_DEG
    turned = (lo * scale, hi * scale)           # what the shaft turns from its zero
    if turned[0] >= lower_deg - slack and turned[1] <= upper_deg + slack:
        return
    end = turned[0] if turned[0] < lower_deg - slack else turned[1]
    raise ConfigError(
        f"ticks_per_deg {joint.ticks_per_deg:g} is far from the {joint.model}'s {model:g}: "
        f"commanded to the end of its range ({lo if end == turned[0] else hi:.1f}°), the shaft "
        f"would turn {end:.1f}°, past the arm's limits {lower_deg:g}..{upper_deg:g}°",
        path=path, field=f"joints.{joint.joint}.ticks_per_deg",
        hint="leave ticks_per_deg out (the model's is used), or calibrate again")


# -- files ------------------------------------------------------------------------------------

_JOINT_KEYS = {"id": int, "model": str, "zero_tick": float, "direction": int,
               "min_tick": int, "max_tick": int}
_OPTIONAL_JOINT_KEYS = {"ticks_per_deg": float, "unit": str, "homing_offset": int,
                        "drive_mode": int, "secondary": Mapping}


def _check_type(value, kind, *, path, field):
    if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
        raise ConfigError(f"must be an integer, not {value!r}", path=path, field=field)
    if kind is float and (isinstance(value, bool) or not isinstance(value, (int, float))):
        raise ConfigError(f"must be a number, not {value!r}", path=path, field=field)
    if kind is str and not isinstance(value, str):
        raise ConfigError(f"must be a string, not {value!r}", path=path, field=field)
    return value


def parse_calibration(data: Mapping, *, path: str | None = None) -> Calibration:
    """A :class:`Calibration` from the parsed TOML mapping; errors name the file and field."""
    unknown = set(data) - {"arm", "protocol", "baud", "joints"}
    if unknown:
        raise ConfigError(f"unknown key(s) {', '.join(sorted(unknown))}; expected arm, protocol, "
                          "baud, [joints.NAME]", path=path, field=sorted(unknown)[0])
    for key in ("protocol", "baud", "joints"):
        if key not in data:
            raise ConfigError("missing", path=path, field=key)
    protocol = _check_type(data["protocol"], str, path=path, field="protocol")
    if protocol not in PROTOCOLS:
        raise ConfigError(f"{protocol!r} is not a protocol; use one of {', '.join(PROTOCOLS)}",
                          path=path, field="protocol")
    baud = _check_type(data["baud"], int, path=path, field="baud")
    if baud <= 0:
        raise ConfigError(f"{baud} is not a baud rate", path=path, field="baud")
    arm = data.get("arm")
    if arm is not None:
        _check_type(arm, str, path=path, field="arm")
    if not isinstance(data["joints"], Mapping) or not data["joints"]:
        raise ConfigError("needs one [joints.NAME] table per joint", path=path, field="joints")
    joints = []
    for name, entry in data["joints"].items():
        where = f"joints.{name}"
        if not isinstance(entry, Mapping):
            raise ConfigError("must be a table", path=path, field=where)
        unknown = set(entry) - set(_JOINT_KEYS) - set(_OPTIONAL_JOINT_KEYS)
        if unknown:
            raise ConfigError(f"unknown key(s) {', '.join(sorted(unknown))}; expected "
                              + ", ".join(_JOINT_KEYS) + " (optional: "
                              + ", ".join(_OPTIONAL_JOINT_KEYS) + ")", path=path, field=where)
        for key, kind in _JOINT_KEYS.items():
            if key not in entry:
                raise ConfigError("missing", path=path, field=f"{where}.{key}")
            _check_type(entry[key], kind, path=path, field=f"{where}.{key}")
        for key, kind in _OPTIONAL_JOINT_KEYS.items():
            if key in entry:
                _check_type(entry[key], kind, path=path, field=f"{where}.{key}")
        try:
            joint = JointCalibration(
                joint=name, servo_id=entry["id"], model=entry["model"],
                zero_tick=entry["zero_tick"], direction=entry["direction"],
                min_tick=entry["min_tick"], max_tick=entry["max_tick"],
                unit=entry.get("unit", "deg"),
                scale_ticks=(float(entry["ticks_per_deg"]) if "ticks_per_deg" in entry
                             else None),
                homing_offset=entry.get("homing_offset"), drive_mode=entry.get("drive_mode"))
        except ValueError as error:
            raise ConfigError(str(error), path=path, field=where) from None
        if "secondary" in entry:
            field_name = f"{where}.secondary"
            secondary = parse_secondary(entry["secondary"], joint.model, path=path, field=field_name)
            try:
                joint = replace(joint, secondary=secondary)
            except ValueError as error:
                raise ConfigError(str(error), path=path, field=field_name) from None
        joints.append(joint)
    try:
        calibration = Calibration(joints=tuple(joints), protocol=protocol, baud=baud, arm=arm,
                                  path=path)
    except BaudError as error:
        raise ConfigError(str(error), path=path, field="baud") from None
    except ValueError as error:
        raise ConfigError(str(error), path=path, field="joints") from None
    return calibration


def joints_mismatch(given: Sequence[str], arm_names: Sequence[str]) -> str:
    """How the joint names of a file differ from an arm's, in words ("missing elbow;
    unknown to the arm: wrist"), or "" when every joint of the arm is there and no other."""
    missing = [n for n in arm_names if n not in given]
    extra = [n for n in given if n not in arm_names]
    parts = []
    if missing:
        parts.append("missing " + ", ".join(missing))
    if extra:
        parts.append("unknown to the arm: " + ", ".join(extra))
    return "; ".join(parts)


def load_calibration(path: str | Path, arm=None, *,
                     template: Calibration | None = None) -> Calibration:
    """Read and validate a calibration file: servokin's TOML, or a LeRobot JSON file.

    Parameters
    ----------
    path : str or Path
        The file; a shipped name (``thesis-arm-xl430.toml``) is found from any directory.
    arm : Arm, optional
        Check the calibration against this arm and attach its joint limits (see
        :meth:`Calibration.bind`).
    template : Calibration, optional
        For a LeRobot file (``.json``), which names no servo models: the calibration that
        gives them (see :func:`parse_lerobot`).

    Returns
    -------
    Calibration
        Bound to ``arm`` when one is given.

    Raises
    ------
    ConfigError
        The file is missing or malformed (naming the field), a LeRobot file comes without
        ``template``, or the joints do not match the arm's.
    """
    from .lerobot import is_lerobot_file, load_lerobot

    file = resolve(path, what="calibration file")
    if is_lerobot_file(file):
        if template is None:
            raise ConfigError("a LeRobot calibration names no servo models: read it with the "
                              "arm's own calibration as the template", path=file)
        return load_lerobot(file, template, arm)
    calibration = parse_calibration(read_toml(file), path=str(file))
    return calibration.bind(arm) if arm is not None else calibration


def dumps_calibration(calibration: Calibration, *, comment: str | None = None) -> str:
    """The TOML text of a calibration (what :func:`save_calibration` writes)."""
    lines = []
    if comment:
        lines += toml_comment(comment) + [""]
    if calibration.arm:
        lines.append(f"arm = {_toml_string(calibration.arm)}")
    lines += [f"protocol = {_toml_string(calibration.protocol)}", f"baud = {calibration.baud}"]
    for j in calibration.joints:
        lines += ["", f"[joints.{_toml_key(j.joint)}]", f"id = {j.servo_id}",
                  f"model = {_toml_string(j.model)}", f"zero_tick = {_number(j.zero_tick)}",
                  f"direction = {j.direction}", f"min_tick = {j.min_tick}",
                  f"max_tick = {j.max_tick}"]
        if j.unit != "deg":
            lines.append(f"unit = {_toml_string(j.unit)}")
        if j.scale_ticks is not None:
            lines.append(f"ticks_per_deg = {_number(j.scale_ticks)}")
        if j.homing_offset is not None:
            lines.append(f"homing_offset = {j.homing_offset}")
        if j.drive_mode is not None:
            lines.append(f"drive_mode = {j.drive_mode}")
        if j.secondary is not None:
            lines.append(f"secondary = {{ id = {j.secondary.servo_id}, model = "
                         f"{_toml_string(j.secondary.model)}, reverse = "
                         f"{'true' if j.secondary.reverse else 'false'} }}")
    return "\n".join(lines) + "\n"


def _number(value: float) -> str:
    """An integral value without a decimal point, any other as Python's shortest repr (which
    TOML reads back to the same float)."""
    return str(int(value)) if float(value).is_integer() else repr(float(value))


def save_calibration(calibration: Calibration, path: str | Path, *,
                     comment: str | None = None) -> Path:
    """Write a calibration as servokin's TOML, atomically: a temporary file in the same
    folder, fsync, rename over ``path``; what would be written is read back first, so a file
    that cannot be read is never saved.

    Parameters
    ----------
    calibration : Calibration
        What to write (its joints, bus settings and the arm it names).
    path : str or Path
        The file; one already there is replaced only once the new text is complete.
    comment : str, optional
        Lines for the top of the file, written as TOML comments.

    Returns
    -------
    Path
        ``path``, written.
    """
    target = Path(path)
    text = dumps_calibration(calibration, comment=comment)
    # Parse what we are about to write: a calibration that cannot be read back is never saved.
    parse_calibration(tomllib.loads(text), path=str(target))
    return atomic_write_text(target, text)


# LeRobot normalises the motor named "gripper" to 0..100 (RANGE_0_100) on its SO and Koch arms
# and teleoperators; every other motor to degrees when degrees are enabled.
LEROBOT_GRIPPER = "gripper"
