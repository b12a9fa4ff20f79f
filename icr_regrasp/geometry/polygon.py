"""Simple polygons: validation and arc-length parametrisation.

The polygon is the first link of the data flow
polygon → grasp pieces → nodes → switching graph → margins → plans.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..core.errors import InvalidInputError, InvalidPolygonError
from ..core.formats import format_of, parse_text, read_text_file
from ..core.tolerance import DEFAULT_TOLERANCE, NEAR_BOUNDARY_REL, Tolerance

__all__ = ["Polygon", "SIZE_RANGE", "GraspPoints", "grasp_at_points"]

SIZE_RANGE = (1e-100, 1e100)
"""The accepted sizes (largest extent of the bounding box) of a polygon.

Validation (distinct vertices, zero area, simplicity, orientation) works on
the vertices translated and scaled to unit size, so it is right at any
scale; the grasp computations square lengths, so sizes outside this range
(where squares overflow or underflow a float) are refused with a message
instead of giving a wrong graph.  Rescale such a shape (every result scales
with it).
"""


@dataclass(frozen=True, eq=False)
class Polygon:
    """A simple polygon, counter-clockwise, with arc-length coordinates.

    Parameters
    ----------
    vertices : array_like, shape (n, 2)
        The vertices in order.  A closed ring (last vertex equal to the first)
        is accepted and the closing vertex dropped; a clockwise ring is
        reversed while the given first vertex stays ``v_0``.
    name : str, optional
        A label used in tables and file output.
    tolerance : Tolerance, optional
        Tolerances used to validate the ring (relative to its size).

    Raises
    ------
    InvalidPolygonError
        If the values are not finite, there are fewer than 3 distinct
        vertices, a vertex repeats, an edge has zero length, or the ring is
        not simple.

    Examples
    --------
    >>> P = Polygon([[0, 0], [2, 0], [2, 1], [0, 1]])
    >>> P.n, P.perimeter
    (4, 6.0)
    >>> P.point_at(2.5)
    array([2. , 0.5])
    >>> Polygon([[0, 0], [0, 1], [2, 1], [2, 0]]).vertices.tolist()   # clockwise in, CCW out
    [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]
    """

    vertices: np.ndarray
    name: str = "polygon"
    tolerance: Tolerance = field(default=DEFAULT_TOLERANCE, repr=False)

    def __post_init__(self):
        v = _validated_ring(self.vertices, self.tolerance)
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)

    # ------------------------------------------------------------------ input
    @classmethod
    def from_file(cls, path, *, name=None, tolerance=DEFAULT_TOLERANCE,
                  max_bytes=None) -> "Polygon":
        """Read a polygon from a JSON, CSV or WKT file.

        JSON is ``{"vertices": [[x, y], ...]}`` (as in the benchmark shapes) or
        a bare list of pairs; CSV is one ``x,y`` per line (a first line holding
        no number is a header and skipped); WKT is a ``POLYGON`` without holes
        or a ``LINEARRING``.  Files larger than ``max_bytes`` (default
        :data:`~icr_regrasp.core.formats.MAX_FILE_BYTES`, 64 MiB) are refused.

        Raises
        ------
        ShapeFileError
            If the file is missing, unreadable or malformed.
        TooLargeError
            If the file is larger than the size limit.
        InvalidPolygonError
            If the file holds a ring that is not a simple polygon.
        """
        p = Path(os.fspath(path))
        text = read_text_file(p, "shape file", max_bytes=max_bytes)
        return cls.from_text(text, fmt=format_of(p, text), name=name or p.stem,
                             tolerance=tolerance, source=str(p))

    @classmethod
    def from_text(cls, text, *, fmt="json", name="polygon", tolerance=DEFAULT_TOLERANCE,
                  source="<text>") -> "Polygon":
        """Parse a polygon from the text of a JSON, CSV or WKT file (``fmt``)."""
        verts, file_name = parse_text(text, fmt, source)
        return cls(verts, name=file_name or name, tolerance=tolerance)

    # ------------------------------------------------------------- geometry
    @property
    def n(self) -> int:
        """Number of vertices (= number of edges)."""
        return len(self.vertices)

    @cached_property
    def fingerprint(self) -> dict:
        """What identifies the shape a plan is for: ``{"vertices", "perimeter", "sha256"}``.

        ``sha256`` is the first 16 hex digits of the SHA-256 of the edge lengths
        (relative to ``L``) and the turning angles at the vertices, from vertex 0,
        each rounded to 9 decimals: the same for a moved, turned or re-read copy
        of the shape (arc lengths and force closure are the same there), different
        for another shape or another first vertex.

        Examples
        --------
        >>> P = Polygon([[0, 0], [2, 0], [2, 1], [0, 1]])
        >>> fp = P.fingerprint
        >>> fp["vertices"], fp["perimeter"], len(fp["sha256"])
        (4, 6.0, 16)
        >>> P.transformed(angle=30.0, shift=(5.0, 1.0)).fingerprint["sha256"] == fp["sha256"]
        True
        """
        e = self.edge_vectors
        heading = np.arctan2(e[:, 1], e[:, 0])
        turn = np.mod(heading - np.roll(heading, 1) + np.pi, 2 * np.pi) - np.pi
        data = np.round(np.concatenate([self.edge_lengths / self.perimeter, turn]), 9) + 0.0
        digest = hashlib.sha256(np.ascontiguousarray(data).tobytes()).hexdigest()[:16]
        return {"vertices": int(self.n), "perimeter": self.perimeter, "sha256": digest}

    @cached_property
    def edge_vectors(self) -> np.ndarray:
        """``v_{i+1} - v_i`` for each edge, shape (n, 2)."""
        v = self.vertices
        return np.roll(v, -1, axis=0) - v

    @cached_property
    def edge_lengths(self) -> np.ndarray:
        """Edge lengths ``l_i``, shape (n,)."""
        return np.hypot(self.edge_vectors[:, 0], self.edge_vectors[:, 1])

    @cached_property
    def cumulative(self) -> np.ndarray:
        """Arc length at each vertex, ``L_0 = 0 … L_n = L``, shape (n + 1,)."""
        c = np.concatenate([[0.0], np.cumsum(self.edge_lengths)])
        return c

    @property
    def perimeter(self) -> float:
        """Perimeter ``L``."""
        return float(self.cumulative[-1])

    @cached_property
    def tangents(self) -> np.ndarray:
        """Unit tangents ``t_i``, shape (n, 2)."""
        return self.edge_vectors / self.edge_lengths[:, None]

    @cached_property
    def normals(self) -> np.ndarray:
        """Inward unit normals ``n_i`` (``t_i`` rotated by +90°), shape (n, 2)."""
        t = self.tangents
        return np.stack([-t[:, 1], t[:, 0]], axis=1)

    @cached_property
    def diameter(self) -> float:
        """Largest extent of the bounding box (a scale for tolerances)."""
        return float(np.ptp(self.vertices, axis=0).max())

    def edge_of(self, u):
        """Edge index and local offset of arc length(s) ``u`` (taken mod ``L``).

        Returns ``(i, s)`` with ``L_i <= u mod L < L_{i+1}`` and ``s = u mod L - L_i``.

        Examples
        --------
        >>> P = Polygon([[0, 0], [2, 0], [2, 1], [0, 1]])
        >>> P.edge_of([0.5, 2.0, 6.5])
        (array([0, 1, 0]), array([0.5, 0. , 0.5]))
        """
        u = np.mod(np.asarray(u, dtype=float), self.perimeter)
        i = np.searchsorted(self.cumulative, u, side="right") - 1
        i = np.clip(i, 0, self.n - 1)
        return i, u - self.cumulative[i]

    def point_at(self, u) -> np.ndarray:
        """Contact point(s) at arc length ``u`` (any real, taken mod ``L``)."""
        i, s = self.edge_of(u)
        return self.vertices[i] + s[..., None] * self.tangents[i]

    def contact(self, u):
        """Describe a contact: ``(edge index, fraction along the edge, x, y)``."""
        i, s = self.edge_of(float(u))
        x, y = self.vertices[int(i)] + float(s) * self.tangents[int(i)]
        return int(i), float(s / self.edge_lengths[int(i)]), float(x), float(y)

    def nearest(self, points):
        """Arc length of the boundary point nearest to each point, and the distance to it.

        Parameters
        ----------
        points : array_like, shape (2,) or (k, 2)
            Points ``x, y`` in the shape's units (inside, outside or on the boundary).

        Returns
        -------
        u, distance : ndarray (or floats for one point)
            ``u`` in ``[0, L)``; ``distance`` is the Euclidean distance to
            ``point_at(u)``.

        Examples
        --------
        >>> P = Polygon([[0, 0], [2, 0], [2, 1], [0, 1]])
        >>> P.nearest([[1.0, -0.5], [2.2, 0.5]])
        (array([1. , 2.5]), array([0.5, 0.2]))
        """
        q = np.asarray(points, dtype=float)
        one = q.ndim == 1
        q = np.atleast_2d(q)
        if q.shape[-1] != 2 or q.ndim != 2 or not np.all(np.isfinite(q)):
            raise InvalidInputError(f"points must be finite (x, y) pairs, got {points!r}")
        d = q[:, None, :] - self.vertices[None, :, :]                  # (k, n, 2)
        s = np.clip(np.einsum("kni,ni->kn", d, self.tangents), 0.0, self.edge_lengths[None, :])
        foot = self.vertices[None] + s[..., None] * self.tangents[None]
        dist = np.hypot(*np.moveaxis(q[:, None, :] - foot, -1, 0))
        i = np.argmin(dist, axis=1)
        k = np.arange(len(q))
        u = np.mod(self.cumulative[i] + s[k, i], self.perimeter)
        dd = dist[k, i]
        return (float(u[0]), float(dd[0])) if one else (u, dd)

    # -------------------------------------------------------- transformations
    def transformed(self, *, angle=0.0, scale=1.0, shift=(0.0, 0.0), first=0) -> "Polygon":
        """A rotated (radians), scaled, shifted copy whose ``v_0`` is vertex ``first``."""
        c, s = np.cos(angle), np.sin(angle)
        R = np.array([[c, -s], [s, c]])
        v = np.roll(self.vertices, -first, axis=0) @ R.T * scale + np.asarray(shift, float)
        return Polygon(v, name=self.name, tolerance=self.tolerance)

    def to_shapely(self):
        """The polygon as a :class:`shapely.Polygon`."""
        import shapely

        return shapely.Polygon(self.vertices)

    def to_dict(self) -> dict:
        """JSON-ready ``{"name": ..., "vertices": [[x, y], ...]}``."""
        return {"name": self.name, "vertices": self.vertices.tolist()}

    def __repr__(self) -> str:
        return f"Polygon(name={self.name!r}, n={self.n}, perimeter={self.perimeter:.6g})"


# ---------------------------------------------------------------- helpers
def _validated_ring(vertices, tol: Tolerance) -> np.ndarray:
    try:
        v = np.array(vertices, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidPolygonError(f"vertices must be numbers in an (n, 2) array: {err}") from err
    if v.size == 0:
        raise InvalidPolygonError("a polygon needs at least 3 distinct vertices, got 0")
    if v.ndim != 2 or v.shape[1] != 2:
        raise InvalidPolygonError(f"vertices must have shape (n, 2), got {v.shape}")
    if not np.all(np.isfinite(v)):
        k = int(np.argwhere(~np.isfinite(v))[0, 0])
        raise InvalidPolygonError(f"vertex {k} is not finite: {v[k].tolist()}")
    if len(v) >= 2 and np.array_equal(v[0], v[-1]):
        v = v[:-1]
    lo, hi = v.min(axis=0), v.max(axis=0)
    scale = float(np.max(hi / 2 - lo / 2) * 2) if len(v) else 0.0  # halves: no overflow
    if scale > 0 and not SIZE_RANGE[0] <= scale <= SIZE_RANGE[1]:
        raise InvalidPolygonError(
            f"the polygon's size {scale:.3g} is outside the supported range "
            f"[{SIZE_RANGE[0]:.0e}, {SIZE_RANGE[1]:.0e}] (lengths would over- or underflow when "
            "squared); rescale its coordinates")
    # every product below is computed on the ring translated and scaled to unit size
    unit = (v - (lo / 2 + hi / 2)) / scale if scale > 0 else np.zeros_like(v)
    eps = tol.geometry_rel
    keys = np.round(unit / eps)
    uniq, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    n_distinct = len(uniq)
    if n_distinct < 3:
        exact = len(np.unique(v, axis=0))
        if exact >= 3:
            raise InvalidPolygonError(
                f"the polygon is too thin for its size: its {exact} distinct vertices merge into "
                f"{n_distinct} at the geometry tolerance ({eps:.3g} of the size {scale:.3g}); "
                "its extent across is below that tolerance")
        raise InvalidPolygonError(f"a polygon needs at least 3 distinct vertices, got {n_distinct}")
    seg = np.roll(unit, -1, axis=0) - unit
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    short = np.flatnonzero(lengths <= eps)
    if len(short):
        k = int(short[0])
        raise InvalidPolygonError(
            f"edge {k} has zero length: vertex {k} {v[k].tolist()} repeats as vertex {(k + 1) % len(v)}")
    inverse = np.asarray(inverse).ravel()
    again = np.flatnonzero(first[inverse] != np.arange(len(v)))
    if len(again):  # a vertex revisited (adjacent repeats were zero-length edges above)
        k = int(again[0])
        raise InvalidPolygonError(
            f"vertex {k} {v[k].tolist()} repeats vertex {int(first[inverse[k]])}; "
            "only a closing vertex may repeat the first")
    centred = unit - unit.mean(axis=0)
    if np.linalg.svd(centred, compute_uv=False)[-1] <= eps * np.sqrt(len(v)):
        raise InvalidPolygonError("the polygon has zero area: all vertices lie on one line")
    _check_simple(unit, eps, v, scale)
    area2 = float(np.sum(unit[:, 0] * np.roll(unit[:, 1], -1) - np.roll(unit[:, 0], -1) * unit[:, 1]))
    if area2 < 0:  # clockwise: reverse, keeping v_0
        v = np.concatenate([v[:1], v[:0:-1]])
    return np.ascontiguousarray(v)


def _check_simple(v: np.ndarray, eps: float, user: np.ndarray, scale: float) -> None:
    """Refuse self-intersecting and self-touching rings (shapely does the test).

    ``v`` is the ring at unit size (decided on), ``user`` the same ring as given
    (for the location in the message), ``scale`` its size.
    """
    import shapely

    ring = shapely.LinearRing(v)
    if ring.is_simple:
        # shapely treats touching within float precision as simple; also refuse
        # non-adjacent edges closer than eps (self-touching rings).
        _check_clearance(v, eps, scale)
        return
    reason = shapely.is_valid_reason(shapely.Polygon(user))
    if reason.startswith("Valid"):
        reason = shapely.is_valid_reason(shapely.Polygon(v)) + " (at unit size)"
    raise InvalidPolygonError(f"the ring is not simple (it crosses or touches itself): {reason}")


def _check_clearance(v: np.ndarray, eps: float, scale: float) -> None:
    import shapely

    n = len(v)
    if n <= 3:
        return
    segs = shapely.linestrings(np.stack([v, np.roll(v, -1, axis=0)], axis=1))
    tree = shapely.STRtree(segs)
    a, b = tree.query(segs, predicate="dwithin", distance=eps)
    keep = (a < b) & ((b - a) % n != 1) & ((a - b) % n != 1)
    if np.any(keep):
        i, j = int(a[keep][0]), int(b[keep][0])
        raise InvalidPolygonError(f"the ring touches itself: edges {i} and {j} meet "
                                  f"(closer than {eps * scale:.3g})")


class GraspPoints(tuple):
    """A grasp ``(u, w)`` chosen by contact points, with the distances it moved them.

    A plain pair wherever a grasp is expected (``plan_regrasp(sg, start=...)``);
    ``distances`` holds the distance from each given point to its contact on
    the boundary, in the shape's units, and ``distance`` the larger one.
    """

    distances: tuple

    def __new__(cls, u, w, distances):
        self = super().__new__(cls, (float(u), float(w)))
        self.distances = (float(distances[0]), float(distances[1]))
        return self

    @property
    def distance(self) -> float:
        """The larger of the two distances."""
        return max(self.distances)

    def __repr__(self) -> str:
        return (f"GraspPoints(u={self[0]:.6g}, w={self[1]:.6g}, "
                f"distances=({self.distances[0]:.3g}, {self.distances[1]:.3g}))")


def _limit_words(max_distance):
    """What the distance limit of :func:`grasp_at_points` is, in words (no parameter names)."""
    if max_distance is None:
        return f"{NEAR_BOUNDARY_REL:.0%} of the perimeter"
    return "the limit asked for"


def grasp_at_points(polygon, p1, p2, *, max_distance=None) -> GraspPoints:
    """The grasp whose two contacts are the boundary points nearest to ``p1`` and ``p2``.

    Parameters
    ----------
    polygon : Polygon
    p1, p2 : (float, float)
        Where fingers 1 and 2 touch the object, ``x, y`` in the shape's units.
    max_distance : float, optional
        Refuse a point farther than this from the boundary (default
        ``NEAR_BOUNDARY_REL * L``, 1 % of the perimeter).

    Returns
    -------
    GraspPoints
        ``(u, w)`` (arc lengths) with ``.distances``.

    Raises
    ------
    InvalidInputError
        If a point is farther than ``max_distance`` from the boundary, or the
        two points have the same nearest contact.

    Examples
    --------
    >>> P = Polygon([[0, 0], [2, 0], [2, 1], [0, 1]])
    >>> g = grasp_at_points(P, (1.0, 0.01), (1.0, 1.0))
    >>> g, g.distance
    (GraspPoints(u=1, w=4, distances=(0.01, 0)), 0.01)
    >>> grasp_at_points(P, (1.0, 0.5), (1.0, 1.0))
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: point 1 (1, 0.5) is 0.5 from the boundary, ...
    """
    L = polygon.perimeter
    limit = NEAR_BOUNDARY_REL * L if max_distance is None else float(max_distance)
    u, d = polygon.nearest([p1, p2])
    for k, (p, dk) in enumerate(zip((p1, p2), d), 1):
        if dk > limit:
            x, y = (float(v) for v in p)
            raise InvalidInputError(
                f"point {k} ({x:.6g}, {y:.6g}) is {dk:.3g} from the boundary, farther than "
                f"{limit:.3g} ({_limit_words(max_distance)}): give contact points on the outline")
    if abs(np.remainder(u[0] - u[1] + L / 2, L) - L / 2) <= polygon.tolerance.length(L):
        raise InvalidInputError(f"points {tuple(map(float, p1))} and {tuple(map(float, p2))} have "
                                "the same nearest contact: two fingers cannot share a point")
    return GraspPoints(u[0], u[1], d)
