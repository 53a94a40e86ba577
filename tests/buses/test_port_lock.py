"""One owner per port: a second process on a device in use gets a clear error naming the
first (pid, command line), exit code 3, and nothing is sent; a killed owner never leaves a
lock behind. Two real processes on a ``servokin sim-port`` pty."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys

import pytest

from servokin.buses import ports
from servokin.errors import EXIT_HARDWARE, PortBusyError

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="pseudo-terminals and /proc/locks are Linux's")

CALIBRATION = "calibration/thesis-arm-xl430.toml"
OWNER = ("import sys, time\n"
         "from servokin.buses.factory import open_bus\n"
         "bus = open_bus(sys.argv[1], 'dxl2', latency_ms=50)\n"
         "print('owner ready', flush=True)\n"
         "time.sleep(60)\n")


@contextlib.contextmanager
def sim_port():
    proc = subprocess.Popen([sys.executable, "-m", "servokin", "sim-port", "--protocol", "dxl2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/"), proc.stderr.read() if proc.poll() else path
        yield proc, path
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate(timeout=10)


def transactions_served(proc) -> int:
    """Stop the sim-port; the transactions it served, from its summary line."""
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=10)
    line = next(l for l in err.splitlines() if "transactions" in l)
    return int(line.split("stopped; ")[1].split(" transactions")[0])


def servokin(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "servokin", *args], capture_output=True,
                          text=True, timeout=60)


def test_a_second_process_is_refused_naming_the_owner_and_sends_nothing():
    with sim_port() as (sim, path):
        owner = subprocess.Popen([sys.executable, "-c", OWNER, path], stdout=subprocess.PIPE,
                                 text=True)
        try:
            assert owner.stdout.readline().strip() == "owner ready"
            second = servokin("--port", path, "--calibration", CALIBRATION, "status")
        finally:
            owner.kill()
            owner.communicate(timeout=10)
        assert second.returncode == EXIT_HARDWARE
        assert f"pid {owner.pid}" in second.stderr and "open_bus" in second.stderr
        assert "in use" in second.stderr and "Traceback" not in second.stderr
        assert transactions_served(sim) == 0       # the owner sent nothing, nor did the second


def test_a_killed_owner_leaves_no_lock_behind():
    with sim_port() as (sim, path):
        owner = subprocess.Popen([sys.executable, "-c", OWNER, path], stdout=subprocess.PIPE,
                                 text=True)
        assert owner.stdout.readline().strip() == "owner ready"
        owner.send_signal(signal.SIGKILL)
        owner.communicate(timeout=10)
        after = servokin("--port", path, "--calibration", CALIBRATION, "status", "--json")
        assert after.returncode == 0, after.stderr
        assert transactions_served(sim) > 0


def test_open_port_raises_port_busy_within_one_process_too(tmp_path):
    master, slave = os.openpty()
    try:
        path = os.ttyname(slave)
        first = ports.open_port(path, 115200)
        try:
            with pytest.raises(PortBusyError) as caught:
                ports.open_port(path, 115200)
            assert "open twice" in str(caught.value)
        finally:
            first.close()
        ports.open_port(path, 115200).close()      # free again once closed
    finally:
        os.close(master)
        os.close(slave)


def test_urls_are_not_locked():
    # sim:// and other URLs name no device: two opens of one named bus are allowed
    first = ports.open_port("sim://?protocol=dxl2")
    second = ports.open_port("sim://?protocol=dxl2")
    first.close()
    second.close()


@pytest.mark.parametrize("wrap", ["spy://{}", "spy://{}?file=/dev/null", "alt://{}",
                                  "alt://{}?class=PosixPollSerial"])
def test_a_url_that_wraps_a_held_device_is_refused_naming_the_owner(wrap):
    with sim_port() as (sim, path):
        owner = subprocess.Popen([sys.executable, "-c", OWNER, path], stdout=subprocess.PIPE,
                                 text=True)
        try:
            assert owner.stdout.readline().strip() == "owner ready"
            second = servokin("--port", wrap.format(path), "--calibration", CALIBRATION,
                              "torque", "on")
        finally:
            owner.kill()
            owner.communicate(timeout=10)
        assert second.returncode == EXIT_HARDWARE, second.stdout + second.stderr
        assert f"pid {owner.pid}" in second.stderr and "in use" in second.stderr
        assert transactions_served(sim) == 0


def test_a_held_device_refuses_its_wrapping_url_in_the_same_process_too():
    with sim_port() as (_, path):
        first = ports.open_port(path)
        try:
            with pytest.raises(PortBusyError) as caught:
                ports.open_port(f"spy://{path}")
            assert path in str(caught.value) and "open twice" in str(caught.value)
        finally:
            first.close()
        ports.open_port(f"spy://{path}").close()          # free again


def test_hwgrep_resolves_to_the_device_it_finds(monkeypatch):
    from serial.tools import list_ports

    found = [("/dev/ttyUSB3", "FT232R", "USB VID:PID=0403:6001 SER=A1"),
             ("/dev/ttyUSB1", "FT232R", "USB VID:PID=0403:6001 SER=A2")]
    monkeypatch.setattr(list_ports, "grep", lambda regexp: iter(found))
    assert ports.local_device("hwgrep://0403:6001") == "/dev/ttyUSB1"
    assert ports.local_device("hwgrep://0403:6001&n=2") == "/dev/ttyUSB3"
    assert ports.local_device("spy:///dev/ttyACM0?color") == "/dev/ttyACM0"
    assert ports.local_device("socket://localhost:4000") is None
    assert ports.local_device("sim://?protocol=dxl2") is None
