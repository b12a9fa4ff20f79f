"""Benchmark: the hand-aware graph build and fewest queries against the free build.

Targets (on a 300-edge shape at 15 degrees with a planar hand): the labelled
graph build at most 3x the free build; a fewest query at most 5 ms warm; all-edge
switch margins (LP method) at most 2x the free margins per edge.
Prints medians; nothing is asserted.

Run: ``python benchmarks/bench_hand.py [--shape builtin:blob-300] [--quick]``
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import icr_regrasp as ir
from icr_regrasp.bench import median_time


def planar_hand(poly, d_frac):
    """Three two-link fingers around the object, links reaching about its middle."""
    V = poly.vertices
    c = V.mean(axis=0)
    r = float(np.max(np.hypot(*(V - c).T)))
    bases = [c + 1.6 * r * np.array([np.cos(a), np.sin(a)]) for a in (-np.pi / 2, np.pi / 6,
                                                                     5 * np.pi / 6)]
    links = [(1.1 * r, 0.9 * r)] * 3
    return ir.Hand.planar(poly, bases=[tuple(b) for b in bases], links=links,
                          min_separation=d_frac * poly.perimeter, resolution=1024)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shape", default="builtin:blob-300")
    ap.add_argument("--half-angle", type=float, default=15.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--queries", type=int, default=100)
    ap.add_argument("--quick", action="store_true", help="a short smoke run (CI)")
    args = ap.parse_args(argv)
    if args.quick:
        args.shape, args.repeat, args.queries = "builtin:star-40", 2, 10
    poly = ir.load_shape(args.shape)
    t0 = time.perf_counter()
    hand = planar_hand(poly, 0.02)
    t_hand = time.perf_counter() - t0
    print(f"{args.shape} at {args.half_angle:g} deg, {poly.n} edges; planar hand in "
          f"{1e3 * t_hand:.0f} ms, reach fractions "
          + ", ".join(f"{hand.reach_fraction(f):.2f}" for f in (1, 2, 3))
          + f", d = {hand.min_separation:.4g}")
    free = median_time(lambda: ir.switching_graph(poly, args.half_angle), args.repeat)
    for name, h in (("free hand", ir.Hand.free()), ("planar hand", hand)):
        tb = median_time(lambda h=h: ir.switching_graph(poly, args.half_angle, hand=h), args.repeat)
        sg = ir.switching_graph(poly, args.half_angle, hand=h)
        print(f"  {name}: build {1e3 * tb:.1f} ms median ({tb / free:.2f}x the free build "
              f"{1e3 * free:.1f} ms); {sg.num_nodes} nodes, {sg.num_edges} edges, "
              f"{sg.num_components} components")
        rng = np.random.default_rng(0)
        nodes = list(sg.graph.nodes)
        times, sw = [], []
        for _ in range(args.queries):
            a = int(rng.choice(nodes))
            b = int(rng.choice(sg.components[sg.component_of(a)]))
            q = []
            for v in (a, b):
                S = sg.space_of(v)
                k = sg.graph.nodes[v]["pieces"][0]
                c = np.nanmean(S.grasps.vertices[k, :S.grasps.counts[k]], axis=0)
                q.append({S.pair[0]: float(c[0]), S.pair[1]: float(c[1])})
            ir.plan_regrasp(sg, q[0], q[1])           # warm: caches of these nodes
            t0 = time.perf_counter()
            p = ir.plan_regrasp(sg, q[0], q[1])
            times.append(time.perf_counter() - t0)
            sw.append(p.num_switches)
        print(f"    fewest query (warm): {1e3 * statistics.median(times):.2f} ms median over "
              f"{len(times)}, switches median {statistics.median(sw):g}, max {max(sw)}")
        if name == "planar hand":
            robust_queries(poly, args.half_angle, h, args.queries, args.quick)
    margins(poly, args.half_angle, hand, args.repeat)


def robust_queries(poly, half_angle, hand, queries, quick):
    """Robust queries with the hand: the first on a fresh graph (lazy margins), then warm."""
    rng = np.random.default_rng(1)
    sg = ir.switching_graph(poly, half_angle, hand=hand)
    nodes = [v for c in sg.components if len(c) > 1 for v in c]
    cold, warm, rob = [], [], []
    for k in range(min(queries, 5 if quick else 20)):
        a = int(rng.choice(nodes))
        b = int(rng.choice(sg.components[sg.component_of(a)]))
        q = []
        for v in (a, b):
            S = sg.space_of(v)
            p = sg.graph.nodes[v]["pieces"][0]
            c = np.nanmean(S.grasps.vertices[p, :S.grasps.counts[p]], axis=0)
            q.append({S.pair[0]: float(c[0]), S.pair[1]: float(c[1])})
        fresh = ir.switching_graph(poly, half_angle, hand=hand) if k < 3 else None
        if fresh is not None:
            t0 = time.perf_counter()
            ir.plan_regrasp(fresh, q[0], q[1], objective="robust")
            cold.append(time.perf_counter() - t0)
        ir.plan_regrasp(sg, q[0], q[1], objective="robust")
        t0 = time.perf_counter()
        p = ir.plan_regrasp(sg, q[0], q[1], objective="robust")
        warm.append(time.perf_counter() - t0)
        rob.append(p.robustness if p.robustness is not None else float("nan"))
    print(f"    robust query: cold {1e3 * statistics.median(cold):.0f} ms median of {len(cold)} "
          f"(lazy margins on a fresh graph), warm {1e3 * statistics.median(warm):.1f} ms median "
          f"of {len(warm)}")


def margins(poly, half_angle, hand, repeat):
    """All-edge switch margins per edge with the hand against the free margins per edge.

    Runs alternate (free, hand) in this process; the hand's LP contexts are rebuilt in
    every run, as the free path rebuilds its own.
    """
    sg = ir.switching_graph(poly, half_angle)
    hsg = ir.switching_graph(poly, half_angle, hand=hand)
    free = ir.switch_margins(sg)            # warm: node boundaries for the certification
    mine = ir.switch_margins(hsg)
    tf, th, ratio = [], [], []
    for _ in range(max(repeat, 5)):
        t0 = time.perf_counter()
        ir.switch_margins(sg)
        t1 = time.perf_counter()
        hsg.clear_cache("margins_lp")
        ir.switch_margins(hsg)
        t2 = time.perf_counter()
        tf.append((t1 - t0) / max(len(free), 1))
        th.append((t2 - t1) / max(len(mine), 1))
        ratio.append(th[-1] / tf[-1])
    ok = sum(r.status == "optimal" for r in mine.values())
    print(f"  margins (LP, all edges): free {1e3 * statistics.median(tf):.2f} ms per edge-axis "
          f"({len(free)}), planar hand {1e3 * statistics.median(th):.2f} ms per edge "
          f"({len(mine)}, {ok} optimal); ratio {statistics.median(ratio):.2f}x median of "
          f"{len(ratio)} (target <= 2x)")


if __name__ == "__main__":
    main()
