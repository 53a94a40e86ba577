"""The plot process: ``python -m servokin.plot --arm FILE ...``, started by
:meth:`servokin.plot.LivePlot.start`. Qt owns this process's main thread; a reader thread takes
messages from standard input (see :mod:`servokin.plot.protocol`) and the window's timer applies
them, so drawing never competes with the controller for its interpreter.

It ignores Ctrl-C (the terminal sends it to the whole process group: the controller decides
what happens, and may still want the plot saved) and ends when its standard input ends, so it
cannot outlive the process that started it. A window closed by the user only hides: the
samples are kept, so a save asked for afterwards still has them.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time
from collections import deque

from . import protocol

STATS_PERIOD_S = 1.0
NICENESS = 5            # added to the plot process's nice value (lower CPU priority)


def _parse(argv):
    parser = argparse.ArgumentParser(prog="python -m servokin.plot",
                                     description="The servokin live plot process (started by "
                                                 "servokin itself; reads samples on stdin).")
    parser.add_argument("--arm", required=True, help="arm description file")
    parser.add_argument("--joint-names", default=None, help="comma-separated legend names")
    parser.add_argument("--title", default="servokin")
    parser.add_argument("--window", type=float, default=10.0, help="seconds shown")
    parser.add_argument("--tip", default=None, help="end effector of the tip curves")
    parser.add_argument("--fps", type=float, default=60.0, help="frames per second at most")
    parser.add_argument("--hidden", action="store_true",
                        help="no window: keep the samples for saves only")
    parser.add_argument("--size", default="1400x820", help="window size WxH in pixels")
    return parser.parse_args(argv)


class _Events:
    """JSON lines to the parent on the original standard output."""

    def __init__(self, stream) -> None:
        self.stream = stream
        self.broken = False
        self.lock = threading.Lock()

    def send(self, event: str, **fields) -> None:
        if self.broken:
            return
        with self.lock:
            try:
                self.stream.write(protocol.event_line(event, **fields))
                self.stream.flush()
            except (OSError, ValueError):
                self.broken = True


def become_plot_process(hidden: bool) -> _Events:
    """What every plot process does first (this one and the walk view's): ignore Ctrl-C,
    lower its priority, keep the real standard output for events. Returns the events."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(os, "nice"):
        # Where the plot and the control loop compete for a core, the loop goes first:
        # a frame drawn late costs nothing, a goal sent late is a jerk of the arm.
        try:
            os.nice(NICENESS)
        except OSError:
            pass
    # Events go to the parent on the real standard output; anything a library prints there
    # (C code included) is sent to standard error instead, so it cannot break the stream.
    events = _Events(os.fdopen(os.dup(1), "w", encoding="utf-8"))
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    if hidden:
        os.environ["QT_QPA_PLATFORM"] = "offscreen"
    return events


def main(argv=None) -> int:
    args = _parse(argv)
    events = become_plot_process(args.hidden)

    from ..kinematics import load_arm
    from pyqtgraph.Qt import QtCore, QtWidgets

    from .window import PlotView

    width, _, height = args.size.partition("x")
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(["servokin.plot"])
    app.setQuitOnLastWindowClosed(False)
    arm = load_arm(args.arm)
    names = args.joint_names.split(",") if args.joint_names else None
    view = PlotView(arm, joint_names=names, title=args.title, window_s=args.window,
                    tip=args.tip, fps=args.fps, size=(int(width), int(height)))
    # A hidden plot is still laid out on the offscreen platform (a grab needs the layout);
    # it is just never drawn except for a save.
    view.show()
    shown = not args.hidden
    window_open = [shown]
    if not shown:
        view.set_fps(4)     # only to take the samples in; nothing is drawn but for a save

    inbox: deque = deque()
    parent = os.getppid()

    def read_stdin() -> None:
        stream = sys.stdin.buffer
        while True:
            try:
                message = protocol.read_message(stream)
            except Exception:           # a broken stream ends the plot like an end of file
                message = None
            if message is None:
                inbox.append(("quit",))
                return
            inbox.append(message)

    threading.Thread(target=read_stdin, name="plot-stdin", daemon=True).start()

    def on_window_closed() -> None:
        if window_open[0]:
            window_open[0] = False
            events.send("window_closed")

    view.window_closed.connect(on_window_closed)

    def handle(message) -> None:
        kind = message[0]
        if kind == "samples":
            view.queue_samples(message[1])
        elif kind in ("path", "path_more"):
            try:
                view.set_planned(message[1], more=kind == "path_more")
            except ValueError as error:     # the parent checked it; never end the plot
                print(f"plot: {error}", file=sys.stderr)
        elif kind == "turn":
            view.turn(message[1], message[2])
        elif kind == "zoom":
            view.zoom(message[1])
        elif kind == "save":
            _, token, path, *rest = message
            view.fit_for_save = bool(rest and rest[0])
            try:
                view.save_png(path)
            except Exception as error:  # reported to the parent, which raises it there
                events.send("saved", token=token, path=path, error=str(error) or repr(error))
            else:
                events.send("saved", token=token, path=path, error=None)
            finally:
                view.fit_for_save = False
        elif kind == "close_window":
            view.close_window()
        elif kind == "quit":
            app.quit()

    def pump() -> None:
        while inbox:
            handle(inbox.popleft())
        if os.getppid() != parent or events.broken:
            app.quit()

    pump_timer = QtCore.QTimer()
    pump_timer.timeout.connect(pump)
    pump_timer.start(5)

    stats = {"frames": 0, "updates": 0, "time": time.perf_counter(), "paint_s": 0.0,
             "update_s": 0.0, "received": 0, "paint_cpu_s": 0.0, "update_cpu_s": 0.0}

    def report() -> None:
        now = time.perf_counter()
        elapsed = now - stats["time"]
        frames = view.frames - stats["frames"]
        updates = view.updates - stats["updates"]
        received = view.history.received - stats["received"]
        paint_ms = 1000 * (view.paint_s - stats["paint_s"]) / frames if frames else None
        update_ms = 1000 * (view.update_s - stats["update_s"]) / updates if updates else None
        fps = frames / elapsed if elapsed > 0 else 0.0
        paint_cpu_ms = (1000 * (view.paint_cpu_s - stats["paint_cpu_s"]) / frames if frames
                        else None)
        update_cpu_ms = (1000 * (view.update_cpu_s - stats["update_cpu_s"]) / updates
                         if updates else None)
        events.send("stats", fps=round(fps, 2), samples_per_s=round(received / elapsed, 2),
                    frames=view.frames, updates=view.updates, received=view.history.received,
                    rejected=view.history.rejected, paint_ms=paint_ms, update_ms=update_ms,
                    paint_cpu_ms=paint_cpu_ms, update_cpu_ms=update_cpu_ms,
                    window_open=window_open[0])
        stats.update(frames=view.frames, updates=view.updates, time=now, paint_s=view.paint_s,
                     update_s=view.update_s, received=view.history.received,
                     paint_cpu_s=view.paint_cpu_s, update_cpu_s=view.update_cpu_s)
        if window_open[0]:
            view.show_rates(received / elapsed, fps)

    stats_timer = QtCore.QTimer()
    stats_timer.timeout.connect(report)
    stats_timer.start(int(STATS_PERIOD_S * 1000))

    view.live = shown
    events.send("ready", pid=os.getpid(), shown=shown, platform=app.platformName())
    app.exec()
    events.send("exited")
    return 0

