"""Maximum-clearance align paths along the L∞ medial axis of a node.

The clearance of a path is the smallest ICR size along it.  Between two
grasps of a node the best clearance is attained by retracting onto the L∞
Voronoi diagram (medial axis, :func:`icr_regrasp.voronoi.linf_voronoi`):
from a grasp, move straight away from its nearest boundary feature — the
size grows by exactly the distance moved — until a second feature ties (a
point of the diagram); then travel along Voronoi edges, on which size is
linear, so a path's bottleneck is the smallest endpoint size of its edges.
The widest path through that graph (a path in its maximum spanning tree) is
found first, then the shortest among the paths that keep that bottleneck.
Every returned path is re-measured with the exact segment clearance.
"""

from __future__ import annotations

import numpy as np

__all__ = ["max_clearance_path"]

_CACHE_SIZE = 4096      # cached paths per switching graph


def max_clearance_path(sg, p, q, *, node=None):
    """A path from grasp ``p`` to grasp ``q`` inside one node with the largest clearance.

    Parameters
    ----------
    sg : SwitchingGraph
    p, q : (float, float)
        Grasps ``(u, w)`` of one node; ``p`` may use unwrapped coordinates
        (any reals), and the returned path starts exactly at ``p``.
    node : int, optional
        The node holding both grasps (found, and checked, when omitted).

    Returns
    -------
    path : ndarray, shape (k, 2)
        Unwrapped polyline from ``p`` to a copy of ``q`` (``q`` shifted by a
        multiple of ``L`` in each coordinate).
    clearance : float
        Its exact clearance (smallest ICR size along it).

    Returns ``(None, 0.0)`` when the node's diagram gives no connection
    (callers then keep their own path).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> path, c = max_clearance_path(sg, (0.2, 4.75), (1.8, 3.15))
    >>> bool(c >= min(sg.icr(0.2, 4.75), sg.icr(1.8, 3.15)) - 1e-12)
    True
    """
    L = sg.perimeter
    eps = sg.grasps.tolerance.length(L)
    p = np.asarray(p, float)
    q = np.asarray(q, float)
    if node is None:
        node = sg.node_at(*p)
        if node is None or sg.node_at(*q) != node:
            return None, 0.0
    # whole paths are cached per node and end points (switch squares recur across queries)
    cache = sg.__dict__.setdefault("_clearance_path_cache", {})
    key = (int(node), *np.round(np.mod(p, L) / eps).astype(np.int64).tolist(),
           *np.round(np.mod(q, L) / eps).astype(np.int64).tolist())
    if key in cache:
        offsets, clr = cache[key]
        return (None, 0.0) if offsets is None else (p + offsets, clr)
    path, clr = _max_clearance_path(sg, p, q, int(node))
    if len(cache) >= _CACHE_SIZE:   # bounded: random starts and goals would grow it forever
        cache.clear()
    cache[key] = (None if path is None else path - p, clr)
    return path, clr


def _max_clearance_path(sg, p, q, node):
    from .planner import path_clearance, segment_clearance
    from .voronoi import linf_voronoi

    L = sg.perimeter
    eps = sg.grasps.tolerance.length(L)
    vd = linf_voronoi(sg, int(node))
    if vd.num_edges == 0:
        return None, 0.0
    net = _network(sg, vd)
    xp, kp, sp = _retract(sg, vd, net, p)
    xq, kq, sq = _retract(sg, vd, net, q)
    V = net["nv"]
    P_, Q_ = V, V + 1                      # the two attachment vertices
    ea, eb = [net["a"]], [net["b"]]
    w, ln = [net["w"]], [net["len"]]
    for idx, x, s_, k in ((P_, xp, sp, kp), (Q_, xq, sq, kq)):
        for end in (0, 1):
            ea.append([idx])
            eb.append([net["vid"][vd.edge_vertices[k, end]]])
            w.append([min(s_, float(vd.sizes[k, end]))])
            ln.append([float(np.abs(_wrap(vd.edges[k, end] - x, L)).sum())])
    if kp == kq:  # both on one edge: straight along it
        ea.append([P_]), eb.append([Q_]), w.append([min(sp, sq)])
        ln.append([float(np.abs(_wrap(xq - xp, L)).sum())])
    ea, eb = np.concatenate(ea), np.concatenate(eb)
    w, ln = np.concatenate(w), np.concatenate(ln)
    pos = np.vstack([net["pos"], xp, xq])
    # widest bottleneck (a path in the maximum spanning tree), then the shortest
    # path that keeps it
    B = _bottleneck(net, ea[len(net["a"]):], eb[len(net["a"]):], w[len(net["w"]):], P_, Q_)
    if B is None:
        return None, 0.0
    route = _shortest(ea, eb, ln, w >= B - eps, V + 2, P_, Q_)
    # unwrapped polyline: p, then minimal-image steps through the route, then q
    stops = np.vstack([np.mod(p, L), pos[route], np.mod(q, L)])   # route starts at x_p
    steps = _wrap(np.diff(stops, axis=0), L)
    path = _dedupe(p + np.vstack([np.zeros(2), np.cumsum(steps, axis=0)]), eps)
    # Along the diagram's edges size is linear, so the interior of the route
    # keeps the bottleneck B exactly; only the retraction and attachment
    # segments at both ends are measured (exactly) here.
    if len(path) <= 6:
        return path, float(path_clearance(sg, int(node), path))
    ends = np.vstack([path[:3], path[-3:]])
    first = np.array([0, 1, 3, 4])               # segments 0-1, 1-2, 3-4, 4-5
    return path, min(float(segment_clearance(sg, int(node), ends[first], ends[first + 1])), B)


def _network(sg, vd):
    """The diagram as a weighted graph on torus-identified vertices (cached per node)."""
    cache = sg.__dict__.setdefault("_clearance_network_cache", {})
    if vd.node in cache:
        return cache[vd.node]
    L = sg.perimeter
    eps = sg.grasps.tolerance.length(L)
    key = np.round(np.mod(vd.vertices, L) / (10 * eps)).astype(np.int64)
    key[key == np.round(L / (10 * eps))] = 0
    _, vid = np.unique(key, axis=0, return_inverse=True)
    vid = np.asarray(vid).ravel()
    a, b = vid[vd.edge_vertices[:, 0]], vid[vd.edge_vertices[:, 1]]
    w = vd.sizes.min(axis=1)
    ln = np.abs(vd.edges[:, 1] - vd.edges[:, 0]).sum(axis=1)
    # one edge per vertex pair (the widest), no loops
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    order = np.lexsort((-w, hi, lo))
    lo, hi, w, ln = lo[order], hi[order], w[order], ln[order]
    first = np.ones(len(lo), bool)
    first[1:] = (lo[1:] != lo[:-1]) | (hi[1:] != hi[:-1])
    keep = first & (lo != hi)
    nv = int(vid.max()) + 1
    pos = np.zeros((nv, 2))
    pos[vid] = np.mod(vd.vertices, L)
    net = {"vid": vid, "a": lo[keep], "b": hi[keep], "w": w[keep], "len": ln[keep], "nv": nv,
           "pos": pos}
    cache[vd.node] = net
    return net


def _bottleneck(net, xa, xb, xw, s, t):
    """Largest min-weight over paths from ``s`` to ``t`` (None if unconnected).

    The static diagram's maximum spanning tree is cached per node; the few
    attachment edges ``(xa, xb, xw)`` of ``s`` and ``t`` are added here, and a
    widest path runs through an attachment, a tree path and an attachment.
    """
    from scipy.sparse.csgraph import breadth_first_order

    tree, weight = _tree(net)
    att = {}
    direct = -np.inf
    for a, b, w in zip(xa.tolist(), xb.tolist(), xw.tolist()):
        if {a, b} == {s, t}:
            direct = max(direct, w)
        elif a in (s, t):
            att.setdefault(a, []).append((b, w))
    best = direct
    for i, wi in att.get(s, []):
        _, pred = breadth_first_order(tree, i, directed=True, return_predecessors=True)
        for j, wj in att.get(t, []):
            if j != i and pred[j] < 0:
                continue
            m = min(wi, wj)
            v = j
            while v != i and m > best:
                u = int(pred[v])
                m = min(m, weight[(min(u, v), max(u, v))])
                v = u
            best = max(best, m)
    return None if best == -np.inf else float(best)


def _tree(net):
    """Maximum spanning tree of the static diagram graph and its edge weights (cached)."""
    if "tree" not in net:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import minimum_spanning_tree

        lo, hi, w, n = net["a"], net["b"], net["w"], net["nv"]   # unique pairs, lo < hi
        cost = (w.max() - w) + 1.0 if len(w) else w   # a max spanning tree is a min one here
        mst = minimum_spanning_tree(coo_matrix((cost, (lo, hi)), shape=(n, n))).tocoo()
        top = (w.max() + 1.0) if len(w) else 0.0
        net["weight"] = {(min(u, v), max(u, v)): top - c
                         for u, v, c in zip(mst.row.tolist(), mst.col.tolist(), mst.data.tolist())}
        net["tree"] = (mst + mst.T).tocsr()  # symmetric: a directed search sees both ways
    return net["tree"], net["weight"]


def _shortest(ea, eb, ln, use, n, s, t):
    """Shortest path (scipy's Dijkstra) from ``s`` to ``t`` over the edges ``use``."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    # zero-length edges would vanish from a sparse matrix: give them a tiny length
    val = np.maximum(ln[use], np.finfo(float).tiny)
    g = csr_matrix((val, (ea[use], eb[use])), shape=(n, n))
    _, pred = dijkstra(g, directed=False, indices=s, return_predecessors=True)
    route = [t]
    while route[-1] != s:
        route.append(int(pred[route[-1]]))
    return route[::-1]


def _retract(sg, vd, net, p):
    """Move ``p`` straight away from its nearest boundary feature until another ties.

    Returns the point reached (mod L), the Voronoi edge closest to it and a
    lower bound of the size there (``size(p) + s``; the size grows at least
    that fast along the ray until the tie).
    """
    L = sg.perimeter
    eps = sg.grasps.tolerance.length(L)
    x0 = np.mod(p, L)
    rkey = tuple(np.round(x0 / eps).astype(np.int64).tolist())
    memo = net.setdefault("retract", {})
    if rkey in memo:
        return memo[rkey]
    if len(memo) >= _CACHE_SIZE:
        memo.clear()
    memo[rkey] = out = _retract_point(sg, vd, net, x0, L, eps)
    return out


def _retract_point(sg, vd, net, x0, L, eps):
    normals, h = _facets(vd, net)
    gv = normals @ x0 - h                    # (F, 6) facet values at p
    d = gv.max(axis=1)
    s0 = float(np.maximum(d, 0).min())
    k = int(np.argmin(d))
    m = normals[k, int(np.argmax(gv[k]))]
    step = m / float(m @ m)                 # size grows by 1 per unit of s along step
    # Only features that can tie matter: the point reached has size at most
    # the node's largest, and d∞ is 1-Lipschitz, so a feature farther than
    # top + (top - s0)·‖step‖∞ from p never becomes the nearest on the way.
    top = float(vd.sizes.max())
    near = d <= top + max(top - s0, 0.0) * float(np.abs(step).max()) + eps
    near[k] = False
    normals, gv = normals[near], gv[near]
    # First tie, exactly: along p + s·step feature e's distance is
    # max_m (gv_m + s·beta_m); it drops below s0 + s (by more than eps) for
    # s in an interval (lo_e, hi_e), found facet by facet.
    beta = normals @ step                   # (F, 6)
    c = gv - s0 + eps                       # >= 0 at s = 0 for every feature
    dd = beta - 1.0                         # rate against s0 + s
    with np.errstate(divide="ignore", invalid="ignore"):
        root = -c / dd
    never = (dd >= 0) & (c >= 0)            # a facet that stays above: never closer
    lo = np.where(dd < 0, root, -np.inf).max(axis=1)
    hi = np.where((dd > 0) & (c < 0), root, np.inf).min(axis=1)
    lo = np.maximum(lo, 0.0)
    hit = ~never.any(axis=1) & (lo < hi)
    s_tie = min(float(lo[hit].min()) if hit.any() else 0.5 * L, 0.5 * L)
    x = x0 + s_tie * step
    # the diagram's edge nearest to the point reached
    A, B = vd.edges[:, 0], vd.edges[:, 1]
    ab = B - A
    ax_ = _wrap(x[None, :] - A, L)
    t = np.clip((ax_ * ab).sum(1) / np.maximum((ab * ab).sum(1), np.finfo(float).tiny), 0, 1)
    dist = np.abs(ax_ - t[:, None] * ab).max(axis=1)
    return np.mod(x, L), int(np.argmin(dist)), s0 + s_tie


def _facets(vd, net):
    """Facet normals (‖m‖₁ = 1) and support values of every site (cached per node)."""
    if "facets" not in net:
        from .icr import segment_facets

        net["facets"] = segment_facets(vd.sites)
    return net["facets"]


def _wrap(d, L):
    """Minimal-image difference on the torus."""
    return d - L * np.round(d / L)


def _dedupe(path, eps):
    keep = np.ones(len(path), bool)
    keep[1:] = np.abs(np.diff(path, axis=0)).max(axis=1) > eps
    keep[-1] = True
    return path[keep]
