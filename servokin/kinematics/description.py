"""The arm description: joints in a tree, named end effectors (tips), loaded from TOML.

An arm file (see ``calibration/thesis-arm.toml``) holds::

    name = "thesis-arm"          # optional, defaults to the file name
    units = "unit"               # length unit of every origin, target and tolerance
    tolerance = 0.01             # default IK tolerance, in units
    axes = "+y,+x,+z"            # optional: the base-frame axes that point up, to the arm's
                                 # left and forward (what the jog's arrow keys move along)

    [[joints]]                   # one table per joint; a parent comes before its children
    name = "shoulder_ud"
    parent = "base"              # "base" or an earlier joint
    kind = "revolute"            # or "prismatic"
    axis = [1, 0, 0]             # in the joint's own frame, any length but zero
    origin = [1.2, 6.4, 0.0]     # offset from the parent's frame (the link), in units
    rpy_deg = [0, 0, 0]          # optional fixed rotation of the frame (roll, pitch, yaw)
    limits_deg = [-90, 90]       # revolute; a prismatic joint has limits = [lo, hi] in units
    rest_deg = 0                 # revolute; a prismatic joint has rest = value in units

    [[tips]]
    name = "hand"
    parent = "elbow"
    origin = [0, 0, 1.5]

A joint's frame is its parent's frame, moved by ``origin``, turned by ``rpy_deg`` and then by
the joint itself (about or along ``axis``). Adding a joint is a table in the file: forward
kinematics, the Jacobian and every iterative solver work from these numbers alone.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError
from ..resources import resolve

REVOLUTE = "revolute"
PRISMATIC = "prismatic"
BASE = "base"

_TOP_KEYS = {"name", "description", "units", "tolerance", "axes", "joints", "tips"}
_JOINT_KEYS = {"name", "parent", "kind", "axis", "origin", "rpy_deg", "limits_deg", "rest_deg",
               "limits", "rest"}
_TIP_KEYS = {"name", "parent", "origin"}

#: The largest length (origin component, prismatic limit, tolerance) an arm file may give, in
#: its units: a kilometre even in millimetres. Beyond, the maths overflows (a 1e160 link) or
#: the solvers' recursion runs away (an origin of 1e308), so it is refused as bad input.
MAX_LENGTH = 1e6
#: The largest angle (limits, rest, rpy) in degrees: ten turns.
MAX_ANGLE_DEG = 3600.0


@dataclass(frozen=True)
class Joint:
    """One joint. ``lower``/``upper``/``rest`` are radians (revolute) or units (prismatic);
    ``axis`` is a unit vector in the joint's frame; ``rotation`` the fixed frame rotation as a
    row-major 3x3 tuple (identity when the file gives no ``rpy_deg``)."""

    name: str
    parent: str
    kind: str
    axis: tuple[float, float, float]
    origin: tuple[float, float, float]
    rotation: tuple[float, ...]
    lower: float
    upper: float
    rest: float

    @property
    def revolute(self) -> bool:
        return self.kind == REVOLUTE


@dataclass(frozen=True)
class Tip:
    """A named end effector: a point fixed in its parent joint's frame."""

    name: str
    parent: str
    origin: tuple[float, float, float]


IDENTITY = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


def rotation_from_rpy_deg(roll: float, pitch: float, yaw: float) -> tuple[float, ...]:
    """Row-major R = Rz(yaw)·Ry(pitch)·Rx(roll) (the URDF convention), angles in degrees."""
    cr, sr = math.cos(math.radians(roll)), math.sin(math.radians(roll))
    cp, sp = math.cos(math.radians(pitch)), math.sin(math.radians(pitch))
    cy, sy = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    return (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr)


class _Reader:
    """Validates the fields of one parsed file, naming file and field in every error."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, field: str | None, message: str, hint: str | None = None):
        raise ConfigError(message, path=self.path, field=field, hint=hint)

    def table(self, value, field: str, keys: set[str]) -> dict:
        if not isinstance(value, dict):
            self.fail(field, f"must be a table, not {type(value).__name__}")
        unknown = sorted(set(value) - keys)
        if unknown:
            self.fail(f"{field}.{unknown[0]}" if field else unknown[0], "unknown key",
                      hint="known keys: " + ", ".join(sorted(keys)))
        return value

    def required(self, table: dict, key: str, field: str):
        """``table[key]``; a key that is not there is the error "``field.key``: missing"."""
        if key not in table:
            self.fail(f"{field}.{key}", "missing")
        return table[key]

    def number(self, value, field: str, *, positive: bool = False,
               bound: float = MAX_LENGTH) -> float:
        """A finite number of magnitude at most ``bound`` (positive, if asked)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(field, f"must be a number, not {value!r}")
        number = float(value)
        if not math.isfinite(number):
            self.fail(field, f"must be finite, not {value!r}")
        if positive and number <= 0.0:
            self.fail(field, f"must be positive, not {value!r}")
        if abs(number) > bound:
            self.fail(field, f"{value!r} is too large: at most {bound:g} in magnitude")
        return number

    def text(self, value, field: str) -> str:
        if not isinstance(value, str) or not value.strip():
            self.fail(field, f"must be a non-empty string, not {value!r}")
        return value.strip()

    def name(self, value, field: str) -> str:
        name = self.text(value, field)
        if not all(ch.isalnum() or ch in "_-" for ch in name):
            self.fail(field, f"{name!r} may hold only letters, digits, '_' and '-'")
        return name

    def vector(self, value, field: str, size: int = 3, *,
               bound: float = MAX_LENGTH) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != size:
            self.fail(field, f"must be a list of {size} numbers, not {value!r}")
        return tuple(self.number(v, f"{field}[{i}]", bound=bound) for i, v in enumerate(value))


def _field(group: str, index: int, raw) -> str:
    """``joints.elbow`` when the entry has a usable name, else ``joints[2]``."""
    name = raw.get("name") if isinstance(raw, dict) else None
    if isinstance(name, str) and name.strip():
        return f"{group}.{name.strip()}"
    return f"{group}[{index}]"


def _read_joint(reader: _Reader, raw, index: int, known: set[str]) -> Joint:
    field = _field("joints", index, raw)
    table = reader.table(raw, field, _JOINT_KEYS)
    name = reader.name(reader.required(table, "name", field), f"{field}.name")
    field = f"joints.{name}"
    if name in known or name == BASE:
        reader.fail(f"{field}.name", f"joint name {name!r} is used twice or is reserved")
    parent = reader.name(table.get("parent", BASE), f"{field}.parent")
    if parent != BASE and parent not in known:
        reader.fail(f"{field}.parent", f"unknown parent {parent!r}",
                    hint="a parent must be 'base' or a joint listed above this one")
    kind = reader.text(table.get("kind", REVOLUTE), f"{field}.kind")
    if kind not in (REVOLUTE, PRISMATIC):
        reader.fail(f"{field}.kind", f"must be 'revolute' or 'prismatic', not {kind!r}")
    axis = reader.vector(reader.required(table, "axis", field), f"{field}.axis")
    norm = math.sqrt(sum(v * v for v in axis))
    if norm < 1e-12:
        reader.fail(f"{field}.axis", "must not be the zero vector")
    axis = tuple(v / norm for v in axis)
    origin = reader.vector(table.get("origin", [0.0, 0.0, 0.0]), f"{field}.origin")
    rotation = IDENTITY
    if "rpy_deg" in table:
        rotation = rotation_from_rpy_deg(*reader.vector(table["rpy_deg"], f"{field}.rpy_deg",
                                                        bound=MAX_ANGLE_DEG))

    if kind == REVOLUTE:
        limits_key, rest_key, to_internal = "limits_deg", "rest_deg", math.radians
        wrong = [k for k in ("limits", "rest") if k in table]
        bound = MAX_ANGLE_DEG
    else:
        limits_key, rest_key, to_internal = "limits", "rest", float
        wrong = [k for k in ("limits_deg", "rest_deg") if k in table]
        bound = MAX_LENGTH
    if wrong:
        reader.fail(f"{field}.{wrong[0]}", f"does not apply to a {kind} joint",
                    hint=f"use {limits_key} and {rest_key}")
    lower, upper = reader.vector(reader.required(table, limits_key, field),
                                 f"{field}.{limits_key}", 2, bound=bound)
    if not lower < upper:
        reader.fail(f"{field}.{limits_key}",
                    f"lower limit {lower:g} must be below upper limit {upper:g}")
    rest = reader.number(table.get(rest_key, 0.0), f"{field}.{rest_key}", bound=bound)
    if not lower <= rest <= upper:
        reader.fail(f"{field}.{rest_key}", f"{rest:g} is outside the limits [{lower:g}, {upper:g}]")
    return Joint(name, parent, kind, axis, origin, rotation,
                 to_internal(lower), to_internal(upper), to_internal(rest))


def _read_tip(reader: _Reader, raw, index: int, joints: set[str], tips: set[str]) -> Tip:
    field = _field("tips", index, raw)
    table = reader.table(raw, field, _TIP_KEYS)
    name = reader.name(reader.required(table, "name", field), f"{field}.name")
    field = f"tips.{name}"
    if name in tips or name in joints:
        reader.fail(f"{field}.name", f"name {name!r} is already used by a joint or tip")
    parent = reader.name(reader.required(table, "parent", field), f"{field}.parent")
    if parent not in joints:
        reader.fail(f"{field}.parent", f"unknown joint {parent!r}",
                    hint="a tip hangs from a joint of the arm")
    origin = reader.vector(table.get("origin", [0.0, 0.0, 0.0]), f"{field}.origin")
    return Tip(name, parent, origin)


@dataclass(frozen=True)
class ArmSpec:
    """What an arm file says, validated (the :class:`~servokin.kinematics.Arm` adds the maths)."""

    name: str
    description: str
    units: str
    tolerance: float
    joints: tuple[Joint, ...]
    tips: tuple[Tip, ...]
    path: str | None = None
    #: up, left, forward as signed base-frame axes ("+y", "+x", "+z"); None: not given
    axes: tuple[str, str, str] | None = None


def parse_arm(data: dict, path: str | Path = "<arm>") -> ArmSpec:
    """Validate an already parsed TOML document; every error names ``path`` and the field."""
    reader = _Reader(Path(path))
    reader.table(data, "", _TOP_KEYS)
    name = reader.name(data.get("name", Path(path).stem), "name")
    description = data.get("description", "")
    if not isinstance(description, str):
        reader.fail("description", "must be a string")
    if "units" not in data:
        reader.fail("units", "missing", hint='say what the lengths are in, e.g. units = "mm"')
    units = reader.text(data["units"], "units")
    if "tolerance" not in data:
        reader.fail("tolerance", "missing", hint="the default IK tolerance, in the arm's units")
    tolerance = reader.number(data["tolerance"], "tolerance", positive=True)

    raw_joints = data.get("joints")
    if not isinstance(raw_joints, list) or not raw_joints:
        reader.fail("joints", "the arm needs at least one [[joints]] table")
    joints: list[Joint] = []
    names: set[str] = set()
    for index, raw in enumerate(raw_joints):
        joint = _read_joint(reader, raw, index, names)
        joints.append(joint)
        names.add(joint.name)

    raw_tips = data.get("tips")
    if not isinstance(raw_tips, list) or not raw_tips:
        reader.fail("tips", "the arm needs at least one [[tips]] table (an end effector)")
    tips: list[Tip] = []
    tip_names: set[str] = set()
    for index, raw in enumerate(raw_tips):
        tip = _read_tip(reader, raw, index, names, tip_names)
        tips.append(tip)
        tip_names.add(tip.name)
    axes = _read_axes(reader, data["axes"]) if "axes" in data else None
    return ArmSpec(name, description, units, tolerance, tuple(joints), tuple(tips), str(path),
                   axes)


def _read_axes(reader: _Reader, value) -> tuple[str, str, str]:
    """``"+z,+y,+x"`` -> ("+z", "+y", "+x"): up, left, forward, three different axes."""
    parts = [p.strip().lower() for p in value.split(",")] if isinstance(value, str) else []
    picked = []
    for part in parts:
        name = part.lstrip("+-")
        if len(part) - len(name) > 1 or name not in ("x", "y", "z"):
            break
        picked.append(("-" if part.startswith("-") else "+") + name)
    if len(picked) != 3 or len(parts) != 3 or len({p[1] for p in picked}) != 3:
        reader.fail("axes", f"{value!r} is not three different axes for up, left and forward",
                    hint='for example "+y,+x,+z" (y up, x to the left, z forward)')
    return tuple(picked)


def read_arm_spec(path: str | Path) -> ArmSpec:
    """Read and validate an arm file (user path, or a shipped file of the same name)."""
    file = resolve(path, what="arm description")
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except UnicodeDecodeError as error:
        raise ConfigError(f"not UTF-8 text ({error.reason})", path=file) from None
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"not valid TOML: {error}", path=file) from None
    except OSError as error:
        raise ConfigError(f"cannot read: {error.strerror}", path=file) from None
    return parse_arm(data, file)
