"""The :class:`Arm`: an arm description with its maths (forward kinematics, Jacobian, workspace).

Joint values are radians for revolute joints and the arm's units for prismatic ones; every
position is in the arm's units, in the base frame of the file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import InvalidTargetError, KinematicsError
from . import nearest
from .armfile import read_arm_spec
from .chain import BASE_FRAME, Chain, joint_frame, point_in_frame
from .checks import check_angles, check_point, check_vector
from .closed import ClosedForm, SphericalWrist, YawPlanarRoll
from .constants import FAR_PROXY_REACH
from .description import BASE, ArmSpec
from .goals.pose import tool_axis as _tool_axis

Point = tuple[float, float, float]


@dataclass(frozen=True)
class ForwardKinematics:
    """Positions for one pose: ``joints`` every joint (for drawing), ``tips`` every end
    effector, ``tip`` the first end effector's position."""

    joints: dict[str, Point]
    tips: dict[str, Point]
    tip: Point


@dataclass(frozen=True)
class Workspace:
    """The shell a tip can reach before joint limits: ``r_min <= |p - center| <= r_max``.

    For a shoulder-elbow chain the bounds are exact (|L1 − L2| and L1 + L2 for the study's
    arm); for other chains ``r_max`` is the sum of the link lengths and ``r_min`` the bound the
    triangle inequality gives, so a point outside is certainly out of reach and a point inside
    may still be out of reach of the limits (``Arm.reachable`` decides that).
    """

    center: Point
    r_min: float
    r_max: float
    exact: bool

    def contains(self, point, slack: float = 0.0) -> bool:
        r = math.dist(point, self.center)
        return self.r_min - slack <= r <= self.r_max + slack


class Arm:
    """An arm: joints in a tree with named tips. Build one with :func:`load_arm`.

    ``joints``/``joint_names`` are the driven joints (a URDF's mimic joints follow them and
    are not among them); ``tips`` the end effectors, the default one first when the file names
    one (``default_tip``); ``tools`` the joints that work a tool (a gripper).

    Parameters
    ----------
    spec : ArmSpec
        A checked description (:func:`~servokin.kinematics.parse_arm`, or what
        :func:`load_arm` reads).

    Attributes
    ----------
    joint_names : tuple of str
        The driven joints, in the file's order: the order of every pose over the whole arm.
    limits_rad, limits_deg : tuple of (lower, upper)
        Per joint (radians or degrees for revolute joints, arm units for prismatic ones).
    rest_rad, rest_deg : tuple of float
        The rest pose.
    units : str
        The length unit of every position.
    tolerance : float
        The default IK tolerance, arm units.
    """

    def __init__(self, spec: ArmSpec) -> None:
        self.spec = spec
        self.name = spec.name
        self.description = spec.description
        self.units = spec.units
        self.tolerance = spec.tolerance
        self.path = spec.path
        self.default_tip = spec.default_tip
        self.tools = spec.tools
        self.joints = tuple(j for j in spec.joints if j.mimic is None)
        self.joint_names = tuple(j.name for j in self.joints)
        self.tips = tuple(t.name for t in spec.tips)
        self.revolute = tuple(j.revolute for j in self.joints)
        self.limits_rad = tuple((j.lower, j.upper) for j in self.joints)
        self.limits_deg = tuple(_to_deg(j.revolute, (j.lower, j.upper)) for j in self.joints)
        self.rest_rad = tuple(j.rest for j in self.joints)
        self.rest_deg = _to_deg(self.revolute, self.rest_rad)

        index = {name: i for i, name in enumerate(self.joint_names)}
        every = {j.name: j for j in spec.joints}
        # Chains are compiled when first asked for (a URDF arm has a tip per link, and
        # compiling all of them would cost every command that loads the arm).
        self._chain_joints: dict[str, tuple] = {}      # tip: (Tip, joint indices)
        self._chains: dict[str, Chain] = {}
        self._closed: dict[str, ClosedForm | None] = {}
        self._workspaces: dict[str, Workspace] = {}
        self._parts: dict[str, tuple[Chain, ClosedForm | None]] = {}
        self._pose_closed: dict[str, YawPlanarRoll | None] = {}    # when first asked
        self._frame_closed: dict[str, SphericalWrist | None] = {}   # likewise
        # Tips without a chain of their own: why not (fixed to the base, behind a mimic joint).
        self._no_chain: dict[str, str] = {}
        for tip in spec.tips:
            names = []
            parent = tip.parent
            while parent != BASE:
                names.append(parent)
                parent = every[parent].parent
            followers = [(n, mimic) for n in names if (mimic := every[n].mimic) is not None]
            if not names:
                self._no_chain[tip.name] = "no joint moves it"
                continue
            empty = [n for n in names if every[n].empty_range is not None]
            if empty:
                self._no_chain[tip.name] = (f"its chain passes through {empty[-1]!r}, which "
                                            f"cannot move ({every[empty[-1]].empty_range})")
                continue
            if followers:
                follower, mimic = followers[-1]
                self._no_chain[tip.name] = (
                    f"its chain passes through {follower!r}, which follows "
                    f"{mimic.joint!r} (a mimic joint); inverse kinematics "
                    "through mimic joints is not supported")
                continue
            self._chain_joints[tip.name] = (tip, tuple(sorted(index[n] for n in names)))
        for name in self.tips[:1] if spec.default_tip is not None else self.tips:
            if name in self._chain_joints:
                self._compile(name)
        first = self.tips[0] if self.tips else None
        #: (tip, chain, closed form or None, workspace) of the tip a solve without ``tip=``
        #: takes, where that is decided without the target (one tip, or a default one) and it
        #: has a chain; else None
        self.default_parts: tuple[str, Chain, ClosedForm | None, Workspace] | None = (
            (first, *self._parts[first], self._workspaces[first])
            if (spec.default_tip is not None or len(self.tips) == 1) and first in self._parts
            else None)
        self._tip_offsets = {t.name: (t.parent, t.origin) for t in spec.tips}
        self._followers = tuple((j.name, mimic, index[mimic.joint]) for j in spec.joints
                                if (mimic := j.mimic) is not None)
        # The arms with narrower limits this one handed out (with_limits), by their limits:
        # a controller asks for the same ones on every move, and building one costs ~10 ms.
        self._narrowed: dict[tuple, Arm] = {}

    def __repr__(self) -> str:
        return (f"Arm({self.name!r}, joints={list(self.joint_names)}, tips={list(self.tips)}, "
                f"units={self.units!r})")

    # -- structure ----------------------------------------------------------------------------

    def _compile(self, name: str) -> Chain:
        """Compile the chain of tip ``name`` (one with joints, and no mimic joint on it)."""
        tip, indices = self._chain_joints[name]
        chain = Chain.build(tuple(self.joints[i] for i in indices), indices, tip)
        closed = ClosedForm.for_chain(chain)
        self._closed[name] = closed
        self._workspaces[name] = _workspace(chain, closed)
        self._parts[name] = (chain, closed)
        self._chains[name] = chain
        return chain

    def _tip_name(self, tip: str | None) -> str:
        """The name of a tip that has a chain, compiled (default: the first tip)."""
        if tip is None:
            tip = self.tips[0]
        if tip in self._chains:
            return tip
        if tip in self._chain_joints:
            self._compile(tip)
            return tip
        if tip in self._no_chain:
            raise KinematicsError(f"arm {self.name!r}: tip {tip!r} cannot be solved for: "
                                  f"{self._no_chain[tip]}")
        raise KinematicsError(f"arm {self.name!r} has no end effector {tip!r}",
                              hint="its end effectors: " + ", ".join(self.tips))

    def has_chain(self, tip: str) -> bool:
        """Whether inverse kinematics can be solved for ``tip`` (some joint moves it, and no
        mimic joint lies on its chain)."""
        return tip in self._chain_joints

    def chain_problem(self, tip: str) -> str | None:
        """Why ``tip`` has no chain to solve for, or None when it has one (or is unknown)."""
        return self._no_chain.get(tip)

    def chain(self, tip: str | None = None) -> Chain:
        """The compiled chain from the root to ``tip`` (default: the first tip)."""
        chain = self._chains.get(self.tips[0] if tip is None else tip)
        return chain if chain is not None else self._chains[self._tip_name(tip)]

    def closed_form(self, tip: str | None = None) -> ClosedForm | None:
        """The closed-form solver for that tip's chain, or None when its geometry has none."""
        return self._closed[self.chain(tip).tip_name]

    def parts(self, tip: str) -> tuple[Chain, ClosedForm | None]:
        """(chain, closed form or None) of a tip, in one look-up (the solver's hot path)."""
        parts = self._parts.get(tip)
        return parts if parts is not None else self._parts[self._tip_name(tip)]

    def pose_closed_form(self, tip: str) -> YawPlanarRoll | None:
        """The closed form for pose goals of a tip's chain (see
        :class:`~servokin.kinematics.closed.YawPlanarRoll`), or None when its geometry has
        none."""
        name = self._tip_name(tip)
        if name not in self._pose_closed:
            self._pose_closed[name] = YawPlanarRoll.for_chain(self._chains[name])
        return self._pose_closed[name]

    def frame_closed_form(self, tip: str) -> SphericalWrist | None:
        """The closed form for full-orientation goals of a tip's chain (a spherical wrist:
        see :class:`~servokin.kinematics.closed.SphericalWrist`), or None when its geometry
        has none."""
        name = self._tip_name(tip)
        if name not in self._frame_closed:
            self._frame_closed[name] = SphericalWrist.for_chain(self._chains[name])
        return self._frame_closed[name]

    def workspace(self, tip: str | None = None) -> Workspace:
        return self._workspaces[self._tip_name(tip)]

    def chain_pose(self, q_rad, tip: str | None = None, what: str = "joint angles") -> tuple:
        """Joint values for a tip's chain, given either for that chain or for every joint."""
        chain = self.chain(tip)
        values = check_vector(q_rad, what)
        if len(values) == chain.size:
            return values
        if len(values) == len(self.joint_names):
            return tuple(values[i] for i in chain.indices)
        raise InvalidTargetError(
            f"{what} must be {chain.size} numbers (for {', '.join(chain.joint_names)})"
            + (f" or {len(self.joint_names)} (every joint)" if len(self.joint_names) != chain.size
               else "") + f", got {len(values)}")

    def with_limits(self, limits) -> "Arm":
        """This arm with each joint's limits narrowed to ``limits`` ∩ its own (the range its
        servos may really go to, e.g. a calibrated range): every solver, workspace test and
        nearest-point search on the result stays inside them.

        Parameters
        ----------
        limits : sequence of (lower, upper), shape (len(joint_names), 2)
            Radians for revolute joints, the arm's units for prismatic ones. None for a
            joint keeps its own limits.

        Returns
        -------
        Arm
            ``self`` when nothing narrows; a rest pose outside the new limits is moved onto
            the nearest one.

        Raises
        ------
        KinematicsError
            Wrong count, a non-finite bound, or limits that do not overlap the joint's own.
        """
        limits = tuple(limits)
        if len(limits) != len(self.joints):
            raise KinematicsError(f"{len(limits)} joint limits given; the arm has "
                                  f"{len(self.joints)} joints ({', '.join(self.joint_names)})")
        narrowed = []
        for joint, bounds in zip(self.joints, limits):
            if bounds is None or joint.empty_range is not None:
                # a joint that cannot move keeps its one value
                narrowed.append((joint.lower, joint.upper))
                continue
            lower, upper = (float(v) for v in bounds)
            if not (math.isfinite(lower) and math.isfinite(upper)):
                raise KinematicsError(f"joint {joint.name}: limits must be finite numbers, not "
                                      f"{bounds!r}")
            lower, upper = max(lower, joint.lower), min(upper, joint.upper)
            if not lower < upper:
                raise KinematicsError(f"joint {joint.name}: the limits {bounds!r} do not "
                                      f"overlap the arm's ({joint.lower:g}, {joint.upper:g})")
            narrowed.append((lower, upper))
        key = tuple(narrowed)
        if all(lo == j.lower and hi == j.upper for (lo, hi), j in zip(key, self.joints)):
            return self
        arm = self._narrowed.get(key)
        if arm is None:
            narrowed_by_name = {j.name: (lo, hi) for j, (lo, hi) in zip(self.joints, key)}
            # every joint of the file, in its order: the driven ones narrowed, the mimic
            # joints (which follow a driven one and have no limits of their own to solve
            # within) kept as they are
            joints = tuple(j if j.name not in narrowed_by_name else
                           replace(j, lower=narrowed_by_name[j.name][0],
                                   upper=narrowed_by_name[j.name][1],
                                   rest=min(max(j.rest, narrowed_by_name[j.name][0]),
                                            narrowed_by_name[j.name][1]))
                           for j in self.spec.joints)
            arm = Arm(replace(self.spec, joints=joints))
            if len(self._narrowed) >= 8:        # a handful of calibrations per arm at most
                self._narrowed.clear()
            self._narrowed[key] = arm
        return arm

    # -- kinematics ---------------------------------------------------------------------------

    def fk(self, q_rad) -> ForwardKinematics:
        """Every joint's and every tip's position for joint values over all ``joint_names``
        (mimic joints follow theirs, and are in ``joints`` too)."""
        frames = self._joint_frames(q_rad)
        joints = {name: (frame[9], frame[10], frame[11]) for name, frame in frames.items()
                  if name != BASE}
        tips = {name: point_in_frame(frames[parent], origin)
                for name, (parent, origin) in self._tip_offsets.items()}
        return ForwardKinematics(joints, tips, tips[self.tips[0]])

    def tip_frames(self, q_rad) -> dict[str, tuple[Point, tuple[float, ...]]]:
        """Every tip's frame for joint values over all ``joint_names``: its position and its
        orientation (a row-major rotation, the tip frame's axes as columns), base frame.

        Parameters
        ----------
        q_rad : sequence of float, shape (len(joint_names),)

        Returns
        -------
        dict
            tip name: ((x, y, z), (r00, ..., r22)).
        """
        frames = self._joint_frames(q_rad)
        out = {}
        for tip in self.spec.tips:
            frame = frames[tip.parent]
            rotation = tuple(sum(frame[3 * i + k] * tip.rotation[3 * k + j] for k in range(3))
                             for i in range(3) for j in range(3))
            out[tip.name] = (point_in_frame(frame, tip.origin), rotation)
        return out

    def _joint_frames(self, q_rad) -> dict[str, tuple]:
        """Every joint's frame (r00..r22, px, py, pz) by name, and the base's."""
        values = check_angles(q_rad, len(self.joint_names))
        if self._followers:
            given = dict(zip(self.joint_names, values))
            for name, mimic, master in self._followers:
                given[name] = mimic.multiplier * values[master] + mimic.offset
            values = tuple(given[j.name] for j in self.spec.joints)
        frames = {BASE: BASE_FRAME}
        for joint, value in zip(self.spec.joints, values):
            frames[joint.name] = joint_frame(frames[joint.parent], joint, value)
        return frames

    def jacobian(self, q_rad, tip: str | None = None) -> np.ndarray:
        """The analytic geometric position Jacobian of a tip's chain.

        Parameters
        ----------
        q_rad : sequence of float, shape (n,) or (len(joint_names),)
            The chain's joint values, or every joint's.

        Returns
        -------
        jacobian : array, shape (3, n)
            d(tip)/d(q) for the chain's joints, root first.
        """
        chain = self.chain(tip)
        _, jx, jy, jz = chain.tip_and_jacobian(self.chain_pose(q_rad, tip))
        return np.array((jx, jy, jz), dtype=float)

    def gravity_torques(self, q_rad, payload_kg: float = 0.0) -> np.ndarray:
        """The torque each joint must produce to hold the pose against gravity (pinocchio's
        ``computeGeneralizedGravity``; see :mod:`~servokin.kinematics.gravity`).

        Parameters
        ----------
        q_rad : sequence of float, shape (len(joint_names),)
            The pose, radians (prismatic joints in the arm's units).
        payload_kg : float
            A mass at the default tip, kg.

        Returns
        -------
        torques : array, shape (len(joint_names),)
            N·m per joint in ``joint_names`` order (N for a prismatic joint); zeros for an arm
            without masses.
        """
        from .gravity import GravityModel

        model = self.__dict__.get("_gravity")
        if model is None:
            model = self.__dict__["_gravity"] = GravityModel(self.spec)
        return model.torques(q_rad, payload_kg)

    @property
    def has_masses(self) -> bool:
        """Whether the arm file gives its links' masses (gravity can then be computed)."""
        return any(m.mass_kg > 0.0 for m in self.spec.inertials)

    @property
    def payload_kg(self) -> float:
        """What the tip carries unless told otherwise (the arm file's ``payload_kg``), kg."""
        return self.spec.payload_kg

    def tool_axis(self, q_rad, tip: str | None = None) -> tuple[float, float, float] | None:
        """The unit tool axis of a tip in the base frame at pose ``q_rad`` (the chain's joint
        values or every joint's), or None when the tip has no tool axis."""
        chain = self.chain(self._tip_name(tip))
        if chain.tool_axis is None:
            return None
        return _tool_axis(chain, self.chain_pose(q_rad, chain.tip_name))

    # -- workspace ----------------------------------------------------------------------------

    def reachable(self, point, tip: str | None = None) -> bool:
        """Whether some pose within the joint limits puts a tip (that one, or any when None)
        within the arm's tolerance of ``point``."""
        point = check_point(point)
        names = self._solvable() if tip is None else (self._tip_name(tip),)
        return any(self._reachable_by(point, name) for name in names)

    def nearest_reachable(self, point, tip: str | None = None) -> Point:
        """The reachable point nearest ``point`` (over every tip when None).

        Exact when the closed form has a solution; otherwise the best of a bounded
        Levenberg-Marquardt minimisation of the distance from several seeds (see
        :mod:`~servokin.kinematics.nearest`), so it is the nearest point found, a local search.
        """
        point = check_point(point)
        names = self._solvable() if tip is None else (self._tip_name(tip),)
        best = min((self.nearest_pose(point, name) for name in names), key=lambda r: r[2])
        return best[1]

    def _solvable(self) -> tuple[str, ...]:
        """Every tip that has a chain, each compiled."""
        return tuple(self._tip_name(name) for name in self.tips if name in self._chain_joints)

    def _reachable_by(self, point: Point, tip: str) -> bool:
        tip = self._tip_name(tip)
        if not self._workspaces[tip].contains(point, self.tolerance):
            return False
        closed = self._closed[tip]
        chain = self._chains[tip]
        if closed is not None and closed.candidates(point, chain.rest):
            return True
        return self.nearest_pose(point, tip)[2] <= self.tolerance

    def nearest_pose(self, point: Point, tip: str, start=None) -> tuple[tuple, Point, float]:
        """(pose, tip position, distance) of the closest pose found to ``point``."""
        tip = self._tip_name(tip)
        chain = self._chains[tip]
        closed = self._closed[tip]
        start = chain.rest if start is None else tuple(start)
        target = point
        point = _near_proxy(point, self._workspaces[tip])
        if point is not target:
            pose, at, _ = self.nearest_pose(point, tip, start)
            return pose, at, math.dist(at, target)
        if closed is not None:
            exact = closed.solve(point, start)
            if exact is not None:
                at = chain.tip_position(exact)
                return exact, at, math.dist(at, point)
        seeds = [start, chain.rest]
        if closed is not None:
            seeds += closed.candidates(point, start, pull=True)
        return nearest.nearest_pose(chain, point, seeds, self.tolerance * 1e-3)


def _near_proxy(point: Point, space: Workspace) -> Point:
    """``point`` itself, or for a point very far out (1e154, where squares overflow) the point
    on the same ray from the workspace centre at FAR_PROXY_REACH reaches: its nearest reachable
    point is the same to about reach / FAR_PROXY_REACH, and the arithmetic stays finite."""
    cx, cy, cz = space.center
    dx, dy, dz = point[0] - cx, point[1] - cy, point[2] - cz
    far = FAR_PROXY_REACH * max(space.r_max, 1e-9)
    scale = max(abs(dx), abs(dy), abs(dz))
    if scale <= far:
        return point
    ux, uy, uz = dx / scale, dy / scale, dz / scale      # no overflow: each in [-1, 1]
    k = far / math.sqrt(ux * ux + uy * uy + uz * uz)
    return (cx + ux * k, cy + uy * k, cz + uz * k)


def _to_deg(revolute, values):
    if isinstance(revolute, bool):
        return tuple(math.degrees(v) if revolute else v for v in values)
    return tuple(math.degrees(v) if r else v for r, v in zip(revolute, values))


def _workspace(chain: Chain, closed: ClosedForm | None) -> Workspace:
    center = chain.root_position()
    if closed is not None:
        return Workspace(center, closed.r_min, closed.r_max, True)
    lengths = [math.dist(j.origin, (0.0, 0.0, 0.0)) for j in chain.joints[1:]]
    lengths.append(math.dist(chain.tip_offset, (0.0, 0.0, 0.0)))
    has_slide = not all(chain.revolute)
    r_min = 0.0 if has_slide else max(0.0, 2.0 * max(lengths) - sum(lengths))
    return Workspace(center, r_min, chain.reach, False)


def load_arm(path: str | Path) -> Arm:
    """Read an arm description (a user file, or a shipped one such as ``thesis-arm.toml``).

    Parameters
    ----------
    path : str or Path
        servokin's TOML, a URDF, or a TOML file naming a URDF; a shipped file by its name.

    Returns
    -------
    Arm

    Raises
    ------
    ConfigError
        Naming the file and the field of any error.
    """
    return Arm(read_arm_spec(path))
