"""The plot's numbers without Qt: what it draws of the arm (skeleton, view axes, bounds, the
turnable camera) and the samples it holds (history)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from servokin.kinematics import load_arm
from servokin.plot.geometry import Bounds, Camera, Skeleton, ViewAxes
from servokin.plot.history import INITIAL_CAPACITY, History
from servokin.plot.protocol import sample_tuple

from .conftest import make_stream


def test_view_axes_are_read_from_the_geometry(arm):
    thesis = ViewAxes.infer(arm)                     # y up, reaching along z
    assert (thesis.up, thesis.forward, thesis.side) == (1, 2, 0)
    so100 = ViewAxes.infer(load_arm("calibration/so100-arm.toml"))
    assert so100.up == 2                             # the SO-100 file is z-up
    # every arrangement, including those where the bare side axis would mirror the view
    every = [ViewAxes(u, f, 3 - u - f) for u in range(3) for f in range(3) if u != f]
    for axes in (thesis, so100, *every):
        forward, side, up = axes.basis()
        assert np.dot(np.cross(forward, side), up) == pytest.approx(1.0)   # right-handed


def test_the_skeleton_joins_each_joint_to_its_parent(arm):
    skeleton = Skeleton.of(arm)
    fk = arm.fk([0.3, -0.2, 0.9])
    links = skeleton.link_array(fk)
    assert links.shape == (2 * (len(skeleton.segments) - len(skeleton.root_joints)), 3)
    chain = [fk.joints[j] for j in arm.joint_names] + [fk.tips["hand"]]
    for start, end in zip(links[0::2], links[1::2]):
        assert any(np.allclose(start, a) and np.allclose(end, b)
                   for a, b in zip(chain[:-1], chain[1:]))
    body = skeleton.body_array(fk)
    assert np.allclose(body[0], 0) and np.allclose(body[1], fk.joints[skeleton.root_joints[0]])
    assert skeleton.joint_array(fk).shape == (3, 3)


def test_bounds_hold_every_reachable_point_and_the_base(arm):
    bounds = Bounds.of(arm)
    assert np.all(bounds.low <= 0) and np.all(bounds.high >= 0)
    rng = np.random.default_rng(11)
    limits = np.array(arm.limits_rad)
    for pose in rng.uniform(limits[:, 0], limits[:, 1], size=(300, 3)):
        fk = arm.fk(pose)
        for point in list(fk.joints.values()) + list(fk.tips.values()):
            assert np.all(bounds.low <= point) and np.all(point <= bounds.high)


def test_the_camera_turns_zooms_and_projects(arm):
    axes = ViewAxes.infer(arm)
    basis = axes.basis()
    camera = Camera(azimuth_deg=0.0, elevation_deg=0.0)
    centre = np.zeros(3)
    up, side = np.eye(3)[axes.up], basis[1]
    # seen from the front at eye level: up is screen up, the side axis is screen right
    assert camera.project(np.array([up]), basis, centre)[0] == pytest.approx([0.0, 1.0])
    assert camera.project(np.array([side]), basis, centre)[0] == pytest.approx([1.0, 0.0])
    assert camera.project(np.array([basis[0]]), basis, centre)[0] == pytest.approx([0, 0])
    camera.turn(90.0, 0.0)          # from the side: forward now runs across the screen
    assert abs(camera.project(np.array([basis[0]]), basis, centre)[0][0]) == pytest.approx(1)
    camera.turn(170.0, 500.0)
    assert camera.azimuth_deg == pytest.approx(-100.0) and camera.elevation_deg == 89.0
    camera.turn(math.nan, 0.0)      # ignored, never a NaN view
    assert camera.azimuth_deg == pytest.approx(-100.0)
    camera.scale(1e9)
    assert camera.zoom == 20.0
    camera.scale(-1.0)
    assert camera.zoom == 20.0


def test_history_fills_in_tips_from_forward_kinematics(arm):
    history = History(arm, window_s=10.0)
    pose = (10.0, -20.0, 30.0)
    fk_tip = arm.fk([math.radians(a) for a in pose]).tip
    assert history.append((5.0, pose, None, None, None))          # a goal only
    assert history.target_tip[0] == pytest.approx(fk_tip)          # the commanded tip
    assert np.all(np.isnan(history.achieved_tip[0]))               # nothing achieved yet
    assert np.all(np.isnan(history.present[0]))
    assert history.append((5.1, pose, pose, (1.0, 2.0, 3.0), None))
    assert history.target_tip[1] == pytest.approx((1.0, 2.0, 3.0))
    assert history.achieved_tip[1] == pytest.approx(fk_tip)
    assert list(history.time[:2]) == pytest.approx([0.0, 0.1])     # from the first sample
    assert history.pose_rad("present") == pytest.approx([math.radians(a) for a in pose])


@pytest.mark.parametrize("bad", [
    (1.0, (1, 2), None, None, None),                 # too few angles
    (math.nan, (1, 2, 3), None, None, None),         # no time
    (1.0, (1, 2, 3), None, (1, 2), None),            # a target of two coordinates
    ("soon", (1, 2, 3), None, None, None),
    (1.0, (1, 2, 3)),                                # not a sample at all
])
def test_history_rejects_bad_samples_and_counts_them(arm, bad):
    history = History(arm)
    assert history.append(bad) is False
    assert (history.count, history.rejected) == (0, 1)


def test_history_keeps_the_window_and_bounded_memory(arm):
    history = History(arm, window_s=2.0)
    stream = make_stream(arm, duration_s=30.0, rate_hz=200.0)     # 6,000 samples
    assert history.extend(sample_tuple(s) for s in stream) == len(stream)
    assert history.received == len(stream)
    assert history.capacity == INITIAL_CAPACITY       # trimmed, not grown without end
    rows = history.visible()
    t = history.time[rows]
    assert t[-1] - t[1] <= 2.0 + 1e-9 and t[-1] - t[0] >= 2.0     # one older row: the edge
    assert history.goal[rows.stop - 1] == pytest.approx(stream[-1].goal_deg)
