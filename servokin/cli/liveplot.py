"""``--plot`` and ``--save-plot FILE.png`` for the commands that move the arm (demo, play).

The live plot (``servokin.plot.LivePlot``) runs in its own process and needs Qt; it is
imported here only when one of the two options is given, so every other run stays light and
works without a display. The plot is fed through the controller's observers: the control
loop hands it samples and never waits for drawing.
"""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path
from typing import Iterator

from ..errors import ServokinError, UsageError


def add_plot_options(parser) -> None:
    parser.add_argument("--plot", action="store_true",
                        help="show the live plot while the arm moves (needs a display and the "
                             "plot extra: pip install 'servokin[plot]')")
    parser.add_argument("--save-plot", metavar="FILE.png", default=None,
                        help="write the final plot to an image (works without a display)")


def check_plot_options(args) -> None:
    """Bad plot options fail before anything moves."""
    save = getattr(args, "save_plot", None)
    if save is not None:
        if not str(save).lower().endswith(".png"):
            raise UsageError(f"--save-plot: {save!r} is not a .png file name")
        folder = Path(save).expanduser().resolve().parent
        if not folder.is_dir():
            raise UsageError(f"--save-plot: folder {folder} does not exist")


def _plot_class():
    try:
        from ..plot import LivePlot
    except ImportError as error:
        raise UsageError(f"the live plot is not available ({error})",
                         hint="install the plot extra: pip install 'servokin[plot]'") from None
    return LivePlot


@contextlib.contextmanager
def live_plot(args, controller, *, title: str, keep_open: bool = False) -> Iterator[object]:
    """Attach the live plot to ``controller`` for the ``with`` block when ``--plot`` or
    ``--save-plot`` is given (yields the plot, or None without them).

    On leaving: the final plot is saved when asked; with ``keep_open`` and a window on a
    terminal, the window stays until Enter; then the plot closes, on every exit."""
    show = bool(getattr(args, "plot", False))
    save = getattr(args, "save_plot", None)
    if not show and save is None:
        yield None
        return
    LivePlot = _plot_class()
    arm = controller.arm
    try:
        plot = LivePlot.start(arm_file=str(arm.path) if arm.path else None,
                              joint_names=list(arm.joint_names), title=title,
                              save_path=save, show=show)
    except ServokinError:
        raise
    except Exception as error:  # another process and Qt: turn any failure into one line
        raise ServokinError(f"the live plot could not start: {error}",
                            hint="run without --plot, or try --save-plot FILE.png") from None
    controller.observers.append(plot.observe)
    finished = False
    try:
        yield plot
        finished = True
    finally:
        if plot.observe in controller.observers:
            controller.observers.remove(plot.observe)
        try:
            if save is not None:
                try:
                    plot.save(save)
                except Exception as error:
                    if finished:
                        raise ServokinError(f"could not save the plot to {save}: {error}") \
                            from None
            if finished and keep_open and show and sys.stdin.isatty():
                print("the plot stays open: press Enter to close it", file=sys.stderr)
                with contextlib.suppress(EOFError, KeyboardInterrupt):
                    input()
        finally:
            with contextlib.suppress(Exception):
                plot.close()
