"""``servokin plot``: a live plot of the arm on a port, read-only.

It connects (ping, model and health checks: reads only), then reads every servo's present
and goal position at ``--rate`` and feeds them to the live plot (:mod:`servokin.plot`). It
writes nothing to any servo: on every exit, Ctrl-C included, the port is just closed and the
arm is left exactly as it was, torque untouched (not ``ArmController.close``, which would
hold the arm by writing its goals).

A goal is drawn only for a servo whose torque is on (with torque off the servo ignores its
goal register); torque is read again every ``TORQUE_CHECK_S``.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from typing import Callable

from ..errors import CommunicationError, EXIT_INTERRUPTED
from ..controller.signals import Interrupted
from . import add_command
from .argtypes import Range, within
from .argtypes import duration as _duration
from .output import emit_json, fmt_angles, progress, shown

DEFAULT_RATE_HZ = 50.0
MAX_RATE_HZ = 1000.0
DEFAULT_WINDOW_S = 10.0
TORQUE_CHECK_S = 1.0
GIVE_UP_S = 2.0          # this long without one good reading: the bus is gone, say so


_rate = within(Range(0.1, MAX_RATE_HZ, "Hz", closed_low=True), "the rate")
_window = within(Range(0.0, 3600.0, "seconds"), "the window")


def register(subparsers, common) -> None:
    p = add_command(
        subparsers, common, "plot", help="live plot of the arm's joints, tip and pose",
        description="Read every servo's present and goal position at --rate and show them in "
                    "the live plot: each joint's goal (dashed) and present angle, the tip's "
                    "x, y, z, and the arm as a stick figure (side, top and a turnable view; "
                    "keys w a s d turn it, z u zoom). Reads only: nothing is written to the "
                    "servos, and on every exit (Ctrl-C, --duration, closing the window) the "
                    "arm is left as it was, torque untouched. Without a display it needs "
                    "--save-plot and draws no window. On mock:// (the default) it shows the "
                    "simulated arm at rest.",
        example="servokin plot --port /dev/ttyUSB0\n"
                "servokin plot --duration 10 --rate 100 --save-plot arm.png")
    p.add_argument("--duration", type=_duration, metavar="S", default=None,
                   help=f"stop after S seconds, {_duration.range_text} (default: at Ctrl-C or "
                        "when the window closes)")
    p.add_argument("--rate", type=_rate, metavar="HZ", default=DEFAULT_RATE_HZ,
                   help=f"readings per second, {_rate.range_text} (default "
                        f"{DEFAULT_RATE_HZ:g})")
    p.add_argument("--window", type=_window, metavar="S", default=DEFAULT_WINDOW_S,
                   help=f"seconds of history shown, {_window.range_text} (default "
                        f"{DEFAULT_WINDOW_S:g})")
    p.add_argument("--save-plot", metavar="FILE.png", default=None,
                   help="write the final plot to an image (works without a display)")
    p.set_defaults(run=run)


@dataclass
class WatchResult:
    samples: int            # readings handed to the plot
    failed_reads: int       # readings lost to bus errors (retried next period)
    elapsed_s: float
    stopped_by: str         # "duration", "window closed", "Ctrl-C", or "SIGTERM" and the like
    torque_on: dict         # {servo id: bool} at the last check
    last_present_deg: tuple | None

    @property
    def rate_hz(self) -> float:
        return self.samples / self.elapsed_s if self.elapsed_s > 0 else 0.0


def watch(controller, observe: Callable, *, duration_s: float | None, rate_hz: float,
          keep_going: Callable[[], bool] = lambda: True,
          on_progress: Callable[[int, int], None] | None = None,
          clock: Callable[[], float] = time.monotonic,
          sleep: Callable[[float], object] = time.sleep) -> WatchResult:
    """Read present and goal positions every ``1 / rate_hz`` s and pass each reading to
    ``observe`` as a :class:`servokin.controller.Sample`; reads only, never writes. Ends after
    ``duration_s``, when ``keep_going()`` turns false, or at Ctrl-C (caught: the result says
    so). A run of bus errors longer than ``GIVE_UP_S`` raises the last one."""
    from ..controller import Sample

    bus, calibration = controller.bus, controller.calibration
    ids = list(calibration.ids)
    period = 1.0 / rate_hz
    expected = None if duration_s is None else max(1, round(duration_s * rate_hz))
    samples = failed = 0
    torque: dict = {}
    torque_read_at = -math.inf
    last_good = t0 = clock()
    next_time = t0
    present = None
    stopped_by = "duration"
    try:
        while True:
            now = clock()
            if duration_s is not None and now - t0 >= duration_s - 1e-9:   # float round-off
                break
            if not keep_going():
                stopped_by = "window closed"
                break
            try:
                if now - torque_read_at >= TORQUE_CHECK_S:
                    torque = {i: v == 1 for i, v in bus.sync_read("Torque_Enable", ids).items()}
                    torque_read_at = now
                # not patient: a failed reading is counted here and costs one sample
                present = controller.present_deg(patient=False)
                goal_ticks = bus.sync_read("Goal_Position", ids)
            except CommunicationError:
                failed += 1
                if clock() - last_good > GIVE_UP_S:
                    raise
            else:
                last_good = now
                goal = tuple(j.ticks_to_angle(goal_ticks[j.servo_id])
                             if torque.get(j.servo_id) else math.nan
                             for j in calibration.joints)
                observe(Sample(time_s=now, goal_deg=goal, present_deg=present, target=None,
                               tip=controller.tip_at(present)))
                samples += 1
                if on_progress is not None and expected is not None:
                    on_progress(min(samples, expected), expected)
            next_time += period
            pause = next_time - clock()
            if pause > 0:
                sleep(pause)
            else:
                next_time = clock()     # fell behind (a slow bus): do not try to catch up
    except KeyboardInterrupt as interrupt:
        # SIGTERM (or SIGHUP, SIGQUIT) ends the watch as Ctrl-C does (the plot is still
        # saved), but it is no normal end: the command exits as that signal says
        name = getattr(interrupt, "name", "SIGINT")
        stopped_by = "Ctrl-C" if name == "SIGINT" else name
    return WatchResult(samples=samples, failed_reads=failed, elapsed_s=clock() - t0,
                       stopped_by=stopped_by, torque_on=torque, last_present_deg=present)


def run(args) -> int:
    from ..plot import LivePlot, PlotError, display_problem, require_plot
    from .liveplot import check_plot_options
    from .session import open_controller

    check_plot_options(args)
    require_plot()
    problem = display_problem()
    show = problem is None
    if problem is not None and args.save_plot is None:
        raise PlotError(problem, hint="write the plot to an image instead: servokin plot "
                                      "--duration 10 --save-plot arm.png")
    controller = open_controller(args)          # connects: pings and reads, writes nothing
    saved = None
    try:
        arm = controller.arm
        plot = LivePlot.start(arm_file=arm, joint_names=list(controller.calibration.joint_names),
                              title=f"servokin plot: {arm.name} on {args.port}",
                              show=show, window_s=args.window)
        try:
            total = 0 if args.duration is None else max(1, round(args.duration * args.rate))
            print(f"servokin plot: reading {arm.name} on {args.port} at {args.rate:g} Hz "
                  + ("until Ctrl-C" + (" or the window closes" if show else "")
                     if args.duration is None else f"for {args.duration:g} s"),
                  file=sys.stderr, flush=True)
            with progress(f"plotting {args.port}", total) as update:
                result = watch(controller, plot.observe, duration_s=args.duration,
                               rate_hz=args.rate, on_progress=update,
                               keep_going=lambda: plot.alive and (plot.window_open or not show))
            stats = plot.stats()
            if args.save_plot is not None:
                saved = plot.save(args.save_plot)
        finally:
            plot.close()
    finally:
        # Not controller.close(): that holds the arm by writing goals. Leave it as it was.
        controller.bus.close()
    torque = result.torque_on
    torque_words = ("on" if torque and all(torque.values()) else
                    "off" if not any(torque.values()) else
                    "on for ids " + ",".join(str(i) for i, on in torque.items() if on))
    if args.json:
        emit_json({"port": args.port, "arm": arm.name, "samples": result.samples,
                   "rate_hz": args.rate, "achieved_rate_hz": round(result.rate_hz, 2),
                   "duration_s": round(result.elapsed_s, 3), "failed_reads": result.failed_reads,
                   "stopped_by": result.stopped_by, "window": show,
                   "plot_fps": stats.get("fps") if show else None,
                   "dropped": stats["dropped"], "saved": None if saved is None else str(saved),
                   "present_deg": None if result.last_present_deg is None
                   else list(result.last_present_deg),
                   "torque": {str(i): on for i, on in torque.items()}})
    else:
        lines = [f"plotted {arm.name} on {args.port} for {result.elapsed_s:.1f} s: "
                 f"{result.samples} readings ({result.rate_hz:.1f} per second, asked "
                 f"{args.rate:g}), {result.failed_reads} failed; stopped by {result.stopped_by}"]
        if show:
            lines.append(f"plot: {stats.get('fps', 0):.0f} frames per second, "
                         f"{stats['dropped']} samples dropped")
        if result.last_present_deg is not None:
            lines.append("pose    " + fmt_angles(controller.calibration.joint_names,
                                                 result.last_present_deg))
        if saved is not None:
            lines.append(f"saved   {shown(saved)}")
        lines.append(f"the arm is left as it was (torque {torque_words}; nothing was written)")
        print("\n".join(lines))
    if result.stopped_by.startswith("SIG"):
        # after the save and the summary: the exit code of that signal (SIGTERM: 143)
        raise Interrupted(result.stopped_by)
    if result.stopped_by == "Ctrl-C" and args.duration is not None:
        return EXIT_INTERRUPTED     # cut short; without --duration, Ctrl-C is how it ends
    return 0
