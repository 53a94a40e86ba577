"""``servokin demo``: the study's ball floats along a loop and the arm reaches for it, each
target solved with CCD and with the Jacobian method in turn, moving the (simulated) servos.
With ``--arm human.toml`` it is the walking figure's own demo (kinematics only, no servos)."""

from __future__ import annotations

import time

from ..workflows.demo import DEFAULT_TARGETS
from ..errors import EXIT_NOT_REACHED, ConfigError, UsageError
from ..portspec import port_spec
from . import add_command
from .argtypes import gain as _gain
from .argtypes import max_iter as _max_iter
from .argtypes import speed as _speed
from .argtypes import tolerance as _tol
from .argtypes import positive_int as _count
from .liveplot import add_plot_options, check_plot_options, live_plot
from .output import (emit_json, fmt_point, is_simulated, left_words, shown, simulated_note,
                     table)
from .session import open_controller

# A real arm moves gently by default; the simulated one (mock://, sim://) faster, so that the
# README's first command shows the whole loop in about three seconds.
DEMO_SPEED_DEG_S = 30.0
SIM_DEMO_SPEED_DEG_S = 90.0
#: On mock:// without a window to watch, the moves run this many times faster than real
#: time (the in-memory servos follow the controller's clock): the SO-101's wrist swings
#: between the two solvers' answers took 48 s in real time.
MOCK_TIME_LAPSE = 10.0




def register(subparsers, common) -> None:
    p = add_command(
        subparsers, common, "demo", help="the arm reaches for a floating ball (start here)",
        description="The study's ball floats along a closed loop in front of the arm; each "
                    "target is solved with CCD and with the Jacobian method in turn (both from "
                    "where the arm was), and the servos move to each answer. One row per solve "
                    "(solver, iterations, error, time, achieved tip), then a comparison per "
                    "solver. Runs on the simulated arm unless --port names a real one. Exit "
                    "code 1 when a solver failed to converge or the arm did not arrive.",
        example="servokin demo\nservokin demo --targets 12 --solvers ccd,jacobian,dls --json\n"
                "servokin demo --save-plot demo.png")
    p.add_argument("--targets", type=_count, default=DEFAULT_TARGETS, metavar="N",
                   help=f"targets per lap around the loop, at least 3 (default "
                        f"{DEFAULT_TARGETS}; at most 100000 targets in all laps)")
    p.add_argument("--laps", type=_count, default=1, metavar="N",
                   help="times round the loop (default 1)")
    p.add_argument("--speed", type=_speed, default=None, metavar="DEG_S",
                   help=f"top joint speed, {_speed.range_text} "
                        f"(default {DEMO_SPEED_DEG_S:g} "
                        f"on a real arm, {SIM_DEMO_SPEED_DEG_S:g} on mock:// and sim://)")
    p.add_argument("--solvers", default="ccd,jacobian", metavar="LIST",
                   help="comma-separated solvers to compare, in turn (default ccd,jacobian; "
                        "also auto, analytic, pinv, transpose, dls)")
    p.add_argument("--tol", type=_tol, default=None, metavar="T",
                   help=f"tip-to-target distance that counts as reached, {_tol.range_text} "
                        "(default: the arm's)")
    p.add_argument("--gain", type=_gain, default=None, metavar="G",
                   help=f"step gain for every solver, {_gain.range_text} (the study's "
                        "convergence coefficient for jacobian; default: each solver's own)")
    p.add_argument("--max-iter", type=_max_iter, default=None, metavar="N",
                   help=f"iteration budget per solve, {_max_iter.range_text} (default: each "
                        "solver's own)")
    p.add_argument("--tip", default=None, help="end effector, or any link of a URDF arm "
                                               "(default: the arm file's tip, else its first)")
    p.add_argument("--torque-off", action="store_true",
                   help="turn torque off when done (the arm goes limp); default: hold")
    add_plot_options(p)
    p.set_defaults(run=run_demo)


def _solvers(text: str) -> list[str]:
    from ..kinematics import SOLVERS

    names = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in names if s not in SOLVERS]
    if not names or bad:
        raise UsageError(f"--solvers: {', '.join(bad) or repr(text)} is not a solver",
                         hint="choose from " + ", ".join(SOLVERS))
    if len(set(names)) != len(names):
        raise UsageError(f"--solvers: {text!r} names a solver twice")
    return names


def _row_cells(row, units_digits: int = 3) -> list[str]:
    status = "" if row.converged else "not converged, arm stays"
    if row.converged and not row.reached:
        status = "did not arrive"
    if row.clamped:
        status = (status + "; " if status else "") + "clamped " + ", ".join(row.clamped)
    return [str(row.index), row.solver, str(row.iterations), f"{row.error:.4f}",
            f"{row.solve_s * 1e3:.2f}", fmt_point(row.achieved, units_digits),
            f"{row.achieved_error:.4f}", status]


ROW_COLUMNS = ("#>", "solver", "iter>", "error>", "ms>", "achieved tip>", "tip error>", "")
_WIDTHS = (4, 8, 5, 7, 7, 23, 9)


def _line(cells) -> str:
    """Fixed-width columns, so rows printed one by one line up under the header."""
    parts = []
    for name, cell, width in zip(ROW_COLUMNS, cells, _WIDTHS):
        parts.append(f"{cell:>{width}}" if name.endswith(">") else f"{cell:<{width}}")
    line = "  ".join(parts)
    if len(cells) > len(_WIDTHS) and cells[-1]:
        line += "  " + cells[-1]
    return line.rstrip()


def _time_lapse(args):
    """A :class:`~servokin.workflows.demo.TimeLapse` for mock:// when no window shows the
    moves live (--plot), else None (real time: a real arm, sim://, a window)."""
    from ..workflows.demo import TimeLapse

    if not port_spec(args.port).in_memory or getattr(args, "plot", False):
        return None
    return TimeLapse(MOCK_TIME_LAPSE)


def _print_header(arm, port: str, n: int, solvers, speed: float, path, lapse=None) -> None:
    xs = [p[0] for p in path]
    ys = [p[1] for p in path]
    zs = [p[2] for p in path]
    where = "the simulated arm (mock://)" if port_spec(port).in_memory else port
    print(f"servokin demo: {arm.name} on {where}; {n} targets along a closed loop "
          f"x {min(xs):.2f}..{max(xs):.2f}, y {min(ys):.2f}..{max(ys):.2f}, "
          f"z {min(zs):.2f}..{max(zs):.2f} {arm.units}; solvers {', '.join(solvers)} in turn, "
          f"each from where the arm was; joints at up to {speed:g}°/s"
          + ("" if lapse is None else f", shown {lapse.factor:g} times faster than real time"),
          flush=True)
    print("error: the solver's residual; tip error: the servos' tip (after rounding to ticks) "
          "to the target; ms: solve time", flush=True)


def _print_summary(summary: dict, units: str, duration_s: float, state: str,
                   port: str) -> None:
    t = table("solver", "converged>", "median iter>", "mean iter>", "median ms>",
              "worst error>", "worst tip err>")
    for solver, s in summary.items():
        if not s["runs"]:
            continue
        t.add_row(solver, f"{s['converged']}/{s['runs']}", f"{s['median_iterations']:g}",
                  f"{s['mean_iterations']:.1f}", f"{s['median_time_ms']:.3f}",
                  f"{s['worst_error']:.4f}", f"{s['worst_achieved_error']:.4f}")
    from .output import console

    out = console()
    out.width = max(out.width, 90)   # a pipe counts as 80 columns: keep each header on one line
    out.print()
    out.print(f"comparison (errors in {units})")
    out.print(t)
    ranked = [(s["median_iterations"], name) for name, s in summary.items() if s["runs"]]
    if len(ranked) > 1:
        ranked.sort()
        (best_it, best), (next_it, second) = ranked[0], ranked[1]
        if best_it < next_it:
            out.print(f"{best} needed the fewest iterations (median {best_it:g} vs "
                      f"{next_it:g} for {second}).")
    out.print(f"done in {duration_s:.1f} s; the arm is left {left_words(state)}"
              f"{simulated_note(port)}", markup=False)


MAX_DEMO_TARGETS = 100_000  # about an hour of moves on the simulated arm


def run_demo(args) -> int:
    from ..workflows.demo import ball_path, run_demo as drive, summarise

    figure = figure_arm(args)       # human.toml: the walking figure's own demo, no servos
    if figure is not None:
        return run_figure_demo(args, figure)
    solvers = _solvers(args.solvers)
    if args.targets < 3:
        raise UsageError(f"--targets: the loop needs at least 3 targets, not {args.targets}")
    if args.targets * args.laps > MAX_DEMO_TARGETS:
        # the path is computed up front: --targets 1000000000 sat silent, filling memory
        raise UsageError(f"--targets x --laps: at most {MAX_DEMO_TARGETS} targets in all "
                         f"(each one moves the arm), not {args.targets * args.laps}",
                         hint="the default 24 targets make one smooth lap")
    check_plot_options(args)
    speed = args.speed
    if speed is None:
        speed = SIM_DEMO_SPEED_DEG_S if port_spec(args.port).simulated else DEMO_SPEED_DEG_S
    rows = []
    started = time.monotonic()
    lapse = _time_lapse(args)
    timing = {} if lapse is None else {"clock": lapse, "sleep": lapse.sleep,
                                       "bus_options": {"clock": lapse}}
    with open_controller(args, speed_deg_s=speed, torque_off_on_exit=args.torque_off,
                         **timing) as controller:
        arm = controller.arm
        if args.tip is not None and args.tip not in arm.tips:
            raise UsageError(f"--tip: arm {arm.name!r} has no end effector {args.tip!r}",
                             hint="its end effectors: " + ", ".join(arm.tips))
        path = ball_path(arm, args.targets, tip=args.tip, laps=args.laps,
                         calibration=controller.calibration)
        count = len(path)
        if not args.json:
            _print_header(arm, args.port, count, solvers, speed, path, lapse)
            print(_line([c.rstrip(">") for c in ROW_COLUMNS]), flush=True)

        def on_row(row) -> None:
            rows.append(row)
            if args.json:
                emit_json(row.to_json())
            else:
                print(_line(_row_cells(row)), flush=True)

        title = f"servokin demo: {arm.name}, {' vs '.join(solvers)}"
        interrupted = False
        with live_plot(args, controller, title=title, keep_open=True):
            try:
                drive(controller, path, solvers=solvers, tip=args.tip, on_row=on_row,
                      tol=args.tol, max_iter=args.max_iter, gain=args.gain)
            except KeyboardInterrupt:
                interrupted = True
        state = controller.close()
    duration = time.monotonic() - started
    summary = summarise(rows, solvers)
    if args.json:
        emit_json({"type": "summary", "arm": arm.name, "port": args.port,
                   "targets": count, "rows": len(rows), "solvers": summary,
                   "duration_s": round(duration, 3), "left": state,
                   "interrupted": interrupted, "simulated": is_simulated(args.port),
                   "time_lapse": None if lapse is None else lapse.factor})
    else:
        if interrupted:
            print(f"interrupted after {len(rows)} of {count * len(solvers)} solves")
        _print_summary(summary, arm.units, duration, state, args.port)
    if interrupted:
        raise KeyboardInterrupt
    failed = any(not r.converged or not r.reached for r in rows)
    return EXIT_NOT_REACHED if failed else 0


# -- servokin demo --arm human.toml ---------------------------------------------------------------

def figure_arm(args):
    """The arm of ``--arm`` when it is a whole figure (the demo then runs the figure's own
    demo), else None. Only --arm given explicitly counts: the default arm is no figure."""
    from ..kinematics import load_arm
    from ..resources import DEFAULT_ARM, resolve
    from ..workflows.walk import is_figure

    if args.arm == DEFAULT_ARM or args.calibration:
        return None
    arm = load_arm(resolve(args.arm, what="arm file"))
    return arm if is_figure(arm) else None


def _targets_words(numbers: list[int]) -> str:
    """1, 2, 3, 5, 7, 8 -> "1-3, 5, 7-8"."""
    runs: list[list[int]] = []          # [first, last] of each run of consecutive numbers
    for n in numbers:
        if runs and n == runs[-1][1] + 1:
            runs[-1][1] = n
        else:
            runs.append([n, n])
    return ", ".join(str(a) if a == b else f"{a}-{b}" for a, b in runs)


def run_figure_demo(args, arm) -> int:
    """``servokin demo --arm human.toml``: the walking figure, the ball crossing from one
    arm's workspace into the other's; which arm took each target, each solver's answer."""
    from ..workflows.demo import summarise
    from ..workflows.walk import (DEMO_HOLD_FRAMES, METHODS, Walk, crossing_path,
                                  figure_demo, load_skeletons)

    if not port_spec(args.port).in_memory:
        raise UsageError(f"{arm.name} is the study's figure: it has no servos, so it runs on no "
                         f"port ({args.port})", hint="servokin demo --arm human.toml (without "
                                                     "--port)")
    for flag, value in (("--speed", args.speed), ("--tip", args.tip),
                        ("--torque-off", args.torque_off or None)):
        if value is not None:
            raise UsageError(f"{flag} does not apply to the figure's demo (no servos; each "
                             "target goes to the hand that reaches it)")
    if args.targets < 3:
        raise UsageError(f"--targets: the loop needs at least 3 targets, not {args.targets}")
    if args.targets * args.laps > 10_000:
        raise UsageError(f"--targets x --laps: at most 10000 targets for the figure, not "
                         f"{args.targets * args.laps}")
    check_plot_options(args)
    solvers = _solvers(args.solvers)
    method = next((s for s in solvers if s in METHODS), "ccd")
    arm_path, walk_path = _figure_files_for(arm, args)
    skeletons, names = load_skeletons(arm, walk_path)
    path = crossing_path(args.targets) * args.laps
    walk = Walk(arm, skeletons, skeleton_names=names, ball_path=path, method=method,
                hold_frames=DEMO_HOLD_FRAMES)
    if not args.json:
        print(f"servokin demo: {arm.name}, the study's figure walking its rectangle (kinematics "
              f"only: no servos); the ball crosses in front of the chest, {len(path)} targets; "
              f"the hand whose workspace holds a target takes it. Each target is solved by "
              f"{', '.join(solvers)} from the pose the figure has when the ball arrives; "
              f"then the hand reaches for it step by step ({method}) while the figure walks "
              f"{DEMO_HOLD_FRAMES} frames.", flush=True)
        print(f"{'#':>4s}  {'arm':10s}  {'solver':8s}  {'iter':>4s}  {'error':>6s}  "
              f"{'ms':>6s}  hand after hold", flush=True)
    rows = []

    def on_row(row) -> None:
        rows.append(row)
        if args.json:
            emit_json(row.to_json())
            return
        status = "" if row.converged else "  not converged"
        if row.hand is None:
            status = "  out of reach of both hands"
        print(f"{row.index:4d}  {row.hand or '-':10s}  {row.solver:8s}  {row.iterations:4d}  "
              f"{row.error:.4f}  {row.solve_s * 1e3:6.2f}  {row.held_error:.4f}{status}",
              flush=True)

    started = time.monotonic()
    interrupted = False
    try:
        figure_demo(walk, solvers, on_row=on_row, tol=args.tol, max_iter=args.max_iter,
                    gain=args.gain)
    except KeyboardInterrupt:
        interrupted = True
    taken: dict = {}
    for row in rows:
        if row.solver == solvers[0]:
            taken.setdefault(row.hand, []).append(row.index)
    saved = None
    if (args.plot or args.save_plot) and not interrupted:
        from ..plot import run_walk

        result = run_walk(arm_path, walk_path, method=method, ball_path=path,
                          hold_frames=DEMO_HOLD_FRAMES, frames=walk.frame,
                          save_path=args.save_plot, show=False,
                          title=f"servokin demo: {arm.name}, {' vs '.join(solvers)}")
        if result["summary"]["frames"] != walk.frame:
            raise UsageError("the drawn walk did not match the demo's")     # never expected
        saved = args.save_plot
    duration = time.monotonic() - started
    summary = summarise(rows, solvers)
    tol = arm.tolerance if args.tol is None else args.tol
    failed = any(not r.converged or r.hand is None or r.held_error > tol for r in rows)
    if args.json:
        emit_json({"type": "summary", "arm": arm.name, "targets": len(path), "rows": len(rows),
                   "solvers": summary, "taken": {str(h): v for h, v in taken.items()},
                   "frames": walk.frame, "duration_s": round(duration, 3),
                   "saved_plot": saved, "interrupted": interrupted})
    else:
        print()
        for hand, numbers in taken.items():
            print(f"{hand or 'neither hand'} took target{'s' if len(numbers) > 1 else ''} "
                  f"{_targets_words(numbers)}")
        t = table("solver", "converged>", "median iter>", "median ms>", "worst error>",
                  "worst held>")
        for solver, s in summary.items():
            if s["runs"]:
                t.add_row(solver, f"{s['converged']}/{s['runs']}", f"{s['median_iterations']:g}",
                          f"{s['median_time_ms']:.3f}", f"{s['worst_error']:.4f}",
                          f"{s['worst_achieved_error']:.4f}")
        from .output import console

        out = console()
        out.width = max(out.width, 90)
        out.print(t)
        if saved:
            print(f"saved   {shown(saved)}")
        print(f"done in {duration:.1f} s; {walk.frame} frames walked, "
              f"{walk.distance:.2f} {arm.units} along the path")
    if interrupted:
        raise KeyboardInterrupt
    return EXIT_NOT_REACHED if failed else 0


def _figure_files_for(arm, args):
    from ..resources import resolve

    arm_path = resolve(args.arm, what="arm file")
    beside = arm_path.with_name(f"{arm_path.stem}-walk.keyframes.toml")
    if not beside.is_file():
        raise ConfigError("no walk keyframe file beside the arm", path=beside)
    return arm_path, beside
