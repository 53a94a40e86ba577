"""The instructions the protocol documents define beyond read and write, as the documents
say: Feetech's parameter recovery (0x06), restart (0x08), parameter backup (0x09), reset
(0x0A) and position calibration (0x0B) ("FT-SCS Protocol", section 4); Feetech broadcast ping
with several servos; DYNAMIXEL Protocol 2.0 Control Table Backup (0x20). Sent as raw packets
through the unmodified SDKs' ports (neither SDK wraps them), replies read by the SDKs."""

from __future__ import annotations

import dynamixel_sdk as dsdk
import pytest
import scservo_sdk as ssdk

from servokin import servos as tables
from servokin.sim.framing import p1_packet, p2_packet

from .conftest import dxl, scs

STS = {name: reg.address for name, reg in tables.STS3215.registers.items()}


@pytest.fixture
def sts():
    port, packet = scs("sim://?protocol=feetech&ids=1&position=1000")
    return port.ser.sim_bus.servo(1), port, packet


def _send(port, packet, raw: bytes):
    port.ser.reset_input_buffer()
    port.ser.write(raw)
    return packet.rxPacket(port)


def test_parameter_recovery_restores_all_but_the_id(sts):
    servo, port, packet = sts
    assert packet.write1ByteTxRx(port, 1, STS["Lock"], 0) == (0, 0)
    assert packet.write2ByteTxRx(port, 1, STS["Min_Position_Limit"], 100) == (0, 0)
    assert packet.write1ByteTxRx(port, 1, STS["Temperature_Limit"], 50) == (0, 0)
    assert packet.write1ByteTxRx(port, 1, STS["ID"], 7) == (0, 0)
    # the document's example frame, at id 7: FF FF 07 02 06 F0 -> FF FF 07 02 00 F6
    reply, result = _send(port, packet, p1_packet(7, 0x06))
    assert result == ssdk.COMM_SUCCESS and reply == [0xFF, 0xFF, 7, 2, 0, 0xF6]
    assert servo.id == 7
    assert servo.read("Min_Position_Limit") == 0 and servo.read("Temperature_Limit") == 70
    servo.power_cycle()                         # unlocked: the recovery was persisted
    assert servo.id == 7 and servo.read("Temperature_Limit") == 70


def test_parameter_backup_is_what_recovery_restores(sts):
    servo, port, packet = sts
    assert packet.write1ByteTxRx(port, 1, STS["Lock"], 0) == (0, 0)
    assert packet.write1ByteTxRx(port, 1, STS["Temperature_Limit"], 60) == (0, 0)
    reply, result = _send(port, packet, bytes.fromhex("FF FF 01 02 09 F3"))   # the example
    assert result == 0 and reply == [0xFF, 0xFF, 1, 2, 0, 0xFC]
    assert packet.write1ByteTxRx(port, 1, STS["Temperature_Limit"], 45) == (0, 0)
    assert _send(port, packet, bytes.fromhex("FF FF 01 02 06 F6"))[1] == 0
    assert servo.read("Temperature_Limit") == 60


def test_a_backup_while_locked_keeps_nothing(sts):
    servo, port, packet = sts
    assert servo.read("Lock") == 1
    assert packet.write1ByteTxRx(port, 1, STS["Temperature_Limit"], 60) == (0, 0)
    assert _send(port, packet, p1_packet(1, 0x09))[1] == 0          # acknowledged
    assert not servo.has_backup
    assert _send(port, packet, p1_packet(1, 0x06))[1] == 0
    assert servo.read("Temperature_Limit") == 70                      # factory value


def test_restart_sends_no_status_and_clears_faults(sts, short_timeouts):
    servo, port, packet = sts
    servo.write("Torque_Enable", 1)
    servo.inject_fault("overload")
    assert _send(port, packet, bytes.fromhex("FF FF 01 02 08 F4"))[1] == ssdk.COMM_RX_TIMEOUT
    assert servo.faults == () and not servo.torque


def test_position_calibration_to_the_middle_and_to_a_value(sts):
    servo, port, packet = sts
    reply, result = _send(port, packet, bytes.fromhex("FF FF 01 02 0B F1"))   # the example
    assert result == 0 and reply == [0xFF, 0xFF, 1, 2, 0, 0xFC]
    assert packet.read2ByteTxRx(port, 1, STS["Present_Position"]) == (2048, 0, 0)
    reply, result = _send(port, packet, bytes.fromhex("FF FF 01 04 0B 00 04 EB"))  # to 1024
    assert result == 0
    assert packet.read2ByteTxRx(port, 1, STS["Present_Position"]) == (1024, 0, 0)
    assert servo.read("Homing_Offset") == 1000 - 1024


def test_reset_answers_and_keeps_a_single_turn_position(sts):
    servo, port, packet = sts
    reply, result = _send(port, packet, bytes.fromhex("FF FF 01 02 0A F2"))   # the example
    assert result == 0 and reply == [0xFF, 0xFF, 1, 2, 0, 0xFC]
    assert servo.position == 1000


def test_scs0009_has_no_position_calibration(short_timeouts):
    port, packet = scs("sim://?protocol=feetech&model=SCS0009&position=300")
    assert _send(port, packet, p1_packet(1, 0x0B))[1] == ssdk.COMM_RX_TIMEOUT
    assert port.ser.sim_bus.servo(1).position == 300


def test_feetech_broadcast_ping_collides_with_several_servos_and_works_with_one():
    """The document: "the broadcast PING instruction cannot be used when multiple servos are
    connected to the bus": they all answer at once, and what arrives fails its checksum."""
    port, packet = scs("sim://?protocol=feetech&ids=1,2,3")
    reply, result = _send(port, packet, p1_packet(0xFE, 0x01))
    assert result == ssdk.COMM_RX_CORRUPT
    assert port.ser.sim_bus.counts["collision"] == 1
    alone, alone_packet = scs("sim://?protocol=feetech&ids=9")
    reply, result = _send(alone, alone_packet, p1_packet(0xFE, 0x01))
    assert result == 0 and reply[2] == 9                # a lone servo tells its id


# -- DYNAMIXEL Protocol 2.0 Control Table Backup (0x20) --------------------------------------

def _backup(option: int) -> bytes:
    return p2_packet(1, bytes((0x20, option)) + b"CTRL")


def test_control_table_backup_and_restore():
    port, packet = dxl("sim://?protocol=dxl2&ids=1")
    servo = port.ser.sim_bus.servo(1)
    assert packet.read1ByteTxRx(port, 1, 147) == (0, 0, 0)            # Backup Ready
    assert packet.write1ByteTxRx(port, 1, 31, 60) == (0, 0)            # Temperature Limit
    port.ser.reset_input_buffer()
    port.ser.write(_backup(0x01))
    reply, result = packet.rxPacket(port, False)
    assert result == dsdk.COMM_SUCCESS and reply[8] == 0
    assert packet.read1ByteTxRx(port, 1, 147) == (1, 0, 0)
    assert packet.write1ByteTxRx(port, 1, 31, 50) == (0, 0)
    port.ser.reset_input_buffer()
    port.ser.write(_backup(0x02))
    reply, result = packet.rxPacket(port, False)
    assert result == 0 and reply[8] == 0
    assert servo.read("Temperature_Limit") == 60
    # with the torque on: Result Fail; with bad parameters: Data Range Error
    assert packet.write1ByteTxRx(port, 1, 64, 1) == (0, 0)
    port.ser.reset_input_buffer()
    port.ser.write(_backup(0x01))
    assert packet.rxPacket(port, False)[0][8] == 0x01
    port.ser.reset_input_buffer()
    port.ser.write(p2_packet(1, b"\x20\x01CTRX"))
    assert packet.rxPacket(port, False)[0][8] == 0x04


def test_models_without_backup_ready_do_not_know_the_instruction():
    port, packet = dxl("sim://?protocol=dxl2&model=MX-28(2.0)")
    port.ser.reset_input_buffer()
    port.ser.write(_backup(0x01))
    reply, result = packet.rxPacket(port, False)
    assert result == 0 and reply[8] == 0x02                            # Instruction Error
