"""The sim:// URL: its options, errors that show the expected form, the named-bus registry,
and the ways of opening URLs for the SDKs (servokin.buses.ports)."""

from __future__ import annotations

import subprocess
import sys

import dynamixel_sdk
import pytest
import serial

from servokin.buses import ports
from servokin import servos as tables
from servokin.sim import BUSES, OptionError, SimBus, SimServo
from servokin.sim.protocol_sim import URL_FORM, parse_url


def test_defaults():
    name, options, given = parse_url("sim://")
    assert name is None and not given
    assert options.protocol == "dxl2" and options.ids == (1, 2, 3)
    assert options.spec_for(0).name == "XL430-W250" and options.baud_for(0) == 1_000_000
    for protocol, model in (("dxl1", "AX-12A"), ("feetech", "STS3215")):
        assert parse_url(f"sim://?protocol={protocol}")[1].spec_for(2).name == model


def test_every_option_is_understood():
    url = ("sim://?protocol=dxl2&ids=1,2,2&model=XL430-W250,XL330-M288,XL330-M288"
           "&baud=1000000,factory,57600&drop=0.1&corrupt=0.2&late=0.3&late-ms=7"
           "&unplug-after=9&seed=5&echo=1&hw-error=1:overload@4&voltage=2:4.5"
           "&temperature=30&latency-ms=3")
    _, options, given = parse_url(url)
    f = options.faults
    assert given
    assert (f.drop, f.corrupt, f.late, f.late_ms, f.unplug_after, f.seed, f.echo) == \
        (0.1, 0.2, 0.3, 7.0, 9, 5, True)
    assert [(p.servo_id, p.kind, p.after) for p in f.hw_errors] == [(1, "overload", 4)]
    assert f.latency_ms == 3.0
    port = serial.serial_for_url(url)
    bus = port.sim_bus
    assert [(s.id, s.spec.name, s.baud) for s in bus.servos] == [
        (1, "XL430-W250", 1_000_000), (2, "XL330-M288", 57600), (2, "XL330-M288", 57600)]
    assert [s.voltage for s in bus.servos] == [11.1, 4.5, 4.5]
    assert all(s.temperature == 30 for s in bus.servos)
    assert bus.servo(1).faults == ()                     # @4: after four transactions
    port.close()


@pytest.mark.parametrize("url, says", [
    ("sim://?protocl=dxl2", "unknown option 'protocl'"),
    ("sim://?protocol=dxl3", "protocol must be one of"),
    ("sim://?ids=1,a", "ids"),
    ("sim://?model=XM430", "unknown servo model"),
    ("sim://?protocol=dxl1&model=XL430-W250", "speaks dxl2"),
    ("sim://?baud=12345", "cannot run at 12345"),
    ("sim://?ids=1,2&baud=1000000,57600,9600", "one per id"),
    ("sim://?drop=2", "probability"),
    ("sim://?hw-error=4:overload", "no servo at id 4"),
    ("sim://?hw-error=1:melted", "no fault 'melted'"),
    ("sim://protocol=dxl2", "forget the '?'"),
])
def test_bad_urls_say_what_is_wrong_and_the_expected_form(url, says):
    with pytest.raises(OptionError, match="expected") as error:
        parse_url(url)
    assert says in str(error.value)
    with pytest.raises(serial.SerialException) as error:
        serial.serial_for_url(url)
    assert says in str(error.value) and URL_FORM in str(error.value)


def test_hw_error_after_n_transactions_is_not_there_at_first():
    port = serial.serial_for_url("sim://?hw-error=1:overload@4")
    assert port.sim_bus.servo(1).faults == ()


def test_unnamed_urls_are_fresh_buses():
    a = serial.serial_for_url("sim://?protocol=dxl2")
    b = serial.serial_for_url("sim://?protocol=dxl2")
    assert a.sim_bus is not b.sim_bus
    assert BUSES.names() == []


def test_named_urls_reach_the_same_bus():
    a = serial.serial_for_url("sim://arm?protocol=feetech&ids=1,2")
    b = serial.serial_for_url("sim://arm")
    c = serial.serial_for_url("sim://arm?protocol=feetech&ids=1,2")
    assert a.sim_bus is b.sim_bus is c.sim_bus is BUSES.get("arm")
    assert BUSES.names() == ["arm"]
    with pytest.raises(serial.SerialException, match="already open with other options"):
        serial.serial_for_url("sim://arm?protocol=feetech&ids=1,2,3")
    BUSES.reset()
    assert serial.serial_for_url("sim://arm").sim_bus is not a.sim_bus


def test_a_bus_built_in_python_is_published_by_name():
    bus = SimBus("dxl1", [SimServo(tables.AX_12A, 7)])
    BUSES.add("bench", bus)
    assert serial.serial_for_url("sim://bench").sim_bus is bus
    with pytest.raises(serial.SerialException, match="set up in Python"):
        serial.serial_for_url("sim://bench?protocol=dxl1")
    with pytest.raises(ValueError):
        BUSES.add("bench", bus)
    with pytest.raises(KeyError, match="bench"):
        BUSES.get("nope")


def test_the_port_follows_the_host_baud_rate():
    port = serial.serial_for_url("sim://", baudrate=57600)
    assert port.sim_bus.host_baud == 57600
    port.baudrate = 1_000_000
    assert port.sim_bus.host_baud == 1_000_000


def test_read_honours_timeouts_and_lists_of_ints():
    # pyserial's default rate is 9600: servos at 1 Mbps would not hear it
    port = serial.serial_for_url("sim://?protocol=dxl1", baudrate=9600, timeout=0.01)
    port.write([0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB])
    assert port.in_waiting == 0
    port.baudrate = 1_000_000
    assert port.write([0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB]) == 6
    assert port.in_waiting == 6
    assert port.read(100) == bytes.fromhex("FF FF 01 02 00 FC")
    assert port.read(1) == b""                           # after 10 ms, nothing
    port.close()
    with pytest.raises(serial.PortNotOpenError):
        port.read(1)


def test_stock_port_handler_cannot_open_urls_but_ours_can():
    stock = dynamixel_sdk.PortHandler("sim://?protocol=dxl2")
    with pytest.raises(serial.SerialException):
        stock.openPort()
    handler = ports.dynamixel_port_handler("sim://?protocol=dxl2")
    assert handler.openPort()
    assert handler.ser.sim_bus.protocol == "dxl2"


def test_port_handler_around_an_open_port_object():
    port = ports.open_port("sim://?protocol=feetech", 1_000_000)
    handler = ports.feetech_port_handler(port)
    assert handler.ser is port and handler.is_open
    import scservo_sdk
    assert scservo_sdk.PacketHandler(0).ping(handler, 1) == (777, 0, 0)
    assert handler.setBaudRate(500_000) and handler.ser is port and port.baudrate == 500_000


def test_stock_port_handler_through_the_shim_keeps_a_named_bus(monkeypatch):
    import dynamixel_sdk.port_handler as module

    monkeypatch.setattr(module, "serial", ports.url_serial_module())
    packet = dynamixel_sdk.PacketHandler(2.0)
    named = dynamixel_sdk.PortHandler("sim://shim?protocol=dxl2")
    assert named.openPort()
    packet.write1ByteTxRx(named, 1, 65, 1)
    assert named.setBaudRate(1_000_000)                  # the stock code makes a new Serial
    assert packet.read1ByteTxRx(named, 1, 65) == (1, 0, 0)
    unnamed = dynamixel_sdk.PortHandler("sim://?protocol=dxl2")
    assert unnamed.openPort()
    packet.write1ByteTxRx(unnamed, 1, 65, 1)
    assert unnamed.setBaudRate(1_000_000)
    assert packet.read1ByteTxRx(unnamed, 1, 65) == (0, 0, 0)   # a fresh bus: documented


def test_open_port_registers_the_handler_by_itself():
    code = ("from servokin.buses import ports; p = ports.open_port('sim://?protocol=dxl1'); "
            "print(type(p).__module__, p.sim_bus.protocol)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["servokin.sim.protocol_sim", "dxl1"]


def test_importing_servokin_sim_registers_once():
    import servokin.sim  # noqa: F401
    assert serial.protocol_handler_packages.count("servokin.sim") == 1
