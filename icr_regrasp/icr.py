"""Independent contact regions: the largest axis-aligned square around a grasp.

``size(v)`` is the half-side of the largest axis-aligned square centred at
grasp ``v`` inside the grasp set ``G`` — the L∞ distance from ``v`` to the
boundary of ``G`` (DESIGN.md, "ICR squares").  A square of half-side ``s`` at
``(u, w)`` means that the first finger anywhere within ``±s`` of ``u`` and the
second within ``±s`` of ``w`` give force closure.  On the torus the square may
cross a seam, so the boundary is replicated by ``±L`` in both coordinates.
"""

from __future__ import annotations

import numpy as np

__all__ = ["node_boundary", "linf_distance_to_segments", "icr_size"]

_SHIFTS = np.array([(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1)], dtype=float)


def node_boundary(sg, node: int) -> np.ndarray:
    """Boundary segments of a node, shape (k, 2, 2), in cell coordinates ``[0, L]²``.

    The boundary is every edge of every piece of the node, less the parts
    shared with a joined neighbour (the portals).  Cached on ``sg``.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> node_boundary(sg, 0).shape      # a hexagonal piece: six boundary edges
    (6, 2, 2)
    """
    cache = sg.__dict__.setdefault("_icr_boundary_cache", {})
    if node not in cache:
        cache.update(_all_boundaries(sg))
    return cache[node]


def linf_distance_to_segments(points, segments) -> np.ndarray:
    """L∞ distance from each point to the nearest of the segments (exact, vectorised).

    ``d∞(v, e) = max(0, max_m (m·v − max(m·a, m·b)) / ‖m‖₁)`` over
    ``m ∈ {±x̂, ±ŷ, ±m_e}`` (the facet normals of the segment ⊕ unit square).

    Examples
    --------
    >>> seg = np.array([[[0.0, 0.0], [2.0, 2.0]]])
    >>> linf_distance_to_segments(np.array([[2.0, 0.0], [3.0, 2.0]]), seg).tolist()
    [1.0, 1.0]
    """
    p = np.asarray(points, float).reshape(-1, 2)
    s = np.asarray(segments, float).reshape(-1, 2, 2)
    if len(s) == 0:
        return np.full(len(p), np.inf)
    normals, h = segment_facets(s)
    out = np.empty(len(p))
    step = max(1, (1 << 22) // (6 * len(s)))
    for k in range(0, len(p), step):
        q = p[k:k + step]
        g = np.einsum("smk,pk->psm", normals, q) - h[None]
        out[k:k + step] = np.maximum(g.max(axis=2), 0.0).min(axis=1)
    return out


def segment_facets(segments):
    """Facet normals and support values of each segment ⊕ unit L∞ square.

    Returns ``normals`` (S, 6, 2) — ``±x̂, ±ŷ, ±m_e`` with ``‖m‖₁ = 1`` — and
    ``h`` (S, 6) ``= max(m·a, m·b)``, so that ``d∞(v, e) = max(0, max_m m·v − h)``.
    """
    s = np.asarray(segments, float).reshape(-1, 2, 2)
    a, b = s[:, 0], s[:, 1]
    e = b - a
    m_e = np.stack([-e[:, 1], e[:, 0]], axis=1)
    m_e = m_e / np.maximum(np.abs(m_e).sum(1, keepdims=True), np.finfo(float).tiny)
    normals = np.empty((len(s), 6, 2))
    normals[:, 0], normals[:, 1] = (1.0, 0.0), (-1.0, 0.0)
    normals[:, 2], normals[:, 3] = (0.0, 1.0), (0.0, -1.0)
    normals[:, 4], normals[:, 5] = m_e, -m_e
    h = np.maximum(np.einsum("smk,sk->sm", normals, a), np.einsum("smk,sk->sm", normals, b))
    return normals, h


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
        rep = (segs[None, :, :, :] + L * _SHIFTS[:, None, None, :]).reshape(-1, 2, 2)
        # only copies near the points matter; keep those within reach of the box
        lo, hi = pts.min(0), pts.max(0)
        smin, smax = rep.min(1), rep.max(1)
        reach = L / 2
        near = np.all((smax >= lo - reach) & (smin <= hi + reach), axis=1)
        out[sel] = linf_distance_to_segments(pts, rep[near])
    return out.reshape(shape)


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
