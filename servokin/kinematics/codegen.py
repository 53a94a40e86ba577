"""Compile a chain's forward kinematics and Jacobian into straight-line Python.

Solvers evaluate FK and the Jacobian of the same chain thousands of times per second, on
3-vectors where numpy's per-call cost dominates. The interpreted loop in
:mod:`~servokin.kinematics.chain` spends most of its time multiplying by the zeros and ones of
a square-mounted arm (identity base frame, principal axes, offsets along one axis). Here the
chain is unrolled once, symbolically, with those constants folded away, and the remaining
arithmetic is written out as a small function and compiled. For the study's arm the tip comes
down to a few dozen multiplications.

The generated code is plain arithmetic on floats (``cos``/``sin`` of the joint values, sums of
products with the file's constants): no loops, no calls besides the two trig functions. The
tests hold it equal to the interpreted loop and to an independent numpy reference, for arms
with tilted axes, fixed rotations and prismatic joints. ``source`` keeps the text for reading.

Two solver steps are unrolled per chain the same way, with the chain's limits and step caps
written in: damped least squares and the Jacobian (pseudo-)inverse method. Each computes the
same numbers in the same order as its reference in :mod:`~servokin.kinematics.iterative`
(the tests hold them equal bit for bit) and hands the rare branches back to it.
"""

from __future__ import annotations

import functools
import math
import re

from .constants import (DLS_DAMPING_SCALE, DLS_ERROR_DAMPING, DLS_MANIPULABILITY_FRACTION,
                        DLS_SINGULAR_FADE, INVERSE_MIN_CONDITION, PINV_GRAM_CONDITION,
                        PINV_RCOND)
from .description import IDENTITY, PRISMATIC
from .linalg3 import pinv_times, rank2_gram_pinv_times

Value = float | str     # a folded constant, or the name of a variable in the generated code


class _Writer:
    """Emits ``name = expression`` lines, folding constant zeros and ones as it goes."""

    def __init__(self) -> None:
        self.lines: list[tuple[str, str]] = []
        self.count = 0
        self.seen: dict[str, str] = {}

    def var(self, expression: str, prefix: str = "t") -> str:
        if expression in self.seen:            # the same sum twice: compute it once
            return self.seen[expression]
        name = f"{prefix}{self.count}"
        self.count += 1
        self.lines.append((name, expression))
        self.seen[expression] = name
        return name

    def combo(self, terms, constant: float = 0.0) -> Value:
        """Σ coef·a·b + constant, for terms (coef, a, b) with a, b Values; folded."""
        const = constant
        parts: list[tuple[float, str]] = []
        for coef, a, b in terms:
            if isinstance(a, float):
                coef *= a
                a = None
            elif a.startswith("-"):
                coef, a = -coef, a[1:]
            if isinstance(b, float):
                coef *= b
                b = None
            elif b.startswith("-"):
                coef, b = -coef, b[1:]
            if coef == 0.0:
                continue
            symbols = [s for s in (a, b) if s is not None]
            if not symbols:
                const += coef
                continue
            parts.append((coef, "*".join(symbols)))
        if not parts:
            return const
        if const == 0.0 and len(parts) == 1 and abs(parts[0][0]) == 1.0 \
                and "*" not in parts[0][1]:
            # A lone variable, or its negation: no new line; a later sum absorbs the sign.
            return parts[0][1] if parts[0][0] == 1.0 else "-" + parts[0][1]
        text = ""
        for coef, product in parts:
            if coef == 1.0:
                piece = product
                sign = "+"
            elif coef == -1.0:
                piece = product
                sign = "-"
            elif coef < 0.0:
                piece = f"{-coef!r}*{product}"
                sign = "-"
            else:
                piece = f"{coef!r}*{product}"
                sign = "+"
            text = (f"-{piece}" if sign == "-" else piece) if not text else f"{text} {sign} {piece}"
        if const != 0.0:
            text = f"{text} {'-' if const < 0 else '+'} {abs(const)!r}"
        return self.var(text)


def _matmul(w: _Writer, r: list[Value], m: list[Value]) -> list[Value]:
    """r · m for row-major 3x3 lists of Values."""
    return [w.combo([(1.0, r[3 * i + k], m[3 * k + j]) for k in range(3)])
            for i in range(3) for j in range(3)]


def _literal(value: Value) -> str:
    return repr(value) if isinstance(value, float) else value


def _unpack(prefix: str, n: int, source: str) -> str:
    """The line unpacking the n-sequence ``source`` into prefix0 .. prefix{n-1}."""
    return f"    {', '.join(f'{prefix}{i}' for i in range(n))}{',' if n == 1 else ''} = {source}"


def _clamped(name: str, lo, hi) -> str:
    """The expression for ``name`` clamped into [lo, hi] (numbers, or their text)."""
    lo, hi = _literal(lo), _literal(hi)
    return f"{lo} if {name} < {lo} else {hi} if {name} > {hi} else {name}"


def _compiled(source: str, label: str, namespace: dict) -> dict:
    """``namespace`` after running the generated ``source`` in it (``label`` names it in
    tracebacks): the functions it defines."""
    exec(compile(source, f"<servokin {label}>", "exec"), namespace)  # noqa: S102 - our own text
    return namespace


def _forward(w: _Writer, joints, tip_offset):
    """Unroll the chain: per joint (axis, point) Values, the tip, and the last frame's
    rotation (row-major 3x3 Values)."""
    r: list[Value] = [float(v) for v in IDENTITY]
    p: list[Value] = [0.0, 0.0, 0.0]
    axes = []
    for i, joint in enumerate(joints):
        ox, oy, oz = joint.origin
        p = [w.combo([(1.0, p[k], 1.0), (ox, r[3 * k], 1.0), (oy, r[3 * k + 1], 1.0),
                      (oz, r[3 * k + 2], 1.0)]) for k in range(3)]
        if joint.rotation != IDENTITY:
            r = _matmul(w, r, [float(v) for v in joint.rotation])
        kx, ky, kz = joint.axis
        axis = [w.combo([(kx, r[3 * k], 1.0), (ky, r[3 * k + 1], 1.0), (kz, r[3 * k + 2], 1.0)])
                for k in range(3)]
        axes.append((axis, p, joint.kind != PRISMATIC))
        if joint.kind == PRISMATIC:
            p = [w.combo([(1.0, p[k], 1.0), (1.0, axis[k], f"q{i}")]) for k in range(3)]
            continue
        c = w.var(f"cos(q{i})", "c")
        s = w.var(f"sin(q{i})", "s")
        # Rodrigues: Rot(k, q) = k kᵀ (1 − c) + c I + s [k]×, entries linear in c and s.
        k = (kx, ky, kz)
        cross = ((0.0, -kz, ky), (kz, 0.0, -kx), (-ky, kx, 0.0))
        m = [w.combo([((1.0 if a == b else 0.0) - k[a] * k[b], c, 1.0),
                      (cross[a][b], s, 1.0)], k[a] * k[b])
             for a in range(3) for b in range(3)]
        r = _matmul(w, r, m)
    ox, oy, oz = tip_offset
    tip = [w.combo([(1.0, p[k], 1.0), (ox, r[3 * k], 1.0), (oy, r[3 * k + 1], 1.0),
                    (oz, r[3 * k + 2], 1.0)]) for k in range(3)]
    return axes, tip, r


def _body(w: _Writer, result: str) -> list[str]:
    """The writer's lines that ``result`` needs, in order, indented for a function body."""
    needed = set(re.findall(r"[A-Za-z_]\w*", result))
    kept = []
    for var, expression in reversed(w.lines):
        if var in needed:
            kept.append((var, expression))
            needed.update(re.findall(r"[A-Za-z_]\w*", expression))
    return [f"    {var} = {expression}" for var, expression in reversed(kept)]


def _function(name: str, size: int, w: _Writer, result: str) -> str:
    """Source of ``def name(q)``, keeping only the lines the result needs."""
    unpack = ", ".join(f"q{i}" for i in range(size))
    return "\n".join([f"def {name}(q):", f"    {unpack}{',' if size == 1 else ''} = q",
                      *_body(w, result), f"    return {result}", ""])


def compile_chain(joints, tip_offset) -> tuple[dict, str]:
    """Generated ``tip_position``, ``tip_and_axes`` and ``tip_and_jacobian`` for a chain
    (``tip_position`` from the tip inward, :func:`_backward`; the others need every joint's
    axis in the base frame, so they compose the frames from the root out).

    Same contracts as the interpreted methods of :class:`~servokin.kinematics.chain.Chain`.
    Returns the functions by name and their source.
    """
    size = len(joints)
    sources = []

    w = _Writer()
    tip, _ = _backward(w, joints, tip_offset, (0.0, 0.0, 0.0))
    tip_text = "(" + ", ".join(_literal(v) for v in tip) + ")"
    sources.append(_function("tip_position", size, w, tip_text))

    w = _Writer()
    axes, tip, _ = _forward(w, joints, tip_offset)
    entries = []
    for axis, point, revolute in axes:
        entries.append("(" + ", ".join(_literal(v) for v in (*axis, *point)) + f", {revolute})")
    tip_text = "(" + ", ".join(_literal(v) for v in tip) + ")"
    sources.append(_function("tip_and_axes", size, w, f"{tip_text}, [{', '.join(entries)}]"))

    w = _Writer()
    axes, tip, _ = _forward(w, joints, tip_offset)
    rows = ([], [], [])
    for axis, point, revolute in axes:
        if revolute:
            d = [w.combo([(1.0, tip[k], 1.0), (-1.0, point[k], 1.0)]) for k in range(3)]
            column = (w.combo([(1.0, axis[1], d[2]), (-1.0, axis[2], d[1])]),
                      w.combo([(1.0, axis[2], d[0]), (-1.0, axis[0], d[2])]),
                      w.combo([(1.0, axis[0], d[1]), (-1.0, axis[1], d[0])]))
        else:
            column = tuple(axis)
        for row, value in zip(rows, column):
            row.append(_literal(value))
    tip_text = "(" + ", ".join(_literal(v) for v in tip) + ")"
    result = f"{tip_text}, " + ", ".join("[" + ", ".join(row) + "]" for row in rows)
    sources.append(_function("tip_and_jacobian", size, w, result))

    source = "\n".join(sources)
    namespace = _compiled(source, "chain", {"cos": math.cos, "sin": math.sin})
    return {name: namespace[name] for name in
            ("tip_position", "tip_and_axes", "tip_and_jacobian")}, source


def _backward(w: _Writer, joints, point, direction):
    """Unroll the chain from the tip inward: ``point`` and ``direction`` (in the last joint's
    frame) carried into the base frame, joint by joint, as Values. Each joint's frame is
    its origin, its fixed rotation, then its own turn (or slide) about its axis, so a vector
    takes the turn first; a 3-vector through a 3x3 is 9 products where :func:`_forward`
    composes 3x3 rotations (27), which a tip and one direction do not need."""
    p: list[Value] = [float(v) for v in point]
    d: list[Value] = [float(v) for v in direction]

    def turned(m, v, shift=(0.0, 0.0, 0.0)):
        return [w.combo([(1.0, m[3 * a + b], v[b]) for b in range(3)], shift[a])
                for a in range(3)]

    for i in range(len(joints) - 1, -1, -1):
        joint = joints[i]
        k = tuple(float(v) for v in joint.axis)
        origin = tuple(float(v) for v in joint.origin)
        fixed = joint.rotation != IDENTITY
        # the origin joins the last sum that p goes through at this joint
        last = (0.0, 0.0, 0.0) if fixed else origin
        if joint.kind == PRISMATIC:
            p = [w.combo([(1.0, p[a], 1.0), (k[a], f"q{i}", 1.0)], last[a]) for a in range(3)]
        else:
            c = w.var(f"cos(q{i})", "c")
            s = w.var(f"sin(q{i})", "s")
            cross = ((0.0, -k[2], k[1]), (k[2], 0.0, -k[0]), (-k[1], k[0], 0.0))
            m = [w.combo([((1.0 if a == b else 0.0) - k[a] * k[b], c, 1.0),
                          (cross[a][b], s, 1.0)], k[a] * k[b])
                 for a in range(3) for b in range(3)]
            p, d = turned(m, p, last), turned(m, d)
        if fixed:
            rotation = [float(v) for v in joint.rotation]
            p, d = turned(rotation, p, origin), turned(rotation, d)
    return p, d


def compile_tip_and_tool(joints, tip_offset, tool_axis) -> tuple:
    """Generated ``tip_and_tool(q)``: the tip and the unit tool axis in the base frame,
    ``(tx, ty, tz, ax, ay, az)``, in one pass (``tool_axis`` is in the last joint's frame).

    What every pose-goal check needs; one pass from the tip inward (:func:`_backward`),
    about half the products of the forward pass on the SO-101. Returns (function, source).
    """
    w = _Writer()
    tip, axis = _backward(w, joints, tip_offset, tool_axis)
    source = _function("tip_and_tool", len(joints), w,
                       "(" + ", ".join(_literal(v) for v in (*tip, *axis)) + ")")
    namespace = _compiled(source, "tool", {"cos": math.cos, "sin": math.sin})
    return namespace["tip_and_tool"], source


def compile_pattern_trial(joints, tip_offset, tool_axis, lower, upper) -> tuple:
    """Generated ``pattern_trial(s, d, factor, goal, direction, w2)`` for one chain: the pose
    s + factor·d clamped into the limits (written in as numbers) and its cost |goal − tip|²
    + w2·|direction − tool axis|², as ``(cost, pose)``: one trial of a CCD pattern move
    (:func:`servokin.kinematics.pose._ccd_search`), the clamp, :func:`compile_tip_and_tool`'s
    pass and ``pose._Problem.cost`` in one function, their arithmetic in the same order.
    Returns (function, source)."""
    n = len(joints)
    w = _Writer()
    tip, axis = _backward(w, joints, tip_offset, tool_axis)
    tx, ty, tz, ax, ay, az = (_literal(v) for v in (*tip, *axis))
    cost = (f"(({tx}) - gx) ** 2 + (({ty}) - gy) ** 2 + (({tz}) - gz) ** 2 + w2 * ("
            f"(({ax}) - bx) ** 2 + (({ay}) - by) ** 2 + (({az}) - bz) ** 2)")
    lines = ["def pattern_trial(s, d, factor, goal, direction, w2):",
             _unpack("s", n, "s"), _unpack("d", n, "d"),
             "    gx, gy, gz = goal", "    bx, by, bz = direction"]
    for i in range(n):
        lo, hi = float(lower[i]), float(upper[i])
        lines += [f"    q{i} = s{i} + factor * d{i}",
                  f"    q{i} = {_clamped(f'q{i}', lo, hi)}"]
    lines += [*_body(w, cost), f"    return {cost}, [{', '.join(f'q{i}' for i in range(n))}]",
              ""]
    source = "\n".join(lines)
    namespace = _compiled(source, "trial", {"cos": math.cos, "sin": math.sin})
    return namespace["pattern_trial"], source


def compile_dls_step(lower, upper, caps, reach: float) -> tuple:
    """A damped-least-squares step for one chain, unrolled over its joints.

    The same arithmetic, in the same order, as
    :func:`servokin.kinematics.iterative.dls_step` (the reference, which the tests hold it
    equal to), with the chain's limits, step caps and reach written in as numbers.
    ``step(q, jx, jy, jz, ex, ey, ez, err, gain)`` returns the new pose, or None when a joint
    resting on a limit is pushed further (the caller then takes the locking step).
    The DLS constants are written in as numbers too. Returns (function, source).
    """
    n = len(lower)
    w0 = DLS_MANIPULABILITY_FRACTION * reach * reach * reach
    lines = ["def dls_step(q, jx, jy, jz, ex, ey, ez, err, gain):"]
    add = lines.append
    lines += [_unpack("v", n, "q"), _unpack("x", n, "jx"), _unpack("y", n, "jy"),
              _unpack("z", n, "jz")]

    def total(term: str) -> str:
        # Left to right from 0.0, as the reference's running sums.
        return "0.0 + " + " + ".join(term.format(i=i) for i in range(n))

    add(f"    a00 = {total('x{i} * x{i}')}")
    add(f"    a01 = {total('x{i} * y{i}')}")
    add(f"    a02 = {total('x{i} * z{i}')}")
    add(f"    a11 = {total('y{i} * y{i}')}")
    add(f"    a12 = {total('y{i} * z{i}')}")
    add(f"    a22 = {total('z{i} * z{i}')}")
    add("    c00 = a11 * a22 - a12 * a12")
    add("    det = a00 * c00 + a01 * (a02 * a12 - a01 * a22) + a02 * (a01 * a12 - a02 * a11)")
    add("    w = sqrt(det) if det > 0.0 else 0.0")
    add(f"    damping = {DLS_ERROR_DAMPING!r} * err * err")
    add(f"    if w < {w0!r}:")
    add(f"        lam = {DLS_DAMPING_SCALE!r} * {reach!r} * (1.0 - w / {w0!r})")
    add(f"        fade = err / ({DLS_SINGULAR_FADE!r} * {reach!r})")
    add("        damping += lam * lam * (fade if fade < 1.0 else 1.0)")
    add("    a00 += damping")
    add("    a11 += damping")
    add("    a22 += damping")
    add("    c00 = a11 * a22 - a12 * a12")
    add("    c01 = a02 * a12 - a01 * a22")
    add("    c02 = a01 * a12 - a02 * a11")
    add("    det = a00 * c00 + a01 * c01 + a02 * c02")
    add("    if det <= 0.0:")
    add("        return list(q)")
    add("    c11 = a00 * a22 - a02 * a02")
    add("    c12 = a01 * a02 - a00 * a12")
    add("    c22 = a00 * a11 - a01 * a01")
    add("    inv = gain / det")
    # (JJᵀ + λ²I)⁻¹ e as u0..u2 (y0.. are the Jacobian's second row).
    add("    u0 = (c00 * ex + c01 * ey + c02 * ez) * inv")
    add("    u1 = (c01 * ex + c11 * ey + c12 * ez) * inv")
    add("    u2 = (c02 * ex + c12 * ey + c22 * ez) * inv")
    add("    biggest = 0.0")
    for i in range(n):
        lo, hi, cap = repr(float(lower[i])), repr(float(upper[i])), repr(float(caps[i]))
        add(f"    d{i} = x{i} * u0 + y{i} * u1 + z{i} * u2")
        add(f"    if d{i} > 0.0:")
        add(f"        if v{i} >= {hi}:")
        add("            return None")
        add(f"        size = d{i} / {cap}")
        add(f"    elif d{i} < 0.0:")
        add(f"        if v{i} <= {lo}:")
        add("            return None")
        add(f"        size = -d{i} / {cap}")
        add("    else:")
        add("        size = 0.0")
        add("    if size > biggest:")
        add("        biggest = size")
    add("    scale = 1.0 / biggest if biggest > 1.0 else 1.0")
    outs = []
    for i in range(n):
        lo, hi = repr(float(lower[i])), repr(float(upper[i]))
        add(f"    v{i} += d{i} * scale")
        outs.append(f"({_clamped(f'v{i}', lo, hi)})")
    add(f"    return [{', '.join(outs)}]")
    source = "\n".join(lines) + "\n"
    namespace = _compiled(source, "dls step", {"sqrt": math.sqrt})
    return namespace["dls_step"], source


def _solve_sym_lines(a, e, out) -> list[str]:
    """Lines setting ``out`` to y with A y = e (linalg3.solve_sym, same order), returning None
    from the step where A is singular. ``a``: the names of a00, a01, a02, a11, a12, a22."""
    a00, a01, a02, a11, a12, a22 = a
    ex, ey, ez = e
    return [f"m00 = {a11} * {a22} - {a12} * {a12}",
            f"m01 = {a02} * {a12} - {a01} * {a22}",
            f"m02 = {a01} * {a12} - {a02} * {a11}",
            f"mdet = {a00} * m00 + {a01} * m01 + {a02} * m02",
            "if mdet == 0.0:",
            "    return None",
            f"m11 = {a00} * {a22} - {a02} * {a02}",
            f"m12 = {a01} * {a02} - {a00} * {a12}",
            f"m22 = {a00} * {a11} - {a01} * {a01}",
            "minv = 1.0 / mdet",
            f"{out[0]} = (m00 * {ex} + m01 * {ey} + m02 * {ez}) * minv",
            f"{out[1]} = (m01 * {ex} + m11 * {ey} + m12 * {ez}) * minv",
            f"{out[2]} = (m02 * {ex} + m12 * {ey} + m22 * {ez}) * minv"]


def _cross(a, b) -> tuple[str, str, str]:
    return (f"{a[1]} * {b[2]} - {a[2]} * {b[1]}", f"{a[2]} * {b[0]} - {a[0]} * {b[2]}",
            f"{a[0]} * {b[1]} - {a[1]} * {b[0]}")


def _rank2_lines() -> list[str]:
    """Lines setting u0, u1, u2 to (J Jᵀ)⁺ g·e from a00 .. a22 and gx, gy, gz, the same
    arithmetic as linalg3.rank2_gram_pinv_times; where that returns None (the reference then
    takes numpy's SVD) the step returns None."""
    lines = ["mean = (a00 + a11 + a22) / 3.0",
             "p1 = a01 * a01 + a02 * a02 + a12 * a12",
             "b00 = a00 - mean",
             "b11 = a11 - mean",
             "b22 = a22 - mean",
             "p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * p1",
             "if not p2 > 0.0 or not mean > 0.0:",
             "    return None",
             "p = sqrt(p2 / 6.0)",
             "det_b = (b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)"
             " + a02 * (a01 * a12 - b11 * a02)) / (p * p * p)",
             "r = det_b / 2.0",
             "phi = acos(1.0 if r > 1.0 else -1.0 if r < -1.0 else r) / 3.0",
             "largest = mean + 2.0 * p * cos(phi)",
             f"smallest = mean + 2.0 * p * cos(phi + {2.0 * math.pi / 3.0!r})",
             "middle = 3.0 * mean - largest - smallest",
             f"cutoff = {PINV_RCOND * PINV_RCOND!r} * largest",
             "if middle <= cutoff or middle - smallest <= 1e-06 * largest:",
             "    return None",
             "if smallest > cutoff:",
             *("    " + line for line in _solve_sym_lines(
                 ("a00", "a01", "a02", "a11", "a12", "a22"), ("gx", "gy", "gz"),
                 ("u0", "u1", "u2"))),
             "else:",
             "    s00 = a00 - smallest",
             "    s11 = a11 - smallest",
             "    s22 = a22 - smallest",
             "    size = 0.0",
             "    found = False"]
    rows = (("s00", "a01", "a02"), ("a01", "s11", "a12"), ("a02", "a12", "s22"))
    for a, b in ((0, 1), (0, 2), (1, 2)):
        w = _cross(rows[a], rows[b])
        lines += [f"    w0 = {w[0]}", f"    w1 = {w[1]}", f"    w2 = {w[2]}",
                  "    m = w0 * w0 + w1 * w1 + w2 * w2",
                  "    if m > size:",
                  "        bx, by, bz, size, found = w0, w1, w2, m, True"]
    lines += ["    if not found:",
              "        return None",
              "    norm = sqrt(size)",
              "    ux, uy, uz = bx / norm, by / norm, bz / norm",
              "    c = largest",
              "    h00 = a00 + c * ux * ux",
              "    h01 = a01 + c * ux * uy",
              "    h02 = a02 + c * ux * uz",
              "    h11 = a11 + c * uy * uy",
              "    h12 = a12 + c * uy * uz",
              "    h22 = a22 + c * uz * uz",
              *("    " + line for line in _solve_sym_lines(
                  ("h00", "h01", "h02", "h11", "h12", "h22"), ("gx", "gy", "gz"),
                  ("y0_", "y1_", "y2_"))),
              "    k = (ux * gx + uy * gy + uz * gz) / (smallest + c)",
              "    u0 = y0_ - k * ux",
              "    u1 = y1_ - k * uy",
              "    u2 = y2_ - k * uz"]
    return lines


def _gram_lines(n: int, x: str, y: str, z: str) -> list[str]:
    """J Jᵀ as a00 .. a22 over the columns named x{i}, y{i}, z{i}; sums left to right from
    0.0, as linalg3.gram's running sums."""
    def total(term: str) -> str:
        return "0.0 + " + " + ".join(term.format(x=x, y=y, z=z, i=i) for i in range(n))
    return [f"a00 = {total('{x}{i} * {x}{i}')}",
            f"a01 = {total('{x}{i} * {y}{i}')}",
            f"a02 = {total('{x}{i} * {z}{i}')}",
            f"a11 = {total('{y}{i} * {y}{i}')}",
            f"a12 = {total('{y}{i} * {z}{i}')}",
            f"a22 = {total('{z}{i} * {z}{i}')}",
            "c00 = a11 * a22 - a12 * a12",
            "c01 = a02 * a12 - a01 * a22",
            "c02 = a01 * a12 - a02 * a11",
            "det = a00 * c00 + a01 * c01 + a02 * c02",
            "diag = a00 * a11 * a22"]


def _transpose_lines(n: int, x: str, y: str, z: str) -> list[str]:
    return [f"d{i} = {x}{i} * u0 + {y}{i} * u1 + {z}{i} * u2" for i in range(n)]


def _tall_lines(x: str, y: str, z: str) -> list[str]:
    """For three columns x{i}, y{i}, z{i} of which at most two are non-zero: lines setting
    d0 .. d2 and ``tall = True`` by the normal equations over the non-zero ones, one or two
    (linalg3.tall_pinv_times), or leaving ``tall = False`` where those are ill-conditioned or
    no column is free."""
    lines = [f"f{i} = {x}{i} != 0.0 or {y}{i} != 0.0 or {z}{i} != 0.0" for i in range(3)]
    lines.append("tall = False")
    keyword = "if"
    for a in range(3):
        others = [i for i in range(3) if i != a]
        lines += [f"{keyword} f{a} and not (f{others[0]} or f{others[1]}):",
                  f"    aa = {x}{a} * {x}{a} + {y}{a} * {y}{a} + {z}{a} * {z}{a}",
                  f"    d{a} = ({x}{a} * gx + {y}{a} * gy + {z}{a} * gz) / aa",
                  f"    d{others[0]} = d{others[1]} = 0.0",
                  "    tall = True"]
        keyword = "elif"
    for a, b in ((0, 1), (0, 2), (1, 2)):
        (off,) = [i for i in range(3) if i not in (a, b)]
        lines += [f"elif f{a} and f{b} and not f{off}:",
                  f"    aa = {x}{a} * {x}{a} + {y}{a} * {y}{a} + {z}{a} * {z}{a}",
                  f"    ae = {x}{a} * gx + {y}{a} * gy + {z}{a} * gz",
                  f"    bb = {x}{b} * {x}{b} + {y}{b} * {y}{b} + {z}{b} * {z}{b}",
                  f"    ab = {x}{a} * {x}{b} + {y}{a} * {y}{b} + {z}{a} * {z}{b}",
                  f"    be = {x}{b} * gx + {y}{b} * gy + {z}{b} * gz",
                  "    det = aa * bb - ab * ab",
                  f"    if det > {PINV_GRAM_CONDITION!r} * aa * bb:",
                  f"        d{a} = (bb * ae - ab * be) / det",
                  f"        d{b} = (aa * be - ab * ae) / det",
                  f"        d{off} = 0.0",
                  "        tall = True"]
    return lines


def compile_jacobian_step(lower, upper, caps) -> tuple:
    """A step of the Jacobian (pseudo-)inverse method for one chain, unrolled over its joints.

    The same arithmetic, in the same order, as
    :func:`servokin.kinematics.iterative.gradient_step` with the ``jacobian`` direction (the
    reference, which the tests hold it equal to bit for bit): ΔX = J⁻¹ g·e for a square,
    well-conditioned J, else J⁺ g·e (linalg3.pinv_times: the normal equations, or the
    truncated inverse of J Jᵀ near a singularity); joints that the step pushes past the limit
    they rest on are locked (their columns zeroed) and the step recomputed without them; then
    the step is capped and clamped, with the chain's limits and step caps written in as
    numbers. For a 3-joint chain every branch but the SVD is written out; longer chains call
    linalg3 for the pseudo-inverse's rarer branches.

    ``step(q, jx, jy, jz, ex, ey, ez, err, gain)`` returns the new pose, or None where the
    reference goes to numpy's SVD (the caller then takes the reference step).
    Returns (function, source).
    """
    n = len(lower)
    lines = ["def jacobian_step(q, jx, jy, jz, ex, ey, ez, err, gain):"]
    add = lines.append
    lines += [_unpack("v", n, "q"), _unpack("x", n, "jx"), _unpack("y", n, "jy"),
              _unpack("z", n, "jz")]
    comma = "," if n == 1 else ""
    add("    gx = gain * ex")
    add("    gy = gain * ey")
    add("    gz = gain * ez")
    ds = ", ".join(f"d{i}" for i in range(n)) + comma
    indent = "    "
    if n == 3:
        # J⁻¹ g·e by Cramer while |det J| stays above INVERSE_MIN_CONDITION of the product
        # of the column norms (linalg3.inverse_times).
        add("    c00 = y1 * z2 - y2 * z1")
        add("    c01 = y2 * z0 - y0 * z2")
        add("    c02 = y0 * z1 - y1 * z0")
        add("    det = x0 * c00 + x1 * c01 + x2 * c02")
        add("    norms = sqrt((x0 * x0 + y0 * y0 + z0 * z0) * (x1 * x1 + y1 * y1 + z1 * z1)"
            " * (x2 * x2 + y2 * y2 + z2 * z2))")
        add(f"    if norms != 0.0 and not abs(det) <= {INVERSE_MIN_CONDITION!r} * norms:")
        add("        inv = 1.0 / det")
        add("        d0 = (c00 * gx + (x2 * z1 - x1 * z2) * gy + (x1 * y2 - x2 * y1) * gz) * inv")
        add("        d1 = (c01 * gx + (x0 * z2 - x2 * z0) * gy + (x2 * y0 - x0 * y2) * gz) * inv")
        add("        d2 = (c02 * gx + (x1 * z0 - x0 * z1) * gy + (x0 * y1 - x1 * y0) * gz) * inv")
        add("    else:")
        indent = "        "

    # J⁺ g·e as linalg3.pinv_times: Jᵀ (J Jᵀ)⁻¹ while J Jᵀ is well conditioned (its solve
    # cannot meet a zero determinant there).
    well = [f"if diag > 0.0 and det > {PINV_GRAM_CONDITION!r} * diag:",
            "    inv = 1.0 / det",
            "    c11 = a00 * a22 - a02 * a02",
            "    c12 = a01 * a02 - a00 * a12",
            "    c22 = a00 * a11 - a01 * a01",
            "    u0 = (c00 * gx + c01 * gy + c02 * gz) * inv",
            "    u1 = (c01 * gx + c11 * gy + c12 * gz) * inv",
            "    u2 = (c02 * gx + c12 * gy + c22 * gz) * inv",
            *("    " + line for line in _transpose_lines(n, "x", "y", "z"))]
    body = _gram_lines(n, "x", "y", "z") + well
    every_column = " and ".join(f"(x{i} != 0.0 or y{i} != 0.0 or z{i} != 0.0)" for i in range(n))
    if n == 3:
        # Every column non-zero: nothing to leave out, so on to the truncated inverse.
        body += [f"elif {every_column}:",
                 *("    " + line for line in _rank2_lines()),
                 *("    " + line for line in _transpose_lines(n, "x", "y", "z"))]
    body += ["else:",
             f"    {ds} = pinv_times(jx, jy, jz, gx, gy, gz)"]
    for line in body:
        add(indent + line)

    # Joints resting on a limit that the step pushes further are locked (gradient_step).
    add("    biggest = 0.0")
    for i in range(n):
        lo, hi, cap = repr(float(lower[i])), repr(float(upper[i])), repr(float(caps[i]))
        add(f"    if d{i} > 0.0:")
        add(f"        l{i} = v{i} >= {hi}")
        add(f"        size = d{i} / {cap}")
        add("    else:")
        add(f"        l{i} = d{i} < 0.0 and v{i} <= {lo}")
        add(f"        size = d{i} / -{cap}")
        add("    if size > biggest:")
        add("        biggest = size")
    some = " or ".join(f"l{i}" for i in range(n))
    every = " and ".join(f"l{i}" for i in range(n))
    add(f"    if ({some}) and not ({every}):")
    for r in "xyz":
        add("        " + ", ".join(f"k{r}{i}" for i in range(n)) + comma + " = "
            + ", ".join(f"0.0 if l{i} else {r}{i}" for i in range(n)) + comma)
    if n == 3:
        # inverse_times gives None on a zeroed column (the product of column norms is 0), so
        # the locked step is pinv_times on the zeroed J: J Jᵀ is then of rank two at most and
        # the normal equations over the free columns decide. Its other branches (J Jᵀ well
        # conditioned all the same, no free column, the free columns all but parallel) are
        # left to the reference step.
        recompute = _gram_lines(n, "kx", "ky", "kz") + [
            well[0], "    return None",
            *_tall_lines("kx", "ky", "kz"),
            "if not tall:",
            "    return None"]
        for line in recompute:
            add("        " + line)
    else:
        zeroed = ", ".join("[" + ", ".join(f"k{r}{i}" for i in range(n)) + "]" for r in "xyz")
        add(f"        {ds} = pinv_times({zeroed}, gx, gy, gz)")
    for i in range(n):
        add(f"        if l{i}:")
        add(f"            d{i} = 0.0")
    add("        biggest = max(" + ", ".join(
        f"abs(d{i}) / {float(caps[i])!r}" for i in range(n)) + ")")
    add("    scale = 1.0 / biggest if biggest > 1.0 else 1.0")
    outs = []
    for i in range(n):
        lo, hi = repr(float(lower[i])), repr(float(upper[i]))
        add(f"    v{i} += d{i} * scale")
        outs.append(f"({_clamped(f'v{i}', lo, hi)})")
    add(f"    return [{', '.join(outs)}]")
    source = "\n".join(lines) + "\n"
    namespace = _compiled(source, "jacobian step",
                          {"sqrt": math.sqrt, "acos": math.acos, "cos": math.cos,
                           "pinv_times": pinv_times, "rank2": rank2_gram_pinv_times})
    return namespace["jacobian_step"], source


def compile_pose_system(joints, tip_offset, tool_axis) -> tuple:
    """Generated pose-goal functions for one chain with a tool axis: ``pose_system``,
    ``pose_gradient`` and ``tip_axes_and_tool``. Returns (functions by name, source).

    ``pose_system(q, gx, gy, gz, bx, by, bz, w)`` is the stacked least-squares system of a
    position + direction goal (see :mod:`~servokin.kinematics.pose`) at pose ``q``: the target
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
    all three to the references in :mod:`~servokin.kinematics.pose`.
    """
    n = len(joints)
    kx, ky, kz = tool_axis
    w = _Writer()
    axes, tip, r = _forward(w, joints, tip_offset)
    axis = [w.combo([(kx, r[3 * k], 1.0), (ky, r[3 * k + 1], 1.0), (kz, r[3 * k + 2], 1.0)])
            for k in range(3)]
    body = [f"    {var} = {expression}" for var, expression in w.lines]
    unpack = ", ".join(f"q{i}" for i in range(n)) + ("," if n == 1 else "")
    t = [_literal(v) for v in tip]
    a = [_literal(v) for v in axis]

    entries = []
    for joint_axis, point, revolute in axes:
        entries.append("(" + ", ".join(_literal(v) for v in (*joint_axis, *point))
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
        wx, wy, wz = (_literal(v) for v in joint_axis)
        px, py, pz = (_literal(v) for v in point)
        if revolute:
            head += [f"    dx = tx - {px}", f"    dy = ty - {py}", f"    dz = tz - {pz}",
                     f"    j0_{i} = {wy} * dz - {wz} * dy",
                     f"    j1_{i} = {wz} * dx - {wx} * dz",
                     f"    j2_{i} = {wx} * dy - {wy} * dx",
                     f"    j3_{i} = w * ({wx} * ux + {wy} * uy + {wz} * uz)",
                     f"    j4_{i} = w * ({wx} * vx + {wy} * vy + {wz} * vz)"]
            columns.append(tuple(f"j{k}_{i}" for k in range(5)))
        else:
            head += [f"    j0_{i} = {wx}", f"    j1_{i} = {wy}", f"    j2_{i} = {wz}"]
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
    namespace = _compiled(source, "pose", {"cos": math.cos, "sin": math.sin,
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
    namespace = _compiled(source, "spd solve", {"sqrt": math.sqrt})
    return namespace["spd_solve"]


def compile_newton_step(lower, upper, revolute, max_step: float) -> tuple:
    """Generated ``newton_step(q, G, b, lam, gain)`` and ``gradient_step(q, b, alpha)`` for
    one chain. ``newton_step``: q + step, the step
    gain·(G + lam·I)⁻¹ b with its revolute part scaled down to ``max_step`` at most, clamped
    into the limits (written in as numbers), as :class:`~servokin.kinematics.pose` does it
    with its own parts (``held``, ``solve``, ``take``). None where those take another path:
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
    namespace = _compiled(source, "newton step", {"sqrt": math.sqrt})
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
    lines = [_unpack("v", n, "q"), _unpack("b", n, "b")]
    for i in range(n):
        lo, hi = float(lower[i]), float(upper[i])
        if lo == hi:
            return lines + ["    return None"]
        lines += [f"    if (b{i} < 0.0 and v{i} <= {lo!r}) or (b{i} > 0.0 and v{i} >= {hi!r}):",
                  "        return None"]
    return lines


def _take_lines(lower, upper, revolute, max_step: float, step: str, factor: str) -> list[str]:
    """Return v + factor·step{i}, its revolute part scaled down to max_step at most, clamped
    into the limits (pose._Problem.take)."""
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
        outs.append(f"({_clamped(f'v{i}', lo, hi)})")
    return lines + [f"    return [{', '.join(outs)}]"]


def compile_ccd_sweep(lower, upper, revolute) -> tuple:
    """Generated ``ccd_sweep(q, tip, axes, axis, goal, direction, w2, gain)`` for one chain:
    the CCD sweep of :func:`servokin.kinematics.pose._ccd_sweep` (its reference, the same
    arithmetic in the same order) unrolled over the joints, tip inward, with the chain's
    limits written in. Returns (function, source)."""
    n = len(lower)
    lines = ["def ccd_sweep(q, tip, axes, axis, goal, direction, w2, gain):",
             _unpack("v", n, "q"),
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
            add(f"    new = {_clamped('new', lo, hi)}")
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
        add(f"        new = {_clamped('new', lo, hi)}")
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
    namespace = _compiled(source, "ccd sweep",
                          {"cos": math.cos, "sin": math.sin, "atan2": math.atan2})
    return namespace["ccd_sweep"], source
