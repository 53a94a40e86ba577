"""``open_arm``: the command line's policy in one call, and the same for both."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

import servokin
from helpers import spy_on
from servokin import api
from servokin.cli import main, session
from servokin.controller import ArmController
from servokin.errors import ConfigError
from servokin.resources import DEFAULT_ARM, shipped_dir
from servokin.sim import options as sim_options

# Quick moves: the simulated servos follow at their own speed in real time.
FAST = {"speed_deg_s": 360.0}


@pytest.fixture
def sim_buses(monkeypatch):
    """Every simulated bus a ``sim://`` URL builds from now on (to look at its servos)."""
    return spy_on(monkeypatch, sim_options, "build_bus")


def _rest_ticks(calibration, arm):
    return {j.servo_id: j.angle_to_ticks(rest).ticks
            for j, rest in zip(calibration.joints, arm.rest_deg)}


def test_the_defaults_are_the_commands_defaults():
    with servokin.open_arm() as arm:
        assert arm.arm.name == "thesis-arm"
        assert arm.calibration.path.endswith("thesis-arm-xl430.toml")
        assert arm.bus.port == "mock://" and arm.bus.protocol == "dxl2"
        assert arm.speed_deg_s == 30.0
        ns = argparse.Namespace(arm=DEFAULT_ARM, calibration=None, port="mock://")
        cli_arm, cli_calibration = session.load_arm_and_calibration(ns)
        assert cli_calibration.joints == arm.calibration.joints
        assert Path(cli_arm.path).resolve() == Path(arm.arm.path).resolve()


def test_mock_servos_start_at_the_rest_pose(thesis, calibration):
    # The elbow's zero is not the servo's centre tick: a centre start would be 90 degrees.
    with servokin.open_arm("mock://") as arm:
        sim = arm.bus.sim
        assert {s.id: s.position for s in sim.servos} == _rest_ticks(calibration, thesis)
        assert arm.present_deg() == pytest.approx(thesis.rest_deg, abs=0.1)


def test_the_controller_opened_directly_starts_at_rest_too(thesis, calibration):
    with ArmController.open("mock://", thesis, calibration) as arm:
        assert {s.id: s.position for s in arm.bus.sim.servos} == _rest_ticks(calibration, thesis)


def test_positions_given_by_the_caller_win(thesis, calibration):
    with ArmController.open("mock://", thesis, calibration,
                            bus_options={"positions": {1: 2048, 2: 2048, 3: 2048}}) as arm:
        assert [s.position for s in arm.bus.sim.servos] == [2048, 2048, 2048]


def test_sim_servos_start_at_the_rest_pose(sim_buses, thesis, calibration):
    with servokin.open_arm("sim://?protocol=dxl2", **FAST) as arm:
        assert type(arm.bus).__name__ == "DynamixelBus"       # through the vendor SDK
        (bus,) = sim_buses
        assert {s.id: s.position for s in bus.servos} == _rest_ticks(calibration, thesis)
        report = arm.move_to((2.0, 5.5, 2.0))
        assert report.reached and report.error <= thesis.tolerance
        assert {s.id: s.position for s in bus.servos} == report.achieved_ticks
    assert all(s.torque for s in bus.servos)                # left holding


def test_a_sim_servo_the_calibration_does_not_know_starts_at_centre(sim_buses):
    with servokin.open_arm("sim://?ids=1,2,3,4") as arm:
        assert arm.present_deg() == pytest.approx((0.0, 0.0, 0.0), abs=0.1)
    assert sim_buses[0].servo(4).position == 2048


def test_a_position_in_the_url_wins(sim_buses):
    with servokin.open_arm("sim://?position=2048") as arm:
        assert arm.bus.port == "sim://?position=2048"          # as given
    assert [s.position for s in sim_buses[0].servos] == [2048, 2048, 2048]


def test_a_command_on_sim_starts_at_rest_as_well(capsys, sim_buses):
    assert main(["status", "--port", "sim://", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [s.position for s in sim_buses[0].servos] == [2048, 2048, 1024]
    assert [s["position_ticks"] for s in data["servos"]] == [2048, 2048, 1024]
    assert [s["position_deg"] for s in data["servos"]] == pytest.approx([0.0, 0.0, 0.0])


def test_the_arm_a_calibration_names_is_used(thesis):
    with servokin.open_arm(calibration="so100-arm-sts3215.toml", **FAST) as arm:
        assert arm.arm.name == "so100-arm" and arm.bus.protocol == "feetech"
        assert arm.move_joints([10, 0, 0, 0, 0]).reached
        assert arm.present_deg()[0] == pytest.approx(10.0, abs=0.2)


def test_objects_work_as_well_as_file_names(thesis, calibration):
    with servokin.open_arm("mock://", thesis, calibration) as arm:
        assert arm.arm is thesis


def test_another_arm_with_several_calibrations_chooses_by_the_ports_protocol(tmp_path):
    for name in ("thesis-arm.toml", "thesis-arm-xl430.toml", "thesis-arm-sts3215.toml"):
        (tmp_path / name).write_text((shipped_dir() / name).read_text())
    arm_file = tmp_path / "thesis-arm.toml"
    with servokin.open_arm("sim://?protocol=feetech", arm=arm_file) as arm:
        assert arm.calibration.path.endswith("thesis-arm-sts3215.toml")
        assert arm.bus.protocol == "feetech"
    # mock:// does not say: two are beside this (user's) arm, and nothing chooses
    with pytest.raises(ConfigError, match="which calibration goes with this arm"):
        servokin.open_arm("mock://", arm=arm_file)
    assert api.calibration_for_arm(arm_file, "dxl2").name == "thesis-arm-xl430.toml"


def test_closing_leaves_the_defined_state():
    with servokin.open_arm(**FAST) as arm:
        arm.move_joints([10.0, 0.0, 20.0])
        sim = arm.bus.sim
    assert arm.left_state == "holding its position" and not arm.bus.is_open
    assert all(s.torque for s in sim.servos)
    with servokin.open_arm(torque_off_on_exit=True, **FAST) as arm:
        arm.move_joints([10.0, 0.0, 20.0])
        sim = arm.bus.sim
    assert arm.left_state == "torque off" and not any(s.torque for s in sim.servos)
