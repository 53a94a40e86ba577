"""URDF arms: forward kinematics against an independent reading of the same URDF, the SO-101,
mimic and fixed joints, tips at any link, and malformed files."""

from __future__ import annotations

import math
import random
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from servokin.errors import ConfigError, KinematicsError
from servokin.kinematics import Arm, load_arm, solve
from servokin.kinematics.urdf import parse_urdf
from servokin.resources import resolve

# -- an independent URDF forward kinematics: numpy 4x4 transforms, its own XML walk ---------


def _rpy(roll, pitch, yaw):
    cx, sx, cy, sy, cz, sz = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(axis, angle):
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def reference_link_frames(text: str, values: dict[str, float]) -> dict[str, np.ndarray]:
    """Every link's 4x4 transform in the root link's frame, for joint values by name (mimic
    joints computed from theirs, missing values 0), straight from the XML."""
    robot = ET.fromstring(text)
    joints = robot.findall("joint")
    children = {j.find("child").get("link") for j in joints}
    (root,) = [link.get("name") for link in robot.findall("link")
               if link.get("name") not in children]

    def value(joint):
        mimic = joint.find("mimic")
        if mimic is not None:
            master = next(j for j in joints if j.get("name") == mimic.get("joint"))
            return (float(mimic.get("multiplier", 1)) * value(master)
                    + float(mimic.get("offset", 0)))
        return values.get(joint.get("name"), 0.0)

    frames = {root: np.eye(4)}
    pending = list(joints)
    while pending:
        for joint in list(pending):
            parent = joint.find("parent").get("link")
            if parent not in frames:
                continue
            pending.remove(joint)
            origin = joint.find("origin")
            xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None
                                      else "0 0 0").split()]
            rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None
                                      else "0 0 0").split()]
            place = np.eye(4)
            place[:3, :3] = _rpy(*rpy)
            place[:3, 3] = xyz
            motion = np.eye(4)
            kind = joint.get("type")
            if kind != "fixed":
                axis = [float(v) for v in joint.find("axis").get("xyz").split()]
                if kind == "prismatic":
                    motion[:3, 3] = np.asarray(axis) / np.linalg.norm(axis) * value(joint)
                else:
                    motion[:3, :3] = _axis_angle(axis, value(joint))
            frames[joint.find("child").get("link")] = frames[parent] @ place @ motion
    return frames


# -- URDFs written for the tests -------------------------------------------------------------

TILTED = """<robot name="tilted">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0.01 -0.02 0.05" rpy="0.1 -0.2 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0.03 0.04" rpy="0.7 0.2 -1.1"/><axis xyz="1 2 2"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="b"/><child link="c"/>
    <origin xyz="0.1 0 0" rpy="-0.4 0.5 0.6"/><axis xyz="0 0.6 -0.8"/>
    <limit lower="0" upper="0.05" effort="1" velocity="1"/></joint>
  <joint name="spin" type="continuous"><parent link="c"/><child link="d"/>
    <origin xyz="0 0 0.07" rpy="1.2 -0.3 0.9"/><axis xyz="-0.3 0.1 0.9"/></joint>
  <joint name="flange" type="fixed"><parent link="d"/><child link="tool"/>
    <origin xyz="0.02 0.01 0.06" rpy="0.3 0.4 0.5"/></joint>
</robot>"""

# A gripper whose second finger mimics the first, on a wrist reached through two fixed joints,
# and a branch (a camera) hanging off the base.
MIMIC = """<robot name="mimic">
  <link name="world"/><link name="plate"/><link name="column"/><link name="arm"/>
  <link name="mount"/><link name="palm"/><link name="left"/><link name="right"/>
  <link name="camera"/>
  <joint name="bolt" type="fixed"><parent link="world"/><child link="plate"/>
    <origin xyz="0 0 0.01" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="yaw" type="revolute"><parent link="plate"/><child link="column"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="pitch" type="revolute"><parent link="column"/><child link="arm"/>
    <origin xyz="0 0 0.1" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="bracket" type="fixed"><parent link="arm"/><child link="mount"/>
    <origin xyz="0.2 0 0" rpy="0 0.3 0"/></joint>
  <joint name="wrist" type="revolute"><parent link="mount"/><child link="palm"/>
    <origin xyz="0.03 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="finger_l" type="prismatic"><parent link="palm"/><child link="left"/>
    <origin xyz="0.05 0.01 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.03" effort="1" velocity="1"/></joint>
  <joint name="finger_r" type="prismatic"><parent link="palm"/><child link="right"/>
    <origin xyz="0.05 -0.01 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.03" upper="0" effort="1" velocity="1"/>
    <mimic joint="finger_l" multiplier="-1" offset="0.001"/></joint>
  <joint name="camera_pan" type="revolute"><parent link="world"/><child link="camera"/>
    <origin xyz="-0.1 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""

# A spherical shoulder and an elbow, every joint with an rpy: the closed form applies.
SHOULDER_ELBOW = """<robot name="shoulder_elbow">
  <link name="base"/><link name="s1"/><link name="s2"/><link name="fore"/><link name="hand"/>
  <joint name="shoulder_yaw" type="revolute"><parent link="base"/><child link="s1"/>
    <origin xyz="0 0 0.1" rpy="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <joint name="shoulder_pitch" type="revolute"><parent link="s1"/><child link="s2"/>
    <origin xyz="0 0 0" rpy="0 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="s2"/><child link="fore"/>
    <origin xyz="0 0 0.15" rpy="0.1 0.1 0"/><axis xyz="0 1 0"/>
    <limit lower="0.2" upper="2.5" effort="1" velocity="1"/></joint>
  <joint name="hand_mount" type="fixed"><parent link="fore"/><child link="hand"/>
    <origin xyz="0 0 0.12" rpy="0 0 0.5"/></joint>
</robot>"""

SO101 = resolve("calibration/so101.urdf").read_text(encoding="utf-8")
KOCH = resolve("calibration/koch.urdf").read_text(encoding="utf-8")


def _random_values(arm: Arm, rng: random.Random) -> list[float]:
    return [rng.uniform(lo, hi) for lo, hi in arm.limits_rad]


@pytest.mark.parametrize("text", [TILTED, MIMIC, SHOULDER_ELBOW, SO101, KOCH],
                         ids=["tilted", "mimic", "shoulder_elbow", "so101", "koch"])
def test_fk_of_every_link_matches_an_independent_reading(text):
    arm = Arm(parse_urdf(text, "test.urdf"))
    rng = random.Random(13)
    for _ in range(25):
        q = _random_values(arm, rng)
        ours = arm.fk(q)
        frames = reference_link_frames(text, dict(zip(arm.joint_names, q)))
        for name, point in ours.tips.items():
            np.testing.assert_allclose(point, frames[name][:3, 3], rtol=0, atol=1e-12)
        for tip in arm.spec.tips:
            if arm.has_chain(tip.name):
                chain = arm.chain(tip.name)
                np.testing.assert_allclose(chain.tip_position([q[i] for i in chain.indices]),
                                           frames[tip.name][:3, 3], rtol=0, atol=1e-12)


def test_tip_rotation_is_the_link_orientation():
    arm = Arm(parse_urdf(TILTED, "tilted.urdf"))
    tool = next(t for t in arm.spec.tips if t.name == "tool")
    q = [0.3, -0.4, 0.02, 1.1]
    reference = reference_link_frames(TILTED, dict(zip(arm.joint_names, q)))
    # The tool hangs off 'spin' through the fixed flange: spin's frame times the tip's.
    spin = reference["d"]
    expected = np.linalg.inv(spin) @ reference["tool"]
    np.testing.assert_allclose(np.array(tool.rotation).reshape(3, 3), expected[:3, :3],
                               atol=1e-12)
    np.testing.assert_allclose(tool.origin, expected[:3, 3], atol=1e-12)


def test_joint_order_types_and_units():
    arm = Arm(parse_urdf(TILTED, "tilted.urdf"))
    assert arm.joint_names == ("j1", "j2", "slide", "spin")
    assert arm.units == "m"
    assert [j.kind for j in arm.joints] == ["revolute", "revolute", "prismatic", "continuous"]
    assert arm.revolute == (True, True, False, True)
    assert arm.limits_rad[3] == (-math.pi, math.pi)
    assert arm.tips[0] == "tool" and arm.default_tip == "tool"


def test_depth_first_order_and_the_longest_leaf_is_the_default_tip():
    arm = Arm(parse_urdf(MIMIC, "mimic.urdf"))
    # the camera branch is a sibling of the plate branch, after it in file order
    assert arm.joint_names == ("yaw", "pitch", "wrist", "finger_l", "camera_pan")
    assert [j.name for j in arm.spec.joints] == ["yaw", "pitch", "wrist", "finger_l",
                                                 "finger_r", "camera_pan"]
    assert arm.default_tip == "left"          # 4 driven joints: yaw, pitch, wrist, finger_l
    assert set(arm.tips) == {"column", "arm", "mount", "palm", "left", "right", "camera"}


def test_mimic_joints_follow_and_block_ik_through_them():
    arm = Arm(parse_urdf(MIMIC, "mimic.urdf"))
    q = [0.1, 0.2, 0.3, 0.02, 0.0]
    fk = arm.fk(q)
    frames = reference_link_frames(MIMIC, dict(zip(arm.joint_names, q)))
    np.testing.assert_allclose(fk.tips["right"], frames["right"][:3, 3], atol=1e-12)
    finger_r = next(j for j in arm.spec.joints if j.name == "finger_r")
    assert (finger_r.mimic.joint, finger_r.mimic.multiplier, finger_r.mimic.offset) == (
        "finger_l", -1.0, 0.001)
    assert not arm.has_chain("right")
    with pytest.raises(KinematicsError, match="mimic"):
        solve(arm, fk.tips["right"], tip="right")
    # The palm's chain does not pass through the fingers: it solves.
    result = solve(arm, fk.tips["palm"], tip="palm")
    assert result.converged and result.joint_names == ("yaw", "pitch", "wrist")


def test_a_mimic_of_a_mimic_is_followed_to_the_driven_joint():
    text = MIMIC.replace("</robot>", """
  <link name="extra"/>
  <joint name="finger_x" type="prismatic"><parent link="palm"/><child link="extra"/>
    <origin xyz="0.06 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.1" effort="1" velocity="1"/>
    <mimic joint="finger_r" multiplier="2" offset="0.005"/></joint>
</robot>""")
    arm = Arm(parse_urdf(text, "m.urdf"))
    follower = next(j for j in arm.spec.joints if j.name == "finger_x")
    assert follower.mimic.joint == "finger_l"
    assert follower.mimic.multiplier == pytest.approx(-2.0)
    assert follower.mimic.offset == pytest.approx(2 * 0.001 + 0.005)
    q = [0.0, 0.0, 0.0, 0.017, 0.0]
    frames = reference_link_frames(text, dict(zip(arm.joint_names, q)))
    np.testing.assert_allclose(arm.fk(q).tips["extra"], frames["extra"][:3, 3], atol=1e-12)


# -- the SO-101 ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def so101():
    return load_arm("calibration/so101-arm.toml")


def test_so101_joints_tip_and_the_zero_pose(so101):
    assert so101.joint_names == ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex",
                                 "wrist_roll", "gripper")
    assert so101.units == "m"
    assert so101.tips[0] == so101.default_tip == "gripper_frame_link"
    assert so101.tools == ("gripper",)
    # the jaw does not move the gripper frame: it is not in that chain
    assert so101.chain().joint_names == so101.joint_names[:5]
    assert so101.chain("moving_jaw_so101_v1_link").joint_names == so101.joint_names
    x, y, z = so101.fk([0.0] * 6).tip
    assert x == pytest.approx(0.39, abs=0.005)
    assert abs(y) < 1e-3
    assert z == pytest.approx(0.23, abs=0.01)


def test_so101_arm_file_and_its_urdf_agree(so101):
    plain = load_arm("calibration/so101.urdf")
    rng = random.Random(3)
    for _ in range(10):
        q = _random_values(plain, rng)
        assert so101.fk(q).tips == plain.fk(q).tips
    # the URDF alone picks the frame the gripper hangs from (between the jaws), not the moving
    # jaw at the end of the longest chain: ik and move solve with the five arm joints
    assert plain.default_tip == "gripper_frame_link"
    assert "gripper" not in plain.chain(plain.default_tip).joint_names


def test_so101_calibration_covers_the_limits_and_no_more(so101):
    from servokin.calibration import load_calibration

    calibration = load_calibration(resolve("calibration/so101-arm-sts3215.toml")).bind(so101)
    assert calibration.protocol == "feetech" and calibration.baud == 1_000_000
    assert [j.servo_id for j in calibration.joints] == [1, 2, 3, 4, 5, 6]
    assert {j.model for j in calibration.joints} == {"STS3215"}
    for joint, (lo, hi) in zip(calibration.joints, so101.limits_deg):
        assert joint.angle_to_ticks(lo).angle_deg == pytest.approx(lo, abs=0.05)
        assert joint.angle_to_ticks(hi).angle_deg == pytest.approx(hi, abs=0.05)
        assert joint.angle_to_ticks(hi + 5).ticks - joint.angle_to_ticks(hi).ticks == 0


def test_koch_arm_files():
    from servokin.calibration import load_calibration

    koch = load_arm("calibration/koch-arm.toml")
    assert koch.joint_names == ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex",
                                "wrist_roll", "gripper")
    assert koch.tips[0] == "gripper_tcp" and koch.tools == ("gripper",)
    assert koch.chain().joint_names == koch.joint_names[:5]
    assert koch.rest_deg == pytest.approx((0, 60, 90, 0, 0, 0))
    calibration = load_calibration(resolve("calibration/koch-arm-xl430-xl330.toml")).bind(koch)
    assert (calibration.protocol, calibration.baud) == ("dxl2", 1_000_000)
    assert [(j.servo_id, j.model) for j in calibration.joints] == [
        (1, "XL430-W250"), (2, "XL430-W250"), (3, "XL330-M288"), (4, "XL330-M288"),
        (5, "XL330-M288"), (6, "XL330-M288")]
    for joint, rest in zip(calibration.joints, koch.rest_deg):
        assert not joint.angle_to_ticks(rest).clamped


ITERATIVE = ("ccd", "jacobian", "pinv", "transpose", "dls")


@pytest.mark.parametrize("solver", ITERATIVE + ("auto",))
def test_ik_on_the_so101_for_every_solver(so101, solver):
    chain = so101.chain()
    rng = random.Random(101)
    targets = [chain.tip_position([rng.uniform(lo, hi) for lo, hi in
                                   zip(chain.lower, chain.upper)]) for _ in range(15)]
    reached = 0
    for target in targets:
        result = solve(so101, target, solver=solver)
        assert result.joint_names == chain.joint_names
        assert result.tip_name == "gripper_frame_link"
        assert all(lo - 1e-12 <= v <= hi + 1e-12
                   for v, lo, hi in zip(result.angles_rad, chain.lower, chain.upper))
        if result.converged:
            reached += 1
            assert math.dist(chain.tip_position(result.angles_rad), target) <= so101.tolerance
    needed = 1.0 if solver in ("auto", "dls") else 0.8
    assert reached >= needed * len(targets)


def test_analytic_is_refused_on_the_so101_and_solves_a_urdf_shoulder_elbow(so101):
    with pytest.raises(KinematicsError, match="closed form"):
        solve(so101, so101.fk([0.0] * 6).tip, solver="analytic")
    arm = Arm(parse_urdf(SHOULDER_ELBOW, "se.urdf"))
    assert arm.closed_form() is not None
    rng = random.Random(5)
    for _ in range(10):
        q = _random_values(arm, rng)
        target = arm.fk(q).tip
        for solver in ("analytic", *ITERATIVE, "auto"):
            result = solve(arm, target, solver=solver)
            assert result.converged, (solver, result.message)
            assert math.dist(arm.fk(result.angles_rad).tip, target) <= arm.tolerance


def test_a_tip_is_any_link_by_name(so101):
    target = so101.fk([0.2, 0.3, -0.4, 0.5, 0.0, 0.0]).tips["wrist_link"]
    result = solve(so101, target, tip="wrist_link")
    assert result.converged
    assert result.joint_names == ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex")
    with pytest.raises(KinematicsError, match="no end effector 'nowhere'"):
        solve(so101, target, tip="nowhere")


# -- malformed URDF: one line naming the file, the element and the problem ------------------

_GOOD = """<robot name="r">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""


def _swap(old: str, new: str) -> str:
    assert old in _GOOD
    return _GOOD.replace(old, new, 1)


MALFORMED = [
    ("not xml", "<robot><link", None, "not valid XML"),
    ("not a robot", "<model/>", "<model>", "top element must be <robot>"),
    ("unknown parent", _swap('<parent link="a"/>', '<parent link="nowhere"/>'),
     'joint "j2" <parent>', "no link named 'nowhere'"),
    ("unknown child", _swap('<child link="b"/>', '<child link="gone"/>'),
     'joint "j2" <child>', "no link named 'gone'"),
    ("two roots", _swap('<link name="b"/>', '<link name="b"/><link name="loose"/>'),
     "<robot>", "more than one root link (base, loose)"),
    ("cycle", _swap("</robot>", '<joint name="j3" type="fixed">'
                    '<parent link="b"/><child link="base"/></joint></robot>'),
     "<robot>", "no root link: the joints form a cycle"),
    ("cycle beside a tree", _swap("</robot>", '<link name="c"/><link name="d"/>'
                                  '<joint name="j3" type="fixed"><parent link="c"/>'
                                  '<child link="d"/></joint><joint name="j4" type="fixed">'
                                  '<parent link="d"/><child link="c"/></joint></robot>'),
     'joint "j3"', "is part of a cycle"),
    ("two parents", _swap("</robot>", '<joint name="j3" type="fixed"><parent link="base"/>'
                          '<child link="b"/></joint></robot>'),
     'joint "j3"', "already the child of joint 'j2'"),
    ("zero axis", _swap('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>'), 'joint "j2" <axis>',
     "zero vector"),
    ("lower above upper", _swap('<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n'
                                "</robot>", '<limit lower="1" upper="-1"/></joint></robot>'),
     'joint "j2" <limit>', "lower 1 must be below upper -1"),
    ("missing limit", _swap('<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n'
                            "</robot>", "</joint></robot>"), 'joint "j2" <limit>', "missing"),
    ("nan origin", _swap('<origin xyz="0 0 0.1"/>', '<origin xyz="0 nan 0.1"/>'),
     'joint "j2" <origin> xyz', "must be finite, not 'nan'"),
    ("nan limit", _swap('lower="-1" upper="1" effort="1" velocity="1"/></joint>\n</robot>',
                        'lower="NaN" upper="1"/></joint></robot>'),
     'joint "j2" <limit> lower', "must be finite"),
    ("not a number", _swap('rpy="0 0 0"', 'rpy="0 x 0"'), 'joint "j1" <origin> rpy',
     "'x' is not a number"),
    ("short xyz", _swap('<origin xyz="0 0 0.1"/>', '<origin xyz="0 0.1"/>'),
     'joint "j2" <origin> xyz', "must be 3 numbers"),
    ("floating", _swap('name="j2" type="revolute"', 'name="j2" type="floating"'),
     'joint "j2"', "type 'floating' is not supported"),
    ("planar", _swap('name="j2" type="revolute"', 'name="j2" type="planar"'),
     'joint "j2"', "type 'planar' is not supported"),
    ("unknown type", _swap('name="j2" type="revolute"', 'name="j2" type="hinge"'),
     'joint "j2"', "unknown type 'hinge'"),
    ("same joint twice", _swap('name="j2"', 'name="j1"'), 'joint "j1"', "used twice"),
    ("same link twice", _swap('<link name="b"/>', '<link name="a"/>'), 'link "a"',
     "used twice"),
    ("mimic of nothing", _swap('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/><mimic joint="jx"/>'),
     'joint "j2" <mimic>', "no movable joint named 'jx'"),
    ("mimic of itself", _swap('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/><mimic joint="j2"/>'),
     'joint "j2" <mimic>', "cycle"),
    ("no joints", '<robot name="r"><link name="base"/></robot>', "<robot>", "no joints"),
]


@pytest.mark.parametrize("text, element, problem", [m[1:] for m in MALFORMED],
                         ids=[m[0] for m in MALFORMED])
def test_malformed_urdf_is_one_line_naming_file_element_and_problem(text, element, problem):
    with pytest.raises(ConfigError) as info:
        parse_urdf(text, "arms/bad.urdf")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("arms/bad.urdf: " + (f"{element}: " if element else ""))
    assert problem in message
    assert info.value.exit_code == 2


def test_a_good_urdf_passes(tmp_path):
    assert Arm(parse_urdf(_GOOD, "good.urdf")).joint_names == ("j1", "j2")


def _arm_file(tmp_path, text: str, urdf: str = _GOOD):
    (tmp_path / "r.urdf").write_text(urdf)
    path = tmp_path / "r-arm.toml"
    path.write_text(text)
    return path


def test_a_toml_file_adds_what_urdf_lacks(tmp_path):
    path = _arm_file(tmp_path, 'urdf = "r.urdf"\ntip = "a"\ntolerance = 0.002\n'
                     'tools = ["j2"]\n[rest_deg]\nj1 = 30\n')
    arm = load_arm(path)
    assert (arm.name, arm.tips[0], arm.tolerance, arm.tools) == ("r-arm", "a", 0.002, ("j2",))
    assert arm.rest_deg == pytest.approx((30.0, 0.0))
    assert solve(arm, arm.fk([0.5, 0.0]).tips["a"]).tip_name == "a"


@pytest.mark.parametrize("text, field, problem", [
    ('urdf = "r.urdf"\ntip = "nope"\n', "tip", "no end effector 'nope'"),
    ('urdf = "r.urdf"\ntools = ["jx"]\n', "tools[0]", "no joint 'jx'"),
    ('urdf = "r.urdf"\nunits = "mm"\n', "units", "a URDF is in m"),
    ('urdf = "r.urdf"\n[rest_deg]\nj1 = 90\n', "rest_deg.j1", "outside the limits"),
    ('urdf = "r.urdf"\n[rest_deg]\nj9 = 0\n', "rest_deg.j9", "unknown key"),
    ('urdf = "r.urdf"\n[[joints]]\nname = "x"\n', "joints", "unknown key"),
    ('urdf = 3\n', "urdf", "non-empty string"),
])
def test_a_toml_file_pointing_at_a_urdf_checks_what_it_adds(tmp_path, text, field, problem):
    path = _arm_file(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_arm(path)
    assert info.value.field == field
    assert problem in str(info.value)


def test_the_urdf_a_toml_file_names_must_exist(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text('urdf = "missing.urdf"\n')
    with pytest.raises(ConfigError, match="missing.urdf: URDF file not found"):
        load_arm(path)
