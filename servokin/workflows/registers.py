"""One servo's control table by name: read an item, write one, read them all, reboot, reset.

What Dynamixel Wizard and the vendors' tools do, over servokin's buses, with the rules that
keep the arm safe:

* Items are named as in the control tables of :mod:`servokin.servos` (``Return_Delay_Time``,
  ``Max_Position_Limit``, ...; case does not matter). Values are the item's own integer, as
  the servo stores it; every reading also gives it in the item's unit (``raw * scale``: a
  Return_Delay_Time of 250 is 500 µs on X series).
* A read-only item is never written; a value the item does not accept (its range, its
  choices) is refused before anything is sent.
* EEPROM items (address below the model's EEPROM size) are written only with the torque off,
  as the servos themselves demand (ROBOTIS e-Manual, X series, Control Table: "EEPROM ...
  can be modified only when Torque Enable is 0"); on Feetech servos the EEPROM is unlocked
  (Lock = 0) for the write and locked again, so the value survives a power cycle.
* What moves the arm or changes how the servo is reached is not written here: goals go through
  the calibration (``servokin joints``), an ID or baud rate through the verified change of
  ``servokin setup``. Each is refused naming why.
* What changes what a tick means or how the servo answers (:data:`PROTECTED`: Homing_Offset,
  Drive_Mode, Operating_Mode, the position limits, Protocol_Type, a Torque_Enable other than
  0 or 1, a Status_Return_Level below what servokin needs) would make every calibration of
  the arm wrong, or the servo look broken, without a word: :class:`ProtectedRegister` says
  the consequence, and the write goes ahead only when forced (``force=True``) or, for the
  items whose effect is a shift of every position (Homing_Offset; Feetech Torque_Enable
  128, which re-zeroes the servo), together with a calibration shifted to match
  (:func:`shifted_calibration`).
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import NamedTuple

from ..buses.interface import Bus
from ..calibration import Calibration, JointCalibration
from ..errors import ConfigError, SafetyError, UsageError
from ..servos import ModelSpec, Register

#: Items that command motion: written only through the calibration, which keeps every goal
#: inside the calibrated range.
MOTION_ITEMS = frozenset({"Goal_Position", "Goal_Velocity", "Goal_Current", "Goal_PWM",
                          "Goal_Speed", "Goal_Time", "Moving_Speed", "Goal_Acceleration"})
#: Items that change where the servo answers: changed only by a verified setup.
ADDRESS_ITEMS = frozenset({"ID", "Baud_Rate"})
#: Items that change what a tick means, or whether and how the servo answers, with what a
#: write does to the arm (the words of :class:`ProtectedRegister`).
PROTECTED = {
    "Homing_Offset": "every position of the servo reads shifted by the change: the "
                     "calibration's ticks then mean other angles, and its range lets the "
                     "shaft go past the joint's limits",
    "Drive_Mode": "the servo may turn the other way for the same ticks (reverse mode) or "
                  "change how it times a move: the calibration's directions no longer fit",
    "Operating_Mode": "outside a position mode a goal position no longer moves the servo "
                      "(moves seem to hang), and a mode change resets its profile and gains",
    "Min_Position_Limit": "the servo's own limits are the calibrated range (servokin writes "
                          "them when the torque goes on): other limits refuse goals the "
                          "calibration allows, or no longer back its clamp",
    "Max_Position_Limit": "the servo's own limits are the calibrated range (servokin writes "
                          "them when the torque goes on): other limits refuse goals the "
                          "calibration allows, or no longer back its clamp",
    "Protocol_Type": "the servo answers another protocol: the calibration's bus no longer "
                     "reaches it",
}
#: Items whose only effect is to shift every present position (measured when written):
#: a calibration shifted by as much keeps every angle where it was.
SHIFTING = frozenset({"Homing_Offset"})


class UnknownRegister(UsageError):
    """A register name the servo's model does not have."""


class ProtectedRegister(UsageError):
    """A write that would change what the servo's ticks mean or how it answers;
    ``consequence`` says what it would do, ``shifts`` whether a calibration shifted by the
    change keeps the angles (:func:`shifted_calibration`). Nothing was sent."""

    def __init__(self, message: str, *, consequence: str, shifts: bool) -> None:
        super().__init__(message)
        self.consequence = consequence
        self.shifts = shifts


@dataclass(frozen=True)
class Reading:
    """One item of one servo: its value as stored, and in its unit."""

    servo_id: int
    register: Register
    value: int
    eeprom: bool

    @property
    def physical(self) -> float:
        return self.register.to_physical(self.value)

    @property
    def words(self) -> str:
        """``"250 (500 us)"``, or ``"1"`` for an item without a unit."""
        reg = self.register
        if not reg.unit:
            return str(self.value)
        if reg.scale == 1:
            return f"{self.value} {reg.unit}"
        return f"{self.value} ({self.physical:g} {reg.unit})"

    def to_json(self) -> dict:
        reg = self.register
        return {"id": self.servo_id, "register": reg.name, "value": self.value,
                "physical": self.physical, "unit": reg.unit or None, "address": reg.address,
                "size": reg.size, "access": reg.access, "eeprom": self.eeprom}


def find_register(spec: ModelSpec, name: str) -> Register:
    """The item called ``name`` (case and ``-``/``_`` insensitive); UsageError naming the
    closest names otherwise."""
    wanted = str(name).strip().lower().replace("-", "_")
    for reg in spec.table:
        if reg.name.lower() == wanted:
            return reg
    close = difflib.get_close_matches(wanted, [r.name.lower() for r in spec.table], n=3)
    names = [r.name for r in spec.table if r.name.lower() in close]
    raise UnknownRegister(f"a {spec.name} has no register {name!r}"
                          + (f"; did you mean {', '.join(names)}?" if names else
                             f" (it has {len(spec.table)}, from {spec.table[0].name} to "
                             f"{spec.table[-1].name})"))


def read(bus: Bus, servo_id: int, name: str) -> Reading:
    spec = bus.spec(servo_id)
    reg = find_register(spec, name)
    return Reading(servo_id, reg, bus.read(servo_id, reg.name), spec.is_eeprom(reg))


def table(bus: Bus, servo_id: int) -> list[Reading]:
    """Every item of the servo's control table, in address order."""
    spec = bus.spec(servo_id)
    return [Reading(servo_id, reg, bus.read(servo_id, reg.name), spec.is_eeprom(reg))
            for reg in spec.registers.values()]


def accepted(reg: Register) -> str:
    """What the item accepts, in words ("0..254", "one of 0, 1, 3, 4, 16")."""
    if reg.choices is not None:
        return "one of " + ", ".join(str(c) for c in reg.choices)
    low, high = reg.value_range
    low = low if reg.minimum is None else max(low, reg.minimum)
    high = high if reg.maximum is None else min(high, reg.maximum)
    return f"{low}..{high}"


def check_write(spec: ModelSpec, reg: Register, value: int) -> None:
    """Refuse, before anything is sent, what may not be written (see the module docstring)."""
    if not reg.writable:
        raise UsageError(f"{reg.name} is read-only on a {spec.name}")
    if reg.name in MOTION_ITEMS:
        raise UsageError(f"{reg.name} moves the servo: it is written only through the "
                         "calibration, which keeps it inside the calibrated range")
    if reg.name in ADDRESS_ITEMS:
        raise UsageError(f"{reg.name} changes where the servo answers: it is changed only by "
                         "the verified setup")
    low, high = reg.value_range
    if not (reg.accepts(value) and low <= value <= high):
        raise UsageError(f"{value} is not a value {reg.name} accepts on a {spec.name}: "
                         f"{accepted(reg)}" + (f" (in units of {reg.scale:g} {reg.unit})"
                                               if reg.unit else ""))


def protection(spec: ModelSpec, reg: Register, value: int) -> ProtectedRegister | None:
    """The refusal a write of ``value`` to ``reg`` meets unless forced (see
    :data:`PROTECTED`), or None for a write that leaves the calibration fitting."""
    consequence = PROTECTED.get(reg.name)
    shifts = reg.name in SHIFTING
    if reg.name == "Torque_Enable" and value not in (0, 1):
        shifts = spec.family == "sts" and value == 128
        consequence = ("the servo re-zeroes itself (its Homing_Offset is set so that where "
                       "it is reads the middle tick): every position then reads shifted"
                       if shifts else
                       f"{value} is not on or off: the servo neither holds nor is limp the "
                       "way servokin believes")
    if reg.name == "Status_Return_Level":
        from ..controller.settings import needed_status_return_level

        needed = needed_status_return_level(spec)
        if value < needed:
            consequence = (f"below {needed} the servo no longer confirms writes: every "
                           "command then looks lost (a bad cable, it would seem) and moves "
                           "cannot be confirmed")
    if consequence is None:
        return None
    return ProtectedRegister(
        f"{reg.name} = {value} is not written: {consequence}", consequence=consequence,
        shifts=shifts)


class Written(NamedTuple):
    """What :func:`write` did: the readings before and after (read back from the servo),
    and how far its present position moved with the write (ticks; 0 for most items)."""

    before: Reading
    after: Reading
    shift_ticks: int


def write(bus: Bus, servo_id: int, name: str, value: int, *,
          force: bool = False) -> Written:
    """Write ``value`` to the item ``name``; returns the readings before and after (read
    back from the servo, so "after" is what it holds, not what was sent) and the shift of
    its present position. A write that :func:`protection` refuses raises
    :class:`ProtectedRegister` unless ``force``."""
    spec = bus.spec(servo_id)
    reg = find_register(spec, name)
    check_write(spec, reg, value)
    refusal = protection(spec, reg, value)
    if refusal is not None and not force:
        raise refusal
    eeprom = spec.is_eeprom(reg)
    if eeprom and bus.read(servo_id, "Torque_Enable"):
        raise SafetyError(f"{reg.name} of servo {servo_id} is in EEPROM, which the servo lets "
                          "change only with its torque off, and its torque is on")
    before = Reading(servo_id, reg, bus.read(servo_id, reg.name), eeprom)
    position = bus.read(servo_id, "Present_Position") if refusal is not None else None
    unlock = (eeprom or refusal is not None and refusal.shifts) and "Lock" in spec \
        and spec.register("Lock").writable
    if unlock:
        bus.write(servo_id, "Lock", 0)     # Feetech: otherwise lost at the next power-off
    try:
        bus.write(servo_id, reg.name, value)
    finally:
        if unlock:
            bus.write(servo_id, "Lock", 1)
    after = Reading(servo_id, reg, bus.read(servo_id, reg.name), eeprom)
    shift = 0 if position is None else bus.read(servo_id, "Present_Position") - position
    return Written(before, after, shift)


def shifted_calibration(calibration: Calibration, servo_id: int, shift_ticks: int,
                        homing_offset: int | None) -> Calibration:
    """``calibration`` with the joint of ``servo_id`` shifted by ``shift_ticks`` (what its
    present position moved when a :data:`SHIFTING` item was written), so that every tick
    still means the angle it meant, and the servo's new ``homing_offset`` recorded.
    ConfigError when the shifted range leaves the servo's ticks."""
    from dataclasses import replace

    joints = []
    for joint in calibration.joints:
        if joint.servo_id == servo_id:
            try:
                joint = JointCalibration(
                    joint=joint.joint, servo_id=joint.servo_id, model=joint.model,
                    zero_tick=joint.zero_tick + shift_ticks, direction=joint.direction,
                    min_tick=joint.min_tick + shift_ticks, max_tick=joint.max_tick + shift_ticks,
                    lower_deg=joint.lower_deg, upper_deg=joint.upper_deg, unit=joint.unit,
                    scale_ticks=joint.scale_ticks, homing_offset=homing_offset,
                    drive_mode=joint.drive_mode)
            except ValueError as error:
                raise ConfigError(f"shifted by {shift_ticks} ticks: {error}",
                                  path=calibration.path, field=f"joints.{joint.joint}") from None
        joints.append(joint)
    return replace(calibration, joints=tuple(joints))
