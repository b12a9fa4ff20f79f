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

from ._linf import linf_distance_to_segments
from ._torus import replicate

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
    for v in np.unique(nodes[nodes >= 0]):
        sel = nodes == v
        segs = node_boundary(sg, int(v))
        pts = np.stack([uu[sel], ww[sel]], axis=1)
        rep = replicate(segs, L)
        # only copies near the points matter; keep those within reach of the box
        lo, hi = pts.min(0), pts.max(0)
        smin, smax = rep.min(1), rep.max(1)
        reach = L / 2
        near = np.all((smax >= lo - reach) & (smin <= hi + reach), axis=1)
        out[sel] = linf_distance_to_segments(pts, rep[near])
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
    """Boundary segments of every node, computed for all pieces at once."""
    G, N = sg.grasps, sg.nodes
    eps = G.tolerance.length(sg.perimeter)
    P = G.num_pieces
    M = G.local.shape[1]
    k = np.arange(M)
    valid = k[None, :] < G.counts[:, None]
    nxt = (k[None, :] + 1) % np.maximum(G.counts, 1)[:, None]
    A = G.vertices
    B = np.take_along_axis(A, nxt[..., None], axis=1)
    li = sg.polygon.cumulative[G.cells[:, 0] + 1][:, None]
    lj = sg.polygon.cumulative[G.cells[:, 1] + 1][:, None]
    u0 = G.origins[:, 0][:, None]
    w0 = G.origins[:, 1][:, None]
    # which cell side each edge lies on: 0 right, 1 left, 2 top, 3 bottom, -1 none
    on = [(np.abs(A[..., 0] - li) <= eps) & (np.abs(B[..., 0] - li) <= eps),
          (np.abs(A[..., 0] - u0) <= eps) & (np.abs(B[..., 0] - u0) <= eps),
          (np.abs(A[..., 1] - lj) <= eps) & (np.abs(B[..., 1] - lj) <= eps),
          (np.abs(A[..., 1] - w0) <= eps) & (np.abs(B[..., 1] - w0) <= eps)]
    side = np.full((P, M), -1)
    for sd in range(4):
        side[valid & on[sd] & (side < 0)] = sd
    segs, owner = [], []
    free = valid & (side < 0)
    segs.append(np.stack([A[free], B[free]], axis=1))
    owner.append(np.broadcast_to(np.arange(P)[:, None], (P, M))[free])
    # side edges: subtract the portal intervals (at most two per side)
    pt = N.portals
    cuts = {}
    for a, b, axis, _line, lo, hi in pt:
        a, b, axis = int(a), int(b), int(axis)
        # a's right/top side, b's left/bottom side; b's coordinates shift by the seam
        sa, sb = (0, 1) if axis == 0 else (2, 3)
        cuts.setdefault((a, sa), []).append((lo, hi))
        base_shift = 0.0
        if axis == 0:
            base_shift = G.origins[b, 1] - G.origins[a, 1]
        else:
            base_shift = G.origins[b, 0] - G.origins[a, 0]
        cuts.setdefault((b, sb), []).append((lo + base_shift, hi + base_shift))
    pi, ki = np.nonzero(valid & (side >= 0))
    for p_, k_ in zip(pi.tolist(), ki.tolist()):
        sd = int(side[p_, k_])
        a_, b_ = A[p_, k_], B[p_, k_]
        c = 1 if sd < 2 else 0          # the coordinate that varies along the side
        lo, hi = sorted((a_[c], b_[c]))
        pieces = [(lo, hi)]
        for clo, chi in cuts.get((p_, sd), []):
            nxt_pieces = []
            for x0, x1 in pieces:
                if chi <= x0 or clo >= x1:
                    nxt_pieces.append((x0, x1))
                    continue
                if clo > x0 + eps:
                    nxt_pieces.append((x0, clo))
                if chi < x1 - eps:
                    nxt_pieces.append((chi, x1))
            pieces = nxt_pieces
        for x0, x1 in pieces:
            if x1 - x0 <= eps:
                continue
            s0, s1 = a_.copy(), a_.copy()
            s0[c], s1[c] = x0, x1
            segs.append(np.stack([s0, s1])[None])
            owner.append(np.array([p_]))
    segs = np.concatenate(segs)
    owner = np.concatenate(owner)
    node_of = N.piece_node[owner]
    order = np.argsort(node_of, kind="stable")
    cut = np.searchsorted(node_of[order], np.arange(1, N.num_nodes))
    return {v: segs[idx] for v, idx in enumerate(np.split(order, cut))}
