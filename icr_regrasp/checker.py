"""An independent, exact checker of regrasp plans.

:func:`check_plan` re-tests a plan against the object alone: it re-derives the
force-closure conditions from the polygon's edges (vertices, tangents,
normals, arc lengths and the cone definition of DESIGN.md) and never uses the
planner's pieces, nodes, switching graph or code.  Besides force closure it
checks that switches keep the kept finger still, place the free finger and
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
(:class:`~icr_regrasp.tolerance.Tolerance`, relative to the perimeter ``L``)
is used in exactly three places, all forced by floating point:

* *Vertices* — a contact at a vertex has no unique normal; the convention is
  that of :func:`icr_regrasp.grasps.is_force_closure`: a finger within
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
geometry the plan is refused with :class:`~icr_regrasp.errors.TooLargeError`
(or :class:`~icr_regrasp.errors.PlanFormatError` for an impossible value)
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

from .errors import PlanCheckError, PlanFormatError, TooLargeError
from .grasps import half_angle
from .plan import Plan

__all__ = ["CheckReport", "check_plan"]

MAX_COORDINATE = 1000      # |position| <= MAX_COORDINATE * L
MAX_STEP_TRAVEL = 100      # both fingers' sum |Δ| of one align step <= MAX_STEP_TRAVEL * L
MAX_PLAN_TRAVEL = 200      # the same over the whole plan
MAX_PATH_POINTS = 1_000_000
MAX_STEPS = 100_000
_CHUNK = 1 << 14           # split points (or square boxes) evaluated at once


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


def check_plan(polygon, half_angle_deg, plan, *, raise_on_error=False) -> CheckReport:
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
        The plan (a :class:`~icr_regrasp.plan.Plan`, its dict, or JSON text).
    raise_on_error : bool, default False
        Raise :class:`PlanCheckError` listing the problems instead of returning.

    Returns
    -------
    CheckReport

    Raises
    ------
    PlanFormatError
        If the plan does not match the ``icr-regrasp-plan/1`` format, or a
        margin, square half-side or robustness exceeds the perimeter.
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
    if isinstance(plan, Plan):
        p = plan
    elif isinstance(plan, (str, bytes, bytearray)):
        p = Plan.from_json(plan)
    elif isinstance(plan, dict):
        p = Plan.from_dict(plan)
    else:
        raise PlanFormatError(f"plan: expected a Plan, a dict or JSON text, got {type(plan).__name__}")
    alpha_rad = half_angle(half_angle_deg)             # validates the angle
    alpha = float(half_angle_deg)
    L = polygon.perimeter
    _check_bounds(p, L)
    tol = polygon.tolerance.length(L)
    geo = _Cones(polygon, alpha_rad)
    rep = CheckReport(ok=True, num_steps=len(p.steps))
    probs = rep.problems

    def fc(u, w):
        rep.num_grasps_tested += 1
        return bool(geo.points(np.array([float(u)]), np.array([float(w)]))[0])

    def same(x, y):
        d = abs(math.remainder(float(x) - float(y), L))
        return d <= tol

    if abs(p.perimeter - L) > tol:
        probs.append(f"perimeter: the plan is for perimeter {p.perimeter!r}, the object has {L!r}")
    if not polygon.tolerance.same_value(p.half_angle_deg, alpha):
        probs.append(f"half_angle_deg: the plan is for {p.half_angle_deg!r} deg, checked with {alpha!r}")
    pos = {1: p.start["1"], 2: p.start["2"]}            # finger -> arc length
    grasp = [1, 2]
    free = 3
    if not fc(pos[1], pos[2]):
        probs.append(f"start: the grasp (finger 1 at {pos[1]!r}, finger 2 at {pos[2]!r}) is not "
                     "force closure")
    margins = []
    for k, st in enumerate(p.steps):
        where = f"steps[{k}]"
        if st["kind"] == "align":
            rep.num_aligns += 1
            f, g = st["fingers"]
            where += f" (align fingers {f}, {g})"
            if {f, g} != set(grasp):
                probs.append(f"{where}: fingers {f} and {g} are not the grasping fingers {sorted(grasp)}")
                pos.update({f: st["path"][0][0], g: st["path"][0][1]})
                grasp, free = [f, g], ({1, 2, 3} - {f, g}).pop()
            path = np.asarray(st["path"], float).reshape(-1, 2)
            if not (same(path[0, 0], pos[f]) and same(path[0, 1], pos[g])):
                probs.append(f"{where}: the path starts at ({float(path[0, 0])!r}, {float(path[0, 1])!r}) "
                             "but finger "
                             f"{f} is at {pos[f]!r} and finger {g} at {pos[g]!r}")
            tested, bad = geo.path(path)
            rep.num_grasps_tested += tested
            if bad is not None:
                seg, t, u, w, attained = bad
                at = (f"path[{seg}]" if len(path) == 1 else f"path[{seg}]-path[{seg + 1}] t={t:.12g}")
                if attained:
                    probs.append(f"{where}: the grasp ({u:.12g}, {w:.12g}) at {at} is not force "
                                 "closure (the first such point of the path)")
                else:
                    probs.append(f"{where}: the grasps just after ({u:.12g}, {w:.12g}) at {at} are "
                                 "not force closure (the first such stretch of the path)")
            pos[f], pos[g] = float(path[-1, 0]), float(path[-1, 1])
        else:
            rep.num_switches += 1
            kp, rl, pl = st["keep"], st["release"], st["place"]
            where += f" (switch keep {kp}, release {rl}, place {pl})"
            if kp not in grasp:
                probs.append(f"{where}: the kept finger {kp} is not grasping (grasping: {sorted(grasp)})")
            if rl not in grasp:
                probs.append(f"{where}: the released finger {rl} is not grasping "
                             f"(grasping: {sorted(grasp)})")
            if pl != free:
                probs.append(f"{where}: the placed finger {pl} is not the free finger {free}")
            at = st["at"]
            if kp in pos and not fc(pos[kp], at):
                probs.append(f"{where}: the new grasp (finger {kp} at {pos[kp]!r}, finger {pl} at "
                             f"{at!r}) is not force closure")
            sq, m = st.get("squares"), st.get("margin")
            if sq is not None or m is not None:
                _check_squares(where, st, pos, kp, rl, at, geo, probs, rep, same, tol)
                if m is not None:
                    margins.append(m)
            pos[pl] = float(at)
            pos.pop(rl, None)
            grasp, free = [kp, pl], rl
    gu, gw = p.goal["u"], p.goal["w"]
    a, b = (pos.get(x) for x in grasp)
    if a is None or b is None or not ((same(a, gu) and same(b, gw)) or (same(a, gw) and same(b, gu))):
        probs.append(f"goal: the plan ends with fingers {grasp[0]} at {a!r} and {grasp[1]} at {b!r}, "
                     f"not on the goal positions {gu!r} and {gw!r}")
    if not fc(gu, gw):
        probs.append(f"goal: the grasp ({gu!r}, {gw!r}) is not force closure")
    if p.robustness is not None:
        if not margins:
            probs.append(f"robustness: {p.robustness!r} given but no switch has a margin")
        elif abs(min(margins) - p.robustness) > tol:
            probs.append(f"robustness: {p.robustness!r} is not the smallest margin {min(margins)!r}")
    rep.ok = not probs
    if raise_on_error and not rep.ok:
        raise PlanCheckError("the plan fails the check: " + "; ".join(probs))
    return rep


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
    far = MAX_COORDINATE * L

    def position(x, where):
        v = _number(x, where)
        if abs(v) > far:
            raise TooLargeError(f"{where}: {v!r} is farther than {MAX_COORDINATE}·L = {far:.6g} from 0, "
                                "the checker's limit: the rounding of so large an arc length approaches "
                                "the strictness margin (give positions mod L, or unwrapped by a few L)")
        return v

    def half_side(x, where):
        v = _number(x, where)
        if abs(v) > L:
            raise PlanFormatError(f"{where}: {v!r} is larger than the perimeter {L!r}")
        return v

    if len(p.steps) > MAX_STEPS:
        raise TooLargeError(f"steps: {len(p.steps)} steps, more than the checker's limit {MAX_STEPS}")
    for key in ("1", "2"):
        position(p.start[key], f"start.{key}")
    for key in ("u", "w"):
        position(p.goal[key], f"goal.{key}")
    if p.robustness is not None:
        half_side(p.robustness, "robustness")
    points = 0
    total = 0.0
    for k, st in enumerate(p.steps):
        where = f"steps[{k}]"
        if st["kind"] == "align":
            path = st["path"]
            points += len(path)
            if points > MAX_PATH_POINTS:
                raise TooLargeError(f"{where}.path: the plan has more than {MAX_PATH_POINTS} path points, "
                                    "the checker's limit")
            try:
                P = np.asarray(path, float)
            except (TypeError, ValueError, OverflowError) as err:
                raise PlanFormatError(f"{where}.path: expected a list of [u, w] numbers") from err
            if P.ndim != 2 or P.shape[1] != 2 or len(P) == 0:
                raise PlanFormatError(f"{where}.path: expected a non-empty list of [u, w] points")
            bad = ~np.isfinite(P) | (np.abs(P) > far)
            if bad.any():
                i, j = np.argwhere(bad)[0]
                position(P[i, j], f"{where}.path[{i}][{j}]")
            travel = float(np.abs(np.diff(P, axis=0)).sum()) if len(P) > 1 else 0.0
            if travel > MAX_STEP_TRAVEL * L:
                raise TooLargeError(f"{where}.path: the fingers travel {travel:.6g} = {travel / L:.4g}·L, "
                                    f"more than the checker's limit of {MAX_STEP_TRAVEL}·L per align step")
            total += travel
            if total > MAX_PLAN_TRAVEL * L:
                raise TooLargeError(f"{where}.path: the plan's fingers travel more than the checker's "
                                    f"limit of {MAX_PLAN_TRAVEL}·L = {MAX_PLAN_TRAVEL * L:.6g} in all")
        else:
            position(st["at"], f"{where}.at")
            if st.get("margin") is not None:
                half_side(st["margin"], f"{where}.margin")
            sq = st.get("squares")
            if sq is not None:
                for i, s in enumerate(sq):
                    position(s[0], f"{where}.squares[{i}][0]")
                    position(s[1], f"{where}.squares[{i}][1]")
                    half_side(s[2], f"{where}.squares[{i}][2]")


# ------------------------------------------------------- the exact geometry
class _Cones:
    """The force-closure inequalities of a polygon, edge by edge (the checker's own geometry)."""

    def __init__(self, polygon, alpha):
        self.L = L = float(polygon.perimeter)
        self.n = polygon.n
        self.cum = np.asarray(polygon.cumulative, float)
        self.lengths = np.asarray(polygon.edge_lengths, float)
        self.V = np.asarray(polygon.vertices, float)
        self.T = np.asarray(polygon.tangents, float)
        N = np.asarray(polygon.normals, float)
        ca, sa = math.cos(alpha), math.sin(alpha)
        self.C = np.stack([sa * N + ca * self.T, sa * N - ca * self.T], axis=1)   # (n, ±, xy)
        self.Cf = np.ascontiguousarray(self.C.reshape(-1, 4))
        self.Vx, self.Vy = self.V[:, 0].copy(), self.V[:, 1].copy()
        self.Tx, self.Ty = self.T[:, 0].copy(), self.T[:, 1].copy()
        tol = polygon.tolerance
        self.zone = tol.length(L)            # vertex convention (is_force_closure's)
        self.eps = tol.fc(L)                 # strictness margin of the direct test
        v = self.cum[:-1]
        self.vmarks = v.copy()               # vertex arc lengths in [0, L)
        z = np.mod(np.concatenate([v - self.zone, v, v + self.zone]), L)
        z = np.unique(z)
        self.zmarks = z[z < L]               # vertices and the edges of their zones

    # -- cells
    def locate(self, x):
        """Edge, offset on it and zone partner edge of unwrapped arc lengths ``x``.

        The rule of :func:`icr_regrasp.grasps.is_force_closure`: within the
        zone after ``v_i`` the partner is ``i - 1``, within the zone before
        ``v_{i+1}`` it is ``i + 1``, elsewhere the edge itself.
        """
        r = np.mod(x, self.L)
        i = np.clip(np.searchsorted(self.cum, r, side="right") - 1, 0, self.n - 1)
        s = r - self.cum[i]
        start = s <= self.zone
        end = ~start & (s >= self.lengths[i] - self.zone)
        other = np.where(start, i - 1, np.where(end, i + 1, i)) % self.n
        return i, s, other

    def values(self, iu, su, ou, iw, sw, ow):
        """The eight affine functions ``f`` for every cone choice and case.

        Contacts on edges ``iu`` (offset ``su``) and ``iw`` (offset ``sw``);
        the first finger's cone is that of ``iu`` or ``ou``, the second's that
        of ``iw`` or ``ow``.  Shape ``(..., 2, 2, 2, 4)``: first finger's cone,
        second finger's cone, case (compressive, expansive), inequality.
        """
        p = self.V[iu] + su[..., None] * self.T[iu]
        q = self.V[iw] + sw[..., None] * self.T[iw]
        d = q - p
        Ci = self.C[np.stack([iu, ou], axis=-1)]            # (..., 2 choices, ±, xy)
        Cj = self.C[np.stack([iw, ow], axis=-1)]
        g = (d[..., None, None, :] * Ci).sum(-1)            # (..., 2, 2): d·c_i±
        h = (d[..., None, None, :] * Cj).sum(-1)            # (..., 2, 2): d·c_j±
        G = np.broadcast_to(g[..., :, None, :], g.shape[:-2] + (2, 2, 2))
        H = np.broadcast_to(h[..., None, :, :], g.shape[:-2] + (2, 2, 2))
        comp = np.concatenate([G, -H], axis=-1)
        expa = np.concatenate([-G, H], axis=-1)
        return np.stack([comp, expa], axis=-2)

    def values_cell(self, iu, su, iw, sw):
        """``f`` with each finger on its own edge's cone only: shape ``(..., 2, 4)``."""
        Vx, Vy, Tx, Ty, C = self.Vx, self.Vy, self.Tx, self.Ty, self.Cf
        dx = Vx[iw] + sw * Tx[iw] - Vx[iu] - su * Tx[iu]
        dy = Vy[iw] + sw * Ty[iw] - Vy[iu] - su * Ty[iu]
        ci, cj = C[iu], C[iw]                                # (..., 4): c+x, c+y, c-x, c-y
        gp = dx * ci[..., 0] + dy * ci[..., 1]
        gm = dx * ci[..., 2] + dy * ci[..., 3]
        hp = dx * cj[..., 0] + dy * cj[..., 1]
        hm = dx * cj[..., 2] + dy * cj[..., 3]
        comp = np.stack([gp, gm, -hp, -hm], axis=-1)
        return np.stack([comp, -comp], axis=-2)

    def points(self, u, w):
        """Direct test at points (``f > ε`` for some cone choice and case)."""
        out = np.empty(len(u), bool)
        for a in range(0, len(u), _CHUNK):
            b = a + _CHUNK
            iu, su, ou = self.locate(u[a:b])
            iw, sw, ow = self.locate(w[a:b])
            ok = (self.values_cell(iu, su, iw, sw) > self.eps).all(-1).any(-1)
            z = ~ok & ((ou != iu) | (ow != iw))      # in a vertex zone: the other cones too
            if z.any():
                F = self.values(iu[z], su[z], ou[z], iw[z], sw[z], ow[z])
                ok[z] = (F > self.eps).all(-1).any((-1, -2, -3))
            out[a:b] = ok
        return out

    # -- marks on the circle
    def _first(self, marks, x, strict):
        """Index ``j`` of the first periodic mark ``marks[j % K] + (j // K) L`` above ``x``
        (``> x`` if ``strict`` else ``>= x``).
        """
        K, L = len(marks), self.L

        def M(j):
            return marks[j % K] + (j // K) * L

        m = np.floor(x / L)
        j = m.astype(np.int64) * K + np.searchsorted(marks, x - m * L, side="right" if strict else "left")
        for _ in range(4):                   # fix the rounding and the wrap of x - m L
            low = (M(j) <= x) if strict else (M(j) < x)
            high = (M(j - 1) > x) if strict else (M(j - 1) >= x)
            if not (low.any() or high.any()):
                break
            j = j + low - high
        return j

    def crossings(self, marks, lo, hi):
        """All periodic marks strictly between ``lo[k]`` and ``hi[k]``: (k, mark) pairs."""
        K = len(marks)
        j0 = self._first(marks, lo, True)
        j1 = self._first(marks, hi, False)
        cnt = np.maximum(j1 - j0, 0)
        k = np.repeat(np.arange(len(lo)), cnt)
        start = np.cumsum(cnt) - cnt
        j = j0[k] + np.arange(int(cnt.sum())) - start[k]
        return k, marks[j % K] + (j // K) * self.L

    # -- align paths
    def path(self, P):
        """Decide a polyline exactly.

        Returns ``(pieces tested, failure)``; ``failure`` is ``None`` or
        ``(segment, t, u, w, attained)``: the first parameter of the path from
        which grasps are not force closure, and whether the grasp at that very
        parameter fails (else the ones just after it do).
        """
        if len(P) == 1:
            ok = self.points(P[:, 0], P[:, 1])[0]
            return 1, None if ok else (0, 0.0, float(P[0, 0]), float(P[0, 1]), True)
        A, B = P[:-1], P[1:]
        D = B - A
        m = len(A)
        segs = [np.arange(m), np.arange(m)]
        ts = [np.zeros(m), np.ones(m)]
        for c in (0, 1):
            k, M = self.crossings(self.zmarks, np.minimum(A[:, c], B[:, c]), np.maximum(A[:, c], B[:, c]))
            segs.append(k)
            ts.append((M - A[k, c]) / D[k, c])
        seg = np.concatenate(segs)
        t = np.clip(np.concatenate(ts), 0.0, 1.0)
        order = np.lexsort((t, seg))
        seg, t = seg[order], t[order]
        keep = np.ones(len(t), bool)
        keep[1:] = (seg[1:] != seg[:-1]) | (t[1:] != t[:-1])
        seg, t = seg[keep], t[keep]
        X = A[seg] + t[:, None] * D[seg]
        X[t == 0.0] = A[seg[t == 0.0]]       # path points exactly as given
        X[t == 1.0] = B[seg[t == 1.0]]
        E = len(t)
        tested = 0
        for a in range(0, E, _CHUNK):
            b = min(a + _CHUNK, E)
            okp = self.points(X[a:b, 0], X[a:b, 1])
            tested += b - a
            e = np.arange(a, min(b, E - 1))
            e = e[seg[e + 1] == seg[e]]      # pieces (t[e], t[e + 1]) inside one segment
            tested += len(e)
            fail_p = np.flatnonzero(~okp)
            first_p = a + int(fail_p[0]) if len(fail_p) else None
            if len(e):
                ta, tb = t[e], t[e + 1]
                sg = seg[e]
                Xm = A[sg] + (0.5 * (ta + tb))[:, None] * D[sg]
                iu, su, ou = self.locate(Xm[:, 0])
                iw, sw, ow = self.locate(Xm[:, 1])
                bu, bw = Xm[:, 0] - su, Xm[:, 1] - sw       # unwrapped start of each cell
                ua, wa = X[e, 0] - bu, X[e, 1] - bw         # local offsets at the piece's ends
                ub, wb = X[e + 1, 0] - bu, X[e + 1, 1] - bw
                single = _covers(self.values_cell(iu, ua, iw, wa) - self.eps,
                                 self.values_cell(iu, ub, iw, wb) - self.eps).any(-1)
                z = np.flatnonzero(~single & ((ou != iu) | (ow != iw)))   # vertex zones
                if len(z):
                    Fa = self.values(iu[z], ua[z], ou[z], iw[z], wa[z], ow[z]) - self.eps
                    Fb = self.values(iu[z], ub[z], ou[z], iw[z], wb[z], ow[z]) - self.eps
                    single[z] = _covers(Fa, Fb).any((-1, -2, -3))
                for r in np.flatnonzero(~single):
                    ee = int(e[r])
                    if first_p is not None and first_p <= ee:
                        break                # the failing point comes first along the path
                    q = slice(r, r + 1)
                    Fa = self.values(iu[q], ua[q], ou[q], iw[q], wa[q], ow[q]) - self.eps
                    Fb = self.values(iu[q], ub[q], ou[q], iw[q], wb[q], ow[q]) - self.eps
                    x = _uncovered(Fa.reshape(-1, 4), Fb.reshape(-1, 4))
                    if x is not None:
                        tt = float(ta[r] + x * (tb[r] - ta[r]))
                        k = int(sg[r])
                        u, w = A[k] + tt * D[k]
                        return tested, (k, tt, float(u), float(w), x > 0.0)
            if first_p is not None:
                k = int(seg[first_p])
                return tested, (k, float(t[first_p]), float(X[first_p, 0]), float(X[first_p, 1]), True)
        return tested, None

    # -- squares
    def square(self, c, x, s):
        """Decide the open square of half-side ``s`` at ``(c, x)`` exactly.

        Returns ``(pieces tested, failure)``; ``failure`` is ``None`` or
        ``(u, w, what)`` with a grasp at or near the failing piece.
        """
        L = self.L
        if s <= 0:
            return 0, None
        gap = math.remainder(x - c, L)
        if abs(gap) < 2 * s:
            # u - w takes the value 0 (mod L) inside the square: both fingers at one place
            return 1, (c + gap / 2, x - gap / 2, "both fingers at the same place")

        def breaks(y):
            _, M = self.crossings(self.vmarks, np.array([y - s]), np.array([y + s]))
            br = np.concatenate([[y - s], M, [y + s]])
            mid = 0.5 * (br[:-1] + br[1:])
            i, off, _ = self.locate(mid)
            base = mid - off
            return br, i, br[:-1] - base, br[1:] - base

        ub, iu, u_lo, u_hi = breaks(c)
        wb, iw, w_lo, w_hi = breaks(x)
        KU, KW = len(iu), len(iw)
        su = np.stack([u_lo, u_hi], -1)                 # (KU, 2): box u-ends, local
        sw = np.stack([w_lo, w_hi], -1)                 # (KW, 2)
        eps = self.eps
        tested = 0
        prev = None                                     # accepted values of the previous row of boxes
        rows = max(1, _CHUNK // KW)
        for r0 in range(0, KU, rows):
            r1 = min(KU, r0 + rows)
            R = r1 - r0
            F = self.values_cell(iu[r0:r1, None, None, None], su[r0:r1, None, :, None],
                                 iw[None, :, None, None], sw[None, :, None, :])   # (R, KW, 2, 2, case, 4)
            okc = (F >= 0).all(axis=(2, 3, 5))                                    # (R, KW, case)
            okb = okc.any(-1)
            tested += R * KW
            if not okb.all():
                a, b = np.argwhere(~okb)[0]
                worst = F[a, b].min(-1).max(-1)                                   # (2, 2) corners
                cu, cw = np.unravel_index(int(np.argmin(worst)), worst.shape)
                what = (f"its part with the first finger on edge {int(iu[r0 + a])} and the second "
                        f"on edge {int(iw[b])} leaves force closure near")
                return tested, (float(ub[r0 + a + cu]), float(wb[b + cw]), what)
            case = okc.argmax(-1)                                                 # (R, KW)
            Fa = np.take_along_axis(F, case[:, :, None, None, None, None], axis=4)[:, :, :, :, 0]
            # Fa: (R, KW, u-end, w-end, 4) for the accepted case of each box
            pos = (Fa > eps)
            # horizontal cell lines inside each row: between boxes (r, m - 1) and (r, m)
            if KW > 1:
                below = pos[:, :-1, :, 1, :].any(2).all(-1)
                above = pos[:, 1:, :, 0, :].any(2).all(-1)
                tested += R * (KW - 1)
                bad = ~(below | above)
                if bad.any():
                    a, b = np.argwhere(bad)[0]
                    return tested, (float(0.5 * (ub[r0 + a] + ub[r0 + a + 1])), float(wb[b + 1]),
                                    "the second finger at a vertex is not force closure at")
            # vertical lines between consecutive rows (the previous block's last row included)
            rows_here = [(prev, pos[0], r0)] if prev is not None else []
            rows_here += [(pos[q - 1], pos[q], r0 + q) for q in range(1, R)]
            for left, right, rr in rows_here:
                seg_ok = left[:, 1, :, :].any(1).all(-1) | right[:, 0, :, :].any(1).all(-1)
                tested += KW
                if not seg_ok.all():
                    b = int(np.flatnonzero(~seg_ok)[0])
                    return tested, (float(ub[rr]), float(0.5 * (wb[b] + wb[b + 1])),
                                    "the first finger at a vertex is not force closure at")
                if KW > 1:                   # crossings (ub[rr], wb[m]), m = 1 .. KW - 1
                    pt = (left[:-1, 1, 1].all(-1) | left[1:, 1, 0].all(-1)
                          | right[:-1, 0, 1].all(-1) | right[1:, 0, 0].all(-1))
                    tested += KW - 1
                    if not pt.all():
                        b = int(np.flatnonzero(~pt)[0])
                        return tested, (float(ub[rr]), float(wb[b + 1]),
                                        "both fingers at vertices are not force closure at")
            prev = pos[-1]
        return tested, None


def _covers(Fa, Fb):
    """Whether each row of affine functions (values at a piece's two ends) is positive on the open piece."""
    return ((Fa >= 0) & (Fb >= 0) & ((Fa > 0) | (Fb > 0))).all(-1)


def _uncovered(Fa, Fb):
    """First uncovered parameter of the open piece ``(0, 1)``, or ``None``.

    Row ``k`` of ``Fa``/``Fb`` holds one cone choice and case: the values at
    the piece's two ends of its four affine functions (margin subtracted).
    Each row is positive on an open interval; the piece is covered iff their
    union covers ``(0, 1)``.  The returned ``x`` is the infimum of the
    uncovered parameters (``0``: the grasps just after the start).
    """
    ivs = []
    for fa_row, fb_row in zip(Fa, Fb):
        lo, hi = -math.inf, math.inf
        for fa, fb in zip(fa_row.tolist(), fb_row.tolist()):
            if fa >= 0 and fb >= 0 and (fa > 0 or fb > 0):
                continue
            if fa <= 0 and fb <= 0:
                lo, hi = 1.0, 0.0
                break
            r = fa / (fa - fb)               # the root, in [0, 1]
            if fa > 0:
                hi = min(hi, r)
            else:
                lo = max(lo, r)
        if lo < hi:
            ivs.append((lo, hi))
    x, first = 0.0, True
    while x < 1.0:
        reach = [h for lo, h in ivs if (lo <= x if first else lo < x) and h > x]
        if not reach:
            return x
        x, first = max(reach), False
    return None


def _check_squares(where, st, pos, kp, rl, at, geo, probs, rep, same, tol):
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
        probs.append(f"{where}: squares[1] is centred at {xb!r}, not where the placed finger goes ({at!r})")
    if not (same(ta, m) and same(tb, m)):
        probs.append(f"{where}: square half-sides ({ta!r}, {tb!r}) differ from the margin {m!r}")
    for i, (c, x, t) in enumerate(((c0, xa, ta), (c1, xb, tb))):
        tested, bad = geo.square(float(c), float(x), float(t) - tol)
        rep.num_square_points += tested
        if bad is not None:
            u, w, what = bad
            probs.append(f"{where}: squares[{i}] (centre ({c!r}, {x!r}), half-side {t!r}) holds grasps "
                         f"that are not force closure: {what} ({u:.12g}, {w:.12g})")
