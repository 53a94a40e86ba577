"""Straight lines and paths of the tip: planned waypoint by waypoint, checked, then driven.

A segment from A to B is cut into waypoints about one controller period apart at the asked
tip speed; each is solved from the previous one's solution (so the joints follow one branch
and never flip), with the same pose goal (approach, pitch, roll) at every waypoint when one is
given (where the segment starts with another tool axis, the goal is blended in along the
segment, reached at its end: evenly, else as TURN_SCHEDULES say; a full orientation turns
from the start's about one fixed axis at an even pace, by slerp). The whole plan is made
before anything moves: a waypoint that cannot be reached (the segment leaves the workspace,
or the approach cannot be held there) or a joint that would jump between neighbouring
waypoints refuses the move, naming where.

Path files (:func:`read_path`, from :mod:`.pathfile`, re-exported here), in the arm's units
and base frame, one waypoint per line:

* CSV: ``x,y,z`` and optionally a pitch (``x,y,z,pitch``), an approach direction
  (``x,y,z,ax,ay,az``) or a full orientation as a quaternion (``x,y,z,qw,qx,qy,qz``); or a
  header line naming the columns (``x,y,z,pitch,roll``, ``x,y,z,ax,ay,az``,
  ``x,y,z,qw,qx,qy,qz`` or ``x,y,z,rpy_r,rpy_p,rpy_y``: the URDF's fixed-axis roll, pitch and
  yaw in degrees);
* JSON lines: ``{"x": .., "y": .., "z": .., "pitch": ..}`` (or ``"approach": [ax, ay, az]``,
  ``"roll": deg``, ``"quat": [w, x, y, z]``, ``"rpy": [r, p, y]``).

``#`` starts a comment; blank lines are skipped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

from ..arguments import numbers, optional_number, real_number, shown_value
from ..errors import InvalidTargetError, UnreachableError, UsageError
from .pathfile import MAX_PATH_WAYPOINTS, Waypoint, read_path  # noqa: F401 - re-exported

#: Largest change of any revolute joint between neighbouring waypoints (degrees): more is a
#: jump (a flip of branch, or a pass by a singularity) and refuses the line.
JUMP_LIMIT_DEG = 10.0
#: ... checked by halving the step up to this many times: a change that shrinks with the
#: step is fast motion (near a singular pose) and is followed; one that does not is a jump.
JUMP_SPLITS = 8
#: Damped least-squares steps that may carry a waypoint on from the previous one where the
#: closed form's answer would jump (see plan_segment).
CONTINUE_ITER = 30
#: ... to within this fraction of the arm's tolerance first (a search stops as soon as it is
#: within: at the whole tolerance the tip could trail the line by that much), then to it.
CONTINUE_TOLERANCE_FRACTION = 0.1
#: A waypoint whose closed-form pose moves a joint more than this from the previous one is
#: first sought next to the previous pose, within the tolerances (see plan_segment).
SMOOTH_STEP_DEG = 2.0
#: Waypoints are at most this fraction of the arm's reach apart, whatever the speed ...
MAX_SPACING_REACH_FRACTION = 0.01
#: ... and at least this fraction: a line (at most twice the reach long) is then at most
#: 20,000 waypoints, however slowly it is followed (a slow tip is sent them less often).
MIN_SPACING_REACH_FRACTION = 1e-4
#: The tip speeds a line or path may ask for, as fractions of the reach per second: the
#: slowest crosses the reach in about 17 minutes, its waypoints sent at 10 Hz or more; the
#: fastest in a tenth of a second (waypoints sent at up to 1 kHz), far beyond what the joint
#: speed limit lets the arm do anyway.
MIN_SPEED_REACH_FRACTION = 1e-3
MAX_SPEED_REACH_FRACTION = 10.0
#: A start whose pitch is this close to the goal's holds the goal's pitch all along.
HELD_DEG = 0.5
#: Default tip speed along lines and paths: this fraction of the reach per second.
DEFAULT_SPEED_REACH_FRACTION = 0.1
#: How a pose goal the start does not meet turns along a segment (the share of the turn done
#: at fraction f of the way), tried in turn until one plans: evenly, then over the second half
#: with the start's pose goal held first. The second serves where the end can take its goal
#: but the points just before it cannot take the goal due there when turning evenly: from the
#: SO-101's rest pose straight down to (0.29, 0, 0.05), -87° is due at 97 % of the way and
#: -86.5° is the most there. Of the lines tools/line_survey.py plans from the rest pose (pitch
#: -90, -89, -85, +90), the 7 that neither plans were tried at more schedules too (over the
#: first half, the last quarter, the last tenth, f⁴): none planned.
TURN_SCHEDULES = (
    ("evenly", lambda f: f),
    ("over the second half", lambda f: max(0.0, 2.0 * f - 1.0)),
)


@dataclass(frozen=True)
class Segment:
    """A planned straight segment: its ends, the waypoints and the arm pose (degrees, every
    joint in arm order) at each."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    points: tuple[tuple[float, float, float], ...]
    poses_deg: tuple[tuple[float, ...], ...]


def reach_of(arm, tip: str | None) -> float:
    return arm.chain(tip).reach


def spacing_for(arm, tip: str | None, speed_units_s: float, rate_hz: float) -> float:
    """Waypoint spacing (arm units): one controller period at that speed, within
    MIN_SPACING_REACH_FRACTION and MAX_SPACING_REACH_FRACTION of the reach."""
    reach = reach_of(arm, tip)
    return max(MIN_SPACING_REACH_FRACTION * reach,
               min(speed_units_s / rate_hz, MAX_SPACING_REACH_FRACTION * reach))


def plan_segment(arm, start_deg: Sequence[float], start: Sequence[float], waypoint: Waypoint,
                 *, tip: str | None, spacing: float, solver: str = "auto",
                 limits=None) -> Segment:
    """Waypoints from ``start`` (where the tip is, at arm pose ``start_deg``) to
    ``waypoint``, each solved from the previous solution.

    ``limits`` (per joint (lower, upper), radians) narrows the joint limits, as in
    :func:`~servokin.kinematics.solve` (a controller's calibrated range).

    Raises
    ------
    UnreachableError
        A waypoint cannot be reached (with its pose goal), or a joint would jump more than
        JUMP_LIMIT_DEG between neighbours; nothing has moved.
    """
    check_waypoint(arm, tip, waypoint)
    first_pose = [math.radians(v) if r else v for v, r in zip(start_deg, arm.revolute)]
    _refuse_far_end(arm, first_pose, start, waypoint.point, tip=tip, solver=solver,
                    limits=limits)
    turning = _goal_blend(arm, first_pose, tip, waypoint)
    turns = turning(0.0) != turning(1.0)         # the start does not meet the pose goal
    refusals: list[UnreachableError] = []      # one per schedule tried, all of them
    for _, schedule in TURN_SCHEDULES if turns else TURN_SCHEDULES[:1]:
        try:
            return _plan_segment(arm, first_pose, start, waypoint, tip=tip, spacing=spacing,
                                 solver=solver, limits=limits, turning=turning,
                                 schedule=schedule)
        except UnreachableError as error:
            refusals.append(error)
    refused = refusals[0]
    if not turns:
        raise refused
    # the first refusal (the even turn) says where; the others were tried too
    tried = " or ".join(name for name, _ in TURN_SCHEDULES[1:])
    raise UnreachableError(
        f"{refused.message.removesuffix('; nothing moved')}; turning the pose goal {tried} "
        "does not plan either; nothing moved", target=refused.target,
        nearest=refused.nearest, distance=refused.distance, hint=refused.hint) from None


def check_waypoint(arm, tip: str | None, waypoint: Waypoint) -> None:
    """The waypoint's point and pose goal as a move to it checks them: a point that is not
    three finite numbers, a pose goal for a tip without a tool axis, a zero approach or a
    pitch out of range is refused here, before any planning.

    Raises
    ------
    InvalidTargetError, KinematicsError
        As :func:`servokin.kinematics.solve` raises them for the same goal.
    """
    from ..kinematics.pose import make_goal
    from ..kinematics.checks import check_point

    point = check_point(waypoint.point)
    if waypoint.orientation is not None:
        from ..kinematics.goals.frame import make_frame_goal

        make_frame_goal(point, waypoint.orientation, tol=arm.tolerance,
                        orientation_tol_deg=waypoint.orientation_tol_deg)
        return
    goal = waypoint.goal()
    if goal:
        make_goal(arm.chain(tip), point, tol=arm.tolerance, **goal)


def _refuse_far_end(arm, first_pose, start, end, *, tip, solver, limits) -> None:
    """Both ends of a line lie within the reach of the chain's root, so ends farther apart
    than twice the reach mean an end out of reach: refused with the solver's own words
    (before a line of 1e308 is cut into more waypoints than there are numbers)."""
    from ..kinematics import solve

    a = tuple(float(v) for v in start)
    if math.dist(a, end) <= 2.0 * reach_of(arm, tip):
        return
    try:
        solve(arm, end, tip=tip, start_rad=first_pose, solver=solver, limits=limits)
    except UnreachableError as error:
        raise UnreachableError(
            f"the line from {_fmt(a)} to {_fmt(end)} ends out of reach: {error.message}; "
            "nothing moved", target=end, nearest=error.nearest, distance=error.distance,
            hint=error.hint) from None


def _plan_segment(arm, first_pose, start, waypoint: Waypoint, *, tip, spacing, solver,
                  limits, turning, schedule) -> Segment:
    """:func:`plan_segment` with the pose goal ``turning`` (:func:`_goal_blend`) by
    ``schedule`` (TURN_SCHEDULES)."""
    from ..kinematics import solve

    x, y, z = start
    a = (float(x), float(y), float(z))
    b = waypoint.point
    length = math.dist(a, b)
    count = max(1, math.ceil(length / spacing - 1e-9))
    names = list(arm.joint_names)

    def blend(f: float) -> dict:
        return turning(schedule(f))

    def along(f: float) -> tuple:
        """The point a fraction f of the way from a to b."""
        return tuple(u + (v - u) * f for u, v in zip(a, b))

    # First each waypoint nearest the previous one within the tolerances (the closed form's
    # exact pose where it is near, else a few steps from the previous pose); where that runs
    # into a jump (it kept to the edge of the tolerances where an exact pose turns away), the
    # closed form's exact poses all along (``smooth`` False; read by step(), which sets
    # ``smoothed`` when it took such a pose: else the second plan would be the same).
    smooth, smoothed = True, False

    def solved(f: float, start_pose):
        point = along(f)
        try:
            result = solve(arm, point, tip=tip, start_rad=start_pose, solver=solver,
                           limits=limits, **blend(f))
        except UnreachableError as error:
            # the solver's words without its hint, which the refusal gives once at its end
            raise UnreachableError(
                f"the line from {_fmt(a)} to {_fmt(b)} leaves what the arm can reach at "
                f"{_fmt(point)} ({100 * f:.0f} % of the way{_out_by(arm, error)}"
                f"{end_words(start_pose) if f < 1.0 else ''}; nothing moved",
                target=b, nearest=error.nearest, distance=error.distance,
                hint=error.hint) from None
        if not result.converged:
            raise UnreachableError(
                f"the line from {_fmt(a)} to {_fmt(b)} cannot be followed at {_fmt(point)} "
                f"({100 * f:.0f} % of the way): {result.message}"
                f"{end_words(start_pose) if f < 1.0 else ''}; nothing moved",
                target=b, nearest=result.tip_position, distance=result.error)
        return point, pose_of(result, start_pose)

    def pose_of(result, start_pose) -> list:
        new = list(start_pose)
        for name, value in zip(result.joint_names, result.angles_rad):
            new[names.index(name)] = value
        return new

    def continued(f: float, old):
        """The waypoint at fraction f met by a few damped least-squares steps from ``old``,
        or None. Where ``old`` meets its goal within the tolerances but lies on no branch of
        the closed form (at the edge of what the arm can take, a joint at its limit), the
        closed form's answer is on another branch and would jump; the goal a waypoint on
        may still be met next to ``old``."""
        if solver != "auto":
            return None
        point = along(f)
        best, least = None, JUMP_LIMIT_DEG
        for fraction in (CONTINUE_TOLERANCE_FRACTION, 1.0):
            try:
                result = solve(arm, point, tip=tip, start_rad=old, solver="dls",
                               max_iter=CONTINUE_ITER, limits=limits,
                               tol=fraction * arm.tolerance, **blend(f))
            except UnreachableError:
                continue
            if result.converged:
                new = pose_of(result, old)
                change = biggest_change(old, new)[0]
                if change <= least:
                    best, least = (point, new), change
        return best

    def end_words(old) -> str:
        """Why a line cannot be followed, where the end itself is the reason: the end
        cannot be reached with its pose goal (else nothing is added)."""
        try:
            result = solve(arm, b, tip=tip, start_rad=old, solver="auto", limits=limits,
                           **blend(1.0))
        except UnreachableError as error:
            return f", and its end cannot be reached: {_out_of_reach(arm, error)}"
        return "" if result.converged else f", and its end cannot be reached: {result.message}"

    def biggest_change(old, new):
        return max(((abs(math.degrees(v - u)), name) for name, u, v, r
                    in zip(names, old, new, arm.revolute) if r), default=(0.0, ""))

    def step(f0: float, f1: float, old, depth: int = 0) -> tuple[list, bool]:
        """([(point, pose)], carried) from fraction f0 (pose ``old``) to f1: a step whose
        joints move more than the limit is halved; a jump that halving does not shrink is a
        flip, unless the goal can be met next to ``old`` (``carried``: then the rest of the
        step tries that first)."""
        nonlocal smoothed
        point, new = solved(f1, old)
        change, name = biggest_change(old, new)
        if smooth and change > SMOOTH_STEP_DEG:
            near = continued(f1, old)
            if near is not None and biggest_change(old, near[1])[0] < change:
                point, new = near
                change, name = biggest_change(old, new)
                smoothed = True
        if change <= JUMP_LIMIT_DEG:
            return [(point, new)], False
        if depth >= JUMP_SPLITS:
            near = continued(f1, old)
            if near is not None:
                return [near], True
            raise UnreachableError(
                f"the line from {_fmt(a)} to {_fmt(b)} needs {name} to jump {change:.1f}° "
                f"near {_fmt(point)} ({100 * f1:.0f} % of the way; at most "
                f"{JUMP_LIMIT_DEG:g}° between waypoints {(f1 - f0) * length:.3g} "
                f"{arm.units} apart){end_words(old)}; nothing moved", target=b)
        middle = (f0 + f1) / 2.0
        first, carried = step(f0, middle, old, depth + 1)
        if carried:
            near = continued(f1, first[-1][1])
            if near is not None:
                return first + [near], True
        second, carried = step(middle, f1, first[-1][1], depth + 1)
        return first + second, carried

    def waypoints() -> tuple[list, list]:
        pose = first_pose
        points, poses = [], []
        carried = False
        for k in range(1, count + 1):
            f0, f1 = (k - 1) / count, k / count
            planned = None
            if carried:
                # off the closed form's branches: carry on next to the pose while the closed
                # form's answer is still a jump away
                point, new = solved(f1, pose)
                if biggest_change(pose, new)[0] <= JUMP_LIMIT_DEG:
                    planned, carried = [(point, new)], False
                else:
                    near = continued(f1, pose)
                    planned = [near] if near is not None else None
            if planned is None:
                planned, carried = step(f0, f1, pose)
            for point, new in planned:
                pose = new
                points.append(point)
                poses.append(tuple(math.degrees(v) if r else v
                                   for v, r in zip(pose, arm.revolute)))
        return points, poses

    try:
        points, poses = waypoints()
    except UnreachableError:
        if not smoothed:
            raise
        smooth = False
        points, poses = waypoints()
    return Segment(a, b, tuple(points), tuple(poses))


def _position_only(error: UnreachableError) -> bool:
    return error.nearest_approach is None and error.distance is not None and bool(error.nearest)


def _out_by(arm, error: UnreachableError) -> str:
    """The end of "... at P (n % of the way": how far out a waypoint the line's words name
    is, or the solver's own words where a pose goal is what cannot be met."""
    if _position_only(error):
        return f", {error.distance:.3g} {arm.units} out)"
    return f"): {error.message}"


def _out_of_reach(arm, error: UnreachableError) -> str:
    """A refusal of the solver's for a line's end: for a point out of reach, how far and the
    nearest point; else its own words (the hint, once for the line, is the caller's)."""
    if _position_only(error):
        return (f"{error.distance:.3g} {arm.units} out of reach, the nearest reachable point "
                f"{_fmt(error.nearest)}")
    return error.message


def _goal_blend(arm, start_rad, tip, waypoint: Waypoint) -> Callable[[float], dict]:
    """The pose goal at turn fraction f (the segment's fraction through a TURN_SCHEDULES
    entry): the waypoint's goal where the start already meets it (held all along), else
    turning evenly in f from the start's tool axis (pitch, roll) to the waypoint's, so that a
    segment may begin from any pose."""
    from ..kinematics.pose import roll_joint

    goal = waypoint.goal()
    if not goal:
        return lambda f: goal
    if waypoint.orientation is not None:
        return _orientation_blend(arm, start_rad, tip, waypoint)
    chain = arm.chain(tip)
    axis = arm.tool_axis(start_rad, tip)
    parts = []
    if waypoint.pitch_deg is not None:
        start_pitch = math.degrees(math.asin(max(-1.0, min(1.0, axis[2]))))
        end_pitch = waypoint.pitch_deg
        if abs(start_pitch - end_pitch) <= HELD_DEG:
            start_pitch = end_pitch
        parts.append(lambda f, out: out.__setitem__(
            "pitch_deg", start_pitch + (end_pitch - start_pitch) * f))
    if waypoint.approach is not None:
        end = waypoint.approach
        parts.append(lambda f, out: out.__setitem__("approach", _slerp(axis, end, f)))
    if waypoint.roll_deg is not None:
        index = roll_joint(chain)
        chain_pose = arm.chain_pose(start_rad, chain.tip_name)
        start_roll = math.degrees(chain_pose[index]) if index is not None else waypoint.roll_deg
        end_roll = waypoint.roll_deg
        parts.append(lambda f, out: out.__setitem__(
            "roll_deg", start_roll + (end_roll - start_roll) * f))

    def at(f: float) -> dict:
        out: dict = {}
        for part in parts:
            part(f, out)
        return out

    return at


def _orientation_blend(arm, start_rad, tip, waypoint: Waypoint) -> Callable[[float], dict]:
    """A full orientation along a segment: the start's orientation turned to the waypoint's
    about one fixed axis at an even pace in f (slerp), held all along where the start's is
    already within HELD_DEG of it."""
    from ..kinematics.rotations import angle_between_rotations, matrix_from_quaternion
    from ..kinematics.rotations import quaternion_from_matrix, slerp

    end = waypoint.orientation
    assert end is not None
    name = arm.chain(tip).tip_name
    _, rotation = arm.tip_frames(start_rad)[name]
    start = quaternion_from_matrix(rotation)
    extra = ({} if waypoint.orientation_tol_deg is None
             else {"orientation_tol_deg": waypoint.orientation_tol_deg})
    if math.degrees(angle_between_rotations(rotation, matrix_from_quaternion(end))) <= HELD_DEG:
        return lambda f: {"orientation": end, **extra}
    return lambda f: {"orientation": end if f >= 1.0 else slerp(start, end, f), **extra}


def _slerp(a, b, f: float):
    """The unit direction a fraction f of the way from a to b (b's direction at f = 1)."""
    norm = math.sqrt(sum(v * v for v in b))
    b = [v / norm for v in b]
    dot = max(-1.0, min(1.0, sum(x * y for x, y in zip(a, b))))
    angle = math.acos(dot)
    if angle < 1e-9 or f >= 1.0:
        return tuple(b)
    if math.pi - angle < 1e-6:
        raise InvalidTargetError("the approach turns half a circle along a segment: the "
                                 "way round is not defined; add a waypoint in between")
    s = math.sin(angle)
    wa, wb = math.sin((1.0 - f) * angle) / s, math.sin(f * angle) / s
    return tuple(wa * x + wb * y for x, y in zip(a, b))


def plan_path(arm, start_deg, start, waypoints: Sequence[Waypoint], *, tip: str | None,
              spacing: float, solver: str = "auto", limits=None) -> list[Segment]:
    """Every segment of a path from where the tip is through each waypoint in turn."""
    segments = []
    pose, point = tuple(start_deg), tuple(start)
    for waypoint in waypoints:
        segment = plan_segment(arm, pose, point, waypoint, tip=tip, spacing=spacing,
                               solver=solver, limits=limits)
        segments.append(segment)
        pose, point = segment.poses_deg[-1], segment.end
    return segments


def planned_points(segments: Sequence[Segment]) -> list[tuple[float, float, float]]:
    """The corners of a planned path: where the first segment starts, then each segment's
    end (the segments are straight, so these draw the whole path)."""
    if not segments:
        return []
    return [segments[0].start] + [segment.end for segment in segments]


def distance_to_segment(p, a, b) -> float:
    """Distance from point ``p`` to the segment from ``a`` to ``b``."""
    d = [bb - aa for aa, bb in zip(a, b)]
    length2 = sum(x * x for x in d)
    t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, sum(
        (pp - aa) * x for pp, aa, x in zip(p, a, d)) / length2))
    return math.dist(p, [aa + t * x for aa, x in zip(a, d)])


class DeviationMeter:
    """An observer of the controller: the farthest the tip (from the present positions the
    controller reads while moving) strays from the segment being followed."""

    def __init__(self, arm, tip: str | None) -> None:
        self.arm = arm
        self.tip = tip
        self.segment: Segment | None = None
        self.worst = 0.0
        self.readings = 0

    def __call__(self, sample) -> None:
        if sample.present_deg is not None:
            self.add(sample.present_deg)

    def add(self, present_deg) -> None:
        """One reading of the present joint angles (degrees, arm order)."""
        if self.segment is None:
            return
        q = [math.radians(v) if r else v for v, r in zip(present_deg, self.arm.revolute)]
        fk = self.arm.fk(q)
        tip = fk.tip if self.tip is None else fk.tips[self.tip]
        self.readings += 1
        self.worst = max(self.worst, distance_to_segment(tip, self.segment.start,
                                                         self.segment.end))


def follow(controller, segments: Sequence[Segment], *, speed_units_s: float, spacing: float,
           tip: str | None, meter: DeviationMeter,
           on_segment: Callable[[int, Segment], None] | None = None,
           timeout_s: float | None = None):
    """Drive the planned segments one after the other without stopping between them (the
    controller waits for arrival only at the end); returns the last MoveReport.
    ``timeout_s`` bounds the whole of it: a segment cut short by it is the last one driven
    (its report says not reached)."""
    rate_hz = speed_units_s / spacing
    deadline = None if timeout_s is None else controller.clock() + float(timeout_s)
    report = None
    for index, segment in enumerate(segments):
        meter.segment = segment
        last = index == len(segments) - 1
        left_s = None if deadline is None else max(1e-6, deadline - controller.clock())
        report = controller.follow(segment.poses_deg, rate_hz=rate_hz, target=segment.end,
                                   tip=tip, wait=last, timeout_s=left_s)
        if deadline is not None and not report.arrived:
            break                                   # cut short by the timeout
        if on_segment is not None:
            on_segment(index, segment)
    return report


def check_speed(speed_units_s, arm, tip) -> float:
    """The tip speed of a line or path (arm units per second; None: the default), or
    InvalidTargetError outside MIN_SPEED_REACH_FRACTION..MAX_SPEED_REACH_FRACTION of the
    reach per second."""
    reach = reach_of(arm, tip)
    if speed_units_s is None:
        return DEFAULT_SPEED_REACH_FRACTION * reach
    speed = real_number(speed_units_s, "speed_units_s", error=InvalidTargetError)
    low, high = MIN_SPEED_REACH_FRACTION * reach, MAX_SPEED_REACH_FRACTION * reach
    if not (math.isfinite(speed) and low * (1 - 1e-9) <= speed <= high * (1 + 1e-9)):
        raise InvalidTargetError(f"tip speed {speed:g} must be from {low:.3g} to "
                                 f"{high:.3g} {arm.units} per second (a thousandth of the "
                                 "arm's reach to ten times it per second)")
    return speed


def follow_path(controller, waypoints: Sequence[Waypoint], *,
                speed_units_s: float | None = None, tip: str | None = None,
                solver: str = "auto", timeout_s: float | None = None,
                meter: DeviationMeter | None = None,
                on_plan: Callable[[list[Segment]], None] | None = None,
                on_segment: Callable[[int, Segment], None] | None = None):
    """Move the tip from where it is through ``waypoints`` as straight segments, without
    stopping between them; the whole path is planned before anything moves.

    Parameters
    ----------
    controller : ArmController
        A connected arm (:func:`servokin.open_arm`).
    waypoints : sequence of Waypoint
        The points (arm units, base frame) and their pose goals, in order
        (:func:`read_path` reads them from a file).
    speed_units_s : float, optional
        The tip's speed in arm units per second (default: a tenth of the arm's reach).
    tip : str, optional
        The end effector (default: the arm file's tip).
    solver : str
        The IK method for the waypoints (see :data:`servokin.SOLVERS`).
    timeout_s : float, optional
        A bound on the whole drive, seconds; a segment cut short by it is the last one
        (the report says not arrived). None: no bound.
    meter : DeviationMeter, optional
        A meter that already observes the controller and keeps counting over several
        calls; None: one of this call's own.
    on_plan : callable, optional
        Called with the planned segments before anything moves (a plot draws them).
    on_segment : callable, optional
        ``on_segment(index, segment)`` after each segment driven to its end.

    Returns
    -------
    MoveReport
        The last segment's report, but ``duration_s`` is the whole call's (planning, every
        segment, settling); ``max_line_deviation`` is the farthest the tip strayed from the
        path (arm units, from the present positions read while moving).

    Raises
    ------
    UnreachableError
        A waypoint cannot be reached, or a joint would jump; nothing has moved.
    """
    from dataclasses import replace

    arm = controller.arm
    started = controller.clock()          # the timeout counts the planning too
    waypoints = [] if isinstance(waypoints, Waypoint) else _sequence(waypoints, "waypoints")
    if not waypoints or not all(isinstance(w, Waypoint) for w in waypoints):
        raise InvalidTargetError("waypoints must be a sequence of at least one Waypoint "
                                 "(read_path gives them from a file)")
    timeout_s = optional_number(timeout_s, "timeout_s", error=InvalidTargetError)
    if timeout_s is not None and not (math.isfinite(timeout_s) and timeout_s > 0):
        raise InvalidTargetError(f"timeout_s must be a positive number of seconds, not "
                                 f"{timeout_s:g}")
    speed = check_speed(speed_units_s, arm, tip)
    spacing = spacing_for(arm, tip, speed, controller.rate_hz)
    present = controller.present_deg()
    start = controller.tip_at(present, tip)
    segments = plan_path(arm, present, start, waypoints, tip=tip, spacing=spacing,
                         solver=solver, limits=controller.commandable_limits_rad)
    if timeout_s is not None:
        # what planning took is gone from the move's time (a plan that took all of it
        # sends nothing: the report says not arrived)
        timeout_s = max(1e-6, timeout_s - (controller.clock() - started))
    if on_plan is not None:
        on_plan(segments)
    own = meter is None
    if meter is None:
        meter = DeviationMeter(arm, tip)
        controller.observers.append(meter)
    try:
        report = follow(controller, segments, speed_units_s=speed, spacing=spacing, tip=tip,
                        meter=meter, on_segment=on_segment, timeout_s=timeout_s)
    finally:
        if own:
            controller.observers.remove(meter)
    # The settled end counts too (the last reading of the move).
    meter.add(report.achieved_deg)
    return replace(report, max_line_deviation=meter.worst,
                   duration_s=controller.clock() - started)


def _sequence(value, name: str) -> list:
    if isinstance(value, (str, bytes)):
        raise InvalidTargetError(f"{name} must be a sequence, not {shown_value(value)}")
    try:
        return list(value)
    except TypeError:
        raise InvalidTargetError(f"{name} must be a sequence, not {shown_value(value)}") from None


def move_line(controller, target: Sequence[float], *, tip: str | None = None,
              speed_units_s: float | None = None, solver: str = "auto",
              timeout_s: float | None = None,
              on_plan: Callable[[list[Segment]], None] | None = None, **goal):
    """Move the tip along the straight line from where it is to ``target``, holding a pose
    goal along the way when one is given; the line is planned before anything moves.

    Parameters
    ----------
    controller : ArmController
        A connected arm (:func:`servokin.open_arm`).
    target : sequence of 3 float
        Where the tip goes, arm units, base frame.
    tip : str, optional
        The end effector (default: the arm file's tip).
    speed_units_s : float, optional
        The tip's speed in arm units per second (default: a tenth of the arm's reach).
    solver : str
        The IK method for the waypoints (see :data:`servokin.SOLVERS`).
    timeout_s : float, optional
        A bound on the move, seconds (None: no bound).
    on_plan : callable, optional
        Called with the planned segment (a list of one) before anything moves.
    **goal
        The pose goal: ``approach`` (a direction, 3 floats), ``pitch_deg``, ``roll_deg``; or
        a full ``orientation`` (a quaternion w, x, y, z or a 3 x 3 matrix, turned to from the
        start's along the line by slerp) and ``orientation_tol_deg``; ``priority`` is taken
        and ``weights`` refused (a line holds the position).

    Returns
    -------
    MoveReport
        ``iterations`` is the number of waypoints, ``max_line_deviation`` the farthest the tip
        strayed from the line (arm units, from the present positions read while moving); with
        a pose goal, ``approach`` and ``approach_error_deg`` say how well it was held.

    Raises
    ------
    UnreachableError
        The line leaves the workspace, the pose goal cannot be held, or a joint would jump;
        nothing has moved.
    """
    from dataclasses import replace

    unknown = sorted(set(goal) - {"approach", "pitch_deg", "roll_deg", "orientation",
                                  "orientation_tol_deg", "weights", "priority"})
    if unknown:
        raise UsageError(f"move_line takes no argument {unknown[0]!r}",
                         hint="its pose goal is approach, pitch_deg and roll_deg, or "
                              "orientation and orientation_tol_deg")
    if goal.get("weights") is not None:
        raise InvalidTargetError("a line holds the position at every waypoint: weights, which "
                                 "trade it off against the orientation, do not go with it")
    x, y, z = numbers(target, "target", 3)
    approach = None
    if goal.get("approach") is not None:
        ax, ay, az = numbers(goal["approach"], "approach", 3)
        approach = (ax, ay, az)
    orientation = goal.get("orientation")
    if orientation is not None:
        from ..kinematics.rotations import check_orientation, quaternion_from_matrix

        orientation = quaternion_from_matrix(check_orientation(orientation))
    waypoint = Waypoint((x, y, z), approach,
                        optional_number(goal.get("pitch_deg"), "pitch_deg",
                                        error=InvalidTargetError),
                        optional_number(goal.get("roll_deg"), "roll_deg",
                                        error=InvalidTargetError),
                        orientation,
                        optional_number(goal.get("orientation_tol_deg"), "orientation_tol_deg",
                                        error=InvalidTargetError))
    planned: list[Segment] = []

    def plan(segments: list[Segment]) -> None:
        planned.extend(segments)
        if on_plan is not None:
            on_plan(segments)

    report = follow_path(controller, [waypoint], speed_units_s=speed_units_s, tip=tip,
                         solver=solver, timeout_s=timeout_s, on_plan=plan)
    if waypoint.orientation is not None:
        quaternion, error = controller.orientation_at(report.achieved_deg, tip,
                                                      waypoint.orientation)
        report = replace(report, orientation=quaternion, orientation_error_deg=error)
    elif waypoint.goal():
        axis, error = controller.approach_at(report.achieved_deg, tip, waypoint.point,
                                             waypoint.goal())
        report = replace(report, approach=axis, approach_error_deg=error)
    return replace(report, solver=solver, iterations=len(planned[0].points),
                   tip_name=controller.arm.chain(tip).tip_name)


def _fmt(point) -> str:
    return "(" + ", ".join(f"{v:.4g}" for v in point) + ")"
