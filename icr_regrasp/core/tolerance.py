"""One documented tolerance object, relative to the object's size.

All geometric comparisons in icr_regrasp go through a :class:`Tolerance`.
Lengths in grasp space are arc lengths, so the natural scale is the
perimeter ``L`` of the polygon: a tolerance ``rel`` means an absolute
length ``rel * L``.  Nothing else in the package uses a literal epsilon.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Tolerance", "DEFAULT_TOLERANCE", "LOW_CLEARANCE_REL", "NEAR_BOUNDARY_REL", "SLACK", "NEAR",
           "TYPED_REL", "PROBE_REL", "SCORE_TIE", "EPSILON_ZERO", "LINK_STEP_REL",
           "EPSILON_GAP"]

#: A fewest-switch plan whose smallest clearance is below ``LOW_CLEARANCE_REL * L``
#: carries a note suggesting the robust objective (:meth:`icr_regrasp.io.plan.Plan.notes`).
LOW_CLEARANCE_REL = 1e-3

#: :func:`icr_regrasp.geometry.polygon.grasp_at_points` refuses a contact point farther than
#: ``NEAR_BOUNDARY_REL * L`` from the boundary (by default).
NEAR_BOUNDARY_REL = 1e-2

#: Slack, in length tolerances, around an interval whose candidates are kept: the pieces
#: the Voronoi switch search builds around an overlap, the branches it looks up around a
#: piece's c-range, and the feasible intervals of a tightened switch (``SLACK * length``).
SLACK = 4

#: A looser slack, in tolerances, for keeping a superset where leaving out too much would be
#: wrong and keeping too much only costs time: the pieces near a restricted Voronoi diagram's
#: own pieces, and the branches an envelope evaluates (``NEAR * tol``).
NEAR = 2

#: Probe distance, a fraction of the object's diameter, telling on which side of the
#: boundary a ray from a contact starts (pictures: the room for a friction cone).
PROBE_REL = 1e-6

#: The hand planner tests a planar hand's finger–finger links along an align segment at
#: points where neither finger has moved more than ``LINK_STEP_REL * L`` since the last
#: (:mod:`icr_regrasp.planning.links`): a sampling step, not a tolerance.
LINK_STEP_REL = 1 / 1024

#: An arc endpoint up to this fraction of L beyond [0, L] is put at the end: a perimeter
#: printed to six significant digits (the ``hand`` command's table) and typed back in.
TYPED_REL = 5e-6

#: Scores closer than this (dimensionless) are a tie (the storyboard's panel layout).
SCORE_TIE = 1e-12

#: A Ferrari–Canny ε at most this (a fraction of the unit contact force) is 0: the origin is
#: on the boundary of the grasp wrench space or the generators are flat; a candidate facet
#: normal shorter than this times the product of its two edges' lengths is no facet
#: (:func:`icr_regrasp.grasp.quality.epsilon_quality`).
EPSILON_ZERO = 1e-12

#: The default gap ``δ`` (absolute, in ε, a fraction of the unit contact force) to which the
#: ε-robust objective certifies each switching edge's best switch ε: its lower value (a real
#: switch grasp) and its upper bound differ by at most this (:mod:`icr_regrasp.margins.epsilon`).
EPSILON_GAP = 1e-4


@dataclass(frozen=True)
class Tolerance:
    """Tolerances, each relative to the perimeter ``L`` of the object.

    Parameters
    ----------
    rel : float, default 1e-9
        Length tolerance as a fraction of ``L``.  Two interval endpoints closer
        than ``rel * L`` are the same point; an overlap shorter than that has
        no positive length; a piece thinner than that is empty.
    fc_rel : float, default 1e-12
        Margin, as a fraction of ``L``, by which the force-closure
        inequalities must hold to count as *strict* in the direct test.
    geometry_rel : float, default 1e-10
        Tolerance for validating the polygon itself (coincident vertices,
        zero-length edges, touching edges), as a fraction of its diameter.
    angle_slack : float, default 1e-12
        Slack on the cosine of the 2α normal pre-filter (dimensionless): a
        pair of edges within it of the limit is still clipped, so rounding
        never drops a piece; the exact clipping decides.
    value_rel : float, default 1e-9
        Relative tolerance for comparing dimensionless numbers that are not
        lengths: a plan's half-angle against the one asked for, sums of
        switch costs in weighted queries (``|a - b| <= value_rel * max(1, |a|)``).
    certify_rel : float, default 1e-9
        The stated accuracy of a margin, as a fraction of ``L``: a result is
        ``"optimal"`` only if its method's value and the exact size of its own
        two squares differ by at most ``certify_rel * L`` (in either
        direction) and, for LPs, the dual upper bound exceeds that size by at
        most ``certify_rel * L``; the reported value is always that exact size.
    active_rel : float, default 1e-9
        A row of a solved LP counts as active (for the vertex polish) when its
        slack is at most ``active_rel * L`` times its dual (slack at most
        ``active_rel * L`` when the solver gives no duals).
    solver_rel : float, default 1e-10
        Tolerances handed to the LP solver: Clarabel's ``tol_gap_abs`` (ECOS's
        ``abstol``) is ``solver_rel * L'``, its ``tol_gap_rel`` (``reltol``) and
        ``tol_feas`` are ``solver_rel``, with every LP posed at a perimeter ``L'``
        in ``[512, 1024)`` (its lengths divided by a power of two).  Each stacked LP is then checked
        against its own dual bound, not the stack's gap.
    merge_rel : float, default 1e-8
        Two vertices of an L∞ Voronoi diagram closer than ``merge_rel * L``
        are one vertex of its graph.
    param_slack : float, default 1e-12
        Slack on the parameter ``τ ∈ [0, 1]`` of a point along a segment
        (dimensionless): where a segment crosses a Voronoi edge within it of an end
        of the range searched, the crossing still counts, clipped to the range
        (:func:`icr_regrasp.medial.along.max_min_along`).
    parallel_rel : float, default 1e-12
        Two segments with directions ``D`` and ``F`` are parallel when
        ``|D × F| <= parallel_rel * ‖D‖₁ ‖F‖₁`` (dimensionless); they then meet
        only if collinear (:func:`icr_regrasp.medial.along.max_min_along`).

    Examples
    --------
    >>> tol = Tolerance()
    >>> tol.length(812.4)
    8.124e-07
    """

    rel: float = 1e-9
    fc_rel: float = 1e-12
    geometry_rel: float = 1e-10
    angle_slack: float = 1e-12
    value_rel: float = 1e-9
    certify_rel: float = 1e-9
    active_rel: float = 1e-9
    solver_rel: float = 1e-10
    merge_rel: float = 1e-8
    param_slack: float = 1e-12
    parallel_rel: float = 1e-12

    def length(self, perimeter: float) -> float:
        """Absolute length tolerance for an object of perimeter ``perimeter``."""
        return self.rel * perimeter

    def fc(self, perimeter: float) -> float:
        """Absolute margin for the strict force-closure inequalities."""
        return self.fc_rel * perimeter

    def same_value(self, a: float, b: float) -> bool:
        """Whether two dimensionless values agree within ``value_rel``."""
        return abs(a - b) <= self.value_rel * max(1.0, abs(a))


DEFAULT_TOLERANCE = Tolerance()
