"""Print a command of the README's quick start: `main` (the first) or `test` (the second).

tests/test_foundation.py uses it to check the block's shape (one ```sh block under "Quick
start", exactly two one-line commands) and that .ci/run holds both commands as written.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def quickstart_commands(text: str) -> list[str]:
    match = re.search(r"^## Quick start\s*$(.*?)^```sh\n(.*?)^```", text, re.M | re.S)
    if not match:
        raise SystemExit("README.md has no ```sh block under '## Quick start'")
    return [line for line in match.group(2).splitlines() if line.strip()]


def main(argv: list[str]) -> int:
    which = argv[1] if len(argv) > 1 else "test"
    commands = quickstart_commands(README.read_text(encoding="utf-8"))
    if len(commands) != 2:
        raise SystemExit(f"the quick start must hold exactly two commands, found {len(commands)}")
    print(commands[{"main": 0, "test": 1}[which]])
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
