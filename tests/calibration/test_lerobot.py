"""LeRobot calibration files: the angles are LeRobot's own, tick for tick; files convert both
ways without loss; the Homing_Offset the file records is checked against the servos."""

from __future__ import annotations

import json
import random

import pytest

from helpers import LEROBOT_FOLLOWER, SIX_JOINTS, run_cli, write_six_arm
from servokin.calibration import load_calibration, save_calibration
from servokin.calibration.lerobot import lerobot_json, load_lerobot, parse_lerobot
from servokin.controller import ArmController
from servokin.errors import ConfigError, HomingOffsetMismatchError
from servokin.kinematics import load_arm
from servokin.sim.mockbus import MockBus


# LeRobot's normalisation, written out here from its definition (lerobot.motors.motors_bus,
# MotorsBus._normalize) so that servokin's map is held to it, not to itself.
def lerobot_degrees(tick, range_min, range_max, resolution=4096):
    mid = (range_min + range_max) / 2
    return (tick - mid) * 360 / (resolution - 1)


def lerobot_percent(tick, range_min, range_max, drive_mode, applies_drive_mode=True):
    bounded = min(range_max, max(range_min, tick))
    norm = ((bounded - range_min) / (range_max - range_min)) * 100
    return 100 - norm if (drive_mode and applies_drive_mode) else norm


@pytest.fixture
def six(tmp_path):
    arm_file, template_file, json_file = write_six_arm(tmp_path)
    return load_arm(arm_file), load_calibration(template_file), json_file


@pytest.fixture
def six_dxl(tmp_path):
    arm_file, template_file, json_file = write_six_arm(tmp_path, protocol="dxl2")
    return load_arm(arm_file), load_calibration(template_file), json_file


def test_degrees_are_lerobot_degrees_tick_for_tick(six):
    arm, template, json_file = six
    calibration = load_lerobot(json_file, template, arm)
    for joint in calibration.joints[:5]:
        entry = LEROBOT_FOLLOWER[joint.joint]
        low, high = entry["range_min"], entry["range_max"]
        assert (joint.min_tick, joint.max_tick) == (low, high)
        for tick in range(low, high + 1):
            expected = lerobot_degrees(tick, low, high)
            assert joint.ticks_to_angle(tick) == expected, (joint.joint, tick)
            # and the angle LeRobot gives a tick commands exactly that tick
            goal = joint.angle_to_ticks(expected)
            if not goal.clamped:
                assert goal.ticks == tick, (joint.joint, tick)


def test_every_commandable_tick_of_a_whole_range_round_trips(six):
    arm, template, json_file = six
    wrist_roll = load_lerobot(json_file, template).joint("wrist_roll")   # 0..4095, unbound
    seen = {wrist_roll.angle_to_ticks(lerobot_degrees(t, 0, 4095)).ticks for t in range(4096)}
    assert seen == set(range(4096))


@pytest.mark.parametrize("drive_mode", [0, 1])
def test_gripper_is_lerobots_0_to_100_on_feetech(six, drive_mode):
    arm, template, _ = six
    entry = dict(LEROBOT_FOLLOWER["gripper"], drive_mode=drive_mode)
    gripper = parse_lerobot({"gripper": entry}, template).joint("gripper")
    assert gripper.unit == "percent"
    low, high = entry["range_min"], entry["range_max"]
    for tick in range(low, high + 1):
        assert gripper.ticks_to_angle(tick) == pytest.approx(
            lerobot_percent(tick, low, high, drive_mode), abs=1e-9)
    closed = low if drive_mode == 0 else high
    assert gripper.angle_to_ticks(0).ticks == closed
    assert gripper.angle_to_ticks(100).ticks == (high if drive_mode == 0 else low)


def test_dynamixel_ignores_drive_mode_as_lerobot_does(six_dxl):
    arm, template, _ = six_dxl
    data = {name: dict(entry, drive_mode=1) for name, entry in LEROBOT_FOLLOWER.items()}
    calibration = parse_lerobot(data, template)
    gripper = calibration.joint("gripper")
    low, high = data["gripper"]["range_min"], data["gripper"]["range_max"]
    for tick in range(low, high + 1, 7):
        assert gripper.ticks_to_angle(tick) == pytest.approx(
            lerobot_percent(tick, low, high, 1, applies_drive_mode=False), abs=1e-9)
    pan = calibration.joint("shoulder_pan")
    assert pan.ticks_to_angle(3000) == lerobot_degrees(3000, 758, 3292)


def test_drive_mode_does_not_turn_lerobots_degrees_around(six):
    arm, template, _ = six
    entry = dict(LEROBOT_FOLLOWER["elbow_flex"], drive_mode=1)
    elbow = parse_lerobot({"elbow_flex": entry}, template).joint("elbow_flex")
    assert elbow.ticks_to_angle(2500) == lerobot_degrees(2500, 876, 3079) > 0


def _random_lerobot(rng: random.Random) -> dict:
    data = {}
    for servo_id, name in enumerate(SIX_JOINTS, 1):
        low = rng.randint(0, 2000)
        high = rng.randint(low + 64, 4095)
        data[name] = {"id": servo_id, "drive_mode": rng.choice([0, 1]),
                      "homing_offset": rng.randint(-2047, 2047), "range_min": low,
                      "range_max": high}
    return data


@pytest.mark.parametrize("fixture", ["six", "six_dxl"])
def test_json_toml_json_round_trips_seeded(fixture, tmp_path, request):
    arm, template, _ = request.getfixturevalue(fixture)
    rng = random.Random(13)
    for trial in range(40):
        data = _random_lerobot(rng)
        calibration = parse_lerobot(data, template)
        toml_file = save_calibration(calibration, tmp_path / f"c{trial}.toml")
        back = load_calibration(toml_file)
        for a, b in zip(calibration.joints, back.joints):
            for tick in (a.min_tick, a.max_tick, (a.min_tick + a.max_tick) // 2):
                assert a.ticks_to_angle(tick) == b.ticks_to_angle(tick)
        export = lerobot_json(back)
        assert export.data == data
        assert export.differences == {}


def test_cli_round_trip_json_toml_json(six, tmp_path, capsys, monkeypatch):
    arm, _, json_file = six
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(capsys, ["--arm", arm.path, "calibrate", "--from-lerobot",
                                      str(json_file), "-o", "mine.toml"])
    assert code == 0, err
    assert "wrote mine.toml" in out
    code, out, err = run_cli(capsys, ["--arm", arm.path, "--calibration", "mine.toml",
                                      "calibrate", "--to-lerobot", "back.json", "--json"])
    assert code == 0, err
    assert json.loads((tmp_path / "back.json").read_text()) == LEROBOT_FOLLOWER
    assert json.loads(out)["differences"] == {}


def test_to_lerobot_of_a_servokin_calibration_says_what_differs(tmp_path, capsys):
    arm_file, template_file, _ = write_six_arm(tmp_path)
    target = tmp_path / "native.json"
    code, out, err = run_cli(capsys, ["--calibration", str(template_file), "calibrate",
                                      "--to-lerobot", str(target)])
    assert code == 0, err
    written = json.loads(target.read_text())
    # the homing offsets are what the (simulated) servos hold, read from them
    assert {m["homing_offset"] for m in written.values()} == {0}
    assert written["elbow_flex"]["range_min"] == 1000
    assert "elbow_flex: LeRobot's angles will differ: zero at tick 2048" in err
    assert "servokin's -4.22°" not in err and "servokin's +4.22°" in err
    assert "gripper: LeRobot's angles will differ: LeRobot reads it in 0..100" in err


def test_calibration_json_directly_reads_lerobots_angles(six, capsys):
    arm, _, json_file = six
    code, out, err = run_cli(capsys, ["--arm", arm.path, "--calibration", str(json_file),
                                      "status", "--json"])
    assert code == 0, err
    servos = {s["joint"]: s for s in json.loads(out)["servos"]}
    assert set(servos) == set(SIX_JOINTS)
    for name, entry in LEROBOT_FOLLOWER.items():
        ticks = servos[name]["position_ticks"]
        low, high = entry["range_min"], entry["range_max"]
        expected = (lerobot_percent(ticks, low, high, 0) if name == "gripper"
                    else lerobot_degrees(ticks, low, high))
        assert servos[name]["position_deg"] == pytest.approx(expected, abs=5e-4)


def test_connect_checks_the_homing_offsets(six):
    arm, template, json_file = six
    calibration = load_lerobot(json_file, template, arm)
    models = {j.servo_id: j.model for j in calibration.joints}
    offsets = {j.servo_id: j.homing_offset for j in calibration.joints}
    bus = MockBus(protocol="feetech", baud=1_000_000, models=models,
                  homing_offsets=offsets).open()
    ArmController(arm, calibration, bus).connect()
    bus.sim.servo(4).poke("Homing_Offset", 12)
    with pytest.raises(HomingOffsetMismatchError) as caught:
        ArmController(arm, calibration, bus).connect()
    assert caught.value.mismatches == {"wrist_flex": (4, 1880, 12)}
    assert "wrist_flex (servo 4) holds 12, the calibration says 1880" in str(caught.value)
    bus.close()


@pytest.mark.parametrize("bad, message", [
    ({"gripper": {"id": 6, "drive_mode": 0, "homing_offset": 0, "range_min": 10}},
     "gripper: missing range_max"),
    ({"gripper": {"id": 6, "drive_mode": 0, "homing_offset": 0, "range_min": 10,
                  "range_max": "x"}}, "gripper: range_max must be an integer"),
    ({"elbow": {"id": 3, "drive_mode": 0, "homing_offset": 0, "range_min": 10,
                "range_max": 3000}}, "motor(s) elbow are not joints"),
    ({"gripper": {"id": 6, "drive_mode": 2, "homing_offset": 0, "range_min": 10,
                  "range_max": 3000}}, "drive_mode must be 0 or 1"),
    ({"gripper": {"id": 6, "drive_mode": 0, "homing_offset": 5000, "range_min": 10,
                  "range_max": 3000}}, "homing_offset 5000 is outside the STS3215's"),
    ([], "one object per motor name"),
])
def test_bad_lerobot_files_name_the_motor(six, tmp_path, bad, message):
    arm, template, _ = six
    file = tmp_path / "bad.json"
    file.write_text(json.dumps(bad))
    with pytest.raises(ConfigError) as caught:
        load_lerobot(file, template)
    assert message in str(caught.value)
    assert str(file) in str(caught.value)


def test_not_json_is_one_line(six, tmp_path, capsys):
    arm, _, _ = six
    file = tmp_path / "broken.json"
    file.write_text("{not json")
    code, out, err = run_cli(capsys, ["--arm", arm.path, "--calibration", str(file),
                                      "status"])
    assert code == 2
    assert "broken.json: not valid JSON" in err
    assert len(err.strip().splitlines()) == 1


def test_a_percent_gripper_spans_0_to_100_whatever_the_arms_degrees(tmp_path):
    arm_file, template_file, json_file = write_six_arm(tmp_path)
    text = arm_file.read_text().replace("limits_deg = [-10, 100]", "limits_deg = [0, 91.7]")
    arm_file.write_text(text)
    arm = load_arm(arm_file)
    gripper = load_lerobot(json_file, load_calibration(template_file), arm).joint("gripper")
    assert gripper.angle_range_deg == (0.0, 100.0)


def test_sim_bus_with_lerobots_offsets_moves_and_without_them_refuses(tmp_path, capsys):
    arm_file, _, json_file = write_six_arm(tmp_path)
    offsets = ",".join(f"{e['id']}:{e['homing_offset']}" for e in LEROBOT_FOLLOWER.values())
    base = "sim://?protocol=feetech&ids=1,2,3,4,5,6&position=2000,2000,2000,2000,2000,2500"
    argv = ["--arm", str(arm_file), "--calibration", str(json_file), "joints",
            "5", "-5", "10", "0", "20", "50", "--speed", "300", "--json"]
    code, out, err = run_cli(capsys, ["--port", f"{base}&homing-offset={offsets}", *argv])
    assert code == 0, err
    assert json.loads(out)["reached"] is True
    code, out, err = run_cli(capsys, ["--port", base, *argv])
    assert code == 3
    assert "shoulder_pan (servo 1) holds 0, the calibration says -1470" in err
    assert "nothing" not in out
