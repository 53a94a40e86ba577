"""Arm.gravity_torques: the static torque gravity asks of each joint, checked against
pinocchio (live where it is installed; stored numbers where it is not), against hand-worked
point masses, and for the arm file's masses, payload and down."""

from __future__ import annotations

import json
import math
import os
import random
import sys
from pathlib import Path

import numpy as np
import pytest

from servokin.errors import ConfigError, InvalidTargetError
from servokin.kinematics import load_arm, parse_arm
from servokin.kinematics.masses import STANDARD_GRAVITY

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = Path(__file__).parent / "data" / "gravity_pinocchio.json"
TOLERANCE_NM = 1e-6


def test_stored_pinocchio_torques_are_met():
    """Numbers pinocchio computed (tools/gravity_reference.py; provenance in the file)."""
    stored = json.loads(REFERENCE.read_text(encoding="utf-8"))
    assert "pinocchio" in stored["provenance"]["computed_by"]
    checked = 0
    for entry in stored["arms"]:
        arm = load_arm(ROOT / "calibration" / entry["arm"])
        assert list(arm.joint_names) == entry["joint_names"] and arm.tips[0] == entry["tip"]
        for case in entry["cases"]:
            ours = arm.gravity_torques(case["q_rad"], payload_kg=case["payload_kg"])
            assert np.max(np.abs(ours - case["torques_nm"])) < TOLERANCE_NM
            checked += 1
    assert checked == 40


def _robot_data() -> Path | None:
    """example-robot-data's robots folder: $EXAMPLE_ROBOT_DATA, or the pip package's."""
    given = os.environ.get("EXAMPLE_ROBOT_DATA")
    if given:
        return Path(given)
    for entry in sys.path:
        folder = Path(entry) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if folder.is_dir():
            return folder
    return None


#: arms from example-robot-data (Gepetto), written by their makers, not here
OTHERS = ("ur_description/urdf/ur5_robot.urdf", "panda_description/urdf/panda.urdf",
          "z1_description/urdf/z1.urdf", "kinova_description/robots/kinova.urdf",
          "xarm_description/urdf/xarm7.urdf")


def _urdfs():
    yield pytest.param(ROOT / "calibration" / "so101-arm.toml", ROOT / "calibration" /
                       "so101.urdf", id="so101")
    yield pytest.param(ROOT / "calibration" / "koch-arm.toml", ROOT / "calibration" /
                       "koch.urdf", id="koch")
    yield pytest.param(ROOT / "calibration" / "wx250s-arm.toml", ROOT / "calibration" /
                       "wx250s.urdf", id="wx250s")
    for rel in OTHERS:
        yield pytest.param(None, rel, id=Path(rel).stem)


@pytest.mark.parametrize("arm_file, urdf", list(_urdfs()))
def test_equals_pinocchio(arm_file, urdf):
    pin = pytest.importorskip("pinocchio")
    if arm_file is None:
        folder = _robot_data()
        if folder is None or not (folder / urdf).is_file():
            pytest.skip("example-robot-data not installed (pip install example-robot-data, or "
                        "set EXAMPLE_ROBOT_DATA to its robots folder)")
        urdf = folder / urdf
        arm_file = urdf
    arm = load_arm(arm_file)
    model = pin.buildModelFromUrdf(str(urdf))
    model.gravity.linear = np.array([0.0, 0.0, -STANDARD_GRAVITY])
    data = model.createData()
    every = {j.name: j for j in arm.spec.joints}
    frame = model.getFrameId(arm.tips[0])
    rng = random.Random(7)
    worst = 0.0
    for k in range(60):
        q = [rng.uniform(max(lo, -math.pi), min(hi, math.pi)) for lo, hi in arm.limits_rad]
        payload = 0.5 if k % 3 == 0 else 0.0
        values = dict(zip(arm.joint_names, q))
        qp = pin.neutral(model)
        for i in range(1, model.njoints):
            joint = every[model.names[i]]
            value = (values[joint.name] if joint.mimic is None else
                     joint.mimic.multiplier * values[joint.mimic.joint] + joint.mimic.offset)
            at = model.joints[i].idx_q
            if model.joints[i].nq == 2:          # continuous: pinocchio keeps (cos, sin)
                qp[at:at + 2] = (math.cos(value), math.sin(value))
            else:
                qp[at] = value
        tau = np.array(pin.computeGeneralizedGravity(model, data, qp))
        if payload:
            pin.computeJointJacobians(model, data, qp)
            pin.updateFramePlacements(model, data)
            jacobian = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            tau = tau - jacobian.T @ (payload * model.gravity.linear)
        theirs = dict.fromkeys(arm.joint_names, 0.0)
        for i in range(1, model.njoints):
            joint = every[model.names[i]]
            share = tau[model.joints[i].idx_v]
            if joint.mimic is None:
                theirs[joint.name] += share
            else:                        # pinocchio moves a mimic joint on its own
                theirs[joint.mimic.joint] += joint.mimic.multiplier * share
        ours = arm.gravity_torques(q, payload_kg=payload)
        worst = max(worst, max(abs(a - theirs[n]) for a, n in zip(ours, arm.joint_names)))
    assert worst < TOLERANCE_NM


def _one_link(extra: str = "", units: str = "m", axes: str | None = None) -> dict:
    import tomllib

    text = f"""
name = "one-link"
units = "{units}"
tolerance = 0.001
{'axes = "' + axes + '"' if axes else ''}
{extra}
[[joints]]
name = "shoulder"
axis = [0, 1, 0]
limits_deg = [-180, 180]
mass_kg = 2.0
com = [0.5, 0, 0]

[[tips]]
name = "hand"
parent = "shoulder"
origin = [1.0, 0, 0]
"""
    return tomllib.loads(text)


def test_a_point_mass_on_a_horizontal_link():
    from servokin.kinematics import Arm

    arm = Arm(parse_arm(_one_link()))
    # a rotation about +y lowers +x: gravity turns the link that way, the joint holds
    # against it with -m g L
    (tau,) = arm.gravity_torques([0.0])
    assert tau == pytest.approx(-2.0 * STANDARD_GRAVITY * 0.5)
    (tau,) = arm.gravity_torques([0.0], payload_kg=1.0)
    assert tau == pytest.approx(-(2.0 * 0.5 + 1.0 * 1.0) * STANDARD_GRAVITY)
    (upright,) = arm.gravity_torques([-math.pi / 2])         # the link stands up: nothing
    assert abs(upright) < 1e-12
    (tilted,) = arm.gravity_torques([math.radians(60)])
    assert tilted == pytest.approx(-2.0 * STANDARD_GRAVITY * 0.5 * math.cos(math.radians(60)))


def test_units_down_and_payload_of_the_file():
    from servokin.kinematics import Arm

    data = _one_link('payload_kg = 0.3', units="mm")
    data["joints"][0]["com"] = [500, 0, 0]
    data["tips"][0]["origin"] = [1000, 0, 0]
    arm = Arm(parse_arm(data))
    assert arm.has_masses and arm.payload_kg == 0.3
    (tau,) = arm.gravity_torques([0.0], payload_kg=arm.payload_kg)
    assert tau == pytest.approx(-(2.0 * 0.5 + 0.3 * 1.0) * STANDARD_GRAVITY)
    # y up: gravity along -y pulls on no rotation about y
    sideways = Arm(parse_arm(_one_link(axes="+y,+x,+z")))
    assert sideways.spec.down == (0.0, -1.0, 0.0)
    assert abs(sideways.gravity_torques([0.3])[0]) < 1e-12


def test_arms_without_masses_feel_only_a_payload():
    arm = load_arm(ROOT / "calibration" / "so100-arm.toml")
    assert not arm.has_masses
    assert np.all(arm.gravity_torques(arm.rest_rad) == 0.0)
    with_payload = arm.gravity_torques(arm.rest_rad, payload_kg=0.1)
    assert abs(with_payload[1]) > 0.05       # the shoulder holds the payload out


def test_urdf_masses_are_read_and_fixed_links_folded():
    arm = load_arm(ROOT / "calibration" / "so101-arm.toml")
    by_link = {m.link: m for m in arm.spec.inertials}
    assert by_link["upper_arm_link"].mass_kg == pytest.approx(0.103)
    assert by_link["base_link"].parent == "base"
    # gripper_frame_link hangs from a fixed joint: its mass moves with wrist_roll
    assert by_link["gripper_frame_link"].parent == "wrist_roll"
    assert sum(m.mass_kg for m in arm.spec.inertials) == pytest.approx(0.632006, abs=1e-6)


@pytest.mark.parametrize("change, field", [
    ({"units": "unit"}, "mass_kg"),
    ({"joints": [{"mass_kg": -1.0}]}, "mass_kg"),
    ({"joints": [{"mass_kg": "heavy"}]}, "mass_kg"),
    ({"payload_kg": -0.5}, "payload_kg"),
])
def test_bad_masses_are_refused_naming_the_field(change, field):
    data = _one_link()
    for key, value in change.items():
        if key == "joints":
            data["joints"][0].update(value[0])
        else:
            data[key] = value
    with pytest.raises(ConfigError, match=field):
        parse_arm(data)


def test_a_centre_of_mass_needs_a_mass():
    data = _one_link()
    del data["joints"][0]["mass_kg"]
    with pytest.raises(ConfigError, match="com"):
        parse_arm(data)


def test_bad_poses_and_payloads_are_refused():
    arm = load_arm(ROOT / "calibration" / "so101-arm.toml")
    with pytest.raises(InvalidTargetError):
        arm.gravity_torques([0.0] * 5)
    with pytest.raises(InvalidTargetError):
        arm.gravity_torques([math.nan] * 6)
    with pytest.raises(InvalidTargetError):
        arm.gravity_torques([0.0] * 6, payload_kg=-1.0)


def test_masses_survive_conversion_to_toml():
    from servokin.kinematics import Arm
    from servokin.kinematics.description import arm_to_toml
    import tomllib

    arm = load_arm(ROOT / "calibration" / "so101-arm.toml")
    again = Arm(parse_arm(tomllib.loads(arm_to_toml(arm.spec))))
    rng = random.Random(3)
    for _ in range(10):
        q = [rng.uniform(lo, hi) for lo, hi in arm.limits_rad]
        assert np.allclose(again.gravity_torques(q, 0.2), arm.gravity_torques(q, 0.2),
                           atol=1e-12)


# -- the plain-float torques against their numpy reference ---------------------------------

#: how far GravityModel.torques (plain floats) may be from reference_torques (numpy)
FLOAT_TOLERANCE_NM = 1e-12


def _shipped_arms_with_masses() -> list[Path]:
    found = []
    for path in sorted((ROOT / "calibration").glob("*.toml")):
        try:
            arm = load_arm(path)
        except ConfigError:
            continue                     # a calibration, not an arm file
        if arm.has_masses:
            found.append(path)
    return found


def _float_gap(model, q, payload_kg: float) -> float:
    fast = model.torques(q, payload_kg)
    return float(np.max(np.abs(fast - model.reference_torques(q, payload_kg))))


def test_the_shipped_arms_with_masses_are_found():
    assert {p.name for p in _shipped_arms_with_masses()} >= {
        "so101-arm.toml", "koch-arm.toml", "wx250s-arm.toml"}


@pytest.mark.parametrize("path", _shipped_arms_with_masses(), ids=lambda p: p.stem)
def test_float_torques_equal_the_numpy_reference_on_shipped_arms(path):
    from servokin.kinematics.gravity import GravityModel

    arm = load_arm(path)
    model = GravityModel(arm.spec)
    rng = random.Random(11)
    worst = 0.0
    for k in range(300):
        if k % 2:
            q = [rng.uniform(lo, hi) for lo, hi in arm.limits_rad]
        else:                            # anywhere, past the limits too
            q = [rng.uniform(-4.0, 4.0) for _ in arm.joint_names]
        worst = max(worst, _float_gap(model, q, (0.0, 0.25, 1.5)[k % 3]))
    assert worst < FLOAT_TOLERANCE_NM
    assert model.torque_list(arm.rest_rad) == list(model.torques(arm.rest_rad))


def test_float_torques_equal_the_numpy_reference_on_the_stored_pinocchio_cases():
    from servokin.kinematics.gravity import GravityModel

    stored = json.loads(REFERENCE.read_text(encoding="utf-8"))
    checked = 0
    for entry in stored["arms"]:
        model = GravityModel(load_arm(ROOT / "calibration" / entry["arm"]).spec)
        for case in entry["cases"]:
            assert _float_gap(model, case["q_rad"], case["payload_kg"]) < FLOAT_TOLERANCE_NM
            reference = model.reference_torques(case["q_rad"], case["payload_kg"])
            assert np.max(np.abs(reference - case["torques_nm"])) < TOLERANCE_NM
            checked += 1
    assert checked == 40


def _random_tree(rng: random.Random, size: int) -> dict:
    """An arm file's data: ``size`` joints in a random tree, slanted axes and frames, some
    sliding, one following another (mimic), most carrying a mass; in centimetres."""
    joints = []
    for k in range(size):
        axis = rng.choice([[0, 0, 1], [0, 0, -1], [1, 0, 0], [0, -1, 0],
                           [rng.uniform(-1, 1) for _ in range(3)]])
        joint = {"name": f"j{k}", "parent": "base" if k == 0 else f"j{rng.randrange(k)}",
                 "axis": axis, "origin": [rng.uniform(-10, 10) for _ in range(3)]}
        if rng.random() < 0.6:
            joint["rpy_deg"] = [rng.uniform(-180, 180) for _ in range(3)]
        if k and rng.random() < 0.25:
            joint.update(kind="prismatic", limits=[-5.0, 5.0])
        else:
            joint["limits_deg"] = [-180, 180]
        if rng.random() < 0.8:
            joint.update(mass_kg=rng.uniform(0.05, 2.0),
                         com=[rng.uniform(-5, 5) for _ in range(3)])
        joints.append(joint)
    follower = joints[-1]
    if follower.get("kind") != "prismatic":
        leader = next(j["name"] for j in joints[:-1] if j.get("kind") != "prismatic")
        follower["mimic"] = {"joint": leader, "multiplier": -0.7, "offset": 0.2}
    tip = {"name": "hand", "parent": joints[rng.randrange(size)]["name"],
           "origin": [rng.uniform(-5, 5) for _ in range(3)]}
    return {"name": "random-tree", "units": "cm", "tolerance": 0.1, "joints": joints,
            "tips": [tip]}


def test_float_torques_equal_the_numpy_reference_on_random_trees():
    from servokin.kinematics import Arm
    from servokin.kinematics.gravity import GravityModel

    rng = random.Random(5)
    slides = mimics = 0
    for _ in range(40):
        arm = Arm(parse_arm(_random_tree(rng, rng.randrange(2, 9))))
        model = GravityModel(arm.spec)
        slides += sum(j.kind == "prismatic" for j in arm.spec.joints)
        mimics += sum(j.mimic is not None for j in arm.spec.joints)
        for _ in range(20):
            q = [rng.uniform(lo, hi) for lo, hi in arm.limits_rad]
            assert _float_gap(model, q, rng.choice((0.0, 0.8))) < FLOAT_TOLERANCE_NM
    assert slides and mimics                  # the cases the shipped arms lack were met
