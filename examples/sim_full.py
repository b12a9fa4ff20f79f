"""The simulation experiment at full size: fewest vs robust plans of free fingers (and of the
reference planar hand) on the benchmark shapes, one factor at a time — placement noise σ/L,
friction mismatch μ_sim/μ_plan, the vertical support — with the disturbance a switch withstands
against its ICR margin and its Ferrari–Canny ε, and the align window against the palm friction.

Run: ``python examples/sim_full.py [OUT_DIR] [--full] [--queries 50] [--hands free,planar]
[--workers 2] [--plots-only]``.  Without ``--full`` it is a smoke run (star-40, one query, a
small design).  Writes ``OUT_DIR/sim_full.csv`` (resumable: run it again to go on),
``OUT_DIR/align_window.csv`` and the PNG figures of docs/simulation.md.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

from icr_regrasp.experiments.sim_align import ALIGN_FIELDS, align_window, window_of
from icr_regrasp.experiments.sim_study import SimStudy, read_sim_results, sim_sweep, wilson_interval

FULL_SHAPES = ["builtin:star-128", "builtin:gear-200", "builtin:blob-256", "builtin:blob-300"]
NOISES = (0.0, 1e-3, 3e-3, 1e-2, 3e-2)
RATIOS = (1.0, 0.8, 0.6)
MU_PALMS = (0.1, 0.3, 0.5, 0.8)
FACTORS = (0.05, 0.25, 0.5, 0.7, 0.85, 0.95, 1.05, 1.15, 1.4, 2.0)   # squeeze / predicted limit


def study(full, queries, hands):
    if full:
        return SimStudy(queries=queries, seed=0, noises=NOISES, ratios=RATIOS,
                        supports=("palm", "vertical"), hands=tuple(hands), design="one-factor",
                        probes="baseline")
    return SimStudy(queries=1, seed=0, noises=(0.0, 1e-2), ratios=(1.0, 0.6),
                    supports=("palm", "vertical"), hands=("free",), design="one-factor",
                    probes="baseline")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _rate(rows):
    h = sum(r["held"] for r in rows)
    lo, hi = wilson_interval(h, len(rows))
    return h / max(len(rows), 1), lo, hi, len(rows)


def baseline(r):
    return r["mu_ratio"] == 1.0 and r["support"] == "palm"


def success_vs_noise(rows, path):
    plt = _pyplot()
    shapes = sorted({r["shape"] for r in rows})
    hands = sorted({r["hand"] for r in rows})
    fig, axes = plt.subplots(len(hands), len(shapes), figsize=(3.6 * len(shapes), 3.2 * len(hands)),
                             squeeze=False, sharey=True)
    for hi_, hand in enumerate(hands):
        for ax, shape in zip(axes[hi_], shapes, strict=True):
            for obj, color, dx in (("fewest", "C0", 0.94), ("robust", "C3", 1.06)):
                sel = [r for r in rows if r["shape"] == shape and r["hand"] == hand
                       and r["objective"] == obj and baseline(r) and r["verdict"] != "unreachable"]
                noises = sorted({r["noise"] for r in sel})
                if not noises:
                    continue
                st = [_rate([r for r in sel if r["noise"] == n]) for n in noises]
                p = np.array([s[0] for s in st])
                err = np.maximum([p - [s[1] for s in st], [s[2] for s in st] - p], 0.0)
                ax.errorbar(np.maximum(noises, 3e-4) * dx, p, yerr=err, fmt="-o", color=color,
                            capsize=3, label=obj)
            ax.set_xscale("log")
            ax.set_ylim(-0.05, 1.05)
            n_q = len({r["query"] for r in rows if r["shape"] == shape and r["hand"] == hand})
            ax.set_title(f"{shape}, {hand}, {n_q} queries", fontsize=9)
            ax.set_xlabel("σ/L (0 drawn at 3e-4)", fontsize=8)
            if ax is axes[hi_][0]:
                ax.set_ylabel("fraction held (95 % Wilson)", fontsize=8)
            ax.legend(fontsize=7, loc="lower left")
    fig.suptitle("palm, μ ratio 1: held against placement noise", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def switch_outcomes(rows):
    """Per switch reached in a noisy baseline run: (σ/t, failed there, objective)."""
    out = []
    for r in rows:
        if r["status"] != "ok" or not r["noise"] or not baseline(r) or not r["switch_steps"]:
            continue
        f = r["failed_step"]
        for k, t in zip((int(x) for x in r["switch_steps"].split()),
                        (float(x) for x in r["switch_margins"].split()), strict=True):
            if f is not None and f < k:
                break
            out.append((r["noise"] / t if t > 0 else math.inf, f == k, r["objective"]))
    return out


def success_vs_sigma_t(rows, path):
    plt = _pyplot()
    data = switch_outcomes(rows)
    fig, ax = plt.subplots(figsize=(5.6, 3.8))
    edges = np.array([0, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, np.inf])
    for obj, color in (("fewest", "C0"), ("robust", "C3"), (None, "k")):
        sel = [(x, bad) for x, bad, o in data if obj is None or o == obj]
        xs, p, lo, hi, ns = [], [], [], [], []
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            inb = [bad for x, bad in sel if a <= x < b]
            if not inb:
                continue
            ok = len(inb) - sum(inb)
            lo_, hi_ = wilson_interval(ok, len(inb))
            xs.append(math.sqrt(max(a, 0.01) * (b if np.isfinite(b) else 30.0)))
            p.append(ok / len(inb))
            lo.append(p[-1] - lo_)
            hi.append(hi_ - p[-1])
            ns.append(len(inb))
        ax.errorbar(xs, p, yerr=[lo, hi], fmt="-o", color=color, capsize=3,
                    label="all switches" if obj is None else f"{obj} plans",
                    alpha=1.0 if obj is None else 0.6)
        if obj is None:
            for x, y, n in zip(xs, p, ns, strict=True):
                ax.annotate(f"{n}", (x, y), textcoords="offset points", xytext=(4, -12), fontsize=7)
    ax.set_xscale("log")
    ax.set_xlabel("σ / t (placement noise over the switch's ICR margin), binned")
    ax.set_ylabel("switch survived (95 % Wilson)")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title("switches reached in noisy runs (palm, μ ratio 1), n per bin", fontsize=9)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def conditions(rows, path):
    """Held fraction per condition of the one-factor design (σ = 0), by hand and objective."""
    plt = _pyplot()
    conds = [("palm, μ 1", lambda r: baseline(r)),
             *[(f"palm, μ {q:g}", lambda r, q=q: r["mu_ratio"] == q and r["support"] == "palm")
               for q in RATIOS[1:]],
             ("vertical", lambda r: r["support"] == "vertical")]
    hands = sorted({r["hand"] for r in rows})
    fig, ax = plt.subplots(figsize=(6.8, 3.6))
    width = 0.8 / (2 * len(hands))
    k = 0
    for hand in hands:
        for obj, color in (("fewest", "C0"), ("robust", "C3")):
            xs, p, lo, hi = [], [], [], []
            for j, (_, keep) in enumerate(conds):
                sel = [r for r in rows if r["hand"] == hand and r["objective"] == obj
                       and r["noise"] == 0 and keep(r) and r["verdict"] != "unreachable"]
                if not sel:
                    continue
                a, b, c, _ = _rate(sel)
                xs.append(j + (k - (2 * len(hands) - 1) / 2) * width)
                p.append(a)
                lo.append(a - b)
                hi.append(c - a)
            ax.bar(xs, p, width, yerr=np.maximum([lo, hi], 0.0), color=color, capsize=2,
                   alpha=1.0 if hand == "free" else 0.5, label=f"{obj}, {hand}")
            k += 1
    ax.set_xticks(range(len(conds)), [c[0] for c in conds])
    ax.set_ylabel("fraction held, σ = 0 (95 % Wilson)")
    ax.set_ylim(0, 1.3)
    ax.set_yticks([0, 0.2, 0.4, 0.6, 0.8, 1.0])
    ax.legend(fontsize=7, ncol=4, loc="upper center")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def switch_quality(rows):
    """Per probed switch of a baseline σ = 0 run: (ICR margin t/L, ε, withstood × squeeze)."""
    out = []
    for r in rows:
        if r["status"] != "ok" or r["noise"] or not baseline(r) or not r["switch_withstood"]:
            continue
        for t, e, w in zip(r["switch_margins"].split(), r["switch_epsilons"].split(),
                           r["switch_withstood"].split(), strict=True):
            if math.isfinite(float(w)):
                out.append((float(t), float(e), float(w), r["hand"]))
    return out


def quality_vs_withstood(rows, path):
    plt = _pyplot()
    q = switch_quality(rows)
    fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.6), sharey=True)
    for ax, col, label in ((axes[0], 0, "ICR margin t / L at the switch"),
                           (axes[1], 1, "Ferrari–Canny ε (L1) at the switch")):
        x = np.array([v[col] for v in q])
        y = np.array([v[2] for v in q])
        if len(x) > 2:
            rho, pv = spearmanr(x, y)
            ax.set_title(f"Spearman ρ = {rho:.2f} (p = {pv:.2g}), {len(x)} switches", fontsize=9)
        jitter = np.random.default_rng(0).uniform(-0.03, 0.03, len(y))
        ax.scatter(x, y * (1 + jitter), s=6, alpha=0.4)
        ax.set_xscale("log" if col == 0 else "linear")
        ax.set_xlabel(label)
    axes[0].set_ylabel("largest pulse withstood (× squeeze)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def align_figure(rows, path):
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.6, 3.4))
    marks = {"clean": ("o", "C2"), "drags": ("x", "C3"), "lost": ("s", "k")}
    mus = sorted({r["mu_palm"] for r in rows})
    for j, mp in enumerate(mus):
        for r in (r for r in rows if r["mu_palm"] == mp):
            m, c = marks[r["outcome"]]
            ax.scatter(r["squeeze"] / r["predicted_limit"], j, marker=m, color=c, s=30)
    for name, (m, c) in marks.items():
        ax.scatter([], [], marker=m, color=c, label=name)
    ax.axvline(1.0, color="0.5", lw=1, ls="--")
    ax.set_xscale("log")
    ax.set_yticks(range(len(mus)), [f"μ_p = {m:g}" for m in mus])
    ax.set_xlabel("squeeze / predicted limit μ_p m g / (2 μ)")
    ax.set_title("align window: a 30 mm two-finger slide on the palm", fontsize=9)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def summary(rows, arows):
    ok = [r for r in rows if r["status"] == "ok"]
    print(f"{len(ok)} ok rows, {len(rows) - len(ok)} failed")
    for hand in sorted({r["hand"] for r in ok}):
        un = [r for r in ok if r["hand"] == hand and r["verdict"] == "unreachable"]
        print(f"{hand}: {len(un)} of {sum(r['hand'] == hand for r in ok)} runs unreachable")
        print("| shape | plan | σ/L | held | 95 % Wilson |")
        print("|---|---|---|---|---|")
        for shape in sorted({r["shape"] for r in ok}):
            for obj in ("fewest", "robust"):
                for n in NOISES:
                    sel = [r for r in ok if r["hand"] == hand and r["shape"] == shape and
                           r["objective"] == obj and baseline(r) and r["noise"] == n and
                           r["verdict"] != "unreachable"]
                    if sel:
                        p, lo, hi, m = _rate(sel)
                        print(f"| {shape} | {obj} | {n:g} | {sum(r['held'] for r in sel)}/{m} | "
                              f"{lo:.2f}–{hi:.2f} |")
        kinds = {}
        for r in ok:
            if r["hand"] == hand and not r["held"] and r["verdict"] != "unreachable":
                key = (r["objective"], r["failed_kind"])
                kinds[key] = kinds.get(key, 0) + 1
        print("first failing primitive:", dict(sorted(kinds.items())))
    q = switch_quality(ok)
    if len(q) > 2:
        for col, name in ((0, "ICR margin"), (1, "epsilon")):
            rho, pv = spearmanr([v[col] for v in q], [v[2] for v in q])
            print(f"withstood vs {name}: Spearman {rho:.3f} (p = {pv:.2g}, {len(q)} switches)")
    for mp in sorted({r["mu_palm"] for r in arows}):
        lo, hi = window_of(arows, mp)
        lim = next(r["predicted_limit"] for r in arows if r["mu_palm"] == mp)
        print(f"align window mu_p={mp:g}: clean {lo:.3g}–{hi:.3g} N, predicted limit {lim:.3g} N")


def tables(rows):
    """Markdown tables for docs/simulation.md: held per σ/L (palm, μ ratio 1) and per condition."""
    ok = [r for r in rows if r["status"] == "ok"]
    for hand in sorted({r["hand"] for r in ok}):
        print(f"\n{hand}: held / runs (unreachable runs left out)")
        print("| shape | plan | " + " | ".join(f"σ/L = {n:g}" for n in NOISES)
              + " | μ 0.8 | μ 0.6 | vertical |")
        print("|---" * (5 + len(NOISES)) + "|")
        for shape in sorted({r["shape"] for r in ok}):
            for obj in ("fewest", "robust"):
                sel = [r for r in ok if r["hand"] == hand and r["shape"] == shape
                       and r["objective"] == obj and r["verdict"] != "unreachable"]
                cells = []
                for keep in ([lambda r, n=n: baseline(r) and r["noise"] == n for n in NOISES]
                             + [lambda r, q=q: r["noise"] == 0 and r["support"] == "palm"
                                and r["mu_ratio"] == q for q in RATIOS[1:]]
                             + [lambda r: r["support"] == "vertical"]):
                    c = [r for r in sel if keep(r)]
                    cells.append(f"{sum(r['held'] for r in c)}/{len(c)}" if c else "–")
                print(f"| {shape} | {obj} | " + " | ".join(cells) + " |")
        fails = {}
        for r in ok:
            if r["hand"] == hand and not r["held"] and r["verdict"] != "unreachable":
                fails.setdefault(r["shape"], {}).setdefault(r["failed_kind"], 0)
                fails[r["shape"]][r["failed_kind"]] += 1
        print("first failing primitive by shape:", fails)
        b = {o: [r["bottleneck"] for r in ok if r["hand"] == hand and r["objective"] == o
                 and r["bottleneck"] is not None and baseline(r) and r["noise"] == 0]
             for o in ("fewest", "robust")}
        print("median bottleneck t/L:", {o: float(np.median(v)) for o, v in b.items() if v})


def _write_csv(rows, path, fields):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)


def _read_align(path):
    with open(path, newline="") as fh:
        return [{k: (v if k == "outcome" else float(v)) for k, v in r.items()}
                for r in csv.DictReader(fh)]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", nargs="?", default="docs/img")
    ap.add_argument("--full", action="store_true", help="the full study (default: a smoke run)")
    ap.add_argument("--queries", type=int, default=50)
    ap.add_argument("--hands", default="free,planar")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--plots-only", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path, align_path = out / "sim_full.csv", out / "align_window.csv"
    if args.plots_only:
        rows, arows = read_sim_results(csv_path), _read_align(align_path)
    else:
        st = study(args.full, args.queries, args.hands.split(","))
        rows = sim_sweep(FULL_SHAPES if args.full else ["builtin:star-40"], [20.0], study=st,
                         out=csv_path, resume=True, scheduler="processes", workers=args.workers)
        arows = align_window(MU_PALMS if args.full else (0.5,), _squeezes(args.full))
        _write_csv(arows, align_path, ALIGN_FIELDS)
    summary(rows, arows)
    tables(rows)
    figs = {"sim_full_noise.png": lambda p: success_vs_noise(rows, p),
            "sim_full_sigma_t.png": lambda p: success_vs_sigma_t(rows, p),
            "sim_full_conditions.png": lambda p: conditions(rows, p),
            "sim_full_quality.png": lambda p: quality_vs_withstood(rows, p),
            "align_window.png": lambda p: align_figure(arows, p)}
    for name, draw in figs.items():
        draw(out / name)
        print(f"wrote {out / name}")


def _squeezes(full):
    """Squeezes of the align window: multiples of each μ_p's predicted limit, all in one list."""
    from icr_regrasp.experiments.sim_align import predicted_limit
    mu, mass = math.tan(math.radians(20.0)), 0.1
    mus = MU_PALMS if full else (0.5,)
    facs = FACTORS if full else (0.5, 2.0)
    return sorted({round(f * predicted_limit(m, mu, mass), 6) for m in mus for f in facs})


if __name__ == "__main__":
    main()
