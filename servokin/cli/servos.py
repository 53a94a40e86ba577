"""Commands that talk to servos: scan, status, move, joints, torque."""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from dataclasses import replace

from ..errors import (EXIT_HARDWARE, EXIT_NOT_REACHED, PortURLError, UnreachableError,
                      UsageError)
from . import add_command
from .argtypes import number
from .argtypes import speed as _speed
from .argtypes import timeout as _timeout
from .hints import error_text
from .argtypes import Range, positive_type, within
from .kin import add_pose_options, pose_options
from .liveplot import add_plot_options, check_plot_options, live_plot
from .output import (emit_json, fmt_angles, fmt_point, is_simulated, left_words, progress,
                     shown, simulated_note, table)
from .replug import AdapterTimeout, ride_out
from .session import is_mock, load_arm_and_calibration, open_controller, open_plain_bus

PROTOCOL_CHOICES = ("dxl1", "dxl2", "feetech", "all")




def parse_ids(text: str) -> list[int]:
    """``"1-5,7,10-12"`` -> [1, 2, 3, 4, 5, 7, 10, 11, 12]."""
    ids: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            if "-" in part:
                lo, hi = (int(v) for v in part.split("-", 1))
                if lo > hi:
                    raise ValueError
                ids.extend(range(lo, hi + 1))
            else:
                ids.append(int(part))
        except ValueError:
            raise UsageError(f"--ids: {part!r} is not an id or a range like 1-20") from None
    if not ids:
        raise UsageError(f"--ids: {text!r} names no id; give ids and ranges such as 1-5,7 "
                         "(ids run from 0 to 253)")
    if any(not 0 <= i <= 253 for i in ids):
        raise UsageError(f"--ids: ids run from 0 to 253; got {text!r}")
    return sorted(set(ids))


_payload = within(Range(0.0, 1000.0, "kg", closed_low=True), "the payload")


def add_load_options(parser: argparse.ArgumentParser) -> None:
    """--payload and --no-compensation (move, joints, line and path moves)."""
    parser.add_argument("--payload", type=_payload, metavar="KG", default=None,
                        help="what the tip carries, kg: the sag compensation, the arrival "
                             "and the torque check before the move count it (default: the "
                             "arm file's payload_kg, else 0)")
    parser.add_argument("--no-compensation", action="store_true",
                        help="do not offset the goals by the sag the arm's weight predicts "
                             "nor correct them from the encoders (on by default for an arm "
                             "with masses)")


def _motion_options(parser: argparse.ArgumentParser) -> None:
    add_load_options(parser)
    parser.add_argument("--speed", type=_speed, metavar="DEG_S", default=None,
                        help=f"top joint speed, {_speed.range_text} "
                             "(default 30)")
    parser.add_argument("--timeout", type=_timeout, metavar="S", default=None,
                        help="seconds the whole move may take, sending goals and waiting "
                             f"for the arm to arrive, {_timeout.range_text} (default: the "
                             "move's planned time + 2 s)")
    parser.add_argument("--torque-off", action="store_true",
                        help="turn torque off when done (the arm goes limp); default: hold")


def register(subparsers, common) -> None:
    p = add_command(
        subparsers, common, "scan", help="find the servos on a port",
        description="Ping every id on the port and list the servos that answer: id, model, "
                    "firmware, protocol and baud rate. A servo at an unknown baud rate or "
                    "protocol is found with --baud all --protocol all (slow: every missing id "
                    "costs a timeout).",
        example="servokin scan --port /dev/ttyUSB0 --protocol dxl2 --baud all --ids 1-20")
    p.add_argument("--protocol", choices=PROTOCOL_CHOICES, default=None,
                   help="protocol to try (default: the calibration's)")
    p.add_argument("--baud", default=None, metavar="B|all",
                   help="baud rate to try, or 'all' (default: the calibration's)")
    p.add_argument("--ids", default=None, metavar="RANGE",
                   help="ids to ping, e.g. 1-20 or 1,2,5-7 (default: every id)")
    p.set_defaults(run=run_scan)

    p = add_command(
        subparsers, common, "status", help="position, temperature, voltage, load, errors",
        description="For each servo of the arm: position in ticks and joint degrees, "
                    "temperature, input voltage, the torque it produces at its joint (N·m, "
                    "from its load or current reading and its stall torque) and as a share "
                    "of its stall torque, whether its torque is on, and hardware errors in "
                    "words.",
        example="servokin status --port /dev/ttyUSB0 --calibration my-arm.toml")
    p.set_defaults(run=run_status)

    p = add_command(
        subparsers, common, "move", help="move the hand to a point (inverse kinematics)",
        description="Solve for joint angles that put the hand at X Y Z (the arm's units) and "
                    "move there at a safe speed. A target out of reach moves nothing and "
                    "exits with code 1. With --stream or --line, an adapter pulled out "
                    "mid-move is waited for (until --timeout, else Ctrl-C) and the rest of "
                    "the move is planned again from where the arm is once it is back.",
        example="servokin move 2.0 5.5 2.0\nservokin move 2.0 5.5 2.0 --solver ccd --stream "
                "--json\nservokin move 2.0 5.5 2.0 --stream --save-plot move.png")
    for axis in "XYZ":
        p.add_argument(axis, type=number, help=f"target {axis.lower()}")
    p.add_argument("--solver", default="auto",
                   help="auto, ccd, jacobian, pinv, transpose, dls or analytic (default auto)")
    p.add_argument("--stream", action="store_true",
                   help="send every solver iteration to the servos, like the study's "
                        "animation of the iterations")
    p.add_argument("--tip", default=None, help="end effector to move, or any link of a URDF "
                                               "arm (default: the arm file's tip; without one, "
                                               "the one whose workspace holds the target)")
    add_pose_options(p)
    p.add_argument("--line", action="store_true",
                   help="go along the straight line from where the tip is (solved waypoint by "
                        "waypoint, pose goal held; refused before moving if the line leaves "
                        "the workspace or a joint would jump); JSON adds max_line_deviation")
    p.add_argument("--speed-units-s", type=positive_type("the tip speed must be a positive number of units per second"), metavar="V", default=None,
                   help="with --line: the tip's speed in the arm's units per second (default: "
                        "a tenth of the arm's reach per second)")
    _motion_options(p)
    add_plot_options(p)
    p.set_defaults(run=run_move)

    p = add_command(
        subparsers, common, "joints", help="move to joint angles (degrees)",
        description="Move every joint to the given angle in degrees, in the arm's joint "
                    "order. Angles beyond a joint's range are clamped to it (and reported).",
        example="servokin joints 30 0 45 --speed 20\nservokin joints 30 0 45 --plot")
    p.add_argument("angles", nargs="+", type=number, metavar="ANGLE",
                   help="one angle per joint, degrees")
    _motion_options(p)
    add_plot_options(p)
    p.set_defaults(run=run_joints)

    p = add_command(
        subparsers, common, "torque", help="torque on (hold) or off (limp)",
        description="Torque on holds every joint where it is (no jump); off lets the arm go "
                    "limp so it can be moved by hand. Support the arm before turning it off.",
        example="servokin torque off --port /dev/ttyUSB0")
    p.add_argument("state", choices=("on", "off"))
    p.set_defaults(run=run_torque)


# -- scan ---------------------------------------------------------------------------------

def _bauds_for(protocol: str, choice: str | None, default: int) -> list[int]:
    from .. import servos as tables

    if choice is None:
        return [default]
    if choice == "all":
        rates = {bps for spec in tables.models_for(protocol) for _, bps in spec.baud_codes}
        # the most common rates first: they are where a servo is most likely to be found
        return sorted(rates, key=lambda b: (b not in (1_000_000, 57_600), -b))
    try:
        value = int(choice)
    except ValueError:
        raise UsageError(f"--baud: {choice!r} is not a baud rate or 'all'") from None
    if value <= 0:
        raise UsageError(f"--baud: {choice!r} is not a baud rate")
    return [value]


def run_scan(args) -> int:
    arm, calibration = load_arm_and_calibration(args)
    protocols = ([calibration.protocol] if args.protocol is None else
                 ["dxl2", "dxl1", "feetech"] if args.protocol == "all" else [args.protocol])
    plan = []
    for protocol in protocols:
        ids = parse_ids(args.ids) if args.ids is not None else list(range(0, 253 if protocol == "dxl2"
                                                               else 254))
        for baud in _bauds_for(protocol, args.baud, calibration.baud):
            plan.append((protocol, baud, ids))
    total = sum(len(ids) for _, _, ids in plan)
    from ..workflows.probe import merge_aliases, second_servo

    found, skipped = [], []
    shared: dict[tuple[str, int, int], str] = {}   # (protocol, baud, id) -> why
    done_before = 0
    with progress(f"scanning {args.port}", total) as update:
        for protocol, baud, ids in plan:
            try:
                bus = open_plain_bus(args, protocol, baud, calibration, arm)
            except PortURLError:  # no rate or protocol will open a malformed URL
                raise
            except UsageError as error:  # e.g. a rate the SDK cannot open
                skipped.append(f"{protocol} at {baud}: {error_text(error)}")
                done_before += len(ids)
                continue
            try:
                here = bus.scan(ids, progress=lambda d, t: update(done_before + d, total))
                for info in here:
                    if info.model is not None:
                        # identical pings of two servos at one id come through intact;
                        # reads of their (different) positions collide
                        doubt = second_servo(bus, info.servo_id)
                        if doubt is not None:
                            shared[(info.protocol, info.baud, info.servo_id)] = doubt
                found += here
            finally:
                bus.close()
            done_before += len(ids)

    # a Feetech servo also answers a Protocol 1.0 ping (as "unknown model 3"): one servo
    found = merge_aliases(found)
    def shared_by(s):
        return shared.get((s.protocol, s.baud, s.servo_id))

    code = EXIT_HARDWARE if shared else 0
    if args.json:
        emit_json({"port": args.port, "servos": [
            {"id": s.servo_id, "model": s.model, "model_number": s.model_number,
             "firmware": s.firmware, "protocol": s.protocol, "baud": s.baud,
             "shared_id": shared_by(s) is not None} for s in found],
            "skipped": skipped})
        return code
    from .output import console

    out = console()
    if args.baud == "all" and skipped:
        # Rates of the servos' tables that this driver or adapter cannot open: say so once.
        out.print("not tried (the driver cannot open these rates): "
                  + ", ".join(note.split(":")[0] for note in skipped))
    else:
        for note in skipped:
            out.print(f"skipped {note}")
    if not found:
        out.print(f"No servo answered on {args.port} ({len(plan)} protocol/baud "
                  f"combination(s), {total} pings). Check power and cable; try "
                  "--baud all --protocol all.")
        return EXIT_NOT_REACHED
    t = table("id>", "model", "model number>", "firmware>", "protocol", "baud>")
    for s in found:
        t.add_row(str(s.servo_id), s.model or "unknown", str(s.model_number),
                  "" if s.firmware is None else str(s.firmware), s.protocol, str(s.baud))
    out.print(t)
    out.print(f"{len(found)} servo(s) on {args.port}")
    for s in found:
        if shared_by(s) is not None:
            out.print(f"PROBLEM: several servos answer at id {s.servo_id} ({s.protocol}, "
                      f"{s.baud} bps): reading their positions gives {shared_by(s)}. New servos "
                      "all ship at id 1: connect them one at a time and run `servokin setup`.")
    return code


# -- status -------------------------------------------------------------------------------

STATUS_ATTEMPTS = 3      # a status is ~8 transactions: one lost reply should not cost it


def _status_of(bus, servo_id: int):
    """The servo's status, asked again (up to STATUS_ATTEMPTS times) when a transaction of it
    failed in a way worth retrying; a refusal is raised at once."""
    from ..errors import CommunicationError, RefusedError

    for attempt in range(STATUS_ATTEMPTS):
        try:
            return bus.status(servo_id)
        except RefusedError:
            raise
        except CommunicationError:
            if attempt == STATUS_ATTEMPTS - 1:
                raise


def _torque_of(bus, model, index: int, joint, s) -> tuple[float | None, float | None]:
    """(torque at the joint, N·m; share of the stall torque, %) from a status and, for a
    model that reports current rather than load, its Present_Current."""
    current = None
    if s.load_pct is None and "Present_Current" in joint.spec:
        reg = joint.spec.register("Present_Current")
        current = reg.to_physical(bus.read(joint.servo_id, "Present_Current"))
    got = model.reading_torque(index, s.voltage_v, s.load_pct, current)
    if got is None:
        return None, s.load_pct
    return got


def run_status(args) -> int:
    from ..controller.settings import survey
    from ..controller.torque import LoadModel
    from ..errors import CommunicationError

    arm, calibration = load_arm_and_calibration(args)
    bus = open_plain_bus(args, calibration.protocol, calibration.baud, calibration, arm)
    model = LoadModel(arm, calibration)
    rows = []
    try:
        # what every connect checks (the model, the offset, the settings): angles through a
        # calibration that does not fit the servo would be wrong, so they are not shown
        problems = survey(bus, calibration)
        index_of = {j.servo_id: k for k, j in enumerate(calibration.joints)}
        for first, second in calibration.secondaries:   # it drives its joint's shaft too
            index_of[second.servo_id] = index_of[first.servo_id]
        for joint in calibration.per_servo:      # a joint's second servo too, by its own id
            index = index_of[joint.servo_id]
            wrong = [f for f in problems.get(joint.servo_id, ()) if f.blocking]
            if wrong:
                rows.append({"id": joint.servo_id, "joint": joint.joint, "model": joint.model,
                             "error": "; ".join(f.message for f in wrong)})
                continue
            try:
                s = _status_of(bus, joint.servo_id)
                torque_nm, load_pct = _torque_of(bus, model, index, joint, s)
            except CommunicationError as error:
                rows.append({"id": joint.servo_id, "joint": joint.joint, "model": joint.model,
                             "error": error_text(error)})
                continue
            rows.append({
                "id": s.servo_id, "joint": joint.joint, "model": s.model,
                "position_ticks": s.position_ticks,
                "position_deg": round(joint.ticks_to_angle(s.position_ticks), 3),
                # a LeRobot gripper's value is a percent of its range, not degrees
                "unit": joint.unit,
                "temperature_c": s.temperature_c, "voltage_v": round(s.voltage_v, 2),
                "torque_nm": None if torque_nm is None else round(torque_nm, 3) + 0.0,
                "load_pct": None if load_pct is None else round(load_pct, 1) + 0.0,
                "torque": s.torque_on, "moving": s.moving, "faults": list(s.faults)})
    finally:
        bus.close()
    notes_found = [f.message for found in problems.values() for f in found if not f.blocking]
    failed = sum(1 for r in rows if "error" in r or r["faults"])
    if args.json:
        emit_json({"port": args.port, "servos": rows, "notes": notes_found})
        return 3 if failed else 0
    from .output import console

    t = table("id>", "joint", "model", "ticks>", "degrees>", "°C>", "volts>", "N·m>",
              "load %>", "torque", "errors")
    t.padding = (0, 1, 0, 0)  # one space between columns: with two, ten need 81 of 80
    notes, errors = [], []
    for r in rows:
        if "error" in r:
            # the full message is long: a mark in the table, and the error as every error
            # is, one line on standard error
            errors.append(f"servokin: error: servo {r['id']} ({r['joint']}): "
                          f"{shown(r['error'], 1000)}")
            t.add_row(str(r["id"]), r["joint"], r["model"], "", "", "", "", "", "", "",
                      "no answer")
            continue
        faults = ", ".join(r["faults"]) or "none"
        if len(faults) > len("no answer"):
            # "input voltage out of range" wrapped into four lines of an 80-column table
            notes.append(f"servo {r['id']} ({r['joint']}) reports: {faults}")
            faults = "see below"
        t.add_row(str(r["id"]), r["joint"], r["model"], str(r["position_ticks"]),
                  f"{r['position_deg']:.1f}" + ("%" if r["unit"] == "percent" else ""),
                  f"{r['temperature_c']:.0f}",
                  f"{r['voltage_v']:.1f}",
                  "" if r["torque_nm"] is None else f"{r['torque_nm']:.2f}",
                  "" if r["load_pct"] is None else f"{r['load_pct']:.1f}",
                  "on" if r["torque"] else "off", faults)
    out = console()
    out.print(t)
    for note in notes + notes_found:
        out.print(note, soft_wrap=True, markup=False)
    for line in errors:
        print(line, file=sys.stderr, flush=True)
    return 3 if failed else 0


# -- moving -------------------------------------------------------------------------------

@contextlib.contextmanager
def _controller(args):
    """The connected controller of a command that moves the arm. Interrupted (Ctrl-C,
    SIGTERM), the arm is left in its defined state first, and the command says which."""
    load = {}
    if getattr(args, "payload", None) is not None:
        load["payload_kg"] = args.payload
    if getattr(args, "no_compensation", False):
        load["compensation"] = False
    controller = open_controller(args, torque_off_on_exit=getattr(args, "torque_off", False),
                                 **({"speed_deg_s": args.speed} if getattr(args, "speed", None)
                                    else {}), **load)
    with controller:
        try:
            yield controller
        except KeyboardInterrupt:
            state = controller.close()
            print(f"stopped: the arm is left {left_words(state)}; {args.port} closed",
                  file=sys.stderr)
            raise


def _print_report(args, controller, report, state: str) -> None:
    if args.json:
        data = report.to_json()
        data["left"] = state
        data["simulated"] = is_simulated(args.port)
        emit_json(data)
        return
    names = controller.calibration.joint_names
    percent = controller.calibration.percent_joints
    lines = []
    if report.target is not None:
        if report.max_line_deviation is not None:
            # a line: its waypoints, each solved by that solver from the one before
            lines.append(f"target    {fmt_point(report.target)}  (straight line: "
                         f"{report.iterations} waypoints solved by {report.solver})")
        else:
            lines.append(f"target    {fmt_point(report.target)}  ({report.solver}, "
                         f"{report.iterations} iteration(s))")
    lines.append(f"commanded {fmt_angles(names, report.commanded_deg, percent=percent)}")
    lines.append("ticks     " + ", ".join(f"id {i}: {t}" for i, t in
                                         report.commanded_ticks.items()))
    lines.append(f"achieved  {fmt_angles(names, report.achieved_deg, percent=percent)}")
    tip = f"tip       {fmt_point(report.achieved_tip)}"
    if report.error is not None:
        tip += f"  error {report.error:.4f} {controller.arm.units}"
    if report.tip_name is not None:
        tip += f"  ({report.tip_name})"
    lines.append(tip)
    if report.max_line_deviation is not None:
        lines.append(f"line      at most {report.max_line_deviation:.4g} "
                     f"{controller.arm.units} off the straight line (present positions)")
    if report.approach is not None:
        line = f"tool axis {fmt_point(report.approach)}"
        if report.approach_error_deg is not None:
            line += f"  {report.approach_error_deg:.3g}° from the goal"
        lines.append(line)
    if report.orientation is not None:
        lines.append(f"orientation {fmt_point(report.orientation)} (w, x, y, z)  "
                     f"{report.orientation_error_deg:.3g}° from the goal")
    if report.clamped:
        lines.append("clamped   " + ", ".join(report.clamped) + " (outside the joint's range)")
    if report.compensation_clamped:
        lines.append("sag       " + ", ".join(report.compensation_clamped) + ": the goal that "
                     "would hold them at their target under the load is outside the "
                     "calibrated range, so they end short of it")
    if report.reached:
        verdict = "arrived"
    elif report.arrived:
        verdict = (f"the servos reached their goals, but the tip is NOT within tolerance "
                   f"({report.tolerance:.3g} {controller.arm.units}) of the target; done")
    else:
        verdict = "did NOT arrive before the timeout"
    why = f" ({report.why_not})" if report.why_not and not report.arrived else ""
    lines.append(f"{verdict} in {report.duration_s:.2f} s{why}; the arm is left "
                 f"{left_words(state)}{simulated_note(args.port)}")
    print("\n".join(lines))


def run_move(args) -> int:
    check_plot_options(args)
    if args.line and args.stream:
        raise UsageError("--line and --stream do not go together: a line sends its own "
                         "waypoints")
    if args.speed_units_s is not None and not args.line:
        raise UsageError("--speed-units-s sets the tip speed of --line; for a joint move use "
                         "--speed")
    target = (args.X, args.Y, args.Z)
    with _controller(args) as controller:
        with live_plot(args, controller, title=f"servokin move {fmt_point(target)}",
                       keep_open=True) as plot:
            def attempt(timeout_s):
                # from where the arm is now: after a replug, the rest is planned afresh
                if args.line:
                    from ..workflows.path import move_line, planned_points

                    def show(segments) -> None:
                        if plot is not None:
                            plot.show_path(planned_points(segments))

                    # MoveReport.iterations holds the number of waypoints of a line
                    return move_line(controller, target, tip=args.tip, solver=args.solver,
                                     speed_units_s=args.speed_units_s, timeout_s=timeout_s,
                                     on_plan=show, **pose_options(args))
                return controller.move_to(target, solver=args.solver, tip=args.tip,
                                          stream=args.stream, timeout_s=timeout_s,
                                          **pose_options(args))

            started, sent_before = controller.clock(), controller.goals_driven
            try:
                if args.stream or args.line:
                    report, replugs = ride_out(args, controller, attempt,
                                               timeout_s=args.timeout)
                    if replugs:
                        # the whole move: every attempt's goals, and the waits between
                        report = replace(report, duration_s=controller.clock() - started,
                                         goals_sent=controller.goals_driven - sent_before)
                else:
                    report = attempt(args.timeout)
            except UnreachableError as error:
                if not args.json:
                    raise
                emit_json(_refusal_json(args, controller, target, error))
                return error.exit_code
            except AdapterTimeout as gone:
                state = controller.close()
                return _timed_out_waiting(args, target, gone, state)
        state = controller.close()
    _print_report(args, controller, report, state)
    return 0 if report.reached else EXIT_NOT_REACHED


def _refusal_json(args, controller, target, error: UnreachableError) -> dict:
    """``move --json`` when the move is refused before anything moves. ``achieved``,
    ``error`` and (with a pose goal) ``approach`` and ``approach_error_deg`` are where the
    arm is, as after a move; ``nearest``, ``nearest_distance``, ``nearest_approach`` and
    ``nearest_approach_error_deg`` are the nearest pose the arm can take."""
    present = controller.present_deg()
    achieved = controller.tip_at(present, args.tip)
    out = {"target": list(target), "angles_deg": None, "ticks": None,
           "achieved": list(achieved), "error": math.dist(achieved, target),
           "converged": False, "nearest": list(error.nearest or ()) or None,
           "nearest_distance": error.distance, "message": error_text(error)}
    goal = pose_options(args)
    if "orientation" in goal:
        quaternion, off = controller.orientation_at(present, args.tip, goal["orientation"])
        out["orientation"], out["orientation_error_deg"] = list(quaternion), off
    elif goal:
        axis, off = controller.approach_at(present, args.tip, target, goal)
        out["approach"] = list(axis)
        if off is not None:
            out["approach_error_deg"] = off
    if error.nearest_approach is not None:
        out["nearest_approach"] = list(error.nearest_approach)
        out["nearest_approach_error_deg"] = error.approach_error_deg
    if error.nearest_orientation is not None:
        out["nearest_orientation"] = list(error.nearest_orientation)
        out["nearest_orientation_error_deg"] = error.orientation_error_deg
    return out


def _timed_out_waiting(args, target, gone, state: str) -> int:
    """--timeout ran out while the adapter was away: a move that did not arrive (exit 1)."""
    message = (f"did NOT arrive before the timeout: the adapter was gone "
               f"({' '.join(gone.error.message.split())}) and did not come back within "
               f"--timeout {args.timeout:g} s (waited {gone.waited_s:.1f} s)")
    if args.json:
        emit_json({"target": list(target), "reached": False, "arrived": False,
                   "timed_out": True, "adapter": "gone", "message": message, "left": state})
    else:
        print(f"{message}; the arm is left {left_words(state)}")
    return EXIT_NOT_REACHED


def run_joints(args) -> int:
    check_plot_options(args)
    with _controller(args) as controller:
        with live_plot(args, controller, title="servokin joints " + " ".join(
                f"{a:g}" for a in args.angles), keep_open=True):
            report = controller.move_joints(args.angles, timeout_s=args.timeout)
        state = controller.close()
    _print_report(args, controller, report, state)
    return 0 if report.reached else EXIT_NOT_REACHED


def run_torque(args) -> int:
    # Turning torque off is always allowed: a servo that reports a hardware fault is the
    # first one a user wants limp; and while another servokin holds the port, it is the
    # emergency stop (servokin stop).
    from ..errors import PortBusyError

    try:
        controller = open_controller(args, torque_off_on_exit=args.state == "off",
                                     require_healthy=args.state == "on")
    except PortBusyError:
        if args.state != "off":
            raise
        from .estop import run_stop

        return run_stop(args)
    with controller:
        if args.state == "on":
            pose = controller.enable()
        else:
            controller.disable()
            pose = controller.present_deg()
        state = controller.close()
    if args.json:
        emit_json({"torque": args.state, "angles_deg": list(pose), "left": state,
                   "port": args.port})
    else:
        calibration = controller.calibration
        print(f"torque {args.state} on {len(calibration.servo_ids)} servo(s); pose "
              + fmt_angles(calibration.joint_names, pose, percent=calibration.percent_joints)
              + ("; on mock:// nothing is kept after this run" if is_mock(args.port) else ""))
    return 0
