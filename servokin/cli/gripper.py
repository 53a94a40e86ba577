"""``servokin gripper``: open or close the gripper with a force limit (the work is in
``servokin.workflows.gripper``)."""

from __future__ import annotations

from ..errors import EXIT_NOT_REACHED, UsageError
from . import add_command
from .argtypes import Range, positive_type, within
from .output import emit_json, is_simulated, simulated_note
from .session import load_arm_and_calibration, open_controller

_speed = positive_type("speed must be a positive number (the gripper's unit per second)")
_percent = within(Range(0.0, 100.0, "percent of the servo's stall torque"), "the force")
_torque = within(Range(0.0, 100.0, "N·m"), "the force")


def _force(text: str) -> tuple[float, str]:
    """``--force``: percent of the servo's stall torque (``30``), or a torque at the joint
    (``0.3Nm``, ``0.3N·m``): the units ``servokin status`` shows."""
    value = text.strip()
    for suffix in ("N·m", "Nm", "nm"):
        if value.endswith(suffix):
            return _torque(value[:-len(suffix)].strip()), "Nm"
    return _percent(value), "%"


def register(subparsers, common) -> None:
    p = add_command(
        subparsers, common, "gripper", help="open or close the gripper, holding what it grips",
        description="Move the gripper (the arm's tool joint, else the joint named gripper) to "
                    "open, close or a value: LeRobot's 0..100 (closed..open) for a LeRobot "
                    "calibration's gripper, else degrees. Closing stops when the servo's load "
                    "stays at --force (percent of its stall torque, or N·m at the joint with "
                    "an Nm suffix: the units of servokin status) or more for three readings: "
                    "the jaws are on "
                    "something, and the goal goes back to where that load began, so the servo "
                    "keeps holding it with about that force rather than stalling at full "
                    "torque. It then reports that it holds something, and leaves the servo "
                    "pressing. The other joints hold where they are. On the simulated arm, "
                    "--port 'mock://?object=gripper:30' puts an object between the jaws at "
                    "30 (sim://?object=ID:TICK on a sim:// bus).",
        example="servokin --arm so101-arm.toml --calibration my_follower.json gripper close "
                "--force 30\nservokin --arm so101-arm.toml --port 'mock://?object=gripper:30' "
                "--calibration my_follower.json gripper close")
    p.add_argument("what", metavar="open|close|VALUE",
                   help="open, close, or a value (percent for a LeRobot gripper, else degrees)")
    p.add_argument("--force", type=_force, metavar="PCT|NM", default=None,
                   help="the load at which closing stops and holds: percent of the servo's "
                        "stall torque (default 40), or a torque at the joint such as 0.2Nm")
    p.add_argument("--speed", type=_speed, metavar="UNITS_S", default=None,
                   help="how fast the jaws move, in the gripper's unit per second (default "
                        "30)")
    p.add_argument("--joint", metavar="NAME", default=None,
                   help="the joint that is the gripper (default: the arm's tool joint, else "
                        "the joint named gripper)")
    p.set_defaults(run=run_gripper)


def run_gripper(args) -> int:
    from ..workflows.gripper import (DEFAULT_FORCE_PCT, force_pct_for, grip, gripper_joint,
                                     value_for)

    arm, calibration = load_arm_and_calibration(args)
    joint = gripper_joint(calibration, arm, args.joint)
    value_for(joint, args.what)            # bad input before anything opens
    force = DEFAULT_FORCE_PCT
    if args.force is not None:
        amount, unit = args.force
        force = force_pct_for(joint, amount) if unit == "Nm" else amount
        if not 0.0 < force <= 100.0:
            raise UsageError(f"--force {amount:g} N·m is {force:.0f} % of the gripper servo's "
                             "stall torque; give at most its stall torque")
    with open_controller(args) as controller:
        report = grip(controller, controller.calibration.joint(joint.joint), args.what,
                      force_pct=force, speed=args.speed)
        # closed on an object: keep pressing it; otherwise hold where the jaws are
        state = controller.close(keep_goal=report.holding)
    unit = "%" if report.unit == "percent" else "°"
    if args.json:
        emit_json({**report.to_json(), "command": args.what, "port": args.port,
                   "left": state, "simulated": is_simulated(args.port)})
    elif report.holding:
        limit = (f"{force:g} %" if args.force is None or args.force[1] == "%"
                 else f"{args.force[0]:g} N·m, {force:.0f} %")
        print(f"{report.joint}: holding something at {report.position:.1f}{unit} (load "
              f"{report.load_pct:.0f} %, limit {limit}); left {state}"
              f"{simulated_note(args.port)}")
    else:
        load = "" if report.load_pct is None else f" (load {report.load_pct:.0f} %)"
        where = "at" if report.reached else "stopped short of"
        print(f"{report.joint}: {where} {report.requested:.1f}{unit}, now at "
              f"{report.position:.1f}{unit}{load}; holds nothing; left {state}"
              f"{simulated_note(args.port)}")
    return 0 if report.reached or report.holding else EXIT_NOT_REACHED
