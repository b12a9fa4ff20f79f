"""Value types for argparse shared by the command line and the ``explore`` command.

Each turns one command-line word into a value or raises
:class:`argparse.ArgumentTypeError` with a one-line message (argparse adds the
option's name).
"""

from __future__ import annotations

import argparse
import re

from .errors import InvalidInputError
from .options import half_angle_degrees

__all__ = ["clip", "number", "int_at_least", "half_angle", "scheduler_address", "grasp_pair",
           "finger_grasp", "grasp_spec", "contact_points", "jobs", "MAX_JOBS"]

#: the most processes ``--jobs`` may ask for
MAX_JOBS = 1024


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


def half_angle(text):
    """``--half-angle``: a friction-cone half-angle in degrees, in (0, 90)."""
    value = number(text)
    try:
        half_angle_degrees(value)
    except InvalidInputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return value


def scheduler_address(text):
    """``--scheduler``: a Dask scheduler address (``tcp://HOST:PORT`` …)."""
    if not re.fullmatch(r"(tcp|tls|inproc|ucx|ws|wss)://[^\s/:]+(:\d{1,5})?/?", text):
        raise argparse.ArgumentTypeError(f"expected a Dask scheduler address like "
                                         f"tcp://HOST:PORT, got {clip(text)!r}")
    return text


def grasp_pair(text):
    """``U,W``: two arc lengths."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected U,W (two numbers), got {text!r}")
    return (number(parts[0]), number(parts[1]))


def finger_grasp(text):
    """``U,W`` (a pair) or ``F:U,G:W`` (two named fingers, for a hand)."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected U,W or F:U,G:W, got {text!r}")
    if all(":" not in q for q in parts):
        return (number(parts[0]), number(parts[1]))
    out = {}
    for q in parts:
        f, _, x = q.partition(":")
        if f.strip() not in ("1", "2", "3") or not x:
            raise argparse.ArgumentTypeError(f"expected F:U with a finger 1, 2 or 3, got {q!r}")
        out[int(f)] = number(x)
    if len(out) != 2:
        raise argparse.ArgumentTypeError(f"two different fingers needed, got {text!r}")
    return out


def grasp_spec(text):
    """``U,W`` (arc lengths), ``F:U,G:W`` (named fingers) or ``node:N`` (a node's grasp)."""
    if text.startswith("node:"):
        try:
            return ("node", int(text[len("node:"):]))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected node:N with an integer N, got {text!r}") from None
    return finger_grasp(text)


def contact_points(text):
    """``X1,Y1,X2,Y2``: two contact points."""
    parts = text.split(",")
    if len(parts) != 4:
        raise argparse.ArgumentTypeError(f"expected X1,Y1,X2,Y2 (four numbers), got {text!r}")
    v = [number(x) for x in parts]
    return ((v[0], v[1]), (v[2], v[3]))


def jobs(text):
    """``--jobs``: ``auto`` or an integer in [1, :data:`MAX_JOBS`]."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        value = int_at_least(1)(text)
    except argparse.ArgumentTypeError as err:
        raise argparse.ArgumentTypeError(f"{err} (or auto)") from err
    if value > MAX_JOBS:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_JOBS}, got {clip(text)} (or auto)")
    return value
