"""Reading and writing user files safely."""

from __future__ import annotations

import os
import tempfile
import tomllib
from pathlib import Path

from .errors import ConfigError, UsageError


def read_toml(file: Path) -> dict:
    """The table a user's TOML file holds; a file that cannot be read or is not TOML is a
    :class:`~servokin.errors.ConfigError` naming the file."""
    try:
        return tomllib.loads(file.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"not valid TOML ({error})", path=file) from None
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(f"cannot be read ({error})", path=file) from None


def toml_string(value: str) -> str:
    """``value`` as a TOML basic string: quotes and backslashes escaped, and every control
    character other than tab (which TOML does not allow raw in a basic string) as ``\\uXXXX``."""
    escaped = value.replace("\\", "\\\\").replace('"', '\\"')
    escaped = "".join(f"\\u{ord(c):04X}" if (ord(c) < 0x20 and c != "\t") or ord(c) == 0x7F
                      else c for c in escaped)
    return f'"{escaped}"'


def toml_key(name: str) -> str:
    """``name`` as a TOML key: bare when TOML allows it (ASCII letters, digits, ``-`` and
    ``_`` only), else quoted (``"schulter_äöü"``, ``"肩"``)."""
    bare = name and all(c.isascii() and (c.isalnum() or c in "-_") for c in name)
    return name if bare else toml_string(name)


def atomic_write_text(target: str | Path, text: str) -> Path:
    """Replace ``target`` with ``text`` so that readers see the old or the new file, never a
    mix or a truncated one: write a temporary file beside it, flush it to disk, then rename.
    An interruption (Ctrl-C included) leaves the old file as it was."""
    target = Path(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as error:
        raise UsageError(f"cannot write {target}: {error.strerror or error}",
                         hint="choose a path in a folder you can write to") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException as error:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(error, OSError):  # a full disk, a folder gone meanwhile
            raise UsageError(f"cannot write {target}: {error.strerror or error}; it was left "
                             "as it was") from None
        raise
    return target
