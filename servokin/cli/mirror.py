"""``servokin mirror``: the arm follows a leader arm moved by hand (the work is in
``servokin.workflows.mirror``)."""

from __future__ import annotations

import argparse
import os
import sys

from . import add_command
from .argtypes import positive_type
from ..errors import UsageError
from .output import emit_json, is_simulated, shown, simulated_note
from .replug import wait_for_adapter
from ..portspec import port_spec
from .session import load_arm_and_calibration, open_controller

_rate = positive_type("the rate must be a positive number of cycles per second")
_duration = positive_type("the duration must be a positive number of seconds")
_speed = positive_type("speed must be a positive number of degrees per second")


def register(subparsers, common) -> None:
    p = add_command(
        subparsers, common, "mirror", help="follow a leader arm moved by hand",
        description="The arm of --port/--arm/--calibration (the follower) copies a leader arm "
                    "on another port: every cycle one sync read of the leader's joints, "
                    "mapped through both calibrations by joint name (degrees, and LeRobot's "
                    "0..100 for a gripper), sent to the follower no faster than --speed. The "
                    "leader's torque goes off and stays off, so a hand can move it. First the "
                    "follower moves slowly to the leader's pose. An adapter (leader's or "
                    "follower's) pulled out is waited for, the follower holding, and the "
                    "loop goes on from where the follower is once it is back (--duration "
                    "counts the wait). At the end (--duration, Ctrl-C, SIGTERM or an "
                    "adapter not back in time) the follower holds where it is and the "
                    "leader's torque is off; the rate achieved and the lag (from reading the "
                    "leader to the follower's goal being written) are printed.",
        example="servokin --port /dev/ttyACM0 --arm so101-arm.toml --calibration follower.json "
                "mirror --leader /dev/ttyACM1 --leader-calibration leader.json\n"
                "servokin mirror --leader mock:// --duration 2      # two simulated arms")
    p.add_argument("--leader", metavar="URL", required=True,
                   help="the leader arm's port (a device, sim://..., mock://)")
    p.add_argument("--leader-arm", metavar="FILE", default=None,
                   help="the leader's arm description (default: the follower's)")
    p.add_argument("--leader-calibration", metavar="FILE", default=None,
                   help="the leader's calibration, TOML or LeRobot JSON (default: the "
                        "follower's)")
    p.add_argument("--rate", type=_rate, metavar="HZ", default=None,
                   help="cycles per second (default 100)")
    p.add_argument("--duration", type=_duration, metavar="S", default=None,
                   help="stop after this many seconds (default: run until Ctrl-C)")
    p.add_argument("--speed", type=_speed, metavar="DEG_S", default=None,
                   help="the follower's top joint speed (default 180)")
    p.set_defaults(run=run_mirror)


def leader_args(args) -> argparse.Namespace:
    """The options that describe the leader: its own arm and calibration when given, else
    the follower's."""
    return argparse.Namespace(**{
        **vars(args), "port": args.leader,
        "arm": args.leader_arm or args.arm,
        "calibration": args.leader_calibration or (None if args.leader_arm else
                                                   args.calibration)})


def open_leader(args):
    """(leader calibration, open bus) for ``--leader``."""
    from ..buses.factory import open_bus

    given = leader_args(args)
    arm, calibration = load_arm_and_calibration(given)
    # the leader's simulated servos start at rest where the URL itself makes them (mock://)
    options = port_spec(given.port).rest_options(arm, calibration)
    bus = open_bus(given.port, calibration.protocol, baud=calibration.baud,
                   models=calibration.models, **options)
    return calibration, bus


def refuse_one_bus(leader: str, follower: str) -> None:
    """The leader and the follower must be two arms: the same named simulated bus
    (``sim://NAME``) or the same device twice would have the arm copy itself (its torque off
    as a leader's, on as a follower's). ``mock://`` and an unnamed ``sim://`` are a new
    simulated arm at each opening: two of them are two arms."""
    a, b = port_spec(str(leader)), port_spec(str(follower))
    same = (a.sim_bus_name is not None and a.sim_bus_name == b.sim_bus_name)
    if not same and a.device is not None and b.device is not None:
        same = os.path.realpath(a.device) == os.path.realpath(b.device)
    if not same and not (a.simulated or b.simulated) and a.device is None:
        same = str(leader).strip() == str(follower).strip()     # socket://host:port twice
    if same:
        raise UsageError(f"the leader {shown(leader)} and the follower {shown(follower)} are "
                         "the same bus: the arm would copy itself",
                         hint="give the leader arm's own port with --leader, and the "
                              "follower's with --port")


def _summary(report, args, state: str, percent) -> str:
    lag = ("" if report.lag_ms is None else
           f"; lag {report.lag_ms:.2f} ms (worst {report.lag_max_ms:.2f} ms)")
    missed = f"; {report.missed} leader reading(s) failed" if report.missed else ""
    if report.reconnects:
        missed += f"; {report.reconnects} adapter(s) waited for and reconnected"
    gap = ""
    if report.tracking_deg:
        name, worst = max(report.tracking_deg.items(), key=lambda kv: kv[1])
        unit = "%" if name in percent else "°"
        gap = f"; the follower is within {worst:.2f}{unit} of the leader (worst: {name})"
    return (f"{report.cycles} cycles in {report.duration_s:.2f} s: {report.rate_hz:.1f} Hz "
            f"(asked {args.rate or 100:g}){lag}{missed}{gap}; the follower is left "
            f"{state}, the leader's torque off{simulated_note(args.port)}")


def run_mirror(args) -> int:
    from ..workflows.mirror import DEFAULT_RATE_HZ, DEFAULT_SPEED_DEG_S, Mirror

    out = sys.stderr if args.json else sys.stdout
    refuse_one_bus(args.leader, args.port)
    leader_calibration, leader = open_leader(args)
    try:
        controller = open_controller(args)
    except BaseException:
        leader.close()
        raise
    mirror = None
    try:
        mirror = Mirror(controller, leader, leader_calibration,
                        rate_hz=args.rate or DEFAULT_RATE_HZ,
                        speed_deg_s=args.speed or DEFAULT_SPEED_DEG_S)
        print(f"mirror: follower {args.port} copies the leader {args.leader} ("
              f"{', '.join(mirror.shared)}); "
              + (f"for {args.duration:g} s" if args.duration else "Ctrl-C stops"),
              file=out, flush=True)
        mirror.start()

        def replug(error, which: str, left_s: float | None) -> None:
            give_up = ("Ctrl-C to give up" if left_s is None
                       else "giving up when --duration ends (or Ctrl-C)")
            wait_for_adapter(args, controller, error, timeout_s=left_s, give_up=give_up,
                             out=out, arm=which,
                             reconnect=mirror.reconnect_leader if which == "leader" else None)

        try:
            mirror.run(args.duration, replug=replug)
        finally:
            try:
                mirror.measure_tracking()
            except Exception:          # a lost port: no last comparison
                pass
    finally:
        state = mirror.close() if mirror is not None else _close_both(controller, leader)
        if mirror is not None and mirror.report.cycles:
            if args.json:
                emit_json({**mirror.report.to_json(), "leader": args.leader,
                           "follower": args.port, "left": state,
                           "simulated": is_simulated(args.port)})
            else:
                print(_summary(mirror.report, args, state,
                               controller.calibration.percent_joints), file=out)
    return 0


def _close_both(controller, leader) -> str:
    leader.close()
    return controller.close()
