"""The project's own promises: quick start shape, CI command, error printing, cheap import."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from servokin import errors
from servokin.cli import main

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import quickstart  # noqa: E402


def test_readme_quick_start_is_two_one_line_commands():
    commands = quickstart.quickstart_commands((ROOT / "README.md").read_text())
    assert len(commands) == 2
    assert "pip install" in commands[0] and "servokin" in commands[0]
    assert "pip install" in commands[1] and "pytest" in commands[1]


def test_ci_runs_both_readme_commands_as_written():
    import subprocess
    import sys

    ci_lines = (ROOT / ".ci" / "run").read_text().splitlines()
    for which in ("main", "test"):
        command = subprocess.run([sys.executable, str(ROOT / "tools" / "quickstart.py"), which],
                                 capture_output=True, text=True, check=True).stdout.strip()
        assert command in ci_lines, f"the README's {which} command is not a line of .ci/run"
    assert any("-m pytest" in line for line in ci_lines)


def test_import_is_cheap():
    code = ("import sys, servokin, servokin.cli; "
            "bad = [m for m in sys.modules if m.split('.')[0] in "
            "('PySide6', 'pyqtgraph', 'dynamixel_sdk', 'scservo_sdk', 'serial')]; "
            "print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_errors_are_one_line_with_exit_code(capsys, monkeypatch):
    def boom(args):
        raise errors.ConfigError("lower limit 10 is above upper limit 5\nfix it",
                                 path="arm.toml", field="joints.elbow.limits_deg")

    import servokin.cli as cli

    real = cli.build_parser

    def parser_with_boom():
        parser = real()
        parser.set_defaults(run=boom)
        return parser

    monkeypatch.setattr(cli, "build_parser", parser_with_boom)
    assert main([]) == errors.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("servokin: error: arm.toml: joints.elbow.limits_deg: lower limit 10")


@pytest.mark.parametrize("cls", [errors.UsageError, errors.ConfigError, errors.InvalidTargetError,
                                 errors.UnreachableError, errors.PortError,
                                 errors.CommunicationError, errors.NoReplyError,
                                 errors.ServoHardwareError, errors.ModelMismatchError,
                                 errors.SafetyError])
def test_every_error_is_a_servokin_error(cls):
    assert issubclass(cls, errors.ServokinError)
    assert cls.exit_code in (1, 2, 3)


def test_communication_error_names_servo_port_instruction_cause():
    e = errors.NoReplyError(servo_id=3, port="/dev/ttyUSB0", instruction="read Present_Position",
                            cause="no status packet", hint="check power, baud rate, id, cable")
    text = str(e)
    for part in ("servo 3", "/dev/ttyUSB0", "read Present_Position", "no status packet", "power"):
        assert part in text
