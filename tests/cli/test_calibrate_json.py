"""``calibrate -o NAME.json`` would write TOML into a file every command reads as LeRobot's
JSON: refused before anything is measured, with the way to a LeRobot file."""

from __future__ import annotations

from helpers import run_cli

ENTERS = "\n" * 20


def test_calibrate_refuses_a_json_output(capsys, monkeypatch, tmp_path):
    out = tmp_path / "mine.json"
    code, stdout, err = run_cli(capsys, ["calibrate", "--simulate-hand", "-o", str(out)],
                                monkeypatch=monkeypatch, stdin=ENTERS)
    assert code == 2 and not out.exists()
    assert ".json file is read as a LeRobot one" in err and "--to-lerobot" in err
    assert stdout == ""


def test_calibrate_to_a_toml_name_still_works(capsys, monkeypatch, tmp_path):
    out = tmp_path / "mine.toml"
    code, _, err = run_cli(capsys, ["calibrate", "--simulate-hand", "-o", str(out)],
                           monkeypatch=monkeypatch, stdin=ENTERS)
    assert code == 0, err
    assert out.is_file()
