"""Feetech Operating Mode (STS3215 register 33): a mode write through the raw bytes, the
unmodified scservo_sdk and the pty never kills the simulator, and wheel mode (mode 1,
constant speed) turns as the Feetech SMS/STS memory table says."""

from __future__ import annotations

import sys
import time

import pytest
import scservo_sdk as ssdk
import serial

import servokin.sim  # noqa: F401  (registers the sim:// handler)
from servokin import servos as tables
from servokin.sim import ManualClock, SimServo

from .conftest import scs

STS = {name: reg.address for name, reg in tables.STS3215.registers.items()}
MODE_WHEEL = bytes.fromhex("FF FF 01 04 03 21 01 D5")      # write Mode (33) = 1 to id 1
OK_STATUS = bytes.fromhex("FF FF 01 02 00 FC")


def _read_exactly(port, count: int, timeout_s: float = 2.0) -> bytes:
    data = b""
    deadline = time.monotonic() + timeout_s
    while len(data) < count and time.monotonic() < deadline:
        data += port.read(count - len(data))
    return data


def test_mode_write_in_raw_bytes_is_answered_and_applied():
    port = serial.serial_for_url("sim://?protocol=feetech", 1_000_000, timeout=0)
    port.write(MODE_WHEEL)
    assert _read_exactly(port, 6) == OK_STATUS
    servo = port.sim_bus.servo(1)
    assert servo.read("Operating_Mode") == 1 and servo.mode == "velocity"
    # and the bus goes on answering
    port.write(bytes.fromhex("FF FF 01 02 01 FB"))
    assert _read_exactly(port, 6) == OK_STATUS


def test_mode_write_through_the_sdk_then_wheel_mode_turns():
    port, packet = scs("sim://?protocol=feetech")
    servo = port.ser.sim_bus.servo(1)
    assert packet.write1ByteTxRx(port, 1, STS["Operating_Mode"], 1) == (ssdk.COMM_SUCCESS, 0)
    assert packet.write2ByteTxRx(port, 1, STS["Goal_Speed"], ssdk.SCS_TOSCS(-800, 15)) == (0, 0)
    assert packet.write1ByteTxRx(port, 1, STS["Torque_Enable"], 1) == (0, 0)
    time.sleep(0.05)
    raw, result, _ = packet.read2ByteTxRx(port, 1, STS["Present_Velocity"])
    assert result == ssdk.COMM_SUCCESS and ssdk.SCS_TOHOST(raw, 15) == -800
    assert servo.velocity_ticks_s == pytest.approx(-800)
    # every mode the table lists is taken, and the other registers stay untouched
    for mode in (2, 3, 0):
        assert packet.write1ByteTxRx(port, 1, STS["Operating_Mode"], mode) == (0, 0)
        assert servo.read("Operating_Mode") == mode
    assert servo.read("Goal_Speed") == -800


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux pseudo-terminals")
def test_mode_write_through_the_pty_keeps_sim_port_alive():
    from .test_pty import sim_port

    with sim_port("--protocol", "feetech", "--ids", "1") as (proc, path):
        port = serial.Serial(path, 1_000_000, timeout=0)
        port.write(MODE_WHEEL)
        assert _read_exactly(port, 6) == OK_STATUS
        port.write(bytes.fromhex("FF FF 01 02 01 FB"))
        assert _read_exactly(port, 6) == OK_STATUS
        port.close()
        assert proc.poll() is None, proc.stderr.read()


def wheel_servo(**kw) -> tuple[SimServo, ManualClock]:
    clock = ManualClock()
    servo = SimServo(tables.STS3215, 1, clock=clock, position=1000, **kw)
    servo.write("Operating_Mode", 1)
    servo.write("Torque_Enable", 1)
    return servo, clock


def test_wheel_mode_speed_direction_and_single_turn_position():
    servo, clock = wheel_servo()
    servo.write("Goal_Speed", 1000)                     # steps/s
    clock.advance(0.5)
    assert servo.read("Present_Position") == 1500
    assert servo.read("Present_Velocity") == 1000 and servo.read("Moving") == 1
    clock.advance(3.0)                                  # 4500 steps: past one turn
    assert servo.read("Present_Position") == (1000 + 3500) % 4096
    servo.write("Goal_Speed", -500)                     # bit 15: the other way
    clock.advance(1.0)
    assert servo.read("Present_Position") == (4500 - 500) % 4096
    assert servo.read("Present_Velocity") == -500
    servo.write("Goal_Speed", 0)
    clock.advance(1.0)
    assert servo.read("Present_Velocity") == 0 and servo.read("Moving") == 0


def test_wheel_mode_ramps_with_acceleration_and_stops_without_torque():
    servo, clock = wheel_servo()
    servo.write("Acceleration", 10)                     # 10 x 100 steps/s^2
    servo.write("Goal_Speed", 1000)
    clock.advance(0.5)                                  # halfway up the ramp
    assert servo.read("Present_Velocity") == 500
    assert servo.read("Present_Position") == 1000 + round(0.5 * 1000 * 0.5 ** 2)
    clock.advance(1.0)
    assert servo.read("Present_Velocity") == 1000
    servo.write("Torque_Enable", 0)
    still = servo.read("Present_Position")
    clock.advance(1.0)
    assert servo.read("Present_Position") == still


def test_wheel_speed_is_capped_at_the_no_load_speed():
    servo, clock = wheel_servo()
    servo.write("Goal_Speed", 30000)
    clock.advance(0.1)
    assert servo.velocity_ticks_s == pytest.approx(tables.STS3215.max_speed_ticks_s)


def test_back_to_position_mode_drives_to_the_goal():
    servo, clock = wheel_servo()
    servo.write("Goal_Speed", 1000)
    clock.advance(0.2)
    servo.write("Operating_Mode", 0)
    servo.write("Goal_Position", 3000)
    clock.advance(5.0)
    assert servo.read("Present_Position") == 3000 and servo.read("Moving") == 0
