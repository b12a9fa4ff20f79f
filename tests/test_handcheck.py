"""The hand's part of the checker: the vectorised kinematic reach is Hand.ik point by point."""

import numpy as np
import pytest
import shapely

import icr_regrasp as ir
from icr_regrasp.hand.checks import HandCheck
from icr_regrasp.hand.kinematics import PlanarChains
from icr_regrasp.planning import example_query
from icr_regrasp.testing import hand_bases, planar_hand


def _hands(P):
    yield planar_hand(P, 0.02, resolution=256)
    bases, r = hand_bases(P)
    around = [tuple(b) for b in bases]
    c = P.vertices.mean(axis=0)
    tilted = [tuple(c + 1.5 * r * np.array([np.cos(a), np.sin(a)])) for a in (-1.2, 0.7, 2.6)]
    yield ir.Hand.planar(P, bases=tilted, links=[(1.0 * r, 0.9 * r), (1.0 * r, 0.8 * r),
                                                 (0.8 * r, 0.6 * r, 0.5 * r)],
                         joint_limits=[[(-np.pi, np.pi), (-2.5, 2.5)], None, None],
                         link_collision=True, resolution=128, redundancy_samples=4)
    yield ir.Hand.planar(P, bases=around, links=[(1.1 * r, 0.9 * r)] * 3, link_collision=False,
                         joint_limits=[[(0.0, np.pi), None]] * 3, resolution=128)


@pytest.mark.parametrize("name", ["star-40", "blob-60"])
def test_ik_exists_is_ik_point_by_point(name):
    P = ir.load_shape(f"builtin:{name}")
    L = P.perimeter
    rng = np.random.default_rng(5)
    for hand in _hands(P):
        eps = hand.tolerance.length(L)
        shrunk = hand.palm_polygon.to_shapely().buffer(-eps)
        shapely.prepare(shrunk)
        chains = PlanarChains(hand.kinematics, hand.palm_polygon, shrunk, eps)
        for f in (1, 2, 3):
            ends = hand.reach_of(f).ravel()
            u = np.r_[rng.uniform(0, L, 60), ends, ends - 1e-6 * L, ends + 1e-6 * L] % L
            want = np.array([hand.ik(f, float(x)) is not None for x in u])
            np.testing.assert_array_equal(chains.ik_exists(f, u), want)


def test_checking_with_the_plan_up_front_gives_the_same_report():
    P = ir.load_shape("builtin:star-40")
    hand = next(_hands(P))
    sg = ir.switching_graph(P, 15, hand=hand)
    plan = ir.plan_regrasp(sg, *example_query(sg))
    L, eps = P.perimeter, P.tolerance.length(P.perimeter)
    ahead, alone = HandCheck(hand.bind(P), L, eps, plan=plan), HandCheck(hand.bind(P), L, eps)
    assert ahead.num_ik > 0 and alone.num_ik == 0
    xs = [x for st in plan.steps if st["kind"] == "align" for x in np.ravel(st["path"])]
    for x in xs + [L - 1e-9, 0.0, 123.456]:
        for f in (1, 2, 3):
            assert ahead.point(f, x) == alone.point(f, x)
    assert any(ahead.point(1, x) is not None for x in np.linspace(0, L, 200, endpoint=False))
    report = ir.check_plan(P, 15, plan, hand=hand)
    assert report.ok, report


def test_a_malformed_plan_is_left_to_the_point_by_point_test():
    P = ir.load_shape("builtin:star-40")
    hand = next(_hands(P)).bind(P)

    class Odd:
        start = {1: 5.0, 2: 200.0}
        steps = [{"kind": "align", "fingers": [1, 2], "path": "not a path"}]

    hc = HandCheck(hand, P.perimeter, P.tolerance.length(P.perimeter), plan=Odd())
    assert hc.point(1, 5.0) == HandCheck(hand, P.perimeter, P.tolerance.length(P.perimeter)).point(1, 5.0)
