"""Regrasp plans: random queries checked independently, BFS oracle, refusals, wrapping nodes, CLI."""

import json
import math
from collections import deque

import numpy as np
import pytest
from oracle import force_closure

import icr_regrasp as ir
from icr_regrasp.cli import main

# (shape spec, half-angle, number of random queries)
CASES = [
    ("builtin:blob-300", 15.0, 50),
    ("builtin:star-128", 20.0, 40),
    ("builtin:gear-200", 10.0, 30),
    ("builtin:blob-256", 20.0, 20),
    ("builtin:star-40", 15.0, 40),
    ("builtin:gear-48", 20.0, 40),
    ("builtin:regular-40", 10.0, 20),
    ("builtin:blob-60", 15.0, 20),
    ("lshape", 20.0, 30),
    ("cshape", 25.0, 30),
]


@pytest.fixture(scope="module")
def graphs():
    from conftest import C_SHAPE, L_SHAPE

    cache = {}

    def get(spec, alpha):
        key = (spec, alpha)
        if key not in cache:
            poly = {"lshape": lambda: ir.Polygon(L_SHAPE, name="lshape"),
                    "cshape": lambda: ir.Polygon(C_SHAPE, name="cshape")}.get(
                spec, lambda: ir.load_shape(spec))()
            cache[key] = ir.switching_graph(poly, alpha)
        return cache[key]

    return get


def oracle_grasps(poly, alpha, rng, k):
    """Random grasps the test oracle calls force closure (and the library agrees)."""
    L = poly.perimeter
    out = np.zeros((0, 2))
    while len(out) < k:
        p = rng.random((4000, 2)) * L
        keep = force_closure(poly.vertices, p[:, 0], p[:, 1], alpha)
        keep &= ir.is_force_closure(poly, p[:, 0], p[:, 1], alpha)
        out = np.vstack([out, p[keep]])
    return out[:k]


def bfs_switches(sg, start, goal, axes=("u", "w")):
    """Fewest switches, by a breadth-first search over (node, first finger, second finger)."""
    s = [(sg.node_at(start[0], start[1]), 1, 2), (sg.node_at(start[1], start[0]), 2, 1)]
    goal_nodes = {sg.node_at(goal[0], goal[1]), sg.node_at(goal[1], goal[0])}
    dist = {x: 0 for x in s}
    todo = deque(s)
    while todo:
        state = todo.popleft()
        v, f, g = state
        if v in goal_nodes:
            return dist[state]
        free = 6 - f - g
        for nb in sg.graph.neighbors(v):
            ax = sg.graph.edges[v, nb]["axes"]
            nxt = []
            if "u" in ax and "u" in axes:
                nxt.append((nb, f, free))   # keep the first finger, place the free one
            if "w" in ax and "w" in axes:
                nxt.append((nb, free, g))   # keep the second finger
            for x in nxt:
                if x not in dist:
                    dist[x] = dist[state] + 1
                    todo.append(x)
    return None


@pytest.mark.parametrize("spec,alpha,k", CASES)
def test_random_queries_pass_checker_and_match_bfs(graphs, spec, alpha, k):
    sg = graphs(spec, alpha)
    rng = np.random.default_rng(abs(hash((spec, alpha))) % 2**32)
    g = oracle_grasps(sg.polygon, alpha, rng, 2 * k)
    planned = refused = 0
    for start, goal in zip(g[0::2], g[1::2]):
        expect = bfs_switches(sg, start, goal)
        if expect is None:
            with pytest.raises(ir.NoRegraspSequence, match="component"):
                ir.plan_regrasp(sg, start, goal)
            cs = {sg.component_of(sg.node_at(*start)), sg.component_of(sg.node_at(start[1], start[0]))}
            cg = {sg.component_of(sg.node_at(*goal)), sg.component_of(sg.node_at(goal[1], goal[0]))}
            assert not (cs & cg)
            refused += 1
            continue
        plan = ir.plan_regrasp(sg, start, goal)
        assert plan.num_switches == expect
        report = ir.check_plan(sg.polygon, alpha, plan.to_json())
        assert report.ok, report.problems
        for st in plan.steps:
            if st["kind"] == "align":
                assert st["clearance"] > 0
        planned += 1
    assert planned + refused == k


def test_some_route_needs_a_w_switch(graphs):
    """A query whose fewest-switch route exists only with w-axis switches is planned and checked."""
    found = 0
    for spec, alpha in [("builtin:gear-48", 20.0), ("builtin:star-128", 20.0),
                        ("builtin:blob-300", 15.0)]:
        sg = graphs(spec, alpha)
        rng = np.random.default_rng(7)
        g = oracle_grasps(sg.polygon, alpha, rng, 120)
        for start, goal in zip(g[0::2], g[1::2]):
            both = bfs_switches(sg, start, goal)
            only_u = bfs_switches(sg, start, goal, axes=("u",))
            if both is not None and (only_u is None or only_u > both):
                plan = ir.plan_regrasp(sg, start, goal)
                assert plan.num_switches == both
                assert ir.check_plan(sg.polygon, alpha, plan).ok
                found += 1
    assert found > 0


def test_w_switch_steps_keep_the_second_finger(graphs):
    sg = graphs("builtin:gear-48", 20.0)
    kinds = set()
    rng = np.random.default_rng(3)
    g = oracle_grasps(sg.polygon, 20.0, rng, 80)
    for start, goal in zip(g[0::2], g[1::2]):
        plan = ir.plan_regrasp(sg, start, goal)
        steps = plan.steps
        for k, st in enumerate(steps):
            if st["kind"] == "switch":
                before, after = steps[k - 1], steps[k + 1]
                kinds.add(before["fingers"].index(st["keep"]))
                assert st["keep"] in after["fingers"] and st["place"] in after["fingers"]
                assert st["release"] not in after["fingers"]
    assert kinds == {0, 1}     # switches along u (first kept) and along w (second kept)


def test_wrapping_node_goes_around(graphs):
    sg = graphs("builtin:regular-40", 10.0)
    assert sg.num_nodes == 1 and bool(sg.nodes.wraps[0])
    L = sg.perimeter
    # opposite contacts on the regular 40-gon, turned by most of a circle
    start = (0.9 * L + 0.5, 0.4 * L + 0.5)
    turned = False
    for f in (0.2, 0.3, 0.7, 0.8):  # (0.5 would be the start with its fingers swapped)
        goal = ((start[0] + f * L) % L, (start[1] + f * L) % L)
        plan = ir.plan_regrasp(sg, start, goal)
        assert plan.num_switches == 0 and len(plan.steps) == 1
        assert ir.check_plan(sg.polygon, 10.0, plan).ok
        path = np.asarray(plan.steps[0]["path"])
        turned |= bool(path.max() > L or path.min() < 0)   # unwrapped: crossed a seam
        assert np.abs(path[-1] - path[0]).sum() > 0.2 * L
    assert turned


def test_same_node_is_one_align_step(graphs):
    sg = graphs("builtin:rectangle", 10.0)
    plan = ir.plan_regrasp(sg, (1.0, 4.0), (1.2, 3.8))
    assert [s["kind"] for s in plan.steps] == ["align"]
    st = plan.steps[0]
    first, last = (dict(zip(st["fingers"], st["path"][k])) for k in (0, -1))
    assert first == {1: 1.0, 2: 4.0} and sorted(last.values()) == [1.2, 3.8]
    # the goal with the fingers swapped is reached too (either finger on either position)
    plan2 = ir.plan_regrasp(sg, (1.0, 4.0), (3.8, 1.2))
    assert plan2.num_switches == 0 and ir.check_plan(sg.polygon, 10.0, plan2).ok


def test_refusals(graphs):
    sg = graphs("builtin:rectangle", 10.0)     # four nodes, no switching edge
    with pytest.raises(ir.NotForceClosure, match=r"start grasp \(u, w\) = \(1.0, 1.5\)"):
        ir.plan_regrasp(sg, (1.0, 1.5), (1.0, 4.0))
    with pytest.raises(ir.NotForceClosure, match="goal grasp"):
        ir.plan_regrasp(sg, (1.0, 4.0), (1.0, 1.5))
    with pytest.raises(ir.NoRegraspSequence, match=r"component\(s\) \[0, 2\] .* component\(s\) \[1, 3\]"):
        ir.plan_regrasp(sg, (1.0, 4.0), (2.5, 5.5))
    with pytest.raises(ir.InvalidInputError, match="objective"):
        ir.plan_regrasp(sg, (1.0, 4.0), (1.2, 3.8), objective="fast")
    with pytest.raises(ir.InvalidInputError, match="start must be a pair"):
        ir.plan_regrasp(sg, (1.0,), (1.2, 3.8))
    assert issubclass(ir.NoRegraspSequence, ir.IcrRegraspError)
    assert issubclass(ir.NotForceClosure, ir.IcrRegraspError)


def test_path_clearance_is_the_dense_minimum(graphs):
    sg = graphs("builtin:star-128", 20.0)
    rng = np.random.default_rng(5)
    g = oracle_grasps(sg.polygon, 20.0, rng, 20)
    L = sg.perimeter
    for start, goal in zip(g[0::2], g[1::2]):
        plan = ir.plan_regrasp(sg, start, goal)
        for st in plan.steps:
            if st["kind"] != "align" or len(st["path"]) < 2:
                continue
            P = np.asarray(st["path"])
            t = np.linspace(0, 1, 300)[:, None]
            S = np.concatenate([P[i] + t * (P[i + 1] - P[i]) for i in range(len(P) - 1)])
            dense = float(sg.icr(S[:, 0], S[:, 1]).min())
            assert st["clearance"] <= dense + 1e-9 * L
            assert dense - st["clearance"] <= 0.01 * L


def test_plan_json_roundtrip_and_format(graphs):
    sg = graphs("builtin:star-40", 15.0)
    s, g = ir.example_query(sg)
    plan = ir.plan_regrasp(sg, s, g)
    assert plan.num_switches >= 2
    d = json.loads(plan.to_json())
    assert set(d) == {"format", "perimeter", "half_angle_deg", "objective", "start", "goal",
                      "robustness", "steps", "shape"}      # "shape": optional (issue 25, item 5)
    assert d["shape"] == sg.polygon.fingerprint
    assert d["format"] == "icr-regrasp-plan/1" and d["objective"] == "fewest"
    assert d["start"] == {"1": s[0], "2": s[1]} and d["goal"] == {"u": g[0], "w": g[1]}
    assert d["robustness"] is None
    for st in d["steps"]:
        if st["kind"] == "align":
            assert {"kind", "fingers", "path"} <= set(st)
        else:
            assert set(st) == {"kind", "keep", "release", "place", "at", "margin", "squares"}
    back = ir.Plan.from_json(plan.to_json())
    assert back == plan and back.travel == pytest.approx(plan.travel)
    assert plan.travel > 0


@pytest.mark.parametrize("edit,match", [
    (lambda d: d.pop("steps"), "steps: missing"),
    (lambda d: d.update(perimeter=-1), "perimeter: expected a positive number"),
    (lambda d: d.update(objective="best"), "objective: expected one of"),
    (lambda d: d["steps"][0].update(fingers=[1, 1]), r"steps\[0\].fingers: two different"),
    (lambda d: d["steps"][0]["path"].append([1.0]), r"steps\[0\].path\[\d+\]: expected \[u, w\]"),
    (lambda d: d["steps"][1].update(place=7), r"steps\[1\].place: expected a finger"),
    (lambda d: d["steps"][1].pop("at"), r"steps\[1\].at: missing"),
    (lambda d: d["steps"][1].update(squares=[[1, 2]]), r"steps\[1\].squares: expected"),
    (lambda d: d["start"].pop("2"), "start: expected"),
    (lambda d: d["steps"][0].update(kind="slide"), r"steps\[0\].kind"),
])
def test_from_json_names_the_bad_field(graphs, edit, match):
    sg = graphs("builtin:star-40", 15.0)
    s, g = ir.example_query(sg)
    d = ir.plan_regrasp(sg, s, g).to_dict()
    edit(d)
    with pytest.raises(ir.PlanFormatError, match=match):
        ir.Plan.from_json(json.dumps(d))


def test_from_json_not_json():
    with pytest.raises(ir.PlanFormatError, match="not valid JSON"):
        ir.Plan.from_json("{oops")


def test_describe_lists_contacts(graphs):
    sg = graphs("builtin:star-40", 15.0)
    s, g = ir.example_query(sg)
    text = ir.plan_regrasp(sg, s, g).describe(sg.polygon)
    assert "  1. align fingers" in text and "switch" in text and "edge " in text and "x=" in text


# ------------------------------------------------------------------ CLI
def test_cli_plan_and_check(tmp_path, capsys, graphs):
    sg = graphs("builtin:star-40", 15.0)
    s, g = ir.example_query(sg)
    out = tmp_path / "plan.json"
    rc = main(["plan", "builtin:star-40", "--half-angle", "15", "--start", f"{s[0]!r},{s[1]!r}",
               "--goal", f"{g[0]!r},{g[1]!r}", "--json", str(out)])
    text = capsys.readouterr().out
    assert rc == 0 and "switch" in text and "edge" in text
    plan = ir.Plan.from_json(out.read_text())
    assert plan.num_switches >= 2
    assert main(["check", str(out), "builtin:star-40", "--half-angle", "15"]) == 0
    assert capsys.readouterr().out.startswith("OK")
    d = plan.to_dict()
    d["goal"] = {"u": d["goal"]["u"] + 1.0, "w": d["goal"]["w"]}
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(d))
    assert main(["check", str(bad), "builtin:star-40", "--half-angle", "15"]) == 1
    assert "goal" in capsys.readouterr().out
    bad.write_text("{}")
    assert main(["check", str(bad), "builtin:star-40", "--half-angle", "15"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "format" in err
    assert main(["check", str(tmp_path / "missing.json"), "builtin:star-40"]) == 2


def test_cli_exit_codes(capsys):
    rc = main(["plan", "builtin:rectangle", "--half-angle", "10", "--start", "1,1.5", "--goal", "1,4"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "not strictly force closure" in err
    rc = main(["plan", "builtin:rectangle", "--half-angle", "10", "--start", "1,4", "--goal", "2.5,5.5"])
    err = capsys.readouterr().err
    assert rc == 3 and err.count("\n") == 1 and "component" in err
    with pytest.raises(SystemExit) as exc:   # argparse's own one-line error, exit 2
        main(["plan", "builtin:rectangle", "--half-angle", "10", "--start", "1;4", "--goal", "2,5"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "expected U,W" in err and "Traceback" not in err


def test_cli_demo_plans(capsys, tmp_path):
    rc = main(["demo", "--shape", "builtin:star-40", "--half-angle", "15", "--out-dir", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0 and "switch" in out and "independent check: OK" in out
    assert math.isfinite(len(out))


# ------------------------------------------------------------ robust plans
def switch_edges_of(sg, plan):
    """(a, b, axis) of every switch of a plan, from the grasps before and after it."""
    pos = {1: plan.start["1"], 2: plan.start["2"]}
    fingers = None
    out = []
    for st in plan.steps:
        if st["kind"] == "align":
            fingers = st["fingers"]
            pos.update(zip(fingers, st["path"][-1]))
        else:
            f, g = fingers
            axis = "u" if st["keep"] == f else "w"
            before = (pos[f], pos[g])
            after = (pos[f], st["at"]) if axis == "u" else (st["at"], pos[g])
            out.append((sg.node_at(*before), sg.node_at(*after), axis))
            pos[st["place"]] = st["at"]
    return out


@pytest.mark.parametrize("spec,alpha", [("builtin:gear-48", 20.0), ("builtin:star-40", 20.0)])
def test_robust_plans(graphs, spec, alpha):
    sg = graphs(spec, alpha)
    L = sg.perimeter
    rng = np.random.default_rng(11)
    g = oracle_grasps(sg.polygon, alpha, rng, 24)
    batch = {}
    checked = 0
    for start, goal in zip(g[0::2], g[1::2]):
        try:
            fewest = ir.plan_regrasp(sg, start, goal)
        except ir.NoRegraspSequence:
            with pytest.raises(ir.NoRegraspSequence):
                ir.plan_regrasp(sg, start, goal, objective="robust")
            continue
        lazy = ir.plan_regrasp(sg, start, goal, objective="robust", margins="lazy")
        rep = ir.check_plan(sg.polygon, alpha, lazy.to_json())
        assert rep.ok, rep.problems
        if lazy.num_switches:
            assert rep.num_square_points > 0
            ms = [s["margin"] for s in lazy.steps if s["kind"] == "switch"]
            assert lazy.robustness == min(ms) and all(
                s["squares"] is not None for s in lazy.steps if s["kind"] == "switch")
            # the fewest-switch plan with its switches at their best squares is no more robust
            best = [ir.optimal_switch(sg, a, b, axis=ax).value for a, b, ax in switch_edges_of(sg, fewest)]
            assert lazy.robustness >= min(best) - 1e-9 * L
            checked += 1
        else:
            assert lazy.robustness is None
        assert lazy.num_switches >= fewest.num_switches
        batch[(tuple(start), tuple(goal))] = lazy
    assert checked > 0
    # margins computed all at once give the same plans' robustness and switch counts
    fresh = ir.switching_graph(sg.polygon, alpha)
    for (start, goal), lazy in batch.items():
        b = ir.plan_regrasp(fresh, start, goal, objective="robust", margins="batch")
        assert b.num_switches == lazy.num_switches
        if lazy.robustness is not None:
            assert b.robustness == pytest.approx(lazy.robustness, abs=1e-9 * L)
        assert ir.check_plan(fresh.polygon, alpha, b).ok


def test_robust_is_the_widest_bottleneck(graphs):
    """Independent oracle: the largest bottleneck over all node paths (by brute force over
    thresholds of the exact margins) equals the robust plan's robustness."""
    import networkx as nx

    sg = graphs("builtin:gear-48", 20.0)
    m = ir.switch_margins(sg)
    L = sg.perimeter
    rng = np.random.default_rng(12)
    g = oracle_grasps(sg.polygon, 20.0, rng, 12)
    for start, goal in zip(g[0::2], g[1::2]):
        plan = ir.plan_regrasp(sg, start, goal, objective="robust")
        S = {sg.node_at(*start), sg.node_at(start[1], start[0])}
        T = {sg.node_at(*goal), sg.node_at(goal[1], goal[0])}
        if S & T:
            assert plan.num_switches == 0
            continue
        best = -1.0
        for t in sorted({r.value for r in m.values()}, reverse=True):
            h = nx.Graph([(a, b) for (a, b, _ax), r in m.items() if r.value >= t])
            if any(s in h and q in h and nx.has_path(h, s, q) for s in S for q in T):
                best = t
                break
        assert plan.robustness == pytest.approx(best, abs=1e-9 * L)


def test_cli_plan_robust(tmp_path, capsys, graphs):
    sg = graphs("builtin:gear-48", 20.0)
    s, g = ir.example_query(sg)
    out = tmp_path / "robust.json"
    rc = main(["plan", "builtin:gear-48", "--half-angle", "20", "--start", f"{s[0]!r},{s[1]!r}",
               "--goal", f"{g[0]!r},{g[1]!r}", "--objective", "robust", "--json", str(out)])
    text = capsys.readouterr().out
    assert rc == 0 and "robustness" in text and "margin" in text
    assert main(["check", str(out), "builtin:gear-48", "--half-angle", "20"]) == 0
    d = json.loads(out.read_text())
    assert d["objective"] == "robust" and d["robustness"] > 0


# ------------------------------------------------------------- networkx-style weight=
def _bfs_cost(sg, s_nodes, g_nodes, cost):
    """Least total switch cost by a plain Dijkstra over (node) written here."""
    import heapq

    dist = {v: 0.0 for v in s_nodes}
    heap = [(0.0, v) for v in s_nodes]
    while heap:
        d, v = heapq.heappop(heap)
        if d > dist.get(v, float("inf")):
            continue
        for w in sg.graph.neighbors(v):
            c = cost(v, w, sg.graph.edges[v, w])
            if c is None:
                continue
            if d + c < dist.get(w, float("inf")):
                dist[w] = d + c
                heapq.heappush(heap, (d + c, w))
    return min(dist.get(v, float("inf")) for v in g_nodes)


def test_weight_attribute_and_callable():
    sg = ir.switching_graph("builtin:star-128", 20)
    start, goal = ir.example_query(sg, min_switches=2)
    base = ir.plan_regrasp(sg, start, goal)
    for _a, _b, d in sg.graph.edges(data=True):
        d["unit"] = 1.0
    same = ir.plan_regrasp(sg, start, goal, weight="unit")
    assert same.num_switches == base.num_switches
    assert ir.check_plan(sg.polygon, 20, same).ok

    # a cost that prefers w-axis switches: the plan's total equals an independent Dijkstra
    def cost(a, b, d):
        return 1.0 if "w" in d["axes"] else 5.0

    plan = ir.plan_regrasp(sg, start, goal, weight=cost)
    assert ir.check_plan(sg.polygon, 20, plan).ok
    s_nodes = {sg.node_at(*start), sg.node_at(start[1], start[0])}
    g_nodes = {sg.node_at(*goal), sg.node_at(goal[1], goal[0])}
    assert plan.stats["cost"] == pytest.approx(_bfs_cost(sg, s_nodes, g_nodes, cost))


def test_weight_forbidding_edges():
    sg = ir.switching_graph("builtin:star-128", 20)
    start, goal = ir.example_query(sg, min_switches=2)
    s_nodes = {sg.node_at(*start), sg.node_at(start[1], start[0])}
    g_nodes = {sg.node_at(*goal), sg.node_at(goal[1], goal[0])}

    def only_u(a, b, d):           # forbid the edges that overlap on the w axis only
        return 1.0 if "u" in d["axes"] else None

    best = _bfs_cost(sg, s_nodes, g_nodes, only_u)
    if np.isfinite(best):
        plan = ir.plan_regrasp(sg, start, goal, weight=only_u)
        assert plan.stats["cost"] == pytest.approx(best)
        assert plan.num_switches == round(best)
        assert ir.check_plan(sg.polygon, 20, plan).ok
    else:
        with pytest.raises(ir.NoRegraspSequence, match="the weight forbids every route"):
            ir.plan_regrasp(sg, start, goal, weight=only_u)
    with pytest.raises(ir.NoRegraspSequence, match="the weight forbids every route"):
        ir.plan_regrasp(sg, start, goal, weight=lambda a, b, d: None)


@pytest.mark.parametrize("weight, match", [
    (lambda a, b, d: -1.0, "must be finite and >= 0, got -1.0"),
    (lambda a, b, d: "x", "is not a number: 'x'"),
    (3, "weight must be an edge attribute name or a callable, got 3"),
])
def test_weight_errors(weight, match):
    sg = ir.switching_graph("builtin:star-128", 20)
    start, goal = ir.example_query(sg, min_switches=1)
    with pytest.raises(ir.InvalidInputError, match=match):
        ir.plan_regrasp(sg, start, goal, weight=weight)


def test_weight_only_with_fewest():
    sg = ir.switching_graph("builtin:star-128", 20)
    start, goal = ir.example_query(sg, min_switches=1)
    with pytest.raises(ir.InvalidInputError, match="weight= goes with objective='fewest'"):
        ir.plan_regrasp(sg, start, goal, objective="robust", weight="unit")


def test_robust_margins_in_few_batches(graphs, monkeypatch, tmp_path):
    """Lazy margins are solved in a few batches (largest upper bounds first), every edge at
    most once; a disk cache gives the same plan on a fresh graph."""
    from icr_regrasp.planning import robust

    sg = ir.switching_graph("builtin:gear-48", 20.0)
    start, goal = ir.example_query(sg, min_switches=2)
    calls = []
    real = robust.switch_margins

    def counting(g, **kw):
        calls.append(list(kw["edges"]))
        return real(g, **kw)

    monkeypatch.setattr(robust, "switch_margins", counting)
    plan = ir.plan_regrasp(sg, start, goal, objective="robust", cache=tmp_path)
    solved = [e for c in calls for e in c]
    assert len(solved) == len(set(solved)) == plan.stats["margins_computed"]
    total = sum(len(d["axes"]) for _, _, d in sg.graph.edges(data=True))
    assert len(calls) <= 2 + math.ceil(math.log(max(total, 2)) / math.log(1.5))
    ref = ir.plan_regrasp(ir.switching_graph("builtin:gear-48", 20.0), start, goal,
                          objective="robust", margins="batch")
    assert plan.robustness == pytest.approx(ref.robustness, abs=1e-9 * sg.perimeter)
    calls.clear()
    again = ir.plan_regrasp(ir.switching_graph("builtin:gear-48", 20.0), start, goal,
                            objective="robust", cache=tmp_path)
    assert again.robustness == plan.robustness
# ------------------------------------------------------------ start = goal, tie-break, grasps
def test_start_equal_to_goal_gives_an_empty_plan(graphs):
    sg = graphs("builtin:rectangle", 10.0)
    for goal in [(1.0, 4.0), (4.0, 1.0), (1.0 + sg.perimeter, 4.0)]:
        plan = ir.plan_regrasp(sg, (1.0, 4.0), goal)
        assert plan.steps == [] and plan.num_switches == 0 and plan.travel == 0
        assert "already at the goal" in plan.describe(sg.polygon)
        assert ir.check_plan(sg.polygon, 10.0, plan).ok
        assert ir.Plan.from_json(plan.to_json()) == plan
    robust = ir.plan_regrasp(sg, (1.0, 4.0), (4.0, 1.0), objective="robust")
    assert robust.steps == [] and robust.robustness is None
    with pytest.raises(ir.NotForceClosure):          # still refused when not force closure
        ir.plan_regrasp(sg, (1.0, 1.5), (1.0, 1.5))


def test_plan_reader_allows_no_steps_only_at_the_goal(graphs):
    sg = graphs("builtin:rectangle", 10.0)
    d = ir.plan_regrasp(sg, (1.0, 4.0), (1.2, 3.8)).to_dict()
    d["steps"] = []
    with pytest.raises(ir.PlanFormatError, match="empty list is allowed only when the start is the goal"):
        ir.Plan.from_dict(d)
    d["goal"] = {"u": 4.0, "w": 1.0}
    assert ir.Plan.from_dict(d).steps == []
    with pytest.raises(ir.PlanFormatError, match="steps: expected a list"):
        ir.Plan.from_dict(dict(d, steps={}))


@pytest.mark.parametrize("spec, alpha", [("builtin:star-40", 20.0), ("builtin:gear-32", 20.0),
                                         ("builtin:gear-32", 15.0)])
def test_fewest_never_travels_more_than_robust_with_as_many_switches(graphs, spec, alpha):
    sg = graphs(spec, alpha)
    reps = ir.node_grasps(sg)
    rng = np.random.default_rng(11)
    L = sg.perimeter
    compared = 0
    for _ in range(40):
        a, b = rng.choice(len(reps), 2, replace=False)
        if reps[a]["component"] != reps[b]["component"]:
            continue
        s, g = (reps[a]["u"], reps[a]["w"]), (reps[b]["u"], reps[b]["w"])
        fewest = ir.plan_regrasp(sg, s, g)
        robust = ir.plan_regrasp(sg, s, g, objective="robust", margins="batch")
        assert fewest.num_switches <= robust.num_switches
        assert ir.check_plan(sg.polygon, alpha, fewest).ok
        if fewest.num_switches == robust.num_switches:
            compared += 1
            assert fewest.travel <= robust.travel + 1e-9 * L, (s, g)
    assert compared >= 3


def test_readme_star_query_fewest_travels_least(graphs):
    sg = graphs("builtin:star-128", 20.0)
    fewest = ir.plan_regrasp(sg, (80, 444.5), (661, 296.5))
    robust = ir.plan_regrasp(sg, (80, 444.5), (661, 296.5), objective="robust")
    assert fewest.num_switches == robust.num_switches == 2
    assert fewest.travel <= robust.travel
    assert ir.check_plan(sg.polygon, 20.0, fewest).ok


def test_tiny_clearance_is_noted():
    plan = ir.Plan(10.0, 15.0, "fewest", {"1": 1.0, "2": 4.0}, {"u": 1.5, "w": 3.5}, None,
                   [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.5, 3.5]],
                     "clearance": 0.5e-3 * 10.0}])
    assert "--objective robust" in plan.notes()[0] and "below 0.001·L" in plan.notes()[0]
    assert plan.notes()[0] in plan.describe(ir.Polygon([[0, 0], [4, 0], [4, 1], [0, 1]]))
    plan.steps[0]["clearance"] = 2e-3 * 10.0
    assert plan.notes() == []
    assert ir.Plan(10.0, 15.0, "robust", plan.start, plan.goal, None,
                   [dict(plan.steps[0], clearance=1e-6)]).notes() == []


def test_node_grasps_are_inside_their_nodes(graphs):
    sg = graphs("builtin:gear-32", 20.0)
    reps = ir.node_grasps(sg)
    assert [r["node"] for r in reps] == list(range(sg.num_nodes))
    for r in reps:
        assert sg.node_at(r["u"], r["w"]) == r["node"]
        assert r["size"] == pytest.approx(sg.icr(r["u"], r["w"])) and r["size"] > 0
        assert r["component"] == sg.component_of(r["node"])
        assert r["degree"] == sg.graph.degree(r["node"])


def test_plan_from_contact_points(graphs):
    sg = graphs("builtin:star-40", 15.0)
    s, g = ir.example_query(sg)
    start = ir.grasp_at_points(sg.polygon, *sg.polygon.point_at(list(s)))
    plan = ir.plan_regrasp(sg, start=start, goal=g)
    assert plan.start == {"1": pytest.approx(s[0]), "2": pytest.approx(s[1])}
    assert ir.check_plan(sg.polygon, 15.0, plan).ok
