"""``servokin doctor`` on sim://: each check, in plain words, with what to do, and the exit
code (0 all well, 3 a problem)."""

from __future__ import annotations

import json

import pytest

from servokin.workflows import doctor as doctor_module
from servokin.calibration import load_calibration
from servokin.cli import main
from servokin.workflows.doctor import Doctor, judge_round_trip, wire_time_s
from servokin.workflows.probe import BusOpener, opener_for
from servokin.resources import resolve
from servokin.sim import BUSES

from .conftest import u2d2

AX_CALIBRATION = """\
arm = "thesis-arm.toml"
protocol = "dxl1"
baud = 1000000
[joints.shoulder_ud]
id = 1
model = "AX-12A"
zero_tick = 512
direction = 1
min_tick = 200
max_tick = 824
[joints.shoulder_lr]
id = 2
model = "AX-12A"
zero_tick = 512
direction = 1
min_tick = 200
max_tick = 824
[joints.elbow]
id = 3
model = "AX-12A"
zero_tick = 512
direction = 1
min_tick = 200
max_tick = 824
"""


def doctor(capsys, port, *extra):
    code = main(["doctor", "--port", port, "--json", *extra])
    data = json.loads(capsys.readouterr().out)
    return code, data


def problems(data):
    return [c for c in data["checks"] if not c["ok"]]


def test_all_well(capsys):
    code, data = doctor(capsys, "sim://?ids=1,2,3")
    assert code == 0 and data["ok"] and problems(data) == []
    names = [c["name"] for c in data["checks"]]
    # in order, each servo once per check
    # the settings every connect checks too (a tripped watchdog passed "all 17 checks")
    assert names == ["port"] + ["answers"] * 3 + ["model"] * 3 + ["voltage"] * 3 + \
        ["temperature"] * 3 + ["hardware_error"] * 3 + ["status_return_level"] * 3 + \
        ["operating_mode"] * 3 + ["position_limits"] * 3 + ["bus_watchdog"] * 3 + ["round_trip"]
    assert data["summary"] == "all 29 checks passed"


def test_the_simulated_arm_by_default_and_the_text_output(capsys):
    assert main(["doctor"]) == 0
    out = capsys.readouterr().out
    assert "ok       port            mock:// opens (dxl2, 1000000 bps)" in out
    assert "servo 2 (shoulder_lr) is a XL430-W250, firmware 46" in out
    assert out.rstrip().endswith("all 29 checks passed")


def test_a_servo_at_the_wrong_baud_rate_says_where_it_answers(capsys):
    code, data = doctor(capsys, "sim://?ids=1,2,3&baud=1000000,57600,1000000")
    assert code == 3
    (bad,) = problems(data)
    assert bad["name"] == "answers" and bad["id"] == 2 and bad["joint"] == "shoulder_lr"
    assert "does not answer at id 2, 1000000 bps (dxl2); it answers at 57600 bps" in bad["message"]
    assert bad["found"]["baud"] == 57600
    assert "servokin setup --joint shoulder_lr" in bad["hint"]
    # the others are still checked
    assert [c["id"] for c in data["checks"] if c["name"] == "voltage"] == [1, 3]


def test_a_new_servo_not_yet_set_up_is_recognised(capsys):
    # elbow's servo was never set up: it sits at id 1, 57600 bps, where new servos do
    code, data = doctor(capsys, "sim://?ids=1,2,1&baud=1000000,1000000,57600")
    (bad,) = problems(data)
    assert code == 3 and bad["id"] == 3
    assert "a servo answers at id 1, 57600 bps" in bad["message"]
    assert "not set up yet" in bad["message"]
    assert bad["hint"] == "connect only that servo and run `servokin setup --joint elbow`"


def test_two_servos_at_one_id(capsys):
    # elbow's servo was set up as id 2 by mistake: both answer pings intact, reads collide
    code, data = doctor(capsys, "sim://?ids=1,2,2&position=2048,2048,2100")
    bad = problems(data)
    assert code == 3 and [(c["name"], c["id"]) for c in bad] == [("answers", 2), ("answers", 3)]
    assert bad[0]["message"].startswith("more than one servo answers at id 2 (shoulder_lr)")
    assert "run `servokin setup`" in bad[0]["hint"]


def test_a_missing_servo(capsys):
    code, data = doctor(capsys, "sim://?ids=1,2")
    (bad,) = problems(data)
    assert code == 3 and bad["id"] == 3
    assert "nor at its id at any other rate or protocol" in bad["message"]
    assert "cable" in bad["hint"] and "power" in bad["hint"]


def test_no_servo_at_all_points_at_the_supply(capsys):
    code, data = doctor(capsys, "sim://?ids=9&baud=9600")
    assert code == 3 and {c["name"] for c in problems(data)} == {"answers"}
    assert all("is the servo supply switched on" in c["hint"] for c in problems(data))


def test_model_mismatch(capsys):
    code, data = doctor(capsys, "sim://?ids=1,2,3&model=XL430-W250,XL330-M288,XL430-W250")
    (bad,) = problems(data)
    assert code == 3 and bad["name"] == "model" and bad["id"] == 2
    assert bad["message"] == ("servo 2 (shoulder_lr) is XL330-M288, but the calibration "
                              "says XL430-W250")
    assert "fix `model`" in bad["hint"]
    # its health is still checked against its own limits
    assert [c["ok"] for c in data["checks"] if c["name"] == "voltage" and c["id"] == 2] == [True]


def test_low_voltage(capsys):
    code, data = doctor(capsys, "sim://?ids=1,2,3&voltage=2:5.2")
    volts = [c for c in problems(data) if c["name"] == "voltage"]
    assert code == 3 and len(volts) == 1 and volts[0]["id"] == 2
    assert volts[0]["message"] == "servo 2 (shoulder_lr): 5.2 V, below its minimum 6.0 V"
    assert volts[0]["voltage_v"] == 5.2 and volts[0]["min_v"] == 6.0
    assert "made for about 11.1 V" in volts[0]["hint"]


def test_a_voltage_close_to_the_limit_is_noted_but_fine(capsys):
    code, data = doctor(capsys, "sim://?ids=1,2,3&voltage=6.1")
    assert code == 0
    assert all("close to its minimum" in c["message"] for c in data["checks"]
               if c["name"] == "voltage")


def test_over_temperature(capsys):
    code, data = doctor(capsys, "sim://?ids=1,2,3&temperature=3:80")
    hot = [c for c in problems(data) if c["name"] == "temperature"]
    assert code == 3 and [c["id"] for c in hot] == [3]
    assert "80 °C, at or above its limit 72 °C" in hot[0]["message"]
    assert "cool down" in hot[0]["hint"]


def test_warm_is_a_note(capsys):
    code, data = doctor(capsys, "sim://?ids=1,2,3&temperature=65")
    assert code == 0 and all("warm" in c["message"] for c in data["checks"]
                             if c["name"] == "temperature")


def test_a_hardware_error_is_explained_and_a_reboot_offered(capsys):
    code, data = doctor(capsys, "sim://?ids=1,2,3&hw-error=2:overload")
    (bad,) = problems(data)
    assert code == 3 and bad["name"] == "hardware_error" and bad["faults"] == ["overload"]
    assert "servo 2 (shoulder_lr) reports: overload" == bad["message"]
    assert "free it" in bad["hint"] and "`servokin doctor --fix`" in bad["hint"]


def test_fix_reboots_and_the_error_is_gone(capsys):
    url = "sim://sick?ids=1,2,3&hw-error=2:overload"
    code, data = doctor(capsys, url, "--fix")
    assert code == 0
    (fixed,) = [c for c in data["checks"] if c.get("rebooted")]
    assert fixed["id"] == 2 and fixed["faults_after"] == []
    assert "rebooted: cleared" in fixed["message"]
    assert BUSES.get("sick").servo(2).faults == ()
    # and a second doctor finds nothing wrong
    assert doctor(capsys, "sim://sick")[0] == 0


def test_a_reboot_does_not_hide_a_cause_that_is_still_there(capsys):
    code, data = doctor(capsys, "sim://?ids=1,2,3&voltage=2:5.2", "--fix")
    (err,) = [c for c in problems(data) if c["name"] == "hardware_error"]
    assert code == 3 and err["rebooted"] and err["faults_after"] == ["input voltage out of range"]
    assert "the cause is still there" in err["message"]


def calibration(path="calibration/thesis-arm-xl430.toml"):
    return load_calibration(resolve(path, what="calibration file"))


def test_the_reboot_is_asked_for_and_done_only_on_yes():
    questions = []

    def say(answer):
        def confirm(question):
            questions.append(question)
            return answer
        return confirm

    for answer in (False, True):
        BUSES.reset()
        opener = BusOpener("sim://sick?ids=1,2,3&hw-error=3:overheating")
        checks = Doctor(calibration(), opener, confirm=say(answer), sleep=lambda s: None).run()
        (err,) = [c for c in checks if c.name == "hardware_error" and c.servo_id == 3]
        assert err.ok is answer
        assert (BUSES.get("sick").servo(3).faults == ()) is answer
    assert len(questions) == 2 and "Reboot it now" in questions[0]
    assert "support the arm" in questions[0]


def test_protocol_1_servos_are_power_cycled_not_rebooted(capsys, tmp_path):
    cal = tmp_path / "ax-arm.toml"
    cal.write_text(AX_CALIBRATION)
    code = main(["doctor", "--calibration", str(cal), "--json", "--fix",
                 "--port", "sim://?protocol=dxl1&ids=1,2,3&hw-error=1:overload"])
    data = json.loads(capsys.readouterr().out)
    (bad,) = problems(data)
    assert code == 3 and bad["id"] == 1 and "rebooted" not in bad
    assert "power-cycle the servo" in bad["hint"] and "cannot be rebooted" in bad["hint"]


def test_a_feetech_arm_is_not_mistaken_for_protocol_1(capsys):
    # Feetech servos answer Protocol 1.0 pings too; a wrong-rate STS3215 is named as such
    code = main(["doctor", "--calibration", "calibration/thesis-arm-sts3215.toml", "--json",
                 "--port", "sim://?protocol=feetech&ids=1,2,3&baud=1000000,1000000,500000"])
    data = json.loads(capsys.readouterr().out)
    (bad,) = problems(data)
    assert code == 3 and bad["found"]["protocol"] == "feetech"
    assert bad["found"]["model"] == "STS3215" and "it answers at 500000 bps" in bad["message"]


# -- the round trip ----------------------------------------------------------------------------


def test_wire_time_arithmetic():
    # a 4-byte Protocol 2.0 read: 14 bytes out, 15 back, 10 bits each, at 1 Mbps
    assert wire_time_s("dxl2", 4, 1_000_000) == pytest.approx(29e-5)
    assert wire_time_s("dxl1", 2, 57600) == pytest.approx(16 * 10 / 57600)
    fast, expected, allowed = judge_round_trip(0.0020, "dxl2", 4, 1_000_000, 0.0005)
    assert fast and expected == pytest.approx(0.00079)
    assert allowed == pytest.approx(0.00079 + doctor_module.USB_ALLOWANCE_S)
    assert not judge_round_trip(0.016, "dxl2", 4, 1_000_000, 0.0005)[0]


def test_a_slow_adapter_points_at_the_latency_timer(capsys):
    code, data = doctor(capsys, "sim://?ids=1,2,3&latency-ms=16", "--reads", "5")
    (slow,) = problems(data)
    assert code == 3 and slow["name"] == "round_trip"
    assert slow["read_ms"] >= 15.0 and slow["reads"] == 5
    assert "latency timer" in slow["hint"] and "16 ms is the usual default" in slow["hint"]
    assert "echo 1 | sudo tee /sys/bus/usb-serial/devices/ttyUSB0/latency_timer" in slow["hint"]
    # every other check still read true values through the slow adapter
    assert len(problems(data)) == 1


def test_the_latency_hint_names_the_adapters_real_timer(computer):
    # the port as a person names it, the simulated adapter behind it, the timer in sysfs
    computer.ports(u2d2("/dev/ttyUSB4"))
    computer.latency_timer("ttyUSB4", 16)
    opener = opener_for("sim://?ids=1,2,3&latency-ms=16")
    opener.label = "/dev/ttyUSB4"
    with opener:
        checks = Doctor(calibration(), opener, host=computer.host(), reads=3).run()
    failed = [c for c in checks if not c.ok]
    assert len(failed) == 1, failed
    (slow,) = failed
    assert "latency timer is 16 ms" in slow.hint
    assert "echo 1 | sudo tee /sys/bus/usb-serial/devices/ttyUSB4/latency_timer" in slow.hint


def test_a_fast_adapter_passes(capsys):
    code, data = doctor(capsys, "sim://?ids=1,2,3&latency-ms=1")
    assert code == 0 and data["checks"][-1]["name"] == "round_trip"


# -- the port ------------------------------------------------------------------------------------


def test_a_port_that_does_not_open_lists_what_is_there(capsys, computer, monkeypatch):
    from servokin.workflows import adapters

    computer.ports(u2d2())
    host = computer.host()
    monkeypatch.setattr(adapters, "Host", lambda: host)
    code, data = doctor(capsys, "/dev/servokin-no-such-port")
    (bad,) = data["checks"]
    assert code == 3 and bad["name"] == "port" and not bad["ok"]
    assert bad["message"].startswith("cannot open /dev/servokin-no-such-port")
    assert "cannot open /dev/servokin-no-such-port: cannot open" not in bad["message"]
    assert "does not exist" in bad["hint"]
    assert "ports present: /dev/ttyUSB0 (FTDI FT232H (the ROBOTIS U2D2))" in bad["hint"]


def test_bad_reads_is_bad_input(capsys):
    assert main(["doctor", "--reads", "0"]) == 2
    assert "--reads must be at least 1" in capsys.readouterr().err


@pytest.mark.hardware
def test_doctor_on_a_real_port_reads_only_and_reports_every_check(hardware_port, capsys):
    # no --fix: the doctor only reads, so this is safe on any assembled arm
    code, data = doctor(capsys, hardware_port)
    assert code in (0, 3) and data["checks"][0]["name"] == "port"
    assert data["ok"] is (code == 0)
    assert all(c["hint"] for c in problems(data)), "every problem says what to do"


def test_diagnose_from_python_is_the_command_s_checks(capsys):
    from servokin import diagnose

    calibration = load_calibration(resolve("thesis-arm-xl430.toml"))
    port = "sim://?ids=1,2,3&baud=1000000,57600,1000000"
    checks = diagnose(port, calibration, reads=3)
    _, data = doctor(capsys, port, "--reads", "3")
    assert [(c.name, c.ok, c.servo_id) for c in checks] == \
        [(c["name"], c["ok"], c["id"]) for c in data["checks"]]
    (bad,) = [c for c in checks if not c.ok]
    assert bad.name == "answers" and bad.servo_id == 2
    assert all(c.ok for c in diagnose("sim://?ids=1,2,3", calibration, reads=3))
