"""The choices, defaults and limits of the library's options, in one light module.

Each list of choices and each limit is defined here once and re-exported by
the module that uses it (:mod:`icr_regrasp.grasp.pieces`, :mod:`icr_regrasp.io.plan`,
:mod:`icr_regrasp.margins`, :mod:`icr_regrasp.planning`,
:mod:`icr_regrasp.experiments.sweep`), so the command line builds its parser
without importing numpy or the library's computing modules.
"""

from __future__ import annotations

from .errors import InvalidInputError

__all__ = ["MAX_EDGES", "MAX_WORK", "METHODS", "DEFAULT_SOLVER", "OBJECTIVES", "MARGINS", "ALIGNS",
           "IMAGE_SUFFIXES", "as_float", "half_angle_degrees"]

MAX_EDGES = 5000   # default size limit of grasp_set / switching_graph (``max_edges``)

MAX_WORK = 400_000
"""Default work limit of the command line: candidate edge pairs after the 2α pre-filter.

About 1 s per 100,000 pairs on smooth outlines and up to 15 s (and 1 GB) per
100,000 on outlines with many sharp corners such as gears, whose many nodes
give many switching edges.  ``builtin:blob-300`` at 20° has 20,078 pairs,
``builtin:gear-1000`` at 20° 222,250 and ``builtin:gear-2000`` 890,000.
"""

METHODS = ("lp", "voronoi")           # exact switch-margin methods (``method=``)
DEFAULT_SOLVER = "CLARABEL"           # the LP solver of ``method="lp"`` (``solver=``)
OBJECTIVES = ("fewest", "robust", "epsilon")   # plan objectives (``objective=``)
MARGINS = ("lazy", "batch")           # robust plans: margins of the needed edges or of all first
ALIGNS = ("medial", "graph")          # robust plans: align paths along the medial axis or the graph

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".gif", ".tif", ".tiff", ".webp")
"""Suffixes of raster images, which are traced with ``ir.from_image`` rather than read as shapes."""


def as_float(x, what) -> float:
    """``x`` as a float; booleans and non-numbers are refused with ``what`` in the message.

    Examples
    --------
    >>> as_float("2.5", "mu")
    2.5
    >>> as_float(True, "mu")
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: mu must be a number, got True
    """
    if isinstance(x, bool):
        raise InvalidInputError(f"{what} must be a number, got {x!r}")
    try:
        return float(x)
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"{what} must be a number, got {x!r}") from err


def half_angle_degrees(half_angle_deg) -> float:
    """A friction-cone half-angle in degrees, checked to lie in (0°, 90°).

    Raises
    ------
    InvalidInputError
        If it is not a number or outside (0°, 90°).

    Examples
    --------
    >>> half_angle_degrees(15)
    15.0
    >>> half_angle_degrees(90)
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: half_angle_deg must be in (0, 90) degrees, got 90.0
    """
    a = as_float(half_angle_deg, "half_angle_deg")
    if not 0.0 < a < 90.0:
        raise InvalidInputError(f"half_angle_deg must be in (0, 90) degrees, got {a!r}")
    return a
