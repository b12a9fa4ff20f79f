"""Maximum-clearance align paths (icr_regrasp.medial.clearance), checked independently."""

import numpy as np
import pytest
from oracle import force_closure

import icr_regrasp as ir
from icr_regrasp.medial.clearance import max_clearance_path


def _pairs_in_one_node(sg, rng, count):
    G = sg.grasps
    out = []
    while len(out) < count:
        k = int(rng.integers(0, G.num_pieces))
        v = int(sg.nodes.piece_node[k])
        k2 = int(rng.choice(sg.nodes.node_pieces[v]))
        b = G.bounds[[k, k2]]
        u = rng.uniform(b[:, 0], b[:, 2])
        w = rng.uniform(b[:, 1], b[:, 3])
        if sg.node_at(u[0], w[0]) == v and sg.node_at(u[1], w[1]) == v:
            out.append((v, np.array([u[0], w[0]]), np.array([u[1], w[1]])))
    return out


def _dense(path, per=60):
    return np.concatenate([np.linspace(path[i], path[i + 1], per) for i in range(len(path) - 1)])


@pytest.mark.parametrize("name,alpha", [("star-128", 15), ("blob-300", 15), ("regular-40", 10),
                                        ("gear-48", 20)])
def test_paths_are_force_closure_and_their_clearance_is_exact(name, alpha, rng):
    sg = ir.switching_graph(f"builtin:{name}", alpha)
    L = sg.perimeter
    for v, p, q in _pairs_in_one_node(sg, rng, 5):
        path, clr = max_clearance_path(sg, p, q, node=v)
        assert path is not None
        assert np.array_equal(path[0], p)
        d = np.mod(path[-1] - q + L / 2, L) - L / 2          # ends at a copy of q
        assert np.abs(d).max() <= 1e-9 * L
        pts = _dense(path)
        assert force_closure(sg.polygon.vertices, pts[:, 0], pts[:, 1], alpha).all()
        sampled = sg.icr(pts[:, 0], pts[:, 1]).min()
        assert clr <= sampled + 1e-9 * L                    # exact min is below every sample
        assert clr >= sampled - 0.02 * L                    # and close to the sampled one
        # nothing beats the smaller of the two end sizes
        assert clr <= min(sg.icr(*p), sg.icr(*q)) + 1e-9 * L


def test_convex_piece_reaches_the_end_sizes():
    # The rectangle's bottom-top node is one convex piece, where size is concave
    # (a minimum of linear functions): the best clearance between two grasps is
    # the smaller of their sizes, and the medial-axis path must reach it.
    sg = ir.switching_graph("builtin:rectangle", 10)
    p, q = (0.2, 4.75), (1.8, 3.15)
    path, clr = max_clearance_path(sg, p, q)
    assert clr == pytest.approx(min(sg.icr(*p), sg.icr(*q)), abs=1e-12)


def test_never_worse_than_the_fewest_plan(rng):
    sg = ir.switching_graph("builtin:blob-300", 15)
    better = 0
    for _v, p, q in _pairs_in_one_node(sg, rng, 10):
        plan = ir.plan_regrasp(sg, tuple(p), tuple(q))
        st = plan.steps[0]
        P = np.asarray(st["path"])
        path, clr = max_clearance_path(sg, P[0], P[-1])
        assert clr >= st["clearance"] - 1e-9 * sg.perimeter
        better += clr > st["clearance"] + 1e-9 * sg.perimeter
    assert better >= 1   # on this outline the medial axis beats the piece-centre route


def test_robust_plans_use_it_and_pass_the_checker():
    sg = ir.switching_graph("builtin:star-128", 15)
    start, goal = ir.example_query(sg)
    plan = ir.plan_regrasp(sg, start, goal, objective="robust", margins="batch")
    assert ir.check_plan(sg.polygon, 15, plan).ok
    for st in plan.steps:
        if st["kind"] == "align":
            P = np.asarray(st["path"])
            cap = min(sg.icr(*P[0]), sg.icr(*P[-1]))
            assert st["clearance"] <= cap + 1e-9 * sg.perimeter


def test_different_nodes_give_none():
    sg = ir.switching_graph("builtin:rectangle", 10)
    assert max_clearance_path(sg, (1.0, 4.0), (4.0, 1.0)) == (None, 0.0)


def test_aligns_option():
    sg = ir.switching_graph("builtin:star-40", 20)
    start, goal = ir.example_query(sg, min_switches=1)
    fast = ir.plan_regrasp(sg, start, goal, objective="robust", margins="batch", aligns="graph")
    best = ir.plan_regrasp(sg, start, goal, objective="robust", margins="batch")
    assert ir.check_plan(sg.polygon, 20, fast).ok and ir.check_plan(sg.polygon, 20, best).ok
    assert best.robustness == pytest.approx(fast.robustness, abs=1e-12)
    ca = [s["clearance"] for s in fast.steps if s["kind"] == "align"]
    cb = [s["clearance"] for s in best.steps if s["kind"] == "align"]
    assert all(b >= a - 1e-9 * sg.perimeter for a, b in zip(ca, cb))
    with pytest.raises(ir.InvalidInputError, match=r"aligns must be one of \['medial', 'graph'\], got 'x'"):
        ir.plan_regrasp(sg, start, goal, objective="robust", aligns="x")
