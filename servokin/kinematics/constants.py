"""Named tolerances and solver defaults of the kinematics layer, in one place.

Lengths are in the arm's own units (whatever its file says), angles in radians.
"""

from __future__ import annotations

import math

#: A candidate joint value may sit this far outside its limits (rounding in the closed form)
#: and is then clamped onto the limit instead of being rejected.
LIMIT_SLACK_RAD = 1e-9

#: Below this |sin| two axes count as parallel, and a point this close to an axis counts as
#: lying on it (the closed form then picks the start pose's value for the free angle).
DEGENERATE_EPS = 1e-12

#: Relative size of a rounding error in a squared length (a few ulps of float64, with margin).
ROUNDING_REL = 1e-10

#: Singular values (square roots of eigenvalues of J Jᵀ) below this fraction of the largest
#: one are dropped by the pseudo-inverse, and make the Jacobian method leave J⁻¹ for J⁺.
PINV_RCOND = 1e-6

#: The pseudo-inverse is computed as Jᵀ (J Jᵀ)⁻¹ while det(J Jᵀ) exceeds this fraction of the
#: product of its diagonal (the squared singular values then stay well above PINV_RCOND² of
#: the largest, so nothing would be truncated), and by the SVD below it.
PINV_GRAM_CONDITION = 1e-10

#: The Jacobian method uses J⁻¹ only while |det J| exceeds this fraction of the product of
#: the column norms (a scale-free measure of how square-and-invertible J is).
INVERSE_MIN_CONDITION = 1e-3

#: Damped least squares: damping λ = DLS_DAMPING_SCALE · reach · (1 − w/w₀) while the
#: manipulability w is under w₀ = DLS_MANIPULABILITY_FRACTION · w_max, plus a term growing with
#: the error so that long first steps stay short (Sugihara's rule in spirit).
DLS_DAMPING_SCALE = 0.05
DLS_MANIPULABILITY_FRACTION = 0.05
DLS_ERROR_DAMPING = 0.05
DLS_SINGULAR_FADE = 0.1

#: Largest change of any revolute joint in one iterative step (prismatic: fraction of reach).
MAX_STEP_RAD = math.radians(60.0)
MAX_STEP_REACH_FRACTION = 0.25

#: Stall detection: a search whose error did not shrink by STALL_IMPROVEMENT (relative) over
#: the last STALL_WINDOW iterations is abandoned for the next seeded restart.
STALL_WINDOW = 12
STALL_IMPROVEMENT = 0.02
#: ... and one that gained less than STALL_FLAT (relative) on each of STALL_FLAT_STEPS
#: consecutive steps is caught on a limit or in a local minimum.
STALL_FLAT = 1e-3
STALL_FLAT_STEPS = 3
#: ... and, judged every STALL_WINDOW steps, one whose pace would need more than this many
#: further steps to reach the tolerance is ended for a restart.
SLOW_STEPS = 150

#: Number of restart seeds prepared per chain (a Halton sequence inside the limits).
RESTART_SEEDS = 64

#: Poses (the same Halton sequence, continued) a nearest-point search ranks by tip distance to
#: pick its seeds: dense enough that one lies in the basin of the global minimum, measured on
#: the shipped arms against 400,000 random poses.
NEAREST_PROBES = 512

#: A target farther than this many reaches from the workspace centre is replaced, for the
#: nearest-point search only, by the point on the same ray at that distance (the squares of
#: coordinates like 1e154 overflow floats). So far out the distance barely changes across the
#: arm's stretched poses, so the named point is a stretched pose towards the target, good to
#: ~0.2 % of the reach sideways (measured on the 5-DOF arm: 1e154 vs 1e6 mm along +x).
FAR_PROXY_REACH = 1e6

#: The largest step gain a solver accepts: the methods converge for gains around 1 (0.1 for
#: the study's Jacobian method); far above, a step overshoots to NaN (1e308) or makes the
#: pseudo-inverse's SVD fail (1e307).
MAX_GAIN = 10.0
#: The largest iteration budget a solve accepts (a million DLS steps on a 6-joint chain take
#: about a minute).
MAX_ITERATIONS = 1_000_000

#: A tool axis within this angle of the goal direction counts as reached (pose goals).
APPROACH_TOLERANCE_RAD = math.radians(0.5)

#: A tip frame within this angle of the goal orientation counts as reached (full-orientation
#: goals: ``orientation=``, ``--quat``, ``--rpy``).
ORIENTATION_TOLERANCE_RAD = math.radians(0.1)
