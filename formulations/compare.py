"""Compare every formulation of the optimal switch on the same edges.

``python -m formulations.compare [--shapes …] [--half-angles 10 15 20]
[--solvers …] [--formulations …] [--sample N] [--erosion-sample N]
[--out DIR] [--tol 1e-9]``

For each (shape, half-angle) it builds the switching graph once and runs
every formulation on the same switching edges (all of them, or ``--sample``
of them, taken evenly).  The reference value ``t*`` of an edge is that of
``--reference`` (``lp/CLARABEL`` by default).  It prints, per formulation:
edges solved, failures, results whose certificates disagree with their value
(``uncert.``: flagged ``optimal_inaccurate``), worst ``|t − t*|/L``, median and total
seconds, LPs per edge; names every edge where a formulation disagrees with the reference
by more than its promised accuracy; and writes ``compare.csv`` plus two
plots (time against n; error distribution) into ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import sys
import warnings
from pathlib import Path

from . import available

__all__ = ["main", "run"]


def run(shapes, half_angles, formulations, *, reference="lp/CLARABEL", sample=None,
        erosion_sample=6, out=print, progress=False):
    """Run ``formulations`` on the edges of every (shape, angle); return the rows.

    ``progress``: a tqdm bar on stderr, one step per (shape, angle, formulation)
    (never when stderr is not a terminal).
    """
    from tqdm.auto import tqdm

    bar = tqdm(total=len(shapes) * len(half_angles) * len(formulations), desc="compare",
               unit="run", file=sys.stderr, disable=not progress or not sys.stderr.isatty(),
               leave=False)
    try:
        return _run(shapes, half_angles, formulations, bar, reference=reference, sample=sample,
                    erosion_sample=erosion_sample, out=out)
    finally:
        bar.close()


def _run(shapes, half_angles, formulations, bar, *, reference, sample, erosion_sample, out):
    import icr_regrasp as ir

    rows = []
    for spec in shapes:
        poly = ir.load_shape(spec)
        for alpha in half_angles:
            sg = ir.switching_graph(poly, alpha)
            edges = [(a, b, ax) for a, b, d in sg.graph.edges(data=True) for ax in d["axes"]]
            edges = _evenly(edges, sample)
            if not edges:
                out(f"{poly.name} at {alpha:g}°: no switching edges")
                bar.update(len(formulations))
                continue
            results = {}
            for f in formulations:
                mine = _evenly(edges, erosion_sample) if f.family == "erosion" else edges
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        results[f.name] = f.solve(sg, mine)
                except Exception as err:  # a formulation failing is a result of the comparison
                    results[f.name] = {e: err for e in mine}
                bar.set_postfix_str(f"{poly.name} {alpha:g}° {f.name}", refresh=False)
                bar.update(1)
            ref = results.get(reference, {})
            L = sg.perimeter
            for f in formulations:
                for e, r in results[f.name].items():
                    row = {"shape": poly.name, "n": poly.n, "half_angle_deg": alpha,
                           "perimeter": L, "formulation": f.name, "a": e[0], "b": e[1],
                           "axis": e[2]}
                    if isinstance(r, Exception):
                        row.update(status="error", error=f"{type(r).__name__}: {r}")
                    else:
                        row.update(status=r.status, t=r.value, c=r.kept,
                                   seconds=r.stats.get("seconds"), num_lps=r.stats.get("num_lps"),
                                   certified=r.stats.get("certified"),
                                   claimed=r.stats.get("claimed"), upper=r.stats.get("upper"))
                        row["uncertified"] = _uncertified(r, L, sg.grasps.tolerance.certify_rel)
                        rr = ref.get(e)
                        if rr is not None and not isinstance(rr, Exception) and _ok(r) and _ok(rr):
                            row["error_rel"] = abs(r.value - rr.value) / L
                            row["disagrees"] = row["error_rel"] > max(f.tolerance_rel, 1e-9)
                    rows.append(row)
    return rows


def summary(rows, formulations) -> str:
    """The comparison table and the list of disagreeing edges."""
    head = (f"{'formulation':<16}{'accuracy':>9}{'edges':>7}{'failed':>8}{'uncert.':>8}"
            f"{'worst |t-t*|/L':>16}{'median s':>11}{'total s':>10}{'LPs/edge':>10}")
    lines = [head, "-" * len(head)]
    for f in formulations:
        mine = [r for r in rows if r["formulation"] == f.name]
        ok = [r for r in mine if r["status"] in ("optimal", "optimal_inaccurate")]
        errs = [r["error_rel"] for r in ok if r.get("error_rel") is not None]
        secs = [r["seconds"] for r in ok if r.get("seconds") is not None]
        lps = [r["num_lps"] for r in ok if r.get("num_lps")]
        worst = f"{max(errs):.2e}" if errs else "-"
        unc = sum(bool(r.get("uncertified")) for r in mine)
        lines.append(f"{f.name:<16}{f.tolerance_rel:>9.0e}{len(ok):>7}{len(mine) - len(ok):>8}"
                     f"{unc:>8}{worst:>16}"
                     f"{(statistics.median(secs) if secs else math.nan):>11.4f}"
                     f"{sum(secs):>10.2f}{(statistics.median(lps) if lps else 0):>10.0f}")
    bad = [r for r in rows if r.get("disagrees")]
    failed = [r for r in rows if r["status"] not in ("optimal", "optimal_inaccurate")]
    lines.append("")
    if bad:
        lines.append(f"{len(bad)} edge(s) where a formulation disagrees with the reference:")
        for r in bad:
            lines.append(f"  {r['formulation']:<14} {r['shape']} {r['half_angle_deg']:g}° "
                         f"edge ({r['a']}, {r['b']}) {r['axis']}: |t-t*|/L = {r['error_rel']:.2e}")
    else:
        lines.append("all formulations agree with the reference within their stated accuracy "
                     "(the 'accuracy' column, relative to L)")
    unc = [r for r in rows if r.get("uncertified")]
    if unc:
        lines.append(f"{len(unc)} result(s) whose certificates disagree with their value "
                     f"(reported optimal_inaccurate: the squares' exact size, the method's own "
                     f"value or the dual bound differ by more than certify_rel·L)")
    for r in failed:
        lines.append(f"  not solved: {r['formulation']} {r['shape']} {r['half_angle_deg']:g}° "
                     f"edge ({r['a']}, {r['b']}) {r['axis']}: {r['status']} {r.get('error', '')}")
    return "\n".join(lines)


def write_csv(rows, path):
    fields = ["shape", "n", "half_angle_deg", "perimeter", "formulation", "a", "b", "axis",
              "status", "t", "c", "error_rel", "disagrees", "certified", "claimed", "upper",
              "uncertified", "seconds", "num_lps", "error"]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def write_plots(rows, folder, *, reference="lp/CLARABEL"):
    """Time against n (log-log) and the errors against ``reference``; returns the paths.

    The error plot has one row per formulation (the reference itself, which
    would only compare with itself, is left out); each edge is a dot at
    ``|t - t*| / L`` on a log axis, and exact agreement sits at the ``0`` column
    left of the axis break.
    """
    folder = Path(folder)
    p1, p2 = folder / "time_vs_n.png", folder / "error_distribution.png"
    time_figure(rows).savefig(p1, dpi=110)
    error_figure(rows, reference=reference).savefig(p2, dpi=110)
    return [p1, p2]


def time_figure(rows):
    """Median seconds per switch against n, one line per formulation (legend outside)."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    names = sorted({r["formulation"] for r in rows})
    fig = Figure(figsize=(7.5, 4), layout="constrained")
    ax = fig.add_subplot()
    markers = "osD^v<>phX*"
    medians = []
    for k, name in enumerate(names):
        per = {}
        for r in rows:
            if r["formulation"] == name and r.get("seconds") is not None:
                per.setdefault(r["n"], []).append(r["seconds"])
        if per:
            ns = sorted(per)
            medians += [statistics.median(per[n]) for n in ns]
            ax.loglog(ns, [statistics.median(per[n]) for n in ns], marker=markers[k % 11],
                      ms=4, lw=1, color=f"C{k % 10}", ls="-" if k < 10 else "--", label=name)
    ns = sorted({int(r["n"]) for r in rows})
    if 0 < len(ns) <= 12:
        ax.set_xticks(ns, [str(n) for n in ns])
        ax.set_xticks([], minor=True)
    ax.xaxis.set_minor_formatter(NullFormatter())
    secs = [m for m in medians if m > 0]
    narrow = bool(secs) and math.log10(max(secs) / min(secs)) < 2
    ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0) if narrow else (1.0,)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y:g}"))
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.grid(alpha=0.3)
    ax.set_xlabel("n (edges of the polygon)")
    ax.set_ylabel("median seconds per switch")
    ax.set_title("Time per optimal switch")
    if ax.get_legend_handles_labels()[1]:
        fig.legend(loc="outside right upper", fontsize="small", frameon=False)
    return fig


def error_figure(rows, *, reference="lp/CLARABEL"):
    """``|t - t*| / L`` of every edge, one row per formulation but the reference."""
    import numpy as np
    from matplotlib.figure import Figure

    names = sorted({r["formulation"] for r in rows})
    others = [n for n in names if n != reference]
    fig = Figure(figsize=(7.5, 0.9 + 0.38 * max(len(others), 1)), layout="constrained")
    ax = fig.add_subplot()
    errs = {n: np.array([r["error_rel"] for r in rows if r["formulation"] == n
                         and r.get("error_rel") is not None], dtype=float) for n in others}
    pos = np.concatenate([e[e > 0] for e in errs.values()] + [np.ones(1) * 1e-12])
    lo = math.floor(math.log10(pos.min())) - 1  # the column of exact zeros
    rng = np.random.default_rng(0)
    for k, name in enumerate(others):
        e = errs[name]
        if not len(e):
            continue
        x = np.where(e > 0, np.log10(np.where(e > 0, e, 1.0)), lo)
        y = k + rng.uniform(-0.25, 0.25, len(e))
        ax.scatter(x, y, s=9, alpha=0.6, color=f"C{k % 10}", linewidths=0)
        ax.plot([np.log10(e.max()) if e.max() > 0 else lo] * 2, [k - 0.35, k + 0.35],
                color="k", lw=1)
    ax.set_yticks(range(len(others)), others)
    ax.set_ylim(len(others) - 0.5, -0.5)
    hi = math.ceil(float(np.log10(pos.max())))
    ticks = list(range(lo + 1, hi + 1, max(1, (hi - lo) // 8)))
    ax.set_xticks([lo, *ticks], ["0", *(f"1e{t}" for t in ticks)])
    ax.axvline(lo + 0.5, color="0.7", lw=0.8, ls=":")
    ax.set_xlim(lo - 0.6, hi + 0.3)
    ax.grid(alpha=0.3, axis="x")
    ax.set_xlabel("|t − t*| / L against the reference (log scale; 0: exact; bar: worst)")
    ax.set_title(f"Agreement with {reference}, edge by edge")
    return fig


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m formulations.compare", description=__doc__.split("\n\n")[0])
    p.add_argument("--shapes", nargs="*", default=None,
                   help="shape specs (default: the four built-in benchmark shapes)")
    p.add_argument("--half-angles", nargs="*", type=float, default=[10.0, 15.0, 20.0])
    p.add_argument("--solvers", nargs="*", default=None,
                   help="LP solvers to include (default: all installed)")
    p.add_argument("--formulations", nargs="*", default=None,
                   help="families to run: lp linprog voronoi erosion (default: all)")
    p.add_argument("--reference", default="lp/CLARABEL")
    p.add_argument("--sample", type=int, default=None, help="edges per graph (default: all)")
    p.add_argument("--erosion-sample", type=int, default=6,
                   help="edges per graph for the (slow) erosion bisection")
    p.add_argument("--out", default="compare-out", help="folder for compare.csv and the plots")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    args = p.parse_args(argv)
    from icr_regrasp.geometry.shapes import benchmark_names

    shapes = args.shapes or [f"builtin:{n}" for n in benchmark_names()]
    include = tuple(args.formulations or ("lp", "linprog", "voronoi", "erosion"))
    forms = available(args.solvers, include=include)
    if args.reference not in [f.name for f in forms]:
        print(f"reference {args.reference!r} is not among the formulations run", file=sys.stderr)
        return 2
    print(f"formulations: {', '.join(f.name for f in forms)}; reference {args.reference}")
    rows = run(shapes, args.half_angles, forms, reference=args.reference, sample=args.sample,
               erosion_sample=args.erosion_sample, progress=not args.no_progress)
    print(summary(rows, forms))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out / "compare.csv")
    paths = write_plots(rows, out, reference=args.reference)
    for q in [out / "compare.csv", *paths]:
        print(f"wrote {q.resolve()}")
    return 0


def _uncertified(r, L, rel):
    """Whether a solved result's certificates disagree with its value: flagged
    ``optimal_inaccurate``, or its claimed value or dual bound off its squares' exact size."""
    if r.status == "infeasible":
        return False
    if r.status != "optimal":
        return True
    cert, claimed, up = (r.stats.get(k) for k in ("certified", "claimed", "upper"))
    tol = rel * L
    return bool((cert is not None and claimed is not None and abs(claimed - cert) > tol)
                or (cert is not None and up is not None and up == up and up - cert > tol))


def _ok(r):
    return r.status in ("optimal", "optimal_inaccurate") and r.value == r.value


def _evenly(items, k):
    if not k or k >= len(items):
        return list(items)
    step = len(items) / k
    return [items[int(i * step)] for i in range(k)]


if __name__ == "__main__":
    sys.exit(main())
