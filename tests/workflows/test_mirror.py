"""mirror on two simulated buses: the follower's servos go where the leader's are (through
both LeRobot calibrations, checked with LeRobot's own formula written here), no faster than
the speed limit; the leader's torque stays off; every exit leaves both arms defined."""

from __future__ import annotations

import json

import pytest

from helpers import LEROBOT_FOLLOWER, run_cli, write_six_arm
from servokin.calibration import load_calibration
from servokin.calibration.lerobot import parse_lerobot
from servokin.controller import ArmController
from servokin.errors import PortError
from servokin.kinematics import load_arm
from servokin.sim.mockbus import MockBus
from servokin.sim.servo import ManualClock
from servokin.workflows.mirror import Mirror

# a leader arm has its own ranges and offsets (another LeRobot calibration)
LEROBOT_LEADER = {
    name: dict(entry, homing_offset=entry["homing_offset"] // 2,
               range_min=entry["range_min"] + 40 * i, range_max=entry["range_max"] - 30 * i)
    for i, (name, entry) in enumerate(LEROBOT_FOLLOWER.items())}
LEROBOT_LEADER["wrist_roll"] = dict(LEROBOT_FOLLOWER["wrist_roll"], homing_offset=99)


def lerobot_value(name, tick, entry):
    low, high = entry["range_min"], entry["range_max"]
    if name == "gripper":
        return (min(high, max(low, tick)) - low) / (high - low) * 100
    return (tick - (low + high) / 2) * 360 / 4095


def follower_tick(name, value):
    entry = LEROBOT_FOLLOWER[name]
    low, high = entry["range_min"], entry["range_max"]
    if name == "gripper":
        return low + value / 100 * (high - low)
    return value * 4095 / 360 + (low + high) / 2


class Arms:
    """A follower controller and a leader bus on one manual clock; the leader's servos move
    by hand along ``hand(t)`` (tick per leader id) whenever the loop sleeps."""

    def __init__(self, tmp_path, hand=None):
        arm_file, template_file, _ = write_six_arm(tmp_path)
        self.arm = load_arm(arm_file)
        template = load_calibration(template_file)
        self.follower_cal = parse_lerobot(LEROBOT_FOLLOWER, template).bind(self.arm)
        self.leader_cal = parse_lerobot(LEROBOT_LEADER, template).bind(self.arm)
        self.clock = ManualClock(10.0)
        self.hand = hand

        def bus(calibration, start_deg):
            positions = {j.servo_id: j.angle_to_ticks(a).ticks
                         for j, a in zip(calibration.joints, start_deg)}
            return MockBus(protocol="feetech", baud=1_000_000, clock=self.clock,
                           positions=positions,
                           models={j.servo_id: j.model for j in calibration.joints},
                           homing_offsets={j.servo_id: j.homing_offset
                                           for j in calibration.joints}).open()

        self.follower_bus = bus(self.follower_cal, (0, 0, 0, 0, 0, 50))
        self.leader = bus(self.leader_cal, (20, -15, 30, 10, -40, 70))
        self.leader.sim.servo(1).write("Torque_Enable", 1)     # someone left it on
        self.controller = ArmController(self.arm, self.follower_cal, self.follower_bus,
                                        clock=self.clock, sleep=self.clock.advance)
        self.controller.connect()

    def sleep(self, seconds):
        self.clock.advance(seconds)
        if self.hand is not None:
            for servo_id, tick in self.hand(self.clock.now).items():
                self.leader.sim.servo(servo_id).set_position(tick)

    def sleep_until(self, n: int, event):
        """A sleep that calls ``event()`` at its ``n``-th call (before sleeping)."""
        calls = {"n": 0}

        def sleep(seconds):
            calls["n"] += 1
            if calls["n"] == n:
                event()
            self.sleep(seconds)

        return sleep

    def mirror(self, **options):
        return Mirror(self.controller, self.leader, self.leader_cal, clock=self.clock,
                      sleep=self.sleep, **options)

    def follower_ticks(self):
        return {j.joint: self.follower_bus.sim.servo(j.servo_id).position
                for j in self.follower_cal.joints}

    def leader_values(self):
        return {j.joint: lerobot_value(j.joint, self.leader.sim.servo(j.servo_id).position,
                                       LEROBOT_LEADER[j.joint])
                for j in self.leader_cal.joints}


def test_the_follower_goes_where_the_leader_is(tmp_path):
    arms = Arms(tmp_path)
    mirror = arms.mirror(rate_hz=100, speed_deg_s=180)
    mirror.start()
    assert not any(arms.leader.sim.servo(i).torque for i in range(1, 7))   # torque off
    report = mirror.run(duration_s=1.0)
    arms.clock.advance(0.5)
    for name, value in arms.leader_values().items():
        assert arms.follower_ticks()[name] == pytest.approx(follower_tick(name, value), abs=1.5)
    assert report.cycles in (100, 101) and report.rate_hz == pytest.approx(100, rel=0.02)
    assert report.missed == 0
    state = mirror.close()
    assert state == "holding its position"
    assert not arms.leader.is_open and not arms.follower_bus.is_open


def test_speed_limit_and_following_a_moving_hand(tmp_path):
    # the hand moves the leader's elbow (id 3) from its start at 200 ticks per second
    start = {}

    def hand(t):
        return {3: start[3] + 200 * (t - 10.0)}

    arms = Arms(tmp_path, hand)
    start[3] = arms.leader.sim.servo(3).position
    mirror = arms.mirror(rate_hz=50, speed_deg_s=10)
    mirror.start()
    goals = []
    real_step = arms.controller.step_toward

    def spy(angles, max_step):
        goals.append(real_step(angles, max_step))
        return goals[-1]

    arms.controller.step_toward = spy
    mirror.run(duration_s=1.0)
    elbow = arms.follower_cal.joint_names.index("elbow_flex")
    steps = [abs(b[elbow] - a[elbow]) for a, b in zip(goals, goals[1:])]
    assert max(steps) <= 10 / 50 + 1e-9            # never faster than the speed limit
    assert max(steps) == pytest.approx(10 / 50)    # and it was needed: the hand is faster
    mirror.close()


def test_a_lost_leader_port_leaves_both_arms_defined(tmp_path):
    arms = Arms(tmp_path)
    mirror = arms.mirror(rate_hz=100)
    mirror.start()
    mirror.sleep = arms.sleep_until(20, lambda: setattr(arms.leader.sim, "unplugged", True))
    with pytest.raises(PortError):
        mirror.run(duration_s=5.0)
    assert mirror.report.stopped_by == "error" and 19 <= mirror.report.cycles <= 21
    state = mirror.close()
    assert state == "holding its position"
    servo = arms.follower_bus.sim.servo(3)
    assert servo.torque and abs(servo.goal - servo.position) <= 3       # holding still


def test_ctrl_c_ends_the_loop_with_the_follower_holding(tmp_path):
    arms = Arms(tmp_path)
    mirror = arms.mirror(rate_hz=100)
    mirror.start()

    def interrupt():
        raise KeyboardInterrupt

    mirror.sleep = arms.sleep_until(30, interrupt)
    with pytest.raises(KeyboardInterrupt):
        mirror.run()
    assert mirror.report.stopped_by == "interrupted" and mirror.report.cycles == 30
    assert mirror.close() == "holding its position"
    assert not any(arms.leader.sim.servo(i).torque for i in range(1, 7))


def test_cli_mirror_on_two_sim_buses_through_the_sdk(tmp_path, capsys):
    arm_file, _, follower_file = write_six_arm(tmp_path)
    leader_file = tmp_path / "leader.json"
    leader_file.write_text(json.dumps({n: dict(e, homing_offset=0)
                                       for n, e in LEROBOT_LEADER.items()}))
    ids = "ids=1,2,3,4,5,6"
    code, out, err = run_cli(capsys, [
        "--port", f"sim://?protocol=feetech&{ids}", "--arm", str(arm_file),
        "--calibration", str(tmp_path / "six-arm-feetech.toml"),
        "mirror", "--leader", f"sim://?protocol=feetech&{ids}&position=2100",
        "--leader-calibration", str(leader_file), "--duration", "0.5", "--json"])
    assert code == 0, err
    result = json.loads(out)
    assert result["cycles"] > 10 and result["stopped_by"] == "duration"
    assert result["missed"] == 0 and result["lag_ms"] > 0
    assert "the follower is left" not in out       # JSON only on stdout


def test_cli_mirror_lost_leader_port_exits_3(tmp_path, capsys):
    arm_file, template, _ = write_six_arm(tmp_path)
    code, out, err = run_cli(capsys, [
        "--arm", str(arm_file), "--calibration", str(template), "mirror",
        "--leader", "sim://?protocol=feetech&ids=1,2,3,4,5,6&unplug-after=60",
        "--duration", "5"])
    assert code == 3, err
    assert "the follower is left holding its position, the leader's torque off" in out
    assert "vanished" in err or "unplugged" in err


def test_sigterm_stops_mirror_with_both_arms_defined(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    arm_file, template, _ = write_six_arm(tmp_path)
    process = subprocess.Popen(
        [sys.executable, "-m", "servokin", "--arm", str(arm_file), "--calibration",
         str(template), "mirror", "--leader", "mock://"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 30
        line = process.stdout.readline()          # the start line: the loop is about to run
        assert line.startswith("mirror: follower"), line
        time.sleep(min(1.0, max(0.0, deadline - time.monotonic())))
        process.send_signal(signal.SIGTERM)
        out, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 143, err
    assert "the follower is left holding its position, the leader's torque off" in out
    assert "terminated (SIGTERM)" in err


def test_cli_mirror_a_missing_leader_servo_is_one_line_exit_3(tmp_path, capsys):
    arm_file, template, _ = write_six_arm(tmp_path)
    code, out, err = run_cli(capsys, [
        "--arm", str(arm_file), "--calibration", str(template), "mirror",
        "--leader", "sim://?protocol=feetech&ids=1,2,3,4,5", "--duration", "1"])
    assert code == 3
    assert "servo 6" in err and "leader" in err
    assert len(err.strip().splitlines()) == 1


def test_a_lost_follower_port_still_turns_the_leader_off(tmp_path):
    arms = Arms(tmp_path)
    mirror = arms.mirror(rate_hz=100)
    mirror.start()
    mirror.sleep = arms.sleep_until(
        10, lambda: setattr(arms.follower_bus.sim, "unplugged", True))
    with pytest.raises(PortError):
        mirror.run(duration_s=5.0)
    state = mirror.close()
    assert state.startswith("unknown (the port was lost")
    assert not arms.leader.is_open
    assert not any(arms.leader.sim.servo(i).torque for i in range(1, 7))
