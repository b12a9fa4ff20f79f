"""The independent plan checker: good plans pass, every kind of broken plan is caught."""

import copy
import json

import numpy as np
import pytest

import icr_regrasp as ir
from oracle import force_closure


@pytest.fixture(scope="module")
def case():
    sg = ir.switching_graph("builtin:star-40", 15)
    s, g = ir.example_query(sg)
    plan = ir.plan_regrasp(sg, s, g)
    assert plan.num_switches >= 2
    return sg, plan.to_dict()


def problems(sg, d):
    return ir.check_plan(sg.polygon, 15, json.dumps(d)).problems


def first_switch(d):
    return next(k for k, s in enumerate(d["steps"]) if s["kind"] == "switch")


def test_good_plan_passes_in_all_forms(case):
    sg, d = case
    for form in (d, json.dumps(d), ir.Plan.from_dict(d)):
        rep = ir.check_plan(sg.polygon, 15, form)
        assert rep.ok and bool(rep) and rep.problems == []
        assert rep.num_switches >= 2 and rep.num_aligns == rep.num_switches + 1
        assert rep.num_grasps_tested > 10
    assert str(rep).startswith("OK")


def test_every_sample_really_is_force_closure(case):
    """The checker's samples agree with the tests' own oracle (both are direct tests)."""
    sg, d = case
    for st in d["steps"]:
        if st["kind"] == "align":
            P = np.asarray(st["path"])
            t = np.linspace(0, 1, 50)[:, None]
            for a, b in zip(P[:-1], P[1:]):
                S = a + t * (b - a)
                assert force_closure(sg.polygon.vertices, S[:, 0], S[:, 1], 15).all()


def test_moved_kept_finger(case):
    sg, d = case
    d = copy.deepcopy(d)
    k = first_switch(d)
    keep = d["steps"][k]["keep"]
    nxt = d["steps"][k + 1]
    i = nxt["fingers"].index(keep)
    nxt["path"][0][i] += 0.01 * d["perimeter"]
    p = problems(sg, d)
    assert any(f"steps[{k + 1}]" in x and "the path starts at" in x for x in p)


def test_point_outside_force_closure(case):
    sg, d = case
    d = copy.deepcopy(d)
    st = next(s for s in d["steps"] if s["kind"] == "align" and len(s["path"]) >= 2)
    a = st["path"][0]
    st["path"].insert(1, [a[0] + 0.25 * d["perimeter"], a[1]])
    p = problems(sg, d)
    assert any("path[0]-path[1]" in x and "not force closure" in x for x in p)


def test_thin_excursion_between_samples_is_caught(case):
    """A detour that leaves G only briefly is caught by the dense sampling."""
    sg, d = case
    d = copy.deepcopy(d)
    L = d["perimeter"]
    st = next(s for s in d["steps"] if s["kind"] == "align")
    u, w = st["path"][0]
    # find an offset that leaves force closure, along w
    off = next(o for o in np.linspace(0.001, 0.2, 400) * L
               if not ir.is_force_closure(sg.polygon, u, w + o, 15))
    st["path"][1:1] = [[u, w + 1.5 * off], [u, w]]
    assert any("not force closure" in x for x in problems(sg, d))


def test_wrong_goal(case):
    sg, d = case
    d = copy.deepcopy(d)
    d["goal"]["u"] += 0.05 * d["perimeter"]
    assert any(x.startswith("goal:") for x in problems(sg, d))


def test_wrong_start(case):
    sg, d = case
    d = copy.deepcopy(d)
    d["start"]["1"], d["start"]["2"] = d["start"]["2"], d["start"]["1"]
    assert any("steps[0]" in x and "path starts at" in x for x in problems(sg, d))


def test_placed_finger_not_free_and_released_not_grasping(case):
    sg, d = case
    d1 = copy.deepcopy(d)
    k = first_switch(d1)
    st = d1["steps"][k]
    st["place"], st["release"] = st["release"], st["place"]
    p = problems(sg, d1)
    assert any("is not the free finger" in x for x in p)
    assert any("released finger" in x and "not grasping" in x for x in p)


def test_switch_to_a_non_force_closure_grasp(case):
    sg, d = case
    d = copy.deepcopy(d)
    k = first_switch(d)
    d["steps"][k]["at"] += 0.3 * d["perimeter"]
    p = problems(sg, d)
    assert any(f"steps[{k}]" in x and "new grasp" in x for x in p)


def test_squares_are_certified():
    sg = ir.switching_graph("builtin:rectangle", 10)
    L = sg.perimeter
    base = {"format": "icr-regrasp-plan/1", "perimeter": L, "half_angle_deg": 10.0,
            "objective": "robust", "start": {"1": 1.0, "2": 4.0}, "goal": {"u": 1.0, "w": 4.0},
            "robustness": None,
            "steps": [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0]]}]}
    assert ir.check_plan(sg.polygon, 10, base).ok
    # a made-up switch on the rectangle: keep finger 1 at u = 1 and place finger 3 at w = 4
    # (the same point: a degenerate but valid switch), with a square that is small enough
    t_ok = 0.5 * sg.icr(1.0, 4.0)
    sw = {"kind": "switch", "keep": 1, "release": 2, "place": 3, "at": 4.0, "margin": t_ok,
          "squares": [[1.0, 4.0, t_ok], [1.0, 4.0, t_ok]]}
    d = copy.deepcopy(base)
    d["steps"].append(sw)
    d["robustness"] = t_ok
    rep = ir.check_plan(sg.polygon, 10, d)
    assert rep.ok, rep.problems
    assert rep.num_square_points > 0
    # too large: the square leaves the grasp set
    big = 3 * sg.icr(1.0, 4.0)
    d["steps"][1] = dict(sw, margin=big, squares=[[1.0, 4.0, big], [1.0, 4.0, big]])
    d["robustness"] = big
    assert any("not force closure" in x and "squares[0]" in x for x in problems_at(sg, d))
    # squares not at the fingers
    d["steps"][1] = dict(sw, squares=[[1.1, 4.0, t_ok], [1.1, 4.0, t_ok]])
    d["robustness"] = t_ok
    assert any("kept coordinate" in x for x in problems_at(sg, d))
    # robustness that is not the smallest margin
    d["steps"][1] = sw
    d["robustness"] = 2 * t_ok
    assert any(x.startswith("robustness") for x in problems_at(sg, d))


def problems_at(sg, d):
    return ir.check_plan(sg.polygon, sg.half_angle_deg, d).problems


def test_mismatched_object_and_angle(case):
    sg, d = case
    other = ir.load_shape("builtin:gear-48")
    p = ir.check_plan(other, 15, d).problems
    assert any(x.startswith("perimeter") for x in p)
    p = ir.check_plan(sg.polygon, 10, d).problems
    assert any(x.startswith("half_angle_deg") for x in p)


def test_raise_on_error_and_bad_input(case):
    sg, d = case
    d = copy.deepcopy(d)
    d["goal"]["u"] += 1.0
    with pytest.raises(ir.PlanCheckError, match="goal"):
        ir.check_plan(sg.polygon, 15, d, raise_on_error=True)
    with pytest.raises(ir.PlanFormatError, match="format"):
        ir.check_plan(sg.polygon, 15, {"format": "x"})
    with pytest.raises(ir.PlanFormatError, match="expected a Plan"):
        ir.check_plan(sg.polygon, 15, 42)
    with pytest.raises(ir.InvalidInputError, match="half_angle_deg"):
        ir.check_plan(sg.polygon, 95, d)


def test_vertex_crossings_are_found():
    """The split points of a segment: every vertex and vertex-zone line it crosses, once."""
    from icr_regrasp.checker import _Cones

    P = ir.load_shape("builtin:regular-6")
    L = P.perimeter
    geo = _Cones(P, np.radians(15))
    lo, hi = np.array([0.5, 3.5, 2.0, -7.25]), np.array([2.5, 5.5 + L, 2.0, 1.0 + 2 * L])
    k, M = geo.crossings(geo.vmarks, lo, hi)
    for j in range(len(lo)):
        brute = [x + m * L for m in range(-3, 5) for x in P.cumulative[:-1] if lo[j] < x + m * L < hi[j]]
        assert np.allclose(np.sort(M[k == j]), sorted(brute))
    assert sorted(M[k == 0].tolist()) == pytest.approx([1.0, 2.0])
    assert np.sum(k == 1) == 8 and np.sum(k == 2) == 0
    k, M = geo.crossings(geo.zmarks, lo[:1], hi[:1])
    z = P.tolerance.length(L)
    assert M.tolist() == pytest.approx([1 - z, 1, 1 + z, 2 - z, 2, 2 + z], abs=1e-15)
