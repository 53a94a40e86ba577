"""Transient faults never abort a move; a servo that stays silent does, naming itself.

The thesis arm's controller drives the real drivers (the unmodified SDKs) over ``sim://``,
with replies dropped and garbled; the servos run on a manual clock that the controller's
sleeps advance. Assertions are on the simulated servos' own state.
"""

from __future__ import annotations

import itertools
import random

import pytest

from servokin import servos as tables
from servokin.buses.factory import open_bus
from servokin.calibration import load_calibration
from servokin.controller import ArmController
from servokin.errors import CommunicationError, ServoSilentError
from servokin.sim import BUSES, FaultConfig, SimBus, SimServo

from helpers import run_cli

CALIBRATIONS = {"dxl2": "calibration/thesis-arm-xl430.toml",
                "feetech": "calibration/thesis-arm-sts3215.toml"}
_names = itertools.count()


@pytest.fixture(autouse=True)
def _fresh_registry():
    BUSES.reset()
    yield
    BUSES.reset()


def rig(thesis, clock, protocol: str, faults: FaultConfig, *, retries: int = 2, **options):
    """(controller, simulated bus) for the thesis arm on ``protocol``."""
    calibration = load_calibration(CALIBRATIONS[protocol], thesis)
    servos = [SimServo(tables.model(j.model), j.servo_id, clock=clock, baud=calibration.baud,
                       position=j.angle_to_ticks(0.0).ticks) for j in calibration.joints]
    sim = SimBus(protocol, servos, faults=faults, host_baud=calibration.baud)
    name = f"patience{next(_names)}"
    BUSES.add(name, sim)
    bus = open_bus(f"sim://{name}", protocol, baud=calibration.baud, latency_ms=1, retries=retries,
                   models={j.servo_id: j.model for j in calibration.joints})
    controller = ArmController(thesis, calibration, bus, clock=clock, sleep=clock.advance,
                               speed_deg_s=240.0, **options)
    return controller, sim


def random_moves(controller, sim, moves: int, seed: int) -> tuple[int, list[str]]:
    """(moves done, errors) over ``moves`` random joint moves inside the range; after each,
    every servo must hold the controller's goal."""
    rng = random.Random(seed)
    errors = []
    done = 0
    for _ in range(moves):
        angles = [rng.uniform(*j.angle_range_deg) for j in controller.calibration.joints]
        try:
            report = controller.move_joints(angles)
        except CommunicationError as error:
            errors.append(str(error))
            continue
        done += 1
        for servo in sim.servos:
            assert servo.torque
            assert servo.goal == report.commanded_ticks[servo.id]
    return done, errors


@pytest.mark.parametrize("protocol", ["dxl2", "feetech"])
def test_lost_and_garbled_replies_do_not_abort_moves(thesis, clock, protocol):
    faults = FaultConfig(drop=0.25, corrupt=0.05, seed=3)
    # One retry per transaction, so that many of the faults outlive the bus's own retries and
    # reach the controller (a Fast Sync Read is one reply a cycle: at two retries they rarely do)
    controller, sim = rig(thesis, clock, protocol, faults, retries=1)
    controller.connect()
    done, errors = random_moves(controller, sim, 25, seed=1)
    assert errors == [] and done == 25
    assert controller.faults_absorbed > 0          # the faults did reach the controller
    assert sim.counts["drop"] > 20
    controller.close()


def test_without_patience_the_same_faults_abort_moves(thesis, clock):
    faults = FaultConfig(drop=0.25, corrupt=0.05, seed=3)
    controller, sim = rig(thesis, clock, "dxl2", faults, retries=1, fault_patience_s=0.0)
    try:
        controller.connect()
    except CommunicationError:
        return                                     # it did not even get connected
    _, errors = random_moves(controller, sim, 25, seed=1)
    assert errors


@pytest.mark.parametrize("protocol", ["dxl2", "feetech"])
def test_a_servo_that_stays_silent_fails_the_move_naming_it(thesis, clock, protocol):
    controller, sim = rig(thesis, clock, protocol, FaultConfig())
    controller.connect()
    controller.move_joints([10.0, 0.0, 60.0])
    silent = sim.servo(2)
    sim.servos.remove(silent)                      # its cable comes loose
    started = clock()
    with pytest.raises(ServoSilentError) as caught:
        controller.move_joints([20.0, 10.0, 70.0])
    error = caught.value
    assert error.servo_id == 2
    assert "servo 2" in str(error) and "tries" in str(error)
    assert error.tries >= 2
    assert 0.5 <= error.silent_s <= clock() - started
    assert isinstance(error, CommunicationError)   # exit code 3, as before


def test_patience_in_tries(thesis, clock):
    controller, sim = rig(thesis, clock, "dxl2", FaultConfig(), fault_patience_s=60.0,
                          fault_patience_tries=4)
    controller.connect()
    sim.servos.remove(sim.servo(3))
    with pytest.raises(ServoSilentError) as caught:
        controller.move_joints([20.0, 10.0, 70.0])
    assert caught.value.servo_id == 3 and caught.value.tries == 4


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf")])
def test_patience_must_be_a_sane_time(thesis, clock, bad):
    with pytest.raises(Exception, match="patience"):
        rig(thesis, clock, "dxl2", FaultConfig(), fault_patience_s=bad)


def test_torque_off_is_never_refused_over_a_hardware_fault(capsys):
    """A servo in overload (latched) is the first one a user wants limp: `torque off` turns
    torque off on every servo, the faulted one included, and succeeds."""
    calibration = CALIBRATIONS["feetech"]
    sim = SimBus("feetech", [SimServo(tables.model("STS3215"), i, baud=1_000_000)
                             for i in (1, 2, 3)])
    for servo in sim.servos:
        servo.write("Torque_Enable", 1)
    sim.servo(2).inject_fault("overload")
    BUSES.add("faulted", sim)
    assert sim.servo(2).faults
    code, out, err = run_cli(capsys, ["--port", "sim://faulted", "--calibration", calibration,
                                      "torque", "off"])
    assert code == 0, err
    assert not any(servo.torque for servo in sim.servos)
    # torque on is still refused while the servo reports the fault
    code, _, err = run_cli(capsys, ["--port", "sim://faulted", "--calibration", calibration,
                                    "torque", "on"])
    assert code == 3 and "overload" in err
