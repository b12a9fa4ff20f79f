"""The construction of the force-closure pieces ``G_ij`` of a polygon, and the size of a build.

For contacts on edges ``E_i`` and ``E_j`` the four cone conditions of each kind
(:mod:`icr_regrasp.grasp.closure`) are linear inequalities in the local
coordinates ``(s, r)`` of the cell ``[0, l_i] × [0, l_j]``: the edge pairs that pass
a 2α pre-filter of their normals are taken in blocks, each kind whose four
constraints hold somewhere in the cell is a candidate, and the cells that some
constraint cuts are clipped (:mod:`icr_regrasp.grasp.clipping`); thin clipped
pieces are dropped.  The pair products are BLAS matrix products, taken the same
way whatever the blocks (:func:`build_pieces`).  :func:`estimate_work` counts the
pairs of the pre-filter before any building, :func:`check_size` and
:func:`check_work` refuse builds that are too large.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.cancel import checkpoint
from ..core.errors import InvalidInputError, TooLargeError
from ..core.options import MAX_EDGES, MAX_WORK
from ..geometry.polygon import Polygon
from .clipping import clip, dedupe, perimeters, shoelace
from .closure import half_angle

__all__ = ["build_pieces", "check_size", "estimate_work", "check_work"]

_MAXV = 8               # a rectangle clipped by 4 half-planes has at most 8 vertices
_CHUNK = 1 << 21        # edge pairs pre-filtered at once (bounds memory for large n)
_DENSE_BYTES = 1 << 29  # up to this, the n × n pair products are made once (n <= 4096)
_BLOCK = 1 << 15        # candidate pairs whose pieces are made at once (temporaries stay in cache)
_RECT_ROWS = 1 << 13    # rectangles written at once
_TEMPLATE = np.full(2 * _MAXV, np.nan)   # a cell rectangle (0,0) (l_i,0) (l_i,l_j) (0,l_j),
_TEMPLATE[[0, 1, 3, 6]] = 0.0            # NaN-padded; columns 2, 4 take l_i and 5, 7 l_j


def build_pieces(polygon: Polygon, alpha, tolerance):
    """All force-closure pieces of ``polygon`` at cone half-angle ``alpha`` (radians), as arrays.

    Returns ``(cells, kinds, local, counts, halfplanes, whole)``: per piece its cell
    ``(i, j)``, its kind, its local vertices (NaN-padded to 8) and
    their count, its four half-planes in global coordinates and whether it is its
    whole cell, sorted by cell then kind (the fields of a
    :class:`~icr_regrasp.grasp.pieces.GraspSet`).
    """
    tol = tolerance
    ca, sa = math.cos(alpha), math.sin(alpha)
    cos2a = math.cos(2 * alpha)
    L = polygon.perimeter
    lens = polygon.edge_lengths
    eps_len = tol.length(L)

    pairs = _pair_products(polygon, -(cos2a - tol.angle_slack))
    cum = polygon.cumulative
    parts = []
    for p0 in range(0, len(pairs[0]), _BLOCK):
        checkpoint()
        part = _block_pieces([x[p0:p0 + _BLOCK] for x in pairs], lens, ca, sa)
        if part is not None:
            parts.append(part)
    del pairs
    return _assemble(parts, lens, cum, eps_len)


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
    pre-filter of :func:`~icr_regrasp.grasp.pieces.grasp_set` (the angle between ``n_i`` and ``-n_j``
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
            p2, c2 = clip(poly[sub], cnt[sub], np.stack([hp[0, m, sub], hp[1, m, sub]], 1),
                           hp[2, m, sub], width=M if M >= _MAXV else M + 1)
            poly[sub], cnt[sub] = p2[:, :_MAXV], c2
    # clipped polygons are de-duplicated and measured; thin ones are dropped
    poly, cnt = dedupe(poly, cnt, eps_len)
    area = shoelace(poly, cnt)
    per = perimeters(poly, cnt)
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
