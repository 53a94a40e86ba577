"""What an arm's weight puts on the simulated servos that move it.

:class:`ArmLoad` joins an arm (its masses: :mod:`servokin.kinematics.masses`), its calibration
(which servo drives which joint, and how ticks become angles) and a payload at the default
tip. Attached to the servos of a bus (:meth:`ArmLoad.attach`), it tells each servo's physical
motion (:mod:`.actuation`) the torque its shaft must produce to hold the arm where the servos
are now (:meth:`Arm.gravity_torques <servokin.kinematics.Arm.gravity_torques>` at the present
positions, turned into the shaft's own ticks through the joint's direction and gear ratio),
and where the joint's limits stop it. The servos that carry the arm move in lockstep
(:mod:`.lockstep`): the arm's gravity is worked out once per step for all of them
(:meth:`ArmLoad.shaft_torques`), from one pose.

A joint in percent (a LeRobot gripper) has no angle to put in the kinematics: it is taken at
its rest angle and its servo carries nothing. A servo the calibration does not name carries
nothing either.

:data:`ARMS` names the arms servokin's own openings of ``sim://`` attach (the URL option
``arm=NAME``; :mod:`.port_sim` registers them): the one piece of process-wide state besides
the named buses, kept explicit like them.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Sequence

from ..kinematics.gravity import GravityModel
from .actuation import PhysicalMotion
from .lockstep import Lockstep

__all__ = ["ARMS", "ArmLoad", "ArmRegistry", "LOAD_STEP_TICKS"]

#: the arm's torques are worked out again once a servo has moved this far (ticks) since the
#: last time: over 0.18 degree they change by a fraction of a percent, and a servo standing
#: still under the arm then costs no gravity at all
LOAD_STEP_TICKS = 2.0


class ArmLoad:
    """The gravity of ``arm`` (calibrated by ``calibration``, bound to it) with ``payload_kg``
    at the default tip (None: the arm file's ``payload_kg``), on the servos that drive it."""

    def __init__(self, arm, calibration, payload_kg: float | None = None) -> None:
        self.arm = arm
        self.calibration = calibration.bind(arm)
        self.payload_kg = float(arm.payload_kg if payload_kg is None else payload_kg)
        if not (math.isfinite(self.payload_kg) and self.payload_kg >= 0.0):
            raise ValueError(f"payload {payload_kg!r} kg: expected a mass of 0 kg or more")
        self._gravity = GravityModel(arm.spec)
        self._rest_rad = list(arm.rest_rad)
        self._servos: list[Any] = []
        self._posed: list[Any] = []               # the servos whose position is in the pose
        self._angle_of: list[tuple[Any, int, float, float]] = []   # and how it is read
        self._joint_of: dict[int, int] = {}       # id(servo) -> joint index
        self._factor: dict[int, float] = {}      # id(servo) -> N m at the shaft per N m
        self._stops: dict[int, tuple[float, float]] = {}
        self._at: list[float] | None = None       # the shafts where the torques were worked out
        self._torques: list[float] = [0.0] * len(arm.joint_names)
        #: how many times the arm's gravity has been worked out
        self.evaluations = 0

    @property
    def has_masses(self) -> bool:
        """Whether anything pulls: the arm has masses, or a payload is given."""
        return self.arm.has_masses or self.payload_kg > 0.0

    def attach(self, servos: Iterable[Any]) -> None:
        """Put the load on the servos among ``servos`` that drive a joint of the arm (by id,
        the first servo at an id), and the joint limits as their stops. A joint's second
        servo (the calibration's ``secondary``) is on the same shaft: the two share its load
        evenly (each reads the joint's ticks, mirrored by its Drive Mode)."""
        drives: dict[int, int] = {}              # servo id -> joint index
        servos_on: dict[int, int] = {}           # joint index -> how many servos drive it
        for k, j in enumerate(self.calibration.joints):
            drives.setdefault(j.servo_id, k)
            servos_on[k] = 1
            if j.secondary is not None:
                drives.setdefault(j.secondary.servo_id, k)
                servos_on[k] = 2
        taken: set[int] = set()
        for servo in servos:
            if servo.id in taken:
                continue
            taken.add(servo.id)
            index = drives.get(servo.id)
            if index is None or not hasattr(servo.motion, "load"):
                continue
            joint = self.calibration.joints[index]
            self._servos.append(servo)
            self._joint_of[id(servo)] = index
            servo.motion.load = self
            if joint.unit == "percent":
                self._factor[id(servo)] = 0.0
                continue
            if servo.id == joint.servo_id:
                self._posed.append(servo)
                # JointCalibration.ticks_to_angle, in radians
                self._angle_of.append((servo, index, joint.zero_tick, math.radians(
                    joint.direction / joint.ticks_per_deg)))
            # tau at the shaft (its own count) = tau at the joint * d(joint)/d(shaft), shared
            # among the servos on that shaft
            self._factor[id(servo)] = (joint.direction * servo.spec.ticks_per_rev
                                       / (360.0 * joint.ticks_per_deg) * servo.direction
                                       / servos_on[index])
            lo_deg, hi_deg = self.arm.limits_deg[index]
            ends = [servo.shaft_ticks_for(joint.zero_tick + joint.direction * deg
                                          * joint.ticks_per_deg) for deg in (lo_deg, hi_deg)]
            self._stops[id(servo)] = (min(ends), max(ends))
        self._lockstep()

    def _lockstep(self) -> None:
        """The servos that carry the arm, those of one clock together, move in lockstep
        (a gripper in percent carries nothing and moves on its own)."""
        groups: list[list[Any]] = []
        for servo in self._servos:
            if not self._factor[id(servo)] or not isinstance(servo.motion, PhysicalMotion):
                continue
            for group in groups:
                if group[0].clock == servo.clock:
                    group.append(servo)
                    break
            else:
                groups.append([servo])
        for group in groups:
            Lockstep(group, self)

    def pose_rad(self) -> list[float]:
        """The arm's pose as its servos stand now (radians, arm order)."""
        q = list(self._rest_rad)
        for servo, index, zero_tick, rad_per_tick in self._angle_of:
            q[index] = (servo.present_now() - zero_tick) * rad_per_tick
        return q

    def torque_nm(self, servo) -> float:
        """The torque ``servo``'s shaft must produce to hold the arm now (N m, positive
        toward increasing ticks of its own count)."""
        key = id(servo)
        factor = self._factor.get(key)
        if not factor:
            return 0.0
        self._refresh()
        return self._torques[self._joint_of[key]] * factor

    def shaft_torques(self, servos: Sequence[Any]) -> list[float]:
        """:meth:`torque_nm` of each of ``servos``, all from the one pose the servos stand
        in now (what a step of their lockstep moves them against)."""
        self._refresh()
        torques, joint_of, factor = self._torques, self._joint_of, self._factor
        return [torques[joint_of[id(s)]] * factor[id(s)] if id(s) in factor else 0.0
                for s in servos]

    def _refresh(self) -> None:
        """Work the torques out again when a servo of the pose moved more than
        :data:`LOAD_STEP_TICKS` since they last were."""
        at = self._at
        if at is not None:
            for servo, ticks in zip(self._posed, at):
                if abs(servo.motion.position - ticks) > LOAD_STEP_TICKS:
                    break
            else:
                return
        self._at = [servo.motion.position for servo in self._posed]
        self._torques = self._gravity.torque_list(self.pose_rad(), self.payload_kg)
        self.evaluations += 1

    def stops(self, servo) -> tuple[float, float] | None:
        """Where the joint's limits stop ``servo``'s shaft (its own ticks), or None."""
        return self._stops.get(id(servo))


class ArmRegistry:
    """Name -> the (arm, calibration) a ``sim://`` opening attaches (``arm=NAME``). Kept
    small: an entry is reused for the same arm and calibration, and the oldest is dropped
    past :attr:`SIZE`."""

    SIZE = 32

    def __init__(self) -> None:
        self._entries: dict[str, tuple[Any, Any]] = {}
        self._count = 0

    def register(self, arm, calibration) -> str:
        """The name under which ``arm`` with ``calibration`` is found."""
        for name, (known_arm, known_calibration) in self._entries.items():
            if known_arm is arm and known_calibration is calibration:
                return name
        self._count += 1
        name = f"{getattr(arm, 'name', 'arm')}.{self._count}"
        self._entries[name] = (arm, calibration)
        while len(self._entries) > self.SIZE:
            self._entries.pop(next(iter(self._entries)))
        return name

    def get(self, name: str) -> tuple[Any, Any]:
        try:
            return self._entries[name]
        except KeyError:
            raise KeyError(name) from None

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def reset(self) -> None:
        self._entries.clear()


#: the arms ``sim://?arm=NAME`` finds
ARMS = ArmRegistry()
