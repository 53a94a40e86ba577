"""``servokin plot`` and the plot options of the commands: the read loop in simulated time
(reads only, never writes), Ctrl-C, bus errors, and the command end to end on mock://."""

from __future__ import annotations

import json
import math
import os
import select
import signal
import subprocess
import sys
import time
from types import SimpleNamespace

import pytest

from servokin.controller import ArmController
from servokin import servos as tables
from servokin.sim.mockbus import MockBus
from servokin.calibration import load_calibration
from servokin.cli import build_parser, main
from servokin.cli.liveplot import check_plot_options
from servokin.cli.plot import GIVE_UP_S, watch
from servokin.errors import NoReplyError
from servokin.plot import PlotError
from servokin.sim.bus import SimBus
from servokin.sim.servo import ManualClock, SimServo

from .conftest import ARM_FILE

CALIBRATION = "calibration/thesis-arm-xl430.toml"
WRITES = ("write", "sync_write", "reg_write", "action", "set_torque", "write_goals")


@pytest.fixture
def clock():
    return ManualClock(100.0)


@pytest.fixture
def controller(arm, clock):
    calibration = load_calibration(CALIBRATION, arm)
    servos = [SimServo(tables.model(j.model), j.servo_id, clock=clock, baud=calibration.baud,
                       position=j.angle_to_ticks(0.0).ticks) for j in calibration.joints]
    sim = SimBus(calibration.protocol, servos, host_baud=calibration.baud)
    bus = MockBus(protocol=calibration.protocol, baud=calibration.baud, sim_bus=sim,
                  models={j.servo_id: j.model for j in calibration.joints}).open()
    ctl = ArmController(arm, calibration, bus, clock=clock, sleep=clock.advance)
    ctl.connect()
    yield ctl
    bus.close()


def forbid_writes(bus, monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("servokin plot wrote to a servo")
    for name in WRITES:
        monkeypatch.setattr(bus, name, refuse)


def test_watch_reads_at_the_rate_and_writes_nothing(controller, clock, monkeypatch):
    controller.move_joints((20.0, -30.0, 45.0))     # torque on, goals set
    forbid_writes(controller.bus, monkeypatch)
    seen = []
    result = watch(controller, seen.append, duration_s=2.0, rate_hz=25.0, clock=clock,
                   sleep=clock.advance)
    assert result.stopped_by == "duration"
    assert result.samples == len(seen) == 50
    assert result.failed_reads == 0
    assert all(result.torque_on.values())
    times = [s.time_s for s in seen]
    assert times[1] - times[0] == pytest.approx(1 / 25.0)
    for sample in seen:
        assert sample.goal_deg == pytest.approx((20.0, -30.0, 45.0), abs=0.1)
        assert sample.present_deg == pytest.approx((20.0, -30.0, 45.0), abs=0.5)
        assert sample.tip == pytest.approx(controller.tip_at(sample.present_deg))
        assert sample.target is None


def test_with_torque_off_no_goal_is_shown(controller, clock, monkeypatch):
    assert not controller.torque_on
    forbid_writes(controller.bus, monkeypatch)
    seen = []
    watch(controller, seen.append, duration_s=0.2, rate_hz=50.0, clock=clock,
          sleep=clock.advance)
    assert seen and all(all(math.isnan(g) for g in s.goal_deg) for s in seen)
    assert all(s.present_deg == pytest.approx((0.0, 0.0, 0.0), abs=0.1) for s in seen)


def test_ctrl_c_ends_the_watch_and_leaves_torque_and_goals_as_they_were(controller, clock,
                                                                         monkeypatch):
    controller.move_joints((10.0, 10.0, 30.0))
    bus = controller.bus
    ids = controller.calibration.ids
    before = (bus.sync_read("Torque_Enable", ids), bus.sync_read("Goal_Position", ids))
    forbid_writes(bus, monkeypatch)
    calls = []

    def sleep(seconds):
        calls.append(seconds)
        if len(calls) == 7:
            raise KeyboardInterrupt
        clock.advance(seconds)

    result = watch(controller, lambda s: None, duration_s=None, rate_hz=50.0, clock=clock,
                   sleep=sleep)
    assert result.stopped_by == "Ctrl-C" and result.samples == 7
    assert (bus.sync_read("Torque_Enable", ids), bus.sync_read("Goal_Position", ids)) == before


def test_a_closed_window_ends_the_watch(controller, clock):
    seen = []
    result = watch(controller, seen.append, duration_s=None, rate_hz=50.0,
                   keep_going=lambda: len(seen) < 5, clock=clock, sleep=clock.advance)
    assert result.stopped_by == "window closed" and result.samples == 5


def test_bus_errors_are_counted_then_given_up_on(controller, clock, monkeypatch):
    bus = controller.bus
    real = bus.read_positions
    failures = {"left": 3}

    def flaky(ids):
        if failures["left"]:
            failures["left"] -= 1
            raise NoReplyError(servo_id=1, port="mock://", instruction="sync read",
                               cause="no reply")
        return real(ids)

    monkeypatch.setattr(bus, "read_positions", flaky)
    result = watch(controller, lambda s: None, duration_s=1.0, rate_hz=10.0, clock=clock,
                   sleep=clock.advance)
    assert (result.failed_reads, result.samples) == (3, 7)

    failures["left"] = 10 ** 6       # the bus is gone for good
    started = clock()
    with pytest.raises(NoReplyError):
        watch(controller, lambda s: None, duration_s=None, rate_hz=10.0, clock=clock,
              sleep=clock.advance)
    assert clock() - started == pytest.approx(GIVE_UP_S, abs=0.25)


# -- option checks ---------------------------------------------------------------------------

@pytest.mark.parametrize("path, message", [
    ("plot.jpg", "ending in .png"), ("missing/plot.png", "does not exist"), (".", "is a folder")])
def test_save_plot_is_checked_before_anything_moves(tmp_path, path, message):
    args = SimpleNamespace(save_plot=str(tmp_path / path), plot=False)
    with pytest.raises(PlotError, match=message) as error:
        check_plot_options(args)
    assert str(error.value).startswith("--save-plot:") and error.value.exit_code == 2


def test_a_good_save_plot_becomes_an_absolute_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = SimpleNamespace(save_plot="arm.png", plot=False)
    check_plot_options(args)
    assert args.save_plot == str(tmp_path / "arm.png")


def test_plot_without_a_display_is_refused_up_front(monkeypatch):
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM"):
        monkeypatch.delenv(name, raising=False)
    if not sys.platform.startswith("linux"):
        pytest.skip("only X11/Wayland systems need a display server")
    with pytest.raises(PlotError, match="--plot: there is no display"):
        check_plot_options(SimpleNamespace(save_plot=None, plot=True))


@pytest.mark.parametrize("argv, message", [
    (["plot", "--save-plot", "/nonexistent-folder/x.png"], "does not exist"),
    (["plot", "--save-plot", "x.svg"], "ending in .png"),
    (["move", "2", "5.5", "2", "--save-plot", "x.svg"], "ending in .png"),
    (["joints", "0", "0", "0", "--save-plot", "/nonexistent-folder/x.png"], "does not exist"),
])
def test_bad_plot_options_exit_2_with_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


@pytest.mark.parametrize("value", ["0", "-3", "5000", "fast"])
def test_bad_rates_are_refused(value, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["plot", "--rate", value])
    assert exit_.value.code == 2


# -- end to end on the simulated arm ---------------------------------------------------------

# Ctrl-C as Python takes it by default, even where the test run itself was started with
# SIGINT ignored (a shell's "&" without job control, some CI runners): the child would inherit
# that, and Python keeps an inherited SIG_IGN, so the SIGINT the test sends would be lost.
_MAIN = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
         "from servokin.cli import main; sys.exit(main(sys.argv[1:]))")


def servokin(*argv, **kwargs):
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    return subprocess.Popen([sys.executable, "-c", _MAIN, *argv],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            **kwargs)


@pytest.fixture
def started():
    """``servokin(...)`` whose process (and so its plot process) never outlives the test."""
    procs = []

    def start(*argv, **kwargs):
        procs.append(servokin(*argv, **kwargs))
        return procs[-1]

    yield start
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
        proc.communicate()


def test_plot_command_on_mock_saves_and_reports(tmp_path):
    path = tmp_path / "arm.png"
    proc = servokin("plot", "--duration", "1", "--rate", "40", "--save-plot", str(path),
                    "--json")
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    report = json.loads(out)
    assert report["stopped_by"] == "duration" and report["saved"] == str(path)
    assert 10 <= report["samples"] <= 41 and report["failed_reads"] == 0
    assert report["dropped"] == 0
    assert report["torque"] == {"1": False, "2": False, "3": False}
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ctrl_c_ends_the_plot_command_and_still_saves(tmp_path, started):
    path = tmp_path / "stopped.png"
    proc = started("plot", "--save-plot", str(path), "--json")
    ready, _, _ = select.select([proc.stderr], [], [], 60)    # its "reading ..." line
    assert ready and "reading thesis-arm on mock://" in proc.stderr.readline()
    time.sleep(1.0)
    assert proc.poll() is None
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err         # without --duration, Ctrl-C is how it ends
    report = json.loads(out)
    assert report["stopped_by"] == "Ctrl-C" and report["samples"] > 0
    assert path.is_file()


def test_the_command_closes_the_port_without_writing(controller, monkeypatch, tmp_path,
                                                     capsys):
    """The whole command on a connected arm holding a pose: at the end the port is closed
    and nothing was written (ArmController.close would have held the arm by writing)."""
    import servokin.cli.session as session

    build_parser()      # import every command module first: none may bind the patched function
    controller.move_joints((15.0, 5.0, 40.0))
    forbid_writes(controller.bus, monkeypatch)
    monkeypatch.setattr(session, "open_controller", lambda args, **kw: controller)
    path = tmp_path / "held.png"
    assert main(["plot", "--duration", "0.3", "--rate", "20", "--save-plot", str(path)]) == 0
    out = capsys.readouterr().out
    assert "left as it was (torque on; nothing was written)" in out
    assert "shoulder_ud 15.0" in out and path.is_file()
    assert not controller.bus.is_open


@pytest.mark.parametrize("argv", [["joints", "10", "0", "20"], ["move", "2.0", "5.5", "2.0"]])
def test_move_and_joints_save_their_plot(argv, tmp_path, capsys):
    path = tmp_path / "move.png"
    assert main(argv + ["--speed", "200", "--save-plot", str(path)]) == 0
    assert "arrived" in capsys.readouterr().out
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.hardware
def test_watch_on_a_real_arm_reads_only(hardware_port, monkeypatch):
    """Safe on a real arm: the plot's read loop writes nothing (every write would fail)."""
    from servokin.cli.session import open_controller

    args = build_parser().parse_args(["plot", "--port", hardware_port])
    controller = open_controller(args)
    try:
        forbid_writes(controller.bus, monkeypatch)
        seen = []
        result = watch(controller, seen.append, duration_s=0.5, rate_hz=20.0)
        assert result.samples == len(seen) > 0
        assert all(len(s.present_deg) == len(controller.calibration.joints) for s in seen)
    finally:
        controller.bus.close()
