"""``servokin path FILE``: the tip follows waypoints as straight segments."""

from __future__ import annotations

from ..errors import EXIT_NOT_REACHED
from . import add_command
from .argtypes import positive_type
from .argtypes import timeout as _timeout
from .liveplot import add_plot_options, check_plot_options, live_plot
from .output import emit_json, fmt_point, is_simulated, left_words, simulated_note
from .replug import AdapterTimeout, ride_out
from .servos import _controller, _timed_out_waiting, add_load_options

EXAMPLE = """\
servokin --arm so101-arm.toml path so101-square.csv
servokin --arm so101-arm.toml path so101-circle.csv --speed-units-s 0.05 --loop --plot
servokin path thesis-rectangle.csv --json --timeout 30"""


def register(subparsers, common) -> None:
    p = add_command(
        subparsers, common, "path", help="follow a path of waypoints with the tip",
        description="Move the tip through the waypoints of FILE as straight segments, from "
                    "where it is to the first waypoint and on. FILE is CSV (x,y,z per line, "
                    "optionally a pitch as a 4th column or an approach direction as 4th-6th; "
                    "or a header naming the columns x,y,z,pitch,roll,ax,ay,az) or JSON lines "
                    "({\"x\": .., \"y\": .., \"z\": .., \"pitch\": ..}), in the arm's units. "
                    "The whole path is planned before anything moves, and refused (exit 1) "
                    "where it leaves the workspace or a joint would jump. Ctrl-C stops the "
                    "arm where it is. An adapter pulled out is waited for, and the rest of "
                    "the path is planned again from where the tip is once it is back. "
                    "Shipped examples: so101-square.csv, so101-circle.csv, "
                    "thesis-rectangle.csv.",
        example=EXAMPLE)
    p.add_argument("file", metavar="FILE", help="the path: CSV or JSON lines")
    p.add_argument("--speed-units-s", type=positive_type(
        "the tip speed must be a positive number of units per second"), metavar="V",
        default=None, help="the tip's speed in the arm's units per second (default: a tenth "
                           "of the arm's reach per second)")
    p.add_argument("--loop", action="store_true",
                   help="go round again and again (back to the first waypoint) until Ctrl-C")
    p.add_argument("--tip", default=None, help="end effector to move (default: the arm "
                                               "file's tip)")
    p.add_argument("--solver", default="auto",
                   help="IK method for the waypoints (default auto)")
    p.add_argument("--timeout", type=_timeout, metavar="S", default=None,
                   help=f"seconds each pass through the path may take, driving it and waiting "
                        f"for an adapter pulled out, {_timeout.range_text}; a pass cut short "
                        "by it did not arrive (exit 1; --loop stops after a pass that did not "
                        "reach its end). Default: no bound (Ctrl-C stops)")
    p.add_argument("--torque-off", action="store_true",
                   help="turn torque off when done (the arm goes limp); default: hold")
    add_load_options(p)
    add_plot_options(p)
    p.set_defaults(run=run_path)


def run_path(args) -> int:
    from ..resources import resolve
    from ..workflows.path import (DeviationMeter, check_speed, follow_path, planned_points,
                                  read_path)

    check_plot_options(args)
    waypoints = read_path(resolve(args.file, what="path file"))
    with _controller(args) as controller:
        arm = controller.arm
        speed = check_speed(args.speed_units_s, arm, args.tip)
        meter = DeviationMeter(arm, args.tip)      # over every loop and every attempt
        controller.observers.append(meter)
        units = arm.units
        loop = 0
        with live_plot(args, controller, title=f"servokin path {args.file}",
                       keep_open=True) as plot:
            while True:
                loop += 1
                began = controller.clock()
                todo = list(waypoints)      # the waypoints of this loop not reached yet
                driven = []                 # the segments driven to their end

                def progress(index, segment):
                    todo.pop(0)
                    driven.append(segment)
                    if not args.json:
                        print(f"segment {len(driven)}/{len(waypoints)} to "
                              f"{fmt_point(segment.end)} ({len(segment.points)} waypoints)",
                              flush=True)

                def show(segments) -> None:
                    if plot is not None:
                        plot.show_path(planned_points(segments))

                def attempt(left_s):
                    # from where the tip is: after a replug, the rest of the path is planned
                    # again from there (the first segment back to the waypoint it was
                    # heading for), never resumed where it would have been
                    return follow_path(controller, todo, speed_units_s=speed, tip=args.tip,
                                       solver=args.solver, timeout_s=left_s, meter=meter,
                                       on_plan=show, on_segment=progress)

                try:
                    report, _ = ride_out(args, controller, attempt, timeout_s=args.timeout)
                except AdapterTimeout as gone:
                    controller.observers.remove(meter)
                    return _timed_out_waiting(args, todo[0].point if todo else waypoints[-1].point,
                                              gone, controller.close())
                if args.json:
                    emit_json({"loop": loop, "segments": len(waypoints),
                               "waypoints": sum(len(s.points) for s in driven),
                               "achieved": list(report.achieved_tip), "error": report.error,
                               "reached": report.reached, "arrived": report.arrived,
                               "max_path_deviation": meter.worst,
                               "simulated": is_simulated(args.port),
                               # the whole round (the report is its last segment's)
                               "duration_s": round(controller.clock() - began, 4)})
                else:
                    if not report.arrived:
                        by = ("" if args.timeout is None
                              else f" before the timeout ({args.timeout:g} s)")
                        print(f"did NOT arrive{by}: {len(todo)} of {len(waypoints)} "
                              "segment(s) not driven to their end", flush=True)
                    print(f"loop {loop}: tip at {fmt_point(report.achieved_tip)}, at most "
                          f"{meter.worst:.4g} {units} off the path (present positions)",
                          flush=True)
                if not args.loop or not report.reached:
                    break
        controller.observers.remove(meter)
        state = controller.close()
    if not args.json:
        print(f"the arm is left {left_words(state)}{simulated_note(args.port)}")
    return 0 if report.reached else EXIT_NOT_REACHED
