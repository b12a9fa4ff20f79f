"""Checks of the numbers a caller passes, with the bad value in the message."""

from __future__ import annotations

import math
import numbers

from .errors import InvalidInputError

__all__ = ["is_number", "finite_number"]


def is_number(x) -> bool:
    """Whether ``x`` is a real number (not a boolean).

    Examples
    --------
    >>> [is_number(x) for x in (1, 2.5, float("nan"), True, "3")]
    [True, True, True, False, False]
    """
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def finite_number(x, what, bound=None) -> float:
    """``x`` as a float, refused unless it is a finite real number (``what`` names it) and,
    with ``bound``, at most ``bound`` in size.

    Examples
    --------
    >>> finite_number(2, "d")
    2.0
    >>> finite_number(float("inf"), "d")
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: d must be finite, got inf
    """
    if not is_number(x):
        raise InvalidInputError(f"{what} must be a number, got {x!r}")
    try:
        v = float(x)
    except OverflowError:
        raise InvalidInputError(f"{what} must be finite, got an integer of "
                                f"{len(str(abs(int(x))))} digits") from None
    if not math.isfinite(v):
        raise InvalidInputError(f"{what} must be finite, got {v!r}")
    if bound is not None and abs(v) > bound:
        raise InvalidInputError(f"{what} must be at most {bound:g} in size, got {v!r}")
    return v
