"""``servokin record`` and ``servokin play`` end to end on the simulated arm."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

import servokin.cli.poses as poses_cli
import servokin.workflows.simulated_hand as simhand
from servokin.cli import main
from servokin.workflows.keyframes import load_keyframes

from helpers import json_lines, run_cli, spy_on_controllers

WALK = "thesis-arm-walk.keyframes.toml"
# Two small moves near the mock arm's rest pose: quick to play.
TINY = ('joints = ["shoulder_ud", "shoulder_lr", "elbow"]\n[[keyframes]]\npose_deg = [3, 0, 3]\n'
        '[[keyframes]]\npose_deg = [0, 2, 1]\n')


@pytest.fixture(autouse=True)
def quick_hand(monkeypatch):
    monkeypatch.setattr(simhand, "HAND_SPEED_DEG_S", 2000.0)


@pytest.fixture
def run(monkeypatch, capsys):
    return lambda *argv, stdin="": run_cli(capsys, argv, monkeypatch=monkeypatch, stdin=stdin)


@pytest.fixture
def opened(monkeypatch):
    return spy_on_controllers(monkeypatch, poses_cli)


def write(tmp_path, text, name="k.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


# -- play -------------------------------------------------------------------------------------

def test_play_the_shipped_walk_cycle(run, opened):
    code, out, err = run("play", WALK, "--speed", "180", "--loop", "2")
    assert code == 0, err
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert [(r[0], r[1], r[2]) for r in rows] == [
        (str(p), str(i), n) for p in (1, 2)
        for i, n in enumerate(("passing", "forward", "passing", "back"), start=1)]
    assert "2 passes" in out.splitlines()[0]
    assert "played 8 keyframes" in out and "holding its position" in out
    (ctl,) = opened
    assert not ctl.bus.is_open


def test_play_json(run):
    code, out, err = run("play", WALK, "--speed", "180", "--json")
    assert code == 0, err
    lines = json_lines(out)
    assert [x["keyframe"] for x in lines[:-1]] == [1, 2, 3, 4]
    assert lines[-1]["type"] == "summary" and lines[-1]["played"] == 4
    assert lines[-1]["not_reached"] == 0
    assert lines[1]["commanded_deg"] == pytest.approx([48, -6, 28], abs=0.1)


def test_play_on_the_byte_level_simulator(run):
    code, out, err = run("--port", "sim://?protocol=dxl2", "play", WALK, "--speed", "180")
    assert code == 0, err
    assert "played 4 keyframes" in out


@pytest.mark.parametrize("text, words", [
    ("joints = [\n", "not valid TOML"),
    ('joints = ["shoulder_ud", "shoulder_lr", "wrist"]\n[[keyframes]]\npose_deg = [0, 0, 0]\n',
     "unknown to the arm: wrist"),
    ('joints = ["shoulder_ud", "shoulder_lr", "elbow"]\n[[keyframes]]\npose_deg = [0, 0, 10]\n'
     '[[keyframes]]\npose_deg = [0, 0, 170]\n', "keyframe 2: elbow 170°"),
    ('joints = ["shoulder_ud", "shoulder_lr", "elbow"]\n[[keyframes]]\npose_deg = [0, 0]\n',
     "must be 3 angles"),
])
def test_a_bad_file_is_one_clear_error_before_anything_moves(run, tmp_path, opened, text,
                                                             words):
    code, out, err = run("play", str(write(tmp_path, text)))
    assert code == 2
    assert words in err and err.count("\n") == 1
    assert opened == []                     # the port was never opened


def test_a_missing_file(run, opened):
    code, out, err = run("play", "nowhere.toml")
    assert code == 2 and "not found" in err and opened == []


def test_ctrl_c_leaves_the_arm_holding_and_the_port_closed(run, monkeypatch, opened):
    real = poses_cli.fmt_angles
    calls = []

    def interrupt_on_third_row(*a, **kw):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*a, **kw)

    monkeypatch.setattr(poses_cli, "fmt_angles", interrupt_on_third_row)
    code, out, err = run("play", WALK, "--speed", "180", "--loop")     # until Ctrl-C
    assert code == 130
    assert "interrupted after 3 keyframes" in out
    assert "the arm is left holding its position" in out
    (ctl,) = opened
    assert not ctl.bus.is_open
    assert all(ctl.bus.sim.servo(i).torque for i in (1, 2, 3))


def test_torque_off_at_the_end_when_asked(run, opened, tmp_path):
    code, out, err = run("play", str(write(tmp_path, TINY)), "--torque-off")
    assert code == 0 and "with its torque off" in out
    (ctl,) = opened
    assert not any(ctl.bus.sim.servo(i).torque for i in (1, 2, 3))


def test_a_long_play_gets_a_progress_bar(run, monkeypatch, tmp_path):
    calls = []
    real = poses_cli.progress

    def spy(description, total):
        calls.append(total)
        return real(description, total)

    monkeypatch.setattr(poses_cli, "progress", spy)
    tiny = str(write(tmp_path, TINY))
    run("play", tiny, "--loop", "2")
    assert calls == []                       # short: no bar
    monkeypatch.setattr(poses_cli, "PROGRESS_AFTER_S", 0.1)
    code, out, err = run("play", tiny, "--loop", "2")
    assert code == 0 and calls == [4]


@pytest.mark.parametrize("argv", [("--loop", "0"), ("--speed", "0"), ("--speed", "fast")])
def test_bad_numbers_are_refused_by_the_parser(run, argv):
    with pytest.raises(SystemExit) as info:
        run("play", WALK, *argv)
    assert info.value.code == 2


def test_save_plot_writes_an_image_without_a_display(run, tmp_path, monkeypatch):
    pytest.importorskip("pyqtgraph")
    monkeypatch.setenv("QT_QPA_PLATFORM", "offscreen")
    image = tmp_path / "walk.png"
    code, out, err = run("play", str(write(tmp_path, TINY)), "--save-plot", str(image))
    assert code == 0, err
    assert image.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# -- record -----------------------------------------------------------------------------------

def test_record_one_keyframe_per_enter(run, tmp_path, opened):
    target = tmp_path / "mine.toml"
    code, out, err = run("record", str(target), "--simulate-hand", stdin="\n\n\nq\n")
    assert code == 0, err
    assert out.count("keyframe ") >= 3 and "wrote" in out
    frames = load_keyframes(target)
    assert len(frames.keyframes) == 3 and not frames.smooth
    poses = [k.pose_deg for k in frames.keyframes]
    assert len(set(poses)) == 3              # the hand moved between the presses
    (ctl,) = opened
    assert not ctl.bus.is_open and not any(ctl.bus.sim.servo(i).torque for i in (1, 2, 3))
    # What was recorded plays back.
    code, out, err = run("play", str(target), "--speed", "180")
    assert code == 0, err
    assert "played 3 keyframes" in out


def test_record_at_a_rate_for_a_duration(run, tmp_path, monkeypatch):
    # The recorder keeps its pace by the controller's clock; on a simulated one the spacing is
    # the recorder's schedule alone. In wall time a busy machine stretched one gap past the
    # 0.05 +- 0.03 s this allowed.
    from servokin.sim.servo import ManualClock

    clock = ManualClock(100.0)
    real = poses_cli.open_controller

    def on_a_simulated_clock(*args, **kwargs):
        controller = real(*args, **kwargs)
        controller.clock, controller.sleep = clock, clock.advance
        return controller

    monkeypatch.setattr(poses_cli, "open_controller", on_a_simulated_clock)
    target = tmp_path / "swing.toml"
    code, out, err = run("record", str(target), "--simulate-hand", "--rate", "20",
                         "--duration", "0.5", "--json")
    assert code == 0, err
    summary = json_lines(out)[-1]
    assert summary["keyframes"] == 11 and summary["file"] == str(target)
    frames = load_keyframes(target)
    assert frames.smooth and len(frames.keyframes) == 11
    assert all(k.time_s == pytest.approx(0.05, abs=1e-4) for k in frames.keyframes[1:])


def test_record_on_sim_port(run, tmp_path):
    target = tmp_path / "s.toml"
    code, out, err = run("--port", "sim://?protocol=dxl2", "record", str(target),
                         "--simulate-hand", stdin="\n\n")
    assert code == 0, err
    assert len(load_keyframes(target).keyframes) == 2


def test_ctrl_c_while_recording_saves_what_was_captured(run, tmp_path, monkeypatch):
    from servokin.workflows.keyframes import Recorder

    real = Recorder.capture

    def capture_then_ctrl_c(self, **kw):
        if len(self.frames) == 2:
            raise KeyboardInterrupt
        return real(self, **kw)

    monkeypatch.setattr(Recorder, "capture", capture_then_ctrl_c)
    target = tmp_path / "mine.toml"
    code, out, err = run("record", str(target), "--simulate-hand", stdin="\n" * 10)
    assert code == 130
    assert len(load_keyframes(target).keyframes) == 2
    assert "wrote" in out


def test_ctrl_c_before_any_keyframe_writes_nothing(run, tmp_path, monkeypatch):
    from servokin.workflows.keyframes import Recorder

    def ctrl_c(self, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(Recorder, "capture", ctrl_c)
    target = write(tmp_path, "old\n", "mine.toml")
    code, out, err = run("record", str(target), "--simulate-hand", "--force", stdin="\n")
    assert code == 130
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.toml"]
    assert "was not written" in err


def test_nothing_captured_is_exit_code_1_and_no_file(run, tmp_path):
    target = tmp_path / "mine.toml"
    code, out, err = run("record", str(target), "--simulate-hand", stdin="q\n")
    assert code == 1 and not target.exists() and "nothing was captured" in err


@pytest.mark.parametrize("argv, words", [
    (("record", "x.toml"), "add --simulate-hand"),
    (("record", "x.json", "--simulate-hand"), "TOML"),
    (("record", "x.toml", "--simulate-hand", "--duration", "2"), "--duration goes with --rate"),
    (("record", "x.toml", "--simulate-hand", "--rate", "500"), "above 100 Hz"),
    (("--port", "/dev/ttyNOTHERE0", "record", "x.toml", "--simulate-hand"),
     "only works on mock://"),
    (("record", "calibration/" + WALK, "--simulate-hand", "--force"), "ships"),
])
def test_record_refuses_bad_requests(run, argv, words, tmp_path, monkeypatch):
    monkeypatch.chdir(Path(__file__).resolve().parents[2])
    before = Path("calibration", WALK).read_bytes()
    code, out, err = run(*argv)
    assert code == 2 and words in err
    assert Path("calibration", WALK).read_bytes() == before
    assert not Path("x.toml").exists()


def test_an_existing_file_needs_force(run, tmp_path):
    target = write(tmp_path, "mine\n")
    code, out, err = run("record", str(target), "--simulate-hand", stdin="\nq\n")
    assert code == 2 and "--force" in err and target.read_text() == "mine\n"


@pytest.mark.parametrize("command", ["record", "play"])
def test_help_has_an_example(capsys, command):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    out = capsys.readouterr().out
    assert "example:" in out and f"servokin {command} " in out


# -- a real Ctrl-C (SIGINT) on the real command ---------------------------------------------

def _interrupt_when(argv, marker: str, tmp_path):
    """Run ``servokin ARGV`` in a child process, send SIGINT once ``marker`` is on its
    standard output, and return (exit code, stdout, stderr)."""
    import os
    import signal
    import subprocess
    import threading

    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    child = subprocess.Popen([sys.executable, "-m", "servokin", *argv], cwd=tmp_path, env=env,
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    lines = []
    seen = threading.Event()

    def pump():
        for line in child.stdout:
            lines.append(line)
            if marker in line:
                seen.set()
        seen.set()

    reader = threading.Thread(target=pump, daemon=True)
    reader.start()
    assert seen.wait(30), "the command never got going"
    child.send_signal(signal.SIGINT)
    err = child.stderr.read()
    code = child.wait(30)
    reader.join(5)
    return code, "".join(lines), err


def test_sigint_during_play_holds_the_arm_and_exits_130(tmp_path):
    code, out, err = _interrupt_when(["play", WALK, "--loop", "--speed", "120"],
                                     "   1    2  forward", tmp_path)
    assert code == 130
    assert "interrupted after" in out and "the arm is left holding its position" in out
    assert "servokin: interrupted" in err and "Traceback" not in err


def test_sigint_during_record_keeps_the_keyframes(tmp_path):
    code, out, err = _interrupt_when(["record", "k.toml", "--simulate-hand", "--rate", "20",
                                      "--json"], '"keyframe": 5,', tmp_path)
    assert code == 130 and "Traceback" not in err
    frames = load_keyframes(tmp_path / "k.toml")
    assert len(frames.keyframes) >= 5
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]   # no temporary
