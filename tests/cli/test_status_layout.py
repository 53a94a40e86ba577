"""`servokin status` piped (80 columns): no cell wraps, no joint name is cut."""

from __future__ import annotations

from servokin.cli import main

FAULTY = "sim://?protocol=dxl2&voltage=4.5&hw-error=2:overload"


def test_long_fault_words_go_below_the_table_not_into_a_wrapped_column(capsys):
    code = main(["status", "--port", FAULTY])
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert code == 3
    assert all(len(line) <= 80 for line in lines), out
    assert len([line for line in lines if line.lstrip()[:1].isdigit()]) == 3, out  # 3 rows
    for joint in ("shoulder_ud", "shoulder_lr", "elbow"):
        assert any(line.split()[1:2] == [joint] for line in lines), out
    assert "servo 2 (shoulder_lr) reports: input voltage out of range, overload" in out


def test_a_silent_servo_keeps_its_joint_name_whole(capsys):
    code = main(["status", "--port", "sim://?ids=7,8,9"])  # servos, none at the arm's ids
    lines = capsys.readouterr().out.splitlines()
    assert code == 3
    assert [line.split()[1] for line in lines[1:4]] == ["shoulder_ud", "shoulder_lr", "elbow"]
