"""Does ``servokin status`` show true values when replies come late?

A ``servokin sim-port`` (another process, behind a pseudo-terminal: the driver learns nothing
of the faults from the port) serves the thesis arm with ``--late P --late-ms M`` and nothing
else injected; ``servokin status --json`` runs ``--runs`` times against it (in this process,
each run a fresh bus, as each command is). Every value shown is compared with the truth: the
same status of the same arm on a simulated bus without faults (the servos rest where the
arm's rest pose puts them, torque off). Prints, per protocol, the runs, the runs that showed
a wrong value (must be 0), the servos that gave no answer instead (said, not wrong), and the
time per run.

    .venv/bin/python tools/late_status.py [--runs 30] [--late 0.3] [--late-ms 120]
        [--protocol dxl2 feetech] [--seed 1]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from servokin.cli import main as servokin  # noqa: E402

CALIBRATIONS = {"dxl2": "thesis-arm-xl430.toml", "feetech": "thesis-arm-sts3215.toml"}
FIELDS = ("position_ticks", "temperature_c", "voltage_v", "torque", "moving", "faults")


def status(port: str, calibration: str) -> tuple[int, dict]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = servokin(["--port", port, "--calibration", calibration, "status", "--json"])
    return code, json.loads(out.getvalue())


def rows(data: dict) -> dict[int, dict]:
    return {row["id"]: row for row in data["servos"]}


def one_protocol(protocol: str, args) -> dict:
    calibration = CALIBRATIONS[protocol]
    _, truth = status(f"sim://?protocol={protocol}", calibration)
    truth_rows = rows(truth)
    sim = subprocess.Popen([sys.executable, "-m", "servokin", "sim-port", "--protocol",
                            protocol, "--calibration", calibration, "--late", str(args.late),
                            "--late-ms", str(args.late_ms), "--seed", str(args.seed)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    wrong_runs, silent, examples = 0, 0, []
    try:
        path = sim.stdout.readline().strip()
        if not path.startswith("/dev/"):
            raise SystemExit(f"sim-port did not start: {sim.stderr.read()}")
        started = time.perf_counter()
        for run in range(args.runs):
            _, data = status(path, calibration)
            wrong = []
            for servo_id, row in rows(data).items():
                if "error" in row:
                    silent += 1
                    continue
                for field in FIELDS:
                    if row[field] != truth_rows[servo_id][field]:
                        wrong.append((servo_id, field, row[field], truth_rows[servo_id][field]))
            if wrong:
                wrong_runs += 1
                examples.append((run, wrong))
        per_run_s = (time.perf_counter() - started) / args.runs
    finally:
        sim.send_signal(signal.SIGTERM)
        _, counters = sim.communicate(timeout=10)
    return {"protocol": protocol, "runs": args.runs, "runs_with_wrong_values": wrong_runs,
            "servos_without_an_answer": silent, "seconds_per_run": round(per_run_s, 2),
            "examples": examples[:3], "sim_port_counters": counters.strip().splitlines()[-1:]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--late", type=float, default=0.3, help="share of late replies [0.3]")
    parser.add_argument("--late-ms", type=float, default=120.0, help="how late [120]")
    parser.add_argument("--protocol", nargs="+", default=["dxl2", "feetech"],
                        choices=sorted(CALIBRATIONS))
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    print(f"late_status: {args.runs} runs per protocol, {args.late:g} of replies "
          f"{args.late_ms:g} ms late (sim-port on a pty); load {os.getloadavg()[0]:.2f}",
          flush=True)
    bad = 0
    for protocol in args.protocol:
        result = one_protocol(protocol, args)
        bad += result["runs_with_wrong_values"]
        print(f"  {protocol}: {result['runs']} runs, {result['runs_with_wrong_values']} with a "
              f"wrong value (must be 0), {result['servos_without_an_answer']} servo readings "
              f"said 'no answer' instead, {result['seconds_per_run']:.2f} s a run", flush=True)
        for run, wrong in result["examples"]:
            print(f"    run {run}: {wrong}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
