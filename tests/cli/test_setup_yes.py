"""``setup --yes`` asks nobody to swap servos between joints: the servo it has just set up
is still the one connected, so it is never renumbered as the next joint's (Feetech servos
ship at id 1, 1 Mbps: the first joint's target). And a long search says how far it got off a
terminal too."""

from __future__ import annotations

import servokin.cli.hardware as hardware
from helpers import run_cli

ONE_FEETECH = "sim://?protocol=feetech&ids=1"


def test_yes_does_not_renumber_the_servo_it_just_set_up(capsys):
    code, out, err = run_cli(capsys, ["--arm", "so101-arm.toml", "setup", "--yes",
                                      "--port", ONE_FEETECH])
    assert code == 3
    assert "id 1 -> 2" not in out and "writing" not in out
    rows = {line.split()[0]: line.split()[3:] for line in out.splitlines()
            if line.startswith(("shoulder_pan ", "shoulder_lift "))}
    assert rows["shoulder_pan"][:3] == ["already", "set", "up"]
    assert rows["shoulder_lift"][0] == "failed"
    assert "just set up as shoulder_pan" in err
    assert "1 of 2 servo(s) set up" in out


def test_yes_on_the_simulated_bench_still_sets_up_every_joint(capsys):
    # mock:// plugs a new servo in for each joint: those are other servos
    code, out, err = run_cli(capsys, ["--arm", "so101-arm.toml", "setup", "--yes"])
    assert code == 0, err
    assert "6 of 6 servo(s) set up" in out


def test_a_search_says_how_far_it_got_off_a_terminal(capsys, monkeypatch):
    monkeypatch.setattr(hardware, "PLAIN_PROGRESS_S", 1e-9)    # a line at every step
    code, out, err = run_cli(capsys, ["setup", "--yes", "--joint", "elbow"])
    assert code == 0, err
    lines = [line.strip() for line in err.splitlines() if "searching: " in line]
    assert lines and all(line.endswith(")") and " % (" in line for line in lines)
    assert "id 1 -> 3" in out


def test_a_quick_search_says_nothing_off_a_terminal(capsys):
    code, out, err = run_cli(capsys, ["setup", "--yes", "--joint", "elbow"])
    assert code == 0 and "searching: " not in err
