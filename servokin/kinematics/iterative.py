"""Iterative IK methods on a compiled :class:`~servokin.kinematics.chain.Chain`.

Every method here is one *step*: from a pose ``q`` (inside the limits) to the next one (inside
the limits). :func:`search` repeats a step until the tip is within tolerance, the iteration
budget is spent, or the search stalls; :func:`run` chains searches from seeded restarts.

The methods (``e`` = target − tip, ``J`` the 3 x n position Jacobian, ``g`` the gain):

``ccd``        cyclic coordinate descent: joint by joint from the tip inward, each turned
               about its own axis by ``g`` times the angle that points the tip at the target.
               One iteration is one sweep over the chain.
``jacobian``   the study's method: ΔY = g·e, ΔX = J⁻¹ ΔY; J⁺ (truncated pseudo-inverse)
               instead where J is not square or is near-singular.
``pinv``       Δq = g·J⁺ e (Gauss-Newton; J⁺ truncated near singularities).
``transpose``  Δq = α Jᵀ e. The first step of a search takes Buss's α = g·⟨e, JJᵀe⟩ /
               ⟨JJᵀe, JJᵀe⟩; later ones the Barzilai-Borwein lengths g·(s·s)/(s·y) and
               g·(s·y)/(y·y) in turn (s the last step, y the change of the gradient
               −Jᵀe over it), which follow the curvature along the last step.
``dls``        damped least squares Δq = g·Jᵀ (JJᵀ + λ²I)⁻¹ e, with λ growing as the
               manipulability sqrt(det JJᵀ) falls (near singularities) and with the error.

Joint limits: every step is clamped into the limits, and a joint resting on a limit that the
step pushes further is locked (its column removed) so the others can take up the motion.
Steps are also capped (``MAX_STEP_RAD``) so a near-singular inverse cannot fling the arm.
"""

from __future__ import annotations

import math

from .chain import _PRIMES, Chain, _halton
from .constants import (DLS_DAMPING_SCALE, DLS_ERROR_DAMPING, DLS_MANIPULABILITY_FRACTION,
                        DLS_SINGULAR_FADE, STALL_FLAT, STALL_FLAT_STEPS, STALL_IMPROVEMENT,
                        STALL_WINDOW)
from .linalg3 import gram as _gram
from .linalg3 import inverse_times as _inverse_times
from .linalg3 import pinv_times as _pinv_times
from .linalg3 import times_transpose as _times_transpose

_atan2 = math.atan2
_cos = math.cos
_sin = math.sin
_sqrt = math.sqrt


# -- the step directions -----------------------------------------------------------------------

def _jacobian_direction(chain, jx, jy, jz, ex, ey, ez, err, gain):
    if chain.size == 3:
        step = _inverse_times(jx, jy, jz, gain * ex, gain * ey, gain * ez)
        if step is not None:
            return step
    return _pinv_times(jx, jy, jz, gain * ex, gain * ey, gain * ez)


def _pinv_direction(chain, jx, jy, jz, ex, ey, ez, err, gain):
    return _pinv_times(jx, jy, jz, gain * ex, gain * ey, gain * ez)


def _transpose_direction(chain, jx, jy, jz, ex, ey, ez, err, gain):
    # Buss: α = <e, J Jᵀ e> / <J Jᵀ e, J Jᵀ e>, the step that is exact for a linear J.
    g = _times_transpose(jx, jy, jz, ex, ey, ez)
    fx = fy = fz = 0.0
    for x, y, z, gi in zip(jx, jy, jz, g):
        fx += x * gi
        fy += y * gi
        fz += z * gi
    den = fx * fx + fy * fy + fz * fz
    if den == 0.0:
        return [0.0] * len(g)
    alpha = gain * (ex * fx + ey * fy + ez * fz) / den
    return [alpha * gi for gi in g]


def _dls_direction(chain, jx, jy, jz, ex, ey, ez, err, gain):
    a00, a01, a02, a11, a12, a22 = _gram(jx, jy, jz)
    reach = chain.reach
    # Manipulability w = sqrt(det JJᵀ), against the best the chain can do (~reach³).
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    det = a00 * c00 + a01 * c01 + a02 * c02
    w = _sqrt(det) if det > 0.0 else 0.0
    w0 = DLS_MANIPULABILITY_FRACTION * reach * reach * reach
    damping = DLS_ERROR_DAMPING * err * err
    if w < w0:
        # Near a singularity; the damping fades with the error, so that the last steps onto a
        # target near a singular pose stay Gauss-Newton steps (fast) instead of crawling.
        lam = DLS_DAMPING_SCALE * reach * (1.0 - w / w0)
        fade = err / (DLS_SINGULAR_FADE * reach)
        damping += lam * lam * (fade if fade < 1.0 else 1.0)
    if damping > 0.0:
        a00 += damping
        a11 += damping
        a22 += damping
        c00 = a11 * a22 - a12 * a12
        c02 = a01 * a12 - a02 * a11
        det = a00 * c00 + a01 * c01 + a02 * c02
    if det <= 0.0:
        return [0.0] * len(jx)
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    inv = gain / det
    y0 = (c00 * ex + c01 * ey + c02 * ez) * inv
    y1 = (c01 * ex + c11 * ey + c12 * ez) * inv
    y2 = (c02 * ex + c12 * ey + c22 * ez) * inv
    return [x * y0 + y * y1 + z * y2 for x, y, z in zip(jx, jy, jz)]


def _scaled_transpose(alpha: float):
    """The direction α Jᵀe for a fixed α (the columns of locked joints zeroed by the caller)."""
    def direction(chain, jx, jy, jz, ex, ey, ez, err, gain):
        return [alpha * gi for gi in _times_transpose(jx, jy, jz, ex, ey, ez)]
    return direction


DIRECTIONS = {
    "jacobian": _jacobian_direction,
    "pinv": _pinv_direction,
    "transpose": _transpose_direction,
    "dls": _dls_direction,
}

#: Default gain per method: the study's 10 % for its Jacobian scheme, full steps elsewhere.
DEFAULT_GAIN = {"ccd": 1.0, "jacobian": 0.1, "pinv": 1.0, "transpose": 1.0, "dls": 1.0}

#: Default iteration budget per method (all searches together).
DEFAULT_MAX_ITER = {"ccd": 1000, "jacobian": 2000, "pinv": 1000, "transpose": 5000, "dls": 1000}


# -- one step ----------------------------------------------------------------------------------

def gradient_step(chain: Chain, direction, q: list[float], jx, jy, jz, ex, ey, ez, err, gain):
    """One step of a Jacobian-based method from q: joints pushed past a limit they rest on
    are locked and the step recomputed without them; then the step is capped and clamped."""
    step = direction(chain, jx, jy, jz, ex, ey, ez, err, gain)
    lower, upper, caps = chain.lower, chain.upper, chain.step_caps
    biggest = 0.0
    locked = None
    for i in range(len(step)):
        d = step[i]
        if d > 0.0:
            if q[i] >= upper[i]:
                locked = [i] if locked is None else locked + [i]
            d /= caps[i]
        else:
            if d < 0.0 and q[i] <= lower[i]:
                locked = [i] if locked is None else locked + [i]
            d /= -caps[i]
        if d > biggest:
            biggest = d
    if locked is not None and len(locked) < len(q):
        jx, jy, jz = list(jx), list(jy), list(jz)
        for i in locked:
            jx[i] = jy[i] = jz[i] = 0.0
        step = direction(chain, jx, jy, jz, ex, ey, ez, err, gain)
        for i in locked:
            step[i] = 0.0
        biggest = max(abs(d) / cap for d, cap in zip(step, caps))
    scale = 1.0 / biggest if biggest > 1.0 else 1.0
    out = []
    for v, d, lo, hi in zip(q, step, lower, upper):
        v += d * scale
        out.append(lo if v < lo else hi if v > hi else v)
    return out


def dls_step(chain: Chain, q: list[float], jx, jy, jz, ex, ey, ez, err, gain):
    """One damped-least-squares step from q: the same as ``gradient_step`` with the DLS
    direction, written out in one piece because it is the default solver's inner loop.

    The reference for ``Chain.dls_step``, the same arithmetic unrolled per chain, which the
    solver runs (the tests hold the two equal)."""
    a00, a01, a02, a11, a12, a22 = _gram(jx, jy, jz)
    reach = chain.reach
    c00 = a11 * a22 - a12 * a12
    det = a00 * c00 + a01 * (a02 * a12 - a01 * a22) + a02 * (a01 * a12 - a02 * a11)
    w = _sqrt(det) if det > 0.0 else 0.0
    w0 = DLS_MANIPULABILITY_FRACTION * reach * reach * reach
    damping = DLS_ERROR_DAMPING * err * err
    if w < w0:
        lam = DLS_DAMPING_SCALE * reach * (1.0 - w / w0)
        fade = err / (DLS_SINGULAR_FADE * reach)
        damping += lam * lam * (fade if fade < 1.0 else 1.0)
    a00 += damping
    a11 += damping
    a22 += damping
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    det = a00 * c00 + a01 * c01 + a02 * c02
    if det <= 0.0:
        return list(q)
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    inv = gain / det
    y0 = (c00 * ex + c01 * ey + c02 * ez) * inv
    y1 = (c01 * ex + c11 * ey + c12 * ez) * inv
    y2 = (c02 * ex + c12 * ey + c22 * ez) * inv
    lower, upper, caps = chain.lower, chain.upper, chain.step_caps
    step = []
    biggest = 0.0
    for x, y, z, v, lo, hi, cap in zip(jx, jy, jz, q, lower, upper, caps):
        d = x * y0 + y * y1 + z * y2
        if (d > 0.0 and v >= hi) or (d < 0.0 and v <= lo):
            # Pushed past the limit it rests on: lock it and let the others move.
            return gradient_step(chain, _dls_direction, q, jx, jy, jz, ex, ey, ez, err, gain)
        size = (d if d > 0.0 else -d) / cap
        if size > biggest:
            biggest = size
        step.append(d)
    scale = 1.0 / biggest if biggest > 1.0 else 1.0
    out = []
    for v, d, lo, hi in zip(q, step, lower, upper):
        v += d * scale
        out.append(lo if v < lo else hi if v > hi else v)
    return out


def ccd_sweep(chain: Chain, q: list[float], tip, axes, target, gain) -> list[float]:
    """One CCD sweep from the tip inward; returns the new pose.

    A joint's axis and position do not depend on the joints after it, so one forward pass
    gives every axis; only the tip moves as the sweep goes inward, and it is turned with
    each joint (Rodrigues) instead of recomputed.
    """
    tx, ty, tz = tip
    gx, gy, gz = target
    q = list(q)
    lower, upper = chain.lower, chain.upper
    for i in range(len(q) - 1, -1, -1):
        wx, wy, wz, px, py, pz, revolute = axes[i]
        if not revolute:
            delta = gain * (wx * (gx - tx) + wy * (gy - ty) + wz * (gz - tz))
            new = q[i] + delta
            new = lower[i] if new < lower[i] else upper[i] if new > upper[i] else new
            delta = new - q[i]
            q[i] = new
            tx += wx * delta
            ty += wy * delta
            tz += wz * delta
            continue
        ax, ay, az = tx - px, ty - py, tz - pz
        bx, by, bz = gx - px, gy - py, gz - pz
        wa = wx * ax + wy * ay + wz * az
        wb = wx * bx + wy * by + wz * bz
        sin_t = wx * (ay * bz - az * by) + wy * (az * bx - ax * bz) + wz * (ax * by - ay * bx)
        cos_t = ax * bx + ay * by + az * bz - wa * wb
        if sin_t == 0.0 and cos_t == 0.0:
            continue                      # tip or target on the axis: this joint cannot help
        new = q[i] + gain * _atan2(sin_t, cos_t)
        new = lower[i] if new < lower[i] else upper[i] if new > upper[i] else new
        delta = new - q[i]
        if delta == 0.0:
            continue
        q[i] = new
        c, s = _cos(delta), _sin(delta)
        # a turned about w by delta: a c + (w × a) s + w (w·a)(1 − c)
        k = wa * (1.0 - c)
        tx = px + ax * c + (wy * az - wz * ay) * s + wx * k
        ty = py + ay * c + (wz * ax - wx * az) * s + wy * k
        tz = pz + az * c + (wx * ay - wy * ax) * s + wz * k
    return q


# -- searches ----------------------------------------------------------------------------------

class Search:
    """What one or more searches found: the best pose, its error, and the bookkeeping."""

    __slots__ = ("q", "tip", "error", "last_q", "last_tip", "last_error", "iterations",
                 "searches", "converged", "stalls", "path")

    def __init__(self, path: list | None) -> None:
        self.q = None
        self.tip = None
        self.error = math.inf
        self.last_q = None
        self.last_tip = None
        self.last_error = math.inf
        self.iterations = 0
        self.searches = 0
        self.converged = False
        self.stalls = 0
        self.path = path


def search(chain: Chain, method: str, target, q: list[float], tol: float, budget: int,
           gain: float, result: Search) -> None:
    """One search from q: step until within ``tol``, stalled, or ``budget`` steps taken.

    Updates ``result`` (best pose so far, iteration count, path) in place.
    """
    gx, gy, gz = target
    path = result.path
    is_ccd = method == "ccd"
    is_dls = method == "dls"
    is_transpose = method == "transpose"
    is_jacobian = method == "jacobian"
    previous = None                       # (q, Jᵀe) of the last transpose step
    direction = None if is_ccd else DIRECTIONS[method]
    history = []
    steps = 0
    flat = 0
    best_err = result.error
    best_q = best_tip = None
    # The study's scheme shrinks the error by (1 - g) per step while it works; a search going
    # at under a quarter of that pace is caught on a limit (a generic floor for the others).
    floor = STALL_IMPROVEMENT
    if method == "jacobian":
        floor = max(floor, 1.0 - (1.0 - min(gain, 1.0) / 4.0) ** STALL_WINDOW)
    keep = 1.0 - floor
    # Locals for the loop (attribute and global look-ups cost here: a DLS step is ~2 us).
    tip_and_jacobian = chain.tip_and_jacobian
    compiled_dls = chain.dls_step
    compiled_jacobian = chain.jacobian_step
    flat_keep = 1.0 - STALL_FLAT
    flat_steps = STALL_FLAT_STEPS
    window = STALL_WINDOW
    slow_steps = SLOW_STEPS
    sqrt = _sqrt
    while True:
        if steps >= budget:
            tx, ty, tz = chain.tip_position(q)   # no step follows: the tip is enough
        elif is_ccd:
            tip, axes = chain.tip_and_axes(q)
            tx, ty, tz = tip
        else:
            (tx, ty, tz), jx, jy, jz = tip_and_jacobian(q)
        ex = gx - tx
        ey = gy - ty
        ez = gz - tz
        err = sqrt(ex * ex + ey * ey + ez * ez)
        if err < best_err:
            best_q, best_tip, best_err = q, (tx, ty, tz), err
        if err <= tol:
            result.converged = True
            break
        if steps >= budget:
            break
        if history:
            # A handful of steps without real progress: caught on a limit or in a local
            # minimum. Slow but steady progress is judged over a longer window.
            flat = flat + 1 if err > flat_keep * history[-1] else 0
            if flat >= flat_steps or (steps >= window and err > keep * history[-window]):
                result.stalls += 1
                break
            if steps >= window and steps % window == 0:
                # Steady but so slow that at this pace the tolerance is more than
                # SLOW_STEPS steps away (a crawl along a near-singular direction): a restart
                # from elsewhere usually gets there sooner.
                rate = err / history[-window]
                if rate >= 1.0 or window * math.log(tol / err) / math.log(rate) > slow_steps:
                    result.stalls += 1
                    break
        history.append(err)
        if is_dls:
            new = compiled_dls(q, jx, jy, jz, ex, ey, ez, err, gain)
            if new is None:               # a joint on a limit pushed further: lock it
                new = gradient_step(chain, _dls_direction, q, jx, jy, jz, ex, ey, ez, err,
                                    gain)
        elif is_jacobian:
            new = compiled_jacobian(q, jx, jy, jz, ex, ey, ez, err, gain)
            if new is None:               # J Jᵀ too near singular for the closed forms
                new = gradient_step(chain, direction, q, jx, jy, jz, ex, ey, ez, err, gain)
        elif is_ccd:
            new = ccd_sweep(chain, q, tip, axes, target, gain)
        elif is_transpose:
            # The transpose direction Jᵀe (the steepest descent of |e|²/2) with the
            # Barzilai-Borwein lengths (s·s)/(s·y) and (s·y)/(y·y) in turn, from the last
            # step s and the change y of the gradient: the curvature along the last step sets
            # the length, which goes down the narrow valleys Buss's single-step rule zigzags
            # in. Buss's α where the last step gives none (the first, or no curvature).
            g = _times_transpose(jx, jy, jz, ex, ey, ez)
            alpha = None
            if previous is not None:
                last_q, last_g = previous
                ss = sy = yy = 0.0
                for v, lv, gi, lgi in zip(q, last_q, g, last_g):
                    d = v - lv
                    dg = lgi - gi
                    ss += d * d
                    sy += d * dg
                    yy += dg * dg
                if sy > 0.0:
                    alpha = gain * (ss / sy if steps % 2 else sy / yy)
            previous = (q, g)
            if alpha is None:
                new = gradient_step(chain, direction, q, jx, jy, jz, ex, ey, ez, err, gain)
            else:
                new = gradient_step(chain, _scaled_transpose(alpha), q, jx, jy, jz, ex, ey, ez,
                                    err, gain)
        else:
            new = gradient_step(chain, direction, q, jx, jy, jz, ex, ey, ez, err, gain)
        steps += 1
        if path is not None:
            path.append(tuple(new))
        if new == q:
            # Nothing moved (a singular direction, or every joint on a limit).
            result.stalls += 1
            break
        q = new
    result.iterations += steps
    result.last_q, result.last_tip, result.last_error = q, (tx, ty, tz), err
    if best_q is not None:
        result.q, result.tip, result.error = best_q, best_tip, best_err


def run(chain: Chain, method: str, target, start: list[float], tol: float, max_iter: int,
        gain: float, *, keep_path: bool = False, restarts: bool = True) -> Search:
    """Searches from ``start``, then restarts, until converged or ``max_iter`` steps in all.
    With ``max_iter=1`` this is exactly one step from ``start``.

    Restarts alternate between hops and seeds. A hop starts from the best pose found so far
    with every joint moved by up to HOP_FRACTION of its range (a fixed low-discrepancy
    sequence of offsets, so every solve of the same target does the same thing): a search
    that stalls close to the target is usually caught where a limit blocks the straight way
    in, and the way round starts a little to the side. Hops that keep ending in the same trap
    give way to the next seed. A seed is one of the chain's restart
    poses, those whose tips lie nearest the target first: the Jacobian methods move the tip
    roughly straight at the target, so a near start is a short path with less room to run
    into a limit on the way.
    """
    result = Search([tuple(start)] if keep_path else None)
    result.searches = 1
    search(chain, method, target, list(start), tol, max_iter, gain, result)
    if result.converged or not restarts:
        return result
    gx, gy, gz = target
    ranked = []
    for seed, (x, y, z) in zip(chain.seeds, chain.probe_tips):
        ranked.append(((x - gx) * (x - gx) + (y - gy) * (y - gy) + (z - gz) * (z - gz), seed))
    ranked.sort(key=lambda item: item[0])
    seeds = iter(seed for _, seed in ranked)
    lower, upper = chain.lower, chain.upper
    spans = [HOP_FRACTION * (hi - lo) for lo, hi in zip(lower, upper)]
    hops = 0                              # hops so far (the index into the offsets)
    since_seed = 0                        # hops since the last seed
    futile = 0                            # hops in a row that found nothing better
    while result.iterations < max_iter:
        hop = result.q is not None and since_seed < HOP_CYCLE - 1 and futile < HOP_FUTILE
        if hop:
            hops += 1
            since_seed += 1
            offsets = hop_offsets(hops, len(spans))
            seed = tuple(min(max(v + d * span, lo), hi) for v, d, span, lo, hi in
                         zip(result.q, offsets, spans, lower, upper))
        else:
            seed = next(seeds, None)
            if seed is None:
                break
            since_seed = futile = 0
        if result.path is not None:
            result.path.append(seed)
        result.searches += 1
        before = result.error
        search(chain, method, target, list(seed), tol, max_iter - result.iterations, gain,
               result)
        if result.converged:
            break
        if hop:
            # a hop that ends in the same trap (no better than before) counts against hops
            futile = futile + 1 if result.error > (1.0 - STALL_IMPROVEMENT) * before else 0
    return result


#: A search whose pace would need more than this many further steps to reach the tolerance
#: is ended for a restart (judged every STALL_WINDOW steps).
SLOW_STEPS = 150

#: A hop moves each joint by up to this fraction of its range from the best pose so far.
HOP_FRACTION = 0.06
#: Restarts go up to five hops, a seed, up to five hops...: HOP_CYCLE - 1 hops at most for
#: every seed, and fewer where HOP_FUTILE hops in a row found nothing better (the trap is
#: too wide to hop out of: a seed elsewhere does better).
HOP_CYCLE = 6
HOP_FUTILE = 2


def hop_offsets(index: int, size: int) -> list[float]:
    """The ``index``-th hop's offsets, each in [-1, 1] (a Halton point; deterministic)."""
    return [2.0 * _halton(index, _PRIMES[i % len(_PRIMES)]) - 1.0 for i in range(size)]
