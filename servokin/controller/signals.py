"""Signals that stop a program that drives the arm, and a clean-up they cannot cut short.

A stop signal (Ctrl-C's SIGINT, ``kill``'s SIGTERM, a closed terminal's SIGHUP, Ctrl-\\'s
SIGQUIT) ends a command the way Ctrl-C does: :class:`Interrupted` (a ``KeyboardInterrupt``)
unwinds to the clean-up, which leaves the arm in its defined state, and the exit code says
which signal it was (:data:`EXIT_CODES`). The e-stop signal (SIGUSR1, sent by ``servokin stop``
or ``servokin torque off`` from another terminal to the process that holds the port) is one
more: the holder acknowledges it at once (:func:`acknowledge`), the clean-up then turns the
torque off whatever the command was asked to leave (:func:`emergency_stop_requested`), and it
exits with :data:`~servokin.errors.EXIT_EMERGENCY_STOP`.

While the clean-up runs (:func:`holding`, which :meth:`ArmController.close
<servokin.controller.ArmController.close>` enters), further stop signals are held back: the
first one says on the screen that the arm is being left safe, and the third signal in all
abandons the clean-up (:class:`CleanupAbandoned`), saying that the arm's state is then unknown.
After a stop signal has begun the unwinding, later ones are held back the same way even
before the clean-up starts, so that none cuts it short.

The state here is the process's own, as signals are: one :class:`SignalPolicy`, :data:`POLICY`,
installed by the command line (:meth:`SignalPolicy.installed`); without it, :func:`holding`
holds the signals back for the length of the clean-up and delivers them after.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import tempfile
import threading
from pathlib import Path
from typing import Callable, Iterator

from ..errors import (EXIT_EMERGENCY_STOP, EXIT_HANGUP, EXIT_INTERRUPTED, EXIT_QUIT,
                      EXIT_TERMINATED)

#: stop signals and the exit code of each (128 + the signal's number, as a shell reports)
EXIT_CODES = {"SIGINT": EXIT_INTERRUPTED, "SIGTERM": EXIT_TERMINATED, "SIGHUP": EXIT_HANGUP,
              "SIGQUIT": EXIT_QUIT, "SIGUSR1": EXIT_EMERGENCY_STOP}
#: what each is, in the words printed at exit
WORDS = {"SIGINT": "interrupted", "SIGTERM": "terminated (SIGTERM)",
         "SIGHUP": "hung up (SIGHUP: the terminal closed)", "SIGQUIT": "quit (SIGQUIT)",
         "SIGUSR1": "emergency stop"}
#: the signal another process sends for an e-stop
ESTOP_SIGNAL = "SIGUSR1"
#: the signal that abandons a clean-up is the third stop signal in all
ABANDON_AFTER = 3

Notify = Callable[[str], None]


def _say(text: str) -> None:
    try:
        print(f"servokin: {text}", file=sys.stderr, flush=True)
    except (OSError, ValueError):          # a closed terminal (SIGHUP): nobody to tell
        pass


def signal_numbers() -> dict[int, str]:
    """The stop signals this system has, number -> name."""
    return {int(getattr(signal, name)): name for name in EXIT_CODES if hasattr(signal, name)}


class Interrupted(KeyboardInterrupt):
    """A stop signal arrived: ``name`` (``"SIGTERM"``), ``exit_code`` (143)."""

    def __init__(self, name: str = "SIGINT") -> None:
        super().__init__(name)
        self.name = name
        self.exit_code = EXIT_CODES.get(name, EXIT_INTERRUPTED)

    @property
    def words(self) -> str:
        return WORDS.get(self.name, self.name)


class EmergencyStop(Interrupted):
    """Another process asked for an e-stop: torque off at once, then exit."""

    def __init__(self) -> None:
        super().__init__(ESTOP_SIGNAL)


class CleanupAbandoned(Interrupted):
    """The third stop signal abandoned the clean-up: the arm's state is unknown."""


def ack_path(pid: int | None = None) -> Path:
    """Where the process ``pid`` (default this one) acknowledges an e-stop: a file in this
    user's runtime folder (``$XDG_RUNTIME_DIR``, else the temporary folder), which only this
    user can write to."""
    base = os.environ.get("XDG_RUNTIME_DIR") or tempfile.gettempdir()
    uid = os.getuid() if hasattr(os, "getuid") else 0
    folder = Path(base) / f"servokin-{uid}"
    return folder / f"estop-{os.getpid() if pid is None else pid}.ack"


def acknowledge() -> None:
    """Say to the process that asked for the e-stop that this one got it (at once, from the
    signal handler): the file :func:`ack_path` holds this pid."""
    path = ack_path()
    try:
        path.parent.mkdir(mode=0o700, exist_ok=True)
        path.write_text(f"{os.getpid()}\n", encoding="ascii")
    except OSError:
        pass                               # the asker then waits, and stops it itself


class SignalPolicy:
    """What stop signals do in this process: see the module docstring."""

    def __init__(self) -> None:
        self.installed_now = False
        #: the stop signals received since the policy was installed, by name, in order
        self.received: list[str] = []
        self.estop = False
        self._stopping = False        # a stop signal began the unwinding
        self._holding = 0             # clean-ups running
        self._held: list[str] = []    # signals held back during the clean-up
        self.notify: Notify = _say

    # -- the handler ---------------------------------------------------------------------

    def handle(self, signum: int, frame: object = None) -> None:
        """A stop signal: the first raises :class:`Interrupted`; during the unwinding and the
        clean-up they are held back, and the third one abandons it."""
        name = signal_numbers().get(signum, "SIGINT")
        self.received.append(name)
        if name == ESTOP_SIGNAL:
            self.estop = True
            acknowledge()
        if self._holding or self._stopping:
            self._held.append(name)
            count = len(self.received)
            if count >= ABANDON_AFTER:
                self.notify("the clean-up was abandoned (a third signal): the arm's torque "
                            "and goals are as the clean-up left them, unknown")
                raise CleanupAbandoned(name)
            if count == 1 or len(self._held) == 1:
                what = ("emergency stop asked: turning the torque off" if name == ESTOP_SIGNAL
                        else "stopping: the arm is being left in a safe state")
                self.notify(f"{what}; a {'third' if count == 2 else 'further'} signal "
                            "abandons the clean-up (the arm's state is then unknown)")
            return
        self._stopping = True
        raise EmergencyStop() if name == ESTOP_SIGNAL else Interrupted(name)

    # -- installing it -----------------------------------------------------------------------

    @contextlib.contextmanager
    def installed(self, *, quiet_after_stop: bool = False) -> Iterator["SignalPolicy"]:
        """The policy in force for the block (the main thread only; elsewhere nothing
        changes), the previous handlers put back after. With ``quiet_after_stop`` (the
        program itself, about to exit), once a stop signal came the stop signals are
        ignored instead: one more arriving while the process exits must not kill it with
        another exit code than the clean-up earned."""
        if threading.current_thread() is not threading.main_thread():
            yield self
            return
        self.received, self._held, self.estop, self._stopping = [], [], False, False
        previous = {}
        for number in signal_numbers():
            try:
                previous[number] = signal.signal(number, self.handle)
            except (ValueError, OSError):
                continue
        self.installed_now = True
        try:
            yield self
        finally:
            self.installed_now = False
            quiet = quiet_after_stop and bool(self.received)
            for number, handler in previous.items():
                signal.signal(number, signal.SIG_IGN if quiet else handler)

    # -- the clean-up ---------------------------------------------------------------------

    @contextlib.contextmanager
    def holding(self) -> Iterator[None]:
        """Hold stop signals back for the block (the clean-up): they are counted, the first
        says so on the screen, the third abandons it. After the block, a signal held back
        is raised (unless the block raised already). Without the policy installed, the
        previous handlers are put back and the held signals delivered to them."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        temporary = {}
        if not self.installed_now:
            self._held = []
            for number in signal_numbers():
                try:
                    temporary[number] = signal.signal(number, self._hold_only)
                except (ValueError, OSError):
                    continue
        self._holding += 1
        failed = False
        try:
            yield
        except BaseException:
            failed = True
            raise
        finally:
            self._holding -= 1
            for number, handler in temporary.items():
                signal.signal(number, handler)
            held, self._held = (self._held, []) if not self._holding else ([], self._held)
            if not failed and held:
                if temporary:
                    for name in held[:1]:
                        signal.raise_signal(getattr(signal, name))
                elif not self._stopping:
                    self._stopping = True
                    raise EmergencyStop() if held[0] == ESTOP_SIGNAL else Interrupted(held[0])

    def _hold_only(self, signum: int, frame: object = None) -> None:
        name = signal_numbers().get(signum, "SIGINT")
        if name == ESTOP_SIGNAL:
            self.estop = True
            acknowledge()
        self._held.append(name)
        if len(self._held) >= ABANDON_AFTER:
            self.notify("the clean-up was abandoned (a third signal): the arm's state is "
                        "unknown")
            raise CleanupAbandoned(name)
        if len(self._held) == 1:
            self.notify("stopping: the arm is being left in a safe state; a third signal "
                        "abandons the clean-up")


#: the process's policy
POLICY = SignalPolicy()


def holding() -> contextlib.AbstractContextManager[None]:
    """:meth:`SignalPolicy.holding` of :data:`POLICY`."""
    return POLICY.holding()


def emergency_stop_requested() -> bool:
    """Whether another process asked this one for an e-stop (SIGUSR1): the clean-up turns
    the torque off, whatever it was asked to leave."""
    return POLICY.estop


def note_emergency_stop() -> None:
    """An e-stop arrived by another route than :meth:`SignalPolicy.handle` (an event loop's
    own signal handler, as the jog screen's): acknowledged and noted the same way."""
    POLICY.estop = True
    acknowledge()
