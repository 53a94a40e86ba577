"""Generated full-orientation code for one chain: the tip's frame, and the stacked system of a
position + orientation goal, the same arithmetic as its reference
:meth:`servokin.kinematics.goals.frame.FrameProblem.evaluate` (the tests hold them equal)."""

from __future__ import annotations

import math

from ..description import IDENTITY
from .writer import Writer, _matmul, compiled, forward, literal, position_column

#: Beyond this angle from the goal the generated system hands back (None): near a half turn
#: the rotation vector's axis comes from the symmetric part, which the reference works out.
HALF_TURN_MARGIN = 1e-4


def _frame_lines(joints, tip_offset, tip_rotation):
    """(lines, tip texts, rotation texts, axes) of the tip's frame: the chain unrolled from
    the root out (:func:`~.writer.forward`), the tip's fixed rotation applied."""
    w = Writer()
    axes, tip, r = forward(w, joints, tip_offset)
    if tuple(tip_rotation) != IDENTITY:
        r = _matmul(w, r, [float(v) for v in tip_rotation])
    lines = [f"    {var} = {expression}" for var, expression in w.lines]
    return lines, [literal(v) for v in tip], [literal(v) for v in r], axes


def compile_frame_system(joints, tip_offset, tip_rotation) -> tuple[dict, str]:
    """Generated functions for one chain's tip frame: ``tip_frame``, ``frame_system``,
    ``frame_gradient`` and ``tip_axes_and_frame``. Returns (functions by name, source).

    ``tip_frame(q)`` is ``(tx, ty, tz, r00, ..., r22)``: the tip and its rotation (row-major,
    the tip frame's axes as columns) in the base frame.

    ``frame_system(q, gx, gy, gz, g00, ..., g22, w)`` is the stacked least-squares system of a
    position + orientation goal at pose ``q``: the target ``g``, the goal rotation ``G``
    (row-major), the orientation rows' weight ``w`` (a length per radian). The residual is
    e = (g − tip, w·ω), ω the rotation vector of G·Rᵀ (the turn that carries the tip's
    orientation onto the goal, base frame); the Jacobian is the position Jacobian over w times
    each revolute joint's axis (a prismatic joint turns nothing). It returns ``(tip,
    rotation, distance, angle, ee, gram, gradient)``: the tip and its rotation, the tip's
    distance from the target, the angle of G·Rᵀ, eᵀe, JᵀJ as n rows and Jᵀe. Within
    HALF_TURN_MARGIN of a half turn it returns None and the caller takes the reference path.
    ``frame_gradient`` is the same without ``gram``. ``tip_axes_and_frame(q)`` is
    ``(tip, joint axes, rotation)``, what a CCD sweep reads.
    """
    n = len(joints)
    body, t, r, axes = _frame_lines(joints, tip_offset, tip_rotation)
    unpack = ", ".join(f"q{i}" for i in range(n)) + ("," if n == 1 else "")
    rotation = "(" + ", ".join(r) + ")"
    entries = ["(" + ", ".join(literal(v) for v in (*axis, *point)) + f", {revolute})"
               for axis, point, revolute in axes]
    sources = [
        "\n".join(["def tip_frame(q):", f"    {unpack} = q", *body,
                   f"    return ({', '.join(t)}, {', '.join(r)})", ""]),
        "\n".join(["def tip_axes_and_frame(q):", f"    {unpack} = q", *body,
                   f"    return ({', '.join(t)}), [{', '.join(entries)}], {rotation}", ""])]
    goal = ", ".join(f"g{i}{j}" for i in range(3) for j in range(3))
    names = [f"r{i}{j}" for i in range(3) for j in range(3)]
    head = [f"    {unpack} = q", *body,
            f"    tx = {t[0]}", f"    ty = {t[1]}", f"    tz = {t[2]}",
            *(f"    {name} = {value}" for name, value in zip(names, r)),
            "    ex = gx - tx", "    ey = gy - ty", "    ez = gz - tz"]
    # E = G Rᵀ; its skew part is 2 sin θ · k
    for i, j in ((2, 1), (1, 2), (0, 2), (2, 0), (1, 0), (0, 1)):
        head.append(f"    e{i}{j} = g{i}0 * r{j}0 + g{i}1 * r{j}1 + g{i}2 * r{j}2")
    head += ["    trace = (g00 * r00 + g01 * r01 + g02 * r02 + g10 * r10 + g11 * r11"
             " + g12 * r12 + g20 * r20 + g21 * r21 + g22 * r22)",
             "    sx = e21 - e12", "    sy = e02 - e20", "    sz = e10 - e01",
             "    s = sqrt(sx * sx + sy * sy + sz * sz)",
             "    angle = atan2(s, trace - 1.0)",
             f"    if angle > {math.pi - HALF_TURN_MARGIN!r}:",
             "        return None",
             "    k = angle / s if s > 1e-12 else 0.5",
             "    ox = sx * k", "    oy = sy * k", "    oz = sz * k",
             "    w2 = w * w"]
    columns = []
    for i, (joint_axis, point, revolute) in enumerate(axes):
        head += position_column(i, joint_axis, point, revolute)
        if revolute:
            # the orientation rows: the joint's axis itself (weighted in the products below)
            head += [f"    j{3 + k}_{i} = {literal(v)}" for k, v in enumerate(joint_axis)]
            columns.append(tuple(f"j{k}_{i}" for k in range(6)))
        else:
            columns.append((f"j0_{i}", f"j1_{i}", f"j2_{i}"))

    def dot(x, y) -> str:
        # the position rows, then w² times the orientation rows (the weight written once)
        position = " + ".join(f"{p} * {q}" for p, q in zip(x[:3], y[:3]))
        turn = " + ".join(f"{p} * {q}" for p, q in zip(x[3:], y[3:]))
        return f"{position} + w2 * ({turn})" if turn else position

    residual = ("ex", "ey", "ez", "ox", "oy", "oz")
    gradient = [f"    b{i} = {dot(columns[i], residual)}" for i in range(n)]
    gram = [f"    G{i}_{j} = {dot(columns[i], columns[j])}" for i in range(n) for j in range(i, n)]
    rows = ", ".join("(" + ", ".join(f"G{min(i, j)}_{max(i, j)}" for j in range(n))
                     + ("," if n == 1 else "") + ")" for i in range(n))
    grad = "(" + ", ".join(f"b{i}" for i in range(n)) + ("," if n == 1 else "") + ")"
    tail = ["    pp = ex * ex + ey * ey + ez * ez",
            f"    return ((tx, ty, tz), ({', '.join(names)}), sqrt(pp), angle, "
            "pp + w2 * (ox * ox + oy * oy + oz * oz),"]
    signature = f"(q, gx, gy, gz, {goal}, w)"
    sources.append("\n".join([f"def frame_system{signature}:", *head, *gradient, *gram, *tail,
                              f"            ({rows}{',' if n == 1 else ''}), {grad})", ""]))
    sources.append("\n".join([f"def frame_gradient{signature}:", *head, *gradient, *tail,
                              f"            {grad})", ""]))
    source = "\n".join(sources)
    namespace = compiled(source, "frame", {"cos": math.cos, "sin": math.sin,
                                            "sqrt": math.sqrt, "atan2": math.atan2})
    return {name: namespace[name] for name in
            ("tip_frame", "tip_axes_and_frame", "frame_system", "frame_gradient")}, source
