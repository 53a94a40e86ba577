"""No write shifts the frame: ``write`` refuses the items that change what a tick means or
how a servo answers (unless with a calibration shifted to match, or --force, saying what
follows); every connect, ``status`` included, checks the model, the recorded offset and the
settings; a calibration file cannot take a body joint past the arm's limits. Each case of
the issue's item 2, asserted on the simulated servos' own state."""

from __future__ import annotations

import json

import pytest

from helpers import run_cli
from servokin.buses.factory import open_bus
from servokin.calibration import load_calibration
from servokin.errors import ConfigError
from servokin.kinematics import load_arm
from servokin.sim.registry import BUSES

STS = ["--calibration", "thesis-arm-sts3215.toml"]


@pytest.fixture
def port(request):
    """A named sim:// bus of the thesis arm's three XL430s, torque off."""
    name = "frame-" + request.node.name.replace("[", "-").replace("]", "")[:40]
    url = f"sim://{name}?protocol=dxl2"
    open_bus(url, "dxl2").close()
    yield url
    BUSES.remove(name)


def cli(capsys, *argv):
    return run_cli(capsys, argv)


def _servo(url: str, servo_id: int):
    return BUSES.get(url.split("://")[1].split("?")[0]).servo(servo_id)


def test_a_homing_offset_write_is_refused_and_nothing_is_sent(port, capsys):
    code, _, err = cli(capsys, "--port", port, "write", "1", "Homing_Offset", "1000")
    assert code == 2 and "shifted" in err and "--save-calibration" in err and "--force" in err
    assert _servo(port, 1).read("Homing_Offset") == 0


def test_torque_enable_128_on_an_sts3215_is_refused_and_nothing_is_re_zeroed(capsys):
    url = "sim://frame-sts128?protocol=feetech"
    try:
        open_bus(url, "feetech").close()
        servo = _servo(url, 1)
        servo.set_position(3000)
        code, _, err = cli(capsys, "--port", url, *STS, "write", "1", "Torque_Enable", "128")
        assert code == 2 and "re-zeroes" in err
        assert servo.read("Homing_Offset") == 0 and servo.position == 3000
        code, _, err = cli(capsys, "--port", url, *STS, "write", "1", "Torque_Enable", "2")
        assert code == 2 and "not on or off" in err
    finally:
        BUSES.remove("frame-sts128")


@pytest.mark.parametrize("register, value, words", [
    ("Status_Return_Level", "0", "no longer confirms writes"),
    ("Status_Return_Level", "1", "no longer confirms writes"),
    ("Operating_Mode", "1", "no longer moves the servo"),
    ("Drive_Mode", "1", "other way"),
    ("Max_Position_Limit", "3000", "calibrated range"),
    ("Protocol_Type", "1", "another protocol"),
])
def test_items_that_change_how_a_servo_answers_are_refused(port, capsys, register, value,
                                                           words):
    servo = _servo(port, 2)
    before = servo.read(register)
    code, _, err = cli(capsys, "--port", port, "write", "2", register, value)
    assert code == 2 and words in err and "--force" in err
    assert servo.read(register) == before


def test_force_writes_and_the_next_move_names_the_setting(port, capsys):
    code, _, err = cli(capsys, "--port", port, "write", "2", "Operating_Mode", "1", "--force")
    assert code == 0 and "warning" in err and "calibrate again" in err
    assert _servo(port, 2).read("Operating_Mode") == 1
    code, _, err = cli(capsys, "--port", port, "joints", "10", "0", "80")
    # not "left holding its position" after a move that never moved: the mode is named
    assert code == 3 and "not a position mode" in err and "shoulder_lr" in err
    assert all(_servo(port, i).goal == _servo(port, i).position for i in (1, 2, 3))


def test_a_status_return_level_of_0_is_named_not_taken_for_a_cable(port, capsys):
    code, _, err = cli(capsys, "--port", port, "write", "3", "Status_Return_Level", "0",
                       "--force")
    assert _servo(port, 3).status_return_level == 0
    code, _, err = cli(capsys, "--port", port, "joints", "10", "0", "80")
    assert code == 3 and "answers a ping but not a read" in err and "Status_Return_Level" in err


def test_a_homing_offset_with_a_shifted_calibration_keeps_every_angle(port, capsys, tmp_path):
    code, out, _ = cli(capsys, "--port", port, "status", "--json")
    before = {s["id"]: s["position_deg"] for s in json.loads(out)["servos"]}
    new = tmp_path / "shifted.toml"
    code, out, err = cli(capsys, "--port", port, "write", "1", "Homing_Offset", "300",
                         "--save-calibration", str(new))
    assert code == 0, err
    assert _servo(port, 1).read("Homing_Offset") == 300 and "300 ticks" in out
    shifted = load_calibration(new)
    assert shifted.by_id(1).homing_offset == 300
    code, out, err = cli(capsys, "--port", port, "--calibration", str(new), "status", "--json")
    assert code == 0, err
    after = {s["id"]: s["position_deg"] for s in json.loads(out)["servos"]}
    assert after == pytest.approx(before, abs=0.1)
    # and the moves through it keep inside the range, tick for tick, shifted
    code, _, err = cli(capsys, "--port", port, "--calibration", str(new), "joints", "90", "0",
                       "80")
    assert code == 0, err
    joint = shifted.by_id(1)
    assert joint.min_tick <= _servo(port, 1).goal <= joint.max_tick
    assert _servo(port, 1).goal - 300 == load_calibration(
        "thesis-arm-xl430.toml", load_arm("thesis-arm.toml")).joint(
        "shoulder_ud").angle_to_ticks(90).ticks


def _recording_offsets(tmp_path, offset: int = 0):
    """The thesis arm's XL430 calibration with each servo's Homing_Offset recorded."""
    text = open("calibration/thesis-arm-xl430.toml", encoding="utf-8").read()
    text = text.replace("direction =", f"homing_offset = {offset}\ndirection =")
    path = tmp_path / "recorded.toml"
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_an_offset_changed_by_another_tool_stops_status_and_moves(port, capsys, tmp_path):
    recorded = _recording_offsets(tmp_path)
    _servo(port, 2).write("Homing_Offset", 1000)       # another tool re-zeroed it
    code, out, _ = cli(capsys, "--port", port, "--calibration", recorded, "status", "--json")
    rows = {s["id"]: s for s in json.loads(out)["servos"]}
    assert code == 3 and "position_deg" not in rows[2] and "Homing_Offset" in rows[2]["error"]
    assert "position_deg" in rows[1]
    code, _, err = cli(capsys, "--port", port, "--calibration", recorded, "joints", "0", "0",
                       "80")
    assert code == 3 and "Homing_Offset" in err
    assert not any(_servo(port, i).torque for i in (1, 2, 3))     # nothing moved


def test_status_names_a_wrong_model_instead_of_printing_its_angles(capsys):
    url = "sim://frame-model?protocol=dxl2&model=XL430-W250,XL330-M288,XL430-W250"
    try:
        code, out, _ = cli(capsys, "--port", url, "status", "--json")
        rows = {s["id"]: s for s in json.loads(out)["servos"]}
        assert code == 3 and "XL330-M288" in rows[2]["error"] and "position_deg" not in rows[2]
    finally:
        BUSES.remove("frame-model")


def _elbow_with(tmp_path, line: str) -> ConfigError:
    """The error of loading the thesis arm's XL430 calibration with ``line`` added to the
    elbow's table."""
    text = open("calibration/thesis-arm-xl430.toml", encoding="utf-8").read()
    path = tmp_path / "edited.toml"
    path.write_text(text.replace("[joints.elbow]\n", f"[joints.elbow]\n{line}\n"),
                    encoding="utf-8")
    with pytest.raises(ConfigError) as caught:
        load_calibration(path, load_arm("thesis-arm.toml"))
    return caught.value


def test_a_percent_unit_cannot_free_a_body_joint(tmp_path):
    error = _elbow_with(tmp_path, 'unit = "percent"')
    assert "joints.elbow.unit" in str(error) and "percent" in str(error)


def test_a_ticks_per_deg_far_above_the_models_is_refused(tmp_path):
    error = _elbow_with(tmp_path, "ticks_per_deg = 30.0")
    assert "ticks_per_deg" in str(error) and "past the arm's limits" in str(error)
