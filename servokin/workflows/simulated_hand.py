"""A simulated hand: moves the simulated servos of a ``mock://`` bus from outside, the way a
person moves a real arm with its torque off.

On ``mock://`` nobody can turn the servos by hand, so the calibration wizard and the recorder
offer this hand instead (``--simulate-hand``). It knows the simulated arm's true geometry (a
:class:`~servokin.calibration.Calibration`: each joint's zero tick, direction and mechanical
range) and moves the shafts with :meth:`SimServo.set_position` at a human pace, in the time of
the clock it is given (a :class:`~servokin.sim.servo.ManualClock` in tests).
"""

from __future__ import annotations

import math
from typing import Callable, Mapping, Sequence

HAND_SPEED_DEG_S = 120.0      # how fast the hand turns a joint
HAND_RATE_HZ = 50.0           # how often it updates the shaft positions while gliding
NUDGE_DEG = 15.0              # how far it turns a joint for the direction check
STOP_MARGIN_TICKS = 8         # a nudge stays this far from a mechanical stop
STOP_DWELL_S = 0.3            # how long the hand lingers at each stop while sweeping


class SimulatedHand:
    """Moves the servos of ``sim_bus`` (a :class:`~servokin.sim.bus.SimBus`) within the true
    ranges of ``truth``; ``clock``/``sleep`` pace the blocking moves."""

    def __init__(self, sim_bus, truth, *, clock: Callable[[], float],
                 sleep: Callable[[float], object], speed_deg_s: float | None = None,
                 rate_hz: float | None = None, dwell_s: float | None = None) -> None:
        self.sim = sim_bus
        self.truth = truth
        self.clock = clock
        self.sleep = sleep
        # The module's constants are read here, not bound as defaults, so that a test of a
        # whole command can make the hand quicker.
        self.speed_deg_s = float(HAND_SPEED_DEG_S if speed_deg_s is None else speed_deg_s)
        self.rate_hz = float(HAND_RATE_HZ if rate_hz is None else rate_hz)
        self.dwell_s = float(STOP_DWELL_S if dwell_s is None else dwell_s)
        self._plan: dict[int, list[tuple[float, float]]] = {}   # id -> [(time, tick), ...]

    # -- the shafts ---------------------------------------------------------------------------

    def position(self, servo_id: int) -> float:
        return self.sim.servo(servo_id).position

    def put(self, ticks: Mapping[int, float]) -> None:
        """Set shaft positions now (servos with torque on refuse, as a held servo would)."""
        for servo_id, tick in ticks.items():
            self.sim.servo(servo_id).set_position(tick)

    def _ticks_per_s(self, joint) -> float:
        return self.speed_deg_s * joint.ticks_per_deg

    # -- blocking moves -----------------------------------------------------------------------

    def glide(self, goals: Mapping[int, float]) -> None:
        """Move every servo in ``goals`` to its tick at the hand's speed, all together; returns
        when they are there."""
        self.start({i: [tick] for i, tick in goals.items()})
        period = 1.0 / self.rate_hz
        while not self.update():
            self.sleep(period)

    def to_zero(self) -> None:
        """The arm to its zero pose (every joint at its true zero tick)."""
        self.glide({j.servo_id: j.zero_tick for j in self.truth.joints})

    def nudge_positive(self, joint_name: str, degrees: float = NUDGE_DEG) -> None:
        """Turn one joint the positive way by ``degrees`` (less near its stop)."""
        joint = self.truth.joint(joint_name)
        now = self.position(joint.servo_id)
        goal = now + joint.direction * degrees * joint.ticks_per_deg
        goal = min(max(goal, joint.min_tick + STOP_MARGIN_TICKS),
                   joint.max_tick - STOP_MARGIN_TICKS)
        if (goal - now) * joint.direction <= 0:
            # At the positive stop already: back off first, then turn positive.
            back = now - 2 * joint.direction * degrees * joint.ticks_per_deg
            back = min(max(back, joint.min_tick), joint.max_tick)
            self.glide({joint.servo_id: back})
            goal = self.position(joint.servo_id) + joint.direction * degrees * joint.ticks_per_deg
        self.glide({joint.servo_id: goal})

    # -- moves that run while someone else samples ---------------------------------------------

    def start(self, waypoints: Mapping[int, Sequence[float]], *, dwell_s: float = 0.0) -> None:
        """Plan a move through ``waypoints`` (ticks, per servo) from where each shaft is now,
        resting ``dwell_s`` at each waypoint but the last (as a hand lingers at a stop);
        :meth:`update` carries it out as the clock runs."""
        now = self.clock()
        self._plan = {}
        for servo_id, ticks in waypoints.items():
            joint = self.truth.by_id(servo_id)
            rate = self._ticks_per_s(joint)
            t, here = now, float(self.position(servo_id))
            plan = [(t, here)]
            for k, tick in enumerate(ticks):
                t += abs(float(tick) - here) / rate
                here = float(tick)
                plan.append((t, here))
                if dwell_s > 0 and k < len(ticks) - 1:
                    t += dwell_s
                    plan.append((t, here))
            self._plan[servo_id] = plan

    def start_sweep(self) -> None:
        """Every joint, together: to one mechanical stop, to the other, back to zero."""
        self.start({j.servo_id: [j.min_tick, j.max_tick, j.zero_tick]
                    for j in self.truth.joints}, dwell_s=self.dwell_s)

    def update(self) -> bool:
        """Put the shafts where the planned move is now; True when it is over."""
        now = self.clock()
        done = True
        ticks = {}
        for servo_id, plan in self._plan.items():
            ticks[servo_id] = _along(plan, now)
            done = done and now >= plan[-1][0]
        self.put(ticks)
        if done:
            self._plan = {}
        return done

    @property
    def busy(self) -> bool:
        return bool(self._plan)

    # -- a gentle swing, for the recorder ---------------------------------------------------------

    def swing_ticks(self, t_s: float, period_s: float = 4.0) -> dict[int, float]:
        """Where a slow swinging motion puts each joint at time ``t_s``: each joint around the
        middle of its true range, a fifth of the range either way, out of phase."""
        out = {}
        for k, joint in enumerate(self.truth.joints):
            middle = (joint.min_tick + joint.max_tick) / 2.0
            amplitude = (joint.max_tick - joint.min_tick) / 5.0
            phase = 2.0 * math.pi * (t_s / period_s) + k * math.pi / 3.0
            out[joint.servo_id] = middle + amplitude * math.sin(phase)
        return out


def _along(plan: list[tuple[float, float]], now: float) -> float:
    if now >= plan[-1][0]:
        return plan[-1][1]
    for (t0, a), (t1, b) in zip(plan, plan[1:]):
        if now <= t1:
            if t1 <= t0:
                return b
            return a + (b - a) * (now - t0) / (t1 - t0)
    return plan[-1][1]
