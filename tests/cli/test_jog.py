"""``servokin jog`` as a user runs it: the real command in a pseudo-terminal, keys typed."""

from __future__ import annotations

import json
import os
import re
import select
import signal
import subprocess
import sys
import time

import pytest

pty = pytest.importorskip("pty")   # POSIX only
import fcntl  # noqa: E402
import struct  # noqa: E402
import termios  # noqa: E402

UP, LEFT, PAGE_DOWN, CTRL_C, ESC = b"\x1b[A", b"\x1b[D", b"\x1b[6~", b"\x03", b"\x1b"
_ESCAPES = re.compile(rb"\x1b\[[0-9;?<>=$]*[A-Za-z~]|\x1b\][^\x07]*\x07|\x1b[()][A-Z0-9]|\x1b[=>]")


class Terminal:
    """``servokin ARGS`` on a 130x45 pseudo-terminal."""

    def __init__(self, *args: str) -> None:
        self.pid, self.fd = pty.fork()
        if self.pid == 0:  # the child: size its terminal (before anyone reads it), be servokin
            fcntl.ioctl(0, termios.TIOCSWINSZ, struct.pack("HHHH", 45, 130, 0, 0))
            os.environ.update(TERM="xterm-256color", COLUMNS="130", LINES="45")
            os.execv(sys.executable, [sys.executable, "-m", "servokin", *args])
        self.raw = b""
        self.code: int | None = None

    def text(self) -> str:
        return _ESCAPES.sub(b"", self.raw).decode(errors="replace")

    def read_until(self, words: str, timeout_s: float = 30.0) -> bool:
        deadline = time.monotonic() + timeout_s
        while words not in self.text():
            if time.monotonic() > deadline or not self._read(0.05):
                return words in self.text()
        return True

    def _read(self, wait_s: float) -> bool:
        ready, _, _ = select.select([self.fd], [], [], wait_s)
        if ready:
            try:
                data = os.read(self.fd, 65536)
            except OSError:      # the child ended and closed its side
                return False
            if not data:
                return False
            self.raw += data
        return True

    def type(self, *keys: bytes, pause_s: float = 0.1) -> None:
        for key in keys:
            os.write(self.fd, key)
            time.sleep(pause_s)

    def type_and_wait_for_the_move(self, *keys: bytes) -> None:
        """Type keys in one burst (so only the last key's move can arrive), then wait until
        the screen, drawn anew, says the move arrived."""
        self.raw = b""
        self.type(b"".join(keys))
        assert self.read_until("move: arrived", 30.0), self.text()[-2000:]

    def wait(self, timeout_s: float = 30.0) -> int:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self._read(0.05)
            done, status = os.waitpid(self.pid, os.WNOHANG)
            if done:
                while self._read(0.05):
                    pass
                self.code = os.waitstatus_to_exitcode(status)
                return self.code
        os.kill(self.pid, 9)
        os.waitpid(self.pid, 0)
        raise AssertionError("servokin jog did not exit:\n" + self.text()[-2000:])


@pytest.fixture
def terminal():
    made = []

    def start(*args):
        made.append(Terminal(*args))
        return made[-1]

    yield start
    for term in made:
        if term.code is None:
            os.kill(term.pid, 9)
            os.waitpid(term.pid, 0)
        os.close(term.fd)


def _summary(text: str) -> dict:
    # the one line after the full screen is gone (the screen's last line has no newline)
    start = text.rfind('{"target"')
    assert start >= 0, "no JSON summary after the jog:\n" + text[-2000:]
    return json.loads(text[start:].splitlines()[0])


def test_keys_then_q_move_the_arm_and_print_the_summary(terminal):
    term = terminal("jog", "--json", "--speed", "120")
    assert term.read_until("q or Esc quits"), term.text()[-2000:]
    assert "torque on" in term.text() and "mock://" in term.text()
    # the arm starts straight out: back first, then room
    term.type_and_wait_for_the_move(PAGE_DOWN, UP, LEFT)
    term.type(b"q")
    assert term.wait() == 0
    summary = _summary(term.text())
    assert summary["target"] == pytest.approx([1.3, 6.5, 2.9])
    assert summary["tip"] == pytest.approx(summary["target"], abs=0.02)
    assert summary["moves"] >= 1 and summary["bus_errors"] == 0
    assert summary["left"] == "holding its position" and summary["port"] == "mock://"


# every way out: (the key typed, or the signal sent from outside), exit code
WAYS_OUT = [("esc", ESC, None, 0), ("ctrl-c", CTRL_C, None, 130),
            ("sigint", None, signal.SIGINT, 130), ("sigterm", None, signal.SIGTERM, 143),
            ("sighup", None, signal.SIGHUP, 129)]


@pytest.mark.parametrize("key,signal_number,code", [w[1:] for w in WAYS_OUT],
                         ids=[w[0] for w in WAYS_OUT])
def test_every_way_out_leaves_the_arm_holding_and_the_port_closed(terminal, key,
                                                                   signal_number, code):
    term = terminal("jog", "--speed", "120")
    assert term.read_until("q or Esc quits"), term.text()[-2000:]
    term.type_and_wait_for_the_move(PAGE_DOWN)
    if key is not None:
        term.type(key, pause_s=0.3)   # a lone Esc is told from an escape sequence by a pause
    else:
        os.kill(term.pid, signal_number)
    assert term.wait() == code
    assert "1 move finished; the arm is left holding its position; mock:// closed" in term.text()


def test_torque_off_leaves_it_limp(terminal):
    term = terminal("jog", "--json", "--torque-off")
    assert term.read_until("q or Esc quits"), term.text()[-2000:]
    term.type(b"q")
    assert term.wait() == 0
    assert _summary(term.text())["left"] == "torque off"


def test_without_a_terminal_it_says_so_and_exits_2():
    done = subprocess.run([sys.executable, "-m", "servokin", "jog"], capture_output=True,
                          text=True, stdin=subprocess.DEVNULL, timeout=60)
    assert done.returncode == 2
    assert "needs a terminal" in done.stderr and done.stderr.count("\n") == 1


def test_plot_without_a_display_fails_before_the_port_opens(terminal, monkeypatch):
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM"):
        monkeypatch.delenv(name, raising=False)
    term = terminal("jog", "--plot")
    assert term.wait() == 2
    assert "--plot: there is no display" in term.text() and "without --plot" in term.text()


def test_plot_opens_the_live_plot_and_its_keys_reach_it(terminal, monkeypatch):
    pytest.importorskip("pyqtgraph")
    pytest.importorskip("PySide6")
    monkeypatch.setenv("QT_QPA_PLATFORM", "offscreen")   # a window, drawn without a display
    term = terminal("jog", "--plot", "--json")
    assert term.read_until("q or Esc quits", timeout_s=60), term.text()[-2000:]
    assert "plot: open" in term.text()
    term.type(b"a", b"z")
    assert term.read_until("plot zoomed in (x1.25)"), term.text()[-2000:]
    term.type(b"q")
    assert term.wait() == 0
    assert _summary(term.text())["left"] == "holding its position"


@pytest.mark.parametrize("args,words", [
    (["--step", "0"], "--step: must be a positive number"),
    (["--speed", "500"], "--speed: the speed must be from 0.1 to 360 degrees per second"),
    (["--axes", "+y,+y,+z"], "--axes: '+y,+y,+z' is not three different axes"),
    (["--solver", "dls"], "invalid choice: 'dls'"),
], ids=["step", "speed", "axes", "solver"])
def test_bad_options_are_one_clear_error_before_anything_opens(args, words):
    done = subprocess.run([sys.executable, "-m", "servokin", "jog", *args],
                          capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=60)
    assert done.returncode == 2 and words in done.stderr, done.stderr


def test_a_lost_port_ends_the_jog_with_exit_code_3_and_what_is_known(terminal):
    # the simulated adapter vanishes after 60 transactions: during the first moves
    term = terminal("--port", "sim://jog-lost?unplug-after=60", "jog", "--json",
                    "--speed", "120")
    assert term.read_until("q or Esc quits"), term.text()[-2000:]
    term.type(PAGE_DOWN, UP, LEFT, UP)
    assert term.read_until("DISCONNECTED"), term.text()[-2000:]
    term.type(b"q")
    assert term.wait() == 3
    text = term.text()
    summary = _summary(text)
    assert summary["left"].startswith("unknown") and summary["bus_errors"] >= 1
    assert "the jog lost sim://jog-lost" in text
