"""doctor reports servos whose Homing_Offset is not the one the calibration records."""

from __future__ import annotations

from helpers import write_six_arm
from servokin.calibration import load_calibration
from servokin.calibration.lerobot import load_lerobot
from servokin.cli.hardware import arm_sim_bus
from servokin.kinematics import load_arm
from servokin.workflows.doctor import Doctor
from servokin.workflows.probe import opener_for


def test_doctor_names_the_servo_whose_offset_differs(tmp_path):
    arm_file, template_file, json_file = write_six_arm(tmp_path)
    arm = load_arm(arm_file)
    calibration = load_lerobot(json_file, load_calibration(template_file), arm)
    sim = arm_sim_bus(arm, calibration)
    sim.servo(2).poke("Homing_Offset", -200)          # recalibrated since the file was written
    opener = opener_for("mock://", sim_buses={"feetech": sim})
    checks = [c for c in Doctor(calibration, opener, reads=2).run() if c.name == "homing_offset"]
    assert len(checks) == 6
    bad = [c for c in checks if not c.ok]
    assert [(c.joint, c.data) for c in bad] == [
        ("shoulder_lift", {"homing_offset": -200, "expected": 153})]
    assert "353 ticks" in bad[0].message
    assert "calibrated again" in bad[0].hint


def test_doctor_passes_a_matching_lerobot_arm(tmp_path, capsys):
    import json

    from helpers import run_cli

    arm_file, _, json_file = write_six_arm(tmp_path)
    code, out, err = run_cli(capsys, ["--arm", str(arm_file), "--calibration", str(json_file),
                                      "doctor", "--json"])
    assert code == 0, err
    found = json.loads(out)
    checks = found["checks"] if isinstance(found, dict) else found
    offsets = [c for c in checks if c["name"] == "homing_offset"]
    assert len(offsets) == 6 and all(c["ok"] for c in offsets)
