"""Where a round fingertip's centre is when it touches the object: the tip path.

A planar hand's fingertip is a disc of radius ``r`` at the end of its last
link (``tip_radius`` of :meth:`~icr_regrasp.hand.model.Hand.planar`): touching
the boundary at ``p(u)`` on edge ``i``, its centre — the point the links must
reach — is ``p(u) + r·n_i`` with ``n_i`` edge ``i``'s outward normal.  Per
edge that is the edge moved out by ``r``: a segment of the same length and
direction, so the arc-length coordinate ``u`` carries over unchanged and the
reach computation's circle–segment equations stay exact.  A contact exactly at
a vertex uses the edge that starts there (:meth:`Polygon.edge_of`).  With
``r = 0`` the path is the boundary itself.
"""

from __future__ import annotations

import numpy as np

__all__ = ["TipPath", "tip_path"]


class TipPath:
    """The tip path of a polygon for a fingertip of radius ``r`` (see the module).

    It answers what the reach computation asks of the boundary: ``vertices``
    (the start of each moved edge), ``tangents``, ``edge_lengths``,
    ``cumulative``, ``perimeter``, ``n`` and :meth:`point_at`.

    Examples
    --------
    >>> from icr_regrasp.geometry.polygon import Polygon
    >>> sq = Polygon([[0, 0], [2, 0], [2, 2], [0, 2]])
    >>> T = TipPath(sq, 0.5)
    >>> T.point_at(np.array([1.0, 3.0])).tolist()      # below the bottom edge, right of the right one
    [[1.0, -0.5], [2.5, 1.0]]
    >>> T.vertices[0].tolist(), T.perimeter
    ([0.0, -0.5], 8.0)
    """

    def __init__(self, polygon, r):
        self.polygon = polygon
        self.radius = float(r)
        self.outward = -polygon.normals
        self.vertices = polygon.vertices + self.radius * self.outward
        self.tangents = polygon.tangents
        self.edge_lengths = polygon.edge_lengths
        self.cumulative = polygon.cumulative
        self.perimeter = polygon.perimeter
        self.n = polygon.n

    def point_at(self, u) -> np.ndarray:
        """The fingertip centre touching at arc lengths ``u``, shape ``(..., 2)``."""
        u = np.asarray(u, dtype=float)
        i, _ = self.polygon.edge_of(u)
        return self.polygon.point_at(u) + self.radius * self.outward[i]


def tip_path(polygon, r):
    """The polygon itself when ``r == 0``, else its :class:`TipPath`.

    Examples
    --------
    >>> from icr_regrasp.geometry.polygon import Polygon
    >>> sq = Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])
    >>> tip_path(sq, 0.0) is sq
    True
    """
    return polygon if float(r) == 0.0 else TipPath(polygon, r)
