"""`servokin jog --json > run.json`: the UI runs on the terminal (Textual draws on standard
error) and the summary goes to the file; it was refused as 'needs a terminal'."""

from __future__ import annotations

import json
import os
import select
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="needs a pseudo-terminal")


def _read_until(fd: int, marker: bytes, timeout_s: float = 30.0) -> bytes:
    seen = b""
    deadline = time.monotonic() + timeout_s
    while marker not in seen and time.monotonic() < deadline:
        ready, _, _ = select.select([fd], [], [], 0.2)
        if ready:
            try:
                seen += os.read(fd, 65536)
            except OSError:
                break
    return seen


def test_jog_json_with_standard_output_in_a_file(tmp_path):
    master, slave = os.openpty()
    out_path = tmp_path / "run.json"
    env = dict(os.environ, TERM="xterm-256color", COLUMNS="100", LINES="30")
    with open(out_path, "w") as out:
        proc = subprocess.Popen([sys.executable, "-m", "servokin", "jog", "--json"],
                                stdin=slave, stdout=out, stderr=slave, env=env)
    os.close(slave)
    try:
        screen = _read_until(master, b"q or Esc quits")
        assert b"q or Esc quits" in screen, screen[-2000:]
        os.write(master, b"q")
        code = proc.wait(timeout=30)
        _read_until(master, b"\x00", timeout_s=0.5)  # drain
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    assert code == 0
    summary = json.loads(out_path.read_text().strip().splitlines()[-1])
    assert summary["left"] == "holding its position" and summary["port"] == "mock://"
