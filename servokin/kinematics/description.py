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
    rpy_deg = [0, 0, 0]          # optional orientation of the tip's frame
    tool_axis = [0, 0, 1]        # optional: the direction the tool points, in the tip's
                                 # frame (pose goals: ik/move --approach, --pitch, --roll)

Optional top-level keys: ``tip = "hand"`` (the default end effector: commands and solves that
name none use it, instead of choosing among several by their workspaces) and
``tools = ["gripper"]`` (joints that work a tool rather than place the tip). A joint may have
``kind = "continuous"`` (revolute, with ``limits_deg`` the range the servo is allowed),
``mass_kg`` and ``com`` (the mass of the link it moves and its centre of mass in the joint's
frame: see :mod:`~servokin.kinematics.masses`, with the top-level ``payload_kg``),
``rotation = [[...], [...], [...]]`` (the fixed rotation as matrix rows, instead of
``rpy_deg``) and ``mimic = {joint = "finger_l", multiplier = -1, offset = 0}`` (it follows
that joint and is not driven itself, as URDF's ``<mimic>``).

An arm file may instead take its joints and tips from a URDF beside it (see
:mod:`~servokin.kinematics.urdf`) and add only what URDF lacks::

    name = "so101-arm"
    urdf = "so101.urdf"          # relative to this file (or a shipped file of that name)
    tip = "gripper_frame_link"   # default end effector (a link of the URDF)
    tolerance = 0.0005           # in the URDF's metres
    tools = ["gripper"]
    tool_axis = [0, 0, 1]        # the default tip's tool axis in its link's frame (this is
                                 # the default for a URDF link: its z axis)
    [rest_deg]                   # rest pose per joint (default: 0, or the middle of the range)
    shoulder_lift = -30

A joint's frame is its parent's frame, moved by ``origin``, turned by ``rpy_deg`` and then by
the joint itself (about or along ``axis``). Adding a joint is a table in the file: forward
kinematics, the Jacobian and every iterative solver work from these numbers alone.
"""

from __future__ import annotations

from typing import NoReturn

import math
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import ConfigError
from ..fileio import read_text, toml_comment, toml_string
from .masses import (Inertial, check_units_for_masses, combined, down_from_axes,
                     read_joint_mass, read_payload)

REVOLUTE = "revolute"
CONTINUOUS = "continuous"
PRISMATIC = "prismatic"
BASE = "base"
KINDS = (REVOLUTE, CONTINUOUS, PRISMATIC)

_TOP_KEYS = {"name", "description", "units", "tolerance", "joints", "tips", "tip", "tools",
             "axes", "payload_kg"}
_URDF_TOP_KEYS = {"name", "description", "units", "tolerance", "urdf", "tip", "tools",
                  "rest_deg", "rest", "axes", "tool_axis", "payload_kg"}
_JOINT_KEYS = {"name", "parent", "kind", "axis", "origin", "rpy_deg", "rotation", "limits_deg",
               "rest_deg", "limits", "rest", "mimic", "mass_kg", "com"}
_MIMIC_KEYS = {"joint", "multiplier", "offset"}
_TIP_KEYS = {"name", "parent", "origin", "rpy_deg", "rotation", "tool_axis"}


@dataclass(frozen=True)
class Mimic:
    """A joint that follows another: its value is ``multiplier * value(joint) + offset``
    (radians or units, as the joints are)."""

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0

#: The largest length (origin component, prismatic limit, tolerance) an arm file may give, in
#: its units: a kilometre even in millimetres. Beyond, the maths overflows (a 1e160 link) or
#: the solvers' recursion runs away (an origin of 1e308), so it is refused as bad input.
MAX_LENGTH = 1e6
#: The largest angle (limits, rest, rpy) in degrees: ten turns.
MAX_ANGLE_DEG = 3600.0
#: The most moving joints an arm may have: no servo bus carries more than a few dozen, and
#: the solvers' cost grows with the square of the chain's length.
MAX_JOINTS = 64
#: The most links (and so tips) a URDF may have, fixed ones included.
MAX_LINKS = 256


@dataclass(frozen=True)
class Joint:
    """One joint. ``lower``/``upper``/``rest`` are radians (revolute, continuous) or units
    (prismatic); ``axis`` is a unit vector in the joint's frame; ``rotation`` the fixed frame
    rotation as a row-major 3x3 tuple (identity when the file gives none); ``mimic`` set when
    the joint is not driven itself but follows another (URDF ``<mimic>``)."""

    name: str
    parent: str
    kind: str
    axis: tuple[float, float, float]
    origin: tuple[float, float, float]
    rotation: tuple[float, ...]
    lower: float
    upper: float
    rest: float
    mimic: Mimic | None = None
    #: Why the joint cannot move (its range is empty, as a URDF may give it: lower = upper),
    #: or None: a chain through it is refused with this reason.
    empty_range: str | None = None

    @property
    def revolute(self) -> bool:
        return self.kind != PRISMATIC


@dataclass(frozen=True)
class Tip:
    """A named frame fixed to a joint's frame (``parent``, or ``"base"``): an end effector, or
    in a URDF arm any link. ``origin`` is its position and ``rotation`` (row-major 3x3) its
    orientation in the parent's frame. ``tool_axis`` is the unit direction the tool points
    along, in the tip's own frame (a URDF tip: its z axis), or None when the file gives none."""

    name: str
    parent: str
    origin: tuple[float, float, float]
    rotation: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    tool_axis: tuple[float, float, float] | None = None


IDENTITY = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
#: How far from orthonormal (largest entry of RᵀR − I) a ``rotation`` in a file may be.
ROTATION_TOLERANCE = 1e-9


def rpy_from_rotation(rotation) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in radians of a row-major rotation, the inverse of
    :func:`rotation_from_rpy` (pitch in [-pi/2, pi/2]; at pitch = ±pi/2 yaw is 0)."""
    r00, _, _, r10, r11, r12, r20, r21, r22 = rotation
    pitch = math.atan2(-r20, math.hypot(r00, r10))
    if math.hypot(r00, r10) < 1e-12:
        return math.atan2(-r12, r11), pitch, 0.0
    return math.atan2(r21, r22), pitch, math.atan2(r10, r00)


def rotation_error(rotation) -> float:
    """Largest entry of RᵀR − I and of det(R) − 1: zero for a proper rotation."""
    r = rotation
    worst = 0.0
    for i in range(3):
        for j in range(3):
            dot = sum(r[3 * k + i] * r[3 * k + j] for k in range(3))
            worst = max(worst, abs(dot - (1.0 if i == j else 0.0)))
    det = (r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6])
           + r[2] * (r[3] * r[7] - r[4] * r[6]))
    return max(worst, abs(det - 1.0))


def rotation_from_rpy_deg(roll: float, pitch: float, yaw: float) -> tuple[float, ...]:
    """Row-major R = Rz(yaw)·Ry(pitch)·Rx(roll) (the URDF convention), angles in degrees."""
    return rotation_from_rpy(math.radians(roll), math.radians(pitch), math.radians(yaw))


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, ...]:
    """Row-major R = Rz(yaw)·Ry(pitch)·Rx(roll): URDF's fixed-axis roll-pitch-yaw, radians."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr)


class _Reader:
    """Validates the fields of one parsed file, naming file and field in every error."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, field: str | None, message: str, hint: str | None = None) -> NoReturn:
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

    def vector3(self, value, field: str) -> tuple[float, float, float]:
        """A list of three numbers (see :meth:`vector`)."""
        x, y, z = self.vector(value, field)
        return (x, y, z)

    def frame_rotation(self, table: dict, field: str) -> tuple[float, ...]:
        """The fixed rotation of a joint or tip: ``rpy_deg`` (roll, pitch, yaw) or ``rotation``
        (three rows of a rotation matrix; exact where degrees would round), else identity."""
        if "rpy_deg" in table and "rotation" in table:
            self.fail(f"{field}.rotation", "give rpy_deg or rotation, not both")
        if "rpy_deg" in table:
            return rotation_from_rpy_deg(*self.vector(table["rpy_deg"], f"{field}.rpy_deg",
                                                      bound=MAX_ANGLE_DEG))
        if "rotation" not in table:
            return IDENTITY
        rows = table["rotation"]
        if not isinstance(rows, list) or len(rows) != 3:
            self.fail(f"{field}.rotation", "must be three rows of three numbers")
        rotation = tuple(v for i, row in enumerate(rows)
                         for v in self.vector(row, f"{field}.rotation[{i}]"))
        if rotation_error(rotation) > ROTATION_TOLERANCE:
            self.fail(f"{field}.rotation", "is not a rotation matrix (orthonormal, det = 1)")
        return rotation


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
    if kind not in KINDS:
        reader.fail(f"{field}.kind",
                    f"must be 'revolute', 'continuous' or 'prismatic', not {kind!r}")
    ax, ay, az = reader.vector3(reader.required(table, "axis", field), f"{field}.axis")
    norm = math.sqrt(sum(v * v for v in (ax, ay, az)))
    if norm < 1e-12:
        reader.fail(f"{field}.axis", "must not be the zero vector")
    axis = (ax / norm, ay / norm, az / norm)
    origin = reader.vector3(table.get("origin", [0.0, 0.0, 0.0]), f"{field}.origin")
    rotation = reader.frame_rotation(table, field)

    if kind != PRISMATIC:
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
    mimic = None
    if "mimic" in table:
        raw_mimic = reader.table(table["mimic"], f"{field}.mimic", _MIMIC_KEYS)
        mimic = Mimic(reader.name(reader.required(raw_mimic, "joint", f"{field}.mimic"),
                                  f"{field}.mimic.joint"),
                      reader.number(raw_mimic.get("multiplier", 1.0), f"{field}.mimic.multiplier"),
                      reader.number(raw_mimic.get("offset", 0.0), f"{field}.mimic.offset"))
    return Joint(name, parent, kind, axis, origin, rotation,
                 to_internal(lower), to_internal(upper), to_internal(rest), mimic)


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
    origin = reader.vector3(table.get("origin", [0.0, 0.0, 0.0]), f"{field}.origin")
    tool_axis = None
    if "tool_axis" in table:
        tool_axis = _unit(reader, table["tool_axis"], f"{field}.tool_axis")
    return Tip(name, parent, origin, reader.frame_rotation(table, field), tool_axis)


def _unit(reader: _Reader, raw, field: str) -> tuple[float, float, float]:
    """A direction in a file, scaled to unit length (a zero vector is refused)."""
    x, y, z = reader.vector(raw, field)
    norm = math.sqrt(x * x + y * y + z * z)
    if not norm > 1e-12:
        reader.fail(field, "must be a direction (a non-zero vector)")
    return (x / norm, y / norm, z / norm)


@dataclass(frozen=True)
class ArmSpec:
    """What an arm file says, validated (the :class:`~servokin.kinematics.Arm` adds the maths).

    ``tips`` lists the default end effector first when ``default_tip`` is set (then commands
    that name no tip use it); ``tools`` are joints that work a tool (a gripper) rather than
    place a tip; ``urdf`` the URDF file the joints and tips were read from, if any."""

    name: str
    description: str
    units: str
    tolerance: float
    joints: tuple[Joint, ...]
    tips: tuple[Tip, ...]
    path: str | None = None
    default_tip: str | None = None
    tools: tuple[str, ...] = ()
    urdf: str | None = None
    #: up, left, forward as signed base-frame axes ("+y", "+x", "+z"); None: not given
    axes: tuple[str, str, str] | None = None
    #: the links' masses (see :mod:`~servokin.kinematics.masses`); empty: none given
    inertials: tuple[Inertial, ...] = ()
    #: what the tip carries unless told otherwise, kg
    payload_kg: float = 0.0
    #: the unit vector pointing down in the base frame
    down: tuple[float, float, float] = (0.0, 0.0, -1.0)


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
    if isinstance(raw_joints, list) and len(raw_joints) > MAX_JOINTS:
        reader.fail("joints", f"{len(raw_joints)} joints: an arm may have at most {MAX_JOINTS}")
    joints: list[Joint] = []
    names: set[str] = set()
    inertials: list[Inertial] = []
    for index, raw in enumerate(raw_joints):
        joint = _read_joint(reader, raw, index, names)
        joints.append(joint)
        names.add(joint.name)
        inertial = read_joint_mass(reader, raw, f"joints.{joint.name}", joint.name)
        if inertial is not None:
            inertials.append(inertial)
    driven = {j.name for j in joints if j.mimic is None}
    for joint in joints:
        if joint.mimic is not None and joint.mimic.joint not in driven:
            reader.fail(f"joints.{joint.name}.mimic.joint",
                        f"{joint.mimic.joint!r} is not a joint of the arm that is driven itself",
                        hint="a mimic joint follows a joint without a mimic of its own")

    raw_tips = data.get("tips")
    if not isinstance(raw_tips, list) or not raw_tips:
        reader.fail("tips", "the arm needs at least one [[tips]] table (an end effector)")
    if isinstance(raw_tips, list) and len(raw_tips) > MAX_LINKS:
        reader.fail("tips", f"{len(raw_tips)} tips: an arm may have at most {MAX_LINKS}")
    tips: list[Tip] = []
    tip_names: set[str] = set()
    for index, raw in enumerate(raw_tips):
        tip = _read_tip(reader, raw, index, names, tip_names)
        tips.append(tip)
        tip_names.add(tip.name)
    default_tip = _default_tip(reader, data, tip_names)
    payload = read_payload(reader, data)
    check_units_for_masses(reader, units, inertials, payload)
    axes = _axes(reader, data)
    return ArmSpec(name, description, units, tolerance, tuple(joints),
                   _default_first(tuple(tips), default_tip), str(path), default_tip,
                   _tools(reader, data, names), axes=axes, inertials=tuple(inertials),
                   payload_kg=payload, down=down_from_axes(axes))


def _axes(reader: _Reader, data: dict) -> tuple[str, str, str] | None:
    """The file's ``axes``: ``"+z,+y,+x"`` -> ("+z", "+y", "+x"), up, left and forward, three
    different axes; None when the file has none."""
    if "axes" not in data:
        return None
    value = data["axes"]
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
    return (picked[0], picked[1], picked[2])


def _default_tip(reader: _Reader, data: dict, tips) -> str | None:
    if "tip" not in data:
        return None
    tip = reader.text(data["tip"], "tip")
    if tip not in tips:
        reader.fail("tip", f"no end effector {tip!r}",
                    hint="known: " + ", ".join(sorted(tips)))
    return tip


def _default_first(tips: tuple[Tip, ...], default: str | None) -> tuple[Tip, ...]:
    if default is None:
        return tips
    return tuple(sorted(tips, key=lambda t: t.name != default))


def _tools(reader: _Reader, data: dict, joints) -> tuple[str, ...]:
    raw = data.get("tools", [])
    if not isinstance(raw, list):
        reader.fail("tools", f"must be a list of joint names, not {raw!r}")
    tools = tuple(reader.text(v, f"tools[{i}]") for i, v in enumerate(raw))
    for i, tool in enumerate(tools):
        if tool not in joints:
            reader.fail(f"tools[{i}]", f"no joint {tool!r}",
                        hint="known: " + ", ".join(sorted(joints)))
    return tools


def parse_urdf_arm(data: dict, path: str | Path, urdf_spec: ArmSpec | None) -> ArmSpec:
    """An arm file that points at a URDF (``urdf = "..."``): the URDF's joints and tips
    (``urdf_spec``, None when ``urdf`` is not a file name), with the file's name, tolerance,
    default tip, tools and rest pose."""
    reader = _Reader(Path(path))
    if urdf_spec is None:
        reader.text(data.get("urdf"), "urdf")           # refuses what names no file
        reader.fail("urdf", "must name a URDF file")
    reader.table(data, "", _URDF_TOP_KEYS)
    name = reader.name(data.get("name", Path(path).stem), "name")
    description = data.get("description", urdf_spec.description)
    if not isinstance(description, str):
        reader.fail("description", "must be a string")
    if "units" in data and reader.text(data["units"], "units") != urdf_spec.units:
        reader.fail("units", f"a URDF is in {urdf_spec.units}, not {data['units']!r}",
                    hint=f'leave units out or write units = "{urdf_spec.units}"')
    tolerance = urdf_spec.tolerance
    if "tolerance" in data:
        tolerance = reader.number(data["tolerance"], "tolerance", positive=True)
    tip_names = {t.name for t in urdf_spec.tips}
    default_tip = _default_tip(reader, data, tip_names) or urdf_spec.default_tip
    by_name = {j.name: j for j in urdf_spec.joints}
    joints = list(urdf_spec.joints)
    for key, to_internal in (("rest_deg", math.radians), ("rest", float)):
        rests = reader.table(data.get(key, {}), key, set(by_name))
        for joint_name, raw in rests.items():
            joint = by_name[joint_name]
            field = f"{key}.{joint_name}"
            if (key == "rest_deg") != joint.revolute:
                reader.fail(field, f"does not apply to a {joint.kind} joint",
                            hint="rest_deg for revolute joints, rest (in units) for prismatic")
            if joint.mimic is not None:
                reader.fail(field, f"joint {joint_name!r} follows {joint.mimic.joint!r} "
                            "(a mimic joint) and has no rest of its own")
            rest = to_internal(reader.number(raw, field))
            if not joint.lower <= rest <= joint.upper:
                shown = math.degrees if joint.revolute else float
                reader.fail(field, f"{reader.number(raw, field):g} is outside the limits "
                            f"[{shown(joint.lower):g}, {shown(joint.upper):g}]")
            joints[joints.index(joint)] = replace(joint, rest=rest)
    tips = urdf_spec.tips
    if "tool_axis" in data:
        # The default tip's tool axis, in that link's frame, where it is not the link's z axis.
        axis = _unit(reader, data["tool_axis"], "tool_axis")
        chosen = default_tip or tips[0].name
        tips = tuple(replace(t, tool_axis=axis) if t.name == chosen else t for t in tips)
    axes = _axes(reader, data)
    return ArmSpec(name, description, urdf_spec.units, tolerance, tuple(joints),
                   _default_first(tips, default_tip), str(path), default_tip,
                   _tools(reader, data, set(by_name)), urdf_spec.urdf, axes=axes,
                   inertials=urdf_spec.inertials if urdf_spec is not None else (),
                   payload_kg=read_payload(reader, data),
                   down=(down_from_axes(axes) if axes is not None or urdf_spec is None
                         else urdf_spec.down))


def read_toml(file: Path) -> dict:
    """The parsed TOML document of an arm file; unreadable or invalid TOML is a ConfigError."""
    text = read_text(file)          # bounded: a huge file is refused, not read
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"not valid TOML: {error}", path=file) from None
    return data


def _toml_value(value) -> str:
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    number = float(value)
    return repr(0.0 if number == 0.0 else number)       # no "-0.0"


def arm_to_toml(spec: ArmSpec, *, comment: str = "") -> str:
    """``spec`` in servokin's own TOML format: reading the text back gives the same forward
    kinematics, tip frames and tool axes (to rounding: rotations are written as roll-pitch-yaw
    in degrees where that reproduces them to 1e-15, else as matrix rows).

    Raises
    ------
    ConfigError
        When a tip (a URDF link) has the name of a joint: the TOML format needs distinct names.
    """
    joint_names = {j.name for j in spec.joints}
    for tip in spec.tips:
        if tip.name in joint_names:
            raise ConfigError(f"link {tip.name!r} has the name of a joint; servokin's TOML "
                              "format needs distinct names", path=spec.path, field=tip.name)
        if tip.parent == BASE:
            raise ConfigError(f"tip {tip.name!r} is fixed to the base; servokin's TOML format "
                              "hangs tips from joints", path=spec.path, field=tip.name)
    lines = toml_comment(comment)
    lines += [f"name = {_toml_value(spec.name)}"]
    if spec.description:
        lines.append(f"description = {_toml_value(spec.description)}")
    lines += [f"units = {_toml_value(spec.units)}", f"tolerance = {_toml_value(spec.tolerance)}"]
    if spec.default_tip is not None:
        lines.append(f"tip = {_toml_value(spec.default_tip)}")
    if spec.tools:
        lines.append(f"tools = {_toml_value(list(spec.tools))}")
    if spec.axes is not None and spec.inertials:      # down, for the masses
        lines.append(f"axes = {_toml_value(','.join(spec.axes))}")
    if spec.payload_kg:
        lines.append(f"payload_kg = {_toml_value(spec.payload_kg)}")
    # a joint carries one mass in this format: the links it moves, combined (the masses
    # fixed to the base pull on no joint and are left out)
    masses = combined(spec.inertials)
    for joint in spec.joints:
        lines += ["", "[[joints]]", f"name = {_toml_value(joint.name)}",
                  f"parent = {_toml_value(joint.parent)}",
                  f"kind = {_toml_value(joint.kind)}",
                  f"axis = {_toml_value(joint.axis)}",
                  f"origin = {_toml_value(joint.origin)}"]
        lines += _rotation_lines(joint.rotation)
        if joint.revolute:
            limits = [math.degrees(joint.lower), math.degrees(joint.upper)]
            lines += [f"limits_deg = {_toml_value(limits)}",
                      f"rest_deg = {_toml_value(math.degrees(joint.rest))}"]
        else:
            lines += [f"limits = {_toml_value([joint.lower, joint.upper])}",
                      f"rest = {_toml_value(joint.rest)}"]
        if joint.mimic is not None:
            lines.append(f"mimic = {{ joint = {_toml_value(joint.mimic.joint)}, multiplier = "
                         f"{_toml_value(joint.mimic.multiplier)}, offset = "
                         f"{_toml_value(joint.mimic.offset)} }}")
        if joint.name in masses:
            mass, com = masses[joint.name]
            lines += [f"mass_kg = {_toml_value(mass)}", f"com = {_toml_value(com)}"]
    for tip in spec.tips:
        lines += ["", "[[tips]]", f"name = {_toml_value(tip.name)}",
                  f"parent = {_toml_value(tip.parent)}", f"origin = {_toml_value(tip.origin)}"]
        lines += _rotation_lines(tip.rotation)
        if tip.tool_axis is not None:
            lines.append(f"tool_axis = {_toml_value(tip.tool_axis)}")
    return "\n".join(lines) + "\n"


def _rotation_lines(rotation) -> list[str]:
    if rotation == IDENTITY:
        return []
    rpy_deg = [math.degrees(v) for v in rpy_from_rotation(rotation)]
    again = rotation_from_rpy_deg(*rpy_deg)
    if max(abs(a - b) for a, b in zip(again, rotation)) <= 1e-15:
        return [f"rpy_deg = {_toml_value(rpy_deg)}"]
    rows = [list(rotation[3 * i:3 * i + 3]) for i in range(3)]
    return [f"rotation = {_toml_value(rows)}"]
