"""Following a leader arm: the follower (an :class:`~servokin.controller.ArmController`) copies
the joints of a leader arm moved by hand.

Each cycle reads the leader's positions with one sync read, turns them into joint values
through the leader's calibration, matches them to the follower's joints by name, and sends
the follower one goal towards them, no joint moving faster than ``speed_deg_s`` (each step
is the speed times the time since the previous goal, so a late cycle and the quick one that
catches up after it together move no further than the speed allows; values are
the joints' own units: degrees, and LeRobot's 0..100 for a gripper on both sides). The leader's
torque is turned off at the start and stays off. Before the loop the follower moves slowly to
the leader's pose, so that the first goals of the loop are small steps.

Reported: the cycles run and the rate achieved; the lag, the time from the start of a cycle's
leader reading to its follower goal being written (median and worst); the leader readings that
failed (a cycle without a reading sends nothing, and the loop goes on until
``MAX_MISSED_IN_A_ROW`` fail in a row); and, at the end, how far the follower's joints are
from the leader's last pose.

Exits: the loop stops at ``duration_s``, on Ctrl-C/SIGTERM (KeyboardInterrupt) or on a lost
port; the caller closes the follower (holding) and the leader (torque off) either way, with
:meth:`Mirror.close`. Given a ``replug`` callback, a lost port is waited for instead (the
follower through :meth:`ArmController.reconnect`, the leader through
:meth:`Mirror.reconnect_leader`) and the loop goes on from where the follower is then.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass, field
from typing import Callable

from ..calibration import Calibration
from ..controller import describe_offsets, homing_offset_mismatches, until_back
from ..errors import (CommunicationError, HomingOffsetMismatchError, ModelMismatchError,
                      NoReplyError, PortError, UsageError)

DEFAULT_RATE_HZ = 100.0
DEFAULT_SPEED_DEG_S = 180.0     # fast enough to follow a hand, slow enough to soften a jump
START_SPEED_DEG_S = 30.0        # the slow move to the leader's pose before the loop
MAX_MISSED_IN_A_ROW = 10
MAX_STEP_PERIODS = 3            # a late cycle's step covers at most this many periods, and
                                # a loop this far behind starts its schedule afresh


@dataclass
class MirrorReport:
    """What a mirror run did. Rates in Hz, times in milliseconds."""

    joints: tuple[str, ...]
    cycles: int = 0
    duration_s: float = 0.0
    missed: int = 0
    lags_ms: list[float] = field(default_factory=list, repr=False)
    tracking_deg: dict[str, float] = field(default_factory=dict)
    stopped_by: str = "duration"       # duration, interrupted, error
    reconnects: int = 0                # adapters that vanished and were waited for

    @property
    def rate_hz(self) -> float:
        return self.cycles / self.duration_s if self.duration_s > 0 else 0.0

    @property
    def lag_ms(self) -> float | None:
        return statistics.median(self.lags_ms) if self.lags_ms else None

    @property
    def lag_max_ms(self) -> float | None:
        return max(self.lags_ms) if self.lags_ms else None

    def to_json(self) -> dict:
        return {"joints": list(self.joints), "cycles": self.cycles,
                "duration_s": round(self.duration_s, 4), "rate_hz": round(self.rate_hz, 2),
                "lag_ms": None if self.lag_ms is None else round(self.lag_ms, 3),
                "lag_max_ms": None if self.lag_max_ms is None else round(self.lag_max_ms, 3),
                "missed": self.missed, "stopped_by": self.stopped_by,
                "reconnects": self.reconnects,
                "tracking_deg": {k: round(v, 3) for k, v in self.tracking_deg.items()}}


class Mirror:
    """The follower ``controller`` copying the leader on ``leader_bus``: :meth:`start`, then
    :meth:`run`, then :meth:`close` (see the module docstring).

    Parameters
    ----------
    controller : ArmController
        The follower, connected (:func:`servokin.open_arm`).
    leader_bus : Bus
        The leader's bus, open (:func:`servokin.open_bus`); its torque goes off.
    leader_calibration : Calibration
        The leader's servos, bound to the leader's arm; joints match the follower's by name.
    rate_hz : float
        Cycles per second.
    speed_deg_s : float
        The follower's top joint speed, degrees (or percent) per second.
    clock, sleep : callable
        Time and waiting (simulated time in tests).

    Raises
    ------
    UsageError
        A rate or speed that is not a positive number, or no joint name in common.
    """

    def __init__(self, controller, leader_bus, leader_calibration: Calibration, *,
                 rate_hz: float = DEFAULT_RATE_HZ, speed_deg_s: float = DEFAULT_SPEED_DEG_S,
                 clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], object] = time.sleep) -> None:
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise UsageError(f"the rate must be a positive number of Hz, not {rate_hz!r}")
        if not (math.isfinite(speed_deg_s) and speed_deg_s > 0):
            raise UsageError(f"the speed must be a positive number of degrees per second, not {speed_deg_s!r}")
        self.follower = controller
        self.leader = leader_bus
        self.leader_calibration = leader_calibration
        self.rate_hz = float(rate_hz)
        self.speed_deg_s = float(speed_deg_s)
        self.clock = clock
        self.sleep = sleep
        follower_names = controller.calibration.joint_names
        leader_names = leader_calibration.joint_names
        self.shared = tuple(n for n in follower_names if n in leader_names)
        if not self.shared:
            raise UsageError("the leader and the follower have no joint name in common "
                             f"(leader: {', '.join(leader_names)}; follower: "
                             f"{', '.join(follower_names)})")
        self._leader_index = [leader_names.index(n) if n in leader_names else None
                              for n in follower_names]
        self._leader_ids = leader_calibration.ids
        self._last_goal: list[float] | None = None
        self.report = MirrorReport(joints=self.shared)

    # -- the leader -----------------------------------------------------------------------

    def connect_leader(self) -> None:
        """Check the leader's servos (they answer, their offsets are the file's) and turn
        their torque off."""
        calibration = self.leader_calibration
        for joint in calibration.per_servo:        # a joint's second servo too
            info = self.leader.ping(joint.servo_id)
            if info is None:
                raise NoReplyError(servo_id=joint.servo_id, port=self.leader.port,
                                   instruction="ping",
                                   cause=f"no reply from the leader's servo of joint "
                                         f"{joint.joint}")
            if info.model_number != joint.spec.model_number:
                raise ModelMismatchError(
                    f"the leader's servo {joint.servo_id} on {self.leader.port} is "
                    f"{info.model or f'model number {info.model_number}'}, but its "
                    f"calibration says joint {joint.joint} is a {joint.model}")
            self.leader.set_model(joint.servo_id, joint.spec)
        mismatches = homing_offset_mismatches(self.leader, calibration)
        if mismatches:
            raise HomingOffsetMismatchError(
                f"the leader's Homing_Offset is not its calibration's: "
                f"{describe_offsets(mismatches)}", mismatches=mismatches)
        self.leader.set_torque(calibration.servo_ids, False)

    def reconnect_leader(self, *, retry_s: float = 0.5, timeout_s: float | None = None,
                         keep_waiting: Callable[[], bool] = lambda: True) -> None:
        """After the leader's adapter vanished: open its port again once it is back (trying
        every ``retry_s`` until ``timeout_s``, None: for ever, or until ``keep_waiting()``
        says no: then the last :class:`PortError`), check its servos and turn their torque
        off again (:meth:`connect_leader`)."""
        def back() -> None:
            self.leader.reopen()
            self.connect_leader()

        until_back(back, clock=self.clock, sleep=self.sleep, retry_s=retry_s,
                   timeout_s=timeout_s, keep_waiting=keep_waiting)

    def leader_pose(self) -> tuple[float, ...]:
        """The leader's joint values now (its calibration's order)."""
        return self.leader_calibration.ticks_to_angles(self.leader.read_positions(self._leader_ids))

    def _target(self, leader_pose, hold) -> list[float]:
        """The follower's pose for a leader pose: leader values by name; the follower's joints
        the leader lacks keep ``hold``."""
        return [hold[i] if k is None else leader_pose[k] for i, k in enumerate(self._leader_index)]

    # -- running --------------------------------------------------------------------------

    def start(self) -> tuple[float, ...]:
        """Connect the leader and move the follower slowly to its pose; returns that pose."""
        self.connect_leader()
        hold = self.follower.enable()
        target = self._target(self.leader_pose(), hold)
        report = self.follower.move_joints(
            target, speed_deg_s=min(START_SPEED_DEG_S, self.speed_deg_s))
        self._last_goal = list(report.commanded_deg)
        return tuple(target)

    def run(self, duration_s: float | None = None, *,
            replug: Callable[[PortError, str, float | None], None] | None = None
            ) -> MirrorReport:
        """Follow until ``duration_s`` has passed (None: until interrupted). A
        KeyboardInterrupt ends the loop and is raised again after the report is complete.

        A lost port raises :class:`PortError`; with ``replug``, ``replug(error, which,
        time_left_s)`` is called instead (``which``: "leader" or "follower"; the time left of
        ``duration_s``, None without one), which waits for that adapter (or raises), and the
        loop goes on from where the follower is then, its steps limited by the speed from
        there."""
        if self._last_goal is None:
            raise UsageError("the mirror has not started: call start() first")
        report = self.report
        period = 1.0 / self.rate_hz
        missed_in_a_row = 0
        t0 = self.clock()
        last_sent = t0 - period
        next_time = t0
        try:
            while duration_s is None or self.clock() - t0 < duration_s:
                began = self.clock()
                which = "leader"              # whose port a PortError is from
                try:
                    try:
                        pose = self.leader_pose()
                    except PortError:
                        raise
                    except CommunicationError:
                        report.missed += 1
                        missed_in_a_row += 1
                        if missed_in_a_row >= MAX_MISSED_IN_A_ROW:
                            raise
                        pose = None
                    if pose is not None:
                        missed_in_a_row = 0
                        # the step allowed is the speed times the time since the last goal
                        # (at most a few periods): a late cycle moves as far as the speed
                        # allows, never further
                        now = self.clock()
                        elapsed = min(MAX_STEP_PERIODS * period, now - last_sent)
                        last_sent = now
                        which = "follower"
                        self._last_goal = list(self.follower.step_toward(
                            self._target(pose, self._last_goal), self.speed_deg_s * elapsed))
                        report.lags_ms.append((self.clock() - began) * 1000.0)
                except PortError as error:
                    if replug is None:
                        raise
                    self._replugged(replug, error, which, duration_s, t0)
                    last_sent = next_time = self.clock()
                    continue
                report.cycles += 1
                next_time += period
                pause = next_time - self.clock()
                if pause > 0:
                    self.sleep(pause)
                elif pause < -MAX_STEP_PERIODS * period:
                    # far behind (the machine stalled): start the schedule afresh rather
                    # than run a long burst of cycles to catch up
                    next_time = self.clock()
        except KeyboardInterrupt:
            report.stopped_by = "interrupted"
            report.duration_s = self.clock() - t0
            raise
        except BaseException:
            report.stopped_by = "error"
            report.duration_s = self.clock() - t0
            raise
        report.duration_s = self.clock() - t0
        return report

    def _replugged(self, replug, error: PortError, which: str, duration_s: float | None,
                   t0: float) -> None:
        left = None if duration_s is None else duration_s - (self.clock() - t0)
        replug(error, which, left)
        self.report.reconnects += 1
        # the follower holds where it is now (reconnect): its joints the leader lacks too
        self._last_goal = list(self.follower.present_deg())

    def measure_tracking(self) -> dict[str, float]:
        """How far each shared follower joint is from the leader now (absolute, the joints'
        units); stored in the report."""
        leader = self.leader_pose()
        follower = self.follower.present_deg()
        names = self.follower.calibration.joint_names
        gaps = {}
        for i, name in enumerate(names):
            k = self._leader_index[i]
            if k is not None:
                gaps[name] = abs(follower[i] - leader[k])
        self.report.tracking_deg = gaps
        return gaps

    def close(self) -> str:
        """The defined end: the leader's torque off and its port closed; the follower
        holding where it is (its port closed). Returns the follower's state in words."""
        try:
            if self.leader.is_open:
                self.leader.set_torque(self.leader_calibration.servo_ids, False)
        except (CommunicationError, PortError):
            pass                                  # a lost leader port: nothing to switch off
        finally:
            self.leader.close()
        return self.follower.close()
