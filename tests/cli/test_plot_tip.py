"""--plot follows the tip the command moves (--tip), not the arm's first."""

from __future__ import annotations

import pytest

from servokin.cli import main


class _FakePlot:
    def observe(self, *args, **kwargs):
        pass

    def save(self, path):
        pass

    def show_path(self, points):
        pass

    def close(self):
        pass


@pytest.mark.parametrize("tip", ["right_hand", None])
def test_the_plot_is_told_which_tip_moves(tip, monkeypatch, tmp_path, capsys):
    import servokin.plot

    started = {}

    def start(*args, **kwargs):
        started.update(kwargs)
        return _FakePlot()

    monkeypatch.setattr(servokin.plot.LivePlot, "start", staticmethod(start))
    argv = ["--arm", "calibration/upper-body.toml", "move", "-2", "5.5", "2",
            "--save-plot", str(tmp_path / "p.png")] + (["--tip", tip] if tip else [])
    assert main(argv) == 0, capsys.readouterr().err
    assert started["tip"] == tip
