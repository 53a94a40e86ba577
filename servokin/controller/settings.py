"""The servo settings a calibration stands on: what a tick means and how a servo answers.

A calibration maps ticks to angles for servos set up in one way. These settings change that
way, so they are read at every connect (``status`` too) and by ``doctor``, with the same
checks, and a servo found otherwise is named before anything moves:

* ``homing_offset``: Homing_Offset, where the calibration records the one it was made with
  (a servo re-zeroed since, by ``write`` or another tool, reads every position shifted);
* ``drive_mode``: the reverse bit of Drive_Mode (DYNAMIXEL X, ROBOTIS e-Manual, Drive Mode
  (10), bit 0), where the calibration records it: it turns the direction of every tick;
* ``operating_mode``: a position mode (X series 3, 4 or 5; XL-320 joint mode 2; Feetech STS
  mode 0; AX and SCS not both angle limits 0): in any other mode a goal position does nothing;
* ``status_return_level``: at least what servokin needs (every instruction answered: 2 on
  DYNAMIXEL, 1 on Feetech), else writes are never confirmed and look like a bad cable;
* ``position_limits``: Min/Max_Position_Limit hold the calibrated range, so that the servo
  itself refuses (X series) or clamps (Feetech) a goal outside it: it backs the software
  clamp. Not a fault: :func:`write_position_limits` puts them there while the EEPROM can be
  written (torque off), which the controller does each time it turns the torque on;
* ``bus_watchdog``: Bus_Watchdog (DYNAMIXEL X) is 0; -1 means it expired (a process that
  drove the servo stopped talking to it: killed, frozen) and the servo refuses goals until
  it is written 0; another value was armed by another program. The controller clears it at
  connect (:meth:`~servokin.controller.link.Link.check_servos`) and holds the arm there.

Each check gives a :class:`Finding`; ``blocking`` ones mean that no goal may be sent through
this calibration.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

from ..buses.interface import Bus
from ..calibration import JointCalibration
from ..errors import RefusedError, ServoSettingsError

if TYPE_CHECKING:
    from .link import Link

#: Operating_Mode values in which Goal_Position positions the shaft, by servo family
#: (ROBOTIS e-Manual, X series Operating Mode (11): 3 position, 4 extended position, 5
#: current-based position; XL-320 Control Mode (11): 2 joint; Feetech SMS/STS memory table,
#: operating mode (33): 0 position).
POSITION_MODES: dict[str, tuple[int, ...]] = {"x": (3, 4, 5), "xl320": (2,), "sts": (0,)}
#: Operating_Mode values in which the position limits apply (X series: position mode only)
LIMITED_MODES: dict[str, tuple[int, ...]] = {"x": (3,), "xl320": (2,), "sts": (0,)}
WATCHDOG_EXPIRED = -1


class Finding(NamedTuple):
    """One setting of one servo, checked against its calibration.

    ``check`` names it (see the module docstring); ``ok`` False is a problem, ``blocking``
    one that forbids moving through this calibration; ``message`` and ``hint`` say it in
    words; ``data`` holds the values read."""

    check: str
    joint: str
    servo_id: int
    ok: bool
    message: str
    hint: str | None = None
    blocking: bool = False
    data: dict[str, Any] = {}


def needed_status_return_level(spec) -> int:
    """The Status_Return_Level at which a servo answers every instruction (the register's
    highest value: 2 on DYNAMIXEL, 1 on Feetech)."""
    reg = spec.register("Status_Return_Level")
    return int(reg.maximum if reg.maximum is not None else reg.value_range[1])


def calibrated_limits(joint: JointCalibration, bus: Bus) -> tuple[int, int] | None:
    """What Min/Max_Position_Limit of the joint's servo should hold (the calibrated range),
    or None where they do not apply: no such registers, a mode without limits (X series
    extended position), or a range the registers cannot hold."""
    spec = bus.spec(joint.servo_id)
    if "Min_Position_Limit" not in spec or "Max_Position_Limit" not in spec:
        return None
    modes = LIMITED_MODES.get(spec.family)
    if modes is not None and bus.read(joint.servo_id, "Operating_Mode") not in modes:
        return None
    low, high = spec.register("Min_Position_Limit"), spec.register("Max_Position_Limit")
    if not (low.accepts(joint.min_tick) and high.accepts(joint.max_tick)):
        return None
    return joint.min_tick, joint.max_tick


def position_limits(bus: Bus, servo_id: int) -> tuple[int, int]:
    """(Min_Position_Limit, Max_Position_Limit) as the servo holds them."""
    return (bus.read(servo_id, "Min_Position_Limit"), bus.read(servo_id, "Max_Position_Limit"))


def write_position_limits(bus: Bus, joint: JointCalibration,
                          found: tuple[int, int] | None = None) -> bool:
    """Write the calibrated range into the servo's Min/Max_Position_Limit where they differ
    and apply (EEPROM: the torque must be off on DYNAMIXEL; on Feetech the EEPROM is unlocked
    for the write and locked again, so that it survives a power cycle). ``found``: the
    limits the servo holds, when a check read them already. True when something was
    written."""
    wanted = calibrated_limits(joint, bus)
    if found is None and wanted is not None:
        found = position_limits(bus, joint.servo_id)
    if wanted is None or found == wanted:
        return False
    spec = bus.spec(joint.servo_id)
    unlock = "Lock" in spec and spec.register("Lock").writable
    if unlock:
        bus.write(joint.servo_id, "Lock", 0)
    try:
        # the order keeps min below max at every step
        first = ("Max_Position_Limit" if found is not None and wanted[0] > found[1]
                 else "Min_Position_Limit")
        for name in (first, ({"Min_Position_Limit", "Max_Position_Limit"} - {first}).pop()):
            bus.write(joint.servo_id, name, wanted[0] if name.startswith("Min") else wanted[1])
    finally:
        if unlock:
            bus.write(joint.servo_id, "Lock", 1)
    return True


def _who(joint: JointCalibration) -> str:
    return f"servo {joint.servo_id} ({joint.joint})"


def check_homing_offset(bus: Bus, joint: JointCalibration) -> Finding | None:
    if joint.homing_offset is None or "Homing_Offset" not in bus.spec(joint.servo_id):
        return None
    found = bus.read(joint.servo_id, "Homing_Offset")
    data = {"homing_offset": found, "expected": joint.homing_offset}
    if found == joint.homing_offset:
        return Finding("homing_offset", joint.joint, joint.servo_id, True,
                       f"{_who(joint)}: Homing_Offset {found}, as the calibration says",
                       data=data)
    shift = found - joint.homing_offset
    return Finding(
        "homing_offset", joint.joint, joint.servo_id, False,
        f"{_who(joint)}: Homing_Offset {found}, but the calibration says "
        f"{joint.homing_offset}: its positions read {abs(shift)} ticks "
        f"({abs(shift) / joint.spec.ticks_per_rev * 360:.1f}°) away from what the file means",
        hint="the servo was calibrated again since this file was written (LeRobot writes the "
             "offset when it calibrates), or the file is another arm's: use the file of the "
             "last calibration, or calibrate again", blocking=True, data=data)


def check_drive_mode(bus: Bus, joint: JointCalibration) -> Finding | None:
    spec = bus.spec(joint.servo_id)
    if joint.drive_mode is None or "Drive_Mode" not in spec or spec.family != "x":
        return None
    value = bus.read(joint.servo_id, "Drive_Mode")
    reverse = value & 0x01
    data = {"drive_mode": value, "expected_reverse_bit": joint.drive_mode}
    if reverse == joint.drive_mode:
        return Finding("drive_mode", joint.joint, joint.servo_id, True,
                       f"{_who(joint)}: Drive_Mode {value}, as the calibration says", data=data)
    return Finding(
        "drive_mode", joint.joint, joint.servo_id, False,
        f"{_who(joint)}: Drive_Mode {value} turns the direction "
        f"{'round' if reverse else 'back'} (reverse bit {reverse}), but the calibration was "
        f"made with reverse bit {joint.drive_mode}: every tick would move the joint the "
        "other way", hint="write the calibration's Drive_Mode back, or calibrate again",
        blocking=True, data=data)


def check_operating_mode(bus: Bus, joint: JointCalibration) -> Finding | None:
    spec = bus.spec(joint.servo_id)
    modes = POSITION_MODES.get(spec.family)
    value: object
    if modes is not None and "Operating_Mode" in spec:
        value = bus.read(joint.servo_id, "Operating_Mode")
        ok = value in modes
        what = f"Operating_Mode {value}"
    elif "Min_Position_Limit" in spec and "Max_Position_Limit" in spec and modes is None:
        limits = position_limits(bus, joint.servo_id)
        ok = limits != (0, 0)          # both angle limits 0: wheel mode (AX, SCS)
        what = f"angle limits {limits[0]}..{limits[1]}"
        value = limits
    else:
        return None
    data = {"operating_mode": value}
    if ok:
        return Finding("operating_mode", joint.joint, joint.servo_id, True,
                       f"{_who(joint)}: {what}, a position mode", data=data)
    return Finding(
        "operating_mode", joint.joint, joint.servo_id, False,
        f"{_who(joint)}: {what} is not a position mode: a goal position does not move it",
        hint="write its Operating_Mode back to position mode (with the torque off)",
        blocking=True, data=data)


def check_status_return_level(bus: Bus, joint: JointCalibration) -> Finding:
    spec = bus.spec(joint.servo_id)
    needed = needed_status_return_level(spec)
    value = bus.read(joint.servo_id, "Status_Return_Level")
    data = {"status_return_level": value, "needed": needed}
    if value >= needed:
        return Finding("status_return_level", joint.joint, joint.servo_id, True,
                       f"{_who(joint)}: Status_Return_Level {value}", data=data)
    return Finding(
        "status_return_level", joint.joint, joint.servo_id, False,
        f"{_who(joint)}: Status_Return_Level {value}: it does not confirm writes, so every "
        "write looks lost (a bad cable, it would seem) and a goal's arrival cannot be trusted",
        hint=f"write {needed} to its Status_Return_Level", blocking=True, data=data)


def check_position_limits(bus: Bus, joint: JointCalibration) -> Finding | None:
    wanted = calibrated_limits(joint, bus)
    if wanted is None:
        return None
    found = position_limits(bus, joint.servo_id)
    data = {"position_limits": list(found), "calibrated": list(wanted)}
    if found == wanted:
        return Finding("position_limits", joint.joint, joint.servo_id, True,
                       f"{_who(joint)}: position limits {found[0]}..{found[1]}, the "
                       "calibrated range", data=data)
    # wider limits are no fault (the software clamp still holds, and the next torque-on
    # writes the calibrated range); narrower ones refuse goals the calibration allows
    inside = found[0] <= wanted[0] and wanted[1] <= found[1]
    return Finding(
        "position_limits", joint.joint, joint.servo_id, inside,
        f"{_who(joint)}: position limits {found[0]}..{found[1]}, not the calibrated range "
        f"{wanted[0]}..{wanted[1]}: "
        + ("the servo does not back the software clamp" if inside else
           "it refuses goals the calibration allows"),
        hint="servokin writes the calibrated range there the next time it turns the torque "
             "on (the limits are EEPROM: torque off first)", data=data)


def check_bus_watchdog(bus: Bus, joint: JointCalibration) -> Finding | None:
    if not bus.has_watchdog(joint.servo_id):
        return None
    value = bus.read(joint.servo_id, "Bus_Watchdog")
    data = {"bus_watchdog": value}
    if value == 0:
        return Finding("bus_watchdog", joint.joint, joint.servo_id, True,
                       f"{_who(joint)}: Bus_Watchdog off", data=data)
    if value == WATCHDOG_EXPIRED:
        message = (f"{_who(joint)}: its Bus_Watchdog expired (a program that drove it stopped "
                   "talking to it: killed or frozen): it refuses goals until it is cleared")
    else:
        message = (f"{_who(joint)}: its Bus_Watchdog is armed ({value * 20} ms) by another "
                   "program: it stops and refuses goals whenever the bus is quiet that long")
    return Finding("bus_watchdog", joint.joint, joint.servo_id, False, message,
                   hint="servokin clears it when it connects (a move, torque on or off)",
                   data=data)


#: the checks of a connect, in order
CONNECT_CHECKS = (check_status_return_level, check_operating_mode, check_drive_mode,
                  check_homing_offset, check_position_limits, check_bus_watchdog)


class ReadOnce:
    """A bus whose register reads of one round of checks are made once each (the checks
    share Operating_Mode and the limits); everything else is the bus's own."""

    def __init__(self, bus: Bus) -> None:
        self._bus = bus
        self._read: dict[tuple[int, str], int] = {}

    def read(self, servo_id: int, name: str) -> int:
        key = (servo_id, name)
        if key not in self._read:
            self._read[key] = self._bus.read(servo_id, name)
        return self._read[key]

    def __getattr__(self, name: str) -> Any:
        return getattr(self._bus, name)


def findings(bus: Bus, joint: JointCalibration,
             checks: tuple = CONNECT_CHECKS) -> list[Finding]:
    """Every check of ``checks`` (default :data:`CONNECT_CHECKS`) for the servo of ``joint``
    (its model confirmed), in order; each register is read once."""
    once: Any = ReadOnce(bus)
    found = []
    for check in checks:
        result = check(once, joint)
        if result is not None:
            found.append(result)
    return found


def why_goal_not_held(bus: Bus, joint: JointCalibration, goal_ticks: int) -> str | None:
    """Why the servo of ``joint`` does not hold the goal ``goal_ticks`` sent to it, as far as
    it tells (its watchdog expired, its torque is off, a hardware fault, not in a position
    mode, the goal outside its own position limits); None when it tells nothing (the goal
    packets were lost on the way)."""
    servo_id, spec = joint.servo_id, bus.spec(joint.servo_id)
    if bus.has_watchdog(servo_id) and bus.read(servo_id, "Bus_Watchdog") == WATCHDOG_EXPIRED:
        return ("its Bus_Watchdog expired (the bus was quiet too long), so it refuses goals "
                "until the watchdog is cleared")
    errors = bus.hardware_error(servo_id)
    if errors:
        return f"it reports {', '.join(spec.fault_words(errors))}"
    if bus.read(servo_id, "Torque_Enable") != 1:
        return "its torque is off"
    mode = check_operating_mode(bus, joint)
    if mode is not None and not mode.ok:
        return mode.message.split(": ", 1)[1]
    if "Min_Position_Limit" in spec and "Max_Position_Limit" in spec:
        low, high = position_limits(bus, servo_id)
        if (low, high) != (0, 0) and not low <= goal_ticks <= high:
            return (f"the goal {goal_ticks} is outside its own position limits {low}..{high}, "
                    "so it refuses or clamps it")
    return None


def survey(bus: Bus, calibration) -> dict[int, list[Finding]]:
    """What a connect would find wrong with each servo of ``calibration``, without changing
    anything (for a read-only look such as ``status``): a model other than the
    calibration's, then the problems of :data:`CONNECT_CHECKS`. Servos that do not answer
    are left out (whoever reads them next says so).

    Returns
    -------
    dict of int to list of Finding
        The problems (``ok`` False) by servo id; only servos with some.
    """
    from ..errors import CommunicationError

    found: dict[int, list[Finding]] = {}
    for joint in calibration.joints:
        try:
            info = bus.ping(joint.servo_id)
            if info is None:
                continue
            if info.model_number != joint.spec.model_number:
                what = info.model or f"an unknown model (number {info.model_number})"
                found[joint.servo_id] = [Finding(
                    "model", joint.joint, joint.servo_id, False,
                    f"{_who(joint)} is {what}, but the calibration says {joint.model}: its "
                    "registers are elsewhere, and what it reads means nothing here",
                    hint="fix the model in the calibration file, or connect the right servo",
                    blocking=True, data={"model": info.model, "expected": joint.model})]
                continue
            bus.set_model(joint.servo_id, joint.spec)
            problems = [f for f in findings(bus, joint) if not f.ok]
        except CommunicationError:
            continue
        if problems:
            found[joint.servo_id] = problems
    return found


def describe(problems: list[Finding]) -> str:
    """Problems in one line."""
    return "; ".join(f.message for f in problems)


# -- what a link does with them --------------------------------------------------------

def check_link_settings(link: "Link") -> None:
    """:meth:`Link.check_servos`' settings checks: blocking findings other than the offset
    raise :class:`ServoSettingsError`; position limits that are not the calibrated range
    are a notice (they are written when the torque goes on)."""
    blocking: dict[str, str] = {}
    link.limits_to_write = {}
    checks = tuple(c for c in CONNECT_CHECKS
                   if c is not check_bus_watchdog)     # cleared already
    for joint in link.calibration.joints:
        found = link.patiently("read the servo's settings",
                               lambda: findings(link.bus, joint, checks))
        for finding in found:
            if finding.check == "position_limits" and \
                    finding.data["position_limits"] != finding.data["calibrated"]:
                link.limits_to_write[joint.servo_id] = tuple(finding.data["position_limits"])
            if finding.ok:
                continue
            if finding.check == "homing_offset":
                continue        # HomingOffsetMismatchError below, naming every joint
            if finding.blocking:
                blocking.setdefault(joint.joint, finding.message)
            else:
                link.notices.append(finding.message)
                if finding.hint:
                    link.notices[-1] += f" ({finding.hint})"
    if blocking:
        raise ServoSettingsError(
            f"the settings of {len(blocking)} servo(s) on {link.bus.port} do not fit the "
            f"calibration: {'; '.join(blocking.values())}; nothing was moved",
            problems=blocking,
            hint="put the setting back (with the torque off), or "
                 "calibrate again with the servos as they are now")


def clear_foreign_watchdogs(link: "Link") -> tuple[int, ...]:
    """Clear every Bus_Watchdog of the arm's servos that is not 0: expired (a process
    that drove them was killed or froze, and they refuse goals until it is cleared) or
    armed by another program (they would stop whenever the bus is quiet that long).
    Returns the ids cleared; :attr:`Link.notices` says what was found."""
    expired: list[int] = []
    armed: list[int] = []
    for servo_id in link.calibration.ids:
        if not link.bus.has_watchdog(servo_id):
            continue
        value = link.patiently("read Bus_Watchdog",
                               lambda: link.bus.read(servo_id, "Bus_Watchdog"))
        if value == 0:
            continue
        link.patiently("write Bus_Watchdog", lambda: link.bus.set_watchdog(servo_id, None))
        (expired if value < 0 else armed).append(servo_id)
    if expired:
        link.watchdog_expiries += 1
        link.notices.append(
            f"the Bus_Watchdog of servo(s) {', '.join(map(str, expired))} had expired (a "
            "program that drove them stopped talking to them: killed or frozen), so they "
            "refused every goal: cleared; they hold where they stopped")
    if armed:
        link.notices.append(
            f"servo(s) {', '.join(map(str, armed))} had a Bus_Watchdog armed by another "
            "program: cleared (servokin arms its own while it streams)")
    return tuple(expired + armed)


def write_link_limits(link: "Link") -> tuple[int, ...]:
    """Write the calibrated range into Min/Max_Position_Limit of every servo whose
    limits are otherwise and whose EEPROM can be written now (torque off; Feetech at any
    time), so that the servo itself refuses or clamps a goal outside it
    (:func:`write_position_limits`). A servo that refuses (its torque is on)
    is left as it is until the next time. Returns the ids written."""
    written = []
    for joint in link.calibration.joints:
        if joint.servo_id not in link.limits_to_write:
            continue                  # the connect found them right
        try:
            found = link.limits_to_write[joint.servo_id]
            if link.patiently("write the position limits",
                              lambda: write_position_limits(
                                  link.bus, joint, (found[0], found[1]))):
                written.append(joint.servo_id)
            del link.limits_to_write[joint.servo_id]
        except RefusedError:
            # its torque is on (DYNAMIXEL locks the EEPROM then): the next torque-on
            # tries again; the software clamp holds meanwhile
            continue
    return tuple(written)
