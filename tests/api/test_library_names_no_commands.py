"""The library states facts: no message string outside ``cli/`` and ``tui/`` names a
``servokin`` command or one of its flags; the command line adds those (``cli/hints.py``)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import servokin
from servokin.cli import build_parser
from servokin.cli.hints import COMMANDS, error_text, render
from servokin.errors import REMEDY_ACTIONS, NoReplyError, Remedy

PACKAGE = Path(servokin.__file__).parent
USER_INTERFACES = ("cli", "tui")


def _parsers():
    parser = build_parser()
    yield parser
    for action in parser._subparsers._group_actions:   # argparse keeps subcommands here
        yield from action.choices.values()


def _commands() -> set[str]:
    for action in build_parser()._subparsers._group_actions:
        return set(action.choices)
    raise AssertionError("no subcommands")


def _flags() -> set[str]:
    return {option for parser in _parsers() for action in parser._actions
            for option in action.option_strings if option.startswith("--")} - {"--help"}


def _message_strings(path: Path):
    """(line, text) of every string constant but docstrings; an f-string's literal parts
    count one by one."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    for node in ast.walk(tree):
        if (isinstance(node, ast.Constant) and isinstance(node.value, str)
                and id(node) not in docstrings):
            yield node.lineno, node.value


def offences(path: Path, commands: set[str], flags: set[str],
             root: Path = PACKAGE.parent) -> list[str]:
    command = re.compile(r"\bservokin (%s)\b" % "|".join(sorted(commands, key=len, reverse=True)))
    flag = re.compile(r"(?<![\w-])(--[a-z][a-z0-9-]*)")
    found = []
    for line, text in _message_strings(path):
        if text.strip().rstrip("=") in flags or command.fullmatch(text.strip()):
            # one option token (an argument list built for a program) or a program's name
            # (a window title), not a message
            continue
        named = [m.group(0) for m in command.finditer(text)]
        named += [m.group(1) for m in flag.finditer(text) if m.group(1) in flags]
        if named:
            found.append(f"{path.relative_to(root)}:{line}: {', '.join(named)}")
    return found


def test_no_library_message_names_a_command_or_a_flag():
    commands, flags = _commands(), _flags()
    assert {"scan", "doctor", "setup"} <= commands and {"--baud", "--fix", "--joint"} <= flags
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.relative_to(PACKAGE).parts[0] not in USER_INTERFACES:
            found += offences(path, commands, flags)
    assert found == [], "library strings naming servokin commands or flags:\n" + "\n".join(found)


def test_the_check_finds_what_it_looks_for(tmp_path):
    path = tmp_path / "sample.py"
    path.write_text('"""Docstrings may say `servokin scan --baud all`."""\n'
                    'HINT = "run `servokin setup` again"\n'
                    'OTHER = f"with --no-full-scan for {1}"\n'
                    'ARGV = ["--arm", "file"]\n'
                    'SHELL = "udevadm control --reload-rules"\n'
                    'PROSE = "servokin drives revolute joints only"\n')
    found = offences(path, _commands(), _flags(), root=tmp_path)
    assert found == ["sample.py:2: servokin setup", "sample.py:3: --no-full-scan"]


def test_every_remedy_has_its_command():
    assert set(COMMANDS) == set(REMEDY_ACTIONS)
    with pytest.raises(ValueError, match="unknown remedy"):
        Remedy("dance", "a dance")


def test_the_command_line_names_the_command_the_library_describes():
    find = Remedy("find_servo", "a full scan")
    error = NoReplyError(servo_id=1, port="sim://", instruction="ping", cause="no reply",
                         hint="it is at id 1 (a full scan finds it at any id)",
                         remedies=(find,))
    assert "servokin" not in str(error)
    assert error_text(error) == ("servo 1 on sim:// failed during ping: no reply (hint: it is at "
                                 "id 1 (`servokin scan --baud all --protocol all` finds it at "
                                 "any id))")
    joint = Remedy("set_up", "the setup of joint elbow", joint="elbow")
    assert render("run the setup of joint elbow", (joint,)) == (
        "run `servokin setup --joint elbow`")
    assert render(None, (joint,)) is None and render("nothing to do", (joint,)) == "nothing to do"
