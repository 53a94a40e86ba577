"""What gravity asks of the servos and what they can give: the controller's model of the load.

For a pose of the arm (and a payload at its tip) :class:`LoadModel` gives each joint's
holding torque (:meth:`Arm.gravity_torques <servokin.kinematics.Arm.gravity_torques>`), the
same torque at the servo's shaft (through the joint's direction and gear ratio, in the
direction of increasing ticks), the servo's stall torque at its voltage and the stiffness of
its factory position loop (:mod:`servokin.servos.actuator`). From these:

* the deflection a servo settles at under that load: it reads ``goal - δ`` ticks with
  ``δ = τ / k`` plus its dead band, give or take what its gearbox's friction holds
  (``(f0 + μ|τ|) / k``): what arrival waits for, and what sag compensation adds to a goal;
* whether a move is too heavy: more than :data:`SAFE_TORQUE_SHARE` of a servo's stall torque
  anywhere along it (the overload protections start below the stall torque: Feetech's at
  80 % of it by default);
* a servo's torque from its Present_Load or Present_Current reading, in N·m at the joint and
  as a share of its stall torque (what ``servokin status`` shows).

A joint in percent (a LeRobot gripper) and a servo without actuator figures carry no
prediction (a deflection of 0, no check).
"""

from __future__ import annotations

import math
from typing import Mapping, NamedTuple, Sequence

from ..errors import OverloadError
from ..secondary import spec_of
from ..servos.actuator import default_loop

#: the share of a servo's stall torque a move may ask for
SAFE_TORQUE_SHARE = 0.7
#: how finely a path is sampled for the torque check, degrees of the joint that moves most
CHECK_STEP_DEG = 5.0


class JointDrive(NamedTuple):
    """One joint's servo as the load model sees it: ``ratio`` N·m at the shaft (toward
    increasing ticks) per N·m at the joint (0: no angle to compute with), its stall torque
    (N·m at its nominal voltage), its loop's stiffness (N·m per tick), dead band (ticks) and
    friction (N·m, and per N·m of load); None where the model has no figures."""

    ratio: float
    stall_nm: float | None
    stiffness_nm_per_tick: float | None
    deadband_ticks: float
    friction_nm: float
    friction_per_nm: float


def joint_drive(joint) -> JointDrive:
    """How the servo of calibrated ``joint`` carries its load (see :class:`JointDrive`); a
    joint with a second servo on its shaft (:attr:`~servokin.calibration.JointCalibration.
    secondary`) has both: their stall torques, stiffnesses and friction add up, the load
    shared between them."""
    spec = joint.spec
    ratio = 0.0 if joint.unit == "percent" else (
        joint.direction * spec.ticks_per_rev / (360.0 * joint.ticks_per_deg))
    specs = [spec] if joint.secondary is None else [spec, spec_of(joint.secondary.model)]
    if any(s.actuator is None for s in specs):
        return JointDrive(ratio, None, None, 0.0, 0.0, 0.0)
    stall = stiffness = friction = 0.0
    for servo_spec in specs:
        actuator = servo_spec.actuator
        assert actuator is not None                  # every spec was checked above
        servo_stall = actuator.stall_torque_at(servo_spec.nominal_voltage)
        stall += servo_stall
        stiffness += default_loop(servo_spec).kp * servo_stall
        friction += actuator.friction_nm
    # friction per N·m of load stays the first servo's: each carries its share of the load
    return JointDrive(ratio, stall, stiffness, default_loop(spec).deadband, friction,
                      spec.actuator.friction_per_nm)


class LoadModel:
    """The load of ``arm`` on the servos of ``calibration`` (bound to it); see the module."""

    def __init__(self, arm, calibration) -> None:
        self.arm = arm
        self.calibration = calibration
        self.drives = tuple(joint_drive(j) for j in calibration.joints)
        self.has_masses = bool(getattr(arm, "has_masses", False))

    def joint_torques(self, pose_deg: Sequence[float], payload_kg: float) -> list[float]:
        """Each joint's holding torque at ``pose_deg`` (degrees, arm order), N·m; a percent
        joint is taken at the arm's rest angle."""
        q = []
        for k, (joint, angle) in enumerate(zip(self.calibration.joints, pose_deg)):
            q.append(self.arm.rest_rad[k] if joint.unit == "percent" else math.radians(angle))
        return [float(t) for t in self.arm.gravity_torques(q, payload_kg)]

    def shaft_torques(self, pose_deg: Sequence[float], payload_kg: float) -> list[float]:
        """The torque each servo's shaft holds at ``pose_deg``, N·m toward increasing ticks."""
        torques = self.joint_torques(pose_deg, payload_kg)
        return [t * d.ratio for t, d in zip(torques, self.drives)]

    def deflection(self, pose_deg: Sequence[float], payload_kg: float
                   ) -> tuple[dict[int, float], dict[int, float]]:
        """(how far each servo reads short of its goal at ``pose_deg``, ticks toward
        increasing ticks, by servo id; how far either side of that friction may hold it)."""
        short: dict[int, float] = {}
        spread: dict[int, float] = {}
        for joint, drive, torque in zip(self.calibration.joints, self.drives,
                                        self.shaft_torques(pose_deg, payload_kg)):
            k = drive.stiffness_nm_per_tick
            if not k or drive.ratio == 0.0:
                short[joint.servo_id] = spread[joint.servo_id] = 0.0
                continue
            friction = drive.friction_nm + drive.friction_per_nm * abs(torque)
            sag = torque / k
            short[joint.servo_id] = sag + math.copysign(drive.deadband_ticks, sag) if sag else 0.0
            spread[joint.servo_id] = friction / k + drive.deadband_ticks
        return short, spread

    def check(self, poses_deg: Sequence[Sequence[float]], payload_kg: float,
              start_deg: Sequence[float] | None = None) -> None:
        """Refuse (:class:`~servokin.errors.OverloadError`) a path through ``poses_deg``
        (from ``start_deg``) along which a servo would hold more than
        :data:`SAFE_TORQUE_SHARE` of its stall torque."""
        if not self.has_masses and not payload_kg:
            return
        worst: tuple[float, int, float, float] | None = None   # share, joint, needed, stall
        previous = None if start_deg is None else tuple(start_deg)
        for pose in poses_deg:
            pose = tuple(pose)
            for sample in _between(previous, pose):
                for k, (torque, drive) in enumerate(zip(self.shaft_torques(sample, payload_kg),
                                                         self.drives)):
                    if drive.stall_nm is None or drive.ratio == 0.0:
                        continue
                    share = abs(torque) / drive.stall_nm
                    if worst is None or share > worst[0]:
                        worst = (share, k, abs(torque), drive.stall_nm)
            previous = pose
        if worst is not None and worst[0] > SAFE_TORQUE_SHARE:
            share, k, needed, stall = worst
            joint = self.calibration.joints[k]
            payload = f" with {payload_kg:g} kg at the tip" if payload_kg else ""
            raise OverloadError(
                f"joint {joint.joint} (servo {joint.servo_id}, {joint.model}) would have to "
                f"hold {needed:.2f} N·m{payload}, {share:.0%} of its {stall:.2f} N·m stall "
                f"torque (at most {SAFE_TORQUE_SHARE:.0%} is safe); the arm did not move",
                joint=joint.joint, servo_id=joint.servo_id, torque_nm=needed, stall_nm=stall,
                hint="a lighter payload, or a pose that keeps the load closer to the joint")

    def reading_torque(self, index: int, volts: float, load_pct: float | None = None,
                       current_ma: float | None = None) -> tuple[float, float] | None:
        """(torque at joint ``index``, N·m; share of the servo's stall torque at ``volts``,
        percent) from its Present_Load (``load_pct``, percent of its maximum: Feetech's duty,
        Dynamixel's share of the output at rest) or its Present_Current (mA); None when
        the model has no figures or the joint no angle."""
        joint = self.calibration.joints[index]
        drive = self.drives[index]
        actuator = joint.spec.actuator
        if actuator is None or drive.ratio == 0.0:
            return None
        stall = actuator.stall_torque_at(volts)
        if load_pct is not None:
            share = load_pct / 100.0
        elif current_ma is not None:
            full = actuator.stall_current_at(volts)
            share = current_ma / 1000.0 / full if full else 0.0
        else:
            return None
        return share * stall / drive.ratio, 100.0 * share


def _between(start: tuple | None, end: tuple) -> list[tuple]:
    """Poses from ``start`` (excluded) to ``end`` at most :data:`CHECK_STEP_DEG` apart."""
    if start is None:
        return [end]
    span = max((abs(b - a) for a, b in zip(start, end)), default=0.0)
    steps = max(1, math.ceil(span / CHECK_STEP_DEG))
    return [tuple(a + (b - a) * k / steps for a, b in zip(start, end))
            for k in range(1, steps + 1)]


def by_id(values: Sequence[float], calibration) -> Mapping[int, float]:
    """Joint values (arm order) by servo id."""
    return {j.servo_id: v for j, v in zip(calibration.joints, values)}
