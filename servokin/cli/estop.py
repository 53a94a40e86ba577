"""``servokin stop``: the emergency stop, from any terminal.

Every servo limp now: another servokin that holds the port (``play --loop``, ``jog``,
``mirror``, ``path --loop``) is asked to turn the torque off and exit, then this command turns
it off itself and reads it back (:mod:`servokin.workflows.estop`). ``servokin torque off``
does the same when the port is held.
"""

from __future__ import annotations

from ..errors import EXIT_HARDWARE
from . import add_command
from .output import emit_json, shown
from .session import load_arm_and_calibration


def register(subparsers, common) -> None:
    p = add_command(
        subparsers, common, "stop", help="emergency stop: every servo limp now",
        description="Turn the torque off on every servo of the arm at once, even while "
                    "another servokin command holds the port (play --loop, jog, mirror, "
                    "path --loop): that command is asked to cut the torque and exit (it "
                    "acknowledges within 0.5 s, or it is killed), then this one turns the "
                    "torque off itself and reads it back. Support the arm: it goes limp. "
                    "A port held by another program is not touched (it is named): switch "
                    "the servos' power off then.",
        example="servokin stop --port /dev/ttyUSB0")
    p.set_defaults(run=run_stop)


def run_stop(args) -> int:
    """The e-stop on ``args.port``; exit 3 when some servo could not be made limp."""
    from ..workflows.estop import emergency_stop

    _, calibration = load_arm_and_calibration(args)
    report = emergency_stop(args.port, calibration)
    return say(args, report)


def say(args, report) -> int:
    """Print what the e-stop did (text or JSON); the exit code."""
    holder = report.holder
    if args.json:
        emit_json({"port": args.port, "holder_pid": holder[0] if holder else None,
                   "holder": holder[1] if holder else None,
                   "acknowledged_s": report.acknowledged_s, "killed": report.killed,
                   "limp": report.limp, "still_on": report.still_on,
                   "no_answer": report.silent, "limp_s": round(report.limp_s, 3),
                   "ok": report.ok})
        return 0 if report.ok else EXIT_HARDWARE
    lines = []
    if holder is not None:
        who = f"pid {holder[0]} ({shown(holder[1], 120)})"
        if report.acknowledged_s is not None:
            lines.append(f"asked {who} to stop: it acknowledged in "
                         f"{report.acknowledged_s:.2f} s and cut its torque")
        else:
            lines.append(f"asked {who} to stop: no answer within 0.5 s"
                         + (", so it was killed" if report.killed else ""))
    limp = ", ".join(map(str, report.limp)) or "none"
    lines.append(f"torque off read back on servo(s) {limp}, {report.limp_s:.2f} s after the "
                 "stop was asked")
    if report.still_on:
        lines.append(f"STILL ON: servo(s) {', '.join(map(str, report.still_on))}: switch "
                     "the power off")
    if report.silent:
        lines.append(f"no answer (or another model) from servo(s) "
                     f"{', '.join(map(str, report.silent))}: their torque was not touched; "
                     "switch the power off if they hold")
    print("\n".join(lines))
    return 0 if report.ok else EXIT_HARDWARE
