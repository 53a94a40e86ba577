"""Straight lines with a vertical or near-vertical pitch in front of the SO-101: which ones the
line planner lets through, and how far a joint turns between neighbouring waypoints.

    .venv/bin/python tools/line_survey.py [--pitches=-90,-89,-85,90]

Each pitch gets a grid of ends in front of the arm (near the base plate for pitches below the
horizontal, up high for +90), kept where ``solve`` reaches the end with that pitch from the
rest pose. Two kinds of line are planned with :func:`servokin.workflows.path.plan_segment` at
the spacing of ``move --line`` (a tenth of the reach per second at 50 Hz):

* from the rest pose to every end (the pitch turns evenly from the rest pose's along the way);
* held: from the pose that reaches every third end, to every fourth end (the pitch held).

A line either moves, or is refused for a jump (a joint that would turn more than the planner's
limit between waypoints) or because a waypoint is out of reach. For the lines that move, the
largest joint step between neighbouring waypoints is summarised (median and maximum over the
lines, degrees).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from servokin.errors import UnreachableError  # noqa: E402
from servokin.kinematics import load_arm, solve  # noqa: E402
from servokin.resources import resolve  # noqa: E402
from servokin.workflows.path import Waypoint, plan_segment, spacing_for  # noqa: E402

LOW = [(x, y, z) for x in (0.15, 0.2, 0.25, 0.3) for y in (-0.1, -0.05, 0.0, 0.05, 0.1)
       for z in (0.02, 0.05, 0.1, 0.15, 0.2)]
HIGH = [(x, y, z) for x in (0.05, 0.1, 0.15, 0.2, 0.25) for y in (-0.05, 0.0, 0.05)
        for z in (0.3, 0.35, 0.4, 0.45)]


def _pose_deg(arm, point, pitch):
    return [math.degrees(v) for v in solve(arm, point, pitch_deg=pitch).angles_rad] + [0.0]


def _reached(arm, point, pitch) -> bool:
    try:
        return solve(arm, point, pitch_deg=pitch).converged
    except UnreachableError:
        return False


def _plan(arm, start_deg, end, pitch, spacing):
    """("move", largest step in degrees) or ("jump" | "out of reach", None)."""
    tip = arm.fk([math.radians(v) for v in start_deg]).tip
    try:
        segment = plan_segment(arm, start_deg, tip, Waypoint(end, pitch_deg=pitch), tip=None,
                               spacing=spacing)
    except UnreachableError as error:
        return ("jump" if "to jump" in str(error) else "out of reach"), None
    previous, largest = start_deg, 0.0
    for pose in segment.poses_deg:
        largest = max(largest, max(abs(a - b) for a, b in zip(pose, previous)))
        previous = pose
    return "move", largest


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pitches", default="-90,-89,-85,90",
                        help="pitches in degrees, comma-separated, after an equals sign "
                             "(default -90,-89,-85,90)")
    args = parser.parse_args(argv)
    pitches = [float(p) for p in args.pitches.split(",")]
    arm = load_arm(resolve("so101-arm.toml"))
    spacing = spacing_for(arm, None, 0.1 * arm.chain().reach, 50.0)
    rest = [0.0] * len(arm.joint_names)
    began = time.perf_counter()
    print(f"SO-101 lines at {spacing * 1000:.3f} mm between waypoints")
    for pitch in pitches:
        grid = HIGH if pitch > 0 else LOW
        ends = [end for end in grid if _reached(arm, end, pitch)]
        for kind in ("from rest", "held"):
            if kind == "from rest":
                lines = [(rest, end) for end in ends]
            else:
                lines = [(_pose_deg(arm, start, pitch), end) for start in ends[::3]
                         for end in ends[1::4] if start != end]
            counts = {"move": 0, "jump": 0, "out of reach": 0}
            steps = []
            for start_deg, end in lines:
                outcome, largest = _plan(arm, start_deg, end, pitch, spacing)
                counts[outcome] += 1
                if largest is not None:
                    steps.append(largest)
            steps.sort()
            median = steps[len(steps) // 2] if steps else math.nan
            print(f"pitch {pitch:+.0f} {kind:9s}: {len(lines):3d} lines "
                  f"({len(ends)}/{len(grid)} ends reached): {counts['move']} move, "
                  f"{counts['jump']} refused for a jump, {counts['out of reach']} refused out "
                  f"of reach; largest step median {median:.2f}°, max "
                  f"{max(steps, default=math.nan):.2f}°")
    print(f"({time.perf_counter() - began:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
