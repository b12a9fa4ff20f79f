"""The switching graph of a command's options (shape, half-angle, limits, hand)."""

from __future__ import annotations

from ..core.options import MAX_EDGES, MAX_WORK
from ..graph.build import switching_graph
from ..grasp.pieces import check_work
from ._common import hand_of, load

__all__ = ["build_graph"]


def build_graph(args):
    poly = load(args)
    max_edges = getattr(args, "max_edges", MAX_EDGES)
    if max_edges is not None and poly.n <= max_edges:
        check_work(poly, args.half_angle, getattr(args, "max_work", MAX_WORK))
    hand = hand_of(args, poly)
    if hand is not None:
        return switching_graph(poly, args.half_angle, hand=hand, max_edges=max_edges)
    return switching_graph(poly, args.half_angle, max_edges=max_edges)
