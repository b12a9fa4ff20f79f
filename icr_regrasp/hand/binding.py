"""A hand made for one object is bad input for another.

:func:`hand_for` is what every entry point that takes a hand and an object
(:func:`~icr_regrasp.graph.build.switching_graph`,
:func:`~icr_regrasp.check.checker.check_plan`, the pictures, the local page)
runs: an unbound hand is bound to the object, a hand made for this object is
used as it is, and a hand made for another object is refused.  Moving a hand
to another object is the explicit call :meth:`~icr_regrasp.hand.model.Hand.bind`.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InvalidInputError
from ..io.shapefiles import load_shape
from .model import Hand

__all__ = ["hand_for"]


def hand_for(hand, polygon) -> Hand:
    """``hand`` bound to ``polygon``; refused if it was made for another object.

    Parameters
    ----------
    hand : Hand
    polygon : Polygon or str
        The object (anything :func:`~icr_regrasp.io.shapefiles.load_shape` accepts).

    Raises
    ------
    InvalidInputError
        If ``hand`` is not a :class:`Hand`, or is bound to an object of another
        perimeter (an arcs hand) or to another shape (a planar hand).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> hand_for(ir.Hand({1: [(0.5, 1.5)]}), "builtin:rectangle").perimeter
    6.0
    >>> hand_for(ir.Hand({1: [(0.5, 1.5)]}, perimeter=200), "builtin:rectangle")
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: the hand was made for an object of perimeter 200, ...
    """
    if not isinstance(hand, Hand):
        raise InvalidInputError(f"hand must be a Hand, got {type(hand).__name__}")
    poly = load_shape(polygon)
    if not hand.is_bound:
        return hand.bind(poly)
    L = poly.perimeter
    if abs(L - hand.perimeter) > hand.tolerance.length(hand.perimeter):
        raise InvalidInputError(f"the hand was made for an object of perimeter "
                                f"{hand.perimeter:.12g}, this object's is {L:.12g} "
                                "(move it with hand.bind(polygon))")
    if hand.kinematics is None:
        return hand
    if not _same_shape(hand.polygon, poly):
        raise InvalidInputError("the planar hand was made for another shape (of the same "
                                "perimeter); move it with hand.bind(polygon)")
    return hand                              # the same shape: its arcs are the object's


def _same_shape(a, b) -> bool:
    """Whether two polygons have the same vertices, in the same order (to the hand's grid)."""
    va, vb = np.asarray(a.vertices, float), np.asarray(b.vertices, float)
    return a is b or (va.shape == vb.shape and bool(np.array_equal(va, vb)))
