"""Graph-build benchmark: ``python benchmarks/bench_build.py [--quick]``.

Same as ``icr-regrasp bench``: medians, the ratio against the per-pair
reference in the same process, the growth exponent over n and peak memory.
"""
import sys

from icr_regrasp.bench import run_bench

if __name__ == "__main__":
    run_bench(quick="--quick" in sys.argv)
