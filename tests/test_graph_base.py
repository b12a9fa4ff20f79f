"""The one switching-graph interface: free and labelled graphs answer the same questions."""

import json

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.graph.base import AXES, PAIRS, GraphBase, Switch, check_pair


@pytest.fixture(scope="module")
def graphs():
    P = ir.load_shape("builtin:star-40")
    hand = ir.Hand({1: [(0.0, 400.0)], 2: [(100.0, 563.0)]}, min_separation=3.0)
    return {"free": ir.switching_graph(P, 15), "Hand.free()": ir.switching_graph(P, 15, hand=ir.Hand.free()),
            "arcs": ir.switching_graph(P, 15, hand=hand)}


@pytest.mark.parametrize("kind", ["free", "Hand.free()", "arcs"])
def test_every_graph_answers_the_interface(graphs, kind):
    sg = graphs[kind]
    assert isinstance(sg, GraphBase)
    free = kind == "free"
    assert (sg.hand is None) == free
    assert list(sg.spaces) == ([None] if free else list(PAIRS))
    assert sum(S.num_nodes for S in sg.spaces.values()) == sg.num_nodes
    for v in range(0, sg.num_nodes, 7):
        S = sg.space_of(v)
        assert sg.pair_of(v) == S.pair
        view, local = sg.node_view(v)
        assert local == v - S.offset and 0 <= local < S.num_nodes
        k = sg.graph.nodes[v]["pieces"][0]
        u, w = np.nanmean(S.grasps.vertices[k, :S.grasps.counts[k]], axis=0)
        assert sg.node_at(u, w, pair=S.pair) == v
        assert int(sg.nodes_at([u], [w], pair=S.pair)[0]) == v
        assert view.node_at(u, w) == local
        assert sg.icr(u, w, pair=S.pair) == pytest.approx(view.icr(u, w), abs=0.0)
        assert sg.icr(u, w, pair=S.pair) > 0


@pytest.mark.parametrize("kind", ["free", "Hand.free()", "arcs"])
def test_switch_records(graphs, kind):
    sg = graphs[kind]
    sws = list(sg.switches())
    assert [s.key for s in sws] == [(a, b, ax) for a, b in sg.graph.edges()
                                    for ax in sg.edge_axes(a, b)]
    for sw in sws:
        assert sw.axis in AXES and sw.axis_b in AXES
        d = sg.graph.edges[sw.a, sw.b]
        if kind == "free":
            assert sw.separation is None and sw.fingers is None and sw.stats() == {}
            assert sw.arcs == d[f"{sw.axis}_overlap"] and sw.axis_b == sw.axis
        else:
            assert sw.separation == sg.hand.min_separation
            f = sw.fingers
            assert f["keep"] == d["keep"] and len({f["keep"], f["release"], f["place"]}) == 3
            assert sg.pair_of(sw.a) == tuple(sorted((f["keep"], f["release"])))
            assert sg.pair_of(sw.b) == tuple(sorted((f["keep"], f["place"])))
            assert sw.arcs == d["overlap"]
            assert sw.stats() == {"keep": f["keep"], "fingers": f, "axis_b": sw.axis_b}
        assert sg.switch(sw.a, sw.b, sw.axis) == sw


def test_errors_name_the_bad_value(graphs):
    hg, sg = graphs["arcs"], graphs["free"]
    with pytest.raises(ir.InvalidInputError, match=r"pair=\(f, g\)"):
        hg.node_at(1.0, 4.0)
    with pytest.raises(ir.InvalidInputError, match=r"two different fingers of 1, 2, 3, got \(2, 2\)"):
        sg.node_at(1.0, 4.0, pair=(2, 2))
    with pytest.raises(ir.InvalidInputError, match=r"\(0, 0\) is not a switching edge"):
        sg.edge_axes(0, 0)
    a, b = next(iter(hg.graph.edges()))
    other = "w" if hg.edge_axes(a, b)[0] == "u" else "u"
    with pytest.raises(ir.InvalidInputError, match=f"not '{other}'"):
        hg.switch(a, b, other)
    with pytest.raises(ir.InvalidInputError, match=r"got \[1\]"):
        check_pair([1])
    with pytest.raises(ir.InvalidInputError, match="node_at takes one grasp"):
        sg.node_at([1.0], 4.0)


def test_a_free_graphs_fingers_are_interchangeable(graphs):
    sg = graphs["free"]
    v = next(v for v in range(sg.num_nodes) if sg.graph.nodes[v]["pieces"])
    k = sg.graph.nodes[v]["pieces"][0]
    G = sg.grasps
    u, w = np.nanmean(G.vertices[k, :G.counts[k]], axis=0)
    assert sg.node_at(u, w) == sg.node_at(u, w, pair=(1, 3)) == sg.node_at(u, w, pair=(3, 2)) == v


def test_the_two_graph_formats_have_distinct_tags(graphs):
    free, hand = graphs["free"].to_dict(timings=False), graphs["arcs"].to_dict(timings=False)
    assert free["format"] == "icr-regrasp-graph/1"
    assert hand["format"] == "icr-regrasp-hand-graph/1"
    json.dumps(hand)


def test_the_graphs_polygon_carries_its_tolerance():
    tol = ir.Tolerance(rel=2e-9)
    sg = ir.switching_graph("builtin:star-40", 15, tolerance=tol)
    assert sg.polygon.tolerance == tol == sg.tolerance == sg.grasps.tolerance
    assert ir.switching_graph("builtin:star-40", 15).polygon.tolerance == ir.DEFAULT_TOLERANCE


def test_cache_keys_are_declared_by_their_layers(graphs):
    sg = graphs["free"]
    s, g = ir.example_query(sg)
    ir.plan_regrasp(sg, s, g, objective="robust")
    assert {"boundaries", "routes", "margins", "voronoi"} <= set(sg.CACHE_KEYS)
    assert sg.CACHE_KEYS["routes"].startswith("planning:")
    assert sg.CACHE_KEYS["boundaries"].startswith("grasp:")
    with pytest.raises(ir.InternalError, match="undeclared cache key 'nonsense'"):
        sg.cache("nonsense")


def test_robust_queries_never_share_margins_across_methods():
    sg = ir.switching_graph("builtin:star-40", 15)
    s, g = ir.example_query(sg)
    lp = ir.plan_regrasp(sg, s, g, objective="robust")
    vor = ir.plan_regrasp(sg, s, g, objective="robust", method="voronoi")
    assert vor.stats["margins_computed"] > 0          # not the LP's margins
    assert set(sg.cache("margins")) == {("lp", "CLARABEL", ()), ("voronoi", None, ())}
    assert vor.robustness == pytest.approx(lp.robustness, rel=1e-9)
    again = ir.plan_regrasp(sg, s, g, objective="robust", method="voronoi")
    assert again.stats["margins_computed"] == 0


def test_a_switch_record_is_frozen():
    sw = Switch(0, 1, "u", "u", [[0.0, 1.0]])
    with pytest.raises(AttributeError):
        sw.a = 3
    assert sw.key == (0, 1, "u") and sw.separation is None
