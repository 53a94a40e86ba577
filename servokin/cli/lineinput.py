"""Reading Enter presses while other work goes on (sampling servos, drawing a live table).

:class:`LineReader` reads lines of a stream (standard input by default) in a daemon thread,
so a command can poll "was Enter pressed?" without blocking, and block for the next line in a
way Ctrl-C still interrupts. The end of the input (Ctrl-D, or a pipe that runs dry) reads as
``None``.

:func:`check_output` is the one rule for files a command is about to write: an existing file
is only replaced when the user says so (asked on a terminal, ``--force`` otherwise), and a file
servokin ships is never replaced without asking.
"""

from __future__ import annotations

import os
import queue
import sys
import tempfile
import threading
from pathlib import Path
from typing import NoReturn

from ..errors import ServokinError, UsageError
from ..fileio import output_target
from .output import shown
from ..resources import is_shipped

_EOF = object()
_POLL_S = 0.1  # how often a blocking wait wakes up, so Ctrl-C is seen promptly


class LineReader:
    """Lines from ``stream`` (default ``sys.stdin``), read by a background thread."""

    def __init__(self, stream=None) -> None:
        self.stream = sys.stdin if stream is None else stream
        self._lines: queue.Queue = queue.Queue()
        self._thread: threading.Thread | None = None
        self.ended = False

    def _start(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._pump, name="servokin-input",
                                            daemon=True)
            self._thread.start()

    def _pump(self) -> None:
        try:
            for line in iter(self.stream.readline, ""):
                self._lines.put(line.rstrip("\r\n"))
        except (OSError, ValueError):
            pass
        self._lines.put(_EOF)

    def read_line(self) -> str | None:
        """The next line (without its newline), waiting for it; None at the end of input."""
        if self.ended:
            return None
        self._start()
        while True:
            try:
                item = self._lines.get(timeout=_POLL_S)
            except queue.Empty:
                continue
            if item is _EOF:
                self.ended = True
                return None
            return item

    def line_ready(self) -> bool:
        """True (and the line consumed) when a line, or the end of input, is waiting."""
        return self.poll()[0]

    def poll(self) -> tuple[bool, str | None]:
        """Without waiting: ``(True, line)`` when a line was waiting (consumed), ``(True,
        None)`` at the end of input, ``(False, None)`` when nothing is waiting."""
        if self.ended:
            return True, None
        self._start()
        try:
            item = self._lines.get_nowait()
        except queue.Empty:
            return False, None
        if item is _EOF:
            self.ended = True
            return True, None
        return True, item

    def drain(self) -> None:
        """Forget lines typed ahead (so an early Enter does not answer a later question)."""
        while True:
            try:
                item = self._lines.get_nowait()
            except queue.Empty:
                return
            if item is _EOF:
                self.ended = True
                return

    @property
    def interactive(self) -> bool:
        isatty = getattr(self.stream, "isatty", None)
        return bool(isatty and isatty())


def _check_writable(folder: Path) -> None:
    """Find out now, not after the user's work (a recording, a calibration), that the file
    cannot be written there: the save writes a temporary file beside the target."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".servokin-write-check.", dir=folder)
    except OSError as error:
        raise UsageError(f"cannot write to the folder {folder}: {error.strerror or error}",
                         hint="choose a path in a folder you can write to") from None
    os.close(fd)
    os.unlink(probe)


def check_output(path: str | Path, *, force: bool, reader: LineReader | None, what: str,
                 err=None) -> Path:
    """The path to write ``what`` to, after the overwrite rule of the module docstring.

    Asks on a terminal (``reader`` interactive); without one, an existing file needs
    ``force``, and a shipped file is refused. Raises :class:`UsageError` when not allowed."""
    err = sys.stderr if err is None else err
    target = output_target(path)        # a device, FIFO or folder is refused
    if not target.parent.exists():
        raise UsageError(f"folder {target.parent} does not exist; create it or choose "
                         "another path")
    _check_writable(target.parent)
    if not target.exists():
        return target
    shipped = is_shipped(target)
    if force and not shipped:
        return target
    if reader is not None and reader.interactive:
        kind = "a file servokin ships as an example" if shipped else "an existing file"
        print(f"{shown(target)} is {kind}. Replace it with the new {what}? [y/N] ", end="",
              file=err, flush=True)
        answer = reader.read_line()
        if answer is not None and answer.strip().lower() in ("y", "yes"):
            return target
        raise UsageError(f"not replacing {target}; choose another file name")
    if shipped:
        raise UsageError(f"{target} is a file servokin ships; it is only replaced after a "
                         "yes on a terminal", hint="write your own copy elsewhere")
    raise UsageError(f"{target} exists; not replacing it", hint="add --force to replace it, "
                     "or choose another file name")


def keep_unsaved(text: str, output: Path, error: ServokinError, *, what: str, lost: str,
                 hint: str) -> NoReturn:
    """The save of ``text`` to ``output`` failed (a read-only folder, a full disk): what
    the user made (a measurement, a recording) is never lost. Print it on standard error,
    write it to a fallback file (``<output's stem>.unsaved-<time><suffix>`` in the current
    folder, else the temporary folder), then raise the failure naming where it went.

    ``what`` names the text in the printed header ("the measured calibration"), ``lost``
    in the error ("the measurement is not lost: ..."); ``hint`` is the error's."""
    import datetime

    from ..fileio import atomic_write_text

    print(f"--- {what} ({shown(output)} could not be written) ---\n{text}--- end ---",
          file=sys.stderr)
    suffix = output.suffix or ".toml"
    name = f"{output.stem}.unsaved-{datetime.datetime.now():%Y%m%d-%H%M%S}{suffix}"
    kept = None
    for folder in (Path.cwd(), Path(tempfile.gettempdir())):
        try:
            kept = atomic_write_text(folder / shown(name), text)
            break
        except ServokinError:
            continue
    where = (f"saved to {kept} and printed above" if kept is not None
             else "printed above (no fallback file could be written either)")
    raise type(error)(f"{error.message}; {lost} is not lost: {where}", hint=hint)
