"""Opening what a command needs: the arm, its calibration, a bus, a controller.

Which calibration goes with which arm, when not both are given:

* ``--calibration FILE`` alone: the arm is the one the calibration names (its ``arm`` key,
  looked up beside the calibration file, then among the shipped files).
* ``--arm FILE`` alone: the calibration beside it named ``<arm>-<something>.toml``, when there is
  exactly one; the default arm goes with ``thesis-arm-xl430.toml``.
* ``--port mock://`` (the default) simulates the calibrated servos in memory, starting at the
  arm's rest pose; every run starts afresh.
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


def _says_protocol(path: Path) -> bool:
    try:
        return "protocol" in tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return True             # a broken calibration is still a candidate: loading says why


def load_arm_and_calibration(args: argparse.Namespace):
    """(arm, calibration bound to the arm) for the command-line options."""
    from ..kinematics import load_arm

    arm_given = args.arm != DEFAULT_ARM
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
        if not arm_given:
            cal_file = resolve(DEFAULT_CALIBRATION, what="calibration file")
        else:
            cal_file = _calibration_for_arm(arm_file)
        calibration = load_calibration(cal_file)
    return arm, calibration.bind(arm)


def is_mock(port: str) -> bool:
    return str(port).startswith("mock://")


def mock_options(arm, calibration: Calibration) -> dict:
    """The mock bus's servos start at the arm's rest pose (as far as the range allows)."""
    positions = {j.servo_id: j.angle_to_ticks(rest).ticks
                 for j, rest in zip(calibration.joints, arm.rest_deg)}
    return {"positions": positions}


def open_controller(args: argparse.Namespace, **options):
    """A connected :class:`~servokin.controller.ArmController` for the command-line options."""
    from ..controller import ArmController

    arm, calibration = load_arm_and_calibration(args)
    bus_options = mock_options(arm, calibration) if is_mock(args.port) else {}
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
        options = mock_options(arm, calibration) if arm is not None else {}
        if baud != calibration.baud:
            # The simulated servos run at the calibrated rate; at any other rate they are
            # silent, as real ones would be.
            options["sim_baud"] = calibration.baud
    elif is_mock(args.port):
        models = {}  # a mock bus of another protocol than the arm's holds no servos
    return open_bus(args.port, protocol, baud=baud, models=models, **options)
