"""``nodes``: the nodes of the switching graph, each with a representative grasp."""

from __future__ import annotations

from ..planning import node_grasps
from ..viz.report import HAND_NODE_FIELDS, NODE_FIELDS, format_nodes, node_rows, write_csv
from . import EXIT_OK
from ._build import build_graph

__all__ = ["cmd_nodes"]


def cmd_nodes(args):
    sg = build_graph(args)
    rows = node_rows(node_grasps(sg), sg.polygon, sg.half_angle_deg)
    if args.csv:   # files first: a closed stdout never loses them
        write_csv(args.csv, NODE_FIELDS if sg.hand is None else HAND_NODE_FIELDS, rows)
    print(format_nodes(rows, title=f"{sg.polygon.name}: {sg.num_nodes} nodes, {sg.num_edges} "
                                   f"switching edges, {sg.num_components} component(s), "
                                   f"half-angle {args.half_angle:g}°"
                                   + ("" if sg.hand is None else ", with the hand")
                                   + f"; lengths in the shape's units (perimeter "
                                   f"{sg.perimeter:.6g})"))
    if sg.num_nodes:
        print("plan from one node's grasp to another's with --start node:N --goal node:M")
    if args.csv:
        print(f"wrote {args.csv}")
    return EXIT_OK
