"""All two-finger force-closure grasps, exactly, as convex pieces ``G_ij``.

For contacts ``p`` on edge ``E_i`` and ``q`` on ``E_j`` (``d = q - p``) the
grasp is force closure iff ``d`` and ``-d`` lie strictly inside the friction
cones (compressive) or ``-d`` and ``d`` do (expansive).  With the local
coordinates ``u = L_i + s``, ``w = L_j + r`` each case is four linear
inequalities in ``(s, r)``; clipped to the cell ``[0, l_i] × [0, l_j]`` they
give one convex polygon.  The clipping is vectorised over all candidate edge
pairs (Sutherland–Hodgman on padded arrays, written by hand because no
library clips millions of tiny polygons by half-planes in one call).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..core.errors import InvalidInputError, TooLargeError
from ..core.options import MAX_EDGES, MAX_WORK, half_angle_degrees
from ..core.options import as_float as _as_float
from ..core.tolerance import Tolerance
from ..geometry.polygon import Polygon
from ..geometry.torus import lift_near

__all__ = [
    "COMPRESSIVE", "EXPANSIVE", "KIND_NAMES", "MAX_EDGES",
    "MAX_WORK", "estimate_work", "check_work",
    "GraspSet", "Piece", "check_size", "grasp_set", "half_angle", "is_force_closure",
]

COMPRESSIVE, EXPANSIVE = 0, 1
KIND_NAMES = ("compressive", "expansive")
_MAXV = 8          # a rectangle clipped by 4 half-planes has at most 8 vertices
_CHUNK = 1 << 21   # edge pairs pre-filtered at once (bounds memory for large n)
_DENSE_BYTES = 1 << 29  # up to this, the n × n pair products are made once (n <= 4096)
_BLOCK = 1 << 15   # candidate pairs whose pieces are made at once (temporaries stay in cache)


def half_angle(half_angle_deg=None, mu=None) -> float:
    """The friction-cone half-angle in radians, from degrees or from μ = tan α.

    Raises
    ------
    InvalidInputError
        If neither or both are given, or the value is outside (0°, 90°) / μ ≤ 0.

    Examples
    --------
    >>> round(math.degrees(half_angle(mu=1.0)), 6)
    45.0
    """
    if (half_angle_deg is None) == (mu is None):
        raise InvalidInputError("give exactly one of half_angle_deg and mu")
    if half_angle_deg is not None:
        return math.radians(half_angle_degrees(half_angle_deg))
    m = _as_float(mu, "mu")
    if not (m > 0.0 and math.isfinite(m)):
        raise InvalidInputError(f"mu must be a positive finite number, got {m!r}")
    return math.atan(m)


@dataclass(frozen=True)
class Piece:
    """One convex force-closure piece, inside grid cell ``(i, j)``.

    Attributes
    ----------
    index : int
        Position in :attr:`GraspSet.pieces`.
    cell : tuple of int
        ``(i, j)``: first finger on edge ``E_i``, second on ``E_j``.
    kind : str
        ``"compressive"`` or ``"expansive"``.
    vertices : ndarray, shape (k, 2)
        Counter-clockwise vertices ``(u, w)`` in grasp space.
    halfplanes : ndarray, shape (4, 3)
        Rows ``(a, b, c)``: the grasp is force closure where ``a u + b w + c > 0``
        for all four rows (and ``(u, w)`` lies in the cell).
    """

    index: int
    cell: tuple
    kind: str
    vertices: np.ndarray
    halfplanes: np.ndarray

    @property
    def area(self) -> float:
        """Area of the piece."""
        return _shoelace(self.vertices[None])[0]

    @property
    def bounds(self) -> tuple:
        """``(umin, wmin, umax, wmax)``."""
        lo, hi = self.vertices.min(0), self.vertices.max(0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    def to_shapely(self):
        """The piece as a :class:`shapely.Polygon`."""
        import shapely

        return shapely.Polygon(self.vertices)


class GraspSet:
    """The exact two-finger force-closure set of a polygon, as convex pieces.

    Build it with :func:`grasp_set`.  Pieces are stored in padded arrays for
    vectorised use (``local``, ``counts``) and offered as :class:`Piece`
    objects (``pieces``).  Pieces are sorted by cell ``(i, j)`` then kind.
    """

    #: whether the pieces are stored padded far beyond their vertex counts (clipped pieces)
    padded = False

    def __init__(self, polygon, alpha, tolerance, cells, kinds, local, counts, halfplanes,
                 whole=None, *, half_angle_deg=None):
        self.polygon = polygon
        self.alpha = float(alpha)
        # the angle as given, when given in degrees (not recomputed through radians)
        self._half_angle_deg = math.degrees(self.alpha) if half_angle_deg is None \
            else float(half_angle_deg)
        self.tolerance = tolerance
        self.cells = cells
        self.kinds = kinds
        self.local = local
        self.counts = counts
        self.halfplanes = halfplanes
        # True where the piece is its whole cell (no half-plane cuts it): on long
        # thin-edged outlines most pieces are, and their measures are closed-form
        self.whole = np.zeros(len(cells), bool) if whole is None else whole

    @property
    def half_angle_deg(self) -> float:
        """Friction-cone half-angle in degrees (as given, when given in degrees)."""
        return self._half_angle_deg

    @property
    def num_pieces(self) -> int:
        """Number of convex pieces."""
        return len(self.cells)

    @cached_property
    def origins(self) -> np.ndarray:
        """``(L_i, L_j)`` of each piece's cell, shape (P, 2)."""
        L = self.polygon.cumulative
        return np.stack([L[self.cells[:, 0]], L[self.cells[:, 1]]], axis=1)

    @cached_property
    def vertices(self) -> np.ndarray:
        """Global ``(u, w)`` vertices, padded with NaN, shape (P, 8, 2)."""
        return self.local + self.origins[:, None, :]

    @cached_property
    def areas(self) -> np.ndarray:
        """Area of each piece."""
        lens = self.polygon.edge_lengths
        out = lens[self.cells[:, 0]] * lens[self.cells[:, 1]]
        cut = np.flatnonzero(~self.whole)
        out[cut] = _shoelace(self.local[cut], self.counts[cut])
        return out

    @cached_property
    def bounds(self) -> np.ndarray:
        """``(umin, wmin, umax, wmax)`` of each piece, shape (P, 4)."""
        L = self.polygon.cumulative
        i, j = self.cells[:, 0], self.cells[:, 1]
        out = np.stack([L[i], L[j], L[i + 1], L[j + 1]], axis=1)
        cut = np.flatnonzero(~self.whole)
        v = self.local[cut] + self.origins[cut, None, :]  # NaN padding: fmin/fmax skip it
        out[cut] = np.concatenate([np.fmin.reduce(v, axis=1), np.fmax.reduce(v, axis=1)], axis=1)
        return out

    @cached_property
    def pieces(self) -> list:
        """The pieces as :class:`Piece` objects."""
        return [Piece(k, (int(c[0]), int(c[1])), KIND_NAMES[int(t)],
                      self.vertices[k, : self.counts[k]].copy(), self.halfplanes[k])
                for k, (c, t) in enumerate(zip(self.cells, self.kinds))]

    @cached_property
    def _cell_keys(self) -> np.ndarray:
        return self.cells[:, 0].astype(np.int64) * self.polygon.n + self.cells[:, 1]

    def pieces_in_cell(self, i: int, j: int) -> np.ndarray:
        """Indices of the pieces in cell ``(i, j)`` (zero, one or two)."""
        key = int(i) * self.polygon.n + int(j)
        lo, hi = np.searchsorted(self._cell_keys, [key, key + 1])
        return np.arange(lo, hi)

    def locate(self, u, w) -> np.ndarray:
        """Index of the piece holding each grasp strictly, or -1 (vectorised).

        ``u`` and ``w`` are arc lengths (any real, taken mod ``L``).  A grasp is
        held strictly when all four force-closure inequalities hold with the
        margin ``tolerance.fc(L)``.  A finger at a vertex (within
        ``tolerance.length(L)`` on either side of it) may use the cone of either
        incident edge.
        """
        P = self.polygon
        u = np.mod(np.asarray(u, dtype=float), P.perimeter)
        w = np.mod(np.asarray(w, dtype=float), P.perimeter)
        u, w = np.broadcast_arrays(u, w)
        shape = u.shape
        u, w = u.ravel(), w.ravel()
        out = np.full(u.shape, -1, dtype=np.int64)
        if self.num_pieces == 0:
            return out.reshape(shape)
        iu, su = P.edge_of(u)
        iw, sw = P.edge_of(w)
        tol = self.tolerance.length(P.perimeter)
        ou, at_u = _other_edge(P, iu, su, tol)
        ow, at_w = _other_edge(P, iw, sw, tol)
        cand = [(iu, iw), (ou, iw), (iu, ow), (ou, ow)]
        use = [np.ones_like(at_u), at_u, at_w, at_u & at_w]
        eps = self.tolerance.fc(P.perimeter)
        for (ci, cj), m in zip(cand, use):
            todo = m & (out < 0)
            if not todo.any():
                continue
            keys = ci[todo].astype(np.int64) * P.n + cj[todo]
            lo = np.searchsorted(self._cell_keys, keys, side="left")
            hi = np.searchsorted(self._cell_keys, keys, side="right")
            idx = np.flatnonzero(todo)
            for off in (0, 1):
                k = lo + off
                ok = k < hi
                kk = np.where(ok, k, 0)
                # unwrap u, w to the cell's own copy (a vertex on the seam is at L, not 0)
                L0 = self.origins[kk]
                uu = u[idx] + P.perimeter * np.round((L0[:, 0] - u[idx]) / P.perimeter)
                ww = w[idx] + P.perimeter * np.round((L0[:, 1] - w[idx]) / P.perimeter)
                H = self.halfplanes[kk]
                g = H[:, :, 0] * uu[:, None] + H[:, :, 1] * ww[:, None] + H[:, :, 2]
                hit = ok & np.all(g > eps, axis=1) & (out[idx] < 0)
                out[idx[hit]] = kk[hit]
        return out.reshape(shape)

    def contains(self, u, w) -> np.ndarray:
        """True where ``(u, w)`` is strictly force closure (vectorised)."""
        return self.locate(u, w) >= 0

    def lift(self, pieces, v) -> np.ndarray:
        """The copies ``v + kL`` of grasps ``v`` (K, 2) nearest to the cells of ``pieces`` (K,).

        Grasp-space points are unwrapped (any reals, taken mod ``L``); this puts
        each point into the cell copy of the piece that holds it, so that
        segments from the piece's own points stay inside one cell copy.
        """
        cum = self.polygon.cumulative
        ks = np.asarray(pieces)
        mid = 0.5 * (self.origins[ks] + np.stack([cum[self.cells[ks, 0] + 1],
                                                  cum[self.cells[ks, 1] + 1]], 1))
        return lift_near(v, mid, self.polygon.perimeter)

    def __repr__(self) -> str:
        return (f"GraspSet({self.polygon.name!r}, half_angle_deg={self.half_angle_deg:.6g}, "
                f"pieces={self.num_pieces})")


def grasp_set(polygon: Polygon, half_angle_deg=None, *, mu=None,
              tolerance: Tolerance | None = None, max_edges=MAX_EDGES) -> GraspSet:
    """Compute all force-closure pieces of a polygon.

    Parameters
    ----------
    polygon : Polygon
        The object.
    half_angle_deg : float, optional
        Friction-cone half-angle α in degrees, in (0, 90).
    mu : float, optional
        Friction coefficient μ = tan α (instead of ``half_angle_deg``).
    tolerance : Tolerance, optional
        Defaults to the polygon's tolerance.
    max_edges : int or None, default 5000
        Refuse polygons with more edges than this (the work grows like
        ``n**2``); ``None`` means no limit.

    Returns
    -------
    GraspSet

    Raises
    ------
    InvalidInputError
        If the half-angle or μ is out of range.
    TooLargeError
        If the polygon has more than ``max_edges`` edges.

    Examples
    --------
    >>> from icr_regrasp import Polygon
    >>> G = grasp_set(Polygon([[0, 0], [2, 0], [2, 1], [0, 1]]), 10)
    >>> sorted({p.cell for p in G.pieces})
    [(0, 2), (1, 3), (2, 0), (3, 1)]
    """
    alpha = half_angle(half_angle_deg, mu)
    check_size(polygon, max_edges)
    tol = tolerance or polygon.tolerance
    ca, sa = math.cos(alpha), math.sin(alpha)
    cos2a = math.cos(2 * alpha)
    L = polygon.perimeter
    lens = polygon.edge_lengths
    eps_len = tol.length(L)

    pairs = _pair_products(polygon, -(cos2a - tol.angle_slack))
    cum = polygon.cumulative
    parts = []
    for p0 in range(0, len(pairs[0]), _BLOCK):
        part = _block_pieces([x[p0:p0 + _BLOCK] for x in pairs], lens, ca, sa)
        if part is not None:
            parts.append(part)
    del pairs
    return GraspSet(polygon, alpha, tol, *_assemble(parts, lens, cum, eps_len),
                    half_angle_deg=half_angle_deg)


_RECT_ROWS = 1 << 13                      # rectangles written at once
_TEMPLATE = np.full(2 * _MAXV, np.nan)   # a cell rectangle (0,0) (l_i,0) (l_i,l_j) (0,l_j),
_TEMPLATE[[0, 1, 3, 6]] = 0.0            # NaN-padded; columns 2, 4 take l_i and 5, 7 l_j


def _rectangles(li, lj):
    """Cell rectangles ``(K, _MAXV, 2)`` of sides ``li`` × ``lj``, NaN-padded."""
    out = np.empty((len(li), 2 * _MAXV))
    for s in range(0, len(li), _RECT_ROWS):      # row blocks, written in cache
        o = out[s:s + _RECT_ROWS]
        o[:] = _TEMPLATE
        o[:, 2], o[:, 4], o[:, 5], o[:, 7] = li[s:s + _RECT_ROWS], li[s:s + _RECT_ROWS], \
            lj[s:s + _RECT_ROWS], lj[s:s + _RECT_ROWS]
    return out.reshape(len(li), _MAXV, 2)


def _pair_products(polygon, thr):
    """The candidate edge pairs ``(ii, jj)`` (row-major) and their dot products.

    Returns ``ii, jj`` and ``(v_j - v_i)·n_i, (v_j - v_i)·t_i, (v_j - v_i)·n_j,
    (v_j - v_i)·t_j, t_i·n_j, t_j·n_i, t_i·t_j`` per pair.  The products are
    entries of BLAS matrix products (whose rounding depends on the matrices'
    shapes and on BLAS's threads): the n × n products while they fit in
    ``_DENSE_BYTES`` (one buffer, reused, from which each pair's entries are
    gathered), otherwise rows × n blocks of ``_CHUNK`` entries, the blocks
    of the pre-filter.
    """
    nrm, tng, V, n = polygon.normals, polygon.tangents, polygon.vertices, polygon.n
    rows = max(1, _CHUNK // n)
    chunks = [(r0, min(n, r0 + rows)) for r0 in range(0, n, rows)]
    flat = []
    for r0, r1 in chunks:
        # pre-filter: the angle between n_i and -n_j is at most 2α (widened by
        # tolerance.angle_slack so that rounding never drops a pair; clipping decides)
        mask = nrm[r0:r1] @ nrm.T <= thr              # -(n_i·n_j) >= cos 2α - slack
        diag = np.arange(r0, r1)
        mask[diag - r0, diag] = False                 # i = j is never force closure
        flat.append(np.flatnonzero(mask) + r0 * n)
    f = np.concatenate(flat)                          # i n + j, row-major
    ii, jj = np.divmod(f, n)
    if 4 * 8 * n * n <= _DENSE_BYTES:
        ft = jj * n + ii                              # the transposed entries
        buf = np.empty((n, n))
        out = buf.ravel()
        np.matmul(nrm, V.T, out=buf)                  # [i, j] = v_j·n_i
        dVn = buf.diagonal().copy()
        dni, dnj = out.take(f), out.take(ft)
        dni -= dVn[ii]
        np.subtract(dVn[jj], dnj, out=dnj)
        np.matmul(tng, V.T, out=buf)                  # [i, j] = v_j·t_i
        dVt = buf.diagonal().copy()
        dti, dtj = out.take(f), out.take(ft)
        dti -= dVt[ii]
        np.subtract(dVt[jj], dtj, out=dtj)
        np.matmul(tng, nrm.T, out=buf)                # [i, j] = t_i·n_j
        tinj, tjni = out.take(f), out.take(ft)
        np.matmul(tng, tng.T, out=buf)                # [i, j] = t_i·t_j
        titj = out.take(f)
        return ii, jj, dni, dti, dnj, dtj, tinj, tjni, titj
    dVn = np.einsum("ik,ik->i", nrm, V)               # v_i·n_i
    dVt = np.einsum("ik,ik->i", tng, V)               # v_i·t_i
    out = [np.empty(len(f)) for _ in range(7)]
    p0 = 0
    for (r0, r1), fc in zip(chunks, flat):
        sl, g = slice(p0, p0 + len(fc)), fc - r0 * n
        p0 += len(fc)
        X = (nrm[r0:r1] @ V.T, tng[r0:r1] @ V.T, V[r0:r1] @ nrm.T, V[r0:r1] @ tng.T,
             tng[r0:r1] @ nrm.T, nrm[r0:r1] @ tng.T, tng[r0:r1] @ tng.T)
        for o, x in zip(out, X):
            o[sl] = x.ravel().take(g)
    dni, dti, dnj, dtj, tinj, tjni, titj = out
    dni -= dVn[ii]
    dti -= dVt[ii]
    np.subtract(dVn[jj], dnj, out=dnj)
    np.subtract(dVt[jj], dtj, out=dtj)
    return ii, jj, dni, dti, dnj, dtj, tinj, tjni, titj


def _block_pieces(pairs, lens, ca, sa):
    """The candidate pieces of one block of pairs, in (i, j, kind) order (or None).

    Returns a dict: ``pk`` (``2 * pair + kind`` of each candidate, i.e. the
    kinds whose four constraints all hold somewhere in the cell), ``cut``
    (True where some constraint cuts the cell), ``hp`` (3, 4, k): the
    constraints ``a s + b r + c > 0`` in local coordinates with the kind's
    sign, and ``ccut`` (4, #cut): which constraints cut.
    """
    ii, jj, dni, dti, dnj, dtj, tinj, tjni, titj = pairs
    N = len(ii)
    # d·c = K + r (t_j·c) - s (t_i·c) for c in (c_i+, c_i-, c_j+, c_j-); rows
    # 2 and 3 carry the compressive sign (-d inside C_j); expansive is the negation.
    # Constraint m of a compressive piece: K[m] + A[m] s + R[m] r > 0.
    K, A, R = np.empty((4, N)), np.empty((4, N)), np.empty((4, N))
    sdn, cdt, sdj, cdj = sa * dni, ca * dti, sa * dnj, ca * dtj
    np.add(sdn, cdt, out=K[0])
    np.subtract(sdn, cdt, out=K[1])
    np.add(sdj, cdj, out=K[2])
    np.subtract(sdj, cdj, out=K[3])
    np.negative(K[2:], out=K[2:])
    stn, ctt, stj = sa * tinj, ca * titj, sa * tjni
    A[0], A[1] = -ca, ca
    np.add(stn, ctt, out=A[2])
    np.subtract(stn, ctt, out=A[3])
    np.add(stj, ctt, out=R[0])
    np.subtract(stj, ctt, out=R[1])
    R[2], R[3] = -ca, ca
    li, lj = lens[ii], lens[jj]
    # extreme values of each constraint over the cell's corners
    gs, gr = A * li, R * lj
    gmax = np.maximum(gs, 0)
    gmax += K
    gmax += np.maximum(gr, 0)
    gmin = np.minimum(gs, 0, out=gs)
    gmin += K
    gmin += np.minimum(gr, 0, out=gr)
    # a constraint that fails at all four corners empties the cell; one that
    # fails at some corner cuts it (compressive: gmin < 0; expansive: gmax > 0)
    lo, hi = gmin < 0, gmax > 0
    ok = np.empty((N, 2), bool)
    np.logical_and.reduce(hi, axis=0, out=ok[:, 0])
    np.logical_and.reduce(lo, axis=0, out=ok[:, 1])
    pk = np.flatnonzero(ok)                             # (pair, kind), in order
    if len(pk) == 0:
        return None
    cuts = np.empty((N, 2), bool)
    np.logical_or.reduce(lo, axis=0, out=cuts[:, 0])
    np.logical_or.reduce(hi, axis=0, out=cuts[:, 1])
    p, kind = pk >> 1, pk & 1
    sign = 1.0 - 2.0 * kind
    hp = np.empty((3, 4, len(pk)))
    np.multiply(A[:, p], sign, out=hp[0])
    np.multiply(R[:, p], sign, out=hp[1])
    np.multiply(K[:, p], sign, out=hp[2])
    is_cut = cuts.ravel()[pk]
    cut = np.flatnonzero(is_cut)
    pc = p[cut]
    return {"i": ii[p], "j": jj[p], "kind": kind.astype(np.int8), "cut": is_cut, "hp": hp,
            "ccut": np.where(kind[cut].astype(bool), hi[:, pc], lo[:, pc]),
            "clip": hp[:, :, cut]}


def _clip_cells(hp, ccut, li, lj, eps_len):
    """Clip the cells ``li × lj`` by their cutting constraints.

    ``hp`` (3, 4, k) holds the constraints in local coordinates, ``ccut`` (4, k)
    which of them cut; returns the polygons, their vertex counts and which are
    not thin.
    """
    poly = _rectangles(li, lj)
    cnt = np.full(len(li), 4)
    for m in range(4):
        todo = ccut[m] & (cnt >= 3)
        if todo.any():
            sub = np.flatnonzero(todo)
            M = poly.shape[1]
            p2, c2 = _clip(poly[sub], cnt[sub], np.stack([hp[0, m, sub], hp[1, m, sub]], 1),
                           hp[2, m, sub], width=M if M >= _MAXV else M + 1)
            poly[sub], cnt[sub] = p2[:, :_MAXV], c2
    # clipped polygons are de-duplicated and measured; thin ones are dropped
    poly, cnt = _dedupe(poly, cnt, eps_len)
    area = _shoelace(poly, cnt)
    per = _perimeters(poly, cnt)
    good = (cnt >= 3) & (2 * area > eps_len * np.maximum(per, eps_len))
    return poly, cnt, good


def _assemble(parts, lens, cum, eps_len):
    """The pieces of all blocks: cells, kinds, local, counts, halfplanes, whole.

    The cut cells of every block are clipped together; the arrays are then
    written once, block by block, dropping the thin clipped pieces.
    """
    if not parts:
        return (np.zeros((0, 2), np.int64), np.zeros(0, np.int8), np.zeros((0, _MAXV, 2)),
                np.zeros(0, np.int64), np.zeros((0, 4, 3)), np.zeros(0, bool))

    def cat(key):
        return np.concatenate([q[key] for q in parts], axis=-1) if len(parts) > 1 else parts[0][key]

    ci, cj, cuts = cat("i"), cat("j"), cat("cut")
    cut = np.flatnonzero(cuts)
    keep = np.ones(len(ci), bool)
    poly = cnt = None
    if len(cut):
        poly, cnt, good = _clip_cells(cat("clip"), cat("ccut"), lens[ci[cut]], lens[cj[cut]],
                                      eps_len)
        keep[cut] = good
        poly, cnt = poly[good], cnt[good]
    sel = np.flatnonzero(keep)
    P = len(sel)
    cells = np.empty((P, 2), np.int64)
    cells[:, 0], cells[:, 1] = ci[sel], cj[sel]
    kinds = cat("kind")[sel]
    whole = ~cuts[sel]
    local = _rectangles(lens[cells[:, 0]], lens[cells[:, 1]])
    counts = np.full(P, 4, np.int64)
    if poly is not None:
        dc = np.flatnonzero(~whole)
        local[dc], counts[dc] = poly, cnt
    # half-planes in global coordinates: a u + b w + c > 0
    H = np.empty((P, 4, 3))
    pos = src = 0
    for q in parts:
        hp = q["hp"]
        k = hp.shape[2]
        kb = keep[src:src + k]
        src += k
        if not kb.all():
            hp = hp[:, :, kb]
        d = H[pos:pos + hp.shape[2]]
        pos += hp.shape[2]
        d[:, :, 0], d[:, :, 1] = hp[0].T, hp[1].T
        Li, Lj = cum[cells[pos - len(d):pos, 0]], cum[cells[pos - len(d):pos, 1]]
        d[:, :, 2] = (hp[2] - hp[0] * Li - hp[1] * Lj).T
    parts.clear()
    return cells, kinds, local, counts, H, whole


def is_force_closure(polygon: Polygon, u, w, half_angle_deg=None, *, mu=None, tolerance=None):
    """Direct two-finger force-closure test of grasps ``(u, w)`` (vectorised).

    Evaluates the cone conditions of DESIGN.md on the contact points, without
    the pieces.  A finger at a vertex (within the length tolerance on either
    side of it) may use either incident edge's cone.  This is the reference
    that :meth:`GraspSet.contains` agrees with.

    Examples
    --------
    >>> from icr_regrasp import Polygon
    >>> P = Polygon([[0, 0], [2, 0], [2, 1], [0, 1]])
    >>> is_force_closure(P, [1.0, 1.0], [4.0, 4.5], 10).tolist()   # opposite points; skewed
    [True, False]
    """
    alpha = half_angle(half_angle_deg, mu)
    tol = tolerance or polygon.tolerance
    L = polygon.perimeter
    u = np.mod(np.asarray(u, dtype=float), L)
    w = np.mod(np.asarray(w, dtype=float), L)
    u, w = np.broadcast_arrays(u, w)
    p, q = polygon.point_at(u), polygon.point_at(w)
    d = q - p
    iu, su = polygon.edge_of(u)
    iw, sw = polygon.edge_of(w)
    eps = tol.fc(L)
    ou, _ = _other_edge(polygon, iu, su, tol.length(L))
    ow, _ = _other_edge(polygon, iw, sw, tol.length(L))
    res = np.zeros(u.shape, bool)
    for ei in (iu, ou):
        for ej in (iw, ow):
            res |= _cones_ok(polygon, d, ei, ej, alpha, eps)
    res &= np.hypot(d[..., 0], d[..., 1]) > eps
    return res


def _other_edge(polygon, i, s, tol):
    """The other edge incident to the vertex a contact is at (within ``tol``), else ``i``.

    A contact within ``tol`` after vertex ``v_i`` is at ``v_i`` (other edge
    ``i - 1``); one within ``tol`` before ``v_{i+1}`` is at ``v_{i+1}`` (other edge
    ``i + 1``), so that rounding on either side of a vertex, and across the seam,
    gives the same answer.
    """
    start = s <= tol
    end = ~start & (s >= polygon.edge_lengths[i] - tol)
    other = np.where(start, i - 1, np.where(end, i + 1, i)) % polygon.n
    return other, start | end


def _cones_ok(polygon, d, ei, ej, alpha, eps):
    n_i, n_j = polygon.normals[ei], polygon.normals[ej]
    t_i, t_j = polygon.tangents[ei], polygon.tangents[ej]
    ca, sa = math.cos(alpha), math.sin(alpha)

    def inside(x, nn, tt):
        return ((x * (sa * nn + ca * tt)).sum(-1) > eps) & ((x * (sa * nn - ca * tt)).sum(-1) > eps)

    comp = inside(d, n_i, t_i) & inside(-d, n_j, t_j)
    expa = inside(-d, n_i, t_i) & inside(d, n_j, t_j)
    return comp | expa


def check_size(polygon: Polygon, max_edges=MAX_EDGES) -> None:
    """Raise :class:`TooLargeError` if the polygon has more than ``max_edges`` edges.

    Examples
    --------
    >>> from icr_regrasp import Polygon
    >>> check_size(Polygon([[0, 0], [1, 0], [1, 1], [0, 1]]), 3)
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.TooLargeError: polygon has 4 edges, more than max_edges=3; pass max_edges=4 or more (CLI: --max-edges) to allow it
    """
    if max_edges is None:
        return
    if isinstance(max_edges, bool) or not isinstance(max_edges, (int, np.integer)) or max_edges < 3:
        raise InvalidInputError(f"max_edges must be an integer >= 3 or None, got {max_edges!r}")
    if polygon.n > max_edges:
        raise TooLargeError(f"polygon has {polygon.n} edges, more than max_edges={max_edges}; "
                            f"pass max_edges={polygon.n} or more (CLI: --max-edges) to allow it")


def estimate_work(polygon: Polygon, half_angle_deg) -> dict:
    """The size of a build, estimated from the edge normals before any building.

    ``pairs`` is the number of ordered edge pairs ``(i, j)`` that pass the 2α
    pre-filter of :func:`grasp_set` (the angle between ``n_i`` and ``-n_j``
    at most 2α), counted exactly by sorting the normals' directions
    (``O(n log n)`` time, ``O(n)`` memory); ``pieces`` bounds the number of
    force-closure pieces (two kinds per pair) and ``edges`` the number of
    switching edges (pairs of pieces sharing an edge of the polygon).

    Examples
    --------
    >>> P = Polygon([[0, 0], [2, 0], [2, 1], [0, 1]])
    >>> estimate_work(P, 10)
    {'pairs': 4, 'pieces': 8, 'edges': 8}
    """
    alpha = half_angle(half_angle_deg)
    nrm = polygon.normals
    theta = np.mod(np.arctan2(nrm[:, 1], nrm[:, 0]), 2 * np.pi)
    slack = polygon.tolerance.angle_slack
    beta = math.acos(max(-1.0, min(1.0, math.cos(2 * alpha) - slack)))
    opposite = np.sort(np.mod(theta + np.pi, 2 * np.pi))
    ring = np.concatenate([opposite - 2 * np.pi, opposite, opposite + 2 * np.pi])
    per_edge = (np.searchsorted(ring, theta + beta, side="right")
                - np.searchsorted(ring, theta - beta, side="left"))
    per_edge = np.minimum(per_edge, polygon.n - 1)   # i = j is never a pair
    pairs = int(per_edge.sum())
    pieces = 2 * per_edge.astype(np.int64)
    return {"pairs": pairs, "pieces": 2 * pairs, "edges": int((pieces * (pieces - 1)).sum())}


def check_work(polygon: Polygon, half_angle_deg, max_work=MAX_WORK) -> dict:
    """Refuse a build whose :func:`estimate_work` exceeds ``max_work`` candidate pairs.

    Returns the estimate.  ``max_work=None`` means no limit (the estimate is
    still returned).

    Raises
    ------
    TooLargeError
        If the estimated pairs exceed ``max_work``; the message says what to change.

    Examples
    --------
    >>> from icr_regrasp import Polygon
    >>> check_work(Polygon([[0, 0], [2, 0], [2, 1], [0, 1]]), 10, max_work=3)
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.TooLargeError: polygon at half-angle 10°: the build would examine 4 candidate edge pairs (up to 8 pieces), more than max_work=3; pass max_work=4 or more (CLI: --max-work), or use a smaller half-angle or fewer edges
    """
    if max_work is not None and (isinstance(max_work, bool) or not isinstance(max_work, (int, np.integer))
                                 or max_work < 1):
        raise InvalidInputError(f"max_work must be an integer >= 1 or None, got {max_work!r}")
    est = estimate_work(polygon, half_angle_deg)
    if max_work is not None and est["pairs"] > max_work:
        raise TooLargeError(
            f"{polygon.name} at half-angle {float(half_angle_deg):g}°: the build would examine "
            f"{est['pairs']} candidate edge pairs (up to {est['pieces']} pieces), more than "
            f"max_work={max_work}; pass max_work={est['pairs']} or more (CLI: --max-work), "
            "or use a smaller half-angle or fewer edges")
    return est


# ---------------------------------------------------------------- helpers
def _any4(mask):
    """``mask.any(axis=1)`` of a C-contiguous (N, 4) bool array, read as one uint32 per row.

    numpy's reduction along a short last axis is slow; the four bytes of a row
    are non-zero exactly when one of them is True.
    """
    mask = np.ascontiguousarray(mask)
    return mask.view(np.uint32).reshape(-1) != 0


def _clip(poly, cnt, a, c, *, width=None):
    """Clip convex polygons (B, M, 2) by half-planes ``a·x + c >= 0`` (vectorised S–H).

    Returns ``(out, counts)``.  ``out`` has ``width`` columns (default: ``M``, or one
    more when a piece gains a vertex); :func:`grasp_set`'s pieces use ``M + 1`` up to
    :data:`_MAXV` (a clipped rectangle never needs more).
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


def _dedupe(poly, cnt, eps):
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


def _shoelace(poly, cnt=None):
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


def _perimeters(poly, cnt):
    p = np.nan_to_num(poly)
    M = p.shape[1]
    k = np.arange(M)
    nxt = (k[None, :] + 1) % np.maximum(cnt, 1)[:, None]
    pn = np.take_along_axis(p, nxt[..., None], axis=1)
    valid = k[None, :] < cnt[:, None]
    return np.where(valid, np.hypot(*(pn - p).transpose(2, 0, 1)), 0.0).sum(axis=1)
