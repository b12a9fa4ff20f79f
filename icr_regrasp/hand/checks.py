"""The hand's part of the plan checker: reach and separation, re-tested from the hand.

:func:`icr_regrasp.check.checker.check_plan` calls these with ``hand=`` (or the
hand a plan records).  Nothing here uses the planner's pieces or graphs.

What is tested, and how exactly:

* **Reach at contact points** (the start, every path point, every placed
  finger): for an arcs hand, membership in the finger's closed arcs
  :meth:`~icr_regrasp.hand.model.Hand.reach_of` (to the length tolerance); for a
  planar hand, the inverse kinematics itself: :meth:`~icr_regrasp.hand.model.Hand.ik`
  must find a joint solution within the joint limits whose links, tested
  with shapely, stay out of the object's interior.  Given the plan, every
  contact of it is tested at once per finger (the same candidates and the
  same test, numpy and shapely over arrays: the verdicts are those of
  ``Hand.ik`` point by point).
* **Reach along align segments**: a finger moves linearly in unwrapped arc
  length, so the positions it takes form one interval; it must lie inside
  one arc of R_f repeated with period L (arcs meeting across the seam
  merged) — an interval containment, exact.  For a planar hand these arcs
  are the conservative (inward-rounded) R_f of :meth:`Hand.planar`, so the
  segment is reachable wherever the arcs say so; the kinematics itself is
  tested at the segment's ends only.
* **Separation**: two fingers in contact at once are at least d apart
  (circular distance, to the length tolerance).  Along a segment ``u − w``
  is linear, so the positions it takes form an interval, and it fails iff
  the interval meets some ``(kL − d, kL + d)``: exact.  At a switch all
  three contacts are tested pairwise.
* **Finger–finger links** (planar hands; ``finger_links``, on by default): at every
  path point the two holding fingers, and at every switch the placed finger with
  each of the two others, must have poses whose links do not cross
  (:func:`~icr_regrasp.hand.fingers.links_clear`: exact segment distances, rounded
  inward).  Between path points it is not tested (the planner also tests points
  subdividing each segment, :mod:`icr_regrasp.planning.links`).
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry.arcs import circular_distance, merge_sorted
from .fingers import links_clear
from .kinematics import FINGERS, PlanarChains
from .planar import shrunk_interior

__all__ = ["HandCheck"]


class HandCheck:
    """Reach and separation tests of one hand on one object; problems as text.

    With ``plan`` (a :class:`~icr_regrasp.io.plan.Plan`) and a planar hand, the
    kinematic reach of every contact the plan makes (its start, every path
    point, every placed finger) is computed up front, all contacts of a finger
    in one vectorised test; :meth:`point` then looks it up.
    """

    def __init__(self, hand, L, eps, *, plan=None, finger_links=True):
        self.hand = hand
        self.finger_links = bool(finger_links) and hand.kinematics is not None
        self.L = float(L)
        self.eps = float(eps)
        self.d = hand.min_separation
        self.num_ik = 0
        self._reach = {}
        self._merged = {}      # R_f repeated over periods k0..k1, merged: (f, k0, k1) -> arcs
        if plan is not None and hand.kinematics is not None:
            self._prefetch(plan)

    def _chains(self):
        h = self.hand
        eps = h.tolerance.length(h.perimeter)
        return PlanarChains(h.kinematics, h.palm_polygon, shrunk_interior(h.palm_polygon, eps), eps)

    def _prefetch(self, plan):
        """The kinematic reach of every contact of ``plan``, one batch per finger."""
        at = {f: [] for f in FINGERS}

        def add(f, xs):
            if f in at:
                at[f].extend(float(x) for x in np.ravel(np.asarray(xs, dtype=float)))

        try:
            for f, x in plan.start.items():
                add(int(f), [x])
            for st in plan.steps:
                if st.get("kind") == "align":
                    path = np.asarray(st["path"], dtype=float).reshape(-1, 2)
                    f, g = (int(v) for v in st["fingers"])
                    add(f, path[:, 0])
                    add(g, path[:, 1])
                else:
                    add(int(st["place"]), [st["at"]])
        except (KeyError, TypeError, ValueError):   # a malformed step: tested point by point
            pass
        chains = None
        for f, xs in at.items():
            xs = np.unique([x for x in xs if math.isfinite(x)])
            if not len(xs):
                continue
            chains = chains or self._chains()
            self.num_ik += len(xs)
            ok = chains.ik_exists(f, np.mod(xs, self.L))
            self._reach.update(zip(((f, x) for x in xs.tolist()), ok.tolist()))

    def _arcs(self, f):
        return "; ".join(f"[{a:.6g}, {b:.6g}]" for a, b in self.hand.reach_of(f)) or "nothing"

    def _ik_reaches(self, f, x):
        known = self._reach.get((f, float(x)))
        if known is not None:
            return known
        self.num_ik += 1
        return self.hand.ik(f, float(np.mod(x, self.L))) is not None

    def point(self, f, x):
        """A phrase if finger ``f`` cannot touch arc length ``x``, else None."""
        h = self.hand
        if h.kinematics is not None:
            if not self._ik_reaches(f, x):
                return (f"finger {f} cannot reach {x:.12g}: no joint solution within the limits "
                        "whose links stay out of the object")
            return None
        if h.reaches(f, x) or self._covered(f, x, x, x) is None:
            return None
        return f"finger {f} cannot reach {x:.12g} (it reaches {self._arcs(f)})"

    def _covered(self, f, lo, hi, x0):
        """None if [lo, hi] (unwrapped) lies in R_f repeated with period L, else the first
        uncovered position going from ``x0`` (an end) towards the other end.
        """
        L, eps = self.L, self.eps
        arcs = self.hand.reach_of(f)
        if not len(arcs):
            return x0
        k0, k1 = math.floor(lo / L) - 1, math.floor(hi / L) + 1
        merged = self._merged.get((f, k0, k1))
        if merged is None:
            rep = np.concatenate([arcs + k * L for k in range(k0, k1 + 1)])
            merged = merge_sorted(rep.tolist(), eps)
            self._merged[(f, k0, k1)] = merged
        up = x0 <= lo + 0.5 * (hi - lo)   # moving up from lo, or down from hi
        for a, b in merged:
            if a - eps <= x0 <= b + eps:
                if up:
                    return None if hi <= b + eps else b
                return None if lo >= a - eps else a
        return x0

    def segment(self, f, a, b):
        """None if finger ``f`` moving linearly from ``a`` to ``b`` stays in reach, else the
        first position (and parameter t) where it leaves.
        """
        lo, hi = min(a, b), max(a, b)
        x = self._covered(f, lo, hi, a)
        if x is None:
            return None
        t = 0.0 if b == a else (x - a) / (b - a)
        return x, min(max(t, 0.0), 1.0)

    def links(self, f, x, g, y):
        """A phrase if fingers ``f`` at ``x`` and ``g`` at ``y`` cannot touch at once without
        their links crossing (only with ``finger_links``), else None.
        """
        if not self.finger_links or links_clear(self.hand, f, x, g, y):
            return None
        return (f"the links of finger {f} at {x:.12g} and finger {g} at {y:.12g} cross "
                "(no pair of poses keeps them apart)")

    def apart(self, a, b):
        """The circular distance of ``a`` and ``b`` if it is below d (to the tolerance), else None."""
        dist = circular_distance(a, b, self.L)
        return dist if dist < self.d - self.eps else None

    def separation_segment(self, u0, w0, u1, w1):
        """None if ``|u − w|_circ ≥ d`` along the segment, else the first ``t`` where it fails."""
        if self.d <= self.eps:
            return None
        L, d, eps = self.L, self.d, self.eps
        s0, s1 = u0 - w0, u1 - w1
        lo, hi = min(s0, s1), max(s0, s1)
        best = None
        for k in range(math.floor((lo - d) / L), math.ceil((hi + d) / L) + 1):
            a, b = k * L - d + eps, k * L + d - eps      # the open band around kL
            if b <= lo or a >= hi or a >= b:
                continue
            # the first point of [lo, hi] ∩ (a, b) met going from s0 towards s1
            x = max(a, s0) if s1 >= s0 else min(b, s0)
            t = 0.0 if s1 == s0 else (x - s0) / (s1 - s0)
            best = t if best is None else min(best, t)
        return None if best is None else min(max(best, 0.0), 1.0)
