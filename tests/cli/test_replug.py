"""``record``, ``move --stream``, ``move --line`` and ``path`` ride out an adapter that is
pulled and plugged back in: the screen says "adapter gone, waiting" then "reconnected", and
the command goes on from where the arm is.

The test pulls the simulated adapter (the named ``sim://`` bus stops answering and its port
vanishes) and plugs it back from a thread, at points it knows the command has reached. Every
wait is bounded: a guard interrupts the command (exit 130, the test fails) if it hangs.
"""

from __future__ import annotations

import _thread
import os
import signal
import threading
import time

import pytest

from servokin import servos as tables
from servokin.controller import ArmController
from servokin.sim import BUSES, SimBus
from servokin.sim.recording import RecordingServo
from servokin.workflows import keyframes
from servokin.workflows.keyframes import load_keyframes

from helpers import json_lines, run_cli

CALIBRATION = "calibration/thesis-arm-xl430.toml"
GUARD_S = 60.0                    # no command here takes more than a few seconds
AWAY_S = 0.6                      # how long the adapter stays unplugged


class Rig:
    """Three XL430s on the sim:// bus ``replug``, the events a command reached (a keyframe
    captured, the waiting for the adapter begun and ended), and a guard against hangs."""

    def __init__(self, monkeypatch) -> None:
        self.sim = SimBus("dxl2", [RecordingServo(tables.XL430_W250, i, baud=1_000_000)
                                   for i in (1, 2, 3)])
        BUSES.add("replug", self.sim)
        self.captured = 0
        self.waiting = threading.Event()
        self.back = threading.Event()
        self.goals_at_replug: int | None = None     # goals servo 1 had when plugged back
        self.position_at_replug: dict[int, int] = {}
        self.errors: list[BaseException] = []
        real_capture, real_reconnect = keyframes.Recorder.capture, ArmController.reconnect

        def capture(recorder, **kw):
            frame = real_capture(recorder, **kw)
            self.captured += 1
            return frame

        def reconnect(controller, **kw):
            self.waiting.set()
            try:
                return real_reconnect(controller, **kw)
            finally:
                self.back.set()

        monkeypatch.setattr(keyframes.Recorder, "capture", capture)
        monkeypatch.setattr(ArmController, "reconnect", reconnect)
        self.guard = threading.Timer(GUARD_S, _thread.interrupt_main)
        self.guard.daemon = True
        self.guard.start()

    def argv(self, *command) -> list[str]:
        return ["--port", "sim://replug", "--calibration", CALIBRATION, *command]

    def until(self, condition, seconds: float = 20.0) -> None:
        end = time.monotonic() + seconds
        while not condition():
            if time.monotonic() > end:
                raise AssertionError("the command never got there")
            time.sleep(0.005)

    def pull(self) -> None:
        self.sim.unplugged = True

    def plug_back(self) -> None:
        self.waiting.wait(20.0)
        time.sleep(AWAY_S)
        self.goals_at_replug = len(self.sim.servo(1).goals_received)
        self.position_at_replug = {s.id: s.position for s in self.sim.servos}
        self.sim.plug_in()

    def in_thread(self, steps) -> threading.Thread:
        def run():
            try:
                steps()
            except BaseException as error:       # seen by the test, not lost in a thread
                self.errors.append(error)
        thread = threading.Thread(target=run, daemon=True)
        thread.start()
        return thread

    def close(self, thread: threading.Thread | None = None) -> None:
        if thread is not None:
            thread.join(timeout=20.0)
        self.guard.cancel()
        BUSES.reset()
        assert not self.errors, self.errors


@pytest.fixture
def rig(monkeypatch):
    made = Rig(monkeypatch)
    yield made
    made.guard.cancel()
    BUSES.reset()


# -- record --------------------------------------------------------------------------------------

def test_record_at_a_rate_goes_on_after_a_replug_without_inventing_samples(rig, capsys,
                                                                           tmp_path):
    target = tmp_path / "swing.toml"

    def steps():
        rig.until(lambda: rig.captured >= 5)
        rig.pull()
        rig.plug_back()

    thread = rig.in_thread(steps)
    code, out, err = run_cli(capsys, rig.argv("record", str(target), "--simulate-hand",
                                              "--rate", "10", "--duration", "3", "--json"))
    rig.close(thread)
    assert code == 0, err
    events = json_lines(out)
    adapter = [e for e in events if e.get("type") == "adapter"]
    assert [e["state"] for e in adapter] == ["gone", "reconnected"]
    assert adapter[1]["lost_torque"] == []
    summary = events[-1]
    assert summary["type"] == "summary" and summary["reconnects"] == 1
    frames = load_keyframes(target).keyframes
    assert summary["keyframes"] == len(frames)
    times = [f.time_s for f in frames[1:]]
    gaps = [t for t in times if t > 0.3]
    assert len(gaps) == 1 and gaps[0] >= AWAY_S             # one gap, its time true
    assert times.index(gaps[0]) >= 4 and times.index(gaps[0]) < len(times) - 1
    # --duration bounds the whole recording, the wait too; the gap holds no samples
    assert sum(times) <= 3.0 + 1e-6
    assert len(frames) <= 10 * (3.0 - AWAY_S) + 2
    assert not any(servo.torque for servo in rig.sim.servos)  # recording: torque stays off


def test_record_by_enter_waits_and_asks_for_the_lost_keyframe_again(rig, capsys, tmp_path,
                                                                    monkeypatch):
    target = tmp_path / "poses.toml"
    read_end, write_end = os.pipe()
    monkeypatch.setattr("sys.stdin", os.fdopen(read_end, "r"))
    typed = os.fdopen(write_end, "w")

    def enter(text="\n"):
        typed.write(text)
        typed.flush()

    def steps():
        for n in (1, 2):
            enter()
            rig.until(lambda: rig.captured >= n)
        rig.pull()
        enter()                                  # this capture finds the adapter gone
        rig.waiting.wait(20.0)
        enter()                                  # Enter while waiting: not captured
        rig.plug_back()
        rig.back.wait(20.0)
        enter()
        rig.until(lambda: rig.captured >= 3)
        enter("q\n")
        typed.close()

    thread = rig.in_thread(steps)
    code, out, err = run_cli(capsys, rig.argv("record", str(target), "--simulate-hand"))
    rig.close(thread)
    assert code == 0, err
    for words in ("adapter gone, waiting", "not captured: the adapter is gone", "reconnected",
                  "press Enter to capture it again", "the adapter was away 1 time"):
        assert words in out, out
    assert out.index("adapter gone") < out.index("reconnected")
    assert len(load_keyframes(target).keyframes) == 3
    assert not any(servo.torque for servo in rig.sim.servos)


@pytest.mark.parametrize("signum, code_wanted", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_while_waiting_saves_what_was_captured(rig, capsys, tmp_path, signum,
                                                        code_wanted):
    target = tmp_path / "cut.toml"

    def steps():
        rig.until(lambda: rig.captured >= 4)
        rig.pull()
        rig.waiting.wait(20.0)
        time.sleep(0.2)
        os.kill(os.getpid(), signum)

    thread = rig.in_thread(steps)
    code, out, err = run_cli(capsys, rig.argv("record", str(target), "--simulate-hand",
                                              "--rate", "10", "--duration", "20"))
    rig.close(thread)
    assert code == code_wanted, err
    assert "adapter gone, waiting" in out
    assert len(load_keyframes(target).keyframes) >= 4          # saved, whole
    assert "servos had torque off and keep it" in out
    assert not any(servo.torque for servo in rig.sim.servos)


# -- streaming -----------------------------------------------------------------------------------

def pull_mid_move(rig, goals: int = 10) -> None:
    rig.until(lambda: len(rig.sim.servo(1).goals_received) >= goals)
    rig.pull()


def assert_no_jump(rig, resuming: int = 5) -> None:
    """After the replug: the first goal holds each servo where it was, and the goals that
    resume the motion step no further than the motion's other goals do (a stream resumed
    where it would have been would jump by the time away times the speed)."""
    for servo in rig.sim.servos:
        goals = servo.goals_received
        k = rig.goals_at_replug
        assert len(goals) > k, "nothing was sent after the replug"
        assert abs(goals[k] - rig.position_at_replug[servo.id]) <= 2
        steps = [abs(b - a) for a, b in zip(goals, goals[1:])]
        # steps[k - 1] is from the last goal before the gap to the hold goal
        around = steps[k - 1:k - 1 + resuming]
        elsewhere = steps[:k - 1] + steps[k - 1 + resuming:]
        assert max(around) <= max(elsewhere) + 2, (around, max(elsewhere))


def test_move_stream_waits_and_goes_on_from_where_the_arm_is(rig, capsys):
    def steps():
        pull_mid_move(rig)
        rig.plug_back()

    thread = rig.in_thread(steps)
    code, out, err = run_cli(capsys, rig.argv("move", "2.0", "5.5", "2.0", "--stream",
                                              "--speed", "20"))
    rig.close(thread)
    assert code == 0, err
    assert "adapter gone, waiting" in out and "reconnected" in out
    assert out.index("adapter gone") < out.index("reconnected") < out.index("arrived")
    assert_no_jump(rig)
    assert all(servo.torque for servo in rig.sim.servos)        # holding at the end


def test_move_line_rides_out_a_replug_json(rig, capsys):
    def steps():
        pull_mid_move(rig, 20)
        rig.plug_back()

    thread = rig.in_thread(steps)
    code, out, err = run_cli(capsys, rig.argv("move", "2.0", "5.5", "2.0", "--line",
                                              "--json"))
    rig.close(thread)
    assert code == 0, err
    events = json_lines(out)
    assert [e["state"] for e in events[:2]] == ["gone", "reconnected"]
    report = events[-1]
    assert report["reached"] and report["max_line_deviation"] < 0.05
    assert_no_jump(rig)
    # the goals of the whole move, before the replug too (not the last attempt's alone);
    # servo 1 also got the holding goals that torque-on and the replug set
    received = len(rig.sim.servo(1).goals_received)
    assert rig.goals_at_replug >= 20
    assert received - 3 <= report["goals_sent"] <= received, (received, report["goals_sent"])


def test_a_servo_that_lost_torque_stops_the_stream_with_exit_3(rig, capsys):
    def steps():
        pull_mid_move(rig)
        rig.waiting.wait(20.0)
        rig.sim.servo(2).reboot()                # a brown-out while the adapter was away
        rig.plug_back()

    thread = rig.in_thread(steps)
    code, out, err = run_cli(capsys, rig.argv("move", "2.0", "5.5", "2.0", "--stream"))
    rig.close(thread)
    assert code == 3, err
    assert "reconnected; servo(s) 2 lost torque" in out
    assert "servo(s) 2" in err and "lost torque" in err
    assert not rig.sim.servo(2).torque                         # not re-enabled
    assert rig.sim.servo(1).torque and rig.sim.servo(3).torque
    after = rig.sim.servo(1).goals_received[rig.goals_at_replug:]
    assert after and all(g == after[0] for g in after)         # held; nothing streamed


def test_the_timeout_running_out_while_waiting_ends_as_a_timeout(rig, capsys):
    thread = rig.in_thread(lambda: pull_mid_move(rig))         # never plugged back
    code, out, err = run_cli(capsys, rig.argv("move", "2.0", "5.5", "2.0", "--stream",
                                              "--timeout", "1.5"))
    rig.close(thread)
    assert code == 1, err
    assert "giving up after the 1.5 s of --timeout" in out
    assert "did NOT arrive before the timeout" in out and "did not come back" in out
    assert "the servos keep the goal and torque they had" in out
    for servo in rig.sim.servos:                # what the words say: torque on, last goal
        assert servo.torque and servo.goal == servo.goals_received[-1]


def test_ctrl_c_while_a_stream_waits_leaves_a_defined_state(rig, capsys):
    def steps():
        pull_mid_move(rig)
        rig.waiting.wait(20.0)
        time.sleep(0.2)
        os.kill(os.getpid(), signal.SIGINT)

    thread = rig.in_thread(steps)
    code, out, err = run_cli(capsys, rig.argv("move", "2.0", "5.5", "2.0", "--stream"))
    rig.close(thread)
    assert code == 130, err
    assert "adapter gone, waiting" in out
    assert "stopped: the arm is left in an unknown state (the port was lost: the servos keep " \
           "the goal and torque they had)" in err
    for servo in rig.sim.servos:                # what the words say
        assert servo.torque and servo.goal == servo.goals_received[-1]


def test_the_timeout_bounds_a_line_too(capsys):
    # the budget the wait shares: a line cut short by --timeout did not arrive (exit 1)
    code, out, err = run_cli(capsys, ["--port", "mock://", "move", "2.0", "5.5", "2.0",
                                      "--line", "--timeout", "0.3"])
    assert code == 1, err
    assert "did NOT arrive before the timeout in 0.3" in out


def test_path_is_planned_again_from_where_the_tip_is_after_a_replug(rig, capsys):
    def steps():
        pull_mid_move(rig, 60)
        rig.plug_back()

    thread = rig.in_thread(steps)
    code, out, err = run_cli(capsys, rig.argv("path", "thesis-rectangle.csv",
                                              "--speed-units-s", "1.5"))
    rig.close(thread)
    assert code == 0, err
    assert out.index("adapter gone") < out.index("reconnected") < out.index("segment 5/5")
    assert "segment 6/" not in out
    assert_no_jump(rig)


def test_path_gives_up_when_the_adapter_stays_away_past_its_timeout(rig, capsys):
    thread = rig.in_thread(lambda: pull_mid_move(rig, 60))     # never plugged back
    code, out, err = run_cli(capsys, rig.argv("path", "thesis-rectangle.csv",
                                              "--speed-units-s", "1.5", "--timeout", "2",
                                              "--loop"))
    rig.close(thread)
    assert code == 1, err
    assert "giving up after the 2 s of --timeout" in out
    assert "did NOT arrive before the timeout" in out and "did not come back" in out
    assert "loop 2" not in out
    for servo in rig.sim.servos:                # what the words say: torque on, last goal
        assert servo.torque and servo.goal == servo.goals_received[-1]


def test_path_cut_short_by_its_timeout_did_not_arrive_and_stops_looping(capsys):
    code, out, err = run_cli(capsys, ["--port", "mock://", "path", "thesis-rectangle.csv",
                                      "--timeout", "0.4", "--loop", "--json"])
    assert code == 1, err
    reports = json_lines(out)
    assert len(reports) == 1
    assert reports[0]["reached"] is False and reports[0]["arrived"] is False
    assert reports[0]["duration_s"] < 2.0


# -- mirror --------------------------------------------------------------------------------------

def test_mirror_waits_for_the_follower_and_goes_on(rig, capsys):
    leader = SimBus("dxl2", [RecordingServo(tables.XL430_W250, i, baud=1_000_000)
                             for i in (1, 2, 3)])
    BUSES.add("leader", leader)

    def steps():
        pull_mid_move(rig, 40)
        rig.plug_back()

    thread = rig.in_thread(steps)
    code, out, err = run_cli(capsys, rig.argv("mirror", "--leader", "sim://leader",
                                              "--duration", "3", "--rate", "50", "--json"))
    rig.close(thread)
    assert code == 0, err
    events = json_lines(out)
    adapter = [e for e in events if e.get("type") == "adapter"]
    assert [(e["state"], e["arm"]) for e in adapter] == [("gone", "follower"),
                                                         ("reconnected", "follower")]
    assert events[-1]["reconnects"] == 1 and events[-1]["stopped_by"] == "duration"
    assert "follower's adapter gone" not in err        # JSON: events, not words
    assert_no_jump(rig)
    assert all(servo.torque for servo in rig.sim.servos)        # the follower holds
    assert not any(servo.torque for servo in leader.servos)     # the leader is limp
