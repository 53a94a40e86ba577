"""What a solve is asked to meet, one module per kind of goal: each says what its error rows
are and when they are met, and binds to a chain as the *problem* the search driver works on
(see :mod:`~servokin.kinematics.search`).

``position``: the tip at a point (three rows). ``pose``: a point and a tool axis (three more
rows, two of them independent), optionally with the roll joint held. ``frame``: a point and
the tip frame's full orientation (three rotation rows). ``stacked``: what the last two share
(their normal equations, held joints, steps and the driver's questions). A new kind of goal
is a module here whose problem gives the driver the same shape.
"""

from __future__ import annotations

from .frame import FrameGoal, FrameProblem, make_frame_goal
from .pose import PoseGoal, PoseProblem, approach_from_pitch, make_goal, roll_joint, tool_axis
from .position import PositionGoal, PositionProblem

__all__ = ["FrameGoal", "FrameProblem", "PoseGoal", "PoseProblem", "PositionGoal",
           "PositionProblem", "approach_from_pitch", "make_frame_goal", "make_goal",
           "roll_joint", "tool_axis"]
