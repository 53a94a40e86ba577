"""Loops that pace themselves: one goal per call, sent at once (a jog, a leader arm followed,
a stream at 100 Hz), each clamped into the calibrated range and within the speed limit for
the time since the previous goal. The goals go out through :class:`~.motion.Motion`, so the
same checks and the same goal mapping apply as to a planned move.

A stream can read the present positions in the same breath: the request goes out right
behind the goal and its reply is collected by the next call (the link keeps the read in
flight), so the caller works out its next goal while the bytes are on the wire.

Every :data:`TORQUE_CHECK_S` or so a stream reads Torque_Enable back: a servo whose torque
went off meanwhile (another program, a fault, a brown-out) would ignore the goals while the
stream believed it followed them; the stream stops there (:class:`~servokin.errors.
SafetyError`, the servos named in :attr:`~.link.Link.lost_torque`), and nothing turns the
torque on again by itself.
"""

from __future__ import annotations

from typing import Sequence

from ..errors import CommunicationError, RefusedError, SafetyError
from .motion import Motion, check_speed
from .reports import StreamStep

TORQUE_CHECK_S = 0.5      # how often a stream reads the torque back (controller's clock)


class Streamer:
    """Goals one call at a time over ``motion`` (its link, its goals, its observers)."""

    def __init__(self, motion: Motion) -> None:
        self.motion = motion
        self.link = motion.link
        self._last_stream_s: float | None = None     # when stream_goal last sent a goal
        self._read_goal: tuple[float, ...] | None = None   # the goal a stream read follows
        self._torque_checked_s: float | None = None  # when the torque was last read back

    def watch_torque(self, now: float) -> None:
        """Every :data:`TORQUE_CHECK_S` while the torque is believed on: read Torque_Enable
        back, and stop the stream (SafetyError, :attr:`lost_torque` set) when some servo's
        torque went off. A read that fails is tried at the next goal."""
        link = self.link
        if not link.torque_on:
            self._torque_checked_s = None
            return
        last = self._torque_checked_s
        if last is None:
            self._torque_checked_s = now
            return
        if now - last < TORQUE_CHECK_S:
            return
        link.end_stream_read()
        try:
            enabled = link.bus.sync_read("Torque_Enable", link.calibration.ids)
        except RefusedError:
            raise
        except CommunicationError:
            link.faults_absorbed += 1
            return
        self._torque_checked_s = now
        off = tuple(i for i, value in enabled.items() if value != 1)
        if off:
            link.lost_torque = off
            link.torque_on = False
            ids = ", ".join(map(str, off))
            raise SafetyError(
                f"the torque of servo(s) {ids} on {link.bus.port} went off while the stream "
                "ran (another program, a fault or a brown-out): the stream stopped; those "
                "servos are limp", hint="turn torque on again once the arm is safe")

    def step_toward(self, angles_deg: Sequence[float], max_step_deg: float) -> tuple[float, ...]:
        """One goal on the way to ``angles_deg`` (clamped into each joint's range), no joint
        more than ``max_step_deg`` from the last goal, written at once without waiting or
        reading: for loops that pace themselves (a leader arm followed), called once per
        cycle with speed x period. Torque must be on (:meth:`enable`).

        Parameters
        ----------
        angles_deg : sequence of float
            Where to go, one angle per joint in degrees, arm order.
        max_step_deg : float
            The largest step any joint may take from the last goal, degrees.

        Returns
        -------
        tuple of float
            The goal written, degrees, arm order.
        """
        motion = self.motion
        self.link.refuse_if_torque_lost()
        self.watch_torque(self.link.clock())
        if not self.link.torque_on or motion.goal_deg is None:
            raise SafetyError("step_toward needs the torque on and a goal to start from",
                              hint="enable the torque first")
        wanted, _ = motion.clamp(motion.check_angles(angles_deg))
        step = abs(float(max_step_deg))
        pose = tuple(last + max(-step, min(step, want - last))
                     for last, want in zip(motion.goal_deg, wanted))
        motion.write_goals(motion.goal_ticks(pose))
        motion.goal_deg = pose
        return pose

    def stream_goal(self, angles_deg: Sequence[float], *, speed_deg_s: float | None = None,
                    read: bool = False) -> tuple[float, ...] | StreamStep:
        """Send one goal of a stream at once, without interpolation, read-back or waiting:
        the caller paces the stream (e.g. 100 Hz). The goal is clamped into each joint's
        range, and the step from the previous goal to at most what ``speed_deg_s`` allows in
        the time since it (one control period for the first goal, at most three after a
        stall: the servo then catches up over a few goals), so no joint moves faster than
        that. A goal that failed to go out is counted in :attr:`faults_absorbed`: the next
        one supersedes it. Torque goes on first when it is off.

        With ``read``, the request for the present positions goes out right behind the goal
        and the call returns without waiting for the reply: the caller works out its next
        goal while the bytes are on the wire, and the next call (or :meth:`stream_collect`)
        collects them before it sends anything. Any other call that talks to the servos
        collects a read still in flight first.

        Parameters
        ----------
        angles_deg : sequence of float
            The goal, one angle per joint in degrees, arm order.
        speed_deg_s : float, optional
            The fastest any joint may go toward it, degrees per second (default the
            controller's).
        read : bool
            Send the present-position request behind the goal (see above).

        Returns
        -------
        tuple of float, or StreamStep with ``read``
            The goal sent (degrees), and with ``read`` the pose read after the previous goal
            (None on the first call of a stream, or when that read failed).
        """
        motion, link = self.motion, self.link
        requested = motion.check_angles(angles_deg)
        speed = motion.speed_deg_s if speed_deg_s is None else check_speed(speed_deg_s)
        goal, _ = motion.clamp(requested)
        link.refuse_if_torque_lost()
        now = link.clock()
        # Worked out before the read in flight is collected, so that the next request follows
        # its reply at once; not when the torque or the watchdog needs the bus first.
        step = (self._step(goal, speed, now)
                if link.torque_on and not link.watchdog_due(self._last_stream_s, now) else None)
        prepared = None if step is None or not read else motion.prepare_goals(step[1])
        read_goal = self._read_goal
        self._read_goal = None
        present = link.stream_collect()
        self.watch_torque(now)
        if step is None:
            if not link.torque_on:
                motion.enable()
                self._last_stream_s = None
            now = link.clock()
            if link.watchdog_due(self._last_stream_s, now):
                # This process was silent about as long as the servos' watchdog: if it
                # expired they stopped and refuse goals; they are held where they stopped,
                # and the stream goes on from there.
                link.recover_watchdog(motion.hold)
            step = self._step(goal, speed, now)
        pose, ticks = step
        motion.send_goals(ticks, prepared)
        if read:
            link.start_stream_read()
            self._read_goal = pose
        motion.goal_deg = pose
        self._last_stream_s = now
        if present is not None and read_goal is not None:
            motion.notify(read_goal, present, None)
        motion.notify(pose, None, None)
        return StreamStep(pose, present) if read else pose

    def _step(self, goal: Sequence[float], speed: float,
              now: float) -> tuple[tuple[float, ...], dict[int, int]]:
        """The stream's next pose toward ``goal`` within the speed limit, and its ticks."""
        last = self.motion.last_goal()
        period = 1.0 / self.link.rate_hz
        since = period if self._last_stream_s is None else min(
            max(0.0, now - self._last_stream_s), 3 * period)
        max_step = speed * since
        pose = tuple(a + max(-max_step, min(max_step, b - a)) for a, b in zip(last, goal))
        return pose, self.motion.goal_ticks(pose)
