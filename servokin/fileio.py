"""Reading and writing user files safely.

Reading: a user's file is read whole but never more than :data:`MAX_INPUT_BYTES` (a path
that is ``/dev/zero``, or a log mistaken for an arm file, would otherwise fill the memory), as
UTF-8 with a leading byte-order mark (what Windows editors write) dropped.

Writing (:func:`atomic_write_text`, :func:`atomic_write_bytes`): a temporary file beside the
target, flushed to disk, then renamed over it, so readers see the old or the new file, never a
mix. Only a regular file (or a name that does not exist yet) is written: a device, a FIFO or
a folder at the path is refused, never replaced. A symbolic link at the path is followed when
it leads to a regular file you own (that file is replaced, the link stays); any other link is
refused. A replaced file keeps its permission bits (and its owner and group where the process
may set them); a new file gets ``0666`` less the umask, as ``open()`` would give it.
"""

from __future__ import annotations

import os
import stat
import tempfile
import tomllib
from pathlib import Path

from .errors import ConfigError, UsageError

#: The most servokin reads from one input file (arm, URDF, calibration, keyframes, a path or
#: a list of targets): far more than any of them needs.
MAX_INPUT_BYTES = 16 * 1024 * 1024

_BOM = "\ufeff"


def read_bytes(file: str | Path, *, limit: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of a user's file, at most ``limit`` of them.

    Raises
    ------
    ConfigError
        The file cannot be read, or holds more than ``limit`` bytes (naming the file).
    """
    file = Path(file)
    try:
        with open(file, "rb") as handle:
            data = handle.read(limit + 1)
    except OSError as error:
        raise ConfigError(f"cannot be read ({error.strerror or error})", path=file) from None
    if len(data) > limit:
        raise ConfigError(f"is larger than {_size(limit)}, more than servokin reads from one "
                          "file", hint="check that this is the file you meant", path=file)
    return data


def decode_text(data: bytes, file: str | Path) -> str:
    """``data`` as UTF-8 text, a leading byte-order mark dropped; ConfigError naming ``file``
    when it is not UTF-8."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError(f"is not UTF-8 text ({error.reason} at byte {error.start})",
                          path=Path(file)) from None
    return text[1:] if text.startswith(_BOM) else text


def read_text(file: str | Path, *, limit: int = MAX_INPUT_BYTES) -> str:
    """The UTF-8 text of a user's file (:func:`read_bytes`, :func:`decode_text`)."""
    return decode_text(read_bytes(file, limit=limit), file)


def read_stream_text(stream, name: str = "<stdin>", *, limit: int = MAX_INPUT_BYTES) -> str:
    """The text of an open text stream (standard input), at most ``limit`` characters."""
    text = stream.read(limit + 1)
    if len(text) > limit:
        raise ConfigError(f"is larger than {_size(limit)}, more than servokin reads from one "
                          "file", path=Path(name))
    return text[1:] if text.startswith(_BOM) else text


def read_toml(file: Path) -> dict:
    """The table a user's TOML file holds; a file that cannot be read or is not TOML is a
    :class:`~servokin.errors.ConfigError` naming the file."""
    text = read_text(file)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"not valid TOML ({error})", path=file) from None


def _size(limit: int) -> str:
    return f"{limit / 2**20:g} MB" if limit >= 2**20 else f"{limit} bytes"


def toml_string(value: str) -> str:
    """``value`` as a TOML basic string: quotes and backslashes escaped, and every control
    character other than tab (which TOML does not allow raw in a basic string) as ``\\uXXXX``."""
    escaped = value.replace("\\", "\\\\").replace('"', '\\"')
    escaped = "".join(f"\\u{ord(c):04X}" if (ord(c) < 0x20 and c != "\t") or ord(c) == 0x7F
                      else c for c in escaped)
    return f'"{escaped}"'


def toml_comment(text: str) -> list[str]:
    """``text`` as TOML comment lines (``# ...``), one per line of it; control characters,
    which TOML allows in no comment (tab aside), written as their escapes (``\\x1b``)."""
    def clean(line: str) -> str:
        return "".join(c if c == "\t" or (ord(c) >= 0x20 and ord(c) != 0x7F)
                       else repr(c)[1:-1] for c in line)

    return [f"# {clean(line)}".rstrip() for line in text.splitlines()]


def toml_key(name: str) -> str:
    """``name`` as a TOML key: bare when TOML allows it (ASCII letters, digits, ``-`` and
    ``_`` only), else quoted (``"schulter_äöü"``, ``"肩"``)."""
    bare = name and all(c.isascii() and (c.isalnum() or c in "-_") for c in name)
    return name if bare else toml_string(name)


# -- writing --------------------------------------------------------------------------------


def output_target(path: str | Path) -> Path:
    """The file that writing to ``path`` replaces or creates: ``path`` itself, or, for a
    symbolic link to a regular file you own, that file.

    Raises
    ------
    UsageError
        Something other than a regular file is at ``path`` (a device such as ``/dev/null``,
        a FIFO, a folder), or a link that leads elsewhere than to a regular file of yours.
    """
    given = Path(path).expanduser()
    try:
        here = os.lstat(given)
    except FileNotFoundError:
        return given
    except OSError as error:
        raise UsageError(f"cannot write {given}: {error.strerror or error}") from None
    if stat.S_ISLNK(here.st_mode):
        real = Path(os.path.realpath(given))
        try:
            there = os.stat(real)
        except OSError:
            raise UsageError(f"cannot write {given}: it is a symbolic link to {real}, which "
                             "does not exist; nothing was written", hint="remove the link or choose another "
                                                         "file name") from None
        uid = getattr(os, "geteuid", lambda: there.st_uid)()
        if not stat.S_ISREG(there.st_mode) or there.st_uid != uid:
            what = "a regular file of yours" if stat.S_ISREG(there.st_mode) else _kind(there)
            raise UsageError(f"cannot write {given}: it is a symbolic link to {real}, which "
                             f"is not a regular file you own ({what}); nothing was written",
                             hint="choose another file name")
        return real
    if not stat.S_ISREG(here.st_mode):
        raise UsageError(f"cannot write {given}: it is {_kind(here)}, not a file servokin "
                         "may replace; nothing was written",
                         hint="choose a file name")
    return given


def _kind(st: os.stat_result) -> str:
    mode = st.st_mode
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISREG(mode):
        return "someone else's file"
    return "not a regular file"


def _umask() -> int:
    # The only portable way to read the umask is to set it; set it straight back.
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_text(target: str | Path, text: str) -> Path:
    """Replace ``target`` with ``text`` (UTF-8) as the module docstring says; returns the file
    written. An interruption (Ctrl-C included) leaves the old file as it was."""
    return atomic_write_bytes(target, text.encode("utf-8"))


def atomic_write_bytes(target: str | Path, data: bytes) -> Path:
    """Replace ``target`` with ``data`` as the module docstring says; returns the file
    written (the file a symbolic link at ``target`` leads to, for such a link).

    Raises
    ------
    UsageError
        Not a regular file at ``target`` (:func:`output_target`), or the writing failed (a
        full disk, a folder one cannot write to): the old file is left as it was.
    """
    given = Path(target).expanduser()
    target = output_target(given)
    try:
        old = os.stat(target)
    except FileNotFoundError:
        old = None
    except OSError as error:
        raise UsageError(f"cannot write {given}: {error.strerror or error}") from None
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as error:
        raise UsageError(f"cannot write {given}: {error.strerror or error}",
                         hint="choose a path in a folder you can write to") from None
    try:
        with os.fdopen(fd, "wb") as handle:
            _take_mode(handle.fileno(), old)
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException as error:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(error, OSError):  # a full disk, a folder gone meanwhile
            raise UsageError(f"cannot write {given}: {error.strerror or error}; it was left "
                             "as it was") from None
        raise
    return target


def _take_mode(fd: int, old: os.stat_result | None) -> None:
    """Give the temporary file the permissions the file it replaces had (mkstemp makes it
    0600: a calibration shared with a lab group would lose the group), or those a new file
    gets; and the old file's owner and group where this process may set them."""
    if not hasattr(os, "fchmod"):
        return
    mode = stat.S_IMODE(old.st_mode) if old is not None else 0o666 & ~_umask()
    if old is not None and hasattr(os, "fchown"):
        try:
            os.fchown(fd, old.st_uid, old.st_gid)
        except OSError:
            pass                       # not ours to give away: the file is the writer's
    os.fchmod(fd, mode)
