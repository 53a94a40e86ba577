"""``servokin setup`` on sim://: one servo at a time, found at any id and rate, written to the
calibration's id and rate, verified; two servos at once refused; rerun and interrupt safe."""

from __future__ import annotations

import io
import json
import os
import signal
from contextlib import contextmanager

import pytest

from servokin.buses.factory import open_bus
from servokin.calibration import load_calibration
from servokin.cli import main
from servokin.cli.hints import render
from servokin.errors import PortError
from servokin.workflows.probe import BusOpener, opener_for
from servokin.resources import resolve
from servokin.workflows.setup import SetupFailed, SetupProblem, run_setup
from servokin.sim import BUSES

XL430 = "calibration/thesis-arm-xl430.toml"
STS = "calibration/thesis-arm-sts3215.toml"


def calibration(path=XL430):
    return load_calibration(resolve(path, what="calibration file"))


class ScriptUI:
    """A person who answers from a list: "go", "skip" or "quit" per connect question."""

    def __init__(self, answers=("go",), *, interactive=True, confirm=False):
        self.answers = list(answers)
        self.interactive = interactive
        self.confirm_answer = confirm
        self.asked: list[tuple[str, object]] = []
        self.notes: list[str] = []
        self.bars: dict[str, list[tuple[int, int]]] = {}

    def connect(self, target, number, total, problem):
        self.asked.append((target.joint, problem))
        return self.answers.pop(0) if self.answers else "quit"

    def confirm(self, question):
        self.notes.append("asked: " + question)
        return self.confirm_answer

    @contextmanager
    def progress(self, description, total):
        updates = self.bars.setdefault(description, [])
        yield lambda done, total: updates.append((done, total))

    def note(self, text):
        self.notes.append(text)


class RecordingOpener(BusOpener):
    """A BusOpener that records the id and rate changes made through its buses and can run a
    hook right after one (``after[name](bus)``)."""

    def __init__(self, port, after=None):
        super().__init__(port)
        self.changes: list[tuple] = []
        self.after = after or {}

    def open(self, protocol, baud, models=None):
        bus = super().open(protocol, baud, models)
        for name in ("change_id", "change_baud"):
            original = getattr(bus, name)

            def wrapped(*args, _original=original, _name=name, **kw):
                result = _original(*args, **kw)
                self.changes.append((_name, *args))
                if _name in self.after:
                    self.after[_name](bus)
                return result

            setattr(bus, name, wrapped)
        return bus


def servos(name):
    return [(s.id, s.baud) for s in BUSES.get(name).servos]


def pings_at(url, protocol, baud, servo_id):
    with open_bus(url, protocol, baud=baud, models={}) as bus:
        return bus.ping(servo_id, retries=0)


def test_a_new_servo_gets_the_calibrated_id_and_rate_and_answers_there():
    cal = calibration()
    opener = RecordingOpener("sim://bench?ids=1&baud=factory")
    ui = ScriptUI()
    report = run_setup(cal, opener, ui, joints=["elbow"])
    assert report.ok
    (outcome,) = report.outcomes
    assert outcome.result == "set up" and outcome.verified
    assert (outcome.found.servo_id, outcome.found.baud) == (1, 57600)     # where it shipped
    assert outcome.changes == ["id 1 -> 3", "baud 57600 -> 1000000"]
    assert servos("bench") == [(3, 1_000_000)]
    # checked independently of setup: it answers at the new settings, not at the old
    assert pings_at("sim://bench", "dxl2", 1_000_000, 3).model == "XL430-W250"
    assert pings_at("sim://bench", "dxl2", 57600, 1) is None
    assert any(n.startswith("found XL430-W250 (model 1060, firmware 46) at id 1, 57600 bps")
               for n in ui.notes)
    assert "verified: it answers at id 3, 1000000 bps, and nothing is left at id 1, " \
           "57600 bps" in ui.notes
    # the search showed its progress, to the end
    done, total = ui.bars["searching"][-1]
    assert done == total > 0


def test_a_servo_already_in_place_is_left_alone_so_a_rerun_is_safe():
    cal = calibration()
    first = run_setup(cal, opener_for("sim://bench?ids=1&baud=factory"), ScriptUI(),
                      joints=["elbow"])
    assert first.ok
    again = RecordingOpener("sim://bench")
    report = run_setup(cal, again, ScriptUI(), joints=["elbow"])
    (outcome,) = report.outcomes
    assert report.ok and outcome.result == "already set up" and outcome.verified
    assert outcome.changes == [] and again.changes == []
    assert servos("bench") == [(3, 1_000_000)]


def test_two_new_servos_connected_at_once_are_refused_and_left_untouched():
    # two new servos at id 1, resting at different ticks (as two real ones do)
    url = "sim://bench?ids=1,1&baud=factory&position=2048,2100"
    cal = calibration()
    opener = RecordingOpener(url)
    ui = ScriptUI(["go", "skip"])          # told of the problem, the person skips
    report = run_setup(cal, opener, ui, joints=["elbow"])
    (joint, problem), = [a for a in ui.asked if a[1] is not None]
    assert isinstance(problem, SetupProblem) and problem.kind == "collision"
    assert "more than one servo" in problem.message and "connect only" in problem.hint
    assert report.outcomes[0].result == "skipped" and not report.ok
    assert opener.changes == [] and servos("bench") == [(1, 57600), (1, 57600)]


def test_two_servos_at_different_ids_are_refused():
    cal = calibration()
    report = run_setup(cal, RecordingOpener("sim://bench?ids=1,2&baud=factory"),
                       ScriptUI(interactive=False), joints=["elbow"])
    assert isinstance(report.error, SetupProblem) and report.error.kind == "several"
    assert "2 servos answer" in report.error.message
    assert servos("bench") == [(1, 57600), (2, 57600)]


@pytest.mark.parametrize("url, kind, says", [
    ("sim://bench?ids=1&model=XL330-M288&baud=factory", "model",
     "found XL330-M288 at id 1, 57600 bps, but the calibration says joint elbow is a XL430-W250"),
    ("sim://bench?protocol=feetech&ids=1&baud=factory", "protocol",
     "it speaks feetech, but the calibration's servos speak dxl2"),
    ("sim://bench?ids=2", "other-joint", "where the servo of joint shoulder_lr belongs"),
])
def test_a_servo_that_cannot_be_this_joint_is_refused(url, kind, says):
    before = servos("bench") if "bench" in BUSES else None
    report = run_setup(calibration(), RecordingOpener(url), ScriptUI(interactive=False),
                       joints=["elbow"])
    assert isinstance(report.error, SetupProblem) and report.error.kind == kind
    assert says in report.error.message
    assert before is None or servos("bench") == before


def test_nothing_connected_says_what_to_check():
    report = run_setup(calibration(), opener_for("sim://bench?ids=9&baud=9600"),
                       ScriptUI(interactive=False), joints=["elbow"], full_scan=False)
    assert report.error.kind == "nothing"
    assert report.error.message.startswith(
        "no servo answered at the usual ids (the joint's, 1 and the arm's), at any rate or "
        "protocol (")
    assert "the SDK cannot open the port at them: dxl2 at 4500000" in report.error.message
    assert "power" in report.error.hint and "cable" in report.error.hint
    # the library says it in words; the command line names the flag
    assert "without --no-full-scan" in render(report.error.hint, report.error.remedies)


def test_a_feetech_servo_is_set_up_and_its_eeprom_locked_again():
    # a new STS3215 ships at id 1, 1 Mbps: exactly where shoulder_ud's servo belongs, so
    # setup asks whether this is a new servo; yes
    cal = calibration(STS)
    ui = ScriptUI(confirm=True)
    report = run_setup(cal, opener_for("sim://bench?protocol=feetech&ids=1"), ui,
                       joints=["elbow"])
    assert any("every new STS3215 is" in n for n in ui.notes)
    assert report.ok and report.outcomes[0].changes == ["id 1 -> 3"]
    servo = BUSES.get("bench").servo(3)
    assert servo.read("Lock") == 1
    assert pings_at("sim://bench", "feetech", 1_000_000, 3).model == "STS3215"


def test_a_feetech_servo_whose_rate_changes_is_locked_again():
    # the driver leaves Lock at 0 after a rate change; setup locks it once verified
    report = run_setup(calibration(STS), opener_for("sim://bench?protocol=feetech&ids=1"
                                                    "&baud=500000"), ScriptUI(),
                       joints=["elbow"])
    assert report.ok and report.outcomes[0].changes == ["id 1 -> 3", "baud 500000 -> 1000000"]
    assert BUSES.get("bench").servo(3).read("Lock") == 1


def test_a_servo_where_another_joint_belongs_is_refused_unless_the_person_says_it_is_new():
    cal = calibration(STS)
    report = run_setup(cal, opener_for("sim://bench?protocol=feetech&ids=1"),
                       ScriptUI(interactive=False, confirm=False), joints=["elbow"])
    assert report.error.kind == "other-joint" and servos("bench") == [(1, 1_000_000)]


def test_ctrl_c_while_writing_waits_until_the_servo_is_set_up_and_verified():
    def interrupt(bus):
        os.kill(os.getpid(), signal.SIGINT)          # Ctrl-C right after the id changed

    opener = RecordingOpener("sim://bench?ids=1&baud=factory", after={"change_id": interrupt})
    with pytest.raises(KeyboardInterrupt):
        run_setup(calibration(), opener, ScriptUI(), joints=["elbow"])
    # not half changed: the id and the rate are both written
    assert [c[0] for c in opener.changes] == ["change_id", "change_baud"]
    assert servos("bench") == [(3, 1_000_000)]


def test_quitting_before_a_joint_changes_nothing_and_the_rerun_finishes():
    cal = calibration()
    report = run_setup(cal, RecordingOpener("sim://bench?ids=1&baud=factory"), ScriptUI(["quit"]))
    assert report.quit and report.outcomes == [] and servos("bench") == [(1, 57600)]
    report = run_setup(cal, opener_for("sim://bench"), ScriptUI(), joints=["shoulder_ud"])
    assert report.ok and servos("bench") == [(1, 1_000_000)]


def test_power_lost_half_way_is_finished_by_the_rerun():
    def power_cut(bus):
        raise PortError("lost the port sim://bench: the adapter lost power")

    cal = calibration()
    opener = RecordingOpener("sim://bench?ids=1&baud=factory", after={"change_id": power_cut})
    report = run_setup(cal, opener, ScriptUI(), joints=["elbow"])
    assert isinstance(report.error, SetupFailed)
    assert "run `servokin setup` again" in render(report.error.hint, report.error.remedies)
    assert servos("bench") == [(3, 57600)]            # half done: new id, old rate
    report = run_setup(cal, opener_for("sim://bench"), ScriptUI(), joints=["elbow"])
    assert report.ok and report.outcomes[0].changes == ["baud 57600 -> 1000000"]
    assert servos("bench") == [(3, 1_000_000)]


# -- the command ---------------------------------------------------------------------------


def test_setup_on_the_simulated_bench_sets_up_every_joint(capsys):
    assert main(["setup", "--yes", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["ok"] and [j["result"] for j in data["joints"]] == ["set up"] * 3
    assert [(j["found"]["id"], j["found"]["baud"]) for j in data["joints"]] == [(1, 57600)] * 3
    assert [(j["id"], j["baud"]) for j in data["joints"]] == [(1, 10**6), (2, 10**6), (3, 10**6)]


def test_setup_asks_for_each_servo_and_stops_when_told(capsys, monkeypatch):
    monkeypatch.setattr("sys.stdin", io.StringIO("\nq\n"))
    assert main(["setup"]) == 1                       # one joint done, then quit
    captured = capsys.readouterr()
    assert "Connect ONLY the servo of shoulder_ud" in captured.err
    assert "Connect ONLY the servo of shoulder_lr" in captured.err
    assert "1 of 1 servo(s) set up on mock://; stopped before the end" in captured.out


def test_setup_refuses_two_servos_with_exit_code_3(capsys):
    url = "sim://?ids=1,1&baud=factory&position=2048,2100"
    assert main(["setup", "--port", url, "--joint", "elbow", "--yes", "--json"]) == 3
    data = json.loads(capsys.readouterr().out)
    assert data["joints"][0]["result"] == "failed" and "more than one servo" in data["error"]


def test_setup_bad_joint_and_missing_port(capsys):
    assert main(["setup", "--joint", "wrist", "--yes"]) == 2
    assert "the arm has no joint 'wrist'" in capsys.readouterr().err
    assert main(["setup", "--port", "/dev/servokin-no-such-port", "--yes"]) == 3
    err = capsys.readouterr().err
    assert "cannot open /dev/servokin-no-such-port" in err
    assert "does not exist" in err and "`servokin ports` tells more" in err
