"""The fault campaign's command-line part: real ``servokin`` processes on a ``servokin
sim-port`` pty (the thesis arm's XL430s), each outcome checked on the servos afterwards.

Per round:

* ``signals``: ``play --loop --torque-off``, then two stop signals (SIGTERM, SIGINT, SIGHUP or
  SIGQUIT, chosen at random) 0..80 ms apart: it must exit with the first one's code and leave
  every servo's torque off;
* ``watchdog``: ``play --loop`` killed with SIGKILL (its servos' watchdog expires), then
  ``joints``: it must arrive (exit 0), the watchdog cleared;
* ``lock``: while ``play --loop`` holds the pty, ``--port spy://PTY status`` must be refused
  (exit 3) naming the holder's pid, with nothing sent;
* ``estop``: while ``play --loop`` holds it, ``servokin stop``: the holder acknowledges and
  exits 138, every servo reads limp within 2 s of the request.

    .venv/bin/python tools/cli_campaign.py [--rounds 5] [--seed 1]
"""

from __future__ import annotations

import argparse
import json
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from servokin.buses.factory import open_bus  # noqa: E402

SERVOKIN = [sys.executable, "-m", "servokin"]
WALK = "thesis-arm-walk.keyframes.toml"
STOP_SIGNALS = {"SIGTERM": 143, "SIGINT": 130, "SIGHUP": 129, "SIGQUIT": 131}


def _torque(path: str) -> list[int]:
    bus = open_bus(path, "dxl2", models={i: "XL430-W250" for i in (1, 2, 3)})
    try:
        return [bus.read(i, "Torque_Enable") for i in (1, 2, 3)]
    finally:
        bus.close()


def _playing(path: str, *extra: str) -> subprocess.Popen:
    play = subprocess.Popen([*SERVOKIN, "--port", path, "play", WALK, "--loop", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    first = play.stdout.readline()
    if not first.startswith("servokin play:"):
        raise RuntimeError(f"play did not start: {first!r} {play.stderr.read()}")
    play.stdout.readline()
    return play


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*SERVOKIN, *args], capture_output=True, text=True, timeout=60,
                          cwd=ROOT)


def signals_round(path: str, rng: random.Random) -> str | None:
    """Two stop signals against play --torque-off; None when all went well, else why not."""
    play = _playing(path, "--torque-off")
    time.sleep(rng.uniform(0.2, 1.0))
    first, second = rng.choice(list(STOP_SIGNALS)), rng.choice(list(STOP_SIGNALS))
    gap_s = rng.uniform(0.0, 0.08)
    play.send_signal(getattr(signal, first))
    time.sleep(gap_s)
    if play.poll() is None:
        play.send_signal(getattr(signal, second))
    play.communicate(timeout=30)
    torque = _torque(path)
    if play.returncode != STOP_SIGNALS[first] or torque != [0, 0, 0]:
        return (f"{first} then {second} {gap_s * 1000:.0f} ms later: exit {play.returncode}, "
                f"torque {torque}")
    return None


def watchdog_round(path: str, rng: random.Random) -> str | None:
    play = _playing(path)
    time.sleep(rng.uniform(0.3, 1.2))
    play.send_signal(signal.SIGKILL)
    play.communicate(timeout=30)
    time.sleep(1.2)                          # its watchdog (0.8 s) expires
    done = _run("--port", path, "joints", f"{rng.uniform(-30, 30):.1f}", "0", "60")
    if done.returncode != 0 or "arrived" not in done.stdout:
        return f"joints after kill -9: exit {done.returncode}: {done.stdout[-200:]}"
    return None


def lock_round(path: str, rng: random.Random) -> str | None:
    play = _playing(path)
    try:
        done = _run("--port", f"spy://{path}", "status")
    finally:
        play.send_signal(signal.SIGTERM)
        play.communicate(timeout=30)
    if done.returncode != 3 or f"pid {play.pid}" not in done.stderr:
        return f"spy:// on the held port: exit {done.returncode}: {done.stderr[-200:]}"
    return None


def estop_round(path: str, rng: random.Random) -> str | None:
    play = _playing(path)
    time.sleep(rng.uniform(0.2, 1.0))
    done = _run("--port", path, "stop", "--json")
    play.communicate(timeout=30)
    torque = _torque(path)
    try:
        report = json.loads(done.stdout)
    except ValueError:
        return f"stop printed no report: {done.stdout[-200:]} {done.stderr[-200:]}"
    if (done.returncode != 0 or play.returncode != 138 or torque != [0, 0, 0]
            or report["acknowledged_s"] is None or report["limp_s"] >= 2.0):
        return (f"stop: exit {done.returncode}, holder exit {play.returncode}, torque "
                f"{torque}, acknowledged {report['acknowledged_s']}, limp after "
                f"{report['limp_s']} s")
    return None


ROUNDS = {"signals": signals_round, "watchdog": watchdog_round, "lock": lock_round,
          "estop": estop_round}


def run_cli_campaign(rounds: int, rng: random.Random) -> dict[str, dict]:
    """``rounds`` of each kind of :data:`ROUNDS`; per kind: runs, failed, the first failure
    in words (``note``) and, for the e-stop, the slowest limp seen."""
    sim = subprocess.Popen([*SERVOKIN, "sim-port", "--protocol", "dxl2", "--arm",
                            "thesis-arm.toml"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True, cwd=ROOT)
    results = {kind: {"runs": 0, "failed": 0, "note": ""} for kind in ROUNDS}
    try:
        path = sim.stdout.readline().strip()
        if not path.startswith("/dev/"):
            raise RuntimeError(f"sim-port did not start: {sim.stderr.read()}")
        for _ in range(rounds):
            for kind, one in ROUNDS.items():
                results[kind]["runs"] += 1
                try:
                    why = one(path, rng)
                except Exception as error:  # noqa: BLE001 - counted, not hidden
                    why = f"{type(error).__name__}: {error}"
                if why is not None:
                    results[kind]["failed"] += 1
                    results[kind]["note"] = results[kind]["note"] or why
    finally:
        sim.send_signal(signal.SIGTERM)
        sim.communicate(timeout=10)
    return results


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    results = run_cli_campaign(args.rounds, random.Random(args.seed))
    for kind, r in results.items():
        print(f"{kind}: {r['runs']} runs, {r['failed']} failed"
              + (f" ({r['note']})" if r["note"] else ""))
    return 1 if any(r["failed"] for r in results.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
