"""The Voronoi switch search's kernels shared by the one-edge, batched and hand searches.

The diagram the search reads (:func:`search_diagram`), and the best pair of Voronoi
branches of two nodes along the shared coordinate (:func:`best_pair`; the five rules of
Section VIII-B, with a dense pass for edges with many branch pairs).
"""

from __future__ import annotations

import numpy as np

from ..medial.branches import branch_values, envelope_at
from ..medial.voronoi import voronoi_restricted

__all__ = ["AXIS_INDEX", "CHUNK", "TOP", "search_diagram", "unique", "pair_points", "best_pair",
           "dense_pairs"]

AXIS_INDEX = {"u": 0, "w": 1}
CHUNK = 1 << 21          # elements per vectorised block (bounds temporary memory)
TOP = 32                 # the branches of each node whose ends seed the incumbent


def search_diagram(sg, v, need):
    """The diagram of node ``v`` the search reads: one holding the pieces ``need[v]``
    (restricted, if :func:`prebuild` built it so), else the full one.
    """
    return voronoi_restricted(sg, v, None if need is None else need.get(int(v)))


def unique(x):
    """``np.unique`` of a 1-d float array without NaN (sorted, first of equal values)."""
    x = np.sort(x)
    keep = np.empty(len(x), bool)
    keep[:1] = True
    np.not_equal(x[1:], x[:-1], out=keep[1:])
    return x[keep]


def pair_points(Ar, Br, lo, hi):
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


def best_pair(ra, rb, L, eps):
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
    top = TOP
    pts = []
    for rows in (ra, rb):
        mx = np.maximum(rows[:, 2], rows[:, 3])
        sel = np.argsort(-mx)[:top]
        pts.append(rows[sel, 0])
        pts.append(rows[sel, 1])
    pts = unique(np.concatenate(pts))
    va, xa, vb, xb = envelope_at(np.concatenate([ra, rb]), pts, eps, split=len(ra))
    m = np.minimum(va, vb)
    i0 = int(np.argmax(m))
    best = (float(m[i0]), float(pts[i0]), float(xa[i0]), float(xb[i0]))
    # only pairs whose peaks both beat the incumbent can improve it
    ia = np.flatnonzero(np.maximum(ra[:, 2], ra[:, 3]) > best[0])
    ib = np.flatnonzero(np.maximum(rb[:, 2], rb[:, 3]) > best[0])
    npairs = 0
    if len(ia) and len(ib):
        best, npairs = dense_pairs(ra[ia], rb[ib], eps, best)
    return best[0], best[1], best[2], best[3], npairs


def dense_pairs(A, B, eps, best):
    """The five rules over every pair of branch rows of ``A`` × ``B`` (``A``-major), in
    bounded chunks: ``best = (value, c, x_a, x_b)`` improved where a pair beats it strictly.

    Returns ``(best, pairs_evaluated)``.
    """
    npairs = 0
    step = max(1, CHUNK // (8 * len(B)))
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
        cand, va_, xa_, vb_, xb_ = pair_points(Ar, Br, lo, hi)
        mm = np.minimum(va_, vb_)
        flat = int(np.argmax(mm))
        r, q = divmod(flat, 3)
        if mm[r, q] > best[0]:
            best = (float(mm[r, q]), float(cand[r, q]), float(xa_[r, q]), float(xb_[r, q]))
    return best, npairs
