"""An output path nobody can write to is one clear error (exit 2), found before the work."""

from __future__ import annotations

import pytest

from servokin.cli import main
from servokin.errors import UsageError
from servokin.fileio import atomic_write_text

UNWRITABLE = "/proc/servokin-qa.toml"  # /proc takes no new files, not even from root


def test_record_to_an_unwritable_folder_is_refused_before_recording(capsys):
    code = main(["record", UNWRITABLE, "--rate", "20", "--duration", "0.2",
                 "--simulate-hand"])
    captured = capsys.readouterr()
    assert code == 2
    assert "cannot write to the folder /proc" in captured.err
    assert "sampling" not in captured.out  # refused before the arm was touched


def test_calibrate_to_an_unwritable_folder_is_refused_up_front(capsys):
    assert main(["calibrate", "--simulate-hand", "--output", UNWRITABLE]) == 2
    assert "cannot write to the folder /proc" in capsys.readouterr().err


def test_the_atomic_write_turns_os_errors_into_one_usage_error(tmp_path):
    with pytest.raises(UsageError, match="cannot write"):
        atomic_write_text(UNWRITABLE, "x = 1\n")
    folder = tmp_path / "a-folder.toml"
    folder.mkdir()
    with pytest.raises(UsageError, match="cannot write"):
        atomic_write_text(folder, "x = 1\n")  # replacing a folder by a file
    assert folder.is_dir() and not list(tmp_path.glob(".a-folder.toml.*"))
