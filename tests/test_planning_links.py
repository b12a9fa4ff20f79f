"""The hand planner avoids finger–finger link collisions (planning.links, planning.witnesses):
every returned plan is clear under a brute-force shapely oracle, at every state and densely
along its aligns; where every route crosses, NoRegraspSequence says so."""

import numpy as np
import pytest
import shapely

import icr_regrasp as ir
from icr_regrasp.core.tolerance import LINK_STEP_REL
from icr_regrasp.hand.fingers import _chains, admissible_poses
from icr_regrasp.planning import labelled
from icr_regrasp.planning.links import blame, dense_path, plan_collisions
from icr_regrasp.testing import hand_bases, hand_node_grasp, planar_hand


def _clear(chains, f, u, g, w):
    """Brute force: some pair of admissible poses whose links (shapely) are apart."""
    lp = shapely.linestrings(admissible_poses(chains, f, u))
    lq = shapely.linestrings(admissible_poses(chains, g, w))
    if not len(lp) or not len(lq):
        return False
    return bool((shapely.distance(lp[:, None], lq[None, :]) > chains.eps).any())


def _states(plan, L, step):
    """Every state of a plan: path points and points every ``step`` along each segment (an
    independent subdivision), and each switch's placed finger with the kept and released."""
    pos = {int(k): v for k, v in plan.start.items()}
    for st in plan.steps:
        if st["kind"] == "align":
            f, g = st["fingers"]
            path = np.asarray(st["path"], float)
            for p, q in zip(path[:-1], path[1:]):
                n = max(1, int(np.ceil(np.abs(q - p).max() / step)))
                for t in np.arange(n) / n:
                    x = p + t * (q - p)
                    yield "align", f, float(x[0] % L), g, float(x[1] % L)
            yield "align", f, float(path[-1, 0] % L), g, float(path[-1, 1] % L)
            pos = {f: path[-1, 0], g: path[-1, 1]}
        else:
            for q in (st["keep"], st["release"]):
                yield "switch", st["place"], st["at"], q, float(pos[q] % L)
            pos = {st["keep"]: pos[st["keep"]], st["place"]: st["at"]}


def _crossings(plan, hand, step):
    chains = _chains(hand)
    return [s for s in _states(plan, hand.perimeter, step) if not _clear(chains, *s[1:])]


@pytest.fixture(scope="module")
def star128():
    P = ir.load_shape("builtin:star-128")
    sg = ir.switching_graph(P, 20, hand=planar_hand(P, 0.0))
    return P, sg


@pytest.mark.parametrize("objective", ["fewest", "robust"])
def test_the_star_128_example_plan_is_clear_at_every_state(star128, objective):
    P, sg = star128
    plan = ir.plan_regrasp(sg, *ir.example_query(sg), objective=objective)
    assert plan.num_switches >= 2
    switches = [s for s in _states(plan, P.perimeter, np.inf) if s[0] == "switch"]
    chains = _chains(sg.hand)
    assert all(_clear(chains, *s[1:]) for s in switches)
    assert ir.check_plan(P, 20, plan).ok                 # the default check tests the links
    assert ir.check_plan(P, 20, plan, finger_links=True).ok
    assert plan_collisions(sg.hand, plan.steps) == []


def test_without_the_link_test_the_example_crosses(star128, monkeypatch):
    """The same query planned with the link test switched off crosses at a switch: the test
    above is not vacuous, and the checker reports it (unless told not to)."""
    P, sg = star128
    monkeypatch.setattr(labelled, "plan_collisions", lambda *a, **k: [])
    plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    crossing = [s for s in _crossings(plan, sg.hand, np.inf) if s[0] == "switch"]
    assert crossing
    rep = ir.check_plan(P, 20, plan)
    assert not rep.ok and len([p for p in rep.problems if "cross" in p]) == len(crossing)
    assert ir.check_plan(P, 20, plan, finger_links=False).ok


def _random_hand(rng, P, three=False):
    bases, r = hand_bases(P, scale=rng.uniform(1.3, 1.9))
    bases = [tuple(b + rng.normal(0, 0.2 * r, 2)) for b in bases]
    extra = (0.4 * r,) if three else ()
    links = [(rng.uniform(0.9, 1.3) * r, rng.uniform(0.7, 1.1) * r) + extra for _ in range(3)]
    d = float(rng.choice([0.0, 0.01, 0.02])) * P.perimeter
    return ir.Hand.planar(P, bases=bases, links=links, min_separation=d, resolution=128,
                          redundancy_samples=2)


def test_random_plans_are_clear_under_the_brute_force_oracle():
    """Seeded random planar hands (two-link fingers, every eighth three-link) and queries:
    every plan returned is clear at every state and at points along its aligns four times
    denser than the planner's step."""
    rng = np.random.default_rng(20261225)
    shapes = [ir.load_shape(f"builtin:{s}") for s in ("star-40", "gear-64")]
    planned = refused = 0
    for k in range(24):
        P = shapes[k % 2]
        hand = _random_hand(rng, P, three=k % 8 == 7)
        sg = ir.switching_graph(P, float(rng.choice([15, 20])), hand=hand)
        if sg.num_nodes < 2:
            continue
        comp = np.array([sg.component_of(v) for v in range(sg.num_nodes)])
        a = int(rng.integers(sg.num_nodes))
        b = int(rng.choice(np.flatnonzero(comp == comp[a])))
        try:
            plan = ir.plan_regrasp(sg, hand_node_grasp(sg, a), hand_node_grasp(sg, b),
                                   objective="robust" if k % 3 == 2 else "fewest")
        except ir.NoRegraspSequence as err:
            assert "clear finger links" in str(err) or "cannot be held" in str(err)
            refused += 1
            continue
        planned += 1
        assert _crossings(plan, hand, LINK_STEP_REL * P.perimeter / 4) == [], k
        assert ir.check_plan(P, sg.half_angle_deg, plan).ok
    assert planned >= 12, (planned, refused)


def test_every_route_crossing_raises(star128):
    """Fingers 2 and 3 on one base: their first links always touch, so no state may hold both;
    from fingers {1, 2} to {1, 3} every route has such a state (the switch, or after it)."""
    P, _ = star128
    bases, r = hand_bases(P)
    hand = ir.Hand.planar(P, bases=[tuple(bases[0]), tuple(bases[1]), tuple(bases[1])],
                          links=[(1.1 * r, 0.9 * r)] * 3, resolution=256)
    sg = ir.switching_graph(P, 20, hand=hand)
    n12 = next(v for v in range(sg.num_nodes) if sg.pair_of(v) == (1, 2))
    n13 = next(v for v in range(sg.num_nodes) if sg.pair_of(v) == (1, 3)
               and sg.component_of(v) == sg.component_of(n12))
    with pytest.raises(ir.NoRegraspSequence, match="no regrasp sequence with clear finger links"):
        ir.plan_regrasp(sg, hand_node_grasp(sg, n12), hand_node_grasp(sg, n13))
    with pytest.raises(ir.NoRegraspSequence, match="no regrasp sequence with clear finger links"):
        ir.plan_regrasp(sg, hand_node_grasp(sg, n12), hand_node_grasp(sg, n13), objective="robust")


def test_a_crossing_start_is_refused(star128):
    P, _ = star128
    bases, r = hand_bases(P)
    hand = ir.Hand.planar(P, bases=[tuple(bases[0]), tuple(bases[1]), tuple(bases[1])],
                          links=[(1.1 * r, 0.9 * r)] * 3, resolution=256)
    sg = ir.switching_graph(P, 20, hand=hand)
    n23 = next(v for v in range(sg.num_nodes) if sg.pair_of(v) == (2, 3))
    with pytest.raises(ir.NoRegraspSequence, match=r"the start \{finger 2 at .* cannot be held with "
                                                   "clear links"):
        ir.plan_regrasp(sg, hand_node_grasp(sg, n23), hand_node_grasp(sg, n23))


def test_arcs_hands_are_planned_as_before():
    P = ir.load_shape("builtin:star-40")
    sg = ir.switching_graph(P, 15, hand=ir.Hand({1: [(0.0, 0.6 * P.perimeter)]}))
    plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    assert "link_reroutes" not in plan.stats
    assert plan_collisions(sg.hand, plan.steps) == []


def test_dense_path_and_blame():
    P = dense_path(np.array([[0.0, 0.0], [0.0, 1.0], [3.0, 1.0]]), 1.0)
    assert P.tolist() == [[0, 0], [0, 1], [1, 1], [2, 1], [3, 1]]
    assert blame([1, 2], {"step": 0, "index": 3, "count": 5}) == ("edge", (1, 2))
    assert blame([1, 2], {"step": 2, "index": 4, "count": 5}) == ("goal", 2)
    assert blame([5, 2], {"step": 2, "index": 1, "count": 5}) == ("edge", (2, 5))
