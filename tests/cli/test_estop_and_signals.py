"""The e-stop and the signals, with real processes on a ``servokin sim-port`` pty: ``servokin
stop`` (and ``torque off``) from a second process makes every servo limp while ``play --loop``
or ``jog`` holds the port (the holder acknowledges and exits 138); two SIGTERMs or Ctrl-Cs
still honour ``--torque-off``; SIGHUP and SIGQUIT are handled like SIGTERM (129, 131)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from servokin.buses.factory import open_bus

from .test_jog import Terminal

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not sys.platform.startswith("linux"),
                                 reason="pseudo-terminals and /proc/locks are Linux's")]

SERVOKIN = [sys.executable, "-m", "servokin"]
WALK = "thesis-arm-walk.keyframes.toml"


@pytest.fixture(scope="module")
def pty_path():
    """One sim-port for the module: the thesis arm's XL430s."""
    sim = subprocess.Popen([*SERVOKIN, "sim-port", "--protocol", "dxl2", "--arm",
                            "thesis-arm.toml"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True)
    path = sim.stdout.readline().strip()
    assert path.startswith("/dev/"), sim.stderr.read() if sim.poll() is not None else path
    yield path
    sim.send_signal(signal.SIGTERM)
    sim.communicate(timeout=10)


def torque(path: str) -> list[int]:
    bus = open_bus(path, "dxl2", models={i: "XL430-W250" for i in (1, 2, 3)})
    try:
        return [bus.read(i, "Torque_Enable") for i in (1, 2, 3)]
    finally:
        bus.close()


def playing(path: str, *extra: str) -> subprocess.Popen:
    play = subprocess.Popen([*SERVOKIN, "--port", path, "play", WALK, "--loop", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = play.stdout.readline()
    assert first.startswith("servokin play:"), (first, play.stderr.read())
    play.stdout.readline()                          # the table's header: the loop is on
    time.sleep(0.5)
    return play


@pytest.mark.parametrize("command", [["stop"], ["torque", "off"]])
def test_a_second_terminal_stops_play_loop_and_every_servo_goes_limp(pty_path, command):
    play = playing(pty_path)
    done = subprocess.run([*SERVOKIN, "--port", pty_path, *command, "--json"],
                          capture_output=True, text=True, timeout=60)
    _, err = play.communicate(timeout=10)
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads(done.stdout)
    assert report["holder_pid"] == play.pid and report["acknowledged_s"] is not None
    assert not report["killed"] and report["limp"] == [1, 2, 3] and report["limp_s"] < 2.0
    assert play.returncode == 138 and "emergency stop" in err
    assert torque(pty_path) == [0, 0, 0]


def test_a_port_held_by_another_program_is_named_and_not_touched(pty_path):
    holder = subprocess.Popen(
        [sys.executable, "-c", "import serial, sys, time\n"
         "s = serial.Serial(sys.argv[1], exclusive=True)\nprint('ready', flush=True)\n"
         "time.sleep(60)\n", pty_path], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "ready"
        done = subprocess.run([*SERVOKIN, "--port", pty_path, "stop"], capture_output=True,
                              text=True, timeout=60)
        assert holder.poll() is None                 # not signalled, not killed
    finally:
        holder.kill()
        holder.communicate(timeout=10)
    assert done.returncode == 3
    assert f"pid {holder.pid}" in done.stderr and "power off" in done.stderr


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_two_signals_still_honour_torque_off(pty_path, sig):
    codes = []
    for gap_s in (0.0, 0.005, 0.02, 0.05):          # the second one at several moments
        play = playing(pty_path, "--torque-off")
        play.send_signal(sig)
        time.sleep(gap_s)
        play.send_signal(sig)
        play.communicate(timeout=20)
        codes.append(play.returncode)
        assert torque(pty_path) == [0, 0, 0], f"torque left on with a gap of {gap_s} s"
    assert set(codes) == {128 + sig}


@pytest.mark.parametrize("sig, code", [(signal.SIGHUP, 129), (signal.SIGQUIT, 131)])
def test_sighup_and_sigquit_clean_up_like_sigterm(pty_path, sig, code):
    play = playing(pty_path, "--torque-off")
    play.send_signal(sig)
    out, err = play.communicate(timeout=20)
    assert play.returncode == code, err
    assert "the arm is left with its torque off" in out
    assert torque(pty_path) == [0, 0, 0]


def test_the_jog_stops_for_an_estop_from_another_terminal(pty_path):
    term = Terminal("--port", pty_path, "jog", "--json")
    try:
        assert term.read_until("q or Esc quits"), term.text()[-2000:]
        done = subprocess.run([*SERVOKIN, "--port", pty_path, "stop", "--json"],
                              capture_output=True, text=True, timeout=60)
        assert term.wait() == 138
    finally:
        if term.code is None:
            os.kill(term.pid, 9)
            os.waitpid(term.pid, 0)
        os.close(term.fd)
    assert done.returncode == 0, done.stdout + done.stderr
    assert json.loads(done.stdout)["acknowledged_s"] is not None
    assert '"left": "torque off' in term.text()
    assert torque(pty_path) == [0, 0, 0]
