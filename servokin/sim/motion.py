"""How a simulated servo's shaft moves: the one place where the drive that the firmware takes
from its control table becomes motion over time.

:class:`SimServo <servokin.sim.servo.SimServo>` owns one motion model. It tells the model the
drive its image asks for (:class:`Drive`, computed by the family rules from the speed and
acceleration items), and at every read or write it asks the model to advance to now, saying
the mode (``"position"``, ``"extended"``, ``"velocity"`` or ``"hold"``), the target in shaft
ticks and whether the torque is on. The model keeps the shaft's position (ticks of the
servo's own encoder, not wrapped into one turn) and velocity (ticks/s, signed).

:class:`IdealMotion` is an ideal actuator: with torque on, the shaft goes to its target at
the speed cap and stops exactly there (a trapezoid where an acceleration is set); in wheel
mode it turns at the goal velocity (ramped by the acceleration); in a mode the simulator does
not drive it holds still; with torque off it stays where it is, unless a hand moves it
(:meth:`IdealMotion.sweep`). Nothing pulls on it, so holding costs no effort. The model of
the firmware's position controller (gains, saturation, load, friction, backlash, heating and
protections: :class:`~servokin.sim.actuation.PhysicalMotion`) takes its place by implementing
the same methods; the servo passes ``motion_class``, and gives the model itself
(:meth:`IdealMotion.bind`) before anything moves.

Objects: :meth:`IdealMotion.place_object` puts something the shaft cannot pass at a shaft
position (a gripper's jaws closing on it); the shaft stops there.
"""

from __future__ import annotations

import math
from typing import NamedTuple

__all__ = ["CHUNK_S", "Drive", "Effort", "HandSweep", "IdealMotion"]

CHUNK_S = 0.002          # integration step while accelerating


class Drive(NamedTuple):
    """What the firmware is told to do, from its image: the speed cap of a move (ticks/s),
    the acceleration (ticks/s^2; ``inf``: none) and the velocity in wheel mode (ticks/s,
    signed, in shaft ticks)."""

    speed_ticks_s: float
    accel_ticks_s2: float
    velocity_ticks_s: float


class Effort(NamedTuple):
    """What a motor produces now, in the shaft's own direction: the duty (-1..1), the output
    torque (N m) and the current (A)."""

    duty: float
    torque_nm: float
    current_a: float


class HandSweep(NamedTuple):
    """A hand turning a torque-off shaft from ``start`` to ``end`` (shaft ticks) between the
    times ``t0`` and ``t1`` (the servo's clock, seconds), at an even pace."""

    t0: float
    t1: float
    start: float
    end: float

    def at(self, now: float) -> float:
        if now >= self.t1 or self.t1 <= self.t0:
            return self.end
        if now <= self.t0:
            return self.start
        return self.start + (self.end - self.start) * (now - self.t0) / (self.t1 - self.t0)


class IdealMotion:
    """The shaft of one servo, moved as an ideal actuator would move it (see the module)."""

    def __init__(self, position: float) -> None:
        self.position = float(position)
        self.velocity = 0.0
        self.speed_ticks_s = 1e-9
        self.accel_ticks_s2 = math.inf
        self.wheel_ticks_s = 0.0
        self.obstacle: tuple[float, int] | None = None    # (shaft tick, side the shaft is on)
        self.hand: HandSweep | None = None

    # -- what the servo tells the model ----------------------------------------------------

    def bind(self, servo) -> None:
        """The servo this model moves (an ideal actuator needs nothing of it)."""

    def effort(self) -> Effort | None:
        """What the motor produces (duty, torque, current): nothing the ideal actuator
        computes; the servo then reports its plausible load."""
        return None

    def configure(self, drive: Drive) -> None:
        self.speed_ticks_s = max(drive.speed_ticks_s, 1e-9)
        self.accel_ticks_s2 = drive.accel_ticks_s2
        self.wheel_ticks_s = drive.velocity_ticks_s

    def stop(self) -> None:
        """Drop the velocity at once (torque just enabled: a move starts from rest)."""
        self.velocity = 0.0

    def put(self, position: float) -> None:
        """The shaft is moved to ``position`` from outside (a hand; torque off)."""
        self.position = float(position)
        self.velocity = 0.0
        self.hand = None

    def sweep(self, sweep: HandSweep) -> None:
        """A hand turns the shaft as ``sweep`` says while the torque stays off."""
        self.position = float(sweep.start)
        self.velocity = 0.0
        self.hand = sweep

    # -- motion ------------------------------------------------------------------------------

    def advance(self, dt: float, now: float, mode: str, target: float, torque: bool) -> None:
        """Move for ``dt`` seconds, ending at time ``now``, in ``mode`` toward ``target``
        (shaft ticks; used in the position modes)."""
        if not torque:
            self.velocity = 0.0
            hand = self.hand
            if hand is not None:
                self.position = hand.at(now)
                if now >= hand.t1:
                    self.hand = None
                elif now > hand.t0:
                    self.velocity = (hand.end - hand.start) / (hand.t1 - hand.t0)
        elif mode == "velocity":
            self._turn(dt)
        elif mode in ("position", "extended"):
            self.hand = None
            self._go_to(target, dt)
        else:
            self.hand = None
            self.velocity = 0.0
        if self.obstacle is not None:
            at, side = self.obstacle
            if (self.position - at) * side < 0:
                self.position, self.velocity = at, 0.0

    def _go_to(self, target: float, dt: float) -> None:
        position, velocity = self.position, self.velocity
        if position == target and velocity == 0.0:
            return
        speed, accel = self.speed_ticks_s, self.accel_ticks_s2
        if accel == math.inf:
            distance = target - position
            step = speed * dt
            if abs(distance) <= step:
                self.position, self.velocity = float(target), 0.0
            else:
                self.velocity = math.copysign(speed, distance)
                self.position = position + self.velocity * dt
            return
        # trapezoidal profile, integrated in small steps while it lasts
        remaining = dt
        while remaining > 0:
            h = min(CHUNK_S, remaining)
            remaining -= h
            distance = target - position
            if abs(distance) < 0.5 and abs(velocity) <= accel * h:
                position, velocity = float(target), 0.0
                break
            brake = math.sqrt(2.0 * accel * abs(distance))
            wanted = math.copysign(min(speed, brake), distance)
            velocity += max(-accel * h, min(accel * h, wanted - velocity))
            moved = velocity * h
            if (distance > 0 and moved >= distance) or (distance < 0 and moved <= distance):
                position, velocity = float(target), 0.0
                break
            position += moved
        self.position, self.velocity = position, velocity

    def _turn(self, dt: float) -> None:
        """Wheel mode for ``dt`` seconds: toward the goal velocity at the acceleration."""
        wanted, accel = self.wheel_ticks_s, self.accel_ticks_s2
        if accel == math.inf or self.velocity == wanted:
            self.velocity = wanted
            self.position += wanted * dt
            return
        change = wanted - self.velocity
        ramp_s = min(dt, abs(change) / accel)
        start = self.velocity
        self.velocity = start + math.copysign(accel * ramp_s, change)
        self.position += (start + self.velocity) / 2.0 * ramp_s + self.velocity * (dt - ramp_s)

    def moving_toward(self, target: float, mode: str, torque: bool) -> bool:
        """Moving, or about to: a goal just written counts before any time has passed."""
        if self.velocity != 0.0:
            return True
        return torque and mode in ("position", "extended") and abs(target - self.position) >= 0.5

    # -- objects -----------------------------------------------------------------------------

    def place_object(self, at: float) -> None:
        """An object at shaft position ``at`` that the shaft cannot pass: it stays on the side
        it is on now."""
        self.obstacle = (float(at), 1 if self.position >= at else -1)

    def remove_object(self) -> None:
        self.obstacle = None

    def pressing_ticks(self, target: float) -> float:
        """How far (signed shaft ticks) the target lies beyond an object the shaft rests
        against (0 when it does not press)."""
        if self.obstacle is None:
            return 0.0
        at, side = self.obstacle
        beyond = target - at
        if self.position == at and beyond * side < 0:
            return beyond
        return 0.0
