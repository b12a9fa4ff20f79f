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
several clipped pieces.  :func:`~icr_regrasp.medial.along.max_min_along` is the
other tool of the search with a hand: the node's size along a segment against a
linear function, exactly.

This module is the entry point: it builds the diagrams, caches them on the graph and
restricts them to some of a node's pieces (:func:`linf_voronoi`,
:func:`linf_voronoi_many`, :func:`voronoi_restricted`); it also exports the record they
return, :class:`~icr_regrasp.medial.diagram.VoronoiDiagram`.  The rest of the
subpackage:

* :mod:`icr_regrasp.medial.diagram` — the record and its queries;
* :mod:`icr_regrasp.medial.branches` — edges as linear branches over a coordinate
  (values, upper envelope);
* :mod:`icr_regrasp.medial.along` — size along segments (:func:`max_min_along
  <icr_regrasp.medial.along.max_min_along>`);
* :mod:`icr_regrasp.medial.parallel` — builds shared out with forked workers;
* ``_construct``, ``_pieces``, ``_kernels`` (internal) — the vectorised construction
  pass, its inputs (the pieces' geometry, the sites near them) and its kernels.

This code is hand-written: no maintained Python package computes L∞
segment Voronoi diagrams (CGAL's ``Segment_Delaunay_graph_Linf_2`` is C++).
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InvalidInputError
from ._construct import build_many
from .diagram import VoronoiDiagram
from .parallel import build_shared

__all__ = ["linf_voronoi", "linf_voronoi_many", "voronoi_restricted", "VoronoiDiagram"]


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
        cache[node] = build_many(sg, [node])[node]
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
    cache.update(build_shared(sg, todo, npieces, int(jobs)))
    return {v: cache[v] for v in nodes}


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
        for v, d in build_shared(sg, todo, npieces, jobs, sel).items():
            part[v] = out[v] = _only_pieces(d, sel[v])
    return {v: out[v] for v in nodes}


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
