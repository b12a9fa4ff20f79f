"""L∞ geometry of segments: facets, point–segment and segment–segment distances.

``d∞(v, e) = max(0, max_m (m·v − max(m·a, m·b)) / ‖m‖₁)`` over
``m ∈ {±x̂, ±ŷ, ±m_e}`` (the facet normals of the segment ⊕ unit square), see
DESIGN.md "ICR squares".  Written by hand: no library offers L∞ distances to
segments.
"""

from __future__ import annotations

import numpy as np

__all__ = ["segment_facets", "linf_distance_to_segments", "point_segment_distance",
           "segments_cross", "segment_segment_distance"]


def segment_facets(segments):
    """Facet normals and support values of each segment ⊕ unit L∞ square.

    Returns ``normals`` (S, 6, 2) — ``±x̂, ±ŷ, ±m_e`` with ``‖m‖₁ = 1`` — and
    ``h`` (S, 6) ``= max(m·a, m·b)``, so that ``d∞(v, e) = max(0, max_m m·v − h)``.
    """
    s = np.asarray(segments, float).reshape(-1, 2, 2)
    a, b = s[:, 0], s[:, 1]
    e = b - a
    m_e = np.stack([-e[:, 1], e[:, 0]], axis=1)
    m_e = m_e / np.maximum(np.abs(m_e).sum(1, keepdims=True), np.finfo(float).tiny)
    normals = np.empty((len(s), 6, 2))
    normals[:, 0], normals[:, 1] = (1.0, 0.0), (-1.0, 0.0)
    normals[:, 2], normals[:, 3] = (0.0, 1.0), (0.0, -1.0)
    normals[:, 4], normals[:, 5] = m_e, -m_e
    h = np.maximum(np.einsum("smk,sk->sm", normals, a), np.einsum("smk,sk->sm", normals, b))
    return normals, h


def linf_distance_to_segments(points, segments) -> np.ndarray:
    """L∞ distance from each point to the nearest of the segments (exact, vectorised).

    Examples
    --------
    >>> seg = np.array([[[0.0, 0.0], [2.0, 2.0]]])
    >>> linf_distance_to_segments(np.array([[2.0, 0.0], [3.0, 2.0]]), seg).tolist()
    [1.0, 1.0]
    """
    p = np.asarray(points, float).reshape(-1, 2)
    s = np.asarray(segments, float).reshape(-1, 2, 2)
    if len(s) == 0:
        return np.full(len(p), np.inf)
    normals, h = segment_facets(s)
    out = np.empty(len(p))
    step = max(1, (1 << 22) // (6 * len(s)))     # bounds the temporary (points × segments × 6)
    for k in range(0, len(p), step):
        q = p[k:k + step]
        g = np.einsum("smk,pk->psm", normals, q) - h[None]
        out[k:k + step] = np.maximum(g.max(axis=2), 0.0).min(axis=1)
    return out


def point_segment_distance(pts, segs) -> np.ndarray:
    """L∞ distance from point ``k`` to segment ``k`` (pairwise, ``(K, 2)`` and ``(K, 2, 2)``).

    Examples
    --------
    >>> point_segment_distance(np.array([[2.0, 0.0]]), np.array([[[0.0, 0.0], [2.0, 2.0]]])).tolist()
    [1.0]
    """
    a, b = segs[:, 0], segs[:, 1]
    e = b - a
    m_e = np.stack([-e[:, 1], e[:, 0]], axis=1)
    m_e = m_e / np.maximum(np.abs(m_e).sum(1, keepdims=True), np.finfo(float).tiny)
    g = np.maximum(np.abs(pts - np.clip(pts, np.minimum(a, b), np.maximum(a, b))).max(1), 0.0)
    # facets ±x̂, ±ŷ: the box distance above; facets ±m_e:
    pa = np.einsum("kd,kd->k", m_e, pts - a)
    return np.maximum(g, np.abs(pa))


def segments_cross(p, q) -> np.ndarray:
    """True where segment ``p[k]`` properly crosses segment ``q[k]`` (pairwise)."""
    def orient(a, b, c):
        return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])

    d1, d2 = orient(p[:, 0], p[:, 1], q[:, 0]), orient(p[:, 0], p[:, 1], q[:, 1])
    d3, d4 = orient(q[:, 0], q[:, 1], p[:, 0]), orient(q[:, 0], q[:, 1], p[:, 1])
    return (d1 * d2 < 0) & (d3 * d4 < 0)


def segment_segment_distance(p, q) -> np.ndarray:
    """L∞ distance between segment ``p[k]`` and segment ``q[k]`` (pairwise, exact).

    For two segments that do not cross, the distance is attained at an
    endpoint of one of them (the Minkowski difference of two segments is a
    parallelogram bounded by such endpoint-to-segment pairs); crossing
    segments are at distance 0.

    Examples
    --------
    >>> p = np.array([[[0.0, 0.0], [1.0, 0.0]]]); q = np.array([[[0.5, 2.0], [0.5, 3.0]]])
    >>> segment_segment_distance(p, q).tolist()
    [2.0]
    """
    d = np.minimum.reduce([point_segment_distance(p[:, 0], q), point_segment_distance(p[:, 1], q),
                           point_segment_distance(q[:, 0], p), point_segment_distance(q[:, 1], p)])
    d[segments_cross(p, q)] = 0.0
    return d
