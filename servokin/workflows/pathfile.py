"""Path files and their waypoints: what :func:`servokin.workflows.path.follow_path` follows.

A path file is in the arm's units and base frame, one waypoint per line:

* CSV: ``x,y,z`` and optionally a pitch (``x,y,z,pitch``), an approach direction
  (``x,y,z,ax,ay,az``) or a full orientation as a quaternion (``x,y,z,qw,qx,qy,qz``); or a
  header line naming the columns (``x,y,z,pitch,roll``, ``x,y,z,ax,ay,az``,
  ``x,y,z,qw,qx,qy,qz`` or ``x,y,z,rpy_r,rpy_p,rpy_y``: the URDF's fixed-axis roll, pitch and
  yaw in degrees);
* JSON lines: ``{"x": .., "y": .., "z": .., "pitch": ..}`` (or ``"approach": [ax, ay, az]``,
  ``"roll": deg``, ``"quat": [w, x, y, z]``, ``"rpy": [r, p, y]``).

``#`` starts a comment; blank lines are skipped; a UTF-8 byte-order mark is read past.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError, InvalidTargetError


@dataclass(frozen=True)
class Waypoint:
    """A point of a path and its pose goal (at most one of approach and pitch_deg).

    Parameters
    ----------
    point : (x, y, z)
        Where the tip goes, arm units, base frame.
    approach : (ax, ay, az), optional
        The direction the tool points along there.
    pitch_deg : float, optional
        The tool's pitch there, degrees.
    roll_deg : float, optional
        The tool's roll there, degrees.
    orientation : (w, x, y, z), optional
        Instead of the three above: the tip frame's full orientation there, a unit
        quaternion in the base frame.
    orientation_tol_deg : float, optional
        The angle from it that counts as reached (default 0.1).
    """

    point: tuple[float, float, float]
    approach: tuple[float, float, float] | None = None
    pitch_deg: float | None = None
    roll_deg: float | None = None
    orientation: tuple[float, float, float, float] | None = None
    orientation_tol_deg: float | None = None

    def goal(self) -> dict:
        out: dict = {}
        if self.orientation is not None:
            out["orientation"] = self.orientation
        if self.orientation_tol_deg is not None:
            out["orientation_tol_deg"] = self.orientation_tol_deg
        if self.approach is not None:
            out["approach"] = self.approach
        if self.pitch_deg is not None:
            out["pitch_deg"] = self.pitch_deg
        if self.roll_deg is not None:
            out["roll_deg"] = self.roll_deg
        return out



_COLUMNS = {"x", "y", "z", "pitch", "roll", "ax", "ay", "az", "qw", "qx", "qy", "qz",
            "rpy_r", "rpy_p", "rpy_y"}
_QUATERNION = ("qw", "qx", "qy", "qz")
_RPY = ("rpy_r", "rpy_p", "rpy_y")
#: The most waypoints a path file may hold (every one is planned before anything moves).
MAX_PATH_WAYPOINTS = 10_000


def read_path(path: str | Path) -> list[Waypoint]:
    """The waypoints of a path file.

    Parameters
    ----------
    path : str or Path
        A CSV or JSON-lines file (see the module docstring for the forms of a line).

    Returns
    -------
    list of Waypoint
        In the file's order, at least one.

    Raises
    ------
    ConfigError
        The file is missing, empty or malformed (naming the line).
    """
    from ..arguments import path_like
    from ..fileio import read_text

    file = Path(path_like(path, "path"))
    if not file.exists():
        raise ConfigError("path file not found", path=file)
    text = read_text(file)                   # bounded; a byte-order mark dropped
    header = None
    out: list[Waypoint] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        where = f"line {number}"
        if len(out) == MAX_PATH_WAYPOINTS:
            raise ConfigError(f"more than {MAX_PATH_WAYPOINTS} waypoints: a path file holds "
                              "at most that many", path=file, field=where)
        if line.startswith("{"):
            out.append(_json_waypoint(file, where, line))
            continue
        cells = [c.strip() for c in line.split(",")]
        if header is None and not out and all(c.lower() in _COLUMNS for c in cells):
            header = [c.lower() for c in cells]
            if not {"x", "y", "z"} <= set(header) or len(set(header)) != len(header):
                raise ConfigError("the header must name x, y and z once each (and may add "
                                  "pitch, roll, ax, ay, az, qw, qx, qy, qz or rpy_r, rpy_p, "
                                  "rpy_y)", path=file, field=where)
            continue
        try:
            values = [float(c) for c in cells]
        except ValueError:
            raise ConfigError(f"expected numbers separated by commas, got {line!r}",
                              path=file, field=where) from None
        if not all(math.isfinite(v) for v in values):
            raise ConfigError(f"not a finite number in {line!r}", path=file, field=where)
        names = header or {3: ["x", "y", "z"], 4: ["x", "y", "z", "pitch"],
                           6: ["x", "y", "z", "ax", "ay", "az"],
                           7: ["x", "y", "z", *_QUATERNION]}.get(len(values))
        if names is None or len(names) != len(values):
            raise ConfigError(f"expected {len(names) if names else '3, 4, 6 or 7'} values "
                              "(x,y,z[,pitch], x,y,z,ax,ay,az or x,y,z,qw,qx,qy,qz), got "
                              + str(len(values)), path=file, field=where)
        out.append(_waypoint(file, where, dict(zip(names, values))))
    if not out:
        raise ConfigError("no waypoints in the path file", path=file)
    return out


def _json_waypoint(file, where, line) -> Waypoint:
    try:
        data = json.loads(line)
    except json.JSONDecodeError as error:
        raise ConfigError(f"not a JSON object: {error.msg}", path=file, field=where) from None
    if not isinstance(data, dict):
        raise ConfigError("expected a JSON object", path=file, field=where)
    values: dict = {}
    for key, value in data.items():
        if key in ("approach", "quat", "rpy"):
            size, names = {"approach": (3, ("ax", "ay", "az")), "quat": (4, _QUATERNION),
                           "rpy": (3, _RPY)}[key]
            if not (isinstance(value, list) and len(value) == size):
                raise ConfigError(f"{key} must be {size} numbers", path=file, field=where)
            values.update(zip(names, value))
        elif key in ("x", "y", "z", "pitch", "roll"):
            values[key] = value
        else:
            raise ConfigError(f"unknown key {key!r} (x, y, z, pitch, approach, roll, quat, rpy)",
                              path=file, field=where)
    for key, value in values.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise ConfigError(f"{key} must be a finite number, not {value!r}", path=file,
                              field=where)
    return _waypoint(file, where, values)


def _waypoint(file, where, values: dict) -> Waypoint:
    missing = [k for k in ("x", "y", "z") if k not in values]
    if missing:
        raise ConfigError(f"missing {', '.join(missing)}", path=file, field=where)
    has_axis = any(k in values for k in ("ax", "ay", "az"))
    if has_axis and not all(k in values for k in ("ax", "ay", "az")):
        raise ConfigError("an approach needs ax, ay and az", path=file, field=where)
    if has_axis and "pitch" in values:
        raise ConfigError("give an approach or a pitch, not both", path=file, field=where)
    approach = ((float(values["ax"]), float(values["ay"]), float(values["az"]))
                if has_axis else None)
    orientation = _orientation(file, where, values)
    if orientation is not None and (has_axis or "pitch" in values or "roll" in values):
        raise ConfigError("give a full orientation (qw..qz or rpy_r..rpy_y) or an approach, "
                          "pitch and roll, not both", path=file, field=where)
    return Waypoint((float(values["x"]), float(values["y"]), float(values["z"])), approach,
                    float(values["pitch"]) if "pitch" in values else None,
                    float(values["roll"]) if "roll" in values else None, orientation)


def _orientation(file, where, values: dict) -> tuple[float, float, float, float] | None:
    """A waypoint's full orientation as a unit quaternion (w, x, y, z), from qw..qz or
    rpy_r..rpy_y (degrees, R = Rz(y)·Ry(p)·Rx(r)), or None."""
    from ..kinematics.rotations import (check_orientation, orientation_from_rpy_deg,
                                        quaternion_from_matrix)

    given = [names for names in (_QUATERNION, _RPY) if any(k in values for k in names)]
    if not given:
        return None
    if len(given) == 2 or not all(k in values for k in given[0]):
        raise ConfigError("an orientation needs qw, qx, qy and qz, or rpy_r, rpy_p and rpy_y "
                          "(one of the two)", path=file, field=where)
    numbers = [float(values[k]) for k in given[0]]
    try:
        rotation = (check_orientation(numbers) if given[0] is _QUATERNION
                    else orientation_from_rpy_deg(*numbers))
    except InvalidTargetError as error:
        raise ConfigError(error.message, path=file, field=where) from None
    return quaternion_from_matrix(rotation)
