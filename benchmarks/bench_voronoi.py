"""Benchmark: all switching margins with the Voronoi method (one L∞ diagram per node).

Usage::

    python benchmarks/bench_voronoi.py                # blob-300 at 15° (target: <= 5 s)
    python benchmarks/bench_voronoi.py --outline      # the generated 300-vertex outline at 15°
    python benchmarks/bench_voronoi.py --lp           # also the LP method, and the agreement
    python benchmarks/bench_voronoi.py --full --lp    # every benchmark shape at 10°, 15°, 20°
    python benchmarks/bench_voronoi.py --hand         # with hands: time per edge against free
    python benchmarks/bench_voronoi.py --hand --full --lp   # every benchmark shape, LP agreement
    python benchmarks/bench_voronoi.py --search --outline   # the search alone: batched / per edge

Times are medians over ``--repeat`` runs, each on a fresh switching graph (so
the diagrams are rebuilt, all nodes in one pass, then the search of every edge
certified in one batch, as ``switch_margins`` does).  As a
yardstick of the machine's speed in this process, the reference run evaluates
``icr_size`` at 20 000 points of the same graph; the ratio margins / reference makes
runs on a loaded machine comparable.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import icr_regrasp as ir  # noqa: E402
from icr_regrasp.grasp.icr import icr_size, node_boundary  # noqa: E402
from icr_regrasp.margins.result import certify  # noqa: E402
from icr_regrasp.margins.voronoi_search import _switch, voronoi_margins  # noqa: E402
from icr_regrasp.medial.voronoi import linf_voronoi_many  # noqa: E402
from icr_regrasp.testing import planar_hand  # noqa: E402

SHAPES = ["star-128", "blob-256", "blob-300", "gear-200"]
ANGLES = [10.0, 15.0, 20.0]


def _items(sg):
    return [(a, b, ax) for a, b, d in sg.graph.edges(data=True) for ax in d["axes"]]


def _shape(name):
    if name == "outline-300":
        from icr_regrasp.testing import outline_300

        return outline_300()
    return ir.load_shape(f"builtin:{name}")


def run_voronoi(spec, alpha):
    sg = ir.switching_graph(spec, alpha)
    for v in range(sg.num_nodes):          # the boundaries belong to the graph, not the method
        node_boundary(sg, v)
    t0 = time.perf_counter()
    linf_voronoi_many(sg, range(sg.num_nodes))
    t1 = time.perf_counter()
    res = voronoi_margins(sg, _items(sg))       # the search, certified in one batch
    t2 = time.perf_counter()
    return sg, res, t1 - t0, t2 - t1


def reference(sg, m=20000):
    rng = np.random.default_rng(0)
    u, w = rng.random(m) * sg.perimeter, rng.random(m) * sg.perimeter
    t0 = time.perf_counter()
    icr_size(sg, u, w)
    return time.perf_counter() - t0


def bench(name, alpha, repeat, with_lp):
    spec = _shape(name)
    builds, searches, refs = [], [], []
    for _ in range(repeat):
        sg, res, tb, ts = run_voronoi(spec, alpha)
        builds.append(tb)
        searches.append(ts)
        refs.append(reference(sg))
    total = [b + s for b, s in zip(builds, searches)]
    per_edge = statistics.median(r.stats["seconds"] for r in res.values())
    edges = statistics.median(r.stats["voronoi_edges"] for r in res.values())
    L = sg.perimeter
    certified = 0
    for r in res.values():
        s = icr_size(sg, np.array([r.center_a[0], r.center_b[0]]),
                     np.array([r.center_a[1], r.center_b[1]]))
        certified += bool(s.min() >= r.value - 1e-9 * L)
    tot, tb, ts = (statistics.median(x) for x in (total, builds, searches))
    line = (f"{name:11s} {alpha:4.0f}°  items {len(res):5d}  total {tot:6.3f} s"
            f"  (diagrams {tb:6.3f} s, search {ts:6.3f} s)"
            f"  median/edge {1e3 * per_edge:6.2f} ms  branches/edge {edges:6.0f}"
            f"  certified {certified}/{len(res)}"
            f"  ratio total/ref {tot / statistics.median(refs):6.1f}")
    if with_lp:
        from icr_regrasp.margins import switch_margins

        t0 = time.perf_counter()
        lp = switch_margins(sg, method="lp")
        tlp = time.perf_counter() - t0
        diff = max(abs(lp[k].value - res[k].value) for k in res) / L
        line += f"  LP {tlp:7.2f} s (vor/LP {tot / tlp:5.3f})  max|Δ|/L {diff:.1e}"
    print(line, flush=True)


def arcs_hand(L, d_frac=0.03):
    """Finger 1 on 70 % of the boundary, finger 2 on 60 % (across the seam), 3 everywhere."""
    return ir.Hand({1: [(0.7 * L, 0.4 * L)], 2: [(0.5 * L, 0.1 * L)]}, min_separation=d_frac * L)


def _all_margins(sg):
    """Every margin by the Voronoi method, the boundaries first (untimed).

    Returns ``(diagram seconds, search seconds, results)``: the diagrams of the nodes
    with edges, then the search over all edges.
    """
    from icr_regrasp.graph.labelled import PAIRS, HandSwitchingGraph
    from icr_regrasp.margins import switch_margins

    if isinstance(sg, HandSwitchingGraph):
        views = [(sg.pair_view(p), sg.spaces[p].offset) for p in PAIRS]
    else:
        views = [(sg, 0)]
    used = {v for e in sg.graph.edges() for v in e}
    for view, _ in views:
        for n in range(view.num_nodes):
            node_boundary(view, n)
    t0 = time.perf_counter()
    for view, off in views:
        linf_voronoi_many(view, [n for n in range(view.num_nodes) if n + off in used])
    t1 = time.perf_counter()
    res = switch_margins(sg, method="voronoi")
    return t1 - t0, time.perf_counter() - t1, res


def bench_hand(name, alpha, repeat, with_lp):
    P = _shape(name)
    L = P.perimeter
    hands = {"planar": planar_hand(P, 0.02), "arcs": arcs_hand(L)}
    per = {k: [] for k in ("free", *hands)}       # (total, search) per edge
    sizes = {}
    for _ in range(repeat):
        sg = ir.switching_graph(P, alpha)
        td, ts, rf = _all_margins(sg)
        n = max(len(rf), 1)
        per["free"].append(((td + ts) / n, ts / n))
        sizes["free"] = len(rf)
        for hn, h in hands.items():
            hsg = ir.switching_graph(P, alpha, hand=h)
            td, ts, rh = _all_margins(hsg)
            n = max(len(rh), 1)
            per[hn].append(((td + ts) / n, ts / n))
            sizes[hn] = (len(rh), hsg)

    def med(key, i):
        return 1e3 * statistics.median(x[i] for x in per[key])

    line = (f"{name:11s} {alpha:4.0f}°  free: {sizes['free']:5d} edges "
            f"{med('free', 0):6.2f} ms/edge (search {med('free', 1):5.2f})")
    for hn in hands:
        n, hsg = sizes[hn]
        r_tot = statistics.median(h[0] / f[0] for h, f in zip(per[hn], per["free"]))
        r_s = statistics.median(h[1] / f[1] for h, f in zip(per[hn], per["free"]))
        line += (f"  {hn}: {n:5d} edges {med(hn, 0):6.2f} ms/edge (search {med(hn, 1):5.2f})"
                 f" hand/free {r_tot:4.2f} (search {r_s:4.2f})")
        if with_lp:
            from icr_regrasp.margins import switch_margins

            vor = _all_margins(hsg)[2]
            lp = switch_margins(hsg, method="lp")
            diff = max((abs(lp[k].value - vor[k].value) for k in lp), default=0.0) / L
            line += f" LP max|Δ|/L {diff:.1e}"
    print(line, flush=True)


def bench_search(name, alpha, repeat):
    """The search alone, over diagrams already built: ``voronoi_margins`` (all edges batched,
    certified) against the search one edge at a time certified in one batch (the same
    results), interleaved; CPU seconds (``time.process_time``), medians."""
    sg = ir.switching_graph(_shape(name), alpha)
    diagrams = linf_voronoi_many(sg, range(sg.num_nodes))
    items = _items(sg)

    def per_edge():
        out = {k: _switch(sg, *k) for k in items}
        certify(sg, list(out.values()))
        return out

    def cold():            # the branch rows are derived per run, as in a fresh process
        for d in diagrams.values():
            for k in [k for k in d._memo if k[0] == "branches"]:
                del d._memo[k]

    times = {"per_edge": [], "batched": [], "certify": []}
    for _ in range(max(repeat, 1)):
        for key, f in (("per_edge", per_edge), ("batched", lambda: voronoi_margins(sg, items))):
            cold()
            t0 = time.process_time()
            res = f()
            times[key].append(time.process_time() - t0)
        t0 = time.process_time()
        certify(sg, list(res.values()))
        times["certify"].append(time.process_time() - t0)
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"{name:11s} {alpha:4.0f}°  items {len(items):5d}  search + certify: per edge "
          f"{med['per_edge']:6.3f} s, batched {med['batched']:6.3f} s (of which certify "
          f"{med['certify']:6.3f} s), batched/per edge {med['batched'] / med['per_edge']:5.3f}"
          f"  (CPU, median of {len(times['batched'])})", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="every benchmark shape and angle")
    ap.add_argument("--lp", action="store_true", help="also run the LP method and compare")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="a short smoke run (CI): star-128 at 15°, once")
    ap.add_argument("--hand", action="store_true",
                    help="hand graphs (planar and arcs hands) against the free graph, per edge")
    ap.add_argument("--outline", action="store_true",
                    help="the generated 300-vertex outline (icr_regrasp.testing.outline_300) at 15°")
    ap.add_argument("--search", action="store_true",
                    help="the search alone over built diagrams: batched against one edge at a time")
    args = ap.parse_args(argv)
    cases = [(s, a) for s in SHAPES for a in ANGLES] if args.full else [("blob-300", 15.0)]
    if args.outline:
        cases = [("outline-300", 15.0)]
    if args.hand and args.full:
        cases = [(s, 15.0) for s in SHAPES]
    if args.quick:
        cases, args.repeat = [("star-128", 15.0)], 1
    for name, alpha in cases:
        if args.search:
            bench_search(name, alpha, args.repeat)
        else:
            (bench_hand if args.hand else bench)(name, alpha, args.repeat, args.lp)


if __name__ == "__main__":
    main()
