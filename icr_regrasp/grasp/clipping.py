"""Convex polygons in padded arrays: clipped by half-planes, de-duplicated, measured (vectorised).

A batch of ``B`` convex polygons is an array ``(B, M, 2)`` of counter-clockwise
vertices padded with NaN, with the vertex counts ``(B,)``.  Written by hand
because no library clips millions of tiny polygons by half-planes in one call
(Sutherland–Hodgman on the padded arrays).
"""

from __future__ import annotations

import numpy as np

__all__ = ["clip", "dedupe", "shoelace", "perimeters"]


def clip(poly, cnt, a, c, *, width=None):
    """Clip convex polygons (B, M, 2) by half-planes ``a·x + c >= 0`` (vectorised S–H).

    Returns ``(out, counts)``.  ``out`` has ``width`` columns (default: ``M``, or one
    more when a piece gains a vertex); :func:`~icr_regrasp.grasp.pieces.grasp_set`'s pieces
    use ``M + 1`` up to 8 (a clipped rectangle never needs more).
    """
    B, M, _ = poly.shape
    k = np.arange(M)
    valid = k[None, :] < cnt[:, None]
    f = np.einsum("bmk,bk->bm", np.nan_to_num(poly), a) + c[:, None]
    nxt = (k[None, :] + 1) % np.maximum(cnt, 1)[:, None]
    fn = np.take_along_axis(f, nxt, axis=1)
    pn = np.take_along_axis(poly, nxt[..., None], axis=1)
    inside = valid & (f >= 0)
    cross = valid & (((f > 0) & (fn < 0)) | ((f < 0) & (fn > 0)))
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(cross, f / (f - fn), 0.0)
    ipt = poly + t[..., None] * (pn - poly)
    emit = inside.astype(np.int64) + cross
    n_out = emit.sum(axis=1)
    if width is None:
        width = max(M, int(n_out.max())) if B else M     # one more vertex than given, at most
    start = np.cumsum(emit, axis=1) - emit
    out = np.full((B, width, 2), np.nan)
    b = np.broadcast_to(np.arange(B)[:, None], (B, M))
    out[b[inside], start[inside]] = poly[inside]
    pos = start + inside
    out[b[cross], pos[cross]] = ipt[cross]
    return out, n_out


def dedupe(poly, cnt, eps):
    """Drop vertices within ``eps`` (L∞) of the previous kept one (cyclic)."""
    B, M, _ = poly.shape
    k = np.arange(M)
    valid = k[None, :] < cnt[:, None]
    nxt = (k[None, :] + 1) % np.maximum(cnt, 1)[:, None]
    pn = np.take_along_axis(poly, nxt[..., None], axis=1)
    gap = np.abs(pn - poly)
    close = valid & (np.maximum(gap[..., 0], gap[..., 1]) <= eps) & (cnt[:, None] > 1)
    if not close.any():
        return poly, cnt
    keep = valid & ~close
    order = np.argsort(~keep, axis=1, kind="stable")
    out = np.take_along_axis(poly, order[..., None], axis=1)
    newcnt = keep.sum(axis=1)
    out[k[None, :] >= newcnt[:, None]] = np.nan
    return out, newcnt


def shoelace(poly, cnt=None):
    """Areas of CCW polygons padded with NaN (vectorised)."""
    p = np.nan_to_num(poly)
    if cnt is None:
        cnt = np.full(len(p), p.shape[1])
    M = p.shape[1]
    k = np.arange(M)
    nxt = (k[None, :] + 1) % np.maximum(cnt, 1)[:, None]
    pn = np.take_along_axis(p, nxt[..., None], axis=1)
    valid = k[None, :] < cnt[:, None]
    cross = p[..., 0] * pn[..., 1] - pn[..., 0] * p[..., 1]
    return 0.5 * np.where(valid, cross, 0.0).sum(axis=1)


def perimeters(poly, cnt):
    """Perimeters of polygons padded with NaN (vectorised)."""
    p = np.nan_to_num(poly)
    M = p.shape[1]
    k = np.arange(M)
    nxt = (k[None, :] + 1) % np.maximum(cnt, 1)[:, None]
    pn = np.take_along_axis(p, nxt[..., None], axis=1)
    valid = k[None, :] < cnt[:, None]
    return np.where(valid, np.hypot(*(pn - p).transpose(2, 0, 1)), 0.0).sum(axis=1)
