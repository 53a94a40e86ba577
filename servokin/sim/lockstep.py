"""The servos that carry one arm, moved as the one mechanical system they are.

A simulated servo moves lazily: its shaft is brought up to now when something reads or
writes it (:class:`~servokin.sim.servo.SimServo`). The servos of an arm pull on one another
through its weight (what the shoulder holds depends on where the elbow is), so they cannot
be moved one at a time: each would see the others where they stood when last read, and
each would work out the whole arm's gravity for itself. :class:`Lockstep` moves them
together: whichever of them is brought up to now brings them all, in common steps of
:data:`~servokin.sim.actuation.STEP_S`, and in each step the arm's gravity is worked out
once, from every servo's position at that instant
(:meth:`ArmLoad.shaft_torques <servokin.sim.armload.ArmLoad.shaft_torques>`), before any
of them moves. What a servo reads then no longer depends on the order the host reads them in.

Within a lockstep a shaft the firmware's loop does not drive (torque off, wheel mode) moves
as the ideal one does, over the whole interval at once, before the others' steps. A Bus
Watchdog that expires on the way stops its servo at its own moment: the servos move up to
then, it trips, and they go on.

The servos move by at least :data:`MIN_ADVANCE_S` at a time: the reads and writes of one
packet (nine servos answering a sync read, each noting the packet for its watchdog) come
microseconds apart on the host's clock, and moving the whole arm for each of them would cost
nine times what moving it once does. A read then sees the arm as it stood at most that long
ago, less than one status packet takes on the wire at 1 Mbps (11 bytes, 110 µs); nothing is
lost: the next advance covers the interval.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol, Sequence

from .actuation import STEP_S, PhysicalMotion

if TYPE_CHECKING:
    from .servo import SimServo

__all__ = ["Lockstep", "MIN_ADVANCE_S", "SharedLoad"]

#: the shortest interval (seconds) the servos of a lockstep are moved by (see the module)
MIN_ADVANCE_S = 1e-4


class SharedLoad(Protocol):
    """The load the servos of a lockstep carry together
    (:class:`~servokin.sim.armload.ArmLoad`)."""

    def shaft_torques(self, servos: Sequence[Any]) -> list[float]: ...

    def stops(self, servo: Any) -> tuple[float, float] | None: ...


class Lockstep:
    """``servos`` (physical, on one clock) moving together under ``load``; each servo's
    :attr:`~servokin.sim.servo.SimServo.lockstep` is set to it. They are first brought up to
    now, each on its own, and share their time from then on."""

    def __init__(self, servos: Sequence[SimServo], load: SharedLoad) -> None:
        self.servos = list(servos)
        if not self.servos:
            raise ValueError("a lockstep needs at least one servo")
        motions = []
        for servo in self.servos:
            if not isinstance(servo.motion, PhysicalMotion):
                raise ValueError(f"servo {servo.id}: its motion is not physical")
            motions.append(servo.motion)
        self._motions: list[PhysicalMotion] = motions
        self.load = load
        self._stops = [load.stops(servo) for servo in self.servos]
        self._busy = False
        now = max([self.servos[0].clock()] + [servo.time_s for servo in self.servos])
        for servo in self.servos:
            servo.lockstep = None
            servo.advance_alone(now)
            servo.lockstep = self
        #: the time (the servos' clock, seconds) every shaft has been moved up to
        self.time_s = now

    def advance_to(self, now: float) -> None:
        """Move every servo up to ``now`` (see the module for :data:`MIN_ADVANCE_S`)."""
        if self._busy or now <= self.time_s:
            return           # a servo's own rules asked during a step: it is up to date
        self._busy = True
        try:
            while True:
                first, due = None, now
                for servo in self.servos:
                    at = servo.watchdog_due()
                    if at is not None and at <= due:
                        first, due = servo, at
                if first is None:
                    break
                self._run(due)
                first.trip_watchdog(due)
            if now - self.time_s >= MIN_ADVANCE_S:
                self._run(now)
        finally:
            self._busy = False

    def _run(self, now: float) -> None:
        dt = now - self.time_s
        if dt <= 0.0:
            return
        self.time_s = now
        driven = []
        carriers = []
        for servo, motion, stops in zip(self.servos, self._motions, self._stops):
            servo.moved_to(now)
            mode, torque, target = servo.mode, servo.torque, servo.target_shaft_ticks
            if motion.driven_by_loop(mode, torque):
                driven.append((motion, mode, target, stops))
                carriers.append(servo)
            else:
                motion.advance(dt, now, mode, target, torque)
        if not driven:
            return
        load = self.load
        count = len(driven)
        held = [False] * count       # stood and held in the last step, under held_nm
        held_nm = [0.0] * count
        remaining = dt
        while remaining > 0.0:
            h = STEP_S if remaining > STEP_S else remaining
            remaining -= h
            torques = load.shaft_torques(carriers)
            for i in range(count):
                load_nm = torques[i]
                motion, mode, target, stops = driven[i]
                if held[i] and load_nm == held_nm[i] and motion.profile.position == target:
                    continue     # the same load on a shaft that held, its goal reached
                held[i] = motion.substep(h, now, mode, target, load_nm, stops)
                held_nm[i] = load_nm
            if all(held):
                break        # every shaft stands and friction holds it: nothing changes
        for motion, _, _, _ in driven:
            motion.finish(dt)
