"""Reading an arm file of any kind: servokin's TOML, a URDF, or a TOML file pointing at a URDF."""

from __future__ import annotations

from pathlib import Path

from ..errors import ConfigError
from ..resources import resolve
from .description import ArmSpec, parse_arm, parse_urdf_arm, read_toml
from .urdf import read_urdf_spec


def read_arm_spec(path: str | Path) -> ArmSpec:
    """Read and validate an arm file (a user path, or a shipped file of the same name).

    A ``.urdf`` file is read as URDF; a TOML file with a ``urdf`` key takes its joints and tips
    from that URDF (a path relative to the TOML file's folder, or absolute); any other TOML file
    is servokin's own format. Errors are :class:`~servokin.errors.ConfigError` naming the file.
    """
    file = resolve(path, what="arm description")
    if file.suffix.lower() == ".urdf":
        return read_urdf_spec(file)
    data = read_toml(file)
    if "urdf" in data:
        given = data["urdf"]
        if isinstance(given, str) and given.strip():
            # beside the arm file only: never a file of that name in the current folder
            # or among the shipped ones, which would be another arm
            beside = file.parent / given.strip()
            if not beside.is_file():
                raise ConfigError("URDF file not found", path=beside,
                                  hint=f"the urdf key of {file.name} names a file beside it")
            return parse_urdf_arm(data, file, read_urdf_spec(beside))
        return parse_urdf_arm(data, file, None)
    return parse_arm(data, file)
