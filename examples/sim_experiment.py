"""The simulation experiment, reduced: fewest vs robust plans under placement noise and friction
mismatch, on the sweep's schedulers (icr_regrasp.experiments.sim_study), and its figures.

Run: ``python examples/sim_experiment.py [OUT_DIR] [--queries 20] [--workers 2] [--plots-only]``
(the figures of docs/simulation.md come from ``--queries 20``; the default, 1 query per shape,
is a smoke run).
(writes ``OUT_DIR/sim_experiment.csv``, resumable, and the PNG figures).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from icr_regrasp.experiments.sim_study import SimStudy, read_sim_results, sim_sweep, wilson_interval

SHAPES = ["builtin:star-40", "builtin:star-128"]


def run(out, queries, workers):
    study = SimStudy(queries=queries, seed=0, noises=(0.0, 1e-3, 3e-3, 1e-2), ratios=(1.0, 0.8),
                     supports=("palm",))
    return sim_sweep(SHAPES, [20.0], study=study, out=out, resume=True, scheduler="processes",
                     workers=workers)


def success_vs_noise(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shapes = sorted({r["shape"] for r in rows})
    fig, axes = plt.subplots(1, len(shapes), figsize=(5.2 * len(shapes), 3.8), squeeze=False)
    for ax, shape in zip(axes[0], shapes, strict=True):
        for (obj, ratio), style in {("fewest", 1.0): ("C0", "-o"), ("robust", 1.0): ("C3", "-s"),
                                    ("fewest", 0.8): ("C0", ":o"), ("robust", 0.8): ("C3", ":s")}.items():
            sel = [r for r in rows if r["shape"] == shape and r["objective"] == obj
                   and r["mu_ratio"] == ratio and r["status"] == "ok"]
            noises = sorted({r["noise"] for r in sel})
            xs = [max(n, 3e-4) for n in noises]
            p, lo, hi = [], [], []
            for n in noises:
                h = [r["held"] for r in sel if r["noise"] == n]
                a, b = wilson_interval(sum(h), len(h))
                p.append(sum(h) / len(h))
                lo.append(p[-1] - a)
                hi.append(b - p[-1])
            dx = 1.06 if obj == "robust" else 0.94
            ax.errorbar(np.array(xs) * dx, p, yerr=[lo, hi], fmt=style[1], color=style[0],
                        capsize=3, label=f"{obj}, μ ratio {ratio:g}", mfc="none" if ratio < 1 else None)
        ax.set_xscale("log")
        ax.set_xlabel("placement noise σ/L (0 drawn at 3e-4)")
        ax.set_ylabel("fraction held (95 % Wilson)")
        ax.set_ylim(-0.05, 1.05)
        n_q = len({r["query"] for r in rows if r["shape"] == shape})
        ax.set_title(f"{shape}, 20°, palm, {n_q} queries")
        ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def switch_outcomes(rows):
    """Per switch reached: (σ/t, failed) for noisy runs (switches after a failure are censored)."""
    out = []
    for r in rows:
        if r["status"] != "ok" or not r["noise"] or not r["switch_steps"]:
            continue
        steps = [int(x) for x in r["switch_steps"].split()]
        ts = [float(x) for x in r["switch_margins"].split()]
        f = r["failed_step"]
        for k, t in zip(steps, ts, strict=True):
            if f is not None and f < k:
                break
            out.append((r["noise"] / t if t > 0 else math.inf, f == k, r["objective"]))
    return out


def success_vs_sigma_t(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = switch_outcomes(rows)
    fig, ax = plt.subplots(figsize=(5.6, 3.8))
    edges = np.array([0, 0.03, 0.1, 0.3, 1.0, 3.0, np.inf])
    for obj, color in (("fewest", "C0"), ("robust", "C3"), (None, "k")):
        sel = [(x, bad) for x, bad, o in data if obj is None or o == obj]
        xs, p, lo, hi, ns = [], [], [], [], []
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            inb = [bad for x, bad in sel if a <= x < b]
            if not inb:
                continue
            ok = len(inb) - sum(inb)
            lo_, hi_ = wilson_interval(ok, len(inb))
            xs.append(math.sqrt(max(a, 0.01) * (b if np.isfinite(b) else 10.0)))
            p.append(ok / len(inb))
            lo.append(p[-1] - lo_)
            hi.append(hi_ - p[-1])
            ns.append(len(inb))
        label = "all switches" if obj is None else f"{obj} plans"
        ax.errorbar(xs, p, yerr=[lo, hi], fmt="-o", color=color, capsize=3, label=label,
                    alpha=1.0 if obj is None else 0.6)
        if obj is None:
            for x, y, n in zip(xs, p, ns, strict=True):
                ax.annotate(f"{n}", (x, y), textcoords="offset points", xytext=(4, -12), fontsize=7)
    ax.set_xscale("log")
    ax.set_xlabel("σ / t (placement noise over the switch's ICR margin), binned")
    ax.set_ylabel("switch survived (95 % Wilson)")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title("switches reached in noisy runs (σ/L > 0), n per bin")
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def summary(rows):
    ok = [r for r in rows if r["status"] == "ok"]
    print(f"{len(ok)} ok rows, {len(rows) - len(ok)} failed")
    print("| shape | plan | μ ratio | σ/L | held | 95 % Wilson | median withstood |")
    print("|---|---|---|---|---|---|---|")
    keys = sorted({(r["shape"], r["objective"], r["mu_ratio"], r["noise"]) for r in ok},
                  key=lambda k: (k[0], k[1], -k[2], k[3]))
    for k in keys:
        sel = [r for r in ok if (r["shape"], r["objective"], r["mu_ratio"], r["noise"]) == k]
        h = sum(r["held"] for r in sel)
        lo, hi = wilson_interval(h, len(sel))
        ws = [r["withstood"] for r in sel if r["withstood"] is not None]
        print(f"| {k[0]} | {k[1]} | {k[2]:g} | {k[3]:g} | {h}/{len(sel)} | {lo:.2f}–{hi:.2f} | "
              f"{np.median(ws) if ws else float('nan'):.3g} |")
    kinds = {}
    for r in ok:
        if not r["held"]:
            kinds[(r["objective"], r["failed_kind"])] = kinds.get((r["objective"], r["failed_kind"]), 0) + 1
    print("first failing primitive:", dict(sorted(kinds.items())))
    for obj in ("fewest", "robust"):
        b = [r["bottleneck"] for r in ok if r["objective"] == obj and r["bottleneck"] is not None]
        s = [r["num_switches"] for r in ok if r["objective"] == obj]
        n = [r["num_steps"] for r in ok if r["objective"] == obj]
        print(f"{obj}: median bottleneck margin t/L {np.median(b):.3g}, median switches "
              f"{np.median(s):.3g}, median steps {np.median(n):.3g}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", nargs="?", default="docs/img")
    ap.add_argument("--queries", type=int, default=1, help="queries per shape (default 1: a smoke run)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--plots-only", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "sim_experiment.csv"
    rows = read_sim_results(csv_path) if args.plots_only else run(csv_path, args.queries, args.workers)
    summary(rows)
    success_vs_noise(rows, out / "sim_success_vs_noise.png")
    success_vs_sigma_t(rows, out / "sim_success_vs_sigma_t.png")
    for name in ("sim_success_vs_noise.png", "sim_success_vs_sigma_t.png"):
        print(f"wrote {out}/{name}")


if __name__ == "__main__":
    main()
