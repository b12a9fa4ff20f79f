"""Polishing solved LPs: each point moved onto its active rows (the exact vertex where they fix one).

Whether a polished point is kept is decided later by the exact size of its
squares (:func:`~icr_regrasp.margins.result.certify`).
"""

from __future__ import annotations

import numpy as np

from .backends import Batch

__all__ = ["polish_tasks", "polish_vertices"]


def polish_tasks(tasks, active, tol):
    """Set ``tk.polished`` of every task from its best LP (:func:`polish_vertices`, batched by
    whether the solver gave duals).
    """
    for with_y in (True, False):
        group = [tk for tk in tasks if (tk.y is not None) == with_y]
        if not group:
            continue
        batch = Batch.from_list([(tk.G, tk.h) for tk in group])
        y = np.concatenate([tk.y for tk in group]) if with_y else None
        out = polish_vertices(batch, np.stack([tk.z for tk in group]), y, active, tol)
        for tk, zz in zip(group, [None] * len(group) if out is None else out):
            tk.polished = None if zz is None or not np.isfinite(zz).all() else zz


def polish_vertices(batch, Z, y, active, feas):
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
