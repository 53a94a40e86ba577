"""``servokin plot --save-plot`` under SIGTERM: the image is saved and the exit is 143, as for
every other command, also when the signal goes to the whole process group (the plot process
is in a session of its own: it is ended by servokin, after the save)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("pyqtgraph")
pytest.importorskip("PySide6")

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="process groups and SIGTERM as used here are POSIX")


def _plot(tmp_path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen"}
    return subprocess.Popen([sys.executable, "-m", "servokin", "plot", "--save-plot",
                             str(tmp_path / "p.png"), *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)


def _wait_until_plotting(process: subprocess.Popen) -> None:
    # the command says on standard error when it starts reading; a little later it plots
    line = process.stderr.readline()
    assert "servokin plot: reading" in line, line + process.stderr.read()
    time.sleep(1.0)


@pytest.mark.parametrize("extra", [(), ("--duration", "60")], ids=["until-stopped", "duration"])
@pytest.mark.parametrize("group", [False, True], ids=["process", "group"])
def test_sigterm_saves_the_plot_and_exits_143(tmp_path, extra, group):
    process = _plot(tmp_path, *extra)
    try:
        _wait_until_plotting(process)
        if group:
            os.killpg(process.pid, signal.SIGTERM)
        else:
            process.send_signal(signal.SIGTERM)
        out, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 143, err
    assert "saved" in out and (tmp_path / "p.png").read_bytes().startswith(b"\x89PNG")
    assert "terminated (SIGTERM)" in err
