"""Benchmark: the real-time factor of a simulated plan (MuJoCo, one core).

The figure is also a row of ``icr-regrasp bench --targets``
(:func:`icr_regrasp.experiments.bench.sim_speed`).  The fewest-switch plan of
``ir.example_query`` on ``builtin:star-40`` at 20°
(11 steps: 5 switches, 6 aligns) runs in ``palm`` mode with the defaults; the
figure is simulated seconds per elapsed second of the stepping loop (the model
build is left out), the median of ``--repeat`` runs, with and without the
disturbance probes (whose extra simulated time is not counted as simulated).
A figure, not an assertion; the issue's target is 10x.

Run: ``python benchmarks/bench_sim.py [--repeat 3] [--shape builtin:star-40]``
"""

from __future__ import annotations

import argparse

from icr_regrasp.experiments.bench import sim_speed


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shape", default="builtin:star-40")
    ap.add_argument("--half-angle", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="a short smoke run (CI): one run of each")
    args = ap.parse_args(argv)
    if args.quick:
        args.repeat = 1
    figures = sim_speed(repeat=args.repeat, spec=args.shape, half_angle=args.half_angle)
    print(f"{args.shape} at {args.half_angle:g} deg: {figures[False][2]} steps")
    for disturb, (rtf, wall, _) in figures.items():
        print(f"  disturbances {'on ' if disturb else 'off'}: {wall:.3g} s elapsed, real-time "
              f"factor {rtf:.3g}x (median of {args.repeat})")

if __name__ == "__main__":
    main()
