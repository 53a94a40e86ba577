"""Arm files: the shipped ones load as described, and every mistake names file and field."""

from __future__ import annotations

import math

import pytest

from servokin.errors import ConfigError
from servokin.kinematics import Arm, load_arm, parse_arm

VALID = {
    "units": "mm", "tolerance": 0.1,
    "joints": [{"name": "a", "parent": "base", "axis": [0, 0, 1], "limits_deg": [-90, 90]},
               {"name": "b", "parent": "a", "axis": [0, 1, 0], "origin": [0, 0, 10],
                "limits_deg": [-45, 45], "rest_deg": 10}],
    "tips": [{"name": "t", "parent": "b", "origin": [5, 0, 0]}],
}


def copy_valid():
    return {"units": VALID["units"], "tolerance": VALID["tolerance"],
            "joints": [dict(j) for j in VALID["joints"]], "tips": [dict(t) for t in VALID["tips"]]}


def test_thesis_arm_is_the_study_arm(thesis):
    assert thesis.name == "thesis-arm"
    assert thesis.units == "unit" and thesis.tolerance == 0.01
    assert thesis.joint_names == ("shoulder_ud", "shoulder_lr", "elbow")
    assert thesis.tips == ("hand",)
    assert thesis.limits_deg == ((-90.0, 90.0), (-90.0, 90.0), (0.0, 150.0))
    assert thesis.limits_rad[2] == pytest.approx((0.0, math.radians(150)))
    assert thesis.rest_rad == (0.0, 0.0, 0.0)
    assert thesis.chain().joint_names == thesis.joint_names


def test_so100_has_five_joints_in_millimetres(so100):
    assert so100.units == "mm"
    assert so100.joint_names == ("base_yaw", "shoulder_pitch", "elbow_pitch", "wrist_pitch",
                                 "wrist_roll")
    assert so100.chain().joint_names == so100.joint_names
    assert so100.closed_form() is None


def test_upper_body_is_a_tree_with_two_chains(upper_body):
    assert upper_body.tips == ("left_hand", "right_hand")
    assert upper_body.chain("left_hand").joint_names == (
        "left_shoulder_ud", "left_shoulder_lr", "left_elbow")
    assert upper_body.chain("right_hand").joint_names == (
        "right_shoulder_ud", "right_shoulder_lr", "right_elbow")
    assert upper_body.chain("right_hand").indices == (3, 4, 5)


def test_a_shipped_file_resolves_by_name_alone():
    assert isinstance(load_arm("thesis-arm.toml"), Arm)


def test_valid_dict_parses_and_converts_units():
    spec = parse_arm(copy_valid(), "x.toml")
    assert spec.joints[1].rest == pytest.approx(math.radians(10))
    assert spec.joints[1].origin == (0.0, 0.0, 10.0)


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d.pop("units"), "units"),
    (lambda d: d.update(tolerance=-1), "tolerance"),
    (lambda d: d.update(colour="red"), "colour"),
    (lambda d: d["joints"][1].update(parent="nowhere"), "joints.b.parent"),
    (lambda d: d["joints"][1].update(axis=[0, 0, 0]), "joints.b.axis"),
    (lambda d: d["joints"][1].update(axis=[0, 1]), "joints.b.axis"),
    (lambda d: d["joints"][1].update(limits_deg=[50, 10]), "joints.b.limits_deg"),
    (lambda d: d["joints"][1].update(rest_deg=80), "joints.b.rest_deg"),
    (lambda d: d["joints"][1].update(kind="ball"), "joints.b.kind"),
    (lambda d: d["joints"][1].update(origin=[0, "x", 0]), "joints.b.origin[1]"),
    (lambda d: d["joints"][1].update(name="a"), "joints.a.name"),
    (lambda d: d["joints"][1].update(axsi=[1, 0, 0]), "joints.b.axsi"),
    (lambda d: d["joints"][1].pop("limits_deg"), "joints.b.limits_deg"),
    (lambda d: d["joints"][1].update(limits=[0, 1]), "joints.b.limits"),
    (lambda d: d["tips"][0].update(parent="zz"), "tips.t.parent"),
    (lambda d: d.update(tips=[]), "tips"),
    (lambda d: d.update(joints=[]), "joints"),
])
def test_every_mistake_names_file_and_field(mutate, field):
    error = _error_of(mutate)
    assert error.field == field
    assert str(error).startswith(f"arms/bad.toml: {field}:")


def _error_of(mutate) -> ConfigError:
    """The error of parsing the valid arm as ``mutate`` changed it."""
    data = copy_valid()
    mutate(data)
    with pytest.raises(ConfigError) as info:
        parse_arm(data, "arms/bad.toml")
    return info.value


def test_broken_toml_and_missing_file_are_config_errors(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("units = \n")
    with pytest.raises(ConfigError, match="broken.toml: not valid TOML"):
        load_arm(bad)
    with pytest.raises(ConfigError, match="not found"):
        load_arm(tmp_path / "missing.toml")


def test_prismatic_joint_uses_units(tmp_path):
    data = copy_valid()
    data["joints"].append({"name": "slide", "parent": "b", "kind": "prismatic",
                           "axis": [1, 0, 0], "limits": [0, 20], "rest": 5})
    data["tips"][0]["parent"] = "slide"
    spec = parse_arm(data, "p.toml")
    assert (spec.joints[2].lower, spec.joints[2].upper, spec.joints[2].rest) == (0, 20, 5)
    arm = Arm(spec)
    assert arm.limits_deg[2] == (0.0, 20.0)        # prismatic: units, not degrees


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d["joints"][1].pop("name"), "joints[1].name"),
    (lambda d: d["joints"][1].pop("axis"), "joints.b.axis"),
    (lambda d: d["joints"][1].pop("limits_deg"), "joints.b.limits_deg"),
    (lambda d: d["tips"][0].pop("name"), "tips[0].name"),
    (lambda d: d["tips"][0].pop("parent"), "tips.t.parent"),
])
def test_a_required_key_left_out_is_named_missing(mutate, field):
    error = _error_of(mutate)
    assert error.field == field
    assert str(error).startswith(f"arms/bad.toml: {field}: missing")
