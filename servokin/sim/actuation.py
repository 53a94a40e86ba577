"""The servo as its firmware runs it: a position loop driving a DC motor through a gearbox with
friction and backlash, against the load gravity puts on the joint, heating as it works, and
the protections that trip when it cannot hold.

:class:`PhysicalMotion` takes the place of :class:`~servokin.sim.motion.IdealMotion` (the
same methods; ``SimServo(..., motion_class=PhysicalMotion)``). Per servo, in output-shaft
ticks (``θ`` where the encoder reads it, ``s`` the goal the firmware's profile has reached,
both of the shaft's own count):

* the profile generator is the ideal motion's (speed and acceleration from the image): ``s``
  moves toward the goal as the ideal shaft would;
* the loop (:meth:`FamilyRules.position_loop <servokin.sim.rules.FamilyRules.position_loop>`,
  from the gain registers) makes a duty ``d = kp e + ki ∫e + kd (ṡ - θ̇) + kff ṡ`` from the
  error ``e = s - θ`` (nothing inside the dead band, ``punch`` at least outside it), capped
  at the duty limit (PWM limit, Torque Limit, or a protection's holding torque);
* the motor at the output: ``τ = τs(V) (d - θ̇/ω0(V))`` (:mod:`servokin.servos.actuator`);
  the shaft moves when ``τ`` overcomes the load ``L`` (the arm's gravity, from
  :mod:`.armload`; the servos of one arm take their steps together, :mod:`.lockstep`) and the gearbox's friction ``F = f0 + μ|L|``, at the speed where they
  balance; it stands still while ``|τs d - L| <= F`` (so it stops where friction and the
  loop's pull meet: short of the goal by about ``L / (kp τs)``);
* the gearbox's backlash: the encoder sits on the output, which hangs on the side of the play
  the load pushes it to (it crosses the play when the load changes sign);
* the winding heats with ``I² R`` and cools toward the room (``I = I_stall(V) τ/τs``);
* protections (:meth:`FamilyRules.protection <servokin.sim.rules.FamilyRules.protection>`):
  an output above the overload threshold for the protection time trips the overload (X
  series and AX: the fault latches and the Shutdown rule cuts the torque; Feetech: the output
  drops to the holding torque and the status bit is set), a current above the protection
  current for its time the over-current fault, a temperature above the limit the
  overheating condition (the servo's fault rules).

With the torque off, in wheel mode, and for a model without figures
(``spec.actuator is None``) the shaft moves as the ideal one does; a torque-off arm is taken
to be held by its gearbox (it does not fall). The arm's joint limits are hard stops.
Everything is deterministic: the same reads and writes at the same times give the same
bytes.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

from ..servos.actuator import Loop
from .motion import Drive, Effort, HandSweep, IdealMotion

__all__ = ["Effort", "LoadSource", "PhysicalMotion", "ROOM_C", "STEP_S"]

#: integration step of the shaft (the firmware's loop runs faster; the results do not change
#: below this)
STEP_S = 0.002
#: the temperature a servo cools toward, degrees C
ROOM_C = 25.0
#: below this load (N m) the output does not cross its backlash
_PLAY_TORQUE_NM = 1e-3
#: slower than this (ticks/s) where friction can hold it, the shaft has stopped
_CREEP_TICKS_S = 0.05
#: what friction holds beyond its figure (N m): the shaft reaches the edge of the band only
#: in the limit, so the edge counts as inside
_HOLD_SLACK_NM = 1e-4
_POSITION_MODES = ("position", "extended")


class LoadSource(Protocol):
    """Where a servo's load comes from (:class:`~servokin.sim.armload.ArmLoad`)."""

    def torque_nm(self, servo: Any) -> float: ...

    def stops(self, servo: Any) -> tuple[float, float] | None: ...


class PhysicalMotion(IdealMotion):
    """The shaft of one servo as its firmware and motor move it (see the module)."""

    def __init__(self, position: float) -> None:
        super().__init__(position)
        self.profile = IdealMotion(position)
        self.host: Any = None
        self.actuator = None
        self.load: LoadSource | None = None
        self.loop = Loop(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        self.protect: Any = None
        self.motor = float(position)         # the motor's side of the play, output ticks
        self.play = 0.0                      # output - motor, within +-half the backlash
        self.integral = 0.0                  # tick seconds
        self.duty = 0.0
        self.torque_out = 0.0
        self.hold_cap: float | None = None   # a Feetech protection's holding torque (duty)
        self.protected_bit = 0
        self._over_s = 0.0
        self._overcurrent_s = 0.0
        self._ticks_per_rad = 4096.0 / (2.0 * math.pi)
        self._half_play = 0.0
        self._no_load_ticks_s = 1.0
        self._nominal_v = 1.0
        self._reported_c: int | None = None

    # -- what the servo tells the model ----------------------------------------------------

    def bind(self, servo) -> None:
        self.host = servo
        spec = servo.spec
        self.actuator = spec.actuator
        self._ticks_per_rad = spec.ticks_per_rev / (2.0 * math.pi)
        if self.actuator is not None:
            self._half_play = self.actuator.backlash_deg / 360.0 * spec.ticks_per_rev / 2.0
        self._no_load_ticks_s = spec.max_speed_ticks_s
        self._nominal_v = spec.nominal_voltage

    def configure(self, drive: Drive) -> None:
        super().configure(drive)
        self.profile.configure(drive)
        host = self.host
        if host is not None and self.actuator is not None:
            self.loop = host.rules.position_loop(host)
            self.protect = host.rules.protection(host)

    def stop(self) -> None:
        """Torque just switched (or the servo restarted): the profile starts where the shaft
        is, the integral is empty and a protection that held the output ends."""
        super().stop()
        self.profile.put(self.position)
        self.integral = 0.0
        self._over_s = self._overcurrent_s = 0.0
        if self.hold_cap is not None and self.host is not None:
            self.host.health.protection &= ~self.protected_bit
        self.hold_cap = None
        self.protected_bit = 0

    def put(self, position: float) -> None:
        super().put(position)
        self.motor = self.position - self.play
        self.profile.put(position)

    def sweep(self, sweep: HandSweep) -> None:
        super().sweep(sweep)
        self.motor = self.position - self.play
        self.profile.put(self.position)

    def effort(self) -> Effort | None:
        actuator, host = self.actuator, self.host
        if actuator is None or host is None:
            return None
        volts = host.health.voltage
        stall = actuator.stall_torque_at(volts)
        current = actuator.stall_current_at(volts) * self.torque_out / stall if stall else 0.0
        return Effort(self.duty, self.torque_out, current)

    # -- motion ------------------------------------------------------------------------------

    def driven_by_loop(self, mode: str, torque: bool) -> bool:
        """Whether the firmware's position loop drives the shaft (otherwise it moves as the
        ideal one does: torque off, wheel mode, a model without figures)."""
        return (torque and mode in _POSITION_MODES and self.actuator is not None
                and self.host is not None)

    def advance(self, dt: float, now: float, mode: str, target: float, torque: bool) -> None:
        if self.actuator is None or self.host is None:
            super().advance(dt, now, mode, target, torque)
            return
        if not torque or mode not in _POSITION_MODES:
            if self.hold_cap is not None:
                self.stop()          # the torque switched off: the protection ends
            super().advance(dt, now, mode, target, torque)
            self.motor = self.position - self.play
            self.profile.put(self.position)
            self.duty = self.torque_out = 0.0
            self._over_s = self._overcurrent_s = 0.0
            self._heat(dt, self.effort())
            return
        load = self.load
        stops = load.stops(self.host) if load is not None else None
        remaining = dt
        while remaining > 0.0:
            h = STEP_S if remaining > STEP_S else remaining
            remaining -= h
            load_nm = load.torque_nm(self.host) if load is not None else 0.0
            if self.substep(h, now, mode, target, load_nm, stops):
                break
        self.finish(dt)

    def substep(self, h: float, now: float, mode: str, target: float, load_nm: float,
                stops: tuple[float, float] | None) -> bool:
        """One integration step of ``h`` seconds (at most :data:`STEP_S`) of a shaft the loop
        drives (:meth:`driven_by_loop`), against ``load_nm`` (N m, toward fewer ticks of its
        own count). Returns True when the shaft stands and friction holds it: then nothing
        changes until the load or the goal does."""
        self.hand = None
        profile = self.profile
        profile.advance(h, now, mode, target, True)
        if (self.velocity == 0.0 and profile.velocity == 0.0 and self.loop.ki == 0.0
                and self._holds(profile.position, load_nm)):
            return True
        self._step(h, profile.position, profile.velocity, load_nm, stops)
        return False

    def finish(self, dt: float) -> None:
        """After the steps of ``dt`` seconds the loop drove: the protections and the heat."""
        effort = self.effort()
        self._protections(dt, effort)
        self._heat(dt, effort)

    def _duty_limit(self) -> float:
        limit = self.loop.limit
        return limit if self.hold_cap is None else min(limit, self.hold_cap)

    def _command(self, setpoint: float, setpoint_speed: float) -> float:
        """The loop's duty before the damping of the shaft's own speed (kd θ̇)."""
        loop = self.loop
        error = setpoint - self.position
        magnitude = abs(error) - loop.deadband
        if magnitude <= 0.0:
            drive = 0.0
        else:
            drive = math.copysign(loop.punch + loop.kp * magnitude, error)
        return drive + loop.ki * self.integral + (loop.kd + loop.kff) * setpoint_speed

    def _holds(self, setpoint: float, load_nm: float) -> bool:
        """Whether the shaft, standing, stays where it is (friction takes what the loop's
        duty and the load leave): the duty and torque are brought up to date either way."""
        actuator = self.actuator
        assert actuator is not None
        limit = self._duty_limit()
        duty = max(-limit, min(limit, self._command(setpoint, 0.0)))
        stall = actuator.stall_torque_at(self.host.health.voltage)
        self.duty, self.torque_out = duty, stall * duty
        friction = actuator.friction_nm + actuator.friction_per_nm * abs(load_nm)
        self._take_up_play(load_nm)
        return abs(stall * duty - load_nm) <= friction + _HOLD_SLACK_NM

    def _take_up_play(self, load_nm: float) -> None:
        if abs(load_nm) > _PLAY_TORQUE_NM:
            play = -math.copysign(self._half_play, load_nm)
            if play != self.play:
                self.play = play
                self.position = self.motor + play

    def _step(self, h: float, setpoint: float, setpoint_speed: float, load_nm: float,
              stops: tuple[float, float] | None) -> None:
        """Move the shaft for ``h`` seconds toward ``setpoint`` (explicit Euler: the loop's
        rate times ``h`` stays below 0.1 for every model here)."""
        actuator = self.actuator
        assert actuator is not None
        loop = self.loop
        volts = self.host.health.voltage
        stall = actuator.stall_torque_at(volts)
        top = self._no_load_ticks_s * max(0.0, volts) / self._nominal_v
        friction = actuator.friction_nm + actuator.friction_per_nm * abs(load_nm)
        limit = self._duty_limit()
        command = self._command(setpoint, setpoint_speed)
        if loop.ki:
            error = setpoint - self.position
            self.integral += error * h
            if loop.ki * abs(self.integral) > limit:           # no wind-up past the limit
                self.integral = math.copysign(limit / loop.ki, self.integral)
        velocity = self.velocity
        standing = max(-limit, min(limit, command))
        if velocity == 0.0 and abs(stall * standing - load_nm) <= friction + _HOLD_SLACK_NM:
            self.duty, self.torque_out = standing, stall * standing
            return
        if stall <= 0.0 or top <= 0.0:
            self.velocity, self.duty, self.torque_out = 0.0, 0.0, 0.0
            return
        sign = math.copysign(1.0, velocity if velocity else stall * standing - load_nm)
        resisting = (load_nm + friction * sign) / stall
        speed = top * (command - resisting) / (1.0 + top * loop.kd)
        duty = command - loop.kd * speed
        if abs(duty) > limit:
            duty = math.copysign(limit, duty)
            speed = top * (duty - resisting)
        if speed * sign < 0.0 or abs(speed) < _CREEP_TICKS_S:
            # friction stops it rather than turning it back, or than letting it creep on
            # toward the edge of where it holds (an exponential that never ends)
            speed = 0.0
        self.velocity = speed
        self.duty = duty
        self.torque_out = stall * (duty - speed / top)
        self.motor += speed * h
        self._take_up_play(load_nm)
        self.position = self.motor + self.play
        if stops is not None:
            low, high = stops
            if self.position < low or self.position > high:
                self.position = min(max(self.position, low), high)
                self.motor = self.position - self.play
                self.velocity = 0.0
        if self.obstacle is not None:
            at, side = self.obstacle
            if (self.position - at) * side < 0:
                self.position, self.velocity = at, 0.0
                self.motor = self.position - self.play

    def moving_toward(self, target: float, mode: str, torque: bool) -> bool:
        if self.actuator is None or not torque or mode not in _POSITION_MODES:
            return super().moving_toward(target, mode, torque)
        return self.velocity != 0.0 or self.profile.moving_toward(target, mode, torque)

    # -- heat and protections ----------------------------------------------------------------

    def _heat(self, dt: float, effort: Effort | None) -> None:
        """The winding's temperature after ``dt`` seconds at ``effort``'s current."""
        actuator, health = self.actuator, self.host.health
        assert actuator is not None
        current = effort.current_a if effort is not None else 0.0
        steady = ROOM_C + current * current * actuator.winding_ohm * actuator.thermal_k_per_w
        temperature = health.temperature
        temperature += (steady - temperature) * (1.0 - math.exp(-dt / actuator.thermal_time_s))
        health.temperature = temperature
        degrees = int(temperature)
        if degrees != self._reported_c:      # the register reads whole degrees
            self._reported_c = degrees
            self.host.set_temperature(temperature)

    def _protections(self, dt: float, effort: Effort | None) -> None:
        """The overload and over-current protections after ``dt`` seconds at ``effort``
        (tripping leaves what the motor produced in the interval as it was)."""
        protect, host = self.protect, self.host
        if protect is None:
            return
        if protect.enabled and self.hold_cap is None and abs(self.duty) >= protect.overload_duty:
            self._over_s += dt
            if self._over_s >= protect.overload_s:
                self._trip_overload(protect)
        else:
            self._over_s = 0.0
        if protect.overcurrent_a is not None and effort is not None \
                and abs(effort.current_a) > protect.overcurrent_a:
            self._overcurrent_s += dt
            if self._overcurrent_s >= protect.overcurrent_s:
                self._overcurrent_s = 0.0
                host.inject_fault("overcurrent")
        else:
            self._overcurrent_s = 0.0

    def _trip_overload(self, protect) -> None:
        host = self.host
        self._over_s = 0.0
        if protect.hold_duty is None:
            host.inject_fault("overload")         # latched; Shutdown cuts the torque
            return
        self.hold_cap = protect.hold_duty
        self.protected_bit = host.spec.fault_mask(["overload"])
        host.health.protection |= self.protected_bit
