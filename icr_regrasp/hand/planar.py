"""A planar hand on its object: the object in the palm frame, each finger's reach, its joints.

The parts of :meth:`~icr_regrasp.hand.model.Hand.planar` that use the
kinematics (:mod:`icr_regrasp.hand.kinematics`) but not the hand itself: the
object placed by the pose, with every finger's base checked to lie outside it,
the interior that the links must not enter, the reachable arcs of each finger
before forbidden arcs (the workspace annulus on the boundary, then bracketing
against joint limits and collisions) and the joint positions of a finger for
given joint angles.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InvalidInputError
from ..geometry.arcs import normalise_arcs
from .kinematics import FINGERS, PlanarChains

__all__ = ["place", "shrunk_interior", "finger_reach", "joint_positions"]


def place(polygon, kin, tolerance):
    """The object placed in the palm frame by ``kin.pose``, and its interior shrunk.

    Returns ``(palm, shrunk)``: the placed :class:`~icr_regrasp.geometry.polygon.Polygon`
    and :func:`shrunk_interior` of it.  Arc lengths on ``palm`` are those of
    ``polygon`` (a rigid motion keeps ``v_0``).

    Raises
    ------
    InvalidInputError
        If the base of a finger is inside the placed object (or within the length
        tolerance of it).
    """
    import shapely

    x, y, theta = kin.pose
    palm = polygon.transformed(angle=theta, shift=(x, y))
    eps = tolerance.length(polygon.perimeter)
    shp = palm.to_shapely()
    for f, b in zip(FINGERS, kin.bases):
        pt = shapely.Point(b)
        if shp.distance(pt) <= eps or shp.contains(pt):
            raise InvalidInputError(
                f"the base of finger {f} {list(b)} is inside the object (in the palm frame, "
                f"object pose {list(kin.pose)})")
    return palm, shrunk_interior(palm, eps)


def shrunk_interior(palm, eps):
    """The interior of the placed object shrunk by ``eps`` (shapely, prepared).

    A link collides with the object when it meets this region: touching the
    boundary (the fingertip does) is allowed.
    """
    import shapely

    shrunk = palm.to_shapely().buffer(-eps)
    shapely.prepare(shrunk)
    return shrunk


def finger_reach(kin, palm, shrunk, perimeter, eps, finger) -> np.ndarray:
    """R_f of finger ``finger`` before forbidden arcs: annulus arcs, then bracketing.

    An interval set of ``[0, perimeter]`` (:mod:`icr_regrasp.geometry.arcs`); the
    ends that joint limits and collisions add are bracketed and rounded inward
    (:meth:`~icr_regrasp.hand.kinematics.PlanarChains.bracketed`).
    """
    chains = PlanarChains(kin, palm, shrunk, eps)
    arcs = normalise_arcs(chains.annulus(finger), perimeter, chains.eps, f"finger {finger}",
                          check=False)
    if not kin.needs_bracketing or not len(arcs):
        return arcs
    return chains.bracketed(finger, arcs)


def joint_positions(kin, finger, angles) -> np.ndarray:
    """Joint positions of ``finger`` for joint ``angles`` (radians), in the palm frame.

    Returns an array of shape (k + 1, 2): the base, each joint, the fingertip last.

    Raises
    ------
    InvalidInputError
        Unless there is one finite angle per joint.
    """
    links = kin.links[finger - 1]
    q = np.asarray(angles, dtype=float)
    if q.shape != (len(links),) or not np.all(np.isfinite(q)):
        raise InvalidInputError(
            f"finger {finger} has {len(links)} joints; expected {len(links)} finite angles, "
            f"got {angles!r}")
    phi = np.cumsum(q)
    steps = np.asarray(links)[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    return np.vstack([kin.bases[finger - 1], kin.bases[finger - 1] + np.cumsum(steps, 0)])
