"""A move that cannot go on: a hardware fault seen at a reading ends it at once, with every
servo that answers held where it is (:func:`stop_if_faulted`), and goals that do not take
say why (:func:`when_unheld`, :func:`why_not_held`, :func:`still_away`). The functions of :class:`~.motion.Motion`
that its methods of the same names call."""

from __future__ import annotations

from typing import TYPE_CHECKING, Mapping

from ..errors import CommunicationError, GoalNotHeldError, RefusedError, ServoHardwareError
from . import settings

if TYPE_CHECKING:
    from .motion import Motion


def when_unheld(motion: "Motion", unheld: Mapping[int, int]) -> tuple[bool, str | None]:
    """After a move's last goal was read back and ``unheld`` (goal ticks by id) are not held:
    (whether the servos' own watchdog had expired: they are held where they stopped and it
    is armed again; why, in words). Raises :class:`~servokin.errors.GoalNotHeldError` when
    the servos tell why (:func:`why_not_held`)."""
    if not unheld:
        return False, None
    if motion.link.recover_watchdog(motion.hold):
        return True, ("the servos' watchdog had expired (this process was silent too long): "
                      "they were held where they stopped")
    return False, why_not_held(motion, unheld)


def why_not_held(motion: "Motion", unheld: Mapping[int, int]) -> str:
    """Why the servos ``unheld`` (goal ticks by id) do not hold their last goal, read
    back after the recovery policy's sendings: what they tell raises
    :class:`~servokin.errors.GoalNotHeldError`; when they tell nothing, the words for
    the report (the goal packets were lost)."""
    reasons = {}
    for joint in motion.calibration.joints:
        if joint.servo_id in unheld:
            why = motion.link.patiently("read why the goal does not take",
                                        lambda: settings.why_goal_not_held(
                                            motion.bus, joint, unheld[joint.servo_id]))
            if why is not None:
                reasons[joint.servo_id] = f"joint {joint.joint} (servo {joint.servo_id}): {why}"
    if reasons:
        raise GoalNotHeldError(
            f"the servos on {motion.bus.port} do not take their goals: "
            f"{'; '.join(reasons.values())}", reasons=reasons,
            hint="clear the cause, then move again")
    ids = ", ".join(str(i) for i in unheld)
    return (f"servo(s) {ids} did not hold the last goal after it was sent "
            f"{1 + motion.link.recovery.goal_confirm_attempts} times (read back): the goal "
            "packets were lost on the way (a noisy or loose cable)")


def still_away(motion: "Motion", ticks: Mapping[int, int], goal_ticks: Mapping[int, int],
               elapsed_s: float) -> str:
    """The joint farthest from its goal when a move gave up, in words."""
    joint = max(motion.calibration.joints,
                key=lambda j: abs(ticks[j.servo_id] - goal_ticks[j.servo_id]))
    off = ticks[joint.servo_id] - goal_ticks[joint.servo_id]
    return (f"joint {joint.joint} (servo {joint.servo_id}) was still {abs(off)} ticks "
            f"({abs(off) / joint.ticks_per_deg:.1f}{'%' if joint.unit == 'percent' else '°'}) "
            f"from its goal after {elapsed_s:.1f} s (blocked, held back, or slower than "
            "planned)")


def stop_if_faulted(motion: "Motion") -> None:
    """End a move at once when a servo's status packets report a hardware fault
    (overload, overheating, voltage: a shutdown cuts its torque) and a read of its
    Hardware_Error_Status confirms it: every servo that still answers is held where it
    is now, and :class:`~servokin.errors.ServoHardwareError` names the faulty joint. A
    fault the second read does not confirm (a stray reply's error byte) is let go."""
    alerted = [i for i in motion.bus.alerted_ids if i in frozenset(motion.calibration.ids)]
    if not alerted:
        return
    found: dict[int, ServoHardwareError] = {}
    for servo_id in alerted:
        try:
            motion.bus.check_healthy(servo_id)
        except ServoHardwareError as error:
            found[servo_id] = error
        except RefusedError:
            raise
        except CommunicationError:
            motion.link.faults_absorbed += 1      # unconfirmed: the next reading asks again
    if found:
        raise _stopped_for(motion, found)


def _stopped_for(motion: "Motion",
                 found: Mapping[int, ServoHardwareError]) -> ServoHardwareError:
    """Hold the arm where it is after ``found`` faults, and the error that says so."""
    try:
        held = hold_where_they_are(motion)
    except CommunicationError as error:
        held = f"holding them failed ({error.cause or error})"
    names = {j.servo_id: j.joint for j in motion.calibration.joints}
    first_id, first = next(iter(found.items()))
    who = "; ".join(f"joint {names[i]} (servo {i}) reports {', '.join(e.faults)}"
                    for i, e in found.items())
    return ServoHardwareError(
        f"{who} on {motion.bus.port}: the move was stopped at once; {held}",
        servo_id=first_id, faults=first.faults, hint=first.hint, remedies=first.remedies)


def hold_where_they_are(motion: "Motion") -> str:
    """After a fault: every servo that answers is held where it is now (goal = its
    present position, as two readings agree on it); one that does not answer keeps
    what it has. Returns what was done, in words."""
    link, held, silent = motion.link, {}, []
    for joint in motion.calibration.joints:
        try:
            tick = link.confirmed_ticks_of(joint.servo_id, 3, motion.settle_ticks)
        except CommunicationError:
            silent.append(joint.joint)
            continue
        held[joint.servo_id] = min(max(tick, joint.min_tick), joint.max_tick)
    if held:
        motion.check_goals(held)
        motion.bus.write_goals(held)
    if motion.goal_deg is not None:
        goal = dict(motion.goal_ticks(motion.goal_deg))
        goal.update(held)
        motion.goal_deg = motion.calibration.ticks_to_angles(goal)
    words = "the other joints are held where they were"
    if silent:
        words += f" ({', '.join(silent)} did not answer and keep their last goal)"
    return words
