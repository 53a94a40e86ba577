"""Writing user files safely."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def atomic_write_text(target: str | Path, text: str) -> Path:
    """Replace ``target`` with ``text`` so that readers see the old or the new file, never a
    mix or a truncated one: write a temporary file beside it, flush it to disk, then rename.
    An interruption (Ctrl-C included) leaves the old file as it was."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return target
