"""The servo commands on the default simulated arm (mock://), as a user runs them."""

from __future__ import annotations

import json

import pytest

from servokin.cli import main

FAST = ["--speed", "360"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_move_json_contract(capsys):
    code, out, err = run(capsys, "move", "2.0", "5.5", "2.0", "--json", *FAST)
    assert code == 0, err
    data = json.loads(out)
    for key in ("target", "angles_deg", "ticks", "achieved", "error", "converged"):
        assert key in data
    assert data["target"] == [2.0, 5.5, 2.0]
    assert set(data["ticks"]) == {"1", "2", "3"}
    assert data["converged"] is True and data["error"] <= 0.01
    assert len(data["angles_deg"]) == 3 and len(data["achieved"]) == 3


def test_move_out_of_reach_exits_1_and_does_not_move(capsys):
    code, out, err = run(capsys, "move", "9", "9", "9", "--json")
    assert code == 1
    data = json.loads(out)
    assert data["converged"] is False and data["angles_deg"] is None
    assert data["achieved"] == pytest.approx([1.2, 6.4, 3.0])  # still at rest
    assert len(data["nearest"]) == 3


def test_move_out_of_reach_text_is_one_line(capsys):
    code, out, err = run(capsys, "move", "9", "9", "9")
    assert code == 1 and out == ""
    assert err.count("\n") == 1 and "nearest reachable point" in err


def test_move_text_for_people(capsys):
    code, out, err = run(capsys, "move", "2.0", "5.5", "2.0", "--solver", "ccd", *FAST)
    assert code == 0, err
    assert "target" in out and "ccd" in out and "arrived" in out and "holding" in out


def test_joints_clamps_and_says_so(capsys):
    code, out, err = run(capsys, "joints", "30", "0", "200", "--json", *FAST)
    assert code == 0, err
    data = json.loads(out)
    assert data["clamped"] == ["elbow"]
    assert data["angles_deg"][2] == pytest.approx(150.0)


def test_joints_wrong_count_is_bad_input(capsys):
    code, out, err = run(capsys, "joints", "30", "0")
    assert code == 2 and "2 angles given; the arm has 3 joints" in err


@pytest.mark.parametrize("bad", ["nan", "inf"])
def test_joints_non_finite_is_bad_input(capsys, bad):
    code, out, err = run(capsys, "joints", "0", bad, "0")
    assert code == 2 and "not a finite number" in err


def test_status_json(capsys):
    code, out, err = run(capsys, "status", "--json")
    assert code == 0, err
    servos = json.loads(out)["servos"]
    assert [s["id"] for s in servos] == [1, 2, 3]
    assert all(s["faults"] == [] and s["position_deg"] == 0.0 for s in servos)


def test_scan_finds_the_arm(capsys):
    code, out, err = run(capsys, "scan", "--json", "--ids", "0-10")
    assert code == 0, err
    assert [s["id"] for s in json.loads(out)["servos"]] == [1, 2, 3]


def test_scan_at_the_wrong_baud_finds_nothing(capsys):
    code, out, err = run(capsys, "scan", "--baud", "57600", "--ids", "1-5")
    assert code == 1 and "No servo answered" in out


def test_scan_all_bauds_finds_them_at_their_rate(capsys):
    code, out, err = run(capsys, "scan", "--baud", "all", "--ids", "1-3", "--json")
    servos = json.loads(out)["servos"]
    assert {s["baud"] for s in servos} == {1_000_000} and len(servos) == 3


def test_scan_bad_ids(capsys):
    code, out, err = run(capsys, "scan", "--ids", "5-1")
    assert code == 2 and "--ids" in err


def test_torque_off(capsys):
    code, out, err = run(capsys, "torque", "off", "--json")
    assert code == 0 and json.loads(out)["left"] == "torque off"


def test_feetech_calibration_drives_the_mock_too(capsys):
    code, out, err = run(capsys, "--calibration", "calibration/thesis-arm-sts3215.toml",
                         "move", "2.0", "5.5", "2.0", "--json", *FAST)
    assert code == 0, err
    assert json.loads(out)["error"] <= 0.01


def test_missing_calibration_file(capsys):
    code, out, err = run(capsys, "status", "--calibration", "nope.toml")
    assert code == 2 and "nope.toml: calibration file not found" in err


def test_scan_all_protocols_lists_a_feetech_servo_once(capsys):
    # A Feetech STS servo also answers a Protocol 1.0 ping (as an unknown model): one servo.
    code, out, err = run(capsys, "--port", "sim://?protocol=feetech", "--calibration",
                         "calibration/thesis-arm-sts3215.toml", "scan", "--protocol", "all",
                         "--ids", "1-3", "--json")
    assert code == 0, err
    servos = json.loads(out)["servos"]
    assert [(s["id"], s["protocol"], s["model"]) for s in servos] == [
        (1, "feetech", "STS3215"), (2, "feetech", "STS3215"), (3, "feetech", "STS3215")]


def test_the_upper_body_moves_the_arm_that_reaches_and_reports_that_hand(capsys):
    # No --tip: the target goes to the right arm; the report's tip is the right hand's.
    code, out, err = run(capsys, "--arm", "calibration/upper-body.toml", "move", "--json",
                         *FAST, "--", "-2", "5.5", "2")
    assert code == 0, err
    data = json.loads(out)
    assert data["error"] < 0.01 and data["achieved"][0] == pytest.approx(-2.0, abs=0.01)
    assert set(data["ticks"]) == {"1", "2", "3", "4", "5", "6"}
    assert data["ticks"]["1"] == 2048 and data["ticks"]["4"] != 2048   # the left arm stays


def test_the_so100_arm_has_a_shipped_calibration_and_moves(capsys):
    code, out, err = run(capsys, "--arm", "calibration/so100-arm.toml", "move", "150", "50",
                         "100", "--json", *FAST)
    assert code == 0, err
    data = json.loads(out)
    assert data["converged"] and data["error"] < 0.5 and len(data["ticks"]) == 5


def test_an_interrupted_move_says_how_the_arm_was_left(capsys, monkeypatch):
    from servokin.controller import ArmController

    def interrupted(self, *args, **kwargs):
        self.enable()                   # torque on, as a move under way has it
        raise KeyboardInterrupt

    monkeypatch.setattr(ArmController, "move_to", interrupted)
    code, out, err = run(capsys, "move", "2", "5.5", "2")
    assert code == 130
    assert "stopped: the arm is left holding its position; mock:// closed" in err
    monkeypatch.setattr(ArmController, "move_joints", interrupted)
    code, out, err = run(capsys, "joints", "0", "10", "10", "--torque-off")
    assert code == 130 and "the arm is left with its torque off" in err
