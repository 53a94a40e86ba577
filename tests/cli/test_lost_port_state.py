"""After the adapter vanished mid-session the arm's state is reported as unknown, not as
'closed' ("the arm is left closed" read as a state someone chose)."""

from __future__ import annotations

import pytest

from helpers import THESIS_ARM, THESIS_XL430, make_controller, make_sim
from servokin.calibration import load_calibration
from servokin.errors import PortError
from servokin.kinematics import load_arm
from servokin.sim.servo import ManualClock


def test_closing_after_the_port_vanished_says_the_state_is_unknown():
    arm = load_arm(THESIS_ARM)
    calibration = load_calibration(THESIS_XL430, arm)
    clock = ManualClock()
    sim = make_sim(calibration, clock)
    controller = make_controller(arm, calibration, sim, clock)
    controller.enable()
    sim.unplugged = True
    with pytest.raises(PortError):
        controller.move_joints([10, 0, 20])
    state = controller.close()
    assert state.startswith("unknown") and "port was lost" in state


def test_closing_normally_still_holds():
    arm = load_arm(THESIS_ARM)
    calibration = load_calibration(THESIS_XL430, arm)
    clock = ManualClock()
    controller = make_controller(arm, calibration, make_sim(calibration, clock), clock)
    controller.enable()
    assert controller.close() == "holding its position"
