"""Benchmark servokin's IK solvers against ikpy (and roboticstoolbox-python if installed).

    .venv/bin/python tools/bench_ik.py [--targets 1000] [--seed 1] [--no-peers] [--passes 3]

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
import gc
import math
import random
import statistics
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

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
                 statistics.median(iterations) if iterations else None,
                 None if first is None else 100.0 * sum(first) / n)


def timed(solve_one, targets, passes: int) -> tuple[list[int], list]:
    """Per target the shortest of ``passes`` timed solves (ns), and the first pass's results.

    The solves are deterministic, so every pass computes the same thing; the minimum drops
    the time other jobs on the machine took from us, as timeit's best-of-n does.
    """
    best = [math.inf] * len(targets)
    results = []
    gc.disable()
    try:
        for k in range(passes):
            for i, target in enumerate(targets):
                t0 = time.perf_counter_ns()
                result = solve_one(target)
                elapsed = time.perf_counter_ns() - t0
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
          f"  {'median µs':>10} {'p95 µs':>10} {'med it':>7}  {'ikpy/this':>9} "
          f"{'this/analytic':>13} {'1st search':>10}")
    for s in rows:
        it = "-" if s.median_iter is None else f"{s.median_iter:g}"
        vs_ikpy = f"{ikpy_median / s.median_us:9.1f}x" if ikpy_median else ""
        vs_analytic = f"{s.median_us / analytic_median:12.1f}x" if analytic_median else ""
        first = "" if s.first_search is None else f"{s.first_search:9.1f}%"
        print(f"  {s.name:<22}{s.tol:>7}  {s.ok_coarse:7.1f}% {s.ok_fine:7.1f}%  "
              f"{s.median_us:10.1f} {s.p95_us:10.1f} {it:>7}  {vs_ikpy:>9} {vs_analytic:>13} "
              f"{first:>10}")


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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--no-peers", action="store_true", help="skip ikpy and roboticstoolbox")
    parser.add_argument("--passes", type=int, default=3,
                        help="time every solve this many times and keep the shortest "
                             "(default 3; 1 = a single pass)")
    args = parser.parse_args(argv)
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}; times: per target the "
          f"shortest of {args.passes} pass(es), for every solver and peer alike")
    print()
    arm, targets = run_arm("calibration/thesis-arm.toml", args.targets, args.seed,
                           not args.no_peers, SOLVERS, 0.01, 1e-4, (0.01, 1e-4), args.passes)
    count, rate, worst = bench_batch(arm, targets)
    print(f"  analytic_batch: {count} targets in one call: {rate / 1e6:.2f} million targets/s "
          f"(best of 3); worst FK error of a sample {worst:.1e}")
    print()
    run_arm("calibration/so100-arm.toml", args.targets, args.seed, not args.no_peers,
            ("auto", "dls", "pinv", "jacobian", "ccd", "transpose"), 0.5, 0.005, (0.5, 0.005),
            args.passes)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
