"""Block tables: the rows of each block's LP and the closed form of its value.

A block ``(node, i0, i1, j0, j1)`` is a rectangle of grid cells of one node.  Its
cells' force-closure rows, written on ``(x, y, t)``, fold into four bounds and a
few mixed rows; for fixed ``x`` the best ``t`` is the lowest crossing of a rising
and a falling line in ``y``, and each crossing is a line in ``x``.  A
:class:`BlockTable` keeps both, so that the exact value of every pair LP
(:func:`pair_bounds`) is known before any solver call (docs/formulations.md,
*Closed form*).
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InternalError

__all__ = ["BlockTable", "block_rows", "block_table", "envelope", "pair_bounds"]

_BIG = 1e6       # a vacuous line t <= _BIG * L + beta * c pads the line tables
_BOUND = np.array([[-1.0, 0, 1], [1, 0, 1], [0, -1, 1], [0, 1, 1]])   # a block's four bound rows


class BlockTable:
    """Per block: canonical rows of its LP and the lines of its value as a function of x.

    Rows on (x, y, t): ``x - t >= lx``, ``x + t <= rx``, ``y - t >= ly``, ``y + t <= ry``
    and the mixed rows ``gx x + gy y + t <= h`` (flat, ``moff`` offsets); lines
    ``t <= alpha + beta x`` with ``beta >= 0`` (``inc``) and ``beta < 0`` (``dec``),
    padded with vacuous lines.

    Attributes
    ----------
    ok : ndarray of bool, shape (K,)
        Whether the block admits a square at all.
    lx, rx, ly, ry : ndarray, shape (K,)
        The four bounds.
    moff, mg, mh : ndarray
        The mixed rows: block ``k``'s are ``mg[moff[k]:moff[k + 1]]`` (``gx, gy``) and
        the same slice of ``mh``.
    inc, dec : ndarray, shape (K, W, 2)
        The rising and the falling lines ``(alpha, beta)``.
    top : ndarray, shape (K,)
        The block's own lowest crossing: its value without the arc.
    size : int
        The number of blocks ``K``.
    """

    def __init__(self, ok, lx, rx, ly, ry,  # noqa: PLR0913, PLR0917  # the arrays are the data
                 moff, mg, mh, inc, dec, pad, top=None):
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
        return BlockTable(np.r_[self.ok, other.ok], np.r_[self.lx, other.lx],
                          np.r_[self.rx, other.rx], np.r_[self.ly, other.ly],
                          np.r_[self.ry, other.ry],
                          np.r_[self.moff[:-1], other.moff + self.moff[-1]],
                          np.concatenate([self.mg, other.mg]), np.r_[self.mh, other.mh],
                          cat_lines(self.inc, other.inc, (self.pad, 1.0)),
                          cat_lines(self.dec, other.dec, (self.pad, -1.0)), self.pad,
                          np.r_[self.top, other.top])


def block_table(ctx, keys):
    """The block table (:class:`BlockTable`) of blocks ``keys`` (K, 5).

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
    kb, ka, kbeta = _lower_lines(P, N, npos, nneg, lx, rx)
    o = np.argsort(kb, kind="stable")
    inc, dec = _split_lines(nb, kb[o], ka[o], kbeta[o], pad)
    return BlockTable(~bad, lx, rx, ly, ry, moff, mg, mh, inc, dec, pad)


def _lower_lines(P, N, npos, nneg, lx, rx):
    """``(block, alpha, beta)`` of the lines ``t <= alpha + beta x`` on each block's lower
    envelope over ``[lx, rx]``: the crossings of its rising lines ``P`` (``npos`` of them)
    and falling lines ``N`` (``nneg``), and the two x bounds.
    """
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
            keep = envelope(alpha, beta, lx[bl], rx[bl])
            keep[:, -2:] = True
            r, c = np.nonzero(keep)
            kb.append(bl[r])
            ka.append(alpha[r, c])
            kbeta.append(beta[r, c])
    return (np.concatenate(x) for x in (kb, ka, kbeta))


def block_rows(ctx, keys):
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


def pair_bounds(tab, ia, ib, s, e):
    """The exact value of each pair LP (blocks ``ia``, ``ib`` of table ``tab``, arc
    [s, e]) from the lines of both blocks: max over x in [s, e] of their lower envelope
    (the crossings within one block are the block's own, :attr:`BlockTable.top`).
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


def envelope(alpha, beta, lo, hi):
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
    inner = (i0[b] != IX) & (i1[b] != IX) & (j0[b] != IY) & (j1[b] != IY)
    bad |= np.bincount(b[inner & (count > 0) & ~ctx.inner_ok[p]], minlength=len(K)) > 0
    b, IX, IY, p = b[~inner], IX[~inner], IY[~inner], p[~inner]
    X0, X1 = ctx.X(IX)[:, None], ctx.X(IX + 1)[:, None]
    Y0, Y1 = ctx.X(IY)[:, None], ctx.X(IY + 1)[:, None]
    sx, sy = (IX // n)[:, None] * L, (IY // n)[:, None] * L
    first_x, last_x = (i0[b] == IX)[:, None], (i1[b] == IX)[:, None]
    first_y, last_y = (j0[b] == IY)[:, None], (j1[b] == IY)[:, None]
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


def _pad_lines(A, w, pad):
    if A.shape[1] == w:
        return A
    out = np.empty((A.shape[0], w, 2))
    out[:, :A.shape[1]] = A
    out[:, A.shape[1]:, 0], out[:, A.shape[1]:, 1] = pad
    return out
