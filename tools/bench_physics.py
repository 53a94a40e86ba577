"""How fast the simulated servos' physics runs: simulated seconds per wall second (the
real-time factor) of the SO-101, the Koch and the WidowX 250 with physics on, during a fast
move and at rest, beside the same arms on ideal servos (``physics=0``) and on an earlier
commit's simulator loaded side by side in the same process; and the µs per call of the
arm's gravity (:meth:`GravityModel.torques` in plain floats, its numpy reference, and the
earlier commit's ``Arm.gravity_torques``).

Each arm's servos are built as ``mock://`` builds them (the calibration's servos, the
joints' second servos following by Secondary ID, at the arm's rest pose, carrying its
weight) on a manual clock. A control period of 20 ms is simulated as a host would run it:
in a move, a goal written to every servo (each joint sweeping the middle 80 % of its range
at 360°/s, a second servo given its joint's goal as its Secondary ID would) and every
joint's present position read; at rest, the positions read. The rate is the simulated time
over the wall time those periods took; the cases take turns (``--repeats``, best kept), so
a change in the machine's pace slows them alike. A simulator that is to answer a real host
on time (``servokin sim-port``) needs a factor well above 1.

Also printed: how many times the arm's gravity was worked out per simulated second (this
tree), and how far this tree's positions end from the earlier commit's after the move
(the servos of an arm now move in lockstep, each seeing the others where they stand).

    .venv/bin/python tools/bench_physics.py [--against 096544f] [--seconds 2] [--repeats 3]
        [--arms so101,koch,wx250s]
"""

from __future__ import annotations

import argparse
import ast
import importlib
import io
import os
import subprocess
import sys
import tarfile
import tempfile
import time
import timeit
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import servokin  # noqa: E402

AGAINST = "096544f"
PERIOD_S = 0.02
SPEED_DEG_S = 360.0
ARMS = {"so101": ("so101-arm.toml", "so101-arm-sts3215.toml"),
        "koch": ("koch-arm.toml", "koch-arm-xl430-xl330.toml"),
        "wx250s": ("wx250s-arm.toml", "wx250s-arm-xm430-xl430.toml")}
#: the modules of a tree the bench uses, below the package
MODULES = ("servos", "kinematics", "calibration", "sim.servo", "sim.actuation", "sim.motion",
           "sim.armload", "sim.port_mock")


class Tree:
    """One tree's modules (this one's, or an earlier commit's under another name)."""

    def __init__(self, package: str, label: str) -> None:
        self.label = label
        self.m = {name: importlib.import_module(f"{package}.{name}") for name in MODULES}


def earlier_tree(commit: str, folder: Path) -> Tree:
    """``commit``'s servokin, unpacked by ``git archive`` into ``folder`` as
    ``servokin_<commit>`` and imported beside this tree's. Refused when a module it loads
    imports ``servokin`` by its absolute name (it would reach this tree's)."""
    name = f"servokin_{commit}"
    data = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "servokin"],
                          capture_output=True, check=True).stdout
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(folder, filter="data")
    (folder / "servokin").rename(folder / name)
    for path in (folder / name).rglob("*.py"):
        if path.name == "pytest_plugin.py" or path.parent.name in ("cli", "tui", "plot"):
            continue                      # never loaded here
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module or ""]
            elif isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            else:
                continue
            if any(n == "servokin" or n.startswith("servokin.") for n in names):
                raise SystemExit(f"{commit}: {path.relative_to(folder)} imports servokin by "
                                 "its absolute name; it cannot be loaded beside this tree")
    sys.path.insert(0, str(folder))
    return Tree(name, commit)


class Rig:
    """An arm's simulated servos as ``mock://`` builds them, on a manual clock."""

    def __init__(self, tree: Tree, key: str, physics: bool) -> None:
        m = tree.m
        arm_file, calibration_file = ARMS[key]
        self.arm = m["kinematics"].load_arm(ROOT / "calibration" / arm_file)
        calibration = m["calibration"].load_calibration(ROOT / "calibration" /
                                                        calibration_file, self.arm)
        rest = calibration.angles_to_ticks(self.arm.rest_deg)[0]
        options = m["sim.port_mock"].mock_bus_options(calibration, rest, arm=self.arm)
        self.clock = m["sim.servo"].ManualClock()
        motion = m["sim.actuation"].PhysicalMotion if physics else m["sim.motion"].IdealMotion
        offsets, registers = options.get("homing_offsets", {}), options.get("registers", {})
        self.servos = {j.servo_id: m["sim.servo"].offset_servo(
            j.spec, j.servo_id, baud=calibration.baud, position=options["positions"][j.servo_id],
            homing_offset=offsets.get(j.servo_id), registers=registers.get(j.servo_id),
            motion_class=motion, clock=self.clock) for j in calibration.per_servo}
        self.load = options["arm_load"] if physics else None
        if self.load is not None:
            self.load.attach(list(self.servos.values()))
        for servo in self.servos.values():
            servo.write("Torque_Enable", 1)
        # per joint: its servos, the ticks of its sweep's ends, where it starts, the step
        self.sweeps = []
        for joint in calibration.joints:
            ids = [joint.servo_id] + ([joint.secondary.servo_id] if joint.secondary else [])
            lo, hi = joint.angle_range_deg
            lo, hi = lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)
            start = min(max(joint.ticks_to_angle(self.servos[joint.servo_id].position), lo), hi)
            self.sweeps.append([joint, ids, lo, hi, start, SPEED_DEG_S * PERIOD_S])
        self.readers = [self.servos[j.servo_id] for j in calibration.joints]

    def period(self, moving: bool) -> None:
        """One control period: goals (moving), the clock on by a period, positions read."""
        if moving:
            for sweep in self.sweeps:
                joint, ids, lo, hi, angle, step = sweep
                angle += step
                if not lo <= angle <= hi:
                    sweep[5] = step = -step
                    angle += 2 * step
                sweep[4] = angle
                goal = joint.angle_to_ticks(angle).ticks
                for servo_id in ids:
                    self.servos[servo_id].write("Goal_Position", goal)
        self.clock.advance(PERIOD_S)
        for servo in self.readers:
            servo.read("Present_Position")

    def positions(self) -> list[int]:
        return [servo.read("Present_Position") for servo in self.readers]


def rates(rigs: list[tuple[Rig, bool]], seconds: float, chunk: int = 5) -> list[float]:
    """Simulated seconds per wall second of each (rig, moving) over ``seconds`` of periods,
    the rigs taking turns ``chunk`` periods at a time."""
    periods = max(1, round(seconds / PERIOD_S))
    wall = [0.0] * len(rigs)
    for start in range(0, periods, chunk):
        for k, (rig, moving) in enumerate(rigs):
            began = time.perf_counter()
            for _ in range(min(chunk, periods - start)):
                rig.period(moving)
            wall[k] += time.perf_counter() - began
    return [periods * PERIOD_S / w for w in wall]


def gravity_us(tree: Tree, key: str, method: str) -> float:
    """µs per call of ``method`` of the arm's gravity model at one pose (shortest of five
    rounds of at least 0.05 s)."""
    arm = tree.m["kinematics"].load_arm(ROOT / "calibration" / ARMS[key][0])
    call = getattr(tree.m["kinematics"].gravity.GravityModel(arm.spec), method)
    q = [0.1 * (k + 1) for k in range(len(arm.joint_names))]
    number, _ = timeit.Timer(lambda: call(q)).autorange()
    return min(timeit.repeat(lambda: call(q), number=number, repeat=5)) / number * 1e6


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", default=AGAINST,
                        help=f"the earlier commit to compare with (default {AGAINST})")
    parser.add_argument("--seconds", type=float, default=2.0,
                        help="simulated seconds per case and round (default 2)")
    parser.add_argument("--repeats", type=int, default=3, help="rounds, best kept (default 3)")
    parser.add_argument("--arms", default=",".join(ARMS))
    args = parser.parse_args(argv)
    keys = [k.strip() for k in args.arms.split(",") if k.strip()]
    unknown = [k for k in keys if k not in ARMS]
    if unknown:
        parser.error(f"--arms: {', '.join(unknown)} unknown (known: {', '.join(ARMS)})")
    print(f"uptime: {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}")
    print(f"real-time factor (simulated s per wall s, best of {args.repeats} rounds of "
          f"{args.seconds:g} s, the cases taking turns): goals at {SPEED_DEG_S:g}°/s every {PERIOD_S * 1e3:g} ms and "
          "positions read (moving), positions read (rest)")
    with tempfile.TemporaryDirectory(prefix="servokin-physics-") as folder:
        this = Tree(servokin.__name__, "this tree")
        earlier = earlier_tree(args.against, Path(folder))
        header = (f"  {'arm':<8}{'servos':>7}  {'case':<22}{'moving':>9}{'rest':>9}"
                  f"{'gravity/s':>11}")
        print(header)
        for key in keys:
            cases = [(f"physics, {args.against}", earlier, True), ("physics, this tree", this, True),
                     ("ideal (physics=0)", this, False)]
            best = {label: [0.0, 0.0] for label, _, _ in cases}
            evaluations = 0.0
            ends = {}
            for _ in range(args.repeats):
                rigs = [(Rig(tree, key, physics), moving) for _, tree, physics in cases
                        for moving in (True, False)]
                for k, factor in enumerate(rates(rigs, args.seconds)):
                    label = cases[k // 2][0]
                    best[label][k % 2] = max(best[label][k % 2], factor)
                for k, (rig, moving) in enumerate(rigs):
                    if moving:
                        ends[cases[k // 2][0]] = rig.positions()
                        if rig.load is not None and hasattr(rig.load, "evaluations"):
                            evaluations = rig.load.evaluations / args.seconds
            servos = len(Rig(this, key, False).servos)
            for label, _, physics in cases:
                moving_rtf, rest_rtf = best[label]
                shown = (f"{evaluations:11.0f}" if label == "physics, this tree" else
                         f"{'':>11}")
                print(f"  {key:<8}{servos:7d}  {label:<22}{moving_rtf:9.1f}{rest_rtf:9.1f}"
                      + shown)
            mine, theirs = ends["physics, this tree"], ends[f"physics, {args.against}"]
            gaps = [abs(a - b) for a, b in zip(mine, theirs)]
            print(f"  {'':<17}positions after the move, this tree - {args.against}: "
                  f"mean {sum(gaps) / len(gaps):.1f}, most {max(gaps)} ticks")
        print()
        print("gravity of the arm, µs per call (GravityModel: this tree's torque_list in "
              f"floats, its numpy reference_torques, {args.against}'s torques)")
        print(f"  {'arm':<8}{'floats':>9}{'numpy':>9}{args.against:>11}{'speed-up':>10}")
        for key in keys:
            fast = gravity_us(this, key, "torque_list")
            numpy = gravity_us(this, key, "reference_torques")
            before = gravity_us(earlier, key, "torques")
            print(f"  {key:<8}{fast:9.1f}{numpy:9.1f}{before:11.1f}{before / fast:9.1f}x")
    print(f"uptime: {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}"
          f" (load average {os.getloadavg()[0]:.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
