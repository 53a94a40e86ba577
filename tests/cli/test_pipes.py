"""Output piped into a reader that stops early (`servokin scan | head -1`): not an error."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest


def run_into_closed_pipe(*args: str) -> subprocess.CompletedProcess:
    """Run servokin with a standard output whose reader is already gone, so the first write
    fails with a broken pipe, as it does under `| head` once head has exited."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        return subprocess.run([sys.executable, "-m", "servokin", *args], stdout=write_end,
                              stderr=subprocess.PIPE, text=True, timeout=60)
    finally:
        os.close(write_end)


@pytest.mark.parametrize("args", [("scan",), ("status",), ("fk", "30", "0", "45")])
def test_table_output_into_a_closed_pipe_exits_0(args):
    done = run_into_closed_pipe(*args)
    assert "Traceback" not in done.stderr
    assert done.returncode == 0, done.stderr
