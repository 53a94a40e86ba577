"""Finding the files servokin ships (arm descriptions, calibrations, keyframes).

The top-level ``calibration/`` folder of the checkout is also installed as the package
``servokin._calibration``. A path given by the user is used as it is when it exists; a path
that does not exist but names a shipped file (``calibration/thesis-arm.toml`` or just
``thesis-arm.toml``) resolves to the shipped copy, so the defaults work from any directory.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from .errors import ConfigError, UsageError

DEFAULT_ARM = "calibration/thesis-arm.toml"


def shipped_dir() -> Path:
    """The folder holding the shipped calibration files.

    Installed (editable or not), that is the package ``servokin._calibration``. Imported
    straight from a source checkout (``python -m pytest`` in the checkout puts the checkout's
    ``servokin`` first on the path, whatever is installed), that package does not exist: the
    checkout's own ``calibration/`` folder, beside the package, is the same files.
    """
    try:
        return Path(str(resources.files("servokin._calibration")))
    except ModuleNotFoundError:
        checkout = Path(__file__).resolve().parent.parent / "calibration"
        if checkout.is_dir():
            return checkout
        raise


def is_shipped(path: str | Path) -> bool:
    """Whether ``path`` is one of the files servokin ships: in :func:`shipped_dir`, or in the
    ``calibration/`` folder of a servokin source tree (beside its ``servokin/`` package),
    which is where the shipped files come from. Installed without ``-e`` and run in the
    checkout, ``calibration/thesis-arm.toml`` is found there, from the current folder, rather
    than in the installed copy. A copy of a shipped file anywhere else is the user's own."""
    try:
        folder = Path(path).resolve().parent
        if folder == shipped_dir().resolve():
            return True
        return (folder.name == "calibration"
                and (folder.parent / "servokin" / "__init__.py").is_file()
                and (folder.parent / "servokin" / "resources.py").is_file())
    except OSError:
        return False


def shipped_files() -> list[str]:
    """Names of the shipped files, sorted."""
    return sorted(p.name for p in shipped_dir().iterdir()
                  if p.is_file() and not p.name.startswith(("_", ".")))


def resolve(path: str | Path, *, what: str = "file") -> Path:
    """Return an existing file for ``path``, falling back to a shipped file of the same name;
    a ``path`` that is no file name at all (a number, None) is a UsageError naming ``what``."""
    if not isinstance(path, (str, os.PathLike)):
        from .arguments import shown_value

        raise UsageError(f"the {what} must be a file name (a str or a Path), not "
                         f"{shown_value(path)}")
    given = Path(path).expanduser()
    if given.is_file():
        return given
    if given.exists():
        raise ConfigError(f"{what} is not a regular file", path=given)
    if len(given.parts) == 1 or (len(given.parts) == 2 and given.parts[0] == "calibration"):
        candidate = shipped_dir() / given.name
        if candidate.is_file():
            return candidate
    raise ConfigError(f"{what} not found", path=given,
                      hint="shipped files: " + ", ".join(shipped_files()))
