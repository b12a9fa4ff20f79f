"""Switch margins with a hand: the LPs on the clipped pieces, certified, against oracles."""

import json
import warnings

import networkx as nx
import numpy as np
import pytest
from conftest import arc_hand

import icr_regrasp as ir
from icr_regrasp.core.errors import InvalidInputError
from icr_regrasp.geometry.arcs import circular_distance
from icr_regrasp.hand.model import Hand
from icr_regrasp.margins import optimal_switch, switch_margins
from icr_regrasp.margins.handlp import reach_groups, separation_rows
from icr_regrasp.margins.result import certified_sizes, certify
from icr_regrasp.margins.store import cache_key
from icr_regrasp.medial.clearance import path_clearance
from icr_regrasp.testing import hand_node_grasp, planar_hand

REL = 1e-9


planar = planar_hand       # three two-link fingers around the object (icr_regrasp.testing)


SHAPES = ["builtin:star-40", "builtin:rectangle", "builtin:regular-9", "builtin:star-128"]


@pytest.fixture(scope="module")
def polys():
    return {s: ir.load_shape(s) for s in SHAPES}


def hands_for(P):
    L = P.perimeter
    return {"arcs-0": arc_hand(L, 1, 0.0), "arcs-d": arc_hand(L, 2, 0.03),
            "arcs-seam": Hand({1: [(0.8 * L, 0.5 * L)], 2: [(0.6 * L, 0.2 * L)]},
                              min_separation=0.05 * L),
            "planar": planar(P, 0.02)}


@pytest.fixture(scope="module")
def solved(polys):
    """{(shape, hand name): (hsg, CLARABEL results, LINPROG results)}."""
    out = {}
    for s, P in polys.items():
        for name, h in hands_for(P).items():
            hsg = ir.switching_graph(P, 15, hand=h)
            with warnings.catch_warnings():
                warnings.simplefilter("error")            # no certification warning
                a = switch_margins(hsg)
                b = switch_margins(hsg, solver="LINPROG")
            out[(s, name)] = (hsg, a, b)
    return out


# ------------------------------------------------------------ the free hand
def _free_node(hsg, sg, v, swap):
    """The free node holding node v's first piece (its mirror image when ``swap``)."""
    S = hsg.space_of(v)
    k = S.nodes.node_pieces[v - S.offset][0]
    c = np.nanmean(S.grasps.vertices[k, :S.grasps.counts[k]], axis=0)
    u, w = (c[1], c[0]) if swap else (c[0], c[1])
    return sg.node_at(u, w)


@pytest.mark.parametrize("shape,share", [("builtin:star-40", 0.5), ("builtin:gear-48", 0.5),
                                         ("builtin:rectangle", 0.0)])   # copies of one node only
def test_full_reach_without_separation_gives_the_free_margins(shape, share):
    P = ir.load_shape(shape)
    L = P.perimeter
    sg = ir.switching_graph(P, 15)
    free = switch_margins(sg)
    hsg = ir.switching_graph(P, 15, hand=Hand({f: [(0.0, L)] for f in (1, 2, 3)}))
    res = switch_margins(hsg)
    compared = 0
    for (a, b, ax), r in res.items():
        axb = r.stats["axis_b"]
        fa = _free_node(hsg, sg, a, False)
        # b's kept coordinate must be on a's axis in the free graph: mirror b if it is not
        fb = _free_node(hsg, sg, b, axb != ax)
        if fa == fb:
            continue                 # two copies of one free node: no free edge
        f = free.get((fa, fb, ax)) or free.get((fb, fa, ax))
        assert f is not None, (a, b, ax)
        assert r.status == f.status == "optimal"
        assert abs(r.value - f.value) <= REL * L, (a, b, ax, r.value, f.value)
        compared += 1
    assert compared >= share * len(res)


# ------------------------------------------------------------ certification
@pytest.mark.parametrize("shape", SHAPES)
def test_every_hand_margin_is_certified_and_the_solvers_agree(shape, solved):
    for (s, name), (hsg, a, b) in solved.items():
        if s != shape:
            continue
        L = hsg.perimeter
        assert set(a) == {(x, y, hsg.edge_axes(x, y)[0]) for x, y in hsg.graph.edges()}
        for key, r in a.items():
            assert r.status in ("optimal", "infeasible"), (name, key, r.status)
            if r.status == "infeasible":
                continue
            assert r.value > 0 and abs(r.value - r.stats["certified"]) <= REL * L
            assert r.value <= r.stats["upper"] + REL * L
            assert abs(b[key].value - r.value) <= REL * L, (name, key)
            cert = certified_sizes(hsg, [r.a], [r.b], [r.center_a], [r.center_b])[0]
            assert cert == pytest.approx(r.value, abs=REL * L)


def _sampled_lower_bound(hsg, a, b, n_c=32, n_xy=240):
    """max over sampled (c, x, y) of min(size_a, size_b, (|x − y|_circ − d) / 2)."""
    L = hsg.perimeter
    d = hsg.hand.min_separation
    e = hsg.graph.edges[a, b]
    k = e["keep"]
    pa, pb = tuple(hsg.graph.nodes[a]["pair"]), tuple(hsg.graph.nodes[b]["pair"])
    cs = np.concatenate([np.linspace(s, t, n_c + 2)[1:-1] for s, t in e["overlap"]]) % L
    best = 0.0
    sizes, grids = [], []
    for v, pair in ((a, pa), (b, pb)):
        view = hsg.pair_view(pair)
        # the other finger on a fine grid over the node's arcs of that finger
        arcs = hsg.graph.nodes[v]["w_arcs" if pair.index(k) == 0 else "u_arcs"]
        span = sum(t - s for s, t in arcs)
        xs = np.concatenate([np.linspace(s, t, max(3, int(n_xy * (t - s) / span)))
                             for s, t in arcs]) % L
        grids.append(xs)
        C, X = np.meshgrid(cs, xs, indexing="ij")
        u, w = (C, X) if pair.index(k) == 0 else (X, C)
        sz = view.icr(u.ravel(), w.ravel()).reshape(C.shape)
        inside = view.nodes_at(u.ravel(), w.ravel()).reshape(C.shape) == v - hsg.spaces[pair].offset
        sizes.append(np.where(inside, sz, 0.0))
    sep = 0.5 * (circular_distance(grids[0][:, None], grids[1][None, :], L) - d)
    for i in range(len(cs)):
        m = np.minimum(np.minimum(sizes[0][i][:, None], sizes[1][i][None, :]), sep)
        best = max(best, float(m.max()))
    return best


@pytest.mark.parametrize("shape", ["builtin:star-40", "builtin:rectangle", "builtin:regular-9"])
def test_hand_margins_are_at_least_a_sampled_lower_bound(shape, solved):
    rng = np.random.default_rng(7)
    for (s, name), (hsg, res, _) in solved.items():
        if s != shape:
            continue
        L = hsg.perimeter
        keys = list(res)
        for i in rng.choice(len(keys), size=min(6, len(keys)), replace=False):
            r = res[keys[i]]
            lb = _sampled_lower_bound(hsg, r.a, r.b)
            value = 0.0 if r.status == "infeasible" else r.value
            assert lb <= value + REL * L, (name, keys[i], lb, value)
            if r.status != "infeasible":
                assert lb <= r.stats["upper"] + REL * L
                # and close to it: the grids come within a few percent of the optimum
                assert lb > 0.85 * value, (name, keys[i], lb, value)


def test_squares_and_fingers_of_a_hand_result(solved):
    hsg, res, _ = solved[("builtin:star-40", "arcs-d")]
    L = hsg.perimeter
    d = hsg.hand.min_separation
    for r in res.values():
        if r.status == "infeasible":
            continue
        fing = r.stats["fingers"]
        e = hsg.graph.edges[r.a, r.b]
        assert fing["keep"] == e["keep"] == r.stats["keep"]
        assert {fing["keep"], fing["release"]} == set(hsg.graph.nodes[r.a]["pair"])
        assert {fing["keep"], fing["place"]} == set(hsg.graph.nodes[r.b]["pair"])
        (c, x, t), (c2, y, t2) = r.squares()
        assert c == c2 == r.kept and t == t2 == r.value
        assert circular_distance(x, y, L) >= d + 2 * t - REL * L
        ia = hsg.graph.nodes[r.a]["pair"].index(fing["keep"])
        assert r.center_a[ia] == pytest.approx(c) and r.center_a[1 - ia] == pytest.approx(x)


def test_certification_of_hand_results_catches_bad_squares(solved):
    hsg, res, _ = solved[("builtin:star-40", "arcs-d")]
    r = next(r for r in res.values() if r.status == "optimal")
    bad = ir.SwitchResult(r.a, r.b, r.axis, r.value * 1.5, r.kept, r.center_a, r.center_b,
                          "optimal", dict(r.stats))
    with pytest.warns(RuntimeWarning, match=r"differs from the solver's value"):
        certify(hsg, bad)
    assert bad.status == "optimal_inaccurate" and bad.value == pytest.approx(r.value)
    # a method's result without the fingers gets them from certify (squares in b's order)
    rb = next(x for x in res.values() if x.status == "optimal" and x.stats["axis_b"] != x.axis)
    bare = ir.SwitchResult(rb.a, rb.b, rb.axis, rb.value, rb.kept, rb.center_a, rb.center_b)
    certify(hsg, [bare])
    assert bare.stats["fingers"] == rb.stats["fingers"] and bare.squares() == rb.squares()
    # a centre outside its node, and a pair of nodes that is no edge, certify as 0
    assert certified_sizes(hsg, [r.a], [r.b], [(np.nan, 0.0)], [r.center_b])[0] == 0.0
    other = next(v for v in hsg.graph.nodes if not hsg.graph.has_edge(r.a, v) and v != r.a)
    assert certified_sizes(hsg, [r.a], [other], [r.center_a], [r.center_b])[0] == 0.0
    # the kept finger must be at the same place in both squares
    moved = list(r.center_b)
    ib = hsg.graph.nodes[r.b]["pair"].index(r.stats["keep"])
    moved[ib] += 0.01 * hsg.perimeter
    assert certified_sizes(hsg, [r.a], [r.b], [r.center_a], [moved])[0] == 0.0


# ------------------------------------------------------------ the pieces
def test_reach_groups_join_the_seam_and_separation_rows():
    assert reach_groups(np.array([[0.0, 2.0], [5.0, 10.0]]), 10.0).tolist() == [0, 0]
    assert reach_groups(np.array([[1.0, 2.0], [5.0, 10.0]]), 10.0).tolist() == [0, 1]
    assert reach_groups(np.zeros((0, 2)), 10.0).tolist() == []
    rows = separation_rows(1.0, 10.0)
    assert len(rows) == 4
    z = np.array([0.0, 7.0, 2.0, 1.0])     # x − y = 5 = d + 2t + 2: lift 0 holds
    assert [bool(np.all(G @ z <= h)) for G, h in rows] == [False, False, True, False]


@pytest.mark.parametrize("d_frac", [0.0, 0.04])
def test_margins_do_not_depend_on_where_the_seam_is(d_frac):
    """Re-indexing the polygon moves the seam: reach arcs that wrap across it in one
    version do not in the other, and the margins are the same."""
    P = ir.load_shape("builtin:star-40")
    L = P.perimeter
    m = 7
    Q = ir.Polygon(np.roll(P.vertices, -m, axis=0), name="star-40-rolled")
    shift = float(P.cumulative[m])
    base = {1: [(0.55 * L, 0.3 * L)], 2: [(0.1 * L, 0.75 * L)], 3: [(0.4 * L, 0.05 * L)]}

    def moved(arcs):
        return [((a - shift) % L, (b - shift) % L) for a, b in arcs]

    assert any(b < a for arcs in base.values() for a, b in arcs)            # wraps in P
    assert any(b < a for arcs in map(moved, base.values()) for a, b in arcs)  # and in Q
    vals = []
    for poly, reach in ((P, base), (Q, {f: moved(a) for f, a in base.items()})):
        hsg = ir.switching_graph(poly, 15, hand=Hand(reach, min_separation=d_frac * L))
        res = switch_margins(hsg)
        assert all(r.status in ("optimal", "infeasible") for r in res.values())
        vals.append(np.sort([r.value for r in res.values() if r.status == "optimal"]))
    assert len(vals[0]) == len(vals[1]) > 0
    assert np.max(np.abs(vals[0] - vals[1])) <= 1e-8 * L


# ------------------------------------------------------------ API and errors
def test_optimal_switch_on_a_hand_graph_and_errors(solved):
    hsg, res, _ = solved[("builtin:star-40", "planar")]
    a, b = next(iter(hsg.graph.edges()))
    r = optimal_switch(hsg, a, b)
    assert r.axis == hsg.edge_axes(a, b)[0] and r.value == pytest.approx(res[(a, b, r.axis)].value)
    other = "w" if r.axis == "u" else "u"
    assert optimal_switch(hsg, a, b, axis=other).status == "infeasible"
    assert switch_margins(hsg, edges=[(a, b)]).keys() == {(a, b, r.axis)}
    with pytest.raises(InvalidInputError, match=r"is not a switching edge"):
        optimal_switch(hsg, a, a)
    with pytest.raises(InvalidInputError, match=r"method must be one of"):
        switch_margins(hsg, method="simplex")
    with pytest.raises(InvalidInputError, match=r"solver must be a cvxpy solver name"):
        switch_margins(hsg, solver="")


def test_voronoi_method_dispatches_the_hand_graph(monkeypatch, solved):
    hsg, res, _ = solved[("builtin:star-40", "planar")]
    seen = {}

    def fake(sg, items):
        seen["sg"], seen["items"] = sg, list(items)
        return {}

    monkeypatch.setattr(ir.margins, "voronoi_margins", fake)
    switch_margins(hsg, method="voronoi")
    assert seen["sg"] is hsg and seen["items"] == list(res)


def test_cache_and_jobs_for_hand_margins(tmp_path, solved):
    hsg, res, _ = solved[("builtin:star-40", "arcs-d")]
    k1 = cache_key(hsg, "lp", "CLARABEL", {})
    other = ir.switching_graph(hsg.polygon, 15, hand=Hand.free())
    assert "hand" in k1 and k1["hand"] != cache_key(other, "lp", "CLARABEL", {})["hand"]
    assert "hand" not in cache_key(other.free_graph(), "lp", "CLARABEL", {})
    a = switch_margins(hsg, cache=tmp_path)
    files = list(tmp_path.glob("margins-*.json"))
    assert len(files) == 1 and json.loads(files[0].read_text())["key"]["hand"] == k1["hand"]
    b = switch_margins(hsg, cache=tmp_path)
    assert all(b[k].stats.get("cached") and b[k].value == a[k].value for k in a)
    assert all(b[k].squares() == a[k].squares() for k in a if a[k].status == "optimal")
    keys = list(res)[:8]
    one = switch_margins(hsg, edges=keys, chunk=4)
    par = switch_margins(hsg, edges=keys, jobs=2, chunk=4)     # workers rebuild the hand graph
    assert [par[k].squares() for k in keys] == [one[k].squares() for k in keys]
    assert all(abs(par[k].value - a[k].value) <= REL * hsg.perimeter for k in keys
               if a[k].status == "optimal")


# ------------------------------------------------------------ robust plans
def _widest(hsg, res, s_node, goal_nodes):
    """The widest bottleneck by brute force: a maximum spanning tree's path minimum."""
    g = nx.Graph()
    g.add_nodes_from(hsg.graph.nodes)
    for (a, b, _), r in res.items():
        if r.status == "optimal":
            g.add_edge(a, b, weight=r.value)
    if s_node in goal_nodes:
        return np.inf
    T = nx.maximum_spanning_tree(g)
    best = -np.inf
    for v in goal_nodes:
        if nx.has_path(T, s_node, v):
            p = nx.shortest_path(T, s_node, v)
            best = max(best, min(T.edges[x, y]["weight"] for x, y in zip(p[:-1], p[1:])))
    return best


@pytest.mark.parametrize("shape,name", [("builtin:star-40", "planar"), ("builtin:star-40", "arcs-d"),
                                        ("builtin:regular-9", "arcs-seam"),
                                        ("builtin:star-128", "planar")])
def test_robust_hand_plans_are_widest_and_pass_the_checker(shape, name, solved):
    hsg0, res, _ = solved[(shape, name)]
    P, hand = hsg0.polygon, hsg0.hand
    rng = np.random.default_rng(3)
    for margins in ("lazy", "batch"):
        hsg = ir.switching_graph(P, 15, hand=hand)       # fresh caches
        comps = [c for c in hsg.components if len(c) > 2]
        for _ in range(3):
            comp = comps[rng.integers(len(comps))]
            a, b = (int(x) for x in rng.choice(comp, size=2, replace=False))
            q = [hand_node_grasp(hsg, v) for v in (a, b)]
            try:
                p = ir.plan_regrasp(hsg, q[0], q[1], objective="robust", margins=margins)
            except ir.NoRegraspSequence as err:   # a planar hand's links may cross on every route
                assert hand.kinematics is not None and "clear finger links" in str(err)
                continue
            rep = ir.check_plan(P, 15, p, hand=hand)
            assert rep.ok, rep.problems
            sws = [st for st in p.steps if st["kind"] == "switch"]
            assert all(st["margin"] > 0 and st["squares"][0][2] == st["margin"] for st in sws)
            assert p.robustness == (min(st["margin"] for st in sws) if sws else None)
            want = _widest(hsg, res, a, [b])
            got = np.inf if p.robustness is None else p.robustness
            if p.stats.get("links_excluded"):     # switches whose links cross drop out: narrower
                assert got <= want + REL * P.perimeter
            else:
                assert got == pytest.approx(want, abs=REL * P.perimeter)
                assert p.stats["bottleneck"] == (None if want == np.inf else pytest.approx(want))
            fewest = ir.plan_regrasp(hsg, q[0], q[1])
            assert p.num_switches >= fewest.num_switches
            assert p.hand == hand.to_dict()
            # medial aligns (the default) keep at least the clearance of the piece paths
            g = ir.plan_regrasp(hsg, q[0], q[1], objective="robust", aligns="graph")
            assert ir.check_plan(P, 15, g, hand=hand).ok and g.robustness == p.robustness
            aligns = [st for st in p.steps if st["kind"] == "align" and len(st["path"]) > 1]
            assert all(st["clearance"] > 0 for st in aligns)
            for st, sg_ in zip(p.steps, g.steps):
                if st["kind"] == "align" and len(sg_["path"]) > 1:
                    view = hsg.pair_view(tuple(st["fingers"]))
                    path = np.asarray(sg_["path"], float)
                    v = view.node_at(*np.mod(path[0], P.perimeter))
                    c = path_clearance(view, v, path)
                    assert st["clearance"] >= c - REL * P.perimeter


def test_robust_hand_plan_errors(solved):
    hsg, _, _ = solved[("builtin:star-40", "planar")]
    v = next(iter(hsg.graph.nodes))
    s = hand_node_grasp(hsg, v)
    with pytest.raises(InvalidInputError, match=r"weight= goes with objective='fewest'"):
        ir.plan_regrasp(hsg, s, s, objective="robust", weight="w")
    with pytest.raises(InvalidInputError, match=r"margins must be one of"):
        ir.plan_regrasp(hsg, s, s, objective="robust", margins="eager")
    with pytest.raises(InvalidInputError, match=r"objective must be one of"):
        ir.plan_regrasp(hsg, s, s, objective="shortest")
    p = ir.plan_regrasp(hsg, s, s, objective="robust")
    assert p.num_switches == 0 and p.robustness is None


# ------------------------------------------------------------ command line
def _cli(capsys, *argv):
    from icr_regrasp.cli import main

    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_margins_robust_plan_and_animation_with_a_hand(capsys, tmp_path):
    P = ir.load_shape("builtin:star-40")
    hand = planar(P, 0.02)
    hp = tmp_path / "hand.json"
    hand.to_json(hp)
    csv = tmp_path / "m.csv"
    code, out, err = _cli(capsys, "margins", "builtin:star-40", "--hand", hp, "--csv", csv)
    assert code == 0, err
    lines = out.splitlines()
    assert "switches with the hand of" in lines[0] and "keep" in lines[1] and "place" in lines[1]
    hsg = ir.switching_graph(P, 15, hand=hand)
    res = switch_margins(hsg)
    rows = csv.read_text().splitlines()
    assert rows[0] == "a,b,keep,release,place,t,c,x,y,epsilon,epsilon_upper,status,num_lps,seconds"
    assert len(rows) == 1 + len(res)
    a, b, k, r, p, t = rows[1].split(",")[:6]
    want = res[(int(a), int(b), hsg.edge_axes(int(a), int(b))[0])]
    assert [int(k), int(r), int(p)] == [want.stats["fingers"][x] for x in ("keep", "release",
                                                                          "place")]
    assert float(t) == pytest.approx(want.value, abs=REL * P.perimeter)
    code, out, err = _cli(capsys, "margins", "builtin:star-40", "--hand", hp, "--method", "lp",
                          "--solver", "LINPROG")
    assert code == 0 and len(out.splitlines()) >= 2 + len(res)
    # a robust plan with the hand, checked and animated with the hand drawn
    from icr_regrasp.planning import example_query

    s, g = example_query(hsg)
    spec = [",".join(f"{f}:{x!r}" for f, x in q.items()) for q in (s, g)]
    pj = tmp_path / "plan.json"
    code, out, err = _cli(capsys, "plan", "builtin:star-40", "--hand", hp, "--objective", "robust",
                          "--start", spec[0], "--goal", spec[1], "--json", pj)
    assert code == 0, err
    assert "plan (robust)" in out and "robustness" in out
    doc = json.loads(pj.read_text())
    assert doc["robustness"] > 0 and doc["hand"] == hand.to_dict()
    code, out, _ = _cli(capsys, "check", pj, "builtin:star-40")
    assert code == 0 and out.startswith("OK")
    pytest.importorskip("matplotlib")
    gif = tmp_path / "a.gif"
    code, out, err = _cli(capsys, "animate", pj, "builtin:star-40", "--hand", hp, "--out", gif,
                          "--fps", "4", "--dpi", "30")
    assert code == 0 and gif.stat().st_size > 0, err


def test_animate_plan_draws_a_hands_links_in_every_frame(tmp_path):
    pytest.importorskip("matplotlib")
    from icr_regrasp.planning import example_query
    from icr_regrasp.viz import animate_plan

    P = ir.load_shape("builtin:star-40")
    hand = planar(P, 0.02)
    hsg = ir.switching_graph(P, 15, hand=hand)
    plan = ir.plan_regrasp(hsg, *example_query(hsg), objective="robust")
    fig = animate_plan(P, plan, tmp_path / "a.gif", frames_per_step=2, dpi=30)
    gids = {ln.get_gid() for ln in fig.axes[0].lines}
    assert {"base 1", "base 2", "base 3", "links 1", "links 2", "links 3"} <= gids
    shown = [ln for ln in fig.axes[0].lines if (ln.get_gid() or "").startswith("links")
             and len(ln.get_xdata())]
    assert len(shown) == 2                         # the two fingers holding at the end
    free_plan = ir.plan_regrasp(ir.switching_graph(P, 15), *ir.example_query(
        ir.switching_graph(P, 15)))
    fig = animate_plan(P, free_plan, tmp_path / "b.gif", frames_per_step=2, dpi=30)
    assert not any((ln.get_gid() or "").startswith(("base", "reach")) for ln in fig.axes[0].lines)
    with pytest.raises(InvalidInputError, match="hand must be a Hand"):
        animate_plan(P, free_plan, tmp_path / "c.gif", hand="planar")


def test_robust_hand_plans_reuse_margins_and_take_the_margin_options(tmp_path):
    from icr_regrasp.planning import example_query

    P = ir.load_shape("builtin:star-40")
    hsg = ir.switching_graph(P, 15, hand=planar(P, 0.02))
    s, g = example_query(hsg)                 # it tries robust plans: margins on this graph
    hsg = ir.switching_graph(P, 15, hand=hsg.hand)                  # fresh caches
    p1 = ir.plan_regrasp(hsg, s, g, objective="robust")
    assert p1.stats["margins_computed"] > 0 and p1.stats["margins"] == "lazy"
    p2 = ir.plan_regrasp(hsg, s, g, objective="robust")        # the graph keeps its margins
    assert p2.stats["margins_computed"] == 0 and p2.robustness == p1.robustness
    other = ir.switching_graph(P, 15, hand=hsg.hand)
    p3 = ir.plan_regrasp(other, s, g, objective="robust", solver="LINPROG", cache=tmp_path,
                         progress=True)
    assert p3.robustness == pytest.approx(p1.robustness, abs=REL * P.perimeter)
    assert list(tmp_path.glob("margins-*.json"))
    assert ir.check_plan(P, 15, p3).ok
