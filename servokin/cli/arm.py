"""``servokin arm show`` and ``servokin arm convert``: what an arm file describes, and a URDF
in servokin's own format.

JSON contract of ``arm show --json`` (more keys may be added, none renamed)::

    {"name": "...", "path": "...", "urdf": "..." | null, "units": "m", "tolerance": t,
     "default_tip": "..." | null, "tools": [...],
     "joints": [{"name", "kind", "parent", "axis", "origin", "limits" (degrees for revolute
                 and continuous joints, units for prismatic), "limit_units", "rest",
                 "mimic": {"joint", "multiplier", "offset"} | null, "tool": bool}],
     "tips": [{"name", "parent", "origin", "chain": [joint names] | null, "reach": r | null,
               "reach_exact": bool | null, "reach_from": [x, y, z] | null,
               "why_no_chain": "..." | null}]}

``reach`` is the workspace bound of the tip's chain: exact for a shoulder-elbow chain, else an
upper bound (the sum of the link lengths), before joint limits.
"""

from __future__ import annotations

import math
import os
import textwrap
from pathlib import Path

from ..errors import UsageError
from . import add_command
from .output import emit_json, fmt_point, shown

SHOW_EXAMPLE = """\
servokin arm show
servokin arm show so101-arm.toml
servokin arm show my-robot.urdf --json
servokin --arm so101-arm.toml arm show"""

CONVERT_EXAMPLE = """\
servokin arm convert my-robot.urdf -o my-robot.toml
servokin arm convert so101.urdf -o so101-own.toml --force"""


def register(subparsers, common) -> None:
    group = add_command(
        subparsers, common, "arm", help="look at an arm file; convert a URDF to TOML",
        description=_wrap("What an arm file describes (show), or a URDF written out in "
                          "servokin's own TOML format (convert)."),
        example=SHOW_EXAMPLE + "\n" + CONVERT_EXAMPLE)
    actions = group.add_subparsers(dest="arm_command", metavar="ACTION", title="actions")

    show = add_command(
        actions, common, "show", help="joints, limits, tips and reach of an arm file",
        description=_wrap("Print the joints of an arm file (servokin's TOML, a URDF, or a "
                          "TOML file pointing at a URDF) with their types, limits and rest "
                          "values, and its tips with the joints that move each and how far "
                          "each reaches. Without FILE, the --arm file."),
        example=SHOW_EXAMPLE)
    show.add_argument("file", nargs="?", metavar="FILE",
                      help="arm file (default: the --arm file)")
    show.set_defaults(run=run_show)

    convert = add_command(
        actions, common, "convert", help="write a URDF arm in servokin's own TOML format",
        description=_wrap("Write an arm file (a URDF, or a TOML file pointing at one) in "
                          "servokin's own TOML format, to read and edit by hand: fixed joints "
                          "folded into the next joint's origin and rotation, every link a "
                          "tip with its tool axis. What is written is read back and every "
                          "tip's position, frame and tool axis checked against the original "
                          "at 50 poses (refused above 1e-12). Without -o, the "
                          "TOML goes to standard output."),
        example=CONVERT_EXAMPLE)
    convert.add_argument("file", metavar="FILE", help="the URDF (or arm file) to convert")
    convert.add_argument("-o", "--output", metavar="FILE.toml",
                         help="where to write (default: standard output)")
    convert.add_argument("--force", action="store_true",
                         help="replace the output file if it exists")
    convert.set_defaults(run=run_convert)
    group.set_defaults(run=_no_action)


def _wrap(text: str) -> str:
    return textwrap.fill(text, width=88)


def _no_action(args) -> int:
    raise UsageError("arm needs an action: show or convert",
                     hint="servokin arm show --help, servokin arm convert --help")


def describe(arm) -> dict:
    """The JSON form of ``arm show``: joints, tips, chains and reach of an arm."""
    spec = arm.spec
    joints = []
    for joint in spec.joints:
        scale = math.degrees if joint.revolute else float
        joints.append({
            "name": joint.name, "kind": joint.kind, "parent": joint.parent,
            "axis": list(joint.axis), "origin": list(joint.origin),
            "limits": [scale(joint.lower), scale(joint.upper)],
            "limit_units": "deg" if joint.revolute else arm.units,
            "rest": scale(joint.rest),
            "mimic": None if joint.mimic is None else {
                "joint": joint.mimic.joint, "multiplier": joint.mimic.multiplier,
                "offset": joint.mimic.offset},
            "tool": joint.name in arm.tools})
    tips = []
    for tip in spec.tips:
        entry = {"name": tip.name, "parent": tip.parent, "origin": list(tip.origin),
                 "chain": None, "reach": None, "reach_exact": None, "reach_from": None,
                 "why_no_chain": None}
        if arm.has_chain(tip.name):
            space = arm.workspace(tip.name)
            entry.update(chain=list(arm.chain(tip.name).joint_names), reach=space.r_max,
                         reach_exact=space.exact, reach_from=list(space.center))
        else:
            entry["why_no_chain"] = arm.chain_problem(tip.name)
        tips.append(entry)
    return {"name": arm.name, "path": arm.path, "urdf": spec.urdf, "units": arm.units,
            "tolerance": arm.tolerance, "default_tip": arm.default_tip,
            "tools": list(arm.tools), "joints": joints, "tips": tips}


def run_show(args) -> int:
    from ..kinematics import load_arm

    arm = load_arm(args.file or args.arm)
    data = describe(arm)
    if args.json:
        emit_json(data)
        return 0
    units = arm.units
    source = f" from {data['urdf']}" if data["urdf"] and data["urdf"] != data["path"] else ""
    print(f"{shown(arm.name)}: {shown(data['path'])}{shown(source)}")
    if arm.description:
        print(f"  {arm.description}")
    print(f"units {units}, tolerance {arm.tolerance:g} {units}")
    print(f"joints ({len(arm.joint_names)} driven, in command order):")
    width = max(len(j["name"]) for j in data["joints"])
    for joint in data["joints"]:
        unit = "°" if joint["limit_units"] == "deg" else f" {units}"
        lo, hi = joint["limits"]
        notes = []
        if joint["tool"]:
            notes.append("tool")
        if joint["mimic"]:
            m = joint["mimic"]
            notes.append(f"follows {m['joint']} x {m['multiplier']:g} + {m['offset']:g}")
        notes.append(f"after {joint['parent']}")
        print(f"  {joint['name']:<{width}}  {joint['kind']:<10}  {lo:9.2f}{unit} .. "
              f"{hi:8.2f}{unit}  rest {joint['rest']:g}{unit}  axis "
              f"{fmt_point(joint['axis'], 3)}  ({', '.join(notes)})")
    print(f"tips ({len(data['tips'])}; default {arm.tips[0]}):")
    width = max(len(t["name"]) for t in data["tips"])
    for tip in data["tips"]:
        if tip["chain"] is None:
            print(f"  {tip['name']:<{width}}  no chain: {tip['why_no_chain']}")
            continue
        bound = "" if tip["reach_exact"] else "at most "
        count = len(tip["chain"])
        print(f"  {tip['name']:<{width}}  {count} joint{'' if count == 1 else 's'} "
              f"({', '.join(tip['chain'])}); reach {bound}{tip['reach']:.4g} {units} from "
              f"{fmt_point(tip['reach_from'], 4)}")
    return 0


def run_convert(args) -> int:
    from ..fileio import atomic_write_text, output_target
    from ..kinematics.armfile import read_arm_spec
    from ..kinematics.description import arm_to_toml

    spec = read_arm_spec(args.file)
    source = Path(spec.path or args.file)       # the file read (read_arm_spec records it)
    comment = (f"{spec.name}: converted by `servokin arm convert` from {source.name}"
               + (f" (URDF {Path(spec.urdf).name})" if spec.urdf and spec.urdf != spec.path
                  else "") + ".\n"
               "Fixed joints are folded into the next joint's origin and rotation; every "
               "link a joint moves\nis a tip. Lengths in the URDF's metres; angles in degrees.")
    text = arm_to_toml(spec, comment=comment)
    worst_m, worst_turn = _round_trip_error(spec, text)
    if args.output is None:
        print(text, end="")
        return 0
    out = Path(args.output)
    real = output_target(out)            # a device, FIFO or folder is refused
    if real.exists() and not args.force:
        raise UsageError(f"{shown(out)} exists; nothing was written",
                         hint="choose another -o FILE, or add --force to replace it")
    _refuse_source(real, [Path(p) for p in (spec.path, spec.urdf, args.file) if p])
    atomic_write_text(out, text)
    if args.json:
        emit_json({"written": str(out), "joints": len(spec.joints), "tips": len(spec.tips),
                   "fk_difference": worst_m, "fk_poses": ROUND_TRIP_POSES,
                   "frame_difference": worst_turn})
    else:
        print(f"wrote {shown(out)}: {len(spec.joints)} joints, {len(spec.tips)} tips; "
              f"forward kinematics as the original's to {worst_m:.1e} {spec.units} at "
              f"{ROUND_TRIP_POSES} poses, tip frames and tool axes to {worst_turn:.1e} "
              f"(servokin --arm {shown(out)} arm show)")
    return 0


def _refuse_source(out: Path, sources: list[Path]) -> None:
    """``arm convert X.urdf -o X.urdf`` would replace the file it reads with its conversion
    (and a TOML pointing at a URDF, that URDF): refused, whatever --force says."""
    for source in sources:
        try:
            same = out.exists() and source.exists() and os.path.samefile(out, source)
        except OSError:
            same = False
        if same:
            also = "" if str(source) == str(out) else f" ({shown(source)})"
            raise UsageError(f"{shown(out)} is the file being converted{also}; nothing was "
                             "written", hint="write the TOML to another -o FILE")


#: Seeded poses at which a conversion is checked against the original.
ROUND_TRIP_POSES = 50
#: The largest tip difference a conversion may have, in the arm's units.
ROUND_TRIP_TOLERANCE = 1e-12


def _round_trip_error(spec, text: str) -> tuple[float, float]:
    """Read the converted text back and compare every tip with the original's at seeded poses
    within the limits: its position, its frame's orientation and its tool axis. The worst
    distance (arm units) and the worst difference of a rotation's or tool axis's component.
    Refuses a conversion that does not read back, that moves a tip by more than
    ROUND_TRIP_TOLERANCE or turns its frame or tool axis by more, or that drops a tool axis."""
    import random
    import tomllib

    from ..errors import ConfigError
    from ..kinematics import Arm, parse_arm

    try:
        converted = Arm(parse_arm(tomllib.loads(text), spec.path))
    except ConfigError as error:
        raise ConfigError(f"cannot be written in servokin's TOML format: {error}") from None
    original = Arm(spec)
    axes = {t.name: t.tool_axis for t in spec.tips}
    again = {t.name: t.tool_axis for t in converted.spec.tips}
    dropped = [name for name, axis in axes.items() if (axis is None) != (again[name] is None)]
    if dropped:
        raise ConfigError(f"the conversion loses the tool axis of {dropped[0]!r}",
                          path=spec.path)
    rng = random.Random(0)
    worst = worst_turn = 0.0
    for _ in range(ROUND_TRIP_POSES):
        q = [rng.uniform(lo, hi) for lo, hi in original.limits_rad]
        a, b = original.tip_frames(q), converted.tip_frames(q)
        for name in original.tips:
            (pa, ra), (pb, rb) = a[name], b[name]
            worst = max(worst, math.dist(pa, pb))
            worst_turn = max(worst_turn, *(abs(x - y) for x, y in zip(ra, rb)))
            if axes[name] is not None:
                ua, ub = (_turned(r, axis) for r, axis in ((ra, axes[name]), (rb, again[name])))
                worst_turn = max(worst_turn, *(abs(x - y) for x, y in zip(ua, ub)))
    if worst > ROUND_TRIP_TOLERANCE:
        raise ConfigError(f"the conversion moves a tip by {worst:.3g} {spec.units}",
                          path=spec.path)
    if worst_turn > ROUND_TRIP_TOLERANCE:
        raise ConfigError(f"the conversion turns a tip's frame or tool axis by {worst_turn:.3g}",
                          path=spec.path)
    return worst, worst_turn


def _turned(rotation, axis) -> tuple[float, float, float]:
    """A direction in a tip's frame, in the base frame."""
    x, y, z = axis
    return (rotation[0] * x + rotation[1] * y + rotation[2] * z,
            rotation[3] * x + rotation[4] * y + rotation[5] * z,
            rotation[6] * x + rotation[7] * y + rotation[8] * z)
