"""Setting up a new arm one servo at a time (``servokin setup``), without a terminal.

Every new servo ships at id 1 and a factory rate, so the servos of a new arm cannot share a
bus until each has been given the id and rate the arm's calibration expects. For each joint:

1. the person connects only that joint's servo (:class:`SetupUI.connect`: go, skip or quit);
2. the servo is found at any rate and protocol (:func:`locate`: the likely ids at every rate
   first, then, when nothing answered, every id);
3. it is checked: exactly one servo answers, it speaks the calibration's protocol, it is the
   model the calibration names, and it is not the already set-up servo of another joint;
4. torque off (id and rate are EEPROM items, which X series refuse to change with torque
   on), Feetech EEPROM unlocked, the id and then the rate written, the lock restored;
5. verified: the servo answers at its new id and rate, with the same model, and nothing
   answers any more where it was (which would mean two servos were connected).

A joint that two servos turn has a second target, "JOINT (secondary)": that servo gets its
own id and rate, and then the joint's id in its Secondary_ID and bit 0 of its Drive_Mode as
the calibration says (:mod:`servokin.secondary`), so that it follows the joint's servo.

Safe to interrupt and to run again. A servo already at its target id and rate is recognised
and left alone. Steps 4 and 5 run with Ctrl-C deferred: an interrupt that arrives then takes
effect once the servo is changed and verified, so the servo is left either untouched or fully
set up, and every port is closed on the way out. If a write fails half-way (power lost),
running setup again finds the servo wherever it is and finishes the job.

Problems that changed nothing (nobody answers, two servos, a wrong model...) are a
:class:`SetupProblem`: an interactive UI shows it and asks again; a non-interactive one stops.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from dataclasses import dataclass, field
from typing import Callable, ContextManager, Iterator, Mapping, Protocol, Sequence

from .. import servos as tables
from ..buses.interface import Progress
from ..buses.status import ServoInfo
from ..calibration import Calibration
from ..errors import (BusError, CommunicationError, ConfigError, Remedy, ServokinError,
                      UsageError)
from ..secondary import REVERSE_BIT
from .probe import (FACTORY_ID, ID_RANGES, BusOpener, SearchResult, bauds_for, describe,
                    factory_baud, info_json, plan, protocol_order, search, second_servo,
                    total_pings)


#: setting up a servo (again: it finds the servo wherever it is)
SET_UP = Remedy("set_up", "the setup")
#: a search of every id, not only the usual ones
FULL_SCAN = Remedy("full_scan", "with a search of every id")
#: the checks of the whole arm
CHECK_ARM = Remedy("check_arm", "a check of the whole arm")


class SetupProblem(BusError):
    """A reason the servo was not set up; nothing was changed. ``kind`` is one of
    ``nothing``, ``several``, ``collision``, ``protocol``, ``model``, ``other-joint``."""

    def __init__(self, kind: str, message: str, *, hint: str | None = None,
                 remedies: tuple[Remedy, ...] = ()) -> None:
        super().__init__(message, hint=hint, remedies=remedies)
        self.kind = kind


class SetupFailed(BusError):
    """Writing or verifying failed: the servo may be half changed. Running setup again finds
    it wherever it is."""


@dataclass(frozen=True)
class JointTarget:
    """Where a joint's servo must end up."""

    joint: str
    servo_id: int
    baud: int
    protocol: str
    spec: tables.ModelSpec
    #: a joint's second servo: the id it follows (its Secondary_ID) and its Reverse bit
    follows: int | None = None
    reverse: bool = False

    @property
    def where(self) -> str:
        return f"id {self.servo_id}, {self.baud} bps"


def targets(calibration: Calibration, joints: Sequence[str] | None = None) -> list[JointTarget]:
    """The targets of the calibration's joints (``joints``: only these, in the arm's order)."""
    names = list(calibration.joint_names)
    if joints:
        unknown = [j for j in joints if j not in names]
        if unknown:
            raise UsageError(f"the arm has no joint {unknown[0]!r}; its joints: "
                             + ", ".join(names))
    out = []
    for joint in calibration.joints:
        # the joint's servo, then its second one (picked with the joint)
        for servo in (joint, joint.of_secondary()) if joint.secondary else (joint,):
            try:
                servo.spec.baud_code(calibration.baud)
            except ValueError as error:
                raise ConfigError(str(error), path=calibration.path, field="baud",
                                  hint="choose a rate the servos can run at") from None
            if joints and joint.joint not in joints:
                continue
            second = joint.secondary if servo is not joint else None
            out.append(JointTarget(servo.joint, servo.servo_id, calibration.baud,
                                   calibration.protocol, servo.spec,
                                   follows=None if second is None else joint.servo_id,
                                   reverse=bool(second and second.reverse)))
    return out


# -- the person at the keyboard -----------------------------------------------------------


class SetupUI(Protocol):
    """What the procedure asks and tells; the CLI implements it on a terminal, tests in code.

    ``interactive`` False means nobody can fix a problem: the run stops at the first one.
    """

    interactive: bool

    def connect(self, target: JointTarget, number: int, total: int,
                problem: SetupProblem | None) -> str:
        """"go" once only this joint's servo is connected, "skip" or "quit"."""

    def confirm(self, question: str) -> bool: ...

    def progress(self, description: str, total: int) -> ContextManager[Progress]: ...

    def note(self, text: str) -> None: ...


@dataclass
class JointOutcome:
    joint: str
    target_id: int
    target_baud: int
    result: str                       # "set up", "already set up", "skipped", "failed"
    found: ServoInfo | None = None
    changes: list[str] = field(default_factory=list)
    verified: bool = False
    warnings: list[str] = field(default_factory=list)
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.result in ("set up", "already set up")

    def to_json(self) -> dict:
        return {"joint": self.joint, "id": self.target_id, "baud": self.target_baud,
                "result": self.result, "ok": self.ok, "verified": self.verified,
                "found": info_json(self.found) if self.found else None,
                "changes": list(self.changes), "warnings": list(self.warnings),
                "message": self.message}


@dataclass
class SetupReport:
    outcomes: list[JointOutcome]
    quit: bool = False
    error: ServokinError | None = None

    @property
    def ok(self) -> bool:
        return self.error is None and not self.quit and all(o.ok for o in self.outcomes)


# -- Ctrl-C ---------------------------------------------------------------------------------


@contextlib.contextmanager
def deferred_interrupt() -> Iterator[None]:
    """Hold back Ctrl-C (SIGINT) for the duration; re-raise it as KeyboardInterrupt after.

    Only the main thread can handle signals; elsewhere this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if pending:
        raise KeyboardInterrupt


# -- finding the servo ------------------------------------------------------------------------


def likely_ids(target: JointTarget, calibration: Calibration) -> list[int]:
    """The target id, the factory id, then the other joints' ids."""
    return list(dict.fromkeys([target.servo_id, FACTORY_ID, *calibration.ids]))


def locate(opener: BusOpener, target: JointTarget, calibration: Calibration, ui: SetupUI, *,
           full_scan: bool = True) -> SearchResult:
    """Search for the servo: likely ids at every rate of the calibration's protocol, then of
    the others, then (``full_scan``) every id at every rate of the calibration's protocol."""
    ids = likely_ids(target, calibration)
    first = [target.baud, factory_baud(target.spec)]
    phases = [
        ("searching", plan([target.protocol], lambda p: ids, lambda p: bauds_for(p, first))),
        ("other protocols", plan(protocol_order(target.protocol)[1:], lambda p: ids,
                                 lambda p: bauds_for(p))),
    ]
    if full_scan:
        phases.append(("every id", plan([target.protocol], lambda p: ID_RANGES[p],
                                        lambda p: bauds_for(p, first))))
    result = SearchResult()
    for description, attempts in phases:
        if description == "every id":
            ui.note("nothing answered at the usual ids; trying every id at every rate "
                    "(on real hardware this can take a minute)")
        with ui.progress(description, total_pings(attempts)) as update:
            result.extend(search(opener, attempts, progress=update))
        if result.anything:
            break
    return result


def nothing_found(target: JointTarget, result: SearchResult, *,
                  full_scan: bool = True) -> SetupProblem:
    skipped = ""
    if result.skipped:
        cannot = ", ".join(s.split(":", 1)[0] for s in result.skipped)
        skipped = f"; not tried, as the SDK cannot open the port at them: {cannot}"
    where = "any id" if full_scan else "the usual ids (the joint's, 1 and the arm's)"
    hint = (f"check that the {target.spec.name} has power (its LED blinks once when powered "
            "on) and a supply of the right voltage, that the cable is plugged in firmly at "
            "both ends, and that the adapter suits the servo (TTL for XL/AX/STS)")
    if not full_scan:
        hint += f"; a servo at an unusual id is found {FULL_SCAN.words}"
    return SetupProblem(
        "nothing",
        f"no servo answered at {where}, at any rate or protocol ({result.pings} pings"
        f"{skipped})", hint=hint, remedies=() if full_scan else (FULL_SCAN,))


def single(target: JointTarget, result: SearchResult, *, full_scan: bool = True) -> ServoInfo:
    """The one servo found, or the problem that there is not exactly one."""
    connect_one = f"connect only the servo of joint {target.joint}, unplug the others"
    if result.garbled:
        g = result.garbled[0]
        raise SetupProblem(
            "collision",
            f"the replies at id {g.servo_id} ({g.baud} bps, {g.protocol}) are garbled: more "
            "than one servo answers at that id (new servos all ship as id 1)",
            hint=connect_one)
    if len(result.found) > 1:
        listed = "; ".join(describe(info) for info in result.found)
        raise SetupProblem("several", f"{len(result.found)} servos answer: {listed}",
                           hint=connect_one)
    if not result.found:
        raise nothing_found(target, result, full_scan=full_scan)
    return result.found[0]


def check_servo(info: ServoInfo, target: JointTarget, all_targets: Sequence[JointTarget],
                ui: SetupUI, placed: Mapping[tuple[int, int], str] | None = None) -> None:
    """Refuse a servo that cannot be this joint's. ``placed`` maps (id, baud) to the joint
    whose servo this run left there and that nobody can have unplugged since (no person was
    asked to connect another): a servo found at such a place is that one."""
    spec = target.spec
    if info.protocol != target.protocol:
        raise SetupProblem(
            "protocol",
            f"found {describe(info)}: it speaks {info.protocol}, but the calibration's "
            f"servos speak {target.protocol}",
            hint=f"connect the {spec.name} of joint {target.joint}, or use a calibration "
                 "for this servo")
    if info.model_number != spec.model_number:
        found = info.model or f"an unknown model (number {info.model_number})"
        raise SetupProblem(
            "model",
            f"found {found} at id {info.servo_id}, {info.baud} bps, but the calibration says "
            f"joint {target.joint} is a {spec.name}",
            hint="connect the right servo, or fix the model in the calibration file")
    if (info.servo_id, info.baud) == (target.servo_id, target.baud):
        return
    others = [t for t in all_targets if t.joint != target.joint
              and (t.servo_id, t.baud) == (info.servo_id, info.baud)]
    if not others:
        return
    other = others[0]
    here = (placed or {}).get((info.servo_id, info.baud))
    if here is not None and here != target.joint:
        raise SetupProblem(
            "other-joint",
            f"the servo found at id {info.servo_id}, {info.baud} bps is the one just set up "
            f"as {here}: nobody connected another one since (nobody is asked in this run)",
            hint=f"set up one joint at a time: connect only the servo of joint {target.joint} "
                 f"and run {SET_UP.words} for that joint", remedies=(
                     Remedy("set_up", SET_UP.words, joint=target.joint),))
    factory = info.servo_id == FACTORY_ID and info.baud == factory_baud(spec)
    if factory and ui.confirm(
            f"This servo is at id {info.servo_id}, {info.baud} bps: every new {spec.name} "
            f"is, but so is the servo of joint {other.joint} once set up. Is it the servo of "
            f"joint {target.joint}?"):
        return
    raise SetupProblem(
        "other-joint",
        f"this servo is at id {info.servo_id}, {info.baud} bps, where the servo of joint "
        f"{other.joint} belongs: it looks already set up as {other.joint}",
        hint=f"connect the servo of joint {target.joint} instead (or skip this joint)")


# -- changing it -----------------------------------------------------------------------------


def _feetech_lock(bus, servo_id: int, locked: bool) -> None:
    # Feetech: EEPROM writes made while Lock = 1 work until the next power-off only.
    if bus.protocol == "feetech" and "Lock" in bus.spec(servo_id):
        bus.write(servo_id, "Lock", 1 if locked else 0)


def follow_differences(bus, servo_id: int, target: JointTarget) -> dict[str, tuple[int, int]]:
    """``{register: (held, wanted)}`` of a second servo's Secondary_ID and Drive_Mode (bit 0
    as the target says, the other bits kept) where they differ; empty for any other servo."""
    if target.follows is None:
        return {}
    held = {name: bus.read(servo_id, name) for name in ("Secondary_ID", "Drive_Mode")}
    mode = held["Drive_Mode"]
    wanted = {"Secondary_ID": target.follows,
              "Drive_Mode": mode | REVERSE_BIT if target.reverse else mode & ~REVERSE_BIT}
    return {name: (held[name], wanted[name]) for name in held if held[name] != wanted[name]}


def follow_settings(bus, servo_id: int, target: JointTarget) -> list[str]:
    """Write what :func:`follow_differences` finds (torque off first: both are EEPROM);
    returns the changes, in words."""
    differences = follow_differences(bus, servo_id, target)
    if differences:
        bus.set_torque([servo_id], False)
    for name, (_, value) in differences.items():
        bus.write(servo_id, name, value)
    return [f"{name} {old} -> {new}" for name, (old, new) in differences.items()]


def write_settings(opener: BusOpener, info: ServoInfo, target: JointTarget) -> list[str]:
    """Torque off, then the id (and a second servo's Secondary_ID and Drive_Mode) and the
    rate; returns the changes made, in words."""
    changes = []
    with opener.open(info.protocol, info.baud, models={info.servo_id: target.spec}) as bus:
        bus.set_torque([info.servo_id], False)
        _feetech_lock(bus, info.servo_id, False)
        servo_id = info.servo_id
        if servo_id != target.servo_id:
            bus.change_id(servo_id, target.servo_id)
            changes.append(f"id {servo_id} -> {target.servo_id}")
            servo_id = target.servo_id
        changes += follow_settings(bus, servo_id, target)
        if info.baud != target.baud:
            try:
                bus.change_baud(servo_id, target.baud)
            except CommunicationError:
                # The servo may switch before its reply is out; the verification decides.
                pass
            changes.append(f"baud {info.baud} -> {target.baud}")
    return changes


def verify(opener: BusOpener, info: ServoInfo, target: JointTarget) -> list[str]:
    """The servo answers at its target, is the same model, and nothing is left where it was;
    returns warnings (hardware errors it reports)."""
    warnings = []
    with opener.open(target.protocol, target.baud,
                     models={target.servo_id: target.spec}) as bus:
        now = bus.ping(target.servo_id)
        if now is None:
            raise SetupFailed(
                f"the servo does not answer at {target.where} after the change",
                hint=f"check its power and cable, then run {SET_UP.words} again: it finds "
                     "the servo wherever it is and finishes the job", remedies=(SET_UP,))
        if now.model_number != info.model_number:
            raise SetupFailed(
                f"after the change a different servo answers at {target.where} "
                f"({now.model or now.model_number}): more than one servo is connected",
                hint=f"connect only the servo of joint {target.joint} and run setup again")
        _feetech_lock(bus, target.servo_id, True)
        if follow_differences(bus, target.servo_id, target):
            raise SetupFailed(
                f"the servo at {target.where} does not hold the Secondary_ID and Drive_Mode "
                "just written", hint=f"check its power and cable, then run {SET_UP.words} "
                "again", remedies=(SET_UP,))
        try:
            bits = bus.hardware_error(target.servo_id)
        except CommunicationError:
            bits = 0
        if bits:
            words = ", ".join(target.spec.fault_words(bits))
            warnings.append(f"it reports: {words} (run {CHECK_ARM.words} once the arm is "
                            "assembled)")
    if (info.servo_id, info.baud) != (target.servo_id, target.baud):
        with opener.open(info.protocol, info.baud) as bus:
            left = bus.ping(info.servo_id, retries=0)
        if left is not None:
            raise SetupFailed(
                f"another servo still answers at id {info.servo_id}, {info.baud} bps: two "
                f"servos were connected, and one of them is now at {target.where}",
                hint=f"connect only the servo of joint {target.joint} and run setup again")
    return warnings


def setup_joint(opener: BusOpener, target: JointTarget, calibration: Calibration,
                all_targets: Sequence[JointTarget], ui: SetupUI, *,
                full_scan: bool = True,
                placed: Mapping[tuple[int, int], str] | None = None) -> JointOutcome:
    """Find, check, change and verify the servo of one joint (see the module docstring;
    ``placed`` as for :func:`check_servo`)."""
    result = locate(opener, target, calibration, ui, full_scan=full_scan)
    info = single(target, result, full_scan=full_scan)
    ui.note(f"found {describe(info)}")
    check_servo(info, target, all_targets, ui, placed)
    with opener.open(info.protocol, info.baud, models={info.servo_id: target.spec}) as bus:
        doubt = second_servo(bus, info.servo_id)
    if doubt is not None:
        raise SetupProblem(
            "collision", f"more than one servo seems to answer at id {info.servo_id}, "
                         f"{info.baud} bps: {doubt}",
            hint=f"connect only the servo of joint {target.joint}, unplug the others")
    outcome = JointOutcome(target.joint, target.servo_id, target.baud, "already set up",
                           found=info)
    if (info.servo_id, info.baud) == (target.servo_id, target.baud):
        with deferred_interrupt(), opener.open(info.protocol, info.baud,
                                               models={info.servo_id: target.spec}) as bus:
            outcome.changes = follow_settings(bus, info.servo_id, target)
        outcome.warnings = verify(opener, info, target)
        outcome.verified = True
        if outcome.changes:
            outcome.result = "set up"
            outcome.message = (f"at {target.where}; {', '.join(outcome.changes)}, verified")
        else:
            outcome.message = f"already at {target.where}: left as it is"
        return outcome
    ui.note(f"writing {target.where} (torque off first; Ctrl-C waits until the servo is "
            "verified)")
    with deferred_interrupt():
        try:
            outcome.changes = write_settings(opener, info, target)
            outcome.warnings = verify(opener, info, target)
        except SetupFailed:
            raise
        except ServokinError as error:
            raise SetupFailed(
                f"setting up the servo of joint {target.joint} failed: {error.message}",
                hint=f"check its power and cable, then run {SET_UP.words} again: it finds the "
                     "servo wherever it is and finishes the job", remedies=(SET_UP,)) from error
    ui.note(f"verified: it answers at {target.where}, and nothing is left at id "
            f"{info.servo_id}, {info.baud} bps")
    outcome.result = "set up"
    outcome.verified = True
    outcome.message = f"now at {target.where} ({', '.join(outcome.changes)}), verified"
    return outcome


def check_port(opener: BusOpener, calibration: Calibration) -> None:
    """Open and close the port once, before the person is asked to connect anything: a port
    that does not open raises :class:`~servokin.errors.PortError` here."""
    opener.open(calibration.protocol, calibration.baud).close()


def run_setup(calibration: Calibration, opener: BusOpener, ui: SetupUI, *,
              joints: Sequence[str] | None = None,
              on_connect: Callable[[JointTarget], None] | None = None,
              full_scan: bool = True) -> SetupReport:
    """Set up the servos of ``joints`` (default: all), one at a time.

    ``on_connect(target)`` runs after the person said the servo is connected (the simulated
    bench plugs its servo in there).
    """
    all_targets = targets(calibration)
    chosen = targets(calibration, joints)
    check_port(opener, calibration)
    outcomes: list[JointOutcome] = []
    # Where this run left a set-up servo that is still connected: nobody is asked to swap
    # servos (a non-interactive run) and no simulated bench unplugs it (on_connect).
    placed: dict[tuple[int, int], str] = {}
    for number, target in enumerate(chosen, 1):
        problem: SetupProblem | None = None
        while True:
            if problem is not None and not ui.interactive:
                outcomes.append(JointOutcome(target.joint, target.servo_id, target.baud,
                                             "failed", message=str(problem)))
                return SetupReport(outcomes, error=problem)
            choice = ui.connect(target, number, len(chosen), problem)
            if choice == "skip":
                outcomes.append(JointOutcome(target.joint, target.servo_id, target.baud,
                                             "skipped", message="skipped"))
                break
            if choice == "quit":
                return SetupReport(outcomes, quit=True)
            if on_connect is not None:
                on_connect(target)
            try:
                outcome = setup_joint(opener, target, calibration, all_targets, ui,
                                      full_scan=full_scan, placed=placed)
                outcomes.append(outcome)
                if not ui.interactive and on_connect is None:
                    placed[(target.servo_id, target.baud)] = target.joint
            except SetupProblem as error:
                problem = error
                continue
            except ServokinError as error:
                outcomes.append(JointOutcome(target.joint, target.servo_id, target.baud,
                                             "failed", message=str(error)))
                return SetupReport(outcomes, error=error)
            break
    return SetupReport(outcomes)
