"""The switching edges of a hand's labelled graph: exact switch intervals with a separation.

A switch keeps ``f`` at ``c``, releases ``g`` at ``x`` and places ``h`` at ``y``:
``(c, x)`` in a node of ``{f, g}``, ``(c, y)`` in a node of ``{f, h}``, and
``|x − y|_circ ≥ d``.  For two convex pieces ``A`` and ``B`` the cross-sections
``[x_lo(c), x_hi(c)]`` and ``[y_lo(c), y_hi(c)]`` have concave upper and convex
lower ends, piecewise linear with breaks at the pieces' vertices.  A separated
choice with ``d ≤ x − y ≤ L − d`` exists at ``c`` iff ``x_hi − y_lo ≥ d`` and
``x_lo − y_hi ≤ L − d``: two concave conditions, so the feasible ``c`` form one
interval, found exactly from the values at the break points (linear in
between; the other case likewise).  An edge exists iff, for some pair of
pieces, that interval is longer than the length tolerance.  With ``d = 0`` the
separation is void and the edges are the projection overlaps of the kept
finger, found by the free graph's sweep.
"""

from __future__ import annotations

import numpy as np

from ..hand.model import FINGERS
from .base import PAIRS
from .free import sweep_overlaps

__all__ = ["kept_axes", "switch_intervals", "switch_points", "free_edges", "separated_edges",
           "SWITCH_FRACTIONS"]

_CHUNK = 4000   # piece pairs examined at once by the exact switch intervals

#: where :func:`switch_points` puts candidates inside each interval (never its ends)
SWITCH_FRACTIONS = (0.5, 0.25, 0.75, 0.125, 0.875)


def kept_axes(f):
    """The two pairs holding finger ``f`` and f's axis (0 = u, 1 = w) in each.

    Examples
    --------
    >>> kept_axes(2)
    (((1, 2), 1), ((2, 3), 0))
    """
    out = tuple((p, p.index(f)) for p in PAIRS if f in p)
    return out


def _cross(V, cnt, axis, c):
    """Cross-sections ``[lo, hi]`` of padded convex polygons ``V`` (K, M, 2) at ``coord[axis] = c``.

    ``c`` has shape (K, T); returns ``(lo, hi)`` of shape (K, T) (NaN where the line misses).
    Every edge whose parameter ``t = (c − x_a) / (x_b − x_a)`` lies in ``[0, 1]`` gives
    ``y_a + t (y_b − y_a)``; a vertex on the line gives its own ``y`` (which adds
    something only when its outgoing edge lies on the line: otherwise that edge gives
    the same value at ``t = 0``).  Padding (NaN) and edges on a line ``c = const``
    (``t`` infinite or NaN) give nothing.
    """
    K, M, _ = V.shape
    k = np.arange(M)
    nxt = (k[None, :] + 1) % np.maximum(cnt, 1)[:, None]
    W = V[np.arange(K)[:, None], nxt]
    Vt, Wt = V.transpose(1, 0, 2), W.transpose(1, 0, 2)       # (M, K, 2): one edge a slice
    xa = Vt[..., axis, None]                                     # (M, K, 1)
    ya = Vt[..., 1 - axis, None]
    dx, dy = Wt[..., axis, None] - xa, Wt[..., 1 - axis, None] - ya
    vert = dx == 0                                               # edges on a line c = const
    any_vert = vert.any(axis=(1, 2))
    lo = np.full(c.shape, np.inf)
    hi = np.full(c.shape, -np.inf)
    with np.errstate(invalid="ignore", divide="ignore"):
        for m in range(M):
            t = c - xa[m]
            t /= dx[m]
            ok = t >= 0
            ok &= t <= 1
            t *= dy[m]
            t += ya[m]                                           # y = y_a + t (y_b - y_a)
            np.minimum(lo, t, out=lo, where=ok)
            np.maximum(hi, t, out=hi, where=ok)
            if any_vert[m]:
                on_v = vert[m] & (xa[m] == c)
                np.minimum(lo, ya[m], out=lo, where=on_v)
                np.maximum(hi, ya[m], out=hi, where=on_v)
    bad = ~np.isfinite(lo)
    lo[bad], hi[bad] = np.nan, np.nan
    return lo, hi


def _superlevel(cs, vals, m0):
    """``[lo, hi]`` where a concave piecewise-linear function (values at sorted ``cs``) is >= m0."""
    pos = vals >= m0
    anyp = pos.any(axis=1)
    T = cs.shape[1]
    k1 = np.argmax(pos, axis=1)
    k2 = T - 1 - np.argmax(pos[:, ::-1], axis=1)
    r = np.arange(len(cs))

    def cross(ka, kb):
        ca, cb, va, vb = cs[r, ka], cs[r, kb], vals[r, ka], vals[r, kb]
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.where(vb != va, (m0 - va) / (vb - va), 0.0)
        return ca + np.clip(t, 0, 1) * (cb - ca)

    lo = np.where(k1 > 0, cross(np.maximum(k1 - 1, 0), k1), cs[r, 0])
    hi = np.where(k2 < T - 1, cross(k2, np.minimum(k2 + 1, T - 1)), cs[r, T - 1])
    lo = np.where(anyp, lo, np.nan)
    hi = np.where(anyp, hi, np.nan)
    return lo, hi


def switch_intervals(GA, A, axA, GB, B, axB, d, *,  # noqa: PLR0913  # the arrays are the data
                     chunk=_CHUNK, witness=True):
    """For piece pairs ``(A[k], B[k])``: the ``c`` interval of separated switches and a witness.

    ``A`` are pieces of ``GA`` with the kept finger on axis ``axA``, ``B`` of
    ``GB`` on ``axB``.  Returns ``(lo, hi, witness)``: the longest of the two
    separation cases' intervals of ``c`` (NaN where empty or not longer than
    the tolerance) and, per pair, ``(c, x, y)`` at its middle with ``x``
    strictly inside ``A``'s cross-section, ``y`` inside ``B``'s and
    ``d ≤ |x − y|_circ``.

    Pairs whose released and placed ranges (the pieces' bounding boxes) are
    at least ``d`` apart everywhere need no cross-sections: their interval is
    the whole overlap of the kept finger's ranges.  Pairs whose ranges are
    never ``d`` apart have none.  Only the others are computed from the
    break points (:func:`_exact_intervals`).  ``witness=False`` leaves the
    witnesses of the first kind NaN (they cost a cross-section each).
    """
    K = len(A)
    lo, hi = np.full(K, np.nan), np.full(K, np.nan)
    wit = np.full((K, 3), np.nan)
    if K == 0:
        return lo, hi, wit
    c_lo, c_hi, trivial, mixed = _classify(GA, A, axA, GB, B, axB, d)
    t = np.flatnonzero(trivial)
    if len(t):
        lo[t], hi[t] = c_lo[t], c_hi[t]
    if len(t) and witness:
        wit[t] = _middle_witness(GA, A[t], axA, GB, B[t], axB, c_lo[t], c_hi[t])
    m = np.flatnonzero(mixed)
    if len(m):
        lo[m], hi[m], wit[m] = _exact_intervals(GA, A[m], axA, GB, B[m], axB, d, chunk=chunk)
    return lo, hi, wit


def switch_points(GA, A, axA, GB, B, axB, d, lo, hi, *,  # noqa: PLR0913, PLR0917  # arrays
                  fractions=SWITCH_FRACTIONS):
    """Candidate switches ``(c, x, y)`` of piece pairs ``(A[k], B[k])`` inside their ``c``
    intervals ``[lo, hi]`` (from :func:`switch_intervals`; NaN rows give none).

    ``c`` at each of ``fractions`` (strictly between 0 and 1) of ``[lo, hi]``; ``x`` and
    ``y`` at each fraction of ``A``'s and ``B``'s cross-sections there, so every candidate
    is strictly inside both pieces; kept are those with ``|x − y|_circ ≥ d`` and ``y``
    apart from ``x`` and ``c`` (more than the tolerance).  Returns ``(points (n, 3),
    pair (n,))``, in the order of the pairs, then of ``fractions`` (``c``, ``x``, ``y``).
    """
    L = GA.polygon.perimeter
    eps = GA.tolerance.length(L)
    fr = np.asarray(fractions, dtype=float)
    idx = np.flatnonzero(np.isfinite(lo) & np.isfinite(hi) & (hi - lo > eps))
    if not len(idx):
        return np.zeros((0, 3)), np.zeros(0, np.int64)
    A, B = np.asarray(A)[idx], np.asarray(B)[idx]
    ca, cb = GA.counts[A], GB.counts[B]
    M = _width(ca, cb)
    c = lo[idx, None] + (hi - lo)[idx, None] * fr[None, :]                    # (K, T)
    x0, x1 = _cross(_kept_first(GA, A, axA, M), ca, 0, c)
    y0, y1 = _cross(_kept_first(GB, B, axB, M), cb, 0, c)
    K, T = c.shape
    X = x0[..., None] + (x1 - x0)[..., None] * fr                             # (K, T, F)
    Y = y0[..., None] + (y1 - y0)[..., None] * fr
    F = len(fr)
    C = np.broadcast_to(c[:, :, None, None], (K, T, F, F))
    X = np.broadcast_to(X[:, :, :, None], (K, T, F, F))
    Y = np.broadcast_to(Y[:, :, None, :], (K, T, F, F))

    def circ(a, b):
        r = np.mod(a - b, L)
        return np.minimum(r, L - r)

    with np.errstate(invalid="ignore"):
        ok = (x1 - x0 > eps)[..., None, None] & (y1 - y0 > eps)[..., None, None] \
            & (circ(X, Y) >= d) & (circ(X, Y) > eps) & (circ(Y, C) > eps)
    pts = np.stack([C[ok], X[ok], Y[ok]], axis=1)
    pair = np.broadcast_to(idx[:, None, None, None], (K, T, F, F))[ok]
    return pts, pair


def _classify(GA, A, axA, GB, B, axB, d):
    """``(c_lo, c_hi, trivial, mixed)`` of :func:`switch_intervals` from the bounding boxes."""
    L = GA.polygon.perimeter
    eps = GA.tolerance.length(L)
    ba, bb = GA.bounds[A], GB.bounds[B]
    c_lo = np.maximum(ba[:, axA], bb[:, axB])
    c_hi = np.minimum(ba[:, 2 + axA], bb[:, 2 + axB])
    long = c_hi - c_lo > eps
    if d == 0:
        return c_lo, c_hi, long, np.zeros(len(A), bool)
    # the range of x - y over the boxes, and the circular distances it takes
    a = ba[:, 1 - axA] - bb[:, 3 - axB]
    b = ba[:, 3 - axA] - bb[:, 1 - axB]
    a_l, b_l = a / L, b / L
    has_zero = np.floor(b_l) >= np.ceil(a_l)                 # some kL in [a, b]
    has_half = np.floor(b_l - 0.5) >= np.ceil(a_l - 0.5)     # some kL + L/2 in [a, b]
    ra, rb = np.mod(np.abs(a), L), np.mod(np.abs(b), L)
    ra, rb = np.minimum(ra, L - ra), np.minimum(rb, L - rb)  # circular distances of a, b
    cmin = np.where(has_zero, 0.0, np.minimum(ra, rb))
    cmax = np.where(has_half, L / 2, np.maximum(ra, rb))
    trivial = (cmin >= d + eps) & long
    mixed = ~trivial & (cmax >= d + eps) & long
    return c_lo, c_hi, trivial, mixed


def _kept_first(G, idx, ax, M):
    """Vertices of pieces ``idx`` (padded to ``M``) with the kept finger's coordinate first."""
    V = G.vertices[idx, :M]
    return V if ax == 0 else V[..., ::-1]


def _width(*counts):
    return max([int(c.max()) for c in counts if len(c)] or [1])


def _middle_witness(GA, A, axA, GB, B, axB, c_lo, c_hi):
    """Witnesses ``(c, x, y)`` of pairs whose whole kept range is separated: the middles."""
    ca, cb = GA.counts[A], GB.counts[B]
    M = _width(ca, cb)
    return _middle_arrays(_kept_first(GA, A, axA, M), ca, _kept_first(GB, B, axB, M), cb,
                          c_lo, c_hi, GA.polygon.perimeter)


def _middle_arrays(VA, ca, VB, cb, c_lo, c_hi, L):  # noqa: PLR0913, PLR0917  # the arrays
    """:func:`_middle_witness` on polygons given with the kept coordinate first.

    ``c`` and ``x`` are the middles; ``y`` is the middle of the longest part of
    ``B``'s cross-section once cut at every copy (mod ``L``) of ``x`` and ``c``
    (:func:`apart_middle`), so the placed finger is strictly apart from both
    fingers in contact even where the two pieces' cross-sections coincide
    (no minimum separation).
    """
    c = 0.5 * (c_lo + c_hi)
    x0, x1 = _cross(VA, ca, 0, c[:, None])
    y0, y1 = _cross(VB, cb, 0, c[:, None])
    x = 0.5 * (x0[:, 0] + x1[:, 0])
    y = apart_middle(y0[:, 0], y1[:, 0], np.stack([x, c], axis=1), L)
    return np.stack([c, x, y], axis=1)


def apart_middle(lo, hi, points, L):
    """The middle of the longest part of each ``(lo, hi)`` cut at every copy of ``points``.

    Parameters
    ----------
    lo, hi : ndarray, shape (K,)
        Open intervals (``hi - lo < L``).
    points : ndarray, shape (K, P)
        Positions to keep away from, taken mod ``L``.
    L : float
        The period (the perimeter).

    Returns
    -------
    ndarray, shape (K,)
        A point strictly inside each interval and strictly apart from every copy
        ``points + kL``: half the longest free part away from the nearest.

    Examples
    --------
    >>> apart_middle(np.array([0.0]), np.array([4.0]), np.array([[2.0, 11.0]]), 10.0)
    array([3.])
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    pts = np.asarray(points, float)
    first = pts + L * np.ceil((lo[:, None] - pts) / L)           # the first copy >= lo
    cuts = np.concatenate([first, first + L], axis=1)
    cuts = np.where((cuts > lo[:, None]) & (cuts < hi[:, None]), cuts, hi[:, None])
    ends = np.sort(np.concatenate([lo[:, None], cuts, hi[:, None]], axis=1), axis=1)
    k = np.argmax(np.diff(ends, axis=1), axis=1)
    rows = np.arange(len(lo))
    return 0.5 * (ends[rows, k] + ends[rows, k + 1])


def _exact_intervals(GA, A, axA, GB, B, axB, d, *, chunk=_CHUNK):
    """:func:`switch_intervals` from the break points (concave piecewise-linear conditions)."""
    L = GA.polygon.perimeter
    eps = GA.tolerance.length(L)
    ca, cb = GA.counts[A], GB.counts[B]
    M = _width(ca, cb)
    VA, VB = _kept_first(GA, A, axA, M), _kept_first(GB, B, axB, M)
    ba, bb = GA.bounds[A], GB.bounds[B]
    c_lo = np.maximum(ba[:, axA], bb[:, axB])
    c_hi = np.minimum(ba[:, 2 + axA], bb[:, 2 + axB])
    lo, hi, case = _exact_arrays(VA, ca, VB, cb, c_lo, c_hi, d, L, eps, chunk=chunk)
    return lo, hi, _exact_witness(VA, ca, VB, cb, d, L, lo, hi, case)


def _exact_arrays(VA, ca, VB, cb, c_lo, c_hi,  # noqa: PLR0913, PLR0917  # the arrays are the data
                  d, L, eps, *, chunk=_CHUNK):
    """The intervals of :func:`_exact_intervals` and the separation case each comes from.

    ``VA`` (K, M, 2), ``VB`` the pieces of each pair with the kept finger's coordinate
    first, ``ca``, ``cb`` their vertex counts, ``[c_lo, c_hi]`` the overlap of their kept
    ranges.  Both pieces are cut at the same break points, in one batch.
    """
    K = len(ca)
    out_lo, out_hi = np.full(K, np.nan), np.full(K, np.nan)
    out_case = np.zeros(K, np.int64)
    # many pairs of pieces with at most four vertices each (most) are padded to four only:
    # padding adds break points at c_hi, which changes no result
    small = np.maximum(ca, cb) <= 4
    if small.sum() < 512 or small.all():      # not worth a second block
        small[:] = VA.shape[1] <= 4
    parts = [np.flatnonzero(small), np.flatnonzero(~small)]
    blocks = [(p[k0:k0 + chunk], 4 if i == 0 else VA.shape[1])
              for i, p in enumerate(parts) for k0 in range(0, len(p), chunk)]
    for sl, M in blocks:
        n = len(sl)
        VA_, VB_, lo_, hi_ = VA[sl, :M], VB[sl, :M], c_lo[sl, None], c_hi[sl, None]
        brk = np.concatenate([VA_[:, :, 0], VB_[:, :, 0], lo_, hi_], axis=1)
        brk = np.where(np.isnan(brk), hi_, brk)
        brk = np.sort(np.clip(brk, lo_, hi_), axis=1)
        x01 = _cross(np.concatenate([VA_, VB_]), np.concatenate([ca[sl], cb[sl]]), 0,
                     np.concatenate([brk, brk]))
        (xlo, ylo), (xhi, yhi) = (np.split(v, 2) for v in x01)
        g = np.stack([xhi - ylo - d, (L - d) - (xlo - yhi), yhi - xlo - d, (L - d) - (ylo - xhi)])
        g = np.nan_to_num(g, nan=-np.inf).reshape(4 * n, -1)
        sup_lo, sup_hi = (v.reshape(4, n) for v in _superlevel(np.tile(brk, (4, 1)), g, eps))
        best_lo = np.full(n, np.nan)
        best_hi = np.full(n, np.nan)
        best_case = np.zeros(n, np.int64)
        for case in (0, 1):
            l1, l2 = sup_lo[2 * case], sup_lo[2 * case + 1]
            h1, h2 = sup_hi[2 * case], sup_hi[2 * case + 1]
            lo, hi = np.fmax(l1, l2), np.fmin(h1, h2)
            lo = np.where(np.isnan(l1) | np.isnan(l2), np.nan, lo)
            better = (hi - lo > np.nan_to_num(best_hi - best_lo, nan=-np.inf))
            better &= ~np.isnan(lo)
            best_lo = np.where(better, lo, best_lo)
            best_hi = np.where(better, hi, best_hi)
            best_case = np.where(better, case, best_case)
        good = best_hi - best_lo > eps
        best_lo[~good] = np.nan
        best_hi[~good] = np.nan
        out_lo[sl], out_hi[sl], out_case[sl] = best_lo, best_hi, best_case
    return out_lo, out_hi, out_case


def _exact_witness(VA, ca, VB, cb, d, L,  # noqa: PLR0913, PLR0917  # the arrays are the data
                   lo, hi, case):
    """Witnesses ``(c, x, y)`` of :func:`_exact_arrays`' intervals (NaN where there is none)."""
    wit = np.full((len(ca), 3), np.nan)
    g = np.flatnonzero(~np.isnan(lo))
    if not len(g):
        return wit
    c = 0.5 * (lo[g] + hi[g])
    x0, x1 = _cross(VA[g], ca[g], 0, c[:, None])
    y0, y1 = _cross(VB[g], cb[g], 0, c[:, None])
    x0, x1, y0, y1 = x0[:, 0], x1[:, 0], y0[:, 0], y1[:, 0]
    sg = np.where(case[g] == 0, 1.0, -1.0)
    # delta = sg * (x - y) in [max(d, lo_delta), min(L - d, hi_delta)]
    dlo = np.where(sg > 0, x0 - y1, y0 - x1)
    dhi = np.where(sg > 0, x1 - y0, y1 - x0)
    delta = 0.5 * (np.maximum(d, dlo) + np.minimum(L - d, dhi))
    # x - y = sg * delta: x in [x0, x1] and [y0 + sg*delta, y1 + sg*delta]
    xl = np.maximum(x0, y0 + sg * delta)
    xh = np.minimum(x1, y1 + sg * delta)
    x = 0.5 * (xl + xh)
    wit[g] = np.stack([c, x, x - sg * delta], axis=1)
    return wit


def _candidate_pairs(SA, axA, SB, axB, eps):
    """Piece pairs of two pair spaces whose kept-finger ranges overlap in positive length."""
    GA, GB = SA.grasps, SB.grasps
    ea, eb = GA.cells[:, axA], GB.cells[:, axB]
    ob = np.argsort(eb, kind="stable")
    lo = np.searchsorted(eb[ob], ea, side="left")
    hi = np.searchsorted(eb[ob], ea, side="right")
    cnt = hi - lo
    A = np.repeat(np.arange(len(ea)), cnt)
    start = np.repeat(lo - np.r_[0, np.cumsum(cnt)[:-1]], cnt) if len(cnt) else np.zeros(0, int)
    B = ob[np.arange(len(A)) + start] if len(A) else np.zeros(0, np.int64)
    ba, bb = GA.bounds, GB.bounds
    ov = np.minimum(ba[A, 2 + axA], bb[B, 2 + axB]) - np.maximum(ba[A, axA], bb[B, axB])
    keep = ov > eps
    return A[keep], B[keep]


def _merge_by_key(key, lo, hi, heads, L, eps):
    """Per run of equal ``key`` (runs start at ``heads``): the union of its intervals ``[lo, hi]``
    as arcs ``[start, end]`` — :func:`~icr_regrasp.geometry.arcs.merge_on_circle` for every run at once.

    Within a run the intervals are taken sorted by ``lo`` and an interval
    starting at most ``eps`` after the running end joins it; the running end is a prefix
    maximum, taken exactly on the ranks of the ``hi`` values.  The first and last arcs of
    a run join across the seam as in ``merge_on_circle``.
    """
    n = len(key)
    if n == 0:
        return []
    mark = np.zeros(n, np.int64)
    mark[heads] = 1
    grp = np.cumsum(mark) - 1
    order = np.lexsort((lo, grp))     # the order of equal starts does not change the union
    lo, hi, grp = lo[order], hi[order], grp[order]
    by_hi = np.argsort(hi, kind="stable")
    rank = np.empty(n, np.int64)
    rank[by_hi] = np.arange(n)
    run_end = hi[by_hi[np.maximum.accumulate(grp * n + rank) - grp * n]]   # per-run prefix max
    new = np.ones(n, bool)
    new[1:] = (grp[1:] != grp[:-1]) | (lo[1:] > run_end[:-1] + eps)
    starts = np.flatnonzero(new)
    ends = np.r_[starts[1:], n] - 1
    a_all, b_all = lo[starts].tolist(), run_end[ends].tolist()
    owner = grp[starts]
    cut = np.searchsorted(owner, np.arange(len(heads) + 1)).tolist()
    out = []
    for g in range(len(heads)):
        a, b = a_all[cut[g]:cut[g + 1]], b_all[cut[g]:cut[g + 1]]
        if len(a) > 1 and a[0] <= eps and b[-1] >= L - eps:
            b[-1] = b[0] + L
            a, b = a[1:], b[1:]
        out.append([[x, min(y, x + L)] for x, y in zip(a, b)])
    return out


def free_edges(graph, spaces, L, eps):
    """Switching edges without a separation: the overlaps of the kept finger's projections."""
    for f in FINGERS:
        (p1, ax1), (p2, ax2) = kept_axes(f)
        S1, S2 = spaces[p1], spaces[p2]
        arcs1 = S1.nodes.u_arcs if ax1 == 0 else S1.nodes.w_arcs
        arcs2 = S2.nodes.u_arcs if ax2 == 0 else S2.nodes.w_arcs
        m1 = len(arcs1)
        for (a, b), arcs in sweep_overlaps(list(arcs1) + list(arcs2), L, eps).items():
            if a < m1 <= b:
                ga, gb = S1.offset + a, S2.offset + (b - m1)
                graph.add_edge(ga, gb, keep=f, fingers={ga: list(p1), gb: list(p2)},
                               overlap=[list(x) for x in arcs])


def separated_edges(graph, spaces, d, num_nodes, L, eps):
    """Switching edges with a separation ``d > 0``: every piece pair of every kept finger,
    the undecided ones (:func:`_classify`) computed exactly in one batch for all fingers.
    """
    per = []
    for f in FINGERS:
        (p1, ax1), (p2, ax2) = kept_axes(f)
        S1, S2 = spaces[p1], spaces[p2]
        A, B = _candidate_pairs(S1, ax1, S2, ax2, eps)
        c_lo, c_hi, trivial, mixed = _classify(S1.grasps, A, ax1, S2.grasps, B, ax2, d)
        per.append((f, S1, ax1, S2, ax2, A, B, c_lo, c_hi, trivial, mixed))
    # the undecided pairs of all fingers at once, the kept coordinate first
    mixed_idx = [np.flatnonzero(x[10]) for x in per]
    M = _width(*[x[1].grasps.counts[x[5][m]] for x, m in zip(per, mixed_idx)],
               *[x[3].grasps.counts[x[6][m]] for x, m in zip(per, mixed_idx)])

    def gather(sel, M):
        VA = np.concatenate([_kept_first(x[1].grasps, x[5][s], x[2], M) for x, s in zip(per, sel)])
        VB = np.concatenate([_kept_first(x[3].grasps, x[6][s], x[4], M) for x, s in zip(per, sel)])
        ca = np.concatenate([x[1].grasps.counts[x[5][s]] for x, s in zip(per, sel)])
        cb = np.concatenate([x[3].grasps.counts[x[6][s]] for x, s in zip(per, sel)])
        return VA, ca, VB, cb

    def split(values, sel):
        cuts = np.cumsum([len(s) for s in sel])[:-1]
        return np.split(values, cuts)

    VA, ca, VB, cb = gather(mixed_idx, M)
    lo_m, hi_m, case_m = _exact_arrays(VA, ca, VB, cb,
                                       np.concatenate([x[7][m] for x, m in zip(per, mixed_idx)]),
                                       np.concatenate([x[8][m] for x, m in zip(per, mixed_idx)]),
                                       d, L, eps)
    rows = []
    for x, m, lm, hm, cm in zip(per, mixed_idx, split(lo_m, mixed_idx), split(hi_m, mixed_idx),
                                split(case_m, mixed_idx)):
        f, S1, ax1, S2, ax2, A, B, c_lo, c_hi, trivial, mixed = x
        lo, hi = np.where(trivial, c_lo, np.nan), np.where(trivial, c_hi, np.nan)
        case = np.zeros(len(A), np.int64)
        lo[m], hi[m], case[m] = lm, hm, cm
        good = np.flatnonzero(~np.isnan(lo))
        na = S1.nodes.piece_node[A[good]] + S1.offset
        nb = S2.nodes.piece_node[B[good]] + S2.offset
        key = na.astype(np.int64) * num_nodes + nb
        order = np.lexsort((-(hi[good] - lo[good]), key))   # by node pair, longest first
        good, key = good[order], key[order]
        heads = np.flatnonzero(np.r_[True, key[1:] != key[:-1]]) if len(key) else np.zeros(0, int)
        rows.append((lo, hi, case, good, key, heads, good[heads]))
    # witnesses of the longest pair of each edge, for all fingers at once
    wit_of = [np.full((len(x[5]), 3), np.nan) for x in per]
    for exact in (True, False):
        sel = [r[6][per[i][10][r[6]] == exact] for i, r in enumerate(rows)]
        if not sum(len(s) for s in sel):
            continue
        VA, ca, VB, cb = gather(sel, _width(*[x[1].grasps.counts[x[5][s]] for x, s in zip(per, sel)],
                                            *[x[3].grasps.counts[x[6][s]] for x, s in zip(per, sel)]))
        if exact:
            w = _exact_witness(VA, ca, VB, cb, d, L,
                               *(np.concatenate([r[j][s] for r, s in zip(rows, sel)]) for j in range(3)))
        else:
            w = _middle_arrays(VA, ca, VB, cb, np.concatenate([x[7][s] for x, s in zip(per, sel)]),
                               np.concatenate([x[8][s] for x, s in zip(per, sel)]), L)
        for wo, s, part in zip(wit_of, sel, split(w, sel)):
            wo[s] = part
    for x, (lo, hi, _case, good, key, heads, best), wit in zip(per, rows, wit_of):
        f, S1, ax1, S2, ax2, A, B = x[:7]
        p1, p2 = S1.pair, S2.pair
        overlaps = _merge_by_key(key, lo[good], hi[good], heads, L, eps)
        for h0, k, arcs in zip(heads.tolist(), best.tolist(), overlaps):
            a, b = divmod(int(key[h0]), num_nodes)
            graph.add_edge(a, b, keep=f, fingers={a: list(p1), b: list(p2)},
                           overlap=arcs, witness=wit[k].tolist(),
                           witness_pieces=[int(A[k]), int(B[k])])


