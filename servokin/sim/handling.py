"""What moves a simulated servo's shaft from outside: an object in its way (a gripper closing
on something between its jaws) and a hand turning it while its torque is off. Mixed into
:class:`~servokin.sim.servo.SimServo`, as :class:`~servokin.sim.instructions.ServoInstructions`
is."""

from __future__ import annotations

from typing import Any, Callable

from .motion import HandSweep

__all__ = ["ServoHands"]


class ServoHands:
    """Objects and hands on a :class:`~servokin.sim.servo.SimServo` (see the module)."""

    # what the servo provides
    motion: Any
    _direction: int
    _offset: float
    _goal: int
    _target: float
    _clock: Callable[[], float]
    _advance: Callable[[], None]
    shaft_ticks_for: Callable[[float], float]

    @property
    def torque(self) -> bool:
        raise NotImplementedError

    @property
    def id(self) -> int:
        raise NotImplementedError

    def place_object(self, ticks: float) -> None:
        """Put an object at present position ``ticks`` that the shaft cannot pass: it stays on
        the side it is on now (a gripper closing on what lies between its jaws). A servo
        driven against it stops there and presses: its load grows with the distance to its
        goal (as a position controller's effort does), up to the full 100 %."""
        self._advance()
        self.motion.place_object(self.shaft_ticks_for(ticks))

    def remove_object(self) -> None:
        self.motion.remove_object()

    @property
    def object_ticks(self) -> float | None:
        """Where the object is (present-position ticks), or None."""
        obstacle = self.motion.obstacle
        if obstacle is None:
            return None
        return self._direction * obstacle[0] + self._offset

    def set_position(self, ticks: float) -> None:
        """Move the shaft from outside (a hand moving the arm) so that it reads ``ticks``.
        Only with torque off: a servo holding its position does not give way."""
        if self.torque:
            raise RuntimeError(f"servo {self.id}: torque is on, it holds its position")
        self._advance()
        self.motion.put(self.shaft_ticks_for(ticks))
        self._target = self.shaft_ticks_for(self._goal)

    def sweep(self, start_ticks: float, end_ticks: float, seconds: float) -> None:
        """A hand turns the shaft from where it reads ``start_ticks`` to where it reads
        ``end_ticks`` over ``seconds`` (from now, at an even pace); only with torque off, and
        it lets go when the torque comes on."""
        if self.torque:
            raise RuntimeError(f"servo {self.id}: torque is on, it holds its position")
        self._advance()
        start = self.shaft_ticks_for(start_ticks)
        end = start + self._direction * (float(end_ticks) - float(start_ticks))
        now = self._clock()
        self.motion.sweep(HandSweep(now, now + max(0.0, float(seconds)), start, end))
