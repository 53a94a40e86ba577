"""The full-orientation closed form of a 6-DOF chain with a spherical wrist (Pieper's
decoupling): see :class:`SphericalWrist`."""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..chain import Chain
from ..description import Tip
from ..goals.frame import FrameGoal, FrameProblem
from ..methods import resolve
from ..rotations import times, transposed
from ..search import Search, search
from ..vec3 import cross, dot, sub
from .shoulder_elbow import ClosedForm

#: How near (relative to the reach) the three wrist axes must pass one point to count as a
#: spherical wrist.
WRIST_POINT_EPS = 1e-9
#: Below this |sin| of the angle between two axes they count as parallel.
PARALLEL_EPS = 1e-9
#: Levenberg-Marquardt steps that polish a candidate that misses by rounding (a wrist near
#: its singular pose, a target on the edge of the shoulder's reach).
POLISH_ITER = 8
#: A candidate within this many tolerances of the goal is polished; worse ones dropped.
CANDIDATE_SCORE = 100.0

_TAU = 2.0 * math.pi
_DLS = resolve("dls")


def _axis_lines(chain: Chain):
    """Per joint at the zero pose: (unit axis, a point on it), base frame."""
    _, axes = chain.tip_and_axes([0.0] * chain.size)
    return [(a[0:3], a[3:6]) for a in axes]


def _meeting_point(a, b, scale: float):
    """The point where two axis lines (axis, point) meet, or None when they are parallel or
    pass each other by more than WRIST_POINT_EPS · scale."""
    (w1, p1), (w2, p2) = a, b
    w12 = dot(w1, w2)
    if 1.0 - w12 * w12 < PARALLEL_EPS ** 2:
        return None
    d = sub(p2, p1)
    t1 = (dot(d, w1) - w12 * dot(d, w2)) / (1.0 - w12 * w12)
    t2 = (w12 * dot(d, w1) - dot(d, w2)) / (1.0 - w12 * w12)
    c1 = tuple(p1[i] + t1 * w1[i] for i in range(3))
    c2 = tuple(p2[i] + t2 * w2[i] for i in range(3))
    if math.dist(c1, c2) > WRIST_POINT_EPS * scale:
        return None
    return tuple((c1[i] + c2[i]) / 2.0 for i in range(3))


def _off_line(point, line) -> float:
    """Distance from ``point`` to the axis line (axis, point on it)."""
    w, p = line
    d = sub(point, p)
    along = dot(d, w)
    return math.sqrt(max(dot(d, d) - along * along, 0.0))


def _turn_angle(axis, u, v) -> float | None:
    """The angle θ with Rot(axis, θ)·u = v for the parts of u and v across the unit ``axis``
    (Paden-Kahan subproblem 1), or None where u has no such part (any angle will do)."""
    kx, ky, kz = axis
    ux, uy, uz = u
    vx, vy, vz = v
    ua = kx * ux + ky * uy + kz * uz
    va = kx * vx + ky * vy + kz * vz
    ux, uy, uz = ux - kx * ua, uy - ky * ua, uz - kz * ua
    vx, vy, vz = vx - kx * va, vy - ky * va, vz - kz * va
    if ux * ux + uy * uy + uz * uz < 1e-20 or vx * vx + vy * vy + vz * vz < 1e-20:
        return None
    return math.atan2(kx * (uy * vz - uz * vy) + ky * (uz * vx - ux * vz)
                      + kz * (ux * vy - uy * vx), ux * vx + uy * vy + uz * vz)


def _two_turns(w1, w2, p, q) -> list[tuple[float | None, float | None]]:
    """(θ1, θ2) with Rot(w1, θ1)·Rot(w2, θ2)·p = q for unit axes through one point
    (Paden-Kahan subproblem 2): up to two, an angle None where it is free."""
    w12 = dot(w1, w2)
    den = 1.0 - w12 * w12
    a = (dot(w1, q) - w12 * dot(w2, p)) / den
    b = (dot(w2, p) - w12 * dot(w1, q)) / den
    n = cross(w1, w2)
    g_sq = (dot(p, p) - a * a - b * b - 2.0 * a * b * w12) / dot(n, n)
    if g_sq < -1e-9:
        return []
    g = math.sqrt(max(g_sq, 0.0))
    out = []
    for sign in ((1.0,) if g < 1e-12 else (1.0, -1.0)):
        z = tuple(a * w1[i] + b * w2[i] + sign * g * n[i] for i in range(3))
        out.append((_turn_angle(w1, z, q), _turn_angle(w2, p, z)))
    return out


def _rotation(axis, angle: float) -> tuple[float, ...]:
    """Row-major Rot(axis, angle) (Rodrigues)."""
    kx, ky, kz = axis
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return (t * kx * kx + c, t * kx * ky - s * kz, t * kx * kz + s * ky,
            t * kx * ky + s * kz, t * ky * ky + c, t * ky * kz - s * kx,
            t * kx * kz - s * ky, t * ky * kz + s * kx, t * kz * kz + c)


def _apply(r, v) -> tuple[float, float, float]:
    return (r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
            r[6] * v[0] + r[7] * v[1] + r[8] * v[2])


def _in_limits(value: float, start: float, lo: float, hi: float) -> float | None:
    """The turn of ``value`` (value + k·2π) within [lo, hi] nearest ``start`` (rounding
    slack put onto the limit), or None."""
    best = None
    base = start + math.remainder(value - start, _TAU)
    for v in (base, base - _TAU, base + _TAU):
        if lo - 1e-9 <= v <= hi + 1e-9:
            v = min(max(v, lo), hi)
            if best is None or abs(v - start) < abs(best - start):
                best = v
    return best


class SphericalWrist:
    """The closed form of a chain of six revolute joints whose last three axes pass through
    one point (the wrist centre) and whose first three have the shoulder-elbow closed form
    (:class:`~servokin.kinematics.closed.ClosedForm`) for that point: Pieper's decoupling.

    The wrist centre does not move with the wrist joints, and the tip sits at a fixed offset
    from it in the tip's own frame, so a goal (p, G) puts the centre at p − G·d. The first
    three joints put it there exactly (up to four branches), and for each the wrist's three
    angles give the orientation: with the product of exponentials of the zero pose,
    E4·E5·E6 = (E1·E2·E3)ᵀ·G·R₀ᵀ, two turns about the first two wrist axes carry the third
    axis where that product does (Paden-Kahan subproblem 2: two branches) and the third turn
    the rest (subproblem 1). A wrist axis with no unique angle (the first and third wrist
    axes in line: the wrist's singular pose) keeps the start pose's angle. Every candidate
    within the limits (turns of 2π taken where the limits allow) is ranked by its distance
    from the start pose, and the nearest that the chain's own forward kinematics puts within
    both tolerances is the answer; where none does the nearest few get a few
    Levenberg-Marquardt steps and count only if they then meet both.
    """

    def __init__(self, chain: Chain, position: ClosedForm, centre, offset, wrist_axes,
                 rest_rotation, arm_rest_rotation) -> None:
        self.chain = chain
        self.position = position           # the first three joints, to the wrist centre
        self.centre = centre               # the wrist centre at the zero pose
        self.offset = offset               # tip − centre, in the tip's frame
        self.wrist_axes = wrist_axes       # the wrist's axes at the zero pose, base frame
        self.rest_rotation = rest_rotation  # the tip's rotation at the zero pose
        self.arm_rest_rotation = arm_rest_rotation   # the third joint's frame at zero
        # a direction across the last wrist axis (the third turn's angle is measured on it)
        w6 = wrist_axes[2]
        across = cross(w6, (1.0, 0.0, 0.0))
        self.across = across if dot(across, across) >= 0.1 else cross(w6, (0.0, 1.0, 0.0))

    @classmethod
    def for_chain(cls, chain: Chain) -> SphericalWrist | None:
        """The closed form of ``chain``, or None when it is not of this kind."""
        if chain.size != 6 or not all(chain.revolute):
            return None
        lines = _axis_lines(chain)
        scale = max(chain.reach, 1e-9)
        centre = _meeting_point(lines[3], lines[4], scale)
        if centre is None or _off_line(centre, lines[5]) > WRIST_POINT_EPS * scale:
            return None
        if abs(dot(lines[4][0], lines[5][0])) > 1.0 - PARALLEL_EPS:
            return None
        zero = [0.0] * 6
        frames = chain.frames(zero)
        third = frames[2]
        rotation3, origin3 = third[:9], third[9:12]
        # the centre in the third joint's frame: fixed to that link
        local = _apply(transposed(rotation3), sub(centre, origin3))
        arm = Chain.build(chain.joints[:3], chain.indices[:3],
                          Tip("wrist centre", chain.joints[2].name, local))
        position = ClosedForm.for_chain(arm)
        if position is None:
            return None
        tip_frame = chain.reference_tip_frame(zero)
        rest_rotation = tip_frame[3:]
        offset = _apply(transposed(rest_rotation), sub(tip_frame[:3], centre))
        return cls(chain, position, centre, offset, tuple(line[0] for line in lines[3:]),
                   rest_rotation, rotation3)

    def candidates(self, goal: FrameGoal, start: Sequence[float]) -> list[list[float]]:
        """Every pose of the decomposition within the limits, nearest the start first."""
        chain = self.chain
        g = goal.rotation
        offset = _apply(g, self.offset)
        centre = tuple(goal.target[i] - offset[i] for i in range(3))
        w4, w5, w6 = self.wrist_axes
        across = self.across
        lower, upper = chain.lower, chain.upper
        wrist_rest = times(g, transposed(self.rest_rotation))      # G·R₀ᵀ
        out = []
        frames = self.chain.frames
        for arm in self.position.candidates(centre, start[:3]):
            frame3 = frames(arm)[2][:9]             # the first three joints' frames only
            turned = times(frame3, transposed(self.arm_rest_rotation))   # E1·E2·E3
            wrist = times(transposed(turned), wrist_rest)              # E4·E5·E6
            for a4, a5 in _two_turns(w4, w5, w6, _apply(wrist, w6)):
                q4 = start[3] if a4 is None else a4
                q5 = start[4] if a5 is None else a5
                # E6 = E5ᵀ·E4ᵀ·(E4·E5·E6): its angle about w6 from any vector across it
                rest = times(transposed(times(_rotation(w4, q4), _rotation(w5, q5))), wrist)
                a6 = _turn_angle(w6, across, _apply(rest, across))
                q6 = start[5] if a6 is None else a6
                pose = [*arm]
                for i, value in zip((3, 4, 5), (q4, q5, q6)):
                    fitted = _in_limits(value, start[i], lower[i], upper[i])
                    if fitted is None:
                        break
                    pose.append(fitted)
                else:
                    out.append(pose)
        out.sort(key=lambda q: sum((a - b) ** 2 for a, b in zip(q, start)))
        return out

    def solve(self, goal: FrameGoal, start: Sequence[float]) -> Search:
        """The nearest closed-form pose the chain's forward kinematics puts within both
        tolerances; ``converged`` says whether there is one."""
        problem = FrameProblem(self.chain, goal)
        ranked = self.candidates(goal, start)
        result = Search()
        result.iterations = result.searches = 1      # the decomposition counts as one step
        scored = []
        for q in ranked:
            tip, rotation = _split(self.chain.frame_code.tip_frame(q))
            distance, angle = problem.errors(tip, rotation)
            problem.offer(result, q, tip, rotation, distance, angle)
            if result.converged:
                return result
            scored.append((problem.score(distance, angle), q))
        # none meets the goal exactly (rounding at the edge of a branch): polish the nearest
        for _, q in sorted((s for s in scored if s[0] <= CANDIDATE_SCORE), key=_first)[:2]:
            result.searches += 1
            search(problem, _DLS, problem.clamp(q), POLISH_ITER, 1.0, result)
            if result.converged:
                break
        if result.q is None:
            tip, rotation = _split(self.chain.frame_code.tip_frame(list(start)))
            problem.offer(result, start, tip, rotation, *problem.errors(tip, rotation))
        return result


def _split(frame):
    return frame[:3], frame[3:]


def _first(item):
    return item[0]
