"""The checker's own exact force-closure geometry, edge by edge.

Within one cell (first finger on edge ``E_i``, second on ``E_j``) force
closure is a set of strict linear inequalities in ``(u, w)``; :class:`Cones`
evaluates them at points, decides straight segments exactly (split where a
finger crosses a vertex, linear conditions at the ends) and decides squares by
their cell-clipped boxes.  The exactness argument is in
:mod:`icr_regrasp.check.checker`.  This module depends on the polygon alone — never
on the grasp pieces, nodes or the planner — so that the checker stays
independent of what it checks.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Cones"]

_CHUNK = 1 << 14           # split points (or square boxes) evaluated at once


class Cones:
    """The force-closure inequalities of a polygon, edge by edge (the checker's own geometry)."""

    def __init__(self, polygon, alpha):
        self.L = L = float(polygon.perimeter)
        self.n = polygon.n
        self.cum = np.asarray(polygon.cumulative, float)
        self.lengths = np.asarray(polygon.edge_lengths, float)
        self.V = np.asarray(polygon.vertices, float)
        self.T = np.asarray(polygon.tangents, float)
        N = np.asarray(polygon.normals, float)
        ca, sa = math.cos(alpha), math.sin(alpha)
        self.C = np.stack([sa * N + ca * self.T, sa * N - ca * self.T], axis=1)   # (n, ±, xy)
        self.Cf = np.ascontiguousarray(self.C.reshape(-1, 4))
        self.Vx, self.Vy = self.V[:, 0].copy(), self.V[:, 1].copy()
        self.Tx, self.Ty = self.T[:, 0].copy(), self.T[:, 1].copy()
        tol = polygon.tolerance
        self.zone = tol.length(L)            # vertex convention (is_force_closure's)
        self.eps = tol.fc(L)                 # strictness margin of the direct test
        v = self.cum[:-1]
        self.vmarks = v.copy()               # vertex arc lengths in [0, L)
        z = np.mod(np.concatenate([v - self.zone, v, v + self.zone]), L)
        z = np.unique(z)
        self.zmarks = z[z < L]               # vertices and the edges of their zones

    # -- cells
    def locate(self, x):
        """Edge, offset on it and zone partner edge of unwrapped arc lengths ``x``.

        The rule of :func:`icr_regrasp.grasp.closure.is_force_closure`: within the
        zone after ``v_i`` the partner is ``i - 1``, within the zone before
        ``v_{i+1}`` it is ``i + 1``, elsewhere the edge itself.
        """
        r = np.mod(x, self.L)
        i = np.clip(np.searchsorted(self.cum, r, side="right") - 1, 0, self.n - 1)
        s = r - self.cum[i]
        start = s <= self.zone
        end = ~start & (s >= self.lengths[i] - self.zone)
        other = np.where(start, i - 1, np.where(end, i + 1, i)) % self.n
        return i, s, other

    def values(self, iu, su, ou, iw, sw, ow):
        """The eight affine functions ``f`` for every cone choice and case.

        Contacts on edges ``iu`` (offset ``su``) and ``iw`` (offset ``sw``);
        the first finger's cone is that of ``iu`` or ``ou``, the second's that
        of ``iw`` or ``ow``.  Shape ``(..., 2, 2, 2, 4)``: first finger's cone,
        second finger's cone, case (compressive, expansive), inequality.
        """
        p = self.V[iu] + su[..., None] * self.T[iu]
        q = self.V[iw] + sw[..., None] * self.T[iw]
        d = q - p
        Ci = self.C[np.stack([iu, ou], axis=-1)]            # (..., 2 choices, ±, xy)
        Cj = self.C[np.stack([iw, ow], axis=-1)]
        g = (d[..., None, None, :] * Ci).sum(-1)            # (..., 2, 2): d·c_i±
        h = (d[..., None, None, :] * Cj).sum(-1)            # (..., 2, 2): d·c_j±
        G = np.broadcast_to(g[..., :, None, :], g.shape[:-2] + (2, 2, 2))
        H = np.broadcast_to(h[..., None, :, :], g.shape[:-2] + (2, 2, 2))
        comp = np.concatenate([G, -H], axis=-1)
        expa = np.concatenate([-G, H], axis=-1)
        return np.stack([comp, expa], axis=-2)

    def values_cell(self, iu, su, iw, sw):
        """``f`` with each finger on its own edge's cone only: shape ``(..., 2, 4)``."""
        Vx, Vy, Tx, Ty, C = self.Vx, self.Vy, self.Tx, self.Ty, self.Cf
        dx = Vx[iw] + sw * Tx[iw] - Vx[iu] - su * Tx[iu]
        dy = Vy[iw] + sw * Ty[iw] - Vy[iu] - su * Ty[iu]
        ci, cj = C[iu], C[iw]                                # (..., 4): c+x, c+y, c-x, c-y
        gp = dx * ci[..., 0] + dy * ci[..., 1]
        gm = dx * ci[..., 2] + dy * ci[..., 3]
        hp = dx * cj[..., 0] + dy * cj[..., 1]
        hm = dx * cj[..., 2] + dy * cj[..., 3]
        comp = np.stack([gp, gm, -hp, -hm], axis=-1)
        return np.stack([comp, -comp], axis=-2)

    def points(self, u, w):
        """Direct test at points (``f > ε`` for some cone choice and case)."""
        out = np.empty(len(u), bool)
        for a in range(0, len(u), _CHUNK):
            b = a + _CHUNK
            iu, su, ou = self.locate(u[a:b])
            iw, sw, ow = self.locate(w[a:b])
            ok = (self.values_cell(iu, su, iw, sw) > self.eps).all(-1).any(-1)
            z = ~ok & ((ou != iu) | (ow != iw))      # in a vertex zone: the other cones too
            if z.any():
                F = self.values(iu[z], su[z], ou[z], iw[z], sw[z], ow[z])
                ok[z] = (self.eps < F).all(-1).any((-1, -2, -3))
            out[a:b] = ok
        return out

    # -- marks on the circle
    def _first(self, marks, x, strict):
        """Index ``j`` of the first periodic mark ``marks[j % K] + (j // K) L`` above ``x``
        (``> x`` if ``strict`` else ``>= x``).
        """
        K, L = len(marks), self.L

        def M(j):
            return marks[j % K] + (j // K) * L

        m = np.floor(x / L)
        j = m.astype(np.int64) * K + np.searchsorted(marks, x - m * L, side="right" if strict else "left")
        for _ in range(4):                   # fix the rounding and the wrap of x - m L
            low = (M(j) <= x) if strict else (M(j) < x)
            high = (M(j - 1) > x) if strict else (M(j - 1) >= x)
            if not (low.any() or high.any()):
                break
            j = j + low - high
        return j

    def crossings(self, marks, lo, hi):
        """All periodic marks strictly between ``lo[k]`` and ``hi[k]``: (k, mark) pairs."""
        K = len(marks)
        j0 = self._first(marks, lo, True)
        j1 = self._first(marks, hi, False)
        cnt = np.maximum(j1 - j0, 0)
        k = np.repeat(np.arange(len(lo)), cnt)
        start = np.cumsum(cnt) - cnt
        j = j0[k] + np.arange(int(cnt.sum())) - start[k]
        return k, marks[j % K] + (j // K) * self.L

    # -- align paths
    def path(self, P):
        """Decide a polyline exactly.

        Returns ``(pieces tested, failure)``; ``failure`` is ``None`` or
        ``(segment, t, u, w, attained)``: the first parameter of the path from
        which grasps are not force closure, and whether the grasp at that very
        parameter fails (else the ones just after it do).
        """
        if len(P) == 1:
            ok = self.points(P[:, 0], P[:, 1])[0]
            return 1, None if ok else (0, 0.0, float(P[0, 0]), float(P[0, 1]), True)
        A, B = P[:-1], P[1:]
        D = B - A
        m = len(A)
        segs = [np.arange(m), np.arange(m)]
        ts = [np.zeros(m), np.ones(m)]
        for c in (0, 1):
            k, M = self.crossings(self.zmarks, np.minimum(A[:, c], B[:, c]), np.maximum(A[:, c], B[:, c]))
            segs.append(k)
            ts.append((M - A[k, c]) / D[k, c])
        seg = np.concatenate(segs)
        t = np.clip(np.concatenate(ts), 0.0, 1.0)
        order = np.lexsort((t, seg))
        seg, t = seg[order], t[order]
        keep = np.ones(len(t), bool)
        keep[1:] = (seg[1:] != seg[:-1]) | (t[1:] != t[:-1])
        seg, t = seg[keep], t[keep]
        X = A[seg] + t[:, None] * D[seg]
        X[t == 0.0] = A[seg[t == 0.0]]       # path points exactly as given
        X[t == 1.0] = B[seg[t == 1.0]]
        E = len(t)
        tested = 0
        for a in range(0, E, _CHUNK):
            b = min(a + _CHUNK, E)
            okp = self.points(X[a:b, 0], X[a:b, 1])
            tested += b - a
            e = np.arange(a, min(b, E - 1))
            e = e[seg[e + 1] == seg[e]]      # pieces (t[e], t[e + 1]) inside one segment
            tested += len(e)
            fail_p = np.flatnonzero(~okp)
            first_p = a + int(fail_p[0]) if len(fail_p) else None
            if len(e):
                ta, tb = t[e], t[e + 1]
                sg = seg[e]
                Xm = A[sg] + (0.5 * (ta + tb))[:, None] * D[sg]
                iu, su, ou = self.locate(Xm[:, 0])
                iw, sw, ow = self.locate(Xm[:, 1])
                bu, bw = Xm[:, 0] - su, Xm[:, 1] - sw       # unwrapped start of each cell
                ua, wa = X[e, 0] - bu, X[e, 1] - bw         # local offsets at the piece's ends
                ub, wb = X[e + 1, 0] - bu, X[e + 1, 1] - bw
                single = _covers(self.values_cell(iu, ua, iw, wa) - self.eps,
                                 self.values_cell(iu, ub, iw, wb) - self.eps).any(-1)
                z = np.flatnonzero(~single & ((ou != iu) | (ow != iw)))   # vertex zones
                if len(z):
                    Fa = self.values(iu[z], ua[z], ou[z], iw[z], wa[z], ow[z]) - self.eps
                    Fb = self.values(iu[z], ub[z], ou[z], iw[z], wb[z], ow[z]) - self.eps
                    single[z] = _covers(Fa, Fb).any((-1, -2, -3))
                for r in np.flatnonzero(~single):
                    ee = int(e[r])
                    if first_p is not None and first_p <= ee:
                        break                # the failing point comes first along the path
                    q = slice(r, r + 1)
                    Fa = self.values(iu[q], ua[q], ou[q], iw[q], wa[q], ow[q]) - self.eps
                    Fb = self.values(iu[q], ub[q], ou[q], iw[q], wb[q], ow[q]) - self.eps
                    x = _uncovered(Fa.reshape(-1, 4), Fb.reshape(-1, 4))
                    if x is not None:
                        tt = float(ta[r] + x * (tb[r] - ta[r]))
                        k = int(sg[r])
                        u, w = A[k] + tt * D[k]
                        return tested, (k, tt, float(u), float(w), x > 0.0)
            if first_p is not None:
                k = int(seg[first_p])
                return tested, (k, float(t[first_p]), float(X[first_p, 0]), float(X[first_p, 1]), True)
        return tested, None

    # -- squares
    def square(self, c, x, s):
        """Decide the open square of half-side ``s`` at ``(c, x)`` exactly.

        Returns ``(pieces tested, failure)``; ``failure`` is ``None`` or
        ``(u, w, what)`` with a grasp at or near the failing piece.
        """
        L = self.L
        if s <= 0:
            return 0, None
        gap = math.remainder(x - c, L)
        if abs(gap) < 2 * s:
            # u - w takes the value 0 (mod L) inside the square: both fingers at one place
            return 1, (c + gap / 2, x - gap / 2, "both fingers at the same place")

        def breaks(y):
            _, M = self.crossings(self.vmarks, np.array([y - s]), np.array([y + s]))
            br = np.concatenate([[y - s], M, [y + s]])
            mid = 0.5 * (br[:-1] + br[1:])
            i, off, _ = self.locate(mid)
            base = mid - off
            return br, i, br[:-1] - base, br[1:] - base

        ub, iu, u_lo, u_hi = breaks(c)
        wb, iw, w_lo, w_hi = breaks(x)
        KU, KW = len(iu), len(iw)
        su = np.stack([u_lo, u_hi], -1)                 # (KU, 2): box u-ends, local
        sw = np.stack([w_lo, w_hi], -1)                 # (KW, 2)
        eps = self.eps
        tested = 0
        prev = None                                     # accepted values of the previous row of boxes
        rows = max(1, _CHUNK // KW)
        for r0 in range(0, KU, rows):
            r1 = min(KU, r0 + rows)
            R = r1 - r0
            F = self.values_cell(iu[r0:r1, None, None, None], su[r0:r1, None, :, None],
                                 iw[None, :, None, None], sw[None, :, None, :])   # (R, KW, 2, 2, case, 4)
            okc = (F >= 0).all(axis=(2, 3, 5))                                    # (R, KW, case)
            okb = okc.any(-1)
            tested += R * KW
            if not okb.all():
                a, b = np.argwhere(~okb)[0]
                worst = F[a, b].min(-1).max(-1)                                   # (2, 2) corners
                cu, cw = np.unravel_index(int(np.argmin(worst)), worst.shape)
                what = (f"its part with the first finger on edge {int(iu[r0 + a])} and the second "
                        f"on edge {int(iw[b])} leaves force closure near")
                return tested, (float(ub[r0 + a + cu]), float(wb[b + cw]), what)
            case = okc.argmax(-1)                                                 # (R, KW)
            Fa = np.take_along_axis(F, case[:, :, None, None, None, None], axis=4)[:, :, :, :, 0]
            # Fa: (R, KW, u-end, w-end, 4) for the accepted case of each box
            pos = (Fa > eps)
            # horizontal cell lines inside each row: between boxes (r, m - 1) and (r, m)
            if KW > 1:
                below = pos[:, :-1, :, 1, :].any(2).all(-1)
                above = pos[:, 1:, :, 0, :].any(2).all(-1)
                tested += R * (KW - 1)
                bad = ~(below | above)
                if bad.any():
                    a, b = np.argwhere(bad)[0]
                    return tested, (float(0.5 * (ub[r0 + a] + ub[r0 + a + 1])), float(wb[b + 1]),
                                    "the second finger at a vertex is not force closure at")
            # vertical lines between consecutive rows (the previous block's last row included)
            rows_here = [(prev, pos[0], r0)] if prev is not None else []
            rows_here += [(pos[q - 1], pos[q], r0 + q) for q in range(1, R)]
            for left, right, rr in rows_here:
                seg_ok = left[:, 1, :, :].any(1).all(-1) | right[:, 0, :, :].any(1).all(-1)
                tested += KW
                if not seg_ok.all():
                    b = int(np.flatnonzero(~seg_ok)[0])
                    return tested, (float(ub[rr]), float(0.5 * (wb[b] + wb[b + 1])),
                                    "the first finger at a vertex is not force closure at")
                if KW > 1:                   # crossings (ub[rr], wb[m]), m = 1 .. KW - 1
                    pt = (left[:-1, 1, 1].all(-1) | left[1:, 1, 0].all(-1)
                          | right[:-1, 0, 1].all(-1) | right[1:, 0, 0].all(-1))
                    tested += KW - 1
                    if not pt.all():
                        b = int(np.flatnonzero(~pt)[0])
                        return tested, (float(ub[rr]), float(wb[b + 1]),
                                        "both fingers at vertices are not force closure at")
            prev = pos[-1]
        return tested, None


def _covers(Fa, Fb):
    """Whether each row of affine functions (values at a piece's two ends) is positive on the open piece."""
    return ((Fa >= 0) & (Fb >= 0) & ((Fa > 0) | (Fb > 0))).all(-1)


def _uncovered(Fa, Fb):
    """First uncovered parameter of the open piece ``(0, 1)``, or ``None``.

    Row ``k`` of ``Fa``/``Fb`` holds one cone choice and case: the values at
    the piece's two ends of its four affine functions (margin subtracted).
    Each row is positive on an open interval; the piece is covered iff their
    union covers ``(0, 1)``.  The returned ``x`` is the infimum of the
    uncovered parameters (``0``: the grasps just after the start).
    """
    ivs = []
    for fa_row, fb_row in zip(Fa, Fb):
        lo, hi = -math.inf, math.inf
        for fa, fb in zip(fa_row.tolist(), fb_row.tolist()):
            if fa >= 0 and fb >= 0 and (fa > 0 or fb > 0):
                continue
            if fa <= 0 and fb <= 0:
                lo, hi = 1.0, 0.0
                break
            r = fa / (fa - fb)               # the root, in [0, 1]
            if fa > 0:
                hi = min(hi, r)
            else:
                lo = max(lo, r)
        if lo < hi:
            ivs.append((lo, hi))
    x, first = 0.0, True
    while x < 1.0:
        reach = [h for lo, h in ivs if (lo <= x if first else lo < x) and h > x]
        if not reach:
            return x
        x, first = max(reach), False
    return None
