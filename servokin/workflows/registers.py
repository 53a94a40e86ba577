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
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

from ..buses.interface import Bus
from ..errors import SafetyError, UsageError
from ..servos import ModelSpec, Register

#: Items that command motion: written only through the calibration, which keeps every goal
#: inside the calibrated range.
MOTION_ITEMS = frozenset({"Goal_Position", "Goal_Velocity", "Goal_Current", "Goal_PWM",
                          "Goal_Speed", "Goal_Time", "Moving_Speed", "Goal_Acceleration"})
#: Items that change where the servo answers: changed only by a verified setup.
ADDRESS_ITEMS = frozenset({"ID", "Baud_Rate"})


class UnknownRegister(UsageError):
    """A register name the servo's model does not have."""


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


def write(bus: Bus, servo_id: int, name: str, value: int) -> tuple[Reading, Reading]:
    """Write ``value`` to the item ``name``; returns the readings before and after (read
    back from the servo, so "after" is what it holds, not what was sent)."""
    spec = bus.spec(servo_id)
    reg = find_register(spec, name)
    check_write(spec, reg, value)
    eeprom = spec.is_eeprom(reg)
    if eeprom and bus.read(servo_id, "Torque_Enable"):
        raise SafetyError(f"{reg.name} of servo {servo_id} is in EEPROM, which the servo lets "
                          "change only with its torque off, and its torque is on")
    before = Reading(servo_id, reg, bus.read(servo_id, reg.name), eeprom)
    unlock = eeprom and "Lock" in spec and spec.register("Lock").writable
    if unlock:
        bus.write(servo_id, "Lock", 0)     # Feetech: otherwise lost at the next power-off
    try:
        bus.write(servo_id, reg.name, value)
    finally:
        if unlock:
            bus.write(servo_id, "Lock", 1)
    after = Reading(servo_id, reg, bus.read(servo_id, reg.name), eeprom)
    return before, after
