"""Benchmark: the hand-aware graph build and fewest queries against the free build.

Targets (on a 300-edge shape at 15 degrees with a planar hand): the labelled
graph build at most 3x the free build; a fewest query at most 5 ms warm; all-edge
switch margins (LP method) at most 2x the free margins per edge.  Also timed: the
checker with the hand (every contact's inverse kinematics and link collisions)
on an example plan.
Prints medians; nothing is asserted.  The builds alternate (free, hand) in this
process and the ratio is the median of the per-run ratios, wall clock and CPU
time, so that other load on the machine cancels out.

Run: ``python benchmarks/bench_hand.py [--shape builtin:blob-300] [--quick]``
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import icr_regrasp as ir
from icr_regrasp.experiments.bench import median_time
from icr_regrasp.io.plan import read_plan
from icr_regrasp.testing import hand_node_grasp, planar_hand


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
    hand = planar_hand(poly, 0.02, resolution=1024)
    t_hand = time.perf_counter() - t0
    print(f"{args.shape} at {args.half_angle:g} deg, {poly.n} edges; planar hand in "
          f"{1e3 * t_hand:.0f} ms, reach fractions "
          + ", ".join(f"{hand.reach_fraction(f):.2f}" for f in (1, 2, 3))
          + f", d = {hand.min_separation:.4g}")
    for name, h in (("free hand", ir.Hand.free()), ("planar hand", hand)):
        b = builds(poly, args.half_angle, h, max(args.repeat, 5))
        sg = ir.switching_graph(poly, args.half_angle, hand=h)
        print(f"  {name}: build {1e3 * b['hand']:.1f} ms median, {b['ratio']:.2f}x the free build "
              f"{1e3 * b['free']:.1f} ms (CPU time {b['ratio_cpu']:.2f}x; medians of {b['runs']} "
              f"alternating runs, target <= 3x); {sg.num_nodes} nodes, {sg.num_edges} edges, "
              f"{sg.num_components} components")
        rng = np.random.default_rng(0)
        nodes = list(sg.graph.nodes)
        times, sw, refused = [], [], 0
        for _ in range(args.queries):
            a = int(rng.choice(nodes))
            b = int(rng.choice(sg.components[sg.component_of(a)]))
            q = [hand_node_grasp(sg, v) for v in (a, b)]
            try:                                      # a planar hand's links may cross on every route
                ir.plan_regrasp(sg, q[0], q[1])       # warm: caches of these nodes
            except ir.NoRegraspSequence:
                refused += 1
                continue
            t0 = time.perf_counter()
            p = ir.plan_regrasp(sg, q[0], q[1])
            times.append(time.perf_counter() - t0)
            sw.append(p.num_switches)
        if times:
            print(f"    fewest query (warm): {1e3 * statistics.median(times):.2f} ms median over "
                  f"{len(times)}, switches median {statistics.median(sw):g}, max {max(sw)}; "
                  f"{refused} refused (crossing links on every route)")
        if name == "planar hand":
            checks(poly, args.half_angle, sg, max(args.repeat, 5))
            robust_queries(poly, args.half_angle, h, args.queries, args.quick)
    margins(poly, args.half_angle, hand, args.repeat)


def builds(poly, half_angle, hand, repeat):
    """Median wall and CPU seconds of the free and the hand-aware builds, run alternately."""
    runs = {"free": lambda: ir.switching_graph(poly, half_angle),
            "hand": lambda: ir.switching_graph(poly, half_angle, hand=hand)}
    for fn in runs.values():
        fn()
    wall = {k: [] for k in runs}
    cpu = {k: [] for k in runs}
    for _ in range(repeat):
        for k, fn in runs.items():
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            wall[k].append(time.perf_counter() - t0)
            cpu[k].append(time.process_time() - c0)
    med = statistics.median
    return {"free": med(wall["free"]), "hand": med(wall["hand"]), "runs": repeat,
            "ratio": med([h / f for h, f in zip(wall["hand"], wall["free"])]),
            "ratio_cpu": med([h / max(f, 1e-9) for h, f in zip(cpu["hand"], cpu["free"])])}


def checks(poly, half_angle, sg, repeat):
    """The checker on an example plan: with the hand (reach by inverse kinematics) and without."""
    from icr_regrasp.planning import example_query

    q = example_query(sg, min_switches=2) or example_query(sg, min_switches=1)
    if q is None:
        print("    checker: no example plan (no switch)")
        return
    plan = ir.plan_regrasp(sg, *q)
    try:                                  # the same plan without its hand: force closure only
        bare = read_plan(dict(plan.to_dict(), hand=None))
    except ir.PlanFormatError:
        bare = None
    with_hand = median_time(lambda: ir.check_plan(poly, half_angle, plan, hand=sg.hand), repeat)
    line = (f"    checker with the hand: {1e3 * with_hand:.1f} ms median on a {len(plan.steps)}-step "
            f"plan ({plan.num_switches} switches)")
    if bare is not None:
        alone = median_time(lambda: ir.check_plan(poly, half_angle, bare), repeat)
        line += f"; without the hand {1e3 * alone:.1f} ms"
    print(line)


def robust_queries(poly, half_angle, hand, queries, quick):
    """Robust queries with the hand: the first on a fresh graph (lazy margins), then warm."""
    rng = np.random.default_rng(1)
    sg = ir.switching_graph(poly, half_angle, hand=hand)
    nodes = [v for c in sg.components if len(c) > 1 for v in c]
    cold, warm, rob = [], [], []
    for _ in range(min(queries, 5 if quick else 20)):
        a = int(rng.choice(nodes))
        b = int(rng.choice(sg.components[sg.component_of(a)]))
        q = [hand_node_grasp(sg, v) for v in (a, b)]
        fresh = ir.switching_graph(poly, half_angle, hand=hand) if len(cold) < 3 else None
        try:                                          # a planar hand's links may cross everywhere
            if fresh is not None:
                t0 = time.perf_counter()
                ir.plan_regrasp(fresh, q[0], q[1], objective="robust")
                cold.append(time.perf_counter() - t0)
            ir.plan_regrasp(sg, q[0], q[1], objective="robust")
        except ir.NoRegraspSequence:
            continue
        t0 = time.perf_counter()
        p = ir.plan_regrasp(sg, q[0], q[1], objective="robust")
        warm.append(time.perf_counter() - t0)
        rob.append(p.robustness if p.robustness is not None else float("nan"))
    if not warm:
        print("    robust query: every query refused (crossing links)")
        return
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
