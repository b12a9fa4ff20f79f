import math

import numpy as np
import pytest
from oracle import force_closure, in_arcs, mask_components

import icr_regrasp as ir
from icr_regrasp.hand import Hand
from icr_regrasp.handgraph import PAIRS, kept_axes, pair_grasp_set


def _random_hand(rng, L, *, d_frac=0.04):
    reach = {}
    for f in (1, 2, 3):
        arcs = []
        for _ in range(int(rng.integers(1, 3))):
            s = float(rng.uniform(0, L))
            arcs.append((s, float(np.mod(s + rng.uniform(0.3, 0.7) * L, L))))
        reach[f] = arcs
    return reach, float(rng.uniform(0.5, 1.0) * d_frac * L)


def _mirror(sg, v):
    """The node of the free graph holding the mirror of node v's first piece centre."""
    G = sg.grasps
    k = sg.nodes.node_pieces[v][0]
    c = np.nanmean(G.vertices[k, :G.counts[k]], axis=0)
    return sg.node_at(c[1], c[0])


# ------------------------------------------------------------- free hands
@pytest.mark.parametrize("name,alpha", [("star-40", 15), ("gear-48", 20), ("blob-60", 15)])
@pytest.mark.parametrize("hand", ["free", "full"])
def test_free_hand_reproduces_the_graph_once_per_pair(name, alpha, hand):
    P = ir.load_shape(f"builtin:{name}")
    sg0 = ir.switching_graph(P, alpha)
    h = Hand.free() if hand == "free" else Hand({f: [(0.0, P.perimeter)] for f in (1, 2, 3)},
                                                min_separation=0)
    sg = ir.switching_graph(P, alpha, hand=h)
    assert sg.num_nodes == 3 * sg0.num_nodes
    for pair in PAIRS:
        S = sg.spaces[pair]
        G = S.grasps
        # every piece kept, unclipped, bit for bit
        np.testing.assert_array_equal(G.source, np.arange(sg0.grasps.num_pieces))
        np.testing.assert_array_equal(np.nan_to_num(G.local[:, :8]), np.nan_to_num(sg0.grasps.local))
        np.testing.assert_array_equal(S.nodes.piece_node, sg0.nodes.piece_node)
        for v in range(sg0.num_nodes):
            d = sg.graph.nodes[S.offset + v]
            assert d["pair"] == list(pair) and d["pieces"] == sg0.graph.nodes[v]["pieces"]
            assert d["u_arcs"] == sg0.graph.nodes[v]["u_arcs"]
    # edges: keep f joins node a of one pair and b of the other iff f's projections overlap
    m = sg0.num_nodes
    mirror = [_mirror(sg0, v) for v in range(m)]
    expect = set()
    for f in (1, 2, 3):
        (p1, ax1), (p2, ax2) = kept_axes(f)
        o1, o2 = sg.spaces[p1].offset, sg.spaces[p2].offset
        for a in range(m):
            for b in range(m):
                # node b of pair p2 seen with f on axis ax1: b itself or its mirror
                bb = b if ax1 == ax2 else mirror[b]
                ax = "u" if ax1 == 0 else "w"
                if a == bb or (sg0.graph.has_edge(a, bb) and ax in sg0.graph.edges[a, bb]["axes"]):
                    expect.add((o1 + a, o2 + b))
    got = {(min(a, b), max(a, b)) for a, b in sg.graph.edges()}
    assert got == expect


def test_free_hand_fewest_counts_equal_todays():
    P = ir.load_shape("builtin:star-40")
    sg0 = ir.switching_graph(P, 15)
    sg = ir.switching_graph(P, 15, hand=Hand.free())
    rng = np.random.default_rng(3)
    from icr_regrasp.planning.routes import routes
    R = routes(sg0)
    done = 0
    for _ in range(60):
        a, b = rng.integers(0, sg0.num_nodes, 2)
        s, g = R.best_point(int(a)), R.best_point(int(b))
        try:
            p0 = ir.plan_regrasp(sg0, s, g)
        except ir.NoRegraspSequence:
            with pytest.raises(ir.NoRegraspSequence):
                ir.plan_regrasp(sg, {1: s[0], 2: s[1]}, g)
            continue
        p = ir.plan_regrasp(sg, {1: s[0], 2: s[1]}, g)
        assert p.num_switches == p0.num_switches
        done += 1
    assert done >= 10


# ------------------------------------------------------------------ oracle
def _oracle(P, alpha, reach, d, m):
    """Per pair: grid labels of FC + reach + separation (independent code), and cell centres."""
    L = P.perimeter
    c = (np.arange(m) + 0.3819660113) * L / m
    U, W = np.meshgrid(c, c, indexing="ij")
    fc = force_closure(P.vertices, U, W, alpha)
    diff = np.mod(np.abs(U - W), L)
    sep = np.minimum(diff, L - diff) >= d
    out = {}
    for f, g in PAIRS:
        ok = fc & sep & in_arcs(reach[f], L, U) & in_arcs(reach[g], L, W)
        out[(f, g)] = mask_components(ok)
    return out, c


def _oracle_edges(labels, c, L, d):
    """Grid edges: keep f at a grid column; the other fingers on cells of each component."""
    edges = set()
    for f in (1, 2, 3):
        (p1, ax1), (p2, ax2) = kept_axes(f)
        A = labels[p1] if ax1 == 0 else labels[p1].T     # rows: f's position
        B = labels[p2] if ax2 == 0 else labels[p2].T
        for i in range(len(c)):
            xa, xb = np.flatnonzero(A[i]), np.flatnonzero(B[i])
            if not len(xa) or not len(xb):
                continue
            diff = np.mod(np.abs(c[xa][:, None] - c[xb][None, :]), L)
            ok = np.minimum(diff, L - diff) >= d
            ia, ib = np.nonzero(ok)
            for la, lb in set(zip(A[i, xa[ia]].tolist(), B[i, xb[ib]].tolist())):
                edges.add((p1, la, p2, lb))
    return edges


@pytest.mark.parametrize("name,alpha,seed", [("star-40", 15, 0), ("gear-48", 20, 1),
                                             ("blob-60", 15, 2), ("star-40", 20, 3)])
def test_labelled_graph_agrees_with_the_grid_oracle(name, alpha, seed):
    P = ir.load_shape(f"builtin:{name}")
    L = P.perimeter
    rng = np.random.default_rng(seed)
    reach, d = _random_hand(rng, L)
    sg = ir.switching_graph(P, alpha, hand=Hand(reach, min_separation=d))
    m = 500
    labels, c = _oracle(P, alpha, reach, d, m)
    U, W = np.meshgrid(c, c, indexing="ij")
    node_of = {}
    for pair in PAIRS:
        S = sg.spaces[pair]
        nodes = S.nodes_at(U, W)
        lab = labels[pair]
        inside = lab > 0
        # membership agrees except within a cell of the boundary (sampling)
        bad = (nodes >= 0) != inside
        assert bad.sum() <= 0.002 * m * m, (pair, bad.sum())
        both = inside & (nodes >= 0)
        for la, nd in set(zip(lab[both].tolist(), nodes[both].tolist())):
            node_of.setdefault((pair, la), set()).add(nd)
    # a fat grid component lies in one node
    for (pair, la), nds in node_of.items():
        if (labels[pair] == la).sum() > 50:
            assert len(nds) == 1, (pair, la, nds)
    # every grid edge between fat components is an edge of the graph
    grid_edges = _oracle_edges(labels, c, L, d)
    got = {(min(a, b), max(a, b)) for a, b in sg.graph.edges()}
    sizes = {k: (labels[k[0]] == k[1]).sum() for k in node_of}
    for p1, la, p2, lb in grid_edges:
        if sizes.get((p1, la), 0) > 50 and sizes.get((p2, lb), 0) > 50:
            (a,), (b,) = node_of[(p1, la)], node_of[(p2, lb)]
            assert (min(a, b), max(a, b)) in got, (p1, la, p2, lb)
    # every graph edge with a fat witness region is seen on the grid
    mapped = set()
    for p1, la, p2, lb in grid_edges:
        for a in node_of.get((p1, la), ()):
            for b in node_of.get((p2, lb), ()):
                mapped.add((min(a, b), max(a, b)))
    h = L / m
    fat = {nd for k, nds in node_of.items() if sizes[k] > 50 for nd in nds}
    for a, b, dd in sg.graph.edges(data=True):
        if a in fat and b in fat and sum(hi - lo for lo, hi in dd["overlap"]) > 6 * h:
            assert (a, b) in mapped, (a, b, dd)


def test_clipped_pieces_obey_reach_and_separation():
    P = ir.load_shape("builtin:blob-60")
    L = P.perimeter
    rng = np.random.default_rng(7)
    reach, d = _random_hand(rng, L, d_frac=0.1)
    h = Hand(reach, min_separation=d, perimeter=L)
    G = ir.grasp_set(P, 15)
    for f, g in PAIRS:
        PG = pair_grasp_set(G, h, f, g)
        V = PG.vertices
        ok = ~np.isnan(V[..., 0])
        u, w = V[..., 0][ok], V[..., 1][ok]
        eps = 1e-9 * L
        assert np.all(in_arcs(reach[f], L, u) | (np.abs(np.mod(u, L)) < eps))
        assert np.all(in_arcs(reach[g], L, w) | (np.abs(np.mod(w, L)) < eps))
        diff = np.mod(np.abs(u - w), L)
        assert np.all(np.minimum(diff, L - diff) >= d - eps)
        # the clipped area equals the sampled area of G_fg (within sampling error)
        assert PG.areas.sum() <= G.areas.sum() + eps


def test_witnesses_are_valid_switches():
    P = ir.load_shape("builtin:star-40")
    L = P.perimeter
    rng = np.random.default_rng(11)
    reach, d = _random_hand(rng, L)
    sg = ir.switching_graph(P, 15, hand=Hand(reach, min_separation=d))
    assert sg.num_edges > 0
    for a, b, dd in sg.graph.edges(data=True):
        c, x, y = dd["witness"]
        f = dd["keep"]
        pa, pb = dd["fingers"][a], dd["fingers"][b]
        g, hh = [q for q in pa if q != f][0], [q for q in pb if q != f][0]
        pos = {f: c, g: x, hh: y}
        for pair, node in ((pa, a), (pb, b)):
            assert sg.node_at(pair, pos[pair[0]], pos[pair[1]]) == node
        diff = abs(x - y) % L
        assert min(diff, L - diff) >= d
        assert force_closure(P.vertices, pos[pa[0]], pos[pa[1]], 15)
        assert force_closure(P.vertices, pos[pb[0]], pos[pb[1]], 15)


def test_bad_pairs_and_hands():
    sg = ir.switching_graph("builtin:rectangle", 10, hand=Hand.free())
    with pytest.raises(ir.InvalidInputError, match="two different fingers"):
        sg.node_at((1, 1), 0.0, 1.0)
    with pytest.raises(ir.InvalidInputError, match="hand must be a Hand"):
        ir.switching_graph("builtin:rectangle", 10, hand={"1": []})
    with pytest.raises(ir.InvalidInputError, match="min_separation must be <"):
        ir.switching_graph("builtin:rectangle", 10, hand=Hand(min_separation=2.5))


def test_separation_splits_and_removes_nodes():
    P = ir.load_shape("builtin:star-40")
    L = P.perimeter
    n0 = ir.switching_graph(P, 15, hand=Hand.free()).num_nodes
    sg = ir.switching_graph(P, 15, hand=Hand(min_separation=0.3 * L))
    assert sg.num_nodes != n0
    for a, b, dd in sg.graph.edges(data=True):
        c, x, y = dd["witness"]
        assert min(abs(x - y) % L, L - abs(x - y) % L) >= 0.3 * L
    assert math.isfinite(sg.timings["edges"])
