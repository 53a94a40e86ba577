"""The X-series Secondary ID (ROBOTIS e-Manual, X series control table, "Secondary(Shadow) ID"
(12)), driven by the unmodified dynamixel-sdk over sim:// and by the mock bus: a servo whose
Secondary_ID is N carries out what is addressed to N (RAM only) and never replies to it."""

from __future__ import annotations

import time

import dynamixel_sdk as sdk
import pytest

from servokin import servos as tables
from servokin.sim import SimBus
from servokin.sim.mockbus import MockBus
from servokin.sim.options import OptionError, from_pairs
from servokin.sim.servo import SimServo

from .conftest import dxl

OK, TIMEOUT = sdk.COMM_SUCCESS, sdk.COMM_RX_TIMEOUT
ADDR = {name: reg.address for name, reg in tables.XM430_W350.registers.items()}
# servo 2 and servo 3 on one shaft, 3 following 2 in Reverse mode (Interbotix's shoulder)
PAIR = ("sim://?protocol=dxl2&ids=2,3&model=XM430-W350&position=1000"
        "&secondary-id=3:2&drive-mode=3:1")


@pytest.fixture
def pair(short_timeouts):
    port, packet = dxl(PAIR)
    bus = port.ser.sim_bus
    return bus, port, packet


def test_the_second_servo_starts_set_up_and_reads_the_position_given(pair):
    bus, port, packet = pair
    assert bus.servo(3).read("Secondary_ID") == 2 and bus.servo(3).read("Drive_Mode") == 1
    assert bus.servo(2).read("Secondary_ID") == 255
    assert packet.read4ByteTxRx(port, 2, ADDR["Present_Position"]) == (1000, OK, 0)
    assert packet.read4ByteTxRx(port, 3, ADDR["Present_Position"]) == (1000, OK, 0)


def test_a_write_to_the_joints_id_reaches_both_and_only_one_replies(pair):
    bus, port, packet = pair
    assert packet.write1ByteTxRx(port, 2, ADDR["Torque_Enable"], 1) == (OK, 0)
    assert bus.servo(2).torque and bus.servo(3).torque
    assert bus.counts["collision"] == 0       # the second servo sent nothing
    assert packet.write1ByteTxRx(port, 2, ADDR["LED"], 1) == (OK, 0)
    assert bus.servo(3).read("LED") == 1


def test_reads_and_pings_through_the_secondary_id_get_only_the_joints_servo(pair):
    bus, port, packet = pair
    bus.servo(3).poke("LED", 1)
    assert packet.read1ByteTxRx(port, 2, ADDR["LED"]) == (0, OK, 0)    # servo 2's own LED
    assert packet.ping(port, 2) == (1020, OK, 0)
    assert bus.counts["collision"] == 0
    assert packet.read1ByteTxRx(port, 3, ADDR["LED"]) == (1, OK, 0)    # at its own id


def test_a_sync_write_of_goals_moves_both_the_mirrored_one_the_other_way(pair):
    bus, port, packet = pair
    packet.write1ByteTxRx(port, 2, ADDR["Torque_Enable"], 1)
    group = sdk.GroupSyncWrite(port, packet, ADDR["Goal_Position"], 4)
    group.addParam(2, list((1500).to_bytes(4, "little")))
    assert group.txPacket() == OK
    first, second = bus.servo(2), bus.servo(3)
    assert first.goal == second.goal == 1500
    deadline = time.monotonic() + 3.0              # 500 ticks at the XM430's 46 rpm: ~0.2 s
    while (first.moving or second.moving) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert first.position == second.position == 1500
    # the same reading, the shafts turned opposite ways (Reverse mode mirrors the count)
    assert first.shaft_ticks + second.shaft_ticks == pytest.approx(4096)


def test_the_eeprom_cannot_be_changed_through_the_secondary_id(pair):
    bus, port, packet = pair
    assert packet.write4ByteTxRx(port, 2, ADDR["Max_Position_Limit"], 3000) == (OK, 0)
    assert bus.servo(2).read("Max_Position_Limit") == 3000
    assert bus.servo(3).read("Max_Position_Limit") == 4095
    assert packet.write4ByteTxRx(port, 3, ADDR["Max_Position_Limit"], 3000) == (OK, 0)
    assert bus.servo(3).read("Max_Position_Limit") == 3000         # at its own id it can


def test_registered_writes_and_the_action_reach_it_too(pair):
    bus, port, packet = pair
    data = [1]
    assert packet.regWriteTxRx(port, 2, ADDR["LED"], 1, data) == (OK, 0)
    assert bus.servo(3).read("LED") == 0
    assert packet.action(port, 2) == OK
    packet.readRx(port, 2, 0)                                # the unicast Action's status
    assert bus.servo(2).read("LED") == 1 and bus.servo(3).read("LED") == 1


def test_a_bulk_write_entry_for_the_id_reaches_it():
    port, packet = dxl(PAIR)
    bus = port.ser.sim_bus
    group = sdk.GroupBulkWrite(port, packet)
    group.addParam(2, ADDR["LED"], 1, [1])
    assert group.txPacket() == OK
    assert bus.servo(3).read("LED") == 1


def test_its_own_id_comes_first_and_253_and_up_turn_it_off(short_timeouts):
    # servo 2 follows 5, and servo 5 is there: an instruction to 5 is answered by servo 5
    port, packet = dxl("sim://?protocol=dxl2&ids=2,5&model=XM430-W350&secondary-id=2:5")
    bus = port.ser.sim_bus
    assert packet.write1ByteTxRx(port, 5, ADDR["LED"], 1) == (OK, 0)
    assert bus.servo(2).read("LED") == 1 and bus.counts["collision"] == 0
    # nobody at the id: the followers act, nobody replies
    port, packet = dxl("sim://?protocol=dxl2&ids=2,3&model=XM430-W350&secondary-id=2:9,3:9")
    bus = port.ser.sim_bus
    assert packet.write1ByteTxRx(port, 9, ADDR["LED"], 1)[0] == TIMEOUT
    assert bus.servo(2).read("LED") == bus.servo(3).read("LED") == 1
    port, packet = dxl("sim://?protocol=dxl2&ids=2,3&model=XM430-W350&secondary-id=3:253")
    bus = port.ser.sim_bus
    packet.write1ByteTxRx(port, 2, ADDR["LED"], 1)
    assert bus.servo(3).read("LED") == 0


def test_the_mock_bus_follows_the_same_rules():
    second = SimServo(tables.XM430_W350, 3, baud=1_000_000, position=1000)
    second.poke("Secondary_ID", 2)
    sim = SimBus("dxl2", [SimServo(tables.XM430_W350, 2, baud=1_000_000, position=1000),
                          second])
    bus = MockBus(protocol="dxl2", sim_bus=sim, models={2: "XM430-W350", 3: "XM430-W350"})
    bus.open()
    bus.write(2, "Torque_Enable", 1)
    assert second.torque
    bus.write_goals({2: 1200})
    assert second.goal == 1200
    bus.set_torque([2], False)
    bus.write(2, "Max_Position_Limit", 3000)
    assert sim.servo(2).read("Max_Position_Limit") == 3000
    assert second.read("Max_Position_Limit") == 4095
    bus.reg_write(2, "LED", 1)
    bus.action(2)
    assert second.read("LED") == 1


@pytest.mark.parametrize("query,words", [
    ("ids=2,3&secondary-id=4:2", "secondary-id: no servo at id 4"),
    ("ids=2,3&secondary-id=3:300", "secondary-id: 300 is not a Secondary_ID"),
    ("ids=2,3&secondary-id=3", "expected ID:VALUE pairs"),
    ("ids=2,3&drive-mode=3:99", "drive-mode: 99 is not a Drive_Mode"),
])
def test_bad_register_options_name_the_option(query, words):
    pairs = dict(part.split("=", 1) for part in query.split("&"))
    with pytest.raises(OptionError, match=words):
        from_pairs(pairs)
