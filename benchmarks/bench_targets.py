"""Speed targets, one row each: ``python benchmarks/bench_targets.py [--quick] [--repeat N]``.

Margins (``--method lp`` and ``voronoi``) and the first robust query are timed
end to end, a fresh ``icr-regrasp`` process per run (median of ``--repeat``
runs, default 5, with the LPs per edge and the peak RSS); the switching-graph
builds in this process (median; traced peak memory).  Shapes: the shipped
benchmark shapes and a generated 300-vertex outline (2340 switching edges at
15°).  Same rows as the end of ``icr-regrasp bench``.
"""
import argparse

from icr_regrasp.experiments.bench import run_targets

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="small shapes, one run each")
    p.add_argument("--repeat", type=int, default=None)
    args = p.parse_args()
    run_targets(quick=args.quick, repeat=args.repeat)
