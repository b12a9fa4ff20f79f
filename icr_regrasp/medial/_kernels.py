"""The numerical kernels of the construction: facets, crease clipping, covers, merging.

Internal to :mod:`icr_regrasp.medial` (called by :mod:`._construct`); every kernel is
row-wise over its candidates, so the diagrams of nodes built together are those of
each node built alone, bit for bit.
"""

from __future__ import annotations

import numpy as np

from ..geometry.linf import segment_facets

__all__ = ["facets", "creases", "cell_bits", "unique_rows", "last_min", "last_max"]

_CELLS = 16               # boxes per piece in the cover that prunes sites and facet pairs


def facets(rep):
    """Facet normals (F, 6, 2), offsets (F, 6) and a mask of non-duplicate facets."""
    nrm, h = segment_facets(rep)
    F = len(nrm)
    ok = np.ones((F, 6), bool)
    for k in (4, 5):   # m_e of an axis-parallel segment repeats an axis facet (exactly)
        ok[:, k] = ~np.any(np.all(nrm[:, k:k + 1, :] == nrm[:, :4, :], axis=-1), axis=1)
    return nrm, h, ok


def creases(i, j, mi, mj, qp, qf, lbq, nrm, h, smin, smax, PA, PB, cen, diam, start, size,  # noqa: PLR0913, PLR0915, PLR0917  # the arrays are the data
             vtol, cone_a, cone_b, low):
    """Voronoi edge pieces on the creases ``l_{f_i, mi} = l_{f_j, mj}`` (vectorised)."""
    fi, fj, p = qf[i], qf[j], qp[i]
    fim, fjm = 6 * fi + mi, 6 * fj + mj               # rows of the (F * 6, ...) flat views
    nrm_f, h_f = nrm.reshape(-1, 2), h.reshape(-1)
    npl, hp = nrm_f[fim], h_f[fim]
    nq, hq = nrm_f[fjm], h_f[fjm]
    g = npl - nq
    gn = np.linalg.norm(g, axis=1)
    # planes that differ by less than vtol over the piece: no crease there
    ok = gn * diam[p] > vtol
    if not ok.any():
        return None
    sel = np.flatnonzero(ok)
    i, j, fim, fjm, fi, fj, p = i[sel], j[sel], fim[sel], fjm[sel], fi[sel], fj[sel], p[sel]
    npl, hp, g, gn = npl[sel], hp[sel], g[sel], gn[sel]
    d = np.stack([-g[:, 1], g[:, 0]], axis=1) / gn[:, None]
    v0 = g * ((hp - hq[sel]) / gn ** 2)[:, None]
    v0 = v0 + np.einsum("cx,cx->c", cen[p] - v0, d)[:, None] * d      # foot of the centroid
    # constraints: inside the piece; facet mi active for f_i, mj for f_j
    athr = vtol / diam[p]
    # the three blocks of rows clipped one after the other, each on the candidates still
    # alive (the interval is the intersection: it only shrinks, so a candidate whose
    # interval is already no longer than vtol, or empty, or NaN, is dropped at once)
    sel = np.arange(len(p))
    t_lo = np.full(len(p), -np.inf)
    t_hi = np.full(len(p), np.inf)
    for blk in range(3):
        if blk == 0:
            A_, B_ = cone_a.reshape(-1, 5, 2)[fim], cone_b.reshape(-1, 5)[fim]
        elif blk == 1:
            A_, B_ = cone_a.reshape(-1, 5, 2)[fjm], cone_b.reshape(-1, 5)[fjm]
        else:
            A_, B_ = PA[p], PB[p]
        lo_, hi_ = _clip_line(A_, B_, v0, d, vtol, athr)
        t_lo, t_hi = np.maximum(t_lo, lo_), np.minimum(t_hi, hi_)
        with np.errstate(invalid="ignore"):       # inf - inf: a "bad" (empty) interval
            go = t_hi - t_lo > vtol
        if blk == 2:
            # a piece thinner than vtol / athr across the line leaves every constraint
            # "parallel": the interval is unbounded or empty, and no edge of length > vtol
            # lies there
            go &= np.isfinite(t_lo) & np.isfinite(t_hi)
        if not go.all():
            k = np.flatnonzero(go)
            if not len(k):
                return None
            sel, t_lo, t_hi, v0, d, athr = sel[k], t_lo[k], t_hi[k], v0[k], d[k], athr[k]
            fi, fj, fim, fjm, p = fi[k], fj[k], fim[k], fjm[k], p[k]
    i, j = i[sel], j[sel]
    npl, hp = npl[sel], hp[sel]
    C = len(sel)
    # subtract the open intervals where another site of the piece is strictly smaller;
    # a site whose distance bound on the segment exceeds the crease's top cannot be
    pa = v0 + t_lo[:, None] * d
    pb = v0 + t_hi[:, None] * d
    top = np.maximum(np.einsum("cx,cx->c", npl, pa), np.einsum("cx,cx->c", npl, pb)) - hp
    args = (pa, pb, top, fi, fj, npl, hp, v0, d, athr, t_lo, t_hi, qf, lbq, nrm, h, smin, smax,
            vtol)
    # first against the piece's few lowest sites: a candidate covered by one of their
    # intervals has no gap left (whatever the other intervals), so it is dropped before
    # the full pass
    K = low.shape[1]
    cc = np.repeat(np.arange(C), K)
    gq = low[p].ravel()
    cc, lo, hi = _removed(cc[gq >= 0], gq[gq >= 0], *args)
    covered = (lo == t_lo[cc]) & (hi == t_hi[cc])
    if covered.any():
        k = np.flatnonzero(np.bincount(cc[covered], minlength=C) == 0)
        if not len(k):
            return None
        i, j, fi, fj, p, athr = i[k], j[k], fi[k], fj[k], p[k], athr[k]
        npl, hp, v0, d, t_lo, t_hi = npl[k], hp[k], v0[k], d[k], t_lo[k], t_hi[k]
        pa, pb, top = pa[k], pb[k], top[k]
        C = len(k)
        args = (pa, pb, top, fi, fj, npl, hp, v0, d, athr, t_lo, t_hi, qf, lbq, nrm, h, smin,
                smax, vtol)
    cc = np.repeat(np.arange(C), size[p])
    gq = start[p][cc] + (np.arange(len(cc)) - np.repeat(np.cumsum(size[p]) - size[p], size[p]))
    cc, lo, hi = _removed(cc, gq, *args)
    # per candidate: the removed intervals sorted, the running max of their ends, the gaps
    cnt = np.bincount(cc, minlength=C)
    kmax = int(cnt.max()) if C else 0
    order = np.lexsort((lo, cc))
    cc, lo, hi = cc[order], lo[order], hi[order]
    slot = np.arange(len(cc)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    LO = np.full((C, kmax), np.inf)
    HI = np.full((C, kmax), -np.inf)
    LO[cc, slot] = lo
    HI[cc, slot] = hi
    HI = np.maximum.accumulate(HI, axis=1) if kmax else HI
    gs = np.concatenate([t_lo[:, None], np.maximum(HI, t_lo[:, None])], axis=1)   # (C, k+1)
    ge = np.concatenate([LO, t_hi[:, None]], axis=1)
    keep = np.isfinite(ge)                      # a gap ends at a real interval or at t_hi
    ge = np.minimum(ge, t_hi[:, None])
    keep &= ge - gs > vtol
    rr, kk = np.nonzero(keep)
    ta, tb = gs[rr, kk], ge[rr, kk]
    pa = v0[rr] + ta[:, None] * d[rr]
    pb = v0[rr] + tb[:, None] * d[rr]
    E = np.stack([pa, pb], axis=1)
    sz = np.stack([np.einsum("cx,cx->c", npl[rr], pa) - hp[rr],
                   np.einsum("cx,cx->c", npl[rr], pb) - hp[rr]], axis=1)
    return E, sz, np.stack([fi[rr], fj[rr]], axis=1), p[rr]


def cell_bits(qp, qf, nrm, h, bmin, bmax, fmask, tol, n):  # noqa: PLR0913, PLR0917  # the arrays are the data
    """Which boxes of a cover of its piece each row (piece, site) and each of its facets is
    near the envelope in, as bit masks: ``(near (Q,), facets (Q, 6))``, ints.

    The bounding box of piece ``p`` is cut into ``_CELLS`` boxes of L∞ radius ``r_p``
    around centres ``s``.  Every ``f`` and every facet plane is 1-Lipschitz in L∞
    (``‖m‖₁ = 1``), and so is the envelope ``env = min_f f`` of the piece's rows (the
    sites left out exceed it in the piece).  Where site ``f`` is minimal, at ``v`` in
    box ``s``: ``f(s) ≤ env(s) + 2 r``; where its facet ``m`` is active there too:
    ``l_m(s) ≥ f(s) − 2 r``.  A Voronoi edge point of sites ``i, j`` with facets
    ``mi, mj`` passes both tests for both sites in the same box; a point of the crease
    where ``i`` is not minimal is removed by the site minimal there, which passes the
    first test.  Bounds, not samples: the filter is exact.
    """
    Q = len(qp)
    if Q == 0:
        return np.zeros(0, np.int64), np.zeros((0, 6), np.int64)
    w = bmax - bmin
    K = _CELLS
    # about square boxes: kx * ky <= K, kx / ky near the box's aspect
    with np.errstate(divide="ignore", invalid="ignore"):
        asp = np.where(w[:, 1] > 0, w[:, 0] / w[:, 1], float(K))
    kx = np.clip(np.round(np.sqrt(K * asp)), 1, K).astype(np.int64)
    ky = np.maximum(1, K // kx)
    r = np.maximum(w[:, 0] / (2 * kx), w[:, 1] / (2 * ky))
    c = np.arange(K)[None, :]
    used = c < (kx * ky)[:, None]                   # unused slots repeat box 0
    cx = np.where(used, c % kx[:, None], 0)
    cy = np.where(used, c // kx[:, None], 0)
    S = np.stack([bmin[:, :1] + (cx + 0.5) * (w[:, :1] / kx[:, None]),
                  bmin[:, 1:] + (cy + 0.5) * (w[:, 1:] / ky[:, None])], axis=-1)   # (n, K, 2)
    lc = np.einsum("qmx,qcx->qmc", nrm[qf], S[qp]) - h[qf][:, :, None]         # (Q, 6, K)
    fq = np.maximum(lc.max(1), 0.0)                                          # (Q, K)
    env = np.full((n, K), np.inf)
    np.minimum.at(env, qp, fq)
    slack = (2.0 * r)[qp][:, None] + tol
    near = fq <= env[qp] + slack                                             # (Q, K)
    act = near[:, None, :] & (lc >= fq[:, None, :] - slack[:, :, None]) & fmask[:, :, None]
    bits = np.left_shift(np.int64(1), np.arange(K, dtype=np.int64))
    return near @ bits, act @ bits


def unique_rows(key, group=None):
    """``np.unique(key, axis=0, return_index=True, return_inverse=True)[1:]`` for (n, 2) ints,
    within each ``group`` (sorted ints; the inverse numbers the rows of all groups in turn).

    The same lexicographic order and the first occurrence of each row (a stable sort),
    without the structured view.
    """
    if group is None:
        group = np.zeros(len(key), np.int64)
    o = np.lexsort((key[:, 1], key[:, 0], group))
    ks = key[o]
    gs = group[o]
    new = np.empty(len(o), bool)
    new[:1] = True
    np.not_equal(ks[1:, 0], ks[:-1, 0], out=new[1:])
    new[1:] |= ks[1:, 1] != ks[:-1, 1]
    new[1:] |= gs[1:] != gs[:-1]
    inv = np.empty(len(o), np.intp)
    inv[o] = np.cumsum(new) - 1
    return o[new], inv


def last_min(x):
    """``x.min(-1)`` for a short last axis (one pass per column: faster, the same values)."""
    out = x[..., 0].copy()
    for k in range(1, x.shape[-1]):
        np.minimum(out, x[..., k], out=out)
    return out


def last_max(x):
    """``x.max(-1)`` for a short last axis (see :func:`last_min`)."""
    out = x[..., 0].copy()
    for k in range(1, x.shape[-1]):
        np.maximum(out, x[..., k], out=out)
    return out


def _clip_line(A, B, v0, d, vtol, athr):
    """Interval ``[t_lo, t_hi]`` of ``v0 + t d`` with ``A x <= B`` (rows padded with 0).

    A constraint that changes by less than ``vtol`` over the piece
    (``|alpha| <= athr``) is parallel to the line: it holds if it holds within
    ``vtol`` (so a crease on the piece's side is kept).
    """
    # one constraint at a time over all the lines (the constraints are few: reductions
    # along a short axis cost more than these passes)
    t_lo = np.full(len(d), -np.inf)
    t_hi = np.full(len(d), np.inf)
    bad = np.zeros(len(d), bool)
    dx, dy, vx, vy = d[:, 0], d[:, 1], v0[:, 0], v0[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(A.shape[1]):
            ax, ay = A[:, k, 0], A[:, k, 1]
            alpha = ax * dx + ay * dy
            beta = B[:, k] - (ax * vx + ay * vy)
            # the slack only decides lines along a constraint (a crease on the piece's side)
            bad |= (np.abs(alpha) <= athr) & (beta < -vtol)
            r = beta / alpha              # used only where the row is not parallel
            np.minimum(t_hi, np.where(alpha > athr, r, np.inf), out=t_hi)
            np.maximum(t_lo, np.where(alpha < -athr, r, -np.inf), out=t_lo)
    t_lo[bad] = np.inf
    return t_lo, t_hi


def _removed(cc, gq, pa, pb, top, fi, fj, npl, hp, v0, d, athr, t_lo, t_hi, qf, lbq, nrm, h,  # noqa: PLR0913, PLR0917  # the arrays are the data
             smin, smax, vtol):
    """The open intervals ``(lo, hi)`` of the crease segments ``cc`` where the site of row ``gq``
    is strictly smaller (the non-empty ones, in the order of the pairs).
    """
    gf = qf[gq]
    # the L∞ gap between the segment's box and the site's (one coordinate at a time)
    lo_box, hi_box = np.minimum(pa, pb), np.maximum(pa, pb)
    gap = np.zeros(len(cc))
    for x in (0, 1):
        np.maximum(gap, smin[gf, x] - hi_box[cc, x], out=gap)
        np.maximum(gap, lo_box[cc, x] - smax[gf, x], out=gap)
    near = (np.maximum(gap, lbq[gq]) < top[cc] + vtol) & (gf != fi[cc]) & (gf != fj[cc])
    cc, gf = cc[near], gf[near]
    # want alpha t < beta for every facet of the site (one facet at a time: few of them)
    nx, ny, hh = npl[cc, 0], npl[cc, 1], hp[cc]
    dx, dy, vx, vy = d[cc, 0], d[cc, 1], v0[cc, 0], v0[cc, 1]
    th = athr[cc]
    never = np.zeros(len(cc), bool)
    lo, hi = t_lo[cc], t_hi[cc]
    with np.errstate(divide="ignore", invalid="ignore"):
        for m in range(6):
            ex, ey = nrm[gf, m, 0] - nx, nrm[gf, m, 1] - ny
            alpha = ex * dx + ey * dy
            beta = (h[gf, m] - hh) - (ex * vx + ey * vy)
            never |= (np.abs(alpha) <= th) & (beta <= vtol)
            r = beta / alpha              # used only where the row is not parallel
            np.minimum(hi, np.where(alpha > th, r, np.inf), out=hi)
            np.maximum(lo, np.where(alpha < -th, r, -np.inf), out=lo)
    live = ~never & (lo < hi)
    return cc[live], lo[live], hi[live]
