"""Indirect Address / Indirect Data on the X series (ROBOTIS e-Manual, XL430-W250 and
XL330-M288, "Indirect Address, Indirect Data"): Indirect Data N reads and writes the item at
the address Indirect Address N holds, through the raw bytes and through the unmodified
dynamixel_sdk in the pattern of its indirect-address example."""

from __future__ import annotations

import time

import dynamixel_sdk as dsdk
import pytest
import serial

import servokin.sim  # noqa: F401
from servokin import servos as tables
from servokin.sim.framing import extract_p2, p2_packet

from .conftest import dxl

MODELS = {"XL430-W250": (168, 224), "XL330-M288": (168, 208)}


def _transact(port, packet: bytes) -> bytes:
    """Send ``packet``; the first whole Protocol 2.0 packet that comes back."""
    port.reset_input_buffer()
    port.write(packet)
    received = bytearray()
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        received += port.read(64)
        found = extract_p2(bytearray(received))
        if found:
            return found[0].raw
    raise AssertionError(f"no reply to {packet.hex()}")


def _status_params(reply: bytes) -> tuple[int, bytes]:
    packet = extract_p2(bytearray(reply))[0]
    assert packet.instruction == 0x55
    return packet.params[0], packet.params[1:]


@pytest.mark.parametrize("name", list(MODELS))
def test_raw_bytes_read_present_position_through_indirect_data(name):
    address_1, data_1 = MODELS[name]
    port = serial.serial_for_url(f"sim://?protocol=dxl2&model={name}&position=1234",
                                  1_000_000, timeout=0)
    for i, target in enumerate((132, 133, 134, 135)):
        body = bytes((0x03,)) + (address_1 + 2 * i).to_bytes(2, "little") + target.to_bytes(2, "little")
        assert _status_params(_transact(port, p2_packet(1, body))) == (0, b"")
    read = bytes((0x02,)) + data_1.to_bytes(2, "little") + (4).to_bytes(2, "little")
    error, data = _status_params(_transact(port, p2_packet(1, read)))
    assert error == 0 and int.from_bytes(data, "little") == 1234


@pytest.mark.parametrize("name", list(MODELS))
def test_writes_through_indirect_data_reach_the_target(name):
    address_1, data_1 = MODELS[name]
    port, packet = dxl(f"sim://?protocol=dxl2&model={name}")
    servo = port.ser.sim_bus.servo(1)
    assert packet.write2ByteTxRx(port, 1, address_1, 65) == (0, 0)        # -> LED
    assert packet.write1ByteTxRx(port, 1, data_1, 1) == (0, 0)
    assert servo.read("LED") == 1
    assert packet.read1ByteTxRx(port, 1, data_1) == (1, 0, 0)
    # a target the servo refuses: the error comes back and nothing changes
    assert packet.write2ByteTxRx(port, 1, address_1 + 2, 122) == (0, 0)   # -> Moving (R)
    assert packet.write1ByteTxRx(port, 1, data_1 + 1, 1) == (0, 7)        # Access Error
    # an address outside 64..(the last indirect data) is refused like any bad value
    assert packet.write2ByteTxRx(port, 1, address_1, 7) == (0, 4)         # Data Range Error


def test_the_sdk_indirect_example_pattern_finishes():
    """As the dynamixel_sdk example does: goal position and LED written, present position and
    Moving read, both through indirect data with group sync write/read, until it arrives."""
    port, packet = dxl("sim://?protocol=dxl2&ids=1&position=2048")
    servo = port.ser.sim_bus.servo(1)
    write_targets = (116, 117, 118, 119, 65)
    read_targets = (132, 133, 134, 135, 122)
    for i, target in enumerate(write_targets + read_targets):
        assert packet.write2ByteTxRx(port, 1, 168 + 2 * i, target) == (0, 0)
    assert packet.write1ByteTxRx(port, 1, 64, 1) == (0, 0)             # torque on
    writer = dsdk.GroupSyncWrite(port, packet, 224, 5)
    reader = dsdk.GroupSyncRead(port, packet, 229, 5)
    assert reader.addParam(1)
    for goal in (2348, 1900):
        writer.clearParam()
        writer.addParam(1, list(goal.to_bytes(4, "little")) + [1])
        assert writer.txPacket() == dsdk.COMM_SUCCESS
        deadline = time.monotonic() + 5.0
        while True:
            assert reader.txRxPacket() == dsdk.COMM_SUCCESS
            present = reader.getData(1, 229, 4)
            moving = reader.getData(1, 233, 1)
            if abs(goal - present) <= 20 and not moving:
                break
            assert time.monotonic() < deadline, (goal, present, moving)
            time.sleep(0.01)
        assert servo.goal == goal and servo.read("LED") == 1
        assert abs(servo.position - goal) <= 20


def test_indirect_links_are_per_model_table():
    """XL330-M288's Indirect Address may name addresses up to 227 only (its last data)."""
    reg = tables.XL330_M288.register("Indirect_Address_1")
    assert (reg.minimum, reg.maximum) == (64, 227)
    assert tables.XL430_W250.register("Indirect_Address_56").maximum == 661
