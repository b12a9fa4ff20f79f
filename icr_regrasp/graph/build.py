"""The one public builder of switching graphs, with or without a hand.

This is the only place that chooses between the graph classes; everything above
the graph layer reads the interface of :class:`~icr_regrasp.graph.base.GraphBase`
(a test keeps ``isinstance`` on graph classes out of every other module).
"""

from __future__ import annotations

import dataclasses

from ..core.errors import InvalidInputError
from ..geometry.polygon import Polygon
from ..grasp.pieces import MAX_EDGES
from ..hand.binding import hand_for
from ..hand.model import Hand
from ..io.shapefiles import load_shape
from .base import GraphBase
from .free import build_free_graph
from .labelled import build_labelled_graph

__all__ = ["switching_graph", "is_switching_graph"]


def switching_graph(polygon, half_angle_deg=None, *, hand=None, mu=None, tolerance=None,
                    max_edges=MAX_EDGES):
    """Build the pieces, the nodes and the switching graph of a polygon; with ``hand``,
    the labelled graph of that hand.

    Parameters
    ----------
    polygon : Polygon or str
        The object, or a shape spec (file path or ``builtin:NAME``).
    half_angle_deg : float, optional
        Friction-cone half-angle α in degrees.
    hand : Hand, optional
        A hand (:class:`~icr_regrasp.hand.model.Hand`): fingers are labelled, reach and
        separation exact; ``Hand.free()`` has every node of the unconstrained graph once
        per finger pair.  ``None`` (default): free, interchangeable fingers.
    mu : float, optional
        Friction coefficient μ = tan α (instead of ``half_angle_deg``).
    tolerance : Tolerance, optional
        The tolerances (default: the polygon's).  The graph's polygon carries the same
        tolerance (``sg.polygon.tolerance is sg.tolerance``), so the plan checker, given
        ``sg.polygon``, tests with the tolerance the graph was built with.
    max_edges : int or None, default 5000
        Refuse polygons with more edges than this before any work is done
        (raises :class:`~icr_regrasp.core.errors.TooLargeError`); ``None``: no limit.

    Returns
    -------
    SwitchingGraph or HandSwitchingGraph
        Both answer the interface of :class:`~icr_regrasp.graph.base.GraphBase`
        (``hand`` is ``None`` for the free graph).

    Examples
    --------
    >>> sg = switching_graph("builtin:rectangle", half_angle_deg=10)
    >>> sg.num_nodes, sg.num_edges, sg.num_components, sg.hand is None
    (4, 0, 4, True)
    >>> h = Hand({1: [(0.0, 1.0)]}, min_separation=0.5)
    >>> switching_graph("builtin:rectangle", 10, hand=h).num_nodes
    6
    """
    if not isinstance(polygon, Polygon):
        polygon = load_shape(polygon)
    if tolerance is not None and tolerance != polygon.tolerance:
        # one tolerance for the graph and all that reads its polygon (the checker too)
        polygon = dataclasses.replace(polygon, tolerance=tolerance)
    options = {"mu": mu, "tolerance": tolerance, "max_edges": max_edges}
    if hand is None:
        return build_free_graph(polygon, half_angle_deg, **options)
    if not isinstance(hand, Hand):
        raise InvalidInputError(f"hand must be a Hand, got {type(hand).__name__}")
    return build_labelled_graph(polygon, half_angle_deg, hand=hand_for(hand, polygon), **options)


def is_switching_graph(sg) -> bool:
    """Whether ``sg`` is a switching graph (what the planners check their input with)."""
    return isinstance(sg, GraphBase)
