"""``servokin --arm so101-arm.toml move`` on servos that carry the SO-101's weight, on every
simulated port (mock://, sim://, a sim-port): within a millimetre with sag compensation, low
without it, ``status`` showing the gravity torque, a payload too heavy refused before moving
(exit 1) or, when nobody says it is there, tripping the overload protection (exit 3)."""

from __future__ import annotations

import contextlib
import json
import math
import subprocess
import sys
import time

import pytest

from helpers import run_cli
from servokin.kinematics import load_arm

ARM = "so101-arm.toml"
SIM = "sim://?protocol=feetech&ids=1,2,3,4,5,6"
#: targets across the SO-101's workspace: out low, to the side and up, folded in
TARGETS = ((0.25, 0.05, 0.10), (0.18, -0.12, 0.22), (0.32, 0.0, 0.16))


@contextlib.contextmanager
def so101_port():
    """A ``servokin sim-port`` serving the SO-101 (physics on, its weight); yields the path."""
    proc = subprocess.Popen([sys.executable, "-m", "servokin", "--arm", ARM, "sim-port",
                             "--protocol", "feetech"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/"), proc.stderr.read() if proc.poll() else path
        yield path
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate(timeout=10)


def _move(capsys, port: str, target, *extra) -> tuple[int, dict]:
    code, out, err = run_cli(capsys, ["--arm", ARM, "--port", port, "--json", "move",
                                      *map(str, target), *extra])
    return code, (json.loads(out.splitlines()[-1]) if out.strip() else {"err": err})


@pytest.mark.parametrize("port, targets", [("mock://", TARGETS), (SIM, TARGETS[:2])],
                         ids=["mock", "sim"])
def test_move_arrives_within_a_millimetre(capsys, port, targets):
    for target in targets:
        code, report = _move(capsys, port, target)
        assert code == 0 and report["reached"] and report["arrived"], report
        assert report["error"] <= 0.001, (target, report["error"])


def test_without_compensation_the_tip_ends_low_and_not_reached(capsys):
    outside = 0
    for target in (TARGETS[0], TARGETS[2]):
        code, report = _move(capsys, "mock://", target, "--no-compensation")
        assert report["arrived"] and report["achieved"][2] < target[2] - 0.002
        assert report["reached"] == (report["error"] <= report["tolerance"])
        assert code == (0 if report["reached"] else 1)
        outside += not report["reached"]
    assert outside >= 1          # the arm held out sags well past the tolerance


def test_a_sim_port_arm_arrives_and_status_shows_its_gravity(capsys):
    arm = load_arm(ARM)
    with so101_port() as path:
        code, report = _move(capsys, path, TARGETS[0])
        assert code == 0 and report["reached"] and report["error"] <= 0.001, report
        time.sleep(0.5)          # the arm settled where the last goals hold it
        code, out, err = run_cli(capsys, ["--arm", ARM, "--port", path, "--json", "status"])
        assert code == 0, err
    rows = json.loads(out)["servos"]
    pose = [math.radians(r["position_deg"]) for r in rows]
    gravity = arm.gravity_torques(pose)
    for row, expected in zip(rows, gravity):
        # holding still, the servo produces the gravity torque less what friction takes
        # (0.04 N·m and 0.17 of the load on an STS3215), to the resolution of its load
        friction = 0.04 + 0.17 * abs(expected) + 0.005
        assert abs(row["torque_nm"] - expected) <= friction, (row, expected)
        assert row["load_pct"] == pytest.approx(100 * row["torque_nm"] / 1.912, abs=0.2)
    assert abs(rows[2]["torque_nm"]) > 0.1           # the elbow holds the forearm out


def test_a_payload_too_heavy_is_refused_before_moving(capsys):
    code, out, err = run_cli(capsys, ["--arm", ARM, "move", "0.25", "0", "0.15",
                                      "--payload", "0.35"])
    assert code == 1 and out == ""
    assert "shoulder_lift" in err and "N·m" in err and "stall torque" in err


def test_a_payload_nobody_named_trips_the_overload_protection(capsys):
    code, out, err = run_cli(capsys, ["--arm", ARM, "--port", "mock://?payload=0.6", "move",
                                      "0.25", "0", "0.15"])
    assert code == 3
    assert "shoulder_lift" in err and "overload" in err
