"""Pieces and nodes of a hand's grasp spaces ``G_fg`` (used by :mod:`icr_regrasp.graph.labelled`).

Every convex piece of the free grasp set is clipped, exactly and for all
pieces at once, by the reach rectangles ``R_f × R_g`` and by the two linear
cases of the separation band; the clipped pieces form a
:class:`PairGraspSet` (a :class:`~icr_regrasp.grasp.pieces.GraspSet`) and their
connected sets a :class:`PairNodeSet` (the portal rule of
:class:`~icr_regrasp.grasp.nodes.NodeSet`, any number of pieces a cell).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from ..core.errors import InternalError
from ..hand.model import Hand
from .clipping import clip, dedupe, perimeters, shoelace
from .nodes import NodeSet, _side_intervals
from .pieces import GraspSet

__all__ = ["PairGraspSet", "PairNodeSet", "pair_grasp_set"]

_MAXV = 16   # a piece (<= 8 vertices) clipped by 4 box lines and 2 band lines

# ------------------------------------------------------------------ pieces
class PairGraspSet(GraspSet):
    """The pieces of ``G_fg``: pieces of ``G`` clipped by ``R_f × R_g`` and the band.

    Besides the attributes of :class:`GraspSet`:

    Attributes
    ----------
    pair : tuple of int
        ``(f, g)``: the pair it was clipped for (pairs of a graph whose reach
        rectangles are the same share one clipped set).
    base : GraspSet
        The unconstrained pieces.
    source : ndarray of int
        The piece of ``base`` each clipped piece comes from (sorted).
    extra : ndarray, shape (P, 6, 3)
        The hand's rows ``a u + b w + c ≥ 0`` (the reach rectangle, then the
        separation case; rows ``(0, 0, L)`` where there is none).  The
        ``halfplanes`` are the force-closure rows of the source piece.
    """

    def __init__(self, base, pair, source, local, counts, whole, extra):
        super().__init__(base.polygon, base.alpha, base.tolerance, base.cells[source],
                         base.kinds[source], local, counts, base.halfplanes[source], whole,
                         half_angle_deg=base.half_angle_deg)
        self.pair = tuple(pair)
        self.base = base
        self.source = source
        self.extra = extra

    @cached_property
    def bounds(self) -> np.ndarray:
        """``(umin, wmin, umax, wmax)`` of each piece, shape (P, 4) (as :class:`GraspSet`'s,
        over the used columns only: the padding is NaN, which the minima skip anyway).
        """
        L = self.polygon.cumulative
        i, j = self.cells[:, 0], self.cells[:, 1]
        out = np.stack([L[i], L[j], L[i + 1], L[j + 1]], axis=1)
        cut = np.flatnonzero(~self.whole)
        if len(cut):
            M = int(self.counts[cut].max())
            v = self.local[cut, :M] + self.origins[cut, None, :]
            out[cut] = np.concatenate([np.fmin.reduce(v, axis=1), np.fmax.reduce(v, axis=1)], axis=1)
        return out

    def locate(self, u, w) -> np.ndarray:
        """Index of the clipped piece holding each grasp, or -1 (vectorised).

        Strictly force closure (as :meth:`GraspSet.locate`) and inside the
        reach rectangle and the separation case of the piece (closed, to the
        length tolerance).
        """
        P = self.polygon
        L = P.perimeter
        u = np.asarray(u, dtype=float)
        w = np.asarray(w, dtype=float)
        u, w = np.broadcast_arrays(u, w)
        shape = u.shape
        u, w = u.ravel(), w.ravel()
        out = np.full(u.shape, -1, dtype=np.int64)
        if self.num_pieces == 0:
            return out.reshape(shape)
        k0 = self.base.locate(u, w)
        eps = self.tolerance.length(L)
        lo = np.searchsorted(self.source, k0, side="left")
        hi = np.searchsorted(self.source, k0, side="right")
        top = int(np.max(hi - lo)) if len(lo) else 0
        org = self.base.origins[np.maximum(k0, 0)]
        uu = np.mod(u, L)
        ww = np.mod(w, L)
        uu = uu + L * np.round((org[:, 0] - uu) / L)
        ww = ww + L * np.round((org[:, 1] - ww) / L)
        for off in range(top):
            k = lo + off
            ok = (k0 >= 0) & (k < hi) & (out < 0)
            kk = np.where(ok, k, 0)
            E = self.extra[kk]
            g = E[:, :, 0] * uu[:, None] + E[:, :, 1] * ww[:, None] + E[:, :, 2]
            hit = ok & np.all(g >= -eps, axis=1)
            out[hit] = kk[hit]
        return out.reshape(shape)


def pair_grasp_set(G: GraspSet, hand: Hand, f: int, g: int, *, boxes=None) -> PairGraspSet:
    """Clip every piece of ``G`` by ``R_f × R_g`` and the separation band (vectorised).

    ``boxes`` is ``hand.pair_boxes(f, g)`` when the caller has it already.

    Examples
    --------
    >>> from icr_regrasp.grasp.pieces import grasp_set
    >>> from icr_regrasp.io.shapefiles import load_shape
    >>> P = load_shape("builtin:rectangle")
    >>> G = grasp_set(P, 10)
    >>> pair_grasp_set(G, Hand.free(perimeter=P.perimeter), 1, 2).num_pieces == G.num_pieces
    True
    >>> h = Hand({1: [(0.0, 1.0)]}, perimeter=P.perimeter)
    >>> pair_grasp_set(G, h, 1, 2).num_pieces    # finger 1 only on the left half of the bottom
    1
    """
    P = G.polygon
    L = P.perimeter
    eps = G.tolerance.length(L)
    d = hand.min_separation
    cum = P.cumulative
    boxes = hand.pair_boxes(f, g) if boxes is None else boxes
    n_p = G.num_pieces
    empty = PairGraspSet(G, (f, g), np.zeros(0, np.int64), np.zeros((0, _MAXV, 2)),
                         np.zeros(0, np.int64), np.zeros(0, bool), np.zeros((0, 6, 3)))
    if n_p == 0 or not len(boxes):
        return empty
    i, j = G.cells[:, 0], G.cells[:, 1]
    cell = np.stack([cum[i], cum[i + 1], cum[j], cum[j + 1]], axis=1)
    ks, rect = _reach_rectangles(cell, boxes, n_p, eps)
    ks, rect, case = _separation_cases(ks, rect, d, L)
    m = len(ks)
    if m == 0:
        return empty
    sgn = np.where(case == 1, -1.0, 1.0)
    band = case >= 0
    poly, cnt, changed, ok = _clip_pieces(G, ks, rect, cell[ks], sgn, band, d, eps)
    sel = np.flatnonzero(ok)
    ex = _hand_rows(rect, sgn, band, d, L)
    whole = G.whole[ks] & ~changed
    return PairGraspSet(G, (f, g), ks[sel], poly[sel], cnt[sel], whole[sel], ex[sel])


def _reach_rectangles(cell, boxes, n_p, eps):
    """``(ks, rect)``: the (piece, box) candidates, where the reach rectangle meets the cell
    of piece ``ks`` in positive area, and that intersection ``(u_lo, u_hi, w_lo, w_hi)``.
    """
    ks, bs = [], []
    step = max(1, (1 << 22) // max(1, len(boxes)))
    for k0 in range(0, n_p, step):
        c = cell[k0:k0 + step, None, :]
        b = boxes[None, :, :]
        ulo, uhi = np.maximum(c[..., 0], b[..., 0]), np.minimum(c[..., 1], b[..., 1])
        wlo, whi = np.maximum(c[..., 2], b[..., 2]), np.minimum(c[..., 3], b[..., 3])
        kk, bb = np.nonzero((uhi - ulo > eps) & (whi - wlo > eps))
        ks.append(kk + k0)
        bs.append(bb)
    ks, bs = np.concatenate(ks), np.concatenate(bs)
    rect = np.stack([np.maximum(cell[ks, 0], boxes[bs, 0]), np.minimum(cell[ks, 1], boxes[bs, 1]),
                     np.maximum(cell[ks, 2], boxes[bs, 2]), np.minimum(cell[ks, 3], boxes[bs, 3])],
                    axis=1)
    return ks, rect


def _separation_cases(ks, rect, d, L):
    """The candidates once per separation case that can hold in their rectangle (case -1:
    no separation; 0: ``u - w`` in ``[d, L - d]``, 1: ``w - u`` there), sorted by piece,
    rectangle and case: ``(ks, rect, case)``.
    """
    cases = [-1] if d == 0 else [0, 1]
    rows_k, rows_rect, rows_case = [], [], []
    for case in cases:
        if case < 0:
            keep = np.ones(len(ks), bool)
        else:
            lo_d, hi_d = rect[:, 0] - rect[:, 3], rect[:, 1] - rect[:, 2]   # range of u - w
            if case == 1:
                lo_d, hi_d = -hi_d, -lo_d
            keep = (hi_d >= d) & (lo_d <= L - d)
        rows_k.append(ks[keep])
        rows_rect.append(rect[keep])
        rows_case.append(np.full(int(keep.sum()), case))
    ks = np.concatenate(rows_k)
    rect = np.concatenate(rows_rect)
    case = np.concatenate(rows_case)
    order = np.lexsort((case, rect[:, 2], rect[:, 0], ks))
    return ks[order], rect[order], case[order]


def _clip_pieces(G, ks, rect, cellk, sgn, band, d, eps):
    """The pieces ``ks`` clipped by their rectangles ``rect`` (the sides inside their cells
    ``cellk``) and separation bands (``band``, on the side ``sgn``): ``(poly, cnt,
    changed, ok)``, ``ok`` where a piece of positive area is left.
    """
    L = G.polygon.perimeter
    m = len(ks)
    org = G.origins[ks]
    poly = np.full((m, _MAXV, 2), np.nan)
    poly[:, :G.local.shape[1]] = G.local[ks]
    cnt = G.counts[ks].copy()
    changed = np.zeros(m, bool)
    # the rows in local coordinates (s, r) = (u, w) - origin: a_s s + a_r r + c >= 0
    du = org[:, 0] - org[:, 1]
    zeros, ones = np.zeros(m), np.ones(m)
    loc = [(ones, zeros, -(rect[:, 0] - org[:, 0])), (-ones, zeros, rect[:, 1] - org[:, 0]),
           (zeros, ones, -(rect[:, 2] - org[:, 1])), (zeros, -ones, rect[:, 3] - org[:, 1])]
    loc += [(sgn, -sgn, np.where(band, sgn * du - d, L)), (-sgn, sgn, np.where(band, L - d - sgn * du, L))]
    # a rectangle side on its cell's side cuts nothing (and cum[i + 1] - cum[i] may differ
    # from the edge length in the last bit): only sides inside the cell are rows
    act = [rect[:, 0] > cellk[:, 0], rect[:, 1] < cellk[:, 1], rect[:, 2] > cellk[:, 2],
           rect[:, 3] < cellk[:, 3], band, band]
    loc = [(np.where(on, a, 0.0), np.where(on, b, 0.0), np.where(on, c, L))
           for on, (a, b, c) in zip(act, loc)]
    for on, (a_s, a_r, c) in zip(act, loc):
        rows = np.flatnonzero(on & (cnt >= 3))          # only active rows can cut
        if not len(rows):
            continue
        width = int(cnt[rows].max())                    # the columns past it are padding
        val = np.einsum("bmk,bk->bm", np.nan_to_num(poly[rows, :width]),
                        np.stack([a_s[rows], a_r[rows]], 1)) + c[rows, None]
        valid = np.arange(width)[None, :] < cnt[rows, None]
        cuts = np.any(valid & (val < 0), axis=1)
        if cuts.any():
            sub = rows[cuts]
            p2, c2 = clip(poly[sub, :width], cnt[sub], np.stack([a_s[sub], a_r[sub]], 1), c[sub])
            if p2.shape[1] > _MAXV:  # pragma: no cover - convexity bounds the count
                raise InternalError("a clipped piece has more vertices than its padding")
            poly[sub, :p2.shape[1]], cnt[sub] = p2, c2
            changed[sub] = True
    ok = cnt >= 3
    cl = np.flatnonzero(changed & ok)
    if len(cl):
        pc, cc = dedupe(poly[cl], cnt[cl], eps)
        poly[cl], cnt[cl] = pc, cc
        area = shoelace(pc, cc)
        per = perimeters(pc, cc)
        ok[cl] = (cc >= 3) & (2 * area > eps * np.maximum(per, eps))
    return poly, cnt, changed, ok


def _hand_rows(rect, sgn, band, d, L):
    """The global rows of the hand of each candidate: its reach rectangle and separation case."""
    m = len(rect)
    zeros, ones = np.zeros(m), np.ones(m)
    ex = np.zeros((m, 6, 3))
    ex[:, 0] = np.stack([ones, zeros, -rect[:, 0]], 1)
    ex[:, 1] = np.stack([-ones, zeros, rect[:, 1]], 1)
    ex[:, 2] = np.stack([zeros, ones, -rect[:, 2]], 1)
    ex[:, 3] = np.stack([zeros, -ones, rect[:, 3]], 1)
    ex[:, 4] = np.where(band[:, None], np.stack([sgn, -sgn, np.full(m, -d)], 1), [0.0, 0.0, L])
    ex[:, 5] = np.where(band[:, None], np.stack([-sgn, sgn, np.full(m, L - d)], 1), [0.0, 0.0, L])
    return ex


# ------------------------------------------------------------------- nodes
class PairNodeSet(NodeSet):
    """The nodes of ``G_fg``: the portal rule of :class:`NodeSet`, any number of pieces a cell."""

    @staticmethod
    def _find_portals(grasps) -> np.ndarray:
        return _portals_any(grasps)


def _portals_any(G) -> np.ndarray:
    """:func:`icr_regrasp.grasp.nodes._portals` for cells holding any number of pieces."""
    right, left, top, bottom, P = _side_intervals(G)
    if P == 0:
        return np.zeros((0, 6))
    n = G.polygon.n
    cum = G.polygon.cumulative
    keys = G.cells[:, 0] * n + G.cells[:, 1]
    eps = G.tolerance.length(G.polygon.perimeter)
    ukeys, mult = np.unique(keys, return_counts=True)
    top_mult = int(mult.max())
    rows = []
    for axis, (mine, theirs) in enumerate(((right, left), (top, bottom))):
        has = np.flatnonzero(~np.isnan(mine[0]))
        i, j = G.cells[has, 0], G.cells[has, 1]
        nk = ((i + 1) % n) * n + j if axis == 0 else i * n + (j + 1) % n
        lo = np.searchsorted(keys, nk, side="left")
        hi = np.searchsorted(keys, nk, side="right")
        for off in range(top_mult):
            q = lo + off
            ok = q < hi
            a, q = has[ok], q[ok]
            good_side = ~np.isnan(theirs[0][q])
            a, q = a[good_side], q[good_side]
            olo = np.maximum(mine[0][a], theirs[0][q])
            ohi = np.minimum(mine[1][a], theirs[1][q])
            good = ohi - olo > eps
            a, q, olo, ohi = a[good], q[good], olo[good], ohi[good]
            if axis == 0:
                line, base = cum[G.cells[a, 0] + 1], cum[G.cells[a, 1]]
            else:
                line, base = cum[G.cells[a, 1] + 1], cum[G.cells[a, 0]]
            rows.append(np.stack([a, q, np.full(len(a), axis), line, base + olo, base + ohi], 1))
    return np.concatenate(rows) if rows else np.zeros((0, 6))
