"""Bad input, table-driven: each row is the command line (files it names are made in a
temporary folder), the exit code it must end with and words its output must hold. Whatever
the input: no traceback, an error is one line, nothing prints raw control characters, and
JSON output is valid JSON.

The rows come from trying servokin as a new user would: tiny and huge numbers, typos in files,
strings that are not what they claim, hostile text.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from helpers import THESIS_ARM, THESIS_XL430
from servokin.cli import main

ESC = "\x1b"


def _files(folder: Path) -> None:
    arm = Path(THESIS_ARM).read_text()
    cal = Path(THESIS_XL430).read_text().replace('"thesis-arm.toml"', f'"{Path(THESIS_ARM).resolve()}"')
    (folder / "narrow.toml").write_text(cal.replace("min_tick = 1000\nmax_tick = 3096",
                                                    "min_tick = 1500\nmax_tick = 2600", 1))
    (folder / "badbaud.toml").write_text(cal.replace("baud = 1000000", "baud = 100000"))
    (folder / "huge-origin.toml").write_text(arm.replace("origin = [1.2, 6.4, 0.0]",
                                                         "origin = [1e308, 6.4, 0.0]", 1))
    (folder / "huge-link.toml").write_text(arm.replace("origin = [0, 0, 1.5]",
                                                       "origin = [0, 0, 1e160]", 1))
    (folder / "nan-tol.toml").write_text(arm.replace("tolerance = 0.01", "tolerance = nan"))
    (folder / "bad-axes.toml").write_text(arm.replace('axes = "+y,+x,+z"', 'axes = "+y,+y,+z"'))
    (folder / "garbage.txt").write_text("x" * 10_000_000 + "\n")
    (folder / "esc-line.txt").write_text(f"1,2,{ESC}[31m3\n")
    (folder / "esc.keyframes.toml").write_text(
        'joints = ["shoulder_ud", "shoulder_lr", "elbow"]\n[[keyframes]]\n'
        'name = "a\\u001b]0;pwned\\u0007\\u001b[2Jb"\npose_deg = [5, 0, 5]\n')   # a shared file
    (folder / "far.keyframes.toml").write_text(
        'joints = ["shoulder_ud", "shoulder_lr", "elbow"]\n[[keyframes]]\n'
        'pose_deg = [5, 0, 200]\n')
    (folder / "huge-time.keyframes.toml").write_text(
        'joints = ["shoulder_ud", "shoulder_lr", "elbow"]\n[[keyframes]]\n'
        'pose_deg = [5, 0, 5]\ntime_s = 1e308\n')
    (folder / "notoml.toml").write_text("this is [not toml\n")


# (id, argv, exit code, words in stdout+stderr)
CASES = [
    # 1. the calibrated range narrower than the arm file
    ("narrow-range", ["--calibration", "{d}/narrow.toml", "move", "1.2", "3.5", "0.268"], 1,
     "within the calibrated range"),
    ("narrow-range-json", ["--calibration", "{d}/narrow.toml", "move", "1.2", "3.5", "0.268",
                           "--json"], 1, '"converged": false'),
    ("narrow-range-jog-target-ok", ["--calibration", "{d}/narrow.toml", "move", "1.2", "4.5",
                                    "0.268"], 0, "arrived"),
    # 2. a baud rate the model cannot run
    ("bad-baud-status", ["--calibration", "{d}/badbaud.toml", "status"], 2,
     "100000 bps is not a rate the XL430-W250"),
    ("bad-baud-move", ["--calibration", "{d}/badbaud.toml", "move", "2", "5.5", "2"], 2,
     "baud: 100000 bps"),
    ("bad-baud-sim", ["--port", "sim://?baud=100000", "scan"], 2, "cannot run at 100000"),
    # 4. tiny and huge numbers
    ("speed-tiny", ["move", "2", "5.5", "2", "--speed", "1e-9"], 2, "from 0.1 to 360"),
    ("speed-denormal", ["move", "2", "5.5", "2", "--speed", "1e-320"], 2, "from 0.1 to 360"),
    ("joints-speed-min", ["joints", "0", "10", "0", "--speed", "5e-324"], 2, "from 0.1 to 360"),
    ("play-speed-tiny", ["play", "thesis-arm-walk.keyframes.toml", "--speed", "1e-320"], 2,
     "from 0.1 to 360"),
    ("speed-zero", ["move", "2", "5.5", "2", "--speed", "0"], 2, "--speed: the speed must be"),
    ("speed-huge", ["move", "2", "5.5", "2", "--speed", "1e308"], 2,
     "--speed: the speed must be"),
    ("speed-nan", ["joints", "0", "0", "0", "--speed", "nan"], 2, "the speed must be"),
    ("speed-text", ["joints", "0", "0", "0", "--speed", "fast"], 2, "'fast' is not a number"),
    ("timeout-zero", ["move", "2", "5.5", "2", "--timeout", "0"], 2,
     "timeout must be a positive number"),
    ("timeout-huge", ["move", "2", "5.5", "2", "--timeout", "1e308"], 2, "at most 86400"),
    ("timeout-short", ["move", "2", "5.5", "2", "--timeout", "0.3"], 1,
     "did NOT arrive before the timeout"),
    ("gain-huge-jacobian", ["ik", "2", "5.5", "2", "--solver", "jacobian", "--gain", "1e308",
                            "--json"], 2, "at most 10"),
    ("gain-huge-pinv", ["ik", "2", "5.5", "2", "--solver", "pinv", "--gain", "1e307"], 2,
     "at most 10"),
    ("gain-zero", ["ik", "2", "5.5", "2", "--gain", "0"], 2, "gain must be"),
    ("tol-nan", ["ik", "2", "5.5", "2", "--tol", "nan"], 2, "tolerance must be"),
    ("max-iter-zero", ["ik", "2", "5.5", "2", "--max-iter", "0"], 2,
     "iteration budget must be from 1"),
    ("max-iter-huge", ["ik", "2", "5.5", "2", "--max-iter", "10000000000"], 2,
     "iteration budget must be from 1"),
    ("plot-duration-huge", ["plot", "--duration", "1e308"], 2, "at most 86400"),
    ("plot-rate-huge", ["plot", "--rate", "1e9"], 2, "from 0.1 to 1000 Hz"),
    ("plot-window-zero", ["plot", "--window", "0"], 2, "window must be"),
    ("plot-rate-tiny", ["plot", "--rate", "1e-300"], 2, "from 0.1 to 1000 Hz"),
    ("record-rate-tiny", ["record", "{d}/r.toml", "--simulate-hand", "--rate", "1e-300"], 2,
     "at least 0.1 Hz"),
    ("record-duration-huge", ["record", "{d}/r.toml", "--simulate-hand", "--rate", "10",
                              "--duration", "1e308"], 2, "at most 86400"),
    ("sim-latency-huge", ["--port", "sim://?latency-ms=1e308", "status"], 2,
     "latency-ms: must be at most 10000"),
    ("sim-late-ms-huge", ["--port", "sim://?late=0.5&late-ms=1e308", "status"], 2,
     "late-ms: must be at most 10000"),
    ("demo-speed-zero", ["demo", "--speed", "0"], 2, "the speed must be"),
    ("demo-gain-huge", ["demo", "--gain", "1e300"], 2, "at most 10"),
    ("demo-targets-huge", ["demo", "--targets", "1000000000"], 2, "at most 100000 targets"),
    ("jog-step-zero", ["jog", "--step", "0"], 2, "--step: must be a positive number"),
    ("jog-speed-huge", ["jog", "--speed", "500"], 2, "from 0.1 to 360"),
    ("record-rate-huge", ["record", "{d}/r.toml", "--simulate-hand", "--rate", "500"], 2,
     "above 100 Hz"),
    ("play-loop-zero", ["play", "thesis-arm-walk.keyframes.toml", "--loop", "-3"], 2,
     "number of passes must be from 1"),
    ("doctor-reads-zero", ["doctor", "--reads", "0"], 2, "--reads must be at least 1"),
    ("doctor-reads-huge", ["doctor", "--reads", "99999999"], 2, "at most 10000"),
    ("ports-timeout", ["ports", "--wait", "--timeout", "-1"], 2, "timeout must be"),
    ("arm-origin-1e308-ik", ["--arm", "{d}/huge-origin.toml", "ik", "1", "2", "3"], 2,
     "origin[0]: 1e+308 is too large"),
    ("arm-origin-1e308-fk", ["--arm", "{d}/huge-origin.toml", "fk", "0", "0", "0", "--json"],
     2, "is too large"),
    ("arm-link-1e160", ["--arm", "{d}/huge-link.toml", "ik", "1", "2", "3"], 2,
     "1e+160 is too large"),
    ("arm-tolerance-nan", ["--arm", "{d}/nan-tol.toml", "fk", "0", "0", "0"], 2,
     "tolerance: must be finite"),
    ("arm-bad-axes", ["--arm", "{d}/bad-axes.toml", "fk", "0", "0", "0"], 2,
     "axes: '+y,+y,+z' is not three different axes"),
    ("arm-not-toml", ["--arm", "{d}/notoml.toml", "fk", "0", "0", "0"], 2, "not valid TOML"),
    ("fk-nan", ["fk", "nan", "0", "0"], 2, "not a finite number"),
    ("fk-wrong-count", ["fk", "0", "0"], 2, "fk needs 3 joint values"),
    ("ik-two-numbers", ["ik", "1", "2"], 2, "three"),
    ("ik-inf", ["ik", "inf", "2", "3"], 2, "not finite"),
    ("ik-far", ["ik", "1e154", "0", "0"], 1, "out of reach"),
    ("ik-unknown-solver", ["ik", "1", "2", "3", "--solver", "magic"], 2, "invalid choice"),
    ("move-far", ["move", "1e154", "0", "0"], 1, "out of reach"),
    ("joints-nan", ["joints", "nan", "0", "0"], 2, "not a finite number"),
    ("joints-clamped", ["joints", "0", "200", "0"], 0, "clamped"),
    # 7. hostile or enormous text
    ("ik-file-10mb-line", ["ik", "--from-file", "{d}/garbage.txt"], 2, "(10000000 characters)"),
    ("ik-file-esc", ["ik", "--from-file", "{d}/esc-line.txt"], 2, "\\x1b[31m3"),
    ("play-esc-name", ["play", "{d}/esc.keyframes.toml"], 0, "a\\x1b]0;pwned"),
    ("play-out-of-range", ["play", "{d}/far.keyframes.toml"], 2, "elbow"),
    ("play-huge-time", ["play", "{d}/huge-time.keyframes.toml"], 2, "time_s"),
    ("play-missing-file", ["play", "{d}/nothing.toml"], 2, "nothing.toml"),
    ("port-esc", ["--port", f"sim://?x{ESC}[2J=1", "scan"], 2, "unknown option"),
    # 8. smaller ones
    ("mock-unknown-option", ["--port", "mock://?x=1", "status"], 2,
     "mock:// takes no name and no options"),
    ("sim-unknown-option", ["--port", "sim://?x=1", "status"], 2, "unknown option"),
    ("scan-empty-ids", ["scan", "--ids", ""], 2, "names no id"),
    ("scan-bad-ids", ["scan", "--ids", "5-2"], 2, "is not an id or a range"),
    ("scan-ids-too-big", ["scan", "--ids", "300"], 2, "ids run from 0 to 253"),
    ("sim-port-voltage", ["sim-port", "--protocol", "dxl2", "--voltage", "-5"], 2,
     "outside 0 to 25.5 V"),
    ("sim-port-temperature", ["sim-port", "--protocol", "dxl2", "--temperature", "900"], 2,
     "outside 0 to 150"),
    ("sim-voltage-url", ["--port", "sim://?voltage=1e308", "status"], 2, "outside 0 to 25.5"),
    ("unknown-command", ["frobnicate"], 2, "invalid choice: 'frobnicate'"),
    ("missing-arm", ["--arm", "{d}/no-arm.toml", "fk", "0", "0", "0"], 2, "no-arm.toml"),
    ("missing-calibration", ["--calibration", "{d}/no-cal.toml", "status"], 2, "no-cal.toml"),
]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    path = tmp_path_factory.mktemp("bad-input")
    _files(path)
    return path


def _run(argv, capsys) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as done:          # argparse's own errors
        code = done.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv, code, words", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input(argv, code, words, folder, capsys, monkeypatch):
    monkeypatch.chdir(folder)       # nothing written lands in the work tree
    argv = [a.replace("{d}", str(folder)) for a in argv]
    got, out, err = _run(argv, capsys)
    text = out + err
    assert got == code, text[-2000:]
    assert words in text, text[-2000:]
    assert "Traceback" not in text
    assert ESC not in text                       # control characters never reach the terminal
    assert len(err) < 2000                       # nothing repeats a 10 MB input
    errors = [line for line in err.splitlines() if "error:" in line]
    assert len(errors) <= 1, err
    if got == 2:
        assert len(errors) == 1, err             # one line saying what was wrong
    if "--json" in argv and out.strip():
        for line in out.splitlines():
            data = json.loads(line, parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
            assert data is not None


def test_the_table_is_large_and_varied():
    assert len(CASES) >= 60 and len({c[0] for c in CASES}) == len(CASES)
    assert {c[2] for c in CASES} == {0, 1, 2}
