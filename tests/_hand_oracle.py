"""An exact, independent oracle of a hand's labelled switching graph (tests only).

Nothing here uses the library's pieces, nodes or edges (no ``grasps``, ``handpieces`` or
``handgraph`` code): the force-closure pieces are written from the friction cones, clipped
with shapely by the reach rectangles and the separation band, glued into components by
their traces on the cell lines, and the switching edges are decided by linear programs
(``scipy.optimize.linprog``).  Only the tolerance convention is the library's:

* the length tolerance is ``eps = 1e-9 * L`` (``Tolerance.rel``);
* a piece with ``2 * area <= eps * perimeter`` is empty (thin);
* two pieces are connected when their closures share a segment longer than ``eps``
  (a single point does not connect), across the seams ``u = 0 ≡ L`` and ``w = 0 ≡ L`` too;
* a switch between two convex pieces exists when the set of kept positions ``c`` with
  ``(c, x)`` in one, ``(c, y)`` in the other and ``d + eps <= s (x - y) <= L - d - eps``
  (``s = ±1``, the two linear cases of ``|x - y|_circ >= d`` on ``[0, L]``) is an interval
  longer than ``eps``; with ``d = 0`` there is no separation row at all.

The components are found twice, by two routes the test compares: from the pieces'
traces on the cell lines (computed from their half-planes at the line's exact coordinate),
and from ``shapely.unary_union`` snapped to the ``eps`` grid (without the snapping the
shared sides of neighbouring cells, equal only up to rounding, leave slivers and the union
falls apart), both glued across the seams by the traces.  Pieces of different cells can only
share boundary along a common cell line, and pieces of one cell have disjoint closures
(other reach boxes, the other separation case or the other force-closure kind), so the
traces are all the contacts there are.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import shapely
from scipy.optimize import linprog
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

PAIRS = ((1, 2), (1, 3), (2, 3))
REL = 1e-9      # the library's length tolerance as a fraction of the perimeter (Tolerance.rel)


# ------------------------------------------------------------ force closure
def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _rot(v, a):
    c, s = math.cos(a), math.sin(a)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], -1)


def fc_pieces(vertices, alpha_deg):
    """Closed convex force-closure pieces ``([(i, j, rows, polygon)], cum)`` on ``[0, L]²``.

    ``cum`` are the arc lengths of the vertices (``cum[-1] = L``); ``(i, j)`` the edges
    of the two contacts, ``polygon`` the piece (shapely), empty and thin pieces left out.

    ``rows`` (8, 3): ``a u + b w + c >= 0`` — the four cone rows of the kind (compressive:
    ``q − p`` in p's cone and ``p − q`` in q's; expansive: the reverse) and the cell box.
    """
    V = np.asarray(vertices, float)
    seg = np.roll(V, -1, 0) - V
    area2 = float(np.sum(V[:, 0] * np.roll(V[:, 1], -1) - np.roll(V[:, 0], -1) * V[:, 1]))
    assert area2 > 0, "the oracle expects a counter-clockwise polygon"
    lens = np.linalg.norm(seg, axis=1)
    t = seg / lens[:, None]
    nrm = np.stack([-t[:, 1], t[:, 0]], 1)           # inward normals
    cum = np.r_[0.0, np.cumsum(lens)]
    a = math.radians(alpha_deg)
    lo, hi = _rot(nrm, -a), _rot(nrm, a)             # cone edges: v in cone iff
    n = len(V)                                       # cross(lo, v) >= 0 and cross(v, hi) >= 0
    out = []
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            # q - p = Q0 + w t_j - u t_i; cross(e, q - p) = cross(e, Q0) + w cross(e, t_j) - u cross(e, t_i)
            Q0 = V[j] - V[i] - cum[j] * t[j] + cum[i] * t[i]

            def row(e, sign, i=i, j=j, Q0=Q0):
                return sign * np.array([-_cross(e, t[i]), _cross(e, t[j]), _cross(e, Q0)])

            comp = np.array([row(lo[i], 1), row(hi[i], -1), row(lo[j], -1), row(hi[j], 1)])
            box = np.array([[1, 0, -cum[i]], [-1, 0, cum[i + 1]], [0, 1, -cum[j]],
                            [0, -1, cum[j + 1]]], float)
            for kind in (comp, -comp):
                rows = np.vstack([kind, box])
                out.append((i, j, _normalise(rows)))
    polys = _polygons([r for *_, r in out], cum[-1])
    return [(i, j, r, p) for (i, j, r), p in zip(out, polys) if p is not None], cum


def _normalise(rows):
    return rows / np.linalg.norm(rows[:, :2], axis=1)[:, None]


def _polygons(rows_list, L):
    """Vertex enumeration of bounded H-polygons; None where empty or thin."""
    R = np.stack(rows_list)                                    # (K, m, 3)
    K, m, _ = R.shape
    p, q = np.triu_indices(m, 1)
    a1, b1, c1 = R[:, p, 0], R[:, p, 1], R[:, p, 2]
    a2, b2, c2 = R[:, q, 0], R[:, q, 1], R[:, q, 2]
    det = a1 * b2 - a2 * b1
    with np.errstate(invalid="ignore", divide="ignore"):
        u = (-c1 * b2 + c2 * b1) / det
        w = (-a1 * c2 + a2 * c1) / det
    pts = np.stack([u, w], -1)                                 # (K, P, 2)
    val = np.einsum("kpd,kmd->kpm", pts, R[:, :, :2]) + R[:, None, :, 2]
    ok = (np.abs(det) > 1e-12) & np.all(val >= -1e-10 * L, axis=2)
    out = []
    for k in range(K):
        v = pts[k][ok[k]]
        if len(v) < 3:
            out.append(None)
            continue
        hull = shapely.convex_hull(shapely.multipoints(v))
        if hull.geom_type != "Polygon" or 2 * hull.area <= REL * L * max(hull.length, REL * L):
            out.append(None)
        else:
            out.append(hull)
    return out


# ------------------------------------------------------------------ G_fg
def _intervals(arcs, L):
    """Closed arcs (start > end wraps) as merged intervals of [0, L]."""
    iv = []
    for s, e in arcs:
        s, e = float(s), float(e)
        if s <= e:
            iv.append([s, e])
        else:
            iv += [[s, L], [0.0, e]]
    iv.sort()
    out = []
    for s, e in iv:
        if e - s <= REL * L:
            continue
        if out and s <= out[-1][1] + REL * L:
            out[-1][1] = max(out[-1][1], e)
        else:
            out.append([s, e])
    return out


class PairOracle:
    """The convex pieces of ``G_fg`` and their components (labels ``comp``)."""

    def __init__(self, fc, cum, ru, rw, d):
        L = cum[-1]
        self.L, self.d, self.n = L, d, len(cum) - 1
        cases = [None] if d == 0 else [1.0, -1.0]
        big = 4 * L
        geoms = np.array([p for *_, p in fc])
        self.cells, self.rows, self.polys = [], [], []
        for s in cases:
            if s is None:
                band, brow = None, np.zeros((0, 3))
            else:   # d <= s (u - w) <= L - d
                brow = _normalise(np.array([[s, -s, -d], [-s, s, L - d]]))
                band = shapely.Polygon([(-big, -big - s * d), (big, big - s * d),
                                        (big, big - s * (L - d)), (-big, -big - s * (L - d))])
                band = shapely.intersection(band, shapely.box(0, 0, L, L))
            for u0, u1 in ru:
                for w0, w1 in rw:
                    box = shapely.box(u0, w0, u1, w1)
                    region = box if band is None else shapely.intersection(box, band)
                    if region.is_empty or region.area == 0:
                        continue
                    xr = _normalise(np.array([[1, 0, -u0], [-1, 0, u1], [0, 1, -w0],
                                              [0, -1, w1]], float))
                    cut = shapely.intersection(geoms, region)
                    for (i, j, r, _), g in zip(fc, cut):
                        if g.geom_type != "Polygon" or g.is_empty:
                            continue   # empty, or a segment/point (zero area)
                        if 2 * g.area <= REL * L * max(g.length, REL * L):
                            continue
                        self.cells.append((i, j))
                        self.rows.append(np.vstack([r, xr, brow]))
                        self.polys.append(g)
        self.cells = np.array(self.cells, np.int64).reshape(-1, 2)
        self.bounds = shapely.bounds(np.array(self.polys)) if self.polys else np.zeros((0, 4))
        self._components(cum)

    def trace(self, k, axis, c):
        """``[lo, hi]`` of piece k on the line ``coord[axis] = c`` (from its half-planes)."""
        r = self.rows[k]
        a, b, e = (r[:, axis], r[:, 1 - axis], r[:, 2])
        fixed = a * c + e
        flat = np.abs(b) < 1e-12
        if np.any(fixed[flat] < -1e-10 * self.L):
            return None
        lo, hi = -np.inf, np.inf
        pos, neg = b > 0, b < 0
        nf = ~flat
        bound = -fixed[nf] / b[nf]
        if np.any(pos[nf]):
            lo = bound[pos[nf]].max()
        if np.any(neg[nf]):
            hi = bound[neg[nf]].min()
        return (lo, hi) if hi >= lo else None

    def _components(self, cum):
        n, L, eps = self.n, self.L, REL * self.L
        by_cell = {}
        for k, (i, j) in enumerate(self.cells.tolist()):
            by_cell.setdefault((i, j), []).append(k)
        ea, eb = [], []
        for k, (i, j) in enumerate(self.cells.tolist()):
            for axis, nb in ((0, ((i + 1) % n, j)), (1, (i, (j + 1) % n))):
                line = cum[(i, j)[axis] + 1]
                t1 = self.trace(k, axis, line)
                if t1 is None:
                    continue
                for q in by_cell.get(nb, ()):
                    t2 = self.trace(q, axis, line if line < L else 0.0)
                    if t2 is not None and min(t1[1], t2[1]) - max(t1[0], t2[0]) > eps:
                        ea.append(k)
                        eb.append(q)
        m = len(self.polys)
        A = coo_matrix((np.ones(len(ea)), (ea, eb)), shape=(m, m))
        self.num_components, self.comp = connected_components(A, directed=False)

    def union_components(self):
        """Per piece, its component by the other route: ``shapely.unary_union`` (snapped to
        the ``eps`` grid: without it the shared sides of neighbouring cells, equal only up
        to rounding, leave slivers) glued across the seams by the pieces' traces."""
        L, eps = self.L, REL * self.L
        polys = np.array(self.polys)
        union = shapely.unary_union(polys, grid_size=eps)
        parts = list(getattr(union, "geoms", [union]))
        which = shapely.STRtree(parts).query(shapely.point_on_surface(polys), predicate="within")
        lab = np.full(len(polys), -1)
        lab[which[0]] = which[1]
        assert np.all(lab >= 0), "a piece outside the union"
        ea, eb = [], []
        for axis in (0, 1):
            hi = np.flatnonzero(self.bounds[:, 2 + axis] >= L - eps)
            lo = np.flatnonzero(self.bounds[:, axis] <= eps)
            for k in hi:
                t1 = self.trace(k, axis, L)
                for q in lo if t1 is not None else ():
                    t2 = self.trace(q, axis, 0.0)
                    if t2 is not None and min(t1[1], t2[1]) - max(t1[0], t2[0]) > eps:
                        ea.append(lab[k])
                        eb.append(lab[q])
        A = coo_matrix((np.ones(len(ea)), (ea, eb)), shape=(len(parts), len(parts)))
        return connected_components(A, directed=False)[1][lab]

    def locate(self, u, w):
        """The component holding grasp (u, w) (a closed piece within 1e-9 L), or None."""
        u, w = float(u) % self.L, float(w) % self.L
        for k, r in enumerate(self.rows):
            if np.all(r[:, 0] * u + r[:, 1] * w + r[:, 2] >= -1e-9 * self.L):
                return int(self.comp[k])
        return None


# ------------------------------------------------------------------ edges
def switch_length(PA, ka, axA, PB, kb, axB, d, L):
    """The longest interval of kept positions of separated switches between two pieces
    (max over the separation cases), by one LP per case; -inf where none."""
    eps = REL * L
    best = -np.inf
    ra, rb = PA.rows[ka], PB.rows[kb]

    def block(rows, ax, var):
        # u, w = (c, v) if the kept finger is on axis 0 else (v, c)
        cc = rows[:, 0] if ax == 0 else rows[:, 1]
        cv = rows[:, 1] if ax == 0 else rows[:, 0]
        M = np.zeros((len(rows), 3))
        M[:, 0], M[:, var] = -cc, -cv
        return M, rows[:, 2]

    Ma, ba = block(ra, axA, 1)
    Mb, bb = block(rb, axB, 2)
    for s in ([None] if d == 0 else [1.0, -1.0]):
        one, rhs = [Ma, Mb], [ba, bb]
        if s is not None:   # d + eps <= s (x - y) <= L - d - eps
            one.append(np.array([[0, -s, s], [0, s, -s]]))
            rhs.append(np.array([-(d + eps), L - d - eps]))
        M1, r1 = np.vstack(one), np.concatenate(rhs)
        Z = np.zeros_like(M1)
        A = np.block([[M1, Z], [Z, M1]])
        b = np.concatenate([r1, r1])
        res = linprog([1, 0, 0, -1, 0, 0], A_ub=A, b_ub=b, bounds=[(None, None)] * 6,
                      method="highs")
        if res.status == 0:
            best = max(best, -res.fun)
        elif res.status != 2:   # pragma: no cover - the sets are bounded
            raise RuntimeError(res.message)
    return best


class HandOracle:
    """The labelled switching graph of ``(polygon, alpha, reach, d)``, independently.

    ``nodes``: ``(pair, component)``; ``graph``: a networkx graph over them with an edge
    per separated switch (attribute ``keep``); ``lps``: the number of LPs solved.
    """

    def __init__(self, vertices, alpha_deg, reach, d, *, fc=None):
        fc, cum = fc if fc is not None else fc_pieces(vertices, alpha_deg)
        L = cum[-1]
        self.L, self.d = L, d
        R = {f: _intervals(reach.get(f, [(0.0, L)]), L) for f in (1, 2, 3)}
        self.pairs = {(f, g): PairOracle(fc, cum, R[f], R[g], d) for f, g in PAIRS}
        self.graph = nx.Graph()
        for p, po in self.pairs.items():
            self.graph.add_nodes_from((p, c) for c in range(po.num_components))
        self.lps = 0
        eps = REL * L
        for f in (1, 2, 3):
            (p1, ax1), (p2, ax2) = [(p, p.index(f)) for p in PAIRS if f in p]
            A, B = self.pairs[p1], self.pairs[p2]
            if not len(A.polys) or not len(B.polys):
                continue
            ba, bb = A.bounds, B.bounds
            clo = np.maximum(ba[:, None, ax1], bb[None, :, ax2])
            chi = np.minimum(ba[:, None, 2 + ax1], bb[None, :, 2 + ax2])
            ov = chi - clo
            cand = ov > eps
            if d > 0:   # a necessary condition from the boxes: some x - y in a case's range
                dmax = ba[:, None, 3 - ax1] - bb[None, :, 1 - ax2]      # max x - y
                dmin = ba[:, None, 1 - ax1] - bb[None, :, 3 - ax2]      # min x - y
                c0 = (dmax >= d + eps) & (dmin <= L - d - eps)
                c1 = (-dmin >= d + eps) & (-dmax <= L - d - eps)
                cand &= c0 | c1
            ia, ib = np.nonzero(cand)
            order = np.argsort(-ov[ia, ib], kind="stable")
            done = set()
            for ka, kb in zip(ia[order].tolist(), ib[order].tolist()):
                e = ((p1, int(A.comp[ka])), (p2, int(B.comp[kb])))
                if e in done:
                    continue
                self.lps += 1
                if switch_length(A, ka, ax1, B, kb, ax2, d, L) > eps:
                    done.add(e)
                    self.graph.add_edge(*e, keep=f)

    def node_of(self, pair, u, w):
        c = self.pairs[tuple(pair)].locate(u, w)
        return None if c is None else (tuple(pair), c)

    def switches(self, a, b):
        """Fewest switches from oracle node a to b (None: no route)."""
        try:
            return nx.shortest_path_length(self.graph, a, b)
        except nx.NetworkXNoPath:
            return None

    def match(self, sg):
        """``{oracle node: library node}`` from interior points of the oracle's pieces.

        Returns ``(mapping, problems)``: every fat piece's centroid (inradius proxy
        ``2 area / perimeter > 1e-6 L``) is located in ``sg``; problems lists the pieces the
        library puts in no node or in a node other than the component's.
        """
        mapping, problems = {}, []
        for pair, po in self.pairs.items():
            if not po.polys:
                continue
            polys = np.array(po.polys)
            fat = 2 * shapely.area(polys) / shapely.length(polys) > 1e-6 * self.L
            cen = shapely.get_coordinates(shapely.centroid(polys))
            got = sg.spaces[pair].nodes_at(cen[:, 0], cen[:, 1])
            for k in np.flatnonzero(fat):
                key = (pair, int(po.comp[k]))
                v = int(got[k])
                if v < 0:
                    problems.append(("outside", key, tuple(cen[k])))
                elif mapping.setdefault(key, v) != v:
                    problems.append(("split", key, tuple(cen[k]), mapping[key], v))
        return mapping, problems
