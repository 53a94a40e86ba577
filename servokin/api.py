"""The front door: :func:`open_arm` gives a connected arm in one call, with the command line's
policy, so a script and ``servokin move`` can never differ::

    from servokin import open_arm

    with open_arm() as arm:                       # mock://, the shipped thesis arm
        report = arm.move_to((2.0, 5.5, 2.0))
        print(report.reached, report.achieved, arm.present_deg())

What is decided when it is not given (the command-line options ``--port``, ``--arm`` and
``--calibration`` go through the same functions):

* the port: ``mock://``, simulated servos in memory;
* the arm: the shipped thesis arm, or, when only a calibration is given, the arm that
  calibration names (its ``arm`` key: beside the calibration file, else a shipped file);
* the calibration: the one beside the arm named ``<arm>-<something>.toml``, and when there
  are several, the one for the port's protocol (a ``sim://`` URL says it: ``dxl2`` unless its
  ``protocol`` option says otherwise), else the shipped default (for the thesis arm
  ``thesis-arm-xl430.toml``: Protocol 2.0, ids 1-3 at 1 Mbps); a calibration of another
  protocol than the port's is refused, naming both;
* the protocol, baud rate, ids and models: the calibration's;
* simulated servos that the opening creates (``mock://``, an unnamed ``sim://`` URL) start
  at the arm's rest pose, at their centre tick where the calibration does not describe them;
* speed, rate and the safety rules are the controller's own (:class:`ArmController`).

File names resolve as the command line's do: a path that exists is used as it is, and a bare
shipped name (``thesis-arm.toml``) finds the shipped file from any directory.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Union

from .arguments import optional_text, path_like, shown_value, text
from .calibration import Calibration, load_calibration
from .errors import ConfigError, Remedy, UsageError
from .fileio import read_toml
from .portspec import port_spec
from .resources import is_shipped, resolve, shipped_dir

DEFAULT_PORT = "mock://"
DEFAULT_ARM = "thesis-arm.toml"

#: A shipped arm's calibration when several go with it and the port does not tell the
#: protocol (``mock://``, a device path).
SHIPPED_DEFAULT_CALIBRATIONS = {"thesis-arm.toml": "thesis-arm-xl430.toml"}

CHOOSE_CALIBRATION = Remedy("choose_calibration", "name the calibration file")
CHOOSE_ARM = Remedy("choose_arm", "name the arm file")

# The names under which the default arm is given: the API's and the command line's default.
_DEFAULT_ARM_NAMES = frozenset({DEFAULT_ARM, f"calibration/{DEFAULT_ARM}"})

PathLike = Union[str, Path]


def port_protocol(port: str | None) -> str | None:
    """The protocol a port speaks when the port itself says so (a ``sim://`` URL: its
    ``protocol`` option, ``dxl2`` by default); None for ``mock://`` (it speaks whatever the
    calibration says), device paths and other URLs, and a malformed ``sim://`` URL (opening
    it reports what is wrong). The port layer reads it (:attr:`PortSpec.protocol
    <servokin.portspec.PortSpec.protocol>`)."""
    return port_spec(str(port or "")).protocol


def calibration_for_arm(arm_file: PathLike, protocol: str | None = None) -> Path:
    """The calibration file that goes with an arm file.

    Parameters
    ----------
    arm_file : str or Path
        An existing arm description.
    protocol : {"dxl2", "dxl1", "feetech"}, optional
        The port's protocol, when known: chooses among several calibrations.

    Returns
    -------
    Path
        The one ``<arm>-*.toml`` beside the arm (keyframe files excluded); among several, the
        one of ``protocol``, else the shipped default of a shipped arm.

    Raises
    ------
    ConfigError
        No calibration, or several and nothing to choose by; ``path`` is the arm file.
    """
    arm_file = Path(path_like(arm_file, "arm_file"))
    protocol = optional_text(protocol, "protocol")
    # keyframe files (<arm>-walk.keyframes.toml) sit beside the arm too, and beside a URDF
    # (so101.urdf) the arm files that point at it (so101-arm.toml): none is a calibration,
    # which says its protocol
    candidates = sorted(p for p in arm_file.parent.glob(f"{arm_file.stem}-*.toml")
                        if p.is_file() and not p.name.endswith(".keyframes.toml")
                        and _says_protocol(p))
    if len(candidates) == 1:
        return candidates[0]
    chosen = candidates
    if protocol is not None and candidates:
        # None for the port's protocol: the default still goes (the servos then do not
        # answer, which is what the user has to learn, rather than a file question).
        chosen = [p for p in candidates if load_calibration(p).protocol == protocol] or candidates
        if len(chosen) == 1:
            return chosen[0]
    default = SHIPPED_DEFAULT_CALIBRATIONS.get(arm_file.name)
    if default and is_shipped(arm_file):
        for path in chosen:
            if path.name == default:
                return path
    names = ", ".join(p.name for p in candidates) or "none"
    raise ConfigError(f"which calibration goes with this arm? Found beside it: {names}",
                      path=arm_file, hint=CHOOSE_CALIBRATION.words,
                      remedies=(CHOOSE_CALIBRATION,))


def load_arm_and_calibration(arm=DEFAULT_ARM, calibration=None, *, port: str | None = None):
    """The arm and its calibration (bound to the arm), chosen as :func:`open_arm` does.

    Parameters
    ----------
    arm : str, Path or Arm
        An arm file (a shipped name such as ``"thesis-arm.toml"`` works from anywhere) or a
        loaded :class:`~servokin.kinematics.Arm`. The default arm, given with only a
        calibration, stands for "the arm the calibration names".
    calibration : str, Path or Calibration, optional
        Default: the calibration that goes with the arm and the port's protocol.
    port : str, optional
        The port it is for (its protocol may choose the calibration).

    Returns
    -------
    (Arm, Calibration)
    """
    from .calibration.lerobot import is_lerobot_file
    from .kinematics import Arm, load_arm

    if not (arm is None or isinstance(arm, (str, os.PathLike, Arm))):
        raise UsageError(f"arm must be an arm file (a str or a Path) or an Arm, not "
                         f"{shown_value(arm)}")
    if not (calibration is None or isinstance(calibration, (str, os.PathLike, Calibration))):
        raise UsageError(f"calibration must be a calibration file (a str or a Path) or a "
                         f"Calibration, not {shown_value(calibration)}")
    optional_text(port, "port")
    if isinstance(arm, os.PathLike):
        arm = Path(arm)
    if isinstance(calibration, os.PathLike):
        calibration = Path(calibration)
    arm_given = isinstance(arm, Arm) or (arm is not None and str(arm) not in _DEFAULT_ARM_NAMES)
    if (calibration is not None and not isinstance(calibration, Calibration)
            and is_lerobot_file(calibration)):
        return _load_lerobot_pair(arm if arm_given else None,
                                  resolve(calibration, what="calibration file"), port)
    if isinstance(calibration, Calibration):
        if not arm_given and calibration.arm:
            arm = _arm_named_by(calibration, Path(calibration.path) if calibration.path else None)
    elif calibration is not None:
        cal_file = resolve(calibration, what="calibration file")
        calibration = load_calibration(cal_file)
        if not arm_given and calibration.arm:
            arm = _arm_named_by(calibration, cal_file)
    arm_file = None if isinstance(arm, Arm) else (DEFAULT_ARM if arm is None else arm)
    arm = arm if arm_file is None else load_arm(arm_file)
    if calibration is None:
        if arm_file is None:
            arm_file = arm.path      # the file the arm was read from, if any
        if arm_file is None:
            raise ConfigError("an arm built in Python has no file beside which a calibration "
                              "could be found; give the calibration")
        # the default arm as any other: among its calibrations, the port's protocol's
        cal_file = calibration_for_arm(resolve(arm_file, what="arm file"), port_protocol(port))
        calibration = load_calibration(cal_file)
    check_protocol(calibration, port)
    return arm, calibration.bind(arm)


def check_protocol(calibration: Calibration, port: str | None) -> None:
    """A port that says its protocol (a ``sim://`` URL) and a calibration of another: its
    servos would never answer, and that is the mistake to name, not power or a cable.

    Raises
    ------
    ConfigError
        Naming both protocols; ``path`` is the calibration file.
    """
    spoken = port_protocol(port)
    if spoken is None or spoken == calibration.protocol:
        return
    raise ConfigError(f"the calibration is for {calibration.protocol} servos, but the port "
                      f"{port} serves {spoken} ones", path=calibration.path,
                      hint=f"for {spoken} servos, {CHOOSE_CALIBRATION.words}; or give the port "
                           "the calibration's protocol", remedies=(CHOOSE_CALIBRATION,))


def open_arm(port: str = DEFAULT_PORT, arm=DEFAULT_ARM, calibration=None, *,
             recovery=None, **options):
    """A connected arm: the servos pinged, their models and health checked.

    Parameters
    ----------
    port : str
        ``mock://`` (simulated, in memory), a ``sim://`` URL (simulated behind the vendor
        SDKs), a device path (``/dev/ttyUSB0``, ``COM3``) or another pyserial URL.
    arm : str, Path or Arm
        The arm description; see :func:`load_arm_and_calibration`.
    calibration : str, Path or Calibration, optional
        Default: the one that goes with the arm and the port's protocol.
    recovery : RecoveryPolicy, optional
        How transient faults and a vanished adapter are ridden out
        (:class:`servokin.controller.RecoveryPolicy`: the patience, the bus's retries, the
        replug waiting); default: the command line's defaults.
    **options
        For :meth:`ArmController.open <servokin.controller.ArmController.open>`:
        ``speed_deg_s`` (default 30), ``rate_hz``, ``torque_off_on_exit``, ``retries``,
        ``fault_patience_s``, ``bus_options``; ``compensation`` (offset the goals for the
        sag the arm's weight predicts: default on when the arm has masses) and
        ``payload_kg`` (what the tip carries); see :data:`OPEN_OPTIONS` for all.

    Returns
    -------
    ArmController
        A context manager: leaving ``with`` (also on an error or Ctrl-C) leaves the arm
        holding its position (or with torque off, with ``torque_off_on_exit=True``) and
        closes the port.
    """
    from .controller import ArmController

    port = text(port, "port")
    unknown = sorted(set(options) - OPEN_OPTIONS)
    if unknown:
        raise UsageError(f"open_arm takes no argument {unknown[0]!r}",
                         hint="its options: " + ", ".join(sorted(OPEN_OPTIONS)))
    arm, calibration = load_arm_and_calibration(arm, calibration, port=port)
    return ArmController.open(port, arm, calibration, recovery=recovery, **options)


#: What :func:`open_arm` passes on (:meth:`ArmController.open` and its constructor).
OPEN_OPTIONS = frozenset({"speed_deg_s", "rate_hz", "settle_ticks", "torque_off_on_exit",
                          "fault_patience_s", "fault_patience_tries", "retries", "bus_options",
                          "require_healthy", "clock", "sleep", "compensation", "payload_kg"})


def _load_lerobot_pair(arm, cal_file: Path, port: str | None):
    """(arm, calibration) for a LeRobot calibration file. It names no servo models, so the
    arm's own calibration (as :func:`calibration_for_arm` finds it) gives them; without an
    arm, the arm is the shipped one whose calibration has the file's motor names."""
    from .calibration.lerobot import load_lerobot, read_lerobot
    from .kinematics import Arm, load_arm

    arm_file: str | Path | None
    if arm is None:
        data = read_lerobot(cal_file)
        names = list(data) if isinstance(data, dict) else []
        arm_file, template_file = shipped_arm_for_joints(names, cal_file)
    else:
        arm_file = arm.path if isinstance(arm, Arm) else resolve(arm, what="arm file")
        if arm_file is None:
            raise ConfigError("a LeRobot calibration names no servo models, and an arm built in "
                              "Python has no calibration beside it to take them from; give the "
                              "arm as a file")
        template_file = calibration_for_arm(resolve(arm_file, what="arm file"),
                                            port_protocol(port))
    arm = arm if isinstance(arm, Arm) else load_arm(arm_file)
    template = load_calibration(template_file)
    return arm, load_lerobot(cal_file, template, arm)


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
    joints ``names``: the arm a LeRobot file belongs to when no arm is given. Several arms
    with the same joint names (LeRobot names the SO-101's and the Koch's motors alike) are
    told apart by the folder LeRobot keeps ``source`` in."""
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
                          hint=CHOOSE_ARM.words, remedies=(CHOOSE_ARM,))
    choose = Remedy("choose_arm", "name the arm file, one of "
                    + ", ".join(arm.name for arm, _ in found),
                    choices=tuple(arm.name for arm, _ in found))
    raise ConfigError("several shipped calibrations have the joints " + ", ".join(names) + ": "
                      + ", ".join(cal.name for _, cal in found),
                      hint=choose.words, remedies=(choose,))


def _arm_named_by(calibration: Calibration, cal_file: Path | None):
    """The arm file a calibration names: beside the calibration, else a shipped file."""
    if cal_file is not None and calibration.arm:
        beside = cal_file.parent / calibration.arm
        if beside.is_file():
            return beside
    return calibration.arm


def _says_protocol(path: Path) -> bool:
    try:
        return "protocol" in read_toml(path)
    except ConfigError:
        return True             # a broken calibration is still a candidate: loading says why
