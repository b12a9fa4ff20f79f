"""The independent plan checker: good plans pass, every kind of broken plan is caught."""

import copy
import json
import math
import re
import time
import warnings

import numpy as np
import pytest
from conftest import C_SHAPE, L_SHAPE
from oracle import force_closure

import icr_regrasp as ir


@pytest.fixture(scope="module")
def case():
    sg = ir.switching_graph("builtin:star-40", 15)
    s, g = ir.example_query(sg)
    plan = ir.plan_regrasp(sg, s, g)
    assert plan.num_switches >= 2
    d = plan.to_dict()
    for st in d["steps"]:       # straight align paths get their midpoint (the plan stays valid)
        if st["kind"] == "align" and len(st["path"]) == 2:
            st["path"].insert(1, [float(x) for x in np.mean(st["path"], axis=0)])
    return sg, d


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
    # a made-up switch on the rectangle: keep finger 1 at u = 1, release finger 2 at w = 4
    # and place finger 3 just beside it, with squares that are small enough
    t_ok = 0.5 * sg.icr(1.0, 4.0)
    x3 = 4.0 + 0.25 * t_ok
    sw = {"kind": "switch", "keep": 1, "release": 2, "place": 3, "at": x3, "margin": t_ok,
          "squares": [[1.0, 4.0, t_ok], [1.0, x3, t_ok]]}
    d = copy.deepcopy(base)
    d["steps"].append(sw)
    d["robustness"], d["goal"] = t_ok, {"u": 1.0, "w": x3}
    rep = ir.check_plan(sg.polygon, 10, d)
    assert rep.ok, rep.problems
    assert rep.num_square_points > 0
    # too large: the square leaves the grasp set
    big = 3 * sg.icr(1.0, 4.0)
    d["steps"][1] = dict(sw, margin=big, squares=[[1.0, 4.0, big], [1.0, x3, big]])
    d["robustness"] = big
    assert any("not force closure" in x and "squares[0]" in x for x in problems_at(sg, d))
    # squares not at the fingers
    d["steps"][1] = dict(sw, squares=[[1.1, 4.0, t_ok], [1.1, x3, t_ok]])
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
    with pytest.raises(ir.ShapeMismatchError, match=r"the plan is for another shape: .*perimeter"):
        ir.check_plan(other, 15, d)
    p = ir.check_plan(sg.polygon, 10, d).problems
    assert any(x.startswith("half_angle_deg") for x in p)


def test_a_plan_records_its_shape_and_refuses_another():
    """Issue 25, item 5: the fingerprint travels with the plan (optional: old files read)."""
    P = ir.load_shape("builtin:star-40")
    sg = ir.switching_graph(P, 15)
    plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    d = plan.to_dict()
    assert d["format"] == "icr-regrasp-plan/1" and d["shape"] == P.fingerprint
    assert ir.Plan.from_dict(d).shape == P.fingerprint
    assert ir.check_plan(P.transformed(angle=1.0, shift=(3.0, -2.0)), 15, d).ok
    # the same outline from another first vertex: same perimeter and vertex count, other plan
    with pytest.raises(ir.ShapeMismatchError, match=r"sha256 [0-9a-f]{16}; .* sha256"):
        ir.check_plan(P.transformed(first=1), 15, d)
    old = {k: v for k, v in d.items() if k != "shape"}         # files without it: as before
    assert ir.Plan.from_dict(old).shape is None and ir.check_plan(P, 15, old).ok
    with pytest.raises(ir.PlanFormatError, match=r"shape.vertices: expected an integer >= 3, got 2"):
        ir.Plan.from_dict(dict(d, shape=dict(d["shape"], vertices=2)))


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
    from icr_regrasp.check.cones import Cones as _Cones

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


# ------------------------------------------------------------ the exact method
ISSUE_SHAPE = [[0, 0], [1, 0], [1.00005, 0.00005], [1.00015, 0.00005], [1.0002, 0], [2, 0], [2, 1],
               [0, 1]]
SEAM_RECT = [[1, 0], [2, 0], [2, 1], [0, 1], [0, 0]]   # 2 x 1 rectangle, seam mid-bottom edge


def one_align(L, alpha, path, *, goal=None):
    """A plan of one align step along ``path`` (start and goal at its ends unless given)."""
    path = [[float(a), float(b)] for a, b in path]
    gu, gw = goal or path[-1]
    return {"format": "icr-regrasp-plan/1", "perimeter": L, "half_angle_deg": float(alpha),
            "objective": "fewest", "start": {"1": path[0][0], "2": path[0][1]},
            "goal": {"u": gu, "w": gw}, "robustness": None,
            "steps": [{"kind": "align", "fingers": [1, 2], "path": path}]}


def one_switch(L, alpha, c, x, t):
    """Hold (c, x), then switch in place with squares of half-side t: a vehicle for the square
    test (placing on the released contact is itself a problem, :func:`square_problems` skips it).
    """
    d = one_align(L, alpha, [(c, x)])
    d["objective"], d["robustness"] = "robust", t
    d["steps"].append({"kind": "switch", "keep": 1, "release": 2, "place": 3, "at": x, "margin": t,
                       "squares": [[c, x, t], [c, x, t]]})
    return d


def square_problems(P, alpha, d):
    """The problems of a :func:`one_switch` plan but its switch in place."""
    return [x for x in ir.check_plan(P, alpha, d).problems if "cannot share one point" not in x]


def step_problems(P, alpha, d, k=0):
    return [x for x in ir.check_plan(P, alpha, d).problems if x.startswith(f"steps[{k}]")]


def reported_t(msg):
    return float(re.search(r" t=([-+0-9.e]+)", msg).group(1))


def test_issue_counterexample_is_rejected_at_the_exact_parameter():
    P = ir.Polygon(ISSUE_SHAPE)
    a, b = np.array([0.9007, 4.09934]), np.array([1.10004, 3.90004])
    d = one_align(P.perimeter, 10, [a, b])
    (msg,) = step_problems(P, 10, d)
    assert re.search(r"steps\[0\] \(align fingers 1, 2\): the grasps just after \(1\.000000006\d*, "
                     r"4\.0000599\d*\) at path\[0\]-path\[1\] t=0\.49814\d+ are not force closure", msg)
    t = reported_t(msg)
    # the direct test agrees: force closure up to t (the finger leaves the zone of v_1), not just after
    X = a + (t + np.array([-1e-9, -1e-12, 1e-10, 1e-8, 1e-6]))[:, None] * (b - a)
    assert ir.is_force_closure(P, X[:, 0], X[:, 1], 10).tolist() == [True, True, False, False, False]
    with pytest.raises(ir.PlanCheckError, match=r"steps\[0\].*just after .* not force closure"):
        ir.check_plan(P, 10, d, raise_on_error=True)


def test_the_step_option_is_gone():
    P = ir.load_shape("builtin:rectangle")
    with pytest.raises(TypeError, match="step"):
        ir.check_plan(P, 10, one_align(6.0, 10, [(1.0, 4.0)]), step=1e-3)


def test_counts_are_exact_pieces():
    """Start, goal, two path points and one open sub-segment (no vertex on the way): 5 tests."""
    P = ir.load_shape("builtin:rectangle")
    rep = ir.check_plan(P, 10, one_align(6.0, 10, [(1.0, 4.0), (1.2, 3.8)]))
    assert rep.ok and rep.num_grasps_tested == 5 and rep.num_square_points == 0
    assert str(rep) == ("OK: 1 steps (1 align, 0 switch), 5 grasps and path pieces and 0 square "
                        "pieces tested exactly")
    # crossing one vertex adds its zone: 3 split points and 3 more sub-segments
    rep = ir.check_plan(P, 10, one_align(6.0, 10, [(0.5, 4.0), (0.5, 5.5)]))
    assert rep.num_grasps_tested == 5 + 6


PLAN_SHAPES = {"star-40": ("builtin:star-40", 15), "gear-48": ("builtin:gear-48", 20),
               "lshape": (L_SHAPE, 20), "cshape": (C_SHAPE, 20), "blob-60": ("builtin:blob-60", 15)}


@pytest.fixture(scope="module")
def graphs():
    return {k: ir.switching_graph(s if isinstance(s, str) else ir.Polygon(s), a)
            for k, (s, a) in PLAN_SHAPES.items()}


def random_plans(sg, objective, count, seed):
    """Planner plans between random force-closure grasps of one component."""
    rng = np.random.default_rng(seed)
    P, L = sg.polygon, sg.perimeter
    U = rng.uniform(0, L, (3000, 2))
    G = U[ir.is_force_closure(P, U[:, 0], U[:, 1], sg.half_angle_deg)]
    plans = []
    for k in range(0, len(G) - 1, 2):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                plans.append(ir.plan_regrasp(sg, tuple(G[k]), tuple(G[k + 1]), objective=objective))
        except ir.NoRegraspSequence:
            continue
        if len(plans) == count:
            break
    return plans


@pytest.mark.parametrize("objective", ["fewest", "robust"])
@pytest.mark.parametrize("name", list(PLAN_SHAPES))
def test_random_planner_plans_pass(graphs, name, objective):
    sg = graphs[name]
    plans = random_plans(sg, objective, 4, seed=len(name))
    assert plans
    for plan in plans:
        rep = ir.check_plan(sg.polygon, sg.half_angle_deg, plan)
        assert rep.ok, rep.problems
        if objective == "robust" and plan.num_switches:
            assert rep.num_square_points > 0
    if name in ("gear-48", "lshape", "cshape"):
        assert any(p.num_switches for p in plans)


def boundary_offset(P, alpha, u, w, L):
    """Smallest o > 0 (to 1e-13 L) with (u, w + o) not force closure, by bisection on the oracle."""
    grid = np.linspace(1e-4, 0.3, 3000) * L
    bad = ~force_closure(P.vertices, np.full(len(grid), u), w + grid, alpha)
    hi = grid[np.argmax(bad)]
    lo = 0.0
    while hi - lo > 1e-13 * L:
        mid = 0.5 * (lo + hi)
        if force_closure(P.vertices, [u], [w + mid], alpha)[0]:
            lo = mid
        else:
            hi = mid
    return hi


def test_point_moved_a_little_outside(case):
    sg, d = case
    d = copy.deepcopy(d)
    L = d["perimeter"]
    k, st = max(((k, s) for k, s in enumerate(d["steps"]) if s["kind"] == "align"),
                key=lambda ks: np.abs(np.diff(ks[1]["path"], axis=0)).sum())
    if len(st["path"]) < 3:       # a straight align path: its midpoint becomes path[1]
        st["path"].insert(1, list(np.mean(st["path"][:2], axis=0)))
    u, w = st["path"][1]
    o = boundary_offset(sg.polygon, 15, u, w, L)
    st["path"][1] = [u, w + o + 1e-7 * L]
    p = step_problems(sg.polygon, 15, d, k)
    assert len(p) == 1 and re.search(r"path\[[01]\]-path\[[12]\] t=.* not force closure", p[0])
    st["path"][1] = [u, w + o - 1e-7 * L]       # just inside: still valid
    assert step_problems(sg.polygon, 15, d, k) == []


def test_short_excursion_out_of_force_closure(case):
    """Out to a point 4e-5 L beyond the boundary and back (8e-5 L outside in all), caught where it
    crosses the boundary; the issue's example is a short exit in the middle of one segment."""
    sg, d = case
    d = copy.deepcopy(d)
    L = d["perimeter"]
    k, st = next((k, s) for k, s in enumerate(d["steps"]) if s["kind"] == "align")
    u, w = st["path"][0]
    o = boundary_offset(sg.polygon, 15, u, w, L)
    st["path"][1:1] = [[u, w + o + 4e-5 * L], [u, w]]
    (msg,) = step_problems(sg.polygon, 15, d, k)
    assert "path[0]-path[1]" in msg and "not force closure" in msg
    assert reported_t(msg) == pytest.approx(o / (o + 4e-5 * L), abs=1e-9)


@pytest.fixture(scope="module")
def robust_case():
    sg = ir.switching_graph("builtin:star-40", 15)
    s, g = ir.example_query(sg)
    plan = ir.plan_regrasp(sg, s, g, objective="robust")
    assert plan.num_switches >= 2 and plan.robustness > 0
    return sg, plan.to_dict()


@pytest.mark.parametrize("delta, ok", [(1e-6, False), (-1e-6, True)])
def test_square_enlarged_beyond_its_certified_size(robust_case, delta, ok):
    """Squares at the exact size + 1e-6 L fail, at the exact size - 1e-6 L pass."""
    sg, d = robust_case
    d = copy.deepcopy(d)
    L = d["perimeter"]
    k = first_switch(d)
    st = d["steps"][k]
    (c, xa, _), (_, xb, _) = st["squares"]
    t = min(sg.icr(c, xa), sg.icr(c, xb)) + delta * L
    st["margin"] = t
    st["squares"] = [[c, xa, t], [c, xb, t]]
    d["robustness"] = min(s["margin"] for s in d["steps"] if s["kind"] == "switch")
    p = problems(sg, d)
    if ok:
        assert p == []
    else:
        assert 1 <= len(p) <= 2
        assert all(re.search(rf"steps\[{k}\].*squares\[[01]\].*not force closure", x) for x in p)


def test_robust_plan_passes_and_counts_square_pieces(robust_case):
    sg, d = robust_case
    rep = ir.check_plan(sg.polygon, 15, d)
    assert rep.ok and rep.num_square_points >= 2


def test_seam_crossing_path_and_square():
    P = ir.Polygon(SEAM_RECT)
    L = P.perimeter                                   # 6; u = 0 is the middle of the bottom edge
    good = one_align(L, 10, [(0.1, 2.9), (-0.1, 3.1)])  # across the seam, unwrapped
    assert ir.check_plan(P, 10, good).ok
    long_way = one_align(L, 10, [(0.1, 2.9), (L - 0.1, 3.1)])   # the same ends, around the object
    (msg,) = step_problems(P, 10, long_way)
    assert "path[0]-path[1]" in msg and "not force closure" in msg
    assert 0 < reported_t(msg) < 0.2
    # the square at (0, 3) wraps across the seam; its exact size is tan(10°) / 2
    size = math.tan(math.radians(10)) / 2
    assert not square_problems(P, 10, one_switch(L, 10, 0.0, 3.0, size))
    assert not square_problems(P, 10, one_switch(L, 10, L, 3.0 - L, size - 1e-6))
    p = square_problems(P, 10, one_switch(L, 10, 0.0, 3.0, size + 1e-6 * L))
    assert len(p) == 2 and all("holds grasps that are not force closure" in x for x in p)


def test_square_meeting_the_diagonal_is_rejected_at_once():
    P = ir.load_shape("builtin:rectangle")
    p = ir.check_plan(P, 10, one_switch(6.0, 10, 1.0, 4.0, 1.6)).problems
    assert any("both fingers at the same place" in x for x in p)


def test_finger_held_at_a_vertex_uses_either_cone():
    """Along the cell line u = L_1 (finger 1 on the corner (2, 0)) the vertex convention of the
    direct test holds at every point, and the path ends where the direct test says."""
    P = ir.load_shape("builtin:rectangle")
    w = np.linspace(3.0, 5.0, 20001)
    ok = ir.is_force_closure(P, np.full(len(w), 2.0), w, 20)
    inside = w[ok]
    lo, hi = inside.min(), inside.max()
    assert ok[(w > lo) & (w < hi)].all() and hi - lo > 0.1
    assert ir.check_plan(P, 20, one_align(6.0, 20, [(2.0, lo + 1e-3), (2.0, hi - 1e-3)])).ok
    z = P.tolerance.length(6.0)
    assert ir.check_plan(P, 20, one_align(6.0, 20, [(2.0 + 0.5 * z, lo + 1e-3),
                                                    (2.0 - 0.5 * z, hi - 1e-3)])).ok
    (msg,) = step_problems(P, 20, one_align(6.0, 20, [(2.0, lo + 1e-3), (2.0, hi + 1e-3)]))
    t = reported_t(msg)
    assert lo + 1e-3 + t * (hi - lo) == pytest.approx(hi, abs=2e-4)


def test_vertex_crossing_inside_force_closure_passes():
    P = ir.Polygon([[0, 0], [1, 0], [2, 0.02], [2, 1], [0, 1]])   # a slight bend at (1, 0)
    L = P.perimeter
    top = P.cumulative[3]                             # top edge runs from (2, 1) to (0, 1)

    def above(x):                                     # arc length of the top point above x
        return top + (2 - x)

    path = [(0.9, above(0.9)), (P.cumulative[1] + 0.1, above(1.1))]
    S = np.linspace(0, 1, 2001)[:, None] * np.subtract(path[1], path[0]) + path[0]
    assert force_closure(P.vertices, S[:, 0], S[:, 1], 20).all()
    rep = ir.check_plan(P, 20, one_align(L, 20, path))
    assert rep.ok and rep.num_grasps_tested > 5


ORACLE_SHAPES = {"issue": (ISSUE_SHAPE, 10), "lshape": (L_SHAPE, 20), "cshape": (C_SHAPE, 20),
                 "star-40": ("builtin:star-40", 15), "gear-48": ("builtin:gear-48", 20)}


@pytest.mark.parametrize("name", list(ORACLE_SHAPES))
def test_exact_checker_agrees_with_dense_oracle_on_random_segments(name):
    shape, alpha = ORACLE_SHAPES[name]
    P = ir.load_shape(shape) if isinstance(shape, str) else ir.Polygon(shape)
    L = P.perimeter
    rng = np.random.default_rng(2024)
    U = rng.uniform(0, L, (20000, 2))
    starts = U[force_closure(P.vertices, U[:, 0], U[:, 1], alpha)][:40]
    s = np.linspace(0, 1, 20001)
    passed = failed = 0
    for a in starts:
        b = a + rng.uniform(-0.04, 0.04, 2) * L
        S = a + s[:, None] * (b - a)
        dense = force_closure(P.vertices, S[:, 0], S[:, 1], alpha)
        p = step_problems(P, alpha, one_align(L, alpha, [a, b]))
        if not p:
            assert dense.all()                  # exact pass => every dense sample passes
            passed += 1
            continue
        failed += 1
        t = reported_t(p[0])
        assert dense[s < t - 1e-9].all()        # nothing fails before the reported parameter
        near = a + (t + np.array([0.0, 1e-12, 1e-10, 1e-8]))[:, None] * (b - a)
        assert not force_closure(P.vertices, near[:, 0], near[:, 1], alpha).all()
    assert passed and failed


@pytest.mark.parametrize("name", ["lshape", "star-40", "gear-48"])
def test_exact_squares_agree_with_dense_oracle(name):
    shape, alpha = ORACLE_SHAPES[name]
    P = ir.load_shape(shape) if isinstance(shape, str) else ir.Polygon(shape)
    L = P.perimeter
    rng = np.random.default_rng(99)
    U = rng.uniform(0, L, (20000, 2))
    centres = U[force_closure(P.vertices, U[:, 0], U[:, 1], alpha)][:30]
    g = np.linspace(-1, 1, 151)[1:-1]
    du, dw = (x.ravel() for x in np.meshgrid(g, g, indexing="ij"))
    passed = failed = 0
    for c, x in centres:
        t = rng.uniform(0.0005, 0.02) * L
        dense = force_closure(P.vertices, c + t * du, x + t * dw, alpha)
        p = [q for q in ir.check_plan(P, alpha, one_switch(L, alpha, c, x, t)).problems
             if "squares[" in q]
        if p:
            failed += 1
        else:
            assert dense.all()
            passed += 1
        if not dense.all():
            assert p
    assert passed and failed


def test_uncovered_interval_union():
    from icr_regrasp.check.cones import _uncovered

    one = np.ones(4)
    # row 0 positive on (-inf, 0.6), row 1 on (0.4, inf): together they cover (0, 1)
    Fa = np.array([[1, 1, 1, 0.6], [1, 1, 1, -0.4]])
    Fb = np.array([[1, 1, 1, -0.4], [1, 1, 1, 0.6]])
    assert _uncovered(Fa, Fb) is None
    # touching at 0.5 exactly: the point 0.5 is in neither open interval
    Fa = np.array([[1, 1, 1, 0.5], [1, 1, 1, -0.5]])
    Fb = np.array([[1, 1, 1, -0.5], [1, 1, 1, 0.5]])
    assert _uncovered(Fa, Fb) == 0.5
    # zero at the start: positive on the open piece; zero at both ends: nowhere
    assert _uncovered(np.array([[0, 1, 1, 1]]), np.array([[1, 1, 1, 1]])) is None
    assert _uncovered(np.array([[0, 1, 1, 1]]), np.array([[0, 1, 1, 1]])) == 0.0
    assert _uncovered(np.array([-one]), np.array([one])) == 0.0


# ------------------------------------------------------------------ work bounds
def test_point_moved_by_1e9_is_refused_quickly(case):
    sg, d = case
    d = copy.deepcopy(d)
    st = next(s for s in d["steps"] if s["kind"] == "align" and len(s["path"]) >= 3)
    st["path"][1][0] += 1e9
    t0 = time.perf_counter()
    with pytest.raises(ir.TooLargeError, match=r"steps\[\d+\]\.path\[1\]\[0\]: .* farther than 1000·L"):
        ir.check_plan(sg.polygon, 15, d)
    assert time.perf_counter() - t0 < 1.0


def test_travel_limits(case):
    sg, d = case
    L = d["perimeter"]
    d1 = copy.deepcopy(d)
    st = next(s for s in d1["steps"] if s["kind"] == "align" and len(s["path"]) >= 3)
    st["path"][1][0] += 60 * L                        # out and back: 120 L
    t0 = time.perf_counter()
    with pytest.raises(ir.TooLargeError, match=r"path: the fingers travel .*·L, more than the "
                                               r"checker's limit of 100·L per align step"):
        ir.check_plan(sg.polygon, 15, d1)
    assert time.perf_counter() - t0 < 1.0
    u, w = d["start"]["1"], d["start"]["2"]
    many = one_align(L, 15, [(u, w), (u + 45 * L, w), (u, w)])
    many["steps"] *= 3                                # 3 x 90 L = 270 L > 200 L
    with pytest.raises(ir.TooLargeError, match=r"steps\[2\]\.path: .* limit of 200·L = .* in all"):
        ir.check_plan(sg.polygon, 15, many)


def test_count_limits(monkeypatch):
    import icr_regrasp.check.checker as ck

    P = ir.load_shape("builtin:rectangle")
    d = one_align(6.0, 10, [(1.0, 4.0)] * 11)
    monkeypatch.setattr(ck, "MAX_PATH_POINTS", 10)
    with pytest.raises(ir.TooLargeError, match=r"steps\[0\]\.path: .* more than 10 path points"):
        ir.check_plan(P, 10, d)
    monkeypatch.setattr(ck, "MAX_STEPS", 2)
    d = one_align(6.0, 10, [(1.0, 4.0)])
    d["steps"] *= 3
    with pytest.raises(ir.TooLargeError, match="steps: 3 steps, more than the checker's limit 2"):
        ir.check_plan(P, 10, d)


@pytest.mark.parametrize("field, where", [("margin", r"steps\[1\]\.margin"),
                                          ("square", r"steps\[1\]\.squares\[1\]\[2\]"),
                                          ("robustness", "robustness")])
def test_half_sides_beyond_the_perimeter_are_refused(field, where):
    P = ir.load_shape("builtin:rectangle")
    d = one_switch(6.0, 10, 1.0, 4.0, 0.05)
    if field == "margin":
        d["steps"][1]["margin"] = 7.0
    elif field == "square":
        d["steps"][1]["squares"][1][2] = 1e300
    else:
        d["robustness"] = 6.5
    with pytest.raises(ir.PlanFormatError, match=where + r": .* larger than the perimeter 6\.0"):
        ir.check_plan(P, 10, d)


def test_non_finite_values_in_a_plan_object_are_refused():
    P = ir.load_shape("builtin:rectangle")
    plan = ir.Plan.from_dict(one_align(6.0, 10, [(1.0, 4.0), (1.1, 3.9)]))
    plan.steps[0]["path"][1] = [math.nan, 3.9]
    with pytest.raises(ir.PlanFormatError, match=r"steps\[0\]\.path\[1\]\[0\]: expected a finite number"):
        ir.check_plan(P, 10, plan)
    plan.steps[0]["path"][1] = [1.1, 3.9]
    plan.start["1"] = math.inf
    with pytest.raises(ir.PlanFormatError, match=r"start\.1: expected a finite number, got inf"):
        ir.check_plan(P, 10, plan)


def test_long_valid_path_on_a_large_polygon_is_checked_in_bounded_time():
    """99 L of travel around a 2000-gon (antipodal fingers): ~600 000 pieces, each decided."""
    P = ir.load_shape("builtin:regular-2000")
    L = P.perimeter
    t0 = time.perf_counter()
    rep = ir.check_plan(P, 10, one_align(L, 10, [(0.0, L / 2), (49.5 * L, L / 2 + 49.5 * L)],
                                         goal=(0.0, L / 2)))
    assert rep.problems == [] and rep.num_grasps_tested > 500_000
    assert time.perf_counter() - t0 < 20
