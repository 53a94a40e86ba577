"""The jog on a real arm (``pytest --port /dev/ttyUSB0``; skipped without ``--port``).

Hardware-safe: one small step back and one forward at 10 °/s, from wherever the arm is; the
arm is left holding. The calibration is ``SERVOKIN_TEST_CALIBRATION`` (default the thesis arm
on XL430 servos). Also runs on the simulator: ``--port 'sim://?protocol=dxl2'``.
"""

from __future__ import annotations

import argparse
import math
import os

import pytest

from servokin.cli.session import open_controller
from servokin.tui.session import JogSession


@pytest.mark.hardware
def test_a_small_step_back_and_forth_then_holding(hardware_port):
    calibration = os.environ.get("SERVOKIN_TEST_CALIBRATION",
                                 "calibration/thesis-arm-xl430.toml")
    args = argparse.Namespace(port=hardware_port, arm="calibration/thesis-arm.toml",
                              calibration=calibration)
    controller = open_controller(args, speed_deg_s=10.0)
    session = JogSession(controller)
    step = session.step / 2
    session.step = step
    with session:
        start = session.target
        for direction in ("back", "forward"):
            session.nudge(direction)
            if not session.last.converged:
                pytest.skip(f"a step {direction} from this pose is out of reach: "
                            f"{session.message}")
            assert session.mover.wait_idle(30.0)
            snap = session.snapshot()
            assert snap.bus.move == "arrived" and snap.bus.errors == 0, snap.bus.last_error
            assert math.dist(snap.tip, snap.target) < 2 * controller.arm.tolerance
        assert session.target == pytest.approx(start)
    assert session.left_state == "holding its position" and not controller.bus.is_open
