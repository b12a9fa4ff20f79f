"""example_query on a hand's graph: the ends of a long route, at the roomiest piece of their nodes."""

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.planning.examples import chebyshev_centres, example_query
from icr_regrasp.testing import planar_hand


def _planar(P, d_frac):
    return planar_hand(P, d_frac, resolution=256)


@pytest.mark.parametrize("name,alpha", [("star-128", 20), ("star-40", 15)])
def test_example_query_starts_in_the_roomiest_piece_not_a_sliver(name, alpha):
    P = ir.load_shape(f"builtin:{name}")
    sg = ir.switching_graph(P, alpha, hand=_planar(P, 0.02))
    q = example_query(sg)
    assert q == example_query(sg)                       # deterministic
    for grasp in q:
        (f, u), (g, w) = sorted(grasp.items())
        v = sg.node_at(u, w, pair=(f, g))
        S = sg.space_of(v)
        ks = np.asarray(sg.graph.nodes[v]["pieces"])
        _, half = chebyshev_centres(S.grasps, ks)
        size = sg.pair_view((f, g)).icr(u, w)
        assert size >= half.max() - S.grasps.tolerance.length(P.perimeter) > 0
    assert ir.plan_regrasp(sg, *q).num_switches >= 2


def testchebyshev_centres_are_the_largest_squares_inside_the_pieces():
    """Against scipy's LP: max t s.t. the square of half-side t about (u, w) is in the piece."""
    from scipy.optimize import linprog

    P = ir.load_shape("builtin:blob-60")
    sg = ir.switching_graph(P, 15, hand=_planar(P, 0.03))
    G = sg.spaces[(1, 3)].grasps
    ks = np.arange(G.num_pieces)
    centre, half = chebyshev_centres(G, ks)
    eps = G.tolerance.length(P.perimeter)
    for k in np.random.default_rng(0).choice(ks, size=min(40, len(ks)), replace=False):
        poly = G.vertices[k, :G.counts[k]]
        e = np.roll(poly, -1, axis=0) - poly
        a = np.stack([-e[:, 1], e[:, 0]], 1)                  # inside: a·x >= a·p (CCW)
        # -a·x + |a|_1 t <= -a·p
        A_ub = np.concatenate([-a, np.abs(a).sum(1, keepdims=True)], axis=1)
        b_ub = -np.einsum("ij,ij->i", a, poly)
        res = linprog([0, 0, -1], A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * 3,
                      method="highs")
        assert res.status == 0
        assert half[k] == pytest.approx(res.x[2], abs=eps)
        assert np.all(A_ub @ np.r_[centre[k], half[k]] <= b_ub + eps * np.abs(a).sum(1))


def test_example_query_and_node_grasps_work_on_every_graph():
    P = ir.load_shape("builtin:star-40")
    for hand in (None, ir.Hand.free(), ir.Hand({1: [(0.0, 400.0)]}, min_separation=2.0),
                 planar_hand(P, 0.01, resolution=128)):
        sg = ir.switching_graph(P, 15, hand=hand)
        q = ir.example_query(sg, min_switches=1)
        assert q is not None
        assert ir.plan_regrasp(sg, *q).num_switches >= 1
        rows = ir.node_grasps(sg)
        assert [r["node"] for r in rows] == list(range(sg.num_nodes))
        for r in rows[::5]:
            pair = r.get("fingers")
            assert (pair is None) == (hand is None)
            assert sg.node_at(r["u"], r["w"], pair=pair) == r["node"]
            assert r["size"] == pytest.approx(sg.icr(r["u"], r["w"], pair=pair), abs=0.0)
            assert r["size"] > 0


def _docs_hand(P):
    """The planar hand of docs/hand.md (and of docs/explore.md's example)."""
    return ir.Hand.planar(P, pose=(0.0, 0.0, 0.0), bases=[(0, -160), (150, 90), (-150, 90)],
                          links=[(110, 90), (110, 90), (100, 80, 40)],
                          joint_limits=[[(0, np.pi), np.radians([-150, 150])], None, None],
                          link_collision=True, forbidden=[(730.0, 10.0)], min_separation=5.0)


def test_the_docs_hand_example_is_comfortable_and_its_rounded_numbers_work():
    """Issue 25, item 4: the example started on a vertex (ICR size 8.4e-7) and the values
    shown rounded were not force closure."""
    P = ir.load_shape("builtin:star-128")
    L = P.perimeter
    sg = ir.switching_graph(P, 20, hand=_docs_hand(P))
    s, g = example_query(sg)
    for grasp in (s, g):
        (f, u), (h, w) = sorted(grasp.items())
        assert sg.icr(u, w, pair=(f, h)) >= 1e-3 * L, grasp
        for x in (u, w):       # away from every vertex
            assert np.abs(np.remainder(x - P.cumulative[:-1] + L / 2, L) - L / 2).min() > 1e-3 * L
    rounded = [{f: round(x, 2) for f, x in q.items()} for q in (s, g)]
    plan = ir.plan_regrasp(sg, *rounded)
    assert plan.num_switches >= 2 and ir.check_plan(P, 20, plan).ok


def test_node_grasps_on_a_hand_graph_name_the_fingers():
    """Issue 25, item 3: ``ir.node_grasps`` and ``ir.example_query`` on a hand's graph answer
    (they raised "undeclared cache key 'routes'")."""
    P = ir.load_shape("builtin:star-128")
    sg = ir.switching_graph(P, 20, hand=planar_hand(P))
    rows = ir.node_grasps(sg)
    assert len(rows) == sg.num_nodes
    for r in rows:
        assert sg.node_at(r["u"], r["w"], pair=tuple(r["fingers"])) == r["node"]
    assert ir.example_query(sg) is not None
