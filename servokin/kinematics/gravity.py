"""The static torque gravity asks of each joint: what a joint must produce to hold a pose.

For a pose ``q`` the links' centres of mass ``c_i`` (masses ``m_i``, :mod:`.masses`) sit where
forward kinematics puts them, and gravity ``g`` (``STANDARD_GRAVITY`` along the file's down)
pulls on each. The potential energy is ``V(q) = -sum m_i g . c_i(q)``; the torque that holds
the pose is its gradient, ``tau_j = dV/dq_j``: for a revolute joint with unit axis ``a_j``
through ``o_j`` (base frame) ::

    tau_j = -a_j . ((S_j - M_j o_j) x g),   S_j = sum m_i c_i,  M_j = sum m_i

the sums over the masses the joint carries (its subtree); for a prismatic joint
``tau_j = -M_j (a_j . g)``. A mimic joint's torque is passed on to the joint it follows,
times its multiplier (virtual work). This is what pinocchio's ``computeGeneralizedGravity``
computes for the same model (its ``g(q)`` of ``tau = M(q) q'' + C(q, q') q' + g(q)``).

A payload is a point mass at the default tip (the first of the arm's tips).
Lengths are the arm's units, converted to metres; torques are N·m (N for prismatic joints).

:meth:`GravityModel.torques` works in plain floats, in each joint's own frame (gravity
turned into it from the base outward, the first moments carried from the tips inward), with
no rotation matrix composed at run time: a simulated arm asks for its gravity at every step
of its servos, and numpy's cost per call outweighs the arithmetic on a few joints.
:meth:`GravityModel.reference_torques` computes the formula above as it reads, on numpy
arrays in the base frame; the tests hold the two together within 1e-12 N·m.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..errors import InvalidTargetError, KinematicsError
from .description import BASE, PRISMATIC, ArmSpec
from .masses import STANDARD_GRAVITY, metres_per_unit


def _aligning(axis: np.ndarray) -> np.ndarray:
    """A rotation whose third column is the unit vector ``axis`` (it takes z to the axis):
    the identity for z itself, a signed permutation for another coordinate axis."""
    a = np.asarray(axis, dtype=float)
    if a[2] == 1.0:
        return np.eye(3)
    if a[2] == -1.0:
        return np.diag((1.0, -1.0, -1.0))
    helper = np.array((0.0, 0.0, 1.0)) if abs(a[2]) < 0.9 else np.array((1.0, 0.0, 0.0))
    x = np.cross(helper, a)
    x /= np.linalg.norm(x)
    return np.column_stack((x, np.cross(a, x), a))


def _rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    """The rotation by ``angle`` (rad) about the unit vector ``axis`` (Rodrigues)."""
    kx, ky, kz = axis
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return np.array(((t * kx * kx + c, t * kx * ky - s * kz, t * kx * kz + s * ky),
                     (t * kx * ky + s * kz, t * ky * ky + c, t * ky * kz - s * kx),
                     (t * kx * kz - s * ky, t * ky * kz + s * kx, t * kz * kz + c)))


class GravityModel:
    """The masses of one arm description, arranged for :meth:`torques`.

    Parameters
    ----------
    spec : ArmSpec
        The arm (its joints in tree order, its ``inertials``, ``down`` and ``units``).
    """

    def __init__(self, spec: ArmSpec) -> None:
        self.spec = spec
        scale = metres_per_unit(spec.units)
        if scale is None and spec.inertials:
            raise KinematicsError(f"arm {spec.name!r}: its units {spec.units!r} are not a "
                                  "length (m, cm or mm), so its masses give no torque")
        self.metres_per_unit = 1.0 if scale is None else scale
        self.joints = spec.joints
        names = [j.name for j in self.joints]
        self._index = {name: k for k, name in enumerate(names)}
        self._parent = [self._index.get(j.parent, -1) for j in self.joints]
        self._origin = [np.array(j.origin, dtype=float) for j in self.joints]
        self._fixed = [np.array(j.rotation, dtype=float).reshape(3, 3) for j in self.joints]
        self._axis = [np.array(j.axis, dtype=float) for j in self.joints]
        self._prismatic = np.array([j.kind == PRISMATIC for j in self.joints])
        self.driven = [k for k, j in enumerate(self.joints) if j.mimic is None]
        driven_index = {self.joints[k].name: n for n, k in enumerate(self.driven)}
        # value of every joint = multiplier * value of a driven joint + offset
        self._source = []
        for joint in self.joints:
            if joint.mimic is None:
                self._source.append((driven_index[joint.name], 1.0, 0.0))
            else:
                self._source.append((driven_index[joint.mimic.joint], joint.mimic.multiplier,
                                     joint.mimic.offset))
        # ancestors[k]: the joints whose motion moves joint k's frame (k itself included)
        self._ancestors = []
        for k in range(len(self.joints)):
            chain, at = [], k
            while at >= 0:
                chain.append(at)
                at = self._parent[at]
            self._ancestors.append(chain)
        masses = [m for m in spec.inertials if m.mass_kg > 0.0]
        self.mass_kg = np.array([m.mass_kg for m in masses], dtype=float)
        self._mass_parent = [self._index.get(m.parent, -1) if m.parent != BASE else -1
                             for m in masses]
        self._mass_com = [np.array(m.com, dtype=float) for m in masses]
        # carries[j, i]: joint j moves mass i
        self._carries = np.zeros((len(self.joints), len(masses)))
        for i, parent in enumerate(self._mass_parent):
            if parent >= 0:
                for k in self._ancestors[parent]:
                    self._carries[k, i] = 1.0
        tip = spec.tips[0]
        self._tip_parent = self._index.get(tip.parent, -1) if tip.parent != BASE else -1
        self._tip_origin = np.array(tip.origin, dtype=float)
        self.gravity = STANDARD_GRAVITY * np.array(spec.down, dtype=float)
        self._plan, self._tip_aligned = self._float_plan()
        self._order = list(range(len(self.joints) - 1, -1, -1))     # leaves before parents
        gx, gy, gz = (float(v) for v in self.gravity)
        self._gravity_xyz = (gx, gy, gz)

    def _float_plan(self) -> tuple[list[tuple], tuple[float, float, float]]:
        """What :meth:`torque_list` needs, as plain floats, in every joint's *aligned* frame
        (its own frame turned by a fixed ``P`` that takes z to its axis, so that every joint
        turns or slides about its z): per joint the parent, the driven joint's index,
        multiplier and offset, the fixed rotation from the parent's aligned frame (row-major,
        None for the identity), the origin there, whether it slides, and the masses it
        carries itself: their total (kg) and first moment in its aligned frame (kg · arm
        units); and the tip's origin in its parent's aligned frame."""
        align = [_aligning(self._axis[k]) for k in range(len(self.joints))]
        own: dict[int, np.ndarray] = {}
        for parent, com, mass in zip(self._mass_parent, self._mass_com, self.mass_kg):
            if parent >= 0:
                moment = np.concatenate(([mass], mass * (align[parent].T @ com)))
                own[parent] = own.get(parent, np.zeros(4)) + moment
        plan = []
        for k in range(len(self.joints)):
            parent = self._parent[k]
            outer = align[parent] if parent >= 0 else np.eye(3)
            fixed = outer.T @ self._fixed[k] @ align[k]
            rotation = (None if np.array_equal(fixed, np.eye(3)) else
                        tuple(float(v) for v in fixed.ravel()))
            source, multiplier, offset = self._source[k]
            plan.append((parent, source, float(multiplier), float(offset), rotation,
                         *(float(v) for v in outer.T @ self._origin[k]),
                         bool(self._prismatic[k]),
                         *(float(v) for v in own.get(k, np.zeros(4)))))
        tip_parent = self._tip_parent
        tip = align[tip_parent].T @ self._tip_origin if tip_parent >= 0 else self._tip_origin
        return plan, (float(tip[0]), float(tip[1]), float(tip[2]))

    @property
    def has_masses(self) -> bool:
        """Whether any link has a mass (otherwise only a payload gives torques)."""
        return bool(self.mass_kg.size)

    def frames(self, q_rad: Sequence[float]) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """(rotation, position) of every joint's frame in the base frame at the pose
        ``q_rad`` of the driven joints (positions in arm units)."""
        rotations: list[np.ndarray] = []
        positions: list[np.ndarray] = []
        for k, joint in enumerate(self.joints):
            source, multiplier, offset = self._source[k]
            value = multiplier * q_rad[source] + offset
            parent = self._parent[k]
            if parent < 0:
                rotation, position = np.eye(3), self._origin[k].copy()
            else:
                rotation = rotations[parent]
                position = positions[parent] + rotation @ self._origin[k]
            rotation = rotation @ self._fixed[k]
            if self._prismatic[k]:
                position = position + rotation @ self._axis[k] * value
            else:
                rotation = rotation @ _rotation_about(self._axis[k], value)
            rotations.append(rotation)
            positions.append(position)
        return rotations, positions

    def _checked(self, q_rad: Sequence[float], payload_kg: float) -> tuple[list[float], float]:
        q = [float(v) for v in q_rad]
        if len(q) != len(self.driven):
            raise InvalidTargetError(f"{len(q)} joint values given; the arm has "
                                     f"{len(self.driven)} driven joints")
        if not all(math.isfinite(v) for v in q):
            raise InvalidTargetError("joint values must be finite numbers")
        payload = float(payload_kg)
        if not (math.isfinite(payload) and payload >= 0.0):
            raise InvalidTargetError(f"the payload must be a mass of 0 kg or more, not "
                                     f"{payload_kg!r}")
        return q, payload

    def torques(self, q_rad: Sequence[float], payload_kg: float = 0.0) -> np.ndarray:
        """The holding torque of every driven joint at ``q_rad`` with ``payload_kg`` at the
        default tip.

        Parameters
        ----------
        q_rad : sequence of float, shape (driven joints,)
            The pose, radians (a prismatic joint in the arm's units).
        payload_kg : float
            A point mass at the default tip, kg.

        Returns
        -------
        torques : array, shape (driven joints,)
            N·m (N for a prismatic joint).
        """
        return np.array(self.torque_list(q_rad, payload_kg))

    def torque_list(self, q_rad: Sequence[float], payload_kg: float = 0.0) -> list[float]:
        """:meth:`torques` as a list of floats, without numpy (what a simulation step asks
        for). In each joint's aligned frame (see ``_float_plan``): gravity carried outward
        from the base, ``g_j = R_jᵀ g``; the first moment of the masses a joint carries about
        its origin carried inward from the tips, ``h_j``; and ``tau_j = -(h_j x g_j) . z``
        (``-M_j g_j . z`` for a slide), the module's formula turned into the joint's frame."""
        q, payload = self._checked(q_rad, payload_kg)
        out = [0.0] * len(self.driven)
        if not self.has_masses and payload == 0.0:
            return out
        cos, sin = math.cos, math.sin
        plan = self._plan
        n = len(plan)
        gravities: list[tuple[float, float, float]] = [self._gravity_xyz] * n
        turns: list[tuple[float, float]] = [(1.0, 0.0)] * n     # (cos, sin) of a turn
        values = [0.0] * n
        gx, gy, gz = self._gravity_xyz
        for k, (parent, source, multiplier, offset, rotation, _, _, _, slides, _, _, _,
                _) in enumerate(plan):
            value = multiplier * q[source] + offset
            ux, uy, uz = gravities[parent] if parent >= 0 else (gx, gy, gz)
            if rotation is not None:         # Fᵀ u
                f0, f1, f2, f3, f4, f5, f6, f7, f8 = rotation
                ux, uy, uz = (f0 * ux + f3 * uy + f6 * uz, f1 * ux + f4 * uy + f7 * uz,
                              f2 * ux + f5 * uy + f8 * uz)
            if slides:
                values[k] = value
                gravities[k] = (ux, uy, uz)
            else:                            # turned back about z by the joint's angle
                c, s = cos(value), sin(value)
                turns[k] = (c, s)
                gravities[k] = (c * ux + s * uy, c * uy - s * ux, uz)
        carried = [step[9] for step in plan]
        hx = [step[10] for step in plan]
        hy = [step[11] for step in plan]
        hz = [step[12] for step in plan]
        tip = self._tip_parent
        if payload > 0.0 and tip >= 0:
            tx, ty, tz = self._tip_aligned
            carried[tip] += payload
            hx[tip] += payload * tx
            hy[tip] += payload * ty
            hz[tip] += payload * tz
        scale = self.metres_per_unit
        for k in self._order:                # a joint's children before it
            m = carried[k]
            if not m:
                continue
            parent, source, multiplier, _, rotation, ox, oy, oz, slides = plan[k][:9]
            x, y, z = hx[k], hy[k], hz[k]
            ux, uy, uz = gravities[k]
            if slides:
                torque = -m * uz
                z += m * values[k]           # the subtree, moved along z
            else:
                torque = -scale * (x * uy - y * ux)
                c, s = turns[k]
                x, y = c * x - s * y, s * x + c * y
            out[source] += multiplier * torque
            if parent >= 0:                  # about the parent's origin, in its frame
                if rotation is not None:
                    f0, f1, f2, f3, f4, f5, f6, f7, f8 = rotation
                    x, y, z = (f0 * x + f1 * y + f2 * z, f3 * x + f4 * y + f5 * z,
                               f6 * x + f7 * y + f8 * z)
                carried[parent] += m
                hx[parent] += x + m * ox
                hy[parent] += y + m * oy
                hz[parent] += z + m * oz
        return out

    def reference_torques(self, q_rad: Sequence[float], payload_kg: float = 0.0) -> np.ndarray:
        """:meth:`torques` on numpy arrays, as the formula of the module reads (the
        reference the fast one is held to)."""
        q, payload = self._checked(q_rad, payload_kg)
        rotations, positions = self.frames(q)
        masses, carries = self.mass_kg, self._carries
        centres = [positions[p] + rotations[p] @ c if p >= 0 else c
                   for p, c in zip(self._mass_parent, self._mass_com)]
        if payload > 0.0:
            p = self._tip_parent
            tip = positions[p] + rotations[p] @ self._tip_origin if p >= 0 else self._tip_origin
            centres.append(tip)
            masses = np.append(masses, payload)
            column = np.zeros((len(self.joints), 1))
            if p >= 0:
                column[self._ancestors[p], 0] = 1.0
            carries = np.hstack((carries, column))
        n = len(self.joints)
        if not centres:
            return np.zeros(len(self.driven))
        scale = self.metres_per_unit
        weighted = carries @ (masses[:, None] * np.array(centres)) * scale     # S_j, m·kg
        carried = carries @ masses                                              # M_j, kg
        origins = np.array(positions) * scale
        axes = np.array([rotations[k] @ self._axis[k] for k in range(n)])
        lever = weighted - carried[:, None] * origins
        gx, gy, gz = self.gravity
        # lever x g, written out (numpy's cross costs more than the rest for a few joints)
        moment = np.stack((lever[:, 1] * gz - lever[:, 2] * gy,
                           lever[:, 2] * gx - lever[:, 0] * gz,
                           lever[:, 0] * gy - lever[:, 1] * gx), axis=1)
        every = -np.einsum("ij,ij->i", axes, moment)
        slides = self._prismatic
        if slides.any():
            every[slides] = -carried[slides] * (axes[slides] @ self.gravity)
        out = np.zeros(len(self.driven))
        for k, (source, multiplier, _) in enumerate(self._source):
            out[source] += multiplier * every[k]
        return out
