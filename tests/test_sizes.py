"""The package stays in rooms one can live in: no module over 800 lines, no class over 500,
and no docstring citing a "reference §" that is not in the repository."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "servokin"
MAX_MODULE_LINES = 800
MAX_CLASS_LINES = 500


def _sources():
    return sorted(PACKAGE.rglob("*.py"))


def test_no_module_over_800_lines():
    long = {p.relative_to(PACKAGE).as_posix(): n for p in _sources()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES}
    assert long == {}


def test_no_class_over_500_lines():
    long = {}
    for path in _sources():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_CLASS_LINES:
                    long[f"{path.relative_to(PACKAGE).as_posix()}:{node.name}"] = lines
    assert long == {}


def test_no_reference_to_a_missing_document():
    cited = [p.relative_to(PACKAGE).as_posix() for p in _sources()
             if "reference §" in p.read_text(encoding="utf-8")]
    assert cited == []
