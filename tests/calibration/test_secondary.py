"""A joint turned by two servos: the calibration names the second one (``secondary``), which
follows the joint's servo through its Secondary ID; files without it load as before."""

from __future__ import annotations

import tomllib

import pytest

from servokin import calibration as cal
from servokin.calibration import lerobot
from servokin.errors import ConfigError

BASE = """\
protocol = "dxl2"
baud = 1000000

[joints.waist]
id = 1
model = "XM430-W350"
zero_tick = 2048
direction = 1
min_tick = 0
max_tick = 4095

[joints.shoulder]
id = 2
model = "XM430-W350"
zero_tick = 2048
direction = 1
min_tick = 819
max_tick = 3345
"""


def parse(extra: str = "", base: str = BASE) -> cal.Calibration:
    return cal.parse_calibration(tomllib.loads(base + extra), path="arm.toml")


def test_a_secondary_is_listed_after_its_joint_and_takes_no_goal():
    c = parse('secondary = { id = 3, reverse = true }\n')
    shoulder = c.joint("shoulder")
    assert shoulder.secondary == cal.SecondaryServo(3, "XM430-W350", True)
    # goals and readings: the joints' own ids; pings, health, torque: every servo's
    assert c.ids == (1, 2)
    assert c.servo_ids == (1, 2, 3)
    assert c.models == {1: "XM430-W350", 2: "XM430-W350", 3: "XM430-W350"}
    assert [j.joint for j in c.per_servo] == ["waist", "shoulder", "shoulder (secondary)",
                                              ]
    assert c.secondaries == ((shoulder, shoulder.secondary),)
    goals, _ = c.angles_to_ticks([0.0, 30.0])
    assert set(goals) == {1, 2}
    # the second servo reads the joint's ticks: its own calibration is the joint's map
    second = c.per_servo[2]
    assert (second.servo_id, second.zero_tick, second.min_tick, second.max_tick) == (
        3, 2048, 819, 3345)
    assert second.ticks_to_angle(2048 + 4096 / 12) == pytest.approx(30.0)


def test_model_defaults_to_the_joints_and_reverse_to_true():
    second = parse("secondary = { id = 3 }\n").joint("shoulder").secondary
    assert (second.model, second.reverse) == ("XM430-W350", True)
    other = parse('secondary = { id = 3, model = "XL430-W250", reverse = false }\n')
    assert other.joint("shoulder").secondary == cal.SecondaryServo(3, "XL430-W250", False)


def test_save_and_load_round_trip_keeps_it(tmp_path):
    c = parse('secondary = { id = 3, reverse = false }\n')
    path = cal.save_calibration(c, tmp_path / "c.toml")
    text = path.read_text()
    assert 'secondary = { id = 3, model = "XM430-W350", reverse = false }' in text
    again = cal.load_calibration(path)
    assert again.joint("shoulder").secondary == c.joint("shoulder").secondary
    assert again.servo_ids == (1, 2, 3)


def test_a_file_without_secondaries_writes_no_such_key(tmp_path):
    c = parse()
    assert c.servo_ids == c.ids == (1, 2) and c.secondaries == ()
    assert "secondary" not in cal.dumps_calibration(c)


def test_binding_to_an_arm_keeps_the_secondary():
    from types import SimpleNamespace

    arm = SimpleNamespace(name="a", joint_names=("waist", "shoulder"),
                          limits_deg=((-180.0, 180.0), (-108.0, 114.0)))
    bound = parse("secondary = { id = 3 }\n").bind(arm)
    assert bound.joint("shoulder").secondary.servo_id == 3
    assert bound.per_servo[2].angle_range_deg == bound.joint("shoulder").angle_range_deg


@pytest.mark.parametrize("extra,field,words", [
    ("secondary = { id = 2 }\n", "joints.shoulder.secondary", "id of its own"),
    ("secondary = { id = 1 }\n", "joints",
     "servo id 1 is used by both waist and shoulder (secondary)"),
    ("secondary = { id = 300 }\n", "joints.shoulder.secondary", "0..252"),
    ("secondary = { model = \"XM430-W350\" }\n", "joints.shoulder.secondary.id", "missing"),
    ("secondary = { id = 3, side = 1 }\n", "joints.shoulder.secondary", "unknown key(s) side"),
    ("secondary = { id = 3, reverse = 1 }\n", "joints.shoulder.secondary.reverse",
     "true or false"),
    ("secondary = { id = true }\n", "joints.shoulder.secondary.id", "an integer"),
    ("secondary = 3\n", "joints.shoulder.secondary", "must be a table"),
    ("secondary = { id = 3, model = \"AX-12A\" }\n", "joints.shoulder.secondary",
     "no Secondary ID register"),
    ("secondary = { id = 3, model = \"XM999\" }\n", "joints.shoulder.secondary",
     "unknown servo model"),
])
def test_bad_secondaries_name_the_field(extra, field, words):
    with pytest.raises(ConfigError) as caught:
        parse(extra)
    assert caught.value.field == field
    assert words in str(caught.value)


def test_a_secondary_of_another_protocol_or_resolution_is_refused():
    # an MX-28(2.0) has a Secondary ID and counts 4096 a turn too: accepted
    assert parse('secondary = { id = 3, model = "MX-28(2.0)" }\n').servo_ids == (1, 2, 3)
    feetech = BASE.replace('protocol = "dxl2"', 'protocol = "feetech"').replace(
        "XM430-W350", "STS3215")
    with pytest.raises(ConfigError, match="cannot be followed through a Secondary ID"):
        parse('secondary = { id = 3, model = "XM430-W350" }\n', base=feetech)


def test_the_lerobot_export_says_the_second_servo_is_not_in_it():
    c = parse("secondary = { id = 3 }\n")
    export = lerobot.lerobot_json(c, homing_offsets={1: 0, 2: 0})
    assert set(export.data) == {"waist", "shoulder"}
    assert "second servo (id 3)" in export.differences["shoulder"]


def test_a_lerobot_file_takes_the_second_servo_from_its_template():
    template = parse("secondary = { id = 3 }\n")
    data = {name: {"id": i, "drive_mode": 0, "homing_offset": 0, "range_min": 900,
                   "range_max": 3000} for name, i in (("waist", 1), ("shoulder", 2))}
    c = lerobot.parse_lerobot(data, template)
    assert c.joint("shoulder").secondary == template.joint("shoulder").secondary
    assert c.servo_ids == (1, 2, 3)


def test_the_shipped_widowx_calibration():
    c = cal.load_calibration("wx250s-arm-xm430-xl430.toml")
    assert c.protocol == "dxl2" and c.baud == 1_000_000
    assert c.ids == (1, 2, 4, 6, 7, 8, 9)
    assert c.servo_ids == tuple(range(1, 10))
    assert [(j.joint, s.servo_id, s.reverse) for j, s in c.secondaries] == [
        ("shoulder", 3, True), ("elbow", 5, True)]
    assert {i for i, m in c.models.items() if m == "XM430-W350"} == set(range(1, 8))
    assert {i for i, m in c.models.items() if m == "XL430-W250"} == {8, 9}
