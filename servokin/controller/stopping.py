"""Stopping: the defined state the arm is left in when the controller lets go of it.

:func:`leave` is what :meth:`ArmController.close <servokin.controller.ArmController.close>`
does before it closes the port: a stream's read collected, the servos' watchdog cleared
(first: an expired one would refuse the goal that holds the arm), then torque off, the last
goal kept, or the arm held where it is; the state comes back in words, as the servos'
Torque_Enable reads afterwards (:func:`as_read`). An e-stop asked by another process
(:mod:`.signals`) makes it torque off (:func:`stop_now` when it comes half-way).
"""

from __future__ import annotations

from ..errors import ServokinError
from .link import Link
from .motion import Motion


def leave(link: Link, motion: Motion, *, torque_off: bool, keep_goal: bool) -> str:
    """Leave the arm in a defined state; the port stays open. Returns the state in words.

    Parameters
    ----------
    link, motion : Link, Motion
        The controller's parts.
    torque_off : bool
        Leave it limp.
    keep_goal : bool
        With torque on, the servos keep the last goal sent instead of holding where they are.

    Returns
    -------
    str
        ``"torque off"``, ``"holding its position"``, ``"holding its last goal"``, ...;
        ``"unknown (...)"`` when the port was lost or the bus failed on the way.
    """
    bus = link.bus
    state = "closed"
    if link.connected and not bus.is_open:
        # the adapter vanished mid-session: not "closed", which read as a chosen state
        return ("unknown (the port was lost: the servos keep the goal and torque they had)"
                if link.torque_on or motion.goal_deg is not None else
                "unknown (the port was lost: the servos had torque off and keep it)")
    watchdog_left = None
    try:
        if link.connected and bus.is_open:
            link.end_stream_read()
            if link.watchdog_ids:
                try:
                    link.disarm_watchdog()
                except ServokinError as error:
                    watchdog_left = error
            if torque_off:
                motion.disable()
                state = "torque off"
            elif link.torque_on and keep_goal and motion.goal_deg is not None:
                state = "holding its last goal"
            elif link.torque_on or link.lost_torque:
                state = motion.hold_for_exit()
            else:
                state = "torque off"
            if link.lost_torque and not torque_off:
                state += (f"; servos {', '.join(map(str, link.lost_torque))} lost torque "
                          "and were left limp")
            if watchdog_left is not None:
                state += (f"; the servos' watchdog is still armed (clearing it failed: "
                          f"{watchdog_left})")
            state = as_read(link, state)
    except ServokinError as error:
        state = f"unknown ({error})"
    return state


def as_read(link: Link, state: str) -> str:
    """``state`` as the servos' Torque_Enable reads now, not as believed: a servo whose
    torque another program (or a fault, a brown-out) turned off while this one held the
    arm is named, and so is one that kept its torque after "torque off"."""
    ids = link.calibration.ids
    try:
        on = {i: link.torque_enabled(i) for i in ids}
    except ServokinError as error:
        return f"{state} (its torque could not be read back: {error})"
    limp = [i for i in ids if not on[i]]
    if state.startswith("torque off"):
        still = [i for i in ids if on[i]]
        if still:
            return (f"{state}, but servo(s) {', '.join(map(str, still))} still have torque "
                    "on (they did not take the torque-off)")
        return state
    lost = set(link.lost_torque)
    limp = [i for i in limp if i not in lost]       # said already
    if not limp:
        return state
    if len(limp) == len(ids):
        return ("torque off on every servo (turned off from outside this program: another "
                "program, a fault or a brown-out; the arm is limp)")
    return (f"{state}, except servo(s) {', '.join(map(str, limp))}: their torque is off "
            "(turned off from outside this program: another program, a fault or a "
            "brown-out)")


def stop_now(link: Link, motion: Motion) -> str:
    """An e-stop that came while the arm was being left otherwise: torque off on every
    servo now. Returns the state in words, as read back."""
    try:
        motion.disable()
    except ServokinError as error:
        return as_read(link, f"torque off asked (emergency stop), but it failed: {error}")
    return as_read(link, "torque off (emergency stop)")


def torque_off_verified(link: Link) -> None:
    """Interrupted while connecting: torque off on the servos whose model the checks
    confirmed so far (never one whose model is not confirmed: its Torque_Enable may be
    elsewhere); a bus that fails too is left as it is."""
    bus = link.bus
    if bus.is_open and link.verified:
        try:
            bus.set_torque(tuple(link.verified), False)
        except ServokinError:
            pass                   # the bus failed too: closing is all that is left
