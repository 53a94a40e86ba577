"""sim:// voltage and temperature must be finite: NaN crashed the simulated servo on the
first status read (a ValueError traceback)."""

from __future__ import annotations

import pytest

from servokin.cli import main


@pytest.mark.parametrize("option", ["voltage=nan", "voltage=2:inf", "temperature=nan"])
def test_a_non_finite_reading_is_a_url_error(option, capsys):
    assert main(["status", "--port", f"sim://?{option}"]) == 2
    assert "expected a finite number" in capsys.readouterr().err


def test_finite_readings_still_work(capsys):
    assert main(["status", "--port", "sim://?voltage=2:6.0,3:12.1"]) == 0


@pytest.mark.parametrize("option", ["late-ms=nan", "latency-ms=nan", "latency-ms=inf"])
def test_a_non_finite_time_is_a_url_error(option, capsys):
    # NaN passed the 'at least 0' check and was then silently ignored
    assert main(["status", "--port", f"sim://?{option}"]) == 2
    assert "expected a finite number" in capsys.readouterr().err
