"""``servokin walk`` end to end: the headless run's numbers are the walk's own, the images are
written (by the walk view's own process), bad options fail before anything runs."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from servokin.kinematics import load_arm
from servokin.workflows.walk import Walk, load_skeletons

from helpers import run_cli


def pure_summary(frames: int, **options) -> dict:
    arm = load_arm("calibration/human.toml")
    poses, names = load_skeletons(arm, "calibration/human-walk.keyframes.toml")
    walk = Walk(arm, poses, skeleton_names=names, **options)
    walk.step(frames)
    return walk.summary()


def test_frames_n_prints_where_the_rule_puts_the_figure(capsys):
    code, out, _ = run_cli(capsys, ["walk", "--frames", "1700", "--path-size", "6", "4",
                                    "--json"])
    assert code == 0
    result = json.loads(out)
    assert result["arm"] == "human"
    # 1700 frames * 5 / 1000 = 8.5 units: past the 6-unit first side, 2.5 up the second
    assert result["distance"] == pytest.approx(8.5)
    assert result["corners"] == 1 and result["heading_deg"] == 0.0
    assert result["position"] == pytest.approx([3.0, 0.0, -2.0 + 2.5])
    assert result["skeleton"] == {"from": "stride 3", "to": "stride 4", "fraction": 0.5}
    expected = pure_summary(1700, path_size=(6.0, 4.0))
    assert {k: result[k] for k in expected} == expected


def test_text_output_says_where_and_which_hand(capsys):
    code, out, _ = run_cli(capsys, ["walk", "--frames", "300", "--ball", "-1.4", "5.2", "2"])
    assert code == 0
    assert "right_hand reaches it by ccd" in out
    assert "0 corners turned" in out and "1.500 unit" in out


@pytest.mark.slow
def test_save_plot_and_frames_come_from_the_walk_view(capsys, tmp_path):
    pytest.importorskip("pyqtgraph")
    pytest.importorskip("PySide6")
    plot = tmp_path / "walk.png"
    frames = tmp_path / "frames"
    code, out, err = run_cli(capsys, ["walk", "--frames", "12", "--speed", "50",
                                      "--save-plot", str(plot), "--save-frames", str(frames),
                                      "--json"])
    assert code == 0, err
    result = json.loads(out)
    assert result["saved_plot"] == str(plot) and result["saved_frames"] == 12
    assert sorted(os.listdir(frames)) == [f"frame-{k:05d}.png" for k in range(1, 13)]
    expected = pure_summary(12, speed=50.0)
    assert {k: result[k] for k in expected} == expected
    from pyqtgraph.Qt import QtGui

    from tests.plot.test_window import pixels

    image = pixels(QtGui.QImage(str(plot)))
    ball = np.all(np.abs(image.astype(int) - (224, 0, 122)) <= 40, axis=-1)
    skin = np.all(np.abs(image.astype(int) - (236, 196, 160)) <= 40, axis=-1)
    assert ball.any() and skin.sum() > 200
    first = pixels(QtGui.QImage(str(frames / "frame-00001.png")))
    assert not np.array_equal(first, pixels(QtGui.QImage(str(frames / "frame-00012.png"))))


@pytest.mark.parametrize("argv,message", [
    (["walk", "--save-plot", "x.png"], "--save-plot needs --frames"),
    (["walk", "--save-frames", "d"], "--save-frames needs --frames"),
    (["--arm", "upper-body.toml", "walk", "--frames", "3"], "not a whole figure"),
    (["walk", "--frames", "3", "--ball", "nan", "5", "2"], "--ball"),
    (["walk", "--frames", "3", "--save-plot", "walk.jpg"], "PNG"),
])
def test_bad_options_fail_with_one_line(capsys, argv, message):
    code, out, err = run_cli(capsys, argv)
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv", [["walk", "--path-size", "0", "3", "--frames", "2"],
                                  ["walk", "--speed", "0", "--frames", "2"],
                                  ["walk", "--frames", "0"]])
def test_bad_numbers_are_refused_by_the_parser(capsys, argv):
    with pytest.raises(SystemExit) as exit_info:
        run_cli(capsys, argv)
    assert exit_info.value.code == 2


def test_fk_and_arm_show_take_the_figure(capsys):
    code, out, _ = run_cli(capsys, ["--arm", "human.toml", "arm", "show"])
    assert code == 0
    for tip in ("left_hand", "right_hand", "head", "left_foot", "right_foot"):
        assert tip in out
    code, out, _ = run_cli(capsys, ["--arm", "human.toml", "fk", "--json"] + ["0"] * 16)
    assert code == 0
    tips = json.loads(out)["tips"]
    assert tips["left_hand"] == pytest.approx([1.2, 6.4, 3.0])
    assert tips["left_foot"] == pytest.approx([0.6, 0.0, 0.6])
