"""Where a hand switch happens: its exact witness, and alternatives whose links are clear.

A switch edge of a hand's graph joins two nodes that share the kept finger; a switch
``(c, x, y)`` holds the kept finger at ``c``, the lower node's other finger at ``x`` and
the higher node's at ``y``, strictly inside one piece of each node and separated.
:func:`witness` is the planner's first choice (the middle of the longest ``c``
interval).  :func:`clear_witnesses` are the alternatives the planner moves a switch to
when the first choice makes a planar hand's links cross: candidates strictly inside the
feasible intervals of the edge's longest piece pairs
(:func:`~icr_regrasp.graph.labelled_edges.switch_points`, never an interval's end) whose
three contacts are pairwise :func:`~icr_regrasp.hand.fingers.links_clear` — the three
fingers touch at once.
"""

from __future__ import annotations

import numpy as np

from ..core.caches import declare_cache
from ..core.errors import NoRegraspSequence
from ..graph.labelled_edges import kept_axes, switch_intervals, switch_points
from ..hand.fingers import links_clear_many

declare_cache("witnesses", "planning: one exact switch (c, x, y) and its pieces per labelled edge")

__all__ = ["witness", "clear_witnesses", "CANDIDATE_PAIRS"]

#: the longest piece pairs of an edge whose switch points :func:`clear_witnesses` tries
CANDIDATE_PAIRS = 4


def _intervals(sg, a, b):
    """The edge's piece pairs ``(A, B)`` and their ``c`` intervals and middle witnesses."""
    f = sg.graph.edges[a, b]["keep"]
    (p1, ax1), (p2, ax2) = kept_axes(f)
    S1, S2 = sg.spaces[p1], sg.spaces[p2]
    A0 = np.asarray(S1.nodes.node_pieces[a - S1.offset])
    B0 = np.asarray(S2.nodes.node_pieces[b - S2.offset])
    A, B = np.repeat(A0, len(B0)), np.tile(B0, len(A0))
    same = S1.grasps.cells[A, ax1] == S2.grasps.cells[B, ax2]
    A, B = A[same], B[same]
    lo, hi, wit = switch_intervals(S1.grasps, A, ax1, S2.grasps, B, ax2, sg.hand.min_separation)
    return (S1, ax1, S2, ax2), A, B, lo, hi, wit


def witness(sg, a, b):
    """``(c, x, y, piece_a, piece_b)`` of the edge (a < b): x is a's other finger, y b's."""
    cache = sg.cache("witnesses")
    if (a, b) in cache:
        return cache[(a, b)]
    d = sg.graph.edges[a, b]
    if "witness" in d:
        c, x, y = d["witness"]
        out = (c, x, y, *d["witness_pieces"])
    else:
        _, A, B, lo, hi, wit = _intervals(sg, a, b)
        length = np.nan_to_num(hi - lo, nan=-np.inf)
        k = int(np.argmax(length)) if len(length) else -1
        if k < 0 or not np.isfinite(length[k]):  # pragma: no cover - the sweep found the overlap
            raise NoRegraspSequence(f"the switch between nodes {a} and {b} has no interior point")
        out = (*wit[k].tolist(), int(A[k]), int(B[k]))
    cache[(a, b)] = out
    return out


def clear_witnesses(sg, a, b) -> list:
    """Switches ``(c, x, y, piece_a, piece_b)`` of the edge (a < b) whose three contacts have
    clear links pairwise, from the :data:`CANDIDATE_PAIRS` longest piece pairs (cached).

    Empty for a hand without kinematics (nothing to move away from).
    """
    cache = sg.cache("witnesses")
    key = ("clear", a, b)
    if key in cache:
        return cache[key]
    hand = sg.hand
    out = []
    if hand.kinematics is not None:
        (S1, ax1, S2, ax2), A, B, lo, hi, _ = _intervals(sg, a, b)
        order = np.argsort(-np.nan_to_num(hi - lo, nan=-np.inf), kind="stable")[:CANDIDATE_PAIRS]
        pts, pair = switch_points(S1.grasps, A[order], ax1, S2.grasps, B[order], ax2,
                                  hand.min_separation, lo[order], hi[order])
        f = int(sg.graph.edges[a, b]["keep"])
        fx = [q for q in S1.pair if q != f][0]
        fy = [q for q in S2.pair if q != f][0]
        ok = np.ones(len(pts), dtype=bool)
        for (i, g), (j, h) in (((0, f), (1, fx)), ((0, f), (2, fy)), ((1, fx), (2, fy))):
            k = np.flatnonzero(ok)
            ok[k] = links_clear_many(hand, g, pts[k, i], h, pts[k, j])
        out = [(*pts[k].tolist(), int(A[order][pair[k]]), int(B[order][pair[k]]))
               for k in np.flatnonzero(ok)]
    cache[key] = out
    return out
