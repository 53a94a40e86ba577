"""Reading a URDF (the ROS Unified Robot Description Format) into an :class:`ArmSpec`.

Kinematics and masses are read: ``<link>`` names with their ``<inertial>`` (``<origin xyz>``,
the centre of mass, and ``<mass value>``; the inertia tensor is not needed for the static
torques servokin computes) and ``<joint>`` elements (``type``, ``<parent>``, ``<child>``,
``<origin xyz rpy>``, ``<axis xyz>``, ``<limit lower upper>``, ``<mimic>``). Meshes,
materials, transmissions and plugins are ignored. The standard library's
XML parser is enough for that; a URDF library would add a dependency for mesh handling that
kinematics does not need.

How URDF maps onto servokin's arm model (ROS wiki, "urdf/XML/joint"):

* a joint's frame is its parent link's frame moved by ``origin`` xyz, turned by ``origin`` rpy
  (fixed-axis roll about x, then pitch about y, then yaw about z) and then by the joint itself,
  about or along ``axis``; the child link's frame is that frame;
* a moving joint without ``<axis>`` turns (or slides) about x, (1, 0, 0), as the
  specification says;
* ``revolute`` and ``prismatic`` joints need ``<limit>`` with ``lower`` and ``upper``
  (radians, metres; each 0 where the file leaves it out, as the specification says): a joint
  whose range is then empty is kept (forward kinematics moves it to that value), and only a
  chain that passes through it is refused, naming what the file gives; ``continuous`` ones
  turn without limits and get [-pi, pi], the range a servo allows;
* ``fixed`` joints are folded into the next joint's origin and rotation (and into the frames
  of the links behind them), so the solvers never see them;
* ``mimic`` joints follow their joint (value = multiplier · value + offset): forward kinematics
  moves them, they are not among the arm's commanded joints;
* ``floating`` and ``planar`` joints are refused (a serial-servo arm has none).

Units are the URDF's: metres. Joint order is from the root down, a parent before its
children, siblings in file order (depth first). Every link that some joint moves is a tip by
its name; the default tip is the leaf link with the longest chain (the first such in joint
order) or, where that leaf is a tool's moving part (a jaw) and a leaf frame is fixed to the
link the tool hangs from, that frame (the SO-101's gripper_frame_link), unless a TOML arm
file pointing at the URDF names another.
"""

from __future__ import annotations

from typing import NoReturn

import math
import xml.etree.ElementTree as ET
from pathlib import Path

from ..errors import ConfigError
from ..resources import resolve
from ..fileio import read_bytes
from .description import (BASE, CONTINUOUS, IDENTITY, MAX_JOINTS, MAX_LINKS, PRISMATIC,
                          REVOLUTE, ArmSpec, Joint, Mimic, Tip, rotation_from_rpy)
from .masses import MAX_MASS_KG, Inertial

#: The default IK tolerance of a URDF arm, in metres (half a millimetre).
URDF_TOLERANCE_M = 0.0005
#: A moving joint without ``<axis>`` turns (or slides) about its frame's x axis: the
#: specification's default (ROS wiki, "urdf/XML/joint": axis, "defaults to (1,0,0)").
URDF_DEFAULT_AXIS = (1.0, 0.0, 0.0)
#: The tool axis of every URDF link, in the link's own frame: its z axis (the convention of
#: ROS end-effector frames, and of the SO-101's gripper_frame_link).
URDF_TOOL_AXIS = (0.0, 0.0, 1.0)

_MOVING = {"revolute": REVOLUTE, "continuous": CONTINUOUS, "prismatic": PRISMATIC}
_REFUSED = ("floating", "planar")

Frame = tuple[tuple[float, ...], tuple[float, float, float]]     # (rotation, position)


class _Urdf:
    """Reads one URDF document, naming the file and the element in every error."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, element: str | None, message: str, hint: str | None = None) -> NoReturn:
        raise ConfigError(message, path=self.path, field=element, hint=hint)

    def numbers(self, text: str | None, element: str, attribute: str, size: int,
                default: tuple[float, ...]) -> tuple[float, ...]:
        if text is None:
            return default
        parts = text.split()
        where = f"{element} {attribute}"
        if len(parts) != size:
            self.fail(where, f"must be {size} numbers, not {text!r}")
        values = []
        for part in parts:
            try:
                value = float(part)
            except ValueError:
                self.fail(where, f"{part!r} is not a number")
            if not math.isfinite(value):
                self.fail(where, f"must be finite, not {part!r}")
            values.append(value)
        return tuple(values)

    def number(self, element_node, element: str, attribute: str,
               default: float | None = None) -> float:
        text = element_node.get(attribute)
        if text is None:
            if default is None:
                self.fail(element, f"missing attribute {attribute!r}")
            return default
        return self.numbers(text, element, attribute, 1, ())[0]


def _compose(a: Frame, b: Frame) -> Frame:
    """The frame b expressed in a's parent: a · b."""
    (ra, pa), (rb, pb) = a, b
    rotation = _matmul(ra, rb)
    px, py, pz = (pa[i] + sum(ra[3 * i + k] * pb[k] for k in range(3)) for i in range(3))
    return rotation, (px, py, pz)


def _matmul(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, ...]:
    if a == IDENTITY:
        return b
    if b == IDENTITY:
        return a
    return tuple(sum(a[3 * i + k] * b[3 * k + j] for k in range(3))
                 for i in range(3) for j in range(3))


def parse_urdf(text: str | bytes, path: str | Path = "<urdf>") -> ArmSpec:
    """Validate a URDF document and build the arm it describes.

    Parameters
    ----------
    text : str or bytes
        The URDF's XML.
    path : str or Path
        Named in every error message.

    Returns
    -------
    ArmSpec
        Units ``"m"``; joints in tree order (fixed joints folded away, mimic joints marked);
        one tip per link that a joint moves, the default tip first.

    Raises
    ------
    ConfigError
        Not XML, not a ``<robot>``, a joint whose parent or child link does not exist, two
        roots, a cycle, a zero axis, a missing limit, lower > upper, a non-finite number, a
        floating or planar joint, a mimic of an unknown joint; the message names the file and
        the element.
    """
    reader = _Urdf(Path(path))
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        reader.fail(None, f"not valid XML: {error}")
    if root.tag != "robot":
        reader.fail(f"<{root.tag}>", "the top element must be <robot>")
    robot_name = root.get("name") or Path(path).stem

    nodes = root.findall("link")
    if len(nodes) > MAX_LINKS:
        reader.fail("<robot>", f"{len(nodes)} links: servokin reads URDFs of at most "
                    f"{MAX_LINKS} links")
    links: list[str] = []
    masses: dict[str, tuple[float, tuple[float, float, float]]] = {}   # link: (kg, centre)
    for node in nodes:
        name = node.get("name")
        if not name:
            reader.fail("<link>", "a link without a name")
        if name in links:
            reader.fail(f'link "{name}"', "link name used twice")
        links.append(name)
        mass = _read_inertial(reader, node, f'link "{name}" <inertial>')
        if mass is not None:
            masses[str(name)] = mass
    link_set = set(links)

    raw = []            # (name, type, parent, child, origin frame, axis, lower, upper, mimic)
    empties: dict[str, str] = {}        # joint: why its range is empty
    child_of: dict[str, str] = {}
    names: set[str] = set()
    for node in root.findall("joint"):
        name = node.get("name")
        if not name:
            reader.fail("<joint>", "a joint without a name")
        element = f'joint "{name}"'
        if name in names:
            reader.fail(element, "joint name used twice")
        names.add(name)
        kind = node.get("type")
        if kind in _REFUSED:
            reader.fail(element, f"type {kind!r} is not supported",
                        hint="servokin reads revolute, continuous, prismatic and fixed joints")
        if kind not in _MOVING and kind != "fixed":
            reader.fail(element, f"unknown type {kind!r}",
                        hint="URDF joint types: revolute, continuous, prismatic, fixed, "
                             "floating, planar")
        ends = []
        for end in ("parent", "child"):
            end_node = node.find(end)
            link = end_node.get("link") if end_node is not None else None
            if not link:
                reader.fail(f"{element} <{end}>", "missing (or without a link attribute)")
            if link not in link_set:
                reader.fail(f"{element} <{end}>", f"no link named {link!r}")
            ends.append(link)
        parent, child = ends
        if child in child_of:
            reader.fail(element, f"link {child!r} is already the child of joint "
                        f"{child_of[child]!r}: a link has one parent")
        child_of[child] = name
        origin = node.find("origin")
        xyz = reader.numbers(origin.get("xyz") if origin is not None else None,
                             f"{element} <origin>", "xyz", 3, (0.0, 0.0, 0.0))
        rpy = reader.numbers(origin.get("rpy") if origin is not None else None,
                             f"{element} <origin>", "rpy", 3, (0.0, 0.0, 0.0))
        frame = (IDENTITY if rpy == (0.0, 0.0, 0.0) else rotation_from_rpy(*rpy), xyz)
        axis = lower = upper = mimic = None
        if kind in _MOVING:
            axis_node = node.find("axis")
            # the specification's default: a joint without <axis> (or without its xyz) turns
            # or slides along its frame's x axis
            axis = reader.numbers(None if axis_node is None else axis_node.get("xyz"),
                                  f"{element} <axis>", "xyz", 3, URDF_DEFAULT_AXIS)
            norm = math.sqrt(sum(v * v for v in axis))
            if norm < 1e-12:
                reader.fail(f"{element} <axis>", "must not be the zero vector")
            axis = tuple(v / norm for v in axis)
            limit = node.find("limit")
            if kind == "continuous":
                lower, upper = -math.pi, math.pi
            elif limit is None:
                reader.fail(f"{element} <limit>", f"missing: a {kind} joint needs its limits",
                            hint='e.g. <limit lower="-1.57" upper="1.57" effort="1" '
                                 'velocity="1"/>')
            else:
                # lower and upper default to 0 (the specification): a joint that gives
                # neither, or the same value twice, cannot move; that is refused only where a
                # chain asked for passes through it (see Arm)
                lower = reader.number(limit, f"{element} <limit>", "lower", 0.0)
                upper = reader.number(limit, f"{element} <limit>", "upper", 0.0)
                if lower > upper:
                    reader.fail(f"{element} <limit>",
                                f"lower {lower:g} must be below upper {upper:g}")
                if lower == upper:
                    given = [a for a in ("lower", "upper") if limit.get(a) is not None]
                    empty = (f"the file gives lower = upper = {lower:g}" if len(given) == 2
                             else "the file gives " + (f"only {given[0]} = {lower:g}" if given
                                                       else "neither lower nor upper")
                             + " and the other defaults to 0" * bool(given)
                             + " (both default to 0)" * (not given))
                    empties[name] = f"its range is empty: {empty}"
            mimic_node = node.find("mimic")
            if mimic_node is not None:
                master = mimic_node.get("joint")
                if not master:
                    reader.fail(f"{element} <mimic>", "missing attribute 'joint'")
                mimic = Mimic(master,
                              reader.number(mimic_node, f"{element} <mimic>", "multiplier", 1.0),
                              reader.number(mimic_node, f"{element} <mimic>", "offset", 0.0))
        raw.append((name, kind, parent, child, frame, axis, lower, upper, mimic))

    if not raw:
        reader.fail("<robot>", "no joints: an arm needs at least one movable joint")
    moving = sum(1 for entry in raw if entry[1] in _MOVING)
    if moving > MAX_JOINTS:
        reader.fail("<robot>", f"{moving} moving joints: an arm may have at most {MAX_JOINTS}")
    roots = [link for link in links if link not in child_of]
    if len(roots) > 1:
        reader.fail("<robot>", "more than one root link (" + ", ".join(roots) + "): the links "
                    "must form one tree", hint="join them with a fixed joint")
    if not roots:
        reader.fail("<robot>", "no root link: the joints form a cycle")

    children: dict[str, list[tuple]] = {}
    for entry in raw:
        children.setdefault(entry[2], []).append(entry)

    # Depth first from the root, siblings in file order; each link's frame is kept relative to
    # the last movable joint above it (BASE at the root), so fixed joints fold away.
    joints: list[Joint] = []
    link_frames: dict[str, tuple[str, Frame, int]] = {}     # link: (joint, frame, chain length)
    order: list[str] = []
    stack: list[tuple[str, str, Frame, int]] = [(roots[0], BASE, (IDENTITY, (0.0, 0.0, 0.0)),
                                                  0)]
    while stack:
        link, above, frame, depth = stack.pop()
        link_frames[link] = (above, frame, depth)
        order.append(link)
        below = []
        for name, kind, _, child, origin, axis, lower, upper, mimic in children.get(link, ()):
            if kind == "fixed":
                below.append((child, above, _compose(frame, origin), depth))
                continue
            rotation, position = _compose(frame, origin)
            rest = 0.0 if lower <= 0.0 <= upper else (lower + upper) / 2.0
            joints.append(Joint(name, above, _MOVING[kind], axis, position, rotation,
                                lower, upper, rest, mimic, empties.get(name)))
            below.append((child, name, (IDENTITY, (0.0, 0.0, 0.0)),
                          depth + (0 if mimic else 1)))
        stack.extend(reversed(below))
    unreached = [entry[0] for entry in raw if entry[3] not in link_frames]
    if unreached:
        reader.fail(f'joint "{unreached[0]}"', "is part of a cycle: its links are not "
                    f"reached from the root link {roots[0]!r}")
    # Depth first: a joint comes where its child link was visited (a parent before its
    # children, a sibling's whole subtree before the next sibling).
    visited = {link: i for i, link in enumerate(order)}
    child_link = {entry[0]: entry[3] for entry in raw}
    joints.sort(key=lambda j: visited[child_link[j.name]])

    movable = {j.name: j for j in joints}
    joints = [_resolve_mimic(reader, j, movable) for j in joints]

    tips = [Tip(link, above, frame[1], frame[0], URDF_TOOL_AXIS)
            for link in order for above, frame, _ in (link_frames[link],) if above != BASE]
    if not tips:
        reader.fail("<robot>", "no link is moved by a joint")
    parents = {entry[2] for entry in raw}
    leaves = [t for t in tips if t.name not in parents]
    default = max(leaves or tips, key=lambda t: link_frames[t.name][2])
    default = _tool_frame(default, leaves, link_frames, raw)
    tips.sort(key=lambda t: t.name != default.name)
    # each link's centre of mass in the frame of the joint that moves it (fixed joints folded)
    inertials = []
    for link in order:
        if link in masses:
            above, frame, _ = link_frames[link]
            mass_kg, com = masses[link]
            inertials.append(Inertial(link, above, mass_kg, _compose(frame, (IDENTITY, com))[1]))
    return ArmSpec(robot_name, f"URDF robot {robot_name!r}", "m", URDF_TOLERANCE_M,
                   tuple(joints), tuple(tips), str(path), default.name, (), str(path),
                   inertials=tuple(inertials))


def _read_inertial(reader: _Urdf, link_node, element: str
                   ) -> tuple[float, tuple[float, float, float]] | None:
    """A link's ``<inertial>``: (mass in kg, centre of mass in the link's frame), or None
    when the link has none."""
    node = link_node.find("inertial")
    if node is None:
        return None
    mass_node = node.find("mass")
    if mass_node is None:
        reader.fail(f"{element} <mass>", "missing: an inertial needs its mass",
                    hint='e.g. <mass value="0.1"/>')
    mass = reader.number(mass_node, f"{element} <mass>", "value")
    if not 0.0 <= mass <= MAX_MASS_KG:
        reader.fail(f"{element} <mass>", f"{mass:g} kg is not a link's mass (0 to "
                    f"{MAX_MASS_KG:g})")
    origin = node.find("origin")
    x, y, z = reader.numbers(origin.get("xyz") if origin is not None else None,
                             f"{element} <origin>", "xyz", 3, (0.0, 0.0, 0.0))
    return mass, (x, y, z)


def _tool_frame(default: Tip, leaves: list[Tip], link_frames, raw) -> Tip:
    """The default tip where the longest chain ends in a tool: when the leaf ``default`` is
    the link a joint moves (a jaw, say) and a leaf frame is fixed to the link that joint hangs
    from (the SO-101's gripper_frame_link, between the jaws), that frame; else ``default``.
    The tool's joint then works the tool and is no part of the chain that places it."""
    above = link_frames[default.name][0]
    entry = next((e for e in raw if e[0] == above), None)
    if entry is None or entry[3] != default.name:
        return default                  # the leaf is a frame, not the moving link itself
    holder = link_frames[entry[2]][0]   # the joint that moves the link the tool hangs from
    frames = [t for t in leaves if t.name != default.name and link_frames[t.name][0] == holder
              and holder != BASE]
    return frames[0] if frames else default


def _resolve_mimic(reader: _Urdf, joint: Joint, movable: dict[str, Joint]) -> Joint:
    """A mimic joint follows a joint that is driven itself (a mimic of a mimic is followed
    through to the driven joint, multipliers and offsets combined)."""
    if joint.mimic is None:
        return joint
    multiplier, offset = joint.mimic.multiplier, joint.mimic.offset
    seen = {joint.name}
    master = joint.mimic.joint
    while True:
        if master not in movable:
            reader.fail(f'joint "{joint.name}" <mimic>', f"no movable joint named {master!r}")
        if master in seen:
            reader.fail(f'joint "{joint.name}" <mimic>', "mimic joints follow each other in a "
                        "cycle")
        seen.add(master)
        follows = movable[master].mimic
        if follows is None:
            break
        offset += multiplier * follows.offset
        multiplier *= follows.multiplier
        master = follows.joint
    return Joint(joint.name, joint.parent, joint.kind, joint.axis, joint.origin, joint.rotation,
                 joint.lower, joint.upper, joint.rest, Mimic(master, multiplier, offset),
                 joint.empty_range)


def read_urdf_spec(path: str | Path) -> ArmSpec:
    """Read a URDF file (a user path, or a shipped file of the same name); see
    :func:`parse_urdf`."""
    file = resolve(path, what="URDF file")
    return parse_urdf(read_bytes(file), file)
