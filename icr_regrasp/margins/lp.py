"""The LP method: blocks of grid cells, one LP per block pair, exact bounds before any LP.

For a switching edge (a, b) with a u-overlap, the optimal switch maximises the
margin ``t`` over grasps ``v_a`` in node ``a`` and ``v_b`` in node ``b`` that
share their first coordinate ``c``, such that both axis-aligned squares of
half-side ``t`` centred at ``v_a`` and ``v_b`` lie in the grasp set (likewise
with the second coordinate shared for a w-overlap).  A square meets a block of
grid cells; for a fixed pair of blocks the problem is one LP.  Its value has a
closed form (the squares' other coordinates are independent once ``c`` is
fixed), which bounds every pair before any solver call; an enumeration radius,
doubled until it exceeds the optimum, makes the enumeration complete, and only
the pairs that can hold the optimum are handed to the solver.
``docs/formulations.md`` states the formulation and proves it exact.
Everything is vectorised over all tasks (edges) at once; the LPs are stacked
into few solver calls (:mod:`.backends`).
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import InternalError
from .backends import Batch, make_stack

__all__ = ["Task", "solve_tasks"]

_BIG = 1e6       # a vacuous line t <= _BIG * L + beta * c pads the line tables


class _Context:
    """Per-(graph, axis) geometry: pieces seen with x = shared coordinate."""

    def __init__(self, polygon, tolerance, cells, halfplanes, piece_node, axis):
        """Pieces ``halfplanes`` (P, M, 3), at most one per grid cell ``cells`` (P, 2) of a
        node ``piece_node`` (P,), on the polygon's edge grid; ``axis`` the shared one.
        """
        poly = polygon
        self.n, self.L = poly.n, poly.perimeter
        self.cum = poly.cumulative
        self._cum = self.cum.tolist()
        self.tol = tolerance.length(self.L)
        swap = axis == "w"
        cells = np.asarray(cells)
        cells = cells[:, ::-1] if swap else cells
        H = np.asarray(halfplanes, float)
        hx, hy = (H[..., 1], H[..., 0]) if swap else (H[..., 0], H[..., 1])
        hc = H[..., 2]
        nrm = np.abs(hx) + np.abs(hy)
        nrm = np.where(nrm > 0, nrm, 1.0)
        self.hx, self.hy, self.hc = hx / nrm, hy / nrm, hc / nrm
        x0, x1 = self.cum[cells[:, 0]], self.cum[cells[:, 0] + 1]
        y0, y1 = self.cum[cells[:, 1]], self.cum[cells[:, 1] + 1]
        corners = [(x0, y0), (x1, y0), (x0, y1), (x1, y1)]
        vals = np.stack([self.hx * cx[:, None] + self.hy * cy[:, None] + self.hc
                         for cx, cy in corners])
        self.redundant = np.all(vals >= 0, axis=0)          # (P, 4): holds on the whole cell
        self.full = self.redundant.all(axis=1)               # the piece is its whole cell
        # inside a block, a cell's half-planes are checked at its worst corners only
        worst = self.hc + self.hx * np.where(self.hx > 0, x0[:, None], x1[:, None]) \
            + self.hy * np.where(self.hy > 0, y0[:, None], y1[:, None])
        self.inner_ok = np.all(self.redundant | (worst >= -self.tol), axis=1)
        self.cells = cells
        node = np.asarray(piece_node)
        n = self.n
        key = (node.astype(np.int64) * n + cells[:, 0]) * n + cells[:, 1]
        order = np.argsort(key, kind="stable")
        self.order, self.key = order, key[order]
        # occupied cells per node (one code per cell) and whether the cell is whole
        self.okey, first = np.unique(self.key, return_index=True)
        self.ofull = np.logical_or.reduceat(self.full[order], first) if len(first) else \
            np.zeros(0, bool)
        # X(k) for unwrapped cell boundaries k in -n .. 3n + 1 (index k + n)
        k = np.arange(-n, 3 * n + 2)
        self.Xu = self.cum[k % n] + (k // n) * self.L
        self._nn = int(node.max(initial=0)) + 1
        self._ids = {}          # block key -> row in the block table (huge grids)
        self._known = np.zeros(0, np.int64)      # block codes seen (sorted) and their rows
        self._known_id = np.zeros(0, np.int64)
        self._tab = None        # the block table (_Blocks)

    @classmethod
    def of_graph(cls, sg, axis):
        """The context of a switching graph's own pieces and nodes."""
        gs = sg.grasps
        return cls(sg.polygon, gs.tolerance, gs.cells, gs.halfplanes, sg.nodes.piece_node, axis)

    def X(self, k):
        if isinstance(k, (int, np.integer)):
            return self._cum[k % self.n] + (k // self.n) * self.L
        k = np.asarray(k)
        return self.cum[k % self.n] + (k // self.n) * self.L

    def cell_of(self, x):
        """Unwrapped index of the cell [X(k), X(k+1)) holding coordinate x (arrays too)."""
        if np.ndim(x) == 0:
            q = math.floor(x / self.L)
            r = x - q * self.L
            k = int(np.searchsorted(self.cum, r, side="right")) - 1
            return min(max(k, 0), self.n - 1) + q * self.n
        x = np.asarray(x, float)
        q = np.floor(x / self.L)
        r = x - q * self.L
        k = np.searchsorted(self.cum, r, side="right") - 1
        return np.clip(k, 0, self.n - 1) + q.astype(np.int64) * self.n

    def pieces_at(self, node, cols, rows):
        """Pieces of ``node`` in fundamental cells (cols, rows): (first, count) arrays."""
        k = (np.int64(node) * self.n + cols) * self.n + rows
        lo = np.searchsorted(self.key, k, side="left")
        hi = np.searchsorted(self.key, k, side="right")
        return lo, hi - lo

    def _code(self, keys):
        """One int64 per block key (K, 5) ``(node, i0, i1, j0, j1)``, or None if the
        codes would not fit.
        """
        n = self.n
        if self._nn * 16 * n ** 4 >= 2 ** 62:
            return None
        node, i0, i1, j0, j1 = keys.T
        return (((node * (4 * n) + i0 + n) * n + i1 - i0) * (2 * n) + j0) * (2 * n) + j1 - j0

    def blocks(self, keys):
        """Rows of the block table for block keys (K, 5) ``(node, i0, i1, j0, j1)``;
        new blocks are built (:func:`_block_lines`), -1 for blocks admitting no square.
        """
        keys = np.asarray(keys, np.int64).reshape(-1, 5)
        code = self._code(keys)
        if code is None:                                     # huge grids: tuples
            uk, inv = np.unique(keys, axis=0, return_inverse=True)
            tup = list(map(tuple, uk.tolist()))
            got = np.array([self._ids.get(t, -2) for t in tup], np.int64)
        else:
            uc, first, inv = np.unique(code, return_index=True, return_inverse=True)
            uk = keys[first]
            pos = np.minimum(np.searchsorted(self._known, uc), len(self._known) - 1)
            got = np.where(self._known[pos] == uc, self._known_id[pos], -2) \
                if len(self._known) else np.full(len(uc), -2, np.int64)
        inv = inv.ravel()
        new = np.flatnonzero(got == -2)
        if len(new):
            tab = _block_lines(self, uk[new])
            start = 0 if self._tab is None else self._tab.size
            self._tab = tab if self._tab is None else self._tab.extend(tab)
            nid = np.where(tab.ok, start + np.arange(len(new)), -1)
            got[new] = nid
            if code is None:
                for i, v in zip(new.tolist(), nid.tolist()):
                    self._ids[tup[i]] = v
            else:
                kc = np.r_[self._known, uc[new]]
                o = np.argsort(kc, kind="stable")
                self._known, self._known_id = kc[o], np.r_[self._known_id, nid][o]
        return got[inv]


def _runs(rows, n):
    """Maximal runs of consecutive rows on the circle of n rows, as unwrapped (start, end).

    ``rows`` never covers the whole circle: the diagonal cell of the column holds no
    piece (a grasp with both fingers on one edge is never force closure).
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


# ---------------------------------------------------------------- ragged helpers
def _expand(counts):
    """For ragged groups of ``counts``: (group index, index within the group) per element."""
    counts = np.asarray(counts, np.int64)
    g = np.repeat(np.arange(len(counts)), counts)
    start = np.cumsum(counts) - counts
    return g, np.arange(len(g)) - start[g]


def _last(pred, k, lo, hi):
    """The largest integer ``k`` in [lo, hi] with ``pred(k)`` true, starting from a guess
    (``pred`` monotone: true up to some point); ``lo`` where none holds beyond it.
    """
    k = np.clip(k, lo, hi)
    while True:
        up = (k < hi) & pred(np.minimum(k + 1, hi))
        down = (k > lo) & ~pred(k)
        if not (up.any() or down.any()):
            return k
        k = k + up - down


def _first_rows(ok):
    """Index of the first element of each group in a sorted group-id array ``ok``."""
    return np.flatnonzero(np.r_[True, ok[1:] != ok[:-1]]) if len(ok) else np.zeros(0, np.int64)


def _starts(q, row, first):
    """Run starts (rows consecutive within a group ``q``) and group starts, as masks."""
    g = np.zeros(len(q), bool)
    g[first] = True
    start = g.copy()
    start[1:] |= row[1:] != row[:-1] + 1
    return start, g


# ---------------------------------------------------------------- enumeration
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
    a0 = _last(lambda k: X(ks) - X(k) > two, guess, ks - n, ks)
    a0 = np.where(X(ks) - X(a0) > two, a0, ks - n)
    # i0 < e - tol: up to the last k <= ke with X(k) < e - tol
    last = _last(lambda k: X(k) < e - tol, np.searchsorted(Xu, e - tol) - 1 - n, a0, ke)
    cnt = np.where(X(last) < e - tol, last - a0 + 1, 0)
    uu, d = _expand(cnt)
    i0 = a0[uu] + d
    # i1 from i0: X(i1) - X(i0 + 1) <= 2 tau (i1 = i0, i0 + 1 always), i1 - i0 < n
    t2 = two[uu]
    hi = i0 + n - 1
    g = np.searchsorted(Xu, X(i0 + 1) + t2, side="right") - 1 - n
    i1max = _last(lambda k: X(k) - X(i0 + 1) <= t2, g, np.minimum(i0 + 1, hi), hi)
    # i1 with X(i1 + 1) > s + tol
    su = s[uu] + tol
    g = np.searchsorted(Xu, su, side="right") - 1 - n
    i1min = _last(lambda k: X(k) <= su, g, i0, i1max + 1)        # X(i1min) <= s + tol
    i1min = np.where(X(i0 + 1) > su, i0, i1min)
    cnt = np.maximum(i1max - i1min + 1, 0)
    r, d = _expand(cnt)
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
    q, d = _expand(hi - lo)                       # candidate rows: the first column's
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
    first = _first_rows(q)
    start, g = _starts(q, row, first)
    f = first[np.cumsum(g) - 1]                    # the first element of each one's query
    rid = np.cumsum(start) - 1
    has_last = np.zeros(Q, bool)
    has_last[q[row == n - 1]] = True
    row = np.where(has_last[q] & (row[f] == 0) & (rid == rid[f]), row + n, row)
    o = np.lexsort((row, q))
    q, row, full = q[o], row[o], full[o]
    start, _ = _starts(q, row, _first_rows(q))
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
    jm = _last(lambda k: X(k) - X(row + 1) <= t2, g, np.minimum(row + 1, r1), r1)
    cnt = jm - row + 1
    i, dj = _expand(cnt)
    j = i + dj
    a0, a1 = row[dn[i]], row[up[j]]
    qq = q[i]
    code = np.unique((qq * (2 * n) + a0) * (2 * n) + a1)
    a1 = code % (2 * n)
    a0 = code // (2 * n) % (2 * n)
    return code // (4 * n * n), a0, a1


def _enumerate(ctx, node, s, e, tau, lb):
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
    r, d = _expand(num[qinv])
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


# ---------------------------------------------------------------- block rows and lines
class _Blocks:
    """Per block: canonical rows of its LP and the lines of its value as a function of x.

    Rows on (x, y, t): ``x - t >= lx``, ``x + t <= rx``, ``y - t >= ly``, ``y + t <= ry``
    and the mixed rows ``gx x + gy y + t <= h`` (flat, ``moff`` offsets); lines
    ``t <= alpha + beta x`` with ``beta >= 0`` (``inc``) and ``beta < 0`` (``dec``),
    padded with vacuous lines.
    """

    def __init__(self, ok, lx, rx, ly, ry, moff, mg, mh, inc, dec, pad, top=None):
        self.ok, self.lx, self.rx, self.ly, self.ry = ok, lx, rx, ly, ry
        self.pad = pad
        self.moff, self.mg, self.mh = moff, mg, mh
        self.inc, self.dec = inc, dec          # (K, W, 2) arrays of (alpha, beta)
        self.size = len(lx)
        # the block's own lowest crossing: its value without the arc
        self.top = top if top is not None else np.concatenate(
            [_crossings(inc[k:k + 100000], dec[k:k + 100000])
             for k in range(0, max(self.size, 1), 100000)])

    def extend(self, other):
        """The table followed by ``other`` (rows of ``other`` renumbered after these)."""
        def cat_lines(A, B, pad):
            w = max(A.shape[1], B.shape[1])
            return np.concatenate([_pad_lines(A, w, pad), _pad_lines(B, w, pad)])
        return _Blocks(np.r_[self.ok, other.ok], np.r_[self.lx, other.lx],
                       np.r_[self.rx, other.rx], np.r_[self.ly, other.ly],
                       np.r_[self.ry, other.ry],
                       np.r_[self.moff[:-1], other.moff + self.moff[-1]],
                       np.concatenate([self.mg, other.mg]), np.r_[self.mh, other.mh],
                       cat_lines(self.inc, other.inc, (self.pad, 1.0)),
                       cat_lines(self.dec, other.dec, (self.pad, -1.0)), self.pad,
                       np.r_[self.top, other.top])


def _pad_lines(A, w, pad):
    if A.shape[1] == w:
        return A
    out = np.empty((A.shape[0], w, 2))
    out[:, :A.shape[1]] = A
    out[:, A.shape[1]:, 0], out[:, A.shape[1]:, 1] = pad
    return out


_BOUND = np.array([[-1.0, 0, 1], [1, 0, 1], [0, -1, 1], [0, 1, 1]])


def _cell_rows(ctx, keys):
    """The force-closure rows of every cell of blocks ``keys`` (K, 5), vectorised.

    Returns ``(bad, rb, G, k)``: blocks that admit no square (a cell without a piece, or a
    row without ``t`` violated at fixed cell corners) and the rows ``G @ (x, y, t) <= k``
    of the others, ``rb`` their block.  A cell of a simple polygon holds at most one piece
    (docs/formulations.md), so a block's pieces are determined by its cells.
    """
    K = np.asarray(keys, dtype=np.int64).reshape(-1, 5)
    node, i0, i1, j0, j1 = K.T
    n, L = ctx.n, ctx.L
    ni, nj = i1 - i0 + 1, j1 - j0 + 1
    nc = ni * nj
    b = np.repeat(np.arange(len(K)), nc)
    q = np.arange(len(b)) - np.repeat(np.cumsum(nc) - nc, nc)
    IX = i0[b] + q // nj[b]
    IY = j0[b] + q % nj[b]
    first, count = ctx.pieces_at(node[b], IX % n, IY % n)
    if np.any(count > 1):
        m = int(np.flatnonzero(count > 1)[0])
        raise InternalError(f"cell ({IX[m] % n}, {IY[m] % n}) holds {count[m]} pieces of node "
                            f"{node[b[m]]}; a cell of a simple polygon holds at most one")
    bad = np.bincount(b[count == 0], minlength=len(K)) > 0
    p = ctx.order[np.minimum(first, len(ctx.order) - 1)]
    # a cell inside the block (not in its first or last column or row) gives no row with
    # t, only the check of its piece's half-planes at the cell's worst corners
    inner = (IX != i0[b]) & (IX != i1[b]) & (IY != j0[b]) & (IY != j1[b])
    bad |= np.bincount(b[inner & (count > 0) & ~ctx.inner_ok[p]], minlength=len(K)) > 0
    b, IX, IY, p = b[~inner], IX[~inner], IY[~inner], p[~inner]
    X0, X1 = ctx.X(IX)[:, None], ctx.X(IX + 1)[:, None]
    Y0, Y1 = ctx.X(IY)[:, None], ctx.X(IY + 1)[:, None]
    sx, sy = (IX // n)[:, None] * L, (IY // n)[:, None] * L
    first_x, last_x = (IX == i0[b])[:, None], (IX == i1[b])[:, None]
    first_y, last_y = (IY == j0[b])[:, None], (IY == j1[b])[:, None]
    hx, hy = ctx.hx[p], ctx.hy[p]
    hc = ctx.hc[p] - hx * sx - hy * sy
    xvar = np.where(hx > 0, first_x, np.where(hx < 0, last_x, False))
    yvar = np.where(hy > 0, first_y, np.where(hy < 0, last_y, False))
    xfix = np.where(hx > 0, X0, X1)
    yfix = np.where(hy > 0, Y0, Y1)
    cx = np.where(xvar, hx, 0.0)
    cy = np.where(yvar, hy, 0.0)
    ct = -(np.abs(cx) + np.abs(cy))
    k = hc + np.where(xvar, 0.0, hx * xfix) + np.where(yvar, 0.0, hy * yfix)
    keep = ~ctx.redundant[p]
    viol = (keep & (ct == 0) & (k < -ctx.tol)).any(axis=1)
    bad |= np.bincount(b[viol], minlength=len(K)) > 0
    use = keep & (ct != 0)
    rb = np.broadcast_to(b[:, None], use.shape)[use]
    G = np.stack([-cx[use], -cy[use], -ct[use]], axis=1)
    return bad, rb, G, k[use]


def _block_rows_batch(ctx, keys):
    """Rows (G, h) with G @ (x, y, t) <= h of each block ``(node, i0, i1, j0, j1)``'s LP,
    or None where the block admits no square (its cells' rows and the four bound rows).
    """
    K = np.asarray(keys, dtype=np.int64).reshape(-1, 5)
    bad, rb, G, k = _cell_rows(ctx, K)
    cut = np.cumsum(np.bincount(rb, minlength=len(K)))[:-1]
    _, i0, i1, j0, j1 = K.T
    bh = np.stack([-ctx.X(i0), ctx.X(i1 + 1), -ctx.X(j0), ctx.X(j1 + 1)], axis=1)
    return [None if bad[m] else (np.concatenate([g, _BOUND]), np.concatenate([kk, bh[m]]))
            for m, (g, kk) in enumerate(zip(np.split(G, cut), np.split(k, cut)))]


def _block_lines(ctx, keys):
    """The block table (:class:`_Blocks`) of blocks ``keys`` (K, 5).

    Rows with one variable besides t fold into the four bounds; the others (a worst
    corner moving in both x and y) are scaled to t-coefficient 1.  For fixed x, the best
    (y, t) is the lowest crossing of a rising and a falling line in y; each such crossing
    is a line in x (docs/formulations.md, *Closed form*).
    """
    K = np.asarray(keys, dtype=np.int64).reshape(-1, 5)
    nb = len(K)
    bad, rb, G, k = _cell_rows(ctx, K)
    _, i0, i1, j0, j1 = K.T
    lx, rx, ly, ry = ctx.X(i0), ctx.X(i1 + 1), ctx.X(j0), ctx.X(j1 + 1)
    gx, gy, gt = G.T
    xo = (gy == 0) & (gx != 0)
    yo = (gx == 0) & (gy != 0)
    # x-only rows -gx' x + |.| t <= k: x - t >= -k / cx (cx > 0) or x + t <= k / |cx|
    v = k / np.where(xo, gt, 1.0)
    np.maximum.at(lx, rb[xo & (gx < 0)], -v[xo & (gx < 0)])
    np.minimum.at(rx, rb[xo & (gx > 0)], v[xo & (gx > 0)])
    v = k / np.where(yo, gt, 1.0)
    np.maximum.at(ly, rb[yo & (gy < 0)], -v[yo & (gy < 0)])
    np.minimum.at(ry, rb[yo & (gy > 0)], v[yo & (gy > 0)])
    mx = ~(xo | yo)
    mb = rb[mx]
    mg = np.stack([gx[mx] / gt[mx], gy[mx] / gt[mx]], axis=1)
    mh = k[mx] / gt[mx]
    mcnt = np.bincount(mb, minlength=nb)
    moff = np.r_[0, np.cumsum(mcnt)]
    # lines in y for fixed x: t <= a + b y, a = a0 - gx x
    #   y - t >= ly: (a0, gx, b) = (-ly, 0, 1);  y + t <= ry: (ry, 0, -1);  mixed: (h, gx, -gy)
    bm = -mg[:, 1]
    rise = bm > 0
    npos = np.bincount(mb[rise], minlength=nb) + 1
    nneg = np.bincount(mb[~rise], minlength=nb) + 1
    wp, wn = int(npos.max(initial=1)), int(nneg.max(initial=1))
    P = np.zeros((nb, wp, 3))
    N = np.zeros((nb, wn, 3))
    P[:, :, 0] = _BIG * ctx.L     # vacuous padding: t <= BIG L + y
    P[:, :, 2] = 1.0
    N[:, :, 0] = _BIG * ctx.L
    N[:, :, 2] = -1.0
    P[:, 0] = np.stack([-ly, np.zeros(nb), np.ones(nb)], axis=1)
    N[:, 0] = np.stack([ry, np.zeros(nb), -np.ones(nb)], axis=1)
    for M, sel in ((P, rise), (N, ~rise)):
        bb = mb[sel]
        o = np.argsort(bb, kind="stable")
        bb = bb[o]
        slot = np.arange(len(bb)) - np.searchsorted(bb, bb) + 1
        M[bb, slot] = np.stack([mh[sel][o], mg[sel, 0][o], bm[sel][o]], axis=1)
    # crossings of rising p and falling q, per group of blocks with as many lines (so no
    # block is padded to the largest); only the lines on the lower envelope over
    # [lx, rx] are kept (outside, the two x bounds, always kept, make t negative)
    pad = _BIG * ctx.L
    kb, ka, kbeta = [], [], []
    grp = npos * (int(nneg.max(initial=1)) + 1) + nneg
    for g in np.unique(grp).tolist():
        ids = np.flatnonzero(grp == g)
        p_, q_ = int(npos[ids[0]]), int(nneg[ids[0]])
        W = p_ * q_ + 2
        step = max(1, 1_000_000 // (W * W))
        for st in range(0, len(ids), step):
            bl = ids[st:st + step]
            Pb, Nb = P[bl, :p_], N[bl, :q_]
            bp, bq = Pb[:, :, None, 2], Nb[:, None, :, 2]
            den = bp - bq
            w1, w2 = -bq / den, bp / den          # weights of the rising and the falling row
            alpha = (w1 * Pb[:, :, None, 0] + w2 * Nb[:, None, :, 0]).reshape(len(bl), -1)
            beta = (-(w1 * Pb[:, :, None, 1] + w2 * Nb[:, None, :, 1])).reshape(len(bl), -1)
            # the two x bounds: t <= x - lx, t <= rx - x
            alpha = np.concatenate([alpha, -lx[bl, None], rx[bl, None]], axis=1)
            beta = np.concatenate([beta, np.ones((len(bl), 1)), -np.ones((len(bl), 1))], axis=1)
            keep = _envelope(alpha, beta, lx[bl], rx[bl])
            keep[:, -2:] = True
            r, c = np.nonzero(keep)
            kb.append(bl[r])
            ka.append(alpha[r, c])
            kbeta.append(beta[r, c])
    kb, ka, kbeta = (np.concatenate(x) for x in (kb, ka, kbeta))
    o = np.argsort(kb, kind="stable")
    inc, dec = _split_lines(nb, kb[o], ka[o], kbeta[o], pad)
    return _Blocks(~bad, lx, rx, ly, ry, moff, mg, mh, inc, dec, pad)


def _envelope(alpha, beta, lo, hi):
    """Which lines ``t <= alpha + beta x`` (K, m) are the lowest somewhere on
    ``[lo, hi]`` (K,) (of equal lines, the first).
    """
    ak, bk = alpha[:, :, None], beta[:, :, None]
    d = bk - beta[:, None, :]
    num = alpha[:, None, :] - ak
    with np.errstate(divide="ignore", invalid="ignore"):
        x = num / d
    right = np.where(d > 0, x, np.inf).min(axis=2)          # line k is below l left of x
    left = np.where(d < 0, x, -np.inf).max(axis=2)
    m = alpha.shape[1]
    below = (d == 0) & ((num < 0) | ((num == 0) & (np.arange(m)[None, None, :]
                                                   < np.arange(m)[None, :, None])))
    return (np.maximum(left, lo[:, None]) <= np.minimum(right, hi[:, None])) & ~below.any(axis=2)


def _split_lines(nb, blk, alpha, beta, pad):
    """Lines ``t <= alpha + beta x`` of blocks ``blk`` (sorted) as padded (nb, w, 2)
    tables of the rising (beta >= 0) and the falling ones; padding is vacuous.
    """
    out = []
    for sel, slope in ((beta >= 0, 1.0), (beta < 0, -1.0)):
        r = blk[sel]
        slot = np.arange(len(r)) - np.searchsorted(r, r)
        w = max(int(slot.max(initial=0)) + 1, 1)
        T = np.empty((nb, w, 2))
        T[..., 0], T[..., 1] = pad, slope
        T[r, slot, 0], T[r, slot, 1] = alpha[sel], beta[sel]
        out.append(T)
    return out


def _crossings(inc, dec):
    """The lowest crossing of a rising line of ``inc`` (K, m, 2) and a falling one of
    ``dec`` (K, m', 2): (K,).
    """
    ak, bk = inc[:, :, None, 0], inc[:, :, None, 1]
    al, bl = dec[:, None, :, 0], dec[:, None, :, 1]
    return ((bk * al - bl * ak) / (bk - bl)).min(axis=(1, 2))


def _pair_bounds(tab, ia, ib, s, e):
    """The exact value of each pair LP (blocks ``ia``, ``ib`` of table ``tab``, arc
    [s, e]) from the lines of both blocks: max over x in [s, e] of their lower envelope
    (the crossings within one block are the block's own, :attr:`_Blocks.top`).
    """
    out = np.minimum(tab.top[ia], tab.top[ib])
    chunk = max(1, 1_000_000 // (tab.inc.shape[1] * tab.dec.shape[1]))
    for st in range(0, len(ia), chunk):
        sl = slice(st, st + chunk)
        ia_, ib_ = ia[sl], ib[sl]
        v = np.minimum(_crossings(tab.inc[ia_], tab.dec[ib_]), _crossings(tab.inc[ib_], tab.dec[ia_]))
        for T, x in ((tab.inc, e[sl, None]), (tab.dec, s[sl, None])):
            v = np.minimum(v, np.minimum((T[ia_, :, 0] + T[ia_, :, 1] * x).min(axis=1),
                                         (T[ib_, :, 0] + T[ib_, :, 1] * x).min(axis=1)))
        out[sl] = np.minimum(out[sl], v)
    return out


def _pairs(unit, i0, i1):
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
    g, p = _expand(na * nb)
    return o[gs[g] + p // nb[g]], o[gs[g] + na[g] + p % nb[g]]


_FIXED = np.array([[-1.0, 0, 0, 1], [1, 0, 0, 1], [0, -1, 0, 1], [0, 1, 0, 1],
                   [0, 0, -1, 1], [0, 0, 1, 1], [-1, 0, 0, 0], [1, 0, 0, 0]])


def _pair_lps(tab, ia, ib, boxa, boxb, s, e, extra, tol):
    """The pair LPs on ``(c, y_a, y_b, t)`` as one :class:`~.backends.Batch`.

    Rows: the shared x bounds of both blocks, the y bounds of each, the arc
    ``s <= c <= e``, each block's mixed rows, the alternative's ``extra`` rows (a list
    with ``(G, h)`` or None per LP) and the floor ``t >= t_floor`` with ``t_floor``
    feasible at the centre of the blocks (docs/formulations.md, *Stacking*).  The box
    of each LP bounds every feasible point (for the dual bounds).
    """
    K = len(ia)
    mA = tab.moff[ia + 1] - tab.moff[ia]
    mB = tab.moff[ib + 1] - tab.moff[ib]
    mE = np.array([0 if x is None else len(x[1]) for x in extra], np.int64)
    cnt = 9 + mA + mB + mE
    off = np.r_[0, np.cumsum(cnt)]
    base = off[:-1]
    R = int(off[-1])
    G = np.zeros((R, 4))
    h = np.zeros(R)
    fix = (base[:, None] + np.arange(8)).ravel()
    G[fix] = np.tile(_FIXED, (K, 1))
    h[fix] = np.stack([-np.maximum(tab.lx[ia], tab.lx[ib]), np.minimum(tab.rx[ia], tab.rx[ib]),
                       -tab.ly[ia], tab.ry[ia], -tab.ly[ib], tab.ry[ib], -s, e], axis=1).ravel()
    for blk, m, shift, col in ((ia, mA, 0, 1), (ib, mB, mA, 2)):
        g, j = _expand(m)
        src = tab.moff[blk[g]] + j
        dst = base[g] + 8 + shift[g] + j if np.ndim(shift) else base[g] + 8 + j
        G[dst, 0] = tab.mg[src, 0]
        G[dst, col] = tab.mg[src, 1]
        G[dst, 3] = 1.0
        h[dst] = tab.mh[src]
    for k in np.flatnonzero(mE):
        r0 = base[k] + 8 + mA[k] + mB[k]
        G[r0:r0 + mE[k]] = extra[k][0]
        h[r0:r0 + mE[k]] = extra[k][1]
    # the floor: t feasible at the centre of the blocks (every t coefficient >= 0)
    z0 = np.stack([0.5 * (boxa[:, 0] + boxa[:, 1]), 0.5 * (boxa[:, 2] + boxa[:, 3]),
                   0.5 * (boxb[:, 2] + boxb[:, 3])], axis=1)
    lp = np.repeat(np.arange(K), cnt)
    gt = G[:, 3]
    rest = h - np.einsum("rv,rv->r", G[:, :3], z0[lp])
    lim = np.where(gt > 0, rest / np.where(gt > 0, gt, 1.0), np.inf)
    fl = np.minimum.reduceat(lim, base)
    fl = np.where(np.isfinite(fl), fl, 0.0) - tol
    last = off[1:] - 1
    G[last, 3] = -1.0
    h[last] = -fl
    m = np.minimum(fl, 0.0)
    lo = np.stack([np.maximum(boxa[:, 0], boxb[:, 0]) + m, boxa[:, 2] + m, boxb[:, 2] + m, fl],
                  axis=1)
    hi = np.stack([np.minimum(boxa[:, 1], boxb[:, 1]) - m, boxa[:, 3] - m, boxb[:, 3] - m,
                   0.5 * np.minimum(boxa[:, 3] - boxa[:, 2], boxb[:, 3] - boxb[:, 2])], axis=1)
    return Batch(G, h, off, lo, np.maximum(hi, lo))


def _concat(batches):
    """One :class:`~.backends.Batch` of several."""
    if len(batches) == 1:
        return batches[0]
    shift = np.cumsum([0] + [len(b.h) for b in batches[:-1]])
    return Batch(np.concatenate([b.G for b in batches]), np.concatenate([b.h for b in batches]),
                 np.concatenate([b.off[:-1] + d for b, d in zip(batches, shift)]
                                + [[shift[-1] + len(batches[-1].h)]]),
                 np.concatenate([b.lo for b in batches]), np.concatenate([b.hi for b in batches]))


def _polish(batch, Z, y, active, feas):
    """The solved LPs' points moved onto their active rows: (K, nv), NaN rows where not.

    A row is active when its slack is at most ``active`` times its dual
    (``active = Tolerance.active_rel * L``): at an interior-point solution slack and
    dual are complementary, at a simplex vertex the basis rows have zero slack.
    Without duals (``y`` None), rows with slack at most ``active`` count.  The point
    moves by the least-squares (minimum-norm) correction that makes those rows
    equalities: the exact vertex when they determine one, else the nearest point of
    their face.  The result must satisfy every row within ``feas``; whether it is kept
    is decided by the exact size of its squares
    (:func:`~icr_regrasp.margins.result.certify`).  Vectorised over the LPs of a
    :class:`~.backends.Batch` (solutions ``Z``, flat duals ``y``).
    """
    G, h, off = batch.G, batch.h, batch.off
    K, nv = Z.shape
    lp = np.repeat(np.arange(K), np.diff(off))
    slack = h - np.einsum("rv,rv->r", G, Z[lp])
    act = slack <= (active if y is None else active * np.maximum(y, 0.0))
    m = np.bincount(lp[act], minlength=K)
    out = np.full(Z.shape, np.nan)
    eps = np.finfo(float).eps
    for mm in np.unique(m[m > 0]).tolist():
        ks = np.flatnonzero(m == mm)
        rows = np.flatnonzero(act & (m[lp] == mm))          # grouped by LP, in order
        A = G[rows].reshape(len(ks), mm, nv)
        r = h[rows].reshape(len(ks), mm) - np.einsum("kmv,kv->km", A, Z[ks])
        # minimum-norm least squares, singular values below eps * max(m, nv) * s_max cut
        # (as numpy.linalg.lstsq)
        U, sv, Vt = np.linalg.svd(A, full_matrices=False)
        cut = eps * max(mm, nv) * sv[:, :1]
        inv = np.where(sv > cut, 1.0 / np.where(sv > cut, sv, 1.0), 0.0)
        out[ks] = Z[ks] + np.einsum("kiv,ki->kv", Vt, inv * np.einsum("kmi,km->ki", U, r))
    viol = np.full(K, -np.inf)
    good = np.isfinite(out).all(axis=1)
    np.maximum.at(viol, lp, np.einsum("rv,rv->r", G, np.where(good[lp, None], out[lp], 0.0)) - h)
    out[~good | (viol > feas)] = np.nan
    return out


class Task:
    """One switching edge, one axis, one overlap arc.

    Two optional hooks let a caller pose the same problem on other pieces:
    ``ctx`` a :class:`_Context` of its own (default: the graph's, per axis), and
    ``pair_rows`` a list of alternative row sets ``(G, h)`` on ``(c, y_a, y_b, t)``
    (every ``t`` coefficient >= 0): each block pair is then solved once per
    alternative with its rows added, and the task's optimum is the best of them.
    ``common_only`` is accepted for compatibility: blocks are only ever bounded in
    pairs, so column ranges that only one of the two nodes has cost nothing.
    """

    def __init__(self, key, a, b, s, e, *, ctx=None, pair_rows=None, common_only=False):
        self.key, self.a, self.b, self.s, self.e = key, a, b, s, e
        self.ctx, self.pair_rows = ctx, pair_rows
        self.common_only = common_only
        self.tau = None
        self.best = -np.inf
        self.z = None
        self.num_lps = 0
        self.num_pairs = 0      # block pairs bounded (closed form) in the last round
        self.blocks = 0
        self.rounds = 0
        self.done = False
        self.status = "optimal"   # "optimal_inaccurate" if a solver flagged one of its LPs
        self.G = self.h = self.y = self.polished = None
        self.upper = -np.inf       # dual upper bound of every pair LP solved (nan: no duals)


def _round_pairs(ctx, tasks_idx, A, B, S, E, tau, lb):
    """Enumerate the blocks of tasks ``tasks_idx`` (one context) and bound their pairs.

    Returns a dict of arrays over pairs: ``task``, ``ia``, ``ib`` (block table rows),
    ``boxa``, ``boxb``, ``bound``; and the number of block instances per task.
    """
    node = np.stack([A[tasks_idx], B[tasks_idx]], axis=1).ravel()
    s2, e2 = np.repeat(S[tasks_idx], 2), np.repeat(E[tasks_idx], 2)
    u, key, box = _enumerate(ctx, node, s2, e2, np.repeat(tau[tasks_idx], 2),
                             np.repeat(lb[tasks_idx], 2))
    ids = ctx.blocks(key) if len(u) else np.zeros(0, np.int64)
    ok = ids >= 0
    u, key, box, ids = u[ok], key[ok], box[ok], ids[ok]
    nblk = np.bincount(u // 2, minlength=len(tasks_idx))
    ia, ib = _pairs(u, key[:, 1], key[:, 2])
    task = tasks_idx[u[ia] // 2]
    bound = _pair_bounds(ctx._tab, ids[ia], ids[ib], S[task], E[task]) if len(ia) else \
        np.zeros(0)
    return {"task": task, "ia": ids[ia], "ib": ids[ib], "boxa": box[ia], "boxb": box[ib],
            "bound": bound, "s": S[task], "e": E[task]}, nblk


def solve_tasks(sg, tasks, solver, opts):
    """Optimal switches of many tasks at once (see docs/formulations.md).

    Per round: the blocks of every pending task's radius, and every compatible pair's
    exact value from the closed form; a task whose best pair stays below its radius is
    complete.  Then the pairs that can hold the optimum (largest value first; a pair
    whose value does not exceed the incumbent by more than ``solver_rel * L`` is not
    solved) go to the solver, stacked.  Tasks with ``pair_rows`` are solved in every
    round, branch and bound on the same bounds.
    """
    stack = make_stack(solver, opts)
    tolerance = sg.grasps.tolerance
    poly = sg.polygon
    L = poly.perimeter
    tol = tolerance.length(L)
    slack = tolerance.solver_rel * L
    active = tolerance.active_rel * L
    # no square of half-side > L/4 lies in G (it would meet the diagonal), so tau = L/4
    # covers every switch
    tau_max = 0.25 * L
    tau0 = min(0.5 * float(poly.edge_lengths.min()) * (1 - tolerance.rel), tau_max)
    T = len(tasks)
    ctxs, clist, cidx = {}, [], np.empty(T, np.int64)
    for i, tk in enumerate(tasks):
        ctx = tk.ctx
        if ctx is None:
            axis = tk.key[2]
            ctx = ctxs.get(axis) or ctxs.setdefault(axis, _Context.of_graph(sg, axis))
        if not any(c is ctx for c in clist):
            clist.append(ctx)
        cidx[i] = next(j for j, c in enumerate(clist) if c is ctx)
        tk.tau = tau0
    A = np.array([tk.a for tk in tasks], np.int64)
    B = np.array([tk.b for tk in tasks], np.int64)
    S = np.array([tk.s for tk in tasks], float)
    E = np.array([tk.e for tk in tasks], float)
    # arcs start in [0, L) (periodic: the same squares, c shifted by a multiple of L)
    shift = np.floor(S / L) * L
    S, E = S - shift, E - shift
    tau = np.full(T, tau0)
    lb = np.full(T, -np.inf)
    alt = np.array([bool(tk.pair_rows) for tk in tasks], bool)
    best = np.full(T, -np.inf)
    upper = np.full(T, -np.inf)
    seen = {}                     # task with pair_rows -> codes of the pairs solved
    pending = np.arange(T)
    while len(pending):
        parts = []
        for c in np.unique(cidx[pending]):
            ti = pending[cidx[pending] == c]
            pr, nblk = _round_pairs(clist[c], ti, A, B, S, E, tau, lb)
            pr["ctx"] = np.full(len(pr["task"]), c)
            parts.append(pr)
            for j, nb in zip(ti.tolist(), nblk.tolist()):
                tasks[j].blocks = nb
        P = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        npair = np.bincount(P["task"], minlength=T)
        bmax = np.full(T, -np.inf)
        np.maximum.at(bmax, P["task"], P["bound"])
        for j in pending.tolist():
            tasks[j].rounds += 1
            tasks[j].num_pairs = int(npair[j])
        final = ~alt[pending] & ((bmax[pending] < tau[pending] - tol) | (tau[pending] >= tau_max))
        now = np.zeros(T, bool)
        now[pending[final | alt[pending]]] = True
        sel = np.flatnonzero(now[P["task"]])
        unsolved = _solve_pairs(stack, tasks, clist, P, sel, seen, best, upper, slack, tol)
        # exactness: every pair of squares with t <= tau was enumerated
        nxt = []
        for j in pending.tolist():
            if alt[j]:
                up = upper[j] if upper[j] != upper[j] else max(upper[j], unsolved[j])
                top = best[j] if up != up else max(best[j], up)
                if top < tau[j] - tol or tau[j] >= tau_max:
                    upper[j] = up
                    continue
                tau[j] = min(max(2 * tau[j], 1.5 * best[j]), tau_max)
                lb[j] = best[j]
            elif now[j]:
                if upper[j] == upper[j]:
                    upper[j] = max(upper[j], unsolved[j])
                continue
            else:
                tau[j] = min(max(2 * tau[j], 1.5 * bmax[j]), tau_max)
                lb[j] = bmax[j] - tol        # the best pair's exact value, less rounding
            tasks[j].tau = float(tau[j])
            nxt.append(j)
        pending = np.array(nxt, np.int64)
    for j, tk in enumerate(tasks):
        tk.done = True
        tk.best = float(best[j])
        tk.upper = float(upper[j])
    _polish_tasks([tk for tk in tasks if tk.z is not None], active, tol)
    for j in np.flatnonzero(shift).tolist():       # back to the task's own arc
        tk = tasks[j]
        if tk.z is not None:
            d = shift[j]
            tk.z[0] += d
            tk.h = tk.h + tk.G[:, 0] * d
            if tk.polished is not None:
                tk.polished[0] += d
    return stack


def _polish_tasks(tasks, active, tol):
    """Set ``tk.polished`` of every task from its best LP (:func:`_polish`, batched by
    whether the solver gave duals).
    """
    for with_y in (True, False):
        group = [tk for tk in tasks if (tk.y is not None) == with_y]
        if not group:
            continue
        batch = Batch.from_list([(tk.G, tk.h) for tk in group])
        y = np.concatenate([tk.y for tk in group]) if with_y else None
        out = _polish(batch, np.stack([tk.z for tk in group]), y, active, tol)
        for tk, zz in zip(group, [None] * len(group) if out is None else out):
            tk.polished = None if zz is None or not np.isfinite(zz).all() else zz


def _alt_bounds(pair_rows, boxa, boxb, tol):
    """Upper bounds on ``t`` of pairs (boxes ``boxa``, ``boxb`` (K, 4)) under each
    alternative of ``pair_rows``: (alternatives, K).

    Over the pair's box (``c`` in both column ranges and the arc, ``y_a``, ``y_b`` in
    their rows: every point with ``t >= 0``) a row ``g·z <= h`` gives
    ``t <= (h - least of g·(c, y_a, y_b)) / g_t`` (``g_t > 0``), or no ``t`` at all
    (``g_t = 0`` and the least exceeds ``h``).
    """
    clo = np.maximum(boxa[:, 0], boxb[:, 0])
    chi = np.minimum(boxa[:, 1], boxb[:, 1])
    out = []
    for G, h in pair_rows:
        bound = np.full(len(clo), np.inf)
        for g, hh in zip(np.atleast_2d(np.asarray(G, float)).tolist(),
                         np.atleast_1d(np.asarray(h, float)).tolist()):
            least = ((g[0] * clo if g[0] > 0 else g[0] * chi)
                     + (g[1] * boxa[:, 2] if g[1] > 0 else g[1] * boxa[:, 3])
                     + (g[2] * boxb[:, 2] if g[2] > 0 else g[2] * boxb[:, 3]))
            room = hh + tol - least
            if g[3] > 0:
                bound = np.minimum(bound, room / g[3])
            else:
                bound = np.where(room >= 0, bound, -np.inf)
        out.append(bound)
    return np.stack(out) if out else np.zeros((0, len(clo)))


def _solve_pairs(stack, tasks, clist, P, sel, seen, best, upper, slack, tol):
    """Branch and bound over the pairs ``sel`` of this round, each once per alternative
    of its task (``pair_rows``; one entry per pair without): per task the entry of the
    largest bound first, then in growing batches every entry whose bound exceeds the
    incumbent by more than ``slack``.  An entry's bound is its pair's exact value,
    and, with an alternative, at most that alternative's bound over the pair's box
    (:func:`_alt_bounds`).  Updates ``best``, ``upper`` and the tasks' best LP; returns
    per task the largest bound of the entries not solved.
    """
    task = P["task"][sel]
    nalt = np.array([len(tasks[j].pair_rows) if tasks[j].pair_rows else 1
                     for j in task.tolist()], np.int64)
    ep, alt = _expand(nalt)                        # entry -> position in sel, alternative
    etask = task[ep]
    bound = P["bound"][sel][ep]
    has = np.array([bool(tasks[j].pair_rows) for j in etask.tolist()], bool)
    if has.any():                                  # per alternative: its own box bound
        groups = {}
        for k in np.flatnonzero(has).tolist():
            groups.setdefault(id(tasks[etask[k]].pair_rows), []).append(k)
        for ks in groups.values():
            ks = np.array(ks)
            rows = tasks[etask[ks[0]]].pair_rows
            q = sel[ep[ks]]
            ab = _alt_bounds(rows, P["boxa"][q], P["boxb"][q], tol)
            bound[ks] = np.minimum(bound[ks], ab[alt[ks], np.arange(len(ks))])
    o = np.lexsort((np.arange(len(ep)), -bound, etask))
    ep, alt, etask, bound, has = ep[o], alt[o], etask[o], bound[o], has[o]
    done = np.zeros(len(ep), bool)
    code = [(int(a_), int(b_), int(m)) for a_, b_, m in
            zip(P["ia"][sel][ep], P["ib"][sel][ep], alt)] if has.any() else None
    for j in np.unique(etask[has]).tolist():
        if j in seen:
            m = np.flatnonzero(etask == j)
            done[m] = [code[k] in seen[j] for k in m.tolist()]
    take_n, phase = 1, 0
    while True:
        thr = np.where(best == -np.inf, 0.0, np.maximum(best, 0.0) + slack)
        cand = np.flatnonzero(~done & (bound > thr[etask]))
        if not len(cand):
            break
        ct = etask[cand]
        first = np.searchsorted(ct, ct)          # cand is grouped by task
        take = cand[np.arange(len(cand)) - first < take_n]
        done[take] = True
        _solve_batch_of_pairs(stack, tasks, clist, P, sel[ep[take]], alt[take], best, upper)
        for k in take[has[take]].tolist():
            seen.setdefault(int(etask[k]), set()).add(code[k])
        phase += 1
        take_n = 1 if phase == 1 else 2 * take_n          # 1, 1, 2, 4, ... entries per task
    unsolved = np.full(len(tasks), -np.inf)
    rest = ~done
    np.maximum.at(unsolved, etask[rest], bound[rest])
    return unsolved


def _solve_batch_of_pairs(stack, tasks, clist, P, idx, alt, best, upper):
    """Solve the pairs ``idx``, each with alternative ``alt`` of its task's ``pair_rows``
    (none without), stacked; update the tasks.
    """
    lp_pair = np.asarray(idx, np.int64)
    extra = []
    for j, m in zip(P["task"][lp_pair].tolist(), np.asarray(alt).tolist()):
        x = tasks[j].pair_rows[m] if tasks[j].pair_rows else None
        extra.append(None if x is None else (np.atleast_2d(np.asarray(x[0], float)),
                                             np.atleast_1d(np.asarray(x[1], float))))
    parts, order = [], []
    for c in np.unique(P["ctx"][lp_pair]):
        m = np.flatnonzero(P["ctx"][lp_pair] == c)
        q = lp_pair[m]
        parts.append(_pair_lps(clist[c]._tab, P["ia"][q], P["ib"][q], P["boxa"][q], P["boxb"][q],
                               P["s"][q], P["e"][q],
                               [extra[k] for k in m.tolist()], clist[c].tol))
        order.append(m)
    batch = _concat(parts)
    order = np.concatenate(order)
    Z = stack.solve_batch(batch)
    y, st, U = stack.duals, stack.statuses, stack.bounds
    lt = P["task"][lp_pair[order]]
    tv = Z[:, -1]
    cnt = np.bincount(lt, minlength=len(tasks))
    nan = np.zeros(len(tasks), bool)
    nan[lt[np.isnan(U)]] = True
    np.maximum.at(upper, lt, np.where(np.isnan(U), -np.inf, U))
    upper[nan] = np.nan
    flagged = {int(j): s_ for j, s_ in zip(lt.tolist(), st.tolist()) if s_ != "optimal"}
    # per task the first LP of the largest t (as solved in order), if it beats the incumbent
    o = np.lexsort((np.arange(len(lt)), -tv, lt))
    win = o[np.r_[True, lt[o][1:] != lt[o][:-1]]]
    for k in win[tv[win] > best[lt[win]]].tolist():
        j = int(lt[k])
        tk = tasks[j]
        best[j] = tv[k]
        r0, r1 = batch.off[k], batch.off[k + 1]
        tk.z = Z[k].copy()
        tk.G, tk.h = batch.G[r0:r1].copy(), batch.h[r0:r1].copy()
        tk.y = None if y is None else y[r0:r1].copy()
    for j in np.flatnonzero(cnt).tolist():
        tasks[j].num_lps += int(cnt[j])
    for j, s_ in flagged.items():
        tasks[j].status = s_
