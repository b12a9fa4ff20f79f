"""The L∞ Voronoi search with a hand: diagrams of clipped pieces, the separated switch, oracles."""

import math
from functools import lru_cache

import numpy as np
import pytest
from conftest import arc_hand as _arc_hand

import icr_regrasp as ir
from icr_regrasp.core.errors import InvalidInputError
from icr_regrasp.geometry.arcs import circular_distance
from icr_regrasp.graph.base import PAIRS
from icr_regrasp.hand.model import Hand
from icr_regrasp.margins import optimal_switch, switch_margins, voronoi_switch
from icr_regrasp.medial.along import max_min_along
from icr_regrasp.medial.voronoi import linf_voronoi
from icr_regrasp.testing import planar_hand

REL = 1e-9


# ------------------------------------------------------------------ hands
def arc_hand(L, seed, d_frac):
    """Random reach: one or two arcs per finger (some across the seam), separation d."""
    return _arc_hand(L, seed, d_frac, first=(0.35, 0.65), second=(0.7, 0.8), width=0.12)


planar = planar_hand       # three two-link fingers around the object (icr_regrasp.testing)


def make_hand(P, kind):
    L = P.perimeter
    if kind == "full":
        return Hand({f: [(0.0, L)] for f in (1, 2, 3)}, min_separation=0.0)
    if kind == "arcs-0":
        return arc_hand(L, 3, 0.0)
    if kind == "arcs-d":
        return arc_hand(L, 4, 0.04)
    if kind == "arcs-wide":
        return Hand({1: [(0.7 * L, 0.6 * L)], 2: [(0.5 * L, 0.3 * L)]}, min_separation=0.08 * L)
    if kind == "planar":
        return planar(P, 0.02)
    raise AssertionError(kind)


@lru_cache(maxsize=None)
def shape(spec):
    return ir.load_shape(spec)


@lru_cache(maxsize=None)
def hand_graph(spec, kind, alpha=15.0):
    P = shape(spec)
    return ir.switching_graph(P, alpha, hand=make_hand(P, kind))


@lru_cache(maxsize=None)
def margins(spec, kind):
    return switch_margins(hand_graph(spec, kind), method="voronoi")


def edge_info(hsg, a, b):
    k = hsg.graph.edges[a, b]["keep"]
    pa, pb = tuple(hsg.graph.nodes[a]["pair"]), tuple(hsg.graph.nodes[b]["pair"])
    return k, pa, pb, pa.index(k), pb.index(k)


def independent_value(hsg, r):
    """min(size_a, size_b, (|x − y|_circ − d) / 2) by the pair views, 0 if a centre is not in
    its node or the kept positions differ."""
    L = hsg.perimeter
    k, pa, pb, ia, ib = edge_info(hsg, r.a, r.b)
    va, vb = hsg.pair_view(pa), hsg.pair_view(pb)
    if hsg.node_at(*r.center_a, pair=pa) != r.a or hsg.node_at(*r.center_b, pair=pb) != r.b:
        return 0.0
    if circular_distance(r.center_a[ia], r.center_b[ib], L) > 1e-12 * L:
        return 0.0
    sep = 0.5 * (circular_distance(r.center_a[1 - ia], r.center_b[1 - ib], L)
                 - hsg.hand.min_separation)
    return min(va.icr(*r.center_a), vb.icr(*r.center_b), sep)


def _grid(arcs, L, n):
    """Points covering arcs (both ends included) with step at most (total length) / n."""
    arcs = [(lo, hi if hi >= lo else hi + L) for lo, hi in arcs]
    total = sum(hi - lo for lo, hi in arcs)
    h = max(total / n, 1e-12 * L)
    pts = [np.linspace(lo, hi, max(2, int(math.ceil((hi - lo) / h)) + 1)) for lo, hi in arcs]
    return np.mod(np.concatenate(pts), L), h


def sampled_switch(hsg, a, b, n=240):
    """An independent two-sided oracle: the best switch over grids of c, x and y.

    ``F(c, x, y) = min(size_a, size_b, σ)`` is 1-Lipschitz in the L∞ norm of
    ``(c, x, y)`` (sizes are L∞ distances to the complement of the node, and
    ``σ = (|x − y|_circ − d) / 2`` moves by at most ``max(|Δx|, |Δy|)``), so the grid's
    best ``G`` (every grid value is a feasible switch) satisfies
    ``t* − h/2 ≤ G ≤ t*`` with ``h`` the coarsest step.
    Returns ``(G, h)``.
    """
    L = hsg.perimeter
    d = hsg.hand.min_separation
    k, pa, pb, ia, ib = edge_info(hsg, a, b)
    na, nb = hsg.graph.nodes[a], hsg.graph.nodes[b]
    C, hc = _grid(hsg.graph.edges[a, b]["overlap"], L, n)
    X, hx = _grid(na["w_arcs"] if ia == 0 else na["u_arcs"], L, n)
    Y, hy = _grid(nb["w_arcs"] if ib == 0 else nb["u_arcs"], L, n)

    def sizes(pair, node, i, other):
        v = hsg.pair_view(pair)
        cc, oo = np.meshgrid(C, other, indexing="ij")
        u, w = (cc, oo) if i == 0 else (oo, cc)
        s = v.icr(u, w)
        return np.where(v.nodes_at(u, w) == node - hsg.spaces[pair].offset, s, 0.0)

    Sa, Sb = sizes(pa, a, ia, X), sizes(pb, b, ib, Y)
    sig = 0.5 * (circular_distance(X[:, None], Y[None, :], L) - d)
    best = 0.0
    for i in np.argsort(-np.minimum(Sa.max(1), Sb.max(1))):
        if min(Sa[i].max(), Sb[i].max()) <= best:
            break
        best = max(best, float(np.minimum(np.minimum(Sa[i][:, None], Sb[i][None, :]),
                                          sig).max()))
    return best, max(hc, hx, hy)


# ---------------------------------------------------- diagrams of pair views
@pytest.mark.parametrize("spec,kind", [("builtin:star-40", "arcs-d"), ("builtin:rectangle", "arcs-d"),
                                       ("builtin:regular-9", "planar"),
                                       ("builtin:gear-48", "arcs-wide")])
def test_pair_view_diagrams_agree_with_the_size_formula(spec, kind):
    hsg = hand_graph(spec, kind)
    L = hsg.perimeter
    checked = 0
    for pair in PAIRS:
        view = hsg.pair_view(pair)
        for v in range(view.num_nodes):
            vd = linf_voronoi(view, v)
            assert vd.num_edges > 0
            # size along every edge is the exact size formula (and the edge is in the node)
            lam = np.linspace(0.0, 1.0, 5)[None, :, None]
            pts = (vd.edges[:, :1] * (1 - lam) + vd.edges[:, 1:] * lam).reshape(-1, 2)
            sz = (vd.sizes[:, :1] * (1 - lam[..., 0]) + vd.sizes[:, 1:] * lam[..., 0]).ravel()
            u, w = np.mod(pts[:, 0], L), np.mod(pts[:, 1], L)
            inside = view.nodes_at(u, w) == v
            assert np.all(inside | (sz <= 1e-9 * L))
            assert np.abs(view.icr(u, w) - sz)[inside].max() <= 1e-12 * L
            # the envelope on lines u = c (w = c) is the sampled maximum of the size formula
            if v not in np.argsort(-view.nodes.areas)[:4]:
                continue
            for k in (0, 1):
                lo, hi = view.nodes.u_arcs[v][0] if k == 0 else view.nodes.w_arcs[v][0]
                hi = hi if hi > lo else hi + L
                cs = np.mod(np.linspace(lo, hi, 5)[1:-1], L)
                g, _ = vd.best_on_line(cs, "u" if k == 0 else "w")
                X = np.linspace(0.0, L, 6001)
                for c, gv in zip(cs, g):
                    Cc = np.full_like(X, c)
                    uu, ww = (Cc, X) if k == 0 else (X, Cc)
                    s = np.where(view.nodes_at(uu, ww) == v, view.icr(uu, ww), 0.0)
                    # size is 1-Lipschitz: the grid max is within half a step below the max
                    assert s.max() - 1e-9 * L <= gv <= s.max() + 0.5 * (X[1] - X[0]) + 1e-9 * L
                    checked += 1
    assert checked > 0


def test_diagrams_of_pair_views_with_several_pieces_per_cell():
    # finger 1 on two arcs of the rectangle's bottom edge: the reach boxes split free pieces,
    # so cells hold two pieces
    P = shape("builtin:rectangle")
    hsg = ir.switching_graph(P, 15, hand=Hand({1: [(0.1, 0.8), (1.0, 1.9)]},
                                              min_separation=0.05))
    view = hsg.pair_view((1, 2))
    G = view.grasps
    keys = G.cells[:, 0] * P.n + G.cells[:, 1]
    assert len(np.unique(keys)) < len(keys)
    for v in range(view.num_nodes):
        vd = linf_voronoi(view, v)
        e = vd.edges.reshape(-1, 2)
        inside = view.nodes_at(np.mod(e[:, 0], 6.0), np.mod(e[:, 1], 6.0)) == v
        s = vd.sizes.ravel()
        assert np.abs(view.icr(np.mod(e[inside, 0], 6.0), np.mod(e[inside, 1], 6.0))
                      - s[inside]).max() <= 1e-12 * 6.0


def test_max_min_along_against_dense_samples():
    hsg = hand_graph("builtin:star-40", "arcs-d")
    L = hsg.perimeter
    rng = np.random.default_rng(0)
    view = hsg.pair_view((1, 2))
    v = int(np.argmax(view.nodes.areas))
    vd = linf_voronoi(view, v)
    G = view.grasps
    pieces = view.nodes.node_pieces[v]
    S = 40
    # segments from points inside the node's pieces, in random directions
    k = rng.choice(pieces, S)
    cen = np.array([np.nanmean(G.vertices[q, :G.counts[q]], axis=0) for q in k])
    p0 = cen + rng.normal(0, 0.01 * L, (S, 2))
    p1 = cen + rng.normal(0, 0.01 * L, (S, 2))
    smax = vd.sizes.max()
    a0, a1 = rng.uniform(0, 1.5 * smax, S), rng.uniform(0, 1.5 * smax, S)
    val, tau, _ = max_min_along(view, vd, p0, p1, a0, a1)
    T = np.linspace(0.0, 1.0, 4001)
    for i in range(S):
        pts = p0[i] + T[:, None] * (p1[i] - p0[i])
        u, w = np.mod(pts[:, 0], L), np.mod(pts[:, 1], L)
        s = np.where(view.nodes_at(u, w) == v, view.icr(u, w), 0.0)
        f = np.minimum(a0[i] + T * (a1[i] - a0[i]), s)
        lip = abs(a1[i] - a0[i]) + np.abs(p1[i] - p0[i]).max()
        assert f.max() - 1e-9 * L <= val[i] <= f.max() + 0.5 * lip * (T[1] - T[0]) + 1e-9 * L
        if val[i] > 0:     # the returned τ attains it
            q = p0[i] + tau[i] * (p1[i] - p0[i])
            got = min(a0[i] + tau[i] * (a1[i] - a0[i]), view.icr(*np.mod(q, L)))
            assert abs(got - val[i]) <= 1e-12 * L
    # a floor above the best gives nothing
    val2, _, _ = max_min_along(view, vd, p0, p1, a0, a1, floor=float(val.max()))
    assert not val2.any()


# ------------------------------------------------------- the separated switch
@pytest.mark.parametrize("spec", ["builtin:star-40", "builtin:gear-48", "builtin:regular-9"])
def test_full_reach_without_separation_has_the_free_margins(spec):
    # with Hand(reach=full, d=0) an edge between copies of two different free nodes has the
    # free edge's margin: disjoint nodes' squares are disjoint, so the 2t is free
    hsg = hand_graph(spec, "full")
    free = ir.switching_graph(shape(spec), 15)
    L = hsg.perimeter
    G = hsg.grasps
    res = margins(spec, "full")
    compared = same = 0
    for (a, b, _ax), r in res.items():
        k, pa, pb, ia, ib = edge_info(hsg, a, b)
        pts = []
        for v, _pair in ((a, pa), (b, pb)):
            S = hsg.space_of(v)
            q = S.grasps.source[S.nodes.node_pieces[v - S.offset][0]]
            c = np.nanmean(G.vertices[q, :G.counts[q]], axis=0)
            pts.append(c)
        A = free.node_at(*pts[0])
        B = free.node_at(*(pts[1] if ia == ib else pts[1][::-1]))
        if A == B:
            same += 1
            continue
        fr = voronoi_switch(free, A, B, "u" if ia == 0 else "w")
        assert abs(r.value - fr.value) <= REL * L, (a, b, r.value, fr.value)
        assert r.status == "optimal"
        compared += 1
    assert compared > 10 and same > 0


SEP_CASES = [("builtin:star-40", "arcs-d"), ("builtin:star-40", "arcs-wide"),
             ("builtin:star-40", "planar"), ("builtin:star-40", "full"),
             ("builtin:rectangle", "arcs-d"), ("builtin:rectangle", "arcs-wide"),
             ("builtin:rectangle", "full"), ("builtin:regular-9", "arcs-d"),
             ("builtin:regular-9", "planar"), ("builtin:star-128", "arcs-wide"),
             ("builtin:star-128", "planar")]


@pytest.mark.parametrize("spec,kind", SEP_CASES)
def test_every_result_certifies_by_the_pair_views_and_the_separation(spec, kind):
    hsg = hand_graph(spec, kind)
    L = hsg.perimeter
    d = hsg.hand.min_separation
    res = margins(spec, kind)
    assert len(res) == hsg.num_edges > 0
    for (a, b, ax), r in res.items():
        k, pa, pb, ia, ib = edge_info(hsg, a, b)
        assert ax == ("u" if ia == 0 else "w") == r.axis
        assert r.status == "optimal", (a, b, r.status, r.stats)
        assert r.value > 0
        # exact, independent: the squares lie in their nodes and are separated by d + 2t
        assert abs(independent_value(hsg, r) - r.value) <= REL * L
        x, y = r.center_a[1 - ia], r.center_b[1 - ib]
        assert circular_distance(x, y, L) >= d + 2 * r.value - REL * L
        assert r.kept == pytest.approx(r.center_a[ia], abs=1e-12 * L)
        r_, p_ = next(f for f in pa if f != k), next(f for f in pb if f != k)
        assert r.stats["keep"] == k
        assert r.stats["fingers"] == {"keep": k, "release": r_, "place": p_}
        assert r.stats["axis_b"] == ("u" if ib == 0 else "w")
        assert r.stats["method"] == "voronoi"
        assert abs(r.stats["certified"] - r.value) <= REL * L


@pytest.mark.parametrize("spec,kind", SEP_CASES)
def test_the_value_is_the_sampled_optimum_within_its_resolution(spec, kind):
    hsg = hand_graph(spec, kind)
    L = hsg.perimeter
    res = margins(spec, kind)
    keys = sorted(res)
    # the edges where the separation binds first, then a spread of the others
    bind = [k for k in keys if res[k].stats.get("separation_binding")]
    rest = [k for k in keys if k not in bind]
    pick = bind[:3] + [rest[int(i)] for i in np.linspace(0, len(rest) - 1, 3).round()
                       if rest][:3]
    assert pick
    for key in dict.fromkeys(pick):
        r = res[key]
        G, h = sampled_switch(hsg, key[0], key[1])
        assert r.value >= G - REL * L, (key, r.value, G)
        assert r.value <= G + 0.5 * h + REL * L, (key, r.value, G, h)


def _eroded(hsg, v, t, k):
    """``{size > t}`` of node ``v`` (shapely, erosion by the boundary's squares) in the
    coordinates ``(kept, other)``: the node minus the hulls of its boundary segments'
    corners ± t, replicated by ±L (independent of the diagram)."""
    import shapely

    from icr_regrasp.geometry.torus import replicate
    from icr_regrasp.grasp.icr import node_boundary

    L = hsg.perimeter
    pair = tuple(hsg.graph.nodes[v]["pair"])
    view, lv = hsg.pair_view(pair), v - hsg.spaces[pair].offset
    segs = replicate(node_boundary(view, lv), L)
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * t
    pts = (segs[:, :, None, :] + corners[None, None]).reshape(len(segs), 8, 2)
    hulls = shapely.convex_hull(shapely.multipoints(pts))
    node = view.nodes.node_geometry(lv)
    hulls = hulls[shapely.intersects(hulls, node)]
    out = shapely.difference(node, shapely.union_all(hulls))
    return out if k == 0 else shapely.transform(out, lambda xy: xy[:, ::-1])


def _swept(geom, z0, z1):
    """``geom ⊕ ({0} × [z0, z1])``: the translate by z0 and every boundary edge swept."""
    import shapely

    parts = [shapely.affinity.translate(geom, 0.0, z0)]
    for poly in shapely.get_parts(geom):
        for ring in [poly.exterior, *poly.interiors]:
            c = np.asarray(ring.coords)
            a, b = c[:-1], c[1:]
            quads = np.stack([a + [0, z0], b + [0, z0], b + [0, z1], a + [0, z1]], axis=1)
            parts.extend(shapely.polygons(quads))
    return shapely.union_all(shapely.make_valid(np.array(parts, dtype=object)))


def erosion_margin(hsg, a, b):
    """The margin by bisection on t: some c has x in {size_a > t}, y in {size_b > t} and
    |x − y|_circ ≥ d + 2t iff {size_a > t} meets {size_b > t} swept along the other axis by
    the separated lifts ``x − y ∈ [D, L − D] ∪ [D − L, −D]`` (and moved by ±L along c)."""
    import shapely
    import shapely.affinity  # noqa: F401

    L = hsg.perimeter
    d = hsg.hand.min_separation
    _, _, _, ia, ib = edge_info(hsg, a, b)

    def feasible(t):
        D = d + 2 * t
        if D > L / 2:
            return False
        Ea, Eb = _eroded(hsg, a, t, ia), _eroded(hsg, b, t, ib)
        if Ea.is_empty or Eb.is_empty:
            return False
        for z0, z1 in ((D, L - D), (D - L, -D)):
            S = _swept(Eb, z0, z1)
            for sc in (-L, 0.0, L):
                if Ea.intersection(shapely.affinity.translate(S, sc, 0.0)).area > 0:
                    return True
        return False

    lo, hi = 0.0, L / 4
    while hi - lo > 1e-10 * L:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    return lo


@pytest.mark.parametrize("spec,kind", [("builtin:rectangle", "full"), ("builtin:rectangle", "arcs-d"),
                                       ("builtin:star-40", "arcs-wide"),
                                       ("builtin:regular-9", "planar")])
def test_the_value_is_the_erosion_optimum(spec, kind):
    # an exact oracle independent of the diagrams: shapely erosion and sweeps, bisection on t
    hsg = hand_graph(spec, kind)
    L = hsg.perimeter
    res = margins(spec, kind)
    keys = sorted(res)
    bind = [k for k in keys if res[k].stats.get("separation_binding")]
    rest = [k for k in keys if k not in bind]
    for key in (bind[:2] + rest[:1]):
        t = erosion_margin(hsg, key[0], key[1])
        assert abs(t - res[key].value) <= 1e-8 * L, (key, t, res[key].value)


def test_the_separation_binds_between_copies_of_one_free_node():
    # d = 0, full reach: the copies of one free node in two pairs must place the released
    # and the placed finger's squares apart, so their margin is below the free node's best
    spec = "builtin:rectangle"
    hsg = hand_graph(spec, "full")
    free = ir.switching_graph(shape(spec), 15)
    L = hsg.perimeter
    top = max(float(linf_voronoi(free, v).sizes.max()) for v in range(free.num_nodes))
    res = margins(spec, "full")
    bound = [r for r in res.values() if r.stats["separation_binding"]]
    assert bound
    for r in bound:
        k, pa, pb, ia, ib = edge_info(hsg, r.a, r.b)
        x, y = r.center_a[1 - ia], r.center_b[1 - ib]
        assert abs(circular_distance(x, y, L) - 2 * r.value) <= REL * L
        assert r.value < top


def test_voronoi_and_lp_agree_on_hand_edges():
    for spec, kind in [("builtin:star-40", "arcs-d"), ("builtin:regular-9", "planar"),
                       ("builtin:rectangle", "full"), ("builtin:star-128", "arcs-wide")]:
        hsg = hand_graph(spec, kind)
        L = hsg.perimeter
        vor = margins(spec, kind)
        lp = switch_margins(hsg, method="lp")
        assert vor.keys() == lp.keys()
        for key in lp:
            assert abs(vor[key].value - lp[key].value) <= REL * L, (spec, kind, key)


@pytest.mark.parametrize("spec,seed,d_frac", [("builtin:gear-48", 100, 0.0),
                                              ("builtin:gear-48", 102, 0.05),
                                              ("builtin:blob-60", 103, 0.1),
                                              ("builtin:regular-40", 101, 0.01)])
def test_voronoi_and_lp_agree_with_random_hands(spec, seed, d_frac):
    P = shape(spec)
    L = P.perimeter
    hsg = ir.switching_graph(P, 15, hand=arc_hand(L, seed, d_frac))
    vor = switch_margins(hsg, method="voronoi")
    lp = switch_margins(hsg, method="lp")
    assert vor.keys() == lp.keys() and len(lp) > 0
    for key in lp:
        assert vor[key].status == "optimal"
        assert abs(vor[key].value - lp[key].value) <= REL * L, (key, vor[key].value, lp[key].value)


# ------------------------------------------------------------------- the API
def test_voronoi_switch_and_optimal_switch_take_hand_edges():
    hsg = hand_graph("builtin:star-40", "arcs-d")
    a, b = next(iter(hsg.graph.edges()))
    k, pa, pb, ia, ib = edge_info(hsg, a, b)
    ax = "u" if ia == 0 else "w"
    r = voronoi_switch(hsg, a, b)
    assert r.axis == ax and r.status == "optimal"
    r2 = voronoi_switch(hsg, b, a)                   # the other way round: same margin
    assert abs(r2.value - r.value) <= REL * hsg.perimeter
    assert r2.stats["fingers"]["release"] == r.stats["fingers"]["place"]
    o = optimal_switch(hsg, a, b, method="voronoi")
    assert abs(o.value - r.value) <= REL * hsg.perimeter
    m = switch_margins(hsg, method="voronoi", edges=[(a, b)])
    assert list(m) == [(a, b, ax)]
    sq = r.squares()
    assert sq[0][1] == r.center_a[1 - ia] and sq[1][1] == r.center_b[1 - ib]


def test_bad_hand_edges_are_refused():
    hsg = hand_graph("builtin:star-40", "arcs-d")
    a, b = next(iter(hsg.graph.edges()))
    k, pa, pb, ia, ib = edge_info(hsg, a, b)
    wrong = "w" if ia == 0 else "u"
    with pytest.raises(InvalidInputError, match=rf"keeps finger {k}, which is"):
        voronoi_switch(hsg, a, b, wrong)
    with pytest.raises(InvalidInputError, match=r"axis must be 'u' or 'w', not 'x'"):
        voronoi_switch(hsg, a, b, "x")
    with pytest.raises(InvalidInputError, match=r"is not a switching edge"):
        voronoi_switch(hsg, a, a)
    with pytest.raises(InvalidInputError, match=r"nodes must be integers"):
        voronoi_switch(hsg, 1.5, b)
