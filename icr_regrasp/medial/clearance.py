"""Maximum-clearance align paths along the L∞ medial axis of a node.

The clearance of a path is the smallest ICR size along it.  Between two
grasps of a node the best clearance is attained by retracting onto the L∞
Voronoi diagram (medial axis, :func:`icr_regrasp.medial.voronoi.linf_voronoi`):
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
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from ..core.caches import declare_cache
from ..core.widest import widest_bottleneck
from ..geometry.linf import point_segment_distance, segment_facets, segment_segment_distance
from ..geometry.torus import base_copy, replicate, wrap_diff
from ..grasp.icr import node_boundary
from .voronoi import linf_voronoi

# the cache keys this module owns on every switching graph
declare_cache("node_geometry", "medial: each node's boundary indexed for exact L∞ distances")
declare_cache("clearance_paths", "medial: maximum-clearance paths by node and end points (bounded)")
declare_cache("clearance_networks", "medial: each node's diagram as a weighted graph")

__all__ = ["max_clearance_path", "path_clearance", "segment_clearance", "clearance_by_node",
           "segment_clearance_by_node"]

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
    >>> # at least its ends' clearance (the literal is the example's check, not a tolerance)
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
    cache = sg.cache("clearance_paths")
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
            ln.append([float(np.abs(wrap_diff(vd.edges[k, end] - x, L)).sum())])
    if kp == kq:  # both on one edge: straight along it
        ea.append([P_]), eb.append([Q_]), w.append([min(sp, sq)])
        ln.append([float(np.abs(wrap_diff(xq - xp, L)).sum())])
    ea, eb = np.concatenate(ea), np.concatenate(eb)
    w, ln = np.concatenate(w), np.concatenate(ln)
    pos = np.vstack([net["pos"], xp, xq])
    # widest bottleneck (a path in the maximum spanning tree), then the shortest
    # path that keeps it
    B = _bottleneck(net, ea, eb, w, P_, Q_)
    if B is None:
        return None, 0.0
    route = _shortest(ea, eb, ln, w >= B - eps, V + 2, P_, Q_)
    # unwrapped polyline: p, then minimal-image steps through the route, then q
    stops = np.vstack([np.mod(p, L), pos[route], np.mod(q, L)])   # route starts at x_p
    steps = wrap_diff(np.diff(stops, axis=0), L)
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
    cache = sg.cache("clearance_networks")
    if vd.node in cache:
        return cache[vd.node]
    L = sg.perimeter
    merge = sg.grasps.tolerance.merge_rel * L
    key = np.round(np.mod(vd.vertices, L) / merge).astype(np.int64)
    key[key == np.round(L / merge)] = 0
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


def _bottleneck(net, ea, eb, w, s, t):
    """Largest min-weight over paths from ``s`` to ``t`` (None if unconnected).

    ``ea, eb, w`` are the static diagram's edges (the first ``len(net["a"])``)
    followed by the attachment edges of ``s`` and ``t``; the static adjacency
    is cached per node.
    """
    m = len(net["a"])
    if "adj" not in net:
        adj = {}
        for k, (a, b) in enumerate(zip(net["a"].tolist(), net["b"].tolist())):
            adj.setdefault(a, []).append((b, k))
            adj.setdefault(b, []).append((a, k))
        net["adj"] = adj
    adj = net["adj"]
    extra = {}
    for k in range(m, len(ea)):
        a, b = int(ea[k]), int(eb[k])
        extra.setdefault(a, []).append((b, k))
        extra.setdefault(b, []).append((a, k))

    def edges_of(v):
        return adj.get(v, []) + extra.get(v, [])

    wl = w.tolist()
    B = widest_bottleneck(edges_of, [s], [t], wl.__getitem__, positive=False)
    return None if B is None else float(B)


def _shortest(ea, eb, ln, use, n, s, t):
    """Shortest path (scipy's Dijkstra) from ``s`` to ``t`` over the edges ``use``."""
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
    # the diagram's edge nearest to the point reached (tiny guards the division for a
    # zero-length edge: not a tolerance)
    A, B = vd.edges[:, 0], vd.edges[:, 1]
    ab = B - A
    ax_ = wrap_diff(x[None, :] - A, L)
    t = np.clip((ax_ * ab).sum(1) / np.maximum((ab * ab).sum(1), np.finfo(float).tiny), 0, 1)
    dist = np.abs(ax_ - t[:, None] * ab).max(axis=1)
    return np.mod(x, L), int(np.argmin(dist)), s0 + s_tie


def _facets(vd, net):
    """Facet normals (‖m‖₁ = 1) and support values of every site (cached per node)."""
    if "facets" not in net:
        net["facets"] = segment_facets(vd.sites)
    return net["facets"]


def _dedupe(path, eps):
    keep = np.ones(len(path), bool)
    keep[1:] = np.abs(np.diff(path, axis=0)).max(axis=1) > eps
    keep[-1] = True
    return path[keep]


# ============================================================ exact clearance
def path_clearance(sg, node, path) -> float:
    """Smallest ICR size along a polyline inside a node (exact).

    ``size`` is the L∞ distance to the node's boundary; along a segment its
    minimum is the L∞ distance between the segment and the nearest boundary
    segment, which for two segments that do not meet is attained at an
    endpoint of one of them (the Minkowski difference of two segments is a
    parallelogram whose boundary is made of such endpoint-to-segment pairs).
    The boundary is replicated by ``±L`` (the torus).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> c = path_clearance(sg, 0, [[1.0, 4.0], [1.0, 4.0]])
    >>> # a point's clearance is its size (the literal is the example's check, not a tolerance)
    >>> abs(c - sg.icr(1.0, 4.0)) < 1e-12
    True
    """
    L = sg.perimeter
    path = np.asarray(path, float).reshape(-1, 2)
    path = path - base_copy(path[0], L)
    if len(path) == 1:
        path = np.vstack([path, path])
    return float(_node_geom(sg, node).segment_clearance(path[:-1], path[1:]).min())


def segment_clearance(sg, node, p0, p1) -> float:
    """Smallest ICR size over segments ``p0[k] p1[k]`` inside one node (exact).

    Each segment may use its own unwrapped coordinates; see :func:`path_clearance`.
    """
    p0 = np.asarray(p0, float).reshape(-1, 2)
    p1 = np.asarray(p1, float).reshape(-1, 2)
    nodes = np.full(len(p0), int(node), dtype=np.int64)
    return float(segment_clearance_by_node(sg, nodes, p0, p1).min())


def clearance_by_node(sg, nodes, pts):
    """L∞ distance of each point to the boundary of the given node (exact)."""
    out = np.zeros(len(pts))
    if len(pts) == 0:
        return out
    order = np.argsort(nodes, kind="stable")
    cuts = np.flatnonzero(np.diff(nodes[order])) + 1
    for idx in np.split(order, cuts):
        out[idx] = _node_geom(sg, int(nodes[idx[0]])).point_clearance(pts[idx])
    return out


def _node_geom(sg, node) -> "_NodeGeom":
    cache = sg.cache("node_geometry")
    g = cache.get(node)
    if g is None:
        g = cache[node] = _NodeGeom(node_boundary(sg, node), sg.perimeter,
                                    sg.grasps.tolerance.length(sg.perimeter))
    return g


class _NodeGeom:
    """A node's boundary replicated by ``±L``, indexed for exact L∞ distance queries.

    The L∞ distance to the nearest boundary *endpoint* (a k-d tree with the
    ∞-norm) bounds the distance ``r`` to the boundary from above; only the
    segments whose bounding boxes meet the query's box grown by ``r`` (an
    STRtree query) can be nearer, and those are measured exactly.
    """

    def __init__(self, segs, L, eps):
        self.rep = replicate(segs, L)
        self.eps = eps
        self.tree = shapely.STRtree(shapely.linestrings(self.rep))
        self.kd = cKDTree(self.rep.reshape(-1, 2))

    def _pairs(self, lo, hi, r):
        boxes = shapely.box(lo[:, 0] - r, lo[:, 1] - r, hi[:, 0] + r, hi[:, 1] + r)
        return self.tree.query(boxes)

    def point_clearance(self, pts):
        """L∞ distance from each point to the boundary (exact)."""
        pts = np.asarray(pts, float).reshape(-1, 2)
        r = self.kd.query(pts, p=np.inf)[0]
        qi, si = self._pairs(pts, pts, r + self.eps)
        out = r.copy()
        np.minimum.at(out, qi, point_segment_distance(pts[qi], self.rep[si]))
        return out

    def segment_clearance(self, p0, p1):
        """L∞ distance from each segment ``p0[k] p1[k]`` to the boundary (exact)."""
        r = np.minimum(self.kd.query(p0, p=np.inf)[0], self.kd.query(p1, p=np.inf)[0])
        qi, si = self._pairs(np.minimum(p0, p1), np.maximum(p0, p1), r + self.eps)
        d = segment_segment_distance(np.stack([p0[qi], p1[qi]], 1), self.rep[si])
        out = r.copy()
        np.minimum.at(out, qi, d)
        return out


def segment_clearance_by_node(sg, nodes, p0, p1):
    """Exact clearance of each segment ``p0[k] p1[k]`` w.r.t. the boundary of ``nodes[k]``."""
    L = sg.perimeter
    out = np.zeros(len(p0))
    if len(p0) == 0:
        return out
    base = base_copy(p0, L)
    p0, p1 = p0 - base, p1 - base
    order = np.argsort(nodes, kind="stable")
    cuts = np.flatnonzero(np.diff(nodes[order])) + 1
    for idx in np.split(order, cuts):
        out[idx] = _node_geom(sg, int(nodes[idx[0]])).segment_clearance(p0[idx], p1[idx])
    return out
