"""Rotations as plain floats: row-major 3 x 3 tuples ``(r00, r01, ..., r22)`` and unit
quaternions ``(w, x, y, z)``, the forms an orientation goal is given and reported in.

Conventions (the same everywhere in servokin):

* a rotation matrix R maps vectors of the rotated frame into the base frame: its columns are
  the frame's x, y and z axes in base coordinates (the tip's orientation is the tip frame's
  axes in the arm's base frame);
* a quaternion is ``(w, x, y, z)``, scalar first, Hamilton's product (``q = (cos θ/2,
  sin θ/2 · k)`` turns by θ about the unit axis k, and ``matrix_from_quaternion`` gives the
  same R as Rodrigues' formula); ``q`` and ``-q`` are the same rotation and the one with
  ``w >= 0`` is reported;
* roll-pitch-yaw is the URDF's fixed-axis convention: R = Rz(yaw) · Ry(pitch) · Rx(roll)
  (see :func:`~servokin.kinematics.description.rotation_from_rpy`).

Plain floats, not numpy: these run inside solves that take microseconds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..errors import InvalidTargetError
from .description import IDENTITY, rotation_error, rotation_from_rpy_deg, rpy_from_rotation

Rotation = tuple[float, ...]            # row-major 3 x 3
Quaternion = tuple[float, float, float, float]

#: A matrix given as an orientation may be this far from a rotation (largest entry of RᵀR − I
#: or of det R − 1): what a matrix printed to 7 digits keeps. It is then made exactly
#: orthonormal (through its quaternion).
MATRIX_TOLERANCE = 1e-6

_HINT = ("give a rotation matrix (3 rows of 3 numbers) or a quaternion w, x, y, z (scalar "
         "first), in the arm's base frame")


def matrix_from_quaternion(q: Sequence[float]) -> Rotation:
    """The rotation of a quaternion ``(w, x, y, z)`` (any non-zero length: it is normalised).

    Parameters
    ----------
    q : sequence of 4 floats
        Scalar first.

    Returns
    -------
    tuple of 9 floats
        R, row-major.
    """
    w, x, y, z = q
    n = w * w + x * x + y * y + z * z
    s = 2.0 / n
    return (1.0 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y),
            s * (x * y + w * z), 1.0 - s * (x * x + z * z), s * (y * z - w * x),
            s * (x * z - w * y), s * (y * z + w * x), 1.0 - s * (x * x + y * y))


def quaternion_from_matrix(r: Sequence[float]) -> Quaternion:
    """The unit quaternion ``(w, x, y, z)`` of a row-major rotation, with ``w >= 0``
    (Shepperd's method: the largest of the four squares is taken first, so no division is by
    a small number).

    Parameters
    ----------
    r : sequence of 9 floats
        A rotation matrix, row-major.

    Returns
    -------
    tuple of 4 floats
        Unit length, scalar first, ``w >= 0`` (see :func:`canonical`).
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    trace = r00 + r11 + r22
    if trace >= r00 and trace >= r11 and trace >= r22:
        s = math.sqrt(max(1.0 + trace, 0.0)) * 2.0
        w, x, y, z = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif r00 >= r11 and r00 >= r22:
        s = math.sqrt(max(1.0 + r00 - r11 - r22, 0.0)) * 2.0
        w, x, y, z = (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    elif r11 >= r22:
        s = math.sqrt(max(1.0 + r11 - r00 - r22, 0.0)) * 2.0
        w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    else:
        s = math.sqrt(max(1.0 + r22 - r00 - r11, 0.0)) * 2.0
        w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return canonical((w / n, x / n, y / n, z / n))


def canonical(q: Sequence[float]) -> Quaternion:
    """The one of ``q`` and ``-q`` (the same rotation) with ``w > 0``; for a half turn
    (``w`` zero to rounding) the one whose first non-zero component of x, y, z is positive."""
    w, x, y, z = q
    for value in (w if abs(w) > 1e-12 else 0.0, x, y, z):
        if abs(value) > 1e-12:
            if value < 0.0:
                return (-w, -x, -y, -z)
            break
    return (w, x, y, z)


def aligned(q: Sequence[float], reference: Sequence[float]) -> Quaternion:
    """The one of ``q`` and ``-q`` nearest ``reference`` (for showing two orientations side
    by side)."""
    w, x, y, z = q
    if w * reference[0] + x * reference[1] + y * reference[2] + z * reference[3] < 0.0:
        return (-w, -x, -y, -z)
    return (w, x, y, z)


def times(a: Sequence[float], b: Sequence[float]) -> Rotation:
    """a · b for row-major 3 x 3 tuples."""
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = a
    b00, b01, b02, b10, b11, b12, b20, b21, b22 = b
    return (a00 * b00 + a01 * b10 + a02 * b20, a00 * b01 + a01 * b11 + a02 * b21,
            a00 * b02 + a01 * b12 + a02 * b22,
            a10 * b00 + a11 * b10 + a12 * b20, a10 * b01 + a11 * b11 + a12 * b21,
            a10 * b02 + a11 * b12 + a12 * b22,
            a20 * b00 + a21 * b10 + a22 * b20, a20 * b01 + a21 * b11 + a22 * b21,
            a20 * b02 + a21 * b12 + a22 * b22)


def transposed(r: Sequence[float]) -> Rotation:
    """Rᵀ (the inverse of a rotation)."""
    return (r[0], r[3], r[6], r[1], r[4], r[7], r[2], r[5], r[8])


def rotation_vector(r: Sequence[float]) -> tuple[float, float, float]:
    """The rotation vector θ·k of a rotation (the logarithm map: R turns by θ in [0, π] about
    the unit axis k), accurate near 0 and near π.

    Parameters
    ----------
    r : sequence of 9 floats
        A rotation matrix, row-major.

    Returns
    -------
    tuple of 3 floats
        θ·k, radians.
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    sx, sy, sz = r21 - r12, r02 - r20, r10 - r01          # 2 sin θ · k
    sin2 = math.sqrt(sx * sx + sy * sy + sz * sz)
    angle = math.atan2(sin2, r00 + r11 + r22 - 1.0)
    if angle < 1e-8:
        return (0.5 * sx, 0.5 * sy, 0.5 * sz)             # sin θ ≈ θ
    if angle < math.pi - 1e-4:
        k = angle / sin2
        return (sx * k, sy * k, sz * k)
    # near a half turn the skew part vanishes: the axis from R + Rᵀ = 2 k kᵀ (1 − cos θ) + ..
    w, x, y, z = quaternion_from_matrix(r)
    n = math.sqrt(x * x + y * y + z * z)
    k = 2.0 * math.atan2(n, w) / n
    return (x * k, y * k, z * k)


def angle_between_rotations(a: Sequence[float], b: Sequence[float]) -> float:
    """The angle in radians of the rotation that carries ``b`` onto ``a`` (a · bᵀ), in
    [0, π]: how far apart two orientations are."""
    # the angle from the quaternion of a·bᵀ: accurate near 0 and π alike
    w, x, y, z = quaternion_from_matrix(times(a, transposed(b)))
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))


def slerp(a: Sequence[float], b: Sequence[float], f: float) -> Quaternion:
    """The quaternion a fraction ``f`` of the way from ``a`` to ``b`` along the shorter arc
    (spherical linear interpolation: constant angular speed, about one fixed axis).

    Parameters
    ----------
    a, b : sequence of 4 floats
        Unit quaternions (w, x, y, z).
    f : float
        0 gives ``a``, 1 gives ``b``.

    Returns
    -------
    tuple of 4 floats
        Unit length, ``w >= 0``.
    """
    dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
    if dot < 0.0:
        b, dot = tuple(-v for v in b), -dot            # the shorter way round
    if dot > 1.0 - 1e-12:
        wa, wb = 1.0 - f, f
    else:
        angle = math.acos(min(dot, 1.0))
        s = math.sin(angle)
        wa, wb = math.sin((1.0 - f) * angle) / s, math.sin(f * angle) / s
    q = [wa * u + wb * v for u, v in zip(a, b)]
    n = math.sqrt(sum(v * v for v in q))
    return canonical([v / n for v in q])


def check_orientation(value, what: str = "orientation") -> Rotation:
    """An orientation given as a 3 x 3 rotation matrix (nested sequences or an array) or a
    quaternion (w, x, y, z, any non-zero length), as an exact row-major rotation; else
    :class:`~servokin.errors.InvalidTargetError` naming the value.

    Parameters
    ----------
    value : array_like, shape (3, 3), (9,) or (4,)
        The tip frame's orientation in the arm's base frame: a matrix (or its 9 entries
        row by row) or a quaternion.
    what : str
        How the error names it.

    Returns
    -------
    tuple of 9 floats
        R, row-major, orthonormal with det 1.
    """
    try:
        if _nested(value):
            return _checked_matrix([list(map(float, row)) for row in value], value, what)
        flat = [float(v) for v in value]
    except (TypeError, ValueError):
        raise InvalidTargetError(f"{what} must be numbers, not {value!r}", hint=_HINT) from None
    if len(flat) == 9:
        return _checked_matrix([flat[0:3], flat[3:6], flat[6:9]], value, what)
    if len(flat) != 4:
        raise InvalidTargetError(f"{what} must be a quaternion of 4 numbers (w, x, y, z) or a "
                                 f"3 x 3 matrix, not {len(flat)} numbers", hint=_HINT)
    if not all(math.isfinite(v) for v in flat):
        raise InvalidTargetError(f"{what}: the quaternion {tuple(flat)} is not finite",
                                 hint=_HINT)
    if not math.sqrt(sum(v * v for v in flat)) > 1e-12:
        raise InvalidTargetError(f"{what}: the quaternion must not be zero", hint=_HINT)
    return matrix_from_quaternion(flat)


def _checked_matrix(rows: list[list[float]], value, what: str) -> Rotation:
    """Rows of a matrix given as an orientation, as an exact rotation (or the error)."""
    if len(rows) != 3 or any(len(row) != 3 for row in rows):
        raise InvalidTargetError(f"{what}: a rotation matrix has 3 rows of 3 numbers, "
                                 f"not {value!r}", hint=_HINT)
    matrix = tuple(v for row in rows for v in row)
    if not all(math.isfinite(v) for v in matrix):
        raise InvalidTargetError(f"{what}: not every entry is finite", hint=_HINT)
    off = rotation_error(matrix)
    if off > MATRIX_TOLERANCE:
        raise InvalidTargetError(f"{what} is not a rotation matrix (its rows must be "
                                 f"orthonormal, det +1; off by {off:.2g})", hint=_HINT)
    return matrix_from_quaternion(quaternion_from_matrix(matrix))


def orientation_from_rpy_deg(roll: float, pitch: float, yaw: float) -> Rotation:
    """R = Rz(yaw) · Ry(pitch) · Rx(roll) from degrees (URDF's fixed-axis roll-pitch-yaw).

    Raises
    ------
    InvalidTargetError
        An angle that is not finite.
    """
    values = (roll, pitch, yaw)
    if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values):
        raise InvalidTargetError(f"roll, pitch and yaw must be finite degrees, not {values!r}")
    return rotation_from_rpy_deg(roll, pitch, yaw)


def rpy_deg(r: Sequence[float]) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in degrees of a rotation, the inverse of
    :func:`orientation_from_rpy_deg` (pitch in [-90, 90])."""
    roll, pitch, yaw = rpy_from_rotation(r)
    return (math.degrees(roll), math.degrees(pitch), math.degrees(yaw))


def _nested(value) -> bool:
    """Whether ``value`` is a sequence of sequences (a matrix), not a flat sequence."""
    try:
        first = value[0]
    except (TypeError, IndexError, KeyError):
        return False
    return not isinstance(first, (str, bytes)) and hasattr(first, "__len__")


__all__ = ["IDENTITY", "MATRIX_TOLERANCE", "aligned", "angle_between_rotations", "canonical",
           "check_orientation",
           "matrix_from_quaternion", "orientation_from_rpy_deg", "quaternion_from_matrix",
           "rotation_vector", "rpy_deg", "slerp", "times", "transposed"]
