"""The jog's arrow keys move along the directions the arm file gives (its ``axes``): on the
SO-100-like arm (z up) ↑ raises the hand instead of moving it sideways."""

from __future__ import annotations

import pytest

from helpers import make_controller, make_sim
from servokin.calibration import load_calibration
from servokin.errors import ConfigError
from servokin.kinematics import load_arm
from servokin.kinematics.description import parse_arm
from servokin.tui.session import THESIS_AXES, Axes, JogSession


@pytest.fixture
def so100(clock):
    arm = load_arm("calibration/so100-arm.toml")
    calibration = load_calibration("calibration/so100-arm-sts3215.toml", arm)
    sim = make_sim(calibration, clock, arm.rest_deg)
    ctl = make_controller(arm, calibration, sim, clock)
    yield ctl
    ctl.close()


def test_up_is_the_arm_files_up(so100):
    with JogSession(so100, step=5.0) as session:
        assert session.axes == Axes.parse("+z,+y,+x")
        before = session.target
        session.toggle_track()              # move the target only
        session.nudge("up")
        after = session.target
    assert after[2] == pytest.approx(before[2] + 5.0)
    assert after[:2] == pytest.approx(before[:2])


def test_an_arm_without_axes_gets_the_thesis_directions(thesis):
    assert Axes.for_arm(thesis) == Axes.parse("+y,+x,+z") == THESIS_AXES


@pytest.mark.parametrize("value", ["+z,+z,+x", "up,left,forward", "+z,+y", 3, "++z,+y,+x"])
def test_bad_axes_in_an_arm_file_name_the_field(value):
    data = {"units": "mm", "tolerance": 1, "axes": value,
            "joints": [{"name": "j", "axis": [0, 0, 1], "limits_deg": [-90, 90]}],
            "tips": [{"name": "t", "parent": "j", "origin": [1, 0, 0]}]}
    with pytest.raises(ConfigError, match="axes"):
        parse_arm(data, "arm.toml")
