"""The sessions the README and the docs pages show (``$ servokin ...`` and the lines printed
under it) are what the commands print. Each block runs as a shell session would: its commands
in order, in one empty folder, on the simulator; a command whose block names ``/dev/pts/N``
talks to a ``servokin sim-port --protocol dxl2`` started for that block. Lines shown as ``...``
stand for lines left out; figures that differ from run to run (times, rates, how far the tip
was seen off a line) are compared by their shape, not their value; everything else must be
as shown. The few sessions that cannot run here are listed in NOT_RUN with the reason, and a
session that is neither run nor listed fails."""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from helpers import LEROBOT_FOLLOWER

from servokin.cli import main

from .pages import ROOT, Block, mismatch, samples, sessions

# Sessions not run here, by their command line, and why.
NOT_RUN = {
    "servokin ports": "its output is the computer's own serial ports (the first-arm sample "
                      "comes from the tests' fake computer with three adapters)",
    "servokin sim-port --protocol dxl2 --seed 1": "two processes at once, one stopped by "
                                                   "Ctrl-C (sim-port serves the /dev/pts "
                                                   "samples, which run)",
    "servokin status --port /dev/pts/0": "part of the sim-port session above",
    "pytest -q test_center.py": "run by tests/sim/test_pytest_plugin.py",
    "servokin stop --port /dev/ttyUSB0": "two processes at once, one of them holding a real "
                                         "adapter (the e-stop against a holder runs in "
                                         "tests/cli/test_estop_and_signals.py)",
    "servokin path thesis-rectangle.csv --speed-units-s 1 --save-plot docs/path-plot.png":
        "13 s of motion; the circle's path sample runs",
    "servokin --calibration thesis-arm-xl430.toml --port sim://replug move 2 5.5 2 --stream "
    "--speed 20": "the test suite's adapter that its tests pull out and plug back "
                  "(tests/cli/test_replug.py)",
    "servokin --calibration thesis-arm-xl430.toml --port sim://replug move 2 5.5 2 --stream "
    "--speed 20 --timeout 0.9": "the test suite's adapter that its tests pull out "
                                "(tests/cli/test_replug.py)",
    "servokin --calibration thesis-arm-xl430.toml --port sim://replug record swing.toml "
    "--simulate-hand --rate 20 --duration 3": "the test suite's adapter that its tests pull "
                                              "out and plug back (tests/cli/test_replug.py)",
    "servokin --calibration thesis-arm-xl430.toml --port sim://follower mirror --leader "
    "sim://leader --duration 4": "two adapters the test suite pulls out and plugs back "
                                 "(tests/cli/test_replug.py)",
    "servokin --arm so101-arm.toml move 0.285 0 0.05 --line --pitch -90 --speed-units-s 0.1":
        "6 s of motion; the other line samples run",
    "servokin demo --save-plot demo.png": "it shows only its last line, and the demo's rows "
                                          "are checked by the session of `servokin demo`",
}

# Figures that change from run to run: each pattern's text is replaced by its name on both
# sides before they are compared.
VARYING = {
    "TIME": r"(?<=arrived in )\d+\.\d+(?= s)|(?<=done in )\d+\.\d+(?= s)"
            r"|(?<=keyframes in )\d+\.\d(?= s)",
    "ROUNDOFF": r"\d\.\d+e-1\d",                                  # a residual at round-off
    "DEVIATION": r"(?<=at most )[\d.e-]+(?= (m|unit) off the)",
}
PER_COMMAND_VARYING = {
    # the solve times (ms) of the demo's rows and summary
    "demo": [r"^(\s*\d+\s+(?:\w+\s+)?(?:ccd|jacobian)\s+\d+\s+[\d.]+\s+)[\d.]+",
             r"^((?:ccd|jacobian)\s+\d+/\d+\s+\d+\s+(?:\d+\.\d\s+)?)[\d.]+"],
    "calibrate": [r"\d+ readings in [\d.]+ s \(\d+ per second\)"],
    "mirror": [r"\d+ cycles in [\d.]+ s: [\d.]+ Hz", r"lag [\d.]+ ms \(worst [\d.]+ ms\)",
               # a follower that carries its weight trails by what its servos' timing gives
               r"within [\d.]+° of the leader \(worst: \w+\)"],
    # the load a gripper servo reads when it stops, and where its friction stops it, as its
    # timing gives them
    "gripper": [r"(?<=\(load )\d+(?= %)", r"(?<=now at )\d+\.\d(?=%)"],
    "play": [r"(?<=°)\s+\d+\.\d\d$"],
    "plot": [r"\d+ readings \([\d.]+ per second", r"\d+ frames per second",
             r"\d+ samples dropped"],
    "doctor": [r"a read takes [\d.]+ ms \(median of 10, fastest [\d.]+ ms\)"],
    # how long the servos took to read limp after the e-stop was asked
    "stop": [r"\d+\.\d\d s after the stop was asked", r"acknowledged in \d+\.\d\d s"],
}


@dataclass(frozen=True)
class How:
    """What a session needs beyond an empty folder."""
    in_root: bool = False                  # run in the project's folder (paths as given)
    stdin: str = ""
    answers: tuple[tuple[str, str], ...] = ()   # prompts a terminal shows the answer after
    no_display: bool = False


HOW = {
    "servokin --arm calibration/so101-arm.toml arm show": How(in_root=True),
    "servokin setup": How(stdin="\n" * 3, answers=(("(s = skip, q = quit): ", ""),)),
    "servokin --arm so101-arm.toml setup": How(
        stdin="\n" + "\ny\n" * 5,
        answers=(("(s = skip, q = quit): ", ""), ("[y/N] ", "y"))),
    "servokin walk": How(no_display=True),
    "servokin plot": How(no_display=True),
}

NARROW = (ROOT / "calibration" / "thesis-arm-xl430.toml").read_text(encoding="utf-8").replace(
    "min_tick = 1000\nmax_tick = 3096", "min_tick = 1500\nmax_tick = 2600", 1)
BAD_URDF = """<robot name="bad">
  <link name="a"/>
  <link name="b"/>
  <joint name="j" type="revolute">
    <parent link="a"/>
    <child link="b"/>
    <axis xyz="0 0 0"/>
    <limit lower="-1" upper="1"/>
  </joint>
</robot>
"""


def _prepare(folder: Path) -> None:
    """The files the sessions name: a LeRobot follower and leader (the tests' numbers), the
    narrow calibration of the moving page, the broken URDF of the files page."""
    for file in ("my_follower.json", "my_leader.json"):
        (folder / file).write_text(json.dumps(LEROBOT_FOLLOWER, indent=4), encoding="utf-8")
    (folder / "narrow.toml").write_text(NARROW, encoding="utf-8")
    (folder / "bad.urdf").write_text(BAD_URDF, encoding="utf-8")


def _command(sample_command: str) -> str:
    return sample_command.split("  #")[0].strip()


LONG_FLOAT = re.compile(r"-?\d+\.\d{9,}(?:e-?\d+)?")


def _shown(text: str, command: str) -> str:
    # a float printed in full (JSON) is compared to 9 significant digits: its last bits move
    # with the order of the arithmetic, which is not what a sample shows
    text = LONG_FLOAT.sub(lambda m: f"{float(m.group(0)):.9g}", text)
    for pattern_name, pattern in VARYING.items():
        text = re.sub(pattern, pattern_name, text)
    words = shlex.split(command, comments=True)
    for word, patterns in PER_COMMAND_VARYING.items():
        if word in words:
            for pattern in patterns:
                text = re.sub(pattern, lambda m: (m.group(1) if m.groups() else "") + "N",
                              text, flags=re.MULTILINE)
    return text


SHELL = re.compile(r"[|<>;&]")
SLOW_ROUND_TRIP = ": slow (more than"


def _run(command: str, how: How, cwd: Path, monkeypatch) -> str:
    """What ``command`` prints, stdout and stderr as a terminal interleaves them."""
    env_changes = {}
    if how.no_display:
        env_changes = {"QT_QPA_PLATFORM": None, "DISPLAY": None, "WAYLAND_DISPLAY": None}
    words = shlex.split(command)
    if words[0] == "servokin" and not SHELL.search(command) and not how.stdin:
        # in this process: the same main() the console script calls, at a fraction of the
        # cost of a fresh interpreter
        for key in env_changes:
            monkeypatch.delenv(key, raising=False)
        monkeypatch.chdir(cwd)
        monkeypatch.setattr(sys, "stdin", io.StringIO(""))
        both = io.StringIO()
        with contextlib.redirect_stdout(both), contextlib.redirect_stderr(both):
            try:
                main(words[1:])
            except SystemExit:       # argparse's own exits
                pass
        return both.getvalue()
    env = {**os.environ, "PYTHONUNBUFFERED": "1",
           "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    for key in env_changes:
        env.pop(key, None)
    run = subprocess.run(["bash", "-c", command], check=False, cwd=cwd, env=env, input=how.stdin,
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         timeout=180)
    return run.stdout


def _terminal(output: str, how: How) -> str:
    """``output`` as a terminal shows it: each answer typed after its prompt, then Enter."""
    for prompt, answer in how.answers:
        output = output.replace(prompt, prompt.rstrip() + (f" {answer}" if answer else "")
                                + "\n")
    return output


@contextlib.contextmanager
def _sim_port(block: Block):
    """A ``servokin sim-port --protocol dxl2`` for a block that names /dev/pts/N, and the
    device name the block uses for it."""
    named = re.search(r"/dev/pts/\d+", block.text)
    if not named:
        yield None, None
        return
    server = subprocess.Popen([sys.executable, "-m", "servokin", "sim-port", "--protocol",
                               "dxl2"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              text=True)
    assert server.stdout is not None
    try:
        path = server.stdout.readline().strip()
        assert path.startswith("/dev/"), path + server.stdout.read()
        yield named.group(0), path
    finally:
        server.terminate()
        server.communicate(timeout=30)


SESSIONS = sessions()
# the blocks with something to run (a block whose every command is in NOT_RUN has none)
RUN = [block for block in SESSIONS
       if any(_command(s.command) not in NOT_RUN for s in samples(block))]


def test_every_session_is_run_or_said_why_not():
    shown = {_command(s.command) for block in SESSIONS for s in samples(block)}
    assert set(NOT_RUN) <= shown, f"NOT_RUN names sessions no page shows: {set(NOT_RUN) - shown}"
    assert set(HOW) <= shown, f"HOW names sessions no page shows: {set(HOW) - shown}"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the samples ran on Linux")
@pytest.mark.parametrize("block", RUN, ids=[block.where for block in RUN])
def test_a_session_prints_what_the_page_shows(block, tmp_path, monkeypatch):
    _prepare(tmp_path)
    ran = 0
    with _sim_port(block) as (shown_port, real_port):
        for sample in samples(block):
            command = _command(sample.command)
            if command in NOT_RUN:
                continue
            how = HOW.get(command, How())
            expected = "\n".join(sample.expected)
            if shown_port:
                command = command.replace(shown_port, real_port)
                expected = expected.replace(shown_port, real_port)
            for _ in range(3):
                output = _terminal(_run(command, how, ROOT if how.in_root else tmp_path,
                                        monkeypatch), how)
                # a pty's round trip is the machine's: on one loaded far beyond its cores a
                # read can take longer than doctor allows an adapter; such a run is tried again
                if SLOW_ROUND_TRIP not in output:
                    break
            # the samples that name a file they saved ran in /tmp
            output = output.replace(str(tmp_path), "/tmp")
            wrong = mismatch(_shown(expected, command).splitlines(),
                             _shown(output, command).splitlines())
            assert wrong is None, (f"{block.where}, `$ {sample.command}`: {wrong}; "
                                   f"it printed:\n{output}")
            ran += 1
    assert ran


ROUND_TRIP = re.compile(r"a read takes ([\d.]+) ms .*?the wire needs ([\d.]+) ms"
                        r"(?:.*?the servo waits ([\d.]+) ms)?")


def test_a_read_shown_takes_no_less_than_the_wire_allows():
    """The round trips the pages show (their figures vary, so the sessions compare them by
    shape): on a bus with a wire, a read cannot be quicker than its bytes and the servo's
    Return Delay Time."""
    shown = [(block.where, line) for block in SESSIONS for line in block.text.splitlines()
             if ROUND_TRIP.search(line) and "no wire" not in line]
    assert shown
    for where, line in shown:
        read_ms, wire_ms, delay_ms = ROUND_TRIP.search(line).groups()
        assert float(read_ms) >= float(wire_ms) + float(delay_ms or 0), f"{where}: {line}"
