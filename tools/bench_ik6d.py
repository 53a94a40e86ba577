"""The 6-D table of ``tools/bench_ik.py`` (``--only sixd``): position + full-orientation goals
on 6-DOF arms, every servokin solver beside pinocchio's damped least-squares loop, placo and
mink where installed, on the same goals in one run.

Arms: the 6-DOF test arms of tests/kinematics/data (six_offset: UR-like offsets;
six_spherical: a spherical wrist, which ``auto`` solves in closed form) and, with ``--erd`` (a
checkout of example-robot-data), the UR5 and Kinova's Jaco 2 (j2s6s200, a spherical wrist).
Goals: servokin's forward kinematics of seeded random joint values inside the limits (the
peers' models are checked to agree with it first). Every solve starts from the arm's rest
pose with the joint limits on; success is the tip within 0.1 mm and the frame within 0.1° of
the goal by servokin's forward kinematics of the returned joint values clamped into the
limits, the same judge for every row. The peers get 1000 steps:

* pinocchio: the loop of its inverse-kinematics example (the error log6 of the frame's
  placement against the goal, the frame Jacobian through Jlog6, a damped least-squares step,
  ``integrate`` of a tenth of it, as the example's DT), clipped to the limits after each;
* placo: a frame task (position and orientation, soft, weight 1) with joint limits, one
  ``solve(True)`` a step;
* mink: a FrameTask (position and orientation cost 1) with ConfigurationLimit, solve_ik
  (daqp) and integrate_inplace at dt 1 a step.

The peers load the URDF with its meshes left out (they need none for kinematics; placo and
MuJoCo would look for the mesh files), MuJoCo with the fixed links kept as bodies and a least
mass and inertia (it refuses massless moving bodies; kinematics does not depend on them).
Each peer's forward kinematics of the tip is checked against servokin's first (5 poses,
1e-9), so every row solves the same problem. The peers make one search from the rest pose;
servokin's solvers restart where a search stalls (what each does as shipped).
"""

from __future__ import annotations

import math
import random
import re
import statistics
import tempfile
from pathlib import Path

import numpy as np

from servokin.errors import UnreachableError
from servokin.kinematics import load_arm, solve

ROOT = Path(__file__).resolve().parents[1]
TOL_M = 1e-4
TOL_DEG = 0.1
PEER_STEPS = 1000
#: pinocchio's example integrates a tenth of each step (DT = 1e-1): a full step overshoots
#: far from the goal and the clip to the limits then strands it (tried: 10 % of 10 goals met
#: at 1, 50 % at 0.1)
PINOCCHIO_DT = 0.1
SERVOKIN = ("auto", "dls", "pinv", "jacobian", "ccd", "transpose")
LOCAL_ARMS = (("six_offset", ROOT / "tests/kinematics/data/six_offset.urdf", "tool"),
              ("six_spherical", ROOT / "tests/kinematics/data/six_spherical.urdf", "tcp"))
ERD_ARMS = (("UR5", "ur_description/urdf/ur5_robot.urdf", "ee_link"),
            ("Jaco 2 (j2s6s200)", "kinova_description/robots/kinova.urdf",
             "j2s6s200_end_effector"))


def _angle_deg(a, b) -> float:
    turn = np.reshape(a, (3, 3)) @ np.reshape(b, (3, 3)).T
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(turn) - 1.0) / 2.0))))


def _stripped(path: Path, folder: Path) -> Path:
    """The URDF without visual and collision elements (no mesh files needed)."""
    text = re.sub(r"<(visual|collision)\b.*?</\1>", "", path.read_text(encoding="utf-8"),
                  flags=re.S)
    out = folder / path.name
    out.write_text(text, encoding="utf-8")
    return out


class Judge:
    """The same success test for every row: servokin's forward kinematics of the answer."""

    def __init__(self, chain) -> None:
        self.chain = chain

    def __call__(self, q, goal) -> bool:
        if q is None:
            return False
        frame = self.chain.frame_code.tip_frame(self.chain.clamp(list(q)))
        position, rotation = goal
        return (math.dist(frame[:3], position) <= TOL_M
                and _angle_deg(frame[3:], rotation) <= TOL_DEG)


def servokin_row(arm, tip, solver):
    def one(goal):
        position, rotation = goal
        try:
            return solve(arm, position, tip=tip, orientation=rotation, tol=TOL_M,
                         orientation_tol_deg=TOL_DEG, solver=solver).angles_rad
        except UnreachableError:
            return None
    return solver, one


def pinocchio_row(path: Path, chain):
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    frame = model.getFrameId(chain.tip_name)
    slots = [model.joints[model.getJointId(n)] for n in chain.joint_names]
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit

    def config(q):
        out = pin.neutral(model)
        for joint, value in zip(slots, q):
            if joint.nq == 2:
                out[joint.idx_q], out[joint.idx_q + 1] = math.cos(value), math.sin(value)
            else:
                out[joint.idx_q] = value
        return out

    def angles(c):
        return [math.atan2(c[j.idx_q + 1], c[j.idx_q]) if j.nq == 2 else c[j.idx_q]
                for j in slots]

    def one(goal):
        position, rotation = goal
        wanted = pin.SE3(np.asarray(rotation).reshape(3, 3), np.asarray(position))
        q = config(chain.rest)
        for _ in range(PEER_STEPS):
            pin.framesForwardKinematics(model, data, q)
            now = data.oMf[frame]
            error = pin.log6(now.actInv(wanted)).vector
            if (np.linalg.norm(now.translation - wanted.translation) <= TOL_M
                    and _angle_deg(now.rotation, wanted.rotation) <= TOL_DEG):
                break
            jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL)
            # d log6(now⁻¹·wanted)/dq = −Jlog6(wanted⁻¹·now)·J: the step is its inverse on the
            # error, as in the example
            jac = pin.Jlog6(wanted.actInv(now)) @ jac
            v = jac.T @ np.linalg.solve(jac @ jac.T + 1e-12 * np.eye(6), error)
            q = pin.integrate(model, q, PINOCCHIO_DT * v)
            bounded = np.isfinite(lower) & np.isfinite(upper) & (lower < upper)
            q[bounded] = np.clip(q[bounded], lower[bounded], upper[bounded])
        return angles(q)

    def fk(q):
        pin.framesForwardKinematics(model, data, config(q))
        return data.oMf[frame].translation, data.oMf[frame].rotation

    return f"pinocchio {pin.__version__}", one, fk


def placo_row(path: Path, chain):
    import placo

    robot = placo.RobotWrapper(str(path))
    solver = placo.KinematicsSolver(robot)
    solver.mask_fbase(True)
    solver.enable_joint_limits(True)
    task = solver.add_frame_task(chain.tip_name, np.eye(4))
    task.configure("frame", "soft", 1.0, 1.0)

    def one(goal):
        position, rotation = goal
        for name, value in zip(chain.joint_names, chain.rest):
            robot.set_joint(name, value)
        robot.update_kinematics()
        wanted = np.eye(4)
        wanted[:3, :3], wanted[:3, 3] = np.asarray(rotation).reshape(3, 3), position
        task.T_world_frame = wanted
        for _ in range(PEER_STEPS):
            solver.solve(True)
            robot.update_kinematics()
            now = robot.get_T_world_frame(chain.tip_name)
            if (np.linalg.norm(now[:3, 3] - wanted[:3, 3]) <= TOL_M
                    and _angle_deg(now[:3, :3], wanted[:3, :3]) <= TOL_DEG):
                break
        return [robot.get_joint(name) for name in chain.joint_names]

    def fk(q):
        for name, value in zip(chain.joint_names, q):
            robot.set_joint(name, value)
        robot.update_kinematics()
        placement = robot.get_T_world_frame(chain.tip_name)
        return placement[:3, 3], placement[:3, :3]

    from importlib.metadata import version

    return f"placo {version('placo')}", one, fk


def mink_row(path: Path, chain):
    import mink
    import mujoco

    text = path.read_text(encoding="utf-8")
    text = re.sub(r"(<robot\b[^>]*>)", r'\1<mujoco><compiler fusestatic="false" '
                  r'discardvisual="true" boundmass="0.001" boundinertia="0.001"/></mujoco>',
                  text, count=1)
    model = mujoco.MjModel.from_xml_string(text)
    index = [model.jnt_qposadr[model.joint(n).id] for n in chain.joint_names]
    configuration = mink.Configuration(model)
    task = mink.FrameTask(chain.tip_name, "body", position_cost=1.0, orientation_cost=1.0)
    limits = [mink.ConfigurationLimit(model)]

    def one(goal):
        position, rotation = goal
        q = configuration.q.copy()
        q[index] = chain.rest
        configuration.update(q)
        task.set_target(mink.SE3.from_rotation_and_translation(
            mink.SO3.from_matrix(np.asarray(rotation).reshape(3, 3)), np.asarray(position)))
        for _ in range(PEER_STEPS):
            now = configuration.get_transform_frame_to_world(chain.tip_name, "body")
            if (np.linalg.norm(now.translation() - position) <= TOL_M
                    and _angle_deg(now.rotation().as_matrix(), rotation) <= TOL_DEG):
                break
            velocity = mink.solve_ik(configuration, [task], 1.0, "daqp", limits=limits)
            configuration.integrate_inplace(velocity, 1.0)
        return [configuration.q[i] for i in index]

    def fk(q):
        config = configuration.q.copy()
        config[index] = q
        configuration.update(config)
        placement = configuration.get_transform_frame_to_world(chain.tip_name, "body")
        return placement.translation(), placement.rotation().as_matrix()

    from importlib.metadata import version

    return f"mink {version('mink')}", one, fk


def _check_peer(name, fk, chain, rng) -> None:
    """A peer's model agrees with servokin's: its forward kinematics of the tip at seeded poses
    inside the limits, position and rotation, within 1e-9."""
    for _ in range(5):
        q = [rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)]
        frame = chain.frame_code.tip_frame(q)
        position, rotation = fk(q)
        if (np.abs(np.asarray(position) - frame[:3]).max() > 1e-9
                or np.abs(np.asarray(rotation).ravel() - frame[3:]).max() > 1e-9):
            raise SystemExit(f"{name}'s model of {chain.tip_name} differs from servokin's")


def bench_arm(label: str, path: Path, tip: str, count: int, seed: int, peers: bool,
              passes: int, clock) -> list[tuple]:
    arm = load_arm(path)
    chain = arm.chain(tip)
    rng = random.Random(seed)
    goals = []
    for _ in range(count):
        frame = chain.frame_code.tip_frame([rng.uniform(lo, hi)
                                            for lo, hi in zip(chain.lower, chain.upper)])
        goals.append((frame[:3], frame[3:]))
    rows = [servokin_row(arm, tip, solver) for solver in SERVOKIN]
    if peers:
        with tempfile.TemporaryDirectory(prefix="servokin-6d-") as folder:
            plain = _stripped(path, Path(folder))
            for make, name in ((pinocchio_row, "pinocchio"), (placo_row, "placo"),
                               (mink_row, "mink")):
                try:
                    label_, one, fk = make(plain, chain)
                except ImportError:
                    print(f"    ({name} not installed: skipped)")
                    continue
                _check_peer(label_, fk, chain, random.Random(seed + 1))
                rows.append((label_, one))
            return _run(label, chain, goals, rows, passes, clock)
    return _run(label, chain, goals, rows, passes, clock)


def _run(label, chain, goals, rows, passes: int, clock) -> list[tuple]:
    judge = Judge(chain)
    times: dict[str, list[float]] = {name: [] for name, _ in rows}
    met: dict[str, int] = {name: 0 for name, _ in rows}
    # goal by goal, every row in turn: a machine whose pace changes slows them alike
    for goal in goals:
        for name, one in rows:
            best = math.inf
            for _ in range(passes):
                t0 = clock()
                answer = one(goal)
                best = min(best, clock() - t0)
            times[name].append(best)
            met[name] += judge(answer, goal)
    out = []
    for name, _ in rows:
        ordered = sorted(times[name])
        out.append((label, name, 100.0 * met[name] / len(goals),
                    statistics.median(ordered) / 1e3,
                    ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))] / 1e3))
    return out


def run_sixd(count: int, seed: int, peers: bool, passes: int, erd: Path | None, clock) -> None:
    """Print the 6-D table (see the module docstring)."""
    print(f"6-D goals (position + full orientation) on 6-DOF arms: {count} reachable goals "
          f"per arm (seed {seed}), from the rest pose, success = tip within "
          f"{TOL_M * 1e3:g} mm and frame within {TOL_DEG:g}° (servokin's FK of the answer "
          f"clamped into the limits); shortest of {passes} pass(es)")
    arms = [(label, path, tip) for label, path, tip in LOCAL_ARMS]
    if erd is not None:
        arms += [(label, erd / "robots" / rel, tip) for label, rel, tip in ERD_ARMS]
    else:
        print("  (no --erd: example-robot-data's UR5 and Jaco 2 left out)")
    print(f"  {'arm':<20} {'solver':<20} {'success %':>9} {'median µs':>10} {'p99 µs':>10}")
    for label, path, tip in arms:
        for arm_label, name, success, median, p99 in bench_arm(label, path, tip, count, seed,
                                                               peers, passes, clock):
            print(f"  {arm_label:<20} {name:<20} {success:9.1f} {median:10.1f} {p99:10.1f}",
                  flush=True)


__all__ = ["run_sixd"]
