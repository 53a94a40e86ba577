"""What several test folders share: the thesis arm's servos simulated on the mock bus in
simulated time, a controller on them, and running the CLI in-process.

Importable from every test module as ``helpers`` (``tests/`` is on the path: it has a
conftest and no ``__init__``). Fixtures stay in each folder's conftest, which builds them from
these pieces with the clock, pose and options that folder's tests need.
"""

from __future__ import annotations

import io
import json
import sys

from servokin.controller import ArmController
from servokin import servos as tables
from servokin.sim.mockbus import MockBus
from servokin.cli import main
from servokin.sim.bus import SimBus
from servokin.sim.faults import FaultConfig
from servokin.sim.servo import SimServo

THESIS_ARM = "calibration/thesis-arm.toml"
THESIS_XL430 = "calibration/thesis-arm-xl430.toml"

#: the keys of every ``servokin ik --json`` answer (issue 2)
IK_KEYS = {"target", "angles_deg", "tip", "error", "iterations", "converged", "solver"}


def make_sim(calibration, clock, start_deg=None, *, start_ticks=None) -> SimBus:
    """The calibration's servos on a simulated bus, at the joint angles ``start_deg`` (or the
    raw positions ``start_ticks``; default: every joint at 0 degrees)."""
    joints = calibration.joints
    if start_ticks is None:
        angles = (0.0,) * len(joints) if start_deg is None else start_deg
        start_ticks = [j.angle_to_ticks(a).ticks for j, a in zip(joints, angles)]
    servos = [SimServo(tables.model(j.model), j.servo_id, clock=clock, baud=calibration.baud,
                       position=ticks)
              for j, ticks in zip(joints, start_ticks)]
    return SimBus(calibration.protocol, servos, host_baud=calibration.baud)


def make_controller(arm, calibration, sim, clock, **options) -> ArmController:
    """A connected controller on ``sim`` through the mock bus; it sleeps by advancing
    ``clock``, so moves take no wall time. ``options`` go to :class:`ArmController`."""
    bus = MockBus(protocol=calibration.protocol, baud=calibration.baud, sim_bus=sim,
                  models={j.servo_id: j.model for j in calibration.joints}).open()
    ctl = ArmController(arm, calibration, bus, clock=clock, sleep=clock.advance, **options)
    ctl.connect()
    return ctl


def run_cli(capsys, argv, *, monkeypatch=None, stdin=None) -> tuple[int, str, str]:
    """Run ``servokin ARGV`` in this process; (exit code, stdout, stderr). With ``stdin``
    (needs ``monkeypatch``), that text is what the command reads from standard input."""
    if stdin is not None:
        monkeypatch.setattr(sys, "stdin", io.StringIO(stdin))
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def spy_on_controllers(monkeypatch, module) -> list:
    """The controllers that ``module.open_controller`` opens from now on (to look at the
    servos after a command ran), in order."""
    seen = []
    real = module.open_controller

    def spy(*a, **kw):
        ctl = real(*a, **kw)
        seen.append(ctl)
        return ctl

    monkeypatch.setattr(module, "open_controller", spy)
    return seen


def json_lines(text: str) -> list[dict]:
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def make_protocol_sim(protocol: str, ids=(1, 2, 3), *, model: str | tables.ModelSpec | None = None,
             faults: FaultConfig | None = None, clock=None, baud: int = 1_000_000,
             servo_class=SimServo) -> SimBus:
    """``ids`` servos of one model (default: the protocol's default model) on a simulated bus
    of ``protocol``, at the centre tick: for tests of a bus or driver, where no arm is needed."""
    spec = model if isinstance(model, tables.ModelSpec) else tables.model(
        model or tables.DEFAULT_MODELS[protocol])
    extra = {} if clock is None else {"clock": clock}
    servos = [servo_class(spec, i, baud=baud, **extra) for i in ids]
    return SimBus(protocol, servos, faults=faults, host_baud=baud)


# -- an arm with the SO-101's joint names, and a LeRobot calibration of it -----------------------

SIX_JOINTS = ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll",
              "gripper")
_SIX_ARM = """\
name = "six-arm"
description = "a test arm with the SO-101's joint names (a desktop arm in millimetres)"
units = "mm"
tolerance = 0.5
{joints}
[[tips]]
name = "hand"
parent = "wrist_roll"
origin = [45, 0, 0]
"""
_SIX_GEOMETRY = (  # parent, axis, origin, limits
    ("base", (0, 0, 1), (0, 0, 55), (-110, 110)),
    ("shoulder_pan", (0, 1, 0), (30, 0, 45), (-100, 100)),
    ("shoulder_lift", (0, 1, 0), (0, 0, 116), (-97, 97)),
    ("elbow_flex", (0, 1, 0), (135, 0, 0), (-95, 95)),
    ("wrist_flex", (1, 0, 0), (60, 0, 0), (-157, 163)),
    ("wrist_roll", (0, 0, 1), (20, 0, 0), (-10, 100)),
)
#: a LeRobot calibration file of an SO-101 follower (the shape LeRobot writes; our numbers)
LEROBOT_FOLLOWER = {
    "shoulder_pan": {"id": 1, "drive_mode": 0, "homing_offset": -1470, "range_min": 758,
                     "range_max": 3292},
    "shoulder_lift": {"id": 2, "drive_mode": 0, "homing_offset": 153, "range_min": 812,
                      "range_max": 3183},
    "elbow_flex": {"id": 3, "drive_mode": 0, "homing_offset": -1201, "range_min": 876,
                   "range_max": 3079},
    "wrist_flex": {"id": 4, "drive_mode": 0, "homing_offset": 1880, "range_min": 901,
                   "range_max": 3176},
    "wrist_roll": {"id": 5, "drive_mode": 0, "homing_offset": -420, "range_min": 0,
                   "range_max": 4095},
    "gripper": {"id": 6, "drive_mode": 0, "homing_offset": 1309, "range_min": 2033,
                "range_max": 3421},
}
SIX_MODELS = {"feetech": ("STS3215",) * 6,
              "dxl2": ("XL430-W250",) * 2 + ("XL330-M288",) * 4}


def write_six_arm(folder, *, protocol: str = "feetech", lerobot: dict | None = None,
                  name: str = "follower"):
    """Write ``six-arm.toml``, its calibration ``six-arm-<protocol>.toml`` (servokin's own,
    ids 1..6, every joint 1000..3000 with zero at 2048) and the LeRobot file ``<name>.json``
    into ``folder``; returns (arm path, calibration path, LeRobot file path)."""
    from pathlib import Path

    folder = Path(folder)
    joints = []
    for joint, (parent, axis, origin, limits) in zip(SIX_JOINTS, _SIX_GEOMETRY):
        joints.append(f'\n[[joints]]\nname = "{joint}"\nparent = "{parent}"\n'
                      f"axis = {list(axis)}\norigin = {list(origin)}\n"
                      f"limits_deg = {list(limits)}\nrest_deg = 0\n")
    arm = folder / "six-arm.toml"
    arm.write_text(_SIX_ARM.format(joints="".join(joints)), encoding="utf-8")
    lines = ['arm = "six-arm.toml"', f'protocol = "{protocol}"', "baud = 1000000"]
    for servo_id, (joint, model) in enumerate(zip(SIX_JOINTS, SIX_MODELS[protocol]), 1):
        lines += ["", f"[joints.{joint}]", f"id = {servo_id}", f'model = "{model}"',
                  "zero_tick = 2048", "direction = 1", "min_tick = 1000", "max_tick = 3000"]
    calibration = folder / f"six-arm-{protocol}.toml"
    calibration.write_text("\n".join(lines) + "\n", encoding="utf-8")
    file = folder / f"{name}.json"
    file.write_text(json.dumps(LEROBOT_FOLLOWER if lerobot is None else lerobot, indent=4),
                    encoding="utf-8")
    return arm, calibration, file
