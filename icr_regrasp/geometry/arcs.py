"""Arcs of the circle ``[0, L)`` (a boundary, by arc length) and the distance along it.

Every arc helper of the package lives here, with one convention, so that the
seam ``u = 0 ≡ L`` is handled one way everywhere:

* an **arc** is a pair ``(start, end)`` with ``0 <= start < L`` and
  ``start < end <= start + L``; an arc across the seam has ``end > L``, the whole
  circle is ``(0.0, L)`` (:func:`merge_on_circle` and :func:`merge_arcs` return arcs);
* an **interval set** holds the same points cut at the seam: sorted, disjoint,
  closed intervals ``[lo, hi]`` of ``[0, L]``, an arc across the seam giving
  ``[start, L]`` and ``[0, end - L]`` (:func:`split_at_seam` turns arcs into
  intervals; :func:`normalise_arcs`, :func:`subtract_arcs` and :func:`in_arcs` work on
  interval sets, as arrays of shape (k, 2)).

:func:`normalise_arcs` also reads arcs as a user writes them, ``start > end`` for an
arc across the seam (the reachable arcs of a
:class:`~icr_regrasp.hand.model.Hand`).  Gaps of at most ``eps`` between two
intervals close (:func:`merge_sorted`, the one merge of sorted intervals).
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InvalidInputError
from ..core.tolerance import TYPED_REL

__all__ = ["circular_distance", "split_at_seam", "merge_sorted", "merge_on_circle", "merge_arcs",
           "normalise_arcs", "subtract_arcs", "in_arcs"]


def circular_distance(a, b, perimeter):
    """Distance along the circle of length ``perimeter`` between arc lengths ``a`` and ``b``.

    Vectorised (numpy broadcasting); the result lies in ``[0, perimeter / 2]``.

    Examples
    --------
    >>> circular_distance(1.0, 9.0, 10.0)
    2.0
    >>> circular_distance([0.0, 2.5], [5.0, 12.5], 10.0).tolist()
    [5.0, 0.0]
    """
    L = float(perimeter)
    r = np.mod(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)), L)
    out = np.minimum(r, L - r)
    return float(out) if out.ndim == 0 else out


def split_at_seam(arcs, L) -> list:
    """Arcs of the circle as closed intervals of ``[0, L]`` (an arc across the seam gives two).

    Examples
    --------
    >>> split_at_seam([(8.0, 11.0), (2.0, 3.0)], 10.0)
    [(8.0, 10.0), (0.0, 1.0), (2.0, 3.0)]
    """
    out = []
    for lo, hi in arcs:
        lo, hi = float(lo), float(hi)
        if hi > L:
            out.append((lo, float(L)))
            out.append((0.0, hi - L))
        else:
            out.append((lo, hi))
    return out


def merge_sorted(intervals, eps) -> list:
    """Union of intervals ``(lo, hi)`` sorted by ``lo``: ``[lo, hi]`` lists, gaps ``<= eps`` closed.

    The intervals are taken in the order given (no wrap at a seam).

    Examples
    --------
    >>> merge_sorted([(0.0, 1.0), (1.0, 2.0), (2.5, 3.0), (2.6, 2.7)], 1e-9)
    [[0.0, 2.0], [2.5, 3.0]]
    """
    merged = []
    for lo, hi in intervals:
        if merged and lo <= merged[-1][1] + eps:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return merged


def merge_on_circle(intervals, L, eps) -> list:
    """Union of intervals of ``[0, L]`` as arcs, joining across the seam (gaps ``<= eps`` close).

    Examples
    --------
    >>> merge_on_circle([(9.0, 10.0), (0.0, 1.0), (4.0, 5.0)], 10.0, 1e-9)
    [(4.0, 5.0), (9.0, 11.0)]
    """
    merged = merge_sorted(sorted(intervals), eps)
    if len(merged) > 1 and merged[0][0] <= eps and merged[-1][1] >= L - eps:
        first = merged.pop(0)
        merged[-1][1] = first[1] + L
    return [(float(a), float(min(b, a + L))) for a, b in merged]


def merge_arcs(labels, lo, hi, nlabels, L, eps) -> list:
    """Union of intervals ``[lo, hi] ⊂ [0, L]`` per label, as arcs on the circle (vectorised).

    Returns a list (one entry per label) of arcs ``(start, end)``; the whole
    circle is ``(0.0, L)``.  Intervals closer than ``eps`` are merged.

    Examples
    --------
    >>> merge_arcs(np.array([0, 0, 0, 1]), np.array([0., 2, 8, 3]), np.array([1., 3, 10, 4]),
    ...            2, 10.0, 1e-9)
    [[(2.0, 3.0), (8.0, 11.0)], [(3.0, 4.0)]]
    """
    out = [[] for _ in range(nlabels)]
    if len(labels) == 0:
        return out
    span = 3.0 * L
    klo = lo + labels * span
    khi = hi + labels * span
    order = np.lexsort((klo,))
    klo, khi, lab = klo[order], khi[order], labels[order]
    run = np.maximum.accumulate(khi)
    new = np.ones(len(klo), bool)
    new[1:] = (klo[1:] > run[:-1] + eps) | (lab[1:] != lab[:-1])
    starts = np.flatnonzero(new)
    ends = np.r_[starts[1:], len(klo)] - 1
    for s, e in zip(starts, ends):
        g = int(lab[s])
        out[g].append([float(klo[s] - g * span), float(run[e] - g * span)])
    for g, arcs in enumerate(out):
        if len(arcs) > 1 and arcs[0][0] <= eps and arcs[-1][1] >= L - eps:
            first = arcs.pop(0)
            arcs[-1][1] = first[1] + L
        if len(arcs) == 1 and arcs[0][1] - arcs[0][0] >= L - eps:
            arcs[0] = [0.0, L]
        out[g] = [(a, min(b, a + L)) for a, b in arcs]
    return out


def normalise_arcs(arcs, L, eps, what, *, check=True) -> np.ndarray:
    """The interval set of arcs ``(start, end)`` (``start > end``: across the seam).

    Sorted, merged, non-wrapping closed intervals of ``[0, L]``, each longer than
    ``eps``; ends within ``eps`` of 0 or ``L`` are put there.  With ``check``, an
    endpoint outside ``[-s, L + s]``, ``s = max(eps, TYPED_REL * L)`` (a perimeter
    printed to six digits and typed back in is L), raises :class:`InvalidInputError`
    naming arc ``k`` of ``what``.

    Examples
    --------
    >>> normalise_arcs([(5.0, 1.0), (0.5, 2.0)], 6.0, 1e-9, "finger 1").tolist()
    [[0.0, 2.0], [5.0, 6.0]]
    """
    pieces = []
    slack = max(eps, TYPED_REL * L)
    for k, (s, e) in enumerate(arcs):
        if check:
            for v in (s, e):
                if not -slack <= v <= L + slack:
                    raise InvalidInputError(
                        f"arc {k} of {what} [{s!r}, {e!r}] is outside [0, L] = [0, {L:.12g}]")
        s, e = min(max(s, 0.0), L), min(max(e, 0.0), L)
        if s <= e:
            pieces.append((s, e))
        else:
            pieces += [(s, L), (0.0, e)]
    pieces.sort()
    out = []
    for s, e in merge_sorted(pieces, eps):
        s = 0.0 if s <= eps else s
        e = L if e >= L - eps else e
        if e - s > eps:
            out.append([s, e])
    return np.array(out, dtype=float).reshape(-1, 2)


def subtract_arcs(arcs, forb, eps) -> np.ndarray:
    """Closure of the interval set ``arcs`` minus ``forb`` (both normalised), pieces longer than ``eps``.

    Examples
    --------
    >>> subtract_arcs(np.array([[0.0, 3.0]]), np.array([[1.0, 2.0]]), 1e-9).tolist()
    [[0.0, 1.0], [2.0, 3.0]]
    """
    out = []
    for s, e in arcs:
        cur = [(s, e)]
        for c, d in forb:
            nxt = []
            for a, b in cur:
                if d <= a or c >= b:
                    nxt.append((a, b))
                    continue
                if c - a > eps:
                    nxt.append((a, c))
                if b - d > eps:
                    nxt.append((d, b))
            cur = nxt
        out += cur
    return np.array(out, dtype=float).reshape(-1, 2)


def in_arcs(arcs, u):
    """Whether each ``u`` (in ``[0, L]``) lies in the interval set ``arcs`` (closed intervals).

    Examples
    --------
    >>> in_arcs(np.array([[0.0, 1.0], [5.0, 6.0]]), np.array([0.5, 3.0, 6.0])).tolist()
    [True, False, True]
    """
    if not len(arcs):
        return np.zeros(np.shape(u), dtype=bool)
    k = np.searchsorted(arcs[:, 0], u, side="right") - 1
    kk = np.clip(k, 0, len(arcs) - 1)
    return (k >= 0) & (u <= arcs[kk, 1])
