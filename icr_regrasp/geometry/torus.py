"""Arithmetic on the circle ``[0, L)`` and the torus ``[0, L)²``.

Every wrap, lift, shift and arc helper of the package lives here, so that the
seam ``u = 0 ≡ L`` is handled one way everywhere.  An *arc* is a pair
``(start, end)`` with ``0 <= start < L`` and ``start < end <= start + L``; an
arc that crosses the seam has ``end > L``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SHIFTS", "replicate", "wrap_diff", "lift_near", "base_copy", "split_at_seam",
           "merge_on_circle", "merge_arcs"]

#: the nine unit shifts ``(a, b)``, ``a, b ∈ {-1, 0, 1}``: the torus cell and its neighbours
SHIFTS = np.array([(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1)], dtype=float)


def replicate(segments, L) -> np.ndarray:
    """Segments ``(k, 2, 2)`` replicated by the nine shifts ``L * SHIFTS``: ``(9k, 2, 2)``.

    Examples
    --------
    >>> replicate(np.zeros((1, 2, 2)), 10.0).shape
    (9, 2, 2)
    """
    s = np.asarray(segments, float).reshape(-1, 2, 2)
    return (s[None] + L * SHIFTS[:, None, None, :]).reshape(-1, 2, 2)


def wrap_diff(d, L):
    """Minimal-image difference on the circle (or torus): ``d - L * round(d / L)``.

    Examples
    --------
    >>> float(wrap_diff(9.0, 10.0))
    -1.0
    """
    return d - L * np.round(np.asarray(d, float) / L)


def lift_near(v, ref, L):
    """The copy ``v + kL`` (integer ``k`` per coordinate) nearest to ``ref``.

    Examples
    --------
    >>> lift_near(np.array([1.0, 9.0]), np.array([11.0, -1.0]), 10.0).tolist()
    [11.0, -1.0]
    """
    v = np.asarray(v, float)
    return v + L * np.round((np.asarray(ref, float) - v) / L)


def base_copy(p, L):
    """The multiple of ``L`` below ``p`` (per coordinate): ``p - base_copy(p, L)`` is in ``[0, L)``."""
    return np.floor(np.asarray(p, float) / L) * L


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


def merge_on_circle(intervals, L, eps) -> list:
    """Union of intervals of ``[0, L]`` as arcs, joining across the seam (gaps ``<= eps`` close).

    Examples
    --------
    >>> merge_on_circle([(9.0, 10.0), (0.0, 1.0), (4.0, 5.0)], 10.0, 1e-9)
    [(4.0, 5.0), (9.0, 11.0)]
    """
    intervals = sorted(intervals)
    merged = []
    for lo, hi in intervals:
        if merged and lo <= merged[-1][1] + eps:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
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
