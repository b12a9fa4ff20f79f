"""Node boundaries and the size formula (icr) against straightforward oracles, bit for bit."""

from types import SimpleNamespace

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.geometry.linf import linf_distance_to_segments
from icr_regrasp.geometry.torus import replicate
from icr_regrasp.grasp.icr import _all_boundaries, _subtract_cuts, icr_size, node_boundary


def _subtract_one(lo, hi, cuts, eps):
    """The oracle's interval rule: ``[lo, hi]`` less ``cuts``, one cut after another."""
    pieces = [(lo, hi)]
    for clo, chi in cuts:
        nxt = []
        for x0, x1 in pieces:
            if chi <= x0 or clo >= x1:
                nxt.append((x0, x1))
                continue
            if clo > x0 + eps:
                nxt.append((x0, clo))
            if chi < x1 - eps:
                nxt.append((chi, x1))
        pieces = nxt
    return pieces


def _oracle_boundaries(sg) -> dict:
    """Boundary segments of every node, one piece edge at a time (the plain loop)."""
    G, N = sg.grasps, sg.nodes
    eps = G.tolerance.length(sg.perimeter)
    cum = sg.polygon.cumulative
    cuts = {}
    for a, b, axis, _line, lo, hi in N.portals:
        a, b, axis = int(a), int(b), int(axis)
        sa, sb = (0, 1) if axis == 0 else (2, 3)
        shift = G.origins[b, 1 - axis] - G.origins[a, 1 - axis]
        cuts.setdefault((a, sa), []).append((lo, hi))
        cuts.setdefault((b, sb), []).append((lo + shift, hi + shift))
    free, side = [], []
    for p in range(G.num_pieces):
        n = int(G.counts[p])
        li, lj = cum[G.cells[p, 0] + 1], cum[G.cells[p, 1] + 1]
        u0, w0 = G.origins[p]
        for k in range(n):
            a_, b_ = G.vertices[p, k], G.vertices[p, (k + 1) % n]
            sides = [abs(a_[0] - li) <= eps and abs(b_[0] - li) <= eps,
                     abs(a_[0] - u0) <= eps and abs(b_[0] - u0) <= eps,
                     abs(a_[1] - lj) <= eps and abs(b_[1] - lj) <= eps,
                     abs(a_[1] - w0) <= eps and abs(b_[1] - w0) <= eps]
            if not any(sides):
                free.append((p, np.stack([a_, b_])))
                continue
            sd = sides.index(True)
            c = 1 if sd < 2 else 0
            lo, hi = sorted((a_[c], b_[c]))
            for x0, x1 in _subtract_one(lo, hi, cuts.get((p, sd), []), eps):
                if x1 - x0 <= eps:
                    continue
                s0, s1 = a_.copy(), a_.copy()
                s0[c], s1[c] = x0, x1
                side.append((p, np.stack([s0, s1])))
    out = {v: [] for v in range(N.num_nodes)}
    for p, s in free + side:
        out[int(N.piece_node[p])].append(s)
    return {v: np.array(s).reshape(-1, 2, 2) for v, s in out.items()}


def _assert_same(sg):
    got, want = _all_boundaries(sg), _oracle_boundaries(sg)
    assert sorted(got) == sorted(want)
    for v in want:
        assert got[v].shape == want[v].shape, v
        assert got[v].tobytes() == want[v].tobytes(), v


@pytest.mark.parametrize("name,alpha", [("rectangle", 10), ("regular-9", 20), ("star-40", 15),
                                        ("gear-48", 20), ("blob-60", 15), ("star-128", 10)])
def test_boundaries_match_oracle(name, alpha):
    _assert_same(ir.switching_graph(f"builtin:{name}", alpha))


def test_boundaries_match_oracle_on_pair_views():
    P = ir.load_shape("builtin:star-40")
    L = P.perimeter
    reach = {1: [(0.05 * L, 0.2 * L), (0.21 * L, 0.5 * L), (0.6 * L, 0.95 * L)],
             2: [(0.3 * L, 0.31 * L), (0.4 * L, 0.8 * L)]}
    hsg = ir.switching_graph(P, 15, hand=ir.Hand(reach, min_separation=0.1))
    for pair in ((1, 2), (1, 3), (2, 3)):
        _assert_same(hsg.pair_view(pair))


def test_boundaries_match_oracle_with_many_cuts_a_side(rng):
    # every portal split in three overlapping parts, plus the halves of some twice:
    # sides with up to five cuts, in an order that is not left to right
    sg = ir.switching_graph("builtin:star-40", 15)
    pt = sg.nodes.portals
    lo, hi = pt[:, 4], pt[:, 5]
    parts = []
    for f0, f1 in ((0.6, 1.0), (0.0, 0.3), (0.25, 0.65), (0.1, 0.2), (0.7, 0.8)):
        q = pt.copy()
        q[:, 4], q[:, 5] = lo + f0 * (hi - lo), lo + f1 * (hi - lo)
        parts.append(q[rng.random(len(q)) < 0.8])
    nodes = SimpleNamespace(portals=np.concatenate(parts), piece_node=sg.nodes.piece_node,
                            num_nodes=sg.nodes.num_nodes)
    fake = SimpleNamespace(grasps=sg.grasps, nodes=nodes, perimeter=sg.perimeter,
                           polygon=sg.polygon)
    _assert_same(fake)


def test_subtract_cuts_matches_oracle(rng):
    eps = 1e-3
    n, K = 400, 6
    lo = rng.uniform(0, 1, n)
    hi = lo + rng.uniform(0, 2, n)
    cl = rng.uniform(-0.2, 2.5, (n, K))
    cl = np.where(rng.random((n, K)) < 0.3, lo[:, None] + rng.uniform(-1, 1, (n, K)) * eps, cl)
    ch = cl + rng.uniform(0, 0.6, (n, K))
    ch = np.where(rng.random((n, K)) < 0.3, hi[:, None] + rng.uniform(-1, 1, (n, K)) * eps, ch)
    count = rng.integers(0, K + 1, n)
    at = np.where(np.arange(K)[None, :] < count[:, None], np.arange(n * K).reshape(n, K), -1)
    edge, x0, x1 = _subtract_cuts(lo, hi, at, cl.ravel(), ch.ravel(), eps)
    want = [(e, a, b) for e in range(n)
            for a, b in _subtract_one(lo[e], hi[e], list(zip(cl[e, :count[e]], ch[e, :count[e]])),
                                      eps)]
    assert edge.tolist() == [e for e, _a, _b in want]
    assert x0.tobytes() == np.array([a for _e, a, _b in want]).tobytes()
    assert x1.tobytes() == np.array([b for _e, _a, b in want]).tobytes()


def test_node_boundary_cached():
    sg = ir.switching_graph("builtin:rectangle", 10)
    b = node_boundary(sg, 0)
    assert node_boundary(sg, 0) is b
    assert set(sg.cache("boundaries")) == set(range(sg.nodes.num_nodes))


def _icr_size_by_node(sg, u, w):
    """The size formula node by node (the straightforward loop: an oracle)."""
    L = sg.perimeter
    uu, ww = np.mod(np.ravel(u), L), np.mod(np.ravel(w), L)
    nodes = sg.nodes_at(uu, ww)
    out = np.zeros(len(uu))
    for v in np.unique(nodes[nodes >= 0]):
        sel = nodes == v
        pts = np.stack([uu[sel], ww[sel]], axis=1)
        rep = replicate(node_boundary(sg, int(v)), L)
        lo, hi = pts.min(0), pts.max(0)
        near = np.all((rep.max(1) >= lo - L / 2) & (rep.min(1) <= hi + L / 2), axis=1)
        out[sel] = linf_distance_to_segments(pts, rep[near])
    return out


@pytest.mark.parametrize("spec, deg", [("builtin:star-40", 15), ("builtin:gear-200", 20),
                                       ("builtin:blob-300", 20), ("builtin:regular-9", 10)])
@pytest.mark.parametrize("n", [1, 50, 5000])
def test_icr_size_matches_the_node_by_node_formula(spec, deg, n):
    sg = ir.switching_graph(spec, deg)
    L = sg.perimeter
    rng = np.random.default_rng(n)
    u, w = rng.uniform(-L, 2 * L, n), rng.uniform(0, L, n)
    assert np.array_equal(icr_size(sg, u, w), _icr_size_by_node(sg, u, w))


def test_nodes_at_without_grasps():
    sg = ir.switching_graph("builtin:regular-9", 10)       # no force-closure grasp at 10°
    assert sg.grasps.num_pieces == 0
    assert sg.nodes_at([1.0, 2.0], [3.0, 4.0]).tolist() == [-1, -1]
    assert icr_size(sg, [1.0], [3.0]).tolist() == [0.0]
