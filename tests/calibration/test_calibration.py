"""Angle <-> tick maps and calibration files."""

from __future__ import annotations

import math
import os
from pathlib import Path
from types import SimpleNamespace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from servokin import calibration as cal
from servokin.resources import resolve
from servokin.errors import ConfigError, InvalidTargetError

THESIS = SimpleNamespace(name="thesis", joint_names=("shoulder_ud", "shoulder_lr", "elbow"),
                         limits_deg=((-90.0, 90.0), (-90.0, 90.0), (0.0, 150.0)))
SHIPPED = ("calibration/thesis-arm-xl430.toml", "calibration/thesis-arm-sts3215.toml")


def joint(**changes):
    base = dict(joint="elbow", servo_id=3, model="XL430-W250", zero_tick=1024, direction=1,
                min_tick=990, max_tick=2780, lower_deg=0.0, upper_deg=150.0)
    base.update(changes)
    return cal.JointCalibration(**base)


@pytest.mark.parametrize("path", SHIPPED)
def test_shipped_calibrations_load_and_bind(path):
    c = cal.load_calibration(path, THESIS)
    assert c.ids == (1, 2, 3)
    assert c.joint_names == THESIS.joint_names
    assert c.joint("elbow").angle_range_deg == (0.0, 150.0)


def test_ticks_per_degree_from_the_model():
    assert joint().ticks_per_deg == pytest.approx(4096 / 360)
    ax = cal.JointCalibration(joint="j", servo_id=1, model="AX-12A", zero_tick=512, direction=1,
                              min_tick=0, max_tick=1023)
    assert ax.ticks_per_deg == pytest.approx(1024 / 300)


def test_clamps_to_joint_limits_and_reports_it():
    j = joint()
    assert j.angle_to_ticks(0.0) == cal.TickGoal(1024, False, 0.0)
    over = j.angle_to_ticks(170.0)
    assert over.clamped and over.ticks == round(1024 + 150 * 4096 / 360)
    under = j.angle_to_ticks(-20.0)
    assert under.clamped and under.ticks == 1024


def test_clamps_to_calibrated_range_inside_joint_limits():
    j = joint(min_tick=1100, max_tick=2000)  # narrower than the limits 0..150
    lo, hi = j.angle_range_deg
    assert lo == pytest.approx((1100 - 1024) * 360 / 4096)
    assert j.angle_to_ticks(0.0).ticks == 1100 and j.angle_to_ticks(0.0).clamped
    assert j.angle_to_ticks(150.0).ticks == 2000


def test_reverse_direction():
    j = joint(direction=-1, zero_tick=2048, min_tick=0, max_tick=4095, lower_deg=-90,
              upper_deg=90)
    assert j.angle_to_ticks(45.0).ticks == 2048 - 512
    assert j.ticks_to_angle(2048 - 512) == pytest.approx(45.0)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_angles_are_refused(bad):
    with pytest.raises(InvalidTargetError, match="not a finite number"):
        joint().angle_to_ticks(bad)


def test_a_nan_anywhere_means_no_goals_at_all():
    c = cal.load_calibration(SHIPPED[0], THESIS)
    with pytest.raises(InvalidTargetError):
        c.angles_to_ticks([10.0, math.nan, 20.0])


@settings(max_examples=300, deadline=None)
@given(angle=st.floats(allow_nan=False, allow_infinity=False, width=64),
       zero=st.integers(0, 4095), direction=st.sampled_from([1, -1]),
       lo=st.integers(0, 4000), span=st.integers(64, 4095))
def test_goal_is_always_inside_the_calibrated_range(angle, zero, direction, lo, span):
    hi = min(lo + span, 4095)
    if hi - lo < cal.MIN_RANGE_TICKS:
        return
    try:
        j = joint(zero_tick=zero, direction=direction, min_tick=lo, max_tick=hi,
                  lower_deg=-180.0, upper_deg=180.0)
    except ValueError:
        return  # limits and range do not overlap: refused at load time
    goal = j.angle_to_ticks(angle)
    assert lo <= goal.ticks <= hi
    a, b = j.angle_range_deg
    assert a - 0.5 / j.ticks_per_deg <= goal.angle_deg <= b + 0.5 / j.ticks_per_deg


@settings(max_examples=300, deadline=None)
@given(fraction=st.floats(0.0, 1.0), direction=st.sampled_from([1, -1]),
       model=st.sampled_from(["XL430-W250", "AX-12A", "STS3215"]))
def test_angle_ticks_angle_within_half_a_tick(fraction, direction, model):
    j = cal.JointCalibration(joint="j", servo_id=1, model=model, zero_tick=500,
                             direction=direction, min_tick=10, max_tick=1000)
    lo, hi = j.angle_range_deg
    angle = lo + fraction * (hi - lo)
    goal = j.angle_to_ticks(angle)
    assert not goal.clamped
    assert abs(j.ticks_to_angle(goal.ticks) - angle) <= 0.5 / j.ticks_per_deg + 1e-9
    assert j.angle_to_ticks(j.ticks_to_angle(goal.ticks)).ticks == goal.ticks


@pytest.mark.parametrize("changes, message", [
    (dict(direction=0), "direction must be 1 or -1"),
    (dict(min_tick=3000, max_tick=2000), "must be below max_tick"),
    (dict(min_tick=1000, max_tick=1010), "spans only 10 ticks"),
    (dict(max_tick=5000), "outside the XL430-W250's ticks"),
    (dict(model="XL999"), "unknown servo model"),
    (dict(zero_tick=4000, min_tick=3000, max_tick=3990, direction=1), "do not overlap"),
])
def test_bad_joint_calibrations_are_refused(changes, message):
    with pytest.raises(ValueError, match=message):
        joint(**changes)


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "cal.toml"
    p.write_text(text)
    return p


GOOD = Path(resolve(SHIPPED[0])).read_text()


@pytest.mark.parametrize("edit, field", [
    (lambda t: t.replace('protocol = "dxl2"', 'protocol = "dxl3"'), "protocol"),
    (lambda t: t.replace("baud = 1000000", 'baud = "fast"'), "baud"),
    (lambda t: t.replace("zero_tick = 1024", "zero_tick = \"1024\""), "joints.elbow.zero_tick"),
    (lambda t: t.replace("max_tick = 2780\n", ""), "joints.elbow.max_tick"),
    (lambda t: t.replace("id = 3", "id = 2"), "joints"),
    (lambda t: t.replace("id = 3", "id = 3\nspeed = 4"), "joints.elbow"),
    (lambda t: "colour = 1\n" + t, "colour"),
    (lambda t: t.replace('model = "XL430-W250"', 'model = "AX-12A"', 1), "joints.shoulder_ud"),
    (lambda t: t.replace('model = "XL430-W250"', 'model = "STS3215"', 1), "joints"),
])
def test_file_errors_name_the_file_and_field(tmp_path, edit, field):
    p = write(tmp_path, edit(GOOD))
    with pytest.raises(ConfigError) as info:
        cal.load_calibration(p, THESIS)
    assert info.value.path == str(p)
    assert info.value.field == field
    assert str(p) in str(info.value)


def test_corrupt_toml_is_a_config_error(tmp_path):
    p = write(tmp_path, GOOD[: len(GOOD) // 2] + "\n[[[")
    with pytest.raises(ConfigError, match="not valid TOML"):
        cal.load_calibration(p)


def test_joints_must_match_the_arm(tmp_path):
    p = write(tmp_path, GOOD.replace("[joints.elbow]", "[joints.wrist]"))
    with pytest.raises(ConfigError, match="missing elbow; unknown to the arm: wrist"):
        cal.load_calibration(p, THESIS)


def test_save_round_trips_and_is_atomic(tmp_path, monkeypatch):
    c = cal.load_calibration(SHIPPED[1], THESIS)
    target = tmp_path / "mine.toml"
    cal.save_calibration(c, target, comment="measured today")
    again = cal.load_calibration(target, THESIS)
    assert again.joints == c.joints and again.protocol == "feetech"
    before = target.read_text()

    def crash(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", crash)
    with pytest.raises(KeyboardInterrupt):
        cal.save_calibration(again, target, comment="interrupted")
    assert target.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["mine.toml"]  # no temporary file left
