"""The package's exception hierarchy.

Every error raised on purpose by :mod:`icr_regrasp` derives from
:class:`IcrRegraspError`, so ``except ir.IcrRegraspError`` catches them all.
Errors about bad input also derive from :class:`ValueError` so that code
written against the standard library keeps working.
"""

from __future__ import annotations

__all__ = [
    "IcrRegraspError",
    "InvalidInputError",
    "InvalidPolygonError",
    "ShapeFileError",
    "NotForceClosure",
    "NoRegraspSequence",
    "PlanFormatError",
    "PlanCheckError",
    "SolverError",
    "ShapeMismatchError",
    "InternalError",
    "TooLargeError",
    "OutputLockedError",
    "Cancelled",
    "CacheWarning",
]


class IcrRegraspError(Exception):
    """Base class of every exception raised by icr_regrasp."""


class InvalidInputError(IcrRegraspError, ValueError):
    """An argument has a value the algorithm cannot accept (e.g. a half-angle of 95°)."""


class InvalidPolygonError(InvalidInputError):
    """The vertices do not describe a simple polygon (self-intersection, < 3 vertices, NaN, ...)."""


class ShapeFileError(InvalidInputError):
    """A shape file is missing, unreadable or malformed."""


class NotForceClosure(InvalidInputError):
    """A grasp given as a start or a goal is not (strictly) force closure."""


class NoRegraspSequence(IcrRegraspError):
    """Start and goal lie in different components of the switching graph."""


class PlanFormatError(InvalidInputError):
    """A plan file does not match the ``icr-regrasp-plan/1`` format."""


class ShapeMismatchError(PlanFormatError):
    """A plan was made for another shape (its recorded fingerprint or perimeter differs)."""


class PlanCheckError(InvalidInputError):
    """A plan failed :func:`~icr_regrasp.check.checker.check_plan` (raised with ``raise_on_error=True``)."""


class SolverError(IcrRegraspError):
    """An optimisation solver failed; the message names the solver."""


class TooLargeError(InvalidInputError):
    """The input exceeds a configured size limit (see ``max_edges``)."""


class OutputLockedError(InvalidInputError):
    """Another process is writing the same output file (e.g. two sweeps on one ``--out``)."""


class CacheWarning(UserWarning):
    """A cache file could not be used (unreadable, foreign, or failing its certificate).

    The run goes on: what the file could not give is computed afresh and the file is
    rewritten.  It is not a :class:`RuntimeWarning`, so the command line reports it
    and still succeeds.
    """


class Cancelled(IcrRegraspError):
    """The work was abandoned because whoever asked for it no longer waits for it
    (:mod:`icr_regrasp.core.cancel`; e.g. the explorer's client disconnected).
    """


class InternalError(IcrRegraspError, RuntimeError):
    """An internal consistency check failed: a bug in icr_regrasp, not bad input.

    Please report it with the input that triggered it.
    """


def check_option(name, value, choices):
    """Return ``value`` if it is one of ``choices``, else raise :class:`InvalidInputError`.

    The one checker of string options (``method=``, ``objective=``, ``axis=`` …).

    Examples
    --------
    >>> check_option("method", "lp", ("lp", "voronoi"))
    'lp'
    >>> check_option("method", "simplex", ("lp", "voronoi"))
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: method must be one of ['lp', 'voronoi'], got 'simplex'
    """
    if isinstance(value, str) and value in choices:
        return value
    raise InvalidInputError(f"{name} must be one of {list(choices)}, got {value!r}")
