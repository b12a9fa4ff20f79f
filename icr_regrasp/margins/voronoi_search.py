"""The paper's switch search (Section VIII-B) over the nodes' L∞ Voronoi edges.

Along the shared coordinate ``c`` the best square of a node is centred on a
Voronoi edge, where size is linear; the optimum over an edge pair is at a
subinterval end, at the crossing of the two linear functions, or where one of
them peaks below the other (the five rules).  The exactness argument is in
:mod:`icr_regrasp.medial.voronoi`.
"""

from __future__ import annotations

import time

import numpy as np

from ..core.errors import InvalidInputError
from ..core.tolerance import SLACK
from ..geometry.arcs import split_at_seam
from ..medial.voronoi import linf_voronoi_many
from .result import SwitchResult, certify, infeasible
from .voronoi_batch import free_margins
from .voronoi_hand import hand_switch
from .voronoi_pairs import AXIS_INDEX, best_pair, search_diagram

__all__ = ["voronoi_switch", "voronoi_margins", "prebuild", "needed_pieces"]

_RESTRICT = True           # build only the pieces whose c-range meets an overlap (free graphs)
_FEW = 8                  # fewer edges are searched one by one (faster so)


def voronoi_switch(sg, a: int, b: int, axis=None, **kw):
    """The optimal switch of edge ``(a, b)`` along ``axis`` by the Voronoi-edge search.

    Parameters
    ----------
    sg : switching graph (free or with a hand)
    a, b : int
        The nodes (``a`` left, ``b`` entered).
    axis : {"u", "w"}, optional
        The shared (kept) coordinate; default ``"u"``.  With a hand's graph the
        kept finger's axis in ``a``'s pair (the default; another axis is refused).
    **kw
        Accepted for interface compatibility with the LP method (ignored).

    Returns
    -------
    SwitchResult
        ``stats`` has ``method="voronoi"``, ``voronoi_edges`` (the branches
        of both nodes that cross the overlap), ``pairs`` (branch pairs
        evaluated), ``num_lps`` 0 and ``seconds``.  With a hand (the
        separation ``|x − y|_circ ≥ d + 2t`` included, docs/formulations.md
        "The Voronoi search with a hand"): ``center_a`` in ``a``'s pair
        coordinates and ``center_b`` in ``b``'s, and ``keep``, ``fingers``,
        ``axis_b``, ``family``, ``separation_binding``, ``free_bound``,
        ``candidates``.

    Raises
    ------
    InvalidInputError
        If ``(a, b)`` is not a switching edge (on ``axis``).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> a, b = next(iter(sg.graph.edges))
    >>> ax = sg.graph.edges[a, b]["axes"][0]
    >>> r = voronoi_switch(sg, a, b, ax)
    >>> r.value > 0 and abs(float(sg.icr(*r.center_a)) - r.value) < 1e-9 * sg.perimeter
    True
    >>> hsg = ir.switching_graph("builtin:star-40", 15, hand=ir.Hand(min_separation=5.0))
    >>> a, b = next(iter(hsg.graph.edges))
    >>> r = voronoi_switch(hsg, a, b)
    >>> r.status, r.stats["fingers"]["keep"] == hsg.graph.edges[a, b]["keep"]
    ('optimal', True)
    """
    r = _switch(sg, a, b, axis)
    return certify(sg, r)


def needed_pieces(sg, items) -> dict:
    """``{node: piece ids}``: per node of the free graph's ``items`` ``(a, b, axis)``, its
    pieces whose range of the coordinate on ``axis`` meets the edge's overlap (within a
    few length tolerances), over all the items that use it: every Voronoi edge lies in
    one piece, so only these pieces hold branches the search reads.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> items = [(a, b, ax) for a, b, d in sg.graph.edges(data=True) for ax in d["axes"]]
    >>> need = needed_pieces(sg, items[:1])
    >>> sorted(need) == sorted(items[0][:2])
    True
    >>> all(set(p) <= set(sg.nodes.node_pieces[v]) for v, p in need.items())
    True
    """
    G, g = sg.grasps, sg.graph
    L = sg.perimeter
    slack = SLACK * G.tolerance.length(L)   # pieces this near an arc are built
    iv = []                               # (node, axis index, lo, hi) of every overlap interval
    for a, b, axis in items:
        axis = "u" if axis is None else axis
        d = g.get_edge_data(int(a), int(b))
        if axis not in AXIS_INDEX or d is None or axis not in d["axes"]:
            continue                      # the search reports it
        k = AXIS_INDEX[axis]
        for lo, hi in split_at_seam(d[f"{axis}_overlap"], L):
            iv.append((int(a), k, lo, hi))
            iv.append((int(b), k, lo, hi))
    if not iv:
        return {}
    inode = np.array([t[0] for t in iv], np.int64)
    iax = np.array([t[1] for t in iv], np.int64)
    ilo = np.array([t[2] for t in iv]) - slack
    ihi = np.array([t[3] for t in iv]) + slack
    o = np.argsort(inode, kind="stable")
    inode, iax, ilo, ihi = inode[o], iax[o], ilo[o], ihi[o]
    nodes = np.unique(inode)
    own = [np.asarray(sg.nodes.node_pieces[v], dtype=np.int64) for v in nodes.tolist()]
    npc = np.array([len(p) for p in own], np.int64)
    allp = np.concatenate(own)
    V = G.vertices[allp]
    valid = (np.arange(V.shape[1])[None, :] < G.counts[allp][:, None])[..., None]
    plo = np.where(valid, V, np.inf).min(1)
    phi = np.where(valid, V, -np.inf).max(1)
    # every (piece, interval of its node) pair
    ni = np.bincount(np.searchsorted(nodes, inode), minlength=len(nodes))
    istart = np.cumsum(ni) - ni
    pn = np.repeat(np.arange(len(nodes)), npc)                # the node of each piece
    cnt = ni[pn]
    pp = np.repeat(np.arange(len(allp)), cnt)
    qi = np.repeat(istart[pn] - (np.cumsum(cnt) - cnt), cnt) + np.arange(int(cnt.sum()))
    k = iax[qi]
    meet = (phi[pp, k] >= ilo[qi]) & (plo[pp, k] <= ihi[qi])
    keep = np.bincount(pp[meet], minlength=len(allp)) > 0
    return {int(v): p[m] for v, p, m in zip(nodes.tolist(), own,
                                             np.split(keep, np.cumsum(npc)[:-1]))}


def _switch(sg, a, b, axis, need=None):
    if sg.hand is not None:        # separated switches between two pair spaces
        return hand_switch(sg, a, b, axis)
    if axis is None:
        axis = "u"
    t0 = time.perf_counter()
    if axis not in AXIS_INDEX:
        raise InvalidInputError(f"axis must be 'u' or 'w', not {axis!r}")
    k = AXIS_INDEX[axis]
    a, b = int(a), int(b)
    if not sg.graph.has_edge(a, b) or axis not in sg.graph.edges[a, b]["axes"]:
        raise InvalidInputError(f"nodes {a} and {b} have no {axis}-overlap (not a switching edge "
                                f"on that axis)")
    L = sg.perimeter
    arcs = sg.graph.edges[a, b][f"{axis}_overlap"]
    if need is None and _RESTRICT:
        need = needed_pieces(sg, [(a, b, axis)])
    ra = search_diagram(sg, a, need).branches(axis, arcs)
    rb = search_diagram(sg, b, need).branches(axis, arcs)
    eps = sg.grasps.tolerance.fc(L)
    value, c, xa, xb, npairs = best_pair(ra, rb, L, eps)
    stats = {"method": "voronoi", "solver": None, "num_lps": 0,
             "voronoi_edges": int(len(ra) + len(rb)), "pairs": int(npairs)}
    if not value > 0:
        stats["seconds"] = time.perf_counter() - t0
        return infeasible(a, b, axis, stats)
    c = float(np.mod(c, L))
    ca = [0.0, 0.0]
    cb = [0.0, 0.0]
    ca[k], cb[k] = c, c
    ca[1 - k], cb[1 - k] = float(np.mod(xa, L)), float(np.mod(xb, L))
    stats["seconds"] = time.perf_counter() - t0
    return SwitchResult(a, b, axis, float(value), c, tuple(ca), tuple(cb), status="optimal",
                        stats=stats)


def voronoi_margins(sg, items, *, jobs=1) -> dict:
    """``{(a, b, axis): SwitchResult}`` by :func:`voronoi_switch` for each item (certified
    in one batch); ``sg`` may be a hand's graph (items ``(a, b, kept axis in a's pair)``).

    On a free graph the edges are searched together, in a few vectorised passes over
    all of them (the branch rows of each node and axis once, the incumbents' envelopes
    and the branch pairs of every edge at once), with the same results as
    :func:`voronoi_switch` edge by edge, bit for bit: the same values, points, ties and
    ``stats["pairs"]``; ``stats["seconds"]`` is then the edge's share of the batch.
    A hand's graph, and fewer than a few edges, are searched edge by edge.  ``jobs``
    processes build the node diagrams (:func:`prebuild`).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> items = [(a, b, ax) for a, b, d in sg.graph.edges(data=True) for ax in d["axes"]]
    >>> m = voronoi_margins(sg, items)
    >>> r = voronoi_switch(sg, *items[0])
    >>> (m[items[0]].value, m[items[0]].center_a) == (r.value, r.center_a)
    True
    """
    items = list(items)
    need = prebuild(sg, items, jobs=jobs)
    if sg.hand is None and len(items) >= _FEW:     # the batched search (one grasp space)
        out = free_margins(sg, items, need)
        certify(sg, list(out.values()), stacklevel=4)
        return out
    out = {}
    for a, b, ax in items:
        t0 = time.perf_counter()
        r = _switch(sg, a, b, ax, need)
        r.stats.setdefault("seconds", time.perf_counter() - t0)
        out[(a, b, ax)] = r
    certify(sg, list(out.values()), stacklevel=4)
    return out


def prebuild(sg, items, *, jobs=1):
    """The diagrams of the items' nodes, in one vectorised pass per graph (or pair view),
    by ``jobs`` processes (:func:`icr_regrasp.medial.voronoi.linf_voronoi_many`); cached on ``sg``.

    On a free graph only the pieces the search of these items reads are built
    (:func:`needed_pieces`; the full diagram of a node that needs them all).  Returns
    those pieces by node (``None`` for a hand's graph: full diagrams).
    """
    if sg.hand is None:            # one grasp space: diagrams restricted to the pieces read
        nodes = {int(v) for a, b, _ in items for v in (a, b) if 0 <= int(v) < sg.num_nodes}
        need = needed_pieces(sg, items) if _RESTRICT else None
        linf_voronoi_many(sg, nodes, jobs=jobs, pieces=need)
        return need
    views = {}
    g = sg.graph
    for a, b, _ in items:
        if not g.has_edge(a, b):
            continue                      # the search reports it
        for v in (a, b):
            view, local = sg.node_view(v)
            views.setdefault(sg.pair_of(v), (view, set()))[1].add(local)
    for view, local in views.values():
        linf_voronoi_many(view, local, jobs=jobs)
    return None
