"""A joint's second servo: two DYNAMIXEL servos on one shaft, the second following the first
through its Secondary ID (the dual-servo shoulder and elbow of Interbotix arms).

What the servos do (ROBOTIS e-Manual, X series control table, "Secondary(Shadow) ID" (12)):
a servo whose Secondary_ID holds N (0..252; 253..255 turn the function off) also carries out
the instructions addressed to id N, but sends no status packet for them, and cannot have its
EEPROM area changed through N, only the RAM area. Its own ID comes first: an instruction to
its own id is answered as always. So goals, torque and profiles written to the joint's servo
reach the second servo too, while pings, reads and EEPROM writes reach it only at its own id.
A second servo mounted mirrored turns the other way round for the same goal: bit 0 of its
Drive_Mode (Normal/Reverse) is set, as Interbotix's motor configurations do
(interbotix_xsarm_control/config/wx250s.yaml: shoulder_shadow, Drive_Mode 1, Secondary_ID 2).

This module is the calibration's description of such a servo (the file's
``secondary = { id = 3, model = "XM430-W350", reverse = true }``); what servokin checks on the
bus is in :mod:`servokin.controller.secondaries`, what the simulator does in
:mod:`servokin.sim.bus`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from . import servos
from .errors import ConfigError

#: Secondary_ID values 253..255 turn the function off (255 is the factory value)
SECONDARY_ID_OFF = 253
#: Drive_Mode bit 0: Normal (0) / Reverse (1) mode
REVERSE_BIT = 0x01

_KEYS = {"id": int, "model": str, "reverse": bool}


def spec_of(model: str) -> servos.ModelSpec:
    """The spec of the servo model named ``model``; ValueError naming the known ones."""
    try:
        return servos.model(model)
    except KeyError as error:
        raise ValueError(str(error).strip('"')) from None


def check_servo_id(spec: servos.ModelSpec, servo_id: int, what: str = "servo id") -> None:
    """ValueError unless ``servo_id`` is an id a ``spec`` servo can have (254 is the broadcast
    id, and an id past a byte cannot be sent at all)."""
    id_register = spec.register("ID")
    if isinstance(servo_id, bool) or not id_register.accepts(servo_id):
        raise ValueError(f"{what} {servo_id} is not an id a {spec.name} can have: use "
                         f"{id_register.minimum}..{id_register.maximum}")


@dataclass(frozen=True)
class SecondaryServo:
    """The second servo of a joint: its own id, its model, and whether bit 0 (Normal/Reverse)
    of its Drive_Mode must be set (``reverse``; a mirrored mount needs it)."""

    servo_id: int
    model: str
    reverse: bool = True
    spec: servos.ModelSpec = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        spec = spec_of(self.model)
        object.__setattr__(self, "spec", spec)
        object.__setattr__(self, "model", spec.name)
        if "Secondary_ID" not in spec:
            raise ValueError(f"a {spec.name} has no Secondary ID register: a joint's second "
                             "servo must be a DYNAMIXEL that has one (X series, MX(2.0))")
        if not isinstance(self.reverse, bool):
            raise ValueError(f"reverse must be true or false, not {self.reverse!r}")
        check_servo_id(spec, self.servo_id, "secondary id")


def parse_secondary(entry: object, model: str, *, path, field: str) -> SecondaryServo:
    """A joint's ``secondary`` table of a calibration file (``model`` defaults to the
    joint's); a :class:`~servokin.errors.ConfigError` names the file and field."""
    if not isinstance(entry, Mapping):
        raise ConfigError("must be a table: secondary = { id = N } (optional: model, reverse)",
                          path=path, field=field)
    unknown = set(entry) - set(_KEYS)
    if unknown:
        raise ConfigError(f"unknown key(s) {', '.join(sorted(unknown))}; expected id "
                          "(optional: model, reverse)", path=path, field=field)
    if "id" not in entry:
        raise ConfigError("missing", path=path, field=f"{field}.id")
    for key, kind in _KEYS.items():
        value = entry.get(key)
        if key in entry and (not isinstance(value, kind)
                             or (kind is int and isinstance(value, bool))):
            words = {int: "an integer", str: "a string", bool: "true or false"}[kind]
            raise ConfigError(f"must be {words}, not {value!r}", path=path,
                              field=f"{field}.{key}")
    try:
        return SecondaryServo(servo_id=entry["id"], model=entry.get("model", model),
                              reverse=entry.get("reverse", True))
    except ValueError as error:
        raise ConfigError(str(error), path=path, field=field) from None
