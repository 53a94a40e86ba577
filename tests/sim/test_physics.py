"""The simulated servo as its firmware runs it (servokin.sim.actuation): the STS3215 against
TheRobotStudio/SO-ARM100 issue 134's measurement, load and current from the torque, heating,
the overload protections of each family, backlash, the arm's weight on a bus, and that it all
reaches a client byte for byte through the vendor SDKs."""

from __future__ import annotations

import math

import pytest
import serial

from servokin import servos as tables
from servokin.calibration import load_calibration
from servokin.kinematics import load_arm
from servokin.sim import BUSES
from servokin.sim.actuation import PhysicalMotion
from servokin.sim.armload import ARMS, ArmLoad
from servokin.sim.options import OptionError, build_bus, from_pairs
from servokin.sim.servo import ManualClock, SimServo

ISSUE_134_NM = 1.5 * 9.80665 * 0.1 * math.sin(math.radians(45))      # 1.04 N·m


class Constant:
    """A load that pulls with the same torque wherever the shaft is (N·m toward fewer
    ticks: the servo pushes toward more to hold it)."""

    def __init__(self, nm: float) -> None:
        self.nm = nm

    def torque_nm(self, servo) -> float:
        return self.nm

    def stops(self, servo):
        return None


def servo_with_load(spec, nm: float, clock, *, volts: float | None = None,
                    position: float = 2048) -> SimServo:
    servo = SimServo(spec, 1, clock=clock, position=position, voltage=volts,
                     motion_class=PhysicalMotion)
    servo.motion.load = Constant(nm)
    return servo


def settle(servo, clock, seconds: float = 3.0) -> int:
    for _ in range(int(seconds / 0.01)):
        clock.advance(0.01)
        servo.position
    return servo.read("Present_Position")


def test_the_sts3215_holds_issue_134s_load_20_to_30_ticks_off_its_goal():
    clock = ManualClock()
    servo = servo_with_load(tables.STS3215_C018, ISSUE_134_NM, clock, volts=12.0)
    servo.write("Torque_Enable", 1)
    offsets = []
    for goal in (2200, 2100, 2300, 2048):       # up, down, up, down
        servo.write("Goal_Position", goal)
        offsets.append(goal - settle(servo, clock))
    assert all(20 <= off <= 30 for off in offsets), offsets
    # coming up against the load it ends further off than coming down with it (friction)
    assert offsets[0] > offsets[1] and offsets[2] > offsets[3]


def test_without_a_load_it_stops_within_a_tick_and_a_half():
    clock = ManualClock()
    servo = servo_with_load(tables.STS3215_C018, 0.0, clock, volts=12.0)
    servo.write("Torque_Enable", 1)
    for goal in (2300, 2000):
        servo.write("Goal_Position", goal)
        assert abs(goal - settle(servo, clock)) <= 2


def test_load_current_and_heat_follow_the_torque():
    clock = ManualClock()
    servo = servo_with_load(tables.STS3215_C018, ISSUE_134_NM, clock, volts=12.0)
    servo.write("Torque_Enable", 1)
    servo.write("Goal_Position", 2300)
    settle(servo, clock)
    load = servo.read("Present_Load")               # 0.1 % of duty, toward more ticks
    stall = tables.STS3215_C018.actuator.stall_torque_at(12.0)
    held = load / 1000.0 * stall
    assert 0.7 * ISSUE_134_NM < held < 1.3 * ISSUE_134_NM
    amps = servo.read("Present_Current") * 0.0065
    assert amps == pytest.approx(2.7 * held / stall, rel=0.05)
    start = servo.read("Present_Temperature")
    settle(servo, clock, 600.0)                     # ten minutes holding it
    warm = servo.read("Present_Temperature")
    # issue 134: +15 C after 10 min at the current the load itself draws; a shaft that came
    # up against the load holds friction's share too, and warms more
    assert 10 <= warm - start <= 25
    servo.write("Torque_Enable", 0)
    settle(servo, clock, 900.0)
    assert servo.read("Present_Temperature") < warm - 5          # cools at rest


def test_an_sts3215_past_its_overload_torque_protects_itself_and_gives_way():
    clock = ManualClock()
    stall = tables.STS3215_C018.actuator.stall_torque_at(12.0)
    servo = servo_with_load(tables.STS3215_C018, 0.9 * stall, clock, volts=12.0)
    servo.write("Torque_Enable", 1)
    servo.write("Goal_Position", 2100)
    settle(servo, clock, 1.0)
    assert servo.faults == ()                       # 90 % of stall: held, the timer runs
    held = servo.position
    settle(servo, clock, 1.5)                       # Protection_Time 200 x 10 ms = 2 s
    assert "overload" in servo.faults
    assert servo.read("Hardware_Error_Status") & 0x20
    assert servo.torque                             # the output drops to 20 %, not off
    assert servo.position < held - 100              # and the load takes the shaft down
    assert abs(servo.read("Present_Load")) <= 200
    servo.write("Torque_Enable", 0)                 # switching the torque ends it
    assert servo.faults == ()


def test_an_x_series_servo_held_past_its_stall_torque_shuts_down():
    clock = ManualClock()
    servo = servo_with_load(tables.XL430_W250, 1.2 * 1.4, clock)   # 11.1 V: 1.4 N·m stall
    servo.write("Torque_Enable", 1)
    servo.write("Goal_Position", 2200)
    settle(servo, clock, 0.5)
    assert servo.faults == ()
    settle(servo, clock, 1.0)                       # saturated for the overload time
    assert servo.faults == ("overload",) and not servo.torque       # Shutdown bit 5
    assert servo.read("Hardware_Error_Status") == 0x20
    servo.write("Torque_Enable", 1)
    assert not servo.torque                         # until a reboot
    servo.reboot()
    assert servo.faults == ()


def test_the_x_series_steady_state_error_follows_its_gains():
    clock = ManualClock()
    servo = servo_with_load(tables.XL430_W250, 0.5, clock)
    servo.write("Torque_Enable", 1)
    servo.write("Goal_Position", 2148)
    off = 2148 - settle(servo, clock)
    # P = 640: 5 PWM of 885 per pulse of error; 0.5 N·m of 1.4 N·m stall wants ~63 pulses
    assert 55 <= off <= 72
    servo.write("Torque_Enable", 0)
    servo.write("Position_P_Gain", 1280)            # twice the gain: half the error
    servo.write("Torque_Enable", 1)
    servo.write("Goal_Position", 2300)
    assert 25 <= 2300 - settle(servo, clock) <= 38
    servo.write("Position_I_Gain", 500)              # an integral removes it
    assert abs(2300 - settle(servo, clock, 8.0)) <= 2


def test_backlash_moves_the_reading_when_the_load_turns():
    clock = ManualClock()
    servo = servo_with_load(tables.STS3215_C018, 0.0, clock, volts=12.0)
    servo.write("Torque_Enable", 1)
    servo.motion.load = Constant(0.3)
    low = settle(servo, clock)
    servo.motion.load = Constant(-0.3)
    high = settle(servo, clock)
    play = tables.STS3215_C018.actuator.backlash_deg * 4096 / 360
    assert high - low > play                        # the play plus both sags


def test_physics_is_deterministic():
    readings = []
    for _ in range(2):
        clock = ManualClock()
        servo = servo_with_load(tables.STS3215, 0.6, clock)
        servo.write("Torque_Enable", 1)
        servo.write("Goal_Position", 2500)
        seen = []
        for _ in range(150):
            clock.advance(0.013)
            seen.append(servo.read_bytes(56, 15))
        readings.append(seen)
    assert readings[0] == readings[1]


@pytest.fixture(scope="module")
def so101():
    arm = load_arm("calibration/so101-arm.toml")
    return arm, load_calibration("calibration/so101-arm-sts3215.toml", arm)


def test_the_arm_load_is_its_gravity_at_the_servos_positions(so101):
    arm, calibration = so101
    pose = (20.0, -35.0, 40.0, 25.0, 10.0, 5.0)
    ticks = calibration.angles_to_ticks(pose)[0]
    servos = [SimServo(tables.model(j.model), j.servo_id, position=ticks[j.servo_id],
                       motion_class=PhysicalMotion, clock=ManualClock())
              for j in calibration.joints]
    load = ArmLoad(arm, calibration, 0.1)
    load.attach(servos)
    expected = arm.gravity_torques(load.pose_rad(), 0.1)
    for servo, torque in zip(servos, expected):
        assert load.torque_nm(servo) == pytest.approx(torque)   # direction 1, 1:1 gears
    low, high = load.stops(servos[1])
    joint = calibration.joint("shoulder_lift")
    assert low == pytest.approx(joint.zero_tick + arm.limits_deg[1][0] * joint.ticks_per_deg)
    assert high == pytest.approx(joint.zero_tick + arm.limits_deg[1][1] * joint.ticks_per_deg)


def test_url_options_physics_payload_and_arm(so101):
    arm, calibration = so101
    name = ARMS.register(arm, calibration)
    url_ideal = build_bus(from_pairs({"protocol": "feetech", "ids": "1,2,3,4,5,6"}))
    assert not any(isinstance(s.motion, PhysicalMotion) for s in url_ideal.servos)
    heavy = build_bus(from_pairs({"protocol": "feetech", "ids": "1,2,3,4,5,6", "arm": name,
                                  "payload": "0.2"}))
    assert all(isinstance(s.motion, PhysicalMotion) for s in heavy.servos)
    assert heavy.servos[0].motion.load.payload_kg == 0.2
    off = build_bus(from_pairs({"protocol": "feetech", "ids": "1,2,3,4,5,6", "arm": name,
                                "physics": "0"}))
    assert not any(isinstance(s.motion, PhysicalMotion) for s in off.servos)
    bare = build_bus(from_pairs({"protocol": "dxl2", "physics": "1"}))      # no arm, no load
    assert all(isinstance(s.motion, PhysicalMotion) for s in bare.servos)
    with pytest.raises(OptionError, match="arm: no arm"):
        from_pairs({"protocol": "dxl2", "arm": "nobody"})
    with pytest.raises(OptionError, match="payload: a payload needs the arm"):
        build_bus(from_pairs({"protocol": "dxl2", "payload": "0.5"}))
    with pytest.raises(OptionError, match="physics"):
        from_pairs({"protocol": "dxl2", "physics": "maybe"})


def test_a_sagging_servo_reads_the_same_through_the_vendor_sdk():
    ssdk = pytest.importorskip("scservo_sdk")
    from servokin.sim.bus import SimBus

    from .conftest import scs

    clock = ManualClock()
    servo = servo_with_load(tables.STS3215, 0.8, clock)
    BUSES.add("physics-sdk", SimBus("feetech", [servo]))
    try:
        port, packet = scs("sim://physics-sdk")
        assert packet.write1ByteTxRx(port, 1, 40, 1) == (ssdk.COMM_SUCCESS, 0)
        assert packet.write2ByteTxRx(port, 1, 42, 2300) == (ssdk.COMM_SUCCESS, 0)
        settle(servo, clock)
        position, result, error = packet.read2ByteTxRx(port, 1, 56)
        load, _, _ = packet.read2ByteTxRx(port, 1, 60)
        assert result == ssdk.COMM_SUCCESS and error == 0
        assert position == servo.read("Present_Position") < 2300 - 20
        raw = servo.spec.register("Present_Load").encode(servo.read("Present_Load"))
        assert load == int.from_bytes(raw, "little") and load & 0x3FF > 200
    finally:
        BUSES.remove("physics-sdk")


def test_every_servo_model_has_its_actuator_figures():
    # physics needs a model's stall torque; one without (the XM540-W270, added after the
    # physics round) moved as an ideal servo and was left out of the controller's load model
    from servokin import servos

    missing = [name for name, spec in servos.MODELS.items() if spec.actuator is None]
    assert missing == []
