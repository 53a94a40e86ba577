"""The controller's holding and torque: torque on without a jump, off whatever the servos
report, and holding where the arm is (also on the way out). Mixed into
:class:`~servokin.controller.motion.Motion`, whose goals and readings it uses."""

from __future__ import annotations

from typing import Callable, Mapping

from ..calibration import Calibration
from ..errors import CommunicationError, SafetyError
from .link import OUT_OF_RANGE_SLACK_TICKS, Link
from .sag import Sag

__all__ = ["Holding"]


class Holding:
    """Holding and torque of a :class:`~servokin.controller.motion.Motion` (see the module)."""

    # what the motion part provides
    link: Link
    calibration: Calibration
    sag: Sag
    goal_deg: tuple[float, ...] | None
    _goals: dict[int, int] | None
    write_goals: Callable[[Mapping[int, int]], None]
    confirm_goals: Callable[[Mapping[int, int]], bool]
    goal_ticks: Callable[..., dict[int, int]]

    @property
    def settle_ticks(self) -> int:
        raise NotImplementedError

    def confirmed_ticks(self, attempts: int = 3) -> dict[int, int]:
        """Present positions that two readings in a row agree on (within the settle
        tolerance plus what the servo can move between them): what a goal is set to before
        torque goes on or when holding, where one wrong reading (a late reply of an earlier
        request, a misframed Protocol 1.0 packet whose checksum happens to match) would be a
        jump.

        Parameters
        ----------
        attempts : int
            Readings after the first before giving up.

        Returns
        -------
        dict of int to int
            Ticks by servo id; :class:`~servokin.errors.CommunicationError` when the
            readings never agree.
        """
        return self.link.confirmed_ticks(attempts, self.settle_ticks)

    def hold(self) -> None:
        """Stop where the arm is now: goal = the present position (inside the range), as
        two readings in a row agree on it; under a load, the goals that hold it there (the
        last ones, when the joints stand where those hold them)."""
        ticks = self.link.patiently("read Present_Position", self.confirmed_ticks)
        held = self.sag.hold_goals(ticks, self._goals)
        goals = {j.servo_id: min(max(held[j.servo_id], j.min_tick), j.max_tick)
                 for j in self.calibration.joints}
        self.write_goals(goals)
        self.goal_deg = self.calibration.ticks_to_angles(goals)

    def hold_for_exit(self) -> str:
        """Hold where the arm is; when the present position cannot be read (a noisy bus),
        hold the last goal sent instead, which the servos already have: either way the
        state is known. Returns it in words."""
        try:
            self.hold()
            return "holding its position"
        except CommunicationError:
            if self.goal_deg is None:
                raise
        self.write_goals(self.goal_ticks(self.goal_deg))
        return "holding its last goal (its position could not be read)"

    def disable(self) -> None:
        """Torque off on every servo, whatever any of them reports (a hardware fault never
        keeps torque on); each servo is tried even when another one fails, and the first
        failure is raised after all were tried."""
        self.link.set_torque(False)
        self.link.torque_on = False
        self.goal_deg = None

    def enable(self) -> tuple[float, ...]:
        """Torque on without a jump: the goal is set to the present position first (and read
        back: a goal packet lost on the way would make torque-on a jump to the old goal).
        Also the user's answer to servos that lost torque (:attr:`lost_torque`).

        Returns
        -------
        tuple of float
            The goal the servos hold, degrees, arm order.
        """
        link = self.link
        ticks = link.patiently("read Present_Position", self.confirmed_ticks)
        goals = {}
        for joint in self.calibration.joints:
            tick = ticks[joint.servo_id]
            if not (joint.min_tick - OUT_OF_RANGE_SLACK_TICKS <= tick
                    <= joint.max_tick + OUT_OF_RANGE_SLACK_TICKS):
                raise SafetyError(
                    f"joint {joint.joint} (servo {joint.servo_id}) is at tick {tick}, outside "
                    f"its calibrated range {joint.min_tick}..{joint.max_tick}; torque stays off",
                    hint="move the joint back into its range by hand, or recalibrate")
            goals[joint.servo_id] = min(max(tick, joint.min_tick), joint.max_tick)
        # the servos back the software clamp from now on: their own position limits become
        # the calibrated range while their EEPROM can still be written (torque off)
        link.write_position_limits()
        self.write_goals(goals)
        if not self.confirm_goals(goals):
            raise SafetyError("the servos do not hold the goal set to their present position "
                              "(read back); torque stays off",
                              hint="a noisy or loose cable; try again")
        link.set_torque(True)
        link.torque_on = True
        link.lost_torque = ()
        pose = self.calibration.ticks_to_angles(goals)
        self.goal_deg = pose
        return pose
