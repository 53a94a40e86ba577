"""Reading an arm file of any kind: servokin's TOML, a URDF, or a TOML file pointing at a URDF."""

from __future__ import annotations

from pathlib import Path

from ..resources import resolve
from .description import ArmSpec, parse_arm, parse_urdf_arm, read_toml
from .urdf import read_urdf_spec


def read_arm_spec(path: str | Path) -> ArmSpec:
    """Read and validate an arm file (a user path, or a shipped file of the same name).

    A ``.urdf`` file is read as URDF; a TOML file with a ``urdf`` key takes its joints and tips
    from that URDF (looked up beside the TOML file first, then as given); any other TOML file
    is servokin's own format. Errors are :class:`~servokin.errors.ConfigError` naming the file.
    """
    file = resolve(path, what="arm description")
    if file.suffix.lower() == ".urdf":
        return read_urdf_spec(file)
    data = read_toml(file)
    if "urdf" in data:
        given = data["urdf"]
        if isinstance(given, str) and given.strip():
            beside = file.parent / given.strip()
            urdf = read_urdf_spec(beside if beside.is_file() else given.strip())
            return parse_urdf_arm(data, file, urdf)
        return parse_urdf_arm(data, file, None)
    return parse_arm(data, file)
