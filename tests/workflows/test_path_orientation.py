"""Path files and lines with a full orientation: quaternion and roll-pitch-yaw columns, JSON
lines, and the slerp along a segment."""

from __future__ import annotations

import math

import pytest

from servokin.errors import ConfigError
from servokin.kinematics import load_arm
from servokin.kinematics.rotations import (angle_between_rotations, matrix_from_quaternion,
                                           quaternion_from_matrix)
from servokin.workflows.path import Waypoint, plan_segment, read_path

HALF = math.sqrt(0.5)


def test_quaternion_and_rpy_columns(tmp_path):
    file = tmp_path / "p.csv"
    file.write_text(f"1,2,3,{HALF},0,{HALF},0\n")          # seven values: x,y,z,qw,qx,qy,qz
    (point,) = read_path(file)
    assert point.orientation == pytest.approx((HALF, 0.0, HALF, 0.0))
    file.write_text("x,y,z,rpy_r,rpy_p,rpy_y\n1,2,3,0,90,0\n")
    (by_rpy,) = read_path(file)
    assert by_rpy.orientation == pytest.approx(point.orientation)
    file.write_text('{"x": 1, "y": 2, "z": 3, "quat": [2, 0, 2, 0]}\n'
                    '{"x": 1, "y": 2, "z": 3, "rpy": [0, 90, 0]}\n')
    assert all(w.orientation == pytest.approx(point.orientation) for w in read_path(file))


@pytest.mark.parametrize("text, words", [
    ("x,y,z,qw,qx,qy\n1,2,3,1,0,0\n", "needs qw, qx, qy and qz"),
    ("x,y,z,qw,qx,qy,qz,pitch\n1,2,3,1,0,0,0,-90\n", "not both"),
    ("1,2,3,0,0,0,0\n", "must not be zero"),
    ('{"x": 1, "y": 2, "z": 3, "quat": [1, 0]}\n', "quat must be 4 numbers"),
])
def test_bad_orientations_in_a_path_file_name_the_line(tmp_path, text, words):
    file = tmp_path / "p.csv"
    file.write_text(text)
    with pytest.raises(ConfigError, match=words) as caught:
        read_path(file)
    assert "line" in str(caught.value)


def test_a_segment_slerps_from_the_start_orientation_to_the_waypoints():
    arm = load_arm("tests/kinematics/data/six_spherical.urdf")
    chain = arm.chain()
    start_deg = [20.0, 10.0, 60.0, 10.0, -30.0, 5.0]
    start_rad = [math.radians(v) for v in start_deg]
    frame = chain.frame_code.tip_frame(start_rad)
    # the end: a pose of the arm 10-25° away in every joint
    goal = chain.frame_code.tip_frame([math.radians(v + d) for v, d in
                                       zip(start_deg, (10, -15, 20, 25, 15, -20))])
    end_rotation, end = goal[3:], goal[:3]
    segment = plan_segment(arm, start_deg, frame[:3], Waypoint(
        end, orientation=quaternion_from_matrix(end_rotation)), tip=None, spacing=0.005)
    total = angle_between_rotations(frame[3:], end_rotation)
    previous = None
    for point, pose in zip(segment.points, segment.poses_deg):
        reached = chain.frame_code.tip_frame([math.radians(v) for v in pose])
        assert math.dist(reached[:3], point) <= arm.tolerance
        f = math.dist(point, frame[:3]) / math.dist(end, frame[:3])
        # the orientation due at that fraction of the way, about one fixed axis
        assert angle_between_rotations(reached[3:], frame[3:]) == pytest.approx(
            f * total, abs=math.radians(0.2))
        if previous is not None:
            assert max(abs(a - b) for a, b in zip(pose, previous)) <= 10.0
        previous = pose
    assert angle_between_rotations(chain.frame_code.tip_frame(
        [math.radians(v) for v in segment.poses_deg[-1]])[3:],
        matrix_from_quaternion(quaternion_from_matrix(end_rotation))) <= math.radians(0.1)
