"""The inputs of the vectorised construction: the pieces' geometry and the sites near them.

Internal to :mod:`icr_regrasp.medial` (:mod:`._construct` builds on these).
"""

from __future__ import annotations

import numpy as np

from ..core.cancel import checkpoint
from ..core.tolerance import NEAR
from ..geometry.linf import segment_facets
from ..geometry.torus import replicate
from ..grasp.icr import node_boundary

__all__ = ["piece_geometry", "near_pieces", "pieces_box", "batch_sites", "pad_columns"]

_CHUNK = 1 << 21          # elements per vectorised block (bounds temporary memory)


def piece_geometry(G, pieces, tol):
    """The pieces as padded convex polygons (pad by repeating the first vertex), their rows
    ``PA x <= PB``, centroids, L∞ radii, diameters and bounding boxes.

    The polygons keep as many columns as the largest of these pieces has vertices (at
    least 3): the columns past that are padding (a hand's clipped pieces are padded far
    beyond their size), and no output but the width depends on them — a padded column
    repeats vertex 0, so it changes no extreme, adds zeros at the end of the centroid's
    sum, and gives a null row of ``PA``.
    """
    V = G.vertices[pieces]
    cnt = G.counts[pieces]
    if len(cnt):
        V = V[:, :max(int(cnt.max()), 3)]
    M = V.shape[1]
    valid = np.arange(M)[None, :] < cnt[:, None]
    V = np.where(valid[..., None], V, V[:, :1, :])
    D = np.roll(V, -1, axis=1) - V
    x, y = V[..., 0], V[..., 1]
    orient = np.sign(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1))
    nin = np.stack([-D[..., 1], D[..., 0]], axis=-1) * orient[:, None, None]
    nl = np.linalg.norm(nin, axis=-1, keepdims=True)
    PA = np.where(nl > 0, -nin / np.where(nl > 0, nl, 1.0), 0.0)      # PA x <= PB
    PB = np.einsum("pkx,pkx->pk", PA, V)
    cen = np.einsum("pk,pkx->px", valid, V) / cnt[:, None]             # inside the piece
    rad = np.abs(V - cen[:, None, :]).max(axis=(1, 2))
    diam = np.maximum(2.0 * np.linalg.norm(V - cen[:, None, :], axis=-1).max(1), tol)
    return V, PA, PB, cen, rad, diam, V.min(1), V.max(1)


def near_pieces(G, own, want, tol):
    """``want`` and the pieces of ``own`` whose bounding box is within ``2 tol`` of one of
    theirs, in the order of ``own``: every copy of an edge of ``want`` found in another
    piece (its ends on the same ``tol`` grid) is in these.
    """
    keep = np.isin(own, want)
    if keep.all() or not keep.any():
        return own[keep]
    V = G.vertices[own]
    valid = (np.arange(V.shape[1])[None, :] < G.counts[own][:, None])[..., None]
    lo = np.where(valid, V, np.inf).min(1)
    hi = np.where(valid, V, -np.inf).max(1)
    klo, khi = lo[keep] - NEAR * tol, hi[keep] + NEAR * tol
    rest = np.flatnonzero(~keep)
    step = max(1, _CHUNK // (4 * len(klo)))
    near = np.zeros(len(rest), bool)
    for s in range(0, len(rest), step):
        checkpoint()
        r = rest[s:s + step]
        near[s:s + step] = np.all((lo[r, None, :] <= khi[None]) & (hi[r, None, :] >= klo[None]),
                                  axis=2).any(1)
    keep[rest[near]] = True
    return own[keep]


def pieces_box(G, pieces):
    """The bounding box ``(lo, hi)`` of the vertices of ``pieces`` (as the pieces' boxes of
    :func:`piece_geometry` reduce to; ``±inf`` for none).
    """
    if not len(pieces):
        return np.full(2, np.inf), np.full(2, -np.inf)
    V = G.vertices[pieces]
    valid = (np.arange(V.shape[1])[None, :] < G.counts[pieces][:, None])[..., None]
    return (np.where(valid, V, np.inf).min((0, 1)), np.where(valid, V, -np.inf).max((0, 1)))


def batch_sites(sg, nodes, geo, npc, L, tol, nbox=None):
    """The sites of each node near its pieces and the rows (piece, site) within the bound
    ``U_p`` (bbox gaps, then exact values at the centroid), for all the nodes at once.

    ``geo`` is the :func:`piece_geometry` of the nodes' pieces in turn, ``npc`` their
    number per node.

    Returns ``(reps, site_ids, R, F, qp, qf)``: per node its boundary replicated by ``±L``
    and the indices into it of the sites within reach of the node (``L / 2`` of its
    pieces' bounding box); ``R`` those sites of all the nodes in turn, ``F`` their count
    per node; the rows (sorted by piece, then site) index the pieces and the sites of
    the nodes that have both, in turn.
    """
    reps = [replicate(node_boundary(sg, v), L) for v in nodes]
    cen, rad, bmin, bmax = geo[3], geo[4], geo[6], geo[7]
    nsite = np.array([len(r) for r in reps], dtype=np.int64)
    rep = np.concatenate(reps) if reps else np.zeros((0, 2, 2))
    snode = np.repeat(np.arange(len(nodes)), nsite)
    smin, smax = rep.min(1), rep.max(1)
    # per node the bounding box of its pieces, grown by the reach
    pend = np.cumsum(npc)
    has = npc > 0
    nlo = np.full((len(nodes), 2), np.inf)
    nhi = np.full((len(nodes), 2), -np.inf)
    if has.any():
        nlo[has] = np.minimum.reduceat(bmin, (pend - npc)[has], axis=0)
        nhi[has] = np.maximum.reduceat(bmax, (pend - npc)[has], axis=0)
    if nbox is not None:                  # given: the box of all of each node's pieces
        nlo = np.array([b[0] for b in nbox]).reshape(-1, 2)
        nhi = np.array([b[1] for b in nbox]).reshape(-1, 2)
    reach = L / 2
    near = np.all((smax >= nlo[snode] - reach) & (smin <= nhi[snode] + reach), axis=1)
    F = np.bincount(snode[near], minlength=len(nodes))
    sbase = np.cumsum(nsite) - nsite
    site_ids = np.split(np.flatnonzero(near) - sbase[snode[near]], np.cumsum(F)[:-1])
    R = rep[near]
    Rmin, Rmax = smin[near], smax[near]
    # the live nodes (pieces and sites): every (piece, site) pair of each
    live = (F > 0) & has
    pl = np.concatenate([np.arange(pend[k] - npc[k], pend[k]) for k in np.flatnonzero(live)]
                        or [np.zeros(0, np.int64)])
    Fl = np.repeat(F[live], npc[live])                  # sites per live piece
    sb = np.repeat((np.cumsum(F) - F)[live], npc[live])  # its node's first site in R
    T = int(Fl.sum())
    pr = np.repeat(np.arange(len(pl)), Fl)
    fr = np.repeat(sb, Fl) + (np.arange(T) - np.repeat(np.cumsum(Fl) - Fl, Fl))
    p_ = pl[pr]
    # the L∞ box gaps, max(Rmin - hi, lo - Rmax, 0) per coordinate
    gap = np.maximum(np.maximum(Rmin[fr] - bmax[p_], bmin[p_] - Rmax[fr]).max(1), 0.0)
    # U0 >= the envelope on the piece: the least value at the centroid, plus the radius
    nrm, h = segment_facets(R)
    fc = np.maximum((np.einsum("tmx,tx->tm", nrm[fr], cen[p_]) - h[fr]).max(1), 0.0)
    U0 = np.full(len(pl), np.inf)
    if T:
        U0[Fl > 0] = np.minimum.reduceat(fc, (np.cumsum(Fl) - Fl)[Fl > 0])
    U0 = U0 + rad[pl]
    keep = gap <= U0[pr] + tol
    # rows in the live nodes' own numbering of pieces and sites
    lsoff = np.cumsum(np.where(live, F, 0)) - np.where(live, F, 0)
    lpoff = np.cumsum(np.where(live, npc, 0)) - np.where(live, npc, 0)
    pnode = np.repeat(np.arange(len(nodes)), npc)
    qp = (p_ - (pend - npc)[pnode[p_]] + lpoff[pnode[p_]])[keep]
    qf = (fr - (np.cumsum(F) - F)[pnode[p_]] + lsoff[pnode[p_]])[keep]
    Rl = R[np.repeat(live, F)]
    return reps, site_ids, Rl, F, qp, qf


def pad_columns(arrs, M, fill_first):
    """Concatenate ``(n_k, M_k, ...)`` arrays padded to ``M`` columns (with column 0, or 0)."""
    out = []
    for a in arrs:
        if a.shape[1] < M:
            pad = (np.repeat(a[:, :1], M - a.shape[1], axis=1) if fill_first
                   else np.zeros((a.shape[0], M - a.shape[1]) + a.shape[2:]))
            a = np.concatenate([a, pad], axis=1)
        out.append(a)
    return np.concatenate(out)
