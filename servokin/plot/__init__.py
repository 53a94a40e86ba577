"""The live plot, drawn in a process of its own.

    from servokin.plot import LivePlot          # imports no Qt here
    plot = LivePlot.start(arm_file="calibration/thesis-arm.toml", title="demo")
    controller.observers.append(plot.observe)    # never blocks
    plot.turn(15, 0); plot.zoom(1.25)            # the turnable view (jog's w a s d, z u)
    plot.show_path([(0.5, 0, 0.2), (0.5, 0, 0.4)])  # a planned path, dashed in the arm views
    plot.save("run.png")                         # works without a display
    plot.close()                                 # idempotent; ends the plot process

Why a process: Qt wants the main thread of its process, the jog UI and the demo want theirs,
and drawing at 30+ frames per second must never take the interpreter from the control loop.
So the plot runs as ``python -m servokin.plot`` (:mod:`servokin.plot.runner`) and the
controller's side only appends samples to a bounded queue; a writer thread sends them down the
plot's standard input in batches. When the plot cannot keep up (or is stuck, or gone), the
oldest queued samples are dropped and counted (:attr:`LivePlot.dropped`): the caller never
waits.

The plot packages (pyqtgraph, PySide6) are an optional extra: ``pip install 'servokin[plot]'``.
Without them :meth:`LivePlot.start` raises :class:`PlotUnavailableError`, one line saying what
to install.
"""

from __future__ import annotations

import importlib.util
import itertools
import json
import os
import select
import subprocess
import sys
import tempfile
import threading
import time
from collections import deque
from pathlib import Path
from typing import IO

from ..errors import Remedy, UsageError
from . import protocol

PLOT_PACKAGES = (("pyqtgraph", "pyqtgraph"), ("PySide6", "PySide6-Essentials"))
INSTALL_HINT = "pip install 'servokin[plot]'  (or: pip install pyqtgraph PySide6-Essentials)"
DEFAULT_WINDOW_S = 10.0
DEFAULT_FPS = 60.0
MAX_QUEUED_SAMPLES = 2000       # ~20 s at 100 Hz: beyond that the plot is stuck, not slow
MAX_BATCH = 1000
RENDER_BATCH = 500
WRITE_PERIOD_S = 0.01           # the writer thread sends what was queued this often
# POSIX writes at most PIPE_BUF bytes to a pipe atomically: a non-blocking write of a record
# that size either goes whole or fails, so a full pipe can never cut a message in two.
PIPE_ATOMIC_BYTES = getattr(select, "PIPE_BUF", 512)
# A planned path goes in pieces of one atomic write each: a pickled (x, y, z) of floats takes
# under 32 bytes, the message around them under 64.
PATH_CHUNK_POINTS = max(1, (PIPE_ATOMIC_BYTES - 64) // 32)
READY_TIMEOUT_S = 60.0          # a first import of Qt from a cold disk can take a while
SAVE_TIMEOUT_S = 20.0
EXIT_TIMEOUT_S = 3.0
STDERR_LINES = 30
# What Qt 6.5+'s xcb (X11) platform plugin loads beyond a desktop's usual libraries.
XCB_PACKAGES = "sudo apt install libxcb-cursor0 libxcb-icccm4 libxcb-keysyms1"


#: where there is no screen, the plot can still be saved as an image
SAVE_PLOT = Remedy("save_plot", "write the plot to an image file instead")
#: where there is no screen, the walk can still be drawn offscreen for some frames and saved
WALK_OFFSCREEN = Remedy("walk_offscreen", "draw it offscreen for some frames and save an image")


class PlotError(UsageError):
    """The plot could not be shown or saved (exit code 2: the environment or a path)."""


class PlotUnavailableError(PlotError):
    """The optional plot packages are not installed."""


def missing_plot_packages() -> list[str]:
    """Names to pip-install for the plot; empty when everything is there. Looks the packages
    up without importing them (so no Qt enters this process)."""
    missing = []
    for module, package in PLOT_PACKAGES:
        try:
            found = importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            missing.append(package)
    return missing


def require_plot() -> None:
    """Raise :class:`PlotUnavailableError` unless the plot packages are installed."""
    missing = missing_plot_packages()
    if missing:
        raise PlotUnavailableError(f"the live plot needs {' and '.join(missing)}, which "
                                   f"{'is' if len(missing) == 1 else 'are'} not installed",
                                   hint=INSTALL_HINT)


def display_problem() -> str | None:
    """Why a window could not be shown here, or None. Only Linux and the BSDs need a display
    server; Qt's offscreen platform (``QT_QPA_PLATFORM=offscreen``) needs none."""
    if os.environ.get("QT_QPA_PLATFORM"):
        return None
    if not sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        return None
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    return "there is no display to show the plot window on (DISPLAY is not set)"


def _spawn(command: list[str], show: bool, what: str) -> subprocess.Popen[bytes]:
    """Start a plot process (its pipes open): offscreen and ``--hidden`` when nothing is
    shown, with this very servokin on its path, wherever it was imported from."""
    env = dict(os.environ)
    if not show:
        command = [*command, "--hidden"]
        env["QT_QPA_PLATFORM"] = "offscreen"
    package_root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    # -P: ``python -m`` would put the current folder first on the path, ahead of
    # PYTHONPATH, and a folder holding another servokin checkout would run its code.
    command = [command[0], "-P", *command[1:]]
    try:
        # in a session of its own: a signal to the whole process group (Ctrl-C in a
        # terminal, kill -TERM -PGID, a service manager) reaches servokin only, which ends
        # the plot after saving what was asked; the plot quits when servokin is gone
        return subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, env=env, close_fds=True,
                                start_new_session=True)
    except OSError as error:
        raise PlotError(f"could not start {what}: {error}") from None


def _pipes(process: subprocess.Popen[bytes]) -> tuple[IO[bytes], IO[bytes], IO[bytes]]:
    """The stdin, stdout and stderr of a process :func:`_spawn` started."""
    if process.stdin is None or process.stdout is None or process.stderr is None:
        raise ValueError("a plot process is started with its stdin, stdout and stderr piped")
    return process.stdin, process.stdout, process.stderr


def _arm_path(arm_file) -> str:
    from ..resources import resolve

    path = getattr(arm_file, "path", arm_file)  # an Arm object or a path
    if path is None:
        raise PlotError("the plot needs the arm's file; this arm was not loaded from one")
    return str(resolve(path, what="arm file").resolve())


class LivePlot:
    """Handle on a running plot process; make one with :meth:`start`."""

    def __init__(self, process: subprocess.Popen[bytes], *, save_path: Path | None, shown: bool,
                 writer: str = "auto") -> None:
        self._process = process
        self._stdin, self._stdout, self._stderr_pipe = _pipes(process)
        self.save_path = save_path
        self.shown = shown
        self.dropped = 0                    # samples dropped because the plot fell behind
        self.sent = 0                       # samples handed to the plot process
        self.rejected = 0                   # observed objects that were not samples
        self.in_flight = 0                  # samples the writer thread is writing right now
        self.window_open = shown
        self.closed = False
        self._samples: deque = deque(maxlen=MAX_QUEUED_SAMPLES)
        self._commands: deque = deque()
        self._wake = threading.Event()
        self._dead = threading.Event()      # the pipe broke or the process ended
        self._ready = threading.Event()
        self._stats: dict = {}
        self._saves: dict[int, dict] = {}
        self._saved = threading.Condition()
        self._tokens = itertools.count(1)
        self._stderr: deque = deque(maxlen=STDERR_LINES)
        self._fd = self._stdin.fileno()
        self.writer = _choose_writer(self._fd, writer)
        self._threads = [
            threading.Thread(target=self._event_loop, name="plot-events", daemon=True),
            threading.Thread(target=self._stderr_loop, name="plot-stderr", daemon=True),
        ]
        if self.writer == "thread":
            self._threads.append(
                threading.Thread(target=self._write_loop, name="plot-writer", daemon=True))
        for thread in self._threads:
            thread.start()

    # -- starting ----------------------------------------------------------------------------

    @classmethod
    def start(cls, arm_file="calibration/thesis-arm.toml", *, joint_names=None,
              title: str = "servokin", save_path=None, show: bool = True,
              window_s: float = DEFAULT_WINDOW_S, tip: str | None = None,
              fps: float = DEFAULT_FPS, size: tuple[int, int] = (1400, 820),
              ready_timeout_s: float = READY_TIMEOUT_S, writer: str = "auto") -> "LivePlot":
        """Start the plot process and wait until its window is up.

        ``arm_file``: the arm description (a path, or an ``Arm`` loaded from one).
        ``joint_names``: legend names (default: the arm's). ``save_path``: a PNG written by
        :meth:`close`. ``show=False``: no window at all (offscreen), for saving only: works
        without a display. ``window_s``: the seconds of history shown. ``tip``: the end
        effector of the tip curves (default the arm's first). ``writer``: how samples reach
        the plot, ``"direct"`` (a non-blocking write per sample; the default where pipes can
        be non-blocking) or ``"thread"`` (a writer thread; the fallback elsewhere).

        Raises :class:`PlotUnavailableError` without the plot packages, :class:`PlotError`
        when no window can be shown here or the process fails to start.
        """
        require_plot()
        window_s = float(window_s)
        if not (0 < window_s < float("inf")):
            raise PlotError(f"the plot's time window must be a positive number of seconds, "
                            f"not {window_s!r}")
        fps = float(fps)
        if not (0 < fps <= 1000):
            raise PlotError(f"frames per second must be above 0 and at most 1000, not {fps!r}")
        if show:
            problem = display_problem()
            if problem:
                raise PlotError(problem, hint=SAVE_PLOT.words, remedies=(SAVE_PLOT,))
        arm_path = _arm_path(arm_file)
        save = None if save_path is None else check_save_path(save_path)
        command = [sys.executable, "-m", "servokin.plot", "--arm", arm_path, "--title",
                   str(title), "--window", repr(window_s), "--fps", repr(fps),
                   "--size", f"{int(size[0])}x{int(size[1])}"]
        if joint_names:
            command += ["--joint-names", ",".join(str(n) for n in joint_names)]
        if tip:
            command += ["--tip", str(tip)]
        process = _spawn(command, show, "the plot process")
        plot = cls(process, save_path=save, shown=show, writer=writer)
        try:
            plot._wait_ready(ready_timeout_s)
        except BaseException:
            plot._stop(save=False)
            raise
        return plot

    def _wait_ready(self, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while not self._ready.wait(0.05):
            if self._dead.is_set() or self._process.poll() is not None:
                self._process.wait()
                for thread in self._threads[1:]:
                    thread.join(1.0)
                raise PlotError(f"the plot window could not be opened: {self._last_error()}",
                                hint=self._start_hint(), remedies=(SAVE_PLOT,))
            if time.monotonic() > deadline:
                raise PlotError(f"the plot process did not start within {timeout_s:g} s")

    def _last_error(self) -> str:
        lines = [line.strip() for line in self._stderr if line.strip()]
        # Qt's diagnosis comes first ("... is needed to load the Qt xcb platform plugin",
        # "could not connect to display"); what follows it is a generic list of plugins.
        for wanted in ("is needed", "qt.qpa", "Error", "platform plugin"):
            for line in lines:
                if wanted in line:
                    return line
        if lines:
            return lines[-1]
        return f"it exited with code {self._process.returncode}"

    def _start_hint(self) -> str:
        text = " ".join(self._stderr)
        hint = SAVE_PLOT.words
        if "xcb" in text:
            hint = (f"Qt's X11 plugin needs system libraries; on Debian/Ubuntu: {XCB_PACKAGES}; "
                    f"or {hint}")
        return hint

    # -- what the controller calls -----------------------------------------------------------

    def observe(self, sample) -> None:
        """Send one :class:`servokin.controller.Sample` to the plot. Never blocks, never raises: when
        the pipe to the plot is full the sample is dropped (and counted in :attr:`dropped`);
        after :meth:`close`, or when the plot process is gone, samples are ignored."""
        if self.closed or self._dead.is_set():
            return
        if self.writer == "thread":
            if len(self._samples) >= MAX_QUEUED_SAMPLES:
                self.dropped += 1
            # Only an append: waking the writer for every sample would cost a thread switch
            # per sample; it comes round every WRITE_PERIOD_S by itself.
            self._samples.append(sample)
            return
        try:
            data = protocol.encode(("samples", [protocol.sample_tuple(sample)]))
        except Exception:                       # not a sample: nothing to plot
            self.rejected += 1
            return
        if len(data) > PIPE_ATOMIC_BYTES:       # could be written in part: never risk that
            self.rejected += 1
            return
        try:
            os.write(self._fd, data)            # all or nothing: the record is <= PIPE_BUF
        except BlockingIOError:
            self.dropped += 1
        except OSError:                         # the plot process is gone
            self._dead.set()
        else:
            self.sent += 1

    __call__ = observe

    def turn(self, d_azimuth_deg: float, d_elevation_deg: float = 0.0) -> None:
        """Turn the turnable view: azimuth about the up axis, elevation above the horizon
        (kept within ±89°), both in degrees. Never blocks (a stuck plot misses the turn)."""
        if not self.closed:
            self._command(("turn", float(d_azimuth_deg), float(d_elevation_deg)))

    def zoom(self, factor: float) -> None:
        """Zoom the turnable view: a factor above 1 enlarges. Never blocks."""
        if not self.closed:
            self._command(("zoom", float(factor)))

    def show_path(self, points, *, wait_s: float = 1.0) -> bool:
        """Draw a planned path of the tip in the arm views (dashed), beside the achieved
        tip's trace; an empty list takes it away.

        Parameters
        ----------
        points : sequence of (x, y, z)
            The tip's planned positions in the arm's frame and units, in order; the plot
            joins them by straight lines.
        wait_s : float
            How long to wait for room in a full pipe, in seconds.

        Returns
        -------
        bool
            Whether all of it was sent (False: the plot is gone or took nothing in for
            ``wait_s``; the plot then shows the part that arrived).

        Raises
        ------
        ValueError
            A point is not three finite numbers.
        """
        points = protocol.path_points(points)
        if self.closed or self._dead.is_set():
            return False
        # In pieces of one atomic write each: a sample observed from another thread can come
        # between two pieces, never inside one.
        kind = "path"
        for start in range(0, max(len(points), 1), PATH_CHUNK_POINTS):
            if not self._command((kind, points[start:start + PATH_CHUNK_POINTS]),
                                 wait_s=wait_s):
                return False
            kind = "path_more"
        return True

    def close_window(self) -> None:
        """Close the window as a user would; the samples stay for :meth:`save`."""
        if not self.closed:
            self._command(("close_window",), wait_s=1.0)

    def _command(self, message, wait_s: float = 0.0) -> bool:
        """Send a command; with a full pipe, wait up to ``wait_s`` for room (0: drop it).
        Returns whether it was sent (or, with the writer thread, queued)."""
        if self._dead.is_set():
            return False
        if self.writer == "thread":
            self._commands.append(message)
            self._wake.set()
            return True
        data = protocol.encode(message)
        if len(data) > PIPE_ATOMIC_BYTES:
            raise PlotError("a message to the plot is too long (a save path of over "
                            f"{PIPE_ATOMIC_BYTES // 2} characters?)")
        deadline = time.monotonic() + wait_s
        while True:
            try:
                os.write(self._fd, data)
                return True
            except BlockingIOError:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                select.select([], [self._fd], [], min(left, 0.05))
            except OSError:
                self._dead.set()
                return False

    def _send_bulk(self, message, timeout_s: float = SAVE_TIMEOUT_S) -> None:
        """Send a message of any size, waiting for room. Not for use beside :meth:`observe`
        from another thread: a message longer than PIPE_BUF may go in several writes."""
        if self.writer == "thread":
            self._commands.append(message)
            self._wake.set()
            return
        data = memoryview(protocol.encode(message))
        deadline = time.monotonic() + timeout_s
        while data:
            if self._dead.is_set():
                raise PlotError("the plot process ended")
            try:
                written = os.write(self._fd, data)
            except BlockingIOError:
                written = 0
            except OSError:
                self._dead.set()
                raise PlotError("the plot process ended") from None
            data = data[written:]
            if data:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise PlotError(f"the plot took nothing in for {timeout_s:g} s")
                select.select([], [self._fd], [], min(left, 0.05))

    # -- state -------------------------------------------------------------------------------

    @property
    def alive(self) -> bool:
        """The plot process is running."""
        return self._process.poll() is None and not self._dead.is_set()

    @property
    def pid(self) -> int:
        return self._process.pid

    def stats(self) -> dict:
        """The plot process's last report (once a second): ``fps`` (frames painted per second
        over the last second), ``frames``, ``received``, ``samples_per_s``, ``paint_ms``,
        ``update_ms``; with this side's ``sent``, ``dropped``, ``rejected`` and ``queued``
        (taken but not yet sent: only the writer thread queues). Every observed sample is
        counted in exactly one of ``sent``, ``dropped``, ``rejected`` and ``queued``."""
        return {**self._stats, "sent": self.sent, "dropped": self.dropped,
                "rejected": self.rejected, "queued": len(self._samples) + self.in_flight,
                "writer": self.writer}

    # -- saving and closing ------------------------------------------------------------------

    def save(self, path, *, timeout_s: float = SAVE_TIMEOUT_S, fit: bool = False) -> Path:
        """Write the plot as it is now (every sample observed so far) to a PNG; returns the
        path. Works with the window closed, or never shown. ``fit``: the arm views fitted to
        what was drawn (a command's final picture; the window keeps its view)."""
        path = check_save_path(path)
        if self._dead.is_set() or self._process.poll() is not None:
            raise PlotError(f"cannot save the plot to {path}: the plot process has ended "
                            f"({self._last_error()})")
        token = next(self._tokens)
        deadline = time.monotonic() + timeout_s
        if not self._command(("save", token, str(path), bool(fit)), wait_s=timeout_s):
            raise PlotError(f"the plot was not saved to {path}: "
                            + ("the plot process ended" if self._dead.is_set() else
                               f"the plot took nothing in for {timeout_s:g} s"))
        with self._saved:
            while token not in self._saves:
                left = deadline - time.monotonic()
                if left <= 0 or self._dead.is_set():
                    break
                self._saved.wait(min(left, 0.1))
            result = self._saves.pop(token, None)
        if result is None:
            raise PlotError(f"the plot was not saved to {path}: "
                            + ("the plot process ended" if self._dead.is_set() else
                               f"no answer within {timeout_s:g} s"))
        if result.get("error"):
            raise PlotError(f"could not write the plot to {path}: {result['error']}")
        return path

    def close(self) -> Path | None:
        """Save to ``save_path`` (when one was given), end the plot process and its threads.
        Returns the saved path, if any. Safe to call again; after it, :meth:`observe` is a
        no-op. Raises :class:`PlotError` only when the save failed (the process is ended
        anyway)."""
        if self.closed:
            return None
        return self._stop(save=True)

    def _stop(self, *, save: bool) -> Path | None:
        saved, failure = None, None
        try:
            if save and self.save_path is not None:
                try:
                    saved = self.save(self.save_path, fit=True)
                except PlotError as error:
                    failure = error
        finally:
            self.closed = True
            self._command(("quit",), wait_s=0.5)
            self._end_process()
        if failure is not None:
            raise failure
        return saved

    def _end_process(self) -> None:
        process = self._process
        try:
            if self.writer == "thread":
                self._threads[-1].join(EXIT_TIMEOUT_S)
            try:
                self._stdin.close()             # end of file: the plot process quits
            except OSError:
                pass
            try:
                process.wait(EXIT_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                process.terminate()
                try:
                    process.wait(EXIT_TIMEOUT_S)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
        finally:
            if process.poll() is None:          # interrupted above (Ctrl-C): leave no orphan
                process.kill()
                process.wait()
            self._dead.set()
            self._wake.set()
            for thread in self._threads:
                thread.join(1.0)

    def __enter__(self) -> "LivePlot":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
            return
        try:                                    # the first error is the one to report
            self.close()
        except PlotError:
            pass

    # -- threads -----------------------------------------------------------------------------

    def _write_loop(self) -> None:
        stream = self._stdin
        while True:
            self._wake.wait(WRITE_PERIOD_S)
            self._wake.clear()
            if self._dead.is_set():
                return
            try:
                while self._samples:
                    batch: list[tuple] = []
                    while self._samples and len(batch) < MAX_BATCH:
                        try:
                            batch.append(protocol.sample_tuple(self._samples.popleft()))
                        except Exception:       # not a sample: nothing to plot
                            self.rejected += 1
                    if not batch:
                        continue
                    self.in_flight = len(batch)
                    stream.write(protocol.encode(("samples", batch)))
                    self.sent += len(batch)
                    self.in_flight = 0
                while self._commands:
                    message = self._commands.popleft()
                    stream.write(protocol.encode(message))
                    if message[0] == "quit":
                        stream.flush()
                        return
                stream.flush()
            except (OSError, ValueError):       # the plot process is gone: stop sending
                self._dead.set()
                with self._saved:
                    self._saved.notify_all()
                return
            except Exception as error:          # a sample that cannot be sent: skip it
                self._stderr.append(f"plot writer: {error!r}")

    def _event_loop(self) -> None:
        for raw in self._stdout:
            try:
                event = json.loads(raw)
            except ValueError:
                continue
            kind = event.get("event")
            if kind == "ready":
                self._ready.set()
            elif kind == "stats":
                self._stats = event
                self.window_open = bool(event.get("window_open", self.window_open))
            elif kind == "window_closed":
                self.window_open = False
            elif kind == "saved":
                with self._saved:
                    self._saves[event.get("token")] = event
                    self._saved.notify_all()
        self._dead.set()
        self.window_open = False
        self._wake.set()
        with self._saved:
            self._saved.notify_all()

    def _stderr_loop(self) -> None:
        for raw in self._stderr_pipe:
            self._stderr.append(raw.decode("utf-8", "replace").rstrip())


def _choose_writer(fd: int, writer: str) -> str:
    """``"direct"``: each sample is one non-blocking write from the caller's thread (no
    thread of ours ever holds the interpreter lock the control loop wants). ``"thread"``: a
    writer thread sends queued samples in batches, where a pipe cannot be non-blocking
    (Windows before Python 3.12)."""
    if writer not in ("auto", "direct", "thread"):
        raise ValueError(f"writer must be auto, direct or thread, not {writer!r}")
    if writer == "thread":
        return "thread"
    try:
        os.set_blocking(fd, False)
    except OSError:
        if writer == "direct":
            raise
        return "thread"
    return "direct"


def check_save_path(path) -> Path:
    """The absolute path a plot image will be written to; :class:`PlotError` when it cannot
    be (a folder, a missing folder, not a .png name). The one check for every caller."""
    path = Path(path).expanduser().absolute()
    if path.exists() and not path.is_dir():
        from ..errors import UsageError
        from ..fileio import output_target

        try:            # a device or a FIFO named *.png is refused, never replaced
            path = output_target(path)
        except UsageError as error:
            raise PlotError(f"cannot write the plot: {error.message}", hint=error.hint) from None
    if path.is_dir():
        raise PlotError(f"cannot write the plot to {path}: it is a folder",
                        hint="give a file name, e.g. plot.png")
    if not path.parent.is_dir():
        raise PlotError(f"cannot write the plot to {path}: the folder {path.parent} does not "
                        "exist")
    if path.suffix.lower() != ".png":
        raise PlotError(f"the plot is written as PNG: give a file name ending in .png, not "
                        f"{path.name!r}")
    try:  # find out now, not after the move, that the image cannot be written there
        fd, probe = tempfile.mkstemp(prefix=".servokin-write-check.", dir=path.parent)
    except OSError as error:
        raise PlotError(f"cannot write the plot to {path}: {error.strerror or error}",
                        hint="choose a folder you can write to") from None
    os.close(fd)
    os.unlink(probe)
    return path


def render_png(samples, arm_file, path, **options) -> Path:
    """Draw recorded samples (``Sample`` objects or tuples) into a PNG without a window
    (works without a display): starts a hidden plot, sends it every sample (none dropped),
    saves, closes. ``options`` as for :meth:`LivePlot.start`."""
    options["show"] = False
    plot = LivePlot.start(arm_file, **options)
    with plot:
        batch = []
        for sample in samples:
            batch.append(protocol.sample_tuple(sample))
            if len(batch) == RENDER_BATCH:
                plot._send_bulk(("samples", batch))
                batch = []
        if batch:
            plot._send_bulk(("samples", batch))
        return plot.save(path, fit=True)


def run_walk(arm_file, walk_file, *, path_size=None, speed: float = 1.0, method: str = "ccd",
             ball=None, ball_path=None, hold_frames: int | None = None,
             frames: int | None = None, save_path=None, frames_dir=None,
             show: bool = True, fps: float = DEFAULT_FPS, title: str = "servokin walk",
             size: tuple[int, int] = (1000, 760), on_event=None,
             ready_timeout_s: float = READY_TIMEOUT_S) -> dict:
    """Run the walk view (:mod:`servokin.plot.walkrunner`) in its own process until it ends
    (after ``frames`` frames, or when its window is closed) and return its ``done`` event:
    ``{"summary": Walk.summary(), "frames_painted": n, "saved": [paths]}``.

    ``ball_path`` (figure-frame points, each held ``hold_frames`` frames): the demo's ball.
    ``show=False`` draws offscreen (no display needed; then ``frames`` is required).
    ``on_event`` is called with every event (``stats`` once a second) from a reader thread.
    Ctrl-C in the caller ends the walk view too (saving what was asked) and is re-raised.
    Raises :class:`PlotError` when the process fails or a save fails.
    """
    require_plot()
    if not show and frames is None:
        raise PlotError("an offscreen walk needs a number of frames")
    if show:
        problem = display_problem()
        if problem:
            raise PlotError(problem, hint=WALK_OFFSCREEN.words, remedies=(WALK_OFFSCREEN,))
    save = None if save_path is None else check_save_path(save_path)
    command = [sys.executable, "-m", "servokin.plot.walkrunner", "--arm", _arm_path(arm_file),
               "--walk", str(walk_file), "--speed", repr(float(speed)), "--method", method,
               "--fps", repr(float(fps)), "--title", str(title),
               "--size", f"{int(size[0])}x{int(size[1])}"]
    if path_size is not None:
        command += ["--path-size", repr(float(path_size[0])), repr(float(path_size[1]))]
    if ball is not None:
        command.append("--ball=" + ",".join(repr(float(v)) for v in ball))  # "=": may be -1
    if ball_path is not None:
        command.append("--ball-path=" + ";".join(",".join(repr(float(v)) for v in point)
                                                 for point in ball_path))
    if hold_frames is not None:
        command += ["--hold", str(int(hold_frames))]
    if frames is not None:
        command += ["--frames", str(int(frames))]
    if save is not None:
        command += ["--save-plot", str(save)]
    if frames_dir is not None:
        command += ["--save-frames", str(Path(frames_dir).absolute())]
    process = _spawn(command, show, "the walk view")
    stdin, stdout, stderr = _pipes(process)
    errors: deque = deque(maxlen=STDERR_LINES)
    result: dict = {"saved": [], "failed": None}

    def read_stderr() -> None:
        for raw in stderr:
            errors.append(raw.decode("utf-8", "replace").rstrip())

    def read_events() -> None:
        for raw in stdout:
            try:
                event = json.loads(raw)
            except ValueError:
                continue
            kind = event.get("event")
            if kind == "saved":
                if event.get("error"):
                    result["failed"] = f"could not write {event['path']}: {event['error']}"
                else:
                    result["saved"].append(event["path"])
            elif kind == "done":
                result["summary"] = event["summary"]
                result["frames_painted"] = event.get("frames_painted")
            elif kind == "ready":
                result["ready"] = True
            if on_event is not None:
                on_event(event)

    threads = [threading.Thread(target=read_stderr, daemon=True),
               threading.Thread(target=read_events, daemon=True)]
    for thread in threads:
        thread.start()
    interrupted = False
    try:
        started = time.monotonic()
        while process.poll() is None:
            if not result.get("ready") and time.monotonic() - started > ready_timeout_s:
                raise PlotError(f"the walk view did not start within {ready_timeout_s:g} s")
            time.sleep(0.05)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        try:
            stdin.close()                   # end of file: the view saves, reports and quits
        except OSError:
            pass
        try:
            process.wait(SAVE_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        for thread in threads:
            thread.join(2.0)
    if interrupted:
        raise KeyboardInterrupt
    if result["failed"]:
        raise PlotError(result["failed"])
    if "summary" not in result:
        lines = [line for line in errors if line.strip()]
        raise PlotError("the walk view ended without finishing: "
                        + (lines[-1] if lines else f"exit code {process.returncode}"))
    return {"summary": result["summary"], "frames_painted": result.get("frames_painted"),
            "saved": result["saved"]}


__all__ = ["LivePlot", "run_walk", "PlotError", "PlotUnavailableError", "missing_plot_packages",
           "render_png", "require_plot", "check_save_path", "display_problem", "INSTALL_HINT"]
