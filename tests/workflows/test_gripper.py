"""The gripper closes on an object and holds it with about the force asked for, not at full
torque; with nothing between its jaws it closes all the way and says it holds nothing.
Asserted on the simulated servo itself (its goal, its load, where its shaft is)."""

from __future__ import annotations

import json

import pytest

from helpers import run_cli, write_six_arm
from servokin.calibration import load_calibration
from servokin.calibration.lerobot import load_lerobot
from servokin.controller import ArmController
from servokin.errors import UsageError
from servokin.kinematics import load_arm
from servokin.sim.mockbus import MockBus
from servokin.sim.servo import ManualClock
from servokin.workflows.gripper import grip, gripper_joint


@pytest.fixture
def arm_and_calibration(tmp_path):
    arm_file, template_file, json_file = write_six_arm(tmp_path)
    arm = load_arm(arm_file)
    return arm, load_lerobot(json_file, load_calibration(template_file), arm)


def _controller(arm, calibration, clock, *, object_pct=None, start_pct=100.0):
    gripper = calibration.joint("gripper")
    positions = {j.servo_id: j.angle_to_ticks(0).ticks for j in calibration.joints}
    positions[gripper.servo_id] = gripper.angle_to_ticks(start_pct).ticks
    objects = {}
    if object_pct is not None:
        objects[gripper.servo_id] = gripper.angle_to_ticks(object_pct).ticks
    bus = MockBus(protocol="feetech", baud=1_000_000, clock=clock, positions=positions,
                  models={j.servo_id: j.model for j in calibration.joints},
                  homing_offsets={j.servo_id: j.homing_offset for j in calibration.joints},
                  objects=objects).open()
    controller = ArmController(arm, calibration, bus, clock=clock, sleep=clock.advance,
                               speed_deg_s=60)
    controller.connect()
    return controller


def test_closing_on_an_object_holds_it_at_about_the_force(arm_and_calibration):
    arm, calibration = arm_and_calibration
    clock = ManualClock(100.0)
    controller = _controller(arm, calibration, clock, object_pct=35.0)
    joint = gripper_joint(calibration, arm)
    report = grip(controller, joint, "close", force_pct=30)
    servo = controller.bus.sim.servo(joint.servo_id)
    assert report.holding and not report.reached
    assert servo.position == round(servo.object_ticks)          # the jaws are on the object
    assert report.position == pytest.approx(35.0, abs=0.2)
    clock.advance(1.0)
    load_pct = abs(servo.read("Present_Load")) / 10
    assert 30 <= load_pct < 40                                  # pressing, at about the limit
    assert servo.torque
    # the goal stays short of closed: no stall at full torque
    assert servo.goal > joint.angle_to_ticks(0).ticks + 100
    state = controller.close(keep_goal=True)
    assert state == "holding its last goal"
    clock.advance(1.0)
    assert abs(servo.read("Present_Load")) / 10 == pytest.approx(load_pct)


def test_a_first_press_at_full_scale_is_corrected_to_about_the_force(arm_and_calibration):
    # Goals far faster than the servo turns: when the shaft meets the object the goal lies far
    # beyond it, and the first load read is the servo's full scale (100 %), which says nothing
    # about how far. Scaling by it once left the jaws pressing at ~70 % for a 25 % force.
    arm, calibration = arm_and_calibration
    clock = ManualClock(100.0)
    controller = _controller(arm, calibration, clock, object_pct=40.0)
    joint = gripper_joint(calibration, arm)
    servo = controller.bus.sim.servo(joint.servo_id)
    loads = []
    read = servo.read

    def spy(name):
        value = read(name)
        if name == "Present_Load":
            loads.append(abs(value) / 10)
        return value

    servo.read = spy
    report = grip(controller, joint, "close", force_pct=25, speed=360)
    assert max(loads) == 100.0                                  # the case: it saturated
    assert report.holding and servo.position == round(servo.object_ticks)
    clock.advance(1.0)
    assert 25 <= abs(read("Present_Load")) / 10 <= 25 * 1.25


def test_closing_on_nothing_closes_and_says_so(arm_and_calibration):
    arm, calibration = arm_and_calibration
    clock = ManualClock(100.0)
    controller = _controller(arm, calibration, clock)
    joint = gripper_joint(calibration, arm)
    report = grip(controller, joint, "close", force_pct=30)
    servo = controller.bus.sim.servo(joint.servo_id)
    assert report.reached and not report.holding
    assert servo.position == joint.min_tick                     # LeRobot's 0 %: range_min
    assert report.load_pct < 5


def test_opening_never_stops_on_load(arm_and_calibration):
    arm, calibration = arm_and_calibration
    clock = ManualClock(100.0)
    controller = _controller(arm, calibration, clock, start_pct=0.0)
    joint = gripper_joint(calibration, arm)
    report = grip(controller, joint, 62.5)
    assert report.reached and not report.holding
    assert controller.bus.sim.servo(joint.servo_id).position == joint.angle_to_ticks(62.5).ticks


def test_cli_gripper_holds_the_simulated_object(tmp_path, capsys):
    arm_file, _, json_file = write_six_arm(tmp_path)
    code, out, err = run_cli(capsys, [
        "--port", "mock://?object=gripper:40", "--arm", str(arm_file), "--calibration",
        str(json_file), "gripper", "close", "--force", "25", "--speed", "300", "--json"])
    assert code == 0, err
    result = json.loads(out)
    assert result["holding"] is True and result["reached"] is False
    assert result["position"] == pytest.approx(40, abs=0.2)
    assert 25 <= result["load_pct"] < 60
    assert result["left"] == "holding its last goal"


@pytest.mark.parametrize("argv, message", [
    (["gripper", "shut"], "expected open, close or a number"),
    (["gripper", "close", "--joint", "elbow"], "no joint 'elbow'"),
    (["gripper", "close", "--force", "150"], "the force must be a positive number of at most 100"),
])
def test_cli_gripper_bad_input(tmp_path, capsys, argv, message):
    arm_file, _, json_file = write_six_arm(tmp_path)
    try:
        code, out, err = run_cli(capsys, ["--arm", str(arm_file), "--calibration",
                                          str(json_file), *argv])
    except SystemExit as stop:              # refused by the parser
        code, err = stop.code, capsys.readouterr().err
    assert code == 2
    assert message in err


def test_a_dynamixel_gripper_stops_on_its_current(tmp_path, capsys):
    """XL330-M288 (a Koch gripper) reports Present_Current, read against Current_Limit."""
    arm_file, _, json_file = write_six_arm(tmp_path, protocol="dxl2")
    code, out, err = run_cli(capsys, [
        "--port", "mock://?object=gripper:50", "--arm", str(arm_file), "--calibration",
        str(json_file), "gripper", "close", "--force", "30", "--speed", "200", "--json"])
    assert code == 0, err
    result = json.loads(out)
    assert result["holding"] is True
    assert result["position"] == pytest.approx(50, abs=0.2)
    assert 30 <= result["load_pct"] < 60


@pytest.mark.parametrize("given", ["gripper", None])
def test_the_gripper_may_be_named_or_found(arm_and_calibration, given):
    arm, calibration = arm_and_calibration
    by_joint = grip(_controller(arm, calibration, ManualClock(100.0), object_pct=35.0),
                    gripper_joint(calibration, arm), "close", force_pct=30)
    by_name = grip(_controller(arm, calibration, ManualClock(100.0), object_pct=35.0), given,
                   "close", force_pct=30)
    assert by_name.holding
    assert by_name == by_joint


def test_a_gripper_name_the_arm_lacks_is_refused(arm_and_calibration):
    arm, calibration = arm_and_calibration
    controller = _controller(arm, calibration, ManualClock(100.0))
    with pytest.raises(UsageError, match="no joint 'claw'"):
        grip(controller, "claw", "close")
