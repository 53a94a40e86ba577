"""``servokin doctor``: what is wrong between the computer and the arm, in plain words.

The checks, in the order a person would go through them (a later check needs the earlier
ones to pass):

1. ``port``: the port opens (else: which ports exist, permissions, brltty);
2. ``answers``: each servo of the calibration answers at its id and the calibrated rate; when
   not, where it answers instead (another rate, protocol or id: new servos sit at id 1 and a
   factory rate), or that nothing answers anywhere (power, cable);
3. ``model``: the model that answers is the one the calibration names;
4. ``voltage``: the input voltage is within the servo's own limits (Min/Max_Voltage_Limit);
5. ``temperature``: below the servo's Temperature_Limit (a note when within 10 °C of it);
6. ``hardware_error``: the servo's hardware error bits, in words, with what to do; a reboot
   clears them where the protocol has one (Protocol 2.0), with ``fix=True`` or when
   ``confirm`` says yes;
7. the settings every connect checks (:mod:`servokin.controller.settings`):
   ``status_return_level`` (every instruction answered), ``operating_mode`` (a position
   mode), ``drive_mode`` and ``homing_offset`` where the calibration records them (otherwise
   every position reads reversed or shifted and the file's ranges and angles are wrong for
   this arm), ``position_limits`` (the calibrated range: a note where they are wider, which
   the next torque-on mends), ``bus_watchdog`` (expired, or armed by another program: the
   servo refuses goals);
8. ``multi_turn``: said only when a Feetech STS servo has Phase bit 4 set (multi-turn angle
   feedback: positions outside 0..4095);
   ``secondary``: for a joint that two servos turn, its second servo follows the joint's
   (Secondary_ID, Drive_Mode bit 0, both reading the same position; see
   :mod:`servokin.controller.secondaries`). Every other check covers a second servo too, by
   its own id, named "JOINT (secondary)";
9. ``round_trip``: the time a read takes, against what the wire and the servo's return delay
   need at this rate; slow reads point at the adapter's USB latency timer.

Each check gives a :class:`Check` (name, ok, message, hint and the measured values).
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, field
from typing import Callable, ContextManager, Sequence

from . import adapters
from .. import servos
from ..buses.interface import FIND_SERVO, REBOOT, Bus
from ..buses.status import ServoInfo
from ..arguments import shown_value, text
from ..calibration import SECONDARY_SUFFIX, Calibration
from ..controller.secondaries import problems_of
from ..errors import CommunicationError, PortError, Remedy, ServokinError, UsageError
from .setup import SET_UP
from .probe import (FACTORY_ID, BusOpener, Progress, bauds_for, describe, info_json, plan,
                    protocol_order, search, second_servo, total_pings)

#: what a USB adapter adds to a read at best (a USB frame each way, the adapter's own latency
#: at 1 ms): a read slower than wire + return delay + this points at the latency timer
USB_ALLOWANCE_S = 0.003
WARM_MARGIN_C = 10.0
VOLTAGE_MARGIN = 0.05        # within 5 % of a limit: worth a note
REBOOT_SETTLE_S = 0.5        # a rebooted servo needs this long before it answers again
ROUND_TRIP_READS = 10

SLOWER = Remedy("slower", "move slower")
ZERO_RETURN_DELAY = Remedy("write_register", "a write of 0 to each one's Return_Delay_Time",
                           register="Return_Delay_Time", value=0)
#: the remedies a check's hint may name without a joint of its own
GENERAL_REMEDIES = (SET_UP, SLOWER, FIND_SERVO, REBOOT, adapters.LIST_PORTS)

FAULT_HINTS = {
    "overload": "the joint was blocked or carried too much: free it, make sure the arm presses "
                f"against nothing, and {SLOWER.words}",
    "overheating": "let the servo cool down; it works too hard (a heavy load, a stiff joint, "
                   "holding a pose for long)",
    "voltage": "the supply voltage is outside the servo's range: see the voltage check",
    "encoder": "the position sensor reported a fault; if it comes back after a reboot, the "
               "servo needs repair",
    "sensor": "the position sensor reported a fault; if it comes back after a power cycle, the "
              "servo needs repair",
    "shock": "an electrical shock or short: check the supply and the wiring",
    "overcurrent": "the motor drew too much current: a blocked joint or a short",
    "angle": "the last goal was outside the servo's angle limits (it clears with the next "
             "valid command)",
    "range": "the last command was out of range (it clears with the next valid command)",
    "checksum": "an instruction arrived corrupt: a noisy or loose cable",
    "instruction": "the servo did not understand an instruction: another program, or the wrong "
                   "protocol on the bus",
}


@dataclass
class Check:
    """One finding. ``ok`` False means something is wrong; ``hint`` says what to do."""

    name: str
    ok: bool
    message: str
    hint: str | None = None
    servo_id: int | None = None
    joint: str | None = None
    data: dict = field(default_factory=dict)
    remedies: tuple[Remedy, ...] = ()     # what the hint suggests servokin could do

    def to_json(self) -> dict:
        out = {"name": self.name, "ok": self.ok, "message": self.message, "hint": self.hint,
               "id": self.servo_id, "joint": self.joint}
        out.update(self.data)
        return out


def _set_up(joint: str) -> Remedy:
    # a joint's second servo is set up with its joint
    return Remedy("set_up", f"the setup of joint {joint}",
                  joint=joint.removesuffix(SECONDARY_SUFFIX))


def _who(servo_id: int, joint: str) -> str:
    return f"servo {servo_id} ({joint})"


# -- round-trip arithmetic (pure) ---------------------------------------------------------------


def read_bytes_on_wire(protocol: str, size: int) -> int:
    """Bytes of a read of ``size`` data bytes: the instruction plus the status packet."""
    if protocol == "dxl2":
        return 14 + (11 + size)   # header 4, id, length 2, instr, address 2, length 2, crc 2
    return 8 + (6 + size)         # FF FF, id, length, instr, address, length, checksum


def wire_time_s(protocol: str, size: int, baud: int) -> float:
    """Time on the wire at ``baud`` (10 bits per byte: start, 8 data, stop)."""
    return read_bytes_on_wire(protocol, size) * 10.0 / baud


def expected_read_s(protocol: str, size: int, baud: int, return_delay_s: float) -> float:
    return wire_time_s(protocol, size, baud) + return_delay_s


def judge_round_trip(measured_s: float, protocol: str, size: int, baud: int,
                     return_delay_s: float) -> tuple[bool, float, float]:
    """(fast enough, expected time, allowed time) for a read that took ``measured_s``."""
    expected = expected_read_s(protocol, size, baud, return_delay_s)
    allowed = expected + USB_ALLOWANCE_S
    return measured_s <= allowed, expected, allowed


# -- the checks ---------------------------------------------------------------------------------


class Doctor:
    """Runs the checks on one port for one calibration; see the module docstring.

    ``confirm(question)`` asks whether to reboot a servo (None: never ask; ``fix`` reboots
    without asking). ``timer`` times the reads, ``sleep`` waits for a rebooted servo; ``host``
    is how the operating system is asked about ports (:class:`servokin.workflows.adapters.Host`).
    """

    def __init__(self, calibration: Calibration, opener: BusOpener, *,
                 host: adapters.Host | None = None, fix: bool = False,
                 confirm: Callable[[str], bool] | None = None,
                 timer: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], object] = time.sleep,
                 progress: Callable[[str, int], ContextManager[Progress]] | None = None,
                 reads: int = ROUND_TRIP_READS) -> None:
        self.calibration = calibration
        self.opener = opener
        self.host = host
        self.fix = fix
        self.confirm = confirm
        self.timer = timer
        self.sleep = sleep
        self.progress = progress
        self.reads = max(1, int(reads))
        self.checks: list[Check] = []

    def add(self, check: Check) -> Check:
        if check.hint:
            check.remedies += tuple(r for r in GENERAL_REMEDIES
                                    if r.words in check.hint and r not in check.remedies)
        self.checks.append(check)
        return check

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)

    # -- 1. the port ---------------------------------------------------------------------

    def _open_calibrated(self) -> Bus:
        """The bus at the calibration's protocol and rate, with its servos' models."""
        cal = self.calibration
        return self.opener.open(cal.protocol, cal.baud,
                                models=cal.models)

    def check_port(self) -> Bus | None:
        cal = self.calibration
        label = self.opener.label
        try:
            bus = self._open_calibrated()
        except PortError as error:
            device = adapters.local_device(label)
            hint = error.hint
            if device is not None:
                hint = adapters.port_hint(self.host or adapters.Host(), device)
            message = error.message
            if not message.startswith("cannot open"):
                message = f"cannot open {label}: {message}"
            self.add(Check("port", False, message, hint=hint))
            return None
        self.add(Check("port", True, f"{label} opens ({cal.protocol}, {cal.baud} bps)",
                       data={"port": label, "protocol": cal.protocol, "baud": cal.baud}))
        return bus

    # -- 2. who answers -------------------------------------------------------------------

    def check_answers(self, bus: Bus) -> dict[int, ServoInfo]:
        answering: dict[int, ServoInfo] = {}
        missing = []
        first = len(self.checks)
        for joint in self.calibration.per_servo:
            try:
                info = bus.ping(joint.servo_id)
            except CommunicationError as error:
                self.add(Check(
                    "answers", False,
                    f"{_who(joint.servo_id, joint.joint)} answers with garbled replies "
                    f"({error.cause})", servo_id=joint.servo_id, joint=joint.joint,
                    hint="two servos share this id (new servos all ship as id 1): connect "
                         f"them one at a time and run {SET_UP.words}; or a loose or noisy "
                         "cable", data={"shared_id": True}))
                continue
            if info is None:
                missing.append(joint)
                continue
            if info.model_number == joint.spec.model_number:
                bus.set_model(joint.servo_id, joint.spec)
            doubt = second_servo(bus, joint.servo_id)
            if doubt is not None:
                # identical pings come through intact; reads of two positions do not
                self.add(Check(
                    "answers", False,
                    f"more than one servo answers at id {joint.servo_id} ({joint.joint}): "
                    f"{doubt}", servo_id=joint.servo_id, joint=joint.joint,
                    hint="two servos share this id (new servos all ship as id 1): connect "
                         f"them one at a time and run {SET_UP.words}",
                    data={"found": info_json(info), "shared_id": True}))
                continue
            answering[joint.servo_id] = info
            self.add(Check("answers", True,
                           f"{_who(joint.servo_id, joint.joint)} answers at {bus.baud} bps",
                           servo_id=joint.servo_id, joint=joint.joint,
                           data={"found": info_json(info)}))
        if missing:
            bus.close()   # the search re-opens the port at other rates
            self._explain_missing(missing, everyone_missing=not answering and
                                  len(missing) == len(self.calibration.per_servo))
            # in the arm's joint order, as every other check
            order: dict[str | None, int] = {j.joint: i
                                            for i, j in enumerate(self.calibration.per_servo)}
            self.checks[first:] = sorted(self.checks[first:],
                                         key=lambda c: order.get(c.joint, len(order)))
        return answering

    def _explain_missing(self, missing, *, everyone_missing: bool) -> None:
        cal = self.calibration
        ids = [j.servo_id for j in missing] + [FACTORY_ID]
        # every other rate of the calibration's protocol, then every rate of the others
        attempts = plan([cal.protocol], lambda p: ids,
                        lambda p: [b for b in bauds_for(p, [cal.baud]) if b != cal.baud])
        attempts += plan(protocol_order(cal.protocol)[1:], lambda p: ids, lambda p: bauds_for(p))
        if self.progress is not None:
            with self.progress("looking for the missing servos", total_pings(attempts)) as up:
                result = search(self.opener, attempts, progress=up)
        else:
            result = search(self.opener, attempts)
        explained: set[tuple[str, int, int]] = set()
        shared = sorted({c.servo_id for c in self.checks if c.servo_id is not None
                         and c.name == "answers" and c.data.get("shared_id")})
        for joint in missing:
            who = _who(joint.servo_id, joint.joint)
            expected = f"id {joint.servo_id}, {cal.baud} bps ({cal.protocol})"
            same_id = [i for i in result.found if i.servo_id == joint.servo_id]
            new = [i for i in result.found if i.servo_id == FACTORY_ID
                   and (i.protocol, i.baud, i.servo_id) not in explained]
            data = {"expected": {"id": joint.servo_id, "baud": cal.baud,
                                 "protocol": cal.protocol}}
            if same_id:
                info = same_id[0]
                explained.add((info.protocol, info.baud, info.servo_id))
                what = (f"at {info.baud} bps" if info.protocol == cal.protocol
                        else f"in {info.protocol} at {info.baud} bps")
                self.add(Check(
                    "answers", False,
                    f"{who} does not answer at {expected}; it answers {what}: "
                    f"{describe(info)}", servo_id=joint.servo_id, joint=joint.joint,
                    hint=(f"run {_set_up(joint.joint).words} to give it the "
                          f"calibrated rate, or set baud = {info.baud} in the calibration"
                          if info.protocol == cal.protocol else
                          "this servo speaks another protocol than the calibration says: "
                          "fix `protocol` in the calibration, or switch the servo's protocol "
                          "with its vendor's tool"),
                    data={**data, "found": info_json(info)},
                    remedies=(_set_up(joint.joint),)))
            elif new:
                info = new[0]
                explained.add((info.protocol, info.baud, info.servo_id))
                self.add(Check(
                    "answers", False,
                    f"{who} does not answer at {expected}; a servo answers at id "
                    f"{FACTORY_ID}, {info.baud} bps ({describe(info)}), where new servos sit: "
                    "probably this one, not set up yet", servo_id=joint.servo_id,
                    joint=joint.joint,
                    hint=f"connect only that servo and run {_set_up(joint.joint).words}",
                    data={**data, "found": info_json(info)},
                    remedies=(_set_up(joint.joint),)))
            elif shared:
                # new servos all ship at one id: the missing ones are most likely the others
                # answering there together, not unpowered
                hint = (f"several servos answer together at id {', '.join(map(str, shared))}: "
                        "this one is probably among them; connect them one at a time and run "
                        f"{_set_up(joint.joint).words}")
                self.add(Check("answers", False, f"{who} does not answer at {expected}, nor "
                                                 "at its id at any other rate or protocol",
                               servo_id=joint.servo_id, joint=joint.joint, hint=hint,
                               data=data, remedies=(_set_up(joint.joint),)))
            else:
                hint = ("nothing answers at any rate: is the servo supply switched on and "
                        "connected (an LED blinks on each servo at power-on)? is the adapter "
                        "connected to the servo bus, and the right kind (TTL for XL/AX/STS)?"
                        if everyone_missing else
                        "check its cable (each servo passes the bus on to the next: a loose "
                        "plug cuts off every servo behind it) and its power; a servo at an "
                        f"unusual id is found with {FIND_SERVO.words}")
                self.add(Check("answers", False, f"{who} does not answer at {expected}, nor "
                                                 "at its id at any other rate or protocol",
                               servo_id=joint.servo_id, joint=joint.joint, hint=hint,
                               data=data))

    # -- 3. model -------------------------------------------------------------------------

    def check_models(self, bus: Bus, answering: dict[int, ServoInfo]) -> list:
        usable = []
        for joint in self.calibration.per_servo:
            info = answering.get(joint.servo_id)
            if info is None:
                continue
            who = _who(joint.servo_id, joint.joint)
            if info.model_number == joint.spec.model_number:
                bus.set_model(joint.servo_id, joint.spec)
                usable.append((joint, joint.spec))
                firmware = "" if info.firmware is None else f", firmware {info.firmware}"
                self.add(Check("model", True, f"{who} is a {joint.spec.name}{firmware}",
                               servo_id=joint.servo_id, joint=joint.joint,
                               data={"model": joint.spec.name, "firmware": info.firmware}))
                continue
            found = info.model or f"an unknown model (number {info.model_number})"
            self.add(Check("model", False,
                           f"{who} is {found}, but the calibration says {joint.spec.name}",
                           servo_id=joint.servo_id, joint=joint.joint,
                           hint="fix `model` of this joint in the calibration file, or "
                                "connect the servo it names",
                           data={"model": info.model, "expected": joint.spec.name}))
            if info.model is not None:
                spec = servos.model(info.model)
                bus.set_model(joint.servo_id, spec)
                usable.append((joint, spec))   # its own limits still tell its health
        return usable

    # -- 4. voltage -----------------------------------------------------------------------

    def check_voltage(self, bus: Bus, usable) -> None:
        for joint, spec in usable:
            who = _who(joint.servo_id, joint.joint)
            volts = spec.register("Present_Voltage").to_physical(
                bus.read(joint.servo_id, "Present_Voltage"))
            low = spec.register("Min_Voltage_Limit").to_physical(
                bus.read(joint.servo_id, "Min_Voltage_Limit"))
            high = spec.register("Max_Voltage_Limit").to_physical(
                bus.read(joint.servo_id, "Max_Voltage_Limit"))
            data = {"voltage_v": round(volts, 2), "min_v": round(low, 2),
                    "max_v": round(high, 2), "nominal_v": spec.nominal_voltage}
            supply = (f"a {spec.name} is made for about {spec.nominal_voltage:g} V: check the "
                      "supply's voltage, that it can give enough current, and the cable")
            if volts < low:
                self.add(Check("voltage", False, f"{who}: {volts:.1f} V, below its minimum "
                                                 f"{low:.1f} V", servo_id=joint.servo_id,
                               joint=joint.joint, hint=supply, data=data))
            elif volts > high:
                self.add(Check("voltage", False, f"{who}: {volts:.1f} V, above its maximum "
                                                 f"{high:.1f} V", servo_id=joint.servo_id,
                               joint=joint.joint,
                               hint=f"too high a supply damages the servo: {supply}", data=data))
            else:
                near = ""
                if volts < low * (1 + VOLTAGE_MARGIN):
                    near = " (close to its minimum: the supply may sag under load)"
                elif volts > high * (1 - VOLTAGE_MARGIN):
                    near = " (close to its maximum)"
                self.add(Check("voltage", True,
                               f"{who}: {volts:.1f} V, within {low:.1f}..{high:.1f} V{near}",
                               servo_id=joint.servo_id, joint=joint.joint, data=data))

    # -- 5. temperature -------------------------------------------------------------------

    def check_temperature(self, bus: Bus, usable) -> None:
        for joint, spec in usable:
            who = _who(joint.servo_id, joint.joint)
            celsius = spec.register("Present_Temperature").to_physical(
                bus.read(joint.servo_id, "Present_Temperature"))
            limit = spec.register("Temperature_Limit").to_physical(
                bus.read(joint.servo_id, "Temperature_Limit"))
            data = {"temperature_c": celsius, "limit_c": limit}
            if celsius >= limit:
                self.add(Check("temperature", False, f"{who}: {celsius:.0f} °C, at or above its "
                                                     f"limit {limit:.0f} °C",
                               servo_id=joint.servo_id, joint=joint.joint,
                               hint=FAULT_HINTS["overheating"], data=data))
            else:
                warm = (" (warm: close to its limit)" if celsius >= limit - WARM_MARGIN_C
                        else "")
                self.add(Check("temperature", True,
                               f"{who}: {celsius:.0f} °C, limit {limit:.0f} °C{warm}",
                               servo_id=joint.servo_id, joint=joint.joint, data=data))

    # -- 7. the settings the calibration stands on -------------------------------------------

    def check_settings(self, bus: Bus, usable) -> None:
        """The checks every connect makes (:mod:`servokin.controller.settings`): status
        return level, operating mode, drive mode and homing offset where the calibration
        records them, position limits, the bus watchdog; for servos of the calibration's
        model only."""
        from ..controller import settings

        mine = [joint for joint, spec in usable if spec is joint.spec]
        for check in settings.CONNECT_CHECKS:       # each check across the servos, in order
            for joint in mine:
                finding = check(bus, joint)
                if finding is not None:
                    self.add(Check(finding.check, finding.ok, finding.message,
                                   hint=finding.hint, servo_id=finding.servo_id,
                                   joint=finding.joint, data=dict(finding.data)))

    def check_multi_turn(self, bus: Bus, usable) -> None:
        """An STS servo with Phase bit 4 set reads multi-turn positions (outside 0..4095)."""
        for joint, spec in usable:
            if spec.family != "sts" or not bus.read(joint.servo_id, "Phase") & 0x10:
                continue
            self.add(Check(
                "multi_turn", False, f"{_who(joint.servo_id, joint.joint)}: in multi-turn mode "
                "(Phase bit 4 set): its positions can read outside 0..4095",
                servo_id=joint.servo_id, joint=joint.joint, data={"phase": 0x10},
                hint="clear bit 4 of its Phase register (18), keeping the other bits, as "
                     "LeRobot does when it configures the servo"))

    def check_secondaries(self, bus: Bus, usable) -> None:
        """Each joint's second servo follows the joint's servo (both of them usable)."""
        ids = {joint.servo_id for joint, _ in usable}
        for joint, second in self.calibration.secondaries:
            if not {joint.servo_id, second.servo_id} <= ids:
                continue
            who = _who(second.servo_id, joint.joint + SECONDARY_SUFFIX)
            found = problems_of(bus, joint, second)
            for problem in found:
                self.add(Check("secondary", False, problem.message, hint=problem.hint,
                               servo_id=second.servo_id, joint=joint.joint,
                               remedies=(problem.remedy,) if problem.remedy else ()))
            if not found:
                mode = "Reverse" if second.reverse else "Normal"
                self.add(Check("secondary", True, f"{who} follows servo {joint.servo_id} "
                                                  f"(Secondary ID) in {mode} mode, as "
                                                  "calibrated, and reads where it reads",
                               servo_id=second.servo_id, joint=joint.joint,
                               data={"follows": joint.servo_id, "reverse": second.reverse}))

    # -- 6. hardware errors ----------------------------------------------------------------

    def check_errors(self, bus: Bus, usable) -> None:
        for joint, spec in usable:
            who = _who(joint.servo_id, joint.joint)
            bits = bus.hardware_error(joint.servo_id)
            if not bits:
                self.add(Check("hardware_error", True, f"{who}: no hardware error",
                               servo_id=joint.servo_id, joint=joint.joint,
                               data={"faults": []}))
                continue
            names = spec.fault_names(bits)
            words = ", ".join(spec.fault_words(bits))
            data = {"faults": list(spec.fault_words(bits)), "error_bits": bits}
            advice = "; ".join(FAULT_HINTS.get(n, n) for n in names)
            if not bus.can_reboot:
                self.add(Check("hardware_error", False, f"{who} reports: {words}",
                               servo_id=joint.servo_id, joint=joint.joint, data=data,
                               hint=f"{advice}; then power-cycle the servo (switch its supply "
                                    f"off and on): {bus.protocol} servos cannot be rebooted "
                                    "over the bus"))
                continue
            question = (f"{who} reports: {words}. Reboot it now to clear the error? Its "
                        "torque goes off: support the arm first.")
            wanted = self.fix or (self.confirm is not None and self.confirm(question))
            if not wanted:
                self.add(Check("hardware_error", False, f"{who} reports: {words}",
                               servo_id=joint.servo_id, joint=joint.joint, data=data,
                               hint=f"{advice}; then reboot it: {REBOOT.words} "
                                    "(its torque goes off)"))
                continue
            bus.reboot(joint.servo_id)
            self.sleep(REBOOT_SETTLE_S)
            after = bus.hardware_error(joint.servo_id)
            data["rebooted"] = True
            if after:
                still = ", ".join(spec.fault_words(after))
                self.add(Check("hardware_error", False,
                               f"{who} reported: {words}; rebooted, but it still reports: "
                               f"{still}: the cause is still there", servo_id=joint.servo_id,
                               joint=joint.joint, data={**data, "faults_after": list(
                                   spec.fault_words(after))},
                               hint="; ".join(FAULT_HINTS.get(n, n)
                                              for n in spec.fault_names(after))))
            else:
                self.add(Check("hardware_error", True,
                               f"{who} reported: {words}; rebooted: cleared (torque is off "
                               "now)", servo_id=joint.servo_id, joint=joint.joint,
                               hint=advice, data={**data, "faults_after": []}))

    # -- 7. round trip -----------------------------------------------------------------------

    def check_round_trip(self, bus: Bus, usable) -> None:
        if not usable:
            return
        joint, spec = usable[0]
        reg = spec.register("Present_Position")
        bus.read(joint.servo_id, "Present_Position")     # warm up (first-use costs)
        times = []
        for _ in range(self.reads):
            start = self.timer()
            bus.read(joint.servo_id, "Present_Position")
            times.append(self.timer() - start)
        measured = statistics.median(times)
        # Judged by the fastest read: an adapter whose latency timer holds every reply shows in
        # every read, the fastest included, while the computer's own scheduling (a busy machine)
        # only ever adds time, so the median alone would blame the adapter for the computer.
        fastest = min(times)
        delay_s = 0.0
        if "Return_Delay_Time" in spec:
            delay_s = spec.register("Return_Delay_Time").to_physical(
                bus.read(joint.servo_id, "Return_Delay_Time")) / 1e6
        fast, expected, allowed = judge_round_trip(fastest, bus.protocol, reg.size, bus.baud,
                                                   delay_s)
        wire = wire_time_s(bus.protocol, reg.size, bus.baud)
        data = {"read_ms": round(measured * 1e3, 3), "fastest_ms": round(fastest * 1e3, 3),
                "wire_ms": round(wire * 1e3, 3),
                "return_delay_ms": round(delay_s * 1e3, 3),
                "allowed_ms": round(allowed * 1e3, 3), "reads": self.reads}
        parts = [f"the wire needs {wire * 1e3:.2f} ms at {bus.baud} bps"]
        if delay_s:
            parts.append(f"the servo waits {delay_s * 1e3:.2f} ms before replying "
                         "(Return_Delay_Time)")
        message = (f"a read takes {measured * 1e3:.2f} ms (median of {self.reads}, fastest "
                   f"{fastest * 1e3:.2f} ms); "
                   + ", ".join(parts))
        label = self.opener.label
        if measured < wire and ("://" in label):
            message += " (a simulated bus: no wire)"
        hint = None
        if delay_s > 0.0001:
            hint = ("set Return_Delay_Time to 0 on every servo to save "
                    f"{delay_s * 1e3:.1f} ms per read (with the torque off: "
                    f"{ZERO_RETURN_DELAY.words})")
        if fast:
            self.add(Check("round_trip", True, message, servo_id=joint.servo_id,
                           joint=joint.joint, hint=hint, data=data,
                           remedies=(ZERO_RETURN_DELAY,) if hint else ()))
            return
        self.add(Check("round_trip", False, message + f": slow (more than {allowed * 1e3:.1f} "
                                                      "ms)", servo_id=joint.servo_id,
                       joint=joint.joint, hint=self._latency_hint(measured), data=data))

    def _latency_hint(self, measured_s: float) -> str:
        device = adapters.local_device(self.opener.label)
        if device is not None and self.host is not None:
            latency = adapters.read_latency_timer(self.host, device)
            if latency is not None and latency > adapters.GOOD_LATENCY_MS:
                advice = adapters.latency_advice(self.host, device, latency)
                return advice.message + " " + "; ".join(advice.commands)
        guess = " (16 ms is the usual default)" if measured_s > 0.008 else ""
        return ("the USB adapter holds each reply back: its latency timer is most likely "
                f"high{guess}. On an FTDI adapter (U2D2) on Linux: `echo 1 | sudo tee "
                f"/sys/bus/usb-serial/devices/ttyUSB0/latency_timer` ({adapters.LIST_PORTS.words} "
                "shows the value and a udev rule that keeps it); on Windows: Device Manager, the "
                "port, Port Settings, Advanced, Latency Timer = 1")

    # -- all of it ---------------------------------------------------------------------------

    def run(self) -> list[Check]:
        bus = self.check_port()
        if bus is None:
            return self.checks
        try:
            answering = self.check_answers(bus)
            if not answering:
                return self.checks
            if not bus.is_open:
                bus = self._open_calibrated()
            usable = self.check_models(bus, answering)
            self.check_voltage(bus, usable)
            self.check_temperature(bus, usable)
            self.check_errors(bus, usable)
            self.check_settings(bus, usable)
            self.check_multi_turn(bus, usable)
            self.check_secondaries(bus, usable)
            self.check_round_trip(bus, usable)
        except ServokinError as error:
            # a check that cannot finish (the adapter unplugged half-way) is itself a finding
            self.add(Check("bus", False, f"the checks stopped: {error.message}",
                           hint=error.hint, remedies=error.remedies))
        finally:
            bus.close()
        return self.checks


def diagnose(port: str, calibration: Calibration, *, opener: BusOpener | None = None,
             fix: bool = False, confirm: Callable[[str], bool] | None = None,
             reads: int = ROUND_TRIP_READS, host: adapters.Host | None = None,
             timer: Callable[[], float] = time.perf_counter,
             sleep: Callable[[float], object] = time.sleep,
             progress: Callable[[str, int], ContextManager[Progress]] | None = None
             ) -> list[Check]:
    """What is wrong between the computer and the arm on ``port``: every check of the module
    docstring, in order, until one that the later ones need fails.

    Parameters
    ----------
    port : str
        A device (``/dev/ttyUSB0``) or a URL (``sim://?...``; ``mock://`` holds no servos
        here unless ``opener`` gives them).
    calibration : Calibration
        The servos that should answer: ids, models, protocol and baud rate.
    opener : BusOpener, optional
        How buses are opened on the port (default :func:`~servokin.workflows.probe.opener_for`
        of ``port``, closed at the end; one given is the caller's to close).
    fix : bool
        Reboot servos that report a hardware error, without asking.
    confirm : callable, optional
        ``confirm(question)`` asks whether to reboot a servo; None: never ask.
    reads : int
        How many reads the round-trip check times.
    host : Host, optional
        How the operating system is asked about ports (default: this machine).
    timer, sleep : callable
        The clock that times the reads, and the wait for a rebooted servo.
    progress : callable, optional
        ``progress(description, total)``: a context manager whose value is called as the
        search for missing servos goes on.

    Returns
    -------
    list of Check
        The findings; all ``ok`` when nothing is wrong.
    """
    from .probe import opener_for

    port = text(port, "port")
    if not isinstance(calibration, Calibration):
        raise UsageError(f"calibration must be a Calibration (load_calibration reads one), not "
                         f"{shown_value(calibration)}")
    own = opener is None
    used = opener_for(port, purpose="doctor") if opener is None else opener
    doctor = Doctor(calibration, used, host=host if host is not None else adapters.Host(),
                    fix=fix, confirm=confirm, timer=timer, sleep=sleep, progress=progress,
                    reads=reads)
    try:
        return doctor.run()
    finally:
        if own:
            used.close()


def summary(checks: Sequence[Check]) -> str:
    bad = [c for c in checks if not c.ok]
    if not bad:
        return f"all {len(checks)} checks passed"
    return f"{len(bad)} of {len(checks)} checks found a problem"
