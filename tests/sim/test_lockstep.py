"""The servos that carry an arm move in lockstep (servokin.sim.lockstep): one of them brought
up to now brings them all, each step works the arm's gravity out once from one common pose,
so what a servo reads does not depend on the order the host reads them in; a Bus Watchdog
still expires at its own moment; ideal servos and servos without an arm are left alone."""

from __future__ import annotations

from pathlib import Path

import pytest

from servokin import servos as tables
from servokin.calibration import load_calibration
from servokin.kinematics import load_arm
from servokin.kinematics.gravity import GravityModel
from servokin.sim.actuation import STEP_S, PhysicalMotion
from servokin.sim.lockstep import MIN_ADVANCE_S
from servokin.sim.options import build_bus, from_pairs
from servokin.sim.port_mock import mock_bus_options
from servokin.sim.servo import ManualClock, SimServo, offset_servo

ROOT = Path(__file__).resolve().parents[2]
SO101 = ("so101-arm.toml", "so101-arm-sts3215.toml")
WX250S = ("wx250s-arm.toml", "wx250s-arm-xm430-xl430.toml")
PERIOD_S = 0.02


def arm_rig(files, clock):
    """(calibration, servos by id, the arm's load) as mock:// builds them, on ``clock``."""
    arm = load_arm(ROOT / "calibration" / files[0])
    calibration = load_calibration(ROOT / "calibration" / files[1], arm)
    rest = calibration.angles_to_ticks(arm.rest_deg)[0]
    options = mock_bus_options(calibration, rest, arm=arm)
    offsets, registers = options.get("homing_offsets", {}), options.get("registers", {})
    servos = {j.servo_id: offset_servo(j.spec, j.servo_id, baud=calibration.baud,
                                       position=options["positions"][j.servo_id],
                                       homing_offset=offsets.get(j.servo_id),
                                       registers=registers.get(j.servo_id),
                                       motion_class=PhysicalMotion, clock=clock)
              for j in calibration.per_servo}
    load = options["arm_load"]
    load.attach(list(servos.values()))
    for servo in servos.values():
        servo.write("Torque_Enable", 1)
    return calibration, servos, load


def send_goals(calibration, servos, offset_deg: float) -> None:
    """Every joint ``offset_deg`` from the middle of its range (a joint's second servo given
    its goal, as its Secondary ID would)."""
    for joint in calibration.joints:
        lo, hi = joint.angle_range_deg
        goal = joint.angle_to_ticks((lo + hi) / 2 + offset_deg).ticks
        for servo_id in [joint.servo_id] + ([joint.secondary.servo_id] if joint.secondary
                                            else []):
            servos[servo_id].write("Goal_Position", goal)


def test_reading_one_servo_of_an_arm_brings_them_all_to_now():
    clock = ManualClock()
    calibration, servos, _ = arm_rig(WX250S, clock)
    send_goals(calibration, servos, 20.0)
    before = {i: s.actual for i, s in servos.items()}
    clock.advance(0.3)
    servos[1].read("Present_Position")
    carriers = [s for s in servos.values() if s.lockstep is not None]
    assert len(carriers) == 9 and len({id(s.lockstep) for s in carriers}) == 1
    for servo in carriers:
        assert servo.time_s == clock.now
        assert servo.actual != before[servo.id]          # it moved without being read


def test_what_a_servo_reads_does_not_depend_on_the_order_the_host_reads_them_in():
    readings = []
    for order in (1, -1):
        clock = ManualClock()
        calibration, servos, _ = arm_rig(SO101, clock)
        send_goals(calibration, servos, 25.0)
        seen = []
        for _ in range(60):
            clock.advance(PERIOD_S)
            ids = sorted(servos)[::order]
            seen.append({i: servos[i].read_bytes(56, 8) for i in ids})   # position .. load
        readings.append(seen)
    assert readings[0] == readings[1]


def test_the_arms_gravity_is_worked_out_at_most_once_per_step(monkeypatch):
    calls = []

    def counting(method):
        def counted(self, q_rad, payload_kg=0.0):
            calls.append(method.__name__)
            return method(self, q_rad, payload_kg)
        return counted

    # whichever of the two the arm's load calls (torques as a list, or as an array)
    for name in ("torques", "torque_list"):
        if hasattr(GravityModel, name):
            monkeypatch.setattr(GravityModel, name, counting(getattr(GravityModel, name)))
    clock = ManualClock()
    calibration, servos, load = arm_rig(WX250S, clock)
    calls.clear()
    seconds = 1.0
    for k in range(round(seconds / PERIOD_S)):
        send_goals(calibration, servos, 30.0 if (k // 15) % 2 else -30.0)   # back and forth
        clock.advance(PERIOD_S)
        for servo in servos.values():
            servo.read("Present_Position")
    moving = sum(s.motion.velocity != 0.0 for s in servos.values())
    assert moving >= 5                                   # the arm was moving fast
    assert 0 < len(calls) <= seconds / STEP_S + 1      # one per step, not one per servo's step
    assert load.evaluations >= len(calls)


def test_a_bus_watchdog_in_a_lockstep_expires_at_its_own_moment():
    clock = ManualClock()
    calibration, servos, _ = arm_rig(WX250S, clock)
    elbow = servos[4]
    elbow.write("Bus_Watchdog", 5)                     # 100 ms
    due = clock.now + 0.1
    send_goals(calibration, servos, 20.0)
    goals = {i: s.goal for i, s in servos.items()}
    clock.advance(0.4)
    servos[1].read("Present_Position")                 # another servo, past the due time
    assert elbow.watchdog_tripped_at == pytest.approx(due)
    assert elbow.goal != goals[4]                      # it stopped where it was at 100 ms
    assert abs(elbow.position - elbow.goal) < abs(goals[4] - elbow.goal)
    assert servos[1].goal == goals[1] and servos[1].watchdog_tripped_at is None


def test_ideal_servos_and_servos_without_an_arm_move_on_their_own():
    ideal = build_bus(from_pairs({"protocol": "feetech", "ids": "1,2,3", "physics": "0"}))
    bare = build_bus(from_pairs({"protocol": "dxl2", "ids": "1,2", "physics": "1"}))
    alone = SimServo(tables.STS3215, 1, motion_class=PhysicalMotion)
    for servo in [*ideal.servos, *bare.servos, alone]:
        assert servo.lockstep is None


def test_reads_closer_together_than_the_shortest_advance_lose_no_time():
    clock = ManualClock()
    calibration, servos, _ = arm_rig(SO101, clock)
    send_goals(calibration, servos, 20.0)
    for _ in range(200):                               # 40 µs apart: within one advance
        clock.advance(MIN_ADVANCE_S * 0.4)
        servos[2].read("Present_Position")
        assert clock.now - MIN_ADVANCE_S < servos[5].time_s <= clock.now
    clock.advance(MIN_ADVANCE_S)
    servos[2].read("Present_Position")
    assert all(s.time_s == clock.now for s in servos.values())
    assert servos[2].moving                            # 8 ms of the move went by
