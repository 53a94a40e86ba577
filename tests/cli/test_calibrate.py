"""``servokin calibrate`` end to end: mock:// and sim:// with the simulated hand, Enter
presses piped on standard input, Ctrl-C and refusals."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import servokin.calibration as calibration_module
import servokin.cli.calibrate as calibrate_cli
import servokin.workflows.simulated_hand as simhand
from servokin.calibration import load_calibration
from servokin.cli import main
from servokin.errors import UsageError
from servokin.kinematics import load_arm

from helpers import THESIS_ARM, THESIS_XL430, run_cli, spy_on_controllers

ENTERS = "\n" * 5      # zero, range, three directions
SHIPPED = Path("calibration/thesis-arm-xl430.toml")


@pytest.fixture(autouse=True)
def quick_hand(monkeypatch):
    """A quick hand, so that a whole run takes few readings; it still lingers at each stop
    long enough for the wizard's 50 readings a second to see the stop."""
    monkeypatch.setattr(simhand, "HAND_SPEED_DEG_S", 1500.0)
    monkeypatch.setattr(simhand, "STOP_DWELL_S", 0.1)


@pytest.fixture(autouse=True)
def simulated_time(monkeypatch):
    """The command's controller (and so the wizard and the hand, which keep its time) runs on
    a simulated clock. In wall time a busy machine held the wizard's readings back for longer
    than the hand lingered at a stop, and the range came out short (2666 for 2780)."""
    from servokin.sim.servo import ManualClock

    real = calibrate_cli.open_controller

    def on_a_simulated_clock(*args, **kwargs):
        controller = real(*args, **kwargs)
        clock = ManualClock(100.0)
        controller.clock, controller.sleep = clock, clock.advance
        return controller

    monkeypatch.setattr(calibrate_cli, "open_controller", on_a_simulated_clock)


@pytest.fixture
def run(monkeypatch, capsys):
    return lambda *argv, stdin=ENTERS: run_cli(capsys, argv, monkeypatch=monkeypatch,
                                               stdin=stdin)


@pytest.fixture
def opened(monkeypatch):
    """The controllers the command opened (to look at the servos afterwards)."""
    return spy_on_controllers(monkeypatch, calibrate_cli)


@pytest.mark.parametrize("port", ["mock://", "sim://?protocol=dxl2"])
def test_a_whole_run_writes_a_calibration_that_loads(run, tmp_path, port, opened):
    out_file = tmp_path / "mine.toml"
    code, out, err = run("--port", port, "calibrate", "--simulate-hand", "-o", str(out_file))
    assert code == 0, err
    saved = load_calibration(out_file, load_arm("calibration/thesis-arm.toml"))
    shipped = load_calibration(SHIPPED)
    for got, want in zip(saved.joints, shipped.joints):
        assert (got.servo_id, got.zero_tick, got.direction) == (want.servo_id, want.zero_tick,
                                                                 want.direction)
        assert abs(got.min_tick - want.min_tick) <= 1 and abs(got.max_tick - want.max_tick) <= 1
    assert saved.arm == "thesis-arm.toml"
    # The final table of the range step: minimum, present, maximum of each joint.
    assert "min" in out and "present" in out and "max" in out and "readings in" in out
    assert "direction +1" in out and "direction -1" in out
    assert f"wrote {out_file}" in out
    assert "measured with `servokin calibrate`" in out_file.read_text()
    (ctl,) = opened
    assert not ctl.bus.is_open and ctl.torque_on is False


def test_json_reports_the_file_and_the_joints(run, tmp_path):
    out_file = tmp_path / "mine.toml"
    code, out, err = run("calibrate", "--simulate-hand", "-o", str(out_file), "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["file"] == str(out_file) and data["left"] == "torque off"
    assert data["joints"]["elbow"]["range_deg"] == [0.0, 150.0]
    assert data["samples"] > 10
    assert "Torque is OFF" in err       # the conversation goes to stderr with --json


def test_ctrl_c_leaves_the_old_file_untouched_and_the_torque_off(run, tmp_path, monkeypatch,
                                                                 opened):
    out_file = tmp_path / "mine.toml"
    out_file.write_text("old contents\n")

    def ctrl_c(self, joint_name, degrees=15.0):
        if joint_name == "shoulder_lr":
            raise KeyboardInterrupt
        return real(self, joint_name, degrees)

    real = simhand.SimulatedHand.nudge_positive
    monkeypatch.setattr(simhand.SimulatedHand, "nudge_positive", ctrl_c)
    code, out, err = run("calibrate", "--simulate-hand", "-o", str(out_file), "--force")
    assert code == 130
    assert out_file.read_text() == "old contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.toml"]   # no temporary left
    assert "was not written; torque is off" in err
    (ctl,) = opened
    assert not ctl.bus.is_open
    assert not any(ctl.bus.sim.servo(i).torque for i in (1, 2, 3))


def test_a_refused_range_writes_nothing(run, tmp_path, monkeypatch):
    def sweep_without_elbow(self):
        self.start({j.servo_id: [j.min_tick, j.max_tick] for j in self.truth.joints
                    if j.joint != "elbow"})

    monkeypatch.setattr(simhand.SimulatedHand, "start_sweep", sweep_without_elbow)
    out_file = tmp_path / "mine.toml"
    code, out, err = run("calibrate", "--simulate-hand", "-o", str(out_file))
    assert code == 2
    assert "range refused: joint elbow" in err and err.count("\n") == 1
    assert not out_file.exists()


def test_input_that_ends_early_is_a_clear_error(run, tmp_path):
    out_file = tmp_path / "mine.toml"
    code, out, err = run("calibrate", "--simulate-hand", "-o", str(out_file), stdin="\n\n")
    assert code == 2
    assert "input ended during the direction step" in err
    assert not out_file.exists()


def test_a_shipped_file_is_never_replaced_without_a_yes(run):
    before = SHIPPED.read_bytes()
    code, out, err = run("calibrate", "--simulate-hand", "-o", str(SHIPPED), "--force")
    assert code == 2
    assert "ships" in err
    assert SHIPPED.read_bytes() == before


def test_an_existing_file_needs_force(run, tmp_path):
    out_file = tmp_path / "mine.toml"
    out_file.write_text("mine\n")
    code, out, err = run("calibrate", "--simulate-hand", "-o", str(out_file))
    assert code == 2 and "--force" in err
    assert out_file.read_text() == "mine\n"


@pytest.mark.parametrize("argv, words", [
    (("calibrate",), "add --simulate-hand"),
    (("--port", "sim://?protocol=dxl2", "calibrate"), "add --simulate-hand"),
    (("--port", "/dev/ttyNOTHERE0", "calibrate", "--simulate-hand"), "only works on mock://"),
])
def test_the_simulated_hand_goes_with_a_simulated_arm(run, argv, words):
    code, out, err = run(*argv)
    assert code == 2 and words in err


def test_default_output(tmp_path, monkeypatch):
    import argparse

    from servokin.resources import DEFAULT_ARM

    arm = load_arm("calibration/thesis-arm.toml")
    ns = argparse.Namespace(calibration=None, arm=DEFAULT_ARM)
    # Shipped arm and calibration: a new file in the current folder, not among the shipped.
    assert calibrate_cli.default_output(ns, arm) == Path("thesis-arm-calibration.toml")
    ns = argparse.Namespace(calibration=str(SHIPPED), arm=DEFAULT_ARM)
    assert calibrate_cli.default_output(ns, arm) == Path("thesis-arm-calibration.toml")
    # The user's own calibration: recalibrate it (replaced only after a yes or --force).
    mine = tmp_path / "my-cal.toml"
    mine.write_text(SHIPPED.read_text())
    ns = argparse.Namespace(calibration=str(mine), arm=DEFAULT_ARM)
    assert calibrate_cli.default_output(ns, arm) == mine
    # The user's own arm: beside it, where `--arm` alone finds it.
    own_arm = tmp_path / "myarm.toml"
    own_arm.write_text(Path("calibration/thesis-arm.toml").read_text())
    ns = argparse.Namespace(calibration=None, arm=str(own_arm))
    assert calibrate_cli.default_output(ns, load_arm(own_arm)) == tmp_path / \
        "myarm-calibration.toml"


def test_help_has_an_example(capsys):
    with pytest.raises(SystemExit):
        main(["calibrate", "--help"])
    out = capsys.readouterr().out
    assert "example:" in out and "servokin calibrate --simulate-hand" in out


# -- a measurement is never lost ----------------------------------------------------------


def _renamed(tmp_path: Path, new: str) -> tuple[Path, Path]:
    """The thesis arm and its XL430 calibration with shoulder_ud called ``new``."""
    arm = tmp_path / "arm.toml"
    arm.write_text(Path(THESIS_ARM).read_text().replace("shoulder_ud", new), encoding="utf-8")
    cal = tmp_path / "cal.toml"
    cal.write_text(Path(THESIS_XL430).read_text().replace("thesis-arm.toml", str(arm))
                   .replace("[joints.shoulder_ud]", f'[joints."{new}"]'), encoding="utf-8")
    return arm, cal


@pytest.mark.parametrize("name", ["schulter_äöü", "肩"])
def test_a_non_ascii_joint_name_is_saved_and_loads_again(tmp_path, capsys, monkeypatch, name):
    arm, cal = _renamed(tmp_path, name)
    out = tmp_path / "mine.toml"
    code, _, err = run_cli(capsys, ["--arm", str(arm), "--calibration", str(cal), "calibrate",
                                    "--simulate-hand", "-o", str(out)],
                           monkeypatch=monkeypatch, stdin=ENTERS)
    assert code == 0, err
    saved = load_calibration(out, load_arm(arm))
    assert saved.joint_names[0] == name


def test_a_failed_save_prints_the_measurement_and_keeps_it(tmp_path, capsys, monkeypatch):
    out = tmp_path / "mine.toml"
    real = calibration_module.atomic_write_text

    def disk_full(target, text):
        if Path(target) == out:
            raise UsageError(f"cannot write {target}: No space left on device; it was left "
                             "as it was")
        return real(target, text)

    monkeypatch.setattr(calibration_module, "atomic_write_text", disk_full)
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(capsys, ["calibrate", "--simulate-hand", "-o", str(out)],
                           monkeypatch=monkeypatch, stdin=ENTERS)
    assert code == 2
    assert not out.exists()
    assert "No space left on device" in err and "the measurement is not lost" in err
    assert "[joints.shoulder_ud]" in err and "zero_tick = 2048" in err   # printed
    (kept,) = tmp_path.glob("mine.unsaved-*.toml")
    assert str(kept) in err
    saved = load_calibration(kept, load_arm(THESIS_ARM))
    assert saved.joint("elbow").max_tick == pytest.approx(2780, abs=1)
