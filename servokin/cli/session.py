"""Opening what a command needs: the arm, its calibration, a bus, a controller.

Which calibration goes with which arm, when not both are given:

* ``--calibration FILE`` alone: the arm is the one the calibration names (its ``arm`` key,
  looked up beside the calibration file, then among the shipped files).
* ``--arm FILE`` alone: the calibration beside it named ``<arm>-<something>.toml``, when there is
  exactly one; the default arm goes with ``thesis-arm-xl430.toml``.
* ``--calibration FILE.json``: a LeRobot calibration file. It names no servo models, so the
  arm's own calibration (as above) gives them; without ``--arm``, the arm is the shipped one
  whose calibration has the same joint names as the file's motors (several such, as the
  SO-101 and the Koch: the one LeRobot's folder for the file names, ``so101_follower``...).
* ``--port mock://`` (the default) simulates the calibrated servos in memory, starting at the
  arm's rest pose; every run starts afresh. ``mock://?object=JOINT:VALUE`` puts an object in
  the way of that joint at that value (its own unit: degrees, or percent for a LeRobot
  gripper), so that ``servokin gripper close`` closes on something; that joint starts open
  (at the upper end of its range), the object between its jaws.
"""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path

from ..calibration import Calibration, load_calibration
from ..errors import ConfigError
from ..resources import DEFAULT_ARM, resolve

DEFAULT_CALIBRATION = "calibration/thesis-arm-xl430.toml"


def _calibration_for_arm(arm_file: Path) -> Path:
    # keyframe files (<arm>-walk.keyframes.toml) sit beside the arm too, and beside a URDF
    # (so101.urdf) the arm files that point at it (so101-arm.toml): none is a calibration,
    # which says its protocol
    candidates = sorted(p for p in arm_file.parent.glob(f"{arm_file.stem}-*.toml")
                        if p.is_file() and not p.name.endswith(".keyframes.toml")
                        and _says_protocol(p))
    if len(candidates) == 1:
        return candidates[0]
    names = ", ".join(p.name for p in candidates) or "none"
    raise ConfigError(f"which calibration goes with this arm? Found beside it: {names}",
                      path=arm_file, hint="give one with --calibration FILE")


def _robot_hint(found, source: Path | None):
    """Among several candidate (arm, calibration) pairs, the one LeRobot's folder names: it
    keeps a calibration under ``.../robots/<type>_follower/`` (or ``teleoperators/
    <type>_leader/``), and ``koch_follower`` is the Koch arm, ``so101_follower`` or
    ``so_follower`` the SO-101."""
    if source is None:
        return None

    def family(word: str) -> str:
        return word.lower().rstrip("0123456789")     # so101 and so100 are both "so"

    named = {family(part.split("_")[0]) for part in Path(source).resolve().parts
             if part.lower().endswith(("_follower", "_leader"))}
    matches = [(arm, cal) for arm, cal in found if family(arm.stem.split("-")[0]) in named]
    return matches[0] if len(matches) == 1 else None


def shipped_arm_for_joints(names, source: Path | None = None) -> tuple[Path, Path]:
    """(arm file, calibration file) among the shipped ones whose calibration has exactly the
    joints ``names``: the arm a LeRobot file belongs to when no ``--arm`` is given. Several
    arms with the same joint names (LeRobot names the SO-101's and the Koch's motors alike)
    are told apart by the folder LeRobot keeps ``source`` in."""
    from ..resources import shipped_dir

    found = []
    for file in sorted(shipped_dir().glob("*.toml")):
        if file.name.endswith(".keyframes.toml"):
            continue
        try:
            calibration = load_calibration(file)
        except ConfigError:
            continue                       # an arm description, not a calibration
        if calibration.arm and set(calibration.joint_names) == set(names):
            found.append((file.parent / calibration.arm, file))
    if len(found) == 1:
        return found[0]
    hinted = _robot_hint(found, source)
    if hinted is not None:
        return hinted
    if not found:
        raise ConfigError("no shipped arm has the joints " + ", ".join(names),
                          hint="give the arm with --arm FILE")
    raise ConfigError("several shipped calibrations have the joints " + ", ".join(names) + ": "
                      + ", ".join(cal.name for _, cal in found),
                      hint="give the arm with --arm FILE (" + ", ".join(
                          f"--arm {arm.name}" for arm, _ in found) + ")")


def _template_for_arm(arm_file: Path, arm_given: bool) -> Path:
    return (_calibration_for_arm(arm_file) if arm_given
            else resolve(DEFAULT_CALIBRATION, what="calibration file"))


def load_lerobot_for(args: argparse.Namespace, cal_file: Path):
    """(arm, LeRobot calibration bound to it) for ``--calibration FILE.json``."""
    from ..calibration import load_lerobot, read_lerobot
    from ..kinematics import load_arm

    if args.arm != DEFAULT_ARM:
        arm_file = resolve(args.arm, what="arm file")
        template_file = _template_for_arm(arm_file, True)
    else:
        data = read_lerobot(cal_file)
        names = list(data) if isinstance(data, dict) else []
        arm_file, template_file = shipped_arm_for_joints(names, cal_file)
    arm = load_arm(arm_file)
    template = load_calibration(template_file)
    return arm, load_lerobot(cal_file, template, arm)


def _says_protocol(path: Path) -> bool:
    try:
        return "protocol" in tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return True             # a broken calibration is still a candidate: loading says why


def load_arm_and_calibration(args: argparse.Namespace):
    """(arm, calibration bound to the arm) for the command-line options."""
    from ..calibration import is_lerobot_file
    from ..kinematics import load_arm

    arm_given = args.arm != DEFAULT_ARM
    if args.calibration and is_lerobot_file(args.calibration):
        return load_lerobot_for(args, resolve(args.calibration, what="calibration file"))
    if args.calibration:
        cal_file = resolve(args.calibration, what="calibration file")
        calibration = load_calibration(cal_file)
        if not arm_given and calibration.arm:
            beside = cal_file.parent / calibration.arm
            arm_path = beside if beside.is_file() else calibration.arm
        else:
            arm_path = args.arm
        arm = load_arm(arm_path)
    else:
        arm = load_arm(args.arm)
        arm_file = resolve(args.arm, what="arm file")
        cal_file = _template_for_arm(arm_file, arm_given)
        calibration = load_calibration(cal_file)
    return arm, calibration.bind(arm)


def is_mock(port: str) -> bool:
    return str(port).startswith("mock://")


def mock_url_options(port: str, calibration: Calibration) -> dict:
    """The bus options a ``mock://?...`` query asks for: ``object=JOINT:VALUE[,...]``, the only
    one (the mock bus refuses any other)."""
    import urllib.parse

    from ..errors import UsageError

    query = urllib.parse.urlsplit(str(port)).query
    options: dict = {}
    for name, value in urllib.parse.parse_qsl(query, keep_blank_values=True):
        if name != "object":
            continue                     # the mock bus refuses it, naming what it takes
        for part in filter(None, (p.strip() for p in value.split(","))):
            joint_name, sep, number = part.rpartition(":")
            try:
                joint = calibration.joint(joint_name)
                ticks = joint.zero_tick + joint.direction * float(number) * joint.ticks_per_deg
            except (KeyError, ValueError):
                raise UsageError(f"--port {port}: object={part} is not JOINT:VALUE with a joint "
                                 f"of the arm ({', '.join(calibration.joint_names)}) and a "
                                 "number") from None
            options.setdefault("objects", {})[joint.servo_id] = ticks
    if "object" in dict(urllib.parse.parse_qsl(query, keep_blank_values=True)):
        options.setdefault("objects", {})    # "mock://?object=" names no object: none
    return options


def mock_options(arm, calibration: Calibration, port: str = "mock://") -> dict:
    """The mock bus's servos start at the arm's rest pose (as far as the range allows), with
    the Homing_Offset the calibration names (as if it had calibrated them)."""
    positions = {j.servo_id: j.angle_to_ticks(rest).ticks
                 for j, rest in zip(calibration.joints, arm.rest_deg)}
    options = {"positions": positions}
    offsets = {j.servo_id: j.homing_offset for j in calibration.joints
               if j.homing_offset is not None}
    if offsets:
        options["homing_offsets"] = offsets
    extra = mock_url_options(port, calibration)
    for joint in calibration.joints:
        if joint.servo_id in extra.get("objects", {}):
            # an object between the jaws: they cannot be closed on this side of it
            positions[joint.servo_id] = joint.angle_to_ticks(joint.angle_range_deg[1]).ticks
    options.update(extra)
    return options


def open_controller(args: argparse.Namespace, **options):
    """A connected :class:`~servokin.controller.ArmController` for the command-line options."""
    from ..controller import ArmController

    arm, calibration = load_arm_and_calibration(args)
    bus_options = mock_options(arm, calibration, args.port) if is_mock(args.port) else {}
    return ArmController.open(args.port, arm, calibration, bus_options=bus_options, **options)


def open_plain_bus(args: argparse.Namespace, protocol: str, baud: int, calibration=None,
                   arm=None):
    """A bus without a controller (scan, status): on ``mock://`` it holds the calibrated
    servos."""
    from ..buses.factory import open_bus

    # The calibration's models are what the servos should be; on another protocol than the
    # calibration's (scan --protocol all) nothing is known about what answers.
    calibrated = calibration is not None and calibration.protocol == protocol
    models = {j.servo_id: j.model for j in calibration.joints} if calibrated else None
    options = {}
    if is_mock(args.port) and calibrated:
        options = mock_options(arm, calibration, args.port) if arm is not None else {}
        if baud != calibration.baud:
            # The simulated servos run at the calibrated rate; at any other rate they are
            # silent, as real ones would be.
            options["sim_baud"] = calibration.baud
    elif is_mock(args.port):
        models = {}  # a mock bus of another protocol than the arm's holds no servos
    return open_bus(args.port, protocol, baud=baud, models=models, **options)
