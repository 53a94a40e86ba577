"""A hardware fault ends a move at the next reading: the joints that are still healthy are
held where they are (short of their targets), the faulty joint is named, and the error is a
ServoHardwareError (exit 3). Asserted on the simulated servos' own state."""

from __future__ import annotations

import pytest

from servokin.calibration import load_calibration
from servokin.controller import OBSERVE_PERIOD_S
from servokin.errors import ServoHardwareError

from .test_patience import rig

TARGET_DEG = [60.0, 30.0, 120.0]       # far: at 10 deg/s a move of about 10 s
SPEED_DEG_S = 10.0


def _latch_during(controller, sim, servo_id: int, after_s: float) -> dict:
    """Make ``servo_id`` latch an overload ``after_s`` into the next move (on the
    controller's clock, which only its own sleeps advance); returns when it latched."""
    clock = controller.clock
    start = clock()
    latched: dict = {}
    sleep = controller.sleep

    def sleeping(seconds):
        sleep(seconds)
        if not latched and clock() - start >= after_s:
            sim.servo(servo_id).inject_fault("overload")
            latched["at"] = clock()

    controller.sleep = sleeping
    return latched


def _check_stopped_at_once(controller, sim, latched, error, faulty_id: int) -> None:
    assert "at" in latched
    # within one reading period (and the control period the reading waits for)
    assert controller.clock() - latched["at"] <= OBSERVE_PERIOD_S + 1 / controller.rate_hz
    joint = controller.calibration.by_id(faulty_id).joint
    assert joint in str(error) and "overload" in str(error) and error.exit_code == 3
    assert error.servo_id == faulty_id
    targets = controller.calibration.angles_to_ticks(TARGET_DEG)[0]
    for servo in sim.servos:
        if servo.id == faulty_id:
            assert not servo.torque                      # its shutdown cut the torque
            continue
        assert servo.torque and servo.goal == servo.position     # held where it is
        assert abs(servo.position - targets[servo.id]) > 100       # well short of its target


@pytest.mark.parametrize("protocol", ["dxl2", "feetech"])
def test_an_overload_mid_move_ends_the_move_at_the_next_reading(thesis, clock, protocol):
    controller, sim = rig(thesis, clock, protocol, _no_faults())
    controller.connect()
    controller.speed_deg_s = SPEED_DEG_S
    latched = _latch_during(controller, sim, 2, 0.4)
    with pytest.raises(ServoHardwareError) as caught:
        controller.move_joints(TARGET_DEG)
    _check_stopped_at_once(controller, sim, latched, caught.value, 2)
    controller.close()


def test_an_overload_ends_a_planned_sequence_too(thesis, clock):
    controller, sim = rig(thesis, clock, "dxl2", _no_faults())
    controller.connect()
    controller.speed_deg_s = SPEED_DEG_S
    latched = _latch_during(controller, sim, 3, 0.4)
    poses = [[a * k / 20 for a in TARGET_DEG] for k in range(1, 21)]
    with pytest.raises(ServoHardwareError) as caught:
        controller.follow(poses, rate_hz=2.0)
    _check_stopped_at_once(controller, sim, latched, caught.value, 3)
    controller.close()


def test_an_error_byte_the_second_read_does_not_confirm_is_let_go(thesis, clock):
    controller, sim = rig(thesis, clock, "dxl2", _no_faults())
    controller.connect()
    controller.bus._note_faults(2, ("hardware error (a stray reply's error byte)",))
    report = controller.move_joints([10.0, 5.0, 80.0])
    assert report.reached


def _no_faults():
    from servokin.sim import FaultConfig

    return FaultConfig()


def test_the_command_line_move_ends_at_the_fault_with_exit_3(capsys):
    from servokin.cli import main
    from servokin.sim import BUSES

    port = "sim://fault-ends-joints?protocol=dxl2&hw-error=2:overload@60"
    try:
        code = main(["--port", port, "joints", *map(str, TARGET_DEG), "--speed", "10"])
        err = capsys.readouterr().err
        assert code == 3 and "shoulder_lr" in err and "overload" in err
        assert "stopped at once" in err
        sim = BUSES.get("fault-ends-joints")
        calibration = load_calibration("calibration/thesis-arm-xl430.toml")
        targets = calibration.angles_to_ticks(TARGET_DEG)[0]
        for servo in sim.servos:
            if servo.id != 2:       # held short of the targets, which are seconds away
                assert servo.torque and servo.goal == servo.position
                assert abs(servo.position - targets[servo.id]) > 100
    finally:
        BUSES.reset()
