import functools
import importlib.util
import math

import numpy as np
import pytest
from _hand_oracle import HandOracle, fc_pieces
from conftest import C_SHAPE
from oracle import force_closure, in_arcs, mask_components

import icr_regrasp as ir
from icr_regrasp.graph.base import PAIRS
from icr_regrasp.graph.labelled_edges import kept_axes
from icr_regrasp.grasp.pairs import pair_grasp_set
from icr_regrasp.hand.model import Hand
from icr_regrasp.planning.labelled import plan_labelled
from icr_regrasp.testing import hand_node_grasp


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


@pytest.mark.parametrize("objective", ["fewest", "robust"])
@pytest.mark.parametrize("hand", ["free", "full"])
def test_free_hand_plans_are_todays_exactly(objective, hand):
    P = ir.load_shape("builtin:star-40")
    sg0 = ir.switching_graph(P, 15)
    h = Hand.free() if hand == "free" else Hand({f: [(0.0, P.perimeter)] for f in (1, 2, 3)})
    sg = ir.switching_graph(P, 15, hand=h)
    s, g = ir.example_query(sg0)
    p0 = ir.plan_regrasp(sg0, s, g, objective=objective)
    for start in (s, {1: s[0], 2: s[1]}):
        p = ir.plan_regrasp(sg, start, g, objective=objective)
        assert p.steps == p0.steps and p.robustness == p0.robustness
        assert p.hand == h.bind(P).to_dict()
        assert ir.check_plan(P, 15, p).ok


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
                plan_labelled(sg, {1: s[0], 2: s[1]}, g)
            continue
        p = plan_labelled(sg, {1: s[0], 2: s[1]}, g)   # the labelled planner itself
        assert p.num_switches == p0.num_switches
        assert ir.check_plan(P, 15, p).ok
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


# ------------------------------------------------------------ exact oracle
_EXACT_CASES = [("star-40", 15, 0, 0.04), ("star-40", 15, 0, 0.0), ("gear-48", 20, 1, 0.04),
                ("gear-48", 20, 1, 0.0), ("blob-60", 15, 2, 0.04), ("blob-60", 15, 2, 0.0),
                ("star-40", 20, 3, 0.15), ("blob-60", 15, 6, 0.3),
                ("cshape", 25, 4, 0.04), ("cshape", 25, 4, 0.0)]   # with expansive pieces
_EXACT_IDS = [f"{n}-{a}-{s}-d{f}" for n, a, s, f in _EXACT_CASES]


@functools.lru_cache(maxsize=None)
def _exact(name, alpha, seed, d_frac):
    """The library's labelled graph and the exact oracle's, for one random hand."""
    P = ir.Polygon(C_SHAPE, name=name) if name == "cshape" else ir.load_shape(f"builtin:{name}")
    reach, d = _random_hand(np.random.default_rng(seed), P.perimeter, d_frac=max(d_frac, 0.01))
    d = d if d_frac > 0 else 0.0
    sg = ir.switching_graph(P, alpha, hand=Hand(reach, min_separation=d))
    return P, sg, HandOracle(P.vertices, alpha, reach, d)


def _assert_equal_graphs(P, sg, O):
    """The oracle's components are the library's nodes (a bijection, every fat piece of a
    component in its node, the same areas) and its switches the library's edges."""
    assert sg.hand.min_separation == O.d
    for po in O.pairs.values():       # the oracle's two routes to the components agree
        uc = po.union_components().tolist() if po.polys else []
        assert len(set(zip(po.comp.tolist(), uc))) == len(set(uc)) == po.num_components
    mapping, problems = O.match(sg)
    assert problems == []
    assert set(mapping) == set(O.graph.nodes)               # every component seen
    assert sorted(mapping.values()) == list(range(sg.num_nodes))   # one component per node
    for (pair, c), v in mapping.items():
        assert sg.graph.nodes[v]["pair"] == list(pair)
        po = O.pairs[pair]      # the same set: the same area
        area = sum(p.area for p, k in zip(po.polys, po.comp) if k == c)
        assert abs(area - sg.graph.nodes[v]["area"]) <= 1e-12 * P.perimeter ** 2
    want = {tuple(sorted((mapping[a], mapping[b]))) for a, b in O.graph.edges}
    got = {tuple(sorted(e)) for e in sg.graph.edges}
    assert got == want, (sorted(got - want), sorted(want - got))
    for a, b, data in O.graph.edges(data=True):
        assert sg.graph.edges[mapping[a], mapping[b]]["keep"] == data["keep"]


@pytest.mark.parametrize("name,alpha,seed,d_frac", _EXACT_CASES, ids=_EXACT_IDS)
def test_labelled_graph_equals_the_exact_oracle(name, alpha, seed, d_frac):
    """Nodes (a bijection, every piece of a component in its node) and edges, exactly."""
    P, sg, O = _exact(name, alpha, seed, d_frac)
    assert (O.d > 0) == (d_frac > 0)
    _assert_equal_graphs(P, sg, O)
    assert sg.num_edges > 0 and O.lps > 0


@pytest.mark.parametrize("name,alpha,seeds,d_frac", [("gear-48", 20, range(8), 0.3),
                                                     ("star-40", 15, range(6, 12), 0.04)])
def test_labelled_graph_equals_the_exact_oracle_for_many_hands(name, alpha, seeds, d_frac):
    """More hands, the graphs only (large separations make more edges marginal)."""
    P = ir.load_shape(f"builtin:{name}")
    fc = fc_pieces(P.vertices, alpha)      # the force-closure pieces once for all hands
    for seed in seeds:
        reach, d = _random_hand(np.random.default_rng(seed), P.perimeter, d_frac=d_frac)
        sg = ir.switching_graph(P, alpha, hand=Hand(reach, min_separation=d))
        _assert_equal_graphs(P, sg, HandOracle(P.vertices, alpha, reach, d, fc=fc))


@pytest.mark.parametrize("name,alpha,seed,d_frac", _EXACT_CASES, ids=_EXACT_IDS)
def test_fewest_switches_equal_a_bfs_over_the_exact_oracle(name, alpha, seed, d_frac):
    """Every query: the plan's switch count is the BFS distance in the oracle's graph
    (labelled goals, and unlabelled goals: the nearest of the six placements), and no
    plan exactly when the oracle has no route."""
    P, sg, O = _exact(name, alpha, seed, d_frac)
    rng = np.random.default_rng(100 + seed)
    routed = unrouted = 0
    for (sp, s), (gp, g) in _queries(sg, rng, 30):
        a = O.node_of(sp, *s)
        assert a is not None
        start = {sp[0]: float(s[0]), sp[1]: float(s[1])}
        labelled = O.node_of(gp, *g)
        assert labelled is not None
        anywhere = [v for p in PAIRS for uw in ((g[0], g[1]), (g[1], g[0]))
                    if (v := O.node_of(p, *uw)) is not None]
        for goal, targets in (({gp[0]: float(g[0]), gp[1]: float(g[1])}, [labelled]),
                              ((float(g[0]), float(g[1])), anywhere)):
            dist = [n for n in (O.switches(a, b) for b in targets) if n is not None]
            try:
                n = ir.plan_regrasp(sg, start, goal).num_switches
            except ir.NoRegraspSequence:
                n = None
            assert n == (min(dist) if dist else None), (start, goal, n, dist)
            routed += n is not None
            unrouted += n is None
    assert routed >= 20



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
            assert sg.node_at(pos[pair[0]], pos[pair[1]], pair=pair) == node
        diff = abs(x - y) % L
        assert min(diff, L - diff) >= d
        assert force_closure(P.vertices, pos[pa[0]], pos[pa[1]], 15)
        assert force_closure(P.vertices, pos[pb[0]], pos[pb[1]], 15)


def test_bad_pairs_and_hands():
    sg = ir.switching_graph("builtin:rectangle", 10, hand=Hand.free())
    with pytest.raises(ir.InvalidInputError, match="two different fingers"):
        sg.node_at(0.0, 1.0, pair=(1, 1))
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
    for _a, _b, dd in sg.graph.edges(data=True):
        c, x, y = dd["witness"]
        assert min(abs(x - y) % L, L - abs(x - y) % L) >= 0.3 * L
    assert math.isfinite(sg.timings["edges"])


# ------------------------------------------------------------------- plans
def _queries(sg, rng, k):
    """Random start/goal grasps: piece centres of random nodes, with their pairs."""
    out = []
    nodes = list(sg.graph.nodes)
    for q in range(k):
        a = int(rng.choice(nodes))
        # mostly within a's component (a route exists), sometimes anywhere
        b = int(rng.choice(sg.components[sg.component_of(a)] if q % 4 else nodes))
        pts = []
        for v in (a, b):
            S = sg.space_of(int(v))
            ks = sg.graph.nodes[int(v)]["pieces"]
            G = S.grasps
            k0 = ks[int(np.argmax(G.areas[ks]))]
            pts.append((S.pair, np.nanmean(G.vertices[k0, :G.counts[k0]], axis=0)))
        out.append(pts)
    return out


@pytest.mark.parametrize("name,alpha,seed", [("star-40", 15, 0), ("gear-48", 20, 1),
                                             ("blob-60", 15, 2)])
def test_random_queries_with_random_hands_pass_the_checker(name, alpha, seed):
    P = ir.load_shape(f"builtin:{name}")
    L = P.perimeter
    rng = np.random.default_rng(seed)
    reach, d = _random_hand(rng, L)
    hand = Hand(reach, min_separation=d)
    sg = ir.switching_graph(P, alpha, hand=hand)
    solved = 0
    for (sp, s), (gp, g) in _queries(sg, rng, 25):
        start = {sp[0]: float(s[0]), sp[1]: float(s[1])}
        for goal in ({gp[0]: float(g[0]), gp[1]: float(g[1])}, (float(g[0]), float(g[1]))):
            try:
                plan = ir.plan_regrasp(sg, start, goal)
            except ir.NoRegraspSequence as err:
                assert "component" in str(err) or "cannot" in str(err)
                continue
            solved += 1
            rep = ir.check_plan(P, alpha, plan, hand=hand)
            assert rep.ok, (start, goal, rep.problems)
            # the plan records the hand; the checker reads it from the file too
            again = ir.Plan.from_json(plan.to_json())
            assert again.to_dict()["format"] == "icr-regrasp-plan/2"
            assert ir.check_plan(P, alpha, again).ok
    assert solved >= 5


@pytest.mark.parametrize("name,alpha,seed", [("star-40", 15, 4), ("blob-60", 15, 5)])
def test_fewest_switches_equal_a_bfs_over_the_oracle(name, alpha, seed):
    import networkx as nx

    P = ir.load_shape(f"builtin:{name}")
    L = P.perimeter
    rng = np.random.default_rng(seed)
    reach, d = _random_hand(rng, L)
    sg = ir.switching_graph(P, alpha, hand=Hand(reach, min_separation=d))
    m = 500
    labels, c = _oracle(P, alpha, reach, d, m)
    og = nx.Graph()
    for p1, la, p2, lb in _oracle_edges(labels, c, L, d):
        og.add_edge((p1, la), (p2, lb))

    def label(pair, pt):
        i, j = (np.floor(np.mod(pt, L) / L * m - 0.3819660113 + 0.5).astype(int)) % m
        return (pair, int(labels[pair][i, j]))

    exact = HandOracle(P.vertices, alpha, reach, d)
    agree = total = 0
    for (sp, s), (gp, g) in _queries(sg, rng, 40):
        ls, lg = label(sp, s), label(gp, g)
        if ls[1] == 0 or lg[1] == 0:
            continue
        try:
            n_or = nx.shortest_path_length(og, ls, lg) if ls != lg else 0
        except (nx.NetworkXNoPath, nx.NodeNotFound):
            n_or = None
        try:
            plan = ir.plan_regrasp(sg, {sp[0]: s[0], sp[1]: s[1]}, {gp[0]: g[0], gp[1]: g[1]})
            n = plan.num_switches
        except ir.NoRegraspSequence:
            n = None
        total += 1
        agree += n == n_or
        if n_or is not None:   # a grid route is a real route: the plan never needs more
            assert n is not None and n <= n_or
        # the exact oracle (test_fewest_switches_equal_a_bfs_over_the_exact_oracle) agrees
        # with the plan on every query: where the grid does not, the grid is off
        assert n == exact.switches(exact.node_of(sp, *s), exact.node_of(gp, *g))
        if n != n_or:
            # fewer switches than the grid sees: through regions thinner than a grid cell
            # (switches at nearly the separation d, slivers at reach ends) — the plan is real
            assert ir.check_plan(P, alpha, plan, hand=sg.hand).ok
    assert total >= 10 and agree >= 0.4 * total, (agree, total)


def _one_switch_plan(name="star-40", alpha=15):
    P = ir.load_shape(f"builtin:{name}")
    sg = ir.switching_graph(P, alpha, hand=Hand.free())
    rng = np.random.default_rng(0)
    for (sp, s), (gp, g) in _queries(sg, rng, 200):
        try:
            plan = ir.plan_regrasp(sg, {sp[0]: s[0], sp[1]: s[1]}, {gp[0]: g[0], gp[1]: g[1]})
        except ir.NoRegraspSequence:
            continue
        if plan.num_switches >= 1:
            return P, plan
    raise AssertionError("no plan with a switch")


def test_checker_rejects_reach_and_separation_violations_naming_finger_and_step():
    P, plan = _one_switch_plan()
    L = P.perimeter
    assert ir.check_plan(P, 15, plan, hand=Hand.free()).ok
    k = next(i for i, st in enumerate(plan.steps) if st["kind"] == "switch")
    sw = plan.steps[k]
    # a hand whose placed finger cannot reach the switch point
    at = sw["at"]
    h = Hand({sw["place"]: [(np.mod(at + 0.01 * L, L), np.mod(at - 0.01 * L, L))]})
    rep = ir.check_plan(P, 15, plan, hand=h)
    assert not rep.ok
    assert any(p.startswith(f"steps[{k}] (switch") and f"finger {sw['place']} cannot reach" in p
               for p in rep.problems), rep.problems
    # a hand whose first align leaves a finger's reach in mid-path
    st0 = plan.steps[0]
    path = np.asarray(st0["path"])
    f = st0["fingers"][0]
    lo, hi = sorted((path[0, 0], path[-1, 0]))
    if hi - lo > 1e-6 * L:
        cut = 0.5 * (lo + hi)
        h = Hand({f: [(np.mod(path[0, 0] - 0.001 * L, L), np.mod(path[0, 0] + 0.001 * L, L))]})
        rep = ir.check_plan(P, 15, plan, hand=h)
        assert any(p.startswith("steps[0] (align") and f"finger {f}" in p for p in rep.problems), \
            (cut, rep.problems)
    # a separation the switch breaks: the three contacts at the switch
    pos = {}
    for st in plan.steps[:k]:
        if st["kind"] == "align":
            a, b = st["fingers"]
            pos[a], pos[b] = st["path"][-1]
    three = [pos[sw["keep"]], pos[sw["release"]], sw["at"]]
    dmin = min(min(abs(x - y) % L, L - abs(x - y) % L) for i, x in enumerate(three)
               for y in three[i + 1:])
    h = Hand(min_separation=min(dmin * 1.5 + 1e-3 * L, 0.33 * L))
    rep = ir.check_plan(P, 15, plan, hand=h)
    assert any("steps[" in p and "minimum separation" in p for p in rep.problems), rep.problems


def test_hand_plan_refusals_name_the_constraint():
    P = ir.load_shape("builtin:rectangle")       # [0, 2] x [0, 1], L = 6
    h = Hand({1: [(0.0, 1.0)], 3: [(3.0, 5.0)]})
    sg = ir.switching_graph(P, 10, hand=h)
    with pytest.raises(ir.NoRegraspSequence, match="finger 1 cannot reach 1.5"):
        ir.plan_regrasp(sg, {1: 1.5, 2: 3.5}, (1.2, 3.8))
    with pytest.raises(ir.NotForceClosure, match="not strictly force closure"):
        ir.plan_regrasp(sg, {1: 0.5, 2: 1.0}, (1.2, 3.8))
    with pytest.raises(ir.InvalidInputError, match="unknown finger"):
        ir.plan_regrasp(sg, {1: 0.5, 4: 4.5}, (1.2, 3.8))
    with pytest.raises(ir.InvalidInputError, match="two different fingers"):
        ir.plan_regrasp(sg, {1: 0.5}, (1.2, 3.8))
    with pytest.raises(ir.InvalidInputError, match="weight= goes with objective='fewest'"):
        ir.plan_regrasp(sg, {1: 0.5, 2: 4.5}, (0.6, 4.4), objective="robust", weight="w")
    # bottom-top grasps only; finger 1 on [0, 1], finger 3 on the top [3, 5]: a goal for 2 and 3
    # on the sides is force closure but unreachable through switches (different components)
    plan = ir.plan_regrasp(sg, {1: 0.5, 2: 4.5}, {1: 0.6, 3: 4.4})
    assert plan.num_switches == 1 and ir.check_plan(P, 10, plan).ok
    with pytest.raises(ir.NoRegraspSequence, match="no two fingers of this hand can hold it.*"
                                                   "finger 3 cannot reach 5.5"):
        ir.plan_regrasp(sg, {1: 0.5, 2: 4.5}, (2.5, 5.5))
    # free fingers: bottom-top and side grasps are never joined on a rectangle
    free = ir.switching_graph(P, 10, hand=Hand.free())
    with pytest.raises(ir.NoRegraspSequence, match="component"):
        ir.plan_regrasp(free, {1: 0.5, 2: 4.5}, (2.5, 5.5))        # answered by the free planner
    with pytest.raises(ir.NoRegraspSequence, match="component .* even free fingers cannot"):
        plan_labelled(free, {1: 0.5, 2: 4.5}, (2.5, 5.5))
    # the separation cuts the way: with d = 1.5 the switch of finger 2 to 3 near 4.5 is gone
    sep = ir.switching_graph(P, 10, hand=Hand({1: [(0.0, 1.0)], 3: [(3.0, 5.0)]},
                                              min_separation=1.5))
    with pytest.raises(ir.NoRegraspSequence, match="separation d = 1.5 cuts the way"):
        ir.plan_regrasp(sep, {1: 0.5, 2: 4.5}, {1: 0.8, 3: 4.2})


def test_planar_hand_plans_pass_the_kinematic_checker():
    P = ir.load_shape("builtin:star-128")
    kw = {"pose": (10.0, 20.0, 0.3), "bases": [(0, -130), (140, 90), (-150, 80)],
          "links": [(110, 90), (120, 60), (100, 100)],
          "joint_limits": [[(0, math.pi), (-2.6, 2.6)], None, [None, (0.2, 3.0)]]}
    hand = Hand.planar(P, resolution=256, min_separation=5.0, **kw)
    sg = ir.switching_graph(P, 20, hand=hand)
    rng = np.random.default_rng(5)
    solved = 0
    for (sp, s), (_gp, g) in _queries(sg, rng, 12):
        try:
            plan = ir.plan_regrasp(sg, {sp[0]: s[0], sp[1]: s[1]}, (g[0], g[1]))
        except ir.NoRegraspSequence:
            continue
        solved += 1
        rep = ir.check_plan(P, 20, plan, hand=hand)
        assert rep.ok, rep.problems
        # the recorded planar hand is rebuilt from the plan file by the checker
        assert plan.to_dict()["hand"]["kind"] == "planar"
    assert solved >= 3
    # a contact the kinematics cannot make is named by the checker
    st = plan.steps[0]
    f = st["fingers"][0]
    bad = next(x for x in np.linspace(0, P.perimeter, 400) if not hand.reaches(f, x)
               and hand.ik(f, x) is None)
    doc = plan.to_dict()
    doc["steps"][0]["path"][0][0] = float(bad)
    doc["start"][str(f)] = float(bad)
    rep = ir.check_plan(P, 20, doc)
    assert any(f"finger {f} cannot reach" in p and "no joint solution" in p for p in rep.problems)


# --------------------------------------------------------------------- CLI
def _cli(capsys, *argv):
    from icr_regrasp.cli import main

    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


HAND_JSON = ('{"format": "icr-regrasp-hand/1", "kind": "arcs", "reach": {"1": [[0, 300]], '
             '"2": [[150, 500]], "3": [[400, 120]]}, "min_separation": 20}')


def test_cli_hand_graph_plan_check(capsys, tmp_path):
    hand = tmp_path / "hand.json"
    hand.write_text(HAND_JSON)
    code, out, _ = _cli(capsys, "hand", "builtin:star-40", hand)
    assert code == 0 and "0.533  [0, 300]" in out and "[0, 120] [400, 563.092]" in out
    gj = tmp_path / "g.json"
    code, out, _ = _cli(capsys, "graph", "builtin:star-40", "--hand", hand, "--json", gj)
    assert code == 0 and "star-40" in out
    import json
    d = json.loads(gj.read_text())
    assert d["hand"]["min_separation"] == 20 and d["num_nodes"] == len(d["nodes"])
    pj = tmp_path / "plan.json"
    code, out, err = _cli(capsys, "plan", "builtin:star-40", "--hand", hand, "--start",
                          "1:5.931,2:398.2519", "--goal", "3:479.2741,2:417.2603", "--json", pj)
    assert code == 0, err
    assert "goal reached: finger 2 at 417.26, finger 3 at 479.274" in out
    assert json.loads(pj.read_text())["format"] == "icr-regrasp-plan/2"
    code, out, _ = _cli(capsys, "check", pj, "builtin:star-40")
    assert code == 0 and out.startswith("OK")
    # a hand whose finger 3 reaches less rejects the plan, naming the finger and the step
    small = tmp_path / "small.json"
    small.write_text(HAND_JSON.replace('"3": [[400, 120]]', '"3": [[500, 120]]'))
    code, out, _ = _cli(capsys, "check", pj, "builtin:star-40", "--hand", small)
    assert code == 1 and "finger 3 cannot reach" in out and "steps[1] (switch" in out


@pytest.mark.parametrize("text,message", [
    ("{", "not valid JSON"),
    ('{"format": "icr-regrasp-hand/1", "reach": {"4": []}}', "unknown finger '4'"),
    ('{"format": "icr-regrasp-hand/1", "min_separation": -1}', "min_separation must be >= 0"),
    ('{"format": "icr-regrasp-hand/1", "reach": {"1": [[0, 9999]]}}', "outside"),
    ('{"format": "hand/0"}', "format must be"),
])
@pytest.mark.parametrize("cmd", ["graph", "plan", "check", "hand", "margins", "animate"])
def test_cli_bad_hand_files_exit_2_with_one_line(capsys, tmp_path, text, message, cmd):
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    plan = tmp_path / "p.json"
    plan.write_text('{"format": "icr-regrasp-plan/1", "perimeter": 563.091562869343, '
                    '"half_angle_deg": 15, "objective": "fewest", "start": {"1": 1, "2": 2}, '
                    '"goal": {"u": 1, "w": 2}, "robustness": null, "steps": [{"kind": "align", '
                    '"fingers": [1, 2], "path": [[1, 2]]}]}')
    argv = {"graph": ["graph", "builtin:star-40", "--hand", bad],
            "plan": ["plan", "builtin:star-40", "--hand", bad, "--start", "1,2", "--goal", "3,4"],
            "check": ["check", plan, "builtin:star-40", "--hand", bad],
            "hand": ["hand", "builtin:star-40", bad],
            "margins": ["margins", "builtin:star-40", "--hand", bad],
            "animate": ["animate", plan, "builtin:star-40", "--hand", bad, "--out",
                        tmp_path / "a.gif"]}[cmd]
    if cmd == "animate":
        pytest.importorskip("matplotlib")
    code, out, err = _cli(capsys, *argv)
    assert code == 2 and message in err and err.count("\n") == 1, err
    assert err.startswith("icr-regrasp: error:")


def test_cli_refuses_what_hands_do_not_have_yet(capsys, tmp_path):
    code, _, err = _cli(capsys, "plan", "builtin:star-40", "--start", "1:5,3:6", "--goal", "1,2")
    assert code == 2 and "without --hand" in err
    code, _, err = _cli(capsys, "plan", "builtin:star-40", "--start", "1:5,2:9", "--goal", "1,2")
    assert code == 2 and "(u, w) = (5.0, 9.0) is not strictly force closure" in err


# ---------------------------------------------------------------- pictures
def test_storyboard_draws_the_hand(tmp_path):
    pytest.importorskip("matplotlib")
    from icr_regrasp.viz import plot_hand, plot_storyboard

    P = ir.load_shape("builtin:star-40")
    hand = Hand.planar(P, bases=[(0, -80), (80, 50), (-80, 50)], links=[(60, 50)] * 3,
                       min_separation=5)
    sg = ir.switching_graph(P, 15, hand=hand)
    comp = max(sg.components, key=len)
    q = [hand_node_grasp(sg, v) for v in (comp[0], comp[-1])]
    plan = ir.plan_regrasp(sg, q[0], q[1])
    fig = plot_storyboard(P, plan)
    gids = {ln.get_gid() for ax in fig.axes for ln in ax.lines}
    assert {"base 1", "base 2", "base 3", "reach 1"} <= gids
    assert any(g and g.startswith("links") for g in gids)
    fig = plot_hand(P, Hand({1: [(0.0, 100.0)]}))
    assert "reach 1" in {ln.get_gid() for ln in fig.axes[0].lines}
    free = plot_storyboard(P, ir.plan_regrasp(ir.switching_graph(P, 15), *ir.example_query(
        ir.switching_graph(P, 15))))                  # a free plan: no hand drawn
    assert not any((ln.get_gid() or "").startswith(("base", "reach"))
                   for ax in free.axes for ln in ax.lines)
    # every folded panel draws the links of the fingers its last step ends in
    from icr_regrasp.viz.plans import storyboard_figure
    _, ends = storyboard_figure(P, plan)
    for ax, contacts in zip(fig.axes, ends):
        drawn = {int(ln.get_gid().split()[1]) for ln in ax.lines
                 if (ln.get_gid() or "").startswith("links") and len(ln.get_xdata())}
        assert drawn <= set(contacts)


def test_cli_demo_with_a_hand(capsys, tmp_path):
    hand = tmp_path / "hand.json"
    hand.write_text('{"format": "icr-regrasp-hand/1", "kind": "planar", "pose": [0, 0, 0], '
                    '"bases": [[0, -80], [80, 50], [-80, 50]], '
                    '"links": [[60, 50], [60, 50], [60, 50]], "min_separation": 5}')
    code, out, err = _cli(capsys, "demo", "--shape", "builtin:star-40", "--half-angle", "15",
                          "--hand", hand, "--out-dir", tmp_path)
    assert code == 0, err
    assert "independent check: OK" in out and "with the hand" in out
    if importlib.util.find_spec("matplotlib") is not None:
        assert (tmp_path / "star-40-hand-storyboard.png").exists()


def test_weight_with_a_hand():
    P = ir.load_shape("builtin:star-40")
    L = P.perimeter
    hand = Hand({1: [(0.0, 0.7 * L)]}, min_separation=0.02 * L)
    sg = ir.switching_graph(P, 15, hand=hand)
    rng = np.random.default_rng(2)
    seen = 0
    for (sp, s), (_gp, g) in _queries(sg, rng, 30):
        start, goal = {sp[0]: s[0], sp[1]: s[1]}, (g[0], g[1])
        try:
            p1 = ir.plan_regrasp(sg, start, goal)
        except ir.NoRegraspSequence:
            continue
        # unit weights: the same count; forbidding switches that keep finger 3
        pw = ir.plan_regrasp(sg, start, goal, weight=lambda a, b, d: 1.0)
        assert pw.num_switches == p1.num_switches and pw.stats["cost"] == p1.num_switches
        try:
            p3 = ir.plan_regrasp(sg, start, goal, weight=lambda a, b, d: None if d["keep"] == 3
                                 else 1.0)
        except ir.NoRegraspSequence as err:
            assert "weight forbids" in str(err)
            continue
        assert all(st["keep"] != 3 for st in p3.steps if st["kind"] == "switch")
        assert p3.num_switches >= p1.num_switches and ir.check_plan(P, 15, p3).ok
        seen += 1
    assert seen >= 3
    with pytest.raises(ir.InvalidInputError, match="must be finite and >= 0"):
        ir.plan_regrasp(sg, start, goal, weight=lambda a, b, d: -1.0)


@pytest.mark.parametrize("name", ["star-40", "blob-60", "gear-48"])
def test_locate_is_force_closure_and_reach_and_separation(name):
    """Membership in G_fg equals the direct test on random grasps (some at vertices)."""
    P = ir.load_shape(f"builtin:{name}")
    L = P.perimeter
    rng = np.random.default_rng(1)
    reach, d = _random_hand(rng, L)
    sg = ir.switching_graph(P, 15, hand=Hand(reach, min_separation=d))
    U, W = rng.uniform(0, L, 100000), rng.uniform(0, L, 100000)
    U[:2000] = rng.choice(P.cumulative[:-1], 2000)
    fc = ir.is_force_closure(P, U, W, 15)
    diff = np.mod(np.abs(U - W), L)
    sep = np.minimum(diff, L - diff) >= d
    for f, g in PAIRS:
        truth = fc & in_arcs(reach[f], L, U) & in_arcs(reach[g], L, W) & sep
        np.testing.assert_array_equal(sg.spaces[(f, g)].grasps.locate(U, W) >= 0, truth)


def test_cli_graph_plot_with_a_hand_draws_each_pair(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    hand = tmp_path / "hand.json"
    hand.write_text(HAND_JSON)
    code, out, err = _cli(capsys, "graph", "builtin:star-40", "--hand", hand, "--plot",
                          tmp_path / "gs.png")
    assert code == 0, err
    for pair in ("12", "13", "23"):
        assert (tmp_path / f"gs-{pair}.png").exists()
    from icr_regrasp.viz import plot_pair_space
    sg = ir.switching_graph("builtin:star-40", 15, hand=Hand.from_file(hand, "builtin:star-40"))
    fig = plot_pair_space(sg, (1, 3))
    pieces = [c for c in fig.axes[0].collections if c.get_gid() == "pieces"][0]
    assert len(pieces.get_paths()) == sg.spaces[(1, 3)].grasps.num_pieces
    with pytest.raises(ir.InvalidInputError, match="pair must be one of"):
        plot_pair_space(sg, (3, 1))


# ------------------------------------------------- the batched build's parts, against plain code
def _cross_reference(V, cnt, axis, c):
    """Cross-sections of convex polygons, one polygon and one line at a time (plain Python)."""
    lo, hi = np.full(c.shape, np.nan), np.full(c.shape, np.nan)
    for k in range(len(V)):
        n = int(cnt[k])
        P = V[k, :n]
        for j, cc in enumerate(c[k]):
            ys = []
            for m in range(n):
                (xa, ya), (xb, yb) = (P[m, axis], P[m, 1 - axis]), (P[(m + 1) % n, axis],
                                                                     P[(m + 1) % n, 1 - axis])
                if xa == cc:
                    ys.append(ya)
                if xb != xa:
                    t = (cc - xa) / (xb - xa)
                    if 0 <= t <= 1:
                        ys.append(ya + t * (yb - ya))
            if ys:
                lo[k, j], hi[k, j] = min(ys), max(ys)
    return lo, hi


@pytest.mark.parametrize("name,alpha,d_frac", [("star-40", 15, 0.03), ("blob-60", 15, 0.05)])
def test_cross_sections_equal_plain_code_bit_for_bit(name, alpha, d_frac):
    from icr_regrasp.graph.labelled_edges import _cross

    P = ir.load_shape(f"builtin:{name}")
    rng = np.random.default_rng(3)
    reach, d = _random_hand(rng, P.perimeter, d_frac=d_frac)
    sg = ir.switching_graph(P, alpha, hand=Hand(reach, min_separation=d))
    G = sg.spaces[(1, 2)].grasps
    cnt = G.counts
    V = G.vertices[:, :int(cnt.max())]
    for axis in (0, 1):
        b = G.bounds
        span = b[:, [axis]] + (b[:, [2 + axis]] - b[:, [axis]]) * rng.random((len(V), 5))
        # the pieces' own vertex coordinates (lines through vertices, vertical edges) too
        c = np.concatenate([span, np.nan_to_num(V[:, :, axis], nan=b[0, axis])], axis=1)
        got = _cross(V, cnt, axis, c)
        want = _cross_reference(V, cnt, axis, c)
        for g, w in zip(got, want):
            np.testing.assert_array_equal(g, w)


def test_merged_overlaps_equal_merge_on_circle():
    from icr_regrasp.geometry.arcs import merge_on_circle
    from icr_regrasp.graph.labelled_edges import _merge_by_key

    rng = np.random.default_rng(7)
    L, eps = 10.0, 1e-9
    for _ in range(200):
        groups = int(rng.integers(1, 6))
        key, lo, hi = [], [], []
        for g in range(groups):
            for _ in range(int(rng.integers(1, 8))):
                a = float(rng.choice([0.0, rng.uniform(0, L), float(rng.integers(0, 10))]))
                b = min(L, a + float(rng.choice([rng.uniform(0, 3), 1.0, L - a])))
                if b - a > eps:
                    key.append(g)
                    lo.append(a)
                    hi.append(b)
        key, lo, hi = np.array(key), np.array(lo), np.array(hi)
        heads = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
        got = _merge_by_key(key, lo, hi, heads, L, eps)
        ends = np.r_[heads[1:], len(key)]
        want = [[list(a) for a in merge_on_circle(list(zip(lo[s:e].tolist(), hi[s:e].tolist())),
                                                  L, eps)] for s, e in zip(heads, ends)]
        assert got == want


@pytest.mark.parametrize("name,alpha,seed", [("star-40", 15, 1), ("gear-48", 20, 2)])
def test_edges_equal_switch_intervals_per_finger(name, alpha, seed):
    """The batched build against the public per-pair function, one finger at a time."""
    from icr_regrasp.geometry.arcs import merge_on_circle
    from icr_regrasp.graph.labelled_edges import _candidate_pairs, switch_intervals

    P = ir.load_shape(f"builtin:{name}")
    L = P.perimeter
    reach, d = _random_hand(np.random.default_rng(seed), L)
    sg = ir.switching_graph(P, alpha, hand=Hand(reach, min_separation=d))
    eps = sg.grasps.tolerance.length(L)
    want = {}
    for f in (1, 2, 3):
        (p1, ax1), (p2, ax2) = kept_axes(f)
        S1, S2 = sg.spaces[p1], sg.spaces[p2]
        A, B = _candidate_pairs(S1, ax1, S2, ax2, eps)
        lo, hi, wit = switch_intervals(S1.grasps, A, ax1, S2.grasps, B, ax2, d)
        for k in np.flatnonzero(~np.isnan(lo)):
            e = (int(S1.nodes.piece_node[A[k]] + S1.offset), int(S2.nodes.piece_node[B[k]] + S2.offset))
            want.setdefault(e, []).append((lo[k], hi[k], k, wit[k], int(A[k]), int(B[k])))
    assert {tuple(sorted(e)) for e in want} == {tuple(sorted(e)) for e in sg.graph.edges}
    for (a, b), rows in want.items():
        data = sg.graph.edges[a, b]
        assert data["overlap"] == [list(x) for x in merge_on_circle([r[:2] for r in rows], L, eps)]
        best = max(rows, key=lambda r: (r[1] - r[0], -r[2]))          # longest, first on ties
        assert data["witness"] == best[3].tolist() and data["witness_pieces"] == list(best[4:])
