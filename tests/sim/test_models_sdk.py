"""The servo models added as data, through the unmodified vendor SDKs on sim://: what each
answers to a ping, its datasheet defaults, and a move, asserted on the simulated servo.

Figures from the ROBOTIS e-Manual control tables (XL-320, XL330-M077-T, XM430-W350,
XM540-W270-T/R, MX-28(2.0), MX-64(2.0)) and the Feetech memory tables (STS3215 variants,
SCS0009)."""

from __future__ import annotations

import time

import dynamixel_sdk as dsdk
import pytest
import scservo_sdk as ssdk
from scservo_sdk import scservo_def

from servokin import servos as tables
from servokin.buses.factory import open_bus
from servokin.sim import BUSES

from .conftest import dxl, scs

P2_MODELS = {
    # name: (model number, datasheet items and their factory values)
    "XL-320": (350, {"Baud_Rate": 3, "Operating_Mode": 2, "Max_Voltage_Limit": 90,
                     "Shutdown": 3, "Position_P_Gain": 32, "Punch": 32}),
    "XL330-M077": (1190, {"Velocity_Limit": 1620, "Current_Limit": 1750,
                          "Velocity_I_Gain": 400, "Position_I_Gain": 400, "Shutdown": 53}),
    "XM430-W350": (1020, {"Current_Limit": 1193, "Temperature_Limit": 80,
                          "Max_Voltage_Limit": 160, "Min_Voltage_Limit": 95,
                          "Position_P_Gain": 800}),
    "XM540-W270": (1120, {"Current_Limit": 2047, "Velocity_Limit": 128,
                          "Temperature_Limit": 80, "Position_P_Gain": 800,
                          "Velocity_I_Gain": 1920, "External_Port_Mode_1": 3}),
    "MX-28(2.0)": (30, {"Velocity_Limit": 380, "Acceleration_Limit": 32767,
                        "Position_P_Gain": 850, "Velocity_I_Gain": 1920}),
    "MX-64(2.0)": (311, {"Velocity_Limit": 435, "Current_Limit": 1941,
                         "Acceleration_Limit": 32767}),
}


def _wait_until(condition, timeout_s: float = 5.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def _read(packet, port, servo_id, reg):
    read = {1: packet.read1ByteTxRx, 2: packet.read2ByteTxRx, 4: packet.read4ByteTxRx}
    value, result, error = read[reg.size](port, servo_id, reg.address)
    assert (result, error) == (0, 0), (reg.name, result, error)
    return value


@pytest.mark.parametrize("name", list(P2_MODELS))
def test_protocol_2_models_ping_defaults_and_move(name):
    number, defaults = P2_MODELS[name]
    spec = tables.model(name)
    baud = spec.baud_rate(spec.register("Baud_Rate").default)
    port, packet = dxl(f"sim://?protocol=dxl2&ids=1,2&model={name}&baud=factory", baud=baud)
    servo = port.ser.sim_bus.servo(2)
    assert packet.ping(port, 2) == (number, dsdk.COMM_SUCCESS, 0)
    found, result = packet.broadcastPing(port)
    assert result == dsdk.COMM_SUCCESS and found == {1: [number, spec.firmware],
                                                       2: [number, spec.firmware]}
    for item, value in defaults.items():
        assert _read(packet, port, 2, spec.register(item)) == value, item
    torque, goal = spec.register("Torque_Enable"), spec.register("Goal_Position")
    target = spec.center_tick + spec.positions // 20
    assert packet.write1ByteTxRx(port, 2, torque.address, 1) == (0, 0)
    write = packet.write2ByteTxRx if goal.size == 2 else packet.write4ByteTxRx
    assert write(port, 2, goal.address, target) == (0, 0)
    present = spec.register("Present_Position")
    _wait_until(lambda: _read(packet, port, 2, present) == target)
    assert servo.position == target and not servo.moving
    # a goal outside the position limits: Data Limit Error, as every Protocol 2.0 model
    limit = spec.register("Max_Position_Limit")
    limit_write = packet.write2ByteTxRx if limit.size == 2 else packet.write4ByteTxRx
    assert packet.write1ByteTxRx(port, 2, torque.address, 0) == (0, 0)
    assert limit_write(port, 2, limit.address, target) == (0, 0)
    assert packet.write1ByteTxRx(port, 2, torque.address, 1) == (0, 0)
    assert write(port, 2, goal.address, target + 10) == (0, 0x06)
    assert servo.goal == target


def test_xl320_wheel_mode_and_error_bits():
    spec = tables.XL_320
    port, packet = dxl("sim://?protocol=dxl2&model=XL-320")
    servo = port.ser.sim_bus.servo(1)
    reg = {name: r.address for name, r in spec.registers.items()}
    assert packet.write1ByteTxRx(port, 1, reg["Operating_Mode"], 1) == (0, 0)   # wheel
    assert packet.write1ByteTxRx(port, 1, reg["Torque_Enable"], 1) == (0, 0)
    assert packet.write2ByteTxRx(port, 1, reg["Moving_Speed"], 1024 + 300) == (0, 0)  # CW
    _wait_until(lambda: servo.velocity_ticks_s < 0)
    assert servo.velocity_ticks_s == pytest.approx(-spec.velocity_to_ticks_s(300))
    assert packet.write1ByteTxRx(port, 1, reg["LED"], 7) == (0, 0)              # white
    assert packet.write1ByteTxRx(port, 1, reg["LED"], 8) == (0, 0x04)           # range
    servo.inject_fault("overload")                                             # bit 0
    assert packet.read1ByteTxRx(port, 1, reg["Hardware_Error_Status"]) == (0x01, 0, 0x80)


@pytest.mark.parametrize("name", ["STS3215-C001", "STS3215-C018", "STS3215-C044",
                                  "STS3215-C046"])
def test_sts3215_variants_answer_as_the_real_ones(name):
    spec = tables.model(name)
    port, packet = scs(f"sim://?protocol=feetech&model={name}")
    assert packet.ping(port, 1) == (777, ssdk.COMM_SUCCESS, 0)
    assert packet.read1ByteTxRx(port, 1, 0) == (3, 0, 0)          # firmware 3.10
    assert packet.read1ByteTxRx(port, 1, 1) == (10, 0, 0)
    assert spec.table == tables.model(name).table
    assert [r.address for r in spec.table] == [r.address for r in tables.STS3215.table]


def test_sts3215_variants_differ_in_speed_and_voltage_only():
    base = tables.STS3215
    assert tables.STS3215_C018.nominal_voltage == 12.0
    assert tables.STS3215_C044.max_speed_rpm > base.max_speed_rpm
    assert tables.STS3215_C046.max_speed_rpm > tables.STS3215_C044.max_speed_rpm
    assert tables.model_by_number(777, "feetech") is base


@pytest.fixture
def scs_end_restored():
    before = scservo_def.SCS_END
    yield
    scservo_def.SCS_SETEND(before)


def test_scs0009_is_big_endian_through_the_sdk(scs_end_restored):
    import scservo_sdk

    from servokin.buses import ports

    port = ports.feetech_port_handler("sim://?protocol=feetech&model=SCS0009&position=300")
    assert port.setBaudRate(1_000_000)
    packet = scservo_sdk.PacketHandler(1)                       # SCS_END = 1: big-endian
    servo = port.ser.sim_bus.servo(1)
    spec = tables.SCS0009
    reg = {name: r.address for name, r in spec.registers.items()}
    assert packet.ping(port, 1) == (1284, ssdk.COMM_SUCCESS, 0)
    assert bytes(servo.memory[3:5]) == b"\x05\x04"              # high byte first
    assert packet.read2ByteTxRx(port, 1, reg["Present_Position"]) == (300, 0, 0)
    assert packet.read1ByteTxRx(port, 1, reg["Byte_Order"]) == (1, 0, 0)
    assert packet.write1ByteTxRx(port, 1, reg["Torque_Enable"], 1) == (0, 0)
    assert packet.write2ByteTxRx(port, 1, reg["Goal_Position"], 700) == (0, 0)
    assert servo.goal == 700 and bytes(servo.memory[42:44]) == b"\x02\xbc"
    _wait_until(lambda: packet.read2ByteTxRx(port, 1, reg["Present_Position"])[0] == 700)
    # the Lock item sits at 48 on SCS (55 on STS)
    assert packet.write1ByteTxRx(port, 1, reg["Lock"], 0) == (0, 0)
    assert servo.read("Lock") == 0


def test_the_driver_sets_the_byte_order_per_model(scs_end_restored):
    """One servokin FeetechBus with an STS3215 and an SCS0009: each is read in its own byte
    order, whatever the SDK's process-wide SCS_END was before."""
    url = "sim://mixed?protocol=feetech&ids=1,2&model=STS3215,SCS0009&position=3000,300"
    with open_bus(url, "feetech", models={1: "STS3215", 2: "SCS0009"}) as bus:
        assert bus.read(1, "Present_Position") == 3000
        assert bus.read(2, "Present_Position") == 300
        assert bus.ping(2).model_number == 1284
        assert bus.ping(1).model_number == 777
        bus.set_torque([1, 2], True)
        bus.write(1, "Goal_Position", 3100)
        bus.write(2, "Goal_Position", 350)
    sim = BUSES.get("mixed")
    assert sim.servo(1).goal == 3100 and sim.servo(2).goal == 350
    assert bytes(sim.servo(2).memory[42:44]) == (350).to_bytes(2, "big")
    assert bytes(sim.servo(1).memory[42:44]) == (3100).to_bytes(2, "little")


def test_a_ping_finds_an_scs0009_the_bus_was_not_told_of(scs_end_restored):
    """Its model number reads byte-swapped (1029) in the STS byte order the bus assumes; the
    driver recognises the swapped number as a big-endian model and reads it as one after."""
    url = "sim://?protocol=feetech&ids=1,2&model=SCS0009,STS3215&position=300,3000"
    with open_bus(url, "feetech") as bus:
        info = bus.ping(1)
        assert (info.model, info.model_number, info.firmware) == ("SCS0009", 1284, 3)
        assert bus.spec(1) is tables.SCS0009
        assert bus.read(1, "Present_Position") == 300
        assert bus.ping(2).model == "STS3215" and bus.read(2, "Present_Position") == 3000
