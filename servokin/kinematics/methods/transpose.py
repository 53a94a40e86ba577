"""``transpose``: steepest descent, Δq = α Jᵀe.

The first step of a search takes Buss's α = g·⟨e, JJᵀe⟩ / ⟨JJᵀe, JJᵀe⟩ (the step that is exact
for a linear J); later ones the Barzilai-Borwein lengths g·(s·s)/(s·y) and g·(s·y)/(y·y) in
turn, s the last step and y the change of the gradient −Jᵀe over it: the curvature along the
last step sets the length, which goes down the narrow valleys Buss's single-step rule zigzags
in. Buss's α again where the last step gives none (no curvature). The same on pose goals,
with Jᵀe on the stacked system.
"""

from __future__ import annotations

from operator import mul as _times
from operator import sub as _minus

from ..goals.position import gradient_step
from ..linalg3 import times_transpose
from .base import Method


def direction(chain, jx, jy, jz, ex, ey, ez, err, gain) -> list[float]:
    """Buss's α Jᵀe for the rows given (locked joints' columns zeroed)."""
    # Buss: α = <e, J Jᵀ e> / <J Jᵀ e, J Jᵀ e>, the step that is exact for a linear J.
    g = times_transpose(jx, jy, jz, ex, ey, ez)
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


def scaled(alpha: float):
    """The direction α Jᵀe for a fixed α (the columns of locked joints zeroed by the caller)."""
    def fixed_length(chain, jx, jy, jz, ex, ey, ez, err, gain):
        return [alpha * gi for gi in times_transpose(jx, jy, jz, ex, ey, ez)]
    return fixed_length


class Transpose(Method):
    """The Jacobian transpose with Barzilai-Borwein lengths (see the module docstring)."""

    name = "transpose"
    gain = 1.0
    max_iter = 5000
    pose_gain = 1.0
    #: Its progress on each part of a pose goal follows the part's share of the gradient: at
    #: the full reach the tool axis takes it all and the tip crawls the last millimetres (0.03,
    #: 0.1, 0.3, 1 and 3 tried on 100 SO-101 goals; 0.1 met the most, and fastest).
    pose_weight = 0.1
    #: Full orientations: 0.1, 0.3 and 1 tried on 30 random reachable goals of the UR10 and of
    #: Unitree's Z1 each (from rest, 0.1 mm and 0.1°); 0.3 met all 60, 0.1 and 1 missed some.
    orientation_weight = 0.3
    #: Barzilai-Borwein steps do not lower the error at every step, and a search that looks
    #: stalled over 12 of them is often on its way. On 300 SO-101 pose goals from the zero
    #: pose, at 8, 12, 20, 30, 45: 96, 99, 99, 99, 99.7 % met, medians 2.78, 1.48, 1.32, 1.30,
    #: 1.28 ms, the first search alone 32, 60, 77, 88, 90 %.
    pose_stall_window = 30
    #: First order: its searches end near the goal but short of it, and a hop gets there.
    pose_hops = True

    def position_stepper(self, problem, gain):
        chain = problem.chain
        previous = None                   # (q, Jᵀe) of the last step

        def step(q, state, steps):
            nonlocal previous
            err, _, _, _, _, ex, ey, ez, jx, jy, jz = state
            g = times_transpose(jx, jy, jz, ex, ey, ez)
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
            rule = direction if alpha is None else scaled(alpha)
            return gradient_step(chain, rule, q, jx, jy, jz, ex, ey, ez, err, gain), None

        return step

    def pose_stepper(self, problem, gain):
        previous = None                   # (q, Jᵀe) of the last step
        fast = problem.code.gradient_step if problem.newton_step is not None else None

        def step(q, state, steps):
            nonlocal previous
            gram, gradient = state[7], state[8]
            _, free = problem.held(q, gradient, None)
            alpha = None
            if previous is not None:
                s_step = list(map(_minus, q, previous[0]))
                y_step = list(map(_minus, previous[1], free))
                sy = sum(map(_times, s_step, y_step))
                if sy > 0.0:
                    # the parity of the step count is the other way round from the position
                    # step's: each as it was tuned
                    alpha = gain * (sum(map(_times, s_step, s_step)) / sy if (steps + 1) % 2
                                    else sy / sum(map(_times, y_step, y_step)))
            previous = (q, free)
            if alpha is None:
                # Buss: α = <e, J Jᵀe> / |J Jᵀe|², with J Jᵀe = J g: <e, Jg> = g·g and
                # |Jg|² = gᵀ G g
                if gram is None:
                    gram = problem.system(q)[5]
                den = sum(gi * sum(map(_times, row, free)) for gi, row in zip(free, gram))
                alpha = gain * sum(map(_times, free, free)) / den if den > 0.0 else 0.0
            new = fast(q, free, alpha) if fast is not None else None
            if new is None:
                new = problem.take(q, [alpha * g for g in free])
            # Barzilai-Borwein steps need no G
            return new, problem.state_of(problem.gradient(new))

        return step
