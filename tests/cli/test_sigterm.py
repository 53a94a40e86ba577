"""SIGTERM (kill) ends a move the way Ctrl-C does: the clean-up runs (torque off with
--torque-off, the port closed) and the exit code is 143."""

from __future__ import annotations

import os
import signal
import threading

from servokin.buses.factory import open_bus
from servokin.cli import main

PORT = "sim://qa-sigterm?protocol=dxl2"  # named: the same servos when opened again


def test_sigterm_mid_move_runs_the_clean_up_and_exits_143(capsys):
    timer = threading.Timer(0.8, os.kill, (os.getpid(), signal.SIGTERM))
    timer.start()
    try:
        # 45 degrees at 5 deg/s: still moving when the signal comes
        code = main(["joints", "10", "0", "45", "--port", PORT, "--speed", "5",
                     "--torque-off"])
    finally:
        timer.cancel()
    assert code == 143
    assert "terminated" in capsys.readouterr().err
    bus = open_bus(PORT, "dxl2")
    try:
        assert [bus.read(i, "Torque_Enable") for i in (1, 2, 3)] == [0, 0, 0]
    finally:
        bus.close()


def test_the_previous_sigterm_handler_is_put_back():
    before = signal.getsignal(signal.SIGTERM)
    main(["fk", "0", "0", "0"])
    assert signal.getsignal(signal.SIGTERM) is before
