"""The LP method on a hand's grasp spaces: the free branch and bound, posed per reach case.

For a switch of a :class:`~icr_regrasp.graph.labelled.HandSwitchingGraph` edge
``(a, b)`` (kept finger ``k`` at ``c``, released finger ``r`` at ``x``, placed
finger ``p`` at ``y``) the margin is the largest ``t`` such that the square of
half-side ``t`` around ``(c, x)`` lies in node ``a`` of ``G_{kr}``, the square
around ``(c, y)`` lies in node ``b`` of ``G_{kp}`` and
``|x − y|_circ ≥ d + 2t``.

A square lies in one reach box (its projections are connected, so each lies
in one arc of its finger's reach; an arc across the seam is one arc), so the
problem splits into *cases*: one arc of ``R_k`` (common to both squares), one
of ``R_r`` and one of ``R_p``.  Within a case every grid cell holds at most one
clipped piece of a node (one free piece, one reach box, one side of the
separation band: an off-diagonal cell meets only one of its two linear
cases), which is exactly what the free branch and bound
(:mod:`icr_regrasp.margins.lp`) needs: a :class:`~icr_regrasp.margins.context.Context`
per case, holding both pair spaces' pieces with the kept finger's coordinate
first.  The separation is one of the linear alternatives
``d + 2t + mL ≤ x − y ≤ L − d − 2t + mL`` for the lifts ``m`` that unwrapped
coordinates allow, passed as the task's ``pair_rows``.  The optimum of the
edge is the best over its cases and alternatives.  ``docs/formulations.md``
proves it exact.
"""

from __future__ import annotations

import numpy as np

from ..core.caches import declare_cache
from ..graph.labelled_edges import kept_axes
from .context import Context
from .lp import Task

# the cache keys this module owns on every switching graph
declare_cache("margins_lp", "margins: per kept finger and reach case, the LP pieces and contexts")

__all__ = ["hand_tasks", "reach_groups", "separation_rows"]


def reach_groups(arcs, L):
    """Group index of each reach arc: an arc across the seam (``[a, L]`` and ``[0, b]``) is one.

    Examples
    --------
    >>> reach_groups(np.array([[0.0, 1.0], [3.0, 4.0], [8.0, 10.0]]), 10.0).tolist()
    [0, 1, 0]
    >>> reach_groups(np.array([[0.0, 10.0]]), 10.0).tolist()
    [0]
    """
    arcs = np.asarray(arcs, float).reshape(-1, 2)
    g = np.arange(len(arcs))
    if len(arcs) > 1 and arcs[0, 0] <= 0.0 and arcs[-1, 1] >= L:
        g[-1] = 0
    return g


def separation_rows(d, L, lifts=(-2, -1, 0, 1)):
    """The alternatives of ``|x − y|_circ ≥ d + 2t`` as rows on ``(c, x, y, t)``.

    One row set per lift ``m``: ``x − y ≥ d + 2t + mL`` and ``x − y ≤ L − d − 2t + mL``
    (unwrapped ``x, y`` in ``[0, 2L]``, so ``m`` in ``-2 … 1`` covers every case).

    Examples
    --------
    >>> G, h = separation_rows(1.0, 10.0, lifts=(0,))[0]
    >>> G.tolist(), h.tolist()
    ([[0.0, -1.0, 1.0, 2.0], [0.0, 1.0, -1.0, 2.0]], [-1.0, 9.0])
    """
    G = np.array([[0.0, -1.0, 1.0, 2.0], [0.0, 1.0, -1.0, 2.0]])
    return [(G, np.array([-d - m * L, L - d + m * L])) for m in lifts]


class _Pieces:
    """One pair space's pieces with the kept finger first, and their reach groups."""

    def __init__(self, hsg, pair, kept_index):
        S = hsg.spaces[pair]
        G = S.grasps
        L = hsg.perimeter
        hand = hsg.hand
        self.offset = S.offset
        cells = G.cells
        H = np.concatenate([G.halfplanes, G.extra], axis=1) if G.num_pieces else \
            np.zeros((0, 10, 3))
        # the piece's reach rectangle (rows 0..3 of ``extra``): u in [-e0, e1], w in [-e2, e3]
        E = G.extra
        um = 0.5 * (E[:, 1, 2] - E[:, 0, 2])
        wm = 0.5 * (E[:, 3, 2] - E[:, 2, 2])
        groups = []
        for fin, mid in zip(pair, (um, wm)):
            arcs = hand.reach_of(fin)
            gi = reach_groups(arcs, L)
            idx = np.clip(np.searchsorted(arcs[:, 0], mid, side="right") - 1, 0, len(arcs) - 1) \
                if len(arcs) else np.zeros(len(mid), np.int64)
            groups.append(gi[idx] if len(arcs) else idx)
        if kept_index == 1:
            cells = cells[:, ::-1]
            H = H[..., [1, 0, 2]]
            groups = groups[::-1]
        self.cells, self.H = cells, H
        self.gk, self.go = groups                      # kept finger's group, other finger's
        self.node = np.asarray(S.nodes.piece_node, np.int64)[:G.num_pieces] + S.offset
        # the (kept group, other group) cases of each global node
        self.cases = {}
        for v, gk, go in zip(self.node.tolist(), self.gk.tolist(), self.go.tolist()):
            self.cases.setdefault(v, set()).add((gk, go))

    def select(self, gk, go):
        return np.flatnonzero((self.gk == gk) & (self.go == go))


def hand_tasks(hsg, switches):
    """LP tasks of the separated switches ``switches`` (:class:`~icr_regrasp.graph.base.Switch`
    records of a hand's graph): one per overlap arc and reach case.

    Every task carries the :class:`~icr_regrasp.margins.context.Context` of its case
    (shared by the tasks of that case) and the separation alternatives.
    """
    if not switches:
        return []
    L = hsg.perimeter
    d = float(hsg.hand.min_separation)
    cache = hsg.cache("margins_lp")
    rows = separation_rows(d, L)
    tasks = []
    for sw in switches:
        a, b = sw.a, sw.b
        k = int(sw.fingers["keep"])
        (p1, i1), (p2, i2) = kept_axes(k)
        if ("pieces", k) not in cache:
            cache[("pieces", k)] = (_Pieces(hsg, p1, i1), _Pieces(hsg, p2, i2))
        sides = cache[("pieces", k)]
        pa = hsg.pair_of(a)
        A, B = sides if pa == p1 else sides[::-1]
        for gk, ga in sorted(A.cases.get(a, ())):
            for gk2, gb in sorted(B.cases.get(b, ())):
                if gk2 != gk:
                    continue
                g1, g2 = (ga, gb) if pa == p1 else (gb, ga)
                ctx = _context(hsg, cache, k, sides, gk, g1, g2)
                for s, t in sw.arcs:
                    tasks.append(Task(sw.key, a, b, float(s), float(t), ctx=ctx,
                                      pair_rows=rows, common_only=True))
    return tasks


def _context(hsg, cache, k, sides, gk, g1, g2):
    key = ("ctx", k, gk, g1, g2)
    if key not in cache:
        S1, S2 = sides
        s1, s2 = S1.select(gk, g1), S2.select(gk, g2)
        cells = np.concatenate([S1.cells[s1], S2.cells[s2]])
        H = np.concatenate([S1.H[s1], S2.H[s2]])
        node = np.concatenate([S1.node[s1], S2.node[s2]])
        cache[key] = Context(hsg.polygon, hsg.grasps.tolerance, cells, H, node, "u")
    return cache[key]
