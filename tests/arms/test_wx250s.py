"""The shipped WidowX-250 6DOF (wx250s.urdf, wx250s-arm.toml) against independent truth:
Trossen's own product-of-exponentials model of the arm, forward kinematics stored from
pinocchio, pinocchio itself when it is installed, and the numbers of Interbotix's xacro."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from servokin.calibration import load_calibration
from servokin.kinematics import load_arm
from servokin.resources import resolve

URDF = resolve("calibration/wx250s.urdf")
ARM_JOINTS = ("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate")
TIP = "wx250s/ee_gripper_link"

# Trossen Robotics, interbotix_xsarms_docs, specifications/wx250s.rst ("Kinematic Properties:
# Product of Exponentials", commit 58c2883): the home pose M of the end effector and the
# space-frame screw axes (w, v) of the six arm joints, from the manufacturer's documents rather
# than from its URDF.
TROSSEN_M = np.array([[1.0, 0.0, 0.0, 0.458325], [0.0, 1.0, 0.0, 0.0],
                      [0.0, 0.0, 1.0, 0.36065], [0.0, 0.0, 0.0, 1.0]])
TROSSEN_SLIST = np.array([
    [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, -0.11065, 0.0, 0.0],
    [0.0, 1.0, 0.0, -0.36065, 0.0, 0.04975],
    [1.0, 0.0, 0.0, 0.0, 0.36065, 0.0],
    [0.0, 1.0, 0.0, -0.36065, 0.0, 0.29975],
    [1.0, 0.0, 0.0, 0.0, 0.36065, 0.0]])

# pinocchio 3.8.0 (pip "pin"), buildModelFromUrdf of calibration/wx250s.urdf and
# framesForwardKinematics, printed to 12 digits: (joint values in radians, waist .. gripper)
# -> {frame: (position in m, x axis of the frame in the base frame)}. The x axis of
# ee_gripper_link is the arm file's tool axis.
PINOCCHIO = [
    ((0.3, -0.4, 0.5, 0.6, -0.7, 0.8, 0.0), {
        TIP: ((0.328787316389, 0.0413270264001, 0.407114620451),
              (0.885237773132, -0.106922555381, 0.452682727935)),
        "wx250s/wrist_link": ((0.188410736515, 0.0582822706197, 0.335330456869), None)}),
    ((-1.2, 0.9, -1.1, -2.0, 1.5, -2.5, 0.0), {
        TIP: ((0.0361398858582, -0.48988719286, 0.34349087155),
              (-0.850139609342, -0.316417349259, 0.420883244755)),
        "wx250s/wrist_link": ((0.17095077441, -0.439711311701, 0.276749311012), None)}),
    ((2.5, 1.5, -2.0, 1.0, 2.0, 3.0, 0.5), {
        TIP: ((-0.434512898134, 0.17314076271, 0.0985578003084),
              (-0.354040241306, -0.690593007526, -0.630663781656)),
        "wx250s/wrist_link": ((-0.378370966868, 0.282651548878, 0.198565309484), None)}),
]


@pytest.fixture(scope="module")
def arm():
    return load_arm("wx250s-arm.toml")


def _screw_exp(screw: np.ndarray, theta: float) -> np.ndarray:
    """exp([S] theta) for a unit-rotation screw (w, v): Rodrigues for the rotation, and the
    translation (I theta + (1 - cos) [w] + (theta - sin) [w]^2) v (Lynch & Park, 3.88)."""
    w, v = screw[:3], screw[3:]
    wx = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    rotation = np.eye(3) + math.sin(theta) * wx + (1 - math.cos(theta)) * wx @ wx
    g = np.eye(3) * theta + (1 - math.cos(theta)) * wx + (theta - math.sin(theta)) * wx @ wx
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rotation, g @ v
    return out


def trossen_fk(q6) -> np.ndarray:
    pose = np.eye(4)
    for screw, theta in zip(TROSSEN_SLIST, q6):
        pose = pose @ _screw_exp(screw, theta)
    return pose @ TROSSEN_M


def test_the_home_pose_is_trossens(arm):
    assert arm.fk([0.0] * 7).tip == pytest.approx((0.458325, 0.0, 0.36065), abs=1e-12)
    assert arm.tool_axis([0.0] * 7) == pytest.approx((1.0, 0.0, 0.0), abs=1e-12)


def test_forward_kinematics_matches_trossens_product_of_exponentials(arm):
    rng = np.random.default_rng(250)
    limits = np.radians(np.array(arm.limits_deg[:6]))
    for _ in range(300):
        q6 = rng.uniform(limits[:, 0], limits[:, 1])
        q = [*q6, rng.uniform(-0.3, 1.2)]          # the gripper does not move the tip
        pose = trossen_fk(q6)
        assert arm.fk(q).tip == pytest.approx(tuple(pose[:3, 3]), abs=1e-12)
        assert arm.tool_axis(q) == pytest.approx(tuple(pose[:3, 0]), abs=1e-12)


@pytest.mark.parametrize("q,frames", PINOCCHIO, ids=["a", "b", "c"])
def test_forward_kinematics_matches_stored_pinocchio_numbers(arm, q, frames):
    tips = arm.fk(q).tips
    for frame, (position, x_axis) in frames.items():
        assert tips[frame] == pytest.approx(position, abs=1e-9)
        if x_axis is not None:
            assert arm.tool_axis(q) == pytest.approx(x_axis, abs=1e-9)


def test_every_link_matches_pinocchio_when_it_is_installed(arm):
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromUrdf(str(URDF))
    data = model.createData()
    rng = np.random.default_rng(23)
    limits = np.radians(np.array(arm.limits_deg))
    for _ in range(100):
        q7 = rng.uniform(limits[:, 0], limits[:, 1])
        config = pin.neutral(model)
        for name, value in zip(arm.joint_names, q7):
            joint = model.joints[model.getJointId(name)]
            if joint.nq == 2:                          # continuous: (cos, sin)
                config[joint.idx_q:joint.idx_q + 2] = (math.cos(value), math.sin(value))
            else:
                config[joint.idx_q] = value
        pin.framesForwardKinematics(model, data, config)
        for name, position in arm.fk(list(q7)).tips.items():
            found = data.oMf[model.getFrameId(name)].translation
            assert position == pytest.approx(tuple(found), abs=1e-12), name


def test_joints_limits_and_axes_are_the_xacros(arm):
    assert arm.joint_names == (*ARM_JOINTS, "gripper")
    assert arm.default_tip == TIP and arm.tools == ("gripper",)
    assert arm.chain().joint_names == ARM_JOINTS
    # wx250s.urdf.xacro: pi_offset 0.00001; radians(-108)..radians(114), (-123, 92), (-100, 123)
    full = math.degrees(math.pi - 0.00001)
    expected = [(-full, full), (-108, 114), (-123, 92), (-full, full), (-100, 123),
                (-full, full), (-180, 180)]
    assert [tuple(lim) for lim in arm.limits_deg] == [pytest.approx(e, abs=1e-9)
                                                      for e in expected]
    root = ET.parse(URDF).getroot()
    joints = {j.get("name"): j for j in root.iter("joint")}
    axes = {name: joints[name].find("axis").get("xyz") for name in (*ARM_JOINTS, "gripper")}
    assert axes == {"waist": "0 0 1", "shoulder": "0 1 0", "elbow": "0 1 0",
                    "forearm_roll": "1 0 0", "wrist_angle": "0 1 0", "wrist_rotate": "1 0 0",
                    "gripper": "1 0 0"}
    origins = {name: joints[name].find("origin").get("xyz") for name in ARM_JOINTS}
    assert origins == {"waist": "0 0 0.072", "shoulder": "0 0 0.03865",
                       "elbow": "0.04975 0 0.25", "forearm_roll": "0.175 0 0",
                       "wrist_angle": "0.075 0 0", "wrist_rotate": "0.065 0 0"}


def test_every_link_keeps_its_published_inertial():
    root = ET.parse(URDF).getroot()
    links = root.findall("link")
    assert len(links) == 14 and all(link.find("inertial") is not None for link in links)
    masses = {link.get("name"): float(link.find("inertial/mass").get("value"))
              for link in links}
    # the xacro's masses (kg); the sum as pinocchio 3.8.0 reads the file
    assert masses["wx250s/upper_arm_link"] == 0.430811
    assert masses["wx250s/left_finger_link"] == 0.016246
    assert sum(masses.values()) == pytest.approx(2.137879, abs=1e-9)


def test_the_rest_pose_is_interbotixs_sleep_pose(arm):
    # interbotix_xsarm_control/config/wx250s.yaml: sleep_positions (radians)
    sleep = (0.0, -1.80, 1.55, 0.0, 0.8, 0.0, 0.0)
    assert np.radians(arm.rest_deg) == pytest.approx(sleep, abs=1e-6)


def test_the_calibration_covers_the_motor_configurations_limits(arm):
    calibration = load_calibration("wx250s-arm-xm430-xl430.toml", arm)
    # wx250s.yaml Min/Max_Position_Limit of each servo, by joint (ticks)
    motor_limits = {"waist": (0, 4095), "shoulder": (819, 3345), "elbow": (648, 3094),
                    "forearm_roll": (0, 4095), "wrist_angle": (910, 3447),
                    "wrist_rotate": (0, 4095)}
    for name, (low, high) in motor_limits.items():
        joint = calibration.joint(name)
        assert (joint.min_tick, joint.max_tick) == (low, high)
    # the gripper's horn travel for the fingers' 0.015..0.037 m (horn 0.014 m, arm 0.024 m)
    gripper = calibration.joint("gripper")

    def finger_m(horn_rad):    # Interbotix's convert_angular_position_to_linear
        a1 = 0.014 * math.sin(horn_rad)
        c = math.sqrt(0.014 ** 2 - a1 ** 2)
        return a1 + math.sqrt(0.024 ** 2 - c ** 2)

    low, high = (math.radians(a) for a in gripper.angle_range_deg)
    assert 0.015 <= finger_m(low) < 0.0152 and 0.0368 < finger_m(high) <= 0.037
