"""What several test folders share: the thesis arm's servos simulated on the mock bus in
simulated time, a controller on them, and running the CLI in-process.

Importable from every test module as ``helpers`` (``tests/`` is on the path: it has a
conftest and no ``__init__``). Fixtures stay in each folder's conftest, which builds them from
these pieces with the clock, pose and options that folder's tests need.
"""

from __future__ import annotations

import io
import json
import sys

from servokin.controller import ArmController
from servokin import servos as tables
from servokin.sim.mockbus import MockBus
from servokin.cli import main
from servokin.sim.bus import SimBus
from servokin.sim.faults import FaultConfig
from servokin.sim.servo import SimServo

THESIS_ARM = "calibration/thesis-arm.toml"
THESIS_XL430 = "calibration/thesis-arm-xl430.toml"

#: the keys of every ``servokin ik --json`` answer (issue 2)
IK_KEYS = {"target", "angles_deg", "tip", "error", "iterations", "converged", "solver"}


def make_sim(calibration, clock, start_deg=None, *, start_ticks=None) -> SimBus:
    """The calibration's servos on a simulated bus, at the joint angles ``start_deg`` (or the
    raw positions ``start_ticks``; default: every joint at 0 degrees)."""
    joints = calibration.joints
    if start_ticks is None:
        angles = (0.0,) * len(joints) if start_deg is None else start_deg
        start_ticks = [j.angle_to_ticks(a).ticks for j, a in zip(joints, angles)]
    servos = [SimServo(tables.model(j.model), j.servo_id, clock=clock, baud=calibration.baud,
                       position=ticks)
              for j, ticks in zip(joints, start_ticks)]
    return SimBus(calibration.protocol, servos, host_baud=calibration.baud)


def make_controller(arm, calibration, sim, clock, **options) -> ArmController:
    """A connected controller on ``sim`` through the mock bus; it sleeps by advancing
    ``clock``, so moves take no wall time. ``options`` go to :class:`ArmController`."""
    bus = MockBus(protocol=calibration.protocol, baud=calibration.baud, sim_bus=sim,
                  models={j.servo_id: j.model for j in calibration.joints}).open()
    ctl = ArmController(arm, calibration, bus, clock=clock, sleep=clock.advance, **options)
    ctl.connect()
    return ctl


def run_cli(capsys, argv, *, monkeypatch=None, stdin=None) -> tuple[int, str, str]:
    """Run ``servokin ARGV`` in this process; (exit code, stdout, stderr). With ``stdin``
    (needs ``monkeypatch``), that text is what the command reads from standard input."""
    if stdin is not None:
        monkeypatch.setattr(sys, "stdin", io.StringIO(stdin))
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def spy_on(monkeypatch, owner, name: str) -> list:
    """What ``owner.name(...)`` returns from now on, in order (the function still runs)."""
    seen = []
    real = getattr(owner, name)

    def spy(*a, **kw):
        result = real(*a, **kw)
        seen.append(result)
        return result

    monkeypatch.setattr(owner, name, spy)
    return seen


def spy_on_controllers(monkeypatch, module) -> list:
    """The controllers that ``module.open_controller`` opens from now on (to look at the
    servos after a command ran), in order."""
    return spy_on(monkeypatch, module, "open_controller")


def json_lines(text: str) -> list[dict]:
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def make_protocol_sim(protocol: str, ids=(1, 2, 3), *, model: str | tables.ModelSpec | None = None,
             faults: FaultConfig | None = None, clock=None, baud: int = 1_000_000,
             servo_class=SimServo) -> SimBus:
    """``ids`` servos of one model (default: the protocol's default model) on a simulated bus
    of ``protocol``, at the centre tick: for tests of a bus or driver, where no arm is needed."""
    spec = model if isinstance(model, tables.ModelSpec) else tables.model(
        model or tables.DEFAULT_MODELS[protocol])
    extra = {} if clock is None else {"clock": clock}
    servos = [servo_class(spec, i, baud=baud, **extra) for i in ids]
    return SimBus(protocol, servos, faults=faults, host_baud=baud)
