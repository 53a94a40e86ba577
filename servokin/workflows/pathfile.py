"""Path files and their waypoints: what :func:`servokin.workflows.path.follow_path` follows.

A path file is in the arm's units and base frame, one waypoint per line:

* CSV: ``x,y,z`` and optionally a pitch (``x,y,z,pitch``) or an approach direction
  (``x,y,z,ax,ay,az``); or a header line naming the columns (``x,y,z,pitch,roll`` or
  ``x,y,z,ax,ay,az``);
* JSON lines: ``{"x": .., "y": .., "z": .., "pitch": ..}`` (or ``"approach": [ax, ay, az]``,
  ``"roll": deg``).

``#`` starts a comment; blank lines are skipped; a UTF-8 byte-order mark is read past.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError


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
    """

    point: tuple[float, float, float]
    approach: tuple[float, float, float] | None = None
    pitch_deg: float | None = None
    roll_deg: float | None = None

    def goal(self) -> dict:
        out: dict = {}
        if self.approach is not None:
            out["approach"] = self.approach
        if self.pitch_deg is not None:
            out["pitch_deg"] = self.pitch_deg
        if self.roll_deg is not None:
            out["roll_deg"] = self.roll_deg
        return out



_COLUMNS = {"x", "y", "z", "pitch", "roll", "ax", "ay", "az"}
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
                                  "pitch, roll or ax, ay, az)", path=file, field=where)
            continue
        try:
            values = [float(c) for c in cells]
        except ValueError:
            raise ConfigError(f"expected numbers separated by commas, got {line!r}",
                              path=file, field=where) from None
        if not all(math.isfinite(v) for v in values):
            raise ConfigError(f"not a finite number in {line!r}", path=file, field=where)
        names = header or {3: ["x", "y", "z"], 4: ["x", "y", "z", "pitch"],
                           6: ["x", "y", "z", "ax", "ay", "az"]}.get(len(values))
        if names is None or len(names) != len(values):
            raise ConfigError(f"expected {len(names) if names else '3, 4 or 6'} values "
                              "(x,y,z[,pitch] or x,y,z,ax,ay,az), got " + str(len(values)),
                              path=file, field=where)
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
    values = {}
    for key, value in data.items():
        if key == "approach":
            if not (isinstance(value, list) and len(value) == 3):
                raise ConfigError("approach must be three numbers", path=file, field=where)
            values["ax"], values["ay"], values["az"] = value
        elif key in ("x", "y", "z", "pitch", "roll"):
            values[key] = value
        else:
            raise ConfigError(f"unknown key {key!r} (x, y, z, pitch, approach, roll)",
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
    return Waypoint((float(values["x"]), float(values["y"]), float(values["z"])), approach,
                    float(values["pitch"]) if "pitch" in values else None,
                    float(values["roll"]) if "roll" in values else None)
