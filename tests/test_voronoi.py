import importlib
import math
import warnings
from functools import lru_cache

import numpy as np
import pytest
from conftest import ANGLES, BENCHMARK_SHAPES
from oracle import force_closure

import icr_regrasp as ir
from icr_regrasp.grasp.icr import icr_size, linf_distance_to_segments
from icr_regrasp.margins import voronoi_switch
from icr_regrasp.medial import parallel, voronoi
from icr_regrasp.medial.along import max_min_along
from icr_regrasp.medial.voronoi import linf_voronoi, linf_voronoi_many


@lru_cache(maxsize=None)
def graph(name, alpha):
    return ir.switching_graph(f"builtin:{name}", alpha)


def _brute_line(sg, node, c, axis, m=8001):
    """max of icr_size over the node on the line axis = c: a grid, then a refinement."""
    L = sg.perimeter
    X = np.linspace(0.0, L, m, endpoint=False)
    best = 0.0
    for _ in range(3):
        C = np.full_like(X, c % L)
        u, w = (C, X % L) if axis == "u" else (X % L, C)
        s = icr_size(sg, u, w)
        s[sg.nodes_at(u, w) != node] = 0.0
        k = int(np.argmax(s))
        best = max(best, float(s[k]))
        h = X[1] - X[0]
        X = np.linspace(X[k] - h, X[k] + h, 2001)
    return best


def _sample_edges(sg, k):
    items = sorted((a, b, ax) for a, b, d in sg.graph.edges(data=True) for ax in d["axes"])
    if len(items) <= k:
        return items
    return [items[int(i)] for i in np.linspace(0, len(items) - 1, k).round()]


# ------------------------------------------------------------- known diagram

def test_rectangle_band_hexagon_by_hand():
    # bottom–top band of the 2×1 rectangle: the piece {|u + w − 5| < t} ∩ [0,2]×[3,5],
    # t = tan α, a hexagon.  Its L∞ medial axis: the centre segment at size t/2 and,
    # at each end, three branches to the three corners of the hexagon's end.
    sg = graph("rectangle", 10.0)
    t = math.tan(math.radians(10.0))
    vd = linf_voronoi(sg, 0)
    a, b = (t / 2, 5 - t / 2), (2 - t / 2, 3 + t / 2)
    want = {(a, b): (t / 2, t / 2),
            (b, (2.0, 3.0 + t)): (t / 2, 0.0), (b, (2.0 - t, 3.0)): (t / 2, 0.0),
            (b, (2.0, 3.0)): (t / 2, 0.0),
            (a, (t, 5.0)): (t / 2, 0.0), (a, (0.0, 5.0 - t)): (t / 2, 0.0),
            (a, (0.0, 5.0)): (t / 2, 0.0)}
    got = {}
    for e, s in zip(vd.edges, vd.sizes):
        p, q = tuple(np.round(e[0], 9)), tuple(np.round(e[1], 9))
        if p > q:
            p, q, s = q, p, s[::-1]
        got[(p, q)] = tuple(np.round(s, 9))
    ref = {}
    for (p, q), s in want.items():
        p, q = tuple(np.round(p, 9)), tuple(np.round(q, 9))
        if p > q:
            p, q, s = q, p, s[::-1]
        ref[(p, q)] = tuple(np.round(s, 9))
    assert got == ref
    assert len(vd.vertices) == 8
    # the edge endpoints index the vertices
    assert np.allclose(vd.vertices[vd.edge_vertices], vd.edges, atol=1e-12)


def test_rectangle_best_on_line_by_hand():
    sg = graph("rectangle", 10.0)
    t = math.tan(math.radians(10.0))
    vd = linf_voronoi(sg, 0)
    c = np.array([0.25 * t, 0.5 * t, 1.0, 2 - 0.25 * t, 2.5])
    g, w = vd.best_on_line(c, "u")
    # near an end the best square is on the corner branch towards (0, 5): size = c
    assert np.allclose(g, [0.25 * t, 0.5 * t, 0.5 * t, 0.25 * t, 0.0], atol=1e-12)
    assert np.isnan(w[-1]) and np.allclose(w[2], 4.0, atol=1e-12)


# ------------------------------------------------- diagram against brute force

LINE_CASES = [("rectangle", 10.0), ("regular-6", 15.0), ("lshape", 20.0), ("cshape", 15.0),
              ("star-40", 15.0), ("gear-48", 30.0), ("regular-40", 20.0), ("blob-60", 10.0),
              ("blob-300", 15.0)]


def _poly(name):
    from conftest import C_SHAPE, L_SHAPE
    if name == "lshape":
        return ir.Polygon(L_SHAPE, name="lshape")
    if name == "cshape":
        return ir.Polygon(C_SHAPE, name="cshape")
    return f"builtin:{name}"


@lru_cache(maxsize=None)
def graph_any(name, alpha):
    return ir.switching_graph(_poly(name), alpha)


@pytest.mark.parametrize("name, alpha", LINE_CASES)
def test_best_on_line_matches_brute_force(name, alpha):
    # g(c) = max over the node's line of icr_size: attained where reported, never beaten
    sg = graph_any(name, alpha)
    L = sg.perimeter
    rng = np.random.default_rng(7)
    nodes = rng.choice(sg.num_nodes, size=min(2, sg.num_nodes), replace=False)
    for v in nodes.tolist():
        vd = linf_voronoi(sg, v)
        for axis in ("u", "w"):
            arcs = sg.graph.nodes[v][f"{axis}_arcs"]
            s, e = arcs[0]
            for c in (s + (e - s) * np.array([0.13, 0.5, 0.91])).tolist():
                g, x = vd.best_on_line(c, axis)
                bf = _brute_line(sg, v, c, axis)
                assert g[0] > 0
                cu, cw = (c % L, x[0] % L) if axis == "u" else (x[0] % L, c % L)
                assert abs(float(icr_size(sg, cu, cw)) - g[0]) <= 1e-12 * L
                assert sg.node_at(cu, cw) == v
                assert bf <= g[0] + 1e-12 * L
                assert bf >= g[0] - 1e-6 * L           # the grid comes close


@pytest.mark.parametrize("name, alpha", [("star-40", 15.0), ("blob-60", 10.0),
                                         ("regular-40", 15.0), ("cshape", 20.0)])
def test_edges_are_ties_of_two_sites_at_the_size(name, alpha):
    sg = graph_any(name, alpha)
    L = sg.perimeter
    rng = np.random.default_rng(3)
    for v in range(min(sg.num_nodes, 4)):
        vd = linf_voronoi(sg, v)
        assert vd.num_edges > 0
        lam = rng.random(vd.num_edges)
        pts = vd.edges[:, 0] + lam[:, None] * (vd.edges[:, 1] - vd.edges[:, 0])
        lin = vd.sizes[:, 0] + lam * (vd.sizes[:, 1] - vd.sizes[:, 0])
        exact = icr_size(sg, pts[:, 0], pts[:, 1])
        inner = lin > 1e-6 * L
        # size is linear along each edge piece and equals the exact formula
        assert np.all(np.abs(exact[inner] - lin[inner]) <= 1e-12 * L)
        # both sites are at that distance (a tie of two different sites)
        for k in np.flatnonzero(inner)[:200]:
            d = [linf_distance_to_segments(pts[k], vd.sites[s])[0] for s in vd.edge_sites[k]]
            assert vd.edge_sites[k, 0] != vd.edge_sites[k, 1]
            assert np.allclose(d, lin[k], atol=1e-12 * L)


def test_winding_node_uses_the_torus():
    # the one node of the 40-gon winds around the torus: squares cross the seams
    sg = graph("regular-40", 15.0)
    assert sg.nodes.wraps[0]
    vd = linf_voronoi(sg, 0)
    L = sg.perimeter
    g, x = vd.best_on_line([0.0, L / 3], "u")
    assert np.allclose(g, [_brute_line(sg, 0, 0.0, "u"), _brute_line(sg, 0, L / 3, "u")],
                       atol=1e-6 * L)
    assert np.all(np.abs(icr_size(sg, [0.0, L / 3], x) - g) <= 1e-12 * L)


# --------------------------------------------------------------- the switch

def _certify(sg, r):
    """Both squares: exact size formula and a dense direct force-closure sample."""
    L = sg.perimeter
    verts = sg.polygon.vertices
    alpha = sg.half_angle_deg
    assert sg.node_at(*r.center_a) == r.a and sg.node_at(*r.center_b) == r.b
    for cen in (r.center_a, r.center_b):
        assert float(icr_size(sg, *cen)) >= r.value - 1e-9 * L
        k = np.linspace(-1.0, 1.0, 15) * r.value * (1 - 1e-6)
        U, W = np.meshgrid(cen[0] + k, cen[1] + k, indexing="ij")
        assert force_closure(verts, U, W, alpha).all()
    kept = 0 if r.axis == "u" else 1
    assert r.center_a[kept] == r.center_b[kept] == r.kept
    sq = r.squares()
    assert sq[0][0] == sq[1][0] == r.kept and sq[0][2] == r.value


@pytest.mark.parametrize("name, alpha", [("lshape", 15.0), ("gear-48", 30.0),
                                         ("blob-60", 10.0), ("cshape", 20.0)])
def test_switch_against_brute_force(name, alpha):
    # independent of the LP: max over a grid of c of min(max_w size_a, max_w size_b)
    sg = graph_any(name, alpha)
    L = sg.perimeter
    sample = _sample_edges(sg, 2)
    assert sample
    for a, b, ax in sample:
        r = voronoi_switch(sg, a, b, ax)
        assert r.status == "optimal" and r.stats["method"] == "voronoi"
        _certify(sg, r)
        arcs = sg.graph.edges[a, b][f"{ax}_overlap"]
        s, e = arcs[0]
        cs = np.r_[np.linspace(s, e, 13)[1:-1], r.kept, r.kept + L]
        cs = cs[(cs >= s) & (cs <= e)]
        bf = max(min(_brute_line(sg, a, c, ax, 2001), _brute_line(sg, b, c, ax, 2001))
                 for c in cs)
        assert bf <= r.value + 1e-12 * L
        assert bf >= r.value - 1e-6 * L


AGREE_REL = 1e-11      # LP and Voronoi agree to this fraction of L on every switch


def _agree(sg, edges=None):
    """Both methods on every switch (one batch each): same value to AGREE_REL·L, both
    "optimal", every value the exact size of its squares."""
    L = sg.perimeter
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # no inaccurate result, no NumPy warning
        lp = ir.switch_margins(sg, method="lp", edges=edges)
        vo = ir.switch_margins(sg, method="voronoi", edges=edges)
    assert set(lp) == set(vo)
    tol = sg.grasps.tolerance.certify_rel * L
    for key, r in lp.items():
        v = vo[key]
        assert r.status == v.status, key
        if r.status == "infeasible":
            continue
        assert r.status == "optimal", key
        assert abs(r.value - v.value) <= AGREE_REL * L, (key, r.value, v.value)
        for x in (r, v):
            assert x.value == x.stats["certified"]
            assert abs(x.stats["claimed"] - x.value) <= tol
    return lp, vo


@pytest.mark.parametrize("name", BENCHMARK_SHAPES)
@pytest.mark.parametrize("alpha", ANGLES)
def test_switch_agrees_with_lp_on_every_edge(name, alpha):
    sg = graph(name, alpha)
    lp, vo = _agree(sg)
    assert len(lp) == sum(len(d["axes"]) for _, _, d in sg.graph.edges(data=True))
    for key in _sample_edges(sg, 2):            # dense force-closure sample of a few
        _certify(sg, vo[key])


RECTI = [[0, 0], [0, 2], [1, 2], [1, 4], [2, 4], [2, 3], [4, 3], [4, 2], [3, 2], [3, 1], [1, 1],
         [1, 0]]


def _split(P, every):
    """P with the midpoint of every ``every``-th edge inserted (a collinear split)."""
    out = []
    for k, p in enumerate(P):
        out.append(p)
        if k % every == 0:
            out.append(0.5 * (np.asarray(p, float) + np.asarray(P[(k + 1) % len(P)], float)))
    return np.array(out, float)


@pytest.mark.parametrize("first,alpha,every", [(0, 10.0, 0), (5, 35.0, 0), (9, 60.0, 0),
                                                (0, 35.0, 1), (5, 10.0, 3), (5, 35.0, 3),
                                                (9, 20.0, 1)])
def test_rectilinear_with_collinear_splits(first, alpha, every):
    P = np.roll(np.array(RECTI, float), -first, axis=0)
    if every:
        P = _split(P, every)
    sg = ir.switching_graph(ir.Polygon(P), alpha)
    _agree(sg)


def test_tiny_edges_no_numpy_warnings():
    # a "C" bevelled at one corner by 1e-7: pieces thinner than the value tolerance
    C = np.array([[0, 0], [5, 0], [5, 4], [0, 4], [0, 3], [4, 3], [4, 1], [0, 1]], float)
    a, b, c = C[4], C[5], C[6]
    P = np.r_[C[:5], [b + (a - b) / np.linalg.norm(a - b) * 1e-7,
                      b + (c - b) / np.linalg.norm(c - b) * 1e-7], C[6:]]
    sg = ir.switching_graph(ir.Polygon(P), 75)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = ir.switch_margins(sg, method="voronoi")
    assert res and all(r.status in ("optimal", "infeasible") for r in res.values())


def test_optimal_switch_dispatches_to_voronoi():
    switch = importlib.import_module("icr_regrasp.margins")
    sg = graph("blob-60", 10.0)
    a, b = sorted(sg.graph.edges())[0]
    res = switch.optimal_switch(sg, a, b, method="voronoi")
    best = max((voronoi_switch(sg, a, b, ax) for ax in sg.graph.edges[a, b]["axes"]),
               key=lambda r: r.value)
    assert res.value == best.value and res.stats["method"] == "voronoi"


def test_diagram_is_cached_and_reused():
    sg = graph_any("star-40", 15.0)
    assert linf_voronoi(sg, 1) is linf_voronoi(sg, 1)


_DIAGRAM_FIELDS = ("sites", "edges", "sizes", "edge_sites", "edge_piece", "vertices",
                   "edge_vertices")


@pytest.mark.parametrize("spec, alpha, hand", [("builtin:star-128", 15.0, None),
                                               ("builtin:gear-48", 20.0, None),
                                               ("builtin:star-40", 15.0, "arcs")])
def test_many_nodes_in_one_pass_equal_node_by_node(spec, alpha, hand):
    """linf_voronoi_many (batches of nodes) gives the node-by-node diagrams, bit for bit."""
    def views():
        if hand is None:
            return [ir.switching_graph(spec, alpha)]
        L = ir.load_shape(spec).perimeter
        h = ir.Hand({1: [(0.7 * L, 0.4 * L)], 2: [(0.5 * L, 0.1 * L)]}, min_separation=0.03 * L)
        hsg = ir.switching_graph(spec, alpha, hand=h)
        return [hsg.pair_view(p) for p in hsg.spaces]

    for one, many in zip(views(), views()):
        assert one is not many
        got = linf_voronoi_many(many, range(many.num_nodes))
        assert sorted(got) == list(range(many.num_nodes))
        for v in range(one.num_nodes):
            a, b = linf_voronoi(one, v), got[v]
            assert b is linf_voronoi(many, v)
            assert a.stats["candidates"] == b.stats["candidates"]
            for f in _DIAGRAM_FIELDS:
                x, y = getattr(a, f), getattr(b, f)
                assert x.dtype == y.dtype and x.shape == y.shape
                np.testing.assert_array_equal(x, y)


def test_bad_input():
    sg = graph("rectangle", 10.0)      # four nodes, no switching edges
    with pytest.raises(ir.InvalidInputError, match="no u-overlap"):
        voronoi_switch(sg, 0, 1, "u")
    with pytest.raises(ir.InvalidInputError, match="axis must be 'u' or 'w'"):
        voronoi_switch(sg, 0, 1, "x")
    with pytest.raises(ir.InvalidInputError, match="node 9 does not exist"):
        linf_voronoi(sg, 9)
    with pytest.raises(ir.InvalidInputError, match="node -1 does not exist"):
        linf_voronoi_many(sg, [0, -1])


def _eroded_intervals(sg, v, t, axis):
    """Projection on ``axis`` of the node eroded by the L∞ square of half-side t (shapely).

    P ⊖ S_t = P minus the union over boundary segments (replicated by ±L) of
    conv(segment corners ± t) — DESIGN.md's erosion, independent of the diagram.
    """
    import shapely

    from icr_regrasp.geometry.torus import replicate
    from icr_regrasp.grasp.icr import node_boundary

    L = sg.perimeter
    segs = replicate(node_boundary(sg, v), L)
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * t
    pts = (segs[:, :, None, :] + corners[None, None]).reshape(len(segs), 8, 2)
    hulls = shapely.convex_hull(shapely.multipoints(pts))
    node = sg.nodes.node_geometry(v)
    hulls = hulls[shapely.intersects(hulls, node)]
    eroded = shapely.difference(node, shapely.union_all(hulls))
    k = 0 if axis == "u" else 1
    parts = shapely.get_parts(eroded)
    parts = parts[~shapely.is_empty(parts)]
    b = shapely.bounds(parts)
    return [(float(r[k]), float(r[k + 2])) for r in b]


@pytest.mark.parametrize("name, alpha", [("lshape", 15.0), ("cshape", 20.0), ("star-40", 15.0)])
def test_erosion_bisection(name, alpha):
    # t* is the largest t for which the projections of the eroded P_a and P_b overlap
    sg = graph_any(name, alpha)
    L = sg.perimeter
    for a, b, ax in _sample_edges(sg, 2):
        r = voronoi_switch(sg, a, b, ax)

        def overlap(t, a=a, b=b, ax=ax):
            A, B = _eroded_intervals(sg, a, t, ax), _eroded_intervals(sg, b, t, ax)
            return any(max(p[0], q[0]) <= min(p[1], q[1]) for p in A for q in B)

        lo, hi = 0.0, 2.0 * r.value
        assert overlap(0.5 * r.value) and not overlap(hi)
        while hi - lo > 1e-10 * L:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if overlap(mid) else (lo, mid)
        assert abs(lo - r.value) <= 1e-8 * L, (a, b, ax, lo, r.value)


# ------------------------------------------------ helpers of the search with a hand

@pytest.mark.parametrize("name, alpha", [("star-40", 15.0), ("lshape", 15.0)])
def test_line_upper_bounds_the_envelope(name, alpha):
    sg = graph_any(name, alpha)
    L = sg.perimeter
    rng = np.random.default_rng(1)
    for v in range(min(sg.num_nodes, 6)):
        vd = linf_voronoi(sg, v)
        for axis in ("u", "w"):
            lo = rng.uniform(0, L, 20)
            hi = np.minimum(lo + rng.uniform(0, 0.2 * L, 20), L)
            ub = vd.line_upper(axis, lo, hi)
            for a, b, u in zip(lo, hi, ub):
                g, _ = vd.best_on_line(np.linspace(a, b, 200), axis)
                assert g.max() <= u + 1e-12 * L


def test_max_min_along_known_answers():
    sg = graph("rectangle", 10.0)
    t = math.tan(math.radians(10.0))
    vd = linf_voronoi(sg, 0)
    # across the band |u + w − 5| < t at u = 1: the size is a tent of height t/2
    v, tau, _ = max_min_along(sg, vd, [[1.0, 3.5], [1.0, 3.5]], [[1.0, 4.5], [1.0, 4.5]],
                              [1.0, 0.25 * t], [1.0, 0.25 * t])
    assert np.allclose(v, [t / 2, t / 4], atol=1e-12)
    assert abs(tau[0] - 0.5) < 1e-9
    # a segment outside the node gives nothing; a floor above the best gives nothing
    v, tau, _ = max_min_along(sg, vd, [[1.0, 0.2]], [[1.0, 0.8]], [1.0], [1.0])
    assert v[0] == 0 and np.isnan(tau[0])
    v, _, _ = max_min_along(sg, vd, [[1.0, 3.5]], [[1.0, 4.5]], [1.0], [1.0], floor=t / 2 + 1e-12)
    assert v[0] == 0


@pytest.mark.parametrize("spec, deg", [("builtin:star-128", 15.0), ("builtin:gear-200", 20.0)])
def test_many_with_jobs_is_the_same(spec, deg, monkeypatch):
    """Diagrams built in forked workers are the serial ones, bit for bit."""
    monkeypatch.setattr(parallel, "_FORK_PIECES", 1)
    a = ir.switching_graph(spec, deg)
    b = ir.switching_graph(spec, deg)
    da = voronoi.linf_voronoi_many(a, range(a.num_nodes))
    db = voronoi.linf_voronoi_many(b, range(b.num_nodes), jobs=3)
    assert sorted(da) == sorted(db)
    for v in da:
        for f in ("sites", "edges", "sizes", "edge_sites", "edge_piece", "vertices",
                  "edge_vertices"):
            assert np.array_equal(getattr(da[v], f), getattr(db[v], f)), (v, f)
        assert da[v].eps == db[v].eps


@pytest.mark.parametrize("jobs", [0, -1, 1.5, True, "2"])
def test_many_rejects_bad_jobs(jobs):
    sg = ir.switching_graph("builtin:rectangle", 10)
    with pytest.raises(ir.InvalidInputError, match="jobs must be a positive integer"):
        voronoi.linf_voronoi_many(sg, [0], jobs=jobs)


_FIELDS = ("edges", "sizes", "edge_sites", "edge_piece")


def _same_restricted(full, part, pieces):
    keep = np.isin(full.edge_piece, pieces)
    for f in _FIELDS:
        a, b = getattr(full, f)[keep], getattr(part, f)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), f
    assert np.array_equal(part.sites, full.sites) and part.eps == full.eps


@pytest.mark.parametrize("spec, deg, jobs", [("builtin:star-128", 15.0, 1),
                                             ("builtin:gear-200", 20.0, 3)])
def test_restricted_is_the_full_restricted(spec, deg, jobs, monkeypatch):
    """A diagram built on some pieces is the full one's edges in them, bit for bit and in
    order (serial and forked)."""
    monkeypatch.setattr(parallel, "_FORK_PIECES", 1)
    a = ir.switching_graph(spec, deg)
    b = ir.switching_graph(spec, deg)
    rng = np.random.default_rng(7)
    sel = {}
    for v in range(b.num_nodes):
        own = np.asarray(b.nodes.node_pieces[v])
        if len(own) > 1:
            sel[v] = rng.choice(own, size=max(1, len(own) // 3), replace=False)
    sel[min(sel)] = np.zeros(0, np.int64)                   # no piece at all
    full = linf_voronoi_many(a, sel)
    part = linf_voronoi_many(b, sel, pieces=sel, jobs=jobs)
    assert sorted(part) == sorted(sel)
    for v, p in sel.items():
        assert part[v].pieces is not None and set(part[v].pieces) == set(p)
        assert part[v].num_edges < full[v].num_edges or not full[v].num_edges
        _same_restricted(full[v], part[v], p)


def test_restricted_cache():
    sg = ir.switching_graph("builtin:star-128", 15.0)
    v = max(range(sg.num_nodes), key=lambda k: len(sg.nodes.node_pieces[k]))
    own = np.asarray(sg.nodes.node_pieces[v])
    assert len(own) > 2
    d = linf_voronoi_many(sg, [v], pieces={v: own[:2]})[v]
    assert sg.cache("voronoi") == {} and sg.cache("voronoi_pieces")[v] is d
    assert "voronoi_pieces" in type(sg).CACHE_KEYS
    # served again for a subset; the full diagram for pieces outside it
    assert linf_voronoi_many(sg, [v], pieces={v: own[1:2]})[v] is d
    assert voronoi.voronoi_restricted(sg, v, own[:1]) is d
    assert voronoi.voronoi_restricted(sg, v, own[1:3]).pieces is None
    sg.clear_cache("voronoi")
    e = linf_voronoi_many(sg, [v], pieces={v: own[1:3]})[v]
    assert e.pieces is None and sg.cache("voronoi")[v] is e
    # all the pieces: the full diagram, in the full cache
    sg.clear_cache()
    f = linf_voronoi_many(sg, [v], pieces={v: own})[v]
    assert f.pieces is None and sg.cache("voronoi")[v] is f and sg.cache("voronoi_pieces") == {}
    # a full request is full; once cached it serves every restricted request
    sg.clear_cache()
    linf_voronoi_many(sg, [v], pieces={v: own[:2]})
    full = linf_voronoi(sg, v)
    assert full.pieces is None and sg.cache("voronoi")[v] is full
    assert linf_voronoi_many(sg, [v])[v] is full
    assert linf_voronoi_many(sg, [v], pieces={v: own[:1]})[v] is full
    assert voronoi.voronoi_restricted(sg, v, own[:1]) is full
    fresh = linf_voronoi(ir.switching_graph("builtin:star-128", 15.0), v)
    assert full.edges.tobytes() == fresh.edges.tobytes()


def test_many_with_jobs_and_one_large_node(monkeypatch):
    """A build whose pieces cannot be shared out (one node) is made here, not refused."""
    monkeypatch.setattr(parallel, "_FORK_PIECES", 1)
    a = ir.switching_graph("builtin:star-40", 15)
    b = ir.switching_graph("builtin:star-40", 15)
    da = voronoi.linf_voronoi_many(a, [0])
    db = voronoi.linf_voronoi_many(b, [0], jobs=2)
    assert np.array_equal(da[0].edges, db[0].edges) and np.array_equal(da[0].sizes, db[0].sizes)
