"""``servokin`` alone and ``servokin help [COMMAND [ACTION]]`` print help on standard output
and succeed, as ``--help`` does; a command that does not exist is one clear error."""

from __future__ import annotations

import pytest

from helpers import run_cli


def test_servokin_alone_prints_the_help_and_succeeds(capsys):
    code, out, err = run_cli(capsys, [])
    assert code == 0 and err == ""
    assert out.startswith("usage: servokin") and "commands:" in out


def test_help_is_the_same_as_dash_dash_help(capsys):
    code, out, err = run_cli(capsys, ["help"])
    assert code == 0 and err == ""
    with pytest.raises(SystemExit) as done:
        run_cli(capsys, ["--help"])
    assert done.value.code == 0
    assert capsys.readouterr().out == out


@pytest.mark.parametrize("topic", [["move"], ["arm", "show"], ["sim-port"]])
def test_help_of_a_command_is_its_dash_dash_help(capsys, topic):
    code, out, err = run_cli(capsys, ["help", *topic])
    assert code == 0 and err == ""
    assert out.startswith(f"usage: servokin {' '.join(topic)} ")
    with pytest.raises(SystemExit):
        run_cli(capsys, [*topic, "--help"])
    assert capsys.readouterr().out == out


@pytest.mark.parametrize("topic, words", [(["nope"], "no command 'nope'"),
                                          (["fk", "x"], "servokin fk has no actions"),
                                          (["arm", "nope"], "servokin arm has no command")])
def test_help_of_what_does_not_exist_is_one_error(capsys, topic, words):
    code, out, err = run_cli(capsys, ["help", *topic])
    assert code == 2 and out == ""
    assert words in err and err.count("\n") == 1


def test_help_is_listed_among_the_commands(capsys):
    _, out, _ = run_cli(capsys, ["help"])
    assert "servokin help COMMAND" in out
    assert any(line.split()[:1] == ["help"] for line in out.splitlines())
