"""The writer the generated functions are built with: expressions with the file's constant
zeros and ones folded away, the chain unrolled from the root out (:func:`forward`) or from the
tip inward (:func:`backward`), and the lines a result needs (:func:`body`)."""

from __future__ import annotations

import re

from ..description import IDENTITY, PRISMATIC

Value = float | str     # a folded constant, or the name of a variable in the generated code


class Writer:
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


def _matmul(w: Writer, r: list[Value], m: list[Value]) -> list[Value]:
    """r · m for row-major 3x3 lists of Values."""
    return [w.combo([(1.0, r[3 * i + k], m[3 * k + j]) for k in range(3)])
            for i in range(3) for j in range(3)]


def literal(value: Value) -> str:
    return repr(value) if isinstance(value, float) else value


def unpack(prefix: str, n: int, source: str) -> str:
    """The line unpacking the n-sequence ``source`` into prefix0 .. prefix{n-1}."""
    return f"    {', '.join(f'{prefix}{i}' for i in range(n))}{',' if n == 1 else ''} = {source}"


def clamped(name: str, lo, hi) -> str:
    """The expression for ``name`` clamped into [lo, hi] (numbers, or their text)."""
    lo, hi = literal(lo), literal(hi)
    return f"{lo} if {name} < {lo} else {hi} if {name} > {hi} else {name}"


def compiled(source: str, label: str, namespace: dict) -> dict:
    """``namespace`` after running the generated ``source`` in it (``label`` names it in
    tracebacks): the functions it defines."""
    exec(compile(source, f"<servokin {label}>", "exec"), namespace)  # noqa: S102 - our own text
    return namespace


def forward(w: Writer, joints, tip_offset):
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


def body(w: Writer, result: str) -> list[str]:
    """The writer's lines that ``result`` needs, in order, indented for a function body."""
    needed = set(re.findall(r"[A-Za-z_]\w*", result))
    kept = []
    for var, expression in reversed(w.lines):
        if var in needed:
            kept.append((var, expression))
            needed.update(re.findall(r"[A-Za-z_]\w*", expression))
    return [f"    {var} = {expression}" for var, expression in reversed(kept)]


def function(name: str, size: int, w: Writer, result: str) -> str:
    """Source of ``def name(q)``, keeping only the lines the result needs."""
    unpack = ", ".join(f"q{i}" for i in range(size))
    return "\n".join([f"def {name}(q):", f"    {unpack}{',' if size == 1 else ''} = q",
                      *body(w, result), f"    return {result}", ""])


def backward(w: Writer, joints, point, direction):
    """Unroll the chain from the tip inward: ``point`` and ``direction`` (in the last joint's
    frame) carried into the base frame, joint by joint, as Values. Each joint's frame is
    its origin, its fixed rotation, then its own turn (or slide) about its axis, so a vector
    takes the turn first; a 3-vector through a 3x3 is 9 products where :func:`forward`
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


def position_column(i: int, joint_axis, point, revolute: bool) -> list[str]:
    """Lines (indented for a function body) setting ``j0_i``, ``j1_i``, ``j2_i``: column ``i``
    of the position Jacobian at the tip (tx, ty, tz), w × (tip − p) for a revolute joint and
    w for a prismatic one, from the joint's axis w and point p (Values)."""
    wx, wy, wz = (literal(v) for v in joint_axis)
    if not revolute:
        return [f"    j0_{i} = {wx}", f"    j1_{i} = {wy}", f"    j2_{i} = {wz}"]
    px, py, pz = (literal(v) for v in point)
    return [f"    dx = tx - {px}", f"    dy = ty - {py}", f"    dz = tz - {pz}",
            f"    j0_{i} = {wy} * dz - {wz} * dy",
            f"    j1_{i} = {wz} * dx - {wx} * dz",
            f"    j2_{i} = {wx} * dy - {wy} * dx"]
