"""What gravity pulls on in an arm: the masses of its links, where their centres of mass are,
which way is down, and what an arm file may say about them.

A link's mass moves with the joint that carries it (the last movable joint above the link,
or the base for a link fixed to it): :class:`Inertial` keeps the mass in kilograms and the
centre of mass in that joint's frame, in the arm's length unit. A URDF gives them in each
link's ``<inertial>`` element (:mod:`~servokin.kinematics.urdf`); servokin's TOML format per
joint, for the link the joint moves::

    [[joints]]
    name = "elbow"
    ...
    mass_kg = 0.104            # the link this joint moves (optional)
    com = [0.098, 0.003, 0.018]  # its centre of mass in the joint's frame, arm units

and at the top ``payload_kg = 0.2`` (what the tip carries unless a command says otherwise).
Down is minus the file's ``axes`` up axis, else -z of the base frame (a URDF's convention).
Gravity needs lengths in metres, so an arm with masses must be in ``m``, ``cm`` or ``mm``.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Standard gravity, m/s^2 (the CGPM's conventional value; pinocchio's models default to 9.81).
STANDARD_GRAVITY = 9.80665

#: A length unit an arm with masses may be in -> metres per unit.
METRES_PER_UNIT = {"m": 1.0, "cm": 0.01, "mm": 0.001}

#: The heaviest link or payload an arm file may name, kg (bad input beyond).
MAX_MASS_KG = 1000.0

#: Down in a base frame whose file says nothing: -z (URDF's z is up).
DEFAULT_DOWN = (0.0, 0.0, -1.0)


@dataclass(frozen=True)
class Inertial:
    """The mass of link ``link``: ``mass_kg`` kilograms with its centre of mass at ``com``
    (arm units) in the frame of ``parent``, the joint that moves it (or ``"base"``)."""

    link: str
    parent: str
    mass_kg: float
    com: tuple[float, float, float]


def down_from_axes(axes: tuple[str, str, str] | None) -> tuple[float, float, float]:
    """The unit vector pointing down in the base frame: minus the ``axes`` up axis
    (``("+y", "+x", "+z")`` -> (0, -1, 0)); -z when the file gives no axes."""
    if axes is None:
        return DEFAULT_DOWN
    up = axes[0]
    sign = -1.0 if up.startswith("-") else 1.0
    vector = [0.0, 0.0, 0.0]
    vector["xyz".index(up[-1])] = -sign
    return (vector[0], vector[1], vector[2])


def metres_per_unit(units: str) -> float | None:
    """Metres per arm unit, or None for a unit that is not a known length (``"unit"``)."""
    return METRES_PER_UNIT.get(units.strip().lower())


def read_joint_mass(reader, table: dict, field: str, joint: str) -> Inertial | None:
    """A TOML joint table's ``mass_kg`` and ``com`` as the :class:`Inertial` of the link that
    joint moves, or None when it gives no mass; ``reader`` is the description's field
    reader (its errors name the file and the field)."""
    if "mass_kg" not in table:
        if "com" in table:
            reader.fail(f"{field}.com", "a centre of mass without mass_kg",
                        hint="give the link's mass_kg too")
        return None
    mass = reader.number(table["mass_kg"], f"{field}.mass_kg", bound=MAX_MASS_KG)
    if mass < 0.0:
        reader.fail(f"{field}.mass_kg", f"must not be negative, not {mass:g}")
    com = reader.vector(table.get("com", [0.0, 0.0, 0.0]), f"{field}.com")
    return Inertial(joint, joint, mass, (com[0], com[1], com[2]))


def read_payload(reader, data: dict) -> float:
    """A file's top-level ``payload_kg`` (0 when it gives none)."""
    if "payload_kg" not in data:
        return 0.0
    payload = reader.number(data["payload_kg"], "payload_kg", bound=MAX_MASS_KG)
    if payload < 0.0:
        reader.fail("payload_kg", f"must not be negative, not {payload:g}")
    return payload


def check_units_for_masses(reader, units: str, inertials, payload_kg: float) -> None:
    """Masses need lengths in metres: refuse them in an arm whose unit is not a length."""
    if (inertials or payload_kg) and metres_per_unit(units) is None:
        field = "payload_kg" if not inertials else f"joints.{inertials[0].parent}.mass_kg"
        reader.fail(field, f"masses need the arm's lengths in m, cm or mm, not {units!r}",
                    hint='say units = "mm" (or "cm", "m") and give the origins in it')


def combined(inertials) -> dict[str, tuple[float, tuple[float, float, float]]]:
    """The inertials by the joint that carries them, each joint's masses summed and their
    centre of mass their mass-weighted mean (a joint with no mass is left out)."""
    out: dict[str, tuple[float, tuple[float, float, float]]] = {}
    sums: dict[str, list[float]] = {}
    for inertial in inertials:
        entry = sums.setdefault(inertial.parent, [0.0, 0.0, 0.0, 0.0])
        entry[0] += inertial.mass_kg
        for k in range(3):
            entry[k + 1] += inertial.mass_kg * inertial.com[k]
    for parent, (mass, sx, sy, sz) in sums.items():
        if mass > 0.0:
            out[parent] = (mass, (sx / mass, sy / mass, sz / mass))
    return out
