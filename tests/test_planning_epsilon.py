"""ε-robust plans (objective="epsilon"): checked plans, the bottleneck against a brute-force
widest path over every simple route, and the command line."""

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
from icr_regrasp.planning.routes import routes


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
    _table, values = epsilon_edge_values(sg, routes(sg))
    checked = 0
    for s, g in itertools.combinations(grasps[:6], 2):
        start, goal = (s["u"], s["w"]), (g["u"], g["w"])
        plan = ir.plan_regrasp(sg, start, goal, objective="epsilon")
        assert plan.objective == "epsilon"
        rep = ir.check_plan(sg.polygon, sg.half_angle_deg, plan)
        assert rep.ok, rep
        s_nodes = [s["node"], sg.node_at(s["w"], s["u"])]
        g_nodes = [g["node"], sg.node_at(g["w"], g["u"])]
        want = _brute_bottleneck(sg, values, s_nodes, g_nodes)
        eps = plan.stats["epsilon_switches"]
        if want == float("inf"):
            continue
        assert plan.stats["epsilon_bottleneck"] == pytest.approx(want, rel=1e-12)
        # the plan's switches attain it: the ε measured at its switch grasps
        assert min(eps) == pytest.approx(want, rel=1e-9)
        assert switch_epsilons(sg, plan.steps) == eps
        checked += 1
    assert checked >= 5


def test_epsilon_plan_json_round_trip(star, tmp_path):
    s, g = ir.example_query(star)
    plan = ir.plan_regrasp(star, s, g, objective="epsilon")
    path = tmp_path / "p.json"
    path.write_text(plan.to_json())
    again = ir.Plan.from_json(path.read_text())
    assert again.objective == "epsilon"
    assert ir.check_plan(star.polygon, 15, again).ok


def test_hand_graphs_refuse_epsilon():
    sg = ir.switching_graph("builtin:rectangle", 10, hand=ir.Hand.free())
    with pytest.raises(ir.InvalidInputError, match="objective='epsilon' plans on graphs without a hand"):
        ir.plan_regrasp(sg, {1: 1.0, 2: 4.0}, (1.2, 3.8), objective="epsilon")


def test_cli_objective_epsilon(tmp_path):
    out = tmp_path / "p.json"
    r = subprocess.run([sys.executable, "-m", "icr_regrasp", "plan", "builtin:star-40", "--half-angle",
                        "15", "--objective", "epsilon", "--example", "--json", str(out)],
                       capture_output=True, text=True, check=True)
    assert "plan (epsilon)" in r.stdout and "smallest switch ε (L1)" in r.stdout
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
