"""Regrasp plans for a hand: labelled fingers, reach and separation (the ``hand=`` graphs).

:func:`plan_labelled` answers :func:`~icr_regrasp.plan_regrasp` on a
:class:`~icr_regrasp.graph.labelled.HandSwitchingGraph`:

1. The start names its two fingers (``{1: u, 3: w}``; a pair ``(u, w)`` is
   fingers 1 and 2); it is located in the pair space of those fingers.  The
   goal names its fingers too, or not (``(u, w)``: any two fingers, either
   on either position), which gives up to six goal nodes.
2. Breadth-first search (or Dijkstra with ``weight=``) over the labelled graph
   gives the fewest switches (least total cost) and one shortest route.
3. Every switch of the route happens at an exact witness ``(c, x, y)`` of its
   edge (:func:`icr_regrasp.graph.labelled_edges.switch_intervals`): the kept finger at
   ``c``, the released one at ``x`` and the placed one at ``y``, strictly
   inside both pieces and at least ``d`` apart.
4. Every align path runs from its entry to its exit through piece centres
   (the mean of a clipped piece's vertices, inside it) and portal midpoints,
   the least L1 travel over the node's piece graph (scipy's Dijkstra).  Each
   straight segment joins two points of one closed convex piece of ``G_fg``,
   one of them inside it, so every point of it is strictly force closure,
   reachable by both fingers and separated.

5. With a planar hand the plan's states are tested for crossing finger links
   (:mod:`.links`); a crossing switch, or the switch leaving a crossing align, is
   excluded and the route planned again (a bounded number of rounds).

The travel is least inside each align step; across steps the switch points
are the witnesses (not re-optimised).

With ``objective="robust"`` step 2 first finds the widest path: the largest
smallest switch margin from the start to a goal node (exact hand margins,
:func:`~icr_regrasp.switch_margins`, computed lazily in the order of cheap upper
bounds as :mod:`.robust` does for free fingers, or all first with
``margins="batch"``), then the fewest switches over the edges whose margin
reaches it; step 3 places every switch at its optimal squares' centres and
records ``margin`` and ``squares``; with ``aligns="medial"`` (the default) each
align step is re-routed along its node's L∞ medial axis where that keeps more
clearance, as for free fingers.  With ``objective="epsilon"`` it finds the widest path
over the certified per-edge best switch ε (:mod:`icr_regrasp.planning.quality`) and places every switch at
the switch grasp that attains its edge's value.

When no plan exists, :class:`~icr_regrasp.core.errors.NoRegraspSequence` says
which constraint cut the way: the start or goal outside a finger's reach or
too close, or, when both are admissible but not connected, whether the
same query is solvable with the reach only, the separation only, or free
fingers (each such graph built only for this message).
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from ..core.caches import declare_cache
from ..core.errors import InvalidInputError, NoRegraspSequence, NotForceClosure, check_option
from ..core.options import ALIGNS, MARGINS
from ..core.validate import finite_number
from ..graph.base import PAIRS
from ..graph.build import switching_graph
from ..graph.labelled_edges import kept_axes
from ..hand.model import FINGERS, Hand
from ..io.plan import OBJECTIVES, Plan
from ..margins import DEFAULT_SOLVER
from .links import MAX_REROUTES, blame, crossing_message, describe, plan_collisions, without_edges
from .quality import epsilon_adjacency, epsilon_switch, switch_epsilons
from .robust import (
    _bottleneck,
    _value,
    labelled_recs,
    labelled_upper_bounds,
    margin_memo,
    margin_solver,
    medial_aligns,
)
from .weights import edge_costs, edge_matrix
from .witnesses import clear_witnesses, witness

# the cache keys this module owns on every switching graph
declare_cache("align", "planning: per pair space, piece centres and the piece graph")

__all__ = ["plan_labelled", "parse_fingers", "adjacency"]


def parse_fingers(x, what, *, named_only=False):
    """``{finger: position}`` from a dict naming two fingers, or a pair ``(u, w)``.

    A pair is fingers 1 and 2 for a start (``named_only``) and ``None``
    (unnamed) for a goal; returns ``(mapping or None, (u, w))``.

    Examples
    --------
    >>> parse_fingers({3: 1.5, "1": 2.0}, "start")
    ({1: 2.0, 3: 1.5}, (2.0, 1.5))
    >>> parse_fingers((1.0, 2.0), "goal")
    (None, (1.0, 2.0))
    """
    if isinstance(x, dict):
        out = {}
        for k, v in x.items():
            try:
                f = int(k)
            except (TypeError, ValueError) as err:
                raise InvalidInputError(f"{what}: unknown finger {k!r}; the fingers are 1, 2, 3") \
                    from err
            if isinstance(k, bool) or f not in FINGERS or str(k).strip() != str(f):
                raise InvalidInputError(f"{what}: unknown finger {k!r}; the fingers are 1, 2, 3")
            out[f] = finite_number(v, f"{what} position of finger {f}")
        if len(out) != 2:
            raise InvalidInputError(f"{what} must name two different fingers, got {x!r}")
        out = dict(sorted(out.items()))
        return out, tuple(out.values())
    try:
        u, w = x
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"{what} must be a pair (u, w) or {{finger: position}}, "
                                f"got {x!r}") from err
    u, w = finite_number(u, what), finite_number(w, what)
    if named_only:
        return {1: u, 2: w}, (u, w)
    return None, (u, w)


def plan_labelled(sg, start, goal, *, objective="fewest", weight=None, explain=True,
                  **options) -> Plan:
    """Plan a regrasp on a labelled (hand) switching graph; see the module documentation.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10, hand=ir.Hand.free())
    >>> p = plan_labelled(sg, {1: 1.0, 3: 4.0}, (1.2, 3.8))
    >>> p.num_switches, p.steps[0]["fingers"]
    (0, [1, 3])

    ``explain=False`` skips building the comparison graphs of the
    :class:`NoRegraspSequence` message.
    """
    t0 = time.perf_counter()
    _check_options(objective, weight, options)
    L = sg.perimeter
    hand = sg.hand
    sname, s = parse_fingers(start, "start", named_only=True)
    gname, g = parse_fingers(goal, "goal")
    spair = tuple(sname)
    s_node, s_piece = _locate(sg, spair, s)
    if s_node < 0:
        _refuse(sg, "start", sname, s)
    goals = _goals(sg, gname, g)   # (node, piece, point in the pair's (u, w))
    q = {"sname": sname, "s": s, "gname": gname, "g": g, "s_node": s_node, "s_piece": s_piece,
         "goals": goals}
    route, steps, D, rstats, lstats = _clear_plan(sg, q, objective, weight, explain, options)
    stats = {"objective": objective, **rstats, "num_switches": len(route) - 1}
    if objective == "epsilon":
        stats["epsilon_switches"] = switch_epsilons(sg, steps)
    stats["seconds"] = time.perf_counter() - t0
    if weight is not None:
        stats["cost"] = float(D)
    if hand.kinematics is not None:
        stats.update(lstats)
    rob = None
    if objective == "robust":
        ms = [st["margin"] for st in steps if st["kind"] == "switch" and st["margin"] is not None]
        rob = float(min(ms)) if ms else None
    gdict = ({"u": g[0], "w": g[1]} if gname is None else {str(f): x for f, x in gname.items()})
    return Plan(float(L), float(sg.half_angle_deg), objective,
                {str(f): x for f, x in sname.items()}, gdict, rob, steps, stats,
                hand=hand.to_dict())


def _clear_plan(sg, q, objective, weight, explain, options):  # noqa: PLR0913, PLR0917
    """``(route, steps, distance, robust stats, link stats)`` of a plan whose links never
    cross: plan, test its states (:mod:`.links`), move or exclude what crosses, plan again.
    """
    # crossing links are avoided lazily (.links: plan, test the states, exclude, plan again)
    # (a crossing switch first moves to a clear alternative inside its interval, fewest only:
    # a robust or ε switch stays at its certified grasps; then its edge is excluded)
    excluded, dropped, memo, found, choice = set(), set(), {}, [], {}
    sname, s, gname, g, s_node, s_piece, goals = (q[k] for k in (
        "sname", "s", "gname", "g", "s_node", "s_piece", "goals"))
    g_nodes = sorted({x[0] for x in goals})
    for rounds in range(MAX_REROUTES + 1):
        live = [v for v in g_nodes if v not in dropped]
        rstats = {}
        if objective == "robust":
            adj, rstats = _robust_adjacency(sg, s_node, live, options, excluded)
        elif objective == "epsilon":
            adj, rstats = epsilon_adjacency(sg, [s_node], live, gap=options.get("epsilon_gap"),
                                            excluded=excluded)
        else:
            adj = without_edges(adjacency(sg, weight), excluded)
        D, route = _route(adj, s_node, live, weight)
        if route is None:
            if found:
                raise NoRegraspSequence(crossing_message(_fmt(sname), excluded, found))
            if not explain:
                raise NoRegraspSequence(f"no regrasp sequence from the start {_fmt(sname)}")
            _unreachable(sg, sname, s, gname, g, weight is not None)
        goal_piece, goal_pt = next((k, p) for v, k, p in goals if v == route[-1])
        steps = _steps(sg, route, (s_piece, np.array(s, float)), (goal_piece, goal_pt),
                       objective, options, choice)
        if objective == "robust" and options.get("aligns", "medial") == "medial":
            steps = medial_aligns(sg, steps)
        hits = plan_collisions(sg.hand, steps, memo=memo)
        if not hits:
            return route, steps, D, rstats, {"link_reroutes": rounds,
                                             "links_excluded": len(excluded) + len(dropped)}
        found.extend(describe(c, steps) for c in hits)
        for c in hits:
            if blame(route, c)[0] == "start":
                raise NoRegraspSequence(f"the start {_fmt(sname)} cannot be held with clear "
                                        f"links: {describe(c, steps)}")
        for kind, what in dict.fromkeys(blame(route, c) for c in hits):
            if kind == "goal":
                dropped.add(what)
            elif objective != "fewest" or choice.get(what, 0) >= len(clear_witnesses(sg, *what)):
                excluded.add(what)
            else:
                choice[what] = choice.get(what, 0) + 1
    raise NoRegraspSequence(crossing_message(_fmt(sname), excluded, found, rounds=MAX_REROUTES))


def _route(adj, s_node, g_nodes, weight):
    """``(distance, node list)`` of a shortest route from ``s_node`` to the nearest of
    ``g_nodes`` over ``adj``, or ``(inf, None)``.
    """
    if not g_nodes:
        return math.inf, None
    if weight is None:
        dist, pred = dijkstra(adj, directed=False, indices=s_node, unweighted=True,
                              return_predecessors=True)
    else:
        dist, pred = dijkstra(adj, directed=True, indices=s_node, return_predecessors=True)
    target = min(g_nodes, key=lambda v: (dist[v], v))
    if not np.isfinite(dist[target]):
        return math.inf, None
    route = [target]
    while route[-1] != s_node:
        route.append(int(pred[route[-1]]))
    return float(dist[target]), route[::-1]


def _check_options(objective, weight, options):
    """The objective, a weight only with the fewest one, the robust one's margins and aligns."""
    check_option("objective", objective, OBJECTIVES)
    if weight is not None and objective != "fewest":
        raise InvalidInputError(f"weight= goes with objective='fewest', not {objective!r}")
    if objective == "robust":
        check_option("margins", options.get("margins", "lazy"), MARGINS)
        check_option("aligns", options.get("aligns", "medial"), ALIGNS)


def _goals(sg, gname, g):
    """The goal's ``(node, piece, point in the pair's (u, w))``: of the named fingers, else of
    every pair of fingers holding it in either order.
    """
    goals = []
    if gname is not None:
        gpair = tuple(gname)
        k = _locate(sg, gpair, g)
        if k[0] < 0:
            _refuse(sg, "goal", gname, g)
        goals.append((k[0], k[1], np.array(g, float)))
    else:
        for pair in PAIRS:
            for pt in (g, g[::-1]):
                k = _locate(sg, pair, pt)
                if k[0] >= 0:
                    goals.append((k[0], k[1], np.array(pt, float)))
        if not goals:
            _refuse(sg, "goal", None, g)
    return goals


def _steps(sg, route, first, last, objective, options, choice):  # noqa: PLR0913
    """The align and switch steps along ``route`` from ``first`` to ``last`` (each a piece and
    a point); robust switches at their optimal squares, the others where ``choice`` says.
    """
    steps = []
    cur_piece, cur_pt = first
    for a, b in zip(route[:-1], route[1:]):
        (pa, xa), (pb, xb), sw = (
            _robust_switch(sg, a, b, options) if objective == "robust" else
            epsilon_switch(sg, a, b, gap=options.get("epsilon_gap"))
            if objective == "epsilon" else _switch(sg, a, b, choice.get((min(a, b), max(a, b)), 0)))
        steps.append(_align(sg, a, cur_piece, cur_pt, pa, xa))
        steps.append(sw)
        cur_piece, cur_pt = pb, xb
    steps.append(_align(sg, route[-1], cur_piece, cur_pt, *last))
    return steps


# ------------------------------------------------------------- locating
def _locate(sg, pair, pt):
    S = sg.spaces[pair]
    k = int(S.grasps.locate(float(pt[0]), float(pt[1])))
    if k < 0:
        return -1, -1
    return int(S.nodes.piece_node[k]) + S.offset, k


def _why(sg, pair, pt):
    """Why grasp ``pt`` of ``pair`` is not in ``G_fg`` (a phrase), or None."""
    hand, L = sg.hand, sg.perimeter
    f, g = pair
    out = []
    for fin, x in ((f, pt[0]), (g, pt[1])):
        if not hand.reaches(fin, x):
            out.append(f"finger {fin} cannot reach {x:.6g} (it reaches "
                       f"{_arcs(hand.reach_of(fin))})")
    if not hand.separated(pt[0], pt[1]):
        dd = min(abs(pt[0] - pt[1]) % L, L - abs(pt[0] - pt[1]) % L)
        out.append(f"fingers {f} and {g} are {dd:.6g} apart, less than the minimum separation "
                   f"{hand.min_separation:.6g}")
    return "; ".join(out) or None


def _arcs(arcs):
    if not len(arcs):
        return "nothing"
    return ", ".join(f"[{a:.6g}, {b:.6g}]" for a, b in arcs)


def _refuse(sg, what, named, pt):
    if sg.grasps.locate(float(pt[0]), float(pt[1])) < 0:
        raise NotForceClosure(f"the {what} grasp ({pt[0]!r}, {pt[1]!r}) is not strictly force closure "
                              f"at half-angle {sg.half_angle_deg:g} deg")
    if named is not None:
        pair = tuple(named)
        why = _why(sg, pair, pt) or "it lies on the boundary of the hand's grasp set"
        raise NoRegraspSequence(f"the {what} {_fmt(named)} cannot be held by this hand: {why}")
    reasons = []
    for pair in PAIRS:
        for p in (pt, pt[::-1]):
            reasons.append(f"fingers {pair[0]} at {p[0]:.6g}, {pair[1]} at {p[1]:.6g}: "
                           f"{_why(sg, pair, p) or 'on the boundary'}")
    raise NoRegraspSequence(f"the {what} ({pt[0]:.6g}, {pt[1]:.6g}) is force closure but no two "
                            "fingers of this hand can hold it: " + "; ".join(reasons))


def _fmt(named):
    return "{" + ", ".join(f"finger {f} at {x:.6g}" for f, x in named.items()) + "}"


def _unreachable(sg, sname, s, gname, g, weighted):
    hand = sg.hand
    if weighted:
        raise NoRegraspSequence(f"the weight forbids every route from the start {_fmt(sname)} to "
                                "the goal")
    start = dict(sname)
    goal = g if gname is None else dict(gname)
    L = sg.perimeter
    variants = []
    reach = {f: [tuple(a) for a in hand.reach_of(f)] for f in FINGERS}
    if hand.min_separation > 0:
        variants.append(("the reach alone (no separation)", Hand(reach, perimeter=L)))
    if not all(hand.reach_fraction(f) == 1.0 for f in FINGERS):
        variants.append((f"the separation alone (every finger reaching everywhere, d = "
                         f"{hand.min_separation:.6g})",
                         Hand(min_separation=hand.min_separation, perimeter=L)))
    variants.append(("free fingers", Hand.free(perimeter=L)))
    solvable = []
    for name, h in variants:
        other = switching_graph(sg.polygon, sg.half_angle_deg, hand=h,
                                     tolerance=sg.grasps.tolerance)
        try:
            plan_labelled(other, start, goal, explain=False)
        except (NoRegraspSequence, NotForceClosure):
            continue
        solvable.append(name)
    comp_s = sg.component_of(_locate(sg, tuple(sname), s)[0])
    head = (f"no regrasp sequence: the start {_fmt(sname)} lies in component {comp_s} of the "
            f"hand's switching graph and no goal node is in it")
    if not solvable:
        raise NoRegraspSequence(head + "; even free fingers cannot make this regrasp")
    if "free fingers" in solvable and len(solvable) == 1:
        cut = "reach and separation together cut the way" if len(variants) == 3 else (
            "the reach cuts the way" if hand.min_separation == 0 else "the separation cuts the way")
    elif solvable[0].startswith("the reach alone"):
        cut = (f"the minimum separation d = {hand.min_separation:.6g} cuts the way (with the reach "
               "alone a plan exists)")
    else:
        cut = "the fingers' reach cuts the way (with the separation alone a plan exists)"
    raise NoRegraspSequence(head + "; " + cut)


# --------------------------------------------------------------- switches
def adjacency(sg, weight):
    """The labelled graph's edges as a sparse matrix: 1 per edge, or ``weight``'s costs."""
    key = ("adjacency", None if weight is None else (weight if isinstance(weight, str) else id(weight)))
    cache = sg.cache("align")
    if weight is None and key in cache:
        return cache[key]
    n = sg.num_nodes
    if weight is None:
        costs = {key: 1.0 for a, b in sg.graph.edges() for key in ((a, b), (b, a))}
    else:   # zero costs would vanish from a sparse matrix: a tiny positive stands in
        costs = {k: max(c, np.finfo(float).tiny) for k, c in edge_costs(sg.graph, weight).items()}
    m = edge_matrix(n, costs)
    if weight is None:
        cache[key] = m
    return m


def _oriented(c, other, ax):
    return np.array([c, other] if ax == 0 else [other, c], float)


def _switch(sg, a, b, pick=0):
    """The switch from node a to node b: (piece, point) in a, (piece, point) in b, the step;
    at the witness, or (``pick`` ≥ 1) at the edge's ``pick``-th clear alternative.
    """
    lo, hi = min(a, b), max(a, b)
    c, x, y, pl, ph = witness(sg, lo, hi) if pick == 0 else clear_witnesses(sg, lo, hi)[pick - 1]
    d = sg.graph.edges[lo, hi]
    f = d["keep"]
    (p1, ax1), (p2, ax2) = kept_axes(f)
    pt_lo, pt_hi = _oriented(c, x, ax1), _oriented(c, y, ax2)
    other_lo = [q for q in p1 if q != f][0]
    other_hi = [q for q in p2 if q != f][0]
    if a == lo:
        release, place, at = other_lo, other_hi, y
        ends = (pl, pt_lo), (ph, pt_hi)
    else:
        release, place, at = other_hi, other_lo, x
        ends = (ph, pt_hi), (pl, pt_lo)
    step = {"kind": "switch", "keep": int(f), "release": int(release), "place": int(place),
            "at": float(np.mod(at, sg.perimeter)), "margin": None, "squares": None}
    return ends[0], ends[1], step


# ------------------------------------------------------------ robust plans
def _memo_of(sg, options):
    """The margins memo of the query ``options`` (method, solver and solver options)."""
    opts = {k: v for k, v in options.items()
            if k not in ("margins", "aligns", "method", "solver", "cache", "jobs", "progress",
                         "epsilon_gap")}
    return margin_memo(sg, options.get("method", "lp"), options.get("solver", DEFAULT_SOLVER), opts)


def _robust_adjacency(sg, s_node, g_nodes, options, excluded=()):
    """The widest bottleneck over the hand's graph with lazy (or batch) exact margins, and
    the adjacency of the edges whose margin reaches it (for the fewest-switch route).
    """
    opts = dict(options)
    margins = opts.pop("margins", "lazy")
    opts.pop("aligns", None), opts.pop("epsilon_gap", None)
    method = opts.pop("method", "lp")
    solver = opts.pop("solver", DEFAULT_SOLVER)
    cache, jobs, progress = opts.pop("cache", None), opts.pop("jobs", 1), opts.pop("progress", False)
    mem = margin_memo(sg, method, solver, opts)
    before = len(mem)
    tol = sg.grasps.tolerance.length(sg.perimeter)
    every, by_node = labelled_recs(sg)
    recs = every
    if excluded:          # excluded switches drop out of the widest path
        recs = [r for r in recs if (min(r[:2]), max(r[:2])) not in excluded]
        by_node = {}
        for rec in recs:
            by_node.setdefault(rec[0], []).append((rec[1], rec))
            by_node.setdefault(rec[1], []).append((rec[0], rec))
    solve, bar = margin_solver(sg, recs, method=method, solver=solver, cache=cache, jobs=jobs,
                               progress=progress, **opts)    # one bar for the whole query

    stats = {"margins": margins}
    n = sg.num_nodes
    try:
        if margins == "batch":
            solve(recs)
        ub = labelled_upper_bounds(sg, every)      # cached for every edge
        B = _bottleneck(by_node.get, [s_node], g_nodes, recs, ub, mem, solve)
        if B is None:       # not joined: the caller explains why
            return csr_matrix((n, n)), stats
        solve(sorted((r for r in recs if ub[r] >= B - tol and r not in mem), key=lambda r: -ub[r]))
    finally:
        if bar is not None:
            bar.close()
    use = [r for r in recs if ub[r] >= B - tol and _value(mem[r]) >= B - tol]
    stats.update(bottleneck=None if math.inf == B else float(B),
                 margins_computed=len(mem) - before, margins_cached=len(mem))
    return edge_matrix(n, {k: 1.0 for a, b, _ in use for k in ((a, b), (b, a))}), stats


def _robust_switch(sg, a, b, options):
    """The switch from node a to node b at the optimal squares' centres (the witness where
    the edge has no square of positive size).
    """
    rec = (a, b, sg.edge_axes(a, b)[0]) if sg.graph.has_edge(a, b) else None
    mem = _memo_of(sg, options)
    res = mem.get(rec) or mem.get((b, a, sg.edge_axes(b, a)[0]))
    if res is None or not _value(res) > 0:
        return _switch(sg, a, b)
    ca, cb = (res.center_a, res.center_b) if res.a == a else (res.center_b, res.center_a)
    k = int(sg.graph.edges[a, b]["keep"])
    pa, pb = tuple(sg.graph.nodes[a]["pair"]), tuple(sg.graph.nodes[b]["pair"])
    ia, ib = pa.index(k), pb.index(k)
    c, x, y, t = float(res.kept), float(ca[1 - ia]), float(cb[1 - ib]), float(res.value)
    ends = []
    for v, pair, pt in ((a, pa, ca), (b, pb, cb)):
        node, piece = _locate(sg, pair, pt)
        if node != v:  # pragma: no cover - certified squares are centred in their nodes
            raise NoRegraspSequence(f"the optimal switch square of node {v} is not centred in it")
        ends.append((piece, np.asarray(pt, float)))
    L = sg.perimeter
    step = {"kind": "switch", "keep": k, "release": int(pa[1 - ia]), "place": int(pb[1 - ib]),
            "at": float(np.mod(y, L)), "margin": t,
            "squares": [[float(np.mod(c, L)), float(np.mod(x, L)), t],
                        [float(np.mod(c, L)), float(np.mod(y, L)), t]]}
    return ends[0], ends[1], step


# ----------------------------------------------------------------- aligns
def _piece_graph(sg, S):
    """Centres, gates and the piece graph of one pair space (cached)."""
    cache = sg.cache("align")
    if S.pair in cache:
        return cache[S.pair]
    G, N = S.grasps, S.nodes
    L = sg.perimeter
    eps = G.tolerance.length(L)
    P = G.num_pieces
    centre = np.nanmean(G.vertices, axis=1) if P else np.zeros((0, 2))
    pt = N.portals
    a, b = pt[:, 0].astype(np.int64), pt[:, 1].astype(np.int64)
    axis = pt[:, 2].astype(np.int64)
    mid = 0.5 * (pt[:, 4] + pt[:, 5])
    gate_a = np.where(axis[:, None] == 0, np.stack([pt[:, 3], mid], 1), np.stack([mid, pt[:, 3]], 1))
    gate_b = gate_a.copy()
    seam = pt[:, 3] >= L - eps
    gate_b[seam, axis[seam]] -= L
    wab = np.abs(gate_a - centre[a]).sum(1) + np.abs(gate_b - centre[b]).sum(1)
    # one portal per ordered piece pair: the cheapest
    rows, cols = np.r_[a, b], np.r_[b, a]
    w = np.r_[wab, wab]
    pid = np.r_[np.arange(len(a)), np.arange(len(a))]
    order = np.lexsort((w, cols, rows))
    rows, cols, w, pid = rows[order], cols[order], w[order], pid[order]
    first = np.r_[True, (rows[1:] != rows[:-1]) | (cols[1:] != cols[:-1])] if len(rows) else \
        np.zeros(0, bool)
    rows, cols, w, pid = rows[first], cols[first], w[first], pid[first]
    m = csr_matrix((np.maximum(w, np.finfo(float).tiny), (rows, cols)), shape=(P, P))
    which = {(int(r), int(c)): int(p) for r, c, p in zip(rows, cols, pid)}
    out = cache[S.pair] = {"centre": centre, "gate_a": gate_a, "gate_b": gate_b, "a": a,
                           "matrix": m, "which": which}
    return out


def _align(sg, node, k0, p0, k1, p1):
    """The align step of ``node`` from point p0 (piece k0) to p1 (piece k1)."""
    S = sg.space_of(node)
    G = S.grasps
    L = sg.perimeter
    pg = _piece_graph(sg, S)
    C = pg["centre"]
    if k0 == k1:
        chain = [k0]
    else:
        _d, pred = dijkstra(pg["matrix"], directed=True, indices=k0, return_predecessors=True)
        chain = [k1]
        while chain[-1] != k0:
            nxt = int(pred[chain[-1]])
            if nxt < 0:  # pragma: no cover - one node is one connected piece graph
                raise NoRegraspSequence(f"no align path inside node {node}")
            chain.append(nxt)
        chain.reverse()
    start = G.lift(np.array([k0]), np.asarray(p0, float)[None, :])[0]
    shift = np.zeros(2)
    pts = [start, C[k0].copy()]
    for p, q in zip(chain[:-1], chain[1:]):
        e = pg["which"][(p, q)]
        if pg["a"][e] == p:
            pts.append(pg["gate_a"][e] + shift)
            shift = shift + pg["gate_a"][e] - pg["gate_b"][e]
        else:
            pts.append(pg["gate_b"][e] + shift)
            shift = shift + pg["gate_b"][e] - pg["gate_a"][e]
        pts.append(C[q] + shift)
    end = G.lift(np.array([k1]), np.asarray(p1, float)[None, :])[0]
    pts.append(end + shift)
    path = np.asarray(pts, float)
    keep = np.r_[True, np.any(np.abs(np.diff(path, axis=0)) > 0, axis=1)]
    path = path[keep]
    path = path - L * np.floor(path[0] / L)
    return {"kind": "align", "fingers": [int(x) for x in S.pair], "path": path.tolist()}
