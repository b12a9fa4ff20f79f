"""The Voronoi switch search of many free edges at once.

The branch rows of each node and axis once, the incumbents' envelopes and the branch
pairs of every edge at once, in a few vectorised passes: the same results as the
search edge by edge (:func:`~icr_regrasp.margins.voronoi_search.voronoi_switch`), bit
for bit — values, points, ties and ``stats["pairs"]``.
"""

from __future__ import annotations

import time

import numpy as np

from ..core.cancel import checkpoint
from ..core.errors import InvalidInputError
from ..core.tolerance import SLACK
from ..geometry.arcs import split_at_seam
from .result import SwitchResult, infeasible
from .voronoi_pairs import AXIS_INDEX, CHUNK, TOP, dense_pairs, pair_points, search_diagram

__all__ = ["free_margins"]

_DENSE = 1024             # edges with more branch pairs are paired densely, one by one
_BINS_MAX = 1 << 16       # at most this many slices of c ∈ [0, 2L] for the envelopes
_ROWS = 1 << 15           # branch rows (both nodes, over the edges) per batch: cache-sized
_SHIFT = np.array([1.0, 1.0, 0.0, 0.0, 0.0, 0.0])


def free_margins(sg, items, need=None):
    """``{(a, b, axis): SwitchResult}`` of :func:`_switch` for many edges of a free graph,
    uncertified, in a few vectorised passes over all of them.

    The same results as :func:`_switch` item by item, bit for bit: every number is
    computed by the same floating-point operations, and ties are broken as there
    (the first branch in the node's order for the envelopes, the first best point
    for the incumbent, the first best pair in the order ``best_pair`` evaluates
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
        if axis not in AXIS_INDEX:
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
        checkpoint()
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
    """``search_diagram(sg, v, need).branches(axis)`` of every ``(v, axis)`` in ``bkeys``, stacked
    (the same rows, built for all blocks at once), and the number of rows of each.
    """
    ds = [search_diagram(sg, v, need) for v, _ in bkeys]
    n = np.array([d.num_edges for d in ds], np.int64)
    if not n.sum():
        return np.zeros((0, 6)), n
    e = np.concatenate([d.edges.reshape(-1, 2, 2) for d in ds])
    s = np.concatenate([d.sizes.reshape(-1, 2) for d in ds])
    k = np.repeat(np.array([AXIS_INDEX[ax] for _, ax in bkeys], np.int64), n)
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


def _batch_best_pairs(F, n0, eg, ivals, L, eps):  # noqa: PLR0915  # one pass, stages share arrays
    """:func:`best_pair` of many edges at once.

    ``F``: the branch rows of the blocks (node and axis), ``n0[k]`` rows of block ``k``
    after those of the blocks before it (:func:`_block_rows`); ``eg`` (T, 2): the blocks
    of each edge's two nodes; ``ivals``: each edge's overlap as closed intervals of
    ``[0, L]``.  Returns ``(value, c, x_a, x_b, pairs, voronoi_edges)`` arrays of length T.
    """
    T = len(eg)
    # --- the branch rows of every block: the node's rows, then the seam copies (c + L) of
    # those starting at the seam, as best_pair orders them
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
    # --- the incumbent's points: both ends of each group's TOP highest branches
    kstart = np.cumsum(ncnt) - ncnt
    kl = np.arange(len(kg)) - kstart[kg]
    mx = peak[krow]
    sel = np.ones(len(kg), bool)
    big = np.flatnonzero(ncnt > TOP)
    if len(big):
        bi = np.full(G, -1, np.int64)
        bi[big] = np.arange(len(big))
        inb = bi[kg] >= 0
        W = np.full((len(big), int(ncnt[big].max())), -np.inf)
        W[bi[kg[inb]], kl[inb]] = mx[inb]
        v32 = np.partition(W, W.shape[1] - TOP, axis=1)[:, -TOP]
        sel[inb] = mx[inb] >= v32[bi[kg[inb]]]
        cnt = np.bincount(bi[kg[inb]], weights=sel[inb], minlength=len(big))
        # ties across the cut: the rows best_pair's argsort picks (argsort along the rows
        # of a 2-d array sorts each row as the 1-d argsort of that row does)
        tie = big[cnt != TOP]
        for n in np.unique(ncnt[tie]):
            gq = tie[ncnt[tie] == n]
            idx = kstart[gq][:, None] + np.arange(n)
            pick = np.argsort(-mx[idx], axis=1)[:, :TOP]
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
    b0 = np.clip(np.searchsorted(edges, E[used, 0] - SLACK * eps, side="right") - 1, 0, nb - 1)
    b1 = np.clip(np.searchsorted(edges, E[used, 1] + SLACK * eps, side="right") - 1, 0, nb - 1)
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
    # edges with many pairs: best_pair's own dense pass (broadcast, not gathered)
    dense = np.flatnonzero(nA * nB > _DENSE)
    if len(dense):
        a0, b0 = np.cumsum(nA) - nA, np.cumsum(nB) - nB
        for t in dense.tolist():
            best = (float(value[t]), float(c[t]), float(xa[t]), float(xb[t]))
            best, n = dense_pairs(E[krow[A[a0[t]:a0[t] + nA[t]]]],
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
    step_pairs = CHUNK // 8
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
        cand, va_, xa_, vb_, xb_ = pair_points(Ar, Br, lo, hi)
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
    :func:`~icr_regrasp.medial.branches.branch_values`'s operations.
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
    """:func:`~icr_regrasp.medial.branches.envelope_at` of queries: ``count`` rows of the slice rows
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
