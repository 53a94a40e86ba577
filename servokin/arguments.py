"""Checks of what a Python caller passes: each gives the value in the form servokin works
with, or raises a servokin error that names the argument and what it was given.

Python's own conversions accept too much and say too little: ``float("3")`` takes a string,
``tuple(float(a) for a in "123")`` takes a string as three angles, ``b"abc"`` iterates as the
numbers 97, 98, 99, and a wrong type surfaces as a bare ``TypeError`` deep inside. Here a
number is an ``int``, a ``float`` or anything with ``__float__`` (numpy's scalars) but never
a ``bool`` or text, and a sequence of numbers is never a string or bytes.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from .errors import InvalidTargetError, ServokinError, UsageError

_TEXT = (str, bytes, bytearray, memoryview)


def shown_value(value: Any, limit: int = 40) -> str:
    """``value`` as an error quotes it: its repr, cut to ``limit`` characters, and its type
    where the repr does not say it (``'abc' (a str)``)."""
    if value is None:
        return "None"
    text = repr(value)
    if len(text) > limit:
        text = text[:limit] + "…"
    kind = type(value).__name__
    return text if isinstance(value, (int, float)) and not isinstance(value, bool) \
        else f"{text} (a {kind})"


def _is_number(value: Any) -> bool:
    if isinstance(value, bool) or isinstance(value, _TEXT):
        return False
    return isinstance(value, (int, float)) or hasattr(type(value), "__float__")


def real_number(value: Any, name: str, *, error: type[ServokinError] = UsageError,
                finite: bool = False) -> float:
    """``value`` as a float.

    Parameters
    ----------
    value
        What the caller passed.
    name : str
        The argument's name, for the message (``"speed_deg_s"``).
    error : type
        The servokin error to raise (a bad value is bad input: exit 2 on the command line).
    finite : bool
        Also refuse NaN and infinity.

    Raises
    ------
    ServokinError
        ``error``, naming ``name``: not a number (a string, a bool, None, a list ...).
    """
    if not _is_number(value):
        raise error(f"{name} must be a number, not {shown_value(value)}")
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        raise error(f"{name} must be a number, not {shown_value(value)}") from None
    if finite and not math.isfinite(number):
        raise error(f"{name} must be a finite number, not {shown_value(value)}")
    return number


def optional_number(value: Any, name: str, *, error: type[ServokinError] = UsageError
                    ) -> float | None:
    """None stays None; anything else as :func:`real_number`."""
    return None if value is None else real_number(value, name, error=error)


def numbers(value: Any, name: str, size: int | None = None, *,
            error: type[ServokinError] = InvalidTargetError) -> tuple[float, ...]:
    """``value``, a sequence of numbers (a tuple, list, numpy array ...), as floats.

    Parameters
    ----------
    value
        What the caller passed.
    name : str
        The argument's name, for the message (``"target"``, ``"angles_deg"``).
    size : int, optional
        How many there must be.
    error : type
        The servokin error to raise.

    Raises
    ------
    ServokinError
        ``error``, naming ``name``: text (a string or bytes is not a sequence of numbers),
        not a sequence, an element that is not a number, or the wrong count.
    """
    many = f"{size} numbers" if size is not None else "a sequence of numbers"
    if isinstance(value, _TEXT) or isinstance(value, (dict, set, frozenset)):
        raise error(f"{name} must be {many}, not {shown_value(value)}")
    try:
        items = list(value)
    except TypeError:
        raise error(f"{name} must be {many}, not {shown_value(value)}") from None
    for index, item in enumerate(items):
        if not _is_number(item):
            raise error(f"{name} must be {many}; item {index} is {shown_value(item)}")
    if size is not None and len(items) != size:
        raise error(f"{name} must be {many}, not {len(items)}: {shown_value(value)}")
    return tuple(float(item) for item in items)


def text(value: Any, name: str, *, error: type[ServokinError] = UsageError) -> str:
    """``value``, a string; ``error`` naming ``name`` for anything else."""
    if not isinstance(value, str):
        raise error(f"{name} must be a string, not {shown_value(value)}")
    return value


def optional_text(value: Any, name: str, *, error: type[ServokinError] = UsageError
                  ) -> str | None:
    """None stays None; anything else as :func:`text`."""
    return None if value is None else text(value, name, error=error)


def path_like(value: Any, name: str) -> str | Path:
    """``value``, a file name (a string or an ``os.PathLike``); UsageError naming ``name``
    for anything else."""
    if isinstance(value, str):
        return value
    if isinstance(value, os.PathLike):
        return Path(value)
    raise UsageError(f"{name} must be a file name (a str or a Path), not {shown_value(value)}")


def flag(value: Any, name: str) -> bool:
    """``value``, a bool (``0`` and ``1`` too); UsageError naming ``name`` for anything else
    (``"no"`` would read as True)."""
    if isinstance(value, bool) or (isinstance(value, int) and value in (0, 1)):
        return bool(value)
    raise UsageError(f"{name} must be True or False, not {shown_value(value)}")
