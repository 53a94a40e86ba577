"""A servo model's motor, gearbox and position loop as data: what it can hold and how stiffly.

Each :class:`~servokin.servos.registers.ModelSpec` that servokin knows the figures of carries
an :class:`Actuator` (``spec.actuator``; None for a model without figures). The figures are the
datasheets', cited beside each model in its family's module; what a datasheet does not give is
marked there as assumed. A DC motor behind a gearbox, seen at the output shaft:

* stall torque and stall current scale with the supply voltage (``τs(V) = τs · V / V_rated``),
  and so does the no-load speed (the model's ``max_speed_rpm`` at its ``nominal_voltage``);
* at duty ``d`` (-1..1) turning at ``ω``, the output torque is ``τs(V) · (d - ω / ω0(V))``;
* the gearbox holds up to ``friction_nm + friction_per_nm · |load|`` without moving (static
  friction that grows with the load in the gear teeth) and has ``backlash_deg`` of free play;
* the winding heats with ``I² R`` (``R = V_rated / I_stall``) through ``thermal_k_per_w``
  with the time constant ``thermal_time_s``, and cools toward the room.

The firmware's position loop turns the error between goal and encoder into a duty; how each
family scales its gain registers into a duty is :func:`position_loop` (the formulas and their
sources are there). At rest the duty holds the load, so the steady-state error under a load
``τ`` is about ``τ / (kp · τs(V))`` ticks, ``kp`` the duty per tick of error
(:func:`stiffness_nm_per_tick`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple

__all__ = ["Actuator", "Loop", "position_loop", "stiffness_nm_per_tick"]


@dataclass(frozen=True)
class Actuator:
    """The figures of one servo model (see the module).

    ``stall_torque_nm`` and ``stall_current_a`` at ``rated_voltage_v``; ``backlash_deg``,
    ``friction_nm`` and ``friction_per_nm`` at the output shaft; ``thermal_k_per_w`` and
    ``thermal_time_s`` of the winding; ``overload_s``: how long the output may stay saturated
    before the firmware reports an overload (families whose protection has no time register);
    ``duty_per_gain_tick``: the duty one unit of the position P gain gives per tick of error
    (a family with a documented formula leaves it 0); ``source``: where the figures are from."""

    stall_torque_nm: float
    stall_current_a: float
    rated_voltage_v: float
    backlash_deg: float
    friction_nm: float
    friction_per_nm: float = 0.0
    thermal_k_per_w: float = 4.3
    thermal_time_s: float = 300.0
    overload_s: float = 1.0
    duty_per_gain_tick: float = 0.0
    source: str = ""

    def stall_torque_at(self, volts: float) -> float:
        """The stall torque at ``volts``, N·m."""
        return self.stall_torque_nm * max(0.0, volts) / self.rated_voltage_v

    def stall_current_at(self, volts: float) -> float:
        """The stall current at ``volts``, A."""
        return self.stall_current_a * max(0.0, volts) / self.rated_voltage_v

    @property
    def winding_ohm(self) -> float:
        """The motor's resistance, from its stall current at the rated voltage."""
        return self.rated_voltage_v / self.stall_current_a


class Loop(NamedTuple):
    """A position loop as duties (-1..1) per unit of what it looks at: ``kp`` per tick of
    error, ``ki`` per tick·second of integrated error, ``kd`` per tick/s of the error's rate,
    ``kff`` per tick/s of the goal's own speed; no drive within ``deadband`` ticks of the
    goal; at least ``punch`` once outside it; at most ``limit``."""

    kp: float
    ki: float
    kd: float
    kff: float
    deadband: float
    punch: float
    limit: float


#: Dynamixel: PWM 885 is a duty of 100 % (e-Manual, X series, Goal PWM / PWM Limit)
_X_PWM_FULL = 885.0
#: Dynamixel X: the position loop runs once a millisecond (e-Manual "Position Controller":
#: the gains' time base); the D and I terms count per millisecond
_X_PERIOD_S = 0.001
#: Feetech D coefficient: duty per tick/s per unit. Feetech documents no scale; chosen so that
#: the factory D = 32 damps an STS3215's loop about as much as its P drives it (assumed)
_STS_D_PER_UNIT = 5.1e-6


def position_loop(spec, value: Callable[[str], int]) -> Loop:
    """The position loop ``spec``'s firmware runs with the registers ``value(name)`` holds.

    * X series (ROBOTIS e-Manual, X series "Position Controller"): ``KPP = P/128``,
      ``KPI = I/65536``, ``KPD = D/16``, ``KFF1 = FF1/4``, their sum a PWM of which 885 is
      full duty, capped at PWM_Limit; error in pulses, rates per millisecond.
    * Feetech STS/SCS (Feetech memory table: P, D, I coefficients, dead zones; no scale
      documented): duty = ``P · duty_per_gain_tick`` per tick (calibrated, see
      :mod:`~servokin.servos.feetech`), D as ``_STS_D_PER_UNIT``, capped at Torque_Limit;
      no drive within the CW/CCW dead zone.
    * AX (e-Manual AX-12A, "Compliance"): no drive within the compliance margin, then
      Punch/1023 rising to full duty over the compliance slope (ticks), capped at
      Torque_Limit/1023.
    * XL-320 (e-Manual XL-320: ``KP = P/8``, ``KI = I·1000/2048``, ``KD = D·4/1000``), the sum
      a duty of which 1023 is full, capped at Torque_Limit/1023.
    """
    family = spec.family
    registers = spec.registers
    if family == "x":
        full = _X_PWM_FULL
        limit = value("PWM_Limit") / full
        return Loop(kp=value("Position_P_Gain") / 128.0 / full,
                    ki=value("Position_I_Gain") / 65536.0 / full / _X_PERIOD_S,
                    kd=value("Position_D_Gain") / 16.0 / full * _X_PERIOD_S,
                    kff=value("Feedforward_1st_Gain") / 4.0 / full * _X_PERIOD_S,
                    deadband=0.0, punch=0.0, limit=limit)
    if family in ("sts", "scs"):
        per_tick = spec.actuator.duty_per_gain_tick if spec.actuator else 0.0
        limit = value("Torque_Limit") / 1000.0 if "Torque_Limit" in registers else 1.0
        deadband = (value("CW_Dead_Zone") + value("CCW_Dead_Zone")) / 2.0
        return Loop(kp=value("Position_P_Gain") * per_tick,
                    ki=value("Position_I_Gain") * per_tick,
                    kd=value("Position_D_Gain") * _STS_D_PER_UNIT * 4096.0 / spec.ticks_per_rev,
                    kff=0.0, deadband=deadband, punch=0.0, limit=limit)
    if family == "ax":
        margin = (value("CW_Compliance_Margin") + value("CCW_Compliance_Margin")) / 2.0
        slope = max(1.0, (value("CW_Compliance_Slope") + value("CCW_Compliance_Slope")) / 2.0)
        return Loop(kp=1.0 / slope, ki=0.0, kd=0.0, kff=0.0, deadband=margin,
                    punch=value("Punch") / 1023.0, limit=value("Torque_Limit") / 1023.0)
    if family == "xl320":
        full = 1023.0
        return Loop(kp=value("Position_P_Gain") / 8.0 / full,
                    ki=value("Position_I_Gain") * 1000.0 / 2048.0 / full,
                    kd=value("Position_D_Gain") * 4.0 / 1000.0 / full * _X_PERIOD_S,
                    kff=0.0, deadband=0.0, punch=value("Punch") / full,
                    limit=value("Torque_Limit") / full)
    raise ValueError(f"{spec.name}: no position loop for family {family!r}")


def default_loop(spec) -> Loop:
    """:func:`position_loop` with the registers at their factory values."""
    registers = spec.registers

    def factory(name: str) -> int:
        default = registers[name].default
        if default is None:
            raise ValueError(f"{spec.name}: {name} has no factory value")
        return default

    return position_loop(spec, factory)


def stiffness_nm_per_tick(spec, volts: float | None = None) -> float | None:
    """How much torque one tick of error makes ``spec``'s factory position loop produce at
    ``volts`` (default the model's nominal voltage), N·m per tick; None for a model without
    actuator figures."""
    actuator = spec.actuator
    if actuator is None:
        return None
    volts = spec.nominal_voltage if volts is None else volts
    return default_loop(spec).kp * actuator.stall_torque_at(volts)
