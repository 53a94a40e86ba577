"""The thesis arm on the mock bus in simulated time, and a helper to run the CLI."""

from __future__ import annotations

import json

import pytest

from servokin.arm import ArmController
from servokin.buses import tables
from servokin.buses.mock import MockBus
from servokin.calibration import load_calibration
from servokin.cli import main
from servokin.kinematics import load_arm
from servokin.sim.bus import SimBus
from servokin.sim.servo import ManualClock, SimServo


@pytest.fixture
def thesis():
    return load_arm("calibration/thesis-arm.toml")


@pytest.fixture
def calibration(thesis):
    return load_calibration("calibration/thesis-arm-xl430.toml", thesis)


@pytest.fixture
def controller(thesis, calibration):
    clock = ManualClock(100.0)
    servos = [SimServo(tables.model(j.model), j.servo_id, clock=clock, baud=calibration.baud,
                       position=j.angle_to_ticks(rest).ticks)
              for j, rest in zip(calibration.joints, thesis.rest_deg)]
    sim = SimBus(calibration.protocol, servos, host_baud=calibration.baud)
    bus = MockBus(protocol=calibration.protocol, baud=calibration.baud, sim_bus=sim,
                  models={j.servo_id: j.model for j in calibration.joints}).open()
    ctl = ArmController(thesis, calibration, bus, clock=clock,
                        sleep=clock.advance)
    ctl.connect()
    yield ctl
    ctl.close()


@pytest.fixture
def run_cli(capsys):
    """Run ``servokin ARGS``; returns (exit code, stdout, stderr)."""

    def run(*argv):
        code = main(list(argv))
        out, err = capsys.readouterr()
        return code, out, err

    return run


def json_lines(text: str) -> list[dict]:
    return [json.loads(line) for line in text.splitlines() if line.strip()]
