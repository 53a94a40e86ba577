"""``servokin ports``: the adapters present, whether they look like servo adapters, whether
this user may open them, the FTDI latency timer, brltty, and the plug-it-in-now wait.

pyserial's port listing is replaced by small fakes of its ``ListPortInfo`` objects, the
operating system by a fake ``/sys`` and ``/proc`` in a temporary folder (conftest)."""

from __future__ import annotations

import json

import pytest

from servokin.workflows import adapters
from servokin.cli import main
from servokin.cli.hints import render

from .conftest import FakePortInfo, arduino, ch340, cp210x, ftdi, u2d2


def by_device(report):
    return {p.device: p for p in report.ports}


def test_servo_adapters_are_recognised_and_listed_first(computer):
    computer.ports(arduino(), cp210x(), ch340(), ftdi(), u2d2(),
                   FakePortInfo("/dev/ttyS0"))
    report = adapters.survey(computer.host())
    ports = by_device(report)
    assert ports["/dev/ttyUSB0"].kind == "FTDI FT232H (the ROBOTIS U2D2)"
    assert ports["/dev/ttyUSB0"].usb == "0403:6014"
    assert ports["/dev/ttyUSB0"].serial_number == "FT4NQ6VB"
    assert ports["/dev/ttyUSB1"].chip.name == "FTDI FT232R"
    assert ports["/dev/ttyUSB2"].chip.name == "WCH CH340"
    assert ports["/dev/ttyUSB3"].chip.name == "Silicon Labs CP210x"
    likely = {p.device for p in report.adapters}
    assert likely == {"/dev/ttyUSB0", "/dev/ttyUSB1", "/dev/ttyUSB2", "/dev/ttyUSB3"}
    assert not ports["/dev/ttyACM0"].servo_adapter and ports["/dev/ttyACM0"].chip is None
    assert ports["/dev/ttyS0"].kind == "serial port (not USB)"
    # servo adapters first, then the rest
    order = [p.device for p in report.ports]
    assert order[:4] == sorted(likely) and set(order[4:]) == {"/dev/ttyACM0", "/dev/ttyS0"}
    assert all(p.can_open for p in report.ports) and report.advice == ()


def test_a_port_of_a_group_you_are_not_in_names_the_command(computer):
    computer.ports(u2d2())
    computer.denied["/dev/ttyUSB0"] = "dialout"
    info = by_device(adapters.survey(computer.host()))["/dev/ttyUSB0"]
    assert info.can_open is False
    (advice,) = info.advice
    assert advice.topic == "permission" and "group 'dialout'" in advice.message
    assert advice.commands == ("sudo usermod -aG dialout $USER",)


def test_joined_the_group_but_not_logged_in_again(computer):
    computer.ports(u2d2())
    computer.denied["/dev/ttyUSB0"] = "dialout"
    computer.groups_in_db = {"dialout"}
    (advice,) = by_device(adapters.survey(computer.host()))["/dev/ttyUSB0"].advice
    assert "Log out and back in" in advice.message
    assert advice.commands == ("newgrp dialout",)


def test_a_root_only_port_gets_a_udev_rule(computer):
    computer.ports(ch340())
    computer.denied["/dev/ttyUSB2"] = "root"
    (advice,) = by_device(adapters.survey(computer.host()))["/dev/ttyUSB2"].advice
    assert 'KERNEL=="ttyUSB*", MODE="0666"' in advice.commands[0]


def test_ftdi_latency_timer_is_read_and_the_fix_is_given(computer):
    computer.ports(u2d2(), ftdi())
    computer.latency_timer("ttyUSB0", 16)
    computer.latency_timer("ttyUSB1", 1)
    ports = by_device(adapters.survey(computer.host()))
    slow, fast = ports["/dev/ttyUSB0"], ports["/dev/ttyUSB1"]
    assert (slow.latency_timer_ms, fast.latency_timer_ms) == (16, 1)
    assert fast.advice == ()
    (advice,) = slow.advice
    assert advice.topic == "latency" and "16 ms" in advice.message
    # the path people type, not the fake root of this test
    assert advice.commands[0] == \
        "echo 1 | sudo tee /sys/bus/usb-serial/devices/ttyUSB0/latency_timer"
    assert 'ATTR{latency_timer}="1"' in advice.commands[1]


def test_latency_timer_is_not_looked_for_on_ch340_or_off_linux(computer):
    computer.ports(ch340())
    computer.latency_timer("ttyUSB2", 16)      # would be wrong to report
    assert by_device(adapters.survey(computer.host()))["/dev/ttyUSB2"].latency_timer_ms is None
    host = computer.host()
    host.platform = "darwin"
    assert adapters.read_latency_timer(host, "/dev/ttyUSB0") is None


def test_a_program_holding_the_port_is_named(computer):
    computer.ports(u2d2(), ch340())
    fd = computer.root / "proc/4242/fd"
    fd.mkdir(parents=True)
    (computer.root / "proc/4242/comm").write_text("minicom\n")
    (fd / "3").symlink_to("/dev/ttyUSB0")
    ports = by_device(adapters.survey(computer.host()))
    assert ports["/dev/ttyUSB0"].users == ((4242, "minicom"),)
    (advice,) = ports["/dev/ttyUSB0"].advice
    assert advice.topic == "busy" and "open in minicom (pid 4242)" in advice.message
    assert ports["/dev/ttyUSB2"].users == () and ports["/dev/ttyUSB2"].advice == ()


def test_brltty_that_swallowed_a_ch340_is_named_with_the_fix(computer):
    computer.ports(u2d2())               # the CH340 has no serial port: brltty took it
    computer.install_brltty(running=True)
    computer.usb_device("1-3", "1a86", "7523", tty=None)
    computer.usb_device("1-4", "0403", "6014", tty="ttyUSB0")
    report = adapters.survey(computer.host())
    assert report.brltty.installed and report.brltty.running
    assert report.brltty.orphans == ("1a86:7523 WCH CH340 (usb 1-3)",)
    (advice,) = report.advice
    assert advice.topic == "brltty" and "1a86:7523 WCH CH340" in advice.message
    assert "sudo systemctl mask brltty-udev.service brltty.service" in advice.commands


def test_brltty_installed_with_no_port_at_all(computer):
    computer.install_brltty()
    report = adapters.survey(computer.host())
    topics = [a.topic for a in report.advice]
    assert topics == ["brltty", "missing"]
    assert "vanish a second after they appear" in report.advice[0].message
    assert "servokin ports --wait" in render(report.advice[1].message, report.advice[1].remedies)


def test_no_brltty_no_brltty_advice(computer):
    computer.ports(ch340())
    assert adapters.survey(computer.host()).advice == ()


@pytest.fixture
def cli_host(computer, monkeypatch):
    host = computer.host()
    monkeypatch.setattr(adapters, "Host", lambda: host)
    return computer


def test_ports_json_carries_the_issue_fields(cli_host, capsys):
    cli_host.ports(u2d2(), arduino())
    cli_host.latency_timer("ttyUSB0", 16)
    assert main(["ports", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    first, second = data["ports"]
    assert first["device"] == "/dev/ttyUSB0" and first["usb"] == "0403:6014"
    assert (first["vid"], first["pid"], first["serial_number"]) == (0x0403, 0x6014, "FT4NQ6VB")
    assert first["servo_adapter"] is True and first["can_open"] is True
    assert first["latency_timer_ms"] == 16 and first["advice"][0]["topic"] == "latency"
    assert second["servo_adapter"] is False and second["description"] == "Arduino Uno"
    assert data["brltty"] == {"installed": False, "running": False, "orphans": []}


def test_ports_text(cli_host, capsys):
    cli_host.ports(u2d2(), ch340())
    cli_host.denied["/dev/ttyUSB2"] = "dialout"
    assert main(["ports"]) == 0
    out = capsys.readouterr().out
    assert "2 serial port(s), 2 of them likely a servo adapter" in out
    assert "/dev/ttyUSB0  FTDI FT232H (the ROBOTIS U2D2)" in out
    assert "usb 0403:6014, serial number FT4NQ6VB" in out
    assert "you can open it: NO" in out and "sudo usermod -aG dialout $USER" in out


# -- plug it in now ------------------------------------------------------------------------


class FakeTime:
    def __init__(self):
        self.now = 0.0

    def clock(self):
        return self.now

    def sleep(self, seconds):
        self.now += seconds


def test_wait_names_the_port_that_appears(computer):
    computer.listings = [[arduino()], [arduino()], [arduino()], [arduino(), ch340()]]
    t = FakeTime()
    heard = []
    new = adapters.wait_for_new_port(computer.host(), timeout_s=10, clock=t.clock,
                                     sleep=t.sleep, on_change=lambda *e: heard.append(e))
    assert [p.device for p in new] == ["/dev/ttyUSB2"]
    assert new[0].chip.name == "WCH CH340"
    assert heard == [("new", "/dev/ttyUSB2")]
    assert t.now == pytest.approx(0.5)          # found at the third look, 0.25 s apart


def test_wait_counts_a_replugged_adapter_as_new(computer):
    computer.listings = [[u2d2()], [], [u2d2()]]
    t = FakeTime()
    heard = []
    new = adapters.wait_for_new_port(computer.host(), timeout_s=10, clock=t.clock,
                                     sleep=t.sleep, on_change=lambda *e: heard.append(e))
    assert [p.device for p in new] == ["/dev/ttyUSB0"]
    assert heard == [("gone", "/dev/ttyUSB0"), ("new", "/dev/ttyUSB0")]


def test_wait_gives_up_after_the_timeout(computer):
    computer.listings = [[arduino()]]
    t = FakeTime()
    assert adapters.wait_for_new_port(computer.host(), timeout_s=2, clock=t.clock,
                                      sleep=t.sleep) == []
    assert 2.0 <= t.now < 2.3


def test_ports_wait_cli(cli_host, capsys):
    cli_host.listings = [[], [u2d2()]]
    assert main(["ports", "--wait", "--timeout", "5"]) == 0
    captured = capsys.readouterr()
    assert "Plug the adapter in now" in captured.err
    assert "New: this is your adapter." in captured.out
    assert "Use it with --port /dev/ttyUSB0" in captured.out


def test_ports_wait_cli_timeout_json_and_exit_code(cli_host, capsys):
    cli_host.listings = [[arduino()]]
    assert main(["ports", "--wait", "--timeout", "0.3", "--json"]) == 1
    assert json.loads(capsys.readouterr().out) == {"new": [], "timeout_s": 0.3}
    assert main(["ports", "--wait", "--timeout", "0.3"]) == 1
    assert "No new serial port appeared within 0.3 s" in capsys.readouterr().out


@pytest.mark.parametrize("bad", ["0", "-1", "soon", "nan"])
def test_a_bad_timeout_is_refused(bad, capsys):
    with pytest.raises(SystemExit) as stop:      # argparse's own exit for a bad value
        main(["ports", "--wait", "--timeout", bad])
    assert stop.value.code == 2
    assert "--timeout" in capsys.readouterr().err
