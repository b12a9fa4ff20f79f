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
from ..geometry.torus import split_at_seam
from ..graph.labelled import HandSwitchingGraph
from ..medial.along import max_min_along
from ..medial.branches import branch_values, envelope_at
from ..medial.voronoi import linf_voronoi, linf_voronoi_many, voronoi_restricted
from .result import SwitchResult, certify, infeasible

__all__ = ["voronoi_switch", "voronoi_margins", "prebuild", "needed_pieces"]

_AXIS_INDEX = {"u": 0, "w": 1}
_CHUNK = 1 << 21          # elements per vectorised block (bounds temporary memory)
_TOP = 32                 # the branches of each node whose ends seed the incumbent
_SLACK = 4                # pieces within this many length tolerances of an arc are built
_RESTRICT = True           # build only the pieces whose c-range meets an overlap (free graphs)


def voronoi_switch(sg, a: int, b: int, axis=None, **kw):
    """The optimal switch of edge ``(a, b)`` along ``axis`` by the Voronoi-edge search.

    Parameters
    ----------
    sg : SwitchingGraph or HandSwitchingGraph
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
    slack = _SLACK * G.tolerance.length(L)
    iv = []                               # (node, axis index, lo, hi) of every overlap interval
    for a, b, axis in items:
        axis = "u" if axis is None else axis
        d = g.get_edge_data(int(a), int(b))
        if axis not in _AXIS_INDEX or d is None or axis not in d["axes"]:
            continue                      # the search reports it
        k = _AXIS_INDEX[axis]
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


def _diagram(sg, v, need):
    """The diagram of node ``v`` the search reads: one holding the pieces ``need[v]``
    (restricted, if :func:`prebuild` built it so), else the full one.
    """
    return voronoi_restricted(sg, v, None if need is None else need.get(int(v)))


def _switch(sg, a, b, axis, need=None):
    if isinstance(sg, HandSwitchingGraph):
        return _hand_switch(sg, a, b, axis)
    if axis is None:
        axis = "u"
    t0 = time.perf_counter()
    if axis not in _AXIS_INDEX:
        raise InvalidInputError(f"axis must be 'u' or 'w', not {axis!r}")
    k = _AXIS_INDEX[axis]
    a, b = int(a), int(b)
    if not sg.graph.has_edge(a, b) or axis not in sg.graph.edges[a, b]["axes"]:
        raise InvalidInputError(f"nodes {a} and {b} have no {axis}-overlap (not a switching edge "
                                f"on that axis)")
    L = sg.perimeter
    arcs = sg.graph.edges[a, b][f"{axis}_overlap"]
    if need is None and _RESTRICT:
        need = needed_pieces(sg, [(a, b, axis)])
    ra = _diagram(sg, a, need).branches(axis, arcs)
    rb = _diagram(sg, b, need).branches(axis, arcs)
    eps = sg.grasps.tolerance.fc(L)
    value, c, xa, xb, npairs = _best_pair(ra, rb, L, eps)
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
    if not isinstance(sg, HandSwitchingGraph) and len(items) >= _FEW:
        out = _free_margins(sg, items, need)
        certify(sg, list(out.values()), stacklevel=4)
        return out
    out = {}
    for a, b, ax in items:
        t0 = time.perf_counter()
        r = (_switch(sg, a, b, ax) if isinstance(sg, HandSwitchingGraph)
             else _switch(sg, a, b, ax, need))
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
    if not isinstance(sg, HandSwitchingGraph):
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
            pair = tuple(g.nodes[v]["pair"])
            views.setdefault(pair, set()).add(int(v) - sg.spaces[pair].offset)
    for pair, local in views.items():
        linf_voronoi_many(sg.pair_view(pair), local, jobs=jobs)
    return None


def _unique(x):
    """``np.unique`` of a 1-d float array without NaN (sorted, first of equal values)."""
    x = np.sort(x)
    keep = np.empty(len(x), bool)
    keep[:1] = True
    np.not_equal(x[1:], x[:-1], out=keep[1:])
    return x[keep]


def _pair_points(Ar, Br, lo, hi):
    """The candidate points of branch pairs on their common intervals ``[lo, hi]`` and both
    branches' values and other coordinates there: ``(cand (n, 3), va, xa, vb, xb)``.

    The five rules for linear pieces: the optimum of ``min(A, B)`` over the interval is
    at one of its ends or where the two cross.
    """
    lo = np.minimum(lo, hi)
    al, _ = branch_values(Ar, lo)
    ah, _ = branch_values(Ar, hi)
    bl, _ = branch_values(Br, lo)
    bh, _ = branch_values(Br, hi)
    dl, dh = al - bl, ah - bh
    cross = (dl * dh < 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        cx = np.where(cross, lo + (hi - lo) * dl / np.where(cross, dl - dh, 1.0), lo)
    cand = np.stack([lo, hi, np.clip(cx, lo, hi)], axis=1)      # (n, 3)
    va, xa = branch_values(Ar[:, None, :], cand)
    vb, xb = branch_values(Br[:, None, :], cand)
    return cand, va, xa, vb, xb


def _best_pair(ra, rb, L, eps):
    """``max_c min(g_a(c), g_b(c))`` over all branch pairs, with its point.

    Returns ``(value, c, x_a, x_b, pairs_evaluated)``.
    """
    if len(ra) == 0 or len(rb) == 0:
        return 0.0, np.nan, np.nan, np.nan, 0
    # c = 0 and c = L are one line: branches that start at the seam also end-to-end at L
    shift = np.array([L, L, 0.0, 0.0, 0.0, 0.0])
    ra = np.concatenate([ra, ra[ra[:, 0] <= eps] + shift])
    rb = np.concatenate([rb, rb[rb[:, 0] <= eps] + shift])
    # incumbent (a valid lower bound): both envelopes at the ends of the top branches
    top = _TOP
    pts = []
    for rows in (ra, rb):
        mx = np.maximum(rows[:, 2], rows[:, 3])
        sel = np.argsort(-mx)[:top]
        pts.append(rows[sel, 0])
        pts.append(rows[sel, 1])
    pts = _unique(np.concatenate(pts))
    va, xa, vb, xb = envelope_at(np.concatenate([ra, rb]), pts, eps, split=len(ra))
    m = np.minimum(va, vb)
    i0 = int(np.argmax(m))
    best = (float(m[i0]), float(pts[i0]), float(xa[i0]), float(xb[i0]))
    # only pairs whose peaks both beat the incumbent can improve it
    ia = np.flatnonzero(np.maximum(ra[:, 2], ra[:, 3]) > best[0])
    ib = np.flatnonzero(np.maximum(rb[:, 2], rb[:, 3]) > best[0])
    npairs = 0
    if len(ia) and len(ib):
        best, npairs = _dense_pairs(ra[ia], rb[ib], eps, best)
    return best[0], best[1], best[2], best[3], npairs


def _dense_pairs(A, B, eps, best):
    """The five rules over every pair of branch rows of ``A`` × ``B`` (``A``-major), in
    bounded chunks: ``best = (value, c, x_a, x_b)`` improved where a pair beats it strictly.

    Returns ``(best, pairs_evaluated)``.
    """
    npairs = 0
    step = max(1, _CHUNK // (8 * len(B)))
    for s in range(0, len(A), step):
        Ai = A[s:s + step, None, :]
        Bj = B[None, :, :]
        lo = np.maximum(Ai[..., 0], Bj[..., 0])
        hi = np.minimum(Ai[..., 1], Bj[..., 1])
        ok = lo <= hi + eps
        if not ok.any():
            continue
        ii, jj = np.nonzero(ok)
        npairs += len(ii)
        Ar, Br = A[s + ii], B[jj]
        lo, hi = lo[ii, jj], hi[ii, jj]
        cand, va_, xa_, vb_, xb_ = _pair_points(Ar, Br, lo, hi)
        mm = np.minimum(va_, vb_)
        flat = int(np.argmax(mm))
        r, q = divmod(flat, 3)
        if mm[r, q] > best[0]:
            best = (float(mm[r, q]), float(cand[r, q]), float(xa_[r, q]), float(xb_[r, q]))
    return best, npairs


# ------------------------------------------------------ many free edges at once

_BINS_MAX = 1 << 16       # at most this many slices of c ∈ [0, 2L] for the envelopes
_DENSE = 1024             # edges with more branch pairs are paired densely, one by one
_FEW = 8                  # fewer edges are searched one by one (faster so)
_ROWS = 1 << 15           # branch rows (both nodes, over the edges) per batch: cache-sized
_SHIFT = np.array([1.0, 1.0, 0.0, 0.0, 0.0, 0.0])


def _free_margins(sg, items, need=None):
    """``{(a, b, axis): SwitchResult}`` of :func:`_switch` for many edges of a free graph,
    uncertified, in a few vectorised passes over all of them.

    The same results as :func:`_switch` item by item, bit for bit: every number is
    computed by the same floating-point operations, and ties are broken as there
    (the first branch in the node's order for the envelopes, the first best point
    for the incumbent, the first best pair in the order ``_best_pair`` evaluates
    them); ``stats["pairs"]`` counts the same pairs and ``stats["seconds"]`` is the
    edge's share of the batch.
    """
    t0 = time.perf_counter()
    L = sg.perimeter
    eps = sg.grasps.tolerance.fc(L)
    g = sg.graph
    keys, edges, blocks, ivals = [], [], {}, []
    seen = set()
    for a, b, axis in items:
        key = (a, b, axis)
        if key in seen:
            continue
        seen.add(key)
        if axis is None:
            axis = "u"
        if axis not in _AXIS_INDEX:
            raise InvalidInputError(f"axis must be 'u' or 'w', not {axis!r}")
        a, b = int(a), int(b)
        d = g.get_edge_data(a, b)
        if d is None or axis not in d["axes"]:
            raise InvalidInputError(f"nodes {a} and {b} have no {axis}-overlap (not a "
                                    f"switching edge on that axis)")
        ga = blocks.setdefault((a, axis), len(blocks))
        gb = blocks.setdefault((b, axis), len(blocks))
        keys.append(key)
        edges.append((a, b, axis, ga, gb))
        ivals.append(split_at_seam(d[f"{axis}_overlap"], L))
    out = {}
    if not keys:
        return out
    T = len(keys)
    # in chunks of edges with about _ROWS branch rows in all (cache-sized temporaries);
    # the edges are independent, so the chunks change nothing but the memory
    rows, nrows = _block_rows(sg, list(blocks), need)
    rstart = np.cumsum(nrows) - nrows
    eg = np.array([e[3:] for e in edges], np.int64)
    cum = np.cumsum(nrows[eg].sum(axis=1))
    parts = []
    s0 = 0
    while s0 < T:
        s1 = max(s0 + 1, int(np.searchsorted(cum, (cum[s0 - 1] if s0 else 0) + _ROWS,
                                             side="right")))
        sub = eg[s0:s1]
        used, local = np.unique(sub, return_inverse=True)
        n = nrows[used]
        take = np.arange(n.sum()) + np.repeat(rstart[used] - (np.cumsum(n) - n), n)
        parts.append(_batch_best_pairs(rows[take], n, local.reshape(sub.shape), ivals[s0:s1],
                                       L, eps))
        s0 = s1
    value, c, xa, xb, npairs, nedges = (np.concatenate(x) for x in zip(*parts))
    c = np.mod(c, L)
    xa, xb = np.mod(xa, L), np.mod(xb, L)
    share = (time.perf_counter() - t0) / T
    for key, (a, b, axis, _, _), v, ct, x, y, ne, npr in zip(
            keys, edges, value.tolist(), c.tolist(), xa.tolist(), xb.tolist(), nedges.tolist(),
            npairs.tolist()):
        stats = {"method": "voronoi", "solver": None, "num_lps": 0, "voronoi_edges": ne,
                 "pairs": npr, "seconds": share}
        if not v > 0:
            out[key] = infeasible(a, b, axis, stats)
        elif axis == "u":
            out[key] = SwitchResult(a, b, axis, v, ct, (ct, x), (ct, y), "optimal", stats)
        else:
            out[key] = SwitchResult(a, b, axis, v, ct, (x, ct), (y, ct), "optimal", stats)
    return out


def _block_rows(sg, bkeys, need=None):
    """``_diagram(sg, v, need).branches(axis)`` of every ``(v, axis)`` in ``bkeys``, stacked
    (the same rows, built for all blocks at once), and the number of rows of each.
    """
    ds = [_diagram(sg, v, need) for v, _ in bkeys]
    n = np.array([d.num_edges for d in ds], np.int64)
    if not n.sum():
        return np.zeros((0, 6)), n
    e = np.concatenate([d.edges.reshape(-1, 2, 2) for d in ds])
    s = np.concatenate([d.sizes.reshape(-1, 2) for d in ds])
    k = np.repeat(np.array([_AXIS_INDEX[ax] for _, ax in bkeys], np.int64), n)
    i = np.arange(len(e))
    c0, c1 = e[i, 0, k], e[i, 1, k]
    x0, x1 = e[i, 0, 1 - k], e[i, 1, 1 - k]
    flip = c1 < c0
    rows = np.stack([np.where(flip, c1, c0), np.where(flip, c0, c1),
                     np.where(flip, s[:, 1], s[:, 0]), np.where(flip, s[:, 0], s[:, 1]),
                     np.where(flip, x1, x0), np.where(flip, x0, x1)], axis=1)
    point = rows[:, 1] <= rows[:, 0]          # a point carries its larger size
    if point.any():
        hi = np.where(rows[point, 3] > rows[point, 2], rows[point, 5], rows[point, 4])
        top = np.maximum(rows[point, 2], rows[point, 3])
        rows[point, 2], rows[point, 3] = top, top
        rows[point, 4], rows[point, 5] = hi, hi
    return rows, n


def _ragged(counts):
    """``(owner, local)`` of a ragged layout: for every slot, its group and its index in it."""
    counts = np.asarray(counts, np.int64)
    owner = np.repeat(np.arange(len(counts)), counts)
    return owner, np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)


def _first_max(vals, owner, n, *, counts=None):
    """Per group (``owner`` sorted; or ``counts`` values of each group in turn): the largest
    value (``-inf`` if empty) and the index of its first occurrence (-1 if empty).
    """
    best = np.full(n, -np.inf)
    first = np.full(n, -1, np.int64)
    if not len(vals):
        return best, first
    if counts is None:
        starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
        gid = owner[starts]
    else:
        gid = np.flatnonzero(counts)
        starts = (np.cumsum(counts) - counts)[gid]
    best[gid] = np.maximum.reduceat(vals, starts)
    at = np.flatnonzero(vals == best[owner])      # every group has one; the first of each
    lead = np.ones(len(at), bool)
    o = owner[at]
    np.not_equal(o[1:], o[:-1], out=lead[1:])
    first[o[lead]] = at[lead]
    return best, first


def _batch_best_pairs(F, n0, eg, ivals, L, eps):
    """:func:`_best_pair` of many edges at once.

    ``F``: the branch rows of the blocks (node and axis), ``n0[k]`` rows of block ``k``
    after those of the blocks before it (:func:`_block_rows`); ``eg`` (T, 2): the blocks
    of each edge's two nodes; ``ivals``: each edge's overlap as closed intervals of
    ``[0, L]``.  Returns ``(value, c, x_a, x_b, pairs, voronoi_edges)`` arrays of length T.
    """
    T = len(eg)
    # --- the branch rows of every block: the node's rows, then the seam copies (c + L) of
    # those starting at the seam, as _best_pair orders them
    nblk = len(n0)
    fb = np.repeat(np.arange(nblk), n0)
    seam = np.flatnonzero(F[:, 0] <= eps)
    src = np.r_[np.arange(len(F)), seam]
    eb = np.r_[fb, fb[seam]]
    cp = np.r_[np.zeros(len(F), bool), np.ones(len(seam), bool)]
    order = np.lexsort((cp, eb))
    src, eb, cp = src[order], eb[order], cp[order]
    E = F[src]
    E[cp] = F[src[cp]] + L * _SHIFT
    ne = np.bincount(eb, minlength=nblk)
    estart = np.cumsum(ne) - ne
    pos = np.arange(len(E)) - estart[eb]
    peak = np.maximum(E[:, 2], E[:, 3])
    # --- groups 2t (node a of edge t) and 2t + 1 (node b): every row of the block, kept
    # if the original row meets the edge's overlap (VoronoiDiagram.branches)
    gblk = eg.reshape(-1)
    G = len(gblk)
    gn = ne[gblk]
    gi = np.repeat(np.arange(G), gn)
    gstart = np.cumsum(gn) - gn
    er = np.arange(len(gi)) + np.repeat(estart[gblk] - gstart, gn)
    M = max(len(v) for v in ivals)
    ilo = np.full((T, M), np.inf)
    ihi = np.full((T, M), -np.inf)
    for t, iv in enumerate(ivals):
        for m, (lo, hi) in enumerate(iv):
            ilo[t, m], ihi[t, m] = lo, hi
    oc0, oc1 = F[src, 0][er], F[src, 1][er]
    keep = np.zeros(len(er), bool)
    for m in range(M):
        keep |= ((oc1 >= np.repeat(np.repeat(ilo[:, m], 2), gn))
                 & (oc0 <= np.repeat(np.repeat(ihi[:, m], 2), gn)))
    kk = np.flatnonzero(keep)
    kg, krow = gi[kk], er[kk]
    ncnt = np.bincount(kg, minlength=G)
    norig = np.bincount(kg[~cp[krow]], minlength=G)
    nedges = norig[0::2] + norig[1::2]
    feas = (ncnt[0::2] > 0) & (ncnt[1::2] > 0)
    value = np.zeros(T)
    c = np.full(T, np.nan)
    xa = np.full(T, np.nan)
    xb = np.full(T, np.nan)
    npairs = np.zeros(T, np.int64)
    # --- the incumbent's points: both ends of each group's _TOP highest branches
    kstart = np.cumsum(ncnt) - ncnt
    kl = np.arange(len(kg)) - kstart[kg]
    mx = peak[krow]
    sel = np.ones(len(kg), bool)
    big = np.flatnonzero(ncnt > _TOP)
    if len(big):
        bi = np.full(G, -1, np.int64)
        bi[big] = np.arange(len(big))
        inb = bi[kg] >= 0
        W = np.full((len(big), int(ncnt[big].max())), -np.inf)
        W[bi[kg[inb]], kl[inb]] = mx[inb]
        v32 = np.partition(W, W.shape[1] - _TOP, axis=1)[:, -_TOP]
        sel[inb] = mx[inb] >= v32[bi[kg[inb]]]
        cnt = np.bincount(bi[kg[inb]], weights=sel[inb], minlength=len(big))
        # ties across the cut: the rows _best_pair's argsort picks (argsort along the rows
        # of a 2-d array sorts each row as the 1-d argsort of that row does)
        tie = big[cnt != _TOP]
        for n in np.unique(ncnt[tie]):
            gq = tie[ncnt[tie] == n]
            idx = kstart[gq][:, None] + np.arange(n)
            pick = np.argsort(-mx[idx], axis=1)[:, :_TOP]
            sel[idx] = False
            sel[np.take_along_axis(idx, pick, axis=1)] = True
    ks = np.flatnonzero(sel & feas[kg // 2])
    pt_t = np.repeat(kg[ks] // 2, 2)                     # sorted: groups are in edge order
    pr = krow[ks]
    pt_v = np.stack([E[pr, 0], E[pr, 1]], axis=1).reshape(-1)
    P = np.bincount(pt_t, minlength=T)
    if not P.any():
        return value, c, xa, xb, npairs, nedges
    _, pl = _ragged(P)
    Pm = np.full((T, int(P.max())), np.inf)
    Pm[pt_t, pl] = pt_v
    Pm.sort(axis=1)
    uq = np.isfinite(Pm)
    uq[:, 1:] &= Pm[:, 1:] != Pm[:, :-1]
    qt, qj = np.nonzero(uq)                    # the points, by edge then increasing
    qp = Pm[qt, qj]
    # --- the envelopes of both groups at the points (envelope_at), by stabbing queries
    # into c-slices of each block.  A point is evaluated only if the bounds of its slices
    # on both sides reach a lower bound of the edge's incumbent (its value at the point of
    # largest bound): the others are below the maximum, so neither the maximum nor its
    # first occurrence changes.  Slices [edges_k, edges_k+1) (found by searchsorted, so a
    # point is in its slice exactly; the first and last unbounded), about a quarter of a
    # typical branch wide
    span = E[:, 1] - E[:, 0]
    typical = np.median(span[span > 0]) if (span > 0).any() else L
    nb = int(np.clip(2 ** np.ceil(np.log2(4.0 * L / max(typical, L / _BINS_MAX))), 16,
                     _BINS_MAX))
    edges = np.arange(nb + 1) * (2.0 * L / nb)
    edges[0], edges[-1] = -np.inf, np.inf
    # the rows kept by some edge (the others count nowhere), in the slices they reach
    used = np.zeros(len(E), bool)
    used[krow] = True
    used = np.flatnonzero(used)
    b0 = np.clip(np.searchsorted(edges, E[used, 0] - 4 * eps, side="right") - 1, 0, nb - 1)
    b1 = np.clip(np.searchsorted(edges, E[used, 1] + 4 * eps, side="right") - 1, 0, nb - 1)
    rr, rl = _ragged(b1 - b0 + 1)
    rr = used[rr]
    bk = np.repeat(b0, b1 - b0 + 1) + rl
    slot = eb[rr] * nb + bk
    o = np.argsort(slot, kind="stable")                 # within a slot: the block's order
    slot, srow, bk = slot[o], rr[o], bk[o]
    ustart = np.flatnonzero(np.r_[True, slot[1:] != slot[:-1]])
    ukey = slot[ustart]
    ucount = np.diff(np.r_[ustart, len(slot)])
    # the slices' rows, in slice order: (c0, c1, c1 − c0, s0, s1 − s0, position, row)
    S = (E[srow, 0], E[srow, 1], span[srow], E[srow, 2], (E[:, 3] - E[:, 2])[srow], pos[srow],
         srow)
    # a branch's value (as computed below: monotone in c) at any point of a slice is at
    # most its value at one of the slice's ends
    upeak = np.maximum.reduceat(np.maximum(_line(S, edges[bk])[0], _line(S, edges[bk + 1])[0]),
                                ustart)
    qb = np.clip(np.searchsorted(edges, qp, side="right") - 1, 0, nb - 1)
    nq = len(qp)
    qg = np.r_[2 * qt, 2 * qt + 1]                      # queries: both sides of each point
    qk = gblk[qg] * nb + np.r_[qb, qb]
    qu = np.minimum(np.searchsorted(ukey, qk), len(ukey) - 1)
    hit = ukey[qu] == qk
    ub = np.where(hit, upeak[qu], 0.0)
    ub = np.minimum(ub[:nq], ub[nq:])
    qcount = np.where(hit, ucount[qu], 0)
    qstart = ustart[qu]
    qpp = np.r_[qp, qp]
    gq = gstart[qg]
    xcol = (E[:, 4].copy(), E[:, 5] - E[:, 4])

    def envelope(q):
        return _envelope(qcount[q], qstart[q], qpp[q], gq[q], S, keep, xcol, eps)

    _, p1 = _first_max(ub, qt, T)                       # a lower bound of each incumbent:
    p1 = p1[p1 >= 0]                                    # its point of largest bound
    v1, _ = envelope(np.r_[p1, p1 + nq])
    lb = np.full(T, np.inf)
    lb[qt[p1]] = np.minimum(v1[:len(p1)], v1[len(p1):])
    keepq = np.flatnonzero(ub >= lb[qt])
    vv, xx = envelope(np.r_[keepq, keepq + nq])
    nk = len(keepq)
    m0, i0 = _first_max(np.minimum(vv[:nk], vv[nk:]), qt[keepq], T)
    has = i0 >= 0
    k0 = i0[has]
    value[has] = m0[has]
    c[has], xa[has], xb[has] = qp[keepq[k0]], xx[k0], xx[nk + k0]
    # --- pairs whose peaks both beat the incumbent, all edges at once
    above = (mx > value[kg // 2]) & feas[kg // 2]
    A = np.flatnonzero(above & (kg % 2 == 0))
    B = np.flatnonzero(above & (kg % 2 == 1))
    nA = np.bincount(kg[A] // 2, minlength=T)
    nB = np.bincount(kg[B] // 2, minlength=T)
    # edges with many pairs: _best_pair's own dense pass (broadcast, not gathered)
    dense = np.flatnonzero(nA * nB > _DENSE)
    if len(dense):
        a0, b0 = np.cumsum(nA) - nA, np.cumsum(nB) - nB
        for t in dense.tolist():
            best = (float(value[t]), float(c[t]), float(xa[t]), float(xb[t]))
            best, n = _dense_pairs(E[krow[A[a0[t]:a0[t] + nA[t]]]],
                                   E[krow[B[b0[t]:b0[t] + nB[t]]]], eps, best)
            value[t], c[t], xa[t], xb[t] = best
            npairs[t] = n
        A = A[nB[kg[A] // 2] * nA[kg[A] // 2] <= _DENSE]
        B = B[nA[kg[B] // 2] * nB[kg[B] // 2] <= _DENSE]
        nB = np.bincount(kg[B] // 2, minlength=T)
    bstart = np.cumsum(nB) - nB
    reps = nB[kg[A] // 2]
    pbest = np.full(T, -np.inf)
    pval = np.full((T, 3), np.nan)
    step_pairs = _CHUNK // 8
    cum = np.cumsum(reps)
    s = 0
    while s < len(A):
        e = int(np.searchsorted(cum, (cum[s - 1] if s else 0) + step_pairs, side="right"))
        e = max(e, s + 1)
        ai = A[s:e]
        oi, ol = _ragged(reps[s:e])
        ia = ai[oi]
        ta = kg[ia] // 2
        ib = B[bstart[ta] + ol]
        s = e
        ra_, rb_ = krow[ia], krow[ib]
        lo = np.maximum(E[ra_, 0], E[rb_, 0])
        hi = np.minimum(E[ra_, 1], E[rb_, 1])
        ok = lo <= hi + eps
        npairs += np.bincount(ta[ok], minlength=T)
        if not ok.any():
            continue
        Ar, Br, lo, hi, ta = E[ra_[ok]], E[rb_[ok]], lo[ok], hi[ok], ta[ok]
        cand, va_, xa_, vb_, xb_ = _pair_points(Ar, Br, lo, hi)
        mm = np.minimum(va_, vb_).reshape(-1)
        bm, bf = _first_max(mm, np.repeat(ta, 3), T)
        up = bm > pbest                      # strictly: an earlier chunk keeps its tie
        r = bf[up]
        pbest[up] = bm[up]
        pval[up] = np.stack([cand.reshape(-1)[r], xa_.reshape(-1)[r], xb_.reshape(-1)[r]], 1)
    win = pbest > value
    value[win] = pbest[win]
    c[win], xa[win], xb[win] = pval[win, 0], pval[win, 1], pval[win, 2]
    return value, c, xa, xb, npairs, nedges


def _line(S, p):
    """Values and interpolation parameters of slice rows ``S`` (all, or gathered) at ``p``:
    :func:`~icr_regrasp.medial.voronoi.branch_values`'s operations.
    """
    c0, _, span, s0, ds = S[:5]
    t = np.subtract(p, c0)
    point = np.flatnonzero(span <= 0)
    if len(point):                                 # 0 there, as branch_values
        t[point] = 0.0
        span = span.copy()
        span[point] = 1.0
    t /= span
    np.clip(t, 0.0, 1.0, out=t)
    v = np.multiply(t, ds)
    v += s0
    return v, t


def _envelope(count, start, p, gq, S, keep, xcol, eps):
    """:func:`~icr_regrasp.medial.voronoi.envelope_at` of queries: ``count`` rows of the slice rows
    ``S`` from ``start`` at points ``p`` in the groups starting at ``gq``; a row counts
    where it is kept in the group and within ``eps``; the first largest value wins.
    """
    qi = np.repeat(np.arange(len(count)), count)
    cs = np.cumsum(count) - count
    j = np.arange(len(qi)) + (start - cs)[qi]
    rows = tuple(col[j] for col in S[:6])
    pi = p[qi]
    ok = keep[gq[qi] + rows[5]]
    ok &= rows[0] <= pi + eps
    ok &= pi - eps <= rows[1]
    v, lam = _line(rows, pi)
    v[~ok] = -np.inf
    best, first = _first_max(v, qi, len(count), counts=count)
    good = best > 0
    f = first[good]
    rf = S[6][j[f]]
    x = np.full(len(count), np.nan)
    x[good] = xcol[0][rf] + lam[f] * xcol[1][rf]
    return np.where(good, best, 0.0), x


# ------------------------------------------------------------------ hands

def _circ(z, L):
    """Circular distance of differences ``z`` on ``[0, L)``."""
    r = np.mod(np.abs(z), L)
    return np.minimum(r, L - r)


def _hand_edge(hsg, a, b, axis):
    """The fingers, pairs, views, local nodes and kept axes of hand edge ``(a, b)``."""
    for v in (a, b):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise InvalidInputError(f"nodes must be integers, got {v!r}")
    a, b = int(a), int(b)
    g = hsg.graph
    if not g.has_edge(a, b):
        raise InvalidInputError(f"({a}, {b}) is not a switching edge of this graph")
    k = int(g.edges[a, b]["keep"])
    pa, pb = tuple(g.nodes[a]["pair"]), tuple(g.nodes[b]["pair"])
    ia, ib = pa.index(k), pb.index(k)
    want = "u" if ia == 0 else "w"
    if axis is None:
        axis = want
    if axis not in _AXIS_INDEX:
        raise InvalidInputError(f"axis must be 'u' or 'w', not {axis!r}")
    if axis != want:
        raise InvalidInputError(f"the switch of edge ({a}, {b}) keeps finger {k}, which is "
                                f"{want} in node {a}'s pair {list(pa)}, not {axis}")
    r = next(f for f in pa if f != k)
    p = next(f for f in pb if f != k)
    return {"a": a, "b": b, "keep": k, "release": int(r), "place": int(p), "axis": axis,
            "axis_b": "u" if ib == 0 else "w", "ia": ia, "ib": ib,
            "view_a": hsg.pair_view(pa), "view_b": hsg.pair_view(pb),
            "la": a - hsg.spaces[pa].offset, "lb": b - hsg.spaces[pb].offset,
            "arcs": [list(x) for x in g.edges[a, b]["overlap"]]}


def _hand_switch(hsg, a, b, axis):
    """The exact optimal switch of a hand edge (DESIGN.md "Hand constraints").

    ``max t`` s.t. ``size_a(c, x) ≥ t``, ``size_b(c, y) ≥ t`` and
    ``|x − y|_circ ≥ d + 2t``: the best of three candidate families (see
    docs/formulations.md, "The Voronoi search with a hand"): pairs of branches
    of both nodes with the separation evaluated along them, and, for each node,
    its Voronoi edges with the other square placed at ``d + 2t`` on either side.
    """
    t0 = time.perf_counter()
    E = _hand_edge(hsg, a, b, axis)
    a, b = E["a"], E["b"]
    va, vb = E["view_a"], E["view_b"]
    Da, Db = linf_voronoi(va, E["la"]), linf_voronoi(vb, E["lb"])
    L = hsg.perimeter
    d = float(hsg.hand.min_separation)
    eps = hsg.grasps.tolerance.fc(L)
    pad = hsg.grasps.tolerance.length(L)
    arcs = [(lo - pad, hi + pad) for lo, hi in E["arcs"]]
    ra = Da.branches(E["axis"], arcs)
    rb = Db.branches(E["axis_b"], arcs)
    stats = {"method": "voronoi", "solver": None, "num_lps": 0,
             "voronoi_edges": int(len(ra) + len(rb)), "keep": E["keep"],
             "fingers": {"keep": E["keep"], "release": E["release"], "place": E["place"]},
             "axis_b": E["axis_b"]}
    # an upper bound: the best pair of branches without the separation; if its point is
    # separated enough, it is the optimum
    ub, c, x, y, npairs = _best_pair(ra, rb, L, eps)
    best = (0.0, np.nan, np.nan, np.nan)
    family = None
    ncand = 0
    if ub > 0 and 0.5 * (_circ(x - y, L) - d) >= ub:
        best, family = (ub, c, x, y), "free"
    elif ub > 0:
        # the free optimum's point is a feasible switch: its value seeds the incumbent
        seed = min(ub, 0.5 * (_circ(x - y, L) - d))
        if seed > 0:
            best, family = (float(seed), c, x, y), "free"
        v, c, x, y, n2 = _best_pair_separated(ra, rb, L, eps, d, best[0])
        npairs += n2
        if v > best[0]:
            best, family = (v, c, x, y), "branches"
        if best[0] < ub - pad:
            for side in ("a", "b"):
                v, c, x, y, n3 = _best_on_edges(E, side, Da, Db, L, d, arcs, best[0])
                ncand += n3
                if v > best[0]:
                    best, family = (v, c, x, y), f"edges_{side}"
    stats.update(pairs=int(npairs), candidates=int(ncand), family=family, free_bound=float(ub))
    value, c, x, y = best
    if not value > 0:
        stats["seconds"] = time.perf_counter() - t0
        return infeasible(a, b, E["axis"], stats)
    ia, ib = E["ia"], E["ib"]
    c = float(np.mod(c, L))
    ca, cb = [0.0, 0.0], [0.0, 0.0]
    ca[ia], cb[ib] = c, c
    ca[1 - ia], cb[1 - ib] = float(np.mod(x, L)), float(np.mod(y, L))
    stats["separation_binding"] = bool(0.5 * (_circ(x - y, L) - d) <= value + pad)
    stats["seconds"] = time.perf_counter() - t0
    return SwitchResult(a, b, E["axis"], float(value), c, tuple(ca), tuple(cb),
                        status="optimal", stats=stats)


def _best_pair_separated(ra, rb, L, eps, d, floor=0.0):
    """``max_c min(A_i(c), B_j(c), σ(X_i(c) − Y_j(c)))`` over all branch pairs ``(i, j)``.

    ``σ(z) = (|z|_circ − d) / 2`` is piecewise linear in ``c`` (its pieces change where
    ``z ∈ (L/2)ℤ``; ``z = X − Y ∈ [−L, L]``).  For one pair on its common interval
    the optimum is at an end, at a crossing of two of the three functions (each
    crossing with ``σ`` computed for each of its four linear pieces on ``[−L, L]``),
    or at a break of ``σ``.  Only values above ``floor`` are sought; a pair is evaluated
    only if its peaks and the largest ``σ`` over it beat the incumbent.  Returns
    ``(value, c, x, y, pairs_evaluated)``.
    """
    if len(ra) == 0 or len(rb) == 0:
        return 0.0, np.nan, np.nan, np.nan, 0
    shift = np.array([L, L, 0.0, 0.0, 0.0, 0.0])
    ra = np.concatenate([ra, ra[ra[:, 0] <= eps] + shift])
    rb = np.concatenate([rb, rb[rb[:, 0] <= eps] + shift])
    best = (0.0, np.nan, np.nan, np.nan)
    # incumbent: both envelopes at the ends of the top branches
    top = 32
    pts = []
    for rows in (ra, rb):
        mx = np.maximum(rows[:, 2], rows[:, 3])
        sel = np.argsort(-mx)[:top]
        pts.extend([rows[sel, 0], rows[sel, 1]])
    pts = _unique(np.concatenate(pts))
    va, xa, vb, xb = envelope_at(np.concatenate([ra, rb]), pts, eps, split=len(ra))
    m = np.minimum(np.minimum(va, vb), 0.5 * (_circ(xa - xb, L) - d))
    m = np.where(np.isfinite(m), m, 0.0)
    i0 = int(np.argmax(m))
    if m[i0] > floor:
        best = (float(m[i0]), float(pts[i0]), float(xa[i0]), float(xb[i0]))
    else:
        best = (float(floor), np.nan, np.nan, np.nan)
    ia = np.flatnonzero(np.maximum(ra[:, 2], ra[:, 3]) > best[0])
    ib = np.flatnonzero(np.maximum(rb[:, 2], rb[:, 3]) > best[0])
    npairs = 0
    if not (len(ia) and len(ib)):
        return best + (0,)
    A, B = ra[ia], rb[ib]
    # the pieces of |z|_circ on [-L, L]: z + L, -z, z, L - z  (coefficient, constant)
    pk = np.array([1.0, -1.0, 1.0, -1.0])
    pc = np.array([L, 0.0, 0.0, L])
    # rows' ranges of the other coordinate: a pair whose x and y ranges are never
    # d + 2·best apart is not evaluated
    xr = np.stack([np.minimum(A[:, 4], A[:, 5]), np.maximum(A[:, 4], A[:, 5])], 1)
    yr = np.stack([np.minimum(B[:, 4], B[:, 5]), np.maximum(B[:, 4], B[:, 5])], 1)
    pa_, pb_ = np.maximum(A[:, 2], A[:, 3]), np.maximum(B[:, 2], B[:, 3])
    for ii, jj in _overlapping(A[:, 0], A[:, 1], B[:, 0], B[:, 1], eps):
        zlo, zhi = xr[ii, 0] - yr[jj, 1], xr[ii, 1] - yr[jj, 0]
        half = np.floor(zhi / L - 0.5) >= np.ceil(zlo / L - 0.5)
        far = np.where(half, 0.5 * L, np.maximum(_circ(zlo, L), _circ(zhi, L)))
        ok = (np.minimum(pa_[ii], pb_[jj]) > best[0]) & (0.5 * (far - d) > best[0])
        ii, jj = ii[ok], jj[ok]
        if not len(ii):
            continue
        Ar, Br = A[ii], B[jj]
        lo = np.maximum(Ar[:, 0], Br[:, 0])
        hi = np.minimum(Ar[:, 1], Br[:, 1])
        lo = np.minimum(lo, hi)
        al, xl = branch_values(Ar, lo)
        ah, xh = branch_values(Ar, hi)
        bl, yl = branch_values(Br, lo)
        bh, yh = branch_values(Br, hi)
        zl, zh = xl - yl, xh - yh
        # the largest σ over the pair: L/2 if z passes an odd multiple of L/2, else an end
        z0, z1 = np.minimum(zl, zh), np.maximum(zl, zh)
        half = np.floor(z1 / L - 0.5) >= np.ceil(z0 / L - 0.5)
        smax = 0.5 * (np.where(half, 0.5 * L, np.maximum(_circ(zl, L), _circ(zh, L))) - d)
        go = smax > best[0]
        if not go.all():
            Ar, Br, lo, hi = Ar[go], Br[go], lo[go], hi[go]
            al, ah, bl, bh, zl, zh = al[go], ah[go], bl[go], bh[go], zl[go], zh[go]
        npairs += len(lo)
        if not len(lo):
            continue
        lam = [np.zeros(len(lo)), np.ones(len(lo)), _crossing(al - bl, ah - bh)]
        for k_, c_ in zip(pk, pc):
            sl, sh = 0.5 * (k_ * zl + c_ - d), 0.5 * (k_ * zh + c_ - d)
            lam.append(_crossing(al - sl, ah - sh))
            lam.append(_crossing(bl - sl, bh - sh))
        for zk in (-0.5 * L, 0.5 * L):
            lam.append(_crossing(zl - zk, zh - zk))
        lam = np.stack(lam, axis=1)                                    # (n, 13)
        cand = lo[:, None] + lam * (hi - lo)[:, None]
        va_, xa_ = branch_values(Ar[:, None, :], cand)
        vb_, xb_ = branch_values(Br[:, None, :], cand)
        mm = np.minimum(np.minimum(va_, vb_), 0.5 * (_circ(xa_ - xb_, L) - d))
        flat = int(np.argmax(mm))
        r, q = divmod(flat, mm.shape[1])
        if mm[r, q] > best[0]:
            best = (float(mm[r, q]), float(cand[r, q]), float(xa_[r, q]), float(xb_[r, q]))
    return best + (npairs,)


def _overlapping(a0, a1, b0, b1, eps, *, group=64, block=1 << 15):
    """Index pairs ``(i, j)`` of intervals ``[a0_i, a1_i]`` and ``[b0_j, b1_j]`` that meet
    (within ``eps``), in blocks of about ``block`` pairs.

    The ``a`` intervals are sorted and taken ``group`` at a time; each group meets the
    ``b`` intervals that start before its end (a sorted search) and end after its start.
    """
    if len(a0) == 0 or len(b0) == 0:
        return
    oa = np.argsort(0.5 * (a0 + a1), kind="stable")
    ob = np.argsort(b0, kind="stable")
    bs = b0[ob]
    out_i, out_j, n = [], [], 0
    for s in range(0, len(oa), group):
        g = oa[s:s + group]
        glo, ghi = a0[g].min() - eps, a1[g].max() + eps
        cand = ob[:np.searchsorted(bs, ghi, side="right")]
        cand = cand[b1[cand] >= glo]
        if not len(cand):
            continue
        ok = (a0[g][:, None] <= b1[cand][None, :] + eps) & (b0[cand][None, :] <= a1[g][:, None]
                                                            + eps)
        i_, j_ = np.nonzero(ok)
        out_i.append(g[i_])
        out_j.append(cand[j_])
        n += len(i_)
        if n >= block:
            yield np.concatenate(out_i), np.concatenate(out_j)
            out_i, out_j, n = [], [], 0
    if out_i:
        yield np.concatenate(out_i), np.concatenate(out_j)


def _crossing(dl, dh):
    """Where a linear function with values ``dl``, ``dh`` at 0 and 1 is 0 (0 if it is not)."""
    cross = dl * dh < 0
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(cross, dl / np.where(cross, dl - dh, 1.0), 0.0)


def _best_on_edges(E, side, Da, Db, L, d, arcs, floor):
    """The best switch with one square centred on a Voronoi edge of one node and the
    other square at ``d + 2t`` from it, on either side, ``t`` the first square's size.

    ``side="a"``: ``x`` on an edge of node a, ``y = x ∓ (d + 2 s_a)``; the other node's size
    along that segment by :func:`icr_regrasp.medial.voronoi.max_min_along`.  The other node's
    best size on the lines an edge spans bounds its value
    (:meth:`~icr_regrasp.medial.voronoi.VoronoiDiagram.line_upper`); edges whose bound does not
    beat ``floor`` are skipped.  Returns ``(value, c, x, y,
    candidates)``.
    """
    if side == "a":
        D1, D2, v2, i1, i2 = Da, Db, E["view_b"], E["ia"], E["ib"]
    else:
        D1, D2, v2, i1, i2 = Db, Da, E["view_a"], E["ib"], E["ia"]
    none = (0.0, np.nan, np.nan, np.nan, 0)
    if D1.num_edges == 0 or D2.num_edges == 0:
        return none
    e, s = D1.edges, D1.sizes
    c0, c1 = e[:, 0, i1], e[:, 1, i1]
    keep = np.maximum(s[:, 0], s[:, 1]) > floor
    clo, chi = np.minimum(c0, c1), np.maximum(c0, c1)
    meet = np.zeros(len(e), bool)
    for lo, hi in split_at_seam(arcs, L):
        meet |= (chi >= lo) & (clo <= hi)
    keep &= meet
    k = np.flatnonzero(keep)
    if len(k):
        k = k[D2.line_upper("u" if i2 == 0 else "w", clo[k], chi[k]) > floor]
    if not len(k):
        return none
    c0, c1, x0, x1 = c0[k], c1[k], e[k, 0, 1 - i1], e[k, 1, 1 - i1]
    s0, s1 = s[k, 0], s[k, 1]
    best = none[:4]
    total = 0
    for sgn in (1.0, -1.0):
        y0, y1 = x0 - sgn * (d + 2 * s0), x1 - sgn * (d + 2 * s1)
        q0 = np.zeros((len(k), 2))
        q1 = np.zeros((len(k), 2))
        q0[:, i2], q1[:, i2] = c0, c1
        q0[:, 1 - i2], q1[:, 1 - i2] = y0, y1
        val, tau, n = max_min_along(v2, D2, q0, q1, s0, s1, floor=max(best[0], floor))
        total += n
        if not (val > 0).any():
            continue
        j = np.flatnonzero(val > 0)
        tj = tau[j]
        c = c0[j] + tj * (c1[j] - c0[j])
        x = x0[j] + tj * (x1[j] - x0[j])
        y = y0[j] + tj * (y1[j] - y0[j])
        v = np.minimum(val[j], 0.5 * (_circ(x - y, L) - d))
        i = int(np.argmax(v))
        if v[i] > max(best[0], floor):
            best = (float(v[i]), float(c[i]), float(x[i]), float(y[i]))
    if side == "b":   # (c, y on b's edge, x) -> (c, x, y)
        best = (best[0], best[1], best[3], best[2])
    return best + (total,)


# --------------------------------------------------------------- the diagram
