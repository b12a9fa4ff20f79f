"""Benchmark: optimal switch margins of every switching edge (LP method).

One row per target shape: ``builtin:blob-300`` at 15° (176 edge-axes),
``builtin:gear-200`` at 20° (1504) and the generated 300-vertex outline
(:func:`icr_regrasp.testing.outline_300`, 2340 at 15°; target: ``icr-regrasp margins
… --method lp`` end to end in at most 3 s on the 2-core machine).

Per row: ``switch_margins`` in this process, median of ``--repeat`` runs (5 by
default) of the wall-clock and the CPU seconds (the graph and the first imports
excluded: a warm-up run first), the LPs per edge-axis (median, mean, max), the solver
calls, results not certified ``optimal``, the peak memory traced during one run
(:mod:`tracemalloc`), and the ratio to a reference run (``builtin:star-128`` at 15°) in
the same process.  With ``--end-to-end`` also a fresh ``icr-regrasp margins`` process per
run (imports, graph build, margins; median wall and CPU seconds, peak RSS).

Usage: ``python benchmarks/bench_margins.py [--quick] [--repeat N] [--solver NAME]
[--end-to-end]``
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
import tracemalloc

import numpy as np

import icr_regrasp as ir
from icr_regrasp.experiments.bench import end_to_end
from icr_regrasp.testing import outline_300

TARGETS = [("builtin:blob-300", 15.0), ("builtin:gear-200", 20.0), ("outline-300", 15.0)]
REFERENCE = ("builtin:star-128", 15.0)
END_TO_END_TARGET = 3.0      # seconds, outline-300, icr-regrasp margins --method lp


def _graph(spec, angle):
    return ir.switching_graph(outline_300() if spec == "outline-300" else spec, angle)


def run(spec, angle, solver, repeat):
    sg = _graph(spec, angle)
    walls, cpus, res = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        res = ir.switch_margins(sg, solver=solver)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    tracemalloc.start()
    ir.switch_margins(sg, solver=solver)
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    lps = np.array([r.stats["num_lps"] for r in res.values()])
    solves = next(iter(res.values())).stats["num_solves"] if res else 0
    return {"shape": spec, "angle": angle, "edges": sg.num_edges, "switches": len(res),
            "wall": statistics.median(walls), "cpu": statistics.median(cpus),
            "lps_median": float(np.median(lps)) if len(lps) else 0.0,
            "lps_mean": float(np.mean(lps)) if len(lps) else 0.0,
            "lps_max": int(lps.max()) if len(lps) else 0, "solves": solves, "peak": peak,
            "inaccurate": sum(r.status == "optimal_inaccurate" for r in res.values())}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="only the reference shape, once")
    p.add_argument("--repeat", type=int, default=None,
                   help="runs per shape (default 5, 1 with --quick)")
    p.add_argument("--solver", default="CLARABEL")
    p.add_argument("--end-to-end", action="store_true",
                   help="also time fresh `icr-regrasp margins` processes")
    args = p.parse_args(argv)
    repeat = args.repeat or (1 if args.quick else 5)
    ir.switch_margins(ir.switching_graph("builtin:star-40", 15), solver=args.solver)  # warm-up
    ref = run(*REFERENCE, args.solver, repeat)
    rows = [ref] if args.quick else [ref] + [run(s, a, args.solver, repeat) for s, a in TARGETS]
    print(f"{'shape':<18}{'deg':>4}{'sw':>6}{'wall s':>9}{'CPU s':>8}{'ms/edge':>9}"
          f"{'LPs/edge':>9}{'mean':>6}{'max':>5}{'solves':>7}{'inacc.':>7}{'peak MiB':>9}"
          f"{'/ref':>7}")
    for r in rows:
        print(f"{r['shape']:<18}{r['angle']:>4g}{r['switches']:>6}{r['wall']:>9.3f}"
              f"{r['cpu']:>8.3f}{1e3 * r['cpu'] / max(r['switches'], 1):>9.3f}"
              f"{r['lps_median']:>9.1f}{r['lps_mean']:>6.2f}{r['lps_max']:>5}{r['solves']:>7}"
              f"{r['inaccurate']:>7}{r['peak']:>9.1f}{r['cpu'] / ref['cpu']:>7.2f}")
    if not args.end_to_end:
        return
    print(f"\n{'icr-regrasp margins --method lp, end to end':<46}{'wall s':>9}{'CPU s':>8}"
          f"{'peak RSS MiB':>13}")
    with tempfile.TemporaryDirectory() as tmp:
        for spec, angle in ([REFERENCE] if args.quick else TARGETS):
            arg = spec
            if spec == "outline-300":
                arg = os.path.join(tmp, "outline-300.json")
                with open(arg, "w", encoding="utf-8") as fh:
                    json.dump(outline_300().vertices.tolist(), fh)
            t, c, rss = end_to_end(["margins", arg, "--half-angle", f"{angle:g}", "--method",
                                    "lp", "--solver", args.solver, "--no-progress"], repeat)
            note = f"  [target ≤ {END_TO_END_TARGET:g} s]" if spec == "outline-300" else ""
            print(f"{spec + f' at {angle:g}°':<46}{t:>9.2f}{c:>8.2f}{rss:>13.0f}{note}")


if __name__ == "__main__":
    main()
