"""Straight lines and path files: planning waypoint by waypoint, the checks, the files."""

from __future__ import annotations

import math

import pytest

from servokin.errors import ConfigError, UnreachableError
from servokin.kinematics import load_arm, solve
from servokin.kinematics.pose import angle_between, approach_from_pitch
from servokin.workflows import path as paths
from servokin.workflows.path import Waypoint, distance_to_segment, plan_path, plan_segment, read_path


def _rest(arm):
    start = [math.degrees(v) if r else v for v, r in zip(arm.rest_rad, arm.revolute)]
    return start, arm.fk(list(arm.rest_rad)).tip


def _fk_tip(arm, pose_deg):
    return arm.fk([math.radians(v) if r else v for v, r in zip(pose_deg, arm.revolute)]).tip


@pytest.mark.parametrize("arm_file, end", [("calibration/thesis-arm.toml", (1.5, 5.0, 1.8)),
                                           ("calibration/so101-arm.toml", (0.25, 0.05, 0.1))])
def test_a_line_is_solved_point_by_point_on_the_segment(arm_file, end):
    arm = load_arm(arm_file)
    start, tip = _rest(arm)
    segment = plan_segment(arm, start, tip, Waypoint(end), tip=None,
                           spacing=0.005 * arm.chain().reach)
    assert segment.points[-1] == pytest.approx(end)
    previous = start
    for point, pose in zip(segment.points, segment.poses_deg):
        assert distance_to_segment(point, tip, end) < 1e-9
        # each pose puts the tip at its waypoint (its own forward kinematics) ...
        assert math.dist(_fk_tip(arm, pose), point) <= arm.tolerance
        # ... within the limits, and no joint jumps between neighbours
        for value, (lo, hi), revolute in zip(pose, arm.limits_deg, arm.revolute):
            assert lo - 1e-9 <= value <= hi + 1e-9
        assert max(abs(a - b) for a, b in zip(pose, previous)) <= paths.JUMP_LIMIT_DEG
        previous = pose


def test_a_pitch_goal_is_held_along_a_line_that_starts_with_it():
    arm = load_arm("calibration/so101-arm.toml")
    start, tip = _rest(arm)
    first = plan_segment(arm, start, tip, Waypoint((0.22, 0.0, 0.05), pitch_deg=-90),
                         tip=None, spacing=0.003)
    line = plan_segment(arm, first.poses_deg[-1], first.end,
                        Waypoint((0.26, 0.03, 0.05), pitch_deg=-90), tip=None, spacing=0.003)
    for pose in line.poses_deg:
        axis = arm.tool_axis([math.radians(v) for v in pose])
        assert math.degrees(math.acos(max(-1.0, -axis[2]))) <= 0.5


def test_a_line_out_of_the_workspace_is_refused_naming_where():
    arm = load_arm("calibration/so101-arm.toml")
    start, tip = _rest(arm)
    with pytest.raises(UnreachableError, match="leaves what the arm can reach at"):
        plan_segment(arm, start, tip, Waypoint((0.7, 0.0, 0.2)), tip=None, spacing=0.005)


def test_a_joint_that_would_jump_refuses_the_line(monkeypatch):
    monkeypatch.setattr(paths, "JUMP_LIMIT_DEG", 1e-3)
    monkeypatch.setattr(paths, "JUMP_SPLITS", 1)
    arm = load_arm("calibration/thesis-arm.toml")
    start, tip = _rest(arm)
    with pytest.raises(UnreachableError, match="to jump"):
        plan_segment(arm, start, tip, Waypoint((1.5, 5.0, 1.8)), tip=None, spacing=0.05)


@pytest.mark.parametrize("arm_file, path_file", [
    ("calibration/so101-arm.toml", "calibration/so101-square.csv"),
    ("calibration/so101-arm.toml", "calibration/so101-circle.csv"),
    ("calibration/thesis-arm.toml", "calibration/thesis-rectangle.csv")])
def test_the_shipped_paths_plan_from_the_rest_pose(arm_file, path_file):
    arm = load_arm(arm_file)
    waypoints = read_path(path_file)
    start, tip = _rest(arm)
    segments = plan_path(arm, start, tip, waypoints, tip=None,
                         spacing=0.01 * arm.chain().reach)
    assert [s.end for s in segments] == [w.point for w in waypoints]


def test_path_files_csv_header_and_json_lines(tmp_path):
    file = tmp_path / "p.csv"
    file.write_text("# comment\nx,y,z,roll\n1,2,3,10\n\n4,5,6,-5  # end\n")
    assert read_path(file) == [Waypoint((1, 2, 3), roll_deg=10), Waypoint((4, 5, 6),
                                                                          roll_deg=-5)]
    file.write_text("1,2,3\n1,2,3,-90\n1,2,3,0,0,-1\n")
    assert [w.pitch_deg for w in read_path(file)] == [None, -90, None]
    assert read_path(file)[2].approach == (0, 0, -1)
    file.write_text('{"x": 1, "y": 2, "z": 3, "approach": [0, 0, -1]}\n')
    assert read_path(file) == [Waypoint((1, 2, 3), approach=(0, 0, -1))]


@pytest.mark.parametrize("text, message", [
    ("1,2\n", "line 1"), ("1,2,x\n", "numbers"), ("1,2,nan\n", "finite"),
    ('{"x": 1, "y": 2}\n', "missing z"), ('{"x": 1, "y": 2, "z": 3, "w": 4}\n', "unknown key"),
    ("x,y,z,pitch,ax,ay,az\n1,2,3,4,0,0,1\n", "not both"), ("# nothing\n", "no waypoints")])
def test_bad_path_files_say_which_line(tmp_path, text, message):
    file = tmp_path / "bad.csv"
    file.write_text(text)
    with pytest.raises(ConfigError, match=message):
        read_path(file)


def test_a_straight_down_line_turns_the_free_roll_where_the_wrist_meets_its_limit():
    # Straight down from (0.2, 0, 0.03) out to (0.285, 0, 0.05): near the end wrist_flex reaches
    # its 95° limit with wrist_roll where it started; the roll is free (no roll goal), and
    # turning it moves the wrist (the tip sits off the roll axis), so the line goes on with
    # the roll turning from where it was rather than jumping to another branch.
    arm = load_arm("calibration/so101-arm.toml")
    begin = solve(arm, (0.2, 0.0, 0.03), pitch_deg=-90)
    start = [math.degrees(v) for v in begin.angles_rad] + [0.0]
    line = plan_segment(arm, start, _fk_tip(arm, start),
                        Waypoint((0.285, 0.0, 0.05), pitch_deg=-90), tip=None,
                        spacing=paths.spacing_for(arm, None, 0.1 * arm.chain().reach, 50.0))
    previous = start
    for point, pose in zip(line.points, line.poses_deg):
        assert math.dist(_fk_tip(arm, pose), point) <= arm.tolerance
        axis = arm.tool_axis([math.radians(v) for v in pose])
        assert math.degrees(math.acos(max(-1.0, -axis[2]))) <= 0.5
        for value, (lo, hi) in zip(pose, arm.limits_deg):
            assert lo - 1e-9 <= value <= hi + 1e-9
        assert max(abs(a - b) for a, b in zip(pose, previous)) <= paths.JUMP_LIMIT_DEG
        previous = pose
    roll = arm.joint_names.index("wrist_roll")
    assert start[roll] == pytest.approx(0.0, abs=1e-6)
    assert abs(line.poses_deg[-1][roll]) > 20.0


@pytest.mark.parametrize("side", [0.05, -0.05])
def test_a_line_whose_end_cannot_take_its_approach_says_so(side):
    # Straight down at (0.2, ±0.05, 0.1) needs wrist_flex at 99° or more whatever the roll
    # (its limit is 95°): the line from the rest pose follows its branch until the wrist
    # reaches the limit, about 90 % of the way; the refusal says where, and that the end
    # itself cannot take its approach.
    arm = load_arm("calibration/so101-arm.toml")
    start, tip = _rest(arm)
    with pytest.raises(UnreachableError) as caught:
        plan_segment(arm, start, tip, Waypoint((0.2, side, 0.1), pitch_deg=-90), tip=None,
                     spacing=paths.spacing_for(arm, None, 0.1 * arm.chain().reach, 50.0))
    message = str(caught.value)
    assert "% of the way" in message and "its end cannot be reached" in message
    assert "cannot be taken at (0.2, " in message and "pitch -85.8°" in message
    with pytest.raises(UnreachableError):
        solve(arm, (0.2, side, 0.1), pitch_deg=-90)


def test_a_pitch_that_turning_evenly_cannot_follow_turns_over_the_second_half():
    # From the rest pose (pointing level) straight down to (0.29, 0, 0.05): turning evenly, the
    # pitch due at 97 % of the way (-87°) cannot be taken there (-86.5° can), though the end
    # takes -90°. Held level over the first half and turned over the second, the line plans.
    arm = load_arm("calibration/so101-arm.toml")
    start, tip = _rest(arm)
    end = Waypoint((0.29, 0.0, 0.05), pitch_deg=-90)
    spacing = paths.spacing_for(arm, None, 0.1 * arm.chain().reach, 50.0)
    first = [math.radians(v) for v in start]
    with pytest.raises(UnreachableError, match="97 % of the way"):
        paths._plan_segment(arm, first, tip, end, tip=None, spacing=spacing, solver="auto",
                            limits=None, turning=paths._goal_blend(arm, first, None, end),
                            schedule=paths.TURN_SCHEDULES[0][1])
    line = plan_segment(arm, start, tip, end, tip=None, spacing=spacing)
    chain = arm.chain()
    previous = start
    for point, pose in zip(line.points, line.poses_deg):
        f = math.dist(tip, point) / math.dist(tip, end.point)
        pitch = -90.0 * max(0.0, 2.0 * f - 1.0)
        wanted = approach_from_pitch(chain, point, math.radians(pitch))
        axis = arm.tool_axis([math.radians(v) for v in pose])
        assert math.degrees(angle_between(axis, wanted)) <= 0.5
        assert math.dist(_fk_tip(arm, pose), point) <= arm.tolerance
        for value, (lo, hi) in zip(pose, arm.limits_deg):
            assert lo - 1e-9 <= value <= hi + 1e-9
        assert max(abs(a - b) for a, b in zip(pose, previous)) <= paths.JUMP_LIMIT_DEG
        previous = pose
    assert line.points[-1] == pytest.approx(end.point)


def test_a_line_no_turn_can_follow_says_every_turn_was_tried():
    arm = load_arm("calibration/so101-arm.toml")
    start, tip = _rest(arm)
    with pytest.raises(UnreachableError) as caught:
        plan_segment(arm, start, tip, Waypoint((0.2, 0.05, 0.1), pitch_deg=-90), tip=None,
                     spacing=paths.spacing_for(arm, None, 0.1 * arm.chain().reach, 50.0))
    message = str(caught.value)
    assert "turning the pose goal over the second half does not plan either" in message
    assert message.endswith("nothing moved") and message.count("nothing moved") == 1


def test_a_line_from_a_pose_off_the_closed_forms_branches_carries_on_next_to_it():
    # At (0.3, -0.05, 0.05) with pitch -85 no closed-form pose is within the limits: the one
    # found (dls) meets the goal within the tolerances with wrist_roll near 98°, where every
    # closed-form pose a waypoint on is a roll jump away. The line carries on next to it.
    arm = load_arm("calibration/so101-arm.toml")
    begin = solve(arm, (0.3, -0.05, 0.05), pitch_deg=-85)
    assert begin.solver == "dls"
    start = [math.degrees(v) for v in begin.angles_rad] + [0.0]
    end = (0.2, -0.05, 0.1)
    spacing = paths.spacing_for(arm, None, 0.1 * arm.chain().reach, 50.0)
    line = plan_segment(arm, start, _fk_tip(arm, start), Waypoint(end, pitch_deg=-85),
                        tip=None, spacing=spacing)
    chain = arm.chain()
    previous = start
    for point, pose in zip(line.points, line.poses_deg):
        assert math.dist(_fk_tip(arm, pose), point) <= arm.tolerance
        wanted = approach_from_pitch(chain, point, math.radians(-85))
        axis = arm.tool_axis([math.radians(v) for v in pose])
        assert math.degrees(angle_between(axis, wanted)) <= 0.5
        for value, (lo, hi) in zip(pose, arm.limits_deg):
            assert lo - 1e-9 <= value <= hi + 1e-9
        assert max(abs(a - b) for a, b in zip(pose, previous)) <= paths.JUMP_LIMIT_DEG
        previous = pose
    # the waypoints stay about one spacing apart (the line keeps its pace)
    assert len(line.points) <= math.ceil(math.dist(line.start, end) / spacing) + 2 * paths.JUMP_SPLITS


def test_the_shipped_square_meets_its_far_corners_without_turning_the_roll():
    # Straight down at the square's far corners (x = 0.28) wrist_flex is at its limit: they
    # are met within the tolerances next to the previous pose rather than by the exact pose
    # a sudden roll turn away (8.8° within one waypoint).
    arm = load_arm("calibration/so101-arm.toml")
    start, tip = _rest(arm)
    segments = plan_path(arm, start, tip, read_path("calibration/so101-square.csv"), tip=None,
                         spacing=paths.spacing_for(arm, None, 0.1 * arm.chain().reach, 50.0))
    previous = segments[0].poses_deg[-1]       # the first segment turns from the rest pose
    for segment in segments[1:]:
        for point, pose in zip(segment.points, segment.poses_deg):
            assert math.dist(_fk_tip(arm, pose), point) <= arm.tolerance
            axis = arm.tool_axis([math.radians(v) for v in pose])
            assert math.degrees(math.acos(max(-1.0, -axis[2]))) <= 0.5
            assert max(abs(a - b) for a, b in zip(pose, previous)) <= 2.0
            previous = pose
