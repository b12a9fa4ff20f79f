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
    "SolverError",
    "TooLargeError",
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


class SolverError(IcrRegraspError):
    """An optimisation solver failed; the message names the solver."""


class TooLargeError(InvalidInputError):
    """The input exceeds a configured size limit (see ``max_edges``)."""
