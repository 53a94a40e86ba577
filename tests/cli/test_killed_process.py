"""After ``kill -9`` of a ``servokin play`` (its servos' Bus_Watchdog armed, then left to
expire: they stop and refuse goals), the next ``servokin joints`` on the same port clears the
watchdog, says so, and moves the arm. Real processes on a ``servokin sim-port`` pty."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

from servokin.buses.factory import open_bus

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not sys.platform.startswith("linux"),
                                 reason="pseudo-terminals as used here are Linux-only")]

SERVOKIN = [sys.executable, "-m", "servokin"]


def _sim_port():
    proc = subprocess.Popen([*SERVOKIN, "sim-port", "--protocol", "dxl2", "--arm",
                             "thesis-arm.toml"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    path = proc.stdout.readline().strip()
    assert path.startswith("/dev/"), proc.stderr.read() if proc.poll() is not None else path
    return proc, path


def _playing(path: str):
    """``servokin play --loop`` on ``path``, once it has printed its first line."""
    play = subprocess.Popen([*SERVOKIN, "--port", path, "play",
                             "thesis-arm-walk.keyframes.toml", "--loop"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = play.stdout.readline()
    assert first.startswith("servokin play:"), (first, play.stderr.read())
    return play


def test_joints_moves_the_arm_after_play_was_killed(tmp_path):
    sim, path = _sim_port()
    try:
        play = _playing(path)
        time.sleep(1.5)
        play.send_signal(signal.SIGKILL)
        play.wait(timeout=10)
        time.sleep(1.5)                       # its watchdog (0.8 s) expires meanwhile
        bus = open_bus(path, "dxl2", models={i: "XL430-W250" for i in (1, 2, 3)})
        try:
            assert [bus.read(i, "Bus_Watchdog") for i in (1, 2, 3)] == [-1, -1, -1]
        finally:
            bus.close()
        done = subprocess.run([*SERVOKIN, "--port", path, "joints", "0", "0", "10"],
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, done.stdout + done.stderr
        assert "arrived" in done.stdout
        assert "Bus_Watchdog" in done.stderr and "cleared" in done.stderr
        bus = open_bus(path, "dxl2", models={i: "XL430-W250" for i in (1, 2, 3)})
        try:
            assert [bus.read(i, "Bus_Watchdog") for i in (1, 2, 3)] == [0, 0, 0]
            # elbow at 10 degrees is tick 1138 in the thesis arm's XL430 calibration
            assert abs(bus.read(3, "Present_Position") - 1138) <= 3
        finally:
            bus.close()
    finally:
        sim.send_signal(signal.SIGTERM)
        sim.communicate(timeout=10)
