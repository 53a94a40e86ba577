"""Benchmark servokin's IK solvers against ikpy (and roboticstoolbox-python if installed).

    .venv/bin/python tools/bench_ik.py [--targets 1000] [--seed 1] [--no-peers] [--passes 3]
                                       [--pose-targets 300] [--pose-only]
    .venv/bin/python tools/bench_ik.py --only compare [--against 7a20c00] [--passes 7]
    .venv/bin/python tools/bench_ik.py --only sixd [--sixd-targets 200] [--erd PATH]

The last table is pose goals on the SO-101 (position + pitch, every solver, with ikpy,
pinocchio and placo loading the same URDF where installed): see ``run_pose``; ``sixd`` is
position + full-orientation goals on 6-DOF arms beside pinocchio, placo and mink (see
``tools/bench_ik6d.py``). ``--only``
picks tables, ``--solvers`` the servokin solvers. ``compare`` times this tree's ``solve()``
against an earlier commit's, loaded side by side in the same process (see ``run_compare``).

Targets: seeded random joint angles within the limits, through forward kinematics, so every
target is reachable. Every solve starts from the rest pose (straight forward on the thesis
arm: singular for the Jacobian). Success is judged on the achieved tip (servokin's forward
kinematics of the returned angles, checked against the study's closed forms in the tests),
within 0.01 and within 1e-4 of the target on the thesis arm, and within its tolerance 0.5 mm
and 0.005 mm on the 5-DOF arm. Each servokin solver runs twice: with tol at the arm's
tolerance (what a user gets by default) and with the fine tolerance; "1st search" is the share
reached by its first search alone, i.e. what the method does without seeded restarts. The
peers run with their defaults from the same rest pose; their answers are clamped into the
limits before judging.

Medians drift up to 2x between runs on a shared 2-core machine, so the ratios against ikpy and
against ``analytic``, measured in the same run, are the figures to quote. Each solve is timed
``--passes`` times (default 3) and the shortest kept, for servokin and the peers alike: the
solves are deterministic, so this drops the time other jobs took, not work.
"""

from __future__ import annotations

import argparse
import ast
import gc
import importlib
import io
import math
import os
import random
import re
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from servokin.kinematics import analytic_batch, load_arm, solve  # noqa: E402

SOLVERS = ("analytic", "dls", "pinv", "jacobian", "ccd", "transpose", "auto")


@dataclass
class Stats:
    name: str
    tol: str
    ok_coarse: float
    ok_fine: float
    median_us: float
    p95_us: float
    p99_us: float
    median_iter: float | None
    first_search: float | None = None     # % reached by the first search alone (no restart)


def random_targets(arm, count: int, seed: int):
    rng = random.Random(seed)
    chain = arm.chain()
    return [chain.tip_position([rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)])
            for _ in range(count)]


def summarise(name, tol_label, times_ns, errors, iterations, coarse, fine,
              first=None) -> Stats:
    times = sorted(times_ns)
    n = len(times)
    return Stats(name, tol_label,
                 100.0 * sum(e <= coarse for e in errors) / n,
                 100.0 * sum(e <= fine for e in errors) / n,
                 times[n // 2] / 1000.0, times[min(n - 1, int(0.95 * n))] / 1000.0,
                 times[min(n - 1, int(0.99 * n))] / 1000.0,
                 statistics.median(iterations) if iterations else None,
                 None if first is None else 100.0 * sum(first) / n)


#: The clock the solves are timed by: wall time (perf_counter) by default; ``--clock cpu``
#: takes this thread's CPU time instead, which leaves out the time the scheduler gave other
#: processes in the middle of a solve (on a busy machine the tail of a millisecond solve is
#: mostly that).
CLOCK = {"wall": time.perf_counter_ns, "cpu": time.thread_time_ns}
clock_ns = CLOCK["wall"]


def timed(solve_one, targets, passes: int) -> tuple[list[float], list]:
    """Per target the shortest of ``passes`` timed solves (ns), and the first pass's results.

    The solves are deterministic, so every pass computes the same thing; the minimum drops
    the time other jobs on the machine took from us, as timeit's best-of-n does.
    """
    best: list[float] = [math.inf] * len(targets)
    results = []
    gc.disable()
    try:
        for k in range(passes):
            for i, target in enumerate(targets):
                t0 = clock_ns()
                result = solve_one(target)
                elapsed = clock_ns() - t0
                if elapsed < best[i]:
                    best[i] = elapsed
                if k == 0:
                    results.append(result)
    finally:
        gc.enable()
    return best, results


def bench_servokin(arm, targets, solver: str, tol: float, coarse: float, fine: float,
                   passes: int = 1) -> Stats:
    chain = arm.chain()
    for target in targets[:50]:                      # warm up
        solve(arm, target, solver=solver, tol=tol)
    times, results = timed(lambda target: solve(arm, target, solver=solver, tol=tol),
                           targets, passes)
    errors = [math.dist(chain.tip_position(r.angles_rad), t) for r, t in zip(results, targets)]
    iterations = [r.iterations for r in results]
    # The first search is exactly a single-start run of the method (same budget).
    first = [r.converged and r.restarts == 0 for r in results]
    return summarise(solver, f"{tol:g}", times, errors, iterations, coarse, fine, first)


def ikpy_chain(arm):
    from ikpy.chain import Chain
    from ikpy.link import OriginLink, URDFLink

    chain = arm.chain()
    links = [OriginLink()]
    for joint in chain.joints:
        if joint.rotation != (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0):
            raise SystemExit("this benchmark maps only arms without rpy_deg to ikpy")
        links.append(URDFLink(joint.name, origin_translation=np.array(joint.origin),
                              origin_orientation=np.zeros(3), rotation=np.array(joint.axis),
                              bounds=(joint.lower, joint.upper)))
    links.append(URDFLink(chain.tip_name, origin_translation=np.array(chain.tip_offset),
                          origin_orientation=np.zeros(3), joint_type="fixed"))
    mask = [False] + [True] * chain.size + [False]
    return Chain(links, active_links_mask=mask, name=arm.name)


def bench_ikpy(arm, targets, coarse, fine, passes: int = 1) -> Stats:
    ik_chain = ikpy_chain(arm)
    chain = arm.chain()
    # The two models agree (so ikpy solves the same problem).
    probe = [0.3, -0.2, 0.5, 0.1, 0.2][:chain.size]
    ikpy_tip = ik_chain.forward_kinematics([0.0, *probe, 0.0])[:3, 3]
    assert np.allclose(ikpy_tip, chain.tip_position(probe), atol=1e-9), "ikpy model differs"
    start = [0.0, *chain.rest, 0.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for target in targets[:5]:
            ik_chain.inverse_kinematics(target, initial_position=start)
        times, results = timed(
            lambda target: ik_chain.inverse_kinematics(np.array(target),
                                                       initial_position=start),
            targets, passes)
    errors = []
    for q, target in zip(results, targets):
        angles = [min(max(v, lo), hi) for v, lo, hi in zip(q[1:-1], chain.lower, chain.upper)]
        errors.append(math.dist(chain.tip_position(angles), target))
    import ikpy

    return summarise(f"ikpy {ikpy.__version__}", "-", times, errors, [], coarse, fine)


def rtb_robot(arm):
    import roboticstoolbox as rtb

    chain = arm.chain()
    ets = rtb.ETS()
    for joint in chain.joints:
        ox, oy, oz = joint.origin
        for value, make in ((ox, rtb.ET.tx), (oy, rtb.ET.ty), (oz, rtb.ET.tz)):
            if value:
                ets = ets * make(value)
        axis = tuple(round(v, 12) for v in joint.axis)
        moves = {(1, 0, 0): rtb.ET.Rx, (0, 1, 0): rtb.ET.Ry, (0, 0, 1): rtb.ET.Rz}
        flips = {(-1, 0, 0): rtb.ET.Rx, (0, -1, 0): rtb.ET.Ry, (0, 0, -1): rtb.ET.Rz}
        if axis in moves:
            ets = ets * moves[axis](qlim=[joint.lower, joint.upper])
        elif axis in flips:
            ets = ets * flips[axis](qlim=[joint.lower, joint.upper], flip=True)
        else:
            raise SystemExit("this benchmark maps only principal axes to roboticstoolbox")
    ox, oy, oz = chain.tip_offset
    for value, make in ((ox, rtb.ET.tx), (oy, rtb.ET.ty), (oz, rtb.ET.tz)):
        if value:
            ets = ets * make(value)
    return rtb.Robot(ets, name=arm.name)


def bench_rtb(arm, targets, coarse, fine, passes: int = 1) -> Stats:
    import roboticstoolbox as rtb
    from spatialmath import SE3

    robot = rtb_robot(arm)
    chain = arm.chain()
    probe = [0.3, -0.2, 0.5, 0.1, 0.2][:chain.size]
    assert np.allclose(robot.fkine(probe).t, chain.tip_position(probe), atol=1e-9)
    start = np.array(chain.rest)
    mask = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    poses = [SE3(*target).A for target in targets]      # built outside the timing
    ets = robot.ets()
    times, results = timed(
        lambda pose: ets.ik_LM(pose, q0=start, mask=mask, joint_limits=True, tol=1e-10)[0],
        poses, passes)
    errors = []
    for q, target in zip(results, targets):
        angles = [min(max(v, lo), hi) for v, lo, hi in zip(q, chain.lower, chain.upper)]
        errors.append(math.dist(chain.tip_position(angles), target))
    return summarise(f"rtb {rtb.__version__} ik_LM", "-", times, errors, [], coarse, fine)


def bench_batch(arm, targets, repeat: int = 1000) -> tuple[int, float, float]:
    block = np.tile(np.array(targets), (repeat, 1))
    analytic_batch(arm, block[:10000])
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        angles, found = analytic_batch(arm, block)
        best = min(best, time.perf_counter() - t0)
    chain = arm.chain()
    worst = max(math.dist(chain.tip_position(angles[i]), block[i]) for i in range(0, len(block),
                                                                                   997))
    return len(block), len(block) / best, worst


def print_table(title, rows: list[Stats], coarse, fine, ikpy_median, analytic_median):
    print(title)
    print(f"  {'solver':<22}{'tol':>7}  {'≤' + format(coarse, 'g'):>8} {'≤' + format(fine, 'g'):>8}"
          f"  {'median µs':>10} {'p95 µs':>10} {'p99 µs':>10} {'med it':>7}  {'ikpy/this':>9} "
          f"{'this/analytic':>13} {'1st search':>10}")
    for s in rows:
        it = "-" if s.median_iter is None else f"{s.median_iter:g}"
        vs_ikpy = f"{ikpy_median / s.median_us:9.1f}x" if ikpy_median else ""
        vs_analytic = f"{s.median_us / analytic_median:12.1f}x" if analytic_median else ""
        first = "" if s.first_search is None else f"{s.first_search:9.1f}%"
        print(f"  {s.name:<22}{s.tol:>7}  {s.ok_coarse:7.1f}% {s.ok_fine:7.1f}%  "
              f"{s.median_us:10.1f} {s.p95_us:10.1f} {s.p99_us:10.1f} {it:>7}  {vs_ikpy:>9} "
              f"{vs_analytic:>13} {first:>10}")


def run_arm(path: str, count: int, seed: int, peers: bool, solvers, coarse, fine, tols,
            passes: int = 1):
    arm = load_arm(path)
    targets = random_targets(arm, count, seed)
    rows = []
    peer_rows = []
    if peers:
        peer_rows.append(bench_ikpy(arm, targets, coarse, fine, passes))
        try:
            peer_rows.append(bench_rtb(arm, targets, coarse, fine, passes))
        except ImportError:
            print("  (roboticstoolbox-python is not installed: skipped)")
    for solver in solvers:
        for tol in tols:
            rows.append(bench_servokin(arm, targets, solver, tol, coarse, fine, passes))
    ikpy_median = peer_rows[0].median_us if peer_rows else None
    analytic = [r.median_us for r in rows if r.name == "analytic"]
    print_table(f"{arm.name}: {count} reachable targets (seed {seed}), every solve from rest",
                rows + peer_rows, coarse, fine, ikpy_median, analytic[0] if analytic else None)
    return arm, targets


# -- pose goals on the SO-101 ------------------------------------------------------------------
#
# Goals: seeded random poses within the limits with wrist_roll at 0 (so that the plane of the
# arm holds the base axis), kept where the tool axis lies in the vertical plane through the
# base axis and the tip, pointing away from it (within 0.05°): a position + pitch goal the arm
# reaches. Success: tip within 0.1 mm and tool axis within 0.5° of the goal, judged on
# servokin's forward kinematics of the returned angles (the peers' answers clamped into the
# limits first). Every solver and peer starts from the zero pose, with joint limits.

POSE_TOL_M = 1e-4
POSE_TOL_DEG = 0.5
SO101 = "calibration/so101-arm.toml"
SO101_URDF = "calibration/so101.urdf"
TIP_LINK = "gripper_frame_link"
#: the study's convergence coefficient, the position goals' default for ``jacobian``: the pose
#: table runs it as a row of its own (pose goals default to 0.5, see servokin.kinematics.pose)
STUDY_GAIN = 0.1


def pose_goals(arm, count: int, seed: int):
    from servokin.kinematics.pose import angle_between, approach_from_pitch, tool_axis

    rng = random.Random(seed)
    chain = arm.chain()
    goals: list[tuple] = []
    while len(goals) < count:
        q = [rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)]
        q[4] = 0.0
        tip, axis = chain.tip_position(q), tool_axis(chain, q)
        pitch = math.asin(max(-1.0, min(1.0, axis[2])))
        direction = approach_from_pitch(chain, tip, pitch)
        if angle_between(axis, direction) <= math.radians(0.05):
            goals.append((tip, math.degrees(pitch), direction))
    return goals


def judge_pose(arm, q, goal) -> bool:
    from servokin.kinematics.pose import angle_between, tool_axis

    chain = arm.chain()
    q = chain.clamp(q)
    tip, _, direction = goal
    return (math.dist(chain.tip_position(q), tip) <= POSE_TOL_M
            and math.degrees(angle_between(tool_axis(chain, q), direction)) <= POSE_TOL_DEG)


def pose_row(name, times_ns, ok, extra="") -> tuple:
    times = sorted(times_ns)
    pick = lambda f: times[min(len(times) - 1, int(f * len(times)))] / 1e3  # noqa: E731
    return (name, 100.0 * sum(ok) / len(ok), statistics.median(times) / 1e3, pick(0.95),
            pick(0.99), extra)


@dataclass
class Contestant:
    """One row of the pose table: ``one(goal)`` solves a goal from the zero pose and returns
    the chain's joint values (None: no answer), which the same judge checks for every row."""

    name: str
    one: object
    extra: str = ""


def pose_servokin(arm, solver: str, gain: float | None = None) -> Contestant:
    start = [0.0] * arm.chain().size

    def one(goal):
        tip, pitch, _ = goal
        try:
            result = solve(arm, tip, pitch_deg=pitch, solver=solver, tol=POSE_TOL_M,
                           start_rad=start, gain=gain)
        except Exception:                  # an unreachable verdict is a failure here
            return None
        return result.angles_rad

    if gain is None:
        extra = ""
    elif solver == "jacobian" and gain == STUDY_GAIN:
        extra = "the study's step (pose goals default to 0.5)"
    else:
        extra = "not the default gain"
    return Contestant(solver if gain is None else f"{solver} gain {gain:g}", one, extra)


def pose_ikpy(arm) -> Contestant:
    import ikpy
    from ikpy.chain import Chain

    chain = arm.chain()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ik = Chain.from_urdf_file(SO101_URDF, base_elements=["base_link"],
                                  last_link_vector=None)
    names = [link.name for link in ik.links]
    # the links ikpy made active, by joint name; anything else (fixed, the gripper) stays 0
    active = [n in chain.joint_names for n in names]
    ik.active_links_mask = np.array(active)
    index = [names.index(n) for n in chain.joint_names]

    def one(goal):
        tip, _, direction = goal
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = ik.inverse_kinematics(target_position=list(tip),
                                        target_orientation=list(direction),
                                        orientation_mode="Z",
                                        initial_position=[0.0] * len(names))
        return [out[i] for i in index]

    return Contestant(f"ikpy {ikpy.__version__}", one, "SLSQP, tool z axis")


def best_of(passes: int, solve_one, *args):
    """(shortest time in ns of ``passes`` calls, the last call's answer)."""
    best = None
    for _ in range(passes):
        t0 = clock_ns()
        answer = solve_one(*args)
        elapsed = clock_ns() - t0
        best = elapsed if best is None else min(best, elapsed)
    return best, answer


def pose_pinocchio(arm) -> Contestant:
    """pinocchio loading the same URDF, with the damped least-squares loop of its own
    inverse-kinematics example (position + the tool z axis, 5 rows), clamped to the limits."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(SO101_URDF)
    data = model.createData()
    frame = model.getFrameId(TIP_LINK)
    chain = arm.chain()
    names = [model.names[i] for i in range(1, model.njoints)]
    index = [names.index(n) for n in chain.joint_names]
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit

    def one(goal):
        tip, _, direction = goal
        q = pin.neutral(model)
        target = np.array(tip)
        axis_goal = np.array(direction)
        for _ in range(1000):
            pin.framesForwardKinematics(model, data, q)
            placement = data.oMf[frame]
            z = placement.rotation[:, 2]
            err = np.concatenate([target - placement.translation, np.cross(z, axis_goal)])
            if (np.linalg.norm(err[:3]) <= POSE_TOL_M
                    and math.degrees(math.acos(max(-1.0, min(1.0, float(z @ axis_goal)))))
                    <= POSE_TOL_DEG):
                break
            jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
            rows = np.vstack([jac[:3], jac[3:] - np.outer(z, z @ jac[3:])])
            dq = rows.T @ np.linalg.solve(rows @ rows.T + 1e-6 * np.eye(6), err)
            q = np.clip(q + dq, lower, upper)
        return [q[i] for i in index]

    return Contestant(f"pinocchio {pin.__version__}", one, "DLS loop, 1000 it")


def pose_placo(arm) -> Contestant:
    """placo (what LeRobot uses for end-effector control) loading the same URDF: a soft
    position task and a soft axis-align task on the tip's z axis, joint limits on, one
    ``solve(True)`` a step until both are within tolerance or 1000 steps."""
    import placo

    robot = placo.RobotWrapper(SO101_URDF)
    solver = placo.KinematicsSolver(robot)
    solver.mask_fbase(True)
    solver.enable_joint_limits(True)
    position = solver.add_position_task(TIP_LINK, np.zeros(3))
    position.configure("position", "soft", 1.0)
    axis = solver.add_axisalign_task(TIP_LINK, np.array([0.0, 0.0, 1.0]),
                                     np.array([0.0, 0.0, 1.0]))
    axis.configure("axis", "soft", 1.0)
    chain = arm.chain()
    names = list(robot.joint_names())

    def one(goal):
        tip, _, direction = goal
        for name in names:
            robot.set_joint(name, 0.0)
        robot.update_kinematics()
        position.target_world = np.array(tip)
        axis.targetAxis_world = np.array(direction)
        for _ in range(1000):
            solver.solve(True)
            robot.update_kinematics()
            frame = robot.get_T_world_frame(TIP_LINK)
            cos = float(frame[:3, 2] @ np.array(direction))
            if (np.linalg.norm(frame[:3, 3] - np.array(tip)) <= POSE_TOL_M
                    and math.degrees(math.acos(max(-1.0, min(1.0, cos)))) <= POSE_TOL_DEG):
                break
        return [robot.get_joint(name) for name in chain.joint_names]

    version = getattr(placo, "__version__", None)
    if version is None:
        from importlib.metadata import version as package_version

        version = package_version("placo")
    return Contestant(f"placo {version}", one, "position + axis tasks, 1000 steps")


#: The pose table takes the goals this many at a time, every contestant in turn on each batch.
POSE_BATCH = 20


def bench_pose(arm, goals, contestants, passes: int) -> list[tuple]:
    """Every contestant on every goal, POSE_BATCH goals at a time: each batch is solved by
    all of them in turn (the shortest of ``passes`` calls each), so that a machine whose
    speed changes during the run slows every row alike and the ratios between rows hold,
    while each contestant still runs warm over a batch (goal by goal, the peers' numpy loops
    between two servokin solves put tens of microseconds on a closed-form solve). The
    garbage collector is off while timing and run between contestants."""
    times: dict[str, list[float]] = {c.name: [] for c in contestants}
    answers: dict[str, list] = {c.name: [] for c in contestants}
    # the collector off while timing, as in timed() and timeit: a full collection walks every
    # object of the process (the peers' too) and lands on whichever solve was running
    gc.disable()
    try:
        for first in range(0, len(goals), POSE_BATCH):
            batch = goals[first:first + POSE_BATCH]
            for c in contestants:
                for goal in batch:
                    best, q = best_of(passes, c.one, goal)
                    times[c.name].append(best)
                    answers[c.name].append(q)
                gc.collect()
    finally:
        gc.enable()
    return [pose_row(c.name, times[c.name],
                     [q is not None and judge_pose(arm, q, g)
                      for q, g in zip(answers[c.name], goals)], c.extra)
            for c in contestants]


def reference_us(passes: int) -> float:
    """Median µs of the thesis arm's position closed form in this run: the machine's pace,
    to compare runs made under different loads by."""
    arm = load_arm("calibration/thesis-arm.toml")
    targets = random_targets(arm, 300, 1)
    times, _ = timed(lambda target: solve(arm, target), targets, passes)
    return statistics.median(times) / 1e3


def run_pose(count: int, seed: int, peers: bool, passes: int, solvers=SOLVERS,
             gains=()) -> None:
    arm = load_arm(SO101)
    goals = pose_goals(arm, count, seed)
    print(f"SO-101 ({SO101}): {count} reachable position + pitch goals, from the zero pose; "
          f"success = tip within {POSE_TOL_M * 1e3:g} mm and tool axis within {POSE_TOL_DEG:g}°")
    pace_before = reference_us(passes)
    contestants = [pose_servokin(arm, solver) for solver in solvers]
    contestants += [pose_servokin(arm, solver, gain) for solver, gain in gains]
    if peers:
        for make, name in ((pose_ikpy, "ikpy"), (pose_pinocchio, "pinocchio"),
                           (pose_placo, "placo")):
            try:
                contestants.append(make(arm))
            except ImportError:
                print(f"  ({name} not installed: skipped)")
    rows = bench_pose(arm, goals, contestants, passes)
    print(f"  machine pace: the thesis arm's position closed form takes "
          f"{pace_before:.1f} µs median before the table and {reference_us(passes):.1f} µs "
          "after it (the rows take the goals in batches in turn, so a change of pace between "
          "the two slows them alike)")
    print(f"  {'solver':<18} {'success %':>9} {'median µs':>10} {'p95 µs':>10} {'p99 µs':>10}")
    for name, success, median, p95, p99, extra in rows:
        print(f"  {name:<18} {success:9.1f} {median:10.1f} {p95:10.1f} {p99:10.1f}  {extra}")


# -- this tree against an earlier commit, in one run --------------------------------------------

#: The commit the redesign's speed is held to, and the ratios this tree must stay within there
#: (median time per solve, this tree over that commit, on the same targets).
AGAINST = "7a20c00"
COMPARE_CASES = (("thesis arm, closed form (auto)", "thesis-arm.toml", "auto", 0.9),
                 ("thesis arm, dls", "thesis-arm.toml", "dls", 1.0),
                 ("SO-100, dls", "so100-arm.toml", "dls", 1.0))
ROOT = Path(__file__).resolve().parents[1]


def load_earlier(commit: str, folder: Path):
    """That commit's ``servokin`` package, unpacked by ``git archive`` into ``folder`` under
    the top-level name ``servokin_<commit>`` and imported from there beside this tree's, and
    its ``calibration/`` folder (an earlier loader may refuse today's arm files). Its
    kinematics must import only relatively, or it would load this tree's modules."""
    name = "servokin_" + re.sub(r"\W", "_", commit)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "servokin",
                              "calibration"], capture_output=True, check=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder)
    os.rename(folder / "servokin", folder / name)
    for path in (folder / name / "kinematics").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            modules = ([node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level
                       else [a.name for a in node.names] if isinstance(node, ast.Import) else [])
            if any(m == "servokin" or m.startswith("servokin.") for m in modules):
                raise SystemExit(f"{commit}: {path.name} imports servokin by its absolute "
                                 "name; it cannot be loaded beside this tree")
    sys.path.insert(0, str(folder))
    return importlib.import_module(name + ".kinematics"), folder / "calibration"


def same_model(arm, earlier_arm) -> None:
    """Both trees' forward kinematics put the tip at the same point (so the targets are the
    same problem for both)."""
    chain, other = arm.chain(), earlier_arm.chain()
    rng = random.Random(0)
    for _ in range(20):
        q = [rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)]
        if math.dist(chain.tip_position(q), other.tip_position(q)) > 1e-9 * chain.reach:
            raise SystemExit(f"{arm.name}: the earlier tree's model differs from this one's")


def interleaved(one, other, targets, passes: int) -> tuple[list[float], list[float]]:
    """Per target the shortest of ``passes`` timed calls of ``one`` and of ``other`` (ns),
    the two taking turns target by target (which goes first alternates), with the garbage
    collector off: a machine whose pace changes slows both alike."""
    best_one: list[float] = [math.inf] * len(targets)
    best_other: list[float] = [math.inf] * len(targets)
    gc.disable()
    try:
        for k in range(passes):
            for i, target in enumerate(targets):
                for first in ((True, False) if (i + k) % 2 else (False, True)):
                    call = one if first else other
                    t0 = clock_ns()
                    call(target)
                    elapsed = clock_ns() - t0
                    best = best_one if first else best_other
                    if elapsed < best[i]:
                        best[i] = elapsed
    finally:
        gc.enable()
    return best_one, best_other


def run_compare(commit: str, count: int, seed: int, passes: int) -> bool:
    """This tree's ``solve()`` against ``commit``'s on the same reachable targets, in one
    interleaved run: per case the median µs of each and their ratio (and the ratio of the
    totals), against the case's limit. Returns whether every case is within its limit."""
    print(f"this tree against {commit}: {count} reachable targets (seed {seed}) per case, "
          f"every solve from rest, shortest of {passes} interleaved passes, collector off; "
          f"load average {os.getloadavg()[0]:.2f}")
    print()
    ok = True
    with tempfile.TemporaryDirectory(prefix="servokin-bench-") as folder:
        earlier, files = load_earlier(commit, Path(folder))
        print(f"  {'case':<32} {'this µs':>9} {commit + ' µs':>12} {'ratio':>7} {'limit':>6} "
              f"{'total ratio':>12}")
        for label, file, solver, limit in COMPARE_CASES:
            arm = load_arm(f"calibration/{file}")
            earlier_arm = earlier.load_arm(files / file)
            same_model(arm, earlier_arm)
            targets = random_targets(arm, count, seed)
            for target in targets[:20]:             # warm up both
                solve(arm, target, solver=solver)
                earlier.solve(earlier_arm, target, solver=solver)
            mine, theirs = interleaved(lambda t: solve(arm, t, solver=solver),
                                       lambda t: earlier.solve(earlier_arm, t, solver=solver),
                                       targets, passes)
            median_mine = statistics.median(mine) / 1e3
            median_theirs = statistics.median(theirs) / 1e3
            ratio = median_mine / median_theirs
            ok &= ratio <= limit
            print(f"  {label:<32} {median_mine:9.2f} {median_theirs:12.2f} {ratio:6.2f}x "
                  f"{limit:5.1f}x {sum(mine) / sum(theirs):11.2f}x"
                  + ("" if ratio <= limit else "  over the limit"))
    return ok


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--no-peers", action="store_true",
                        help="skip the peers (ikpy, roboticstoolbox, pinocchio, placo)")
    parser.add_argument("--passes", type=int, default=3,
                        help="time every solve this many times and keep the shortest "
                             "(default 3; 1 = a single pass)")
    parser.add_argument("--pose-targets", type=int, default=300,
                        help="SO-101 position + pitch goals (default 300)")
    parser.add_argument("--pose-only", action="store_true",
                        help="only the SO-101 pose-goal table (the same as --only pose)")
    parser.add_argument("--solvers", default=",".join(SOLVERS),
                        help="comma-separated servokin solvers to run (default all)")
    parser.add_argument("--sixd-targets", type=int, default=200,
                        help="6-D goals per arm in the sixd table (default 200)")
    parser.add_argument("--erd", type=Path, default=None, metavar="PATH",
                        help="a checkout of example-robot-data: the sixd table adds its UR5 "
                             "and Jaco 2")
    parser.add_argument("--only", action="append",
                        choices=("thesis", "so100", "pose", "sixd", "compare"),
                        help="run only this table (repeat for several; default all)")
    parser.add_argument("--against", default=AGAINST, metavar="COMMIT",
                        help=f"the earlier commit the compare table times this tree against "
                             f"(default {AGAINST})")
    parser.add_argument("--pose-gain", action="append", default=[], metavar="SOLVER=G",
                        help="also run SOLVER on the pose goals with gain G, a row of its own "
                             "(repeat for several; default jacobian=0.1, the study's step, "
                             "when jacobian runs)")
    parser.add_argument("--clock", choices=tuple(CLOCK), default="wall",
                        help="time solves by the wall clock (default) or by this thread's CPU "
                             "time, which leaves out what other processes took meanwhile")
    args = parser.parse_args(argv)
    global clock_ns
    clock_ns = CLOCK[args.clock]
    tables = set(args.only or ()) | ({"pose"} if args.pose_only else set())
    tables = tables or {"thesis", "so100", "pose", "sixd", "compare"}
    solvers = tuple(name for name in args.solvers.split(",") if name)
    unknown = set(solvers) - set(SOLVERS)
    if unknown:
        parser.error(f"unknown solver(s) {', '.join(sorted(unknown))}; "
                     f"choose from {', '.join(SOLVERS)}")
    gains = []
    for item in args.pose_gain:
        name, _, value = item.partition("=")
        try:
            gain = float(value)
        except ValueError:
            gain = math.nan
        if name not in SOLVERS or not gain > 0.0:
            parser.error(f"--pose-gain {item!r}: give SOLVER=G, a solver of "
                         f"{', '.join(SOLVERS)} and a gain above 0")
        gains.append((name, gain))
    if not args.pose_gain and "jacobian" in solvers:
        gains.append(("jacobian", STUDY_GAIN))
    within = True
    if "compare" in tables:
        within = run_compare(args.against, args.targets, args.seed, args.passes)
        tables.discard("compare")
        if not tables:
            return 0 if within else 1
        print()
    if "sixd" in tables:
        from bench_ik6d import run_sixd

        run_sixd(args.sixd_targets, args.seed, not args.no_peers, args.passes, args.erd,
                 clock_ns)
        tables.discard("sixd")
        if not tables:
            return 0 if within else 1
        print()
    if tables == {"pose"}:
        run_pose(args.pose_targets, args.seed, not args.no_peers, args.passes, solvers, gains)
        return 0 if within else 1
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}; times ({args.clock} "
          f"clock): per target the shortest of {args.passes} pass(es), for every solver and "
          "peer alike")
    print()
    if "thesis" in tables:
        arm, targets = run_arm("calibration/thesis-arm.toml", args.targets, args.seed,
                               not args.no_peers, solvers, 0.01, 1e-4, (0.01, 1e-4),
                               args.passes)
        count, rate, worst = bench_batch(arm, targets)
        print(f"  analytic_batch: {count} targets in one call: {rate / 1e6:.2f} million "
              f"targets/s (best of 3); worst FK error of a sample {worst:.1e}")
        print()
    if "so100" in tables:
        run_arm("calibration/so100-arm.toml", args.targets, args.seed, not args.no_peers,
                tuple(name for name in solvers if name != "analytic"), 0.5, 0.005,
                (0.5, 0.005), args.passes)
        print()
    if "pose" in tables:
        run_pose(args.pose_targets, args.seed, not args.no_peers, args.passes, solvers, gains)
    return 0 if within else 1


if __name__ == "__main__":
    raise SystemExit(main())
