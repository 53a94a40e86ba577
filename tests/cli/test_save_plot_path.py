"""--save-plot into a folder that takes no files is refused before the arm moves (exit 2),
the same way on every command."""

from __future__ import annotations

import pytest

from servokin.cli import main

UNWRITABLE = "/proc/servokin-qa.png"  # /proc takes no new files, not even from root


@pytest.mark.parametrize("command", [["move", "2", "5.5", "2", "--speed", "200"],
                                     ["joints", "10", "0", "20", "--speed", "200"],
                                     ["plot", "--duration", "0.2"]])
def test_an_unwritable_save_plot_is_refused_up_front(command, capsys):
    code = main([*command, "--save-plot", UNWRITABLE])
    captured = capsys.readouterr()
    assert code == 2, captured.err
    assert "cannot write the plot to /proc/servokin-qa.png" in captured.err
    assert "commanded" not in captured.out and "plotted" not in captured.out
