"""Every command a message tells the user to run exists."""

from __future__ import annotations

import re
from pathlib import Path

import servokin
from servokin.cli import build_parser

SOURCE = Path(servokin.__file__).parent


def _commands() -> set[str]:
    parser = build_parser()
    for action in parser._subparsers._group_actions:  # argparse keeps its subcommands here
        return set(action.choices)
    raise AssertionError("no subcommands")


def test_every_servokin_command_named_in_the_source_exists():
    commands = _commands()
    named = {}
    for path in SOURCE.rglob("*.py"):
        for match in re.finditer(r"`servokin ([a-z][a-z-]*)", path.read_text(encoding="utf-8")):
            named.setdefault(match.group(1), path.relative_to(SOURCE).as_posix())
    unknown = {word: where for word, where in named.items() if word not in commands}
    assert not unknown, f"messages name commands that do not exist: {unknown}"
