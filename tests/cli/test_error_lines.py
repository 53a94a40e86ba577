"""Errors as a newcomer reads them: a servo that does not answer in ``status`` is an error
line on standard error (the table marks it); an error too long for three rows of a terminal
is its message, then its hint on a line of its own; a line's refusal no longer repeats the
solver's hint twice."""

from __future__ import annotations

from helpers import run_cli
from servokin.errors import HomingOffsetMismatchError


def test_status_puts_a_silent_servo_on_stderr_in_one_line(capsys):
    code, out, err = run_cli(capsys, ["status", "--port", "sim://?ids=1,2"])
    assert code == 3
    assert "no answer" in out and "failed during" not in out
    (line,) = err.splitlines()
    assert line.startswith("servokin: error: servo 3 (elbow): ")


def test_a_long_error_puts_its_hint_on_a_line_of_its_own(capsys):
    code, out, err = run_cli(capsys, ["move", "--line", "-2", "5.5", "2"])
    assert code == 1 and out == ""
    first, second = err.splitlines()
    assert first.startswith("servokin: error: the line from ") and "(hint:" not in first
    assert first.endswith("nothing moved")
    assert second.startswith("  hint: hand reaches 0 to 3 unit")
    assert err.count("hand reaches") == 1          # the solver's hint once, not twice
    assert len(first) < 300


def test_a_short_error_stays_one_line(capsys):
    code, _, err = run_cli(capsys, ["ik", "9", "9", "9"])
    assert code == 1 and err.count("\n") == 1 and "(hint: " in err


def test_the_homing_offset_error_of_six_servos_is_split_too():
    from servokin.cli.hints import error_lines

    mismatches = {f"joint_{i}": (i, -1470, 12) for i in range(1, 7)}
    from servokin.controller import describe_offsets

    error = HomingOffsetMismatchError(
        f"the Homing_Offset of 6 servo(s) on /dev/ttyUSB0 is not the calibration's: "
        f"{describe_offsets(mismatches)}; their positions would mean other angles than the "
        "file says", mismatches=mismatches,
        hint="the servos were calibrated again since this file was written, or it is another "
             "arm's file: use the file of the last calibration, or calibrate again")
    first, second = error_lines(error).splitlines()
    assert "(hint:" not in first and second.startswith("  hint: the servos were calibrated")
