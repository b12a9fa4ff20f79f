"""Finger–finger link collisions of a planar hand: can two fingers touch two points at once?

Two fingers of a planar hand in contact at the same time (the holding pair, and during a
switch the placed finger with each of the two holding ones) must have poses whose links do
not cross.  :func:`links_clear` decides it for one pair of contacts:

* the poses of each finger are the admissible candidates of its inverse kinematics (within
  the joint limits and, with ``link_collision``, out of the object) — the candidates
  :meth:`~icr_regrasp.hand.model.Hand.ik` draws from (both elbow solutions of a two-link
  finger; for a three-link finger the sampled redundant first joint);
* two poses are clear when every link of one is farther than the length tolerance from
  every link of the other (exact segment–segment distances).  Links closer than the
  tolerance count as crossing: the test is rounded inward, it never accepts a colliding
  pose (a pair it accepts is at least the tolerance apart);
* the contacts are compatible when some pose of one finger and some pose of the other are
  clear.  For a three-link finger this is decided over the sampled redundant joint only,
  so a compatible pair may be missed (never a colliding one accepted).

:func:`links_clear_many` is the same test for many contact pairs at once (the planner
tests every state of a plan with it, :mod:`icr_regrasp.planning.links`).

The fingertips touch the object at distinct points (a switch never places a finger on a
contact), so the last links of two fingers meet only if they truly cross.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InvalidInputError
from .kinematics import IK_REFINE, PlanarChains
from .planar import shrunk_interior

__all__ = ["links_clear", "links_clear_many", "segment_distances", "admissible_poses",
           "admissible_pose_sets"]


def _chains(hand) -> PlanarChains:
    eps = hand.tolerance.length(hand.perimeter)
    return PlanarChains(hand.kinematics, hand.palm_polygon, shrunk_interior(hand.palm_polygon, eps),
                        eps)


def admissible_pose_sets(chains, f, u):
    """Every admissible pose of finger ``f`` at each arc length of ``u`` (vectorised).

    Returns ``(points (n, C, J + 1, 2), ok (n, C))``: the joint positions of the ``C``
    inverse-kinematics candidates of each point (``refine=IK_REFINE``, as
    :meth:`~icr_regrasp.hand.model.Hand.ik`) and whether each is admissible — within the
    joint limits and, with ``link_collision``, with links out of the object.
    """
    u = np.asarray(u, dtype=float).reshape(-1)
    p = chains.tip.point_at(u)
    cand, ok, _ = chains.candidates(f, p, refine=IK_REFINE)
    n, C, J = cand.shape
    if chains.kin.link_collision and ok.any():
        rows, cols = np.nonzero(ok)
        hit = ~chains.clear(f, cand[rows, cols])
        ok[rows[hit], cols[hit]] = False
    pts = chains.chain_points(f, np.nan_to_num(cand.reshape(n * C, J))).reshape(n, C, J + 1, 2)
    return pts, ok


def admissible_poses(chains, f, u) -> np.ndarray:
    """The joint positions ``(k, J + 1, 2)`` of every admissible pose of finger ``f`` at ``u``
    (one point of :func:`admissible_pose_sets`).
    """
    pts, ok = admissible_pose_sets(chains, f, np.array([float(u)]))
    return pts[0, ok[0]]


def _cross(o, a, b):
    """The z of ``(a − o) × (b − o)``, broadcast."""
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - \
        (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def _point_segment(p, a, b):
    """Distances from points ``p`` to segments ``ab`` (broadcast)."""
    d = b - a
    dd = np.einsum("...k,...k->...", d, d)
    t = np.einsum("...k,...k->...", p - a, d) / np.where(dd > 0, dd, 1.0)
    t = np.clip(np.where(dd > 0, t, 0.0), 0.0, 1.0)
    e = p - (a + t[..., None] * d)
    return np.hypot(e[..., 0], e[..., 1])


def segment_distances(a0, a1, b0, b1) -> np.ndarray:
    """Exact distances between segments ``a0a1`` and ``b0b1`` (arrays ``(..., 2)``, broadcast).

    Zero where they intersect (orientation tests, touching included), else the
    smallest of the four endpoint-to-segment distances.

    Examples
    --------
    >>> segment_distances(np.array([0.0, 0.0]), np.array([2.0, 0.0]),
    ...                   np.array([1.0, 1.0]), np.array([1.0, 3.0]))
    array(1.)
    >>> float(segment_distances(np.array([0.0, 0.0]), np.array([2.0, 2.0]),
    ...                         np.array([0.0, 2.0]), np.array([2.0, 0.0])))
    0.0
    """
    a0, a1, b0, b1 = np.broadcast_arrays(*(np.asarray(x, float) for x in (a0, a1, b0, b1)))
    d1, d2 = _cross(b0, b1, a0), _cross(b0, b1, a1)
    d3, d4 = _cross(a0, a1, b0), _cross(a0, a1, b1)
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)
    ends = np.minimum(np.minimum(_point_segment(a0, b0, b1), _point_segment(a1, b0, b1)),
                      np.minimum(_point_segment(b0, a0, a1), _point_segment(b1, a0, a1)))
    return np.where(proper, 0.0, ends)


_BUDGET = 1 << 21   # segment distances computed at once (memory: a few arrays of this many)


def _packed(pts, ok):
    """The admissible poses of each row first, trimmed to the most any row has."""
    order = np.argsort(~ok, axis=1, kind="stable")
    k = max(int(ok.sum(axis=1).max()), 1) if len(ok) else 1
    order = order[:, :k]
    return np.take_along_axis(pts, order[:, :, None, None], 1), np.take_along_axis(ok, order, 1)


def _pose_sets_clear(P, okP, Q, okQ, eps) -> np.ndarray:
    """Per row: whether some admissible pose of ``P`` (n, C, J + 1, 2) and some of ``Q``
    (n, D, K + 1, 2) are clear (every link pair farther apart than ``eps``).
    """
    P, okP = _packed(P, okP)
    Q, okQ = _packed(Q, okQ)
    out = np.zeros(len(P), dtype=bool)
    per = P.shape[1] * Q.shape[1] * (P.shape[2] - 1) * (Q.shape[2] - 1)
    step = max(1, _BUDGET // per)
    for k in range(0, len(P), step):
        p, q = P[k:k + step], Q[k:k + step]
        a0, a1 = p[:, :, None, :-1, None], p[:, :, None, 1:, None]    # (n, C, 1, J, 1, 2)
        b0, b1 = q[:, None, :, None, :-1], q[:, None, :, None, 1:]    # (n, 1, D, 1, K, 2)
        d = segment_distances(a0, a1, b0, b1).min(axis=(3, 4))        # (n, C, D)
        good = (d > eps) & okP[k:k + step, :, None] & okQ[k:k + step, None, :]
        out[k:k + step] = good.any(axis=(1, 2))
    return out


def links_clear_many(hand, f, u, g, w) -> np.ndarray:
    """:func:`links_clear` of finger ``f`` at each arc length of ``u`` with finger ``g`` at the
    matching one of ``w`` (arrays of one length), vectorised: the same poses, the same test.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> P = ir.load_shape("builtin:square")
    >>> h = ir.Hand.planar(P, bases=[(-2, 0), (2, 0), (0, 2)], links=[(1.5, 1.5)] * 3,
    ...                    link_collision=False)
    >>> links_clear_many(h, 1, [0.5, 0.5], 2, [2.5, 0.5]).tolist()   # one point: tips touch
    [True, False]
    """
    u = np.asarray(u, dtype=float).reshape(-1)
    w = np.asarray(w, dtype=float).reshape(-1)
    if len(u) != len(w):
        raise InvalidInputError(f"links_clear_many: {len(u)} positions of finger {f} but "
                                f"{len(w)} of finger {g}")
    out = np.ones(len(u), dtype=bool)
    if hand.kinematics is None or not len(u):
        return out
    chains = _chains(hand)
    L = hand.perimeter
    chunk = 256      # contacts whose poses are computed at once
    for k in range(0, len(u), chunk):
        P, okP = admissible_pose_sets(chains, int(f), np.mod(u[k:k + chunk], L))
        Q, okQ = admissible_pose_sets(chains, int(g), np.mod(w[k:k + chunk], L))
        out[k:k + chunk] = _pose_sets_clear(P, okP, Q, okQ, chains.eps)
    return out


def links_clear(hand, f, u, g, w) -> bool:
    """Whether finger ``f`` at arc length ``u`` and finger ``g`` at ``w`` can touch at once
    with links that do not cross (see the module documentation).

    A hand without kinematics (an arcs hand) has no links: always True.  A contact no
    admissible pose reaches gives False.  One pair of :func:`links_clear_many`.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> P = ir.load_shape("builtin:square")
    >>> h = ir.Hand.planar(P, bases=[(-2, 0), (2, 0), (0, 2)], links=[(1.5, 1.5)] * 3,
    ...                    link_collision=False)
    >>> links_clear(h, 1, 0.5, 2, 2.5)
    True
    """
    return bool(links_clear_many(hand, f, [float(u)], g, [float(w)])[0])
