"""What each servo family's firmware does with the same control-table image: one class per
family, chosen from the model spec (``spec.family``), so :class:`~servokin.sim.servo.SimServo`
holds the image, the clock and the motion, and asks its rules at each decision.

The decisions, in the order a write meets them:

* :meth:`FamilyRules.check_eeprom_write`: may the EEPROM be written now (X series: not while
  the torque is on; AX: not once Lock is set; Feetech: always)?
* :meth:`FamilyRules.decode_write`: the value the written bytes mean (Feetech firmware
  ignores bits above an item's sign bit).
* :meth:`FamilyRules.check_value`: refuse (an error code) or clamp (Feetech) a value outside
  the item's range, a goal outside the position limits.
* :meth:`FamilyRules.on_write`: the register-write hook, called for each item just before it
  is stored, with the servo in its state before the write: side effects of an item (an X-series
  mode change resets the profile) and the value actually stored (Feetech Torque_Enable 128).
  A family that does more on some register (a watchdog, a homing-offset rule) overrides it and
  calls ``super().on_write``.
* :meth:`FamilyRules.after_write`: once a whole write is stored (time-based profiles).

And when the servo moves or is read:

* :meth:`FamilyRules.operating_mode`: ``"position"``, ``"extended"`` (multi-turn goals),
  ``"velocity"`` (wheel) or ``"hold"`` (modes not simulated: current, step).
* :meth:`FamilyRules.direction` and :meth:`FamilyRules.position_offset`: the position-offset
  hook, ``present = direction * actual + offset`` in ticks (X series: + Homing_Offset, and
  Drive Mode's reverse bit mirrors the shaft; Feetech STS: - Homing_Offset).
* :meth:`FamilyRules.motion`: speed cap, acceleration and wheel velocity from the image.
* :meth:`FamilyRules.present_position`: what Present_Position reads for a position (what the
  sensor can report: Feetech STS single-turn 0..4095 unless its Phase asks for multi-turn
  readings; 10-bit potentiometers 0..1023 whatever turn the shaft is in).
* :meth:`FamilyRules.torque_on_by_goal`: a goal write turns the torque on (X series Drive
  Mode bit 3).

* :meth:`FamilyRules.indirect_map`: Indirect Data address -> the address it stands for.
* :meth:`FamilyRules.eeprom_persists`: whether EEPROM writes survive a power cycle.

At torque-on the servo drives to the goal the image holds, which may be stale (the shaft was
moved by hand since it was written): :attr:`FamilyRules.stale_goal_at_torque_on` says, per
family, what is known of the hardware; every family simulated here jumps.

The rules see the servo through :class:`ServoState`, the few things of a
:class:`~servokin.sim.servo.SimServo` they read and set, so this module stands below the
servo and never imports it.
"""

from __future__ import annotations

import math
from typing import Mapping, NamedTuple, Protocol

from ..servos import ModelSpec, Register
from ..servos.actuator import Loop, position_loop
from .motion import Drive

__all__ = ["REFUSALS", "RULES", "AxRules", "FamilyRules", "Protection", "Refused", "ScsRules",
           "ServoState", "StsRules", "XSeriesRules", "Xl320Rules", "rules_for"]


class Refused(Exception):
    """The servo refuses an instruction; ``reason`` is one of :data:`REFUSALS`.

    Internal to the simulator and the mock bus (they turn it into a protocol error or a
    servokin error); it never reaches a user as such.
    """

    def __init__(self, reason: str, detail: str = "") -> None:
        assert reason in REFUSALS, reason
        super().__init__(f"{reason}: {detail}" if detail else reason)
        self.reason = reason
        self.detail = detail


# Reasons a write or read is refused; the engines turn them into their protocol's error codes.
REFUSALS = ("access", "length", "range", "limit", "angle", "locked")

#: the goal items of the X series (a write of one is a goal update)
GOAL_ITEMS = frozenset({"Goal_PWM", "Goal_Current", "Goal_Velocity", "Goal_Position"})


class Protection(NamedTuple):
    """A family's overload and over-current protections, from the servo's registers: the
    output (a duty, 0..1) above which the overload timer runs, for how long (s) before it
    trips, the duty the firmware then still allows (None: the fault is latched and the
    Shutdown rule cuts the torque), and the current (A) and time of the over-current
    protection (None: the family has none). ``enabled`` is whether the Shutdown (unload
    condition) item names the overload at all."""

    overload_duty: float
    overload_s: float
    hold_duty: float | None
    overcurrent_a: float | None
    overcurrent_s: float
    enabled: bool


class ServoState(Protocol):
    """What the rules read and set of a simulated servo."""

    spec: ModelSpec
    memory: bytearray
    timed_speed: float | None

    @property
    def mode(self) -> str: ...

    @property
    def position_limits(self) -> tuple[int, int]: ...

    @property
    def torque_register(self) -> int: ...

    @property
    def torque(self) -> bool: ...

    @property
    def shut_down(self) -> bool: ...

    @property
    def actual(self) -> float: ...

    def image_value(self, name: str) -> int: ...

    def store(self, name: str, value: int) -> None: ...

    def stop(self) -> None: ...

    def fold_into_turn(self) -> None: ...

    def shaft_ticks_for(self, present: float) -> float: ...


class FamilyRules:
    """The rules every family shares; a family overrides where its firmware differs."""

    family = ""
    #: the refusal of a goal outside the position limits (None: clamped into them)
    limit_refusal: str | None = "limit"
    #: refuse a value outside an item's range (False: clamp it, as Feetech firmware does)
    refuses_range = True
    #: what is known of the family's hardware when the torque goes on with a goal written
    #: before the shaft was moved by hand: the simulated servo drives to that goal (a jump)
    stale_goal_at_torque_on = "not documented; simulated as a jump to the stored goal"

    def __init__(self, spec: ModelSpec) -> None:
        self.spec = spec

    # -- what a write meets ------------------------------------------------------------------

    def check_eeprom_write(self, servo: ServoState, reg: Register) -> None:
        """Raise :class:`Refused` when the EEPROM item ``reg`` may not be written now."""

    def decode_write(self, servo: ServoState, reg: Register, data: bytes) -> int:
        return reg.decode(data, servo.spec.byteorder)

    def check_value(self, servo: ServoState, reg: Register, value: int) -> int:
        """The value to store for ``value`` written to ``reg``; raises :class:`Refused`."""
        if reg.name == "Goal_Position" and servo.mode == "position":
            low, high = servo.position_limits
            if not low <= value <= high:
                if self.limit_refusal is not None:
                    raise Refused(self.limit_refusal, f"goal {value} outside {low}..{high}")
                value = max(low, min(high, value))
        if reg.accepts(value):
            return value
        if self.refuses_range:
            raise Refused("range", f"{reg.name} = {value}")
        if reg.choices is not None:
            return servo.image_value(reg.name)          # an unknown choice: ignored
        low = reg.minimum if reg.minimum is not None else value
        high = reg.maximum if reg.maximum is not None else value
        return max(low, min(high, value))

    def on_write(self, servo: ServoState, reg: Register, value: int) -> int:
        """The register-write hook: side effects of storing ``value`` in ``reg``, and the
        value actually stored."""
        if reg.name == "Torque_Enable":
            if value == 1 and servo.shut_down:
                return 0                                 # forced off until a reboot
            if value == 1 and not servo.torque:
                # the servo drives to Goal_Position as it stands (a jump if the arm was moved)
                servo.stop()
        return value

    def after_write(self, servo: ServoState, names: frozenset[str] | set[str]) -> None:
        """Called once the items ``names`` of one write are stored."""

    def eeprom_persists(self, servo: ServoState) -> bool:
        return True

    def torque_on_by_goal(self, servo: ServoState) -> bool:
        """Whether a goal write turns the torque on now."""
        return False

    # -- what motion and reads ask ---------------------------------------------------------

    def operating_mode(self, servo: ServoState) -> str:
        return "position"

    def direction(self, servo: ServoState) -> int:
        """+1, or -1 where the present position counts the shaft's turn the other way."""
        return 1

    def position_offset(self, servo: ServoState) -> float:
        """``present = direction * actual + offset``, in ticks."""
        return 0.0

    def present_position(self, servo: ServoState, present: float) -> float:
        """What Present_Position reads when the shaft stands at ``present`` (unwrapped)."""
        return present

    def motion(self, servo: ServoState) -> Drive:
        raise NotImplementedError

    def indirect_map(self, servo: ServoState) -> Mapping[int, int]:
        return {}

    def calibrate_position(self, servo: ServoState, target: int) -> bool:
        """Set the offset so that the present position reads ``target``; False where the
        family has no such instruction."""
        return False

    # -- the firmware's position loop and protections (the physical motion asks) ----------

    def position_loop(self, servo: ServoState) -> Loop:
        """The position loop as the gain registers set it
        (:func:`servokin.servos.actuator.position_loop`)."""
        return position_loop(servo.spec, servo.image_value)

    def protection(self, servo: ServoState) -> Protection:
        """Dynamixel (e-Manual, Hardware Error Status: "Overload Error: detects that
        persistent load exceeds maximum output"): an output held at its limit for the
        model's ``overload_s`` (not documented: assumed) latches the overload, which cuts
        the torque when Shutdown names it."""
        actuator = servo.spec.actuator
        overload_s = actuator.overload_s if actuator is not None else 1.0
        bit = servo.spec.fault_table.get("overload")
        shutdown = servo.image_value("Shutdown") if "Shutdown" in servo.spec else 0
        enabled = bit is not None and bool(shutdown >> bit & 1)
        return Protection(0.999 * self.position_loop(servo).limit, overload_s, None, None, 0.0,
                          enabled)


def _capped(spec: ModelSpec, units: int) -> float:
    """A speed register (0 = no speed control) as ticks/s, capped at the no-load speed."""
    top = spec.max_speed_ticks_s
    return top if units == 0 else min(top, spec.velocity_to_ticks_s(units))


def _potentiometer(spec: ModelSpec, present: float) -> float:
    """What a potentiometer covering ``spec.range_deg`` of a turn reads for an unwrapped
    position: the angle within the turn, 0..max_tick; past its track (the last 60 degrees of
    a 300-degree part) it reads the nearer end (the e-Manual says only that the value cannot
    measure the turns in wheel mode)."""
    turn = present % spec.ticks_per_rev
    if turn <= spec.max_tick:
        return turn
    return spec.max_tick if turn - spec.max_tick < spec.ticks_per_rev - turn else 0.0


def _open_loop_ticks_s(spec: ModelSpec, units: int) -> float:
    """A Feetech PWM open-loop value (Goal_Time, 44: bits 0..9 the duty in 0.1 %, bit 10 the
    direction) as the no-load shaft speed it gives, ticks/s (duty times the no-load speed)."""
    duty = min(units & 0x3FF, 1000) / 1000.0
    return (-duty if units & 0x400 else duty) * spec.max_speed_ticks_s


class XSeriesRules(FamilyRules):
    """DYNAMIXEL X series and MX(2.0) (ROBOTIS e-Manual, X-series control tables): EEPROM
    locked while the torque is on (Access Error), values outside a range refused (Data Range
    Error), goals outside Min/Max Position Limit refused in position mode (Data Limit Error);
    Present Position = actual + Homing Offset; Operating Mode 3 position, 4 extended position,
    5 current-based position (moves as 4), 1 velocity (0 current, 16 PWM: held still); a mode
    change sets Profile Velocity/Acceleration to 0 and Goal PWM to PWM Limit; Indirect
    Address N makes Indirect Data N read and write the item at that address.

    Drive Mode (10), e-Manual "Drive Mode": bit 0 reverse (Goal and Present Position count the
    other way; the sign of Homing Offset is not reversed), here mirrored about the centre tick
    so that single-turn positions stay within 0..4095 (the e-Manual gives no formula); bit 2
    time-based profile; bit 3 Torque On by Goal Update (from firmware 45; a goal written with
    the torque off turns it on)."""

    family = "x"
    stale_goal_at_torque_on = (
        "jumps: an XL330 enabled after being moved by hand goes back to its old goal "
        "(pollen-robotics/reachy_mini issue 1136); the e-Manual only says Present Position is "
        "re-initialised when Torque Enable changes")
    # 5, current-based position, moves as extended position does (the current limit on the
    # torque is not simulated)
    _MODES = {3: "position", 4: "extended", 5: "extended", 1: "velocity"}
    #: the first firmware with Drive Mode bit 3 (e-Manual, Drive Mode: firmware V45)
    TORQUE_ON_BY_GOAL_FIRMWARE = 45

    def __init__(self, spec: ModelSpec) -> None:
        super().__init__(spec)
        # (Indirect Address N's address, Indirect Data N's address) for every N
        pairs = []
        for name, reg in spec.registers.items():
            if name.startswith("Indirect_Address_"):
                data = spec.register("Indirect_Data_" + name[len("Indirect_Address_"):])
                pairs.append((reg.address, data.address))
        self._indirect_pairs = tuple(pairs)

    def check_eeprom_write(self, servo: ServoState, reg: Register) -> None:
        if servo.torque_register:
            raise Refused("access", f"{reg.name} is EEPROM and torque is on")

    def operating_mode(self, servo: ServoState) -> str:
        return self._MODES.get(servo.image_value("Operating_Mode"), "hold")

    def direction(self, servo: ServoState) -> int:
        return -1 if servo.image_value("Drive_Mode") & 0x01 else 1

    def position_offset(self, servo: ServoState) -> float:
        # in (single-turn) position mode only offsets within +-1024 are honoured, others
        # ignored (ROBOTIS e-Manual, XL430-W250, Control Table: Homing Offset (20))
        offset = servo.image_value("Homing_Offset")
        if servo.mode == "position" and abs(offset) > 1024:
            offset = 0
        if self.direction(servo) < 0:
            return offset + self.spec.positions          # the mirror of the shaft's count
        return offset

    def torque_on_by_goal(self, servo: ServoState) -> bool:
        return bool(servo.image_value("Drive_Mode") & 0x08
                    and servo.image_value("Firmware_Version") >= self.TORQUE_ON_BY_GOAL_FIRMWARE)

    def on_write(self, servo: ServoState, reg: Register, value: int) -> int:
        if reg.name == "Operating_Mode" and value != servo.image_value("Operating_Mode"):
            for item in ("Profile_Velocity", "Profile_Acceleration"):
                servo.store(item, 0)
            servo.store("Goal_PWM", servo.image_value("PWM_Limit"))
        return super().on_write(servo, reg, value)

    def after_write(self, servo: ServoState, names: frozenset[str] | set[str]) -> None:
        if "Goal_Position" in names and servo.image_value("Drive_Mode") & 0x04:
            total_ms = servo.image_value("Profile_Velocity")
            target = servo.shaft_ticks_for(servo.image_value("Goal_Position"))
            distance = abs(target - servo.actual)
            servo.timed_speed = distance / (total_ms / 1000.0) if total_ms else None

    def motion(self, servo: ServoState) -> Drive:
        spec = servo.spec
        limit = servo.image_value("Velocity_Limit") or None
        cap = spec.max_speed_ticks_s
        if limit is not None:
            cap = min(cap, spec.velocity_to_ticks_s(limit))
        velocity = servo.image_value("Profile_Velocity")
        acceleration = servo.image_value("Profile_Acceleration")
        accel = math.inf
        if servo.image_value("Drive_Mode") & 0x04:
            speed = cap if servo.timed_speed is None else min(cap, servo.timed_speed)
            if acceleration and velocity:
                accel = speed / (acceleration / 1000.0)
        else:
            speed = cap if velocity == 0 else min(cap, spec.velocity_to_ticks_s(velocity))
            if acceleration and spec.acceleration_unit_deg_s2 is not None:
                accel = acceleration * spec.acceleration_unit_deg_s2 * spec.ticks_per_rev / 360
        wheel = spec.velocity_to_ticks_s(servo.image_value("Goal_Velocity"))
        return Drive(speed, accel, wheel * self.direction(servo))

    def indirect_map(self, servo: ServoState) -> Mapping[int, int]:
        memory = servo.memory
        links = {}
        for address, data in self._indirect_pairs:
            target = memory[address] | memory[address + 1] << 8
            if target != data:
                links[data] = target
        return links


class _JointWheelRules(FamilyRules):
    """AX and XL-320: Moving Speed (0.111 rpm per unit, 0 = as fast as it goes) in joint mode;
    in wheel mode bit 10 of Moving Speed is the direction (1 = CW, decreasing position). The
    position comes from a potentiometer over 300 degrees: it reads 0..1023 whichever turn the
    shaft is in."""

    def motion(self, servo: ServoState) -> Drive:
        spec = servo.spec
        units = servo.image_value("Moving_Speed")
        magnitude = spec.velocity_to_ticks_s(units & 0x3FF)
        return Drive(_capped(spec, units), math.inf,
                     -magnitude if units & 0x400 else magnitude)

    def present_position(self, servo: ServoState, present: float) -> float:
        return _potentiometer(servo.spec, present)


class AxRules(_JointWheelRules):
    """DYNAMIXEL AX (ROBOTIS e-Manual, AX-12A, and Protocol 1.0): no torque lock; Lock = 1
    refuses EEPROM writes, and Lock itself can go back to 0 only through a power cycle
    (e-Manual, AX-12A, Lock: "If Lock is set to 1, the power must be turned off and then
    turned on again to change into 0"); a goal outside the angle limits sets the Angle Limit
    error; other bad values the Range error; both angle limits 0 is wheel mode."""

    family = "ax"
    limit_refusal = "angle"

    def check_eeprom_write(self, servo: ServoState, reg: Register) -> None:
        if servo.image_value("Lock"):
            raise Refused("locked", "EEPROM is locked until a power cycle")

    def check_value(self, servo: ServoState, reg: Register, value: int) -> int:
        if reg.name == "Lock" and value == 0 and servo.image_value("Lock"):
            raise Refused("locked", "Lock goes back to 0 only at a power cycle")
        return super().check_value(servo, reg, value)

    def operating_mode(self, servo: ServoState) -> str:
        return "velocity" if servo.position_limits == (0, 0) else "position"


class Xl320Rules(_JointWheelRules):
    """DYNAMIXEL XL-320 (ROBOTIS e-Manual, XL-320): Protocol 2.0 error codes; Control Mode 1
    wheel, 2 joint; a goal outside CW/CCW Angle Limit refused (Data Limit Error). The e-Manual
    does not say that the EEPROM is locked while the torque is on, so it is not."""

    family = "xl320"

    def operating_mode(self, servo: ServoState) -> str:
        return "velocity" if servo.image_value("Operating_Mode") == 1 else "position"


#: Phase (18) bit 4 of the Feetech STS: 1 = multi-turn angle feedback (Present Position can
#: leave 0..4095), 0 = single turn (LeRobot pull request 3373 clears it on every STS3215)
PHASE_MULTI_TURN = 0x10


class StsRules(FamilyRules):
    """Feetech STS/SMS (Feetech SMS/STS memory table): no error codes, so bad values are
    clamped into the item's range and goals into the angle limits, unknown choices ignored;
    EEPROM writes act at once but persist only while Lock = 0; Present Position = actual -
    Homing Offset, within one turn (0..4095) unless Phase bit 4 asks for multi-turn feedback;
    Torque Enable 128 sets the offset that makes the present position read 2048; Mode 0
    position, 1 constant speed (wheel: Goal Speed in steps/s, bit 15 the direction, ramped by
    Acceleration, capped at the no-load speed); modes 2 (PWM open loop) and 3 (step) are held
    still."""

    family = "sts"
    limit_refusal = None
    refuses_range = False
    stale_goal_at_torque_on = (
        "jumps to the stored goal (measured on STS3215 hardware, LeRobot pull request 3913)")
    _MODES = {0: "position", 1: "velocity"}

    def decode_write(self, servo: ServoState, reg: Register, data: bytes) -> int:
        raw = int.from_bytes(data, "big" if servo.spec.byteorder == "big" else "little")
        if reg.encoding == "sign-magnitude" and reg.sign_bit is not None:
            raw &= (1 << (reg.sign_bit + 1)) - 1       # bits above the sign bit are ignored
        return reg.from_raw(raw)

    def on_write(self, servo: ServoState, reg: Register, value: int) -> int:
        if reg.name == "Operating_Mode" and servo.mode == "velocity" and value != 1 \
                and not self.multi_turn(servo):
            servo.fold_into_turn()                  # the encoder never counted the turns
        if reg.name == "Torque_Enable" and value == 128:
            self.calibrate_position(servo, servo.spec.center_tick)
            return 0
        if reg.name == "Torque_Enable" and value == 0 and servo.torque:
            servo.stop()              # an overload protection holding the output ends
        return super().on_write(servo, reg, value)

    def calibrate_position(self, servo: ServoState, target: int) -> bool:
        # present = actual - offset, the offset within its +-2047
        offset = round(servo.actual) - target
        servo.store("Homing_Offset", max(-2047, min(2047, offset)))
        return True

    def eeprom_persists(self, servo: ServoState) -> bool:
        return servo.image_value("Lock") == 0

    def operating_mode(self, servo: ServoState) -> str:
        return self._MODES.get(servo.image_value("Operating_Mode"), "hold")

    def __init__(self, spec: ModelSpec) -> None:
        super().__init__(spec)
        # Phase is one byte: read it straight from the image (every position read asks)
        self._phase_at = spec.register("Phase").address

    def multi_turn(self, servo: ServoState) -> bool:
        """Phase bit 4 set: the present position counts turns."""
        return bool(servo.memory[self._phase_at] & PHASE_MULTI_TURN)

    def position_offset(self, servo: ServoState) -> float:
        return -servo.image_value("Homing_Offset")

    def present_position(self, servo: ServoState, present: float) -> float:
        if self.multi_turn(servo):
            return present
        return present % servo.spec.positions

    def protection(self, servo: ServoState) -> Protection:
        """Feetech memory table: an output above Overload_Torque (36, % of the maximum
        torque) for Protection_Time (35, 10 ms units) enters the overload protection, after
        which the output is Protective_Torque (34, %; Feetech's "holding torque"); a current
        above Protection_Current (28, 6.5 mA units) for Over_Current_Protection_Time (38,
        10 ms) is the over-current fault. Each only when the unload condition (19) names it.
        How the protection ends is not documented: here, when the torque is switched again
        (or the servo restarts)."""
        value = servo.image_value
        top = value("Max_Torque") / 1000.0
        shutdown = value("Shutdown")
        return Protection(value("Overload_Torque") / 100.0 * top,
                          value("Protection_Time") * 0.01,
                          value("Protective_Torque") / 100.0 * top,
                          value("Protection_Current") * 0.0065 if shutdown & 0x08 else None,
                          value("Over_Current_Protection_Time") * 0.01,
                          bool(shutdown & 0x20))

    def motion(self, servo: ServoState) -> Drive:
        spec = servo.spec
        goal_speed = servo.image_value("Goal_Speed")
        accel = math.inf
        units = servo.image_value("Acceleration")
        if units and spec.acceleration_unit_deg_s2 is not None:
            accel = units * spec.acceleration_unit_deg_s2 * spec.ticks_per_rev / 360
        wheel = math.copysign(_capped(spec, abs(goal_speed)), goal_speed) if goal_speed else 0.0
        return Drive(_capped(spec, abs(goal_speed)), accel, wheel)


class ScsRules(StsRules):
    """Feetech SCS (SCSCL memory table): the STS rules, big-endian, without homing offset or
    operating mode: both angle limits 0 is the PWM ("wheel") mode, driven by the open-loop
    duty at Goal_Time (44; bits 0..9, bit 10 the direction), as Feetech's SCSCL ``PWMMode``
    and ``WritePWM`` (FTServo_Linux) set it up and write it; the position is the
    potentiometer's (0..1023 whichever turn the shaft is in). Its acceleration unit is not
    documented, so Acceleration is stored but does not shape the motion."""

    family = "scs"
    stale_goal_at_torque_on = FamilyRules.stale_goal_at_torque_on

    def operating_mode(self, servo: ServoState) -> str:
        return "velocity" if servo.position_limits == (0, 0) else "position"

    def multi_turn(self, servo: ServoState) -> bool:
        return False

    def position_offset(self, servo: ServoState) -> float:
        return 0.0

    def present_position(self, servo: ServoState, present: float) -> float:
        return _potentiometer(servo.spec, present)

    def motion(self, servo: ServoState) -> Drive:
        spec = servo.spec
        goal_speed = servo.image_value("Goal_Speed")
        return Drive(_capped(spec, abs(goal_speed)), math.inf,
                     _open_loop_ticks_s(spec, servo.image_value("Goal_Time")))

    def calibrate_position(self, servo: ServoState, target: int) -> bool:
        return False

    def protection(self, servo: ServoState) -> Protection:
        """SCSCL memory table: Protective_Torque (37) and Protection_Time (38) as on STS; it
        names no overload torque and no over-current protection, so the timer runs while the
        output is at its limit (assumed)."""
        value = servo.image_value
        return Protection(0.999, value("Protection_Time") * 0.01,
                          value("Protective_Torque") / 100.0, None, 0.0,
                          bool(value("Shutdown") & 0x20))


RULES: Mapping[str, type[FamilyRules]] = {
    rules.family: rules for rules in (XSeriesRules, Xl320Rules, AxRules, StsRules, ScsRules)}


def rules_for(spec: ModelSpec) -> FamilyRules:
    """The rules of ``spec``'s family."""
    try:
        return RULES[spec.family](spec)
    except KeyError:
        raise ValueError(f"{spec.name}: no simulator rules for family {spec.family!r}; "
                         f"known: {', '.join(RULES)}") from None
