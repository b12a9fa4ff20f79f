"""Benchmark: a sweep on the synchronous scheduler vs a local Dask cluster.

Run ``python benchmarks/bench_sweep.py [--repeat 3] [--workers 2]``; prints the
median wall time of each way and the ratio synchronous / cluster (the
cluster's start-up is timed separately and not included in its sweep time).
"""

import argparse
import statistics
import time

import icr_regrasp as ir

SHAPES = ["builtin:star", "builtin:gear", "builtin:blob", "builtin:ellipse", "builtin:regular"]
ANGLES = [10.0, 15.0, 20.0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sizes", type=int, nargs="+", default=[32, 64, 128, 256])
    ap.add_argument("--quick", action="store_true", help="a short smoke run (CI)")
    args = ap.parse_args()
    if args.quick:
        args.repeat, args.sizes = 1, [32, 64]
    from dask.distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=50)
    client = Client(cluster)
    startup = time.perf_counter() - t0
    ir.sweep(["builtin:square"], [10.0], client=client)  # warm the workers' imports
    sync, dist = [], []
    for _ in range(args.repeat):
        t = time.perf_counter()
        a = ir.sweep(SHAPES, ANGLES, sizes=args.sizes, scheduler="synchronous")
        sync.append(time.perf_counter() - t)
        t = time.perf_counter()
        b = ir.sweep(SHAPES, ANGLES, sizes=args.sizes, client=client)
        dist.append(time.perf_counter() - t)
        assert [r["num_edges"] for r in a] == [r["num_edges"] for r in b]
    client.close()
    cluster.close()
    ms, md = statistics.median(sync), statistics.median(dist)
    print(f"{len(a)} tasks ({len(SHAPES)} families x {len(args.sizes)} sizes x {len(ANGLES)} angles)")
    print(f"cluster start-up ({args.workers} workers): {startup:.2f} s")
    print(f"synchronous   median {ms:.2f} s")
    print(f"local cluster median {md:.2f} s   ratio sync/cluster {ms / md:.2f}")


if __name__ == "__main__":
    main()
