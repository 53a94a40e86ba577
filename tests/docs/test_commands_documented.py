"""Every command that ``servokin --help`` lists has a heading ``servokin NAME`` on a page
under docs/, and every option of that command (its sub-commands' too) is named in that
section; the README links into docs/ for the reference."""

from __future__ import annotations

import argparse
import re

import pytest

from servokin.cli import build_parser

from .pages import DOCS, README, heading_lines, headings, name, pages


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


PARSER = build_parser()
COMMANDS = _subcommands(PARSER)
GLOBAL_OPTIONS = {o for action in PARSER._actions for o in action.option_strings}


def _sections() -> dict[str, tuple[str, str]]:
    """Command name -> (page, the text under its ``servokin NAME`` heading up to the next
    heading of the same level or higher)."""
    found = {}
    for page in pages()[1:]:
        lines = page.read_text(encoding="utf-8").splitlines()
        marks = [(n, level, text) for n, level, text in heading_lines(page)]
        for i, (n, level, text) in enumerate(marks):
            m = re.fullmatch(r"servokin ([\w-]+)", text)
            if not m:
                continue
            end = next((later for later, lv, _ in marks[i + 1:] if lv <= level), len(lines) + 1)
            found[m.group(1)] = (name(page), "\n".join(lines[n:end - 1]))
    return found


SECTIONS = _sections()


def test_the_parser_has_the_commands_of_the_help():
    assert len(COMMANDS) >= 27 and {"fk", "ik", "move", "sim-port", "path"} <= set(COMMANDS)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_has_a_heading_in_docs(command):
    titled = [(name(page), text) for page in sorted(DOCS.rglob("*.md"))
              for _, text in headings(page) if text == f"servokin {command}"]
    assert len(titled) == 1, f"`servokin {command}` needs one heading under docs/: {titled}"


def _options(parser: argparse.ArgumentParser) -> list[tuple[str, ...]]:
    """Each option of ``parser`` and of its sub-commands, as its spellings."""
    found = [tuple(action.option_strings) for action in parser._actions
             if action.option_strings and not set(action.option_strings) & GLOBAL_OPTIONS
             and "-h" not in action.option_strings]
    for sub in _subcommands(parser).values():
        found += _options(sub)
    return found


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_option_of_a_command_is_in_its_section(command):
    page, section = SECTIONS[command]
    missing = [spellings for spellings in _options(COMMANDS[command])
               if not any(re.search(re.escape(s) + r"(?![\w-])", section) for s in spellings)]
    assert not missing, f"{page}, servokin {command}: options not described: {missing}"


def test_the_readme_is_a_front_page():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 300
    assert "](docs/README.md)" in text


def test_every_tool_script_is_in_the_development_table():
    # the benchmarks and reproductions under tools/ are how figures are obtained: each has a
    # row saying what it measures
    tools = DOCS.parent / "tools"
    text = (DOCS / "development.md").read_text(encoding="utf-8")
    rows = set(re.findall(r"^\| `tools/([\w.]+\.py)`", text, flags=re.M))
    scripts = {p.name for p in tools.glob("*.py")}
    assert scripts - rows == set(), "add a row to docs/development.md's tools table"
