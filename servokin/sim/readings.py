"""The items a simulated servo updates itself (Present Position, Velocity, Load, Moving,
Voltage, Temperature, ...): how each is computed from the servo's state, and how they are
written into the image just before a read of their addresses.

With the physical motion (:mod:`.actuation`) the load, current and PWM are the motor's: the
duty it drives (Present_PWM, and Feetech's Present_Load, which its memory table calls "the
duty cycle of the output driving the motor"), the torque as a share of the stall torque at
the present voltage (the Dynamixel Present_Load, "a share of the maximum output"), the current
that torque draws (Present_Current), each signed toward increasing present position. With the
ideal motion the load is a plausible figure, not a measured one (it produces no torque): a
little to hold, more to move, signed; a servo pressing against an object (see
:meth:`servokin.sim.servo.SimServo.place_object`) in proportion to how far its goal lies
beyond it, up to the full 100 %.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping, Protocol

from ..servos import ModelSpec, Register

HOLDING_LOAD = 20.0        # 0.1 % units: what holding a position costs
PRESS_LOAD_PER_TICK = 8.0  # 0.1 % units per tick of goal beyond an object (~37 % at 5°)
FULL_LOAD = 1000.0

#: (register, lowest, highest, how to compute it) for each item the servo updates
DynamicItem = tuple[Register, int, int, Callable[[], float]]


class ReadableServo(Protocol):
    """What the readings ask of a simulated servo (its motion already brought up to now)."""

    spec: ModelSpec
    memory: bytearray
    motion: Any

    @property
    def torque(self) -> bool: ...

    @property
    def direction(self) -> int: ...

    @property
    def voltage(self) -> float: ...

    @property
    def velocity_ticks_s_now(self) -> float: ...

    @property
    def moving_now(self) -> bool: ...

    @property
    def uptime_s(self) -> float: ...

    @property
    def temperature(self) -> float: ...

    @property
    def has_registered(self) -> bool: ...

    @property
    def fault_bits(self) -> int: ...

    @property
    def has_backup(self) -> bool: ...

    def present_now(self) -> float: ...

    def pressing_ticks(self) -> float: ...


def load(servo: ReadableServo) -> float:
    """A plausible load in 0.1 % (or mA): see the module."""
    if not servo.torque:
        return 0.0
    pressing = servo.pressing_ticks()
    if pressing:
        return math.copysign(min(FULL_LOAD, HOLDING_LOAD + PRESS_LOAD_PER_TICK * abs(pressing)),
                             pressing)
    velocity = servo.velocity_ticks_s_now
    level = HOLDING_LOAD + 180.0 * min(1.0, abs(velocity) / servo.spec.max_speed_ticks_s)
    return math.copysign(level, velocity) if velocity else level


def motor_load(servo: ReadableServo) -> float:
    """Present_Load in 0.1 %: the duty (Feetech) or the torque's share of the stall torque
    (Dynamixel), toward increasing present position; the plausible load of :func:`load`
    without the physical motion."""
    effort = servo.motion.effort()
    if effort is None:
        return load(servo)
    if servo.spec.family in ("sts", "scs"):
        return 1000.0 * effort.duty * servo.direction
    actuator = servo.spec.actuator
    stall = actuator.stall_torque_at(servo.voltage) if actuator is not None else 0.0
    return 1000.0 * effort.torque_nm / stall * servo.direction if stall else 0.0


def motor_current(servo: ReadableServo, milliamps_per_unit: float) -> float:
    """Present_Current in its register's units (``milliamps_per_unit``)."""
    effort = servo.motion.effort()
    if effort is None:
        return load(servo)
    return 1000.0 * effort.current_a / milliamps_per_unit * servo.direction


def motor_pwm(servo: ReadableServo) -> float:
    """Present_PWM: the duty in units of which 885 is full."""
    effort = servo.motion.effort()
    if effort is None:
        return load(servo) * 0.885
    return 885.0 * effort.duty * servo.direction


def dynamic_items(servo: ReadableServo) -> list[DynamicItem]:
    """The items ``servo`` updates itself, with how to compute each one."""
    spec = servo.spec
    per_unit = spec.velocity_unit_rpm / 60.0 * spec.ticks_per_rev
    current = spec.registers.get("Present_Current")
    milliamps = current.scale if current is not None else 1.0
    compute: Mapping[str, Callable[[], float]] = {
        "Present_Position": servo.present_now,
        "Present_Velocity": lambda: servo.velocity_ticks_s_now / per_unit,
        "Present_Load": lambda: motor_load(servo),
        "Present_Current": lambda: motor_current(servo, milliamps),
        "Present_PWM": lambda: motor_pwm(servo),
        "Moving": lambda: 1 if servo.moving_now else 0,
        "Moving_Status": lambda: 2 if servo.moving_now else 1,
        "Realtime_Tick": lambda: int(servo.uptime_s * 1000) % 32768,
        "Present_Voltage": lambda: servo.voltage * 10,
        "Present_Temperature": lambda: servo.temperature,
        "Registered_Instruction": lambda: 1 if servo.has_registered else 0,
        "Hardware_Error_Status": lambda: servo.fault_bits,
        "Backup_Ready": lambda: 1 if servo.has_backup else 0,
    }
    items = []
    registers = spec.registers
    for name, value_of in compute.items():
        if name in registers:
            reg = registers[name]
            low, high = reg.value_range
            items.append((reg, low, high, value_of))
    return items


class Readings:
    """Writes a servo's dynamic items into its image for the address range of a read; which
    items overlap a range is worked out once per range."""

    def __init__(self, servo: ReadableServo) -> None:
        self._memory = servo.memory
        self._byteorder = servo.spec.byteorder
        self._items = dynamic_items(servo)
        self._in_range: dict[tuple[int, int], list[tuple[Register, int, int, int, int,
                                                          Callable[[], float]]]] = {}

    def refresh(self, start: int, end: int) -> None:
        """Compute the dynamic items that overlap ``start..end`` into the image (the servo's
        motion already brought up to now)."""
        items = self._in_range.get((start, end))
        if items is None:
            items = self._in_range[(start, end)] = [
                (reg, reg.address, reg.end, low, high, value_of)
                for reg, low, high, value_of in self._items
                if reg.address < end and reg.end > start]
        memory, order = self._memory, self._byteorder
        for reg, address, reg_end, low, high, value_of in items:
            value = max(low, min(high, round(value_of())))
            memory[address:reg_end] = reg.encode(value, order)
