"""Value types for argparse shared by the command line and the ``explore`` command.

Each turns one command-line word into a value or raises
:class:`argparse.ArgumentTypeError` with a one-line message (argparse adds the
option's name).
"""

from __future__ import annotations

import argparse

__all__ = ["clip", "number", "int_at_least"]


def clip(text, limit=60) -> str:
    """``text`` cut to ``limit`` characters (echoed input stays short)."""
    return text if len(text) <= limit else text[:limit] + "…"


def number(text) -> float:
    """A float (``inf`` and ``nan`` are parsed; the commands check ranges).

    Examples
    --------
    >>> number("2.5")
    2.5
    """
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {clip(text)!r}") from None


def int_at_least(low, what="an integer"):
    """An argparse type: an integer ``>= low``.

    Examples
    --------
    >>> int_at_least(3)("5")
    5
    >>> int_at_least(3)("2")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be at least 3, got 2
    """
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not {what}: {clip(text)!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be at least {low}, got {value}")
        return value
    return parse
