"""Benchmark: regrasp queries once the switching graph is built.

* fewest-switch queries (steps included) on ``builtin:blob-300`` at 15°, warm
  (after the first query built the per-graph data): median wall-clock and CPU
  time, target 5 ms, and the ratio against the graph build in the same
  process;
* with ``--robust``: robust queries after all margins were solved in one batch;
* with ``--first-robust``: the first robust query on a fresh graph whose exact
  margins are already known (``builtin:gear-200`` at 20°, the margins solved
  once, ``--cache DIR`` keeps them on disk), i.e. the planning part of a first
  robust query (routes, switch table, widest path, steps, medial aligns),
  target 0.3 s; median over ``--repeat`` fresh graphs.

Run: ``python benchmarks/bench_planner.py [--shape builtin:blob-300] [--half-angle 15]
[--robust] [--first-robust] [--quick]``
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import icr_regrasp as ir
from icr_regrasp.experiments.bench import median_time
from icr_regrasp.margins import switch_margins


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shape", default="builtin:blob-300")
    ap.add_argument("--half-angle", type=float, default=15.0)
    ap.add_argument("--queries", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--robust", action="store_true",
                    help="also time robust queries after computing all margins in one batch")
    ap.add_argument("--first-robust", action="store_true",
                    help="time the first robust query on a fresh graph with known margins")
    ap.add_argument("--robust-shape", default="builtin:gear-200")
    ap.add_argument("--robust-half-angle", type=float, default=20.0)
    ap.add_argument("--cache", default=None, help="margins cache folder (--first-robust)")
    ap.add_argument("--quick", action="store_true", help="a short smoke run (CI)")
    args = ap.parse_args(argv)
    if args.quick:
        args.queries, args.repeat = 30, 2
        if args.first_robust:
            args.robust_shape, args.robust_half_angle = "builtin:star-40", 15.0

    poly = ir.load_shape(args.shape)
    build = median_time(lambda: ir.switching_graph(poly, args.half_angle), args.repeat)
    sg = ir.switching_graph(poly, args.half_angle)
    print(f"{args.shape} at {args.half_angle:g} deg: {poly.n} edges, {sg.grasps.num_pieces} pieces, "
          f"{sg.num_nodes} nodes, {sg.num_edges} switching edges")
    print(f"graph build (median of {args.repeat}): {1e3 * build:.1f} ms")

    rng = np.random.default_rng(0)
    L = poly.perimeter
    pts = rng.random((50 * args.queries, 2)) * L
    pts = pts[sg.grasps.contains(pts[:, 0], pts[:, 1])][: 2 * args.queries]
    pairs = list(zip(pts[0::2], pts[1::2]))

    t0 = time.perf_counter()
    ir.plan_regrasp(sg, pairs[0][0], pairs[0][1])          # builds the per-graph caches
    first = time.perf_counter() - t0
    print(f"first query (builds centres, gates, switch points, boundaries): {1e3 * first:.1f} ms")

    times, cpus, switches = [], [], []
    for s, g in pairs:
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            plan = ir.plan_regrasp(sg, s, g)
        except ir.NoRegraspSequence:
            continue
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        switches.append(plan.num_switches)
    med = statistics.median(times)
    print(f"fewest-switch query, steps included (median of {len(times)}): {1e3 * med:.2f} ms "
          f"wall, {1e3 * statistics.median(cpus):.2f} ms CPU (p90 {1e3 * np.percentile(times, 90):.2f}"
          f" ms, mean {1e3 * statistics.mean(times):.2f} ms); switches per plan: "
          f"median {statistics.median(switches):g}, max {max(switches)}")
    print(f"ratio query / graph build: {med / build:.4f}")
    check = median_time(lambda: ir.check_plan(poly, args.half_angle, plan), args.repeat)
    print(f"check_plan of the last plan (median): {1e3 * check:.2f} ms")
    print(f"target <= 5 ms median: {'met' if med <= 5e-3 else 'NOT met'}")
    if args.robust:
        t0 = time.perf_counter()
        ir.plan_regrasp(sg, pairs[0][0], pairs[0][1], objective="robust", margins="batch")
        print(f"first robust query (all margins in one batch): {time.perf_counter() - t0:.2f} s")
        for aligns in ("medial", "graph"):
            rt = []
            for s, g in pairs[1:51]:
                t0 = time.perf_counter()
                ir.plan_regrasp(sg, s, g, objective="robust", aligns=aligns)
                rt.append(time.perf_counter() - t0)
            rmed = statistics.median(rt)
            print(f"robust query afterwards, aligns={aligns!r} (median of {len(rt)}): "
                  f"{1e3 * rmed:.2f} ms; ratio robust / fewest: {rmed / med:.2f}; "
                  f"target <= 10 ms: {'met' if rmed <= 10e-3 else 'NOT met'}")


    if args.first_robust:
        first_robust(args.robust_shape, args.robust_half_angle, args.repeat, args.cache)


def first_robust(spec, half_angle, repeat, cache=None):
    """Print the first robust query's time on fresh graphs whose margins are known."""
    sg = ir.switching_graph(spec, half_angle)
    s, g = ir.example_query(sg, min_switches=2)
    t0 = time.perf_counter()
    known = switch_margins(sg, cache=cache)
    print(f"{spec} at {half_angle:g} deg: {sg.num_edges} switching edges, {len(known)} margins "
          f"({time.perf_counter() - t0:.2f} s to solve or read)")
    cpus, walls = [], []
    for _ in range(repeat):
        fresh = ir.switching_graph(spec, half_angle)
        mem = fresh.cache("margins")
        for key, val in known.items():
            mem[(int(key[0]), int(key[1]), key[2])] = val
        t0, c0 = time.perf_counter(), time.process_time()
        plan = ir.plan_regrasp(fresh, s, g, objective="robust")
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    build = median_time(lambda: ir.switching_graph(spec, half_angle), repeat)
    c, w = statistics.median(cpus), statistics.median(walls)
    print(f"first robust query on known margins (median of {repeat} fresh graphs): {c:.3f} s CPU, "
          f"{w:.3f} s wall, {plan.num_switches} switches, robustness {plan.robustness:.6g}; "
          f"ratio to the graph build {w / build:.1f}; target <= 0.3 s: "
          f"{'met' if c <= 0.3 else 'NOT met'}")


if __name__ == "__main__":
    main()
