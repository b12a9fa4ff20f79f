"""Where a hand switch happens (planning.witnesses, graph.labelled_edges.switch_points): the
clear alternatives are strictly inside both pieces, separated, and clear under a brute-force
shapely oracle."""

import numpy as np
import pytest
import shapely

import icr_regrasp as ir
from icr_regrasp.graph.labelled_edges import switch_points
from icr_regrasp.hand.fingers import _chains, admissible_poses
from icr_regrasp.planning.witnesses import clear_witnesses, witness
from icr_regrasp.testing import planar_hand


def _clear(chains, f, u, g, w):
    lp = shapely.linestrings(admissible_poses(chains, f, u))
    lq = shapely.linestrings(admissible_poses(chains, g, w))
    if not len(lp) or not len(lq):
        return False
    return bool((shapely.distance(lp[:, None], lq[None, :]) > chains.eps).any())


@pytest.fixture(scope="module")
def star128():
    P = ir.load_shape("builtin:star-128")
    return P, ir.switching_graph(P, 20, hand=planar_hand(P, 0.0))


def test_the_witness_is_inside_both_nodes(star128):
    _, sg = star128
    for sw in list(sg.switches())[:6]:
        a, b = sorted(sw.key[:2])
        c, x, y, ka, kb = witness(sg, a, b)
        f = int(sg.graph.edges[a, b]["keep"])
        for v, other, k in ((a, x, ka), (b, y, kb)):
            pair = sg.pair_of(v)
            g = {f: c, next(q for q in pair if q != f): other}
            assert sg.spaces[pair].grasps.locate(g[pair[0]], g[pair[1]]) == k


def test_clear_witnesses_are_inside_and_clear(star128):
    """Every alternative switch is strictly inside both pieces, separated and clear."""
    P, sg = star128
    chains = _chains(sg.hand)
    seen = 0
    for sw in list(sg.switches())[:6]:
        a, b = sorted(sw.key[:2])
        f = int(sg.graph.edges[a, b]["keep"])
        pa, pb = sg.pair_of(a), sg.pair_of(b)
        fx, fy = (q for q in pa if q != f), (q for q in pb if q != f)
        fx, fy = next(fx), next(fy)
        for c, x, y, ka, kb in clear_witnesses(sg, a, b)[:5]:
            ga = {f: c, fx: x}
            gb = {f: c, fy: y}
            assert sg.spaces[pa].grasps.locate(ga[pa[0]], ga[pa[1]]) == ka
            assert sg.spaces[pb].grasps.locate(gb[pb[0]], gb[pb[1]]) == kb
            assert _clear(chains, f, c, fx, x) and _clear(chains, f, c, fy, y)
            assert _clear(chains, fx, x, fy, y)
            seen += 1
    assert seen > 0


def test_switch_points_keep_away_from_the_interval_ends(star128):
    _, sg = star128
    S = sg.spaces[(1, 2)]
    G = S.grasps
    A = np.array([0])
    pts, pair = switch_points(G, A, 0, G, A, 0, 0.0, np.array([np.nan]), np.array([np.nan]))
    assert pts.shape == (0, 3) and pair.shape == (0,)
    lo, hi = G.bounds[0, 0], G.bounds[0, 2]
    mid = 0.5 * (lo + hi)
    pts, _ = switch_points(G, A, 0, G, A, 0, 0.0, np.array([mid - 1.0]), np.array([mid + 1.0]))
    assert len(pts) and (pts[:, 0] > mid - 1.0).all() and (pts[:, 0] < mid + 1.0).all()
