"""``margins``: the optimal switch margins of every switching edge."""

from __future__ import annotations

import sys
import time

from ..margins import certify_switches, switch_margins
from ..viz.report import HAND_MARGIN_FIELDS, format_margins, margin_fields, margin_rows, write_csv
from . import EXIT_OK
from ._build import build_graph
from ._common import margin_kwargs

__all__ = ["cmd_margins"]


def cmd_margins(args):
    if args.method == "voronoi" and args.solver is not None:
        print(f"icr-regrasp: warning: --solver {args.solver} is ignored by --method voronoi "
              "(it solves no LP)", file=sys.stderr)
    sg = build_graph(args)
    t0 = time.perf_counter()
    res = switch_margins(sg, **margin_kwargs(args))
    total = time.perf_counter() - t0
    hand = sg.hand is not None
    rows = margin_rows(res, epsilon=certify_switches(sg))
    if args.csv:   # files first: a closed stdout never loses them
        write_csv(args.csv, margin_fields(res) if res or not hand else HAND_MARGIN_FIELDS, rows)
    what = (f"with the hand of {args.hand} (d = {sg.hand.min_separation:.6g})" if hand else
            "(edge, axis)")
    print(format_margins(rows, title=f"{sg.polygon.name}: {len(rows)} switches {what}, "
                          f"half-angle {args.half_angle:g}°, method {args.method}, "
                          f"{total:.3f} s", shared_time=args.method == "lp"))
    if args.csv:
        print(f"wrote {args.csv}")
    return EXIT_OK
