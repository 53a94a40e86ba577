"""Absurd keyframe times are refused before anything moves, not a traceback mid-play."""

from __future__ import annotations

import pytest

from servokin.cli import main

FILE = """arm = "thesis-arm.toml"
joints = ["shoulder_ud", "shoulder_lr", "elbow"]
[[keyframes]]
pose_deg = [10, 0, 20]
{key} = {value}
"""


@pytest.mark.parametrize("key,value", [("time_s", "1e308"), ("time_s", "1e9"),
                                       ("hold_s", "7200")])
def test_a_keyframe_time_past_an_hour_is_a_file_error(tmp_path, capsys, key, value):
    path = tmp_path / "long.keyframes.toml"
    path.write_text(FILE.format(key=key, value=value), encoding="utf-8")
    assert main(["play", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"keyframes[1].{key}: must be at most 3600 seconds" in err


def test_a_keyframe_time_within_the_bound_still_plays(tmp_path, capsys):
    path = tmp_path / "ok.keyframes.toml"
    path.write_text(FILE.format(key="time_s", value="0.2"), encoding="utf-8")
    assert main(["play", str(path), "--speed", "200"]) == 0
