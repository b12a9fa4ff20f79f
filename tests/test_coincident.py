"""Two fingertips never share one point: switches place the new finger strictly apart from
both fingers in contact, and the checker rejects a plan that does not (issue 25, item 1).
"""

import math

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.graph.labelled_edges import apart_middle


@pytest.fixture(scope="module")
def free_hand_plan():
    P = ir.load_shape("builtin:star-128")
    sg = ir.switching_graph(P, 20, hand=ir.Hand.free(perimeter=P.perimeter))
    s, g = ir.example_query(sg)
    return P, ir.plan_regrasp(sg, s, g)


def _switch_gaps(plan):
    """Per switch, the circular gaps from the placed finger to the kept and released ones."""
    L = plan.perimeter
    pos = {int(k): v for k, v in plan.start.items()}
    gaps = []
    for st in plan.steps:
        if st["kind"] == "align":
            f, g = st["fingers"]
            pos[f], pos[g] = st["path"][-1]
        else:
            gaps.append([abs(math.remainder(st["at"] - pos[q], L))
                         for q in (st["keep"], st["release"])])
            pos[st["place"]] = st["at"]
            pos.pop(st["release"])
    return np.array(gaps)


def test_a_switch_places_the_finger_apart_at_zero_separation(free_hand_plan):
    P, plan = free_hand_plan
    gaps = _switch_gaps(plan)
    assert len(gaps) >= 3
    # a real gap (the pieces' cross-sections coincide here: the middle would be the contact)
    assert gaps.min() > 1e-3 * plan.perimeter, gaps
    assert ir.check_plan(P, 20, plan).ok


def _on_released(plan):
    """The plan with its last switch's placed finger put on the released finger's contact."""
    d = plan.to_dict()
    pos = {int(k): v for k, v in d["start"].items()}
    last = None
    for k, st in enumerate(d["steps"]):
        if st["kind"] == "align":
            pos[st["fingers"][0]], pos[st["fingers"][1]] = st["path"][-1]
        else:
            last = (k, pos[st["release"]])
            pos[st["place"]] = st["at"]
            pos.pop(st["release"])
    k, x = last
    d["steps"][k]["at"] = x
    return d


@pytest.mark.parametrize("with_hand", [True, False])
def test_the_checker_rejects_coincident_contacts(free_hand_plan, with_hand):
    P, plan = free_hand_plan
    if not with_hand:       # a free-finger plan (format /1) of the same query
        sg = ir.switching_graph(P, 20)
        plan = ir.plan_regrasp(sg, *ir.example_query(sg))
        assert plan.hand is None and plan.num_switches >= 1
    assert ir.check_plan(P, 20, plan).ok
    rep = ir.check_plan(P, 20, _on_released(plan))
    assert not rep.ok
    assert any("two fingertips cannot share one point" in p for p in rep.problems), rep.problems


def test_apart_middle_keeps_away_from_every_copy():
    y = apart_middle(np.array([0.0, 5.0, 0.0]), np.array([4.0, 9.0, 1.0]),
                     np.array([[2.0, 2.0], [17.0, 26.0], [5.0, 6.0]]), 10.0)
    np.testing.assert_allclose(y, [1.0, 8.0, 0.5])


@pytest.mark.parametrize("hand", [None, "free"])
def test_not_force_closure_names_the_angle(hand):
    """Issue 25, item 13 (the library's messages)."""
    h = None if hand is None else ir.Hand.free()
    sg = ir.switching_graph("builtin:star-40", 20, hand=h)
    start = (1.0, 2.0) if h is None else {2: 1.0, 3: 2.0}
    with pytest.raises(ir.NotForceClosure, match=r"not strictly force closure at half-angle 20 deg"):
        ir.plan_regrasp(sg, start, (3.0, 4.0))


def test_wording_for_people():
    """Issue 25, item 15: str(plan) is its text, a still finger stays, no Python parameter in a
    command-line message."""
    sg = ir.switching_graph("builtin:rectangle", 10)
    plan = ir.plan_regrasp(sg, (1.0, 4.0), (1.1, 4.0))
    text = str(plan)
    assert text.startswith("plan (fewest): 0 switch(es)") and "Plan(" not in text
    assert "finger 2 stays on arc length 4" in text and "slides from arc length 4" not in text
    assert "finger 2 stays on edge" in plan.describe(sg.polygon)
    back = ir.Plan(6.0, 10.0, "fewest", {"1": 1.0, "2": 4.0}, {"u": 1.1, "w": 4.0}, None,
                   [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.05, 4.05],
                                                                  [1.1, 4.0]]}])
    assert "finger 2 slides away and back to arc length 4\n" in str(back) + "\n"
    with pytest.raises(ir.InvalidInputError, match=r"farther than .* \(1% of the perimeter\): "
                                                   r"give contact points on the outline$"):
        ir.grasp_at_points(sg.polygon, (-5.0, -5.0), (1.0, 1.0))
