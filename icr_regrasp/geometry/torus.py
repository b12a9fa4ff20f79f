"""Arithmetic on the circle ``[0, L)`` and the torus ``[0, L)²``: wraps, lifts and shifts.

Every wrap, lift and shift of points of the package lives here, so that the
seam ``u = 0 ≡ L`` is handled one way everywhere; arcs of the circle (split at
the seam, merged, normalised) and the distance along it are in
:mod:`icr_regrasp.geometry.arcs`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SHIFTS", "replicate", "wrap_diff", "lift_near", "base_copy"]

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
