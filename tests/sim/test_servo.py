"""The servo model without bytes: the API the mock bus uses, motion over time, the rules."""

from __future__ import annotations

import pytest

from servokin import servos as tables
from servokin.sim import ManualClock, Refused, SimServo


def xl430(servo_id=1, **kw):
    kw.setdefault("baud", 1_000_000)
    return SimServo(tables.XL430_W250, servo_id, **kw)


def test_power_on_state():
    servo = xl430(4, position=1000)
    assert servo.id == 4 and servo.baud == 1_000_000
    assert servo.read("Model_Number") == 1060
    assert servo.read("Present_Position") == 1000
    assert servo.read("Goal_Position") == 1000          # no jump when torque comes on
    assert servo.read("Torque_Enable") == 0
    assert servo.read("Present_Voltage") == 111         # nominal 11.1 V in 0.1 V
    assert not servo.faults


def test_factory_baud_when_none_given():
    assert SimServo(tables.XL430_W250, 1).baud == 57600
    assert SimServo(tables.AX_12A, 1).baud == 1_000_000
    assert SimServo(tables.STS3215, 1).baud == 1_000_000


def test_a_write_changes_later_reads():
    servo = xl430()
    servo.write("LED", 1)
    servo.write("Profile_Velocity", 100)
    assert servo.read("LED") == 1 and servo.read("Profile_Velocity") == 100
    raw = servo.read_bytes(112, 4)
    assert raw == (100).to_bytes(4, "little")


def test_motion_follows_the_clock_at_the_model_speed():
    clock = ManualClock()
    servo = xl430(clock=clock, position=0)
    servo.write("Torque_Enable", 1)
    servo.write("Goal_Position", 4000)
    assert servo.read("Moving") == 1                    # moving before any time has passed
    clock.advance(0.5)
    expected = tables.XL430_W250.max_speed_ticks_s * 0.5
    assert servo.read("Present_Position") == pytest.approx(expected, abs=1)
    assert servo.read("Moving") == 1
    assert servo.read("Present_Velocity") > 0
    assert servo.read("Present_Load") > 0
    clock.advance(5)
    assert servo.read("Present_Position") == 4000
    assert servo.read("Moving") == 0 and servo.read("Present_Velocity") == 0


def test_profile_velocity_and_acceleration():
    clock = ManualClock()
    servo = xl430(clock=clock, position=0)
    servo.write("Profile_Velocity", 50)                 # 50 x 0.229 rpm
    servo.write("Torque_Enable", 1)
    servo.write("Goal_Position", 4095)
    clock.advance(1.0)
    ticks_s = 50 * 0.229 / 60 * 4096
    assert servo.read("Present_Position") == pytest.approx(ticks_s, abs=2)
    assert servo.read("Present_Velocity") == 50

    accel = xl430(clock=clock, position=0)
    accel.write("Profile_Acceleration", 10)             # 10 x 214.577 rev/min^2
    accel.write("Torque_Enable", 1)
    accel.write("Goal_Position", 4095)
    clock.advance(0.1)
    a = 10 * 214.577 / 3600 * 4096                      # ticks/s^2
    assert accel.read("Present_Position") == pytest.approx(a * 0.1 ** 2 / 2, rel=0.1)
    clock.advance(10)
    assert accel.read("Present_Position") == 4095


def test_time_based_profile():
    clock = ManualClock()
    servo = xl430(clock=clock, position=0)
    servo.write("Drive_Mode", 4)
    servo.write("Profile_Velocity", 2000)               # the move takes 2000 ms
    servo.write("Torque_Enable", 1)
    servo.write("Goal_Position", 1000)
    clock.advance(1.0)
    assert servo.read("Present_Position") == pytest.approx(500, abs=2)
    clock.advance(1.01)
    assert servo.read("Present_Position") == 1000


def test_feetech_speed_and_ax_speed():
    clock = ManualClock()
    sts = SimServo(tables.STS3215, 1, clock=clock, position=0)
    sts.write("Torque_Enable", 1)
    sts.write("Goal_Speed", 1000)                       # steps/s
    sts.write("Goal_Position", 4000)
    clock.advance(1.0)
    assert sts.read("Present_Position") == pytest.approx(1000, abs=1)
    ax = SimServo(tables.AX_12A, 1, clock=clock, position=0)
    ax.write("Moving_Speed", 100)                       # 100 x 0.111 rpm
    ax.write("Torque_Enable", 1)
    ax.write("Goal_Position", 1000)
    clock.advance(1.0)
    assert ax.read("Present_Position") == pytest.approx(100 * 0.111 / 60 * 1228.8, abs=1)


def test_torque_off_holds_still_and_a_hand_can_move_it():
    clock = ManualClock()
    servo = xl430(clock=clock)
    servo.write("Goal_Position", 3000)                  # torque off: no motion
    clock.advance(1)
    assert servo.read("Present_Position") == 2048
    servo.set_position(1500)
    assert servo.read("Present_Position") == 1500
    servo.write("Torque_Enable", 1)
    with pytest.raises(RuntimeError, match="torque is on"):
        servo.set_position(100)


def test_torque_on_drives_to_the_goal_register_as_it_stands():
    # the classic jump: the arm was moved by hand, torque on goes back to the old goal
    clock = ManualClock()
    servo = xl430(clock=clock, position=2048)
    servo.set_position(1000)
    servo.write("Torque_Enable", 1)
    clock.advance(2)
    assert servo.read("Present_Position") == 2048


def test_eeprom_locked_while_torque_on_x_series():
    servo = xl430()
    servo.write("Torque_Enable", 1)
    with pytest.raises(Refused) as refused:
        servo.write("ID", 7)
    assert refused.value.reason == "access"
    assert servo.id == 1
    servo.write("Torque_Enable", 0)
    servo.write("ID", 7)
    assert servo.id == 7


def test_refusals_of_the_x_series():
    servo = xl430()
    with pytest.raises(Refused, match="read-only") as r:
        servo.write("Present_Position", 5)
    assert r.value.reason == "access"
    with pytest.raises(Refused) as r:
        servo.write_bytes(116, b"\x00\x08")              # 2 bytes into a 4-byte item
    assert r.value.reason == "length"
    with pytest.raises(Refused) as r:
        servo.write("Operating_Mode", 2)
    assert r.value.reason == "range"
    servo.write("Max_Position_Limit", 3000)
    servo.write("Torque_Enable", 1)
    with pytest.raises(Refused) as r:
        servo.write("Goal_Position", 3500)
    assert r.value.reason == "limit"
    assert servo.read("Goal_Position") == 2048
    with pytest.raises(Refused):
        servo.read_bytes(660, 10)


def test_all_or_nothing_multi_item_write():
    servo = xl430()
    data = (5).to_bytes(4, "little") + (99999).to_bytes(4, "little")   # 108 ok, 112 too big
    with pytest.raises(Refused):
        servo.write_bytes(108, data)
    assert servo.read("Profile_Acceleration") == 0


def test_feetech_clamps_and_ax_refuses_goals_outside_limits():
    sts = SimServo(tables.STS3215, 1)
    sts.write("Max_Position_Limit", 3000)
    sts.write("Goal_Position", 3500)
    assert sts.read("Goal_Position") == 3000
    ax = SimServo(tables.AX_12A, 1)
    ax.write("Max_Position_Limit", 800)
    with pytest.raises(Refused) as r:
        ax.write("Goal_Position", 900)
    assert r.value.reason == "angle"


def test_ax_lock_refuses_eeprom_until_power_cycle():
    ax = SimServo(tables.AX_12A, 1)
    ax.write("Torque_Enable", 1)
    ax.write("ID", 2)                                   # no torque lock on AX
    ax.write("Lock", 1)
    with pytest.raises(Refused) as r:
        ax.write("ID", 3)
    assert r.value.reason == "locked"
    ax.power_cycle()
    ax.write("ID", 3)
    assert ax.id == 3


def test_feetech_lock_decides_what_survives_a_power_cycle():
    sts = SimServo(tables.STS3215, 1)
    assert sts.read("Lock") == 1
    sts.write("ID", 5)                                  # acts at once...
    assert sts.id == 5
    sts.power_cycle()                                   # ...but was not saved
    assert sts.id == 1
    sts.write("Lock", 0)
    sts.write("ID", 5)
    sts.power_cycle()
    assert sts.id == 5


def test_feetech_torque_128_makes_present_read_2048():
    sts = SimServo(tables.STS3215, 1, position=3000)
    sts.write("Torque_Enable", 128)
    assert sts.read("Present_Position") == 2048
    assert sts.read("Homing_Offset") == 952
    assert not sts.torque


def test_hardware_error_cuts_torque_and_reboot_clears_it():
    servo = xl430()
    servo.write("Torque_Enable", 1)
    servo.inject_fault("overload")
    assert servo.faults == ("overload",)
    assert servo.read("Hardware_Error_Status") == 0x20
    assert not servo.torque and servo.shut_down
    servo.write("Torque_Enable", 1)                     # forced off until a reboot
    assert servo.read("Torque_Enable") == 0
    servo.reboot()
    assert not servo.faults and not servo.shut_down
    servo.write("Torque_Enable", 1)
    assert servo.torque


def test_low_voltage_sets_the_bit_without_shutdown_by_default():
    servo = xl430()
    servo.write("Torque_Enable", 1)
    servo.set_voltage(5.0)                              # below Min_Voltage_Limit 6.0 V
    assert servo.faults == ("voltage",)
    assert servo.torque                                 # not in Shutdown (0x34)
    assert servo.read("Present_Voltage") == 50
    servo.set_voltage(11.1)
    assert not servo.faults


def test_overheating_latches_until_cool_and_rebooted():
    servo = xl430()
    servo.write("Torque_Enable", 1)
    servo.set_temperature(80)                           # above the 72 degree limit
    assert servo.faults == ("overheating",) and not servo.torque
    servo.reboot()
    assert servo.faults == ("overheating",)             # still hot
    servo.set_temperature(40)
    assert servo.faults == ("overheating",)             # latched
    servo.reboot()
    assert not servo.faults


def test_registered_write_and_action():
    servo = xl430()
    servo.reg_write(65, b"\x01")
    assert servo.read("LED") == 0 and servo.read("Registered_Instruction") == 1
    assert servo.action()
    assert servo.read("LED") == 1 and servo.read("Registered_Instruction") == 0
    assert not servo.action()


def test_factory_reset_and_reboot_keep_what_they_should():
    servo = xl430(9)
    servo.write("Return_Delay_Time", 0)
    servo.write("LED", 1)
    servo.reboot()
    assert servo.read("LED") == 0 and servo.read("Return_Delay_Time") == 0 and servo.id == 9
    servo.factory_reset(keep_id=True, keep_baud=True)
    assert servo.id == 9 and servo.baud == 1_000_000
    assert servo.read("Return_Delay_Time") == 250
    servo.factory_reset()
    assert servo.id == 1 and servo.baud == 57600


def test_variant_identity_is_what_the_image_holds():
    spec = tables.variant(tables.STS3215, model_number=2825, firmware=9)
    servo = SimServo(spec, 1)
    assert servo.read("Model_Number") == 2825 and servo.read("Firmware_Version") == 9


def test_velocity_mode_turns():
    clock = ManualClock()
    servo = xl430(clock=clock, position=0)
    servo.write("Operating_Mode", 1)
    servo.write("Goal_Velocity", 100)
    servo.write("Torque_Enable", 1)
    clock.advance(1)
    assert servo.read("Present_Position") == pytest.approx(100 * 0.229 / 60 * 4096, abs=1)


def test_power_cycle_brings_back_the_read_only_identity():
    servo = xl430()
    servo.poke("Model_Number", 5)
    servo.poke("Firmware_Version", 1)
    servo.power_cycle()
    assert servo.read("Model_Number") == 1060 and servo.read("Firmware_Version") == 46
