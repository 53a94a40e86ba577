"""A demo too long to be meant is refused at once, not computed in silence."""

from __future__ import annotations

import pytest

from servokin.cli import main


@pytest.mark.parametrize("options", [["--targets", "1000000000"],
                                     ["--targets", "3", "--laps", "1000000"]])
def test_a_huge_demo_is_refused_at_once(options, capsys):
    assert main(["demo", *options]) == 2
    assert "at most 100000 targets in all" in capsys.readouterr().err
