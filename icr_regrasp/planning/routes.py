"""The planner's route data: piece centres, portal gates, switch points, the point graph.

Every piece has a *centre* (its L∞ Chebyshev centre, the centre of the
largest axis-aligned square inside the piece), every portal a *gate* (the
point of largest ICR size among a few on the shared segment), every switching
edge and axis a *switch point* pair ``(c, w_a)``, ``(c, w_b)`` (the best
clearance over sampled ``c`` in the overlap, away from its ends).  Align
paths run centre → gate → centre … inside the pieces, so each straight
segment lies in one closed convex piece and joins a point of the interior of
``G`` to a piece's interior point: the whole segment is strictly force
closure.  Dijkstra (scipy) over these points, restricted to the switching
graph's shortest-route layers, minimises the finger travel.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import dijkstra

from ..clearance import clearance_by_node, segment_clearance_by_node
from ..errors import InternalError
from ..icr import piece_centres
from ..switching import AXES

__all__ = ["Routes", "SwitchTable", "routes"]

# fractions of an overlap arc tried for the shared coordinate c (never its ends)
_C_FRACTIONS = np.array([0.5, 0.375, 0.625, 0.25, 0.75, 0.125, 0.875])
# grasps tried on a line when a switch is moved (the nearest to where the fingers are)
_LINE_CANDIDATES = 6
# the denser fractions of the candidate switch points (least-travel search)
_C_CANDIDATES = np.linspace(0.02, 0.98, 25)
# fractions of a portal segment tried for its gate
_GATE_FRACTIONS = np.array([0.5, 0.3, 0.7, 0.15, 0.85])


def routes(sg) -> "Routes":
    """The planner's per-graph data (cached on ``sg`` under ``"routes"``)."""
    cache = sg.cache("routes")
    if "routes" not in cache:
        cache["routes"] = Routes(sg)
    return cache["routes"]


class Routes:
    """Per-graph data of the planner: centres, gates, switch points, the point graph."""

    def __init__(self, sg):
        t0 = time.perf_counter()
        self.sg = sg
        G, N = sg.grasps, sg.nodes
        L = sg.perimeter
        self.L = L
        self.eps = G.tolerance.length(L)
        P = G.num_pieces
        self.P = P
        self.centre, self.radius = piece_centres(G)
        pt = N.portals
        self.Q = len(pt)
        self.pa = pt[:, 0].astype(np.int64)
        self.pb = pt[:, 1].astype(np.int64)
        axis = pt[:, 2].astype(np.int64)
        # gates: the best-clearance point among a few on each portal
        other = pt[:, 4:5] + _GATE_FRACTIONS[None, :] * (pt[:, 5:6] - pt[:, 4:5])  # (Q, F)
        line = np.broadcast_to(pt[:, 3:4], other.shape)
        gu = np.where(axis[:, None] == 0, line, other)
        gw = np.where(axis[:, None] == 0, other, line)
        clr = clearance_by_node(sg, np.repeat(N.piece_node[self.pa], len(_GATE_FRACTIONS)),
                                 np.stack([gu.ravel(), gw.ravel()], 1)).reshape(gu.shape)
        best = np.argmax(clr, axis=1) if self.Q else np.zeros(0, np.int64)
        rows = np.arange(self.Q)
        self.gate_a = np.stack([gu[rows, best], gw[rows, best]], axis=1) if self.Q else np.zeros((0, 2))
        self.gate_clear = clr[rows, best] if self.Q else np.zeros(0)
        seam = pt[:, 3] >= L - self.eps
        self.gate_b = self.gate_a.copy()
        self.gate_b[seam, axis[seam]] -= L
        # the point graph: centres 0..P-1, gates P..P+Q-1 (undirected)
        C = self.centre
        wa = np.abs(self.gate_a - C[self.pa]).sum(1)
        wb = np.abs(self.gate_b - C[self.pb]).sum(1)
        q = P + rows
        self.base_r = np.r_[self.pa, q, self.pb, q]
        self.base_c = np.r_[q, self.pa, q, self.pb]
        self.base_w = np.r_[wa, wa, wb, wb]
        self.vnode = np.r_[N.piece_node, N.piece_node[self.pa]] if P else np.zeros(0, np.int64)
        # node adjacency of the switching graph
        m = sg.num_nodes
        ed = np.array(list(sg.graph.edges()), dtype=np.int64).reshape(-1, 2)
        self.adj = csr_matrix((np.ones(2 * len(ed)), (np.r_[ed[:, 0], ed[:, 1]],
                                                       np.r_[ed[:, 1], ed[:, 0]])), shape=(m, m))
        self._switch = None
        # exact clearance of the centre-gate segments (same order as base_w)
        nodes_q = N.piece_node[self.pa].astype(np.int64)
        ca = segment_clearance_by_node(sg, nodes_q, C[self.pa], self.gate_a)
        cb = segment_clearance_by_node(sg, nodes_q, C[self.pb], self.gate_b)
        self.gate_seg_clear = np.r_[ca, ca, cb, cb]
        self.seconds = {"routes": time.perf_counter() - t0}

    # ------------------------------------------------------------ switches
    def switch_points(self, *, candidates=False):
        """Switch points of every edge and axis (sampled), cached.

        One row per edge and axis, its best-clearance sampled point; with
        ``candidates`` one row per sampled shared coordinate ``c`` (the
        fractions :data:`_C_CANDIDATES` of each overlap arc) with a grasp on
        both sides, so that a least-travel search can choose among them.
        """
        key = "candidates" if candidates else "best"
        if self._switch is None:
            self._switch = {}
        if key not in self._switch:
            t0 = time.perf_counter()
            self._switch[key] = SwitchTable.from_sampling(self, candidates=candidates)
            self.seconds[f"switch_points_{key}"] = time.perf_counter() - t0
        return self._switch[key]

    def best_point(self, node):
        """The centre of the node's piece with the largest ICR size there."""
        ks = self.sg.nodes.node_pieces[node]
        c = self.centre[ks]
        s = np.asarray(self.sg.icr(c[:, 0], c[:, 1]))
        k = int(np.argmax(s))
        return (float(np.mod(c[k, 0], self.L)), float(np.mod(c[k, 1], self.L)))

    # ---------------------------------------------------------------- BFS
    def layers(self, s_nodes, g_nodes, edge_ok=None, costs=None):
        """Distances from the start nodes and from the goal nodes.

        Switch counts (breadth first), or with ``costs`` (``{(a, b): cost}``,
        both orders) the least total cost (scipy's Dijkstra).
        """
        if costs is not None:
            n = self.sg.num_nodes
            keys = list(costs)
            a = np.array([k[0] for k in keys], np.int64)
            b = np.array([k[1] for k in keys], np.int64)
            # zero costs would vanish from a sparse matrix: a tiny positive stands in
            c = np.maximum(np.array([costs[k] for k in keys], float), np.finfo(float).tiny)
            m = coo_matrix((c, (a, b)), shape=(n, n)).tocsr()
            d_s = dijkstra(m, directed=True, indices=sorted(set(s_nodes)), min_only=True)
            d_g = dijkstra(m.T.tocsr(), directed=True, indices=sorted(set(g_nodes)), min_only=True)
            return d_s, d_g
        adj = self.adj
        if edge_ok is not None:
            n = self.sg.num_nodes
            ed = np.array(sorted(edge_ok), dtype=np.int64).reshape(-1, 2)
            adj = csr_matrix((np.ones(len(ed)), (ed[:, 0], ed[:, 1])), shape=(n, n))
        return (_hops(adj, sorted(set(s_nodes))), _hops(adj, sorted(set(g_nodes))))

    # ------------------------------------------------------------ Dijkstra
    def _static(self, sw):
        """The point graph for one switch table, as a CSR matrix built once.

        Vertices: piece centres, gates, directed switch vertices (a→b, b→a),
        a source joined to every centre and every centre joined to a sink (those
        weights are infinite until a query sets its start and goal).  Also the
        exact clearance of every static segment, per CSR entry.
        """
        if sw.static is not None:
            return sw.static
        P, Q, C = self.P, self.Q, self.centre
        S = len(sw.a)
        V = P + Q + 2 * S
        src, snk = V, V + 1
        vid = P + Q + np.arange(2 * S)
        pa, pb = np.r_[sw.pa, sw.pb], np.r_[sw.pb, sw.pa]
        va, vb = np.r_[sw.va, sw.vb].reshape(-1, 2), np.r_[sw.vb, sw.va].reshape(-1, 2)
        ks = np.arange(P)
        rows = np.r_[self.base_r, pa, vid, np.full(P, src), ks]
        cols = np.r_[self.base_c, vid, pb, ks, np.full(P, snk)]
        w = np.r_[self.base_w, np.abs(va - C[pa]).sum(1), np.abs(vb - C[pb]).sum(1),
                  np.full(2 * P, np.inf)]
        # exact clearance of the static segments
        nodes = self.sg.nodes.piece_node
        sw_p0 = np.r_[C[sw.pa], C[sw.pb]].reshape(-1, 2)
        sw_p1 = np.r_[sw.va, sw.vb].reshape(-1, 2)
        sw_n = nodes[np.r_[sw.pa, sw.pb]].astype(np.int64)
        sclr = segment_clearance_by_node(self.sg, sw_n, sw_p0, sw_p1)
        sa_, sb_ = sclr[:S], sclr[S:]
        clr = np.r_[self.gate_seg_clear, np.r_[sa_, sb_], np.r_[sb_, sa_], np.full(2 * P, np.inf)]
        m = coo_matrix((np.arange(1, len(rows) + 1, dtype=float), (rows, cols)),
                       shape=(V + 2, V + 2)).tocsr()
        m.sort_indices()
        perm = m.data.astype(np.int64) - 1          # CSR entry -> COO entry
        row_of = np.repeat(np.arange(V + 2), np.diff(m.indptr))
        vnode = np.r_[self.vnode, np.zeros(2 * S + 2, np.int64)]
        st = {"V": V, "indptr": m.indptr, "indices": m.indices, "data": w[perm],
              "clear": clr[perm], "rows": row_of, "cols": m.indices.astype(np.int64),
              "vnode": vnode, "src_pos": m.indptr[src] + np.arange(P),
              "snk_pos": None, "va": va, "vb": vb, "pa": pa, "pb": pb}
        # position of entry (k -> sink) for each centre k: the last entry of row k
        st["snk_pos"] = m.indptr[1:P + 1] - 1
        st["keys"] = row_of * (V + 2) + st["cols"]     # sorted: CSR order
        sw.static = st
        return st

    def shortest(self, d_s, d_g, D, sw, starts, goals, costs=None):
        """Least-travel vertex chain with exactly ``D`` switches (Dijkstra on the layers).

        With ``costs`` the layers are those of the least total switch cost ``D``.
        """
        st = self._static(sw)
        P, Q = self.P, self.Q
        V = st["V"]
        sa, sb = np.r_[sw.a, sw.b], np.r_[sw.b, sw.a]
        if costs is None:
            on = np.isfinite(d_s) & np.isfinite(d_g) & (d_s + d_g == D)
            ok_sw = on[sa] & on[sb] & (d_s[sb] == d_s[sa] + 1)
        else:  # real-valued costs: equal up to rounding
            tol = self.sg.grasps.tolerance.value_rel * max(1.0, abs(D))
            on = np.isfinite(d_s) & np.isfinite(d_g) & (np.abs(d_s + d_g - D) <= tol)
            c = np.array([costs.get((int(x), int(y)), np.inf) for x, y in zip(sa, sb)])
            ok_sw = on[sa] & on[sb] & np.isfinite(c) & (np.abs(d_s[sb] - d_s[sa] - c) <= tol)
        if sw.ok is not None:
            ok_sw &= np.r_[sw.ok, sw.ok]
        allowed = np.r_[on[st["vnode"][:P + Q]], ok_sw, True, True]
        data = st["data"].copy()
        data[~(allowed[st["rows"]] & allowed[st["cols"]])] = np.inf
        for k, _f, v in starts:
            data[st["src_pos"][k]] = np.abs(v - self.centre[k]).sum()
        for k, v in goals:
            data[st["snk_pos"][k]] = np.abs(v - self.centre[k]).sum()
        mat = csr_matrix((data, st["indices"], st["indptr"]), shape=(V + 2, V + 2))
        dist, pred = dijkstra(mat, directed=True, indices=V, return_predecessors=True)
        if not np.isfinite(dist[V + 1]):  # pragma: no cover - BFS said reachable
            raise InternalError("no route through the pieces although the switching graph "
                                "connects start and goal")
        chain = [V + 1]
        while chain[-1] != V:
            chain.append(int(pred[chain[-1]]))
        chain.reverse()
        return chain

    def steps(self, chain, sw, starts, goals, *, robust, shortcut=False):
        """Turn a vertex chain into align and switch steps (with their clearances).

        With ``shortcut`` every align path is then pulled tight
        (:meth:`shortcut`).
        """
        st_ = self._static(sw)
        P, Q, L = self.P, self.Q, self.L
        S = len(sw.a)
        first = chain[1]
        k0, fingers, v0 = next((k, f, v) for k, f, v in starts if k == first)
        free = ({1, 2, 3} - set(fingers)).pop()
        fingers = list(fingers)
        steps = []
        cur, shift = k0, np.zeros(2)
        pts = [np.asarray(v0, float), self.centre[cur] + shift]
        ends = [(cur, np.asarray(v0, float), self.centre[cur].copy())]   # segments to measure
        clr = math.inf
        # static clearance of every consecutive pair of the chain (one lookup for all)
        ch = np.asarray(chain[1:], np.int64)
        pos = np.searchsorted(st_["keys"], ch[:-1] * (st_["V"] + 2) + ch[1:])
        pair_clr = st_["clear"][np.minimum(pos, len(st_["keys"]) - 1)].tolist()
        for i, x in enumerate(chain[2:]):
            if x < P + Q + 2 * S:
                clr = min(clr, pair_clr[i])
            if x < P:
                continue
            if x < P + Q:
                q = x - P
                if cur == self.pa[q]:
                    pts.append(self.gate_a[q] + shift)
                    shift = shift + self.gate_a[q] - self.gate_b[q]
                    cur = int(self.pb[q])
                else:
                    pts.append(self.gate_b[q] + shift)
                    shift = shift + self.gate_b[q] - self.gate_a[q]
                    cur = int(self.pa[q])
                pts.append(self.centre[cur] + shift)
                continue
            if x < P + Q + 2 * S:
                s = x - P - Q
                e = s % S
                va, vb, pb = st_["va"][s], st_["vb"][s], int(st_["pb"][s])
                pts.append(va + shift)
                steps.append(self._align(fingers, pts, cur, clr, ends, shortcut))
                ax = int(sw.axis[e])
                keep, release = (fingers[0], fingers[1]) if ax == 0 else (fingers[1], fingers[0])
                oth = 1 - ax
                stp = {"kind": "switch", "keep": keep, "release": release, "place": free,
                       "at": float(np.mod(vb[oth], L)), "margin": None, "squares": None}
                if robust:
                    t = float(sw.margin[e])
                    c = float(np.mod(va[ax], L))
                    stp["margin"] = t
                    stp["squares"] = [[c, float(np.mod(va[oth], L)), t],
                                      [c, float(np.mod(vb[oth], L)), t]]
                steps.append(stp)
                fingers[oth], free = free, release
                cur, shift = pb, np.zeros(2)
                pts = [np.asarray(vb, float), self.centre[cur].copy()]
                ends, clr = [], math.inf     # the segment (vb, centre) comes with the next pair
                continue
            # the sink
            gv = next(v for k, v in goals if k == cur)
            pts.append(np.asarray(gv, float) + shift)
            ends.append((cur, self.centre[cur].copy(), np.asarray(gv, float)))
        steps.append(self._align(fingers, pts, cur, clr, ends, shortcut))
        return steps

    def shortcut(self, node, path):
        """Pull an align path tight inside its node: the least-travel sub-polyline.

        Among the polylines through a subsequence of the path's points (first
        and last kept) whose every segment stays inside the node (exact
        clearance above the length tolerance), the one of least travel
        (``sum |Δu| + |Δw|``) — a shortest path over the path's points
        (scipy's Dijkstra).  Returns ``(points, clearance)``; the original
        path is one of these polylines, so the travel never grows.
        """
        P = np.asarray(path, float)
        k = len(P)
        if k <= 2:
            return P, None
        node = np.array([int(node)])
        straight = float(segment_clearance_by_node(self.sg, node, P[:1], P[-1:])[0])
        if straight > self.eps:                      # the usual case: one straight segment
            return P[[0, -1]], straight
        i, j = np.triu_indices(k, 1)
        clr = segment_clearance_by_node(self.sg, np.repeat(node, len(i)), P[i], P[j])
        ok = (clr > self.eps) | (j == i + 1)        # the path's own segments are inside
        w = np.abs(P[j] - P[i]).sum(1)
        w = np.maximum(w, np.finfo(float).tiny)        # zero-length segments stay in the graph
        m = coo_matrix((w[ok], (i[ok], j[ok])), shape=(k, k)).tocsr()
        _d, pred = dijkstra(m, directed=True, indices=0, return_predecessors=True)
        chain = [k - 1]
        while chain[-1] != 0:
            chain.append(int(pred[chain[-1]]))
        chain.reverse()
        lookup = {(int(a), int(b)): float(c) for a, b, c in zip(i, j, clr)}
        return P[chain], min(lookup[(a, b)] for a, b in zip(chain[:-1], chain[1:]))

    def snap_switches(self, steps):
        """Move each switch along its overlap to where it saves travel, keeping every grasp inside.

        For a switch between align steps ``A`` and ``B`` the kept coordinate
        ``c`` is tried at the kept finger's position one point before the
        switch on ``A`` and one point after it on ``B`` (at the start or the
        goal for the first and the last switch); on each such line a few
        grasps of the two nodes are tried (the one nearest to where the other
        finger comes from or goes to, and the middle and quarter points of
        each piece's interval), both strictly inside their nodes.  ``A`` and
        ``B`` are re-drawn as the least-travel polylines through their other
        points (:meth:`tight`), and the candidate is kept when every segment
        stays inside its node (exact clearance above the length tolerance) and
        the travel decreases.  ``steps`` is changed in place and returned.
        """
        sg, L, eps = self.sg, self.L, self.eps
        for k in range(1, len(steps) - 1):
            A, S, B = steps[k - 1], steps[k], steps[k + 1]
            if A["kind"] != "align" or S["kind"] != "switch" or B["kind"] != "align":
                continue
            PA, PB = np.asarray(A["path"], float), np.asarray(B["path"], float)
            ax = A["fingers"].index(S["keep"])          # shared axis in A's frame
            bx = B["fingers"].index(S["keep"])          # and in B's frame
            head = PA[:-1] if len(PA) > 1 else PA       # A's fixed points (its start first)
            tail = PB[1:] if len(PB) > 1 else PB        # B's fixed points (its end last)
            prev, nxt = head[-1], tail[0]
            cs = [c for c in (prev[ax], PA[-1][ax] + math.remainder(nxt[bx] - PB[0][bx], L))
                  if abs(c - PA[-1][ax]) > eps]
            if not cs or np.abs(PA[-1] - prev).sum() + np.abs(nxt - PB[0]).sum() <= eps:
                continue                                # already where the fingers are
            na, nb = (int(x) for x in sg.nodes_at(np.array([PA[0, 0], PB[-1, 0]]),
                                                  np.array([PA[0, 1], PB[-1, 1]])))
            if na < 0 or nb < 0:
                continue
            old = _travel(PA) + _travel(PB)
            best = None
            cbs = [PB[0][bx] + math.remainder(c - PA[-1][ax], L) for c in cs]   # B's frame
            pas = self._best_ends(na, ax, cs, prev[1 - ax], head, at_end=True)
            pbs = self._best_ends(nb, bx, cbs, nxt[1 - bx], tail, at_end=False)
            for pa, pb in zip(pas, pbs):
                if pa is None or pb is None:
                    continue
                new = _travel(pa[0]) + _travel(pb[0])
                if new < old - eps and (best is None or new < best[0]):
                    best = (new, pa, pb)
            if best is None:
                continue
            _new, (pa, ca), (pb, cbr) = best
            steps[k - 1] = dict(A, path=pa.tolist(), clearance=ca)
            steps[k + 1] = dict(B, path=pb.tolist(), clearance=cbr)
            steps[k] = dict(S, at=float(np.mod(pb[0][1 - bx], L)))
        return steps

    def _best_ends(self, node, axis, cs, target, fixed, *, at_end):
        """For each ``c`` of ``cs``: the least-travel tight polyline from ``fixed`` to a grasp
        of ``node`` on the line ``coord[axis] = c`` (``None`` where there is none).

        ``at_end``: the new grasp ends the polyline (``fixed`` starts it), else it
        starts it.  Every segment clearance is computed in one exact call.
        """
        F = np.asarray(fixed, float)
        k = len(F)
        Qs = []
        for c in cs:
            ys = self._on_line(node, axis, c, target)
            Q = np.empty((len(ys), 2))
            Q[:, axis], Q[:, 1 - axis] = c, ys
            Qs.append(Q)
        if Qs:   # each point lies inside one of the node's (closed) pieces: a positive
            # clearance to the node's boundary makes it strictly inside
            inside = clearance_by_node(self.sg, np.full(sum(map(len, Qs)), node),
                                       np.concatenate(Qs)) > self.eps
            cuts = np.cumsum([len(Q) for Q in Qs])[:-1]
            Qs = [Q[ok] for Q, ok in zip(Qs, np.split(inside, cuts))]
        Qall = np.concatenate(Qs) if Qs else np.zeros((0, 2))
        m = len(Qall)
        if m == 0:
            return [None] * len(cs)
        i, j = np.triu_indices(k, 1)
        fi, qm = np.repeat(np.arange(k), m), np.tile(np.arange(m), k)
        p0 = np.r_[F[i], F[fi]]
        p1 = np.r_[F[j], Qall[qm]]
        clr = segment_clearance_by_node(self.sg, np.full(len(p0), int(node)), p0, p1)
        ff = dict(zip(zip(i.tolist(), j.tolist()), clr[:len(i)].tolist()))
        fq = clr[len(i):].reshape(k, m)
        out, start = [], 0
        for Q in Qs:
            best = None
            for n in range(start, start + len(Q)):
                got = self._dag_path(F, Qall[n], ff, fq[:, n], at_end)
                if got is not None and (best is None or _travel(got[0]) < _travel(best[0])):
                    best = got
            out.append(best)
            start += len(Q)
        return out

    def _dag_path(self, F, q, ff, fq, at_end):
        """Least-travel polyline over ``F`` (in order) ending (``at_end``) or starting at ``q``."""
        k, eps = len(F), self.eps
        P = np.vstack([F, q]) if at_end else np.vstack([q, F])
        n = k + 1

        def seg(a, b):          # clearance of P[a] P[b], a < b
            if at_end:
                return fq[a] if b == k else ff.get((a, b), 0.0)
            return fq[b - 1] if a == 0 else ff.get((a - 1, b - 1), 0.0)

        cost = [math.inf] * n
        clr = [math.inf] * n
        pred = [-1] * n
        cost[0] = 0.0
        for b in range(1, n):
            for a in range(b):
                if cost[a] == math.inf:
                    continue
                c = seg(a, b)
                if c <= eps:
                    continue
                t = cost[a] + float(np.abs(P[b] - P[a]).sum())
                if t < cost[b]:
                    cost[b], clr[b], pred[b] = t, min(clr[a], c), a
        if cost[-1] == math.inf:
            return None
        chain = [n - 1]
        while chain[-1] != 0:
            chain.append(pred[chain[-1]])
        return P[chain[::-1]], float(clr[-1])

    def _on_line(self, node, axis, c, target):
        """Grasps of ``node``'s pieces on the line ``coord[axis] = c``: their other coordinates.

        The point nearest to ``target`` (on the circle) and the middle and
        quarter points of each piece's interval, lifted next to ``target``
        (the caller keeps those strictly inside the node).
        """
        sg, L = self.sg, self.L
        c0 = float(np.mod(c, L))
        ks = sg.nodes.node_pieces[node]
        lo, hi = _cross_sections(sg.grasps, ks, axis, np.array([c0]))
        lo, hi = lo[0], hi[0]
        good = np.isfinite(lo) & (hi - lo > 4 * self.eps)
        if not good.any():
            return []
        lo, hi = lo[good], hi[good]
        inset = 0.05 * (hi - lo)                       # keep off the pieces' ends
        t = float(np.mod(target, L))
        near = np.concatenate([np.clip(t + s, lo + inset, hi - inset) for s in (-L, 0.0, L)])
        dist = np.abs(np.mod(near - t + L / 2, L) - L / 2)
        ys = np.r_[near[int(np.argmin(dist))],
                   (lo[:, None] + np.array([0.5, 0.25, 0.75])[None, :] * (hi - lo)[:, None]).ravel()]
        ys = target + np.remainder(ys - target + L / 2, L) - L / 2
        ys = ys[np.argsort(np.abs(ys - target), kind="stable")[:_LINE_CANDIDATES]]
        return [float(y) for y in ys]

    def tight(self, node, pts):
        """The least-travel polyline through a subsequence of ``pts`` (ends kept) inside ``node``.

        Every segment must stay inside the node (exact clearance above the
        length tolerance).  Returns ``(points, clearance)``, or ``None`` when no
        such polyline exists.
        """
        P = np.asarray(pts, float)
        k = len(P)
        if k == 1:
            return P, float(clearance_by_node(self.sg, np.array([node]), P)[0])
        i, j = np.triu_indices(k, 1)
        clr = segment_clearance_by_node(self.sg, np.full(len(i), int(node)), P[i], P[j])
        ok = clr > self.eps
        if not ok.any():
            return None
        w = np.maximum(np.abs(P[j] - P[i]).sum(1), np.finfo(float).tiny)
        m = coo_matrix((w[ok], (i[ok], j[ok])), shape=(k, k)).tocsr()
        d, pred = dijkstra(m, directed=True, indices=0, return_predecessors=True)
        if not np.isfinite(d[k - 1]):
            return None
        chain = [k - 1]
        while chain[-1] != 0:
            chain.append(int(pred[chain[-1]]))
        chain.reverse()
        lookup = dict(zip(zip(i.tolist(), j.tolist()), clr.tolist()))
        return P[chain], min(lookup[(a, b)] for a, b in zip(chain[:-1], chain[1:]))

    def _align(self, fingers, pts, piece, clr, ends, shortcut=False):
        """An align step; ``clr`` covers the static segments, ``ends`` are measured now."""
        if ends:
            nodes = np.full(len(ends), int(self.sg.nodes.piece_node[piece]))
            p0 = np.array([e[1] for e in ends])
            p1 = np.array([e[2] for e in ends])
            clr = min(clr, float(segment_clearance_by_node(self.sg, nodes, p0, p1).min()))
        path = np.asarray(pts, float)
        keep = np.r_[True, np.any(np.abs(np.diff(path, axis=0)) > 0, axis=1)]
        path = path[keep]
        if shortcut:
            tight, c = self.shortcut(int(self.sg.nodes.piece_node[piece]), path)
            if c is not None:
                path, clr = tight, c
        path = path - self.L * np.floor(path[0] / self.L)
        return {"kind": "align", "fingers": [int(fingers[0]), int(fingers[1])],
                "path": path.tolist(), "clearance": float(clr)}


def _travel(path):
    """``sum |Δu| + |Δw|`` along a polyline."""
    P = np.asarray(path, float)
    return float(np.abs(np.diff(P, axis=0)).sum()) if len(P) > 1 else 0.0


def _bfs(nbrs, sources):
    """Breadth-first hop counts from a set of sources (inf where unreachable)."""
    dist = np.full(len(nbrs), np.inf)
    frontier = list(sources)
    for v in frontier:
        dist[v] = 0
    d = 0
    while frontier:
        d += 1
        nxt = []
        for v in frontier:
            for w in nbrs[v]:
                if dist[w] == np.inf:
                    dist[w] = d
                    nxt.append(w)
        frontier = nxt
    return dist


@dataclass
class SwitchTable:
    """One row per switching edge and axis: where the switch happens."""

    a: np.ndarray       # nodes
    b: np.ndarray
    axis: np.ndarray    # 0 = u (kept finger first), 1 = w
    va: np.ndarray      # (S, 2) grasp in node a, in piece pa's cell copy
    vb: np.ndarray
    pa: np.ndarray      # pieces
    pb: np.ndarray
    clearance: np.ndarray
    margin: np.ndarray | None = None
    ok: np.ndarray | None = None
    centre: np.ndarray | None = None
    static: dict | None = None

    @classmethod
    def from_sampling(cls, R, *, candidates=False):
        sg = R.sg
        L = R.L
        recs = []
        for a, b, d in sg.graph.edges(data=True):
            for ax in d["axes"]:
                recs.append((a, b, AXES.index(ax), d[f"{ax}_overlap"]))
        S = len(recs)
        if S == 0:
            z = np.zeros(0, np.int64)
            return cls(z, z, z, np.zeros((0, 2)), np.zeros((0, 2)), z, z, np.zeros(0),
                       centre=R.centre)
        # candidate shared coordinates c (away from the overlap ends and the vertices)
        fractions = _C_CANDIDATES if candidates else _C_FRACTIONS
        rec_id, cs = [], []
        for r, (_a, _b, _ax, arcs) in enumerate(recs):
            for lo, hi in arcs:
                cs.append(lo + fractions * (hi - lo))
                rec_id.append(np.full(len(fractions), r))
        rec_id, cs = np.concatenate(rec_id), np.mod(np.concatenate(cs), L)
        cum = sg.polygon.cumulative
        near_v = np.abs(cs[:, None] - cum[None, :]).min(1) <= R.eps
        A = np.array([r[0] for r in recs])
        B = np.array([r[1] for r in recs])
        AX = np.array([r[2] for r in recs])
        best_a = _best_on_lines(R, A[rec_id], AX[rec_id], cs)
        best_b = _best_on_lines(R, B[rec_id], AX[rec_id], cs)
        score = np.minimum(best_a[0], best_b[0])
        score[near_v] = np.minimum(score[near_v], 0.5 * score[near_v])  # prefer off vertices
        order = np.lexsort((-score, rec_id))
        firsts = order[np.searchsorted(rec_id[order], np.arange(S))]
        if candidates:   # every sample with a grasp on both sides (the best one at least)
            keep = np.zeros(len(score), bool)
            keep[firsts] = True
            keep |= (score > R.eps) & ~near_v
            firsts = np.flatnonzero(keep)
            A, B, AX = A[rec_id[firsts]], B[rec_id[firsts]], AX[rec_id[firsts]]
            firsts_ids = firsts
        else:
            firsts_ids = firsts
        va = best_a[1][firsts]
        vb = best_b[1][firsts]
        Gs = sg.grasps
        pa = Gs.locate(va[:, 0], va[:, 1])
        pb = Gs.locate(vb[:, 0], vb[:, 1])
        va = sg.grasps.lift(pa, va)
        vb = sg.grasps.lift(pb, vb)
        return cls(A, B, AX, va, vb, pa, pb, np.minimum(best_a[0], best_b[0])[firsts_ids],
                   centre=R.centre)


def _best_on_lines(R, nodes, axes, cs):
    """For each (node, axis, c): the best-clearance grasp of the node on the line coord[axis] = c.

    Candidates are the midpoints and quarter points of each piece's interval on
    the line; returns ``(clearance, points (K, 2))`` (clearance 0 if none).
    """
    sg = R.sg
    G = sg.grasps
    K = len(cs)
    out_c = np.zeros(K)
    out_p = np.zeros((K, 2))
    cand_q, cand_pts = [], []
    keys = nodes * 2 + axes
    for key in np.unique(keys):
        sel = np.flatnonzero(keys == key)
        node, ax = int(key // 2), int(key % 2)
        ks = sg.nodes.node_pieces[node]
        lo, hi = _cross_sections(G, ks, ax, cs[sel])           # (n_c, n_p)
        good = hi - lo > R.eps
        ci, pi = np.nonzero(good)
        if len(ci) == 0:
            continue
        fr = np.array([0.5, 0.25, 0.75])
        y = lo[ci, pi][:, None] + fr[None, :] * (hi - lo)[ci, pi][:, None]
        x = np.broadcast_to(cs[sel][ci][:, None], y.shape)
        pts = np.stack([x, y], axis=-1) if ax == 0 else np.stack([y, x], axis=-1)
        cand_q.append(np.repeat(sel[ci], len(fr)))
        cand_pts.append(pts.reshape(-1, 2))
    if not cand_q:
        return out_c, out_p
    q = np.concatenate(cand_q)
    pts = np.concatenate(cand_pts)
    clr = clearance_by_node(sg, nodes[q], pts)
    node_here = sg.nodes_at(pts[:, 0], pts[:, 1])
    clr = np.where(node_here == nodes[q], clr, 0.0)
    order = np.lexsort((-clr, q))
    qs = q[order]
    head = np.r_[True, qs[1:] != qs[:-1]]
    idx = order[head]
    out_c[q[idx]] = clr[idx]
    out_p[q[idx]] = pts[idx]
    return out_c, out_p


def _cross_sections(G, pieces, axis, cs):
    """Interval ``[lo, hi]`` of each piece on the line ``coord[axis] = c`` (NaN if none)."""
    V = G.vertices[pieces]                    # (p, 8, 2)
    cnt = G.counts[pieces]
    M = V.shape[1]
    k = np.arange(M)
    valid = k[None, :] < cnt[:, None]
    nxt = (k[None, :] + 1) % np.maximum(cnt, 1)[:, None]
    W = np.take_along_axis(V, nxt[..., None], axis=1)
    xa, xb = V[..., axis][None], W[..., axis][None]
    ya, yb = V[..., 1 - axis][None], W[..., 1 - axis][None]
    c = cs[:, None, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (c - xa) / (xb - xa)
        ok = valid[None] & (xb != xa) & (t >= 0) & (t <= 1)
        y = ya + t * (yb - ya)
    lo = np.where(ok, y, np.inf).min(-1)
    hi = np.where(ok, y, -np.inf).max(-1)
    bad = ~np.isfinite(lo)
    lo[bad], hi[bad] = np.nan, np.nan
    return lo, hi




def _hops(adj, sources):
    """Breadth-first hop counts from a set of sources over ``adj`` (inf where unreachable)."""
    n = adj.shape[0]
    if not sources:
        return np.full(n, np.inf)
    return dijkstra(adj, directed=False, indices=sources, unweighted=True, min_only=True)
