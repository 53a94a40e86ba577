"""Argument types the commands share: argparse calls them on the text of an option, and each
either gives the value or raises :class:`argparse.ArgumentTypeError` with the message argparse
shows (``servokin demo: error: argument --speed: must be a positive number, not '0'``).

NaN and infinity are numbers to ``float`` but never a valid speed, timeout or rate (a NaN
timeout would never expire), so every *positive* type refuses them.
"""

from __future__ import annotations

import argparse
import math
from typing import Callable


def number(text: str, *, what: str = "a number") -> float:
    """Any float (NaN and infinity included: the caller checks what it needs)."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None


def positive(text: str) -> float:
    """A finite number above 0."""
    return positive_type()(text)


def positive_type(must: str = "must be a positive number", *,
                  what: str = "a number") -> Callable[[str], float]:
    """A type for finite numbers above 0 whose messages say what the option is: ``must``
    ("the timeout must be a positive number of seconds") for a value out of range, ``what``
    for text that is not a number."""

    def parse(text: str) -> float:
        value = number(text, what=what)
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"{must}, not {text!r}")
        return value

    return parse


def positive_at_most(text: str, maximum: float, too_much: str) -> float:
    """A finite number above 0 and at most ``maximum``; ``too_much`` is the start of the
    message for a larger one ("at most 1000 readings per second")."""
    value = positive(text)
    if value > maximum:
        raise argparse.ArgumentTypeError(f"{too_much}, not {text!r}")
    return value


def positive_int(text: str) -> int:
    """A whole number, at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, not {value}")
    return value
