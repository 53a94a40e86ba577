"""The ``servokin jog`` screen: a Textual app over a :class:`~servokin.tui.session.JogSession`.

The app maps keys to session actions and redraws the session's snapshot ten times a second
(the motion thread changes the present pose and the bus status on its own). It never touches
the bus: moves and polls run in the session's motion thread.

An error a user can meet (:class:`~servokin.errors.ServokinError`) during a key's action is
shown on the message line and the jog goes on; anything else is a bug: the app exits, keeps
the exception in :attr:`JogApp.failure`, and the caller reports it in one line after the
terminal is restored (the session closes the controller either way).
"""

from __future__ import annotations

import asyncio
import signal

from rich.text import Text
from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.widgets import Static

from ..controller import signals as stop_signals
from ..errors import EXIT_HARDWARE, EXIT_INTERRUPTED, ServokinError
from .render import HELP, SKETCH_ROWS, render_fk, render_status
from .session import TURN_DEG, ZOOM_FACTOR, JogSession

REFRESH_S = 0.1
# A signal from outside (kill -INT, kill, a closed terminal, Ctrl-\\, an e-stop from another
# terminal) ends the jog as q does, so the session still leaves the arm in its defined state
# (torque off after an e-stop) and closes the port; the exit code says which.
SIGNAL_CODES = stop_signals.EXIT_CODES


def _keys(keys: str, action: str, description: str, *, show: bool = False) -> Binding:
    return Binding(keys, action, description, show=show, priority=True)


class JogApp(App):
    """Keyboard control of an arm. ``session`` must be started (its motion thread running);
    the caller closes it after :meth:`run` returns."""

    TITLE = "servokin jog"
    CSS = """
    #status { height: auto; padding: 0 1; }
    #fk { height: auto; padding: 1 1 0 1; }
    #message { height: auto; padding: 1 1 0 1; }
    #help { dock: bottom; height: auto; padding: 0 1; background: $panel; }
    """

    BINDINGS = [
        _keys("up", "nudge('up')", "target up"),
        _keys("down", "nudge('down')", "target down"),
        _keys("left", "nudge('left')", "target left"),
        _keys("right", "nudge('right')", "target right"),
        _keys("pageup", "nudge('forward')", "target forward (next)"),
        _keys("pagedown", "nudge('back')", "target back (previous)"),
        _keys("2", "toggle_solver", "switch CCD / Jacobian"),
        _keys("e", "single_step", "one solver step"),
        _keys("1", "toggle_fk", "show / hide the FK pose"),
        _keys("t", "toggle_track", "tracking on / off"),
        _keys("plus,equals_sign,right_square_bracket", "change_step(1)", "bigger step"),
        _keys("minus,left_square_bracket", "change_step(-1)", "smaller step"),
        _keys("a", f"turn({-TURN_DEG}, 0)", "plot: turn left"),
        _keys("d", f"turn({TURN_DEG}, 0)", "plot: turn right"),
        _keys("w", f"turn(0, {TURN_DEG})", "plot: turn up"),
        _keys("s", f"turn(0, {-TURN_DEG})", "plot: turn down"),
        _keys("z", f"zoom({ZOOM_FACTOR})", "plot: zoom in"),
        _keys("u", f"zoom({1 / ZOOM_FACTOR})", "plot: zoom out"),
        _keys("escape,q", "leave", "quit"),
        _keys("ctrl+c", "interrupt", "quit (interrupted)"),
    ]

    def __init__(self, session: JogSession, *, refresh_s: float = REFRESH_S) -> None:
        super().__init__()
        self.session = session
        self.refresh_s = refresh_s
        self.failure: BaseException | None = None
        self.sub_title = f"{session.arm.name} on {session.controller.bus.port}"

    def compose(self) -> ComposeResult:
        self._status = Static(id="status")
        self._fk = Static(id="fk")
        self._message = Static(id="message")
        yield self._status
        yield self._message   # above the pose: it must stay on a short screen
        yield self._fk
        self._help = Static(Text(HELP), id="help")
        yield self._help

    def on_mount(self) -> None:
        self.update_view()
        self._timer = self.set_interval(self.refresh_s, self.update_view)
        self._signals = _catch_signals(self)

    def on_unmount(self) -> None:
        self._timer.stop()
        _release_signals(self._signals)

    def update_view(self) -> None:
        """Redraw from the session's snapshot (a no-op while the screen is being torn
        down: the refresh timer may fire once more then)."""
        if not self._status.is_attached:
            return
        snap = self.session.snapshot()
        self._status.update(render_status(snap))
        self._fk.display = snap.show_fk
        if snap.show_fk:
            self._fk.update(render_fk(snap, self.session.arm, self.session.axes,
                                      sketch_rows=self._sketch_rows(snap)))
        self._message.update(Text(snap.message, style="italic"))

    def _sketch_rows(self, snap) -> int:
        """Rows left for the side and top views between the text and the help line."""
        used = sum(w.outer_size.height for w in (self._status, self._message, self._help))
        pose_text = 1 + 1 + len(snap.fk_joints) + len(snap.fk_tips) + 1  # pad, title, caption
        return min(SKETCH_ROWS, self.size.height - used - pose_text)

    # -- actions ----------------------------------------------------------------------------

    def _do(self, action, *args) -> None:
        try:
            action(*args)
        except ServokinError as error:
            self.session.message = f"error: {self.session.describe_error(error)}"
        except Exception as error:  # a bug: leave cleanly and report it after the terminal
            self.failure = error
            self.exit(return_code=EXIT_HARDWARE)
            return
        self.update_view()

    def action_nudge(self, direction: str) -> None:
        self._do(self.session.nudge, direction)

    def action_toggle_solver(self) -> None:
        self._do(self.session.toggle_solver)

    def action_single_step(self) -> None:
        self._do(self.session.single_step)

    def action_toggle_fk(self) -> None:
        self._do(self.session.toggle_fk)

    def action_toggle_track(self) -> None:
        self._do(self.session.toggle_track)

    def action_change_step(self, direction: int) -> None:
        self._do(self.session.change_step, direction)

    def action_turn(self, d_azimuth_deg: float, d_elevation_deg: float) -> None:
        self._do(self.session.turn_view, d_azimuth_deg, d_elevation_deg)

    def action_zoom(self, factor: float) -> None:
        self._do(self.session.zoom_view, factor)

    def action_leave(self) -> None:
        self.exit(return_code=0)

    def action_interrupt(self) -> None:
        self.exit(return_code=EXIT_INTERRUPTED)


def _catch_signals(app: App) -> list:
    """Make the signals of :data:`SIGNAL_CODES` end ``app`` with their code; returns the
    signals caught (none where the event loop cannot: Windows, or not the main thread)."""
    loop = asyncio.get_running_loop()
    caught = []
    for name, code in SIGNAL_CODES.items():
        number = getattr(signal, name, None)
        if number is None:
            continue
        ending = (_stop_then(app, app.exit) if name == stop_signals.ESTOP_SIGNAL
                  else app.exit)
        try:
            loop.add_signal_handler(number, ending, None, code)
        except (NotImplementedError, RuntimeError, ValueError):
            continue
        caught.append(number)
    return caught


def _stop_then(app: App, exit_app):
    """An e-stop: acknowledged, the session closed at once (its controller turns the torque
    off and frees the port before the screen is even torn down), then the app ends."""
    def ending(result, code) -> None:
        stop_signals.note_emergency_stop()
        session = getattr(app, "session", None)
        if session is not None:
            session.close()
        exit_app(result, code)
    return ending


def _release_signals(caught: list) -> None:
    loop = asyncio.get_running_loop()
    for number in caught:
        loop.remove_signal_handler(number)
