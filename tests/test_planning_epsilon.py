"""ε-robust plans (objective="epsilon"): checked plans, the bottleneck against a brute-force
widest path over every simple route (lower values and upper bounds), hand graphs, the gap
option and the command line."""

import itertools
import json
import subprocess
import sys

import networkx as nx
import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.planning.quality import epsilon_edge_values
from icr_regrasp.planning.query import switch_epsilons


@pytest.fixture(scope="module")
def star():
    return ir.switching_graph("builtin:star-40", 15)


def _brute_bottleneck(sg, values, s_nodes, g_nodes):
    """The widest path by enumerating every simple path (a small graph only)."""
    best = None
    for s, g in itertools.product(set(s_nodes), set(g_nodes)):
        if s == g:
            return float("inf")
        for path in nx.all_simple_paths(sg.graph, s, g):
            w = min(max(values.get((a, b), 0.0), values.get((b, a), 0.0))
                    for a, b in zip(path, path[1:]))
            if w > 0 and (best is None or w > best):
                best = w
    return best


def test_plans_pass_the_checker_and_match_brute_force(star):
    sg = star
    grasps = [g for g in ir.node_grasps(sg) if sg.component_of(g["node"]) == 0]
    assert len(grasps) >= 4
    vals = epsilon_edge_values(sg)
    checked = 0
    for s, g in itertools.combinations(grasps[:6], 2):
        start, goal = (s["u"], s["w"]), (g["u"], g["w"])
        plan = ir.plan_regrasp(sg, start, goal, objective="epsilon")
        assert plan.objective == "epsilon"
        rep = ir.check_plan(sg.polygon, sg.half_angle_deg, plan)
        assert rep.ok, rep
        s_nodes = [s["node"], sg.node_at(s["w"], s["u"])]
        g_nodes = [g["node"], sg.node_at(g["w"], g["u"])]
        want = _brute_bottleneck(sg, vals["lower"], s_nodes, g_nodes)
        cap = _brute_bottleneck(sg, vals["upper"], s_nodes, g_nodes)
        eps = plan.stats["epsilon_switches"]
        if want == float("inf"):
            continue
        st = plan.stats
        assert st["epsilon_bottleneck"] == pytest.approx(want, rel=1e-12)
        assert st["epsilon_upper_bound"] == pytest.approx(cap, rel=1e-12)
        # optimal within the certified gap: no plan's bottleneck exceeds the upper bound
        assert 0 <= st["epsilon_gap"] == pytest.approx(cap - want) and st["epsilon_gap"] <= 1e-4
        # the plan's switches attain it: the ε measured at its switch grasps
        assert min(eps) == pytest.approx(want, rel=1e-9)
        assert switch_epsilons(sg, plan.steps) == eps
        checked += 1
    assert checked >= 5


def test_the_bottleneck_beats_every_sampled_switch_route(star):
    """A brute-force oracle of the plan's optimality: per edge the best switch ε over a grid of
    switch grasps, then the widest path over those; no plan can beat the certified upper bound,
    and the certified plan is at least as good as the grid's (up to the grid's own error)."""
    sg = star
    L = sg.perimeter
    ys = (np.arange(1200) + 0.5) * (L / 1200)
    grid = {}
    for sw in sg.switches():
        cs = np.concatenate([np.linspace(lo, hi, 30)[1:-1] for lo, hi in sw.arcs]) % L
        best = []
        for node, ax in ((sw.a, sw.axis), (sw.b, sw.axis_b)):
            C, Y = np.meshgrid(cs, ys, indexing="ij")
            u, w = (C, Y) if ax == "u" else (Y, C)
            e = ir.epsilon_quality(sg.polygon, sg.half_angle_deg, u, w)
            best.append(np.where(sg.nodes_at(u, w) == node, e, 0.0).max(1))
        grid[(sw.a, sw.b)] = max(grid.get((sw.a, sw.b), 0.0), float(np.minimum(*best).max()))
    s, g = ir.example_query(sg)
    plan = ir.plan_regrasp(sg, s, g, objective="epsilon")
    s_nodes = [sg.node_at(*s), sg.node_at(s[1], s[0])]
    g_nodes = [sg.node_at(*g), sg.node_at(g[1], g[0])]
    sampled = _brute_bottleneck(sg, grid, s_nodes, g_nodes)
    assert sampled <= plan.stats["epsilon_upper_bound"] + 1e-12
    assert plan.stats["epsilon_bottleneck"] >= sampled - 1e-4


def test_the_gap_option(star):
    s, g = ir.example_query(star)
    coarse = ir.plan_regrasp(star, s, g, objective="epsilon", epsilon_gap=1e-2)
    assert coarse.stats["epsilon_gap"] <= 1e-2 and "gap 0.01" in coarse.stats["epsilon_method"]
    assert ir.check_plan(star.polygon, 15, coarse).ok
    with pytest.raises(ir.InvalidInputError, match="epsilon_gap must be a positive finite number, got 0.0"):
        ir.plan_regrasp(star, s, g, objective="epsilon", epsilon_gap=0)


def test_epsilon_plan_json_round_trip(star, tmp_path):
    s, g = ir.example_query(star)
    plan = ir.plan_regrasp(star, s, g, objective="epsilon")
    path = tmp_path / "p.json"
    path.write_text(plan.to_json())
    again = ir.Plan.from_json(path.read_text())
    assert again.objective == "epsilon"
    assert ir.check_plan(star.polygon, 15, again).ok


@pytest.mark.parametrize("hand", [ir.Hand.free(), ir.Hand({1: [(0.0, 400.0)]}),
                                  ir.Hand(min_separation=10.0)], ids=["free", "reach", "separation"])
def test_hand_graphs_plan_epsilon(hand):
    """One function with and without a hand: the hand's plan passes the checker, its switches
    attain the bottleneck, and no plan of the hand's graph beats the upper bound."""
    sg = ir.switching_graph("builtin:star-40", 15, hand=hand)
    s, g = ir.example_query(sg)
    plan = ir.plan_regrasp(sg, s, g, objective="epsilon")
    rep = ir.check_plan(sg.polygon, 15, plan)
    assert rep.ok, rep
    st = plan.stats
    assert plan.hand is not None and plan.num_switches >= 1
    if st.get("epsilon_bottleneck") is not None:     # a free hand from fingers 1, 2: see below
        assert min(st["epsilon_switches"]) == pytest.approx(st["epsilon_bottleneck"], rel=1e-9)
        assert st["epsilon_bottleneck"] <= st["epsilon_upper_bound"]
    assert switch_epsilons(sg, plan.steps) == pytest.approx(st["epsilon_switches"])


def test_a_free_hand_from_fingers_one_and_two_is_the_free_plan(star):
    hg = ir.switching_graph("builtin:star-40", 15, hand=ir.Hand.free())
    s, g = ir.example_query(star)
    plan = ir.plan_regrasp(hg, {1: s[0], 2: s[1]}, g, objective="epsilon")
    free = ir.plan_regrasp(star, s, g, objective="epsilon")
    assert plan.stats["epsilon_bottleneck"] == free.stats["epsilon_bottleneck"]
    assert ir.check_plan(hg.polygon, 15, plan).ok


def test_epsilon_field_on_a_hand_graph():
    hg = ir.switching_graph("builtin:rectangle", 10, hand=ir.Hand(min_separation=0.5))
    u, w, e = ir.epsilon_field(hg, resolution=30)
    _, _, e_free = ir.epsilon_field(ir.switching_graph("builtin:rectangle", 10), resolution=30)
    assert e.shape == (30, 30) and np.array_equal(e, e_free)   # ε of the contacts only


def test_cli_objective_epsilon(tmp_path):
    out = tmp_path / "p.json"
    r = subprocess.run([sys.executable, "-m", "icr_regrasp", "plan", "builtin:star-40", "--half-angle",
                        "15", "--objective", "epsilon", "--example", "--json", str(out)],
                       capture_output=True, text=True, check=True)
    assert "plan (epsilon)" in r.stdout and "smallest switch ε (L1)" in r.stdout
    assert "no plan's exceeds" in r.stdout and "branch and bound" in r.stdout
    d = json.loads(out.read_text())
    assert d["objective"] == "epsilon"
    r = subprocess.run([sys.executable, "-m", "icr_regrasp", "check", str(out), "builtin:star-40",
                        "--half-angle", "15"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_cli_nodes_has_epsilon(tmp_path):
    csv = tmp_path / "n.csv"
    r = subprocess.run([sys.executable, "-m", "icr_regrasp", "nodes", "builtin:rectangle",
                        "--half-angle", "10", "--csv", str(csv)], capture_output=True, text=True,
                       check=True)
    assert "eps" in r.stdout.splitlines()[1]
    head, *rows = csv.read_text().splitlines()
    assert "epsilon" in head.split(",")
    k = head.split(",").index("epsilon")
    vals = np.array([float(row.split(",")[k]) for row in rows])
    assert (vals > 0).all()


def test_a_weight_goes_with_the_fewest_objective_only_with_a_hand_too():
    hg = ir.switching_graph("builtin:rectangle", 10, hand=ir.Hand(min_separation=0.5))
    with pytest.raises(ir.InvalidInputError, match="weight= goes with objective='fewest', not 'epsilon'"):
        ir.plan_regrasp(hg, {1: 1.0, 3: 4.0}, (1.2, 3.8), objective="epsilon", weight="w")
