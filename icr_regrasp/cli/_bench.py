"""``bench``: the benchmarks of the graph build and of the speed targets."""

from __future__ import annotations

from ..experiments.bench import run_bench, run_targets
from . import EXIT_OK

__all__ = ["cmd_bench"]


def cmd_bench(args):
    if args.targets:
        run_targets(quick=args.quick, repeat=args.repeat)
    else:
        run_bench(quick=args.quick, sizes=args.sizes, repeat=args.repeat, max_work=args.max_work)
    return EXIT_OK
