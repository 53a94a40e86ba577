"""SIGTERM before a move has started (while the program loads, while it connects) ends the
command as "terminated", exit 143, and --torque-off still leaves the torque off."""

from __future__ import annotations

import os
import signal
import time

import servokin.cli as cli
from servokin.buses.factory import open_bus
from servokin.cli import main
from servokin.controller import ArmController


def _sigterm_here(*args, **kwargs):
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(5)                       # the handler interrupts this
    raise AssertionError("SIGTERM did not arrive")


def test_sigterm_while_loading_says_terminated(monkeypatch, capsys):
    monkeypatch.setattr(cli, "build_parser", _sigterm_here)
    assert main(["move", "2", "5.5", "2"]) == 143
    err = capsys.readouterr().err
    assert "terminated" in err and "interrupted" not in err


def test_sigterm_while_connecting_still_turns_the_torque_off(monkeypatch, capsys):
    port = "sim://early-sigterm?protocol=dxl2"
    assert main(["--port", port, "torque", "on"]) == 0      # an earlier command left it on
    bus = open_bus(port, "dxl2")
    assert [bus.read(i, "Torque_Enable") for i in (1, 2, 3)] == [1, 1, 1]
    bus.close()
    monkeypatch.setattr(ArmController, "present_deg", _sigterm_here)   # the end of connect()
    assert main(["--port", port, "move", "2", "5.5", "2", "--torque-off"]) == 143
    assert "terminated" in capsys.readouterr().err
    bus = open_bus(port, "dxl2")
    try:
        assert [bus.read(i, "Torque_Enable") for i in (1, 2, 3)] == [0, 0, 0]
    finally:
        bus.close()
