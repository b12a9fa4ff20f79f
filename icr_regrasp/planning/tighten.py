"""Tightening a fewest-switch plan: align paths pulled tight, switches moved to the fingers.

Both passes keep every grasp strictly inside its node: a segment is kept
only when its exact L∞ clearance (:mod:`icr_regrasp.medial.clearance`) is above the
length tolerance.  Most candidate segments only need that yes/no answer, so
:func:`inside_segments` decides it with the boundary pieces near the segment
(those within the tolerance of its bounding box), stopping at the first one
that touches it; the exact clearance is measured only for the segments a
plan keeps.

* :func:`shortcut` — the least-travel sub-polyline of an align path whose
  every segment stays inside the node;
* :func:`snap_switches` — each switch moved along its overlap to where the
  kept finger already is, when that saves travel.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ..core.tolerance import SLACK
from ..geometry.linf import point_segment_distance, segments_cross
from ..geometry.torus import base_copy
from ..medial.clearance import _node_geom, clearance_by_node, segment_clearance_by_node

__all__ = ["inside_segments", "shortcut", "snap_switches", "cross_sections", "travel"]

# grasps tried on a line when a switch is moved (the nearest to where the fingers are)
_LINE_CANDIDATES = 6


def inside_segments(sg, nodes, p0, p1) -> np.ndarray:
    """True where segment ``p0[k] p1[k]`` keeps a clearance above the length tolerance.

    The same decision as ``segment_clearance_by_node(sg, nodes, p0, p1) > eps``
    (the exact clearance is the smallest of the endpoints' distances to the
    boundary's vertices and of the distances to the boundary segments near
    the segment; it is above ``eps`` exactly when each of these is), with the
    same arithmetic, but only the boundary segments within ``eps`` of the
    segment's bounding box are measured, a crossing first, and a segment is
    dropped as soon as one of them is within ``eps``.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> p = np.array([[1.0, 4.0], [1.0, 4.0]]); q = np.array([[1.05, 3.95], [1.9, 2.0]])
    >>> inside_segments(sg, np.array([0, 0]), p, q).tolist()
    [True, False]
    """
    out = np.zeros(len(p0), bool)
    if len(p0) == 0:
        return out
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    base = base_copy(p0, sg.perimeter)
    p0, p1 = p0 - base, p1 - base
    nodes = np.asarray(nodes)
    order = np.argsort(nodes, kind="stable")
    cuts = np.flatnonzero(np.diff(nodes[order])) + 1
    for idx in np.split(order, cuts):
        out[idx] = _inside(_node_geom(sg, int(nodes[idx[0]])), p0[idx], p1[idx])
    return out


def _inside_pairs(sg, node, P, i, j):
    """:func:`inside_segments` of the segments ``P[i] P[j]`` of one node's points.

    The same decisions, with each point's distance to the boundary's vertices
    looked up once (a segment ends in the copy of its first point).
    """
    g = _node_geom(sg, node)
    b = base_copy(P, sg.perimeter)
    Pb = P - b
    rp = g.kd.query(Pb, p=np.inf)[0]
    p0, p1 = Pb[i], P[j] - b[i]
    same = np.all(b[i] == b[j], axis=1)
    r1 = rp[j]
    if not same.all():
        r1[~same] = g.kd.query(p1[~same], p=np.inf)[0]
    return _inside(g, p0, p1, np.minimum(rp[i], r1))


def _inside(g, p0, p1, r=None):
    """:func:`inside_segments` for one node's geometry ``g`` (``_NodeGeom``); ``r``: the
    segments' smaller endpoint distance to the boundary's vertices, if known.
    """
    eps = g.eps
    if r is None:
        r = np.minimum(g.kd.query(p0, p=np.inf)[0], g.kd.query(p1, p=np.inf)[0])
    ok = r > eps
    idx = np.flatnonzero(ok)
    if len(idx) == 0:
        return ok
    qi, si = g._pairs(np.minimum(p0[idx], p1[idx]), np.maximum(p0[idx], p1[idx]),
                      np.full(len(idx), eps))
    qi = idx[qi]
    P = np.stack([p0[qi], p1[qi]], 1)
    S = g.rep[si]
    hit = segments_cross(P, S)
    for k in range(4):                       # the four endpoint-to-segment distances
        ok[qi[hit]] = False
        live = ok[qi]
        qi, P, S = qi[live], P[live], S[live]
        if len(qi) == 0:
            break
        if k < 2:
            hit = point_segment_distance(P[:, k], S) <= eps
        else:
            hit = point_segment_distance(S[:, k - 2], P) <= eps
    else:
        ok[qi[hit]] = False
    return ok


def travel(path) -> float:
    """``sum |Δu| + |Δw|`` along a polyline."""
    P = np.asarray(path, float)
    return float(np.abs(np.diff(P, axis=0)).sum()) if len(P) > 1 else 0.0


def shortcut(R, nodes, paths):
    """Pull align paths tight inside their nodes: the least-travel sub-polylines.

    Among the polylines through a subsequence of a path's points (first
    and last kept) whose every segment stays inside the node (exact
    clearance above the length tolerance), the one of least travel
    (``sum |Δu| + |Δw|``) — a shortest path over the path's points
    (scipy's Dijkstra).  Returns ``(points, clearance)`` per path (clearance
    ``None`` for a path of at most two points); the original path is one of
    these polylines, so the travel never grows.  The straight segments
    between the paths' ends are tried first, in one exact call.
    """
    sg = R.sg
    out = [(np.asarray(P, float), None) for P in paths]
    long = [n for n, P in enumerate(paths) if len(P) > 2]
    if not long:
        return out
    straight = segment_clearance_by_node(sg, np.array([nodes[n] for n in long]),
                                         np.array([paths[n][0] for n in long]),
                                         np.array([paths[n][-1] for n in long])).tolist()
    for n, c in zip(long, straight):
        P = out[n][0]
        if c > R.eps:                            # the usual case: one straight segment
            out[n] = (P[[0, -1]], c)
        else:
            out[n] = _shortcut(sg, int(nodes[n]), P)
    return out


def _shortcut(sg, node, P):
    """:func:`shortcut` of one path whose ends are not joined by a straight segment."""
    k = len(P)
    i, j = np.triu_indices(k, 1)
    ok = j == i + 1                              # the path's own segments are inside
    test = np.flatnonzero(~ok)
    test = test[test != k - 2]                   # pair k - 2 is (0, k - 1): not inside
    ok[test] = _inside_pairs(sg, node, P, i[test], j[test])
    w = np.abs(P[j] - P[i]).sum(1)
    w = np.maximum(w, np.finfo(float).tiny)      # zero-length segments stay in the graph
    m = coo_matrix((w[ok], (i[ok], j[ok])), shape=(k, k)).tocsr()
    _d, pred = dijkstra(m, directed=True, indices=0, return_predecessors=True)
    chain = [k - 1]
    while chain[-1] != 0:
        chain.append(int(pred[chain[-1]]))
    chain.reverse()
    clr = segment_clearance_by_node(sg, np.full(len(chain) - 1, node), P[chain[:-1]],
                                    P[chain[1:]])
    return P[chain], float(clr.min())


def snap_switches(R, steps):
    """Move each switch along its overlap to where it saves travel, keeping every grasp inside.

    For a switch between align steps ``A`` and ``B`` the kept coordinate
    ``c`` is tried at the kept finger's position one point before the
    switch on ``A`` and one point after it on ``B`` (at the start or the
    goal for the first and the last switch); on each such line a few
    grasps of the two nodes are tried (the one nearest to where the other
    finger comes from or goes to, and the middle and quarter points of
    each piece's interval), both strictly inside their nodes.  ``A`` and
    ``B`` are re-drawn as the least-travel polylines through their other
    points, and the candidate is kept when every segment stays inside its
    node (exact clearance above the length tolerance) and the travel
    decreases.  ``steps`` is changed in place and returned.
    """
    sg, L, eps = R.sg, R.L, R.eps
    # the node of each align step: its start and its end stay where they are
    first_node, last_node = _end_nodes(sg, steps)

    def setup(k):
        return _switch_sides(steps, k, first_node, last_node, L, eps)

    # every switch's candidates in one batch, as if no switch moved; a switch after a
    # moved one (its align step changed) is set up and searched again
    todo = {k: setup(k) for k in range(1, len(steps) - 1)}
    todo = {k: v for k, v in todo.items() if v is not None}
    ks = sorted(todo)
    found = _best_ends(R, [side for k in ks for side in todo[k][0]]) if ks else []
    ahead = {k: (found[2 * n], found[2 * n + 1]) for n, k in enumerate(ks)}
    moved, redrawn = set(), {}
    for k in range(1, len(steps) - 1):
        if k - 2 in moved:                          # its align step A was re-drawn
            got = setup(k)
            if got is None:
                continue
            todo[k] = got
            pas, pbs = _best_ends(R, got[0])
        elif k in todo:
            pas, pbs = ahead[k]
        else:
            continue
        sides, old, bx = todo[k]
        best = _least_travel_pair(pas, pbs, old, eps)
        if best is None:
            continue
        _new, pa, pb = best
        steps[k - 1] = dict(steps[k - 1], path=pa.tolist())
        steps[k + 1] = dict(steps[k + 1], path=pb.tolist())
        steps[k] = dict(steps[k], at=float(np.mod(pb[0][1 - bx], L)))
        redrawn[k - 1], redrawn[k + 1] = (sides[0][0], pa, True), (sides[1][0], pb, False)
        moved.add(k)
    if redrawn:      # the exact clearance of every re-drawn align step, in one call
        ks = sorted(redrawn)
        for k, c in zip(ks, _polyline_clearance(sg, [redrawn[k] for k in ks])):
            steps[k] = dict(steps[k], clearance=c)
    return steps


def _end_nodes(sg, steps):
    """``({k: node}, {k: node})``: the nodes of the first and the last point of each align step ``k``."""
    ends = [(k, st["path"][0], st["path"][-1]) for k, st in enumerate(steps)
            if st["kind"] == "align"]
    if not ends:
        return {}, {}
    ends_at = sg.nodes_at(np.array([x[1][0] for x in ends] + [x[2][0] for x in ends]),
                          np.array([x[1][1] for x in ends] + [x[2][1] for x in ends]))
    first_node = dict(zip((x[0] for x in ends), ends_at[:len(ends)].tolist()))
    last_node = dict(zip((x[0] for x in ends), ends_at[len(ends):].tolist()))
    return first_node, last_node


def _switch_sides(steps, k, first_node, last_node, L, eps):
    """The candidates of switch ``k`` as they stand: ``(sides, old travel, bx)``, or None."""
    A, S, B = steps[k - 1], steps[k], steps[k + 1]
    if A["kind"] != "align" or S["kind"] != "switch" or B["kind"] != "align":
        return None
    PA, PB = np.asarray(A["path"], float), np.asarray(B["path"], float)
    ax = A["fingers"].index(S["keep"])          # shared axis in A's frame
    bx = B["fingers"].index(S["keep"])          # and in B's frame
    head = PA[:-1] if len(PA) > 1 else PA       # A's fixed points (its start first)
    tail = PB[1:] if len(PB) > 1 else PB        # B's fixed points (its end last)
    prev, nxt = head[-1], tail[0]
    cs = [c for c in (prev[ax], PA[-1][ax] + math.remainder(nxt[bx] - PB[0][bx], L))
          if abs(c - PA[-1][ax]) > eps]
    if not cs or np.abs(PA[-1] - prev).sum() + np.abs(nxt - PB[0]).sum() <= eps:
        return None                             # already where the fingers are
    na, nb = first_node[k - 1], last_node[k + 1]
    if na < 0 or nb < 0:
        return None
    cbs = [PB[0][bx] + math.remainder(c - PA[-1][ax], L) for c in cs]   # B's frame
    return ([(na, ax, cs, prev[1 - ax], head, True), (nb, bx, cbs, nxt[1 - bx], tail, False)],
            travel(PA) + travel(PB), bx)


def _least_travel_pair(pas, pbs, old, eps):
    """``(travel, pa, pb)`` of the candidate polylines of least travel, when it is less than
    ``old`` by more than ``eps`` (the first of equal ones), else None.
    """
    best = None
    for pa, pb in zip(pas, pbs):
        if pa is None or pb is None:
            continue
        new = travel(pa) + travel(pb)
        if new < old - eps and (best is None or new < best[0]):
            best = (new, pa, pb)
    return best


def _best_ends(R, sides):
    """For each side ``(node, axis, cs, target, fixed, at_end)`` and each ``c`` of ``cs``:
    the least-travel polyline from ``fixed`` to a grasp of ``node`` on the line
    ``coord[axis] = c`` whose segments stay inside (``None`` where there is none).

    ``at_end``: the new grasp ends the polyline (``fixed`` starts it), else it
    starts it.  Which grasps and which segments are inside is decided for
    every side at once (one exact call each).
    """
    sg = R.sg
    lines = []                                  # (side, c index, candidate grasps)
    for s, ((_node, axis, cs, _target, _fixed, _end), found) in enumerate(zip(sides, _on_lines(R, sides))):
        for n, ys in enumerate(found):
            Q = np.empty((len(ys), 2))
            Q[:, axis], Q[:, 1 - axis] = cs[n], ys
            lines.append((s, n, Q))
    # each grasp lies inside one of the node's (closed) pieces: a positive clearance
    # to the node's boundary makes it strictly inside
    if lines:
        nodes = np.concatenate([np.full(len(Q), sides[s][0]) for s, _n, Q in lines])
        inside = clearance_by_node(sg, nodes, np.concatenate([Q for _s, _n, Q in lines])) > R.eps
        cuts = np.cumsum([len(Q) for _s, _n, Q in lines])[:-1]
        lines = [(s, n, Q[ok]) for (s, n, Q), ok in zip(lines, np.split(inside, cuts))]
    # every segment a polyline may use: pairs of ``fixed`` and ``fixed`` to each grasp
    segs, where = [], []
    for s, (node, _axis, _cs, _target, fixed, _end) in enumerate(sides):
        F = np.asarray(fixed, float)
        Qall = np.concatenate([Q for t, _n, Q in lines if t == s] or [np.zeros((0, 2))])
        k, m = len(F), len(Qall)
        i, j = np.triu_indices(k, 1)
        fi, qm = np.repeat(np.arange(k), m), np.tile(np.arange(m), k)
        segs.append((np.full(len(i) + len(fi), int(node)), np.r_[F[i], F[fi]],
                     np.r_[F[j], Qall[qm]]))
        where.append((F, Qall, i, j, k, m))
    ins = inside_segments(sg, np.concatenate([x[0] for x in segs]),
                          np.concatenate([x[1] for x in segs]), np.concatenate([x[2] for x in segs]))
    out, pos = [], 0
    for s, (F, Qall, i, j, k, m) in enumerate(where):
        mine = ins[pos:pos + len(i) + k * m]
        pos += len(i) + k * m
        ff = dict(zip(zip(i.tolist(), j.tolist()), mine[:len(i)].tolist()))
        fq = mine[len(i):].reshape(k, m)
        res, start = [None] * len(sides[s][2]), 0
        for t, n, Q in lines:
            if t != s:
                continue
            if k == 1:         # one fixed point: the straight segment to each grasp, if inside
                d = np.where(fq[0, start:start + len(Q)],
                             np.abs(Qall[start:start + len(Q)] - F[0]).sum(1), np.inf)
                if len(d) and np.isfinite(d.min()):
                    q = Qall[start + int(np.argmin(d))]
                    res[n] = np.vstack([F, q]) if sides[s][5] else np.vstack([q, F])
                start += len(Q)
                continue
            best = None
            for q in range(start, start + len(Q)):
                got = _dag_path(F, Qall[q], ff, fq[:, q], sides[s][5])
                if got is not None and (best is None or travel(got) < travel(best)):
                    best = got
            res[n] = best
            start += len(Q)
        out.append(res)
    return out


def _polyline_clearance(sg, polylines):
    """Exact clearance of each ``(node, polyline, at_end)`` of :func:`_best_ends`.

    Each segment is measured from its point of ``fixed`` (as it was decided).
    """
    nodes, p0, p1, cuts = [], [], [], []
    for node, b, at_end in polylines:
        if at_end:
            a0, a1 = b[:-1], b[1:]
        else:
            a0, a1 = np.r_[b[1:2], b[1:-1]], np.r_[b[:1], b[2:]]
        nodes.append(np.full(len(a0), int(node)))
        p0.append(a0)
        p1.append(a1)
        cuts.append(len(a0))
    clr = segment_clearance_by_node(sg, np.concatenate(nodes), np.concatenate(p0),
                                    np.concatenate(p1))
    return [float(c.min()) for c in np.split(clr, np.cumsum(cuts)[:-1])]


def _dag_path(F, q, ff, fq, at_end):
    """Least-travel polyline over ``F`` (in order) ending (``at_end``) or starting at ``q``.

    Only segments that stay inside are used (``ff`` for pairs of ``F``, ``fq``
    from each point of ``F`` to ``q``).
    """
    k = len(F)
    P = np.vstack([F, q]) if at_end else np.vstack([q, F])
    n = k + 1

    def inside(a, b):          # P[a] P[b], a < b
        if at_end:
            return fq[a] if b == k else ff.get((a, b), False)
        return fq[b - 1] if a == 0 else ff.get((a - 1, b - 1), False)

    cost = [math.inf] * n
    pred = [-1] * n
    cost[0] = 0.0
    for b in range(1, n):
        for a in range(b):
            if cost[a] == math.inf or not inside(a, b):
                continue
            t = cost[a] + float(np.abs(P[b] - P[a]).sum())
            if t < cost[b]:
                cost[b], pred[b] = t, a
    if cost[-1] == math.inf:
        return None
    chain = [n - 1]
    while chain[-1] != 0:
        chain.append(pred[chain[-1]])
    return P[chain[::-1]]


def _on_lines(R, sides):
    """Grasps on each line ``coord[axis] = c`` of each side ``(node, axis, cs, target, ...)``.

    On each line, the pieces of the node crossing it give the point nearest
    to ``target`` (on the circle) and the middle and quarter points of each
    piece's interval, lifted next to ``target`` (the caller keeps those
    strictly inside the node); one list of other coordinates per side and
    ``c``.  The cross-sections of every side are computed in one call per axis.
    """
    sg, L, eps = R.sg, R.L, R.eps
    bounds = sg.grasps.bounds
    by_axis = {0: [], 1: []}                 # (side, c index, pieces, c)
    for s, (node, axis, cs, _target, *_rest) in enumerate(sides):
        ks = sg.nodes.node_pieces[node]
        b = bounds[ks]                       # only pieces reaching the line can cross it
        for n, c in enumerate(np.mod(np.asarray(cs, float), L)):
            by_axis[axis].append((s, n, ks[(b[:, axis] <= c + eps) & (b[:, axis + 2] >= c - eps)], c))
    cut = {}
    for axis, items in by_axis.items():
        if items:
            lo, hi = _cross_pairs(sg.grasps, np.concatenate([it[2] for it in items]), axis,
                                  np.concatenate([np.full(len(it[2]), it[3]) for it in items]))
            pos = 0
            for s, n, ks, _c in items:
                cut[s, n] = lo[pos:pos + len(ks)], hi[pos:pos + len(ks)]
                pos += len(ks)
    out = []
    for s, (_node, _axis, cs, target, *_rest) in enumerate(sides):
        t = float(np.mod(target, L))
        found = []
        for n in range(len(cs)):
            lo, hi = cut[s, n]
            good = np.isfinite(lo) & (hi - lo > SLACK * eps)
            if not good.any():
                found.append([])
                continue
            lo, hi = lo[good], hi[good]
            inset = 0.05 * (hi - lo)                       # keep off the pieces' ends
            near = np.concatenate([np.clip(t + d, lo + inset, hi - inset) for d in (-L, 0.0, L)])
            dist = np.abs(np.mod(near - t + L / 2, L) - L / 2)
            ys = np.r_[near[int(np.argmin(dist))],
                       (lo[:, None] + np.array([0.5, 0.25, 0.75])[None, :] * (hi - lo)[:, None]).ravel()]
            ys = target + np.remainder(ys - target + L / 2, L) - L / 2
            ys = ys[np.argsort(np.abs(ys - target), kind="stable")[:_LINE_CANDIDATES]]
            found.append([float(y) for y in ys])
        out.append(found)
    return out


def _cross_pairs(G, pieces, axis, c):
    """Interval ``[lo, hi]`` of piece ``pieces[k]`` on the line ``coord[axis] = c[k]`` (NaN if
    none): :func:`cross_sections` for given (piece, line) pairs, with the same arithmetic.
    """
    return _sections(G, pieces, axis, np.asarray(c, float)[:, None])


def cross_sections(G, pieces, axis, cs):
    """Interval ``[lo, hi]`` of each piece on the line ``coord[axis] = c`` (NaN if none)."""
    return _sections(G, pieces, axis, cs[:, None, None])


def _sections(G, pieces, axis, c):
    """The intervals of pieces on lines ``coord[axis] = c``, ``c`` shaped to broadcast
    against the pieces' edges (p, M): (p, 1) for one line a piece, (n, 1, 1) for all.
    """
    V = G.vertices[pieces]                    # (p, 8, 2)
    cnt = G.counts[pieces]
    M = V.shape[1]
    k = np.arange(M)
    valid = k[None, :] < cnt[:, None]
    nxt = (k[None, :] + 1) % np.maximum(cnt, 1)[:, None]
    W = np.take_along_axis(V, nxt[..., None], axis=1)
    xa, xb = V[..., axis], W[..., axis]
    ya, yb = V[..., 1 - axis], W[..., 1 - axis]
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (c - xa) / (xb - xa)
        ok = valid & (xb != xa) & (t >= 0) & (t <= 1)
        y = ya + t * (yb - ya)
    lo = np.where(ok, y, np.inf).min(-1)
    hi = np.where(ok, y, -np.inf).max(-1)
    bad = ~np.isfinite(lo)
    lo[bad], hi[bad] = np.nan, np.nan
    return lo, hi
