"""Whether each joint's second servo is set up to follow its joint's servo, on the bus.

A joint that two servos turn (see :mod:`servokin.secondary`) is safe to drive only when the
second servo follows the first: its Secondary_ID holds the joint's id (else goals and torque
written to the joint reach only one of them), bit 0 of its Drive_Mode is what the
calibration says (else it turns against the other for the same goal), and it reads where the
joint's servo reads (else, both holding one goal, each pulls the shaft towards its own
idea of it, and they fight at stall torque). Interbotix's driver aligns the last at every
start by writing the second servo's Homing_Offset (interbotix_xs_driver,
``init_operating_modes``); servokin only checks it and says which write aligns it.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..calibration import Calibration, JointCalibration
from ..errors import Remedy, SafetyError
from ..secondary import REVERSE_BIT, SECONDARY_ID_OFF, SecondaryServo

#: how far apart (ticks) the two servos of a joint may read: about 1.8 degrees, a little
#: backlash and horn play; more and they fight each other holding one goal
AGREEMENT_TICKS = 20
#: the Homing_Offset a servo honours in position mode (ROBOTIS e-Manual, Homing Offset (20))
POSITION_MODE_OFFSET = 1024


@dataclass(frozen=True)
class SecondaryProblem:
    """What is wrong with one joint's second servo: the fact (``message``), what to do
    (``hint``, naming the write that mends it) and that write (``remedy``)."""

    joint: str
    servo_id: int
    message: str
    hint: str
    remedy: Remedy | None = None


def _mend(servo_id: int, register: str, value: int) -> tuple[str, Remedy]:
    words = f"a write of {value} to its {register}"
    return (f"with the torque off, {words}",
            Remedy("write_register", words, servo_id=servo_id, register=register, value=value))


def problems_of(bus, joint: JointCalibration, second: SecondaryServo, *,
                positions: bool = True) -> list[SecondaryProblem]:
    """The problems of ``joint``'s second servo (both must answer). ``positions``: also
    compare where the two read, once the second servo is found set up."""
    sid = second.servo_id
    who = f"servo {sid}, the second servo of {joint.joint},"
    found: list[SecondaryProblem] = []
    follows = bus.read(sid, "Secondary_ID")
    if follows != joint.servo_id:
        now = "off" if follows >= SECONDARY_ID_OFF else f"following id {follows}"
        hint, remedy = _mend(sid, "Secondary_ID", joint.servo_id)
        found.append(SecondaryProblem(
            joint.joint, sid, f"{who} does not follow servo {joint.servo_id}: its Secondary_ID "
            f"is {follows} ({now}), so goals and torque would reach only one of the two",
            hint, remedy))
    mode = bus.read(sid, "Drive_Mode")
    if bool(mode & REVERSE_BIT) != second.reverse:
        hint, remedy = _mend(sid, "Drive_Mode", mode ^ REVERSE_BIT)
        found.append(SecondaryProblem(
            joint.joint, sid, f"{who} is in {'Reverse' if mode & REVERSE_BIT else 'Normal'} "
            f"mode (Drive_Mode {mode}) where the calibration says "
            f"{'Reverse' if second.reverse else 'Normal'}: it would turn against servo "
            f"{joint.servo_id}", hint, remedy))
    if positions and not found:
        own = bus.read(joint.servo_id, "Present_Position")
        other = bus.read(sid, "Present_Position")
        if abs(own - other) > AGREEMENT_TICKS:
            offset = bus.read(sid, "Homing_Offset") + own - other
            message = (f"{who} reads {other} where servo {joint.servo_id} reads {own} "
                       f"({abs(own - other)} ticks apart, at most {AGREEMENT_TICKS} allowed): "
                       "holding one goal they would fight each other")
            if abs(offset) <= POSITION_MODE_OFFSET:
                hint, remedy = _mend(sid, "Homing_Offset", offset)
                found.append(SecondaryProblem(joint.joint, sid, message,
                                              hint + " makes it read as servo "
                                              f"{joint.servo_id} does", remedy))
            else:
                found.append(SecondaryProblem(
                    joint.joint, sid, message, "its horn sits more than a quarter turn away "
                    f"from servo {joint.servo_id}'s: mount it again, aligned"))
    return found


def secondary_problems(bus, calibration: Calibration, *,
                       positions: bool = True) -> list[SecondaryProblem]:
    """The problems of every joint's second servo on ``bus`` (the servos must answer)."""
    found: list[SecondaryProblem] = []
    for joint, second in calibration.secondaries:
        found += problems_of(bus, joint, second, positions=positions)
    return found


def refuse_unless_followed(bus, calibration: Calibration) -> None:
    """SafetyError, naming the first problem and every mending write, unless each joint's
    second servo follows its joint's servo (see :func:`secondary_problems`)."""
    found = secondary_problems(bus, calibration)
    if not found:
        return
    first = found[0]
    more = f" (and {len(found) - 1} more problem(s) of second servos)" if len(found) > 1 else ""
    raise SafetyError(f"{first.message} on {bus.port}{more}; nothing was moved",
                      hint=first.hint,
                      remedies=tuple(p.remedy for p in found if p.remedy is not None))
