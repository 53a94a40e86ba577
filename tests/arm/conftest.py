"""A thesis arm on the mock bus, running in simulated time (moves take no wall time)."""

from __future__ import annotations

import pytest

from servokin.arm import ArmController
from servokin.buses import tables
from servokin.buses.mock import MockBus
from servokin.calibration import load_calibration
from servokin.kinematics import load_arm
from servokin.sim.bus import SimBus
from servokin.sim.servo import ManualClock, SimServo


@pytest.fixture
def clock():
    return ManualClock(1000.0)


@pytest.fixture
def thesis():
    return load_arm("calibration/thesis-arm.toml")


@pytest.fixture(params=["calibration/thesis-arm-xl430.toml", "calibration/thesis-arm-sts3215.toml"],
                ids=["xl430", "sts3215"])
def calibration(request, thesis):
    return load_calibration(request.param, thesis)


@pytest.fixture
def sim(calibration, clock):
    """The simulated servos, at the arm's rest pose."""
    servos = []
    for joint in calibration.joints:
        rest = joint.angle_to_ticks(0.0).ticks
        servos.append(SimServo(tables.model(joint.model), joint.servo_id, clock=clock,
                               baud=calibration.baud, position=rest))
    return SimBus(calibration.protocol, servos, host_baud=calibration.baud)


@pytest.fixture
def controller(thesis, calibration, sim, clock):
    bus = MockBus(protocol=calibration.protocol, baud=calibration.baud, sim_bus=sim,
                  models={j.servo_id: j.model for j in calibration.joints}).open()
    ctl = ArmController(thesis, calibration, bus, clock=clock, sleep=clock.advance)
    ctl.connect()
    yield ctl
    ctl.close()
