"""Every ```python block of the README runs as written: each in a fresh interpreter, in an
empty directory (so shipped names must resolve from anywhere, as they do for users). A block
that is a file to save rather than a script (its first line ``# name.py ...``) is run by the
tests of what it shows (the pytest plugin's example: tests/sim/test_pytest_plugin.py); here it
must compile and be so run."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"
BLOCK = re.compile(r"^```python\n(.*?)^```", re.DOTALL | re.MULTILINE)
FILE_BLOCK = re.compile(r"^# ([\w.-]+\.py)\b")
PLUGIN_TEST = Path(__file__).resolve().parents[1] / "sim" / "test_pytest_plugin.py"


def python_blocks() -> list[tuple[int, str]]:
    text = README.read_text(encoding="utf-8")
    return [(text.count("\n", 0, m.start()) + 1, m.group(1)) for m in BLOCK.finditer(text)]


def test_the_readme_has_python_examples():
    sources = [code for _, code in python_blocks()]
    assert any('open_arm("mock://"' in code for code in sources)
    assert any('open_arm("sim://?protocol=dxl2"' in code for code in sources)


@pytest.mark.parametrize("line, code", python_blocks(),
                         ids=[f"README.md:{line}" for line, _ in python_blocks()])
def test_a_readme_example_runs(tmp_path, line, code):
    file_block = FILE_BLOCK.match(code)
    if file_block:
        compile(code, f"README.md:{line}", "exec")
        assert f'readme_block("# {file_block.group(1)}")' in PLUGIN_TEST.read_text(
            encoding="utf-8"), f"README.md line {line}: a file to save that no test runs"
        return
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, f"README.md line {line}:\n{run.stderr}"
    assert run.stdout.strip(), f"README.md line {line} printed nothing"
