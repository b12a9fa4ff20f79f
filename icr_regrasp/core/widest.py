"""Graph searches that scipy and networkx do not offer in the form needed here.

:func:`widest_bottleneck` is the one widest-path (maximum-bottleneck)
routine of the package: a Dijkstra-like search on a max-heap whose edge
weights may be *lazy* — an edge enters the heap with a cheap upper bound
and its exact weight is asked for only when it reaches the top.  Written by
hand: networkx and scipy have widest paths only through spanning trees of a
fully weighted graph, and the lazy weights are what keeps robust queries
cheap (most exact switch margins are never computed).
"""

from __future__ import annotations

import heapq
import math

__all__ = ["widest_bottleneck"]


def widest_bottleneck(edges_of, sources, targets, weight, *, bound=None, positive=True):
    """The largest bottleneck (smallest edge weight) over paths from ``sources`` to ``targets``.

    Parameters
    ----------
    edges_of : callable
        ``edges_of(v)`` → iterable of ``(w, key)``: the neighbours of ``v`` and
        an edge key (any hashable).
    sources, targets : iterable
        Start vertices (bottleneck ``+inf`` there) and goal vertices.
    weight : callable
        ``weight(key)`` → the exact weight of an edge (called at most once per
        key and search).
    bound : callable, optional
        ``bound(key)`` → an upper bound of ``weight(key)``; edges are then
        weighed only when their bound could still improve the answer.
    positive : bool, default True
        Use only edges of positive weight (``False``: zero-weight edges too).

    Returns
    -------
    float or None
        The best bottleneck (``inf`` when a source is a target), or ``None``
        if no target is reachable (through edges of positive weight, by default).

    Examples
    --------
    >>> adj = {0: [(1, "a"), (2, "b")], 1: [(0, "a"), (3, "c")], 2: [(0, "b"), (3, "d")],
    ...        3: [(1, "c"), (2, "d")]}
    >>> w = {"a": 5, "b": 2, "c": 3, "d": 9}
    >>> widest_bottleneck(adj.get, [0], [3], w.get)
    3
    """
    exact = {}

    def weigh(key):
        if key not in exact:
            exact[key] = weight(key)
        return exact[key]

    done, cand = {}, {}
    heap, tick = [], 0
    for v in set(sources):
        heap.append((-math.inf, tick, v, None, True))
        tick += 1
    heapq.heapify(heap)
    goal = set(targets)
    # keys only decrease along a path, so the first exact pop of a vertex is its
    # best bottleneck; an inexact entry is re-pushed with its exact key
    while heap:
        negk, _t, v, key, is_exact = heapq.heappop(heap)
        k = -negk
        if v in done:
            continue
        if not is_exact:
            u = key[0]
            k2 = min(done[u], weigh(key[1]))
            if k2 > cand.get(v, -math.inf):
                cand[v] = k2
                heapq.heappush(heap, (-k2, tick, v, key, True))
                tick += 1
            continue
        done[v] = k
        if v in goal:
            return k
        for w, ekey in edges_of(v) or ():
            if w in done:
                continue
            b = min(k, bound(ekey) if bound is not None else weigh(ekey))
            if b <= cand.get(w, -math.inf) or (b <= 0 if positive else b < 0):
                continue
            if bound is None:
                cand[w] = b
                heapq.heappush(heap, (-b, tick, w, (v, ekey), True))
            else:
                heapq.heappush(heap, (-b, tick, w, (v, ekey), False))
            tick += 1
    return None
