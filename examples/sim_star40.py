"""The small simulation run of docs/simulation.md: star-40 plans (fewest vs robust) under
placement noise, in MuJoCo, and the figure docs/img/sim_star40.png.

Run: ``python examples/sim_star40.py [OUT_DIR] [--trials 5]`` (the figure goes to
``OUT_DIR/sim_star40.png``, by default ``docs/img``).
"""

import argparse
import statistics
from pathlib import Path

import icr_regrasp as ir
from icr_regrasp.viz.sim import plot_run

ap = argparse.ArgumentParser()
ap.add_argument("out_dir", nargs="?", default="docs/img")
ap.add_argument("--trials", type=int, default=3, help="noisy runs per case (default 3)")
args = ap.parse_args()
out = Path(args.out_dir) / "sim_star40.png"
out.parent.mkdir(parents=True, exist_ok=True)

sg = ir.switching_graph("builtin:star-40", 20)
start, goal = ir.example_query(sg)
plans = {obj: ir.plan_regrasp(sg, start, goal, objective=obj) for obj in ("fewest", "robust")}
print("| plan | noise σ/L | loop | held | median withstood (× squeeze) | median largest step move (mm) |")
print("|---|---|---|---|---|---|")
first = {}
for obj, plan in plans.items():
    for loop in (True, False):
        for noise in (0.0, 1e-3, 3e-3):
            runs = [ir.simulate_plan("builtin:star-40", plan, noise=noise, seed=s,
                                      config=ir.SimConfig(closed_loop=loop))
                    for s in range(args.trials if noise > 0 else 1)]
            first.setdefault((obj, loop), runs[0])
            held = sum(r.held for r in runs)
            ws = [r.withstood for r in runs if r.withstood is not None]
            mv = [max(s["moved_mm"] for s in r.steps[1:]) for r in runs]
            print(f"| {obj} | {noise:g} | {'closed' if loop else 'open'} | {held}/{len(runs)} | "
                  f"{statistics.median(ws):.3g} | {statistics.median(mv):.3g} |", flush=True)
fig = plot_run([first[("fewest", True)], first[("robust", True)], first[("robust", False)]],
               ["fewest, closed loop", "robust, closed loop", "robust, open loop"],
               title="star-40, palm, default squeeze: object drift and holding force")
fig.savefig(out, dpi=80)
print("wrote", out)
