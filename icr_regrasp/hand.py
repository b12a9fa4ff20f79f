"""Hands: which boundary points each finger can reach, and how far apart the fingers stay.

A :class:`Hand` gives each finger f ∈ {1, 2, 3} a *reachable set* R_f: a finite
union of closed arcs of arc length on the circle [0, L) of the object's
boundary.  Two optional parts shrink every R_f or the grasps made of them:

* **forbidden arcs** (fragile or slippery places), removed from every R_f;
* a **minimum separation** d ≥ 0: two fingers in contact at the same time are
  at least d apart along the boundary (:func:`circular_distance`).

A hand is made either from arcs (:class:`Hand`, :meth:`Hand.free`) or from a
planar kinematic model (:meth:`Hand.planar`): three serial fingers of two or
three links whose fingertips must touch the boundary without the links
entering the object.  Either way the arcs are normalised once the perimeter L
is known into sorted, merged, non-wrapping closed intervals ``[lo, hi]`` of
[0, L] (an arc across the seam u = 0 ≡ L is kept as two intervals), so that
R_f × R_g is a union of axis-aligned rectangles of the grasp space
(:meth:`Hand.pair_boxes`).

Angles are radians in Python and degrees in the ``icr-regrasp-hand/1`` JSON
format (:meth:`Hand.to_dict`).
"""

from __future__ import annotations

import json
import math
import numbers
import os
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from .errors import InvalidInputError
from .shapeio import load_shape
from .tolerance import DEFAULT_TOLERANCE, Tolerance

__all__ = ["FINGERS", "HAND_FORMAT", "Hand", "PlanarKinematics", "circular_distance"]

FINGERS = (1, 2, 3)
"""The names of the three fingers."""

HAND_FORMAT = "icr-regrasp-hand/1"
"""The ``format`` field of a hand file."""

_TWO_PI = 2.0 * math.pi
_IK_REFINE = 9  # ik() samples a redundant joint 9 times as densely as the reach computation


def circular_distance(a, b, perimeter):
    """Distance along the circle of length ``perimeter`` between arc lengths ``a`` and ``b``.

    Vectorised (numpy broadcasting); the result lies in ``[0, perimeter / 2]``.

    Examples
    --------
    >>> circular_distance(1.0, 9.0, 10.0)
    2.0
    >>> circular_distance([0.0, 2.5], [5.0, 12.5], 10.0).tolist()
    [5.0, 0.0]
    """
    L = float(perimeter)
    r = np.mod(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)), L)
    out = np.minimum(r, L - r)
    return float(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class PlanarKinematics:
    """The kinematic description of a planar hand (kept so that it can be drawn and re-checked).

    Attributes
    ----------
    pose : tuple of float
        ``(x, y, theta)``: the object is rotated by ``theta`` (radians) about
        the origin, then translated by ``(x, y)``, into the palm frame.
    bases : tuple of (float, float)
        The base of each finger in the palm frame.
    links : tuple of tuple of float
        The link lengths of each finger (two or three links).
    joint_limits : tuple
        Per finger, per joint, ``(lo, hi)`` in radians or ``None`` (no limit).
        Joint 1 is the absolute angle of link 1 from the palm's x axis; each
        later joint is the angle of its link relative to the previous link.
    link_collision : bool
        Whether the links must stay out of the object's interior.
    resolution : int
        Grid cells per perimeter used to bracket the endpoints of R_f that
        joint limits and collisions add.
    redundancy_samples : int
        Samples of the first joint per branch in the inverse kinematics of a
        three-link finger.
    """

    pose: tuple
    bases: tuple
    links: tuple
    joint_limits: tuple
    link_collision: bool
    resolution: int
    redundancy_samples: int

    @property
    def needs_bracketing(self) -> bool:
        """True when joint limits or link collisions may cut the workspace annuli."""
        limited = any(lim is not None for fl in self.joint_limits for lim in fl)
        return bool(self.link_collision or limited)


class Hand:
    """A three-fingered hand: reachable arcs per finger, forbidden arcs, minimum separation.

    Parameters
    ----------
    reach : mapping, optional
        ``{finger: [(start, end), ...]}`` for fingers among 1, 2, 3: the
        closed arcs (arc length) the finger reaches.  ``start > end`` means
        the arc runs across the seam u = 0 ≡ L; ``start == end`` is a single
        point and holds no grasp, so it is dropped.  A finger left out
        reaches everywhere.  Endpoints lie in [0, L] (L is the same place as 0).
    forbidden : sequence of (start, end), optional
        Closed arcs that no finger may touch; removed from every R_f (R_f is
        the closure of what remains).
    min_separation : float, default 0
        Smallest circular distance d between any two fingers in contact at the
        same time; 0 ≤ d < L/3.
    perimeter : float, optional
        The perimeter L of the object.  Without it the hand is *unbound*: it
        is validated as far as possible and :meth:`bind` later normalises the
        arcs for a given polygon.  Queries about arcs need a bound hand.
    tolerance : Tolerance, optional
        Arc endpoints closer than ``tolerance.length(L)`` are merged.

    Raises
    ------
    InvalidInputError
        On an unknown finger, a malformed or non-finite arc, an arc outside
        [0, L], or a separation that is negative, not finite or ≥ L/3.

    Notes
    -----
    A hand is immutable; :meth:`bind` returns a new hand.  ``reach_of(f)``
    arrays are read-only.

    Examples
    --------
    >>> h = Hand({1: [(5.0, 1.0)], 2: [(0.0, 2.0), (1.5, 3.0)]}, forbidden=[(2.5, 2.75)],
    ...          min_separation=0.5, perimeter=6.0)
    >>> h.reach_of(1).tolist()          # the wrapped arc, split at the seam
    [[0.0, 1.0], [5.0, 6.0]]
    >>> h.reach_of(2).tolist()          # merged, then the forbidden arc removed
    [[0.0, 2.5], [2.75, 3.0]]
    >>> h.reaches(1, [0.5, 3.0, 6.0]).tolist()
    [True, False, True]
    >>> Hand.free().is_free
    True
    """

    __slots__ = ("_L", "_base", "_d", "_forb", "_given", "_given_forbidden", "_kin", "_palm",
                 "_polygon", "_reach", "_shrunk", "_tol")

    def __init__(self, reach=None, *, forbidden=(), min_separation=0.0, perimeter=None,
                 tolerance=DEFAULT_TOLERANCE):
        given = _check_reach_mapping(reach)
        given_forbidden = _check_arc_list(forbidden, "forbidden arcs")
        self._setup(given, given_forbidden, min_separation, perimeter, tolerance)

    # ----------------------------------------------------------- construction
    def _setup(self, given, given_forbidden, d, perimeter, tolerance, *, kin=None, polygon=None,
               palm=None, kin_reach=None, shrunk=None):
        if not isinstance(tolerance, Tolerance):
            raise InvalidInputError(f"tolerance must be a Tolerance, got {type(tolerance).__name__}")
        d = _finite_number(d, "min_separation")
        if d < 0:
            raise InvalidInputError(f"min_separation must be >= 0, got {d!r}")
        L = None
        if perimeter is not None:
            L = _finite_number(perimeter, "perimeter")
            if L <= 0:
                raise InvalidInputError(f"perimeter must be > 0, got {L!r}")
            if d >= L / 3:
                raise InvalidInputError(
                    f"min_separation must be < L/3 = {L / 3:.6g} (three fingers on a boundary of "
                    f"length L = {L:.6g}), got {d!r}")
        s = object.__setattr__
        s(self, "_given", MappingProxyType(dict(given)))
        s(self, "_given_forbidden", tuple(given_forbidden))
        s(self, "_d", d)
        s(self, "_L", L)
        s(self, "_tol", tolerance)
        s(self, "_kin", kin)
        s(self, "_polygon", polygon)
        s(self, "_palm", palm)
        s(self, "_shrunk", shrunk)
        if L is None:
            s(self, "_base", None)
            s(self, "_forb", None)
            s(self, "_reach", None)
            return
        eps = tolerance.length(L)
        base = {}
        for f in FINGERS:
            if kin_reach is not None:
                base[f] = _frozen(_normalise(kin_reach[f], L, eps, f"finger {f}", check=False))
            elif given.get(f) is None:
                base[f] = _frozen(np.array([[0.0, L]]))
            else:
                base[f] = _frozen(_normalise(given[f], L, eps, f"finger {f}"))
        forb = _frozen(_normalise(given_forbidden, L, eps, "forbidden arcs"))
        s(self, "_base", MappingProxyType(base))
        s(self, "_forb", forb)
        s(self, "_reach", MappingProxyType({f: _frozen(_subtract(base[f], forb, eps))
                                            for f in FINGERS}))

    def __setattr__(self, name, value):
        raise AttributeError(f"a Hand is immutable; cannot set {name!r}")

    def __getstate__(self):
        state = {k: getattr(self, k) for k in self.__slots__}
        for k, v in state.items():
            if isinstance(v, MappingProxyType):
                state[k] = dict(v)
        return state

    def __setstate__(self, state):
        import shapely

        for k, v in state.items():
            object.__setattr__(self, k, MappingProxyType(v) if isinstance(v, dict) else v)
        for k in ("_base", "_reach"):
            if state[k] is not None:
                for a in state[k].values():
                    a.setflags(write=False)
        if state["_forb"] is not None:
            state["_forb"].setflags(write=False)
        if state["_shrunk"] is not None:
            shapely.prepare(state["_shrunk"])

    def __delattr__(self, name):
        raise AttributeError(f"a Hand is immutable; cannot delete {name!r}")

    @classmethod
    def free(cls, *, perimeter=None, tolerance=DEFAULT_TOLERANCE) -> Hand:
        """Three free-flying point fingers: each reaches everywhere, no separation.

        Examples
        --------
        >>> Hand.free(perimeter=6.0).reach_of(3).tolist()
        [[0.0, 6.0]]
        """
        return cls(None, perimeter=perimeter, tolerance=tolerance)

    def bind(self, polygon) -> Hand:
        """Bind the hand to an object: a :class:`~icr_regrasp.polygon.Polygon` (or its perimeter).

        An arcs hand is normalised and validated against the perimeter L; a
        planar hand is recomputed for a different polygon (its kinematics
        needs the shape, not only L).  Binding to the same object returns
        ``self``.

        Examples
        --------
        >>> from icr_regrasp.shapeio import load_shape
        >>> Hand({1: [(0.5, 1.5)]}).bind(load_shape("builtin:rectangle")).reach_of(1).tolist()
        [[0.5, 1.5]]
        """
        if self._kin is not None:
            if isinstance(polygon, numbers.Real) and not isinstance(polygon, bool):
                if abs(float(polygon) - self._L) <= self._tol.length(self._L):
                    return self
                raise InvalidInputError(
                    f"a planar hand needs the polygon itself to be bound to another object, "
                    f"got the perimeter {polygon!r}")
            poly = load_shape(polygon)
            if poly is self._polygon:
                return self
            return Hand._planar_from_kinematics(poly, self._kin, self._given_forbidden, self._d,
                                                self._tol)
        if isinstance(polygon, numbers.Real) and not isinstance(polygon, bool):
            L = polygon
        else:
            L = load_shape(polygon).perimeter
        if self._L is not None and abs(float(L) - self._L) <= self._tol.length(self._L):
            return self
        return Hand(dict(self._given), forbidden=self._given_forbidden, min_separation=self._d,
                    perimeter=L, tolerance=self._tol)

    # ------------------------------------------------------------- planar hand
    @classmethod
    def planar(cls, polygon, *, bases, links, pose=(0.0, 0.0, 0.0), joint_limits=None,
               link_collision=True, forbidden=(), min_separation=0.0, resolution=2048,
               redundancy_samples=16, tolerance=None) -> Hand:
        """Three planar serial fingers of two or three links, with bases in the palm frame.

        Parameters
        ----------
        polygon : Polygon or str
            The object (anything :func:`~icr_regrasp.shapeio.load_shape` accepts).
        bases : sequence of 3 (x, y)
            The base of each finger in the palm frame; must lie outside the
            placed object.
        links : sequence of 3 sequences of 2 or 3 positive floats
            The link lengths of each finger.
        pose : (x, y, theta), default (0, 0, 0)
            The object's pose in the palm frame: rotate by ``theta`` (radians)
            about the origin, then translate by ``(x, y)``.
        joint_limits : sequence, optional
            ``None`` (no limits) or, per finger, ``None`` or one ``(lo, hi)``
            per joint in radians (``None`` for an unlimited joint).  Joint 1
            is the absolute angle of link 1 from the palm's x axis, each later
            joint the angle relative to the previous link; an angle satisfies
            a limit when some representative ``q + 2πk`` lies in ``[lo, hi]``.
        link_collision : bool, default True
            Links must not enter the object's interior (touching the boundary,
            e.g. at the fingertip, is allowed).
        forbidden, min_separation
            As for :class:`Hand`.
        resolution : int, default 2048
            Grid cells per perimeter for bracketing the endpoints that joint
            limits and collisions add (each workspace arc gets at least 8).
        redundancy_samples : int, default 16
            Samples of the first joint per branch for three-link fingers.
        tolerance : Tolerance, optional
            Defaults to the polygon's tolerance.

        Returns
        -------
        Hand
            A bound hand; :attr:`kinematics` holds the description,
            :meth:`ik` and :meth:`forward` use it.

        Notes
        -----
        Without joint limits and collisions the fingertip's workspace is the
        annulus ``r_min ≤ |p − b| ≤ r_max`` with ``r_max`` the sum of the link
        lengths and ``r_min = max(0, 2·l_max − r_max)`` (``|l1 − l2|`` for two
        links), and the endpoints of R_f on each edge are the closed-form roots
        of the circle–segment equations.  Joint limits and collisions cut
        those arcs further: every arc is sampled on a grid of step
        ``L / resolution``, each change between reachable and unreachable
        neighbours is bisected to ``tolerance.length(L)``, and the endpoint
        kept is the reachable end of the final bracket (rounded inward).  For
        two-link fingers the samples also include the places where a joint
        meets a limit, link 1 sweeps over a vertex or its end crosses an
        edge, link 2 is parallel to the tip's edge, or the tip passes a vertex
        (all circle–segment roots) and the middle of every
        stretch between two of them, so those events are never missed however
        coarse the grid.  Otherwise (link 2 sweeping over a vertex, and
        three-link fingers) a reachable or unreachable stretch shorter than a
        grid step between two samples of the other kind is not resolved.

        Examples
        --------
        >>> from icr_regrasp.shapeio import load_shape
        >>> P = load_shape("builtin:rectangle")          # [0, 2] x [0, 1]
        >>> h = Hand.planar(P, bases=[(1, -1), (3, 0.5), (1, 2)],
        ...                 links=[(1, 1), (1, 1), (1, 1)], link_collision=False)
        >>> np.round(h.reach_of(1), 4).tolist()   # the bottom edge, the lower parts of the sides
        [[0.0, 2.7321], [5.2679, 6.0]]
        >>> q = h.ik(1, 1.0)
        >>> np.allclose(h.forward(1, q)[-1], h.palm_polygon.point_at(1.0))
        True
        """
        poly = load_shape(polygon)
        tol = poly.tolerance if tolerance is None else tolerance
        if not isinstance(tol, Tolerance):
            raise InvalidInputError(f"tolerance must be a Tolerance, got {type(tol).__name__}")
        kin = _check_kinematics(pose, bases, links, joint_limits, link_collision, resolution,
                                redundancy_samples)
        given_forbidden = _check_arc_list(forbidden, "forbidden arcs")
        return cls._planar_from_kinematics(poly, kin, given_forbidden, min_separation, tol)

    @classmethod
    def _planar_from_kinematics(cls, poly, kin, given_forbidden, d, tol):
        import shapely

        x, y, theta = kin.pose
        palm = poly.transformed(angle=theta, shift=(x, y))
        L = poly.perimeter  # arc lengths of the object itself (the palm copy agrees to rounding)
        eps = tol.length(L)
        shp = palm.to_shapely()
        for f, b in zip(FINGERS, kin.bases):
            pt = shapely.Point(b)
            if shp.distance(pt) <= eps or shp.contains(pt):
                raise InvalidInputError(
                    f"the base of finger {f} {list(b)} is inside the object (in the palm frame, "
                    f"object pose {list(kin.pose)})")
        shrunk = shp.buffer(-eps)
        shapely.prepare(shrunk)
        self = cls.__new__(cls)
        # a provisional set-up gives the helpers access to the palm polygon
        object.__setattr__(self, "_palm", palm)
        object.__setattr__(self, "_shrunk", shrunk)
        object.__setattr__(self, "_kin", kin)
        object.__setattr__(self, "_tol", tol)
        object.__setattr__(self, "_L", L)
        kin_reach = {f: self._kinematic_reach(f) for f in FINGERS}
        self._setup({}, given_forbidden, d, L, tol, kin=kin, polygon=poly, palm=palm,
                    kin_reach=kin_reach, shrunk=shrunk)
        return self

    # ------------------------------------------------------------------ queries
    @property
    def perimeter(self):
        """The perimeter L the hand is bound to, or None."""
        return self._L

    @property
    def is_bound(self) -> bool:
        """Whether the arcs are normalised for a perimeter."""
        return self._L is not None

    @property
    def min_separation(self) -> float:
        """The minimum separation d between fingers in contact at the same time."""
        return self._d

    @property
    def tolerance(self) -> Tolerance:
        """The tolerance object (lengths relative to L)."""
        return self._tol

    @property
    def kind(self) -> str:
        """``"planar"`` for a kinematic hand, ``"arcs"`` otherwise."""
        return "arcs" if self._kin is None else "planar"

    @property
    def kinematics(self):
        """The :class:`PlanarKinematics` of a planar hand, None for an arcs hand."""
        return self._kin

    @property
    def polygon(self):
        """The object a planar hand was computed for (its own frame), None for an arcs hand."""
        return self._polygon

    @property
    def palm_polygon(self):
        """The object placed in the palm frame by the pose (planar hands), else None.

        Arc lengths are the same as on :attr:`polygon` (a rigid motion keeps ``v_0``).
        """
        return self._palm

    @property
    def forbidden(self) -> np.ndarray:
        """The normalised forbidden arcs, shape (k, 2) (bound hands)."""
        self._need_bound("forbidden")
        return self._forb

    @property
    def is_free(self) -> bool:
        """True when every finger reaches everywhere and d = 0 (the unconstrained hand)."""
        if self._d != 0:
            return False
        if self._L is None:
            return (self._kin is None and all(v is None for v in self._given.values())
                    and not any(s != e for s, e in self._given_forbidden))
        return all(len(r) == 1 and r[0, 0] == 0.0 and r[0, 1] == self._L
                   for r in self._reach.values())

    def reach_of(self, finger) -> np.ndarray:
        """The arcs R_f of ``finger``, forbidden arcs removed.

        Returns
        -------
        numpy.ndarray, shape (k, 2)
            Sorted, disjoint, non-wrapping closed intervals ``[lo, hi]`` of
            [0, L] with positive length (read-only).  An arc across the seam
            appears as ``[a, L]`` and ``[0, b]``.
        """
        f = _check_finger(finger)
        self._need_bound("reach_of")
        return self._reach[f]

    def base_reach_of(self, finger) -> np.ndarray:
        """The arcs of ``finger`` before the forbidden arcs are removed (same layout)."""
        f = _check_finger(finger)
        self._need_bound("base_reach_of")
        return self._base[f]

    def reach_fraction(self, finger) -> float:
        """The fraction of the boundary length that ``finger`` reaches."""
        r = self.reach_of(finger)
        return float(np.sum(r[:, 1] - r[:, 0]) / self._L)

    def reaches(self, finger, u):
        """Whether ``finger`` reaches arc length(s) ``u`` (taken mod L; closed arcs).

        Vectorised: returns a bool for a scalar, else a bool array of ``u``'s shape.
        """
        arcs = self.reach_of(finger)
        u = np.mod(np.asarray(u, dtype=float), self._L)
        out = _in_arcs(arcs, u)
        if len(arcs) and arcs[-1, 1] == self._L:  # u = 0 is also u = L
            out |= (u == 0.0)
        return bool(out) if out.ndim == 0 else out

    def separated(self, a, b):
        """Whether contacts at ``a`` and ``b`` are at least d apart (vectorised)."""
        self._need_bound("separated")
        out = np.asarray(circular_distance(a, b, self._L)) >= self._d
        return bool(out) if out.ndim == 0 else out

    def pair_boxes(self, f, g) -> np.ndarray:
        """R_f × R_g as axis-aligned rectangles of the grasp space (u = f's, w = g's position).

        Returns
        -------
        numpy.ndarray, shape (k, 4)
            Rows ``[u_lo, u_hi, w_lo, w_hi]``; the rectangles have disjoint interiors.

        Examples
        --------
        >>> Hand({1: [(1, 2)], 2: [(5, 1)]}, perimeter=6).pair_boxes(1, 2).tolist()
        [[1.0, 2.0, 0.0, 1.0], [1.0, 2.0, 5.0, 6.0]]
        """
        a, b = self.reach_of(f), self.reach_of(g)
        if not len(a) or not len(b):
            return np.zeros((0, 4))
        ia, ib = np.meshgrid(np.arange(len(a)), np.arange(len(b)), indexing="ij")
        return np.hstack([a[ia.ravel()], b[ib.ravel()]])

    def _need_bound(self, what):
        if self._L is None:
            raise InvalidInputError(
                f"{what} needs a hand bound to an object: use hand.bind(polygon) or "
                "Hand(..., perimeter=L)")

    # -------------------------------------------------------------- kinematics
    def _need_planar(self, what):
        if self._kin is None:
            raise InvalidInputError(f"{what} needs a planar hand (Hand.planar); this is an arcs hand")

    def forward(self, finger, angles) -> np.ndarray:
        """Joint positions of ``finger`` for joint ``angles`` (radians), in the palm frame.

        Returns
        -------
        numpy.ndarray, shape (k + 1, 2)
            The base, each joint, and the fingertip last.
        """
        self._need_planar("forward")
        f = _check_finger(finger)
        links = self._kin.links[f - 1]
        q = np.asarray(angles, dtype=float)
        if q.shape != (len(links),) or not np.all(np.isfinite(q)):
            raise InvalidInputError(
                f"finger {f} has {len(links)} joints; expected {len(links)} finite angles, "
                f"got {angles!r}")
        phi = np.cumsum(q)
        steps = np.asarray(links)[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=1)
        return np.vstack([self._kin.bases[f - 1], self._kin.bases[f - 1] + np.cumsum(steps, 0)])

    def ik(self, finger, u):
        """A joint solution placing the fingertip of ``finger`` at arc length ``u``, or None.

        The solution is within the joint limits and, with ``link_collision``,
        its links stay out of the object's interior.  Forbidden arcs are not
        considered (they are not kinematics).

        Two links: the two elbow solutions of the analytic inverse
        kinematics.  Three links: the first joint is redundant; the angles it
        may take (so that the last two links can still reach) form two
        intervals, found in closed form and intersected with its limit; their
        ends and ``9 * redundancy_samples`` evenly spread values are taken on
        each, and the last two links are solved analytically for each.  The
        reach computation uses the ends and ``redundancy_samples`` of these
        values, so ``ik`` finds a solution at every point where that
        computation found one.  Of the admissible solutions the one farthest
        from its joint limits is returned (ties: the first, elbow angle
        positive first).

        Returns
        -------
        tuple of float or None
            The joint angles in radians, each the representative within its
            limit (in (-π, π] for an unlimited joint).
        """
        self._need_planar("ik")
        f = _check_finger(finger)
        u = _finite_number(u, "u")
        p = self._palm.point_at(np.array([u]))
        cand, ok, margin = self._candidates(f, p, refine=_IK_REFINE)
        order = np.argsort(-np.where(ok[0], margin[0], -np.inf), kind="stable")
        order = order[ok[0, order]]
        if not len(order):
            return None
        q = cand[0, order]
        if self._kin.link_collision:
            step = 32  # candidates tested together, best margin first
            for k in range(0, len(q), step):
                clear = np.flatnonzero(self._clear(f, q[k:k + step]))
                if len(clear):
                    return tuple(float(a) for a in q[k + clear[0]])
            return None
        return tuple(float(a) for a in q[0])

    def _candidates(self, f, p, refine=1):
        """Candidate joint solutions for tip targets ``p`` (m, 2).

        ``refine`` (odd) multiplies the samples of a redundant first joint; the
        refined samples include the unrefined ones, so a point found reachable
        without refinement is found reachable with it.

        Returns ``(angles (m, C, J), ok (m, C), margin (m, C))``: ok means
        finite and within the joint limits; angles are mapped into the limits.
        """
        kin = self._kin
        links = kin.links[f - 1]
        lim = kin.joint_limits[f - 1]
        b = np.asarray(kin.bases[f - 1])
        eps = self._tol.length(self._L)
        if len(links) == 2:
            phi1, q2 = _two_link(b[None, :], p, links[0], links[1], eps)   # (m, 2)
            cand = np.stack([phi1, q2], axis=-1)
        else:
            l1, l2, l3 = links
            d = p - b
            r = np.hypot(d[:, 0], d[:, 1])
            phi = np.arctan2(d[:, 1], d[:, 0])
            rho_hi, rho_lo = l2 + l3, abs(l2 - l3)
            with np.errstate(divide="ignore", invalid="ignore"):
                clo = (r ** 2 + l1 ** 2 - rho_hi ** 2) / (2 * r * l1)
                chi = (r ** 2 + l1 ** 2 - rho_lo ** 2) / (2 * r * l1)
            slack = eps / np.maximum(r, eps)
            valid = (clo <= 1 + slack) & (chi >= -1 - slack)
            d0 = np.arccos(np.clip(chi, -1, 1))
            d1 = np.arccos(np.clip(clo, -1, 1))
            K = kin.redundancy_samples * refine
            t = np.concatenate([[0.0, 1.0], (np.arange(K) + 0.5) / K])
            pieces = []
            for sgn in (1.0, -1.0):
                lo_, hi_ = (phi + d0, phi + d1) if sgn > 0 else (phi - d1, phi - d0)
                for lo, hi in _clip_to_limit(lo_, hi_, lim[0]):
                    q1 = lo[:, None] + (hi - lo)[:, None] * t[None, :]
                    q1 = np.where((valid & (hi >= lo))[:, None], q1, np.nan)
                    pieces.append(q1)
            q1 = np.concatenate(pieces, axis=1)                       # (m, S)
            m, S = q1.shape
            w = b[None, None, :] + l1 * np.stack([np.cos(q1), np.sin(q1)], axis=-1)
            phi2, q3 = _two_link(w.reshape(-1, 2), np.repeat(p, S, axis=0), l2, l3, eps)
            phi2, q3 = phi2.reshape(m, S, 2), q3.reshape(m, S, 2)
            q1b = np.broadcast_to(q1[:, :, None], phi2.shape)
            cand = np.stack([q1b, phi2 - q1b, q3], axis=-1).reshape(m, 2 * S, 3)
        ok = np.all(np.isfinite(cand), axis=-1)
        margin = np.full(ok.shape, np.inf)
        out = np.empty_like(cand)
        for j, lj in enumerate(lim):
            qj, inside, mj = _fit_limit(cand[..., j], lj)
            out[..., j] = qj
            ok &= inside
            margin = np.minimum(margin, mj)
        return out, ok, margin

    def _chain_points(self, f, q):
        """Joint positions (k, J + 1, 2) for angle rows ``q`` (k, J)."""
        kin = self._kin
        links = np.asarray(kin.links[f - 1])
        phi = np.cumsum(q, axis=1)
        steps = links[None, :, None] * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
        b = np.asarray(kin.bases[f - 1])
        pts = b + np.cumsum(steps, axis=1)
        return np.concatenate([np.broadcast_to(b, (len(q), 1, 2)), pts], axis=1)

    def _clear(self, f, q):
        """Whether the links for angle rows ``q`` (k, J) stay out of the object's interior."""
        import shapely

        if len(q) == 0:
            return np.zeros(0, dtype=bool)
        pts = self._chain_points(f, q)
        clear = np.ones(len(q), dtype=bool)
        for j in range(pts.shape[1] - 2, -1, -1):       # the tip link first: it hits most often
            k = np.flatnonzero(clear)
            if not len(k):
                break
            segs = shapely.linestrings(np.stack([pts[k, j], pts[k, j + 1]], axis=1))
            clear[k[shapely.intersects(segs, self._shrunk)]] = False
        return clear

    def _feasible(self, f, u):
        """Point-wise reachability of arc lengths ``u`` by finger ``f`` (limits and collisions)."""
        p = self._palm.point_at(np.asarray(u, dtype=float))
        cand, ok, _ = self._candidates(f, p)
        if not self._kin.link_collision:
            return ok.any(axis=1)
        found = np.zeros(len(p), dtype=bool)
        C = cand.shape[1]
        c0, step = 0, 1
        while c0 < C:  # columns in growing batches: most points are settled by the first ones
            sub = ok[:, c0:c0 + step] & ~found[:, None]
            rows, cols = np.nonzero(sub)
            if len(rows):
                clear = self._clear(f, cand[rows, c0 + cols])
                found[rows[clear]] = True
            c0, step = c0 + step, min(2 * step, 16)
        return found

    def _kinematic_reach(self, f):
        """R_f of a planar finger before forbidden arcs: annulus arcs, then bracketing."""
        kin = self._kin
        palm = self._palm
        L = palm.perimeter
        eps = self._tol.length(L)
        links = kin.links[f - 1]
        r_max = float(sum(links))
        r_min = max(0.0, 2 * max(links) - r_max)
        arcs = _annulus_arcs(palm, np.asarray(kin.bases[f - 1], float), r_min, r_max, eps)
        arcs = _normalise(arcs, L, eps, f"finger {f}", check=False)
        if not kin.needs_bracketing or not len(arcs):
            return arcs
        knots = self._knots(f)
        return _bracket(lambda u: self._feasible(f, u), arcs, L / kin.resolution, eps, knots)

    def _knots(self, f):
        """Arc lengths where the reachability of a two-link finger may change (closed form).

        Every event that is a fixed angle θ of joint 1 puts the tip on the
        circle of radius l2 about ``b + l1·(cos θ, sin θ)``: joint 1 at a limit;
        with collisions, link 1 sweeping over a vertex (θ towards the vertex)
        or its end crossing an edge.  Joint 2 at a limit θ puts the tip on the
        circle of radius ``sqrt(l1² + l2² + 2·l1·l2·cos θ)`` about ``b``.  With
        collisions, link 2 parallel to the edge the tip is on (the tip on the
        circle of radius l1 about ``b ± l2·t_i``, on edge i only), and the tip
        passing a vertex, are events too.  Not covered: link 2 sweeping over
        a vertex (left to the grid).  Three-link fingers have no knots.
        """
        kin = self._kin
        links = kin.links[f - 1]
        if len(links) != 2:
            return np.zeros(0)
        palm = self._palm
        l1, l2 = links
        b = np.asarray(kin.bases[f - 1], float)
        angles, radii = [], []
        for j, lim in enumerate(kin.joint_limits[f - 1]):
            if lim is None or lim[1] - lim[0] >= _TWO_PI:
                continue
            if j == 0:
                angles += list(lim)
            else:
                radii += [math.sqrt(max(0.0, l1 * l1 + l2 * l2 + 2 * l1 * l2 * math.cos(th)))
                          for th in lim]
        out = [np.zeros(0)]
        if kin.link_collision:
            d = palm.vertices - b
            near = np.hypot(d[:, 0], d[:, 1]) <= l1
            angles += np.arctan2(d[near, 1], d[near, 0]).tolist()
            elbows = _circle_crossings(palm, [b], [l1])
            e = palm.point_at(elbows) - b if len(elbows) else np.zeros((0, 2))
            angles += np.arctan2(e[:, 1], e[:, 0]).tolist()
            out.append(palm.cumulative[:-1])
            for sgn in (1.0, -1.0):
                out.append(_circle_crossings(palm, b + sgn * l2 * palm.tangents,
                                             np.full(palm.n, l1), own_edge=True))
        centres = [b + l1 * np.array([math.cos(th), math.sin(th)]) for th in angles]
        out.append(_circle_crossings(palm, centres, [l2] * len(centres)))
        out.append(_circle_crossings(palm, [b] * len(radii), radii))
        return np.concatenate(out)

    # --------------------------------------------------------------------- JSON
    def to_dict(self) -> dict:
        """The hand as an ``icr-regrasp-hand/1`` JSON-ready dict (angles in degrees).

        Examples
        --------
        >>> Hand({2: [(5, 1)]}, min_separation=0.5, perimeter=6).to_dict()["reach"]
        {'2': [[0.0, 1.0], [5.0, 6.0]]}
        """
        out = {"format": HAND_FORMAT, "kind": self.kind}
        if self._kin is None:
            if self._L is None:
                reach = {str(f): [list(a) for a in arcs]
                         for f, arcs in sorted(self._given.items()) if arcs is not None}
                forbidden = [list(a) for a in self._given_forbidden]
            else:
                reach = {str(f): self._base[f].tolist()
                         for f in FINGERS if self._given.get(f) is not None}
                forbidden = self._forb.tolist()
            out["reach"] = reach
        else:
            k = self._kin
            x, y, th = k.pose
            out["angle_unit"] = "degrees"
            out["pose"] = [x, y, math.degrees(th)]
            out["bases"] = [list(b) for b in k.bases]
            out["links"] = [list(ls) for ls in k.links]
            lims = [None if all(lj is None for lj in fl) else
                    [None if lj is None else [math.degrees(lj[0]), math.degrees(lj[1])]
                     for lj in fl] for fl in k.joint_limits]
            out["joint_limits"] = None if all(fl is None for fl in lims) else lims
            out["link_collision"] = k.link_collision
            out["resolution"] = k.resolution
            out["redundancy_samples"] = k.redundancy_samples
            forbidden = ([list(a) for a in self._given_forbidden] if self._forb is None
                         else self._forb.tolist())
        out["forbidden"] = forbidden
        out["min_separation"] = self._d
        if self._L is not None:
            out["perimeter"] = self._L
        return out

    def to_json(self, path=None) -> str:
        """The hand as JSON text (one field a line); also written to ``path`` when given.

        Examples
        --------
        >>> print(Hand({1: [(5, 1)]}, perimeter=6).to_json())
        {
          "format": "icr-regrasp-hand/1",
          "kind": "arcs",
          "reach": {"1": [[0.0, 1.0], [5.0, 6.0]]},
          "forbidden": [],
          "min_separation": 0.0,
          "perimeter": 6.0
        }
        """
        fields = [f"  {json.dumps(k)}: {json.dumps(v)}" for k, v in self.to_dict().items()]
        text = "{\n" + ",\n".join(fields) + "\n}"
        if path is not None:
            Path(os.fspath(path)).write_text(text + "\n", encoding="utf-8")
        return text

    @classmethod
    def from_dict(cls, data, polygon=None, *, source="<dict>", tolerance=None) -> Hand:
        """Read an ``icr-regrasp-hand/1`` dict; bound to ``polygon`` when given.

        A planar hand needs ``polygon``.  A ``perimeter`` recorded in the data
        must match the polygon's.
        """
        return _from_dict(cls, data, polygon, source, tolerance)

    @classmethod
    def from_json(cls, text, polygon=None, *, source="<json>", tolerance=None) -> Hand:
        """Parse an ``icr-regrasp-hand/1`` JSON text (see :meth:`from_dict`)."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise InvalidInputError(f"{source}: not valid JSON: {' '.join(str(err).split())}") \
                from err
        except RecursionError as err:
            raise InvalidInputError(f"{source}: not valid JSON: nested too deeply") from err
        return cls.from_dict(data, polygon, source=source, tolerance=tolerance)

    @classmethod
    def from_file(cls, path, polygon=None, *, tolerance=None) -> Hand:
        """Read a hand file (``icr-regrasp-hand/1`` JSON; see :meth:`from_dict`)."""
        p = Path(os.fspath(path))
        try:
            text = p.read_text(encoding="utf-8")
        except FileNotFoundError as err:
            raise InvalidInputError(f"hand file not found: {str(p)!r}") from err
        except (OSError, UnicodeDecodeError) as err:
            raise InvalidInputError(f"cannot read hand file {str(p)!r}: {err}") from err
        return cls.from_json(text, polygon, source=str(p), tolerance=tolerance)

    def __eq__(self, other):
        """Hands are equal when their ``to_dict()`` descriptions are."""
        if not isinstance(other, Hand):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    def __hash__(self):
        return hash(json.dumps(self.to_dict(), sort_keys=True))

    def __repr__(self) -> str:
        if self._L is None:
            return f"Hand(kind={self.kind!r}, unbound, min_separation={self._d:.6g})"
        frac = ", ".join(f"{f}: {self.reach_fraction(f):.3g}" for f in FINGERS)
        return (f"Hand(kind={self.kind!r}, perimeter={self._L:.6g}, "
                f"min_separation={self._d:.6g}, reach fraction {{{frac}}})")


# ------------------------------------------------------------------ validation
def _is_number(x) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def _finite_number(x, what) -> float:
    if not _is_number(x):
        raise InvalidInputError(f"{what} must be a number, got {x!r}")
    v = float(x)
    if not math.isfinite(v):
        raise InvalidInputError(f"{what} must be finite, got {v!r}")
    return v


def _check_finger(f) -> int:
    if isinstance(f, (bool, np.bool_)) or not isinstance(f, numbers.Integral) or int(f) not in FINGERS:
        raise InvalidInputError(f"unknown finger {f!r}; the fingers are 1, 2, 3")
    return int(f)


def _check_arc_list(arcs, what):
    if arcs is None:
        return ()
    if isinstance(arcs, (str, bytes)) or not hasattr(arcs, "__iter__"):
        raise InvalidInputError(f"{what} must be a list of (start, end) pairs, got {arcs!r}")
    out = []
    for k, a in enumerate(list(arcs)):
        if isinstance(a, (str, bytes)) or not hasattr(a, "__len__") or len(a) != 2:
            raise InvalidInputError(f"arc {k} of {what} must be a (start, end) pair, got {a!r}")
        s = _finite_number(a[0], f"the start of arc {k} of {what}")
        e = _finite_number(a[1], f"the end of arc {k} of {what}")
        out.append((s, e))
    return tuple(out)


def _check_reach_mapping(reach):
    if reach is None:
        return {}
    if not hasattr(reach, "items"):
        raise InvalidInputError(
            f"reach must be a mapping {{finger: [(start, end), ...]}}, got {type(reach).__name__}")
    out = {}
    for f, arcs in reach.items():
        f = _check_finger(f)
        out[f] = None if arcs is None else _check_arc_list(arcs, f"finger {f}")
    return out


def _pair(x, what):
    if isinstance(x, (str, bytes)) or not hasattr(x, "__len__") or len(x) != 2:
        raise InvalidInputError(f"{what} must be an (x, y) pair, got {x!r}")
    return (_finite_number(x[0], what), _finite_number(x[1], what))


def _check_kinematics(pose, bases, links, joint_limits, link_collision, resolution, samples):
    if isinstance(pose, (str, bytes)) or not hasattr(pose, "__len__") or len(pose) != 3:
        raise InvalidInputError(f"pose must be (x, y, theta), got {pose!r}")
    pose = tuple(_finite_number(v, f"pose[{k}]") for k, v in enumerate(pose))

    def three(x, what):
        if isinstance(x, (str, bytes)) or not hasattr(x, "__len__") or len(x) != 3:
            raise InvalidInputError(f"{what} must list 3 fingers, got {x!r}")
        return list(x)

    bases = tuple(_pair(b, f"the base of finger {f}") for f, b in zip(FINGERS, three(bases, "bases")))
    lks = []
    for f, ls in zip(FINGERS, three(links, "links")):
        if isinstance(ls, (str, bytes)) or not hasattr(ls, "__len__") or len(ls) not in (2, 3):
            raise InvalidInputError(f"finger {f} must have 2 or 3 link lengths, got {ls!r}")
        vals = tuple(_finite_number(v, f"link {k + 1} of finger {f}") for k, v in enumerate(ls))
        for k, v in enumerate(vals):
            if v <= 0:
                raise InvalidInputError(f"link {k + 1} of finger {f} must have a positive length, "
                                        f"got {v!r}")
        lks.append(vals)
    lims = []
    per_finger = [None] * 3 if joint_limits is None else three(joint_limits, "joint_limits")
    for f, fl in zip(FINGERS, per_finger):
        nj = len(lks[f - 1])
        if fl is None:
            lims.append((None,) * nj)
            continue
        if isinstance(fl, (str, bytes)) or not hasattr(fl, "__len__") or len(fl) != nj:
            raise InvalidInputError(f"finger {f} has {nj} joints; its joint limits must list {nj} "
                                    f"(lo, hi) pairs or None, got {fl!r}")
        row = []
        for k, lj in enumerate(fl):
            if lj is None:
                row.append(None)
                continue
            what = f"the limit of joint {k + 1} of finger {f}"
            if isinstance(lj, (str, bytes)) or not hasattr(lj, "__len__") or len(lj) != 2:
                raise InvalidInputError(f"{what} must be a (lo, hi) pair, got {lj!r}")
            lo, hi = _finite_number(lj[0], what), _finite_number(lj[1], what)
            if lo > hi:
                raise InvalidInputError(f"{what} has lo > hi: {[lo, hi]}")
            row.append((lo, hi))
        lims.append(tuple(row))
    if not isinstance(link_collision, (bool, np.bool_)):
        raise InvalidInputError(f"link_collision must be True or False, got {link_collision!r}")
    for v, what, least in ((resolution, "resolution", 16), (samples, "redundancy_samples", 1)):
        if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < least:
            raise InvalidInputError(f"{what} must be an integer >= {least}, got {v!r}")
    return PlanarKinematics(pose=pose, bases=bases, links=tuple(lks), joint_limits=tuple(lims),
                            link_collision=bool(link_collision), resolution=int(resolution),
                            redundancy_samples=int(samples))


# --------------------------------------------------------------- arc algebra
def _frozen(a):
    a = np.array(a, dtype=float).reshape(-1, 2)
    a.setflags(write=False)
    return a


def _normalise(arcs, L, eps, what, *, check=True):
    """Sorted, merged, non-wrapping closed intervals of [0, L], each longer than ``eps``."""
    pieces = []
    for k, (s, e) in enumerate(arcs):
        if check:
            for v in (s, e):
                if v < -eps or v > L + eps:
                    raise InvalidInputError(
                        f"arc {k} of {what} [{s!r}, {e!r}] is outside [0, L] = [0, {L:.6g}]")
        s, e = min(max(s, 0.0), L), min(max(e, 0.0), L)
        if s <= e:
            pieces.append((s, e))
        else:
            pieces += [(s, L), (0.0, e)]
    pieces.sort()
    merged = []
    for s, e in pieces:
        if merged and s <= merged[-1][1] + eps:
            merged[-1][1] = max(merged[-1][1], e)
        else:
            merged.append([s, e])
    out = []
    for s, e in merged:
        s = 0.0 if s <= eps else s
        e = L if e >= L - eps else e
        if e - s > eps:
            out.append([s, e])
    return np.array(out, dtype=float).reshape(-1, 2)


def _subtract(arcs, forb, eps):
    """Closure of ``arcs`` minus ``forb`` (both normalised), pieces longer than ``eps``."""
    out = []
    for s, e in arcs:
        cur = [(s, e)]
        for c, d in forb:
            nxt = []
            for a, b in cur:
                if d <= a or c >= b:
                    nxt.append((a, b))
                    continue
                if c - a > eps:
                    nxt.append((a, c))
                if b - d > eps:
                    nxt.append((d, b))
            cur = nxt
        out += cur
    return np.array(out, dtype=float).reshape(-1, 2)


def _in_arcs(arcs, u):
    if not len(arcs):
        return np.zeros(np.shape(u), dtype=bool)
    k = np.searchsorted(arcs[:, 0], u, side="right") - 1
    kk = np.clip(k, 0, len(arcs) - 1)
    return (k >= 0) & (u <= arcs[kk, 1])


# ---------------------------------------------------------------- kinematics
def _two_link(w, p, la, lb, eps):
    """Both analytic IK solutions of a 2-link chain from ``w`` to ``p`` (each (m, 2)).

    Returns ``(phi_a, q_b)``, each (m, 2) for elbow sign +, -: ``phi_a`` the
    absolute angle of the first link, ``q_b`` the second link's angle relative
    to it; NaN where ``p`` is out of reach by more than ``eps``.
    """
    d = p - w
    r2 = d[:, 0] ** 2 + d[:, 1] ** 2
    r = np.sqrt(r2)
    c = (r2 - la ** 2 - lb ** 2) / (2 * la * lb)
    reach = (r <= la + lb + eps) & (r >= abs(la - lb) - eps)
    qb = np.arccos(np.clip(c, -1.0, 1.0))
    qb = np.stack([qb, -qb], axis=1)
    phi = np.arctan2(d[:, 1], d[:, 0])[:, None]
    phia = phi - np.arctan2(lb * np.sin(qb), la + lb * np.cos(qb))
    phia = np.where(reach[:, None], phia, np.nan)
    qb = np.where(reach[:, None], qb, np.nan)
    return phia, qb


def _fit_limit(q, lim):
    """Map angles into a joint limit: ``(representative, inside, margin)``.

    Unlimited joints get the representative in (-π, π] and an infinite margin.
    """
    if lim is None:
        rep = np.pi - np.mod(np.pi - q, _TWO_PI)
        return rep, np.isfinite(q), np.full(q.shape, np.inf)
    lo, hi = lim
    if hi - lo >= _TWO_PI:
        rep = lo + np.mod(q - lo, _TWO_PI)
        return rep, np.isfinite(q), np.full(q.shape, np.inf)
    rep = lo + np.mod(q - lo, _TWO_PI)
    inside = np.isfinite(q) & (rep <= hi)
    margin = np.minimum(rep - lo, hi - rep)
    return rep, inside, np.where(inside, margin, -np.inf)


def _clip_to_limit(lo, hi, lim):
    """The parts of the angle intervals [lo, hi] (arrays, each ≤ π long) inside a limit."""
    if lim is None or lim[1] - lim[0] >= _TWO_PI:
        return [(lo, hi)]
    a, b = lim
    lo0 = a + np.mod(lo - a, _TWO_PI)       # shift so that lo0 ∈ [a, a + 2π)
    hi0 = lo0 + (hi - lo)
    first = (lo0, np.minimum(hi0, b))                       # empty when lo0 > b
    second = (np.full_like(lo, a), np.minimum(hi0 - _TWO_PI, b))   # wrapped below a; may be empty
    return [first, second]


def _annulus_arcs(palm, b, r_min, r_max, eps):
    """Arc-length intervals where ``r_min ≤ |p(u) − b| ≤ r_max`` (closed form, per edge)."""
    A = palm.vertices
    T = palm.tangents
    lens = palm.edge_lengths
    w = A - b
    beta = np.einsum("ij,ij->i", T, w)
    gamma = np.einsum("ij,ij->i", w, w)
    out = []
    disc_o = beta ** 2 - gamma + r_max ** 2
    so = np.sqrt(np.maximum(disc_o, 0.0))
    o1 = np.maximum(-beta - so, 0.0)
    o2 = np.minimum(-beta + so, lens)
    has_o = (disc_o >= 0) & (o2 > o1)
    if r_min > 0:
        disc_i = beta ** 2 - gamma + r_min ** 2
        si = np.sqrt(np.maximum(disc_i, 0.0))
        i1, i2 = -beta - si, -beta + si
        has_i = disc_i > 0
    else:
        has_i = np.zeros(len(A), dtype=bool)
        i1 = i2 = np.zeros(len(A))
    left_hi = np.where(has_i, np.minimum(o2, i1), o2)
    right_lo = np.where(has_i, np.maximum(o1, i2), o2)
    for k in np.flatnonzero(has_o):
        base = palm.cumulative[k]
        if left_hi[k] - o1[k] > 0:
            out.append((base + o1[k], base + left_hi[k]))
        if has_i[k] and o2[k] - right_lo[k] > 0:
            out.append((base + right_lo[k], base + o2[k]))
    return out


def _circle_crossings(palm, centres, radii, *, own_edge=False):
    """Arc lengths where the boundary meets the circles ``|p − c| = r`` (closed form).

    Vectorised over edges; with ``own_edge`` circle k is met with edge k only.
    """
    A, T, lens = palm.vertices, palm.tangents, palm.edge_lengths
    C = np.asarray(centres, dtype=float).reshape(-1, 2)
    R = np.asarray(radii, dtype=float).reshape(-1)
    if not len(C):
        return np.zeros(0)
    if own_edge:
        w = A - C                                            # (n, 2): circle k vs edge k
        idx = np.arange(len(A))
    else:
        w = (A[None, :, :] - C[:, None, :]).reshape(-1, 2)   # (k * n, 2)
        idx = np.tile(np.arange(len(A)), len(C))
        R = np.repeat(R, len(A))
    beta = np.einsum("ij,ij->i", T[idx], w)
    gamma = np.einsum("ij,ij->i", w, w)
    disc = beta ** 2 - gamma + R ** 2
    sq = np.sqrt(np.maximum(disc, 0.0))
    out = []
    for s in (-beta - sq, -beta + sq):
        m = (disc >= 0) & (s > 0) & (s < lens[idx])
        out.append(palm.cumulative[idx[m]] + s[m])
    return np.concatenate(out)


def _bracket(feasible, arcs, h, eps, knots=()):
    """Reachable sub-arcs of ``arcs``: grid of step ≤ h, bisection to eps, rounded inward.

    ``knots`` are arc lengths where reachability may change (e.g. joint-limit
    crossings): each is sampled, and so is the middle of every stretch between
    consecutive knots, so a stretch shorter than the grid step is not missed.
    """
    knots = np.asarray(knots, dtype=float)
    grids, owner = [], []
    for k, (a, b) in enumerate(arcs):
        n = max(8, math.ceil((b - a) / h))
        g = np.linspace(a, b, n + 1)
        inner = np.sort(knots[(knots > a) & (knots < b)])
        if len(inner):
            ends = np.concatenate([[a], inner, [b]])
            g = np.unique(np.concatenate([g, inner, 0.5 * (ends[1:] + ends[:-1])]))
        grids.append(g)
        owner.append(np.full(len(g), k))
    u = np.concatenate(grids)
    own = np.concatenate(owner)
    ok = feasible(u)
    # transitions between neighbours of the same arc
    same = own[1:] == own[:-1]
    up = np.flatnonzero(same & ~ok[:-1] & ok[1:])      # false -> true: a left end
    down = np.flatnonzero(same & ok[:-1] & ~ok[1:])    # true -> false: a right end
    bad = np.concatenate([u[up], u[down + 1]])
    good = np.concatenate([u[up + 1], u[down]])
    for _ in range(200):
        if not len(bad) or np.max(np.abs(good - bad)) <= eps:
            break
        mid = 0.5 * (good + bad)
        fm = feasible(mid)
        good = np.where(fm, mid, good)
        bad = np.where(fm, bad, mid)
    left_at = dict(zip(up.tolist(), good[:len(up)].tolist()))
    right_at = dict(zip(down.tolist(), good[len(up):].tolist()))
    out = []
    start = None
    for i in range(len(u)):
        first = i == 0 or own[i] != own[i - 1]
        last = i == len(u) - 1 or own[i + 1] != own[i]
        if ok[i] and (first or not ok[i - 1]):
            start = u[i] if first else left_at[i - 1]
        if ok[i] and (last or not ok[i + 1]):
            end = u[i] if last else right_at[i]
            if end - start > eps:
                out.append((start, end))
    return out


# ---------------------------------------------------------------------- JSON
def _from_dict(cls, data, polygon, source, tolerance):
    def bad(msg):
        return InvalidInputError(f"{source}: {msg}")

    if not isinstance(data, dict):
        raise bad(f"a hand file holds a JSON object, got {type(data).__name__}")
    fmt = data.get("format")
    if fmt != HAND_FORMAT:
        raise bad(f"format must be {HAND_FORMAT!r}, got {fmt!r}")
    kind = data.get("kind", "arcs")
    known = {"format", "kind", "forbidden", "min_separation", "perimeter"}
    if kind == "arcs":
        known |= {"reach"}
    elif kind == "planar":
        known |= {"angle_unit", "pose", "bases", "links", "joint_limits", "link_collision",
                  "resolution", "redundancy_samples"}
    else:
        raise bad(f"kind must be 'arcs' or 'planar', got {kind!r}")
    extra = sorted(set(data) - known)
    if extra:
        raise bad(f"unknown keys for a {kind!r} hand: {extra}")
    poly = None if polygon is None else load_shape(polygon)
    tol = tolerance if tolerance is not None else (poly.tolerance if poly is not None
                                                   else DEFAULT_TOLERANCE)
    recorded = data.get("perimeter")
    if recorded is not None and poly is not None and (
            not _is_number(recorded)
            or abs(float(recorded) - poly.perimeter) > tol.length(poly.perimeter)):
        raise bad(f"the hand was made for an object of perimeter {recorded!r}, "
                  f"this object's is {poly.perimeter:.12g}")
    try:
        if kind == "arcs":
            reach = data.get("reach", {})
            if not isinstance(reach, dict):
                raise bad(f"reach must be an object {{\"1\": [[start, end], ...]}}, got {reach!r}")
            mapping = {}
            for key, arcs in reach.items():
                if key not in ("1", "2", "3"):
                    raise bad(f"unknown finger {key!r} in reach; the fingers are \"1\", \"2\", \"3\"")
                mapping[int(key)] = arcs
            L = poly.perimeter if poly is not None else (
                recorded if _is_number(recorded) else None)
            return cls(mapping, forbidden=data.get("forbidden", ()),
                       min_separation=data.get("min_separation", 0.0), perimeter=L, tolerance=tol)
        if poly is None:
            raise bad("a planar hand needs the object: from_file(path, polygon)")
        unit = data.get("angle_unit", "degrees")
        if unit not in ("degrees", "radians"):
            raise bad(f"angle_unit must be 'degrees' or 'radians', got {unit!r}")
        conv = math.radians if unit == "degrees" else float
        for key in ("pose", "bases", "links"):
            if key not in data:
                raise bad(f"a planar hand needs {key!r}")
        pose = data["pose"]
        if isinstance(pose, list) and len(pose) == 3 and all(_is_number(v) for v in pose):
            pose = [pose[0], pose[1], conv(pose[2])]
        lims = data.get("joint_limits")
        if isinstance(lims, list):
            lims = [[(conv(lj[0]), conv(lj[1]))
                     if isinstance(lj, list) and len(lj) == 2 and all(_is_number(v) for v in lj)
                     else lj for lj in fl] if isinstance(fl, list) else fl for fl in lims]
        return cls.planar(poly, pose=pose, bases=data["bases"], links=data["links"],
                          joint_limits=lims, link_collision=data.get("link_collision", True),
                          forbidden=data.get("forbidden", ()),
                          min_separation=data.get("min_separation", 0.0),
                          resolution=data.get("resolution", 2048),
                          redundancy_samples=data.get("redundancy_samples", 16), tolerance=tol)
    except InvalidInputError as err:
        if str(err).startswith(f"{source}:"):
            raise
        raise bad(str(err)) from err
