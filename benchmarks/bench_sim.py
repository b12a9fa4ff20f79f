"""Benchmark: the real-time factor of a simulated plan (MuJoCo, one core).

The fewest-switch plan of ``ir.example_query`` on ``builtin:star-40`` at 20°
(11 steps: 5 switches, 6 aligns) runs in ``palm`` mode with the defaults; the
figure is simulated seconds per elapsed second of the stepping loop (the model
build is left out), the median of ``--repeat`` runs, with and without the
disturbance probes (whose extra simulated time is not counted as simulated).
A figure, not an assertion; the issue's target is 10x.

Run: ``python benchmarks/bench_sim.py [--repeat 3] [--shape builtin:star-40]``
"""

from __future__ import annotations

import argparse
import statistics

import icr_regrasp as ir


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shape", default="builtin:star-40")
    ap.add_argument("--half-angle", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="a short smoke run (CI): one run of each")
    args = ap.parse_args(argv)
    if args.quick:
        args.repeat = 1
    sg = ir.switching_graph(args.shape, args.half_angle)
    plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    print(f"{args.shape} at {args.half_angle:g} deg: {len(plan.steps)} steps, "
          f"{plan.num_switches} switches")
    for disturb in (False, True):
        cfg = ir.SimConfig(disturb=disturb)
        runs = [ir.simulate_plan(args.shape, plan, config=cfg) for _ in range(args.repeat)]
        rtf = statistics.median(r.real_time_factor for r in runs)
        wall = statistics.median(r.wall_time for r in runs)
        print(f"  disturbances {'on ' if disturb else 'off'}: simulated {runs[0].sim_time:.3g} s in "
              f"{wall:.3g} s, real-time factor {rtf:.3g}x (median of {args.repeat}; "
              f"verdict {runs[0].verdict})")


if __name__ == "__main__":
    main()
