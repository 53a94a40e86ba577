"""An arm file's ``urdf = "..."`` names a file beside the arm file: never one of that name
in the current folder, nor a shipped one (another arm would be read without a word); and
``arm show`` names the file read."""

from __future__ import annotations

import json
import shutil

import pytest

from helpers import run_cli
from servokin.errors import ConfigError
from servokin.kinematics import load_arm
from servokin.resources import shipped_dir

POINTER = 'urdf = "so101.urdf"\n'


@pytest.fixture
def arm_file(tmp_path):
    folder = tmp_path / "mine"
    folder.mkdir()
    path = folder / "my-arm.toml"
    path.write_text(POINTER, encoding="utf-8")
    return path


def test_not_a_shipped_file_of_that_name(arm_file):
    with pytest.raises(ConfigError, match="URDF file not found") as caught:
        load_arm(arm_file)
    assert str(arm_file.parent / "so101.urdf") in str(caught.value)


def test_not_a_file_of_that_name_in_the_current_folder(arm_file, tmp_path, monkeypatch):
    shutil.copy(shipped_dir() / "so101.urdf", tmp_path / "so101.urdf")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match="URDF file not found"):
        load_arm(arm_file)


def test_the_file_beside_it_is_read_and_named(capsys, arm_file):
    beside = arm_file.parent / "so101.urdf"
    shutil.copy(shipped_dir() / "so101.urdf", beside)
    code, out, _ = run_cli(capsys, ["arm", "show", str(arm_file)])
    assert code == 0 and out.splitlines()[0].endswith(f"from {beside}")
    code, out, _ = run_cli(capsys, ["arm", "show", str(arm_file), "--json"])
    assert json.loads(out)["urdf"] == str(beside)
