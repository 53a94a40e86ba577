"""The demo on mock:// with nobody watching a window runs its moves in a time lapse (the
in-memory servos follow the controller's clock), so the SO-101's demo ends in seconds, not
48; its rows still come one by one, and a real arm, sim:// and a live window keep real time."""

from __future__ import annotations

import time
from types import SimpleNamespace

import pytest

from helpers import json_lines, run_cli
from servokin.cli import demo as demo_cli
from servokin.workflows.demo import TimeLapse


def test_the_so101_demo_on_mock_takes_seconds(capsys):
    started = time.monotonic()
    code, out, err = run_cli(capsys, ["--arm", "so101-arm.toml", "demo", "--json"])
    wall_s = time.monotonic() - started
    assert code == 0, err
    rows = [r for r in json_lines(out) if r["type"] == "row"]
    summary = json_lines(out)[-1]
    assert len(rows) == 48 and all(r["reached"] for r in rows)
    assert summary["time_lapse"] == demo_cli.MOCK_TIME_LAPSE
    # 48 s of moves in real time; a tenth of that, and the solving, here (a loose bound: the
    # point is the lapse, not the machine's speed)
    assert wall_s < 30.0


@pytest.mark.parametrize("port, plot, lapsed", [("mock://", False, True),
                                                ("mock://", True, False),
                                                ("sim://", False, False),
                                                ("/dev/ttyUSB0", False, False)])
def test_only_mock_without_a_window_is_lapsed(port, plot, lapsed):
    assert (demo_cli._time_lapse(SimpleNamespace(port=port, plot=plot)) is not None) == lapsed


def test_a_time_lapse_waits_a_fraction_and_counts_it_all():
    waited = []
    wall = [0.0]
    lapse = TimeLapse(10.0, wall=lambda: wall[0], wait=waited.append)
    lapse.sleep(2.0)
    assert waited == [pytest.approx(0.2)]
    wall[0] += 0.2                           # the wall clock moved by what was waited
    assert lapse() == pytest.approx(2.0)
    with pytest.raises(ValueError):
        TimeLapse(0.5)
