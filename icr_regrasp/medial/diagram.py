"""The record of a node's L∞ Voronoi diagram and its queries.

A :class:`VoronoiDiagram` holds the edges of the diagram (built by
:func:`icr_regrasp.medial.voronoi.linf_voronoi`), the sites they separate and
the size along them; its methods read it as linear branches over one
coordinate (:meth:`~VoronoiDiagram.branches`, :meth:`~VoronoiDiagram.best_on_line`,
:meth:`~VoronoiDiagram.line_upper`) and keep the derived arrays the searches
reuse (facets of the sites, the edges replicated by ``±L``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.errors import InvalidInputError
from ..geometry.arcs import split_at_seam
from ..geometry.linf import segment_facets
from ..geometry.torus import replicate
from .branches import branch_values, envelope_at

__all__ = ["VoronoiDiagram"]

_AXIS_INDEX = {"u": 0, "w": 1}


@dataclass
class VoronoiDiagram:
    """The L∞ Voronoi diagram (medial axis) of one node's boundary.

    Attributes
    ----------
    node : int
        The node.
    perimeter : float
        ``L``; coordinates are cell coordinates in ``[0, L]²``.
    sites : ndarray, shape (F, 2, 2)
        The boundary segments replicated by ``±L`` (the features); with
        ``K`` segments from :func:`~icr_regrasp.grasp.icr.node_boundary`, site ``k`` is segment
        ``k % K`` shifted by ``L * (a, b)``, ``(a, b)`` the ``k // K``-th of
        ``{-1, 0, 1}²`` in row-major order.
    edges : ndarray, shape (E, 2, 2)
        Voronoi edge pieces (each in one piece of the node, with fixed
        active facets), endpoints in cell coordinates.
    sizes : ndarray, shape (E, 2)
        ``size`` at the two endpoints; size is linear along each edge.
    edge_sites : ndarray of int, shape (E, 2)
        The two sites that tie along each edge.
    edge_piece : ndarray of int, shape (E,)
        The piece that holds each edge.
    vertices : ndarray, shape (V, 2)
        The distinct edge endpoints (Voronoi vertices and the breakpoints
        where an active facet or the piece changes).
    edge_vertices : ndarray of int, shape (E, 2)
        Indices of each edge's endpoints into ``vertices``.
    stats : dict
        ``pieces``, ``sites_per_piece`` (mean after pruning), ``candidates``
        (crease lines clipped), ``seconds`` (for diagrams built together by
        :func:`~icr_regrasp.medial.voronoi.linf_voronoi_many`, the batch's time shared equally).
    eps : float
        The value tolerance of the construction (``Tolerance.fc(L)``); an edge
        counts on the line ``c`` when its ``c``-interval is within ``eps``.
    pieces : ndarray of int or None
        ``None`` for the full diagram; for a diagram restricted to some of the
        node's pieces (:func:`~icr_regrasp.medial.voronoi.linf_voronoi_many` with ``pieces=``), those pieces:
        its edges are then the full diagram's edges in them, in the same order.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> vd = ir.linf_voronoi(sg, 0)
    >>> bool(vd.sizes.max() > 0) and vd.num_edges > 0
    True
    """

    node: int
    perimeter: float
    sites: np.ndarray
    edges: np.ndarray
    sizes: np.ndarray
    edge_sites: np.ndarray
    edge_piece: np.ndarray
    vertices: np.ndarray
    edge_vertices: np.ndarray
    stats: dict = field(default_factory=dict)
    eps: float = 0.0
    _memo: dict = field(default_factory=dict, repr=False, compare=False)
    pieces: object = None

    @property
    def num_edges(self) -> int:
        return len(self.edges)

    def site_facets(self):
        """Facets of the sites, kept: normals (F, 6, 2), offsets (F, 6), boxes (F, 2) and (F, 2).

        ``f_k(v) = max(0, max_m normals[k, m]·v − offsets[k, m])`` is the L∞
        distance from ``v`` to site ``k``; the boxes are the sites' bounding boxes.
        """
        if "facets" not in self._memo:
            nrm, h = segment_facets(self.sites)
            self._memo["facets"] = (nrm, h, self.sites.min(1), self.sites.max(1))
        return self._memo["facets"]

    def replicated_edges(self):
        """The edges shifted by the nine ``L * SHIFTS`` (as the sites are): (9E, 2, 2), kept."""
        if "edges9" not in self._memo:
            self._memo["edges9"] = replicate(self.edges.reshape(-1, 2, 2), self.perimeter)
        return self._memo["edges9"]

    def line_upper(self, axis, lo, hi, *, bins=1024):
        """An upper bound of ``max over c ∈ [lo_i, hi_i]`` of :meth:`best_on_line` (vectorised).

        The branches' maxima over ``bins`` equal slices of ``[0, L]`` are kept (per axis), and
        a query takes the largest over the slices it meets (a sparse table: no loop over
        branches); intervals that touch the seam also see the slice on its other side.
        """
        key = ("line_table", axis, bins)
        L = self.perimeter
        if key not in self._memo:
            rows = self.branches(axis)
            w = L / bins
            top = np.zeros(bins)
            if len(rows):
                b0 = np.clip(np.floor(rows[:, 0] / w).astype(np.int64), 0, bins - 1)
                b1 = np.clip(np.floor(rows[:, 1] / w).astype(np.int64), 0, bins - 1)
                cnt = b1 - b0 + 1
                r = np.repeat(np.arange(len(rows)), cnt)
                b = b0[r] + (np.arange(len(r)) - np.repeat(np.cumsum(cnt) - cnt, cnt))
                a_ = np.maximum(rows[r, 0], b * w)
                z_ = np.maximum(a_, np.minimum(rows[r, 1], (b + 1) * w))
                v = np.maximum(branch_values(rows[r], a_)[0], branch_values(rows[r], z_)[0])
                np.maximum.at(top, b, v)
            table = [top]
            k = 1
            while 2 * k <= bins:
                table.append(np.maximum(table[-1][:-k], table[-1][k:]))
                k *= 2
            self._memo[key] = table
        table = self._memo[key]
        w = L / bins
        lo = np.asarray(lo, float)
        hi = np.asarray(hi, float)
        i = np.clip(np.floor(lo / w).astype(np.int64), 0, bins - 1)
        j = np.clip(np.floor(hi / w).astype(np.int64), 0, bins - 1)
        j = np.maximum(i, j)
        lev = np.floor(np.log2(j - i + 1)).astype(np.int64)
        out = np.zeros(len(i))
        for k in np.unique(lev):
            m = lev == k
            t = table[k]
            out[m] = np.maximum(t[i[m]], t[j[m] - (1 << int(k)) + 1])
        out = np.where(i == 0, np.maximum(out, table[0][-1]), out)
        out = np.where(j == bins - 1, np.maximum(out, table[0][0]), out)
        return out

    def replicated_edge_boxes(self):
        """Bounding boxes ``(lo, hi)`` of :meth:`replicated_edges`, kept."""
        if "boxes9" not in self._memo:
            e = self.replicated_edges()
            self._memo["boxes9"] = (e.min(1), e.max(1))
        return self._memo["boxes9"]

    def branches(self, axis: str = "u", arcs=None):
        """The edges as linear functions of the coordinate ``c`` on ``axis``.

        Parameters
        ----------
        axis : {"u", "w"}
            The shared coordinate.
        arcs : list of (start, end), optional
            Keep only edges whose ``c``-interval meets these arcs (ends may
            exceed ``L`` for an arc across the seam).

        Returns
        -------
        ndarray, shape (k, 6)
            Rows ``(c0, c1, s0, s1, x0, x1)`` with ``c0 <= c1``: size goes
            linearly from ``s0`` to ``s1`` and the other coordinate from
            ``x0`` to ``x1`` as ``c`` goes from ``c0`` to ``c1``.  An edge
            with ``c0 == c1`` is a point carrying its larger size.
        """
        key = ("branches", axis)
        if key not in self._memo:
            self._memo[key] = self._branches(_axis(axis))
        rows = self._memo[key]
        if arcs is None:
            return rows.copy()
        keep = np.zeros(len(rows), bool)
        for lo, hi in split_at_seam(arcs, self.perimeter):
            keep |= (rows[:, 1] >= lo) & (rows[:, 0] <= hi)
        return rows[keep]

    def _branches(self, k):
        e, s = self.edges, self.sizes
        c0, c1 = e[:, 0, k], e[:, 1, k]
        x0, x1 = e[:, 0, 1 - k], e[:, 1, 1 - k]
        flip = c1 < c0
        rows = np.stack([np.where(flip, c1, c0), np.where(flip, c0, c1),
                         np.where(flip, s[:, 1], s[:, 0]), np.where(flip, s[:, 0], s[:, 1]),
                         np.where(flip, x1, x0), np.where(flip, x0, x1)], axis=1)
        point = rows[:, 1] <= rows[:, 0]
        if point.any():
            hi = np.where(rows[point, 3] > rows[point, 2], rows[point, 5], rows[point, 4])
            top = np.maximum(rows[point, 2], rows[point, 3])
            rows[point, 2], rows[point, 3] = top, top
            rows[point, 4], rows[point, 5] = hi, hi
        return rows

    def best_on_line(self, c, axis: str = "u"):
        """``g(c) = max`` of size over the node on the line ``axis = c`` (vectorised).

        Returns ``(value, other)``: the largest size and the other coordinate
        where it is attained (``value`` 0 and ``other`` NaN where the line
        misses the diagram).

        Examples
        --------
        >>> import icr_regrasp as ir, math
        >>> sg = ir.switching_graph("builtin:rectangle", 10)
        >>> g, w = ir.linf_voronoi(sg, 0).best_on_line([1.0], "u")
        >>> # tan(α)/2 on the band's centre line (the literal is the example's check, not a tolerance)
        >>> bool(abs(g[0] - math.tan(math.radians(10)) / 2) < 1e-12)
        True
        """
        c = np.mod(np.atleast_1d(np.asarray(c, float)), self.perimeter)
        rows = self.branches(axis)
        val, oth = envelope_at(rows, c, self.eps)
        # c == 0 and c == L are the same line
        seam = c <= self.eps
        if seam.any():
            v2, o2 = envelope_at(rows, c[seam] + self.perimeter, self.eps)
            better = v2 > val[seam]
            val[np.flatnonzero(seam)[better]] = v2[better]
            oth[np.flatnonzero(seam)[better]] = o2[better]
        return val, oth


def _axis(axis):
    if axis not in _AXIS_INDEX:
        raise InvalidInputError(f"axis must be 'u' or 'w', not {axis!r}")
    return _AXIS_INDEX[axis]
