"""Opening and closing a gripper (the arm's tool joint) with a force limit.

Closing moves the jaw goal step by step at the controller's speed and reads the servo's load
(Present_Load, or Present_Current as a share of Current_Limit) after every step. When the
load stays at or above ``force_pct`` for ``HOLD_READINGS`` readings in a row, the jaws are on
something: the goal goes back towards where the jaw touched, to where the load first reached
the limit (nearer still when that first load was above it: a position servo presses in
proportion to how far its goal lies beyond the contact), so the servo keeps pressing with
about that force instead of stalling at full torque towards a goal it cannot reach; while the
load read there is still well above the force (the first reading was at the servo's full
scale, which says only that the goal went far past the contact), the goal goes back again. A close that reaches its goal without that load held nothing.

Values are the gripper joint's own: LeRobot's 0..100 (closed..open) for a percent joint, else
degrees; "open" and "close" are the two ends of what the joint may be commanded to (its
limits within its calibrated range), the closed end being the lower one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InvalidTargetError, UsageError

DEFAULT_FORCE_PCT = 40.0
HOLD_READINGS = 3            # readings in a row at the limit: the jaws are on something
SETTLE_READINGS_MAX = 100    # after the last goal: how many readings to wait for the jaw
PRESS_CORRECTIONS = 6        # goals moved back towards the contact while the load is too high
PRESS_TOLERANCE = 1.25       # a press up to this many times the force asked is close enough
GRIPPER_NAME = "gripper"


@dataclass(frozen=True)
class GripReport:
    """What a gripper command did (values in the joint's unit, see :attr:`unit`)."""

    joint: str
    unit: str
    requested: float             # the value asked for
    goal: float                  # the last goal written
    position: float              # where the jaw is now
    holding: bool                # closing stopped on an object (the load held at the limit)
    reached: bool                # the jaw arrived at the value asked for
    load_pct: float | None       # the servo's load after the command (percent of its maximum)
    force_pct: float
    goals_sent: int

    def to_json(self) -> dict:
        return {"joint": self.joint, "unit": self.unit, "requested": self.requested,
                "goal": round(self.goal, 3), "position": round(self.position, 3),
                "holding": self.holding, "reached": self.reached,
                "load_pct": None if self.load_pct is None else round(self.load_pct, 1),
                "force_pct": self.force_pct, "goals_sent": self.goals_sent}


def gripper_joint(calibration, arm=None, name: str | None = None):
    """The joint that is the gripper: ``name``, else the arm's tool joint, else the joint
    named ``gripper``. Raises :class:`UsageError` when there is none."""
    names = calibration.joint_names
    if name is None:
        tools = [n for n in getattr(arm, "tools", ()) or () if n in names]
        name = tools[0] if tools else GRIPPER_NAME
    if name not in names:
        raise UsageError(f"the arm has no joint {name!r} to use as the gripper; its joints are "
                         + ", ".join(names))
    return calibration.joint(name)


def value_for(joint, what: str | float) -> float:
    """The joint value for ``open``, ``close`` or a number (the joint's own unit), inside
    what the joint may be commanded to."""
    lo, hi = joint.angle_range_deg
    if isinstance(what, str):
        word = what.strip().lower()
        if word == "open":
            return hi
        if word in ("close", "closed"):
            return lo
        try:
            what = float(word)
        except ValueError:
            raise UsageError(f"expected open, close or a number, not {what!r}") from None
    value = float(what)
    if not math.isfinite(value):
        raise InvalidTargetError(f"gripper value {what!r} is not a finite number")
    return min(max(value, lo), hi)


def read_load_pct(bus, joint) -> float | None:
    """The servo's load in percent (unsigned): of its stall torque, as ``servokin status``
    shows it (Present_Load, or Present_Current over the stall current at the model's
    voltage); of Current_Limit for a current model without figures; None when the model
    reports none."""
    spec = joint.spec
    if "Present_Load" in spec:
        return abs(spec.register("Present_Load").to_physical(
            bus.read(joint.servo_id, "Present_Load")))
    if "Present_Current" in spec and spec.actuator is not None:
        current_a = spec.register("Present_Current").to_physical(
            bus.read(joint.servo_id, "Present_Current")) / 1000.0
        return 100.0 * abs(current_a) / spec.actuator.stall_current_at(spec.nominal_voltage)
    if "Present_Current" in spec and "Current_Limit" in spec:
        limit = bus.read(joint.servo_id, "Current_Limit")
        current = bus.read(joint.servo_id, "Present_Current")
        return 100.0 * abs(current) / limit if limit else None
    return None


def force_pct_for(joint, torque_nm: float) -> float:
    """The share of its servo's stall torque (percent, at the model's voltage) that holding
    ``torque_nm`` at the gripper joint takes; UsageError for a model without figures."""
    actuator = joint.spec.actuator
    if actuator is None or joint.unit == "percent":
        raise UsageError(f"the force of {joint.joint} can be given in N·m only for a servo "
                         "whose stall torque servokin knows, on a joint in degrees; give it "
                         "in percent")
    ratio = joint.direction * joint.spec.ticks_per_rev / (360.0 * joint.ticks_per_deg)
    stall = actuator.stall_torque_at(joint.spec.nominal_voltage)
    return 100.0 * abs(torque_nm * ratio) / stall


def grip(controller, joint, what: str | float, *, force_pct: float = DEFAULT_FORCE_PCT,
         speed: float | None = None) -> GripReport:
    """Move the gripper to ``what``, stopping on an object when closing (see the module
    docstring). The other joints hold their goals.

    Parameters
    ----------
    controller : ArmController
        A connected arm (:func:`servokin.open_arm`).
    joint : JointCalibration, str or None
        The gripper joint (one of ``controller.calibration.joints``), or its name; None: the
        arm's tool joint, else the joint named ``gripper`` (:func:`gripper_joint`).
    what : {"open", "close"} or float
        Where to: an end of the joint's range, or a value in the joint's unit (LeRobot's
        0..100 for a percent joint, else degrees).
    force_pct : float
        The load, percent of the servo's stall torque (:func:`read_load_pct`; a torque in
        N·m: :func:`force_pct_for`), at which closing stops and holds.
    speed : float, optional
        How fast the jaws move, the joint's unit per second (default: the controller's
        speed).

    Returns
    -------
    GripReport
        Where the jaws are, whether they hold something, the load read at the end.

    Raises
    ------
    UsageError
        No such gripper joint, a word other than open or close, or a force out of range.
    """
    if not (math.isfinite(force_pct) and 0 < force_pct <= 100):
        raise UsageError(f"the force must be above 0 and at most 100 (percent of the servo's "
                         f"maximum load), not {force_pct:g}")
    if joint is None or isinstance(joint, str):
        joint = gripper_joint(controller.calibration, controller.arm, joint)
    target = value_for(joint, what)
    index = controller.calibration.joint_names.index(joint.joint)
    pose = list(controller.enable() if not controller.torque_on else controller.present_deg())
    speed = controller.speed_deg_s if speed is None else float(speed)
    step = speed / controller.rate_hz
    start = pose[index]
    closing = target < start
    goal = start
    first_over: float | None = None
    over = sent = settled = 0
    holding = False
    while True:
        if goal != target:
            goal = target if abs(target - goal) <= step else goal + math.copysign(step, target - goal)
        else:
            settled += 1
        pose[index] = goal
        report = controller.move_joints(pose, wait=False, speed_deg_s=speed)
        sent += 1
        position = report.achieved_deg[index]
        load = read_load_pct(controller.bus, joint) if closing else None
        if load is not None and load >= force_pct:
            over += 1
            if first_over is None:
                first_over, first_load, contact = goal, load, position
            if over >= HOLD_READINGS:
                # A position servo presses in proportion to how far its goal lies past the
                # contact: scale that distance down to the force asked for (a big step may
                # have gone past it at once).
                goal = contact + (first_over - contact) * min(1.0, force_pct / first_load)
                pose[index] = goal
                controller.move_joints(pose, wait=False, speed_deg_s=speed)
                sent += 1
                # A first load at the servo's full scale says only that the goal went far
                # past the contact, not how far: correct by the loads read at the new goals.
                for _ in range(PRESS_CORRECTIONS):
                    load = read_load_pct(controller.bus, joint)
                    if load is None or load <= force_pct * PRESS_TOLERANCE:
                        break
                    goal = contact + (goal - contact) * force_pct / load
                    pose[index] = goal
                    controller.move_joints(pose, wait=False, speed_deg_s=speed)
                    sent += 1
                holding = True
                break
        else:
            over, first_over = 0, None
        arrived = abs(position - target) * joint.ticks_per_deg <= controller.settle_ticks
        if goal == target and (arrived or settled >= SETTLE_READINGS_MAX):
            break
    position = controller.present_deg()[index]
    arrived = abs(position - target) * joint.ticks_per_deg <= controller.settle_ticks
    return GripReport(joint=joint.joint, unit=joint.unit, requested=target, goal=goal,
                      position=position, holding=holding, reached=arrived and not holding,
                      load_pct=read_load_pct(controller.bus, joint), force_pct=force_pct,
                      goals_sent=sent)
