"""setup's summary at 80 columns: a failure's long message is not wrapped into the table."""

from __future__ import annotations

from servokin.cli import main

# three new servos colliding on id 1, all connected at once: the first joint fails (their
# position reads collide, so setup sees more than one servo and changes none)
BENCH = "sim://?protocol=dxl2&ids=1,1,1&baud=factory"


def test_a_long_failure_message_goes_below_the_table(capsys):
    code = main(["setup", "--yes", "--port", BENCH])
    out, err = capsys.readouterr()
    assert code == 3
    rows = [line for line in out.splitlines() if line.startswith("shoulder_ud ")]
    assert len(rows) == 1 and rows[0].split()[3:] == ["failed", "see", "below"], out
    table = out[out.index("\njoint "):].splitlines()[1:3]  # header and the row
    assert all(len(line) <= 80 for line in table), out
    assert "more than one servo seems to answer at id 1" in err
    assert "connect only the servo of joint shoulder_ud" in err
