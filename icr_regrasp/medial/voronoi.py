"""The L∞ Voronoi diagram (medial axis) of a node.

``size(v)`` inside a node is the lower envelope of the distance functions
``f_e(v) = d∞(v, e)`` of the node's boundary segments ``e`` (replicated by
``±L`` on the torus, exactly as :func:`icr_regrasp.grasp.icr.icr_size` does).  Each
``f_e`` is convex and piecewise linear: the maximum of at most six planes
``l_{e,m}(v) = m·v − max(m·a, m·b)`` with ``m ∈ {±x̂, ±ŷ, ±m_e}``, ``‖m‖₁ = 1``.

The diagram is computed exactly, piece by piece (each piece of a node is a
convex polygon).  A *Voronoi edge* is a maximal segment on which two
different features ``e ≠ e'`` tie and are minimal, with fixed active facets
``m, m'``: it lies on the line ``l_{e,m} = l_{e',m'}``, inside the piece,
inside the two facet cones (where ``m`` is the active facet of ``e`` and
``m'`` of ``e'``), minus the open intervals where some third feature is
strictly smaller.  Each of these sets is an interval of the line (the third
feature's sublevel set ``{f_g < l_{e,m}}`` is convex), so every edge is found
by one-dimensional clipping — no sampling.  Size is linear along each edge
(it equals ``l_{e,m}`` there).  Features are pruned per piece by distance
bounds: ``max_piece size <= U = min_e max_vertices f_e`` (``f_e`` is convex,
so its maximum over a convex piece is at a vertex), and a feature whose
lower bound ``max_m min_vertices l_{e,m}`` exceeds ``U`` is never minimal
in the piece.  A cover of each piece by a few boxes sharpens this (every ``f_e``
and every facet plane is 1-Lipschitz in L∞, so values at a box's centre bound
them in the box): a feature never within ``2r`` of the envelope at any box centre
is never minimal, and a pair of features, or of facets, must be near the envelope
in a common box to tie on it.

Degenerate L∞ bisectors (two points sharing a coordinate, a segment and its
own endpoint) are 2-dimensional because two features share a *plane*; no
crease exists between coincident planes, so such a tie region contributes no
edge and the envelope is linear across it: that is the tie-break (the region
is absorbed by its neighbours' edges).

The Section VIII-B switch search over these edges is
:func:`icr_regrasp.margins.voronoi_switch`.  Why the search over the edges is
exact (Section VIII-B): along the line
``u = c`` in node ``a`` the size is piecewise linear; within the region where
one feature ``e`` is minimal it equals the convex ``f_e``, so a local maximum
lies where the minimal feature changes — on a Voronoi edge — or at the line's
ends (the node boundary, size 0).  A point where the envelope passes from a
plane of ``e`` to a plane of ``e' ≠ e`` lies on the crease of those two
planes with both active and minimal, which is exactly a Voronoi edge above.
Hence ``g_a(c) = max_w size(c, w)`` is the upper envelope of the linear
functions that the Voronoi edges define over their ``u``-intervals, and
``max_c min(g_a, g_b) = max over pairs (i, j) of max_c min(A_i(c), B_j(c))``
because ``min(max_i A_i, max_j B_j) = max_{i,j} min(A_i, B_j)``.  For one
pair on the common subinterval the optimum is at a subinterval end, at the
crossing of the two linear functions, or where one of them peaks below the
other (for linear pieces the peaks are subinterval ends): the five rules.

No planar lift is needed, so nodes that wind around the torus are handled
like any other: each piece is treated in its own cell coordinates against the
node's boundary replicated by ``±L`` in both coordinates — the same sites that
:func:`icr_regrasp.grasp.icr.icr_size` uses, so the diagram's sizes are the exact
size formula's.  Edges are split where a piece ends; across a portal the
envelope is continuous, so the split pieces join up.

The diagram needs nothing but convex pieces and the node's boundary, so it is
built unchanged on a hand's pair space (:meth:`HandSwitchingGraph.pair_view
<icr_regrasp.graph.labelled.HandSwitchingGraph.pair_view>`), whose cells may hold
several clipped pieces.  :func:`max_min_along` is the other tool of the
search with a hand: the node's size along a segment against a linear
function, exactly.

This module is hand-written: no maintained Python package computes L∞
segment Voronoi diagrams (CGAL's ``Segment_Delaunay_graph_Linf_2`` is C++).
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import InvalidInputError
from ..geometry.arcs import split_at_seam
from ..geometry.linf import segment_facets
from ..geometry.torus import replicate
from ..grasp.icr import node_boundary

__all__ = ["VoronoiDiagram", "linf_voronoi", "linf_voronoi_many", "branch_values", "envelope_at",
           "max_min_along", "parallel_build_available", "voronoi_restricted"]

_AXIS_INDEX = {"u": 0, "w": 1}
_CHUNK = 1 << 21          # elements per vectorised block (bounds temporary memory)
_PAIR_A, _PAIR_B = np.triu_indices(6, 1)        # the 15 unordered pairs of facets
_BATCH_PIECES = 128       # pieces per vectorised pass of linf_voronoi_many
_LOW = 2                  # sites per piece tried first against each crease segment
_FORK_PIECES = 1500       # fewer pieces than this are built in this process whatever jobs is
_CELLS = 16               # boxes per piece in the cover that prunes sites and facet pairs
_OTHER = np.array([[k for k in range(6) if k != m] for m in range(6)])   # facets m' != m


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
        ``K`` segments from :func:`node_boundary`, site ``k`` is segment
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
        :func:`linf_voronoi_many`, the batch's time shared equally).
    eps : float
        The value tolerance of the construction (``Tolerance.fc(L)``); an edge
        counts on the line ``c`` when its ``c``-interval is within ``eps``.
    pieces : ndarray of int or None
        ``None`` for the full diagram; for a diagram restricted to some of the
        node's pieces (:func:`linf_voronoi_many` with ``pieces=``), those pieces:
        its edges are then the full diagram's edges in them, in the same order.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> vd = linf_voronoi(sg, 0)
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
        >>> g, w = linf_voronoi(sg, 0).best_on_line([1.0], "u")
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


def linf_voronoi(sg, node: int) -> VoronoiDiagram:
    """The exact L∞ Voronoi diagram of a node's boundary (cached on ``sg``).

    Parameters
    ----------
    sg : SwitchingGraph
    node : int

    Returns
    -------
    VoronoiDiagram

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> vd = linf_voronoi(sg, 0)
    >>> vd.edges.shape[1:], vd.sizes.shape[1:]
    ((2, 2), (2,))
    """
    if not 0 <= int(node) < sg.num_nodes:
        raise InvalidInputError(f"node {node} does not exist (the graph has {sg.num_nodes} nodes)")
    cache = sg.cache("voronoi")
    node = int(node)
    if node not in cache:
        cache[node] = _build(sg, node)
    return cache[node]


def linf_voronoi_many(sg, nodes, *, jobs=1, pieces=None) -> dict:
    """The diagrams of several nodes, built in one vectorised pass (cached on ``sg``).

    The same diagrams as :func:`linf_voronoi` node by node, bit for bit; nodes already
    cached are not rebuilt.  With ``pieces``, the diagrams of the nodes it names are
    restricted to those of their pieces (cheaper when a search only reads some of them).

    Parameters
    ----------
    sg : SwitchingGraph
    nodes : iterable of int
    jobs : int, default 1
        Processes: with ``jobs > 1`` the nodes are shared out between this process and
        ``jobs - 1`` forked workers (on platforms whose processes fork cheaply and
        safely, such as Linux; elsewhere, or for a few pieces, they are built here).
        The diagrams do not depend on it.
    pieces : dict, optional
        ``{node: piece ids}`` (some of ``sg.nodes.node_pieces[node]``): that node's
        diagram restricted to those pieces, the edges of the full diagram whose
        ``edge_piece`` is among them, bit for bit and in the same order (its ``pieces``
        attribute says which).  Restricted diagrams are cached apart from the full ones
        (under ``"voronoi_pieces"``, with their pieces: a later request for pieces
        outside them gets the full diagram); a node whose full diagram is cached, or
        that needs all its pieces, gets the full diagram.

    Returns
    -------
    dict
        ``{node: VoronoiDiagram}``.

    Raises
    ------
    InvalidInputError
        If a node does not exist or ``jobs`` is not a positive integer.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> d = linf_voronoi_many(sg, range(sg.num_nodes))
    >>> d[0] is linf_voronoi(sg, 0)
    True
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> full = linf_voronoi(sg, 0)
    >>> sg.clear_cache()
    >>> some = np.asarray(sg.nodes.node_pieces[0])[::2]
    >>> r = linf_voronoi_many(sg, [0], pieces={0: some})[0]
    >>> in_some = np.isin(full.edge_piece, some)
    >>> np.array_equal(r.edges, full.edges[in_some]), len(sg.cache("voronoi"))
    (True, 0)
    """
    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)) or jobs < 1:
        raise InvalidInputError(f"jobs must be a positive integer, got {jobs!r}")
    nodes = sorted({int(v) for v in nodes})
    for v in nodes:
        if not 0 <= v < sg.num_nodes:
            raise InvalidInputError(f"node {v} does not exist (the graph has {sg.num_nodes} "
                                    f"nodes)")
    if pieces is not None:
        return _restricted_many(sg, nodes, pieces, int(jobs))
    cache = sg.cache("voronoi")
    todo = [v for v in nodes if v not in cache]
    npieces = [len(sg.nodes.node_pieces[v]) for v in todo]
    cache.update(_build_shared(sg, todo, npieces, int(jobs)))
    return {v: cache[v] for v in nodes}


def _restricted_many(sg, nodes, pieces, jobs):
    """:func:`linf_voronoi_many` with ``pieces``: the full diagrams of the nodes it does
    not restrict, the restricted ones of the others (cached with their pieces).
    """
    full = sg.cache("voronoi")
    part = sg.cache("voronoi_pieces")
    out, sel = {}, {}
    plain = []
    for v in nodes:
        if v in full or v not in pieces:
            plain.append(v)
            continue
        own = np.asarray(sg.nodes.node_pieces[v], dtype=np.int64)
        want = np.isin(own, np.asarray(pieces[v], dtype=np.int64))
        if want.all():
            plain.append(v)
            continue
        d = part.get(v)
        if d is not None:
            if np.isin(own[want], d.pieces).all():
                out[v] = d
            else:                         # asked again for more: the full diagram, once
                plain.append(v)
            continue
        sel[v] = own[want]                # in the node's order of pieces
    if plain:
        out.update(linf_voronoi_many(sg, plain, jobs=jobs))
    if sel:
        todo = sorted(sel)
        npieces = [len(sel[v]) for v in todo]
        for v, d in _build_shared(sg, todo, npieces, jobs, sel).items():
            part[v] = out[v] = _only_pieces(d, sel[v])
    return {v: out[v] for v in nodes}


def voronoi_restricted(sg, node: int, pieces=None) -> VoronoiDiagram:
    """The cached diagram of ``node`` that holds every edge in ``pieces`` (all the node's
    pieces if ``None``): the full one if it is cached, else a restricted one (from
    :func:`linf_voronoi_many` with ``pieces=``) whose pieces include them, else the
    full one, built.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> own = sg.nodes.node_pieces[0]
    >>> d = linf_voronoi_many(sg, [0], pieces={0: own[:1]})[0]
    >>> voronoi_restricted(sg, 0, own[:1]) is d, voronoi_restricted(sg, 0).pieces is None
    (True, True)
    """
    node = int(node)
    full = sg.cache("voronoi")
    if node in full:
        return full[node]
    if pieces is not None:
        d = sg.cache("voronoi_pieces").get(node)
        if d is not None and np.isin(np.asarray(pieces, dtype=np.int64), d.pieces).all():
            return d
    return linf_voronoi(sg, node)


def _build_shared(sg, todo, npieces, jobs, sel=None):
    """:func:`_build_batches`, shared out with forked workers (:func:`_build_forked`) when
    ``jobs > 1``, there are at least ``_FORK_PIECES`` pieces and processes fork.
    """
    if jobs > 1 and sum(npieces) >= _FORK_PIECES and parallel_build_available():
        return _build_forked(sg, todo, npieces, jobs, sel)
    return _build_batches(sg, todo, npieces, sel)


def _build_batches(sg, todo, npieces, sel=None):
    """The diagrams of ``todo`` in batches of about ``_BATCH_PIECES`` pieces (the temporaries
    stay bounded); ``sel``: ``{node: pieces}`` of restricted diagrams (:func:`_build_many`).
    """
    out = {}
    s = 0
    while s < len(todo):
        e, tot = s, 0
        while e < len(todo) and (e == s or tot + npieces[e] <= _BATCH_PIECES):
            tot += npieces[e]
            e += 1
        out.update(_build_many(sg, todo[s:e], sel))
        s = e
    return out


def parallel_build_available() -> bool:
    """Whether :func:`linf_voronoi_many` can share its work out with ``jobs > 1``: processes
    fork (cheap, and the workers inherit the graph; not on macOS, where forking is unsafe
    with the system's libraries, nor on Windows).

    Examples
    --------
    >>> isinstance(parallel_build_available(), bool)
    True
    """
    return "fork" in multiprocessing.get_all_start_methods() and sys.platform != "darwin"


_FORKED = {}        # the graph a forked worker builds on (set just before the fork)


def _build_forked(sg, todo, npieces, jobs, sel=None):
    """:func:`_build_batches` shared out by pieces: the first share here, the others in
    forked workers (which inherit ``sg``); the diagrams come back without their sites,
    which are rebuilt here from the same boundaries.
    """
    node_boundary(sg, todo[0])                    # computed once, before the fork
    cum = np.cumsum(npieces)
    cut = np.searchsorted(cum, cum[-1] * np.arange(1, jobs) / jobs, side="right")
    cut = np.unique(np.r_[0, cut, len(todo)])
    parts = [(todo[a:b], npieces[a:b]) for a, b in zip(cut[:-1], cut[1:]) if b > a]
    if len(parts) < 2:                  # one node, or one outweighing the others: no share
        return _build_batches(sg, todo, npieces, sel)
    _FORKED["sg"] = sg
    try:
        ctx = multiprocessing.get_context("fork")
        with concurrent.futures.ProcessPoolExecutor(len(parts) - 1, mp_context=ctx) as ex:
            futs = [ex.submit(_build_part, *p, sel) for p in parts[1:]]
            out = _build_batches(sg, *parts[0], sel)
            for fut in futs:
                for v, fields in fut.result().items():
                    out[v] = VoronoiDiagram(v, sg.perimeter,
                                            replicate(node_boundary(sg, v), sg.perimeter),
                                            *fields)
    finally:
        _FORKED.clear()
    return out


def _build_part(todo, npieces, sel):  # pragma: no cover - runs in a forked worker
    out = _build_batches(_FORKED["sg"], todo, npieces, sel)
    return {v: (d.edges, d.sizes, d.edge_sites, d.edge_piece, d.vertices, d.edge_vertices,
                d.stats, d.eps) for v, d in out.items()}


# ---------------------------------------------------------------- the search

def _axis(axis):
    if axis not in _AXIS_INDEX:
        raise InvalidInputError(f"axis must be 'u' or 'w', not {axis!r}")
    return _AXIS_INDEX[axis]


def branch_values(rows, c):
    """Value and other coordinate of branch rows at ``c`` (broadcasting, clipped)."""
    c0, c1 = rows[..., 0], rows[..., 1]
    span = c1 - c0
    num = np.subtract(c, c0)
    lam = np.zeros(np.broadcast_shapes(num.shape, span.shape))
    np.divide(num, span, out=lam, where=span > 0)
    np.maximum(lam, 0.0, out=lam)
    np.minimum(lam, 1.0, out=lam)
    return (rows[..., 2] + lam * (rows[..., 3] - rows[..., 2]),
            rows[..., 4] + lam * (rows[..., 5] - rows[..., 4]))


def envelope_at(rows, c, eps, *, split=None):
    """Upper envelope of the branches at points ``c``: (value, other).

    A branch counts at ``c`` when ``c`` is within ``eps`` of its interval (it
    is then evaluated at its nearer end: a point within ``eps`` of the line,
    whose size differs by at most ``eps`` — size is 1-Lipschitz).  With
    ``split=k`` the envelopes of ``rows[:k]`` and ``rows[k:]`` are returned
    (``(value, other, value, other)``), computed in one pass.
    """
    if split is not None:
        k = int(split)
        if k == 0 or k == len(rows):
            return (*envelope_at(rows[:k], c, eps), *envelope_at(rows[k:], c, eps))
        c = np.asarray(c, float)
        # rows that count at no point are -inf everywhere: leaving them out changes no
        # maximum nor which row attains it first (a superset is kept: slack 2 eps)
        cs = np.sort(c)
        hit = (np.searchsorted(cs, rows[:, 1] + 2 * eps, side="right")
               > np.searchsorted(cs, rows[:, 0] - 2 * eps, side="left"))
        if not hit.all():
            ka, kb = hit[:k], hit[k:]
            if not ka.any() or not kb.any():
                return (*envelope_at(rows[:k][ka], c, eps), *envelope_at(rows[k:][kb], c, eps))
            rows, k = rows[hit], int(ka.sum())
        out = [np.zeros(len(c)), np.full(len(c), np.nan), np.zeros(len(c)),
               np.full(len(c), np.nan)]
        step = max(1, _CHUNK // len(rows))
        for s in range(0, len(c), step):
            v, lam = _branch_matrix(rows, c[s:s + step, None], eps)
            r = np.arange(v.shape[0])
            for t, sl in ((0, slice(0, k)), (2, slice(k, None))):
                j = np.argmax(v[:, sl], axis=1)
                best = v[:, sl][r, j]
                ok = best > 0
                rw = rows[sl]
                out[t][s:s + step] = np.where(ok, best, 0.0)
                out[t + 1][s:s + step] = np.where(
                    ok, rw[j, 4] + lam[:, sl][r, j] * (rw[j, 5] - rw[j, 4]), np.nan)
        return tuple(out)
    c = np.asarray(c, float)
    val = np.zeros(len(c))
    oth = np.full(len(c), np.nan)
    if len(rows) == 0 or len(c) == 0:
        return val, oth
    step = max(1, _CHUNK // len(rows))
    c0, c1, s0, s1, x0, x1 = rows.T
    span = c1 - c0
    pos = span > 0
    ds, dx = s1 - s0, x1 - x0
    for s in range(0, len(c), step):
        cc = c[s:s + step, None]
        inside = (c0 <= cc + eps) & (cc - eps <= c1)
        # branch_values, the other coordinate only where the value is largest
        num = cc - c0
        lam = np.zeros(num.shape)
        np.divide(num, span, out=lam, where=pos)
        np.maximum(lam, 0.0, out=lam)
        np.minimum(lam, 1.0, out=lam)
        v = s0 + lam * ds
        v[~inside] = -np.inf
        j = np.argmax(v, axis=1)
        r = np.arange(len(cc))
        best = v[r, j]
        ok = best > 0
        val[s:s + step] = np.where(ok, best, 0.0)
        oth[s:s + step] = np.where(ok, x0[j] + lam[r, j] * dx[j], np.nan)
    return val, oth


def _branch_matrix(rows, cc, eps):
    """Values of every branch at points ``cc`` (column), ``-inf`` where a branch does not
    count (:func:`envelope_at`), and the interpolation parameters.
    """
    c0, c1 = rows[:, 0], rows[:, 1]
    span = c1 - c0
    num = cc - c0
    lam = np.zeros(num.shape)
    np.divide(num, span, out=lam, where=span > 0)
    np.clip(lam, 0.0, 1.0, out=lam)
    v = np.multiply(lam, rows[:, 3] - rows[:, 2])
    v += rows[:, 2]
    out = c0 > cc + eps
    out |= cc - eps > c1
    np.copyto(v, -np.inf, where=out)
    return v, lam


def max_min_along(sg, vd, p0, p1, a0, a1, *, floor=0.0):
    """``max over τ ∈ [0, 1] of min(a(τ), size(p(τ)))`` along segments, exactly (vectorised).

    ``p(τ) = p0 + τ (p1 − p0)`` are segments in the plane of node ``vd.node``
    of ``sg`` (any real coordinates, taken mod ``L``) and ``a(τ) = a0 + τ (a1 − a0)``
    linear functions; ``size`` is the node's size (0 outside the node).

    Along a segment the size is the lower envelope of the sites' distance
    functions ``f_k`` (each convex and piecewise linear, the maximum of its six
    facet planes), so ``min(a, size)`` is largest at an end of the range where
    ``a > floor``, where ``a`` crosses a facet plane of a site (``a = f_k``
    needs ``a = `` one of ``f_k``'s planes), or at a local maximum of the
    envelope, which lies on a Voronoi edge of the node (where the minimal site
    changes); a plateau of the envelope ends at such an edge or at the range's
    end.  These candidates are evaluated by the exact distance to the sites
    near the segment (a site farther, in L∞, than ``max a`` cannot lower
    ``min(a, size)``) and by node membership.  Segments that come nowhere near an
    edge of the diagram whose size beats ``floor`` by their distance are skipped
    (``size(v) ≤ max over edges e of (s(e) − d∞(v, e))``).

    Parameters
    ----------
    sg : graph
        The graph of the node (``nodes_at``, ``grasps.tolerance``).
    vd : VoronoiDiagram
        The node's diagram (:func:`linf_voronoi`).
    p0, p1 : array_like, shape (S, 2)
    a0, a1 : array_like, shape (S,)
    floor : float, default 0
        Only values above ``floor`` are sought.

    Returns
    -------
    value : ndarray, shape (S,)
        The maximum (0 where it does not exceed ``floor``).
    tau : ndarray, shape (S,)
        Where it is attained (NaN where ``value`` is 0).
    count : int
        Candidates evaluated.

    Examples
    --------
    >>> import icr_regrasp as ir, math
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> vd = linf_voronoi(sg, 0)
    >>> # across the bottom–top band at u = 1: size peaks at tan(α)/2 on its centre line
    >>> v, t, _ = max_min_along(sg, vd, [[1.0, 3.5]], [[1.0, 4.5]], [1.0], [1.0])
    >>> bool(abs(v[0] - math.tan(math.radians(10)) / 2) < 1e-12), bool(abs(t[0] - 0.5) < 1e-9)
    (True, True)
    """
    p0 = np.asarray(p0, float).reshape(-1, 2)
    p1 = np.asarray(p1, float).reshape(-1, 2)
    a0 = np.asarray(a0, float).ravel()
    a1 = np.asarray(a1, float).ravel()
    S = len(p0)
    L = vd.perimeter
    tol = sg.grasps.tolerance.length(L)
    value = np.zeros(S)
    tau = np.full(S, np.nan)
    if S == 0 or len(vd.sites) == 0:
        return value, tau, 0
    da = a1 - a0
    # the range of τ where a > floor
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (floor - a0) / da
    ta = np.where(da > 0, r, 0.0)
    tb = np.where(da < 0, r, 1.0)
    ta, tb = np.clip(ta, 0.0, 1.0), np.clip(tb, 0.0, 1.0)
    amax = np.maximum(a0 + ta * da, a0 + tb * da)
    live = (tb >= ta) & (amax > floor)
    sel = np.flatnonzero(live)
    if not len(sel):
        return value, tau, 0
    # each segment moved by whole periods so that its middle is in [0, L)² (the sites
    # are the node's boundary replicated by ±L around that square)
    D = p1 - p0
    mid = p0 + 0.5 * (ta + tb)[:, None] * D
    p0 = p0 - L * np.floor(mid / L)
    q0 = p0[sel] + ta[sel, None] * D[sel]
    q1 = p0[sel] + tb[sel, None] * D[sel]
    lo, hi = np.minimum(q0, q1), np.maximum(q0, q1)
    # a segment must come within s(e) − floor of a Voronoi edge e with s(e) > floor: from a
    # point of the node, steepest ascent (rate 1 per unit of L∞ length: ‖m‖₁ = 1) reaches
    # an edge, so size(v) ≤ max over edges of (s(e) − d∞(v, e))
    emin, emax = vd.replicated_edge_boxes()
    es = np.tile(vd.sizes.max(1), 9) if vd.num_edges else np.zeros(0)
    high = np.flatnonzero(es > floor)
    grow = (es[high] - floor + tol)[:, None]
    hit, _ = _near_boxes(lo, hi, np.zeros(len(sel)), emin[high] - grow, emax[high] + grow, L)
    ok = np.zeros(len(sel), bool)
    ok[hit] = True
    sel, lo, hi = sel[ok], lo[ok], hi[ok]
    if not len(sel):
        return value, tau, 0
    nrm, h, smin, smax = vd.site_facets()
    # sites near each segment: L∞ box gap at most max a (no site beyond the node's
    # largest size can be the nearest one inside the node)
    reach = np.minimum(amax[sel], vd.sizes.max(initial=0.0)) + tol
    glo, ghi = lo.min(0) - reach.max(), hi.max(0) + reach.max()
    fin = np.flatnonzero(np.all((smin <= ghi) & (smax >= glo), axis=1))
    ps, pf = _near_boxes(lo, hi, reach, smin[fin], smax[fin], L)     # ps sorted
    pf = fin[pf]
    cnt = np.bincount(ps, minlength=len(sel))
    K = max(int(cnt.max()), 1)
    slot = np.arange(len(ps)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    near = np.full((len(sel), K), -1, np.int64)
    near[ps, slot] = pf
    # candidates (index into sel, τ): the range's ends
    cs = [np.arange(len(sel)), np.arange(len(sel))]
    ct = [ta[sel], tb[sel]]
    # a crossing a facet plane of a near site
    g = sel[ps]
    num = np.einsum("nmx,nx->nm", nrm[pf], p0[g]) - h[pf] - a0[g, None]
    den = da[g, None] - np.einsum("nmx,nx->nm", nrm[pf], D[g])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num / den
    ok = (den != 0) & (t >= ta[g, None]) & (t <= tb[g, None])
    r_, m_ = np.nonzero(ok)
    cs.append(ps[r_])
    ct.append(t[r_, m_])
    # the segment crossing a Voronoi edge of the node (local maxima of the envelope)
    E9 = vd.replicated_edges()
    if len(E9):
        emin, emax = vd.replicated_edge_boxes()
        ein = np.flatnonzero(np.all((emin <= hi.max(0) + tol) & (emax >= lo.min(0) - tol),
                                    axis=1))
        i_, e_ = _near_boxes(lo, hi, np.full(len(sel), tol), emin[ein], emax[ein], L)
        e_ = ein[e_]
        if len(i_):
            i_ = np.r_[i_, i_]
            tt = np.r_[_segment_params(p0[sel[i_[:len(e_)]]], D[sel[i_[:len(e_)]]], E9[e_], tol),
                       _segment_params(p0[sel[i_[len(e_):]]], D[sel[i_[len(e_):]]],
                                       E9[e_, ::-1], tol)]
            ok = (tt >= ta[sel[i_]] - 1e-12) & (tt <= tb[sel[i_]] + 1e-12)
            cs.append(i_[ok])
            ct.append(np.clip(tt[ok], ta[sel[i_[ok]]], tb[sel[i_[ok]]]))
    cs, ct = np.concatenate(cs), np.concatenate(ct)
    # exact values: min(a, distance to the near sites), 0 outside the node
    gi = sel[cs]
    pts = p0[gi] + ct[:, None] * D[gi]
    av = a0[gi] + ct * da[gi]
    env = np.empty(len(cs))
    step = max(1, _CHUNK // (6 * K))
    for s in range(0, len(cs), step):
        idx = near[cs[s:s + step]]
        fv = np.einsum("nkmx,nx->nkm", nrm[np.maximum(idx, 0)], pts[s:s + step])
        fv = np.maximum((fv - h[np.maximum(idx, 0)]).max(-1), 0.0)
        env[s:s + step] = np.where(idx >= 0, fv, np.inf).min(-1)
    val = np.minimum(av, env)
    keep = val > floor
    if keep.any():
        k = np.flatnonzero(keep)
        inside = sg.nodes_at(np.mod(pts[k, 0], L), np.mod(pts[k, 1], L)) == vd.node
        val[k[~inside]] = 0.0
    val[~keep] = 0.0
    order = np.lexsort((-val, cs))
    first = order[np.r_[True, cs[order][1:] != cs[order][:-1]]]
    got = val[first] > 0
    value[sel[cs[first[got]]]] = val[first[got]]
    tau[sel[cs[first[got]]]] = ct[first[got]]
    return value, tau, int(len(cs))


def _near_boxes(lo, hi, margin, bmin, bmax, L, group=48):
    """Pairs ``(i, k)``: box ``i`` (``lo``, ``hi``) within L∞ gap ``margin[i]`` of box ``k``.

    Boxes ``i`` are grouped by place (a coarse grid of the square, then the
    other coordinate), each group first against all boxes ``k`` by the
    group's bounding box, then each member against the survivors: no
    ``len(lo) × len(bmin)`` temporary.  The pairs come sorted by ``i``.
    """
    n = len(lo)
    if n == 0 or len(bmin) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    mid = 0.5 * (lo + hi)
    order = np.lexsort((mid[:, 1], np.floor(mid[:, 0] / (L / 32.0))))
    out_i, out_k = [], []
    for s in range(0, n, group):
        g = order[s:s + group]
        m = margin[g].max()
        glo, ghi = lo[g].min(0) - m, hi[g].max(0) + m
        cand = np.flatnonzero(np.all((bmin <= ghi) & (bmax >= glo), axis=1))
        if not len(cand):
            continue
        gap = np.maximum(bmin[cand][None] - hi[g][:, None], lo[g][:, None] - bmax[cand][None])
        i_, k_ = np.nonzero(gap.max(-1) <= margin[g][:, None])
        out_i.append(g[i_])
        out_k.append(cand[k_])
    if not out_i:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    i_, k_ = np.concatenate(out_i), np.concatenate(out_k)
    o = np.argsort(i_, kind="stable")
    return i_[o], k_[o]


def _segment_params(p0, D, E, tol):
    """Parameters ``τ`` where segments ``p0 + τ D`` meet segments ``E`` (pairwise; NaN if not).

    Collinear overlapping pairs give the parameter of ``E``'s first endpoint
    on the segment (call it again with ``E`` reversed for the other).
    """
    q0 = E[:, 0]
    F = E[:, 1] - q0
    w = q0 - p0
    cr = D[:, 0] * F[:, 1] - D[:, 1] * F[:, 0]
    nD = np.abs(D).sum(1)
    nF = np.abs(F).sum(1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[:, 0] * F[:, 1] - w[:, 1] * F[:, 0]) / cr
        mu = (w[:, 0] * D[:, 1] - w[:, 1] * D[:, 0]) / cr
        par = np.abs(cr) <= 1e-12 * nD * nF
        # parallel: E's endpoints projected on the segment, if on its line
        dd = np.einsum("kx,kx->k", D, D)
        tp = np.einsum("kx,kx->k", w, D) / dd
        off = np.abs(w[:, 0] * D[:, 1] - w[:, 1] * D[:, 0]) / np.sqrt(dd)
    slack = tol / np.maximum(nF, tol)
    hit = ~par & (mu >= -slack) & (mu <= 1 + slack)
    on = par & (dd > 0) & (off <= tol)
    return np.where(hit, t, np.where(on, tp, np.nan))


def _facets(rep):
    """Facet normals (F, 6, 2), offsets (F, 6) and a mask of non-duplicate facets."""
    nrm, h = segment_facets(rep)
    F = len(nrm)
    ok = np.ones((F, 6), bool)
    for k in (4, 5):   # m_e of an axis-parallel segment repeats an axis facet (exactly)
        ok[:, k] = ~np.any(np.all(nrm[:, k:k + 1, :] == nrm[:, :4, :], axis=-1), axis=1)
    return nrm, h, ok


def _clip_line(A, B, v0, d, vtol, athr):
    """Interval ``[t_lo, t_hi]`` of ``v0 + t d`` with ``A x <= B`` (rows padded with 0).

    A constraint that changes by less than ``vtol`` over the piece
    (``|alpha| <= athr``) is parallel to the line: it holds if it holds within
    ``vtol`` (so a crease on the piece's side is kept).
    """
    # one constraint at a time over all the lines (the constraints are few: reductions
    # along a short axis cost more than these passes)
    t_lo = np.full(len(d), -np.inf)
    t_hi = np.full(len(d), np.inf)
    bad = np.zeros(len(d), bool)
    dx, dy, vx, vy = d[:, 0], d[:, 1], v0[:, 0], v0[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(A.shape[1]):
            ax, ay = A[:, k, 0], A[:, k, 1]
            alpha = ax * dx + ay * dy
            beta = B[:, k] - (ax * vx + ay * vy)
            # the slack only decides lines along a constraint (a crease on the piece's side)
            bad |= (np.abs(alpha) <= athr) & (beta < -vtol)
            r = beta / alpha              # used only where the row is not parallel
            np.minimum(t_hi, np.where(alpha > athr, r, np.inf), out=t_hi)
            np.maximum(t_lo, np.where(alpha < -athr, r, -np.inf), out=t_lo)
    t_lo[bad] = np.inf
    return t_lo, t_hi


def _build(sg, node):
    return _build_many(sg, [node])[node]


def _piece_geometry(G, pieces, tol):
    """The pieces as padded convex polygons (pad by repeating the first vertex), their rows
    ``PA x <= PB``, centroids, L∞ radii, diameters and bounding boxes.
    """
    V = G.vertices[pieces]
    cnt = G.counts[pieces]
    if G.padded and len(cnt):
        V = V[:, :max(int(cnt.max()), 3)]     # clipped pieces are padded far beyond their size
    M = V.shape[1]
    valid = np.arange(M)[None, :] < cnt[:, None]
    V = np.where(valid[..., None], V, V[:, :1, :])
    D = np.roll(V, -1, axis=1) - V
    x, y = V[..., 0], V[..., 1]
    orient = np.sign(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1))
    nin = np.stack([-D[..., 1], D[..., 0]], axis=-1) * orient[:, None, None]
    nl = np.linalg.norm(nin, axis=-1, keepdims=True)
    PA = np.where(nl > 0, -nin / np.where(nl > 0, nl, 1.0), 0.0)      # PA x <= PB
    PB = np.einsum("pkx,pkx->pk", PA, V)
    cen = np.einsum("pk,pkx->px", valid, V) / cnt[:, None]             # inside the piece
    rad = np.abs(V - cen[:, None, :]).max(axis=(1, 2))
    diam = np.maximum(2.0 * np.linalg.norm(V - cen[:, None, :], axis=-1).max(1), tol)
    return V, PA, PB, cen, rad, diam, V.min(1), V.max(1)


def _near_pieces(G, own, want, tol):
    """``want`` and the pieces of ``own`` whose bounding box is within ``2 tol`` of one of
    theirs, in the order of ``own``: every copy of an edge of ``want`` found in another
    piece (its ends on the same ``tol`` grid) is in these.
    """
    keep = np.isin(own, want)
    if keep.all() or not keep.any():
        return own[keep]
    V = G.vertices[own]
    valid = (np.arange(V.shape[1])[None, :] < G.counts[own][:, None])[..., None]
    lo = np.where(valid, V, np.inf).min(1)
    hi = np.where(valid, V, -np.inf).max(1)
    klo, khi = lo[keep] - 2 * tol, hi[keep] + 2 * tol
    rest = np.flatnonzero(~keep)
    step = max(1, _CHUNK // (4 * len(klo)))
    near = np.zeros(len(rest), bool)
    for s in range(0, len(rest), step):
        r = rest[s:s + step]
        near[s:s + step] = np.all((lo[r, None, :] <= khi[None]) & (hi[r, None, :] >= klo[None]),
                                  axis=2).any(1)
    keep[rest[near]] = True
    return own[keep]


def _only_pieces(d, pieces):
    """Diagram ``d`` restricted to its edges in ``pieces`` (the vertices they use, in
    order), with ``pieces`` recorded.
    """
    pieces = np.asarray(pieces, dtype=np.int64)
    k = np.isin(d.edge_piece, pieces)
    used, ev = np.unique(d.edge_vertices[k], return_inverse=True)
    stats = dict(d.stats, pieces=len(pieces))
    return VoronoiDiagram(d.node, d.perimeter, d.sites, d.edges[k], d.sizes[k],
                          d.edge_sites[k], d.edge_piece[k], d.vertices[used],
                          ev.reshape(-1, 2).astype(d.edge_vertices.dtype), stats, d.eps,
                          pieces=pieces)


def _pieces_box(G, pieces):
    """The bounding box ``(lo, hi)`` of the vertices of ``pieces`` (as the pieces' boxes of
    :func:`_piece_geometry` reduce to; ``±inf`` for none).
    """
    if not len(pieces):
        return np.full(2, np.inf), np.full(2, -np.inf)
    V = G.vertices[pieces]
    valid = (np.arange(V.shape[1])[None, :] < G.counts[pieces][:, None])[..., None]
    return (np.where(valid, V, np.inf).min((0, 1)), np.where(valid, V, -np.inf).max((0, 1)))


def _batch_sites(sg, nodes, geos, sls, L, tol, nbox=None):
    """The sites of each node near its pieces and the rows (piece, site) within the bound
    ``U_p`` (bbox gaps, then exact values at the centroid), for all the nodes at once.

    Returns ``(reps, site_ids, R, F, qp, qf)``: per node its boundary replicated by ``±L``
    and the indices into it of the sites within reach of the node (``L / 2`` of its
    pieces' bounding box); ``R`` those sites of all the nodes in turn, ``F`` their count
    per node; the rows (sorted by piece, then site) index the pieces and the sites of
    the nodes that have both, in turn.
    """
    reps = [replicate(node_boundary(sg, v), L) for v in nodes]
    cen = np.concatenate([g[3][sl] for g, sl in zip(geos, sls)])
    rad = np.concatenate([g[4][sl] for g, sl in zip(geos, sls)])
    bmin = np.concatenate([g[6][sl] for g, sl in zip(geos, sls)])
    bmax = np.concatenate([g[7][sl] for g, sl in zip(geos, sls)])
    npc = np.array([len(g[3][sl]) for g, sl in zip(geos, sls)], dtype=np.int64)
    nsite = np.array([len(r) for r in reps], dtype=np.int64)
    rep = np.concatenate(reps) if reps else np.zeros((0, 2, 2))
    snode = np.repeat(np.arange(len(nodes)), nsite)
    smin, smax = rep.min(1), rep.max(1)
    # per node the bounding box of its pieces, grown by the reach
    pend = np.cumsum(npc)
    has = npc > 0
    nlo = np.full((len(nodes), 2), np.inf)
    nhi = np.full((len(nodes), 2), -np.inf)
    if has.any():
        nlo[has] = np.minimum.reduceat(bmin, (pend - npc)[has], axis=0)
        nhi[has] = np.maximum.reduceat(bmax, (pend - npc)[has], axis=0)
    if nbox is not None:                  # given: the box of all of each node's pieces
        nlo = np.array([b[0] for b in nbox]).reshape(-1, 2)
        nhi = np.array([b[1] for b in nbox]).reshape(-1, 2)
    reach = L / 2
    near = np.all((smax >= nlo[snode] - reach) & (smin <= nhi[snode] + reach), axis=1)
    F = np.bincount(snode[near], minlength=len(nodes))
    sbase = np.cumsum(nsite) - nsite
    site_ids = np.split(np.flatnonzero(near) - sbase[snode[near]], np.cumsum(F)[:-1])
    R = rep[near]
    Rmin, Rmax = smin[near], smax[near]
    # the live nodes (pieces and sites): every (piece, site) pair of each
    live = (F > 0) & has
    pl = np.concatenate([np.arange(pend[k] - npc[k], pend[k]) for k in np.flatnonzero(live)]
                        or [np.zeros(0, np.int64)])
    Fl = np.repeat(F[live], npc[live])                  # sites per live piece
    sb = np.repeat((np.cumsum(F) - F)[live], npc[live])  # its node's first site in R
    T = int(Fl.sum())
    pr = np.repeat(np.arange(len(pl)), Fl)
    fr = np.repeat(sb, Fl) + (np.arange(T) - np.repeat(np.cumsum(Fl) - Fl, Fl))
    p_ = pl[pr]
    # the L∞ box gaps, max(Rmin - hi, lo - Rmax, 0) per coordinate
    gap = np.maximum(np.maximum(Rmin[fr] - bmax[p_], bmin[p_] - Rmax[fr]).max(1), 0.0)
    # U0 >= the envelope on the piece: the least value at the centroid, plus the radius
    nrm, h = segment_facets(R)
    fc = np.maximum((np.einsum("tmx,tx->tm", nrm[fr], cen[p_]) - h[fr]).max(1), 0.0)
    U0 = np.full(len(pl), np.inf)
    if T:
        U0[Fl > 0] = np.minimum.reduceat(fc, (np.cumsum(Fl) - Fl)[Fl > 0])
    U0 = U0 + rad[pl]
    keep = gap <= U0[pr] + tol
    # rows in the live nodes' own numbering of pieces and sites
    lsoff = np.cumsum(np.where(live, F, 0)) - np.where(live, F, 0)
    lpoff = np.cumsum(np.where(live, npc, 0)) - np.where(live, npc, 0)
    pnode = np.repeat(np.arange(len(nodes)), npc)
    qp = (p_ - (pend - npc)[pnode[p_]] + lpoff[pnode[p_]])[keep]
    qf = (fr - (np.cumsum(F) - F)[pnode[p_]] + lsoff[pnode[p_]])[keep]
    Rl = R[np.repeat(live, F)]
    return reps, site_ids, Rl, F, qp, qf


def _last_min(x):
    """``x.min(-1)`` for a short last axis (one pass per column: faster, the same values)."""
    out = x[..., 0].copy()
    for k in range(1, x.shape[-1]):
        np.minimum(out, x[..., k], out=out)
    return out


def _last_max(x):
    """``x.max(-1)`` for a short last axis (see :func:`_last_min`)."""
    out = x[..., 0].copy()
    for k in range(1, x.shape[-1]):
        np.maximum(out, x[..., k], out=out)
    return out


def _pad_columns(arrs, M, fill_first):
    """Concatenate ``(n_k, M_k, ...)`` arrays padded to ``M`` columns (with column 0, or 0)."""
    out = []
    for a in arrs:
        if a.shape[1] < M:
            pad = (np.repeat(a[:, :1], M - a.shape[1], axis=1) if fill_first
                   else np.zeros((a.shape[0], M - a.shape[1]) + a.shape[2:]))
            a = np.concatenate([a, pad], axis=1)
        out.append(a)
    return np.concatenate(out)


def _build_many(sg, nodes, sel=None):
    """The diagrams of ``nodes`` (distinct ints) in one vectorised pass: ``{node: diagram}``.

    Every step after the per-node choice of sites works on the rows (piece, site) of all
    the nodes at once; the diagrams are those of building each node alone, bit for bit
    (every operation is row-wise, and the rows of each node keep their order).  ``sel``:
    ``{node: pieces}`` (in the node's order) builds those nodes' diagrams on those pieces
    and the pieces near them (:func:`_near_pieces`) only, with the sites chosen for all
    the node's pieces, and keeps the edges in those pieces: the rows of each piece, and
    so its edges, are those of the full build, and an edge found in two pieces (both
    sides of a portal) is kept from the same one as there.
    """
    t_start = time.perf_counter()
    G, N = sg.grasps, sg.nodes
    L = sg.perimeter
    tol = G.tolerance.length(L)           # generous slack for pruning, merging vertices
    vtol = G.tolerance.fc(L)              # strict comparisons of values (ties)
    nodes = [int(v) for v in nodes]
    pieces = [np.asarray(N.node_pieces[v], dtype=np.int64) for v in nodes]
    nbox = None
    if sel:                               # the sites within reach of all the node's pieces
        nbox = [_pieces_box(G, p) for p in pieces]
        pieces = [_near_pieces(G, p, sel[v], tol) if v in sel else p
                  for v, p in zip(nodes, pieces)]
    npc = np.array([len(p) for p in pieces], dtype=np.int64)
    allp = np.concatenate(pieces) if pieces else np.zeros(0, np.int64)
    if G.padded:                          # per node: its pieces trimmed to their own size
        geos = [_piece_geometry(G, p, tol) for p in pieces]
        sls = [slice(None)] * len(nodes)
    else:                                 # one padded width: all the pieces at once
        geo = _piece_geometry(G, allp, tol)
        off = np.r_[0, np.cumsum(npc)]
        geos = [geo] * len(nodes)
        sls = [slice(off[k], off[k + 1]) for k in range(len(nodes))]
    out = {}
    reps, site_ids, R, Fs, qp, qf = _batch_sites(sg, nodes, geos, sls, L, tol, nbox)
    ks = [k for k in range(len(nodes)) if Fs[k] and len(pieces[k])]
    for k, v in enumerate(nodes):
        if not (Fs[k] and len(pieces[k])):
            out[v] = _empty(v, L, reps[k], t_start, len(pieces[k]), vtol)
    if not ks:
        return out
    live = [(k, reps[k], site_ids[k]) for k in ks]
    # --- all live nodes at once: global piece and site indices (qp, qf count the live
    # nodes' pieces and sites only: the others have none)
    geo_rows = [tuple(g[sls[k]] for g in geos[k]) for k in ks]
    # columns past a piece's vertex count repeat vertex 0 (their rows of PA are null):
    # padding or dropping them changes no minimum, maximum or clipped interval
    Mk = [max(int(G.counts[pieces[k]].max()), 3) for k in ks]
    Mg = max(Mk)
    V = _pad_columns([g[0][:, :m] for g, m in zip(geo_rows, Mk)], Mg, True)
    PA = _pad_columns([g[1][:, :m] for g, m in zip(geo_rows, Mk)], Mg, False)
    PB = _pad_columns([g[2][:, :m] for g, m in zip(geo_rows, Mk)], Mg, False)
    cen = np.concatenate([g[3] for g in geo_rows])
    diam = np.concatenate([g[5] for g in geo_rows])
    pnode = np.repeat(np.arange(len(live)), [len(pieces[k]) for k in ks])   # piece -> live
    poff = np.r_[0, np.cumsum([len(pieces[k]) for k in ks])]
    soff = np.r_[0, np.cumsum([Fs[k] for k in ks])]
    n = int(poff[-1])
    Rmin, Rmax = R.min(1), R.max(1)
    nrm, h, fok = _facets(R)
    # the facet-cone rows of (site f, facet m): l_{f,m'} - l_{f,m} <= 0 for m' != m
    # (the row m' = m is null and is left out)
    cone_a = nrm[:, _OTHER, :] - nrm[:, :, None, :]                  # (F, 6, 5, 2)
    cone_b = h[:, _OTHER] - h[:, :, None]                            # (F, 6, 5)
    vals = np.einsum("qmx,qvx->qmv", nrm[qf], V[qp]) - h[qf][:, :, None]     # (Q, 6, M)
    fv = np.maximum(vals.max(1), 0.0)                                       # f at vertices
    ub = fv.max(1)                                                          # max of f on piece
    U = np.full(n, np.inf)
    np.minimum.at(U, qp, ub)
    vmin, vmax = _last_min(vals), _last_max(vals)                           # (Q, 6)
    lb = np.maximum(vmin.max(1), 0.0)
    keep = lb <= U[qp] + tol
    qp, qf, vals, ub, lb = qp[keep], qf[keep], vals[keep], ub[keep], lb[keep]
    vmin, vmax = vmin[keep], vmax[keep]
    fmask = fok[qf] & (vmin <= U[qp][:, None] + tol)
    # a facet can be active in the piece only if it beats each other facet somewhere
    # (each unordered pair of facets once: b - a is exactly -(a - b))
    qs = np.flatnonzero(fmask.any(1))
    dv = vals[qs][:, _PAIR_A, :] - vals[qs][:, _PAIR_B, :]               # (n, 15, M)
    up, dn_ = _last_max(dv) >= -tol, _last_min(dv) <= tol               # a beats b, b beats a
    beats = np.ones((len(qs), 6, 6), bool)
    beats[:, _PAIR_A, _PAIR_B] = up
    beats[:, _PAIR_B, _PAIR_A] = dn_
    fmask[qs] &= beats.all(2)
    # a cover of each piece by _CELLS boxes: a site never near the envelope in any box is
    # never minimal there (dropped); two sites, and two facets, must be near it in a common box
    bmin = np.concatenate([g[6] for g in geo_rows])
    bmax = np.concatenate([g[7] for g in geo_rows])
    nmb, actb = _cell_bits(qp, qf, nrm, h, bmin, bmax, fmask, tol, n)
    size0 = np.bincount(qp, minlength=n)          # the candidates' order (see below)
    keep = nmb != 0
    qp, qf, vals, ub, lb = qp[keep], qf[keep], vals[keep], ub[keep], lb[keep]
    vmin, vmax, fmask, nmb, actb = vmin[keep], vmax[keep], fmask[keep], nmb[keep], actb[keep]
    Q = len(qp)
    # --- pairs of sites in the same piece (qp is sorted by piece)
    start = np.searchsorted(qp, np.arange(n))
    size = np.bincount(qp, minlength=n)
    rank = np.arange(Q) - start[qp]
    npart = size[qp] - 1 - rank
    I = np.repeat(np.arange(Q), npart)
    J = I + 1 + (np.arange(len(I)) - np.repeat(np.cumsum(npart) - npart, npart))
    # the two sites must be able to tie: neither is above the other on the whole piece
    ok = (lb[I] <= ub[J] + tol) & (lb[J] <= ub[I] + tol) & (nmb[I] & nmb[J] != 0)
    I, J = I[ok], J[ok]
    # facet pairs near the envelope in a common box (whose crease may meet the piece at a
    # level in [max lb, U])
    pi_, mi, mj = np.nonzero(actb[I][:, :, None] & actb[J][:, None, :] != 0)
    i, j = I[pi_], J[pi_]
    # the cheap tests first (the second is implied by the vertex test: rounding is monotone)
    im, jm = 6 * i + mi, 6 * j + mj                   # rows of the (Q * 6, ...) flat views
    vmin_f, vmax_f = vmin.reshape(-1), vmax.reshape(-1)
    a0, a1, b0, b1 = vmin_f[im], vmax_f[im], vmin_f[jm], vmax_f[jm]
    good = ((a1 >= np.maximum(lb[i], lb[j]) - tol) & (a0 - b1 <= tol) & (a1 - b0 >= -tol))
    i, j, mi, mj, im, jm = i[good], j[good], mi[good], mj[good], im[good], jm[good]
    vals_f = vals.reshape(len(vals) * 6, -1)
    diff = vals_f[im] - vals_f[jm]                                      # (n, M)
    good = (_last_min(diff) <= tol) & (_last_max(diff) >= -tol)
    i, j, mi, mj = i[good], j[good], mi[good], mj[good]
    ncand = np.bincount(pnode[qp[i]], minlength=len(live))
    # per piece, its _LOW sites of smallest maximum (rows into qp; -1 pads)
    o = np.lexsort((ub, qp))
    rk = np.arange(Q) - start[qp[o]]
    low = np.full((n, _LOW), -1, np.int64)
    w = rk < _LOW
    low[qp[o[w]], rk[w]] = o[w]
    # per node, the candidates grouped by the number of sites of their piece (less padding;
    # counted before the cover's pruning, which keeps the edges' order)
    order = np.lexsort((size0[qp[i]], pnode[qp[i]]))
    i, j, mi, mj = i[order], j[order], mi[order], mj[order]
    res = []
    s, nc = 0, len(i)
    while s < nc:
        g = int(size[qp[i[min(nc - 1, s + 4096)]]])
        e = min(nc, s + max(4096, _CHUNK // (12 * g)))
        res.append(_creases(i[s:e], j[s:e], mi[s:e], mj[s:e], qp, qf, lb, nrm, h, Rmin, Rmax,
                            PA, PB, cen, diam, start, size, vtol, cone_a, cone_b, low))
        s = e
    res = [o for o in res if o is not None and len(o[0])]
    Qn = np.bincount(pnode[qp], minlength=len(live))
    seconds = (time.perf_counter() - t_start) / len(nodes)
    if res:
        E = np.concatenate([o[0] for o in res])
        S = np.concatenate([o[1] for o in res])
        ES = np.concatenate([o[2] for o in res])
        EP = np.concatenate([o[3] for o in res])
    else:
        E, S = np.zeros((0, 2, 2)), np.zeros((0, 2))
        ES, EP = np.zeros((0, 2), np.int64), np.zeros(0, np.int64)
    en = pnode[EP]                              # the live node of each edge (sorted)
    # vertices: endpoints merged on a tol grid, per node; an edge found twice (two facet
    # pairs of the same sites on one line, or both sides of a portal) is kept once
    ends = E.reshape(-1, 2)
    key = np.round(ends / max(tol, np.finfo(float).tiny)).astype(np.int64)
    first, inv = _unique_rows(key, np.repeat(en, 2))
    vn = en[first // 2] if len(first) else np.zeros(0, np.int64)   # node of each vertex
    vstart = np.searchsorted(vn, np.arange(len(live)))
    inv = inv.reshape(-1, 2)
    inv = inv - vstart[en][:, None]             # local vertex numbers
    once, _ = _unique_rows(np.sort(inv, axis=1), en)
    once = np.sort(once)
    E, S, ES, EP, inv, en = E[once], S[once], ES[once], EP[once], inv[once], en[once]
    verts = ends[first]
    eb = np.searchsorted(en, np.arange(len(live) + 1))
    vb = np.r_[vstart, len(first)]
    for t, (k, rep, site_id) in enumerate(live):
        v = nodes[k]
        a, b = eb[t], eb[t + 1]
        npk = len(pieces[k])
        stats = {"pieces": npk, "sites_per_piece": Qn[t] / npk, "candidates": int(ncand[t]),
                 "seconds": seconds}
        if a == b:
            out[v] = _empty(v, L, rep, t_start, npk, vtol)
            out[v].stats.update(stats)
            continue
        out[v] = VoronoiDiagram(v, L, rep, E[a:b], S[a:b], site_id[ES[a:b] - soff[t]],
                                pieces[k][EP[a:b] - poff[t]], verts[vb[t]:vb[t + 1]],
                                inv[a:b], stats, vtol)
    return out


def _cell_bits(qp, qf, nrm, h, bmin, bmax, fmask, tol, n):
    """Which boxes of a cover of its piece each row (piece, site) and each of its facets is
    near the envelope in, as bit masks: ``(near (Q,), facets (Q, 6))``, ints.

    The bounding box of piece ``p`` is cut into ``_CELLS`` boxes of L∞ radius ``r_p``
    around centres ``s``.  Every ``f`` and every facet plane is 1-Lipschitz in L∞
    (``‖m‖₁ = 1``), and so is the envelope ``env = min_f f`` of the piece's rows (the
    sites left out exceed it in the piece).  Where site ``f`` is minimal, at ``v`` in
    box ``s``: ``f(s) ≤ env(s) + 2 r``; where its facet ``m`` is active there too:
    ``l_m(s) ≥ f(s) − 2 r``.  A Voronoi edge point of sites ``i, j`` with facets
    ``mi, mj`` passes both tests for both sites in the same box; a point of the crease
    where ``i`` is not minimal is removed by the site minimal there, which passes the
    first test.  Bounds, not samples: the filter is exact.
    """
    Q = len(qp)
    if Q == 0:
        return np.zeros(0, np.int64), np.zeros((0, 6), np.int64)
    w = bmax - bmin
    K = _CELLS
    # about square boxes: kx * ky <= K, kx / ky near the box's aspect
    with np.errstate(divide="ignore", invalid="ignore"):
        asp = np.where(w[:, 1] > 0, w[:, 0] / w[:, 1], float(K))
    kx = np.clip(np.round(np.sqrt(K * asp)), 1, K).astype(np.int64)
    ky = np.maximum(1, K // kx)
    r = np.maximum(w[:, 0] / (2 * kx), w[:, 1] / (2 * ky))
    c = np.arange(K)[None, :]
    used = c < (kx * ky)[:, None]                   # unused slots repeat box 0
    cx = np.where(used, c % kx[:, None], 0)
    cy = np.where(used, c // kx[:, None], 0)
    S = np.stack([bmin[:, :1] + (cx + 0.5) * (w[:, :1] / kx[:, None]),
                  bmin[:, 1:] + (cy + 0.5) * (w[:, 1:] / ky[:, None])], axis=-1)   # (n, K, 2)
    lc = np.einsum("qmx,qcx->qmc", nrm[qf], S[qp]) - h[qf][:, :, None]         # (Q, 6, K)
    fq = np.maximum(lc.max(1), 0.0)                                          # (Q, K)
    env = np.full((n, K), np.inf)
    np.minimum.at(env, qp, fq)
    slack = (2.0 * r)[qp][:, None] + tol
    near = fq <= env[qp] + slack                                             # (Q, K)
    act = near[:, None, :] & (lc >= fq[:, None, :] - slack[:, :, None]) & fmask[:, :, None]
    bits = np.left_shift(np.int64(1), np.arange(K, dtype=np.int64))
    return near @ bits, act @ bits


def _unique_rows(key, group=None):
    """``np.unique(key, axis=0, return_index=True, return_inverse=True)[1:]`` for (n, 2) ints,
    within each ``group`` (sorted ints; the inverse numbers the rows of all groups in turn).

    The same lexicographic order and the first occurrence of each row (a stable sort),
    without the structured view.
    """
    if group is None:
        group = np.zeros(len(key), np.int64)
    o = np.lexsort((key[:, 1], key[:, 0], group))
    ks = key[o]
    gs = group[o]
    new = np.empty(len(o), bool)
    new[:1] = True
    np.not_equal(ks[1:, 0], ks[:-1, 0], out=new[1:])
    new[1:] |= ks[1:, 1] != ks[:-1, 1]
    new[1:] |= gs[1:] != gs[:-1]
    inv = np.empty(len(o), np.intp)
    inv[o] = np.cumsum(new) - 1
    return o[new], inv


def _empty(node, L, rep, t_start, n, vtol):
    return VoronoiDiagram(node, L, rep, np.zeros((0, 2, 2)), np.zeros((0, 2)),
                          np.zeros((0, 2), np.int64), np.zeros(0, np.int64), np.zeros((0, 2)),
                          np.zeros((0, 2), np.int64),
                          {"pieces": n, "sites_per_piece": 0.0, "candidates": 0,
                           "seconds": time.perf_counter() - t_start}, vtol)


def _removed(cc, gq, pa, pb, top, fi, fj, npl, hp, v0, d, athr, t_lo, t_hi, qf, lbq, nrm, h,
             smin, smax, vtol):
    """The open intervals ``(lo, hi)`` of the crease segments ``cc`` where the site of row ``gq``
    is strictly smaller (the non-empty ones, in the order of the pairs).
    """
    gf = qf[gq]
    # the L∞ gap between the segment's box and the site's (one coordinate at a time)
    lo_box, hi_box = np.minimum(pa, pb), np.maximum(pa, pb)
    gap = np.zeros(len(cc))
    for x in (0, 1):
        np.maximum(gap, smin[gf, x] - hi_box[cc, x], out=gap)
        np.maximum(gap, lo_box[cc, x] - smax[gf, x], out=gap)
    near = (np.maximum(gap, lbq[gq]) < top[cc] + vtol) & (gf != fi[cc]) & (gf != fj[cc])
    cc, gf = cc[near], gf[near]
    # want alpha t < beta for every facet of the site (one facet at a time: few of them)
    nx, ny, hh = npl[cc, 0], npl[cc, 1], hp[cc]
    dx, dy, vx, vy = d[cc, 0], d[cc, 1], v0[cc, 0], v0[cc, 1]
    th = athr[cc]
    never = np.zeros(len(cc), bool)
    lo, hi = t_lo[cc], t_hi[cc]
    with np.errstate(divide="ignore", invalid="ignore"):
        for m in range(6):
            ex, ey = nrm[gf, m, 0] - nx, nrm[gf, m, 1] - ny
            alpha = ex * dx + ey * dy
            beta = (h[gf, m] - hh) - (ex * vx + ey * vy)
            never |= (np.abs(alpha) <= th) & (beta <= vtol)
            r = beta / alpha              # used only where the row is not parallel
            np.minimum(hi, np.where(alpha > th, r, np.inf), out=hi)
            np.maximum(lo, np.where(alpha < -th, r, -np.inf), out=lo)
    live = ~never & (lo < hi)
    return cc[live], lo[live], hi[live]


def _creases(i, j, mi, mj, qp, qf, lbq, nrm, h, smin, smax, PA, PB, cen, diam, start, size,
             vtol, cone_a, cone_b, low):
    """Voronoi edge pieces on the creases ``l_{f_i, mi} = l_{f_j, mj}`` (vectorised)."""
    fi, fj, p = qf[i], qf[j], qp[i]
    fim, fjm = 6 * fi + mi, 6 * fj + mj               # rows of the (F * 6, ...) flat views
    nrm_f, h_f = nrm.reshape(-1, 2), h.reshape(-1)
    npl, hp = nrm_f[fim], h_f[fim]
    nq, hq = nrm_f[fjm], h_f[fjm]
    g = npl - nq
    gn = np.linalg.norm(g, axis=1)
    # planes that differ by less than vtol over the piece: no crease there
    ok = gn * diam[p] > vtol
    if not ok.any():
        return None
    sel = np.flatnonzero(ok)
    i, j, fim, fjm, fi, fj, p = i[sel], j[sel], fim[sel], fjm[sel], fi[sel], fj[sel], p[sel]
    npl, hp, g, gn = npl[sel], hp[sel], g[sel], gn[sel]
    d = np.stack([-g[:, 1], g[:, 0]], axis=1) / gn[:, None]
    v0 = g * ((hp - hq[sel]) / gn ** 2)[:, None]
    v0 = v0 + np.einsum("cx,cx->c", cen[p] - v0, d)[:, None] * d      # foot of the centroid
    # constraints: inside the piece; facet mi active for f_i, mj for f_j
    athr = vtol / diam[p]
    # the three blocks of rows clipped one after the other, each on the candidates still
    # alive (the interval is the intersection: it only shrinks, so a candidate whose
    # interval is already no longer than vtol, or empty, or NaN, is dropped at once)
    sel = np.arange(len(p))
    t_lo = np.full(len(p), -np.inf)
    t_hi = np.full(len(p), np.inf)
    for blk in range(3):
        if blk == 0:
            A_, B_ = cone_a.reshape(-1, 5, 2)[fim], cone_b.reshape(-1, 5)[fim]
        elif blk == 1:
            A_, B_ = cone_a.reshape(-1, 5, 2)[fjm], cone_b.reshape(-1, 5)[fjm]
        else:
            A_, B_ = PA[p], PB[p]
        lo_, hi_ = _clip_line(A_, B_, v0, d, vtol, athr)
        t_lo, t_hi = np.maximum(t_lo, lo_), np.minimum(t_hi, hi_)
        with np.errstate(invalid="ignore"):       # inf - inf: a "bad" (empty) interval
            go = t_hi - t_lo > vtol
        if blk == 2:
            # a piece thinner than vtol / athr across the line leaves every constraint
            # "parallel": the interval is unbounded or empty, and no edge of length > vtol
            # lies there
            go &= np.isfinite(t_lo) & np.isfinite(t_hi)
        if not go.all():
            k = np.flatnonzero(go)
            if not len(k):
                return None
            sel, t_lo, t_hi, v0, d, athr = sel[k], t_lo[k], t_hi[k], v0[k], d[k], athr[k]
            fi, fj, fim, fjm, p = fi[k], fj[k], fim[k], fjm[k], p[k]
    i, j = i[sel], j[sel]
    npl, hp = npl[sel], hp[sel]
    C = len(sel)
    # subtract the open intervals where another site of the piece is strictly smaller;
    # a site whose distance bound on the segment exceeds the crease's top cannot be
    pa = v0 + t_lo[:, None] * d
    pb = v0 + t_hi[:, None] * d
    top = np.maximum(np.einsum("cx,cx->c", npl, pa), np.einsum("cx,cx->c", npl, pb)) - hp
    args = (pa, pb, top, fi, fj, npl, hp, v0, d, athr, t_lo, t_hi, qf, lbq, nrm, h, smin, smax,
            vtol)
    # first against the piece's few lowest sites: a candidate covered by one of their
    # intervals has no gap left (whatever the other intervals), so it is dropped before
    # the full pass
    K = low.shape[1]
    cc = np.repeat(np.arange(C), K)
    gq = low[p].ravel()
    cc, lo, hi = _removed(cc[gq >= 0], gq[gq >= 0], *args)
    covered = (lo == t_lo[cc]) & (hi == t_hi[cc])
    if covered.any():
        k = np.flatnonzero(np.bincount(cc[covered], minlength=C) == 0)
        if not len(k):
            return None
        i, j, fi, fj, p, athr = i[k], j[k], fi[k], fj[k], p[k], athr[k]
        npl, hp, v0, d, t_lo, t_hi = npl[k], hp[k], v0[k], d[k], t_lo[k], t_hi[k]
        pa, pb, top = pa[k], pb[k], top[k]
        C = len(k)
        args = (pa, pb, top, fi, fj, npl, hp, v0, d, athr, t_lo, t_hi, qf, lbq, nrm, h, smin,
                smax, vtol)
    cc = np.repeat(np.arange(C), size[p])
    gq = start[p][cc] + (np.arange(len(cc)) - np.repeat(np.cumsum(size[p]) - size[p], size[p]))
    cc, lo, hi = _removed(cc, gq, *args)
    # per candidate: the removed intervals sorted, the running max of their ends, the gaps
    cnt = np.bincount(cc, minlength=C)
    kmax = int(cnt.max()) if C else 0
    order = np.lexsort((lo, cc))
    cc, lo, hi = cc[order], lo[order], hi[order]
    slot = np.arange(len(cc)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    LO = np.full((C, kmax), np.inf)
    HI = np.full((C, kmax), -np.inf)
    LO[cc, slot] = lo
    HI[cc, slot] = hi
    HI = np.maximum.accumulate(HI, axis=1) if kmax else HI
    gs = np.concatenate([t_lo[:, None], np.maximum(HI, t_lo[:, None])], axis=1)   # (C, k+1)
    ge = np.concatenate([LO, t_hi[:, None]], axis=1)
    keep = np.isfinite(ge)                      # a gap ends at a real interval or at t_hi
    ge = np.minimum(ge, t_hi[:, None])
    keep &= ge - gs > vtol
    rr, kk = np.nonzero(keep)
    ta, tb = gs[rr, kk], ge[rr, kk]
    pa = v0[rr] + ta[:, None] * d[rr]
    pb = v0[rr] + tb[:, None] * d[rr]
    E = np.stack([pa, pb], axis=1)
    sz = np.stack([np.einsum("cx,cx->c", npl[rr], pa) - hp[rr],
                   np.einsum("cx,cx->c", npl[rr], pb) - hp[rr]], axis=1)
    return E, sz, np.stack([fi[rr], fj[rr]], axis=1), p[rr]
