"""The thesis arm on the mock bus in simulated time, a "true" calibration of the simulated arm
that differs from the file the controller was opened with, and a simulated hand that knows the
truth, so that the wizard has something real to measure. Imported by the wizard's tests only."""

from __future__ import annotations

import pytest

from helpers import THESIS_XL430, make_controller, make_sim
from servokin.calibration import Calibration, JointCalibration, load_calibration
from servokin.sim.servo import ManualClock
from servokin.workflows.simulated_hand import SimulatedHand


@pytest.fixture
def template(thesis):
    return load_calibration(THESIS_XL430, thesis)


@pytest.fixture
def truth(template):
    """How the simulated servos really sit on the arm (not what the template says)."""
    values = {"shoulder_ud": (2100, -1, 1100, 3000),
              "shoulder_lr": (1990, 1, 950, 3050),
              "elbow": (900, 1, 880, 2600)}
    joints = tuple(JointCalibration(joint=j.joint, servo_id=j.servo_id, model=j.model,
                                    zero_tick=values[j.joint][0], direction=values[j.joint][1],
                                    min_tick=values[j.joint][2], max_tick=values[j.joint][3])
                   for j in template.joints)
    return Calibration(joints=joints, protocol=template.protocol, baud=template.baud)


@pytest.fixture
def clock():
    return ManualClock(50.0)


@pytest.fixture
def sim(template, clock):
    return make_sim(template, clock, start_ticks=[1500 + 100 * k
                                                  for k in range(len(template.joints))])


@pytest.fixture
def controller(thesis, template, sim, clock):
    ctl = make_controller(thesis, template, sim, clock, torque_off_on_exit=True)
    ctl.enable()          # as a user's arm often is: holding, before the wizard starts
    yield ctl
    ctl.close()


@pytest.fixture
def hand(sim, truth, clock):
    return SimulatedHand(sim, truth, clock=clock, sleep=clock.advance)
