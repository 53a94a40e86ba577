"""The shipped URDF arms against a third-party reader of the same files: ikpy (the ``bench``
extra; skipped when it is not installed)."""

from __future__ import annotations

import math
import random
import warnings

import pytest

from servokin.kinematics import load_arm
from servokin.resources import resolve

ikpy_chain = pytest.importorskip("ikpy.chain")


@pytest.mark.parametrize("arm_file, urdf, base, tip", [
    ("so101-arm.toml", "so101.urdf", "base_link", "gripper_frame_link"),
    ("koch-arm.toml", "koch.urdf", "base_link", "gripper_tcp"),
])
def test_the_tip_agrees_with_ikpy_loading_the_same_urdf(arm_file, urdf, base, tip):
    arm = load_arm(arm_file)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")      # ikpy warns about the fixed links it keeps
        chain = ikpy_chain.Chain.from_urdf_file(str(resolve(urdf)), base_elements=[base],
                                                last_link_vector=None)
    names = [link.name for link in chain.links]
    ours = arm.chain(tip)
    assert [n for n in names if n in arm.joint_names] == list(ours.joint_names)
    rng = random.Random(11)
    worst = 0.0
    for _ in range(200):
        q = [rng.uniform(lo, hi) for lo, hi in zip(ours.lower, ours.upper)]
        by_name = dict(zip(ours.joint_names, q))
        frame = chain.forward_kinematics([by_name.get(n, 0.0) for n in names])
        worst = max(worst, math.dist(frame[:3, 3], ours.tip_position(q)))
    assert worst < 1e-12
