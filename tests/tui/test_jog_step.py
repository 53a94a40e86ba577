"""jog --step: a step that walks the target to infinity in two key presses is refused."""

from __future__ import annotations

import pytest

from helpers import THESIS_ARM, THESIS_XL430, make_controller, make_sim
from servokin.calibration import load_calibration
from servokin.errors import UsageError
from servokin.kinematics import load_arm
from servokin.sim.servo import ManualClock
from servokin.tui.session import JogSession, step_ladder


@pytest.fixture
def controller():
    arm = load_arm(THESIS_ARM)
    calibration = load_calibration(THESIS_XL430, arm)
    clock = ManualClock()
    ctl = make_controller(arm, calibration, make_sim(calibration, clock), clock)
    yield ctl
    ctl.close()


@pytest.mark.parametrize("step", [1e308, 1e6])
def test_a_step_above_the_ladder_is_refused(controller, step):
    with pytest.raises(UsageError, match="--step must be at most"):
        JogSession(controller, step=step)


def test_the_top_of_the_ladder_is_still_a_step(controller):
    assert JogSession(controller, step=max(step_ladder())).step == max(step_ladder())
