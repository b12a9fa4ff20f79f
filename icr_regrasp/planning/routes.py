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

from ..core.caches import declare_cache
from ..core.errors import InternalError
from ..graph.base import AXES
from ..grasp.icr import piece_centres
from ..medial.clearance import clearance_by_node, segment_clearance_by_node
from .tighten import cross_sections
from .tighten import shortcut as pull_tight

# the cache keys this module owns on every switching graph
declare_cache("routes", "planning: centres, gates, switch points and the point graph")

__all__ = ["Routes", "SwitchTable", "routes"]

# fractions of an overlap arc tried for the shared coordinate c (never its ends)
_C_FRACTIONS = np.array([0.5, 0.375, 0.625, 0.25, 0.75, 0.125, 0.875])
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
        # exact clearance of the centre-gate segments, measured when a plan uses them:
        # segment q is (centre of pa, gate_a), segment Q + q (centre of pb, gate_b)
        self._gate_seg_clear = np.full(2 * self.Q, np.nan)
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
            table = SwitchTable.from_sampling(self, candidates=candidates)
            if candidates:   # every query uses it: its segments are measured once, now
                st = self._static(table)
                self._pair_clearance(table, st, np.arange(len(st["seg"])))
            self._switch[key] = table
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
        # the static segment of each entry (-1: none), its exact clearance measured when
        # a plan uses it (:meth:`_pair_clearance`): q < Q (centre of pa, gate_a), Q + q
        # (centre of pb, gate_b), 2Q + s (centre of sw.pa, va), 2Q + S + s (centre of sw.pb, vb)
        q, s_ = np.arange(Q), 2 * Q + np.arange(S)
        seg = np.r_[q, q, Q + q, Q + q, s_, S + s_, S + s_, s_, np.full(2 * P, -1)]
        m = coo_matrix((np.arange(1, len(rows) + 1, dtype=float), (rows, cols)),
                       shape=(V + 2, V + 2)).tocsr()
        m.sort_indices()
        perm = m.data.astype(np.int64) - 1          # CSR entry -> COO entry
        row_of = np.repeat(np.arange(V + 2), np.diff(m.indptr))
        vnode = np.r_[self.vnode, np.zeros(2 * S + 2, np.int64)]
        st = {"V": V, "indptr": m.indptr, "indices": m.indices, "data": w[perm],
              "seg": seg[perm], "seg_clear": np.full(2 * S, np.nan), "rows": row_of,
              "cols": m.indices.astype(np.int64),
              "vnode": vnode, "src_pos": m.indptr[src] + np.arange(P),
              "snk_pos": None, "va": va, "vb": vb, "pa": pa, "pb": pb}
        # position of entry (k -> sink) for each centre k: the last entry of row k
        st["snk_pos"] = m.indptr[1:P + 1] - 1
        st["keys"] = row_of * (V + 2) + st["cols"]     # sorted: CSR order
        sw.static = st
        return st

    def _pair_clearance(self, sw, st, pos):
        """Exact clearance of the static segments of CSR entries ``pos`` (inf where none).

        Measured on first use (one call for all the missing ones) and kept: the
        centre-gate segments on the routes, the switch segments on their table.
        """
        Q, C, pn = self.Q, self.centre, self.sg.nodes.piece_node
        seg = st["seg"][pos]
        gate, swi = self._gate_seg_clear, st["seg_clear"]
        known = np.r_[gate, swi]                  # both halves, by segment id
        todo = np.unique(seg[seg >= 0])
        todo = todo[np.isnan(known[todo])]
        if len(todo):
            S = len(sw.a)
            g, w = todo[todo < 2 * Q], todo[todo >= 2 * Q] - 2 * Q
            qa, qb = g[g < Q], g[g >= Q] - Q
            sa, sb = w[w < S], w[w >= S] - S
            piece = np.r_[self.pa[qa], self.pa[qb], sw.pa[sa], sw.pb[sb]]
            p0 = np.r_[C[self.pa[qa]], C[self.pb[qb]], C[sw.pa[sa]], C[sw.pb[sb]]].reshape(-1, 2)
            p1 = np.r_[self.gate_a[qa], self.gate_b[qb], sw.va[sa], sw.vb[sb]].reshape(-1, 2)
            clr = segment_clearance_by_node(self.sg, pn[piece].astype(np.int64), p0, p1)
            n1, n2, n3 = len(qa), len(qa) + len(qb), len(qa) + len(qb) + len(sa)
            gate[qa], gate[Q + qb] = clr[:n1], clr[n1:n2]
            swi[sa], swi[S + sb] = clr[n2:n3], clr[n3:]
        out = np.full(len(seg), np.inf)
        g = (seg >= 0) & (seg < 2 * Q)
        out[g] = gate[seg[g]]
        w = seg >= 2 * Q
        out[w] = swi[seg[w] - 2 * Q]
        return out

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
        (:func:`.tighten.shortcut`).
        """
        st_ = self._static(sw)
        P, Q, L = self.P, self.Q, self.L
        S = len(sw.a)
        first = chain[1]
        k0, fingers, v0 = next((k, f, v) for k, f, v in starts if k == first)
        free = ({1, 2, 3} - set(fingers)).pop()
        fingers = list(fingers)
        steps, aligns = [], []           # align steps are made together at the end
        cur, shift = k0, np.zeros(2)
        pts = [np.asarray(v0, float), self.centre[cur] + shift]
        ends = [(cur, np.asarray(v0, float), self.centre[cur].copy())]   # segments to measure
        clr = math.inf
        # static clearance of every consecutive pair of the chain (one lookup for all)
        ch = np.asarray(chain[1:], np.int64)
        pos = np.searchsorted(st_["keys"], ch[:-1] * (st_["V"] + 2) + ch[1:])
        pair_clr = self._pair_clearance(sw, st_, np.minimum(pos, len(st_["keys"]) - 1)).tolist()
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
                aligns.append((len(steps), list(fingers), pts, cur, clr, ends))
                steps.append(None)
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
        aligns.append((len(steps), list(fingers), pts, cur, clr, ends))
        steps.append(None)
        for k, step in zip((a[0] for a in aligns), self._aligns(aligns, shortcut)):
            steps[k] = step
        return steps

    def _aligns(self, aligns, shortcut=False):
        """The align steps of ``(index, fingers, points, piece, clr, ends)``.

        ``clr`` covers the static segments; ``ends`` are measured now, and with
        ``shortcut`` the paths pulled tight, each in one exact call for all steps.
        """
        pn = self.sg.nodes.piece_node
        segs = [(int(pn[piece]), e[1], e[2]) for _k, _f, _p, piece, _c, ends in aligns for e in ends]
        if segs:
            ec = segment_clearance_by_node(self.sg, np.array([x[0] for x in segs]),
                                           np.array([x[1] for x in segs]),
                                           np.array([x[2] for x in segs])).tolist()
        paths, clrs, pos = [], [], 0
        for _k, _f, pts, _piece, clr, ends in aligns:
            if ends:
                clr = min(clr, min(ec[pos:pos + len(ends)]))
                pos += len(ends)
            path = np.asarray(pts, float)
            keep = np.r_[True, np.any(np.abs(np.diff(path, axis=0)) > 0, axis=1)]
            paths.append(path[keep])
            clrs.append(clr)
        if shortcut:
            tight = pull_tight(self, [int(pn[a[3]]) for a in aligns], paths)
            for n, (t, c) in enumerate(tight):
                if c is not None:
                    paths[n], clrs[n] = t, c
        out = []
        for (_k, fingers, *_rest), path, clr in zip(aligns, paths, clrs):
            path = path - self.L * np.floor(path[0] / self.L)
            out.append({"kind": "align", "fingers": [int(fingers[0]), int(fingers[1])],
                        "path": path.tolist(), "clearance": float(clr)})
        return out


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
        lo, hi = cross_sections(G, ks, ax, cs[sel])           # (n_c, n_p)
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


def _hops(adj, sources):
    """Breadth-first hop counts from a set of sources over ``adj`` (inf where unreachable)."""
    n = adj.shape[0]
    if not sources:
        return np.full(n, np.inf)
    return dijkstra(adj, directed=False, indices=sources, unweighted=True, min_only=True)
