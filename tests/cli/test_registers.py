"""read, write, table, reboot and reset through the simulator and the vendors' SDKs
(sim://), asserting on the simulated servos' own state."""

from __future__ import annotations

import json

import pytest

from helpers import run_cli
from servokin.buses.factory import open_bus
from servokin.sim.registry import BUSES

STS = ["--calibration", "thesis-arm-sts3215.toml"]


@pytest.fixture
def bus(request):
    """A named sim:// bus of three XL430s (the same servos for every command of a test)."""
    name = "regs-" + request.node.name.replace("[", "-").replace("]", "")[:40]
    port = f"sim://{name}?protocol=dxl2"
    open_bus(port, "dxl2").close()           # the servos exist before the first command
    yield port, lambda: BUSES.get(name)
    BUSES.remove(name)


def cli(capsys, *argv, stdin=None, monkeypatch=None):
    return run_cli(capsys, argv, stdin=stdin, monkeypatch=monkeypatch)


def test_read_gives_the_value_and_its_unit(bus, capsys):
    port, sim = bus
    code, out, _ = cli(capsys, "--port", port, "read", "1", "return_delay_time")
    assert code == 0 and out.strip() == "servo 1 Return_Delay_Time = 250 (500 us)"
    code, out, _ = cli(capsys, "--port", port, "read", "2", "Present_Position", "--json")
    data = json.loads(out)
    assert data["value"] == sim().servo(2).read("Present_Position") and data["eeprom"] is False


def test_write_changes_the_servo_and_reads_it_back(bus, capsys):
    port, sim = bus
    code, out, err = cli(capsys, "--port", port, "write", "1", "Return_Delay_Time", "0")
    assert code == 0, err
    assert "250 (500 us) -> 0 (0 us)" in out and "EEPROM" in out
    assert sim().servo(1).read("Return_Delay_Time") == 0
    assert sim().servo(2).read("Return_Delay_Time") == 250


def test_eeprom_is_written_only_with_the_torque_off(bus, capsys):
    port, sim = bus
    assert cli(capsys, "--port", port, "torque", "on")[0] == 0
    code, _, err = cli(capsys, "--port", port, "write", "1", "Return_Delay_Time", "0")
    assert code == 3 and "in EEPROM" in err and "torque is on" in err
    assert sim().servo(1).read("Return_Delay_Time") == 250
    # a RAM item may change with the torque on
    code, _, err = cli(capsys, "--port", port, "write", "1", "LED", "1")
    assert code == 0, err
    assert sim().servo(1).read("LED") == 1


@pytest.mark.parametrize("register, value, words", [
    ("Present_Position", "5", "read-only"),
    ("Return_Delay_Time", "300", "0..254"),
    ("Operating_Mode", "2", "one of 1, 3, 4, 16"),
    ("Goal_Position", "4000", "through the calibration"),
    ("ID", "7", "verified setup"),
    ("Baud_Rate", "1", "verified setup"),
    ("Frobnicate", "1", "has no register 'Frobnicate'"),
])
def test_refused_writes_send_nothing(bus, capsys, register, value, words):
    port, sim = bus
    servo = sim().servo(1)

    def settings():      # every item that can be written (the clock ticks on meanwhile)
        return {r.name: servo.read(r.name) for r in servo.spec.table if r.writable}

    before = settings()
    code, _, err = cli(capsys, "--port", port, "write", "1", register, value)
    assert code == 2 and words in err and err.count("\n") == 1
    assert settings() == before


def test_table_lists_every_register_as_the_servo_holds_it(bus, capsys):
    port, sim = bus
    code, out, _ = cli(capsys, "--port", port, "table", "3", "--json")
    assert code == 0
    data = json.loads(out)
    servo = sim().servo(3)
    assert data["model"] == "XL430-W250" and len(data["registers"]) == len(servo.spec.table)
    for item in data["registers"]:
        if item["register"] not in ("Realtime_Tick",):
            assert item["value"] == servo.read(item["register"]), item
    code, out, _ = cli(capsys, "--port", port, "table", "3")
    assert "Return_Delay_Time" in out and "500 us" in out


def test_reboot_clears_a_latched_fault(capsys):
    port = "sim://regs-reboot?protocol=dxl2&hw-error=2:overload"
    try:
        code, _, err = cli(capsys, "--port", port, "read", "2", "Hardware_Error_Status")
        assert code == 0, err
        sim = BUSES.get("regs-reboot")
        assert sim.servo(2).faults
        code, out, err = cli(capsys, "--port", port, "reboot", "2")
        assert code == 0 and "rebooted" in out, err
        assert not sim.servo(2).faults and not sim.servo(2).torque
    finally:
        BUSES.remove("regs-reboot")


def test_reset_asks_and_restores_the_factory_values(bus, capsys, monkeypatch):
    port, sim = bus
    assert cli(capsys, "--port", port, "write", "3", "Return_Delay_Time", "0")[0] == 0
    code, _, err = cli(capsys, "--port", port, "reset", "3", stdin="n\n",
                       monkeypatch=monkeypatch)
    assert code == 2 and "was not reset" in err
    assert sim().servo(3).read("Return_Delay_Time") == 0
    code, out, err = cli(capsys, "--port", port, "reset", "3", stdin="y\n",
                         monkeypatch=monkeypatch)
    assert code == 0 and "keeping its ID and baud rate" in out, err
    assert sim().servo(3).read("Return_Delay_Time") == 250 and sim().servo(3).id == 3


def test_reset_all_puts_the_servo_back_at_its_factory_id(capsys):
    port = "sim://regs-all?protocol=dxl2&ids=3"
    try:
        code, out, err = cli(capsys, "--port", port, "reset", "3", "--all", "--yes")
        assert code == 0, err
        (servo,) = BUSES.get("regs-all").servos
        assert servo.id == 1 and servo.baud == 57600
    finally:
        BUSES.remove("regs-all")


def test_feetech_eeprom_writes_last_and_reset_is_refused(capsys):
    port = "sim://regs-sts?protocol=feetech"
    try:
        code, _, err = cli(capsys, "--port", port, *STS, "write", "1", "Return_Delay_Time",
                           "0")
        assert code == 0, err
        servo = BUSES.get("regs-sts").servo(1)
        assert servo.read("Lock") == 1                  # locked again after the write
        servo.power_cycle()
        assert servo.read("Return_Delay_Time") == 0     # and the value survived
        code, _, err = cli(capsys, "--port", port, *STS, "reset", "1", "--yes")
        assert code == 2 and "no factory reset" in err
    finally:
        BUSES.remove("regs-sts")


def test_a_missing_servo_is_a_clear_error(bus, capsys):
    port, _ = bus
    code, _, err = cli(capsys, "--port", port, "read", "9", "ID")
    assert code == 3 and "servo 9" in err and "scan" in err
