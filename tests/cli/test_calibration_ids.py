"""A calibration file with an id the servo cannot have is refused when loaded (exit 2),
not a traceback from the bus when the id is first sent."""

from __future__ import annotations

from pathlib import Path

import pytest

from servokin import calibration as cal
from servokin.cli import main
from servokin.errors import ConfigError
from servokin.resources import resolve


def _with_elbow_id(tmp_path: Path, servo_id: str) -> Path:
    shipped = Path(resolve("thesis-arm-xl430.toml")).read_text(encoding="utf-8")
    arm = Path(resolve("thesis-arm.toml")).as_posix()
    text = shipped.replace('arm = "thesis-arm.toml"', f'arm = "{arm}"')
    text = text.replace("id = 3", f"id = {servo_id}")
    path = tmp_path / "my-arm.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("servo_id", ["300", "254", "253", "-1"])
def test_an_impossible_id_is_a_config_error_naming_the_joint(tmp_path, servo_id):
    path = _with_elbow_id(tmp_path, servo_id)
    with pytest.raises(ConfigError, match=r"joints\.elbow.*servo id .* 0\.\.252"):
        cal.load_calibration(path)


def test_status_with_id_300_exits_2_without_a_traceback(tmp_path, capsys):
    path = _with_elbow_id(tmp_path, "300")
    assert main(["status", "--calibration", str(path)]) == 2
    assert "servo id 300" in capsys.readouterr().err


def test_the_highest_id_still_loads(tmp_path):
    assert cal.load_calibration(_with_elbow_id(tmp_path, "252")).joint("elbow").servo_id == 252
