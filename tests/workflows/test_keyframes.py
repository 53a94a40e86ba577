"""Keyframe files: parsing with clear errors, binding to an arm, writing atomically, and the
range check that play runs before anything moves."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from servokin.errors import ConfigError
from servokin.workflows.keyframes import (Keyframe, KeyframeFile, check_in_range,
                                          dumps_keyframes, load_keyframes, out_of_range,
                                          parse_keyframes, save_keyframes)

WALK = "thesis-arm-walk.keyframes.toml"


def test_the_shipped_walk_cycle_loads_for_the_thesis_arm_and_is_in_range(thesis, calibration):
    frames = load_keyframes(WALK, thesis)
    assert frames.joints == thesis.joint_names
    assert [k.name for k in frames.keyframes] == ["passing", "forward", "passing", "back"]
    assert frames.smooth
    check_in_range(frames, calibration)
    # It is a swing: the shoulder goes forward of and back behind the passing pose.
    ud = [k.pose_deg[0] for k in frames.keyframes]
    assert ud[1] < ud[0] < ud[3]
    # Also in range on the Feetech calibration of the same arm.
    from servokin.calibration import load_calibration

    check_in_range(frames, load_calibration("calibration/thesis-arm-sts3215.toml", thesis))


def test_joints_in_another_order_are_reordered_to_the_arm(thesis):
    data = {"joints": ["elbow", "shoulder_ud", "shoulder_lr"],
            "keyframes": [{"pose_deg": [30, 10, -5]}]}
    frames = parse_keyframes(data).for_arm(thesis)
    assert frames.keyframes[0].pose_deg == (10, -5, 30)


@pytest.mark.parametrize("data, field, words", [
    ({"joints": ["shoulder_ud", "shoulder_lr", "wrist"], "keyframes": [{"pose_deg": [0, 0, 0]}]},
     "joints", "unknown to the arm: wrist"),
    ({"joints": ["shoulder_ud", "shoulder_lr"], "keyframes": [{"pose_deg": [0, 0]}]},
     "joints", "missing elbow"),
])
def test_joints_that_do_not_match_the_arm_are_refused(thesis, data, field, words):
    with pytest.raises(ConfigError) as info:
        parse_keyframes(data, path="x.toml").for_arm(thesis)
    assert info.value.field == field and words in str(info.value)


@pytest.mark.parametrize("data, field", [
    ({"keyframes": [{"pose_deg": [0]}]}, "joints"),
    ({"joints": ["a"], "keyframes": []}, "keyframes"),
    ({"joints": ["a", "a"], "keyframes": [{"pose_deg": [0, 0]}]}, "joints"),
    ({"joints": ["a", "b"], "keyframes": [{"pose_deg": [0]}]}, "keyframes[1].pose_deg"),
    ({"joints": ["a"], "keyframes": [{"pose_deg": ["x"]}]}, "keyframes[1].pose_deg[1]"),
    ({"joints": ["a"], "keyframes": [{"pose_deg": [0]}, {"pose_deg": [True]}]},
     "keyframes[2].pose_deg[1]"),
    ({"joints": ["a"], "keyframes": [{"pose_deg": [0], "time_s": 0}]}, "keyframes[1].time_s"),
    ({"joints": ["a"], "keyframes": [{"pose_deg": [0], "hold_s": -1}]}, "keyframes[1].hold_s"),
    ({"joints": ["a"], "keyframes": [{"pose_deg": [0], "speed": 3}]}, "keyframes[1].speed"),
    ({"joints": ["a"], "keyframes": [{"pose_deg": [0]}], "loop": True}, "loop"),
])
def test_every_malformed_file_names_the_field(data, field):
    with pytest.raises(ConfigError) as info:
        parse_keyframes(data, path="bad.toml")
    assert info.value.field == field
    assert "bad.toml" in str(info.value)


def test_not_toml_is_a_config_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("joints = [\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_keyframes(bad)
    with pytest.raises(ConfigError, match="not found"):
        load_keyframes(tmp_path / "missing.toml")


def test_out_of_range_angles_are_refused_naming_the_keyframe(thesis, calibration):
    data = {"joints": list(thesis.joint_names),
            "keyframes": [{"pose_deg": [0, 0, 10]}, {"pose_deg": [0, 0, 170]},
                          {"pose_deg": [-95, 0, 10]}]}
    frames = parse_keyframes(data, path="far.toml").for_arm(thesis)
    assert [(o.keyframe, o.joint) for o in out_of_range(frames, calibration)] == [
        (2, "elbow"), (3, "shoulder_ud")]
    with pytest.raises(ConfigError) as info:
        check_in_range(frames, calibration)
    assert info.value.field == "keyframes[2].pose_deg"
    assert "elbow 170°" in str(info.value) and "1 more" in str(info.value)


def test_write_and_read_back(tmp_path, thesis):
    frames = KeyframeFile(joints=thesis.joint_names, arm="thesis-arm.toml", smooth=True,
                          keyframes=(Keyframe((1.234, -0.001, 45.0), name='say "hi"'),
                                     Keyframe((2.0, 3.0, 4.0), time_s=0.05, hold_s=0.5)))
    path = save_keyframes(frames, tmp_path / "k.toml", comment="two poses")
    text = path.read_text()
    assert text.startswith("# two poses\n")
    back = load_keyframes(path, thesis)
    assert back.keyframes[0].pose_deg == (1.23, 0.0, 45.0)      # 0.01° is below one tick
    assert back.keyframes[0].name == 'say "hi"'
    assert (back.keyframes[1].time_s, back.keyframes[1].hold_s) == (0.05, 0.5)
    assert back.smooth and back.arm == "thesis-arm.toml"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.toml"]


def test_an_interrupted_save_leaves_the_old_file(tmp_path, monkeypatch, thesis):
    import servokin.fileio as fileio

    path = tmp_path / "k.toml"
    path.write_text("old\n")

    def broken_replace(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(fileio.os, "replace", broken_replace)
    frames = KeyframeFile(joints=thesis.joint_names, keyframes=(Keyframe((0, 0, 0)),))
    with pytest.raises(KeyboardInterrupt):
        save_keyframes(frames, path)
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.toml"]


def test_dumped_text_is_valid_toml_for_odd_names(thesis):
    frames = KeyframeFile(joints=thesis.joint_names,
                          keyframes=(Keyframe((0, 0, 0), name="back\\slash\nnewline"),))
    data = tomllib.loads(dumps_keyframes(frames))
    assert data["keyframes"][0]["name"] == "back\\slash\nnewline"
