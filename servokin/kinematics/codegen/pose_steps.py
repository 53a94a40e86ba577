"""Generated pose-goal code for one chain with a tool axis: the stacked system and its
gradient, a Cholesky solve, the Newton and gradient steps, the CCD sweep and one trial of its
pattern move, each the same arithmetic as its reference in
:mod:`~servokin.kinematics.goals.pose` or :mod:`~servokin.kinematics.methods` (the tests
hold them equal)."""

from __future__ import annotations

import functools
import math

from ..constants import PINV_GRAM_CONDITION
from .writer import (Writer, backward, body, clamped, compiled, forward, literal,
                     position_column, unpack)


def compile_pose_system(joints, tip_offset, tool_axis) -> tuple:
    """Generated pose-goal functions for one chain with a tool axis: ``pose_system``,
    ``pose_gradient`` and ``tip_axes_and_tool``. Returns (functions by name, source).

    ``pose_system(q, gx, gy, gz, bx, by, bz, w)`` is the stacked least-squares system of a
    position + direction goal (see :mod:`~servokin.kinematics.goals.pose`) at pose ``q``: the target
    ``g``, the unit goal direction ``b``, the direction's weight ``w`` (a length). It returns
    ``(tip, axis, distance, angle, ee, gram, gradient)``: the tip and unit tool axis, the
    tip's distance from the target, the angle from the tool axis to ``b``, the squared norm of
    the residual e = (g − tip, w·angle·unit(axis × b)), the Gram matrix JᵀJ of the stacked
    Jacobian J (the position Jacobian over w times each joint's axis projected off the tool
    axis) as n rows, and Jᵀe. When the tool axis points exactly away from ``b`` (no unique
    turn carries one onto the other) it returns None and the caller takes the reference path.

    The rotation residual and every joint's projected axis lie across the tool axis, so both
    are written in two components over a basis (u, v) of that plane, u along axis × b: five
    rows instead of six, the same JᵀJ and Jᵀe.

    ``pose_gradient`` takes the same arguments and returns the same without ``gram`` (what a
    gradient step needs, at two thirds of the work). ``tip_axes_and_tool(q)`` is
    ``tip_and_axes(q)`` with the unit tool axis added: ``(tip, axes, axis)``, what a CCD sweep
    needs in one pass.

    The code is straight-line arithmetic like the other generated functions; the tests hold
    all three to the references in :mod:`~servokin.kinematics.goals.pose`.
    """
    n = len(joints)
    kx, ky, kz = tool_axis
    w = Writer()
    axes, tip, r = forward(w, joints, tip_offset)
    axis = [w.combo([(kx, r[3 * k], 1.0), (ky, r[3 * k + 1], 1.0), (kz, r[3 * k + 2], 1.0)])
            for k in range(3)]
    body = [f"    {var} = {expression}" for var, expression in w.lines]
    unpack = ", ".join(f"q{i}" for i in range(n)) + ("," if n == 1 else "")
    t = [literal(v) for v in tip]
    a = [literal(v) for v in axis]

    entries = []
    for joint_axis, point, revolute in axes:
        entries.append("(" + ", ".join(literal(v) for v in (*joint_axis, *point))
                       + f", {revolute})")
    source = "\n".join([
        "def tip_axes_and_tool(q):", f"    {unpack} = q", *body,
        f"    return ({t[0]}, {t[1]}, {t[2]}), [{', '.join(entries)}], "
        f"({a[0]}, {a[1]}, {a[2]})", ""])

    head = [f"    {unpack} = q", *body,
            f"    tx = {t[0]}", f"    ty = {t[1]}", f"    tz = {t[2]}",
            f"    ax = {a[0]}", f"    ay = {a[1]}", f"    az = {a[2]}",
            "    ex = gx - tx", "    ey = gy - ty", "    ez = gz - tz",
            "    cx = ay * bz - az * by", "    cy = az * bx - ax * bz",
            "    cz = ax * by - ay * bx",
            "    s = sqrt(cx * cx + cy * cy + cz * cz)",
            "    angle = atan2(s, ax * bx + ay * by + az * bz)",
            "    if s > 1e-15:",
            "        ux = cx / s", "        uy = cy / s", "        uz = cz / s",
            "    elif angle > 1.0:",
            "        return None",
            "    else:",
            "        # aligned: no rotation residual, and any basis across the axis will do",
            "        if -0.9 < ax < 0.9:",
            "            h = sqrt(ay * ay + az * az)",
            "            ux, uy, uz = 0.0, -az / h, ay / h",
            "        else:",
            "            h = sqrt(ax * ax + ay * ay)",
            "            ux, uy, uz = -ay / h, ax / h, 0.0",
            "    vx = ay * uz - az * uy", "    vy = az * ux - ax * uz",
            "    vz = ax * uy - ay * ux",
            "    ru = w * angle"]
    columns = []
    for i, (joint_axis, point, revolute) in enumerate(axes):
        head += position_column(i, joint_axis, point, revolute)
        if revolute:
            wx, wy, wz = (literal(v) for v in joint_axis)
            head += [f"    j3_{i} = w * ({wx} * ux + {wy} * uy + {wz} * uz)",
                     f"    j4_{i} = w * ({wx} * vx + {wy} * vy + {wz} * vz)"]
            columns.append(tuple(f"j{k}_{i}" for k in range(5)))
        else:
            columns.append((f"j0_{i}", f"j1_{i}", f"j2_{i}"))
    residual = ("ex", "ey", "ez", "ru")

    def dot(x, y) -> str:
        return " + ".join(f"{p} * {q}" for p, q in zip(x, y))   # zip stops at the shorter

    gradient = [f"    g{i} = {dot(columns[i], residual)}" for i in range(n)]
    gram = [f"    G{i}_{j} = {dot(columns[i], columns[j])}"
            for i in range(n) for j in range(i, n)]
    rows = ", ".join("(" + ", ".join(f"G{min(i, j)}_{max(i, j)}" for j in range(n))
                     + ("," if n == 1 else "") + ")" for i in range(n))
    grad = "(" + ", ".join(f"g{i}" for i in range(n)) + ("," if n == 1 else "") + ")"
    tail = ["    pp = ex * ex + ey * ey + ez * ez",
            "    return ((tx, ty, tz), (ax, ay, az), sqrt(pp), angle, pp + ru * ru,"]
    source += "\n" + "\n".join(
        ["def pose_system(q, gx, gy, gz, bx, by, bz, w):", *head, *gradient, *gram, *tail,
         f"            ({rows}{',' if n == 1 else ''}), {grad})", ""])
    source += "\n" + "\n".join(
        ["def pose_gradient(q, gx, gy, gz, bx, by, bz, w):", *head, *gradient, *tail,
         f"            {grad})", ""])
    namespace = compiled(source, "pose", {"cos": math.cos, "sin": math.sin,
                                           "sqrt": math.sqrt, "atan2": math.atan2})
    return {name: namespace[name] for name in
            ("pose_system", "pose_gradient", "tip_axes_and_tool")}, source


@functools.lru_cache(maxsize=None)
def compile_spd_solve(n: int):
    """Generated ``spd_solve(G, b, lam)``: x with (G + lam·I) x = b for a symmetric n x n
    ``G`` (n rows), by a Cholesky factorisation written out for this n; None where a pivot
    falls to PINV_GRAM_CONDITION of its diagonal entry or below (G + lam·I is then singular or
    too near it for the normal equations, and the caller takes an SVD)."""
    lines = ["def spd_solve(G, b, lam):", *_cholesky_lines(n, [f"b[{i}]" for i in range(n)]),
             f"    return [{', '.join(f'x{i}' for i in range(n))}]"]
    source = "\n".join(lines) + "\n"
    namespace = compiled(source, "spd solve", {"sqrt": math.sqrt})
    return namespace["spd_solve"]


def compile_newton_step(lower, upper, revolute, max_step: float) -> tuple:
    """Generated ``newton_step(q, G, b, lam, gain)`` and ``gradient_step(q, b, alpha)`` for
    one chain. ``newton_step``: q + step, the step gain·(G + lam·I)⁻¹ b with its revolute
    part scaled down to ``max_step`` at most, clamped into the limits (written in as numbers),
    as :class:`~servokin.kinematics.goals.pose.PoseProblem` does it with its own parts
    (``held``, ``solve``, ``take``). None where those take another path:
    a joint held (fixed, or on a limit that b pushes further out) or a pivot of the
    Cholesky factorisation near zero (see :func:`compile_spd_solve`). ``gradient_step``: q +
    alpha·b with the same checks, cap and clamp. Returns (newton_step, gradient_step,
    source)."""
    n = len(lower)
    lines = ["def newton_step(q, G, b, lam, gain):", *_held_lines(lower, upper),
             *_cholesky_lines(n, [f"b{i}" for i in range(n)]),
             *_take_lines(lower, upper, revolute, max_step, "x", "gain")]
    source = "\n".join(lines) + "\n"

    # the gradient step: q + alpha·b, the same checks, cap and clamp
    gradient = ["def gradient_step(q, b, alpha):", *_held_lines(lower, upper),
                *_take_lines(lower, upper, revolute, max_step, "b", "alpha")]
    source += "\n" + "\n".join(gradient) + "\n"
    namespace = compiled(source, "newton step", {"sqrt": math.sqrt})
    return namespace["newton_step"], namespace["gradient_step"], source


def _cholesky_lines(n: int, rhs: list[str]) -> list[str]:
    """Lines setting x0 .. x{n-1} to (G + lam·I)⁻¹ rhs for the n rows of G (a Cholesky
    factorisation, then the two triangular solves), returning None from the function where a
    pivot falls to PINV_GRAM_CONDITION of its diagonal entry or below."""
    lines = [f"    G{i}_ = G[{i}]" for i in range(n)]
    for i in range(n):
        for j in range(i):
            terms = "".join(f" - L{i}_{k} * L{j}_{k}" for k in range(j))
            lines.append(f"    L{i}_{j} = (G{i}_[{j}]{terms}) * r{j}")
        squares = "".join(f" - L{i}_{k} * L{i}_{k}" for k in range(i))
        lines += [f"    diag = G{i}_[{i}] + lam", f"    s = diag{squares}",
                  f"    if not s > {PINV_GRAM_CONDITION!r} * diag:", "        return None",
                  f"    r{i} = 1.0 / sqrt(s)", f"    L{i}_{i} = s * r{i}"]
    for i in range(n):
        terms = "".join(f" - L{i}_{k} * y{k}" for k in range(i))
        lines.append(f"    y{i} = ({rhs[i]}{terms}) * r{i}")
    for i in range(n - 1, -1, -1):
        terms = "".join(f" - L{k}_{i} * x{k}" for k in range(i + 1, n))
        lines.append(f"    x{i} = (y{i}{terms}) * r{i}")
    return lines


def _held_lines(lower, upper) -> list[str]:
    """Unpack q and b into v{i} and b{i}; return None when a joint is fixed or rests on a
    limit that b pushes further out."""
    n = len(lower)
    lines = [unpack("v", n, "q"), unpack("b", n, "b")]
    for i in range(n):
        lo, hi = float(lower[i]), float(upper[i])
        if lo == hi:
            return lines + ["    return None"]
        lines += [f"    if (b{i} < 0.0 and v{i} <= {lo!r}) or (b{i} > 0.0 and v{i} >= {hi!r}):",
                  "        return None"]
    return lines


def _take_lines(lower, upper, revolute, max_step: float, step: str, factor: str) -> list[str]:
    """Return v + factor·step{i}, its revolute part scaled down to max_step at most, clamped
    into the limits (PoseProblem.take)."""
    n = len(lower)
    lines = ["    biggest = 0.0"]
    for i in range(n):
        if revolute[i]:
            lines += [f"    d = {step}{i} if {step}{i} > 0.0 else -{step}{i}",
                      "    if d > biggest:",
                      "        biggest = d"]
    lines += [f"    biggest *= {factor} if {factor} > 0.0 else -{factor}",
              f"    scale = {factor} * {max_step!r} / biggest if biggest > {max_step!r} "
              f"else {factor}"]
    outs = []
    for i in range(n):
        lo, hi = float(lower[i]), float(upper[i])
        lines.append(f"    v{i} += {step}{i} * scale")
        outs.append(f"({clamped(f'v{i}', lo, hi)})")
    return lines + [f"    return [{', '.join(outs)}]"]


def compile_ccd_sweep(lower, upper, revolute) -> tuple:
    """Generated ``ccd_sweep(q, tip, axes, axis, goal, direction, w2, gain)`` for one chain:
    the CCD sweep of :func:`servokin.kinematics.methods.ccd.pose_sweep` (its reference, the same
    arithmetic in the same order) unrolled over the joints, tip inward, with the chain's
    limits written in. Returns (function, source)."""
    n = len(lower)
    lines = ["def ccd_sweep(q, tip, axes, axis, goal, direction, w2, gain):",
             unpack("v", n, "q"),
             "    tx, ty, tz = tip", "    ax, ay, az = axis", "    gx, gy, gz = goal",
             "    dx, dy, dz = direction"]
    add = lines.append
    for i in range(n - 1, -1, -1):
        lo, hi = float(lower[i]), float(upper[i])
        if lo == hi:
            continue
        add(f"    kx, ky, kz, px, py, pz, _ = axes[{i}]")
        if not revolute[i]:
            add(f"    new = v{i} + gain * (kx * (gx - tx) + ky * (gy - ty) + kz * (gz - tz))")
            add(f"    new = {clamped('new', lo, hi)}")
            add(f"    delta = new - v{i}")
            add(f"    v{i} = new")
            add("    tx += kx * delta")
            add("    ty += ky * delta")
            add("    tz += kz * delta")
            continue
        add("    rx = tx - px")
        add("    ry = ty - py")
        add("    rz = tz - pz")
        add("    bx = gx - px")
        add("    by = gy - py")
        add("    bz = gz - pz")
        add("    kr = kx * rx + ky * ry + kz * rz")
        add("    kb = kx * bx + ky * by + kz * bz")
        add("    ka = kx * ax + ky * ay + kz * az")
        add("    kd = kx * dx + ky * dy + kz * dz")
        add("    big_a = (bx * rx + by * ry + bz * rz - kb * kr) + w2 * ("
            "dx * ax + dy * ay + dz * az - kd * ka)")
        add("    big_b = (bx * (ky * rz - kz * ry) + by * (kz * rx - kx * rz) + bz * (kx * ry - "
            "ky * rx) + w2 * (dx * (ky * az - kz * ay) + dy * (kz * ax - kx * az) + dz * (kx * "
            "ay - ky * ax)))")
        add("    if big_a != 0.0 or big_b != 0.0:")
        add(f"        new = v{i} + gain * atan2(big_b, big_a)")
        add(f"        new = {clamped('new', lo, hi)}")
        add(f"        delta = new - v{i}")
        add("        if delta != 0.0:")
        add(f"            v{i} = new")
        add("            c = cos(delta)")
        add("            s = sin(delta)")
        add("            k = kr * (1.0 - c)")
        add("            tx = px + rx * c + (ky * rz - kz * ry) * s + kx * k")
        add("            ty = py + ry * c + (kz * rx - kx * rz) * s + ky * k")
        add("            tz = pz + rz * c + (kx * ry - ky * rx) * s + kz * k")
        add("            k = ka * (1.0 - c)")
        add("            ax, ay, az = (ax * c + (ky * az - kz * ay) * s + kx * k, "
            "ay * c + (kz * ax - kx * az) * s + ky * k, "
            "az * c + (kx * ay - ky * ax) * s + kz * k)")
    add(f"    return [{', '.join(f'v{i}' for i in range(n))}], (tx, ty, tz), (ax, ay, az)")
    source = "\n".join(lines) + "\n"
    namespace = compiled(source, "ccd sweep",
                          {"cos": math.cos, "sin": math.sin, "atan2": math.atan2})
    return namespace["ccd_sweep"], source


def compile_pattern_trial(joints, tip_offset, tool_axis, lower, upper) -> tuple:
    """Generated ``pattern_trial(s, d, factor, goal, direction, w2)`` for one chain: the pose
    s + factor·d clamped into the limits (written in as numbers) and its cost |goal − tip|²
    + w2·|direction − tool axis|², as ``(cost, pose)``: one trial of a CCD pattern move
    (:meth:`servokin.kinematics.methods.ccd.CCD.pose_step`), the clamp,
    :func:`~servokin.kinematics.codegen.forward.compile_tip_and_tool`'s pass and
    ``PoseProblem.cost`` in one function, their arithmetic in the same order.
    Returns (function, source)."""
    n = len(joints)
    w = Writer()
    tip, axis = backward(w, joints, tip_offset, tool_axis)
    tx, ty, tz, ax, ay, az = (literal(v) for v in (*tip, *axis))
    cost = (f"(({tx}) - gx) ** 2 + (({ty}) - gy) ** 2 + (({tz}) - gz) ** 2 + w2 * ("
            f"(({ax}) - bx) ** 2 + (({ay}) - by) ** 2 + (({az}) - bz) ** 2)")
    lines = ["def pattern_trial(s, d, factor, goal, direction, w2):",
             unpack("s", n, "s"), unpack("d", n, "d"),
             "    gx, gy, gz = goal", "    bx, by, bz = direction"]
    for i in range(n):
        lo, hi = float(lower[i]), float(upper[i])
        lines += [f"    q{i} = s{i} + factor * d{i}",
                  f"    q{i} = {clamped(f'q{i}', lo, hi)}"]
    lines += [*body(w, cost), f"    return {cost}, [{', '.join(f'q{i}' for i in range(n))}]",
              ""]
    source = "\n".join(lines)
    namespace = compiled(source, "trial", {"cos": math.cos, "sin": math.sin})
    return namespace["pattern_trial"], source
