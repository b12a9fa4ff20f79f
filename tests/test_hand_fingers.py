"""Finger–finger link collisions of a planar hand against a brute-force oracle (issue 25,
item 7): shapely's distances between the links of every pair of admissible poses."""

import numpy as np
import pytest
import shapely

import icr_regrasp as ir
from icr_regrasp.hand.fingers import _chains, admissible_poses, links_clear, segment_distances
from icr_regrasp.testing import planar_hand


def test_segment_distances_match_shapely(rng):
    a0, a1, b0, b1 = (rng.uniform(-1, 1, (500, 2)) for _ in range(4))
    b1[:50] = b0[:50] + 1e-3 * (a1[:50] - a0[:50])          # nearly parallel, short
    got = segment_distances(a0, a1, b0, b1)
    want = [shapely.LineString([p, q]).distance(shapely.LineString([r, s]))
            for p, q, r, s in zip(a0, a1, b0, b1)]
    np.testing.assert_allclose(got, want, atol=1e-12)


def _oracle(hand, f, u, g, w):
    """Some pose pair whose links are farther apart than the tolerance (shapely, brute force)."""
    chains = _chains(hand)
    P, Q = admissible_poses(chains, f, u), admissible_poses(chains, g, w)
    lines_p = [shapely.LineString(p) for p in P]
    lines_q = [shapely.LineString(q) for q in Q]
    return any(a.distance(b) > chains.eps for a in lines_p for b in lines_q)


@pytest.fixture(scope="module")
def star_hand():
    P = ir.load_shape("builtin:star-40")
    return P, planar_hand(P, 0.0, resolution=128)


def test_links_clear_agrees_with_the_brute_force_oracle(star_hand, rng):
    P, hand = star_hand
    L = P.perimeter
    seen = {True: 0, False: 0}
    for k in range(400):
        f, g = (int(x) for x in rng.choice([1, 2, 3], 2, replace=False))
        u = float(rng.uniform(0, L))
        # half of the pairs close together, where links cross most
        w = float(np.mod(u + rng.uniform(-0.15, 0.15) * L, L) if k % 2 else rng.uniform(0, L))
        if hand.ik(f, u) is None or hand.ik(g, w) is None:
            continue
        got = links_clear(hand, f, u, g, w)
        assert got == _oracle(hand, f, u, g, w), (f, u, g, w)
        seen[got] += 1
    assert seen[True] > 10 and seen[False] > 3, seen        # both answers are exercised


def test_a_crossing_pose_is_never_accepted(star_hand):
    """At every switch of a plan made without the link test, links_clear agrees with the
    oracle, and the checker (by default) reports exactly the crossing switches."""
    P, hand = star_hand
    sg = ir.switching_graph(P, 15, hand=hand)
    twin = ir.Hand({f: [tuple(a) for a in hand.reach_of(f)] for f in (1, 2, 3)},
                   min_separation=hand.min_separation, perimeter=P.perimeter)
    # the same reach as arcs: the switching graph alone, no links tested by the planner
    plan = ir.plan_regrasp(ir.switching_graph(P, 15, hand=twin), *ir.example_query(sg))
    assert ir.check_plan(P, 15, plan, hand=hand, finger_links=False).ok
    rep = ir.check_plan(P, 15, plan, hand=hand)
    pos = {int(k): v for k, v in plan.start.items()}
    crossing = 0
    for st in plan.steps:
        if st["kind"] == "align":
            pos[st["fingers"][0]], pos[st["fingers"][1]] = st["path"][-1]
            continue
        for q in (st["keep"], st["release"]):
            clear = links_clear(hand, st["place"], st["at"], q, pos[q])
            assert clear == _oracle(hand, st["place"], st["at"], q, pos[q])
            crossing += not clear
        pos[st["place"]] = st["at"]
        pos.pop(st["release"])
    found = [p for p in rep.problems if "cross" in p and "switch" in p]
    assert len(found) == crossing > 0


def test_an_arcs_hand_has_no_links():
    assert links_clear(ir.Hand.free(perimeter=6.0), 1, 1.0, 2, 4.0)
