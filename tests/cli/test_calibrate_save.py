"""``servokin calibrate`` never loses a measurement: joint names TOML cannot write bare are
quoted, and when saving fails the calibration is printed and kept in a fallback file."""

from __future__ import annotations

from pathlib import Path

import pytest

import servokin.calibration as calibration_module
from calibrate.test_cli_calibrate import quick_hand, simulated_time  # noqa: F401 (fixtures)
from helpers import THESIS_ARM, THESIS_XL430, run_cli
from servokin.calibration import load_calibration
from servokin.errors import UsageError
from servokin.kinematics import load_arm

ENTERS = "\n" * 5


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
