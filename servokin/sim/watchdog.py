"""The Bus Watchdog of DYNAMIXEL X servos, as one rule of the simulated servo.

ROBOTIS e-Manual, XL430-W250, Control Table, Bus Watchdog (98): 1..127 in units of 20 ms,
0 = off. While Torque Enable (64) is 1, the servo watches the interval between instruction
packets; when none came for that long it stops (here: its goal becomes its present position)
and the item reads -1 (Bus Watchdog Error). The goal items (Goal PWM, Goal Current, Goal
Velocity, Goal Position) then cannot be changed until the host writes 0 to Bus Watchdog.

Where the e-Manual does not say, this simulator chooses: any instruction packet the servo
receives counts as communication (addressed to it or not: it parses them all), and a goal
write refused by a tripped watchdog is answered with Data Range Error.
"""

from __future__ import annotations

UNIT_S = 0.02           # one unit of Bus Watchdog
TRIPPED = -1            # what the item reads once the watchdog has expired
GOAL_ITEMS = frozenset({"Goal_PWM", "Goal_Current", "Goal_Velocity", "Goal_Position"})


class BusWatchdog:
    """The watchdog's state for one servo: its setting (units of 20 ms), when the servo
    last heard an instruction packet, and whether (and when) it expired."""

    def __init__(self, now: float) -> None:
        self.units = 0
        self.last_heard = now
        self.tripped_at: float | None = None

    @property
    def tripped(self) -> bool:
        return self.tripped_at is not None

    def heard(self, now: float) -> None:
        """An instruction packet arrived."""
        self.last_heard = now

    def set_units(self, units: int, now: float) -> None:
        """The host wrote ``units`` to Bus Watchdog (0 clears an expired watchdog)."""
        self.units = int(units)
        self.last_heard = now
        if self.units == 0:
            self.tripped_at = None

    def due(self, torque_on: bool) -> float | None:
        """When the watchdog expires if nothing more is heard (None: it is not watching)."""
        if self.units <= 0 or self.tripped or not torque_on:
            return None
        return self.last_heard + self.units * UNIT_S

    def trip(self, at: float) -> None:
        self.tripped_at = at

    def refuses(self, name: str) -> bool:
        """Whether a write of the item ``name`` is refused now."""
        return self.tripped and name in GOAL_ITEMS
