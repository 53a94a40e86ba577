"""The shipped WidowX-250 6DOF runs the commands on mock:// and on a ``servokin sim-port``
(the unmodified dynamixel-sdk on a pseudo-terminal, nine servos, the second shoulder and elbow
servos following by Secondary ID): demo, move, joints, status, doctor, scan, torque, setup,
the jog (through its test harness) and mirror (a leader moved by a simulated hand)."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import subprocess
import sys

import pytest
from helpers import json_lines

from servokin.calibration import load_calibration
from servokin.cli.session import open_controller
from servokin.kinematics import load_arm
from servokin.sim.servo import ManualClock
from servokin.tui.session import JogSession
from servokin.workflows.mirror import Mirror

ARM = ("--arm", "wx250s-arm.toml")
FAST = ("--speed", "360")
PAIRS = ((2, 3), (4, 5))                # (joint's servo, its second servo)
SECONDS = ("shoulder (secondary)", "elbow (secondary)")


@contextlib.contextmanager
def sim_port():
    """``servokin sim-port`` serving the WidowX's nine servos at rest; yields its path."""
    proc = subprocess.Popen([sys.executable, "-m", "servokin", "sim-port", "--protocol",
                             "dxl2", *ARM], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/"), (path, proc.stderr.read() if proc.poll() else "")
        yield path
    finally:
        proc.terminate()
        proc.communicate(timeout=10)


@pytest.fixture(scope="module")
def pty_port():
    if not sys.platform.startswith("linux"):
        pytest.skip("pseudo-terminals as used here are Linux-only")
    with sim_port() as path:
        yield path


@pytest.fixture(params=["mock", "sim-port"])
def port(request):
    return "mock://" if request.param == "mock" else request.getfixturevalue("pty_port")


def test_demo(run_cli, port):
    code, out, err = run_cli(*ARM, "--port", port, "demo", "--targets", "3", *FAST, "--json")
    assert code == 0, err
    lines = json_lines(out)
    rows = [x for x in lines if x["type"] == "row"]
    assert len(rows) == 6 and all(r["converged"] and r["achieved_error"] < 0.003 for r in rows)
    assert lines[-1]["left"] == "holding its position"


def test_move_and_joints(run_cli, port):
    code, out, err = run_cli(*ARM, "--port", port, "move", "0.3", "0.1", "0.25", *FAST,
                             "--json")
    assert code == 0, err
    report = json.loads(out)
    assert report["reached"] and math.dist(report["achieved"], (0.3, 0.1, 0.25)) < 0.001
    assert set(report["ticks"]) == {"1", "2", "4", "6", "7", "8", "9"}      # the joints' ids
    code, out, err = run_cli(*ARM, "--port", port, "joints", "10", "-20", "30", "0", "40", "0",
                             "0", *FAST, "--json")
    assert code == 0, err
    assert json.loads(out)["achieved_deg"] == pytest.approx([10, -20, 30, 0, 40, 0, 0], abs=0.2)


def test_status_lists_every_servo_by_its_own_id(run_cli, port):
    code, out, err = run_cli(*ARM, "--port", port, "status", "--json")
    assert code == 0, err
    rows = {r["id"]: r for r in json.loads(out)["servos"]}
    assert sorted(rows) == list(range(1, 10))
    assert (rows[3]["joint"], rows[5]["joint"]) == SECONDS
    for own, second in PAIRS:              # where the joint's servo reads
        assert abs(rows[second]["position_ticks"] - rows[own]["position_ticks"]) <= 1
        assert rows[second]["position_deg"] == pytest.approx(rows[own]["position_deg"], abs=0.2)


def test_doctor_checks_both_servos_and_that_the_second_follows(run_cli, port):
    code, out, err = run_cli(*ARM, "--port", port, "doctor", "--json", "--reads", "2")
    checks = json.loads(out)["checks"]
    # a pty's reads may be slower than a USB adapter's: the round trip is judged, not asserted
    assert code == (0 if all(c["ok"] for c in checks) else 3), err
    assert all(c["ok"] for c in checks if c["name"] != "round_trip"), out
    answered = {c["id"] for c in checks if c["name"] == "answers"}
    assert answered == set(range(1, 10))
    followed = [(c["id"], c["follows"]) for c in checks if c["name"] == "secondary"]
    assert followed == [(3, 2), (5, 4)]


def test_scan_finds_nine_servos(run_cli, port):
    code, out, err = run_cli(*ARM, "--port", port, "scan", "--ids", "1-12", "--json")
    assert code == 0, err
    found = json.loads(out)["servos"]
    assert [s["id"] for s in found] == list(range(1, 10))
    assert not any(s["shared_id"] for s in found)      # the second servos never answer for 2, 4
    assert {s["model"] for s in found if s["id"] <= 7} == {"XM430-W350"}


def test_torque_on_and_off_reach_all_nine(run_cli, port):
    code, out, err = run_cli(*ARM, "--port", port, "torque", "on")
    assert code == 0, err
    assert out.startswith("torque on on 9 servo(s)")
    code, out, err = run_cli(*ARM, "--port", port, "status", "--json")
    assert all(r["torque"] for r in json.loads(out)["servos"]) or port == "mock://"
    code, out, err = run_cli(*ARM, "--port", port, "torque", "off")
    assert code == 0, err
    code, out, err = run_cli(*ARM, "--port", port, "status", "--json")
    assert not any(r["torque"] for r in json.loads(out)["servos"])


def test_setup_gives_the_second_servos_their_secondary_id_and_reverse_mode(run_cli):
    code, out, err = run_cli(*ARM, "setup", "--yes", "--json")
    assert code == 0, err
    outcomes = {o["joint"]: o for o in json.loads(out)["joints"]}
    assert outcomes["shoulder (secondary)"]["id"] == 3
    assert "Secondary_ID 255 -> 2" in outcomes["shoulder (secondary)"]["changes"]
    assert "Drive_Mode 0 -> 1" in outcomes["elbow (secondary)"]["changes"]
    assert not any("Secondary_ID" in c for c in outcomes["shoulder"]["changes"])


def _jog(controller, sim_servos):
    """Two jog steps (up, left) from a bent pose; the tip follows and each joint's two servos
    stay together."""
    from tui.conftest import run_app, settle

    controller.move_joints([0, -20, 40, 0, 30, 0, 0])
    session = JogSession(controller)
    start = session.target
    seen = {}

    async def scenario(pilot):
        await settle(pilot, session)
        await pilot.press("up", "left")
        seen["moved"] = await settle(pilot, session)
        await pilot.press("q")

    app = run_app(session, scenario)
    assert app.return_code == 0 and app.failure is None
    step = session.step
    assert session.target == pytest.approx((start[0], start[1] + step, start[2] + step))
    snap = session.snapshot()
    assert snap.bus.move == "arrived" and snap.bus.errors == 0
    assert math.dist(snap.tip, snap.target) < 0.002
    present = sim_servos()
    for own, second in PAIRS:
        assert abs(present[own] - present[second]) <= 2


def test_jog_on_mock():
    arm = load_arm("wx250s-arm.toml")
    args = argparse.Namespace(port="mock://", arm="wx250s-arm.toml", calibration=None)
    controller = open_controller(args, speed_deg_s=360.0)
    sim = controller.bus.sim
    try:
        _jog(controller, lambda: {s.id: s.read("Present_Position") for s in sim.servos})
    finally:
        controller.close()
    assert arm.joint_names == controller.calibration.joint_names


def test_jog_on_the_sim_port(pty_port):
    args = argparse.Namespace(port=pty_port, arm="wx250s-arm.toml", calibration=None)
    controller = open_controller(args, speed_deg_s=360.0)
    try:
        _jog(controller, lambda: _read_positions(pty_port))
    finally:
        controller.close()


def _read_positions(path: str) -> dict[int, int]:
    """Present positions of the nine servos behind ``path``, read on a port of its own (the
    jog has closed its controller's)."""
    from servokin.buses.factory import open_bus

    calibration = load_calibration("wx250s-arm-xm430-xl430.toml")
    with open_bus(path, "dxl2", baud=1_000_000, models=calibration.models) as bus:
        return bus.sync_read("Present_Position", list(range(1, 10)))


def test_mirror_follows_a_leader_moved_by_hand():
    """A WidowX follower on mock:// copies a WidowX leader whose shafts a simulated hand turns
    (both servos of a shoulder turn with it); the leader's nine servos go limp."""
    from servokin.portspec import port_spec
    from servokin.sim.mockbus import MockBus

    arm = load_arm("wx250s-arm.toml")
    calibration = load_calibration("wx250s-arm-xm430-xl430.toml", arm)
    clock = ManualClock(10.0)

    def arm_bus():
        # ideal servos (and so no sag compensation): the test holds the follower to the
        # leader's pose within 0.2 degrees, which the WidowX's simulated servos under gravity
        # (friction, dead band) do not reach
        options = port_spec("mock://?physics=0").rest_options(arm, calibration)
        return MockBus(protocol="dxl2", models=calibration.models, clock=clock, **options)

    from servokin.controller import ArmController

    follower = ArmController(arm, calibration, arm_bus().open(), clock=clock,
                             sleep=clock.advance, compensation=False)
    follower.connect()
    leader = arm_bus().open()
    leader.sim.servo(2).write("Torque_Enable", 1)      # someone left it on (and so on 3)
    pose_deg = (25.0, -40.0, 60.0, 10.0, 30.0, -15.0, 20.0)
    ticks, _ = calibration.angles_to_ticks(pose_deg)
    ticks[3], ticks[5] = ticks[2], ticks[4]             # the hand turns the shaft: both servos

    def sleep(seconds):
        clock.advance(seconds)
        for servo_id, tick in ticks.items():
            servo = leader.sim.servo(servo_id)
            if not servo.torque:
                servo.set_position(tick)

    mirror = Mirror(follower, leader, calibration, clock=clock, sleep=sleep, rate_hz=50,
                    speed_deg_s=180)
    mirror.start()
    assert not any(s.torque for s in leader.sim.servos)
    mirror.run(duration_s=2.0)
    assert follower.present_deg() == pytest.approx(pose_deg, abs=0.2)
    sim = follower.bus.sim
    for own, second in PAIRS:
        assert abs(sim.servo(own).position - sim.servo(second).position) <= 1
    mirror.close()


def test_mirror_from_the_command_line(run_cli, pty_port):
    code, out, err = run_cli(*ARM, "--port", pty_port, "mirror", "--leader", "mock://",
                             "--leader-arm", "wx250s-arm.toml", "--duration", "0.5", "--json")
    assert code == 0, err
    report = json.loads(out.strip().splitlines()[-1])
    assert report["cycles"] > 5 and report["joints"] == list(load_arm(
        "wx250s-arm.toml").joint_names)
