"""The pair LPs of the LP method, stacked: rows, floors and boxes on ``(c, y_a, y_b, t)``.

One LP per compatible block pair (:func:`pair_lps`), several of them in one
:class:`~icr_regrasp.margins.backends.Batch` (:func:`concat_batches`); a task's
alternative row sets bound each pair before it is solved
(:func:`alternative_bounds`).
"""

from __future__ import annotations

import numpy as np

from .backends import Batch
from .ragged import expand

__all__ = ["alternative_bounds", "concat_batches", "pair_lps"]

# the eight fixed rows of a pair LP on (c, y_a, y_b, t): the shared x bounds, the y bounds of
# each block, the arc
_FIXED = np.array([[-1.0, 0, 0, 1], [1, 0, 0, 1], [0, -1, 0, 1], [0, 1, 0, 1],
                   [0, 0, -1, 1], [0, 0, 1, 1], [-1, 0, 0, 0], [1, 0, 0, 0]])


def pair_lps(tab, ia, ib, boxa, boxb,  # noqa: PLR0913, PLR0917  # the arrays are the data
             s, e, extra, tol):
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
        g, j = expand(m)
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


def concat_batches(batches):
    """One :class:`~.backends.Batch` of several."""
    if len(batches) == 1:
        return batches[0]
    shift = np.cumsum([0] + [len(b.h) for b in batches[:-1]])
    return Batch(np.concatenate([b.G for b in batches]), np.concatenate([b.h for b in batches]),
                 np.concatenate([b.off[:-1] + d for b, d in zip(batches, shift)]
                                + [[shift[-1] + len(batches[-1].h)]]),
                 np.concatenate([b.lo for b in batches]), np.concatenate([b.hi for b in batches]))


def alternative_bounds(pair_rows, boxa, boxb, tol):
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
            bound = np.minimum(bound, room / g[3]) if g[3] > 0 else np.where(room >= 0, bound, -np.inf)
        out.append(bound)
    return np.stack(out) if out else np.zeros((0, len(clo)))
