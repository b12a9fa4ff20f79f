"""The Ferrari–Canny ε of planar two-finger frictional grasps, beside the ICR size.

The ICR size says how far each finger may land from its planned contact and
still be in force closure.  The Ferrari–Canny ε says how large a disturbance
the grasp resists per unit of finger force: the radius of the largest ball
about the origin inside the *grasp wrench space* ``W``.

Conventions
-----------
* A wrench is ``(f_x, f_y, τ / ρ)``: the force and its torque about the
  polygon's **area centroid**, divided by the length ``ρ`` (``torque_scale``;
  by default the polygon's **radius of gyration** about its centroid,
  ``ρ² = J / A`` with ``J`` the polar second moment of area, the convention of
  Ferrari–Canny and Dex-Net).  With the default ε does not change when the
  object is scaled, rotated or translated, or its first vertex moved.
* A contact at arc length ``u`` lies on the edge ``edge_of(u)`` (a contact
  exactly at a vertex uses the edge that starts there).  Its friction cone of
  half-angle α is spanned by its two **edge forces** ``cos α · n ± sin α · t``
  (unit vectors; ``n`` the inward normal, ``t`` the tangent).  In the plane this
  is exact: a planar cone is the set of non-negative combinations of its two
  edges.
* ``norm="L1"``: ``W`` is the convex hull of the four edge wrenches (the edge
  coefficients sum to at most 1 over both contacts).
  ``norm="Linf"``: each contact's edge coefficients sum to at most 1:
  ``W = conv{0, a₊, a₋} ⊕ conv{0, b₊, b₋}``, the hull of the nine sums.
* ``ε = max(0, min_n h_W(n) / ‖n‖)`` over the candidate facet normals ``n`` of
  ``W`` (both signs), ``h_W`` its support function.  For a polytope the ball
  radius about an interior point is the least distance to its facets' planes,
  and every facet normal is a candidate: for L1 the normals of the four
  triangles of the tetrahedron, for the Minkowski sum the normals of the two
  triangles and the nine cross products of an edge of one with an edge of the
  other (for L1 the same value in closed form: the least signed distance from
  the origin to a facet plane).  Where the origin is not strictly inside ``W`` (not force closure) the
  least value is ``≤ 0`` and ε = 0; flat generators (a candidate normal shorter
  than :data:`~icr_regrasp.core.tolerance.EPSILON_ZERO` times its edges) and
  values at most ``EPSILON_ZERO`` are 0 as well.  Everything is closed form
  and vectorised over the grasps: no hull is built.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import InvalidInputError, check_option
from ..core.options import as_float
from ..core.tolerance import EPSILON_ZERO
from ..geometry.polygon import Polygon
from .closure import half_angle

__all__ = ["NORMS", "epsilon_quality", "cell_epsilon", "edge_wrenches", "mass_frame", "epsilon_grid",
           "epsilon_field"]

NORMS = ("L1", "Linf")   # the norms of the contact forces (``norm=``)


def mass_frame(polygon: Polygon):
    """The polygon's area, area centroid and radius of gyration about the centroid.

    Returns
    -------
    area : float
    centroid : ndarray, shape (2,)
    radius : float
        ``sqrt(J / A)``, ``J`` the polar second moment of area about the centroid.

    Examples
    --------
    >>> P = Polygon([[0, 0], [4, 0], [4, 2], [0, 2]])
    >>> A, c, r = mass_frame(P)
    >>> A, c.tolist(), round(r ** 2 * 12, 12)       # (a² + b²) / 12 for a rectangle
    (8.0, [2.0, 1.0], 20.0)
    """
    v = polygon.vertices
    o = v.mean(axis=0)
    x, y = (v - o).T
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cr = x * y1 - x1 * y
    A = cr.sum() / 2
    cx = ((x + x1) * cr).sum() / (6 * A)
    cy = ((y + y1) * cr).sum() / (6 * A)
    ixx = ((y * y + y * y1 + y1 * y1) * cr).sum() / 12
    iyy = ((x * x + x * x1 + x1 * x1) * cr).sum() / 12
    J = ixx + iyy - A * (cx * cx + cy * cy)
    return float(A), np.array([cx, cy]) + o, float(math.sqrt(J / A))


def edge_wrenches(polygon: Polygon, half_angle_deg, u, *, torque_scale=None) -> np.ndarray:
    """The two edge wrenches of the friction cone at arc length(s) ``u``.

    Returns
    -------
    ndarray, shape ``u.shape + (2, 3)``
        ``[..., 0, :]`` is ``cos α · n + sin α · t`` with its scaled torque,
        ``[..., 1, :]`` the ``- sin α · t`` edge.

    Examples
    --------
    >>> P = Polygon([[-2, -1], [2, -1], [2, 1], [-2, 1]])
    >>> edge_wrenches(P, 30, 2.0, torque_scale=1.0).round(6).tolist()   # bottom midpoint
    [[0.5, 0.866025, 0.5], [-0.5, 0.866025, -0.5]]
    """
    alpha = half_angle(half_angle_deg)
    rho = _torque_scale(polygon, torque_scale)
    u = np.asarray(u, dtype=float)
    i, _ = polygon.edge_of(u)
    return _wrenches(polygon, alpha, rho, i, polygon.point_at(u))


def _wrenches(polygon, alpha, rho, i, points):
    """The two edge wrenches of contacts at ``points`` (..., 2) with edge ``i``'s normal."""
    _, c, _ = mass_frame(polygon)
    r = points - c
    n, t = polygon.normals[i], polygon.tangents[i]
    out = np.empty(np.shape(i) + (2, 3))
    for k, sign in enumerate((1.0, -1.0)):
        f = math.cos(alpha) * n + sign * math.sin(alpha) * t
        out[..., k, :2] = f
        out[..., k, 2] = (r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]) / rho
    return out


def epsilon_quality(polygon: Polygon, half_angle_deg, u, w, *, norm="L1", torque_scale=None):
    """The Ferrari–Canny ε of the two-finger grasps ``(u, w)`` (vectorised).

    Parameters
    ----------
    polygon : Polygon
    half_angle_deg : float
        The friction-cone half-angle α in degrees, in (0, 90).
    u, w : float or array_like
        Arc lengths of the two contacts (taken mod ``L``; broadcast together).
    norm : {"L1", "Linf"}
        ``"L1"``: the hull of the four edge wrenches; ``"Linf"``: the Minkowski
        sum of the two contacts' hulls of ``{0, edge wrenches}`` (module docstring).
    torque_scale : float, optional
        The length ``ρ`` torques are divided by; default the radius of
        gyration about the area centroid (:func:`mass_frame`).

    Returns
    -------
    float or ndarray
        ε ≥ 0, of the broadcast shape of ``u`` and ``w``; 0 exactly where the
        grasp is not in force closure.

    Raises
    ------
    InvalidInputError
        For an unknown norm, a non-finite grasp, a non-positive torque scale
        or a half-angle outside (0°, 90°).

    Examples
    --------
    Opposite midpoints of the long sides of a 4 × 2 rectangle at α = 30°: the
    closed form ``1 / sqrt(1/s² + 1/c² + 1/k²)`` with ``s = sin α``,
    ``c = cos α``, ``k = b s / (2ρ)`` (the tests derive it):

    >>> P = Polygon([[-2, -1], [2, -1], [2, 1], [-2, 1]])
    >>> round(float(epsilon_quality(P, 30, 2.0, 8.0)), 12)
    0.288675134595
    >>> s, c, k = 0.5, math.sqrt(3) / 2, 0.5 / math.sqrt(20 / 12)
    >>> round(1 / math.sqrt(1 / s**2 + 1 / c**2 + 1 / k**2), 12)
    0.288675134595
    >>> epsilon_quality(P, 30, [2.0, 1.0], [8.0, 4.0]).round(6).tolist()   # the second: skewed
    [0.288675, 0.0]
    """
    check_option("norm", norm, NORMS)
    u, w = _grasps(u, w)
    a = edge_wrenches(polygon, half_angle_deg, u, torque_scale=torque_scale)
    b = edge_wrenches(polygon, half_angle_deg, w, torque_scale=torque_scale)
    eps = _eps_l1(a, b) if norm == "L1" else _eps_linf(a, b)
    return float(eps) if eps.ndim == 0 else eps


def cell_epsilon(polygon: Polygon, half_angle_deg, i, j, u, w, *, norm="L1", torque_scale=None):
    """ε of grasps with the contacts on the *lines* of edges ``i`` and ``j`` (vectorised).

    The contact of arc length ``u`` is put at ``V_i + (u − L_i) t_i`` (``L_i`` the
    arc length where edge ``i`` starts, ``t_i`` its unit tangent) with edge
    ``i``'s friction cone, also where ``u`` lies beyond the edge's ends; the
    same for ``w`` and edge ``j``.  Inside cell ``(i, j)`` this is
    :func:`epsilon_quality`.  Within a cell it is ``k/ρ``-Lipschitz in the L∞
    distance of grasp space (``k = 1`` for ``"L1"``, ``2`` for ``"Linf"``):
    moving a contact by ``Δ`` along its line moves its wrenches by at most
    ``|Δ|/ρ`` (only the torque changes), the wrench space by as much in the
    Hausdorff distance (each contact's, for the Minkowski sum), and the ball
    radius about the origin by no more (:mod:`icr_regrasp.margins.epsilon`).

    Examples
    --------
    >>> P = Polygon([[-2, -1], [2, -1], [2, 1], [-2, 1]])
    >>> round(float(cell_epsilon(P, 30, 0, 2, 2.0, 8.0)), 12)     # inside the cell
    0.288675134595
    >>> bool(cell_epsilon(P, 30, 0, 2, 4.2, 6.0) > 0)              # beyond edge 0's end
    True
    """
    check_option("norm", norm, NORMS)
    u, w = _grasps(u, w)
    alpha = half_angle(half_angle_deg)
    rho = _torque_scale(polygon, torque_scale)
    i, j = np.broadcast_to(np.asarray(i), u.shape), np.broadcast_to(np.asarray(j), u.shape)
    V, cum, T = polygon.vertices, polygon.cumulative, polygon.tangents
    pu = V[i] + (u - cum[i])[..., None] * T[i]
    pw = V[j] + (w - cum[j])[..., None] * T[j]
    a = _wrenches(polygon, alpha, rho, i, pu)
    b = _wrenches(polygon, alpha, rho, j, pw)
    eps = _eps_l1(a, b) if norm == "L1" else _eps_linf(a, b)
    return float(eps) if eps.ndim == 0 else eps


def epsilon_grid(polygon: Polygon, half_angle_deg, *, resolution=200, norm="L1",
                 torque_scale=None):
    """ε on a ``resolution × resolution`` grid of cell centres of grasp space ``[0, L)²``.

    Returns
    -------
    u, w : ndarray, shape (resolution,)
        The cell centres along each axis.
    eps : ndarray, shape (resolution, resolution)
        ``eps[j, i]`` is ε at ``(u[i], w[j])`` (rows along ``w``, as an image).

    Examples
    --------
    >>> P = Polygon([[-2, -1], [2, -1], [2, 1], [-2, 1]])
    >>> u, w, e = epsilon_grid(P, 30, resolution=12)
    >>> e.shape, bool((e >= 0).all()), bool(np.allclose(e, e.T))    # ε(u, w) = ε(w, u)
    ((12, 12), True, True)
    """
    k = int(as_float(resolution, "resolution"))
    if k != resolution or k < 1:
        raise InvalidInputError(f"resolution must be a positive integer, got {resolution!r}")
    L = polygon.perimeter
    g = (np.arange(k) + 0.5) * (L / k)
    U, W = np.meshgrid(g, g)
    return g, g.copy(), epsilon_quality(polygon, half_angle_deg, U, W, norm=norm,
                                        torque_scale=torque_scale)


def epsilon_field(sg, *, norm="L1", resolution=200, torque_scale=None):
    """ε over the grasp space of a switching graph (:func:`epsilon_grid` of its polygon).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> u, w, e = epsilon_field(sg, resolution=40)
    >>> e.shape, float(e.max()) > 0
    ((40, 40), True)
    """
    return epsilon_grid(sg.polygon, sg.half_angle_deg, resolution=resolution, norm=norm,
                        torque_scale=torque_scale)


# ------------------------------------------------------------------ helpers
def _grasps(u, w):
    try:
        u = np.asarray(u, dtype=float)
        w = np.asarray(w, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"u and w must be numbers, got {u!r}, {w!r}") from err
    try:
        u, w = np.broadcast_arrays(u, w)
    except ValueError as err:
        raise InvalidInputError(f"u and w do not broadcast: shapes {u.shape} and {w.shape}") from err
    bad = ~(np.isfinite(u) & np.isfinite(w))
    if bad.any():
        k = np.argwhere(bad)[0] if bad.ndim else ()
        raise InvalidInputError(f"grasps must be finite, got (u, w) = ({float(u[tuple(k)])!r}, "
                                f"{float(w[tuple(k)])!r})")
    return u, w


def _torque_scale(polygon, torque_scale):
    if torque_scale is None:
        return mass_frame(polygon)[2]
    r = as_float(torque_scale, "torque_scale")
    if not (r > 0 and math.isfinite(r)):
        raise InvalidInputError(f"torque_scale must be a positive finite length, got {r!r}")
    return r


def _least_support(normals, scale, points):
    """``min over normals (both signs) of h(n) / ‖n‖`` per grasp.

    ``normals`` ``(..., m, 3)``, ``scale`` ``(..., m)`` (a normal shorter than
    ``EPSILON_ZERO * scale`` is no facet), ``points`` a list of ``(..., g, 3)``
    generator sets whose support functions add (one set: a hull; two: a
    Minkowski sum).
    """
    ln = np.linalg.norm(normals, axis=-1)
    ok = ln > EPSILON_ZERO * scale
    unit = normals / np.where(ok, ln, 1.0)[..., None]
    best = np.full(ln.shape[:-1], np.inf)
    for sgn in (1.0, -1.0):
        h = sum(np.einsum("...gk,...mk->...gm", P, sgn * unit).max(axis=-2) for P in points)
        best = np.minimum(best, np.where(ok, h, np.inf).min(axis=-1))
    eps = np.where(best > EPSILON_ZERO, best, 0.0)
    return np.where(np.isfinite(eps), eps, 0.0)     # no facet at all: flat, not closure


def _eps_l1(a, b):
    """ε of the hull of the four edge wrenches: the least signed distance to a facet plane.

    Facet ``k`` of the tetrahedron is the triangle of the other three points; its
    normal oriented away from point ``k`` is outward, and the origin's signed
    distance to its plane is ``±n·P_a / ‖n‖`` (any of its points ``P_a``).  All
    four are positive exactly when the origin is strictly inside; then the
    least is the ball radius.  A point within ``EPSILON_ZERO`` of the plane of
    the other three (or a facet whose normal is shorter than ``EPSILON_ZERO``
    times its edges) makes the generators flat: ε = 0.
    """
    P = np.concatenate([a, b], axis=-2)                        # (..., 4, 3)
    tri = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])
    pa = P[..., tri[:, 0], :]
    e1 = P[..., tri[:, 1], :] - pa
    e2 = P[..., tri[:, 2], :] - pa
    n = np.cross(e1, e2)
    ln = np.sqrt((n * n).sum(-1))
    scale = np.sqrt((e1 * e1).sum(-1) * (e2 * e2).sum(-1))
    da = (n * pa).sum(-1)
    height = da - (n * P).sum(-1)                 # ‖n‖ × height of point k above facet k
    flat = (ln <= EPSILON_ZERO * scale) | (np.abs(height) <= EPSILON_ZERO * ln)
    with np.errstate(invalid="ignore", divide="ignore"):
        dist = np.where(height > 0, da, -da) / ln
    eps = np.where(flat.any(-1), 0.0, dist.min(-1))
    return np.where(eps > EPSILON_ZERO, eps, 0.0)


def _eps_linf(a, b):
    """ε of ``conv{0, a₊, a₋} ⊕ conv{0, b₊, b₋}`` (its candidate facet normals)."""
    zero = np.zeros(a.shape[:-2] + (1, 3))
    ea = np.stack([a[..., 0, :], a[..., 1, :], a[..., 0, :] - a[..., 1, :]], axis=-2)   # (..., 3, 3)
    eb = np.stack([b[..., 0, :], b[..., 1, :], b[..., 0, :] - b[..., 1, :]], axis=-2)
    cross = np.cross(ea[..., :, None, :], eb[..., None, :, :]).reshape(a.shape[:-2] + (9, 3))
    la, lb = np.linalg.norm(ea, axis=-1), np.linalg.norm(eb, axis=-1)
    normals = np.concatenate([np.cross(ea[..., 0:1, :], ea[..., 1:2, :]),
                              np.cross(eb[..., 0:1, :], eb[..., 1:2, :]), cross], axis=-2)
    scale = np.concatenate([la[..., 0:1] * la[..., 1:2], lb[..., 0:1] * lb[..., 1:2],
                            (la[..., :, None] * lb[..., None, :]).reshape(la.shape[:-1] + (9,))],
                           axis=-1)
    return _least_support(normals, scale, [np.concatenate([zero, a], axis=-2),
                                           np.concatenate([zero, b], axis=-2)])
