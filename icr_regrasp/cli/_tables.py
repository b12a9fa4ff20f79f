"""``tables``: Tables I-III (one per half-angle) for the benchmark shapes or given shapes."""

from __future__ import annotations

from ..geometry.shapes import benchmark_names
from ..graph.build import switching_graph
from ..grasp.construction import check_work
from ..viz.report import format_table, table_title
from . import EXIT_OK
from ._common import load_spec, unique

__all__ = ["cmd_tables"]


def cmd_tables(args):
    shapes = args.shapes or [f"builtin:{n}" for n in benchmark_names()]
    polys = [load_spec(s, max_edges=args.max_edges) for s in shapes]
    angles = unique(args.half_angles)
    for p in polys:
        for a in angles:
            if p.n <= args.max_edges:
                check_work(p, a, args.max_work)
    for k, a in enumerate(angles):
        rows = [switching_graph(p, a, max_edges=args.max_edges).table_row() for p in polys]
        print(format_table(rows, title=table_title(k, a)))
        print()
    return EXIT_OK
