"""The Ferrari–Canny ε beside ICR: plans, correlation, speed (docs/quality.md).

Run from the repository root::

    python benchmarks/bench_quality.py [--queries 12] [--deg 20] [--out docs/img]

For each benchmark shape at one half-angle: ``--queries`` random queries
(seeded; pairs of node representative grasps of one component, at least one
switch apart) planned with the fewest, robust and epsilon objectives; for each
plan its switches, travel, bottleneck ICR (the least ICR size of a switch grasp,
as a fraction of L, measured the same way for every objective) and bottleneck ε
(the least ε of a switch grasp, L1); then the rank correlation of ICR size and ε
over grasp space, the certified per-edge ε's achieved gap and time (branch and
bound, :mod:`icr_regrasp.margins.epsilon`), and the speed of ε against the exact
force-closure test.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.stats import pearsonr, spearmanr

import icr_regrasp as ir
from icr_regrasp.margins.epsilon import certify_switches
from icr_regrasp.planning.query import switch_epsilons
from icr_regrasp.viz.quality import icr_epsilon_grids, plot_epsilon_field

SHAPES = ["star-128", "gear-200", "blob-256", "blob-300"]
OBJS = ("fewest", "robust", "epsilon")


def switch_icr(sg, plan):
    out = []
    for k, st in enumerate(plan.steps):
        if st["kind"] == "switch":
            a, b = plan.steps[k - 1]["path"][-1], plan.steps[k + 1]["path"][0]
            out.append(min(sg.icr(*a), sg.icr(*b)) / sg.perimeter)
    return out


def queries(sg, n, seed=0):
    rng = np.random.default_rng(seed)
    g = ir.node_grasps(sg)
    out, tries = [], 0
    while len(out) < n and tries < 50 * n:
        tries += 1
        i, j = rng.choice(len(g), 2, replace=False)
        if sg.component_of(g[i]["node"]) != sg.component_of(g[j]["node"]):
            continue
        out.append(((g[i]["u"], g[i]["w"]), (g[j]["u"], g[j]["w"])))
    return out


def compare(name, deg, nq):
    sg = ir.switching_graph(f"builtin:{name}", deg)
    rows = []
    for s, g in queries(sg, nq):
        row = {}
        for obj in OBJS:
            t0 = time.perf_counter()
            p = ir.plan_regrasp(sg, s, g, objective=obj)
            dt = time.perf_counter() - t0
            assert ir.check_plan(sg.polygon, deg, p).ok
            e, c = switch_epsilons(sg, p.steps), switch_icr(sg, p)
            row[obj] = {"switches": p.num_switches, "travel": p.travel,
                        "icr": min(c) if c else None, "eps": min(e) if e else None,
                        "seconds": dt}
        if row["fewest"]["switches"]:
            rows.append(row)
    return sg, rows


def certified_gap(sg):
    """The per-edge certificate: its time, rounds, boxes and the achieved gap (upper − lower)."""
    t0 = time.perf_counter()
    r = certify_switches(sg)
    dt = time.perf_counter() - t0
    gaps = r["upper"] - r["lower"]
    return {"switches": len(gaps), "seconds": dt, "rounds": r["rounds"], "boxes": r["boxes"],
            "converged": r["converged"], "max_gap": float(gaps.max()) if len(gaps) else 0.0,
            "median_gap": float(np.median(gaps)) if len(gaps) else 0.0}


def speed(sg, n=10**6):
    P, L = sg.polygon, sg.perimeter
    rng = np.random.default_rng(1)
    u, w = rng.uniform(0, L, n), rng.uniform(0, L, n)
    out = {}
    for key, f in (("fc", lambda: ir.is_force_closure(P, u, w, sg.half_angle_deg)),
                   ("L1", lambda: ir.epsilon_quality(P, sg.half_angle_deg, u, w)),
                   ("Linf", lambda: ir.epsilon_quality(P, sg.half_angle_deg, u, w, norm="Linf"))):
        f()
        t0 = time.perf_counter()
        f()
        out[key] = (time.perf_counter() - t0) / n
    return out


def summary(rows):
    out = {}
    for obj in OBJS:
        r = [x[obj] for x in rows]
        out[obj] = {"switches": float(np.mean([x["switches"] for x in r])),
                    "travel": float(np.median([x["travel"] for x in r])),
                    "icr": float(np.median([x["icr"] for x in r if x["icr"] is not None])),
                    "eps": float(np.median([x["eps"] for x in r if x["eps"] is not None])),
                    "seconds": float(np.median([x["seconds"] for x in r]))}
    eps_best = sum(x["epsilon"]["eps"] >= max(x[o]["eps"] for o in OBJS) - 1e-12 for x in rows)
    icr_best = sum(x["robust"]["icr"] >= max(x[o]["icr"] for o in OBJS) - 1e-12 for x in rows)
    out["n"] = len(rows)
    out["epsilon_plan_best_eps"] = int(eps_best)
    out["robust_plan_best_icr"] = int(icr_best)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--queries", type=int, default=12)
    ap.add_argument("--deg", type=float, default=20.0)
    ap.add_argument("--out", default="docs/img")
    ap.add_argument("--shapes", nargs="*", default=SHAPES)
    ap.add_argument("--quick", action="store_true",
                    help="a short smoke run (CI): one shape, 2 queries, coarse grids, into a temp folder")
    a = ap.parse_args()
    resolution, n_speed = 400, 10**6
    if a.quick:
        a.shapes, a.queries, resolution, n_speed = a.shapes[:1], 2, 60, 10**4
        a.out = tempfile.mkdtemp()
    res = {}
    for name in a.shapes:
        t0 = time.perf_counter()
        sg, rows = compare(name, a.deg, a.queries)
        _, _, icr, eps = icr_epsilon_grids(sg, resolution=resolution)
        fc = eps > 0
        res[name] = {"summary": summary(rows), "rows": rows,
                     "spearman": float(spearmanr(icr[fc], eps[fc]).statistic),
                     "pearson": float(pearsonr(icr[fc], eps[fc]).statistic),
                     "fc_cells": int(fc.sum()), "gap": certified_gap(sg),
                     "seconds": time.perf_counter() - t0}
        print(name, json.dumps({k: v for k, v in res[name].items() if k != "rows"}, indent=1),
              flush=True)
        if name == a.shapes[0]:
            fig = plot_epsilon_field(sg, resolution=resolution)
            fig.savefig(Path(a.out) / f"quality_{name}.png", dpi=80)
    sg = ir.switching_graph("builtin:blob-300", a.deg)
    res["speed"] = speed(sg, n_speed)
    print("speed", res["speed"], flush=True)
    Path("/tmp/bench_quality.json").write_text(json.dumps(res, indent=1))
    plot_comparison(res, Path(a.out) / "quality_plans.png")


def plot_comparison(res, path):
    """Per shape: each query's bottleneck ε against its bottleneck ICR, one colour per objective."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    names = [n for n in res if "rows" in res[n]]
    fig = Figure(figsize=(4.0 * len(names), 3.8), layout="constrained")
    axes = fig.subplots(1, len(names), squeeze=False)[0]
    for ax, name in zip(axes, names):
        for k, obj in enumerate(OBJS):
            x = [r[obj]["icr"] for r in res[name]["rows"]]
            y = [r[obj]["eps"] for r in res[name]["rows"]]
            ax.plot(x, y, "o^s"[k], ms=5, alpha=0.7, label=obj, color=f"C{k}")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("bottleneck ICR / L (least over the switch grasps)")
        ax.set_ylabel("bottleneck ε (L1)")
        ax.set_title(f"{name}: {res[name]['summary']['n']} queries", fontsize=9)
        ax.legend(fontsize=8)
    fig.savefig(path, dpi=80)


if __name__ == "__main__":
    main()
