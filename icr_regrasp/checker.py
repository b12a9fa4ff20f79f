"""An independent checker of regrasp plans.

:func:`check_plan` re-tests a plan against the object alone: every grasp is
re-tested with the direct two-finger cone test
(:func:`icr_regrasp.grasps.is_force_closure`), never with the planner's
pieces, nodes or graph.  Align paths are sampled densely (a step of at most
``step * L`` along each straight segment, plus every point where a finger
crosses a polygon vertex); switches must keep the kept finger still, place
the free finger and release a grasping one; consecutive steps must agree on
where the fingers are; the plan must start at its start and end at its goal
(either finger on either goal position); and a switch's squares (robust
plans) are re-tested on a dense grid over each open square.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import InvalidInputError, PlanCheckError, PlanFormatError
from .grasps import half_angle, is_force_closure
from .plan import Plan

__all__ = ["CheckReport", "check_plan"]

_MAX_REPORTED = 5   # failing samples listed per step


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
        Force-closure tests made on align paths and switch grasps.
    num_square_points : int
        Force-closure tests made on the switch squares.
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
                f"{self.num_switches} switch), {self.num_grasps_tested} grasps and "
                f"{self.num_square_points} square points tested")
        return "\n".join([head] + [f"  - {p}" for p in self.problems])


def check_plan(polygon, half_angle_deg, plan, *, raise_on_error=False, step=1e-3,
               square_grid=21) -> CheckReport:
    """Check a regrasp plan independently of the planner.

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
    step : float, default 1e-3
        Largest sampling step along align paths, as a fraction of ``L``.
    square_grid : int, default 21
        Least number of grid points per side of each switch square (more if
        the square is wider than ``step * L`` per point).

    Returns
    -------
    CheckReport

    Raises
    ------
    PlanFormatError
        If the plan does not match the ``icr-regrasp-plan/1`` format.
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
    >>> print(check_plan(P, 10, plan).problems[0])
    steps[0] (align fingers 1, 2): 20 of 35 sampled grasps are not force closure, first at path[0]-path[1] t=0.441 (1.08824, 4.08824)
    """
    if isinstance(plan, Plan):
        p = plan
    elif isinstance(plan, (str, bytes, bytearray)):
        p = Plan.from_json(plan)
    elif isinstance(plan, dict):
        p = Plan.from_dict(plan)
    else:
        raise PlanFormatError(f"plan: expected a Plan, a dict or JSON text, got {type(plan).__name__}")
    half_angle(half_angle_deg)                         # validates the angle
    alpha = float(half_angle_deg)
    if not (isinstance(step, (int, float)) and 0 < step <= 0.5):
        raise InvalidInputError(f"step must be in (0, 0.5], got {step!r}")
    L = polygon.perimeter
    tol = polygon.tolerance.length(L)
    cum = polygon.cumulative
    rep = CheckReport(ok=True, num_steps=len(p.steps))
    probs = rep.problems

    def raw_fc(u, w):
        return is_force_closure(polygon, u, w, alpha)

    def fc(u, w):
        rep.num_grasps_tested += int(np.size(u))
        return raw_fc(u, w)

    def same(x, y):
        d = abs(math.remainder(float(x) - float(y), L))
        return d <= tol

    if abs(p.perimeter - L) > tol:
        probs.append(f"perimeter: the plan is for perimeter {p.perimeter!r}, the object has {L!r}")
    if abs(p.half_angle_deg - alpha) > polygon.tolerance.rel * max(1.0, alpha):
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
            path = np.asarray(st["path"], float)
            if not (same(path[0, 0], pos[f]) and same(path[0, 1], pos[g])):
                probs.append(f"{where}: the path starts at ({path[0, 0]!r}, {path[0, 1]!r}) but finger "
                             f"{f} is at {pos[f]!r} and finger {g} at {pos[g]!r}")
            u, w, seg, tt = _samples(path, cum, L, step)
            good = fc(u, w)
            if not good.all():
                bad = np.flatnonzero(~good)
                b0 = bad[0]
                probs.append(f"{where}: {len(bad)} of {len(good)} sampled grasps are not force closure, "
                             f"first at path[{seg[b0]}]-path[{seg[b0] + 1}] t={tt[b0]:.3g} "
                             f"({u[b0]:.6g}, {w[b0]:.6g})")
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
                _check_squares(where, st, pos, kp, rl, at, L, step, square_grid, raw_fc, probs, rep,
                               same)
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


def _samples(path, cum, L, step):
    """Dense samples along a polyline: every ``step * L`` and every vertex crossing."""
    if len(path) == 1:
        return path[:, 0], path[:, 1], np.zeros(1, np.int64), np.zeros(1)
    us, ws, segs, ts = [path[:1, 0]], [path[:1, 1]], [np.zeros(1, np.int64)], [np.zeros(1)]
    h = step * L
    for k in range(len(path) - 1):
        p0, p1 = path[k], path[k + 1]
        d = p1 - p0
        n = max(1, int(math.ceil(np.abs(d).max() / h)))
        t = [np.linspace(0.0, 1.0, n + 1)[1:]]
        for c in (0, 1):                    # where this finger passes a vertex
            if d[c] != 0:
                lo, hi = sorted((p0[c], p1[c]))
                base = np.floor(lo / L) * L
                marks = (base + np.concatenate([cum[:-1], cum[:-1] + L, cum[:-1] + 2 * L]))
                marks = marks[(marks >= lo) & (marks <= hi)]
                t.append((marks - p0[c]) / d[c])
        t = np.unique(np.clip(np.concatenate(t), 0.0, 1.0))
        pts = p0[None] + t[:, None] * d[None]
        us.append(pts[:, 0]), ws.append(pts[:, 1])
        segs.append(np.full(len(t), k)), ts.append(t)
    return np.concatenate(us), np.concatenate(ws), np.concatenate(segs), np.concatenate(ts)


def _check_squares(where, st, pos, kp, rl, at, L, step, grid, fc, probs, rep, same):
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
    n = max(grid, int(math.ceil(2 * m / (step * L))) + 1)
    off = np.linspace(-m, m, n + 2)[1:-1]           # the open square
    du, dw = np.meshgrid(off, off, indexing="ij")
    for i, (c, x) in enumerate(((c0, xa), (c1, xb))):
        ok = fc(c + du.ravel(), x + dw.ravel())
        rep.num_square_points += ok.size
        if not ok.all():
            j = int(np.flatnonzero(~ok)[0])
            probs.append(f"{where}: squares[{i}] (centre ({c!r}, {x!r}), half-side {m!r}) holds "
                         f"{int((~ok).sum())} grasps that are not force closure, e.g. "
                         f"({c + du.ravel()[j]:.6g}, {x + dw.ravel()[j]:.6g})")
