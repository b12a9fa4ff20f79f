"""An optimal (most robust) regrasp: the plan whose smallest ICR margin is largest.

    python examples/optimal_regrasp.py [OUT_DIR]

Plans a robust regrasp between two far-apart grasps of a built-in star,
prints it step by step, checks it, and writes the plan JSON, a storyboard PNG
and an animated GIF into OUT_DIR (default: the current folder).
"""

import json
import sys
from pathlib import Path

import networkx as nx

import icr_regrasp as ir


def far_apart_grasps(sg):
    """Two grasps strictly inside nodes that are far apart in one component."""
    comp = max(sg.components, key=len)
    hops = nx.single_source_shortest_path_length(sg.graph.subgraph(comp), comp[0])
    a, b = comp[0], max(comp, key=lambda v: hops[v])
    G = sg.grasps

    def inside(node):  # the vertex mean of the node's largest piece (convex: inside)
        k = max(sg.nodes.node_pieces[node], key=lambda k: G.areas[k])
        return tuple(float(x) for x in G.pieces[k].vertices.mean(axis=0))

    return inside(a), inside(b)


def main(out_dir="."):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sg = ir.switching_graph("builtin:star-128", half_angle_deg=20)
    start, goal = far_apart_grasps(sg)
    print(f"start (u, w) = ({start[0]:.2f}, {start[1]:.2f}), goal ({goal[0]:.2f}, {goal[1]:.2f})")
    plan = ir.plan_regrasp(sg, start=start, goal=goal, objective="robust")
    d = plan.to_dict()
    fewest = ir.plan_regrasp(sg, start=start, goal=goal, objective="fewest").to_dict()
    print(f"robust plan: {len(d['steps'])} steps, {plan.num_switches} switches, "
          f"robustness {plan.robustness:.4g}")
    print(f"fewest-switch plan: {sum(s['kind'] == 'switch' for s in fewest['steps'])} switches")
    print(plan.describe(sg.polygon))
    print(f"independent check: {ir.check_plan(sg.polygon, sg.half_angle_deg, plan)}")

    from icr_regrasp.viz import animate_plan, plot_storyboard

    (out / "robust-plan.json").write_text(json.dumps(d, indent=1), encoding="utf-8")
    plot_storyboard(sg.polygon, d).savefig(out / "robust-storyboard.png", dpi=90)
    animate_plan(sg.polygon, d, out / "robust-plan.gif", fps=8, frames_per_step=5, dpi=60)
    for name in ("robust-plan.json", "robust-storyboard.png", "robust-plan.gif"):
        print(f"wrote {out / name}")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:2]))
