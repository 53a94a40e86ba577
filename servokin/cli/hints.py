"""Hints that name commands: the one place where the library's facts become ``servokin ...``.

The library says what would help in plain words and marks the phrase with a
:class:`~servokin.errors.Remedy` (``Remedy("find_servo", "a full scan")``); here that phrase
becomes the command or flag that does it. Everything the command line and the jog screen show
of an error, a doctor's check, a setup problem or an adapter's advice goes through
:func:`render` (or :func:`error_text` for an exception).
"""

from __future__ import annotations

from typing import Callable, Iterable, overload

from ..errors import Remedy, ServokinError


def _set_up(remedy: Remedy) -> str:
    return f"`servokin setup --joint {remedy.joint}`" if remedy.joint else "`servokin setup`"


#: remedy action -> what stands in the hint in place of the remedy's words
COMMANDS: dict[str, Callable[[Remedy], str]] = {
    "find_servo": lambda r: "`servokin scan --baud all --protocol all`",
    "reboot": lambda r: "`servokin doctor --fix`",
    "set_up": _set_up,
    "check_arm": lambda r: "`servokin doctor`",
    "list_ports": lambda r: "`servokin ports`",
    "wait_for_port": lambda r: "`servokin ports --wait`",
    "full_scan": lambda r: "without --no-full-scan",
    "slower": lambda r: f"{r.words} (--speed)",
    "save_plot": lambda r: "write the plot to an image instead with --save-plot FILE.png",
    "choose_calibration": lambda r: "give one with --calibration FILE",
    "choose_arm": lambda r: "give the arm with " + (" or ".join(f"--arm {c}" for c in r.choices)
                                                     or "--arm FILE"),
    "choose_solver": lambda r: "--solver auto",
    "walk_offscreen": lambda r: "run it offscreen with --frames N --save-plot FILE.png",
    "write_register": lambda r: (f"`servokin write {r.servo_id if r.servo_id is not None else 'ID'}"
                                 f" {r.register} {r.value}`"),
}


@overload
def render(text: str, remedies: Iterable[Remedy] = ()) -> str: ...
@overload
def render(text: None, remedies: Iterable[Remedy] = ()) -> None: ...
@overload
def render(text: str | None, remedies: Iterable[Remedy] = ()) -> str | None: ...


def render(text: str | None, remedies: Iterable[Remedy] = ()) -> str | None:
    """``text`` with each remedy's words replaced by the command that does it (None stays
    None)."""
    if not text:
        return text
    for remedy in remedies:
        command = COMMANDS.get(remedy.action)
        if command is not None and remedy.words in text:
            text = text.replace(remedy.words, command(remedy), 1)
    return text


def error_text(error: BaseException) -> str:
    """The one line the command line prints for ``error`` (its hint naming commands)."""
    if isinstance(error, ServokinError):
        return error.line(hint=render(error.hint, error.remedies))
    return str(error)


#: An error line longer than this (four rows of an 80-column terminal) whose message alone
#: fills LONG_MESSAGE is printed as two: what went wrong, then its hint on a line of its own
#: (a short message with a long hint, a list of files, reads well enough as one).
LONG_ERROR = 320
LONG_MESSAGE = 200


def error_lines(error: BaseException, prefix: str = "servokin: error: ") -> str:
    """What the command line prints for ``error``: one line, ``prefix`` and the message with
    its hint (:func:`error_text`); when that runs past LONG_ERROR characters and the message
    past LONG_MESSAGE, the message and then ``  hint: ...`` on a second line. Control
    characters are shown escaped and a message is cut at 1000 characters (errors quote what
    they were given)."""
    from .output import shown

    one = f"{prefix}{shown(error_text(error), 1000)}"
    if len(one) <= LONG_ERROR or not isinstance(error, ServokinError):
        return one
    hint = render(error.hint, error.remedies)
    message = " ".join(error.line(hint="").split())
    if not hint or len(prefix) + len(message) <= LONG_MESSAGE:
        return one
    return f"{prefix}{shown(message, 1000)}\n  hint: {shown(hint, 1000)}"
