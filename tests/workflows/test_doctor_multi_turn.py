"""doctor says when a Feetech STS servo is in multi-turn mode (Phase bit 4), and only then."""

from __future__ import annotations

from helpers import write_six_arm
from servokin.calibration import load_calibration
from servokin.calibration.lerobot import load_lerobot
from servokin.cli.hardware import arm_sim_bus
from servokin.kinematics import load_arm
from servokin.workflows.doctor import Doctor
from servokin.workflows.probe import opener_for


def _checks(tmp_path, phase_by_id):
    arm_file, template_file, json_file = write_six_arm(tmp_path)
    arm = load_arm(arm_file)
    calibration = load_lerobot(json_file, load_calibration(template_file), arm)
    sim = arm_sim_bus(arm, calibration)
    for servo_id, phase in phase_by_id.items():
        sim.servo(servo_id).poke("Phase", phase)
    opener = opener_for("mock://", sim_buses={"feetech": sim})
    return Doctor(calibration, opener, reads=2).run()


def test_doctor_names_the_servo_in_multi_turn_mode(tmp_path):
    checks = [c for c in _checks(tmp_path, {4: 0x10 | 0x04}) if c.name == "multi_turn"]
    assert [(c.servo_id, c.ok) for c in checks] == [(4, False)]
    assert "multi-turn" in checks[0].message and "Phase" in checks[0].hint


def test_doctor_says_nothing_of_single_turn_servos(tmp_path):
    assert not [c for c in _checks(tmp_path, {4: 0x04}) if c.name == "multi_turn"]
