"""``servokin jog``: move the arm's hand with the keyboard, in a full-screen terminal UI.

The screen is :mod:`servokin.tui.jog` (Textual, imported only when the command runs); the
logic is :class:`servokin.tui.session.JogSession`.
"""

from __future__ import annotations

import sys

from ..errors import EXIT_HARDWARE, ServokinError, UsageError
from . import add_command
from .argtypes import Range, within
from .argtypes import speed as _speed
from .hints import error_text
from .output import (emit_json, fmt_angles, fmt_point, is_simulated, left_words, shown,
                     simulated_note)
from .session import open_controller

DESCRIPTION = """\
A full-screen terminal UI that moves the hand with the keyboard, with the study's keys:

  arrows              move the target up, down, left, right (one step)
  Page Up / Page Down move the target forward / back (the study's next / previous)
  2                   switch the solver between CCD and the Jacobian method
  e                   one step of the solver from the current pose, and move there
  1                   show / hide the forward-kinematics pose (positions, side and top view)
  + - (or ] [)        bigger / smaller step (1-2-5 ladder)
  t                   tracking on/off: off, target keys only move the target and e steps
  w a s d, z u        turn and zoom the live plot's view (with --plot)
  Esc or q            quit (Ctrl-C too)

Each target key solves (with the selected solver, from the current pose) and moves the
servos at --speed; a new key press takes over from a move in progress. A target out of reach
is shown with the nearest reachable point, and the arm does not move. Directions are the
arm's own (the arm file's 'axes', or --axes): for the thesis arm up is +y, left is +x (the
arm's left), forward +z.
The jog turns torque on where the arm is when it starts (nothing jumps) and holds it. On every
way out (q, Esc, Ctrl-C, kill, a closed terminal) the arm is left holding where it is (or limp
with --torque-off) and the port closed; the exit code is 0 for q and Esc, 130 for Ctrl-C."""


_step = within(Range(0.0, 1e5, "arm units"))


def register(subparsers, common) -> None:
    p = add_command(
        subparsers, common, "jog", help="move the hand with the keyboard (full-screen UI)",
        description=DESCRIPTION,
        example="servokin jog\nservokin jog --port /dev/ttyUSB0 --calibration my-arm.toml "
                "--speed 20 --plot")
    p.add_argument("--solver", choices=("ccd", "jacobian"), default="ccd",
                   help="solver at start (2 switches; default ccd)")
    p.add_argument("--step", type=_step, default=None, metavar="S",
                   help=f"target step in the arm's units, {_step.range_text} (default about "
                        "1/30 of its reach: 0.1 for the thesis arm)")
    p.add_argument("--axes", default=None, metavar="UP,LEFT,FORWARD",
                   help="the arm-frame axes the keys move along: up, left, forward "
                        "(default: the arm file's 'axes', e.g. +z,+y,+x for so100-arm.toml; "
                        "+y,+x,+z when the file has none)")
    p.add_argument("--speed", type=_speed, metavar="DEG_S", default=None,
                   help=f"top joint speed, {_speed.range_text} "
                        "(default 30)")
    p.add_argument("--tip", default=None, metavar="NAME",
                   help="end effector the keys move, or any link of a URDF arm (default: the "
                        "arm file's)")
    p.add_argument("--torque-off", action="store_true",
                   help="turn torque off on exit (the arm goes limp); default: hold")
    p.add_argument("--plot", action="store_true",
                   help="open the live plot beside the jog (w a s d, z u turn and zoom it)")
    p.set_defaults(run=run_jog)


def _check_plot() -> None:
    """--plot fails before the port opens: the plot packages and a display are needed."""
    from ..plot import display_problem, require_plot  # imports no Qt

    require_plot()
    problem = display_problem()
    if problem:
        raise UsageError(f"--plot: {problem}",
                         hint="run the jog where a window can open, or without --plot") from None


def _start_plot(controller):
    from ..plot import LivePlot

    try:
        return LivePlot.start(arm_file=controller.arm,
                              joint_names=list(controller.calibration.joint_names),
                              title="servokin jog", save_path=None, show=True)
    except ServokinError:
        raise
    except Exception as error:
        raise UsageError(f"--plot: the live plot did not start ({type(error).__name__}: "
                         f"{error})", hint="jog without --plot") from None


def run_jog(args) -> int:
    from ..tui.session import Axes, JogSession

    axes = Axes.parse(args.axes) if args.axes is not None else None   # None: the arm file's
    # Textual draws on standard error; the summary goes to standard output, which with
    # --json is data and may go to a file or a pipe (`jog --json > run.json`).
    stderr_tty = getattr(sys.__stderr__, "isatty", lambda: False)()
    if not (sys.stdin.isatty() and stderr_tty and (args.json or sys.stdout.isatty())):
        raise UsageError("jog is a full-screen program and needs a terminal; standard input "
                         "or output is not one", hint="run it in a terminal window, without "
                                                       "pipes or redirection (with --json, "
                                                       "standard output may go to a file)")
    try:
        from ..tui.jog import JogApp
    except ImportError as error:
        raise UsageError(f"jog needs the Textual package ({error})",
                         hint="pip install 'textual>=8'") from None

    if args.plot:
        _check_plot()
    options = {"torque_off_on_exit": args.torque_off}
    if args.speed is not None:
        options["speed_deg_s"] = args.speed
    controller = open_controller(args, **options)
    plot = None
    try:
        if args.plot:
            plot = _start_plot(controller)
        session = JogSession(controller, step=args.step, solver=args.solver, axes=axes,
                             plot=plot, tip=args.tip, describe_error=error_text)
    except BaseException:
        try:
            if plot is not None:
                plot.close()
        finally:
            controller.close()
        raise
    app = None
    with session:
        app = JogApp(session)
        app.run()
    state = session.close()          # closed as the block ended: how it left the arm
    if app.failure is not None:
        failure = app.failure
        raise ServokinError(f"the jog stopped on an unexpected error ({type(failure).__name__}: "
                            f"{failure}); the arm is left {left_words(state)} and {args.port} "
                            "is closed",
                            hint="please report this with the command you ran")
    code = app.return_code or 0
    _print_summary(args, session, state)
    bus = session.snapshot().bus
    if not bus.connected:
        # like every other command that loses its port: exit 3, after what is known
        print(f"servokin: error: the jog lost {args.port} ({shown(bus.last_error or '', 300)}); "
              f"the arm is left {left_words(state)}", file=sys.stderr)
        return EXIT_HARDWARE
    return code


def _print_summary(args, session, state: str) -> None:
    snap = session.snapshot()
    if args.json:
        emit_json({"target": list(snap.target), "tip": list(snap.tip),
                   "angles_deg": list(snap.bus.present_deg),
                   "ticks": {str(i): t for i, t in snap.bus.present_ticks.items()},
                   "solver": snap.solver, "step": snap.step, "moves": snap.bus.moves,
                   "superseded": snap.bus.superseded,
                   "bus_errors": snap.bus.errors, "left": state, "port": args.port,
                   "simulated": is_simulated(args.port)})
        return
    names = session.controller.calibration.joint_names
    print(f"jog ended: hand at {fmt_point(snap.tip)}, "
          f"{fmt_angles(names, snap.bus.present_deg)}; {_moves_words(snap.bus)}; the arm is "
          f"left {left_words(state)}; {args.port} closed{simulated_note(args.port)}")


def _moves_words(bus) -> str:
    words = f"{bus.moves} move{'s' if bus.moves != 1 else ''} finished"
    if bus.superseded:
        words += f", {bus.superseded} taken over by a newer key"
    return words
