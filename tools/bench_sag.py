"""Sag on the SO-101 with physics on: how close ``move`` puts the tip, with and without sag
compensation, on simulated servos that run as their firmware does (the STS3215 calibrated
against TheRobotStudio/SO-ARM100 issue 134; the arm's published masses pulling on them).

For each of N seeded targets across the workspace (the tip of a random pose within the middle
80 % of every joint's calibrated range, above the table), one move there from wherever the
previous move ended, on the mock bus in simulated time (a move takes no wall time), twice:
with compensation (the default) and without. Reported, as the encoders read it: the tip's
error (median, 95th percentile, worst), the share within 1 mm, how many moves arrived, the
time a move took to arrive (simulated seconds: the planned motion plus settling and the
corrections), and with compensation the share of moves that needed a correction from the
encoders and the mean number of corrections.

    .venv/bin/python tools/bench_sag.py [--targets 200] [--seed 22] [--payload KG]
"""

from __future__ import annotations

import argparse
import math
import random
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from servokin import servos as tables  # noqa: E402
from servokin.calibration import load_calibration  # noqa: E402
from servokin.controller import ArmController  # noqa: E402
from servokin.errors import ServokinError  # noqa: E402
from servokin.kinematics import load_arm  # noqa: E402
from servokin.sim.actuation import PhysicalMotion  # noqa: E402
from servokin.sim.armload import ArmLoad  # noqa: E402
from servokin.sim.bus import SimBus  # noqa: E402
from servokin.sim.mockbus import MockBus  # noqa: E402
from servokin.sim.servo import ManualClock, SimServo  # noqa: E402


def targets(arm, calibration, n: int, seed: int) -> list[tuple[float, float, float]]:
    """Tips of seeded random poses within the middle 80 % of the calibrated ranges, above
    the table (z > 5 cm)."""
    rng = random.Random(seed)
    ranges = [tuple(math.radians(v) for v in j.angle_range_deg) for j in calibration.joints]
    out = []
    while len(out) < n:
        q = [rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)) for lo, hi in ranges]
        tip = arm.fk(q).tip
        if tip[2] > 0.05:
            out.append(tip)
    return out


def controller(arm, calibration, payload_kg: float, compensation: bool) -> ArmController:
    """A controller on physical simulated servos carrying the arm, in simulated time."""
    clock = ManualClock(0.0)
    rest = calibration.angles_to_ticks(arm.rest_deg)[0]
    servos = [SimServo(tables.model(j.model), j.servo_id, clock=clock, baud=calibration.baud,
                       position=rest[j.servo_id], motion_class=PhysicalMotion)
              for j in calibration.joints]
    ArmLoad(arm, calibration, payload_kg).attach(servos)
    sim = SimBus(calibration.protocol, servos, host_baud=calibration.baud)
    bus = MockBus(protocol=calibration.protocol, baud=calibration.baud, sim_bus=sim,
                  models={j.servo_id: j.model for j in calibration.joints}).open()
    ctl = ArmController(arm, calibration, bus, clock=clock, sleep=clock.advance,
                        compensation=compensation, payload_kg=payload_kg)
    ctl.connect()
    return ctl


def run(arm, calibration, points, payload_kg: float, compensation: bool) -> dict:
    ctl = controller(arm, calibration, payload_kg, compensation)
    errors, times, corrections, arrived, refused, cut = [], [], [], 0, 0, 0
    try:
        for point in points:
            try:
                report = ctl.move_to(point)
            except ServokinError:
                refused += 1
                continue
            errors.append(report.error * 1000.0)
            times.append(report.duration_s)
            corrections.append(report.corrections)
            arrived += report.arrived
            cut += bool(report.compensation_clamped)
    finally:
        ctl.close()
    errors.sort()
    return {"errors_mm": errors, "times_s": times, "corrections": corrections,
            "arrived": arrived, "refused": refused, "cut": cut}


def percentile(values, share: float) -> float:
    return values[min(len(values) - 1, int(math.ceil(share * len(values))) - 1)]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=200)
    parser.add_argument("--seed", type=int, default=22)
    parser.add_argument("--payload", type=float, default=0.0, help="kg at the tip")
    args = parser.parse_args(argv)
    arm = load_arm(ROOT / "calibration" / "so101-arm.toml")
    calibration = load_calibration(ROOT / "calibration" / "so101-arm-sts3215.toml", arm)
    points = targets(arm, calibration, args.targets, args.seed)
    started = time.perf_counter()
    rows = [("compensation on", run(arm, calibration, points, args.payload, True)),
            ("compensation off", run(arm, calibration, points, args.payload, False))]
    wall = time.perf_counter() - started
    print(f"SO-101 (6 STS3215 at 7.4 V), physics on, payload {args.payload:g} kg, "
          f"{args.targets} targets (seed {args.seed}); tip error as the encoders read it")
    print(f"{'':18}{'median mm':>10}{'p95 mm':>8}{'worst mm':>9}{'<=1 mm':>9}{'arrived':>9}"
          f"{'time s':>8}{'corrected':>10}{'corr/move':>10}{'range cut':>10}")
    for name, r in rows:
        e = r["errors_mm"]
        moved = len(e)
        within = sum(1 for v in e if v <= 1.0)
        fixed = sum(1 for c in r["corrections"] if c) / moved if moved else 0.0
        mean_c = statistics.fmean(r["corrections"]) if moved else 0.0
        near = f"{within}/{moved}"
        came = f"{r['arrived']}/{moved}"
        print(f"{name:18}{statistics.median(e):10.2f}{percentile(e, 0.95):8.2f}{e[-1]:9.2f}"
              f"{near:>9}{came:>9}{statistics.median(r['times_s']):8.2f}{fixed:10.0%}"
              f"{mean_c:10.2f}{r['cut']:10d}")
        if r["refused"]:
            print(f"  ({r['refused']} targets refused: too heavy for a servo)")
    print(f"(time s: median simulated time per move, arriving and correcting; range cut: "
          f"moves whose compensated goal the calibrated range clamped, so that a joint ended "
          f"short; {wall:.1f} s of wall time for both runs)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
