"""Soak: a 100 Hz stream of goals for a long time over a `servokin sim-port` pty with faults.

The thesis arm's controller (the real driver, the unmodified SDK) opens the pty by its path,
as it would a USB adapter, arms the servos' watchdog (XL430: Bus Watchdog) and streams goals
along a smooth path through the calibrated range with :meth:`ArmController.stream_goal`,
reading the present positions every tenth period, while the sim-port drops, corrupts and
delays replies. It prints, every ``--report-s`` and at the end:

* resident memory (RSS) and open file descriptors of this process, at the start and now;
* the loop period (time between two goals sent): p50, p99, max;
* faults absorbed (the driver's transient faults; failed reads and goals the controller
  skipped) and goals/reads aborted (errors that reached the loop: must be 0);
* the servos' watchdog expiries the controller found (the loop stalled longer than the
  watchdog: the arm stopped, and the stream went on from where it stopped).

Nothing may grow without bound: the tool exits 1 when a move aborted, or when RSS or the fd
count grew by more than ``--max-rss-growth-mb`` / 0 between the first report and the end.

    .venv/bin/python tools/soak.py [--minutes 30] [--protocol dxl2] [--drop 0.02]
        [--corrupt 0.01] [--late 0.01] [--late-ms 30] [--seed 1] [--report-s 60]

Run it at nice 19 on a shared machine (``nice -n 19 .venv/bin/python tools/soak.py``).
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from servokin.calibration import load_calibration  # noqa: E402
from servokin.controller import ArmController  # noqa: E402
from servokin.errors import RefusedError, ServokinError  # noqa: E402
from servokin.kinematics import load_arm  # noqa: E402

ARM = ROOT / "calibration" / "thesis-arm.toml"
CALIBRATIONS = {"dxl2": ROOT / "calibration" / "thesis-arm-xl430.toml",
                "feetech": ROOT / "calibration" / "thesis-arm-sts3215.toml"}
RATE_HZ = 100.0
READ_EVERY = 10          # present positions every tenth goal (10 Hz)
PATH_PERIOD_S = 6.0      # one lap of the path


def rss_mb() -> float:
    with open("/proc/self/statm") as handle:
        pages = int(handle.read().split()[1])
    return pages * resource.getpagesize() / 2 ** 20


def open_fds() -> int:
    return len(os.listdir("/proc/self/fd"))


def percentile(sorted_values: list[float], q: float) -> float:
    if not sorted_values:
        return float("nan")
    k = min(len(sorted_values) - 1, max(0, round(q * (len(sorted_values) - 1))))
    return sorted_values[k]


class Periods:
    """Loop periods in a fixed-size histogram (0.1 ms bins up to 1 s), so that recording
    them for hours does not grow memory."""

    BIN_S = 1e-4
    BINS = 10_000

    def __init__(self) -> None:
        self.counts = [0] * (self.BINS + 1)
        self.n = 0
        self.max_s = 0.0

    def add(self, seconds: float) -> None:
        self.counts[min(self.BINS, int(seconds / self.BIN_S))] += 1
        self.n += 1
        self.max_s = max(self.max_s, seconds)

    def quantile(self, q: float) -> float:
        wanted = q * self.n
        seen = 0
        for k, count in enumerate(self.counts):
            seen += count
            if seen >= wanted and count:
                return (k + 0.5) * self.BIN_S
        return float("nan")


def path_deg(calibration, t_s: float) -> list[float]:
    """A smooth lap through the middle 60 % of each joint's range."""
    angles = []
    for k, joint in enumerate(calibration.joints):
        low, high = joint.angle_range_deg
        middle, half = (low + high) / 2, 0.3 * (high - low)
        angles.append(middle + half * math.sin(2 * math.pi * t_s / PATH_PERIOD_S + k))
    return angles


def start_sim_port(args) -> tuple[subprocess.Popen, str]:
    command = [sys.executable, "-m", "servokin", "sim-port", "--protocol", args.protocol,
               "--drop", str(args.drop), "--corrupt", str(args.corrupt), "--late",
               str(args.late), "--late-ms", str(args.late_ms), "--seed", str(args.seed)]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=ROOT)
    path = proc.stdout.readline().strip()
    if not path.startswith("/dev/"):
        proc.kill()
        raise SystemExit(f"sim-port did not start: {proc.stderr.read()}")
    return proc, path


def stop_sim_port(proc: subprocess.Popen) -> str:
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    return next((line for line in err.splitlines() if "stopped" in line), err.strip())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=float, default=30.0, help="how long [30]")
    parser.add_argument("--protocol", choices=sorted(CALIBRATIONS), default="dxl2")
    parser.add_argument("--drop", type=float, default=0.02, help="per reply [0.02]")
    parser.add_argument("--corrupt", type=float, default=0.01, help="per reply [0.01]")
    parser.add_argument("--late", type=float, default=0.01, help="per reply [0.01]")
    parser.add_argument("--late-ms", type=float, default=30.0, help="[30]")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--report-s", type=float, default=60.0, help="report every [60] s")
    parser.add_argument("--max-rss-growth-mb", type=float, default=5.0,
                        help="RSS growth after the first report that fails the run [5]")
    args = parser.parse_args(argv)

    def on_sigterm(signum, frame):
        raise KeyboardInterrupt     # the same clean-up as Ctrl-C: the sim-port is stopped
    signal.signal(signal.SIGTERM, on_sigterm)
    sim, path = start_sim_port(args)
    arm = load_arm(ARM)
    calibration = load_calibration(CALIBRATIONS[args.protocol], arm)
    controller = ArmController.open(path, arm, calibration, speed_deg_s=120.0, rate_hz=RATE_HZ)
    aborted: dict[str, int] = {}
    periods = Periods()
    goals = reads = 0
    rss_start, fds_start = rss_mb(), open_fds()
    baseline = None                  # (rss, fds) at the first report: start-up is over
    print(f"soak: {args.minutes:g} min of {RATE_HZ:g} Hz goals over {path} ({args.protocol}; "
          f"drop {args.drop}, corrupt {args.corrupt}, late {args.late} x {args.late_ms:g} ms; "
          f"seed {args.seed}); RSS {rss_start:.1f} MB, {fds_start} fds", flush=True)
    started = time.monotonic()
    end = started + args.minutes * 60
    next_report = started + args.report_s
    period = 1.0 / RATE_HZ
    next_time = time.monotonic()
    last_sent = None

    def report(final: bool = False) -> None:
        bus = controller.bus.stats
        print(f"{'end' if final else 'at'} {(time.monotonic() - started) / 60:6.1f} min: "
              f"{goals} goals, {reads} reads; RSS {rss_mb():.1f} MB (start {rss_start:.1f}), "
              f"{open_fds()} fds (start {fds_start}); period p50 "
              f"{periods.quantile(0.5) * 1e3:.2f} ms, p99 {periods.quantile(0.99) * 1e3:.2f} "
              f"ms, max {periods.max_s * 1e3:.1f} ms; faults absorbed: driver "
              f"{bus['transient']} transient ({bus['recovered']} recovered by retry), "
              f"controller {controller.faults_absorbed}; watchdog expiries "
              f"{controller.watchdog_expiries}; aborted "
              f"{sum(aborted.values())} {aborted or ''}", flush=True)

    try:
        controller.enable()
        controller.arm_watchdog()
        while time.monotonic() < end:
            now = time.monotonic()
            if last_sent is not None:
                periods.add(now - last_sent)
            last_sent = now
            try:
                controller.stream_goal(path_deg(calibration, now - started))
                goals += 1
                if goals % READ_EVERY == 0:
                    try:
                        controller.present_ticks(patient=False)
                        reads += 1
                    except RefusedError:
                        raise
                    except ServokinError:
                        controller.faults_absorbed += 1      # a skipped sample
            except ServokinError as error:
                name = type(error).__name__
                aborted[name] = aborted.get(name, 0) + 1
            if now >= next_report:
                report()
                if baseline is None:
                    baseline = (rss_mb(), open_fds())
                next_report += args.report_s
            next_time += period
            pause = next_time - time.monotonic()
            if pause > 0:
                time.sleep(pause)
            else:
                next_time = time.monotonic()
        report(final=True)
    except KeyboardInterrupt:
        report(final=True)
        print("interrupted")
    finally:
        state = controller.close()
        summary = stop_sim_port(sim)
    print(f"left: {state}")
    print(f"sim-port: {summary}")
    failed = []
    if aborted:
        failed.append(f"{sum(aborted.values())} goals or reads aborted")
    if baseline is not None:
        growth = rss_mb() - baseline[0]
        if growth > args.max_rss_growth_mb:
            failed.append(f"RSS grew {growth:.1f} MB after the first report")
        if open_fds() > baseline[1]:
            failed.append(f"open fds grew from {baseline[1]} to {open_fds()}")
    print("FAILED: " + "; ".join(failed) if failed else "OK: nothing aborted, nothing grew")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
