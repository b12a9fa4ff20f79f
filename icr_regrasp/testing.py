"""The package's known-answer fixtures and reference hands, shared by its tests and benchmarks.

* :func:`outline_300`: the generated 300-vertex outline of the benchmarks
  (15 arms; 480 nodes and 2340 switching edges at 15°);
* :func:`planar_hand`: the reference planar hand, three two-link fingers
  standing at :func:`hand_bases` (the directions :data:`HAND_BASE_ANGLES`
  around the object) whose links reach about its middle;
* :func:`hand_node_grasp`: a grasp inside a given node of a hand's switching
  graph.

Nothing in the library proper imports this module; the experiments
(:mod:`icr_regrasp.experiments.bench`) and the layers above it may.
"""

from __future__ import annotations

import numpy as np

from .geometry.polygon import Polygon
from .geometry.shapes import star
from .hand.model import Hand

__all__ = ["outline_300", "hand_bases", "planar_hand", "hand_node_grasp", "HAND_BASE_ANGLES"]

#: directions (radians) of the reference hand's three finger bases from the object's middle
HAND_BASE_ANGLES = (-np.pi / 2, np.pi / 6, 5 * np.pi / 6)


def outline_300():
    """The generated 300-vertex outline of the benchmarks: 15 arms, 2340 switching edges at 15°."""
    return Polygon(star(300, arms=15), name="outline-300")


def hand_bases(polygon, scale=1.6):
    """``(bases, r)``: three finger bases around ``polygon`` in its own frame, at
    ``scale * r`` from its vertices' mean in the directions :data:`HAND_BASE_ANGLES`
    (``r`` the largest distance of a vertex from that mean).

    Examples
    --------
    >>> from icr_regrasp.io.shapefiles import load_shape
    >>> bases, r = hand_bases(load_shape("builtin:square"))
    >>> len(bases), round(r, 6)
    (3, 0.707107)
    """
    V = polygon.vertices
    c = V.mean(axis=0)
    r = float(np.max(np.hypot(*(V - c).T)))
    return [c + scale * r * np.array([np.cos(a), np.sin(a)]) for a in HAND_BASE_ANGLES], r


def planar_hand(polygon, d_frac=0.0, *, spread=1.0, resolution=512, tip_radius=0.0):
    """The benchmarks' and tests' reference hand: three two-link fingers standing at
    :func:`hand_bases`, links ``1.1 r · spread`` and ``0.9 r · spread`` (they reach about
    the object's middle), separation ``d_frac · L``, fingertips of radius ``tip_radius``.

    Examples
    --------
    >>> from icr_regrasp.io.shapefiles import load_shape
    >>> h = planar_hand(load_shape("builtin:star-40"), 0.02, resolution=64)
    >>> h.kind
    'planar'
    """
    bases, r = hand_bases(polygon)
    return Hand.planar(polygon, bases=[tuple(b) for b in bases],
                       links=[(1.1 * r * spread, 0.9 * r * spread)] * 3,
                       min_separation=d_frac * polygon.perimeter, resolution=resolution,
                       tip_radius=tip_radius)


def hand_node_grasp(hsg, v) -> dict:
    """A grasp ``{finger: arc length}`` inside node ``v`` of a hand's graph: the mean of the
    vertices of its first piece (a convex piece holds it).

    Examples
    --------
    >>> from icr_regrasp import switching_graph
    >>> from icr_regrasp.io.shapefiles import load_shape
    >>> P = load_shape("builtin:star-40")
    >>> hsg = switching_graph(P, 15, hand=Hand(min_separation=1.0))
    >>> g = hand_node_grasp(hsg, 0)
    >>> hsg.node_at(*g.values(), pair=tuple(g))
    0
    """
    S = hsg.space_of(v)
    k = hsg.graph.nodes[v]["pieces"][0]
    c = np.nanmean(S.grasps.vertices[k, :S.grasps.counts[k]], axis=0)
    return {S.pair[0]: float(c[0]), S.pair[1]: float(c[1])}
