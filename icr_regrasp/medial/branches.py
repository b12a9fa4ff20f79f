"""Voronoi edges as linear branches over a coordinate: their values and upper envelope.

Along a line ``axis = c`` of a node, each Voronoi edge is a *branch*: size and the
other coordinate are linear in ``c`` over the edge's ``c``-interval
(:meth:`~icr_regrasp.medial.diagram.VoronoiDiagram.branches` gives the rows
``(c0, c1, s0, s1, x0, x1)``).  These two functions evaluate such rows; the
diagram's line queries and the switch search
(:func:`icr_regrasp.margins.voronoi_switch`) are built on them.
"""

from __future__ import annotations

import numpy as np

from ..core.tolerance import NEAR

__all__ = ["branch_values", "envelope_at"]

_CHUNK = 1 << 21          # elements per vectorised block (bounds temporary memory)


def branch_values(rows, c):
    """Value and other coordinate of branch rows at ``c`` (broadcasting, clipped)."""
    c0, c1 = rows[..., 0], rows[..., 1]
    span = c1 - c0
    num = np.subtract(c, c0)
    lam = np.zeros(np.broadcast_shapes(num.shape, span.shape))
    np.divide(num, span, out=lam, where=span > 0)
    np.maximum(lam, 0.0, out=lam)
    np.minimum(lam, 1.0, out=lam)
    return (rows[..., 2] + lam * (rows[..., 3] - rows[..., 2]),
            rows[..., 4] + lam * (rows[..., 5] - rows[..., 4]))


def envelope_at(rows, c, eps, *, split=None):
    """Upper envelope of the branches at points ``c``: (value, other).

    A branch counts at ``c`` when ``c`` is within ``eps`` of its interval (it
    is then evaluated at its nearer end: a point within ``eps`` of the line,
    whose size differs by at most ``eps`` — size is 1-Lipschitz).  With
    ``split=k`` the envelopes of ``rows[:k]`` and ``rows[k:]`` are returned
    (``(value, other, value, other)``), computed in one pass.
    """
    if split is not None:
        k = int(split)
        if k == 0 or k == len(rows):
            return (*envelope_at(rows[:k], c, eps), *envelope_at(rows[k:], c, eps))
        c = np.asarray(c, float)
        # rows that count at no point are -inf everywhere: leaving them out changes no
        # maximum nor which row attains it first (a superset is kept: slack 2 eps)
        cs = np.sort(c)
        hit = (np.searchsorted(cs, rows[:, 1] + NEAR * eps, side="right")
               > np.searchsorted(cs, rows[:, 0] - NEAR * eps, side="left"))
        if not hit.all():
            ka, kb = hit[:k], hit[k:]
            if not ka.any() or not kb.any():
                return (*envelope_at(rows[:k][ka], c, eps), *envelope_at(rows[k:][kb], c, eps))
            rows, k = rows[hit], int(ka.sum())
        out = [np.zeros(len(c)), np.full(len(c), np.nan), np.zeros(len(c)),
               np.full(len(c), np.nan)]
        step = max(1, _CHUNK // len(rows))
        for s in range(0, len(c), step):
            v, lam = _branch_matrix(rows, c[s:s + step, None], eps)
            r = np.arange(v.shape[0])
            for t, sl in ((0, slice(0, k)), (2, slice(k, None))):
                j = np.argmax(v[:, sl], axis=1)
                best = v[:, sl][r, j]
                ok = best > 0
                rw = rows[sl]
                out[t][s:s + step] = np.where(ok, best, 0.0)
                out[t + 1][s:s + step] = np.where(
                    ok, rw[j, 4] + lam[:, sl][r, j] * (rw[j, 5] - rw[j, 4]), np.nan)
        return tuple(out)
    c = np.asarray(c, float)
    val = np.zeros(len(c))
    oth = np.full(len(c), np.nan)
    if len(rows) == 0 or len(c) == 0:
        return val, oth
    step = max(1, _CHUNK // len(rows))
    c0, c1, s0, s1, x0, x1 = rows.T
    span = c1 - c0
    pos = span > 0
    ds, dx = s1 - s0, x1 - x0
    for s in range(0, len(c), step):
        cc = c[s:s + step, None]
        inside = (c0 <= cc + eps) & (cc - eps <= c1)
        # branch_values, the other coordinate only where the value is largest
        num = cc - c0
        lam = np.zeros(num.shape)
        np.divide(num, span, out=lam, where=pos)
        np.maximum(lam, 0.0, out=lam)
        np.minimum(lam, 1.0, out=lam)
        v = s0 + lam * ds
        v[~inside] = -np.inf
        j = np.argmax(v, axis=1)
        r = np.arange(len(cc))
        best = v[r, j]
        ok = best > 0
        val[s:s + step] = np.where(ok, best, 0.0)
        oth[s:s + step] = np.where(ok, x0[j] + lam[r, j] * dx[j], np.nan)
    return val, oth


def _branch_matrix(rows, cc, eps):
    """Values of every branch at points ``cc`` (column), ``-inf`` where a branch does not
    count (:func:`envelope_at`), and the interpolation parameters.
    """
    c0, c1 = rows[:, 0], rows[:, 1]
    span = c1 - c0
    num = cc - c0
    lam = np.zeros(num.shape)
    np.divide(num, span, out=lam, where=span > 0)
    np.clip(lam, 0.0, 1.0, out=lam)
    v = np.multiply(lam, rows[:, 3] - rows[:, 2])
    v += rows[:, 2]
    out = c0 > cc + eps
    out |= cc - eps > c1
    np.copyto(v, -np.inf, where=out)
    return v, lam
