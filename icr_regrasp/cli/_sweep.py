"""``sweep``: Table I-III rows over many shapes and half-angles, in parallel."""

from __future__ import annotations

import os
import sys
import time

from ..core.errors import InvalidInputError
from ..experiments.sweep import sweep
from ..viz.report import format_tables
from ..viz.sweeps import write_plots, write_reach_plots
from . import EXIT_OK
from ._common import unique

__all__ = ["cmd_sweep"]


def cmd_sweep(args):
    if args.resume and not args.out:
        raise InvalidInputError("--resume needs --out FILE.csv (the results to resume)")
    if args.out and os.path.isdir(args.out):
        raise InvalidInputError(f"--out needs a file name (e.g. results.csv), {args.out!r} is a folder")
    scheduler = "synchronous" if args.synchronous else args.scheduler
    t0 = time.perf_counter()
    try:
        if args.hands is None and (args.queries is not None or args.seed is not None
                                   or args.no_robust):
            raise InvalidInputError("--queries, --seed and --no-robust go with --hands")
        hands = {} if args.hands is None else {  # the hand-reach experiment
            "hands": args.hands, "queries": 100 if args.queries is None else args.queries,
            "seed": args.seed or 0, "robust": not args.no_robust}
        rows = sweep(args.shapes, unique(args.half_angles), out=args.out, resume=args.resume,
                     scheduler=scheduler, workers=args.workers, retries=args.retries,
                     margins=args.margins, sizes=args.sizes, progress=not args.no_progress,
                     max_edges=args.max_edges, max_work=args.max_work, **hands)
    except KeyboardInterrupt:
        if args.out:
            print(f"icr-regrasp: finished rows are in {args.out}; run again with --resume",
                  file=sys.stderr)
        raise
    seconds = time.perf_counter() - t0
    failed = [r for r in rows if r["status"] != "ok"]
    plots = []   # files first: a closed stdout never loses them
    if args.plots and len(failed) < len(rows):
        plots = (write_plots if args.hands is None else write_reach_plots)(rows, args.plots)
    print(format_tables(rows, margins=args.margins))
    no_robust = [r for r in rows if r["status"] == "ok" and r.get("robust_status") == "error"]
    if no_robust:
        print(f"\nno robust plans for {len(no_robust)} row(s): {no_robust[0]['error']}")
    print(f"\n{len(rows)} rows ({len(rows) - len(failed)} ok, {len(failed)} failed) "
          f"in {seconds:.1f} s" + (f"; written to {args.out}" if args.out else ""))
    if args.plots:
        if len(failed) < len(rows):
            for path in plots:
                print(f"wrote {path}")
        else:
            print("no plots: every row failed", file=sys.stderr)
    return EXIT_OK
