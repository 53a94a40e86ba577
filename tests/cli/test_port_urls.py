"""A malformed --port URL is bad input (exit 2, 'check the URL'), not hardware trouble (3)."""

from __future__ import annotations

import pytest

from servokin.cli import main


# (doctor reports every port that does not open as its first PROBLEM, exit 3)
@pytest.mark.parametrize("command", [["status"], ["scan", "--ids", "1"], ["torque", "on"],
                                     ["move", "2", "5.5", "2"]])
@pytest.mark.parametrize("port", ["sim://?bogus=1", "sim://?drop=abc", "foo://x"])
def test_a_malformed_port_url_exits_2(command, port, capsys):
    assert main([*command, "--port", port]) == 2
    err = capsys.readouterr().err
    assert "cannot open" in err and "pyserial URL" in err
    assert "adapter is plugged in" not in err


def test_a_device_that_is_not_there_is_still_hardware_trouble(capsys):
    assert main(["status", "--port", "/dev/servokin-qa-no-such-port"]) == 3
    assert "adapter is plugged in" in capsys.readouterr().err
