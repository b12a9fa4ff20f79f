"""An independent, exact checker of regrasp plans.

:func:`check_plan` re-tests a plan against the object alone: it re-derives the
force-closure conditions from the polygon's edges (vertices, tangents,
normals, arc lengths and the cone definition of DESIGN.md) and never uses the
planner's pieces, nodes, switching graph or code.  Besides force closure it
checks that switches keep the kept finger still, place the free finger
apart from both fingers in contact (never on one of their contacts) and
release a grasping one, that consecutive steps agree on where the fingers
are, that the plan starts at its start and ends at its goal (either finger on
either goal position) and that ``robustness`` is the smallest margin.

**Method.**  A grasp ``(u, w)`` with the first finger on edge ``E_i`` and
the second on ``E_j`` (a *cell*) is force closure iff, with ``d = q - p`` and
``c_k± = sin α n_k ± cos α t_k``, the four values ``f`` of one case are
positive: compressive ``d·c_i+, d·c_i-, -d·c_j+, -d·c_j-``, expansive
``-d·c_i+, -d·c_i-, d·c_j+, d·c_j-``.  Inside a cell ``p`` and ``q`` are
affine in ``(u, w)``, so every ``f`` is affine; it is never constant
(``t_i·c_i± = ±cos α ≠ 0``).  The two cases exclude each other everywhere:
``c_i+ + c_i- = 2 sin α n_i``, so compressive needs ``d·n_i > 0`` and
expansive ``d·n_i < 0``.

*Align paths*.  Each straight segment (unwrapped coordinates) is split at
every parameter where a finger crosses a vertex ``u ≡ L_k`` or the edge of a
vertex zone ``u ≡ L_k ± δ`` (below), for both fingers.  The path points and
the split points are tested as points.  On an open sub-segment each finger
stays on one edge and inside or outside one vertex zone, so every ``f`` is
affine in the segment parameter: the open sub-segment lies in ``{f > 0}``
iff ``f ≥ 0`` at both ends and not both are zero (with ``f - ε`` for ``f``,
below).  It is force closure iff some admissible cone choice and case holds
there; when no single one holds on the whole sub-segment (only possible in
a vertex zone, where two cones are admissible), the union of their open
intervals, computed from the affine functions, must cover it.  Every point
of the path is thus decided and none is sampled; a failure reports the
first failing parameter of the path (segment and ``t``) and the grasp.

*Squares* (robust switches).  The open square ``(c - s, c + s) × (x - s,
x + s)`` (it may wrap across the seam) is cut by the vertex arc lengths into
open boxes (one cell each), open cell-line segments (one finger exactly at a
vertex) and cell-line crossings (both fingers at vertices).  A non-constant
affine ``f`` that is ``≥ 0`` on a closed box is positive inside it, so a box
lies in one case's open convex set iff its four corners satisfy that case
with ``≥`` — corners on the boundary of G are allowed, since a certified
size is the L∞ distance to that boundary.  The box is connected and the two
cases' sets are disjoint open sets, so the box lies in their union iff it
lies in one of them: that is the test, and it is exact.  Once every box
passes, a point on a cell line ``u = L_k`` (the finger at ``v_k``, with the
cone of either incident edge) is force closure iff the accepted case of the
box on its left or on its right is positive there; that case is ``≥ 0`` at
the segment's ends (they are box corners), so it is positive on the whole
open segment unless some ``f`` vanishes at both ends, and the other case
cannot hold there (it would hold on part of the box).  So a cell-line
segment passes iff one neighbouring box has no ``f`` zero at both of its
ends, and a crossing point iff one of its four neighbouring boxes has every
``f`` positive there.  A square whose two coordinate ranges meet on the
circle (``|c - x|_circ < 2s``) contains a grasp with both fingers at one
place and is rejected at once.

**Conventions and tolerances.**  The polygon's tolerance object
(:class:`~icr_regrasp.core.tolerance.Tolerance`, relative to the perimeter ``L``)
is used in exactly three places, all forced by floating point:

* *Vertices* — a contact at a vertex has no unique normal; the convention is
  that of :func:`icr_regrasp.grasp.closure.is_force_closure`: a finger within
  ``δ = Tolerance.length(L)`` of a vertex (on either side, across the seam
  too) may use either incident edge's cone, so an arc length that rounds to
  just past a vertex is not misread.  On paths it is applied at every point
  (the split points, and the ``±δ`` zones around each vertex as sub-segments
  of their own), exactly as the direct test would at each point.  Inside
  squares only exact vertices (the cell lines) get both cones, which is the
  stricter choice.
* *Strictness* — as in the direct test, ``f > ε`` with
  ``ε = Tolerance.fc(L)`` counts as positive at path points and on path
  sub-segments, so the path check is the direct test applied at every point
  of the path (up to the rounding of the affine values, about ``1e-16 L``).
  The same ``ε`` decides "not zero" on square cell lines and at square
  crossing points.
* *Square size* — a square is tested with its half-side reduced by
  ``Tolerance.length(L)``: a certified size is computed in floating point
  (LPs, then the exact size formula) and is exact only to that tolerance.
  A square more than that larger than the true size is rejected.

**Work bounds.**  The work is proportional to the number of path points,
plus the vertex and zone lines the paths cross (a path whose fingers travel
``k L`` in all crosses about ``3 k n`` of them; about 0.01 s per ``L`` of
travel for ``n = 5000``), plus the cells the squares meet (a square whose
two coordinate ranges overlap is rejected at once, so at most about
``(n/2)²`` boxes; a few seconds for ``n = 5000``).  Before any
geometry the plan is refused with :class:`~icr_regrasp.core.errors.TooLargeError`
(or :class:`~icr_regrasp.core.errors.PlanFormatError` for an impossible value)
when a position is farther than ``MAX_COORDINATE · L`` (1000 L) from 0 —
farther out, the rounding of an unwrapped arc length (about ``1e-16`` of its
size) approaches the strictness margin ``ε`` —, an align step's fingers travel
more than ``MAX_STEP_TRAVEL · L`` (100 L, both fingers' ``sum |Δ|``), the
whole plan's more than ``MAX_PLAN_TRAVEL · L`` (200 L), the plan has more
than ``MAX_PATH_POINTS`` (10⁶) path points or ``MAX_STEPS`` (10⁵) steps, or
a margin, a square half-side or the robustness exceeds ``L``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import InvalidInputError, PlanCheckError, PlanFormatError, TooLargeError
from ..geometry.polygon import Polygon
from ..grasp.closure import half_angle
from ..hand.binding import hand_for
from ..hand.checks import HandCheck
from ..hand.model import Hand
from ..io.plan import Plan
from .cones import Cones

__all__ = ["CheckReport", "check_plan"]

MAX_COORDINATE = 1000      # |position| <= MAX_COORDINATE * L
MAX_STEP_TRAVEL = 100      # both fingers' sum |Δ| of one align step <= MAX_STEP_TRAVEL * L
MAX_PLAN_TRAVEL = 200      # the same over the whole plan
MAX_PATH_POINTS = 1_000_000
MAX_STEPS = 100_000


@dataclass
class CheckReport:
    """The outcome of :func:`check_plan`.

    Attributes
    ----------
    ok : bool
        True iff no problem was found.
    problems : list of str
        One line per problem, naming the step.
    num_steps, num_switches, num_aligns : int
    num_grasps_tested : int
        Exact force-closure tests of grasps and path pieces: the start, the
        goal and every switch grasp, and on align paths every path point,
        split point and open sub-segment between two split points (each
        sub-segment is decided as a whole).
    num_square_points : int
        Exact tests of the switch squares' pieces: cell-clipped open boxes,
        cell-line segments and cell-line crossing points (each piece is
        decided as a whole).
    """

    ok: bool
    problems: list = field(default_factory=list)
    num_steps: int = 0
    num_switches: int = 0
    num_aligns: int = 0
    num_grasps_tested: int = 0
    num_square_points: int = 0

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        head = (f"{'OK' if self.ok else 'PROBLEMS'}: {self.num_steps} steps ({self.num_aligns} align, "
                f"{self.num_switches} switch), {self.num_grasps_tested} grasps and path pieces and "
                f"{self.num_square_points} square pieces tested exactly")
        return "\n".join([head] + [f"  - {p}" for p in self.problems])


def check_plan(polygon, half_angle_deg, plan, *, hand=None, raise_on_error=False,
               finger_links=True) -> CheckReport:
    """Check a regrasp plan exactly and independently of the planner.

    Every grasp of every align path (the whole straight segments, not
    samples), every switch grasp and every point of each switch's open
    squares is decided from the polygon's geometry; see the module
    documentation for the method, the exactness argument and the
    tolerances.

    Parameters
    ----------
    polygon : Polygon
        The object the plan is for.
    half_angle_deg : float
        Friction-cone half-angle in degrees.
    plan : Plan, dict or str
        The plan (a :class:`~icr_regrasp.io.plan.Plan`, its dict, or JSON text).
    hand : Hand, optional
        Also check the hand's reach and separation on every contact of every
        step (:mod:`icr_regrasp.hand.checks` says what is exact).  Without it
        the hand the plan records (format ``/2``) is used, if any.
    raise_on_error : bool, default False
        Raise :class:`PlanCheckError` listing the problems instead of returning.
    finger_links : bool, default True
        With a planar hand, also test that the fingers in contact at once can hold
        poses whose links do not cross (at path points and switches; see
        :mod:`icr_regrasp.hand.checks`); ``False`` skips it.  Hands without
        kinematics have no links: nothing to test.

    Returns
    -------
    CheckReport

    Raises
    ------
    PlanFormatError
        If the plan does not match the ``icr-regrasp-plan/1`` format, or a
        margin, square half-side or robustness exceeds the perimeter.
    ShapeMismatchError
        If the plan is for another shape (:meth:`Plan.check_shape
        <icr_regrasp.io.plan.Plan.check_shape>`: its perimeter, or the fingerprint
        it records, differs); checked before any other work but the bounds.
    TooLargeError
        If the plan exceeds the checker's work bounds (positions beyond
        ``1000 L``, an align step travelling more than ``100 L``, the plan
        more than ``200 L``, more than ``10**6`` path points or ``10**5``
        steps); checked before any other work.
    PlanCheckError
        If ``raise_on_error`` and a problem is found.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> P = ir.load_shape("builtin:rectangle")
    >>> plan = {"format": "icr-regrasp-plan/1", "perimeter": 6.0, "half_angle_deg": 10.0,
    ...         "objective": "fewest", "start": {"1": 1.0, "2": 4.0},
    ...         "goal": {"u": 3.8, "w": 1.2}, "robustness": None,
    ...         "steps": [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.2, 3.8]]}]}
    >>> check_plan(P, 10, plan).ok
    True
    >>> plan["steps"][0]["path"][1] = [1.2, 4.2]     # fingers drift apart: not force closure
    >>> print(check_plan(P, 10, plan).problems[0])   # from t = tan(10°) / 0.4 on, exactly
    steps[0] (align fingers 1, 2): the grasp (1.08816349035, 4.08816349035) at path[0]-path[1] t=0.440817451756 is not force closure (the first such point of the path)
    """
    if not isinstance(polygon, Polygon):
        raise InvalidInputError(f"polygon must be a Polygon (icr_regrasp.load_shape gives one), "
                                f"got {type(polygon).__name__}")
    p = _as_plan(plan)
    alpha_rad = half_angle(half_angle_deg)             # validates the angle
    alpha = float(half_angle_deg)
    L = polygon.perimeter
    _check_bounds(p, L)
    p.check_shape(polygon)
    tol = polygon.tolerance.length(L)
    geo = Cones(polygon, alpha_rad)
    rep = CheckReport(ok=True, num_steps=len(p.steps))
    probs = rep.problems
    hand = _plan_hand(hand, p, polygon)
    hc = None if hand is None else HandCheck(hand, L, tol, plan=p, finger_links=finger_links)
    walk = _Walk(geo, hc, rep, L, tol)
    if not polygon.tolerance.same_value(p.half_angle_deg, alpha):
        probs.append(f"half_angle_deg: the plan is for {p.half_angle_deg!r} deg, checked with {alpha!r}")
    walk.start(p.start)
    for k, st in enumerate(p.steps):
        if st["kind"] == "align":
            walk.align(f"steps[{k}]", st)
        else:
            walk.switch(f"steps[{k}]", st)
    walk.goal(p.goal)
    walk.robustness(p.robustness)
    rep.ok = not probs
    if raise_on_error and not rep.ok:
        raise PlanCheckError("the plan fails the check: " + "; ".join(probs))
    return rep


def _as_plan(plan):
    """``plan`` (a :class:`Plan`, its dict or JSON text) as a :class:`Plan`."""
    if isinstance(plan, Plan):
        return plan
    if isinstance(plan, (str, bytes, bytearray)):
        return Plan.from_json(plan)
    if isinstance(plan, dict):
        return Plan.from_dict(plan)
    raise PlanFormatError(f"plan: expected a Plan, a dict or JSON text, got {type(plan).__name__}")


def _plan_hand(hand, p, polygon):
    """The hand to check with, bound to ``polygon``: ``hand``, else the plan's own, else None."""
    if hand is None and p.hand is not None:
        try:
            return Hand.from_dict(p.hand, polygon, source="hand")
        except InvalidInputError as err:
            raise PlanFormatError(str(err)) from err
    if hand is not None:
        if not isinstance(hand, Hand):
            raise InvalidInputError(f"hand must be a Hand, got {type(hand).__name__}")
        return hand_for(hand, polygon)
    return hand


class _Walk:
    """The fingers along a plan, step by step: where they are, which grasp, the problems found.

    ``pos`` maps each finger in contact to its arc length, ``grasp`` lists the two
    grasping fingers and ``free`` is the third; ``margins`` collects the switches' margins.
    """

    def __init__(self, geo, hc, rep, L, tol):
        self.geo, self.hc, self.rep, self.L, self.tol = geo, hc, rep, L, tol
        self.probs = rep.problems
        self.pos, self.grasp, self.free = {}, [], None
        self.margins = []

    def fc(self, u, w):
        """The exact force-closure test of the grasp ``(u, w)`` (counted)."""
        self.rep.num_grasps_tested += 1
        return bool(self.geo.points(np.array([float(u)]), np.array([float(w)]))[0])

    def same(self, x, y):
        """Whether two arc lengths are one place (mod L, within the length tolerance)."""
        d = abs(math.remainder(float(x) - float(y), self.L))
        return d <= self.tol

    def start(self, start):
        pos = {int(k): v for k, v in sorted(start.items())}   # finger -> arc length
        self.pos = pos
        self.grasp = sorted(pos)
        self.free = ({1, 2, 3} - set(self.grasp)).pop()
        s1, s2 = self.grasp
        if not self.fc(pos[s1], pos[s2]):
            self.probs.append(f"start: the grasp (finger {s1} at {pos[s1]!r}, finger {s2} at "
                              f"{pos[s2]!r}) is not force closure")
        if self.hc is not None:
            _hand_points(self.hc, "start", [(s1, pos[s1]), (s2, pos[s2])], self.probs)

    def align(self, where, st):
        pos, probs = self.pos, self.probs
        self.rep.num_aligns += 1
        f, g = st["fingers"]
        where += f" (align fingers {f}, {g})"
        if {f, g} != set(self.grasp):
            probs.append(f"{where}: fingers {f} and {g} are not the grasping fingers {sorted(self.grasp)}")
            pos.update({f: st["path"][0][0], g: st["path"][0][1]})
            self.grasp, self.free = [f, g], ({1, 2, 3} - {f, g}).pop()
        path = np.asarray(st["path"], float).reshape(-1, 2)
        if not (self.same(path[0, 0], pos[f]) and self.same(path[0, 1], pos[g])):
            probs.append(f"{where}: the path starts at ({float(path[0, 0])!r}, {float(path[0, 1])!r}) "
                         "but finger "
                         f"{f} is at {pos[f]!r} and finger {g} at {pos[g]!r}")
        tested, bad = self.geo.path(path)
        self.rep.num_grasps_tested += tested
        if self.hc is not None:
            _hand_path(self.hc, where, f, g, path, probs)
        if bad is not None:
            probs.append(_path_problem(where, path, bad))
        pos[f], pos[g] = float(path[-1, 0]), float(path[-1, 1])

    def switch(self, where, st):
        pos, probs, grasp = self.pos, self.probs, self.grasp
        self.rep.num_switches += 1
        kp, rl, pl = st["keep"], st["release"], st["place"]
        where += f" (switch keep {kp}, release {rl}, place {pl})"
        if kp not in grasp:
            probs.append(f"{where}: the kept finger {kp} is not grasping (grasping: {sorted(grasp)})")
        if rl not in grasp:
            probs.append(f"{where}: the released finger {rl} is not grasping "
                         f"(grasping: {sorted(grasp)})")
        if pl != self.free:
            probs.append(f"{where}: the placed finger {pl} is not the free finger {self.free}")
        at = st["at"]
        if kp in pos and not self.fc(pos[kp], at):
            probs.append(f"{where}: the new grasp (finger {kp} at {pos[kp]!r}, finger {pl} at "
                         f"{at!r}) is not force closure")
        for q in (kp, rl):
            if q in pos and self.same(at, pos[q]):
                probs.append(f"{where}: the placed finger {pl} at {at!r} is on finger {q}'s contact "
                             f"({pos[q]!r}); two fingertips cannot share one point")
        sq, m = st.get("squares"), st.get("margin")
        if sq is not None or m is not None:
            self.squares(where, st, kp, rl, at)
            if m is not None:
                self.margins.append(m)
        if self.hc is not None:
            self.switch_hand(where, kp, rl, pl, at)
        pos[pl] = float(at)
        pos.pop(rl, None)
        self.grasp, self.free = [kp, pl], rl

    def switch_hand(self, where, kp, rl, pl, at):
        """The hand's reach of the placed finger and the three fingers' separations."""
        pos, hc = self.pos, self.hc
        _hand_points(hc, where, [(pl, at)], self.probs)
        for q in (kp, rl):
            why = hc.links(pl, at, q, pos[q]) if q in pos else None
            if why is not None:
                self.probs.append(f"{where}: {why}")
        if kp in pos and rl in pos:
            for (x, fx), (y, fy) in (((pos[kp], kp), (at, pl)), ((pos[rl], rl), (at, pl)),
                                     ((pos[kp], kp), (pos[rl], rl))):
                dist = hc.apart(x, y)
                if dist is not None:
                    self.probs.append(f"{where}: fingers {fx} and {fy} are {dist:.12g} apart, "
                                      f"less than the minimum separation {hc.d:.12g}")

    def squares(self, where, st, kp, rl, at):
        """A switch's two squares: given with the margin, centred where the fingers are,
        of the margin's size, and force closure at every point (exactly).
        """
        pos, probs, same = self.pos, self.probs, self.same
        sq, m = st.get("squares"), st.get("margin")
        if sq is None or m is None:
            probs.append(f"{where}: margin and squares must be given together")
            return
        if m <= 0:
            probs.append(f"{where}: margin {m!r} is not positive")
            return
        (c0, xa, ta), (c1, xb, tb) = sq
        if not (same(c0, c1) and kp in pos and same(c0, pos[kp])):
            probs.append(f"{where}: squares' kept coordinate ({c0!r}, {c1!r}) is not where the kept finger "
                         f"{kp} is ({pos.get(kp)!r})")
        if rl in pos and not same(xa, pos[rl]):
            probs.append(f"{where}: squares[0] is centred at {xa!r}, not at the released finger {rl} "
                         f"({pos[rl]!r})")
        if not same(xb, at):
            probs.append(f"{where}: squares[1] is centred at {xb!r}, not where the placed finger goes "
                         f"({at!r})")
        if not (same(ta, m) and same(tb, m)):
            probs.append(f"{where}: square half-sides ({ta!r}, {tb!r}) differ from the margin {m!r}")
        for i, (c, x, t) in enumerate(((c0, xa, ta), (c1, xb, tb))):
            tested, bad = self.geo.square(float(c), float(x), float(t) - self.tol)
            self.rep.num_square_points += tested
            if bad is not None:
                u, w, what = bad
                probs.append(f"{where}: squares[{i}] (centre ({c!r}, {x!r}), half-side {t!r}) holds grasps "
                             f"that are not force closure: {what} ({u:.12g}, {w:.12g})")

    def goal(self, goal):
        """The plan ends on the goal (named fingers, or either finger on either position)."""
        pos, grasp, same = self.pos, self.grasp, self.same
        named = set(goal) != {"u", "w"}
        if named:
            (g1, gu), (g2, gw) = ((int(k), v) for k, v in sorted(goal.items()))
        else:
            gu, gw = goal["u"], goal["w"]
        a, b = (pos.get(x) for x in grasp)
        if named:
            if sorted(grasp) != [g1, g2] or not (same(pos[g1], gu) and same(pos[g2], gw)):
                self.probs.append(f"goal: the plan ends with fingers {grasp[0]} at {a!r} and {grasp[1]} at "
                                  f"{b!r}, not with finger {g1} at {gu!r} and finger {g2} at {gw!r}")
        elif a is None or b is None or not ((same(a, gu) and same(b, gw))
                                            or (same(a, gw) and same(b, gu))):
            self.probs.append(f"goal: the plan ends with fingers {grasp[0]} at {a!r} and {grasp[1]} at "
                              f"{b!r}, not on the goal positions {gu!r} and {gw!r}")
        if not self.fc(gu, gw):
            self.probs.append(f"goal: the grasp ({gu!r}, {gw!r}) is not force closure")

    def robustness(self, rob):
        """The plan's robustness is its smallest switch margin."""
        if rob is not None:
            if not self.margins:
                self.probs.append(f"robustness: {rob!r} given but no switch has a margin")
            elif abs(min(self.margins) - rob) > self.tol:
                self.probs.append(f"robustness: {rob!r} is not the smallest margin {min(self.margins)!r}")


def _path_problem(where, path, bad):
    """The problem line of an align path's first failing point or stretch."""
    seg, t, u, w, attained = bad
    at = (f"path[{seg}]" if len(path) == 1 else f"path[{seg}]-path[{seg + 1}] t={t:.12g}")
    if attained:
        return (f"{where}: the grasp ({u:.12g}, {w:.12g}) at {at} is not force "
                "closure (the first such point of the path)")
    return (f"{where}: the grasps just after ({u:.12g}, {w:.12g}) at {at} are "
            "not force closure (the first such stretch of the path)")


# ----------------------------------------------------------------------- hand
def _hand_points(hc, where, contacts, probs):
    """Reach of each (finger, position) and the separation of the first two contacts."""
    for f, x in contacts:
        why = hc.point(f, x)
        if why is not None:
            probs.append(f"{where}: {why}")
    if len(contacts) == 2:
        (f, x), (g, y) = contacts
        dist = hc.apart(x, y)
        if dist is not None:
            probs.append(f"{where}: fingers {f} and {g} are {dist:.12g} apart, less than the "
                         f"minimum separation {hc.d:.12g}")


def _hand_path(hc, where, f, g, path, probs):
    """Reach at every path point (the kinematics for planar hands), along every segment
    (the arcs, exact) and the separation along every segment (exact): first failure each.
    """
    for col, fin in ((0, f), (1, g)):
        bad = next((m for m in range(len(path)) if hc.point(fin, path[m, col]) is not None), None)
        if bad is not None:
            probs.append(f"{where}: at path[{bad}] {hc.point(fin, path[bad, col])}")
            continue
        for m in range(len(path) - 1):
            out = hc.segment(fin, float(path[m, col]), float(path[m + 1, col]))
            if out is not None:
                probs.append(f"{where}: finger {fin} leaves its reach at {out[0]:.12g} on "
                             f"path[{m}]-path[{m + 1}] t={out[1]:.12g} (it reaches {hc._arcs(fin)})")
                break
    why = next(((m, w) for m in range(len(path))
                if (w := hc.links(f, float(path[m, 0]), g, float(path[m, 1]))) is not None), None)
    if why is not None:
        probs.append(f"{where}: at path[{why[0]}] {why[1]}")
    for m in range(len(path)):
        dist = hc.apart(path[m, 0], path[m, 1])
        if dist is not None:
            probs.append(f"{where}: at path[{m}] fingers {f} and {g} are {dist:.12g} apart, less "
                         f"than the minimum separation {hc.d:.12g}")
            return
    for m in range(len(path) - 1):
        t = hc.separation_segment(*path[m], *path[m + 1])
        if t is not None:
            probs.append(f"{where}: on path[{m}]-path[{m + 1}] from t={t:.12g} fingers {f} and {g} "
                         f"are closer than the minimum separation {hc.d:.12g}")
            return


# ---------------------------------------------------------------- work bounds
def _number(x, where):
    if isinstance(x, bool):
        raise PlanFormatError(f"{where}: expected a finite number, got {x!r}")
    try:
        v = float(x)
    except (TypeError, ValueError, OverflowError) as err:
        raise PlanFormatError(f"{where}: expected a finite number, got {x!r}") from err
    if not math.isfinite(v):
        raise PlanFormatError(f"{where}: expected a finite number, got {x!r}")
    return v


def _check_bounds(p, L):
    """Refuse, before any geometry, a plan whose numbers would make the check unbounded."""
    if len(p.steps) > MAX_STEPS:
        raise TooLargeError(f"steps: {len(p.steps)} steps, more than the checker's limit {MAX_STEPS}")
    for key in sorted(p.start):
        _position(p.start[key], f"start.{key}", L)
    for key in sorted(p.goal):
        _position(p.goal[key], f"goal.{key}", L)
    if p.robustness is not None:
        _half_side(p.robustness, "robustness", L)
    points = 0
    total = 0.0
    for k, st in enumerate(p.steps):
        where = f"steps[{k}]"
        if st["kind"] == "align":
            points += len(st["path"])
            if points > MAX_PATH_POINTS:
                raise TooLargeError(f"{where}.path: the plan has more than {MAX_PATH_POINTS} path points, "
                                    "the checker's limit")
            total += _align_travel(st["path"], where, L)
            if total > MAX_PLAN_TRAVEL * L:
                raise TooLargeError(f"{where}.path: the plan's fingers travel more than the checker's "
                                    f"limit of {MAX_PLAN_TRAVEL}·L = {MAX_PLAN_TRAVEL * L:.6g} in all")
        else:
            _position(st["at"], f"{where}.at", L)
            if st.get("margin") is not None:
                _half_side(st["margin"], f"{where}.margin", L)
            _square_bounds(st.get("squares"), where, L)


def _position(x, where, L):
    """A position within ``MAX_COORDINATE · L`` of 0."""
    far = MAX_COORDINATE * L
    v = _number(x, where)
    if abs(v) > far:
        raise TooLargeError(f"{where}: {v!r} is farther than {MAX_COORDINATE}·L = {far:.6g} from 0, "
                            "the checker's limit: the rounding of so large an arc length approaches "
                            "the strictness margin (give positions mod L, or unwrapped by a few L)")
    return v


def _half_side(x, where, L):
    """A margin, half-side or robustness no larger than the perimeter."""
    v = _number(x, where)
    if abs(v) > L:
        raise PlanFormatError(f"{where}: {v!r} is larger than the perimeter {L!r}")
    return v


def _square_bounds(sq, where, L):
    """A switch's squares (if any): centres within the positions' limit, half-sides within L."""
    if sq is not None:
        for i, s in enumerate(sq):
            _position(s[0], f"{where}.squares[{i}][0]", L)
            _position(s[1], f"{where}.squares[{i}][1]", L)
            _half_side(s[2], f"{where}.squares[{i}][2]", L)


def _align_travel(path, where, L):
    """Both fingers' travel ``sum |Δ|`` along an align step's path, checked against the limits."""
    far = MAX_COORDINATE * L
    try:
        P = np.asarray(path, float)
    except (TypeError, ValueError, OverflowError) as err:
        raise PlanFormatError(f"{where}.path: expected a list of [u, w] numbers") from err
    if P.ndim != 2 or P.shape[1] != 2 or len(P) == 0:
        raise PlanFormatError(f"{where}.path: expected a non-empty list of [u, w] points")
    bad = ~np.isfinite(P) | (np.abs(P) > far)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        _position(P[i, j], f"{where}.path[{i}][{j}]", L)
    travel = float(np.abs(np.diff(P, axis=0)).sum()) if len(P) > 1 else 0.0
    if travel > MAX_STEP_TRAVEL * L:
        raise TooLargeError(f"{where}.path: the fingers travel {travel:.6g} = {travel / L:.4g}·L, "
                            f"more than the checker's limit of {MAX_STEP_TRAVEL}·L per align step")
    return travel
