"""What a newcomer's files and habits meet: a LeRobot file naming a motor twice, a table
piped into a file, a file saved by a Windows editor (a UTF-8 byte-order mark), the same bus
given as leader and follower, a file name with a control character in a success message."""

from __future__ import annotations

import json
import shutil

import pytest

from helpers import LEROBOT_FOLLOWER, THESIS_ARM, THESIS_XL430, run_cli, write_six_arm
from servokin.calibration import load_calibration
from servokin.errors import ConfigError
from servokin.kinematics import load_arm
from servokin.resources import shipped_dir
from servokin.workflows.keyframes import load_keyframes
from servokin.workflows.path import read_path

BOM = "\ufeff"


def test_a_motor_named_twice_in_a_lerobot_file_is_named(tmp_path):
    arm_file, template, json_file = write_six_arm(tmp_path)
    text = json.dumps(LEROBOT_FOLLOWER, indent=4)
    twice = text.replace('{\n', '{\n    "elbow_flex": {"id": 9, "drive_mode": 0, "homing_offset": '
                               '0, "range_min": 10, "range_max": 20},\n', 1)
    json_file.write_text(twice, encoding="utf-8")
    from servokin.calibration.lerobot import load_lerobot

    with pytest.raises(ConfigError, match="'elbow_flex' is given twice") as caught:
        load_lerobot(json_file, load_calibration(template), load_arm(arm_file))
    assert str(json_file) in str(caught.value)


def test_a_piped_table_keeps_every_cell_whole(capsys):
    code, out, _ = run_cli(capsys, ["table", "1"])
    assert code == 0 and "…" not in out
    assert "-1044479..1044479" in out            # Homing_Offset's range, whole


def test_a_byte_order_mark_is_read_past_in_every_kind_of_file(tmp_path):
    def with_bom(source, name):
        target = tmp_path / name
        target.write_text(BOM + (shipped_dir() / source).read_text(encoding="utf-8"),
                          encoding="utf-8")
        return target

    arm = load_arm(with_bom("thesis-arm.toml", "thesis-arm.toml"))
    assert arm.joint_names == load_arm(THESIS_ARM).joint_names
    assert load_calibration(with_bom("thesis-arm-xl430.toml", "cal.toml")).joint_names == \
        load_calibration(THESIS_XL430).joint_names
    assert len(load_keyframes(with_bom("thesis-arm-walk.keyframes.toml", "k.toml")).keyframes) == 4
    waypoints = read_path(with_bom("so101-square.csv", "square.csv"))
    assert waypoints == read_path(shipped_dir() / "so101-square.csv")
    assert load_arm(with_bom("so101.urdf", "so101.urdf")).joint_names == \
        load_arm("so101.urdf").joint_names


def test_a_bom_before_a_csv_header_is_not_part_of_the_first_column(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text(BOM + "x,y,z\n2,5.5,2\n", encoding="utf-8")
    (point,) = read_path(path)
    assert point.point == (2.0, 5.5, 2.0)


def test_ik_targets_with_a_bom(capsys, tmp_path):
    path = tmp_path / "targets.csv"
    path.write_text(BOM + "2,5.5,2\n", encoding="utf-8")
    code, out, err = run_cli(capsys, ["ik", "--from-file", str(path)])
    assert code == 0, err


def test_a_lerobot_file_with_a_bom_reads(tmp_path):
    arm_file, template, json_file = write_six_arm(tmp_path)
    json_file.write_text(BOM + json_file.read_text(encoding="utf-8"), encoding="utf-8")
    from servokin.calibration.lerobot import load_lerobot

    calibration = load_lerobot(json_file, load_calibration(template), load_arm(arm_file))
    assert calibration.joint_names[0] == "shoulder_pan"


@pytest.mark.parametrize("leader, follower", [("sim://arm", "sim://arm"),
                                              ("/dev/ttyUSB7", "/dev/ttyUSB7")])
def test_mirror_refuses_one_bus_as_leader_and_follower(capsys, leader, follower):
    code, out, err = run_cli(capsys, ["mirror", "--leader", leader, "--port", follower,
                                      "--duration", "0.2"])
    assert code == 2 and "the same bus" in err and out == ""


def test_two_simulated_arms_are_still_two(capsys):
    code, _, err = run_cli(capsys, ["mirror", "--leader", "mock://", "--duration", "0.2"])
    assert code == 0, err


def test_a_control_character_in_a_name_is_shown_escaped(capsys, tmp_path):
    out = tmp_path / "so\x1b[31mred.toml"
    shutil.copy(shipped_dir() / "so101.urdf", tmp_path / "so101.urdf")
    code, stdout, err = run_cli(capsys, ["arm", "convert", str(tmp_path / "so101.urdf"),
                                         "-o", str(out)])
    assert code == 0, err
    assert "\x1b" not in stdout and "so\\x1b[31mred.toml" in stdout
    assert out.is_file()
