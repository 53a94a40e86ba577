"""Reproduce the study's Table 1: iterations per convergence coefficient, CCD vs Jacobian.

    .venv/bin/python tools/thesis_table.py

The study reports, for three moves of the target, how many iterations CCD and its Jacobian
scheme (ΔY = g·(target − tip), ΔX = J⁻¹ΔY) need to come within its tolerance 0.01. Its
Jacobian counts follow n ≈ ln(e₀/tol) / −ln(1 − g), which puts the initial errors at about
0.83, 0.61 and 0.32 units; the study does not give its poses, so the moves here are chosen
with those sizes:

    start      shoulder_ud 0°, shoulder_lr 0°, elbow 60° (bent: J is invertible there; the
               straight rest pose is singular and the study's J⁻¹ fails on it)
    large up/down   the target 0.83 straight up (+y) from the hand
    small up/down   the target 0.61 straight up
    left/right      the target where a turn of shoulder_lr alone moves the hand 0.32 (chord)

Both methods run as ``servokin.kinematics.solve`` runs them (``solver="ccd"`` and
``solver="jacobian"`` with ``gain=g``), one CCD iteration being one sweep over the joints.
"""

from __future__ import annotations

import math
import sys
import textwrap
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from servokin.kinematics import load_arm, solve  # noqa: E402

TOLERANCE = 0.01
START_DEG = (0.0, 0.0, 60.0)

#: The study's Table 1 as (coefficient %, move, CCD iterations, Jacobian iterations).
PAPER = (
    (10, "large up/down", 41, 42), (5, "large up/down", 41, 86),
    (20, "large up/down", 41, 19), (40, "large up/down", 41, 9),
    (10, "small up/down", 11, 39), (5, "small up/down", 11, 82),
    (20, "small up/down", 11, 18), (30, "small up/down", 11, 11),
    (40, "small up/down", 11, 8),
    (10, "left/right", 1, 33), (5, "left/right", 1, 69), (20, "left/right", 1, 15),
    (40, "left/right", 1, 6),
)

#: Why a row can differ by more than two iterations (printed under the table).
EXPLANATIONS = {
    "large up/down": (
        "CCD: its count is not a function of the error size. One sweep turns each joint "
        "fully towards the target, so how many sweeps a move takes depends on the move's "
        "direction against the joint axes and on the start pose, which the study does not "
        "give: the sensitivity table below shows the same 0.61 and 0.83 moves taking "
        "{sweeps_min} to {sweeps_max} sweeps from different poses. From our start (elbow "
        "{start_elbow:g}°) the small move takes {ccd_small} sweeps (paper 11) and the large "
        "one {ccd_large} (paper 41); {both_note}. The Jacobian counts, which the law ties to the error size "
        "alone, are within {jac_worst} of the paper's on every row."),
}


def arm_and_start():
    arm = load_arm("calibration/thesis-arm.toml")
    return arm, tuple(math.radians(v) for v in START_DEG)


def moves(arm=None):
    """{move name: (start_rad, target)} for the three moves described above."""
    if arm is None:
        arm, start = arm_and_start()
    else:
        start = tuple(math.radians(v) for v in START_DEG)
    chain = arm.chain()
    x, y, z = chain.tip_position(start)
    # shoulder_lr turns the hand on a circle about the vertical through the shoulder.
    sx, _, sz = chain.root_position()
    radius = math.hypot(x - sx, z - sz)
    turn = 2.0 * math.asin(0.32 / (2.0 * radius))
    return {
        "large up/down": (start, (x, y + 0.83, z)),
        "small up/down": (start, (x, y + 0.61, z)),
        "left/right": (start, chain.tip_position((start[0], start[1] + turn, start[2]))),
    }


def counts(arm, start, target, solver: str, gain: float | None = None) -> tuple[int, int]:
    """(iterations, seeded restarts) of one solve from ``start``."""
    result = solve(arm, target, start_rad=start, solver=solver, gain=gain, tol=TOLERANCE,
                   max_iter=5000)
    if not result.converged:
        raise SystemExit(f"{solver} did not converge on {target}: {result.message}")
    return result.iterations, result.restarts


def iterations(arm, start, target, solver: str, gain: float | None = None) -> int:
    """Iterations of the method from ``start`` alone: a count that needed a seeded restart
    (a search from another pose) would not be the method's count for this move."""
    n, restarts = counts(arm, start, target, solver, gain)
    if restarts:
        raise SystemExit(f"{solver} needed {restarts} restart(s) on {target}: not a count "
                         f"from the chosen start")
    return n


def law(e0: float, gain: float) -> float:
    """The study's iteration law n = ln(e₀/tol) / −ln(1 − g)."""
    return math.log(e0 / TOLERANCE) / -math.log(1.0 - gain)


def table(arm=None):
    """Rows of (coef %, move, e0, paper CCD, our CCD, paper Jacobian, our Jacobian, law)."""
    if arm is None:
        arm, _ = arm_and_start()
    chain = arm.chain()
    chosen = moves(arm)
    ccd = {name: iterations(arm, s, t, "ccd") for name, (s, t) in chosen.items()}
    rows = []
    for coef, move, paper_ccd, paper_jac in PAPER:
        start, target = chosen[move]
        e0 = math.dist(chain.tip_position(start), target)
        ours = iterations(arm, start, target, "jacobian", coef / 100.0)
        rows.append((coef, move, e0, paper_ccd, ccd[move], paper_jac, ours,
                     law(e0, coef / 100.0)))
    return rows


def sensitivity(arm):
    """CCD sweeps for the same move sizes from other start poses (the CCD explanation)."""
    chain = arm.chain()
    out = []
    for elbow in (30.0, 45.0, 60.0, 90.0):
        start = (0.0, 0.0, math.radians(elbow))
        x, y, z = chain.tip_position(start)
        row = [elbow]
        for e0 in (0.61, 0.83):
            for name, target in (("up", (x, y + e0, z)), ("down", (x, y - e0, z)),
                                 ("back", (x, y, z - e0))):
                if not arm.reachable(target):
                    row.append((e0, name, None, 0))
                    continue
                row.append((e0, name, *counts(arm, start, target, "ccd")))
        out.append(row)
    return out


def main() -> int:
    arm, _ = arm_and_start()
    rows = table(arm)
    print("Table 1 of the study, reproduced on calibration/thesis-arm.toml "
          f"(tolerance {TOLERANCE}; start {START_DEG} deg)")
    print()
    print(f"{'coef %':>6}  {'move':<14} {'e0':>5}  {'CCD paper':>9} {'ours':>5}   "
          f"{'Jacobian paper':>14} {'ours':>5} {'law':>6}")
    differ = []
    sens = sensitivity(arm)
    # Only counts of CCD from that pose alone (no seeded restart) support the explanation.
    sweeps = [n for row in sens for _, _, n, r in row[1:] if n is not None and not r]
    # Does any start pose of the sensitivity table give the paper's 11 and 41 sweeps (±2) for
    # one 0.61 and one 0.83 move? (If so the start could be tuned to the paper; say which.)
    both = [row[0] for row in sens
            if any(n is not None and not r and abs(n - 11) <= 2
                   for e0, _, n, r in row[1:] if e0 == 0.61)
            and any(n is not None and not r and abs(n - 41) <= 2
                    for e0, _, n, r in row[1:] if e0 == 0.83)]
    both_note = ("no start pose in that table gives 11 and 41 together, so a start tuned to "
                 "the paper is not on offer" if not both else
                 "elbow " + ", ".join(f"{b:g}°" for b in both) + " would give 11 and 41 for "
                 "some move directions")
    ccd_of = {r[1]: r[4] for r in rows}
    facts = {"sweeps_min": min(sweeps), "sweeps_max": max(sweeps), "both_note": both_note,
             "start_elbow": START_DEG[2], "ccd_small": ccd_of["small up/down"],
             "ccd_large": ccd_of["large up/down"],
             "jac_worst": max(abs(r[6] - r[5]) for r in rows)}
    for coef, move, e0, p_ccd, o_ccd, p_jac, o_jac, n_law in rows:
        flag = ""
        if abs(o_ccd - p_ccd) > 2 or abs(o_jac - p_jac) > 2:
            flag = "  *"
            differ.append((coef, move, p_ccd, o_ccd, p_jac, o_jac))
        print(f"{coef:>6}  {move:<14} {e0:5.2f}  {p_ccd:>9} {o_ccd:>5}   {p_jac:>14} "
              f"{o_jac:>5} {n_law:6.1f}{flag}")
    print()
    print("law: ln(e0/tol) / -ln(1 - g), the study's iteration law; ours counts whole steps.")
    if differ:
        print()
        print("* rows differing from the paper by more than two iterations:")
        for coef, move, p_ccd, o_ccd, p_jac, o_jac in differ:
            parts = []
            if abs(o_ccd - p_ccd) > 2:
                parts.append(f"CCD {o_ccd} vs {p_ccd}")
            if abs(o_jac - p_jac) > 2:
                parts.append(f"Jacobian {o_jac} vs {p_jac}")
            print(f"  {coef:>2} % {move}: " + ", ".join(parts))
        for move in sorted({d[1] for d in differ}):
            print()
            text = EXPLANATIONS.get(move, "NO EXPLANATION RECORDED").format(**facts)
            print(textwrap.fill(f"{move}: {text}", width=94, initial_indent="  ",
                                subsequent_indent="    "))
    print()
    print("CCD sweeps for the same move sizes from other start poses "
          "(shoulder 0, 0; elbow as given; '-' = out of reach;\n  'r' = the first search stalled and "
          "a seeded restart finished it, so not a count from that pose):")
    for row in sens:
        cells = "  ".join(f"{name} {e0:.2f}: "
                          + ("  -" if n is None else f"{n:>2}" + ("r" if r else " "))
                          for e0, name, n, r in row[1:])
        print(f"  elbow {row[0]:4.0f} deg  {cells}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
