"""A serial chain (the joints from the root to one tip), compiled for the solvers.

Solvers call forward kinematics and the Jacobian thousands of times per second on 3- to
6-vectors. On such small vectors plain Python floats and ``math`` beat numpy by 10-20x (numpy
pays ~1 µs per call whatever the size), so a chain is compiled once into one tuple of numbers
per joint and evaluated in straight-line float code. Rotations about a principal axis (the
common case: servos are mounted square) touch only two columns of the frame, which halves the
work; any other axis takes the general Rodrigues path.

The solvers call ``tip_position``, ``tip_and_axes`` and ``tip_and_jacobian``, which
:mod:`~servokin.kinematics.codegen` generates from the same constants with the zeros and ones
folded away (about 3x faster again); the interpreted ``reference_*`` methods define what they
compute and the tests hold the two equal.

Frames are row-major 3x3 rotations ``r00 .. r22`` and a position ``px, py, pz``; a joint's
frame is ``parent · Trans(origin) · R_fixed · Motion(axis, q)``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

from .codegen import (compile_ccd_sweep, compile_chain, compile_dls_locked_step,
                      compile_dls_search, compile_dls_step, compile_frame_system,
                      compile_jacobian_step,
                      compile_jacobian_stepper, compile_newton_step, compile_pattern_trial,
                      compile_pose_system, compile_position_reader, compile_spd_solve,
                      compile_tip_and_tool)
from .constants import MAX_STEP_RAD, MAX_STEP_REACH_FRACTION, NEAREST_PROBES, RESTART_SEEDS
from .description import IDENTITY, PRISMATIC, Joint, Tip
from .rotations import times as _times_matrix

# Per-joint motion codes.
_ROT_X, _ROT_Y, _ROT_Z, _ROT_GENERAL, _SLIDE = range(5)

_cos = math.cos
_sin = math.sin


def _record(joint: Joint) -> tuple:
    """Flat constants of one joint: (code, sign, ox, oy, oz, fixed rotation or None, kx, ky, kz)."""
    kx, ky, kz = joint.axis
    fixed = None if joint.rotation == IDENTITY else joint.rotation
    if joint.kind == PRISMATIC:
        return (_SLIDE, 1.0, *joint.origin, fixed, kx, ky, kz)
    for code, component in ((_ROT_X, kx), (_ROT_Y, ky), (_ROT_Z, kz)):
        if abs(abs(component) - 1.0) < 1e-15:
            sign = 1.0 if component > 0 else -1.0
            return (code, sign, *joint.origin, fixed, kx, ky, kz)
    return (_ROT_GENERAL, 1.0, *joint.origin, fixed, kx, ky, kz)


def _step(frame: tuple, record: tuple, q: float) -> tuple:
    """The frame of a joint at value ``q`` from its parent's frame (one generic step)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = frame
    code, sign, ox, oy, oz, fixed, kx, ky, kz = record
    px += r00 * ox + r01 * oy + r02 * oz
    py += r10 * ox + r11 * oy + r12 * oz
    pz += r20 * ox + r21 * oy + r22 * oz
    if fixed is not None:
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = _times_matrix(
            (r00, r01, r02, r10, r11, r12, r20, r21, r22), fixed)
    if code == _SLIDE:
        px += (r00 * kx + r01 * ky + r02 * kz) * q
        py += (r10 * kx + r11 * ky + r12 * kz) * q
        pz += (r20 * kx + r21 * ky + r22 * kz) * q
        return (r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz)
    c = _cos(sign * q)
    s = _sin(sign * q)
    if code == _ROT_X:
        r01, r02 = c * r01 + s * r02, c * r02 - s * r01
        r11, r12 = c * r11 + s * r12, c * r12 - s * r11
        r21, r22 = c * r21 + s * r22, c * r22 - s * r21
    elif code == _ROT_Y:
        r00, r02 = c * r00 - s * r02, c * r02 + s * r00
        r10, r12 = c * r10 - s * r12, c * r12 + s * r10
        r20, r22 = c * r20 - s * r22, c * r22 + s * r20
    elif code == _ROT_Z:
        r00, r01 = c * r00 + s * r01, c * r01 - s * r00
        r10, r11 = c * r10 + s * r11, c * r11 - s * r10
        r20, r21 = c * r20 + s * r21, c * r21 - s * r20
    else:
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = _times_rotation(
            (r00, r01, r02, r10, r11, r12, r20, r21, r22), kx, ky, kz, c, s)
    return (r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz)


def _times_rotation(r: tuple, kx: float, ky: float, kz: float, c: float, s: float) -> tuple:
    """r · Rot(k, θ) for a unit axis k, with c = cos θ and s = sin θ (Rodrigues)."""
    t = 1.0 - c
    m00, m01, m02 = t * kx * kx + c, t * kx * ky - s * kz, t * kx * kz + s * ky
    m10, m11, m12 = t * kx * ky + s * kz, t * ky * ky + c, t * ky * kz - s * kx
    m20, m21, m22 = t * kx * kz - s * ky, t * ky * kz + s * kx, t * kz * kz + c
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    return (r00 * m00 + r01 * m10 + r02 * m20, r00 * m01 + r01 * m11 + r02 * m21,
            r00 * m02 + r01 * m12 + r02 * m22,
            r10 * m00 + r11 * m10 + r12 * m20, r10 * m01 + r11 * m11 + r12 * m21,
            r10 * m02 + r11 * m12 + r12 * m22,
            r20 * m00 + r21 * m10 + r22 * m20, r20 * m01 + r21 * m11 + r22 * m21,
            r20 * m02 + r21 * m12 + r22 * m22)


_PRIMES = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37)


def _halton(index: int, base: int) -> float:
    """The index-th element of the van der Corput sequence in ``base`` (in (0, 1))."""
    fraction, value = 1.0, 0.0
    while index > 0:
        fraction /= base
        value += fraction * (index % base)
        index //= base
    return value


BASE_FRAME = IDENTITY + (0.0, 0.0, 0.0)


def _tool_axis(tip: Tip) -> tuple[float, float, float] | None:
    if tip.tool_axis is None:
        return None
    r = tip.rotation
    x, y, z = tip.tool_axis
    return (r[0] * x + r[1] * y + r[2] * z, r[3] * x + r[4] * y + r[5] * z,
            r[6] * x + r[7] * y + r[8] * z)


def _axis_point(joints, tip: Tip) -> tuple:
    """(tool axis in the last joint's frame, the compiled point one unit along it, the
    compiled tip and tool axis) or Nones."""
    axis = _tool_axis(tip)
    if axis is None:
        return None, None, None
    ox, oy, oz = tip.origin
    compiled, _ = compile_chain(joints, (ox + axis[0], oy + axis[1], oz + axis[2]))
    tip_and_tool, _ = compile_tip_and_tool(joints, tip.origin, axis)
    return axis, compiled["tip_position"], tip_and_tool


def joint_frame(parent_frame: tuple, joint: Joint, q: float) -> tuple:
    """The frame (r00..r22, px, py, pz) of ``joint`` at value ``q`` (slow path, for drawing)."""
    return _step(parent_frame, _record(joint), q)


def point_in_frame(frame: tuple, offset: tuple[float, float, float]) -> tuple[float, float, float]:
    r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = frame
    ox, oy, oz = offset
    return (px + r00 * ox + r01 * oy + r02 * oz,
            py + r10 * ox + r11 * oy + r12 * oz,
            pz + r20 * ox + r21 * oy + r22 * oz)


@dataclass(frozen=True)
class PoseCode:
    """A chain's compiled pose-goal functions (see codegen.compile_pose_system,
    compile_spd_solve, compile_newton_step, compile_ccd_sweep and compile_pattern_trial) and,
    as (probes, 3) arrays, the tip and the tool axis of every probe pose, by which pose-goal
    restarts are ranked."""

    pose_system: Callable
    pose_gradient: Callable
    tip_axes_and_tool: Callable
    spd_solve: Callable
    # a whole Newton-type step with the chain's own limits (codegen.compile_newton_step)
    newton_step: Callable
    # q + alpha·b with the same checks, cap and clamp (a gradient step)
    gradient_step: Callable
    # a CCD sweep likewise (codegen.compile_ccd_sweep)
    ccd_sweep: Callable
    # one trial of a CCD pattern move: clamp, tip-inward pass, cost (compile_pattern_trial)
    pattern_trial: Callable
    probe_tips: object
    probe_axes: object
    source: str


@dataclass(frozen=True)
class FrameCode:
    """A chain's compiled full-orientation functions (see codegen.compile_frame_system) and,
    as (probes, 3) and (probes, 9) arrays, the tip and the rotation of every probe pose, by
    which orientation-goal restarts are ranked."""

    tip_frame: Callable
    tip_axes_and_frame: Callable
    frame_system: Callable
    frame_gradient: Callable
    spd_solve: Callable
    newton_step: Callable
    gradient_step: Callable
    probe_tips: object
    probe_rotations: object
    source: str


@dataclass(frozen=True, eq=False)
class Chain:
    """The joints from the root to one tip, compiled.

    ``joint_names`` root first; ``indices`` their positions in the arm's joint order;
    ``lower``/``upper``/``rest`` radians (revolute) or units (prismatic); ``revolute`` a flag per
    joint; ``reach`` an upper bound of the distance from the root joint to the tip; ``step_caps``
    the largest change per iterative step of each joint; ``seeds``
    restart poses spread evenly inside the limits (a Halton sequence: deterministic, so every
    solve of the same target does the same thing); ``probes`` more poses of the same sequence
    (``seeds`` are its first ones), which the nearest-point search ranks by tip distance.
    """

    tip_name: str
    joint_names: tuple[str, ...]
    indices: tuple[int, ...]
    joints: tuple[Joint, ...]
    tip_offset: tuple[float, float, float]
    records: tuple[tuple, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    rest: tuple[float, ...]
    revolute: tuple[bool, ...]
    reach: float
    seeds: tuple[tuple[float, ...], ...]
    probes: tuple[tuple[float, ...], ...]
    # Tip position of every probe pose (seeds first): restarts and the nearest-point search
    # rank poses by tip distance to the target, and the seeds never change.
    probe_tips: tuple[tuple[float, float, float], ...]
    step_caps: tuple[float, ...]
    # The compiled fast paths (see codegen): same results as the reference_* methods.
    tip_position: Callable = field(repr=False)
    tip_and_axes: Callable = field(repr=False)
    tip_and_jacobian: Callable = field(repr=False)
    # The damped-least-squares step unrolled for this chain (see codegen.compile_dls_step):
    # same results as iterative.dls_step, or None where that one takes the locking step.
    dls_step: Callable = field(repr=False)
    # The Jacobian (pseudo-)inverse step unrolled likewise (codegen.compile_jacobian_step):
    # same results as iterative.gradient_step with the jacobian direction, or None where that
    # one goes to numpy's SVD.
    jacobian_step: Callable = field(repr=False)
    source: str = field(repr=False)
    # The tool axis in the last joint's frame (the tip's rotation applied), or None.
    tool_axis: tuple[float, float, float] | None = field(default=None, repr=False)
    # The point one unit along the tool axis from the tip (compiled like tip_position), so
    # that the tool axis is axis_point(q) - tip_position(q) without a slow frame pass.
    axis_point: Callable | None = field(default=None, repr=False)
    # (tx, ty, tz, ax, ay, az): the tip and the unit tool axis in one compiled pass.
    tip_and_tool: Callable | None = field(default=None, repr=False)
    # The tip frame's fixed rotation in the last joint's frame (row-major): its orientation.
    tip_rotation: tuple[float, ...] = field(default=IDENTITY, repr=False)

    @classmethod
    def build(cls, joints: tuple[Joint, ...], indices: tuple[int, ...], tip: Tip) -> Chain:
        records = tuple(_record(j) for j in joints)
        # Reach: the root joint's position is fixed; each later joint (and the tip) sits at a
        # fixed offset from the previous frame, plus a prismatic joint's largest extension.
        reach = 0.0
        for j in joints[1:]:
            reach += math.dist(j.origin, (0.0, 0.0, 0.0))
        for j in joints:
            if j.kind == PRISMATIC:
                reach += max(abs(j.lower), abs(j.upper))
        reach += math.dist(tip.origin, (0.0, 0.0, 0.0))
        lower = tuple(j.lower for j in joints)
        upper = tuple(j.upper for j in joints)
        probes = tuple(tuple(lo + (hi - lo) * _halton(k, _PRIMES[i % len(_PRIMES)])
                             for i, (lo, hi) in enumerate(zip(lower, upper)))
                       for k in range(1, max(RESTART_SEEDS, NEAREST_PROBES) + 1))
        seeds = probes[:RESTART_SEEDS]
        step_caps = tuple(MAX_STEP_RAD if j.revolute else MAX_STEP_REACH_FRACTION * reach
                          for j in joints)
        compiled, source = compile_chain(joints, tip.origin)
        tip_of = compiled["tip_position"]
        probe_tips = tuple(tip_of(pose) for pose in probes)
        dls_step, dls_source = compile_dls_step(lower, upper, step_caps, reach)
        jacobian_step, jacobian_source = compile_jacobian_step(lower, upper, step_caps)
        tool_axis, axis_point, tip_and_tool = _axis_point(joints, tip)
        return cls(tip.name, tuple(j.name for j in joints), indices, joints, tip.origin, records,
                   lower, upper, tuple(j.rest for j in joints),
                   tuple(j.revolute for j in joints), reach, seeds, probes, probe_tips, step_caps,
                   compiled["tip_position"], compiled["tip_and_axes"],
                   compiled["tip_and_jacobian"], dls_step, jacobian_step,
                   "\n".join((source, dls_source, jacobian_source)),
                   tool_axis=tool_axis, axis_point=axis_point, tip_and_tool=tip_and_tool,
                   tip_rotation=tuple(tip.rotation))

    @property
    def size(self) -> int:
        return len(self.records)

    # The position goal's fast paths, compiled on the first search that takes them (many
    # chains never do, and a URDF arm has a chain per link).

    @functools.cached_property
    def dls_locked_step(self) -> Callable:
        """The damped-least-squares step with locking, unrolled for this chain (see
        codegen.compile_dls_locked_step), where ``dls_step`` hands back."""
        step, _ = compile_dls_locked_step(self.lower, self.upper, self.step_caps, self.reach)
        return step

    @functools.cached_property
    def dls_search(self) -> Callable:
        """One search of damped least squares on a position goal, the search driver's loop
        unrolled for this chain (see codegen.compile_dls_search)."""
        search, _ = compile_dls_search(self.joints, self.tip_offset, self.tip_position,
                                       self.dls_locked_step, self.lower, self.upper,
                                       self.step_caps, self.reach)
        return search

    @functools.cached_property
    def jacobian_stepper(self) -> Callable:
        """``jacobian_stepper(gain, slow)``: ``jacobian_step`` on a position goal's state, for
        one search (see codegen.compile_jacobian_stepper)."""
        factory, _ = compile_jacobian_stepper(self.lower, self.upper, self.step_caps)
        return factory

    @functools.cached_property
    def position_reader(self) -> Callable:
        """``position_reader(gx, gy, gz, tol, keep)``: a position goal's evaluate with the
        Jacobian rows, for one search (see codegen.compile_position_reader)."""
        factory, _ = compile_position_reader(self.joints, self.tip_offset, self.tip_position)
        return factory

    @functools.cached_property
    def axes_reader(self) -> Callable:
        """The same with the tip and the joint axes instead of the Jacobian (for CCD)."""
        factory, _ = compile_position_reader(self.joints, self.tip_offset, self.tip_position,
                                             True)
        return factory

    @functools.cached_property
    def pose_code(self) -> PoseCode | None:
        """The pose-goal fast paths, compiled on the first pose solve (most chains never
        take one); None for a tip without a tool axis."""
        if self.tool_axis is None:
            return None
        functions, source = compile_pose_system(self.joints, self.tip_offset, self.tool_axis)
        import numpy as np                  # only here: the FK paths stay numpy-free

        tip_and_tool = self.tip_and_tool    # compiled with the tool axis
        assert tip_and_tool is not None
        tools = [tip_and_tool(pose) for pose in self.probes]
        newton_step, gradient_step, newton_source = compile_newton_step(
            self.lower, self.upper, self.revolute, MAX_STEP_RAD)
        ccd_sweep, ccd_source = compile_ccd_sweep(self.lower, self.upper, self.revolute)
        pattern_trial, trial_source = compile_pattern_trial(
            self.joints, self.tip_offset, self.tool_axis, self.lower, self.upper)
        return PoseCode(functions["pose_system"], functions["pose_gradient"],
                        functions["tip_axes_and_tool"], compile_spd_solve(self.size),
                        newton_step, gradient_step, ccd_sweep, pattern_trial,
                        np.array([t[:3] for t in tools]), np.array([t[3:] for t in tools]),
                        "\n".join((source, newton_source, ccd_source, trial_source)))

    @functools.cached_property
    def frame_code(self) -> FrameCode:
        """The full-orientation fast paths, compiled on the first solve with an orientation
        goal (every tip has a frame, so every chain can take one)."""
        functions, source = compile_frame_system(self.joints, self.tip_offset,
                                                 self.tip_rotation)
        import numpy as np                  # only here: the FK paths stay numpy-free

        frames = [functions["tip_frame"](pose) for pose in self.probes]
        newton_step, gradient_step, newton_source = compile_newton_step(
            self.lower, self.upper, self.revolute, MAX_STEP_RAD)
        return FrameCode(functions["tip_frame"], functions["tip_axes_and_frame"],
                         functions["frame_system"], functions["frame_gradient"],
                         compile_spd_solve(self.size), newton_step, gradient_step,
                         np.array([f[:3] for f in frames]), np.array([f[3:] for f in frames]),
                         "\n".join((source, newton_source)))

    def reference_tip_frame(self, q) -> tuple[float, ...]:
        """(tx, ty, tz, r00, ..., r22): the tip and its orientation in the base frame (the
        slow frame pass). The reference for ``frame_code.tip_frame``."""
        frame = self.frames(q)[-1]
        rotation = _times_matrix(frame[:9], self.tip_rotation)
        return (*point_in_frame(frame, self.tip_offset), *rotation)

    def __len__(self) -> int:
        return len(self.records)

    def __iter__(self):
        """The joint names, root first (``list(arm.chain())``)."""
        return iter(self.joint_names)

    def root_position(self) -> tuple[float, float, float]:
        """Where the first joint sits (it does not move with any joint of the chain)."""
        return self._root_position

    @functools.cached_property
    def _root_position(self) -> tuple[float, float, float]:
        # every pitch goal asks for it (approach_from_pitch): worked out once
        return point_in_frame(BASE_FRAME, self.records[0][2:5])

    def clamp(self, q) -> list[float]:
        return [lo if v < lo else hi if v > hi else v
                for v, lo, hi in zip(q, self.lower, self.upper)]

    # -- forward kinematics -------------------------------------------------------------------

    def frames(self, q) -> list[tuple]:
        """Every joint's frame, root first (slow path)."""
        frame = BASE_FRAME
        out = []
        for record, value in zip(self.records, q):
            frame = _step(frame, record, value)
            out.append(frame)
        return out

    def reference_tip_position(self, q) -> tuple[float, float, float]:
        """Tip position only. The reference for ``tip_position``: the tip of
        :meth:`reference_tip_and_axes` (the same arithmetic; the tests and the generated code
        need no second interpreted copy of it)."""
        return self.reference_tip_and_axes(q)[0]

    def reference_tip_and_axes(self, q):
        """Tip position and, per joint, (wx, wy, wz, px, py, pz, revolute): world axis, point.

        Everything the Jacobian and CCD need from one pass along the chain. The reference for
        ``tip_and_axes``.
        """
        # Locals, not globals, in the per-joint loop.
        rot_x, rot_y, rot_z, slide, cos, sin = _ROT_X, _ROT_Y, _ROT_Z, _SLIDE, _cos, _sin
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = IDENTITY
        px = py = pz = 0.0
        axes = []
        append = axes.append
        for (code, sign, ox, oy, oz, fixed, kx, ky, kz), value in zip(self.records, q):
            px += r00 * ox + r01 * oy + r02 * oz
            py += r10 * ox + r11 * oy + r12 * oz
            pz += r20 * ox + r21 * oy + r22 * oz
            if fixed is not None:
                r00, r01, r02, r10, r11, r12, r20, r21, r22 = _times_matrix(
                    (r00, r01, r02, r10, r11, r12, r20, r21, r22), fixed)
            if code == rot_x:
                append((sign * r00, sign * r10, sign * r20, px, py, pz, True))
                c = cos(sign * value)
                s = sin(sign * value)
                r01, r02 = c * r01 + s * r02, c * r02 - s * r01
                r11, r12 = c * r11 + s * r12, c * r12 - s * r11
                r21, r22 = c * r21 + s * r22, c * r22 - s * r21
            elif code == rot_y:
                append((sign * r01, sign * r11, sign * r21, px, py, pz, True))
                c = cos(sign * value)
                s = sin(sign * value)
                r00, r02 = c * r00 - s * r02, c * r02 + s * r00
                r10, r12 = c * r10 - s * r12, c * r12 + s * r10
                r20, r22 = c * r20 - s * r22, c * r22 + s * r20
            elif code == rot_z:
                append((sign * r02, sign * r12, sign * r22, px, py, pz, True))
                c = cos(sign * value)
                s = sin(sign * value)
                r00, r01 = c * r00 + s * r01, c * r01 - s * r00
                r10, r11 = c * r10 + s * r11, c * r11 - s * r10
                r20, r21 = c * r20 + s * r21, c * r21 - s * r20
            else:
                wx = r00 * kx + r01 * ky + r02 * kz
                wy = r10 * kx + r11 * ky + r12 * kz
                wz = r20 * kx + r21 * ky + r22 * kz
                if code == slide:
                    append((wx, wy, wz, px, py, pz, False))
                    px += wx * value
                    py += wy * value
                    pz += wz * value
                else:
                    append((wx, wy, wz, px, py, pz, True))
                    r00, r01, r02, r10, r11, r12, r20, r21, r22 = _times_rotation(
                        (r00, r01, r02, r10, r11, r12, r20, r21, r22), kx, ky, kz,
                        cos(value), sin(value))
        ox, oy, oz = self.tip_offset
        return ((px + r00 * ox + r01 * oy + r02 * oz,
                 py + r10 * ox + r11 * oy + r12 * oz,
                 pz + r20 * ox + r21 * oy + r22 * oz), axes)

    def reference_tip_and_jacobian(self, q):
        """Tip position and the geometric position Jacobian as three rows (jx, jy, jz).

        Column i is w_i × (tip − p_i) for a revolute joint and w_i for a prismatic one. The
        reference for ``tip_and_jacobian``.
        """
        (tx, ty, tz), axes = self.reference_tip_and_axes(q)
        jx = []
        jy = []
        jz = []
        for wx, wy, wz, px, py, pz, revolute in axes:
            if revolute:
                dx = tx - px
                dy = ty - py
                dz = tz - pz
                jx.append(wy * dz - wz * dy)
                jy.append(wz * dx - wx * dz)
                jz.append(wx * dy - wy * dx)
            else:
                jx.append(wx)
                jy.append(wy)
                jz.append(wz)
        return (tx, ty, tz), jx, jy, jz
