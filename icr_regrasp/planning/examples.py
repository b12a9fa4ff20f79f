"""Example queries and representative grasps of a switching graph, free or with a hand.

:func:`example_query` picks a comfortable start and goal that need a given number of
switches; :func:`node_grasps` gives each node its most robust grasp.  Both read the
graph's interface (a hand's graph names the fingers of each grasp).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import dijkstra, shortest_path

from ..core.errors import NoRegraspSequence
from ..core.tolerance import LOW_CLEARANCE_REL
from ..grasp.icr import square_vertices
from .labelled import adjacency, plan_labelled
from .query import plan_regrasp
from .routes import routes

__all__ = ["example_query", "node_grasps", "chebyshev_centres", "EXAMPLE_TRIES"]

#: a planar hand's example query: how many of the best node pairs are tried with the planner
EXAMPLE_TRIES = 12


def example_query(sg, *, min_switches=2):
    """A start and a goal in one component needing at least ``min_switches`` switches.

    Free fingers: picks the component with the longest breadth-first distance, a
    node at each end, and the best-clearance piece centre of each node; returns
    ``(start, goal)`` as ``(u, w)`` pairs.  With a hand: the two ends of a longest
    shortest route of the labelled graph between *comfortable* nodes (whose largest
    square has a half-side of at least ``LOW_CLEARANCE_REL * L``; sliver nodes only
    when no pair of roomy ones is ``min_switches`` apart), each at the centre of the
    largest axis-aligned square inside one piece of its node (the piece with the
    largest such square; the first on ties), so that the grasp keeps a margin at
    least that square's half-side in ``G_fg`` — away from vertices and boundaries,
    and still a valid query when its numbers are rounded to a few digits; as
    ``({f: u, g: w}, {f: u, g: w})``.  ``None`` if no pair is that far apart.  For a
    planar hand the first of the :data:`EXAMPLE_TRIES` best pairs that the planner can
    join with clear finger links with both objectives, fewest and robust (else the first
    it joins with the fewest objective, else the best pair).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> s, g = example_query(sg)
    >>> plan_regrasp(sg, s, g).num_switches >= 2
    True
    >>> hg = ir.switching_graph("builtin:star-40", 15, hand=ir.Hand({1: [(0.0, 400.0)]}))
    >>> s, g = example_query(hg)
    >>> plan_regrasp(hg, s, g).num_switches >= 2
    True
    >>> (f, u), (g, w) = sorted(s.items())
    >>> bool(hg.icr(u, w, pair=(f, g)) > 1e-3 * hg.perimeter)   # no sliver
    True
    """
    if sg.hand is not None:
        return _labelled_query(sg, min_switches)
    R = routes(sg)
    if sg.num_nodes == 0:
        return None
    dist = shortest_path(R.adj, unweighted=True, directed=False)
    dist[~np.isfinite(dist)] = -1
    a = int(np.unravel_index(np.argmax(dist), dist.shape)[0])
    sa = R.best_point(a)
    for x in np.argsort(-dist[a], kind="stable")[:10]:   # the farthest nodes first
        if dist[a, x] < min_switches:
            break
        ga = R.best_point(int(x))
        if plan_regrasp(sg, sa, ga).num_switches >= min_switches:
            return sa, ga
    return None


def node_grasps(sg) -> list:
    """One representative grasp per node: its most robust piece centre.

    For each node, the centre of its piece (the piece's L∞ Chebyshev centre)
    with the largest ICR size is the node's representative grasp — a good
    start or goal to give :func:`plan_regrasp` (``--start node:N`` on the
    command line).

    Returns
    -------
    list of dict
        ``{"node", "u", "w", "size", "component", "degree"}`` per node, in
        node order; ``u, w`` are arc lengths in ``[0, L)`` and ``size`` the
        ICR size (half-side of the largest square of independent contact
        regions) at that grasp, in the shape's units.  With a hand, also
        ``"fingers"``: the node's finger pair (``u`` is the first finger's position),
        and ``size`` is taken in the pair's grasp space ``G_fg``.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> rows = node_grasps(sg)
    >>> len(rows) == sg.num_nodes, sorted(rows[0])
    (True, ['component', 'degree', 'node', 'size', 'u', 'w'])
    >>> hg = ir.switching_graph("builtin:rectangle", 10, hand=ir.Hand.free())
    >>> r = node_grasps(hg)[4]
    >>> r["fingers"], hg.node_at(r["u"], r["w"], pair=r["fingers"]) == r["node"]
    ((1, 3), True)
    """
    if sg.num_nodes == 0:
        return []
    if sg.hand is not None:
        return _labelled_rows(sg)
    R = routes(sg)
    out = []
    for v in range(sg.num_nodes):
        u, w = R.best_point(v)
        out.append({"node": v, "u": u, "w": w, "size": float(sg.icr(u, w)),
                    "component": int(sg.component_of(v)), "degree": int(sg.graph.degree(v))})
    return out


def _roomiest(sg, v):
    """The centre (in the node's pair coordinates, on [0, L)) and half-side of the largest
    axis-aligned square inside one piece of node ``v``'s space: ``(u, w, half)``.
    """
    S = sg.space_of(v)
    ks = np.asarray(sg.graph.nodes[v]["pieces"])
    centre, half = chebyshev_centres(S.grasps, ks)
    i = int(np.argmax(half))
    c = centre[i]
    return float(np.mod(c[0], sg.perimeter)), float(np.mod(c[1], sg.perimeter)), float(half[i])


def _labelled_query(sg, min_switches):
    """The ends of the example query on a hand's graph: comfortable nodes first.

    A node is comfortable when its roomiest square has a half-side of at least
    ``LOW_CLEARANCE_REL * L``; among the node pairs at least ``min_switches`` apart
    the pair of two comfortable nodes farthest apart wins (then the roomier), else
    the roomiest pair farthest apart: never a sliver node when a roomy one will do.
    """
    n = sg.num_nodes
    if n == 0:
        return None
    dist = dijkstra(adjacency(sg, None), directed=False, unweighted=True)
    dist[~np.isfinite(dist)] = -1
    rooms = [_roomiest(sg, v) for v in range(n)]
    half = np.array([r[2] for r in rooms])
    room = np.minimum.outer(half, half).ravel()
    comfy = (room >= LOW_CLEARANCE_REL * sg.perimeter) & (dist.ravel() >= min_switches)
    order = np.lexsort((-np.arange(n * n), room, dist.ravel(), comfy))   # the last key first
    a, b = divmod(int(order[-1]), n)
    if dist[a, b] < min_switches:
        return None

    def query(a, b):
        out = []
        for v in (a, b):
            pair = sg.pair_of(v)
            u, w, _ = rooms[v]
            out.append({pair[0]: u, pair[1]: w})
        return out[0], out[1]

    if sg.hand.kinematics is None:
        return query(a, b)
    fewest_only = None
    for k in order[::-1][:EXAMPLE_TRIES]:      # links may cut the way: the first plannable
        x, y = divmod(int(k), n)
        if dist[x, y] < min_switches:
            break
        for objective in ("fewest", "robust"):   # robust switches are excluded, never moved
            try:
                plan_labelled(sg, *query(x, y), objective=objective, explain=False)
            except NoRegraspSequence:
                break
            fewest_only = fewest_only or query(x, y)
        else:
            return query(x, y)
    return fewest_only or query(a, b)


def _labelled_rows(sg):
    out = []
    for v in range(sg.num_nodes):
        pair = sg.pair_of(v)
        u, w, _ = _roomiest(sg, v)
        out.append({"node": v, "fingers": pair, "u": u, "w": w,
                    "size": float(sg.icr(u, w, pair=pair)),
                    "component": int(sg.component_of(v)), "degree": int(sg.graph.degree(v))})
    return out


def chebyshev_centres(G, ks):
    """L∞ Chebyshev centres of pieces ``ks`` of ``G``: the centre and half-side of the
    largest axis-aligned square inside each piece (as stored: clipped pieces included).

    The LP ``max t`` s.t. ``a·v + c − t‖a‖₁ ≥ 0`` over the piece's edges is solved
    by enumerating its vertices (triples of tight rows, Cramer's rule), for all
    pieces at once, as :func:`icr_regrasp.grasp.icr.piece_centres` does for the
    unconstrained pieces.  Padding (and zero-length edges) repeat a real edge.
    """
    cnt = G.counts[ks]
    P = len(ks)
    M = int(cnt.max()) if P else 3
    V = G.vertices[ks, :M]
    k = np.arange(M)
    W = V[np.arange(P)[:, None], (k[None, :] + 1) % np.maximum(cnt, 1)[:, None]]
    e = W - V                                     # CCW edges: inside is to their left
    a = np.stack([-e[..., 1], e[..., 0]], axis=-1)
    n1 = np.abs(a).sum(-1)
    ok = (k[None, :] < cnt[:, None]) & (n1 > 0)
    c = -np.einsum("pmk,pmk->pm", a, np.nan_to_num(V))
    a, c = a / np.where(ok, n1, 1.0)[..., None], c / np.where(ok, n1, 1.0)
    first = np.argmax(ok, axis=1)
    src = np.where(ok, k[None, :], first[:, None])
    a, c = np.take_along_axis(a, src[..., None], 1), np.take_along_axis(c, src, 1)
    x, feas = square_vertices(a, c, G.tolerance.length(G.polygon.perimeter))
    feas &= x[..., 2] >= 0
    score = np.where(feas, x[..., 2], -np.inf)
    best = np.argmax(score, axis=1) if P else np.zeros(0, np.int64)
    out = x[np.arange(P), best]
    bad = ~np.isfinite(score[np.arange(P), best])
    out[bad, :2] = np.nanmean(V[bad], axis=1)    # degenerate: the vertex mean, half-side 0
    out[bad, 2] = 0.0
    return out[:, :2], out[:, 2]
