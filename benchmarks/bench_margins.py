"""Benchmark: optimal switch margins of every switching edge (LP method).

Target: all switching edges of a 300-edge shape at 15° (builtin:blob-300, 166 edges,
176 edge-axis switches) in at most 5 s on the 2-core machine; also a graph with more than
1500 switching edges (builtin:gear-200 at 20°, 1504 edges).

Prints, per shape: total seconds (median of ``--repeat`` runs, 5 by default), median
seconds per edge-axis, LPs per edge-axis (median, mean and max), solver calls, results
not certified ``optimal``, and the ratio of the total to the target and to a reference
run (builtin:star-128 at 15°) in the same process.  The cvxpy import and the switching
graph are excluded (warm-up run first).

Usage: ``python benchmarks/bench_margins.py [--quick] [--repeat N] [--solver NAME]``
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import icr_regrasp as ir

TARGET_SECONDS = 5.0


def run(spec, angle, solver, repeat):
    sg = ir.switching_graph(spec, angle)
    times, res = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = ir.switch_margins(sg, solver=solver)
        times.append(time.perf_counter() - t0)
    total = statistics.median(times)
    lps = np.array([r.stats["num_lps"] for r in res.values()])
    solves = next(iter(res.values())).stats["num_solves"] if res else 0
    return {"shape": spec, "angle": angle, "edges": sg.num_edges, "switches": len(res),
            "total": total, "per_edge": total / max(len(res), 1),
            "lps_median": float(np.median(lps)) if len(lps) else 0.0,
            "lps_mean": float(np.mean(lps)) if len(lps) else 0.0,
            "lps_max": int(lps.max()) if len(lps) else 0, "solves": solves,
            "inaccurate": sum(r.status == "optimal_inaccurate" for r in res.values())}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="only the reference shape")
    p.add_argument("--repeat", type=int, default=None, help="runs per shape (default 5, 1 with --quick)")
    p.add_argument("--solver", default="CLARABEL")
    args = p.parse_args(argv)
    repeat = args.repeat or (1 if args.quick else 5)
    ir.switch_margins(ir.switching_graph("builtin:star-40", 15), solver=args.solver)  # warm-up
    ref = run("builtin:star-128", 15, args.solver, repeat)
    rows = [ref] if args.quick else [ref, run("builtin:blob-300", 15, args.solver, repeat),
                                     run("builtin:gear-200", 20, args.solver, repeat)]
    print(f"{'shape':<20}{'deg':>5}{'edges':>7}{'sw':>6}{'total s':>10}{'ms/edge':>10}"
          f"{'LPs/edge':>10}{'mean':>7}{'LPs max':>9}{'solves':>8}{'inacc.':>7}{'/target':>9}"
          f"{'/ref':>8}")
    for r in rows:
        print(f"{r['shape']:<20}{r['angle']:>5g}{r['edges']:>7}{r['switches']:>6}{r['total']:>10.3f}"
              f"{1e3 * r['per_edge']:>10.2f}{r['lps_median']:>10.1f}{r['lps_mean']:>7.1f}"
              f"{r['lps_max']:>9}{r['solves']:>8}{r['inaccurate']:>7}"
              f"{r['total'] / TARGET_SECONDS:>9.2f}{r['total'] / ref['total']:>8.2f}")


if __name__ == "__main__":
    main()
