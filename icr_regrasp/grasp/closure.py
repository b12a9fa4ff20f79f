"""The two-finger force-closure test, directly on contact points, and the friction-cone angle.

A grasp with contacts ``p`` on edge ``E_i`` and ``q`` on ``E_j`` (``d = q - p``) is
force closure iff ``d`` and ``-d`` lie strictly inside the friction cones of
half-angle α (compressive) or ``-d`` and ``d`` do (expansive).  This module tests
that on points, without the pieces: it is the reference that
:meth:`~icr_regrasp.grasp.pieces.GraspSet.contains` agrees with.  A finger at a
vertex (within the length tolerance on either side of it) may use the cone of
either incident edge (:func:`other_edge`).
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import InvalidInputError
from ..core.options import as_float as _as_float
from ..core.options import half_angle_degrees
from ..geometry.polygon import Polygon

__all__ = ["half_angle", "is_force_closure", "other_edge"]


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


def is_force_closure(polygon: Polygon, u, w, half_angle_deg=None, *, mu=None, tolerance=None):
    """Direct two-finger force-closure test of grasps ``(u, w)`` (vectorised).

    Evaluates the cone conditions of DESIGN.md on the contact points, without
    the pieces.  A finger at a vertex (within the length tolerance on either
    side of it) may use either incident edge's cone.  This is the reference
    that :meth:`~icr_regrasp.grasp.pieces.GraspSet.contains` agrees with.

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
    ou, _ = other_edge(polygon, iu, su, tol.length(L))
    ow, _ = other_edge(polygon, iw, sw, tol.length(L))
    res = np.zeros(u.shape, bool)
    for ei in (iu, ou):
        for ej in (iw, ow):
            res |= _cones_ok(polygon, d, ei, ej, alpha, eps)
    res &= np.hypot(d[..., 0], d[..., 1]) > eps
    return res


def other_edge(polygon, i, s, tol):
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
