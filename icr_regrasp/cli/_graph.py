"""``graph`` (one switching graph, its files and picture) and ``tables`` (Tables I-III)."""

from __future__ import annotations

import json
import os

from ..grasps import check_work
from ..plot import plot_grasp_space, plot_pair_space
from ..report import format_table, table_title
from ..shapes import benchmark_names
from ..switching import switching_graph
from . import EXIT_OK
from ._common import build_graph, check_figure_path, load_spec, no_hand, save_figure, unique

__all__ = ["cmd_graph", "cmd_tables"]


def cmd_graph(args):
    if getattr(args, "plot", None):
        check_figure_path(args.plot)
    sg = build_graph(args)
    wrote = []   # files first: a closed stdout never loses them
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(sg.to_dict(timings=not args.no_timings), fh, indent=1)
        wrote.append(args.json)
    if args.graphml:
        no_hand(args, "--graphml")
        sg.to_graphml(args.graphml)
        wrote.append(args.graphml)
    if getattr(args, "plot", None):
        if getattr(args, "hand", None) is None:
            wrote.append(save_figure(plot_grasp_space(sg), args.plot, say=False))
        else:   # one picture per finger pair: FILE-12.png, FILE-13.png, FILE-23.png
            root, ext = os.path.splitext(args.plot)
            for f, g in sg.spaces:
                wrote.append(save_figure(plot_pair_space(sg, (f, g)),
                                          f"{root}-{f}{g}{ext or '.png'}", say=False))
    print(format_table([sg.table_row()], title=f"half-angle {args.half_angle:g}°"))
    for path in wrote:
        print(f"wrote {path}")
    return EXIT_OK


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
