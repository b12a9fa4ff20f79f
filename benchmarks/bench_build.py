"""Graph-build benchmark: ``python benchmarks/bench_build.py [--quick] [--stages]``.

First the build's stages (pieces, nodes with their projections, the sweep and
the graph) on ``builtin:blob-300`` and an ``n = 2048`` blob at 20°: medians of
the process CPU time and of wall-clock time, the peak traced memory, and the
ratio to a fixed reference workload timed in the same process (one sort of
2**20 random numbers), which is steadier than seconds on a shared machine.
Then (without ``--stages``) the same as ``icr-regrasp bench``: medians, the
ratio against the per-pair reference, the growth exponent over n and peak
memory.
"""
import statistics
import sys
import time
import tracemalloc

import numpy as np

from icr_regrasp.experiments.bench import run_bench
from icr_regrasp.geometry.polygon import Polygon
from icr_regrasp.geometry.shapes import blob
from icr_regrasp.graph.build import switching_graph
from icr_regrasp.grasp.nodes import NodeSet
from icr_regrasp.grasp.pieces import grasp_set
from icr_regrasp.io.shapefiles import load_shape


def _times(fn, repeat):
    """Medians of CPU and wall seconds of ``fn()`` over ``repeat`` runs (after one warm-up)."""
    fn()
    cpu, wall = [], []
    for _ in range(repeat):
        c, w = time.process_time(), time.perf_counter()
        fn()
        cpu.append(time.process_time() - c)
        wall.append(time.perf_counter() - w)
    return statistics.median(cpu), statistics.median(wall)


def _reference():
    """The reference workload: sorting 2**20 random numbers."""
    x = np.random.default_rng(0).random(1 << 20)
    return lambda: np.sort(x)


def stages(quick=False, out=print):
    """Print the stage table of the build (medians, ratios to the reference workload)."""
    ref_cpu, ref_wall = _times(_reference(), 5 if quick else 21)
    out(f"reference workload (sort of 2**20 numbers): {1e3 * ref_cpu:.1f} ms CPU, "
        f"{1e3 * ref_wall:.1f} ms wall (median)")
    out(f"{'shape':<12}{'stage':<22}{'CPU ms':>9}{'wall ms':>9}{'× ref':>8}")
    cases = [("blob-300", load_shape("builtin:blob-300"), 5 if quick else 31)]
    if not quick:
        cases.append(("blob-2048", Polygon(blob(2048), name="blob-2048"), 5))
    for name, P, repeat in cases:
        G = grasp_set(P, 20.0, max_edges=None)

        def nodes(G=G):
            N = NodeSet(G)
            return N.u_arcs, N.w_arcs, N.areas

        rows = [("pieces", lambda P=P: grasp_set(P, 20.0, max_edges=None)),
                ("nodes + projections", nodes),
                ("whole build", lambda P=P: switching_graph(P, 20.0, max_edges=None))]
        for stage, fn in rows:
            c, w = _times(fn, repeat)
            out(f"{name:<12}{stage:<22}{1e3 * c:>9.1f}{1e3 * w:>9.1f}{c / ref_cpu:>8.2f}")
        tracemalloc.start()
        switching_graph(P, 20.0, max_edges=None)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        out(f"{name:<12}{'peak traced memory':<22}{peak / 2**20:>9.0f} MiB")


if __name__ == "__main__":
    quick = "--quick" in sys.argv
    stages(quick=quick)
    if "--stages" not in sys.argv:
        print()
        run_bench(quick=quick)
