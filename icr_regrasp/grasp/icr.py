"""Independent contact regions: the largest axis-aligned square around a grasp.

``size(v)`` is the half-side of the largest axis-aligned square centred at
grasp ``v`` inside the grasp set ``G`` — the L∞ distance from ``v`` to the
boundary of ``G`` (DESIGN.md, "ICR squares").  A square of half-side ``s`` at
``(u, w)`` means that the first finger anywhere within ``±s`` of ``u`` and the
second within ``±s`` of ``w`` give force closure.  On the torus the square may
cross a seam, so the boundary is replicated by ``±L`` in both coordinates.
"""

from __future__ import annotations

import itertools

import numpy as np

from ..core.caches import declare_cache
from ..geometry.linf import linf_distance_to_segments, segment_facets
from ..geometry.torus import replicate

# the cache keys this module owns on every switching graph
declare_cache("boundaries", "grasp: boundary segments of each node")

__all__ = ["node_boundary", "linf_distance_to_segments", "icr_size", "piece_centres",
           "square_vertices"]


def node_boundary(sg, node: int) -> np.ndarray:
    """Boundary segments of a node, shape (k, 2, 2), in cell coordinates ``[0, L]²``.

    The boundary is every edge of every piece of the node, less the parts
    shared with a joined neighbour (the portals).  Cached on ``sg``
    (``sg.cache("boundaries")``).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> node_boundary(sg, 0).shape      # a hexagonal piece: six boundary edges
    (6, 2, 2)
    """
    cache = sg.cache("boundaries")
    if node not in cache:
        cache.update(_all_boundaries(sg))
    return cache[node]


_DENSE = 1 << 14     # points × copies of a node above which it gets a dense pass of its own


def icr_size(sg, u, w) -> np.ndarray:
    """``size(v)`` for grasps ``(u, w)`` (vectorised); 0 where not force closure.

    Examples
    --------
    >>> import icr_regrasp as ir, math
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> # bottom–top band |u + w − 5| < tan α: at its centre line the L∞ square
    >>> # touches the band's edges at half-side tan(α)/2
    >>> abs(float(icr_size(sg, 1.0, 4.0)) - math.tan(math.radians(10)) / 2) < 1e-12
    True
    """
    u = np.asarray(u, float)
    w = np.asarray(w, float)
    u, w = np.broadcast_arrays(u, w)
    shape = u.shape
    L = sg.perimeter
    uu, ww = np.mod(u.ravel(), L), np.mod(w.ravel(), L)
    nodes = sg.nodes_at(uu, ww)
    out = np.zeros(len(uu))
    inside = np.flatnonzero(nodes >= 0)
    if not len(inside):
        return out.reshape(shape)
    # the points grouped by node; per node its boundary replicated by ±L, the copies within
    # reach of its points' box; then every (point, copy) pair of a node at once
    order = inside[np.argsort(nodes[inside], kind="stable")]
    nv, first, count = np.unique(nodes[order], return_index=True, return_counts=True)
    pts = np.stack([uu[order], ww[order]], axis=1)
    lo = np.minimum.reduceat(pts, first, axis=0)
    hi = np.maximum.reduceat(pts, first, axis=0)
    reps = [replicate(node_boundary(sg, int(v)), L) for v in nv]
    nrep = np.array([len(r) for r in reps], dtype=np.int64)
    rep = np.concatenate(reps)
    rnode = np.repeat(np.arange(len(nv)), nrep)
    smin, smax = rep.min(1), rep.max(1)
    reach = L / 2
    near = np.all((smax >= lo[rnode] - reach) & (smin <= hi[rnode] + reach), axis=1)
    d = np.full(len(order), np.inf)            # no copy within reach: infinitely far
    # nodes with many points: one dense (points × copies) pass each, as the work is large
    nsite = np.bincount(rnode[near], minlength=len(nv))
    dense = count * nsite > _DENSE
    for k in np.flatnonzero(dense):
        sl = slice(first[k], first[k] + count[k])
        d[sl] = linf_distance_to_segments(pts[sl], reps[k][near[rnode == k]])
    # the others together: each point against its node's near copies (points in node order)
    near &= ~dense[rnode]
    nsite[dense] = 0
    sites = np.flatnonzero(near)
    normals, h = segment_facets(rep[sites])
    per_pt = np.repeat(nsite, count)
    sbase = np.repeat(np.cumsum(nsite) - nsite, count)
    T = int(per_pt.sum())
    pi = np.repeat(np.arange(len(order)), per_pt)
    si = np.repeat(sbase, per_pt) + (np.arange(T) - np.repeat(np.cumsum(per_pt) - per_pt, per_pt))
    dist = np.empty(T)
    step = 1 << 18                            # bounds the temporary (pairs × 6)
    for k in range(0, T, step):
        g = np.einsum("tmk,tk->tm", normals[si[k:k + step]], pts[pi[k:k + step]]) \
            - h[si[k:k + step]]
        dist[k:k + step] = np.maximum(g.max(axis=1), 0.0)
    some = per_pt > 0
    if some.any():
        d[some] = np.minimum.reduceat(dist, (np.cumsum(per_pt) - per_pt)[some])
    out[order] = d
    return out.reshape(shape)


def piece_centres(G):
    """L∞ Chebyshev centre of every piece: the centre of the largest axis-aligned square.

    Returns ``(centres (P, 2), half-sides (P,))``.

    Maximise ``t`` s.t. ``α_m·v + β_m − t‖α_m‖₁ ≥ 0`` for the four force-closure
    half-planes and the four cell sides: a 3-variable LP with 8 constraints per
    piece, solved for all pieces at once by enumerating the 56 vertex triples
    (written by hand: no library solves thousands of tiny LPs in one call).
    """
    P = G.num_pieces
    if P == 0:
        return np.zeros((0, 2)), np.zeros(0)
    cum = G.polygon.cumulative
    H = G.halfplanes                                   # a u + b w + c > 0
    i, j = G.cells[:, 0], G.cells[:, 1]
    box = np.zeros((P, 4, 3))
    box[:, 0] = np.stack([np.ones(P), np.zeros(P), -cum[i]], 1)
    box[:, 1] = np.stack([-np.ones(P), np.zeros(P), cum[i + 1]], 1)
    box[:, 2] = np.stack([np.zeros(P), np.ones(P), -cum[j]], 1)
    box[:, 3] = np.stack([np.zeros(P), -np.ones(P), cum[j + 1]], 1)
    A = np.concatenate([H, box], axis=1)               # (P, 8, 3)
    n1 = np.abs(A[..., :2]).sum(-1, keepdims=True)
    A = np.where(n1 > 0, A / np.where(n1 > 0, n1, 1.0), A)
    x, feas = square_vertices(A[..., :2], A[..., 2], G.tolerance.length(G.polygon.perimeter))
    feas &= x[..., 2] > 0
    score = np.where(feas, x[..., 2], -np.inf)
    k = np.argmax(score, axis=1)
    best = x[np.arange(P), k]
    bad = ~np.isfinite(score[np.arange(P), k])
    if np.any(bad):  # pragma: no cover - positive-area pieces always have a vertex
        v = G.vertices[bad]
        best[bad, :2] = np.nanmean(v, axis=1)
        best[bad, 2] = 0.0
    return best[:, :2].copy(), best[:, 2].copy()


def square_vertices(a, c, tol):
    """Every vertex of the LPs ``max t`` s.t. ``a_m·v + c_m − t ≥ 0`` (rows normalised,
    ``‖a_m‖₁ = 1``), one LP per piece: the largest axis-aligned square in a convex piece.

    Vertices are the triples of tight rows, solved by Cramer's rule for all pieces and
    triples at once (written by hand: no library solves thousands of tiny LPs in one
    call); rows are normalised, so ``|det|`` is O(1).

    Parameters
    ----------
    a : ndarray, shape (P, M, 2)
    c : ndarray, shape (P, M)
    tol : float
        Slack allowed on every row.

    Returns
    -------
    x : ndarray, shape (P, T, 3)
        ``(u, w, t)`` of every triple (``T = M choose 3``).
    feasible : ndarray of bool, shape (P, T)
        The triple is regular and its point satisfies every row within ``tol``.

    Examples
    --------
    >>> a = np.array([[[1.0, 0], [-1, 0], [0, 1], [0, -1]]])     # the square [0, 2]²
    >>> c = np.array([[0.0, 2, 0, 2]])
    >>> x, ok = square_vertices(a, c, 1e-12)
    >>> x[ok][np.argmax(x[ok][:, 2])].tolist()
    [1.0, 1.0, 1.0]
    """
    P, M = c.shape
    rows = np.concatenate([a, -np.ones((P, M, 1))], axis=-1)      # a·v − t = −c when tight
    tri = np.array(list(itertools.combinations(range(M), 3)), dtype=np.int64).reshape(-1, 3)
    Ms, bs = rows[:, tri], -c[:, tri]                               # (P, T, 3, 3), (P, T, 3)
    c0, c1, c2 = Ms[..., 0], Ms[..., 1], Ms[..., 2]                 # columns, each (P, T, 3)
    det = np.einsum("...k,...k->...", c0, np.cross(c1, c2))
    okd = det != 0          # singular triples are no vertex; near-singular ones fail `feas`
    dd = np.where(okd, det, 1.0)
    x = np.stack([np.einsum("...k,...k->...", bs, np.cross(c1, c2)),
                  np.einsum("...k,...k->...", c0, np.cross(bs, c2)),
                  np.einsum("...k,...k->...", c0, np.cross(c1, bs))], axis=-1) / dd[..., None]
    slack = np.einsum("pmk,ptk->ptm", a, x[..., :2]) + c[:, None, :] - x[..., 2:3]
    return x, okd & np.all(slack >= -tol, axis=-1)


def _all_boundaries(sg) -> dict:
    """Boundary segments of every node, computed for all pieces at once.

    A piece edge on none of its cell's sides is a boundary segment as it is; a
    side edge (0 right, 1 left, 2 top, 3 bottom: the first side both ends lie
    on within ``eps``) is cut by the portals on that side (:func:`_side_cuts`,
    :func:`_subtract_cuts`), its parts ordered along the increasing coordinate.
    Per node: the free edges, then the side parts, each in piece and edge order.
    """
    G, N = sg.grasps, sg.nodes
    eps = G.tolerance.length(sg.perimeter)
    P = G.num_pieces
    M = G.local.shape[1]
    A = G.vertices
    valid = np.arange(M)[None, :] < G.counts[:, None]
    B = np.concatenate([A[:, 1:], A[:, :1]], axis=1)      # each edge's end; the last edge closes
    B[np.arange(P), np.maximum(G.counts, 1) - 1] = A[:, 0]
    pe = np.nonzero(valid)[0]                             # the piece of every edge
    A, B = A[valid], B[valid]
    cum = sg.polygon.cumulative
    lines = np.stack([cum[G.cells[pe, 0] + 1], G.origins[pe, 0],
                      cum[G.cells[pe, 1] + 1], G.origins[pe, 1]], axis=1)
    coord = np.array([0, 0, 1, 1])
    on = (np.abs(A[:, coord] - lines) <= eps) & (np.abs(B[:, coord] - lines) <= eps)
    side = np.where(on.any(axis=1), np.argmax(on, axis=1), -1)
    free = side < 0
    free_segs = np.stack([A[free], B[free]], axis=1)
    # side edges: each side edge less the portal intervals cut from it
    es = np.flatnonzero(~free)
    ps, sd = pe[es], side[es]
    c = (sd < 2).astype(np.int64)          # the coordinate that varies along the side
    a_ = A[es]
    rows = np.arange(len(es))
    ea, eb = a_[rows, c], B[es, c]
    flip = eb < ea
    cut_at, cut_lo, cut_hi = _side_cuts(G, N.portals, ps * 4 + sd)
    edge, x0, x1 = _subtract_cuts(np.where(flip, eb, ea), np.where(flip, ea, eb),
                                  cut_at, cut_lo, cut_hi, eps)
    keep = ~(x1 - x0 <= eps)
    edge, x0, x1 = edge[keep], x0[keep], x1[keep]
    side_segs = np.repeat(a_[edge][:, None, :], 2, axis=1)
    rows = np.arange(len(edge))
    side_segs[rows, 0, c[edge]] = x0
    side_segs[rows, 1, c[edge]] = x1
    segs = np.concatenate([free_segs, side_segs])
    node_of = N.piece_node[np.concatenate([pe[free], ps[edge]])]
    order = np.argsort(node_of, kind="stable")
    segs = segs[order]
    cut = np.searchsorted(node_of[order], np.arange(1, N.num_nodes))
    ends = np.concatenate([[0], cut, [len(segs)]]).tolist()
    return {v: segs[s:e].copy() for v, (s, e) in enumerate(zip(ends[:-1], ends[1:]))}


def _side_cuts(G, portals, keys):
    """The portal intervals cut from each side edge, in portal order.

    ``keys`` are ``4 * piece + side`` of the side edges (sides: 0 right,
    1 left, 2 top, 3 bottom).  A portal cuts ``(lo, hi)`` from its first
    piece's right/top side and the same interval, shifted into the second
    piece's coordinates, from that piece's left/bottom side.  Returns
    ``(at, lo, hi)``: ``at`` (E, K) indexes the cut arrays ``lo``, ``hi``
    with the k-th cut of edge ``e`` (-1 where the edge has fewer than
    ``k + 1`` cuts).
    """
    a = portals[:, 0].astype(np.int64)
    b = portals[:, 1].astype(np.int64)
    axis = portals[:, 2].astype(np.int64)
    lo, hi = portals[:, 4], portals[:, 5]
    shift = np.where(axis == 0, G.origins[b, 1] - G.origins[a, 1],
                     G.origins[b, 0] - G.origins[a, 0])
    ckey = np.concatenate([a * 4 + 2 * axis, b * 4 + 2 * axis + 1])
    clo = np.concatenate([lo, lo + shift])
    chi = np.concatenate([hi, hi + shift])
    # the cuts of one side in portal order: a side is only ever a first or only a second piece's
    order = np.argsort(ckey, kind="stable")
    count = np.bincount(ckey, minlength=4 * G.num_pieces)
    first = np.cumsum(count) - count
    first, count = first[keys], count[keys]
    K = int(count.max()) if len(count) else 0
    k = np.arange(K)
    at = np.where(k[None, :] < count[:, None], first[:, None] + k[None, :], -1)
    return at, clo[order], chi[order]


def _subtract_cuts(lo, hi, at, clo, chi, eps):
    """Each interval ``[lo_e, hi_e]`` less its cuts, applied one after another.

    A cut ``(cl, ch)`` leaves a part ``(x0, x1)`` alone when it misses it
    (``ch <= x0`` or ``cl >= x1``); otherwise it keeps ``(x0, cl)`` when
    ``cl > x0 + eps`` and ``(ch, x1)`` when ``ch < x1 - eps``.  Returns the
    remaining parts ``(edge, x0, x1)``, by edge, left to right.

    Examples
    --------
    >>> at = np.array([[0, 1]])
    >>> _subtract_cuts(np.array([0.0]), np.array([10.0]), at, np.array([2.0, 6.0]),
    ...                np.array([3.0, 7.0]), 1e-9)[1:]
    (array([0., 3., 7.]), array([ 2.,  6., 10.]))
    """
    edge = np.arange(len(lo))
    x0, x1 = lo, hi
    for k in range(at.shape[1]):
        q = at[edge, k]
        cut = q >= 0
        cl, ch = clo[q], chi[q]
        miss = ~cut | (ch <= x0) | (cl >= x1)
        left = miss | (cl > x0 + eps)
        right = ~miss & (ch < x1 - eps)
        parts = np.stack([np.stack([x0, np.where(miss, x1, cl)], 1),
                          np.stack([ch, x1], 1)], 1)               # (n, 2 parts, 2 ends)
        ok = np.stack([left, right], 1)
        edge = np.repeat(edge, 2)[ok.ravel()]
        x0, x1 = parts[ok][:, 0], parts[ok][:, 1]
    return edge, x0, x1
