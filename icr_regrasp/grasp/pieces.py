"""The exact two-finger force-closure set of a polygon: the :class:`GraspSet` of convex pieces ``G_ij``.

For contacts ``p`` on edge ``E_i`` and ``q`` on ``E_j`` (``d = q - p``) the
grasp is force closure iff ``d`` and ``-d`` lie strictly inside the friction
cones (compressive) or ``-d`` and ``d`` do (expansive).  With the local
coordinates ``u = L_i + s``, ``w = L_j + r`` each case is four linear
inequalities in ``(s, r)``; clipped to the cell ``[0, l_i] × [0, l_j]`` they
give one convex polygon.  :func:`grasp_set` builds them
(:mod:`icr_regrasp.grasp.construction`); a :class:`GraspSet` holds them in padded
arrays, offers them as :class:`Piece` records and locates grasps in them.  The
direct test on points is :mod:`icr_regrasp.grasp.closure`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..core.options import MAX_EDGES, MAX_WORK
from ..core.tolerance import Tolerance
from ..geometry.polygon import Polygon
from ..geometry.torus import lift_near
from .clipping import shoelace
from .closure import half_angle, is_force_closure, other_edge
from .construction import build_pieces, check_size, check_work, estimate_work

__all__ = [
    "COMPRESSIVE", "EXPANSIVE", "KIND_NAMES", "GraspSet", "Piece", "grasp_set",
    # re-exported for this module's importers: the build limits and the direct test
    "MAX_EDGES", "MAX_WORK", "check_size", "check_work", "estimate_work", "half_angle",
    "is_force_closure",
]

COMPRESSIVE, EXPANSIVE = 0, 1
KIND_NAMES = ("compressive", "expansive")


@dataclass(frozen=True)
class Piece:
    """One convex force-closure piece, inside grid cell ``(i, j)``.

    Attributes
    ----------
    index : int
        Position in :attr:`GraspSet.pieces`.
    cell : tuple of int
        ``(i, j)``: first finger on edge ``E_i``, second on ``E_j``.
    kind : str
        ``"compressive"`` or ``"expansive"``.
    vertices : ndarray, shape (k, 2)
        Counter-clockwise vertices ``(u, w)`` in grasp space.
    halfplanes : ndarray, shape (4, 3)
        Rows ``(a, b, c)``: the grasp is force closure where ``a u + b w + c > 0``
        for all four rows (and ``(u, w)`` lies in the cell).
    """

    index: int
    cell: tuple
    kind: str
    vertices: np.ndarray
    halfplanes: np.ndarray

    @property
    def area(self) -> float:
        """Area of the piece."""
        return shoelace(self.vertices[None])[0]

    @property
    def bounds(self) -> tuple:
        """``(umin, wmin, umax, wmax)``."""
        lo, hi = self.vertices.min(0), self.vertices.max(0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    def to_shapely(self):
        """The piece as a :class:`shapely.Polygon`."""
        import shapely

        return shapely.Polygon(self.vertices)


class GraspSet:
    """The exact two-finger force-closure set of a polygon, as convex pieces.

    Build it with :func:`grasp_set`.  Pieces are stored in padded arrays for
    vectorised use (``local``, ``counts``) and offered as :class:`Piece`
    objects (``pieces``).  Pieces are sorted by cell ``(i, j)`` then kind.
    """

    def __init__(self, polygon, alpha, tolerance,  # noqa: PLR0913, PLR0917  # the arrays are the data
                 cells, kinds, local, counts, halfplanes, whole=None, *, half_angle_deg=None):
        self.polygon = polygon
        self.alpha = float(alpha)
        # the angle as given, when given in degrees (not recomputed through radians)
        self._half_angle_deg = math.degrees(self.alpha) if half_angle_deg is None \
            else float(half_angle_deg)
        self.tolerance = tolerance
        self.cells = cells
        self.kinds = kinds
        self.local = local
        self.counts = counts
        self.halfplanes = halfplanes
        # True where the piece is its whole cell (no half-plane cuts it): on long
        # thin-edged outlines most pieces are, and their measures are closed-form
        self.whole = np.zeros(len(cells), bool) if whole is None else whole

    @property
    def half_angle_deg(self) -> float:
        """Friction-cone half-angle in degrees (as given, when given in degrees)."""
        return self._half_angle_deg

    @property
    def num_pieces(self) -> int:
        """Number of convex pieces."""
        return len(self.cells)

    @cached_property
    def origins(self) -> np.ndarray:
        """``(L_i, L_j)`` of each piece's cell, shape (P, 2)."""
        L = self.polygon.cumulative
        return np.stack([L[self.cells[:, 0]], L[self.cells[:, 1]]], axis=1)

    @cached_property
    def vertices(self) -> np.ndarray:
        """Global ``(u, w)`` vertices, padded with NaN, shape (P, 8, 2)."""
        return self.local + self.origins[:, None, :]

    @cached_property
    def areas(self) -> np.ndarray:
        """Area of each piece."""
        lens = self.polygon.edge_lengths
        out = lens[self.cells[:, 0]] * lens[self.cells[:, 1]]
        cut = np.flatnonzero(~self.whole)
        out[cut] = shoelace(self.local[cut], self.counts[cut])
        return out

    @cached_property
    def bounds(self) -> np.ndarray:
        """``(umin, wmin, umax, wmax)`` of each piece, shape (P, 4)."""
        L = self.polygon.cumulative
        i, j = self.cells[:, 0], self.cells[:, 1]
        out = np.stack([L[i], L[j], L[i + 1], L[j + 1]], axis=1)
        cut = np.flatnonzero(~self.whole)
        v = self.local[cut] + self.origins[cut, None, :]  # NaN padding: fmin/fmax skip it
        out[cut] = np.concatenate([np.fmin.reduce(v, axis=1), np.fmax.reduce(v, axis=1)], axis=1)
        return out

    @cached_property
    def pieces(self) -> list:
        """The pieces as :class:`Piece` objects."""
        return [Piece(k, (int(c[0]), int(c[1])), KIND_NAMES[int(t)],
                      self.vertices[k, : self.counts[k]].copy(), self.halfplanes[k])
                for k, (c, t) in enumerate(zip(self.cells, self.kinds))]

    @cached_property
    def _cell_keys(self) -> np.ndarray:
        return self.cells[:, 0].astype(np.int64) * self.polygon.n + self.cells[:, 1]

    def pieces_in_cell(self, i: int, j: int) -> np.ndarray:
        """Indices of the pieces in cell ``(i, j)`` (zero, one or two)."""
        key = int(i) * self.polygon.n + int(j)
        lo, hi = np.searchsorted(self._cell_keys, [key, key + 1])
        return np.arange(lo, hi)

    def locate(self, u, w) -> np.ndarray:
        """Index of the piece holding each grasp strictly, or -1 (vectorised).

        ``u`` and ``w`` are arc lengths (any real, taken mod ``L``).  A grasp is
        held strictly when all four force-closure inequalities hold with the
        margin ``tolerance.fc(L)``.  A finger at a vertex (within
        ``tolerance.length(L)`` on either side of it) may use the cone of either
        incident edge.
        """
        P = self.polygon
        u = np.mod(np.asarray(u, dtype=float), P.perimeter)
        w = np.mod(np.asarray(w, dtype=float), P.perimeter)
        u, w = np.broadcast_arrays(u, w)
        shape = u.shape
        u, w = u.ravel(), w.ravel()
        out = np.full(u.shape, -1, dtype=np.int64)
        if self.num_pieces == 0:
            return out.reshape(shape)
        iu, su = P.edge_of(u)
        iw, sw = P.edge_of(w)
        tol = self.tolerance.length(P.perimeter)
        ou, at_u = other_edge(P, iu, su, tol)
        ow, at_w = other_edge(P, iw, sw, tol)
        cand = [(iu, iw), (ou, iw), (iu, ow), (ou, ow)]
        use = [np.ones_like(at_u), at_u, at_w, at_u & at_w]
        eps = self.tolerance.fc(P.perimeter)
        for (ci, cj), m in zip(cand, use):
            todo = m & (out < 0)
            if not todo.any():
                continue
            keys = ci[todo].astype(np.int64) * P.n + cj[todo]
            lo = np.searchsorted(self._cell_keys, keys, side="left")
            hi = np.searchsorted(self._cell_keys, keys, side="right")
            idx = np.flatnonzero(todo)
            for off in (0, 1):
                k = lo + off
                ok = k < hi
                kk = np.where(ok, k, 0)
                # unwrap u, w to the cell's own copy (a vertex on the seam is at L, not 0)
                L0 = self.origins[kk]
                uu = u[idx] + P.perimeter * np.round((L0[:, 0] - u[idx]) / P.perimeter)
                ww = w[idx] + P.perimeter * np.round((L0[:, 1] - w[idx]) / P.perimeter)
                H = self.halfplanes[kk]
                g = H[:, :, 0] * uu[:, None] + H[:, :, 1] * ww[:, None] + H[:, :, 2]
                hit = ok & np.all(g > eps, axis=1) & (out[idx] < 0)
                out[idx[hit]] = kk[hit]
        return out.reshape(shape)

    def contains(self, u, w) -> np.ndarray:
        """True where ``(u, w)`` is strictly force closure (vectorised)."""
        return self.locate(u, w) >= 0

    def lift(self, pieces, v) -> np.ndarray:
        """The copies ``v + kL`` of grasps ``v`` (K, 2) nearest to the cells of ``pieces`` (K,).

        Grasp-space points are unwrapped (any reals, taken mod ``L``); this puts
        each point into the cell copy of the piece that holds it, so that
        segments from the piece's own points stay inside one cell copy.
        """
        cum = self.polygon.cumulative
        ks = np.asarray(pieces)
        mid = 0.5 * (self.origins[ks] + np.stack([cum[self.cells[ks, 0] + 1],
                                                  cum[self.cells[ks, 1] + 1]], 1))
        return lift_near(v, mid, self.polygon.perimeter)

    def __repr__(self) -> str:
        return (f"GraspSet({self.polygon.name!r}, half_angle_deg={self.half_angle_deg:.6g}, "
                f"pieces={self.num_pieces})")


def grasp_set(polygon: Polygon, half_angle_deg=None, *, mu=None,
              tolerance: Tolerance | None = None, max_edges=MAX_EDGES) -> GraspSet:
    """Compute all force-closure pieces of a polygon.

    Parameters
    ----------
    polygon : Polygon
        The object.
    half_angle_deg : float, optional
        Friction-cone half-angle α in degrees, in (0, 90).
    mu : float, optional
        Friction coefficient μ = tan α (instead of ``half_angle_deg``).
    tolerance : Tolerance, optional
        Defaults to the polygon's tolerance.
    max_edges : int or None, default 5000
        Refuse polygons with more edges than this (the work grows like
        ``n**2``); ``None`` means no limit.

    Returns
    -------
    GraspSet

    Raises
    ------
    InvalidInputError
        If the half-angle or μ is out of range.
    TooLargeError
        If the polygon has more than ``max_edges`` edges.

    Examples
    --------
    >>> from icr_regrasp import Polygon
    >>> G = grasp_set(Polygon([[0, 0], [2, 0], [2, 1], [0, 1]]), 10)
    >>> sorted({p.cell for p in G.pieces})
    [(0, 2), (1, 3), (2, 0), (3, 1)]
    """
    alpha = half_angle(half_angle_deg, mu)
    check_size(polygon, max_edges)
    tol = tolerance or polygon.tolerance
    return GraspSet(polygon, alpha, tol, *build_pieces(polygon, alpha, tol),
                    half_angle_deg=half_angle_deg)
