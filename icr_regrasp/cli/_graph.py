"""``graph``: one switching graph, its table row, its files and its picture."""

from __future__ import annotations

import json
import os

from ..viz import plot_grasp_space, plot_pair_space
from ..viz.report import format_table
from . import EXIT_OK
from ._build import build_graph
from ._common import check_figure_path, no_hand, save_figure

__all__ = ["cmd_graph"]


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
