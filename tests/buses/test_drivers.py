"""The drivers (DynamixelBus for dxl2 and dxl1, FeetechBus) against ``sim://``, through the
unmodified vendor SDKs: every feature of the bus interface, checked against the simulated
servos' own state (not against what the driver says it did)."""

from __future__ import annotations

import time

import pytest
import serial

from servokin import servos as tables
from servokin.buses.factory import open_bus
from servokin.buses.dynamixel import DynamixelBus
from servokin.buses.feetech import FeetechBus
from servokin.errors import (BusError, CommunicationError, NoReplyError, PortError,
                             ServoHardwareError, UsageError)
from servokin.sim import FaultConfig, ManualClock

from helpers import make_protocol_sim as make_sim
from .conftest import driver, publish


def test_open_bus_gives_the_vendor_driver(bus, protocol):
    assert isinstance(bus, FeetechBus if protocol == "feetech" else DynamixelBus)
    assert bus.is_open and bus.retries == 2


def test_port_is_opened_through_serial_for_url(bus, sim):
    # The SDK's PortHandler holds a sim:// port object, which only serial_for_url can make.
    port = bus._handler.ser
    assert isinstance(port, serial.SerialBase)
    assert port.sim_bus is sim


def test_ping_names_model_and_firmware(bus, sim, protocol):
    info = bus.ping(2)
    spec = tables.model(tables.DEFAULT_MODELS[protocol])
    assert info.servo_id == 2 and info.model == spec.name
    assert info.model_number == spec.model_number
    assert info.firmware == sim.servo(2).read("Firmware_Version")
    assert info.protocol == protocol and info.baud == 1_000_000
    assert bus.ping(9) is None


def test_scan_finds_exactly_the_servos_there(protocol):
    sim = make_sim(protocol, ids=(1, 4, 6))
    bus = driver(sim)
    seen = []
    found = bus.scan(range(0, 10), progress=lambda done, total: seen.append((done, total)))
    assert [info.servo_id for info in found] == [1, 4, 6]
    assert seen[-1] == (10, 10)


def test_dxl2_scan_of_many_ids_uses_one_broadcast_ping():
    sim = make_sim("dxl2", ids=(3, 200))
    bus = driver(sim, latency_ms=16)     # 253 unicast pings would take 253 x 34 ms
    before = sim.transactions
    found = bus.scan(range(0, 253))
    assert [info.servo_id for info in found] == [3, 200]
    # one broadcast ping, then one firmware read per servo found
    assert sim.transactions - before == 1


def test_read_and_write_by_name(bus, sim):
    bus.write(1, "Temperature_Limit", 61)
    assert sim.servo(1).read("Temperature_Limit") == 61
    assert sim.servo(2).read("Temperature_Limit") != 61
    sim.servo(2).set_temperature(41)
    assert bus.read(2, "Present_Temperature") == 41


def test_bad_names_and_values_are_usage_errors(bus):
    with pytest.raises(UsageError):
        bus.read(1, "No_Such_Register")
    with pytest.raises(UsageError, match="read-only"):
        bus.write(1, "Present_Position", 5)
    with pytest.raises(UsageError):
        bus.write(1, "Temperature_Limit", 1_000_000)


def test_sync_write_goals_reach_every_servo(protocol):
    clock = ManualClock()         # the servos move in simulated time: no 0.6 s of waiting
    sim = make_sim(protocol, clock=clock)
    bus = driver(sim)
    try:
        bus.set_torque([1, 2, 3], True)
        bus.write_goals({1: 400, 2: 500, 3: 600})
        assert [sim.servo(i).goal for i in (1, 2, 3)] == [400, 500, 600]
        assert bus.read_positions([1, 2, 3]) != {1: 400, 2: 500, 3: 600}   # on their way
        clock.advance(0.6)
        assert bus.read_positions([1, 2, 3]) == {1: 400, 2: 500, 3: 600}
    finally:
        bus.close()


def test_sync_read_is_one_transaction_except_on_protocol_1(bus, sim, protocol):
    for servo_id, ticks in ((1, 300), (2, 700), (3, 900)):
        sim.servo(servo_id).set_position(ticks)
    before = sim.transactions
    assert bus.read_positions([1, 2, 3]) == {1: 300, 2: 700, 3: 900}
    # Protocol 1.0 has no sync read: one read per servo
    assert sim.transactions - before == (3 if protocol == "dxl1" else 1)


def test_torque_on_and_off(bus, sim):
    bus.set_torque([1, 3], True)
    assert [sim.servo(i).torque for i in (1, 2, 3)] == [True, False, True]
    bus.set_torque([1, 3], False)
    assert not any(sim.servo(i).torque for i in (1, 2, 3))


def test_status_decodes_units_and_fault_words(bus, sim):
    sim.servo(1).set_temperature(33)
    sim.servo(1).inject_fault("overload")
    status = bus.status(1)
    assert status.temperature_c == pytest.approx(33)
    assert status.voltage_v == pytest.approx(sim.servo(1).voltage, abs=0.1)
    assert not status.ok and any("overload" in word for word in status.faults)
    assert bus.status(2).ok and bus.status(2).faults == ()
    with pytest.raises(ServoHardwareError, match="overload"):
        bus.check_healthy(1)
    assert bus.alerted_ids == (1,)


def test_reboot_clears_a_latched_fault_where_the_protocol_has_reboot(bus, sim, protocol):
    sim.servo(1).inject_fault("overload")
    if protocol == "dxl1":
        assert not bus.can_reboot
        with pytest.raises(BusError, match="power-cycle"):
            bus.reboot(1)
        return
    bus.reboot(1)
    assert sim.servo(1).faults == ()
    assert bus.status(1).ok


def test_change_id(bus, sim):
    bus.set_torque([3], True)
    bus.change_id(3, 9)
    assert sorted(sim.ids) == [1, 2, 9]
    assert bus.ping(9) is not None and bus.ping(3) is None
    with pytest.raises(UsageError, match="already taken"):
        bus.change_id(9, 1)


def test_change_baud_then_reopen(bus, sim):
    bus.change_baud(2, 57600)
    assert sim.servo(2).baud == 57600
    assert bus.ping(2) is None                   # deaf at the old rate
    bus.reopen(baud=57600)
    assert bus.ping(2) is not None and bus.ping(1) is None


def test_change_baud_to_a_rate_the_sdk_cannot_open_is_refused(protocol):
    bus = driver(make_sim(protocol))
    with pytest.raises(UsageError):
        bus.change_baud(1, 4_500_000 if protocol == "dxl2" else 76_800)
    assert bus.ping(1) is not None               # still reachable at its old rate


def test_missing_servo_is_one_error_naming_id_port_instruction_and_hint(bus, sim):
    before = sim.transactions
    with pytest.raises(NoReplyError) as caught:
        bus.read(7, "Present_Position")
    error = caught.value
    assert error.servo_id == 7 and error.port == bus.port
    assert error.instruction == "read Present_Position"
    assert "no reply" in error.cause and "3 tries" in error.cause
    assert "power" in error.hint and "bps" in error.hint and "cable" in error.hint
    assert sim.transactions - before == 3        # 1 try + the default 2 retries


def test_a_sync_read_failure_names_the_missing_servo(protocol):
    sim = make_sim(protocol, ids=(1, 3))
    bus = driver(sim, models={1: tables.DEFAULT_MODELS[protocol],
                              2: tables.DEFAULT_MODELS[protocol]})
    with pytest.raises(NoReplyError) as caught:
        bus.read_positions([1, 2, 3])
    assert caught.value.servo_id == 2


def test_retries_recover_dropped_replies(protocol):
    sim = make_sim(protocol, faults=FaultConfig(drop=0.1, seed=11))
    bus = driver(sim, retries=8)
    for servo_id, ticks in ((1, 300), (2, 700), (3, 900)):
        sim.servo(servo_id).set_position(ticks)
    for _ in range(40):
        assert bus.read_positions([1, 2, 3]) == {1: 300, 2: 700, 3: 900}
    assert sim.counts["drop"] > 5
    assert bus.stats["recovered"] > 0


def test_retries_are_configurable(protocol):
    sim = make_sim(protocol)
    bus = driver(sim, retries=0)
    before = sim.transactions
    with pytest.raises(NoReplyError):
        bus.read(5, "Present_Position")
    assert sim.transactions - before == 1


def test_corrupt_replies_that_never_clear_become_a_communication_error(protocol):
    sim = make_sim(protocol, faults=FaultConfig(corrupt=1.0, seed=3))
    bus = driver(sim)
    with pytest.raises(CommunicationError) as caught:
        bus.read(1, "Present_Position")
    assert caught.value.servo_id == 1 and "3 tries" in caught.value.cause


def test_vanished_port_is_a_port_error_at_once_not_a_hang(protocol):
    sim = make_sim(protocol, faults=FaultConfig(unplug_after=4))
    bus = driver(sim)
    t0 = time.monotonic()
    with pytest.raises(PortError) as caught:
        for _ in range(50):
            bus.read_positions([1, 2, 3])
    assert "unplugged" in caught.value.hint
    assert not bus.is_open
    with pytest.raises(PortError):              # later calls fail at once too
        bus.ping(1)
    assert time.monotonic() - t0 < 2.0           # no hang
    bus.close()                                  # closing a dead bus is quiet


def test_a_port_that_cannot_be_opened_is_a_port_error(protocol):
    with pytest.raises(PortError, match="cannot open"):
        open_bus("/dev/servokin-no-such-adapter", protocol)


def test_unknown_sim_url_option_is_a_clear_error(protocol):
    with pytest.raises(PortError, match="sim://"):
        open_bus("sim://?protocl=dxl2", protocol)


def test_refusal_is_not_retried_and_says_why():
    # An EEPROM write with torque on: X series answer an access error (AX and STS accept it).
    sim = make_sim("dxl2")
    bus = driver(sim)
    bus.set_torque([1], True)
    before = sim.transactions
    with pytest.raises(CommunicationError, match="access error"):
        bus.write(1, "Return_Delay_Time", 0)
    assert sim.transactions - before == 1


def test_reg_write_and_action(bus, sim):
    bus.set_torque([1, 2], True)
    bus.reg_write(1, "Goal_Position", 1000)
    bus.reg_write(2, "Goal_Position", 900)
    assert sim.servo(1).goal != 1000
    bus.action()                                 # broadcast: nobody answers
    assert (sim.servo(1).goal, sim.servo(2).goal) == (1000, 900)


def test_url_of_a_shared_sim_bus_reaches_the_same_servos(protocol):
    sim = make_sim(protocol)
    url = publish(sim)
    one = open_bus(url, protocol, latency_ms=1)
    one.write(1, "Temperature_Limit", 61)
    one.close()
    two = open_bus(url, protocol, latency_ms=1)
    assert two.read(1, "Temperature_Limit") == 61


def test_feetech_big_and_little_endian_servos_on_one_bus():
    # SCS servos store 2-byte items big-endian, STS little-endian; the driver sets the SDK's
    # byte order per servo. (No SCS table ships: a big-endian STS3215 variant stands in.)
    from servokin.sim import SimBus, SimServo

    sts = tables.model("STS3215")
    scs = tables.variant(sts, name="SCS-like", byteorder="big")
    sim = SimBus("feetech", [SimServo(sts, 1, baud=1_000_000), SimServo(scs, 2, baud=1_000_000)])
    bus = driver(sim, models={1: sts, 2: scs})
    assert bus.ping(1).model_number == bus.ping(2).model_number == 777
    sim.servo(1).set_position(1000)
    sim.servo(2).set_position(3000)
    assert bus.read_positions([1, 2]) == {1: 1000, 2: 3000}
    bus.set_torque([1, 2], True)
    bus.write_goals({1: 1234, 2: 2345})
    assert (sim.servo(1).goal, sim.servo(2).goal) == (1234, 2345)


def test_sim_adapter_latency_option_sets_the_drivers_wait(protocol):
    # sim://?latency-ms=16 is an adapter whose latency timer is 16 ms: the driver must wait
    # for replies as on such an adapter, not give up after its fast sim:// default.
    bus = open_bus(f"sim://?protocol={protocol}&latency-ms=16", protocol)
    assert bus.latency_ms == 16
    assert bus.read_positions([1, 2, 3])
    from servokin.sim.protocol_sim import SIM_LATENCY_MS

    fast = open_bus(f"sim://?protocol={protocol}", protocol, retries=0)
    assert fast.latency_ms == SIM_LATENCY_MS < 16   # a missing servo costs ~3 ms, not 34
    assert fast.ping(9) is None
