"""Hands: which boundary points each finger can reach, and how far apart the fingers stay.

A :class:`Hand` gives each finger f ∈ {1, 2, 3} a *reachable set* R_f: a finite
union of closed arcs of arc length on the circle [0, L) of the object's
boundary.  Two optional parts shrink every R_f or the grasps made of them:

* **forbidden arcs** (fragile or slippery places), removed from every R_f;
* a **minimum separation** d ≥ 0: two fingers in contact at the same time are
  at least d apart along the boundary
  (:func:`~icr_regrasp.geometry.arcs.circular_distance`).

A hand is made either from arcs (:class:`Hand`, :meth:`Hand.free`) or from a
planar kinematic model (:meth:`Hand.planar`): three serial fingers of two or
three links whose fingertips must touch the boundary without the links
entering the object.  Either way the arcs are normalised once the perimeter L
is known into sorted, merged, non-wrapping closed intervals ``[lo, hi]`` of
[0, L] (an arc across the seam u = 0 ≡ L is kept as two intervals), so that
R_f × R_g is a union of axis-aligned rectangles of the grasp space
(:meth:`Hand.pair_boxes`).

Angles are radians in Python and degrees in the ``icr-regrasp-hand/1`` JSON
format (:meth:`Hand.to_dict`).  See also :mod:`icr_regrasp.geometry.arcs`,
:mod:`~icr_regrasp.hand.files` and the planar :mod:`~icr_regrasp.hand.kinematics`.
"""

from __future__ import annotations

import json
import numbers
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from ..core.errors import InvalidInputError
from ..core.tolerance import DEFAULT_TOLERANCE, Tolerance
from ..core.validate import finite_number
from ..geometry.arcs import circular_distance, in_arcs, normalise_arcs, subtract_arcs
from ..io.shapefiles import load_shape
from . import files
from .files import check_arc_list, check_finger, check_reach_mapping
from .kinematics import FINGERS, PlanarChains, check_kinematics, positions
from .planar import finger_reach, joint_positions, place

__all__ = ["FINGERS", "Hand"]      # FINGERS: defined in .kinematics, the names a Hand takes


class _PlanarParts(NamedTuple):
    """A planar hand's parts: its kinematics, the object, the object placed in the palm frame,
    each finger's reachable arcs by the kinematics and the shrunk object of the collision tests.
    """

    kin: object
    polygon: object
    palm: object
    reach: dict
    shrunk: object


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
        given = check_reach_mapping(reach)
        given_forbidden = check_arc_list(forbidden, "forbidden arcs")
        self._setup(given, given_forbidden, min_separation, perimeter, tolerance)

    # ----------------------------------------------------------- construction
    def _setup(self, given, given_forbidden, d, perimeter, tolerance, planar=None):
        """Check and store the hand's parts; ``planar`` (:class:`_PlanarParts`) for a planar hand."""
        kin, polygon, palm, kin_reach, shrunk = (None,) * 5 if planar is None else planar
        if not isinstance(tolerance, Tolerance):
            raise InvalidInputError(f"tolerance must be a Tolerance, got {type(tolerance).__name__}")
        d = finite_number(d, "min_separation")
        if d < 0:
            raise InvalidInputError(f"min_separation must be >= 0, got {d!r}")
        L = None
        if perimeter is not None:
            L = finite_number(perimeter, "perimeter")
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
                base[f] = _frozen(normalise_arcs(kin_reach[f], L, eps, f"finger {f}", check=False))
            elif given.get(f) is None:
                base[f] = _frozen(np.array([[0.0, L]]))
            else:
                base[f] = _frozen(normalise_arcs(given[f], L, eps, f"finger {f}"))
        forb = _frozen(normalise_arcs(given_forbidden, L, eps, "forbidden arcs"))
        s(self, "_base", MappingProxyType(base))
        s(self, "_forb", forb)
        s(self, "_reach", MappingProxyType({f: _frozen(subtract_arcs(base[f], forb, eps))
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
        """Bind the hand to an object: a :class:`~icr_regrasp.geometry.polygon.Polygon` (or its perimeter).

        An arcs hand is normalised and validated against the perimeter L; a
        planar hand is recomputed for a different polygon (its kinematics
        needs the shape, not only L).  Binding to the same object returns
        ``self``.  This is the explicit call that moves a hand to another
        object; every other entry point refuses a hand made for another object
        (:func:`~icr_regrasp.hand.binding.hand_for`).

        Examples
        --------
        >>> from icr_regrasp.io.shapefiles import load_shape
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
    def planar(cls, polygon, *, bases, links,  # noqa: PLR0913  # keyword-only options
               pose=(0.0, 0.0, 0.0), joint_limits=None, link_collision=True, forbidden=(),
               min_separation=0.0, resolution=2048, redundancy_samples=16, tip_radius=0.0,
               tolerance=None) -> Hand:
        """Three planar serial fingers of two or three links, with bases in the palm frame.

        Parameters
        ----------
        polygon : Polygon or str
            The object (anything :func:`~icr_regrasp.io.shapefiles.load_shape` accepts).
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
        tip_radius : float, default 0
            Each fingertip is a disc of this radius at the end of its last link:
            touching at ``p(u)``, the links reach ``p(u) + r·n_out``
            (:mod:`~icr_regrasp.hand.tips`); reach, :meth:`ik` and the checker
            use that point.  0: a point fingertip.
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
        >>> from icr_regrasp.io.shapefiles import load_shape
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
        kin = check_kinematics(pose, bases, links, joint_limits, link_collision, resolution,
                                redundancy_samples, tip_radius)
        given_forbidden = check_arc_list(forbidden, "forbidden arcs")
        return cls._planar_from_kinematics(poly, kin, given_forbidden, min_separation, tol)

    @classmethod
    def _planar_from_kinematics(cls, poly, kin, given_forbidden, d, tol):
        palm, shrunk = place(poly, kin, tol)
        L = poly.perimeter  # arc lengths of the object itself (the palm copy agrees to rounding)
        eps = tol.length(L)
        kin_reach = {f: finger_reach(kin, palm, shrunk, L, eps, f) for f in FINGERS}
        self = cls.__new__(cls)
        self._setup({}, given_forbidden, d, L, tol, _PlanarParts(kin, poly, palm, kin_reach, shrunk))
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
    def given_reach(self):
        """The reach as given, before normalisation: ``{finger: arcs or None}`` (read-only).

        The fingers the constructor was given, each with its ``(start, end)`` arcs (a
        tuple) or None (reaches everywhere); empty for a planar hand.
        """
        return self._given

    @property
    def given_forbidden(self) -> tuple:
        """The forbidden arcs as given, before normalisation: a tuple of ``(start, end)``."""
        return self._given_forbidden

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
        f = check_finger(finger)
        self._need_bound("reach_of")
        return self._reach[f]

    def base_reach_of(self, finger) -> np.ndarray:
        """The arcs of ``finger`` before the forbidden arcs are removed (same layout)."""
        f = check_finger(finger)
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
        u = np.mod(positions(u), self._L)
        out = in_arcs(arcs, u)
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
            raise InvalidInputError(f"{what} needs a hand bound to an object: use "
                                    "hand.bind(polygon) or Hand(..., perimeter=L)")

    # -------------------------------------------------------------- kinematics
    def _need_planar(self, what):
        if self._kin is None:
            raise InvalidInputError(f"{what} needs a planar hand (Hand.planar); this is an arcs hand")

    def forward(self, finger, angles) -> np.ndarray:
        """Joint positions of ``finger`` for joint ``angles`` (radians), in the palm frame.

        Returns an array of shape (k + 1, 2): the base, each joint, the fingertip's
        end (its centre for a round fingertip) last.
        """
        self._need_planar("forward")
        f = check_finger(finger)
        return joint_positions(self._kin, f, angles)

    def ik(self, finger, u):
        """A joint solution placing the fingertip of ``finger`` at arc length ``u``, or None.

        The chain ends at the contact (at ``p(u) + r·n_out`` for a fingertip of
        radius ``r``, ``tip_radius``), within the joint limits and, with
        ``link_collision``, out of the object's interior.  Forbidden arcs are
        not considered (they are not kinematics).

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
        f = check_finger(finger)
        u = finite_number(u, "u")
        return self._chains().ik(f, u)

    def _chains(self) -> PlanarChains:
        return PlanarChains(self._kin, self._palm, self._shrunk, self._tol.length(self._L))

    # --------------------------------------------------------------------- JSON
    def to_dict(self) -> dict:
        """The hand as an ``icr-regrasp-hand/1`` JSON-ready dict (angles in degrees).

        Examples
        --------
        >>> Hand({2: [(5, 1)]}, min_separation=0.5, perimeter=6).to_dict()["reach"]
        {'2': [[0.0, 1.0], [5.0, 6.0]]}
        """
        return files.to_dict(self)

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
        return files.to_json(self, path)

    @classmethod
    def from_dict(cls, data, polygon=None, *, source="<dict>", tolerance=None) -> Hand:
        """Read an ``icr-regrasp-hand/1`` dict; bound to ``polygon`` when given.

        A planar hand needs ``polygon``.  A ``perimeter`` recorded in the data
        must match the polygon's.
        """
        return files.from_dict(cls, data, polygon, source=source, tolerance=tolerance)

    @classmethod
    def from_json(cls, text, polygon=None, *, source="<json>", tolerance=None) -> Hand:
        """Parse an ``icr-regrasp-hand/1`` JSON text (see :meth:`from_dict`)."""
        return files.from_json(cls, text, polygon, source=source, tolerance=tolerance)

    @classmethod
    def from_file(cls, path, polygon=None, *, tolerance=None) -> Hand:
        """Read a hand file (``icr-regrasp-hand/1`` JSON; see :meth:`from_dict`)."""
        return files.from_file(cls, path, polygon, tolerance=tolerance)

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


def _frozen(a):
    a = np.array(a, dtype=float).reshape(-1, 2)
    a.setflags(write=False)
    return a
