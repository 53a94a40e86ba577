"""The walk view's process: ``python -m servokin.plot.walkrunner --arm FILE --walk FILE ...``,
started by :func:`servokin.plot.run_walk`. Qt owns this process's main thread, the walk
(:class:`~servokin.workflows.walk.Walk`) runs here too, stepped by the view's timer (so the
study's keys act at once, with no round trip to the parent).

Back up standard output come JSON lines: ``ready``, ``stats`` (once a second: frames painted
per second, paint and step times), ``saved`` (a frame or the final image), and ``done`` with
the walk's summary. It ends after ``--frames`` frames, when the window is closed (Esc), or when
its standard input ends (the parent is gone or was interrupted), saving what was asked first.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time

from .runner import STATS_PERIOD_S, become_plot_process


def _parse(argv):
    parser = argparse.ArgumentParser(prog="python -m servokin.plot.walkrunner")
    parser.add_argument("--arm", required=True)
    parser.add_argument("--walk", required=True, help="walk keyframe file")
    parser.add_argument("--path-size", nargs=2, type=float, default=None)
    parser.add_argument("--speed", type=float, default=1.0)
    parser.add_argument("--method", default="ccd")
    parser.add_argument("--ball", default=None, help="x,y,z in the figure's frame")
    parser.add_argument("--ball-path", default=None, help="x,y,z;x,y,z;... (figure frame)")
    parser.add_argument("--hold", type=int, default=60, help="frames at each target")
    parser.add_argument("--frames", type=int, default=None)
    parser.add_argument("--save-plot", default=None)
    parser.add_argument("--save-frames", default=None)
    parser.add_argument("--hidden", action="store_true")
    parser.add_argument("--fps", type=float, default=60.0)
    parser.add_argument("--title", default="servokin walk")
    parser.add_argument("--size", default="1000x760")
    return parser.parse_args(argv)


def frame_file(folder: str, frame: int) -> str:
    return os.path.join(folder, f"frame-{frame:05d}.png")


def main(argv=None) -> int:
    args = _parse(argv)
    events = become_plot_process(args.hidden)      # Ctrl-C: the parent closes our stdin

    from pyqtgraph.Qt import QtCore, QtWidgets

    from ..kinematics import load_arm
    from ..workflows.walk import DEFAULT_BALL, DEFAULT_PATH_SIZE, Walk, load_skeletons
    from .walkview import WalkView

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(["servokin walk"])
    app.setQuitOnLastWindowClosed(False)
    arm = load_arm(args.arm)
    skeletons, names = load_skeletons(arm, args.walk)
    ball = DEFAULT_BALL if args.ball is None else tuple(float(v) for v in args.ball.split(","))
    path = None if args.ball_path is None else [
        tuple(float(v) for v in point.split(",")) for point in args.ball_path.split(";")]
    walk = Walk(arm, skeletons, skeleton_names=names, speed=args.speed, method=args.method,
                path_size=args.path_size or DEFAULT_PATH_SIZE, ball=ball, ball_path=path,
                hold_frames=args.hold)
    width, _, height = args.size.partition("x")
    view = WalkView(walk, title=args.title, size=(int(width), int(height)))
    view.show()
    finished = [False]

    def save(path: str, kind: str) -> bool:
        try:
            view.save_png(path)
        except Exception as error:
            events.send("saved", kind=kind, path=path, error=str(error) or repr(error))
            return False
        events.send("saved", kind=kind, path=path, error=None)
        return True

    def finish() -> None:
        if finished[0]:
            return
        finished[0] = True
        view.stop()
        if args.save_plot:
            view.redraw()
            save(args.save_plot, "plot")
        events.send("done", summary=walk.summary(), frames_painted=view.frames)
        app.quit()

    stdin_ended = threading.Event()

    def read_stdin() -> None:
        try:
            while sys.stdin.buffer.read(4096):
                pass
        except (OSError, ValueError):
            pass
        stdin_ended.set()

    threading.Thread(target=read_stdin, name="walk-stdin", daemon=True).start()
    view.window_closed.connect(finish)
    parent = os.getppid()

    def watch() -> None:
        if stdin_ended.is_set() or os.getppid() != parent:
            finish()
        elif args.frames is not None and walk.frame >= args.frames:
            finish()

    watch_timer = QtCore.QTimer()
    watch_timer.timeout.connect(watch)
    watch_timer.start(20)

    stats = {"frames": 0, "updates": 0, "time": time.perf_counter(), "paint_s": 0.0,
             "update_s": 0.0, "paint_cpu_s": 0.0, "update_cpu_s": 0.0}

    def report() -> None:
        now = time.perf_counter()
        elapsed = now - stats["time"]
        frames = view.frames - stats["frames"]
        updates = view.updates - stats["updates"]
        events.send("stats", fps=round(frames / elapsed, 2) if elapsed > 0 else 0.0,
                    frames=view.frames, walk_frame=walk.frame,
                    paint_ms=1000 * (view.paint_s - stats["paint_s"]) / frames if frames
                    else None,
                    update_ms=1000 * (view.update_s - stats["update_s"]) / updates if updates
                    else None,
                    paint_cpu_ms=1000 * (view.paint_cpu_s - stats["paint_cpu_s"]) / frames
                    if frames else None,
                    update_cpu_ms=1000 * (view.update_cpu_s - stats["update_cpu_s"]) / updates
                    if updates else None)
        stats.update(frames=view.frames, updates=view.updates, time=now, paint_s=view.paint_s,
                     update_s=view.update_s, paint_cpu_s=view.paint_cpu_s,
                     update_cpu_s=view.update_cpu_s)

    stats_timer = QtCore.QTimer()
    stats_timer.timeout.connect(report)
    stats_timer.start(int(STATS_PERIOD_S * 1000))

    events.send("ready", pid=os.getpid(), shown=not args.hidden, platform=app.platformName())
    if args.hidden and args.frames is not None:
        # Headless: as fast as the frames can be stepped (and saved), no timer.
        if not args.save_frames:
            walk.step(args.frames)      # nothing to draw in between: only the last frame
        for _ in range(args.frames if args.save_frames else 0):
            if stdin_ended.is_set():
                break
            view.advance()
            if not save(frame_file(args.save_frames, walk.frame), "frame"):
                break
        finish()
        return 0
    view.start(args.fps)
    app.exec()
    finish()
    events.send("exited")
    return 0


if __name__ == "__main__":
    sys.exit(main())
