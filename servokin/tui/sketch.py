"""The forward-kinematics pose drawn in characters: a side view and a top view.

Side view: forward to the right, up upwards (the arm seen from its right-hand side). Top
view: forward to the right, the arm's left upwards (seen from above). Both are centred on the
workspace centre (the shoulder) and span the arm's reach, so the scale stays fixed while the
arm moves. Marks: ``o`` a joint, ``@`` a tip, ``x`` the target (hidden under ``@`` once the
tip is on it), ``.`` a link.
"""

from __future__ import annotations

from typing import Iterable, Sequence

Point = Sequence[float]

JOINT, TIP, TARGET, LINK = "o", "@", "x", "."


def arm_segments(arm, joints: dict, tips: dict) -> list[tuple[Point, Point]]:
    """Link segments parent -> child from forward-kinematics positions (by name)."""
    segments = []
    for joint in arm.joints:
        if joint.parent in joints:
            segments.append((joints[joint.parent], joints[joint.name]))
    for tip in arm.spec.tips:
        segments.append((joints[tip.parent], tips[tip.name]))
    return segments


def draw_view(segments: Iterable[tuple[Point, Point]], joints: Iterable[Point],
              tips: Iterable[Point], target: Point | None, *, horizontal, vertical,
              center: Point, reach: float, width: int = 33, height: int = 13) -> list[str]:
    """One view as ``height`` strings of ``width`` characters.

    ``horizontal`` and ``vertical`` map a point to its coordinate along the screen axes
    (e.g. ``lambda p: axes.coordinate(p, "forward")``).
    """
    span = 1.1 * max(reach, 1e-9)
    h0, v0 = horizontal(center), vertical(center)
    grid = [[" "] * width for _ in range(height)]

    def cell(point):
        col = round((horizontal(point) - h0 + span) / (2 * span) * (width - 1))
        row = round((v0 + span - vertical(point)) / (2 * span) * (height - 1))
        return col, row

    def put(point, mark):
        col, row = cell(point)
        if 0 <= col < width and 0 <= row < height:
            grid[row][col] = mark

    for a, b in segments:
        (c0, r0), (c1, r1) = cell(a), cell(b)
        n = max(abs(c1 - c0), abs(r1 - r0), 1)
        for k in range(n + 1):
            col, row = round(c0 + (c1 - c0) * k / n), round(r0 + (r1 - r0) * k / n)
            if 0 <= col < width and 0 <= row < height:
                grid[row][col] = LINK
    for point in joints:
        put(point, JOINT)
    if target is not None:
        put(target, TARGET)
    for point in tips:
        put(point, TIP)
    return ["".join(row) for row in grid]


def side_and_top(arm, fk_joints: dict, fk_tips: dict, target, axes, *, width: int = 33,
                 height: int = 13) -> tuple[list[str], list[str]]:
    """(side view lines, top view lines) of a pose's forward kinematics."""
    space = arm.workspace()
    segments = arm_segments(arm, fk_joints, fk_tips)
    common = dict(center=space.center, reach=space.r_max, width=width, height=height)

    def forward(p):
        return axes.coordinate(p, "forward")

    def up(p):
        return axes.coordinate(p, "up")

    def left(p):
        return axes.coordinate(p, "left")

    side = draw_view(segments, fk_joints.values(), fk_tips.values(), target,
                     horizontal=forward, vertical=up, **common)
    top = draw_view(segments, fk_joints.values(), fk_tips.values(), target,
                    horizontal=forward, vertical=left, **common)
    return side, top
