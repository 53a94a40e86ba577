"""The study's walk: the timer, the skeletons, the rectangle and its corners, the reaching hand,
checked against the study's rule written out here independently of the code."""

from __future__ import annotations

import math

import numpy as np
import pytest

from servokin.errors import ConfigError, UsageError
from servokin.kinematics import load_arm
from servokin.workflows.keyframes import load_keyframes
from servokin.workflows.walk import (HANDS, METHODS, Walk, is_figure, load_skeletons,
                                     pick_hand, place_on_path, pose_at)

HUMAN = "calibration/human.toml"
WALK = "calibration/human-walk.keyframes.toml"


@pytest.fixture(scope="module")
def human():
    return load_arm(HUMAN)


@pytest.fixture(scope="module")
def skeletons(human):
    return load_skeletons(human, WALK)


def make_walk(human, skeletons, **options):
    poses, names = skeletons
    return Walk(human, poses, skeleton_names=names, **options)


# -- the figure ---------------------------------------------------------------------------------

def test_the_thesis_arm_is_the_figures_left_arm_exactly(human):
    thesis = load_arm("calibration/thesis-arm.toml")
    rng = np.random.default_rng(15)
    low = np.array([lo for lo, _ in human.limits_rad])
    high = np.array([hi for _, hi in human.limits_rad])
    left = [human.joint_names.index(n) for n in
            ("left_shoulder_ud", "left_shoulder_lr", "left_elbow")]
    for _ in range(200):
        q = rng.uniform(low, high)          # every joint random, the other limbs included
        expected = thesis.fk(q[left]).tips["hand"]
        assert np.allclose(human.fk(q).tips["left_hand"], expected, atol=1e-12)
    assert [human.limits_deg[i] for i in left] == list(thesis.limits_deg)


def test_the_figure_has_the_studys_tips_and_stands_on_the_floor(human):
    assert is_figure(human)
    assert human.tips[:2] == ("left_hand", "right_hand")
    standing = load_skeletons(human, WALK)[0][0]
    fk = human.fk(np.radians(standing))
    for foot in ("left_foot", "right_foot"):
        assert fk.tips[foot][1] == pytest.approx(0.0, abs=1e-12)     # toes on the floor
    assert fk.tips["head"][1] > fk.joints["neck_turn"][1] > fk.joints["left_shoulder_ud"][1]
    # standing, the hands hang beside the hips (arms down), mirrored
    left, right = fk.tips["left_hand"], fk.tips["right_hand"]
    assert left[1] < 4.0 and left[0] == pytest.approx(-right[0])


def test_ik_routes_a_target_to_the_arm_that_reaches_it(human):
    from servokin.kinematics import solve

    assert solve(human, (1.5, 5.5, 2.0)).tip_name == "left_hand"
    assert solve(human, (-1.5, 5.5, 2.0)).tip_name == "right_hand"
    result = solve(human, (-1.5, 5.5, 2.0))
    assert math.dist(human.fk([0.0] * 3 + [math.radians(a) for a in result.angles_deg]
                              + [0.0] * 10).tips["right_hand"], (-1.5, 5.5, 2.0)) < 0.01


# -- the keyframes and the timer ----------------------------------------------------------------

def test_the_walk_file_holds_standing_and_five_strides_within_the_limits(human, skeletons):
    poses, names = skeletons
    assert names == ("standing", "stride 1", "stride 2", "stride 3", "stride 4", "stride 5")
    low = np.array([lo for lo, _ in human.limits_deg])
    high = np.array([hi for _, hi in human.limits_deg])
    assert np.all(poses >= low) and np.all(poses <= high)
    assert load_keyframes(WALK).arm == "human.toml"


def test_one_skeleton_every_200_frames_in_the_studys_order(human, skeletons):
    poses, _ = skeletons
    walk = make_walk(human, skeletons, ball=None)
    assert np.allclose(walk.pose_deg, poses[0])         # frame 0: standing
    # standing -> stride 1 -> ... -> stride 5 -> stride 1 -> ...
    expected = [1, 2, 3, 4, 5, 1, 2, 3]
    for key in expected:
        walk.step(200)                                   # +5 a frame: 1000 per skeleton
        assert walk.timer == 1000 * walk.frame / 200
        assert np.allclose(walk.pose_deg, poses[key]), (walk.frame, key)
    # half way between two skeletons, the pose is half way
    walk.step(100)
    assert np.allclose(walk.pose_deg, (poses[3] + poses[4]) / 2)


def test_pose_between_skeletons_is_linear(skeletons):
    poses, _ = skeletons
    assert np.allclose(pose_at(250.0, poses), 0.75 * poses[0] + 0.25 * poses[1])
    assert np.allclose(pose_at(5000.0 + 600.0, poses), 0.4 * poses[5] + 0.6 * poses[1])


def test_speed_multiplies_the_timers_gain(human, skeletons):
    walk = make_walk(human, skeletons, speed=4.0, ball=None)
    walk.step(50)
    assert walk.timer == 50 * 5 * 4.0
    assert np.allclose(walk.pose_deg, skeletons[0][1])


# -- the rectangle -------------------------------------------------------------------------------

def studys_place(frames: int, width: float, depth: float, speed: float = 1.0):
    """The rule, frame by frame: move Δtimer/1000 in the heading; turn 90° at each corner."""
    x, z = -width / 2, -depth / 2
    heading = (1.0, 0.0)
    left_on_side = width
    sides = [width, depth]
    side = 0
    corners = 0
    for _ in range(frames):
        move = 5 * speed / 1000
        while move > 1e-12:
            step = min(move, left_on_side)
            x, z = x + heading[0] * step, z + heading[1] * step
            move -= step
            left_on_side -= step
            if left_on_side <= 1e-12:
                heading = (-heading[1], heading[0])      # +x -> +z -> -x -> -z
                side += 1
                corners += 1
                left_on_side = sides[side % 2]
    return x, z, heading, corners


@pytest.mark.parametrize("frames,size,speed", [(1, (8.0, 5.0), 1.0), (1600, (8.0, 5.0), 1.0),
                                               (2700, (8.0, 5.0), 1.0), (999, (6.0, 4.0), 3.0),
                                               (5300, (3.0, 2.0), 2.5)])
def test_the_figure_is_where_the_rule_puts_it_after_n_frames(human, skeletons, frames, size,
                                                              speed):
    walk = make_walk(human, skeletons, path_size=size, speed=speed, ball=None)
    walk.step(frames)
    x, z, heading, corners = studys_place(frames, *size, speed=speed)
    place = walk.placement
    assert (place.x, place.z) == pytest.approx((x, z), abs=1e-6)
    assert walk.distance == pytest.approx(frames * 5 * speed / 1000)
    assert place.corners == corners
    # heading: the direction the figure's forward (+z of its frame) points on the floor
    forward = walk.rotation @ np.array([0.0, 0.0, 1.0])
    assert (forward[0], forward[2]) == pytest.approx(heading, abs=1e-12)
    # the figure's frame is moved there: its base point is on the path, on the floor
    assert walk.to_world([0.0, 0.0, 0.0])[0] == pytest.approx((x, 0.0, z), abs=1e-6)


def test_a_lap_is_the_perimeter_and_four_right_angle_turns():
    width, depth = 8.0, 5.0
    headings = []
    for k in range(2601):                    # 26 units at 0.01
        place = place_on_path(k * 0.01, width, depth)
        if not headings or headings[-1] != place.heading_deg:
            headings.append(place.heading_deg)
    assert headings == [90.0, 0.0, -90.0, 180.0, 90.0]
    end = place_on_path(2 * (width + depth), width, depth)
    assert (end.x, end.z, end.corners) == pytest.approx((-4.0, -2.5, 4))
    # each turn is 90 degrees, always the same way
    turns = [((b - a + 180) % 360) - 180 for a, b in zip(headings, headings[1:])]
    assert turns == [-90.0] * 4


# -- reaching --------------------------------------------------------------------------------

@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("ball,hand", [((1.4, 5.2, 2.0), "left_hand"),
                                       ((-1.6, 5.8, 1.8), "right_hand")])
def test_the_arm_whose_workspace_holds_the_ball_reaches_it(human, skeletons, method, ball,
                                                           hand):
    walk = make_walk(human, skeletons, ball=ball, method=method)
    walk.step(150)
    assert walk.active == hand
    fk = walk.fk()
    assert math.dist(fk.tips[hand], ball) <= human.tolerance
    # the other arm swings with the walk, exactly the skeletons' pose
    other = human.chain(HANDS[1 - HANDS.index(hand)]).joint_names
    assert len(other) == 3
    index = [human.joint_names.index(n) for n in other]
    assert np.allclose(walk.pose_deg[index], pose_at(walk.timer, skeletons[0])[index])
    low = np.array([lo for lo, _ in human.limits_deg])
    high = np.array([hi for _, hi in human.limits_deg])
    assert np.all(walk.pose_deg >= low - 1e-9) and np.all(walk.pose_deg <= high + 1e-9)


def test_the_ball_crossing_over_hands_it_to_the_other_arm(human, skeletons):
    walk = make_walk(human, skeletons, ball=(1.4, 5.2, 2.0))
    walk.step(100)
    assert walk.active == "left_hand"
    walk.move_ball(dx=-2.8)                         # to the right side of the figure
    walk.step(150)
    assert walk.active == "right_hand"
    assert walk.hand_error("right_hand") <= human.tolerance
    assert walk.reach_frames["left_hand"] > 0 and walk.reach_frames["right_hand"] > 0


def test_a_ball_out_of_reach_leaves_both_arms_swinging(human, skeletons):
    walk = make_walk(human, skeletons, ball=(0.0, 5.0, 6.0))
    assert pick_hand(human, (0.0, 5.0, 6.0)) is None
    walk.step(300)
    assert walk.active is None
    assert np.allclose(walk.pose_deg, pose_at(walk.timer, skeletons[0]))


def test_keys_one_step_method_and_figure(human, skeletons):
    walk = make_walk(human, skeletons, ball=(1.4, 5.2, 2.0), method="jacobian")
    walk.toggle_reaching()                          # reach only on e
    walk.step(10)
    still = walk.hand_error("left_hand")
    steps = walk.reach_steps
    walk.one_step()
    assert walk.reach_steps == steps + 1
    assert walk.hand_error("left_hand") < still
    assert walk.toggle_method() == "ccd" and walk.toggle_method() == "jacobian"
    assert walk.toggle_figure() is False and walk.toggle_figure() is True


def test_hands_paths_follow_the_hands_on_the_floor(human, skeletons):
    walk = make_walk(human, skeletons, ball=None)
    walk.step(40)
    for hand in HANDS:
        trail = walk.trails[hand]
        assert len(trail) == 41
        assert trail[-1] == pytest.approx(tuple(walk.to_world(walk.fk().tips[hand])[0]))


def test_bad_input_is_refused_with_a_clear_error(human, skeletons):
    with pytest.raises(UsageError, match="positive"):
        make_walk(human, skeletons, path_size=(0.0, 3.0))
    with pytest.raises(UsageError, match="speed"):
        make_walk(human, skeletons, speed=float("nan"))
    with pytest.raises(UsageError, match="ccd or jacobian"):
        make_walk(human, skeletons, method="dls")
    with pytest.raises(ConfigError, match="whole figure"):
        Walk(load_arm("calibration/upper-body.toml"), skeletons[0])
