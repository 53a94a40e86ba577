"""``servokin record`` never loses what it captured: a save that fails (a full disk) prints
the keyframes and keeps them in a fallback file, as ``calibrate`` does with a measurement; a
control character in the file's name is saved (escaped in the file's comment) and shown
escaped, never raw, in what the command prints."""

from __future__ import annotations

from pathlib import Path

import pytest

import servokin.workflows.keyframes as keyframes
import servokin.workflows.simulated_hand as simhand
from helpers import run_cli
from servokin.errors import UsageError
from servokin.workflows.keyframes import load_keyframes


@pytest.fixture(autouse=True)
def quick_hand(monkeypatch):
    monkeypatch.setattr(simhand, "HAND_SPEED_DEG_S", 2000.0)


def test_a_full_disk_keeps_the_recording(capsys, monkeypatch, tmp_path):
    out = tmp_path / "wave.toml"
    real = keyframes.atomic_write_text

    def disk_full(target, text):
        if Path(target) == out:
            raise UsageError(f"cannot write {target}: No space left on device; it was left "
                             "as it was")
        return real(target, text)

    monkeypatch.setattr(keyframes, "atomic_write_text", disk_full)
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(capsys, ["record", str(out), "--simulate-hand"],
                           monkeypatch=monkeypatch, stdin="\n\n\nq\n")
    assert code == 2 and not out.exists()
    assert "No space left on device" in err and "is not lost" in err
    assert "[[keyframes]]" in err and "pose_deg = " in err          # printed
    (kept,) = tmp_path.glob("wave.unsaved-*.toml")
    assert str(kept) in err
    assert len(load_keyframes(kept).keyframes) == 3


def test_a_control_character_in_the_name_is_saved_and_shown_escaped(capsys, monkeypatch,
                                                                    tmp_path):
    out = tmp_path / "a\x01b.toml"
    code, stdout, err = run_cli(capsys, ["record", str(out), "--simulate-hand"],
                                monkeypatch=monkeypatch, stdin="\n\nq\n")
    assert code == 0, err
    assert "Traceback" not in err and "\x01" not in stdout + err
    assert "a\\x01b.toml" in stdout
    assert len(load_keyframes(out).keyframes) == 2
    text = out.read_text(encoding="utf-8")
    assert "a\\x01b.toml" in text and "\x01" not in text           # the comment, escaped
