"""Output shared by the commands: JSON for scripts, tables and progress bars for people.

Progress bars and colours appear only on a terminal: piped or redirected output stays plain,
and progress goes to standard error so it never mixes with data on standard output.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sys
from typing import Callable, Iterator


def _clean(value):
    """JSON has no NaN or infinity: write them as null rather than emit invalid JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def plural(n: int, word: str, many: str | None = None) -> str:
    """``"1 keyframe"``, ``"2 keyframes"`` (``many`` for irregular words: ``"passes"``)."""
    return f"{n} {word if n == 1 else (many or word + 's')}"


#: the longest piece of user input (a file's line, a name) an error or a table repeats
QUOTE_LIMIT = 80


def shown(text, limit: int | None = None) -> str:
    """User text (a keyframe name, a line of a file, a joint name) made safe to print: every
    control character (ESC, CR, BEL ...; a shared file could otherwise move the cursor,
    recolour or retitle the terminal) shown as its escape (``\\x1b``), and with ``limit``
    cut to that many characters with "…" and the full length."""
    text = str(text)
    cut = ""
    if limit is not None and len(text) > limit:
        cut = f"… ({len(text)} characters)"
        text = text[:limit]
    safe = "".join(c if c.isprintable() or c == " " else
                   repr(c)[1:-1] if ord(c) < 0x10000 else c for c in text)
    return safe + cut


def simulated_note(port: str) -> str:
    """What a moving command adds to its result on a simulated port (``mock://``,
    ``sim://``): "; on the simulator (mock://), not a real arm" (else nothing), so that
    nobody who forgot ``--port`` takes "arrived" for a real arm's."""
    from ..portspec import port_spec

    spec = port_spec(str(port))
    if not spec.simulated:
        return ""
    return f"; on the simulator ({spec.scheme}://), not a real arm"


def is_simulated(port: str) -> bool:
    """Whether simulated servos answer on ``port`` (the ``simulated`` key of JSON results)."""
    from ..portspec import port_spec

    return port_spec(str(port)).simulated


def left_words(state: str) -> str:
    """The controller's closing state (``ArmController.close``) as it reads after "the arm
    is left ...": "with its torque off", "holding its position", "in an unknown state (...)"."""
    if state == "torque off":
        return "with its torque off"
    if state.startswith("unknown"):
        return "in an unknown state" + state[len("unknown"):]
    if state == "closed":
        return "as it was (the port is closed)"
    return state


def json_text(data) -> str:
    """``data`` as one line of JSON that every parser reads: NaN and infinity (which
    ``json.dumps`` writes as the non-JSON ``NaN`` and ``Infinity``) become null."""
    return json.dumps(_clean(data), separators=(", ", ": "), allow_nan=False)


def emit_json(data) -> None:
    """One JSON object on one line of standard output."""
    print(json_text(data), flush=True)


def console(stderr: bool = False):
    from rich.console import Console

    class _Console(Console):
        def on_broken_pipe(self) -> None:
            # rich's own handler raises SystemExit(1): `servokin scan | head -1` would then
            # exit 1 although nothing failed. Silence the rest of the output as rich does and
            # leave the exit to the command line's BrokenPipeError rule (exit 0).
            self.quiet = True
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, (sys.stderr if stderr else sys.stdout).fileno())
            raise BrokenPipeError

    stream = sys.stderr if stderr else sys.stdout
    # Piped or redirected, there is no width to fit: rich would assume 80 columns and cut
    # a table's cells ("-104447…"); a file or a pipe gets every cell whole.
    width = None if _isatty(stream) else PIPE_WIDTH
    return _Console(stderr=stderr, highlight=False, soft_wrap=True, width=width)


#: The width tables are laid out for when the output is not a terminal.
PIPE_WIDTH = 1000


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):    # a closed or odd stream
        return False


def table(*columns: str, title: str | None = None):
    """A borderless table; a column name ending in ">" is right-aligned (numbers)."""
    from rich.table import Table

    t = Table(title=title, box=None, pad_edge=False, header_style="bold")
    for column in columns:
        right = column.endswith(">")
        t.add_column(column.rstrip(">"), justify="right" if right else "left")
    return t


@contextlib.contextmanager
def progress(description: str, total: int, *, plain_every_s: float | None = None,
             clock: Callable[[], float] | None = None
             ) -> Iterator[Callable[[int, int], None]]:
    """A progress bar on standard error (on a terminal only); yields ``update(done, total)``.

    Off a terminal, with ``plain_every_s``: a plain line (``searching: 40 % (600 of 1512)``)
    on standard error at most that often, the first after that long (work that ends sooner
    says nothing), and none otherwise."""
    if not sys.stderr.isatty():
        if plain_every_s is None:
            yield lambda done, total: None
            return
        import time

        now = clock or time.monotonic
        next_at = [now() + plain_every_s]

        def plain(done: int, total: int) -> None:
            if now() >= next_at[0] and total:
                next_at[0] = now() + plain_every_s
                print(f"{description.rstrip()}: {100 * done // total} % ({done} of {total})",
                      file=sys.stderr, flush=True)

        yield plain
        return
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeRemainingColumn)

    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeRemainingColumn(), console=console(stderr=True), transient=True) as bar:
        task = bar.add_task(description, total=total)

        def update(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield update


def _fixed(value: float, digits: int) -> str:
    # -0.0001 would print as -0.00: a sign on nothing
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and not text.strip("-0.") else text


def fmt_point(point, digits: int = 3) -> str:
    return "(" + ", ".join(_fixed(v, digits) for v in point) + ")"


def fmt_angles(names, angles_deg, digits: int = 2, percent=()) -> str:
    """``name 12.00°, ...``; the joints named in ``percent`` (a LeRobot gripper) with ``%``."""
    return ", ".join(f"{n} {_fixed(a, digits)}{'%' if n in percent else '°'}"
                     for n, a in zip(names, angles_deg))
