"""Control-loop rate of the thesis arm: per cycle one inverse-kinematics solve, one sync write
of the three goals and one sync read of the three present positions.

Runs on ``sim://`` (the real drivers, the unmodified SDKs and the byte-level simulator) for
Protocol 2.0 (XL430) and Feetech (STS3215), Protocol 1.0 (AX-12A: no sync read, three reads),
and on the mock bus (no bytes). Prints the median and 95th-percentile cycle time, the rate,
the time of each part, and for the byte-level buses the bytes per cycle (both directions,
counted by the simulator) beside the time those bytes take on the wire at 1 Mbps (10 bits per
byte, return delays not counted), and how much of the cycle the simulated servos themselves
took ("sim", mean per cycle: on real hardware that time is the servos', not the host's).
Target: the software takes less than the wire time, i.e. at least 1 kHz per cycle for the
3-servo arm.

    .venv/bin/python tools/bench_loop.py [--cycles 3000] [--bus dxl2,feetech,dxl1,mock]
        [--solver auto] [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import math
import pstats
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))     # fault_campaign, beside this file

from fault_campaign import calibration_for  # noqa: E402
from servokin import servos as tables  # noqa: E402
from servokin.buses.factory import open_bus  # noqa: E402
from servokin.kinematics import load_arm, solve  # noqa: E402
from servokin.sim import BUSES, SimBus, SimServo  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
WIRE_BPS = 1_000_000
TARGET_HZ = 1000.0


def open_loop_bus(kind: str, arm):
    """(bus, calibration, simulated bus or None) for 'dxl2', 'feetech', 'dxl1' or 'mock'."""
    protocol = "dxl2" if kind == "mock" else kind
    calibration = calibration_for(protocol, arm)
    servos = [SimServo(tables.model(j.model), j.servo_id, baud=calibration.baud,
                       position=j.angle_to_ticks(0.0).ticks) for j in calibration.joints]
    sim = SimBus(protocol, servos, host_baud=calibration.baud)
    models = {j.servo_id: j.model for j in calibration.joints}
    if kind == "mock":
        from servokin.sim.mockbus import MockBus
        return MockBus(protocol=protocol, sim_bus=sim, models=models).open(), calibration, None
    BUSES.add(f"loop-{kind}", sim)
    return (open_bus(f"sim://loop-{kind}", protocol, baud=calibration.baud, models=models),
            calibration, sim)


def targets(n: int):
    """A circle in front of the shoulder, inside the reach."""
    for k in range(n):
        phase = 2 * math.pi * k / 500
        yield (1.2 + 1.2 * math.cos(phase), 6.4 + 1.2 * math.sin(phase), 1.8)


def run(kind: str, arm, cycles: int, solver: str) -> dict:
    bus, calibration, sim = open_loop_bus(kind, arm)
    ids = list(calibration.ids)
    bus.set_torque(ids, True)
    start = [0.0] * len(ids)
    parts = {"solve": [], "sync write": [], "sync read": []}
    totals = []
    clock = time.perf_counter
    warmup = min(200, cycles // 10)
    bytes_before = None
    sim_time = [0.0]
    if sim is not None:
        # The simulated servos' own work (parsing, control table, motion) is not the
        # software of the loop: time it apart, so that the driver + SDK share shows.
        real_transact = sim.transact

        def timed_transact(data, _real=real_transact, _clock=time.perf_counter):
            t = _clock()
            try:
                return _real(data)
            finally:
                sim_time[0] += _clock() - t

        sim.transact = timed_transact
    for k, target in enumerate(targets(cycles + warmup)):
        if k == warmup and sim is not None:
            bytes_before = sim.bytes_in + sim.bytes_out
            sim_time[0] = 0.0
        t0 = clock()
        result = solve(arm, target, solver=solver, start_rad=start)
        angles = [math.degrees(a) for a in result.angles_rad]
        goals, _ = calibration.angles_to_ticks(angles)
        t1 = clock()
        bus.write_goals(goals)
        t2 = clock()
        bus.read_positions(ids)
        t3 = clock()
        start = result.angles_rad
        if k >= warmup:
            parts["solve"].append(t1 - t0)
            parts["sync write"].append(t2 - t1)
            parts["sync read"].append(t3 - t2)
            totals.append(t3 - t0)
    bus.set_torque(ids, False)
    bus.close()
    BUSES.reset()
    median = statistics.median(totals)
    row = {
        "bus": "mock://" if kind == "mock" else f"sim:// {kind}",
        "cycles": cycles,
        "median_ms": median * 1e3,
        "p95_ms": statistics.quantiles(totals, n=20)[-1] * 1e3,
        "rate_hz": 1.0 / median,
        "parts_ms": {name: statistics.median(v) * 1e3 for name, v in parts.items()},
        "bytes_per_cycle": None, "wire_ms": None,
        "simulator_ms": sim_time[0] / cycles * 1e3 if sim is not None else None,
    }
    if sim is not None:
        per_cycle = (sim.bytes_in + sim.bytes_out - bytes_before) / cycles
        row["bytes_per_cycle"] = per_cycle
        row["wire_ms"] = per_cycle * 10 / WIRE_BPS * 1e3
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     epilog="example: .venv/bin/python tools/bench_loop.py "
                                            "--cycles 2000 --bus dxl2,mock")
    parser.add_argument("--cycles", type=int, default=3000)
    parser.add_argument("--bus", default="dxl2,feetech,dxl1,mock",
                        help="comma-separated: dxl2, feetech, dxl1, mock [all four]")
    parser.add_argument("--solver", default="auto")
    parser.add_argument("--profile", action="store_true",
                        help="profile the loop of the first bus and print the top functions")
    args = parser.parse_args(argv)
    kinds = [k.strip() for k in args.bus.split(",") if k.strip()]
    for kind in kinds:
        if kind not in ("dxl2", "feetech", "dxl1", "mock"):
            parser.error(f"unknown bus {kind!r}")
    arm = load_arm(ROOT / "calibration" / "thesis-arm.toml")
    if args.profile:
        profiler = cProfile.Profile()
        profiler.enable()
        run(kinds[0], arm, args.cycles, args.solver)
        profiler.disable()
        pstats.Stats(profiler).sort_stats("tottime").print_stats(18)
        return 0
    print(f"control loop of the thesis arm (3 servos): solve ({args.solver}) + sync write + "
          f"sync read, {args.cycles} cycles each; wire time at {WIRE_BPS // 1000} kbps")
    print(f"{'bus':<16}{'median ms':>10}{'p95 ms':>8}{'rate Hz':>9}{'solve':>8}{'write':>8}"
          f"{'read':>8}{'sim':>7}{'bytes':>7}{'wire ms':>9}  software vs wire")
    ok = True
    for kind in kinds:
        row = run(kind, arm, args.cycles, args.solver)
        parts = row["parts_ms"]
        if row["wire_ms"] is None:
            verdict = "(no wire)"
            wire = bytes_ = simulated = "-"
        else:
            verdict = ("faster than the wire" if row["median_ms"] <= row["wire_ms"]
                       else "SLOWER than the wire")
            wire, bytes_ = f"{row['wire_ms']:.3f}", f"{row['bytes_per_cycle']:.0f}"
            simulated = f"{row['simulator_ms']:.3f}"
        met = row["rate_hz"] >= TARGET_HZ
        ok &= met
        print(f"{row['bus']:<16}{row['median_ms']:>10.3f}{row['p95_ms']:>8.3f}"
              f"{row['rate_hz']:>9.0f}{parts['solve']:>8.3f}{parts['sync write']:>8.3f}"
              f"{parts['sync read']:>8.3f}{simulated:>7}{bytes_:>7}{wire:>9}  {verdict}"
              f"{'' if met else '  (below 1 kHz)'}")
    print("target >= 1 kHz per cycle: " + ("met on every bus" if ok else "NOT met on every bus"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
