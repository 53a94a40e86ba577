"""Full-orientation (6-D) goals on held-out URDF arms, every claim checked by pinocchio.

    .venv/bin/python tools/ik6d_campaign.py --erd PATH [--goals 1000] [--seed 1]
                                            [--solvers auto,dls,...] [--arms ur5,panda,...]

``--erd`` is a checkout of example-robot-data (github: Gepetto/example-robot-data), whose URDFs
are not in this repository. Per arm, goals are made by *pinocchio's* forward kinematics of
seeded random joint values inside the limits (so every goal is reachable), the tip's position
and full orientation; every solve starts from the arm's rest pose with tolerances 0.1 mm and
0.1°. A claim (``converged``) counts as right only when pinocchio's forward kinematics of the
returned angles puts the tip within 0.1 mm and 0.1° of the goal and every angle lies inside the
URDF's limits; anything else is a wrong claim. Refusals and unconverged answers are failures,
not wrong claims.

Held out: none of these arms was used to choose a default (the weights and budgets were set on
the UR10 and Unitree's Z1, listed as "tuning" and run only with ``--arms ur10,z1``).
"""

from __future__ import annotations

import argparse
import math
import os
import random
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from servokin.errors import UnreachableError  # noqa: E402
from servokin.kinematics import load_arm, solve  # noqa: E402

TOL_M = 1e-4
TOL_DEG = 0.1
SOLVERS = ("auto", "dls", "pinv", "jacobian", "ccd", "transpose")

#: name: (path under robots/, tip link, degrees of freedom, held out)
ARMS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "ee_link", True),
    "ur3": ("ur_description/urdf/ur3_robot.urdf", "ee_link", True),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", True),
    "bravo7": ("bravo7_description/urdf/bravo7_no_ee.urdf", "contact_point", True),
    "talos_arm": ("talos_data/robots/talos_left_arm.urdf", "wrist_left_ft_tool_link", True),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand", True),
    "baxter": ("baxter_description/urdf/baxter.urdf", "right_gripper", True),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "ee_link", False),
    "z1": ("z1_description/urdf/z1.urdf", "link06", False),
}
HELD_OUT = tuple(name for name, (_, _, held) in ARMS.items() if held)


class Pinocchio:
    """pinocchio's model of one URDF and the map from a servokin chain's joint values to its
    configuration (a continuous joint is (cos, sin) there)."""

    def __init__(self, path: Path, chain) -> None:
        import pinocchio as pin

        self.pin = pin
        self.model = pin.buildModelFromUrdf(str(path))
        self.data = self.model.createData()
        self.joints = []
        for name in chain.joint_names:
            joint = self.model.joints[self.model.getJointId(name)]
            self.joints.append((joint.idx_q, joint.nq))

    def frame(self, q, link: str):
        """(position (3,), rotation (3, 3)) of ``link`` at the chain's joint values ``q``."""
        config = self.pin.neutral(self.model)
        for (index, size), value in zip(self.joints, q):
            if size == 2:
                config[index], config[index + 1] = math.cos(value), math.sin(value)
            else:
                config[index] = value
        self.pin.framesForwardKinematics(self.model, self.data, config)
        placement = self.data.oMf[self.model.getFrameId(link)]
        return np.array(placement.translation), np.array(placement.rotation)


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    turn = a @ b.T
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(turn) - 1.0) / 2.0))))


def goals_for(chain, peer: Pinocchio, link: str, count: int, seed: int):
    rng = random.Random(seed)
    out = []
    for _ in range(count):
        q = [rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)]
        out.append(peer.frame(q, link))
    return out


def run_arm(erd: Path, name: str, solvers, count: int, seed: int) -> list[tuple]:
    relative, link, _ = ARMS[name]
    path = erd / "robots" / relative
    arm = load_arm(path)
    chain = arm.chain(link)
    peer = Pinocchio(path, chain)
    goals = goals_for(chain, peer, link, count, seed)
    rows = []
    for solver in solvers:
        times, met, wrong, refused = [], 0, 0, 0
        for position, rotation in goals:
            t0 = time.perf_counter()
            try:
                result = solve(arm, position, tip=link, orientation=rotation, tol=TOL_M,
                               orientation_tol_deg=TOL_DEG, solver=solver)
            except UnreachableError:
                result = None
                refused += 1
            times.append(time.perf_counter() - t0)
            if result is None or not result.converged:
                continue
            q = result.angles_rad
            at, turned = peer.frame(q, link)
            inside = all(lo <= v <= hi for v, lo, hi in zip(q, chain.lower, chain.upper))
            if (np.linalg.norm(at - position) <= TOL_M
                    and angle_deg(turned, rotation) <= TOL_DEG and inside):
                met += 1
            else:
                wrong += 1
        times.sort()
        rows.append((name, chain.size, solver, 100.0 * met / count, wrong, refused,
                     statistics.median(times) * 1e3, times[min(count - 1, int(0.99 * count))] * 1e3))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--erd", required=True, type=Path,
                        help="a checkout of example-robot-data (its robots/ folder inside)")
    parser.add_argument("--goals", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--solvers", default="auto")
    parser.add_argument("--arms", default=",".join(HELD_OUT))
    args = parser.parse_args(argv)
    solvers = [s for s in args.solvers.split(",") if s]
    arms = [a for a in args.arms.split(",") if a]
    unknown = [a for a in arms if a not in ARMS] + [s for s in solvers if s not in SOLVERS]
    if unknown:
        parser.error(f"unknown: {', '.join(unknown)}")
    import pinocchio

    print(f"6-D goals (position + full orientation) from the rest pose, {args.goals} per arm "
          f"(seed {args.seed}), tolerances {TOL_M * 1e3:g} mm and {TOL_DEG:g}°, every claim "
          f"checked by pinocchio {pinocchio.__version__}; load average "
          f"{os.getloadavg()[0]:.2f}")
    print(f"  {'arm':<10} {'dof':>3} {'solver':<10} {'met %':>7} {'wrong':>6} {'refused':>8} "
          f"{'median ms':>10} {'p99 ms':>9}  {'held out' if True else ''}")
    total_wrong = 0
    for name in arms:
        for row in run_arm(args.erd, name, solvers, args.goals, args.seed):
            arm, dof, solver, met, wrong, refused, median, p99 = row
            total_wrong += wrong
            held = "held out" if ARMS[arm][2] else "tuning"
            print(f"  {arm:<10} {dof:>3} {solver:<10} {met:7.1f} {wrong:>6} {refused:>8} "
                  f"{median:10.2f} {p99:9.2f}  {held}", flush=True)
    print(f"wrong claims in all: {total_wrong}")
    return 1 if total_wrong else 0


if __name__ == "__main__":
    raise SystemExit(main())
