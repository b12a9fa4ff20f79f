"""The LP method's enumeration: the blocks a square of a given radius can meet, and their pairs.

For a task (an overlap arc ``[s, e]`` of two nodes) and an enumeration radius
``tau``, every block of grid cells that can hold a square of half-side at most
``tau`` centred over the arc is listed (column ranges, then row blocks of the
node's pieces, extended over whole force-closure rows); compatible blocks of
the two nodes form the pairs whose LPs are bounded and solved
(docs/formulations.md).
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InternalError
from .ragged import expand, first_of_groups, last_true, run_starts

__all__ = ["block_pairs", "circular_runs", "enumerate_blocks"]


def enumerate_blocks(ctx, node, s, e, tau, lb):
    """Block instances of units (node, arc [s, e], radius tau, lower bound lb).

    Returns ``(unit, key (K, 5), box (K, 4))``: the block ``(node, i0, i1, j0, j1)``
    and the box ``(max(X(i0), s), min(X(i1+1), e), X(j0), X(j1+1))``; blocks that cannot
    hold a square larger than ``lb`` (half their width or height) are left out.
    """
    n = ctx.n
    u, i0, i1 = _column_ranges(ctx, s, e, tau)
    if not len(u):
        return u, np.zeros((0, 5), np.int64), np.zeros((0, 4))
    # one query per (node, fundamental first column, width, radius)
    tu = np.unique(tau, return_inverse=True)[1].ravel()
    qcode = ((tu[u] * (np.int64(node.max(initial=0)) + 1) + node[u]) * n + i0 % n) * n + i1 - i0
    _, qf, qinv = np.unique(qcode, return_index=True, return_inverse=True)
    qinv = qinv.ravel()
    uq = np.stack([node[u][qf], (i0 % n)[qf], (i1 - i0)[qf]], axis=1)
    taus = np.zeros(len(uq))
    taus[qinv] = tau[u]
    bq, bj0, bj1 = _row_blocks(ctx, uq[:, 0], uq[:, 1], uq[:, 2], taus)
    # every column range gets the row blocks of its query
    first = np.searchsorted(bq, np.arange(len(uq)))
    num = np.searchsorted(bq, np.arange(len(uq)), side="right") - first
    r, d = expand(num[qinv])
    b = first[qinv[r]] + d
    u, i0, i1, j0, j1 = u[r], i0[r], i1[r], bj0[b], bj1[b]
    xl, xr = ctx.Xu[i0 + n], ctx.Xu[i1 + 1 + n]
    su, eu = s[u], e[u]
    xc = np.minimum(np.maximum(0.5 * (xl + xr), su), eu)
    ya, yb = ctx.Xu[j0 + n], ctx.Xu[j1 + 1 + n]
    geo = np.minimum(np.minimum(xc - xl, xr - xc), 0.5 * (yb - ya))
    keep = geo > lb[u]
    key = np.stack([node[u], i0, i1, j0, j1], axis=1)[keep]
    box = np.stack([np.maximum(xl, su), np.minimum(xr, eu), ya, yb], axis=1)[keep]
    return u[keep], key, box


def block_pairs(unit, i0, i1):
    """Compatible block pairs from block instances (``unit = 2 * task + side``, columns
    ``i0 .. i1``): one block of each node with the same columns.  Returns the instance
    indices (A, B) of every pair, grouped by task.
    """
    task, side = unit // 2, unit % 2
    o = np.lexsort((side, i1, i0, task))
    t, c0, c1, sd = task[o], i0[o], i1[o], side[o]
    if not len(o):
        return o, o
    brk = np.r_[True, (t[1:] != t[:-1]) | (c0[1:] != c0[:-1]) | (c1[1:] != c1[:-1])]
    gs = np.flatnonzero(brk)
    ge = np.r_[gs[1:], len(o)]
    na = np.add.reduceat((sd == 0).astype(np.int64), gs)
    nb = ge - gs - na
    g, p = expand(na * nb)
    return o[gs[g] + p // nb[g]], o[gs[g] + na[g] + p % nb[g]]


def circular_runs(rows, n):
    """Maximal runs of consecutive rows on the circle of n rows, as unwrapped (start, end).

    ``rows`` never covers the whole circle: the diagonal cell of the column holds no
    piece (a grasp with both fingers on one edge is never force closure).  The plain
    form of the runs that :func:`enumerate_blocks` finds vectorised.
    """
    if len(rows) == 0:
        return []
    if len(rows) >= n:
        raise InternalError(f"a column holds pieces in all {n} rows, the diagonal cell included")
    brk = np.flatnonzero(np.diff(rows) != 1)
    starts = np.concatenate([rows[:1], rows[brk + 1]])
    ends = np.concatenate([rows[brk], rows[-1:]])
    runs = list(zip(starts.tolist(), ends.tolist()))
    if len(runs) > 1 and runs[0][0] == 0 and runs[-1][1] == n - 1:
        first = runs.pop(0)
        runs[-1] = (runs[-1][0], first[1] + n)
    return runs


def _column_ranges(ctx, s, e, tau):
    """Column ranges ``(unit, i0, i1)`` of every unit (arc [s, e], radius tau).

    Exactly the ranges with ``X(i1) - X(i0+1) <= 2 tau``, ``i1 - i0 < n``, meeting the
    arc (``X(i1+1) > s + tol``, ``X(i0) < e - tol``), starting no further left than a
    block of that radius reaching past ``s`` allows (docs/formulations.md).
    """
    n, tol, Xu = ctx.n, ctx.tol, ctx.Xu
    X = lambda k: Xu[k + n]  # noqa: E731
    ks, ke = ctx.cell_of(s), ctx.cell_of(e)
    two = 2 * tau
    # i0 >= the largest k >= ks - n with X(ks) - X(k) > 2 tau (else ks - n)
    guess = np.searchsorted(Xu, X(ks) - two, side="left") - 1 - n
    a0 = last_true(lambda k: X(ks) - X(k) > two, guess, ks - n, ks)
    a0 = np.where(X(ks) - X(a0) > two, a0, ks - n)
    # i0 < e - tol: up to the last k <= ke with X(k) < e - tol
    last = last_true(lambda k: X(k) < e - tol, np.searchsorted(Xu, e - tol) - 1 - n, a0, ke)
    cnt = np.where(X(last) < e - tol, last - a0 + 1, 0)
    uu, d = expand(cnt)
    i0 = a0[uu] + d
    # i1 from i0: X(i1) - X(i0 + 1) <= 2 tau (i1 = i0, i0 + 1 always), i1 - i0 < n
    t2 = two[uu]
    hi = i0 + n - 1
    g = np.searchsorted(Xu, X(i0 + 1) + t2, side="right") - 1 - n
    i1max = last_true(lambda k: X(k) - X(i0 + 1) <= t2, g, np.minimum(i0 + 1, hi), hi)
    # i1 with X(i1 + 1) > s + tol
    su = s[uu] + tol
    g = np.searchsorted(Xu, su, side="right") - 1 - n
    i1min = last_true(lambda k: X(k) <= su, g, i0, i1max + 1)        # X(i1min) <= s + tol
    i1min = np.where(X(i0 + 1) > su, i0, i1min)
    cnt = np.maximum(i1max - i1min + 1, 0)
    r, d = expand(cnt)
    return uu[r], i0[r], i1min[r] + d


def _row_blocks(ctx, node, c0, w, tau):
    """Blocks of rows of queries (node, first column c0 (fundamental), last column c0 + w,
    radius tau): (query index, j0, j1) arrays, unwrapped rows in 0 .. 2n - 1.

    Rows of a block hold a piece of ``node`` in every column; blocks have
    ``X(j1) - X(j0+1) <= 2 tau`` within a run of such rows, extended over whole
    force-closure rows (dominance, docs/formulations.md).
    """
    n, Xu, okey = ctx.n, ctx.Xu, ctx.okey
    X = lambda k: Xu[k + n]  # noqa: E731
    Q = len(node)
    base = (node.astype(np.int64) * n + c0) * n
    lo = np.searchsorted(okey, base)
    hi = np.searchsorted(okey, base + n)
    q, d = expand(hi - lo)                       # candidate rows: the first column's
    pos = lo[q] + d
    row = okey[pos] - base[q]
    full = ctx.ofull[pos].copy()
    ok = np.ones(len(q), bool)
    for k in range(1, int(w.max(initial=0)) + 1):
        sel = np.flatnonzero(ok & (w[q] >= k))
        if not len(sel):
            break
        code = (node[q[sel]].astype(np.int64) * n + (c0[q[sel]] + k) % n) * n + row[sel]
        at = np.minimum(np.searchsorted(okey, code), len(okey) - 1)
        hit = okey[at] == code
        ok[sel] &= hit
        full[sel] &= hit & ctx.ofull[at]
    q, row, full = q[ok], row[ok], full[ok]
    if not len(q):
        return q, row, row
    # runs on the circle: a run through row n-1 continues with the run at row 0
    cnt = np.bincount(q, minlength=Q)
    if np.any(cnt >= n):
        raise InternalError(f"a column holds pieces in all {n} rows, the diagonal cell included")
    first = first_of_groups(q)
    start, g = run_starts(q, row, first)
    f = first[np.cumsum(g) - 1]                    # the first element of each one's query
    rid = np.cumsum(start) - 1
    has_last = np.zeros(Q, bool)
    has_last[q[row == n - 1]] = True
    row = np.where(has_last[q] & (row[f] == 0) & (rid == rid[f]), row + n, row)
    o = np.lexsort((row, q))
    q, row, full = q[o], row[o], full[o]
    start, _ = run_starts(q, row, first_of_groups(q))
    rid = np.cumsum(start) - 1
    rs = np.flatnonzero(start)
    r1 = row[np.r_[rs[1:], len(q)] - 1][rid]            # last row of each one's run
    N = len(q)
    idx = np.arange(N)
    same_next = np.r_[rid[1:] == rid[:-1], False]
    same_prev = np.r_[False, rid[1:] == rid[:-1]]
    fp = full & np.r_[full[1:], False] & same_next
    fd = full & np.r_[False, full[:-1]] & same_prev
    up = np.minimum.accumulate(np.where(fp, N, idx)[::-1])[::-1]
    dn = np.maximum.accumulate(np.where(fd, -1, idx))
    # j1 from j0 while X(j1) - X(j0 + 1) <= 2 tau, within the run
    t2 = 2 * tau[q]
    g = np.searchsorted(Xu, X(row + 1) + t2, side="right") - 1 - n
    jm = last_true(lambda k: X(k) - X(row + 1) <= t2, g, np.minimum(row + 1, r1), r1)
    cnt = jm - row + 1
    i, dj = expand(cnt)
    j = i + dj
    a0, a1 = row[dn[i]], row[up[j]]
    qq = q[i]
    code = np.unique((qq * (2 * n) + a0) * (2 * n) + a1)
    a1 = code % (2 * n)
    a0 = code // (2 * n) % (2 * n)
    return code // (4 * n * n), a0, a1
