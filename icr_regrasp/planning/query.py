"""Regrasp queries: :func:`plan_regrasp` and :func:`example_query`.

A plan moves a three-fingered hand from a start grasp to a goal grasp with
two primitives (DESIGN.md, "Plans"): *finger aligning* (the two grasping
fingers slide inside one node) and *finger switching* (along a switching
edge, the free finger is placed so that it grasps with the kept finger, then
the other finger is released).

How a query is answered (``objective="fewest"``):

1. Breadth-first search over the switching graph from the start's two nodes
   (the grasp ``(u, w)`` and its mirror ``(w, u)``) and from the goal's two
   nodes gives the fewest switches ``D`` and the nodes on some shortest route.
2. The candidate routes: align paths run through piece centres and portal
   gates, switches happen at sampled points of each overlap arc (25 shared
   coordinates ``c`` per arc, each with the best-clearance grasp on its line
   in both nodes) (:mod:`.routes`).
3. Dijkstra (scipy) over these points, restricted to the breadth-first
   layers, minimises the total finger travel (sum of ``|Δu| + |Δw|`` along
   the align paths) among the candidate routes with ``D`` switches; each
   align path is then pulled tight (straight where the segment stays inside
   the node), which only shortens it.

The travel is the least over these candidate routes, not over every motion
of the hand: a plan of another objective with as many switches can travel
less when its switch points (the robust objective's optimal squares) happen
to lie closer to the fingers' way.

``objective="robust"`` first maximises the smallest switch margin (widest
path over the switching graph with the exact margins of
:mod:`icr_regrasp.margins`, :mod:`.robust`), then the switches and the
travel as above, with the switches placed at their optimal squares; each
align step is then re-routed along the node's L∞ medial axis
(:func:`icr_regrasp.max_clearance_path`) whenever that keeps more clearance,
which makes it a maximum-clearance path.

All per-graph data is built on the first query and kept in the graph's cache.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..core.errors import InvalidInputError, NoRegraspSequence, NotForceClosure, check_option
from ..core.options import ALIGNS, MARGINS
from ..core.tolerance import EPSILON_GAP
from ..graph.build import is_switching_graph
from ..io.plan import OBJECTIVES, Plan, same_grasp
from ..margins import DEFAULT_SOLVER
from ..medial.clearance import max_clearance_path
from .labelled import parse_fingers, plan_labelled
from .quality import check_gap, epsilon_switches, switch_epsilons
from .robust import robust_switches
from .routes import routes
from .tighten import snap_switches
from .weights import edge_costs

__all__ = ["plan_regrasp", "switch_epsilons", "MARGINS", "ALIGNS"]


def plan_regrasp(sg, start, goal, *, objective="fewest",  # noqa: PLR0913  # keyword-only options
                 weight=None, margins="lazy", aligns="medial", method="lp", solver=DEFAULT_SOLVER,
                 epsilon_gap=EPSILON_GAP, **solver_opts) -> Plan:
    """Plan a regrasp from ``start`` to ``goal`` on a switching graph.

    Parameters
    ----------
    sg : switching graph
        Free or with a hand (``switching_graph(..., hand=)``): then fingers are labelled,
        and reach and separation hold along the whole plan
        (:mod:`icr_regrasp.planning.labelled`).
    start : (float, float) or dict
        ``(u, w)``: finger 1 at arc length ``u``, finger 2 at ``w``, finger 3
        free; with a hand also ``{f: u, g: w}`` naming the two fingers.
    goal : (float, float) or dict
        The goal grasp; reached with either finger on either position (with
        a hand: any two fingers), or with a hand ``{f: u, g: w}`` naming them.
    objective : {"fewest", "robust", "epsilon"}
        ``"fewest"``: fewest switches, then least travel over the candidate
        routes (module docstring: centres, gates and sampled switch points,
        align paths pulled tight).  ``"robust"``: the largest smallest switch
        margin, then fewest switches, then least travel.  ``"epsilon"``: the
        largest smallest Ferrari–Canny ε of a switch grasp, certified to within
        ``stats["epsilon_gap"]`` (``epsilon_bottleneck``, the plan's, and
        ``epsilon_upper_bound``, no plan's is larger;
        :mod:`icr_regrasp.planning.quality`), then fewest switches, then least
        travel; ``stats["epsilon_switches"]`` holds each switch's ε.  A start equal to the
        goal (either order) gives a plan without steps.
    weight : str or callable, optional
        ``"fewest"`` only, networkx-style: the cost of a switch along a
        switching edge is the edge attribute of that name (1 where missing),
        or ``weight(a, b, data)``; a callable returning ``None`` forbids the
        edge.  The plan then minimises the total cost instead of the count
        (ties by travel).  Costs must be non-negative.
    margins : {"lazy", "batch"}
        Robust objective only: compute the exact margins lazily for the edges
        the widest-path search reaches (upper bounds skip hopeless edges), or
        for all switching edges at once with :func:`icr_regrasp.switch_margins`
        (and every node's L∞ Voronoi diagram, which the robust align paths use).
    aligns : {"medial", "graph"}
        Robust objective only: ``"medial"`` re-routes each align step along
        the node's L∞ medial axis (:func:`icr_regrasp.max_clearance_path`)
        where that keeps more clearance — a maximum-clearance path;
        ``"graph"`` keeps the faster route through piece centres and portal
        gates (about 4 ms instead of about 9 ms per query on blob-300).
    epsilon_gap : float, default :data:`~icr_regrasp.core.tolerance.EPSILON_GAP`
        Epsilon objective only: the gap ``δ`` (absolute, in ε) to which each
        switching edge's best switch ε is certified; the plan's bottleneck is
        then within ``stats["epsilon_gap"]`` (at most about δ) of the optimum.
    method, solver, **solver_opts
        Passed to :func:`icr_regrasp.optimal_switch` (robust objective).

    Returns
    -------
    Plan

    Raises
    ------
    NotForceClosure
        If the start or the goal is not strictly force closure.
    NoRegraspSequence
        If start and goal lie in different components of the switching graph.
    InvalidInputError
        For a malformed grasp or an unknown objective.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> plan = plan_regrasp(sg, (1.0, 4.0), (1.2, 3.8))
    >>> plan.num_switches, [s["kind"] for s in plan.steps]
    (0, ['align'])
    >>> plan.shape["vertices"]       # the shape it is for (Plan.check_shape)
    4
    """
    _check_graph(sg)
    plan = _plan(sg, start, goal, objective, weight,
                 dict(margins=margins, aligns=aligns, method=method, solver=solver,
                      epsilon_gap=epsilon_gap, **solver_opts))
    plan.shape = dict(sg.polygon.fingerprint)
    return plan


def _plan(sg, start, goal, objective, weight, options):
    """:func:`plan_regrasp` once the graph is checked: the plan, without its shape."""
    t0 = time.perf_counter()
    margins, aligns = options["margins"], options["aligns"]
    method, solver = options["method"], options["solver"]
    solver_opts = {k: v for k, v in options.items()
                   if k not in ("margins", "aligns", "method", "solver", "epsilon_gap")}
    check_option("objective", objective, OBJECTIVES)
    check_gap(options["epsilon_gap"])
    if sg.hand is not None:
        return _hand_plan(sg, start, goal, objective, weight, options)
    check_option("margins", margins, MARGINS)
    check_option("aligns", aligns, ALIGNS)
    if weight is not None and objective != "fewest":
        raise InvalidInputError(f"weight= goes with objective='fewest', not {objective!r}")
    s = _grasp_arg(start, "start")
    g = _grasp_arg(goal, "goal")
    R = routes(sg)
    L = sg.perimeter
    sp, gp = _pieces_of(sg, s, g)
    pn = sg.nodes.piece_node
    s_nodes, g_nodes = [int(pn[k]) for k in sp], [int(pn[k]) for k in gp]
    stats = {"objective": objective}
    if same_grasp(s, g, L, tolerance=sg.grasps.tolerance):     # already there: no steps
        stats.update(num_switches=0, seconds=time.perf_counter() - t0)
        return Plan(float(L), float(sg.half_angle_deg), objective, {"1": s[0], "2": s[1]},
                    {"u": g[0], "w": g[1]}, None, [], stats)
    if objective == "fewest":
        edge_ok = sw = None       # the candidate switch points come with the least travel
    elif objective == "epsilon":
        sw, edge_ok, rstats = epsilon_switches(sg, R, s_nodes, g_nodes,
                                               gap=options["epsilon_gap"])
        stats.update(rstats)
    else:
        sw, edge_ok, rstats = robust_switches(sg, R, s_nodes, g_nodes, margins=margins,
                                               method=method, solver=solver, **solver_opts)
        stats.update(rstats)
    costs = None
    if weight is not None:
        costs = edge_costs(sg.graph, weight)
        edge_ok = set(costs)
    d_s, d_g = R.layers(s_nodes, g_nodes, edge_ok, costs)
    D = float(np.min(d_s[g_nodes]))
    if not np.isfinite(D):
        _no_sequence(sg, s, g, s_nodes, g_nodes, weighted=costs is not None)
    lifted = sg.grasps.lift(np.array(sp + gp), np.array([s, s[::-1], g, g[::-1]], float))
    starts = [(sp[0], (1, 2), lifted[0]), (sp[1], (2, 1), lifted[1])]
    goals = [(gp[0], lifted[2]), (gp[1], lifted[3])]
    if objective == "fewest":
        steps = _least_travel(R, d_s, d_g, D, starts, goals, costs)
    else:
        chain = R.shortest(d_s, d_g, D, sw, starts, goals, costs)
        steps = R.steps(chain, sw, starts, goals, robust=objective == "robust")
    if objective == "epsilon":
        stats["epsilon_switches"] = switch_epsilons(sg, steps)
    rob = None
    if objective == "robust":
        if aligns == "medial":
            steps = _medial_aligns(sg, steps)
        ms = [st["margin"] for st in steps if st["kind"] == "switch"]
        rob = float(min(ms)) if ms else None
    stats.update(num_switches=sum(st["kind"] == "switch" for st in steps),
                 seconds=time.perf_counter() - t0)
    if costs is not None:
        stats["cost"] = D
    return Plan(float(L), float(sg.half_angle_deg), objective, {"1": s[0], "2": s[1]},
                {"u": g[0], "w": g[1]}, rob, steps, stats)


def _check_graph(sg):
    if not is_switching_graph(sg):
        hint = (" (build it with icr_regrasp.switching_graph(polygon, half_angle_deg))"
                if hasattr(sg, "vertices") else "")
        raise InvalidInputError(f"sg must be a SwitchingGraph, got {type(sg).__name__}{hint}")


def _hand_plan(sg, start, goal, objective, weight, options):
    """The plan on a graph with a hand (:func:`~.labelled.plan_labelled`)."""
    if sg.hand.is_free and weight is None:
        # a free hand is the unconstrained case: a query from fingers 1 and 2 to an
        # unnamed goal is the free graph's plan exactly, recorded with the hand
        sname, s = parse_fingers(start, "start", named_only=True)
        gname, g = parse_fingers(goal, "goal")
        if tuple(sname) == (1, 2) and gname is None:
            plan = plan_regrasp(sg.free_graph(), s, g, objective=objective, **options)
            plan.hand = sg.hand.to_dict()
            return plan
    return plan_labelled(sg, start, goal, objective=objective, weight=weight, **options)


def _pieces_of(sg, s, g):
    """The pieces holding the start ``(u, w)`` and ``(w, u)`` and the goal's two orders."""
    found = sg.grasps.locate([s[0], s[1], g[0], g[1]], [s[1], s[0], g[1], g[0]])
    sp, gp = [int(k) for k in found[:2]], [int(k) for k in found[2:]]
    if sp[0] < 0:
        raise NotForceClosure(f"the start grasp (u, w) = ({s[0]!r}, {s[1]!r}) is not strictly "
                              f"force closure at half-angle {sg.half_angle_deg:g} deg")
    if gp[0] < 0:
        raise NotForceClosure(f"the goal grasp (u, w) = ({g[0]!r}, {g[1]!r}) is not strictly "
                              f"force closure at half-angle {sg.half_angle_deg:g} deg")
    return sp, gp


def _no_sequence(sg, s, g, s_nodes, g_nodes, *, weighted):
    """Raise :class:`NoRegraspSequence`: the components of the start and the goal, or the weight."""
    cs = sorted({sg.component_of(v) for v in s_nodes})
    cg = sorted({sg.component_of(v) for v in g_nodes})
    if weighted and set(cs) & set(cg):
        raise NoRegraspSequence(
            f"the start ({s[0]:.6g}, {s[1]:.6g}) and the goal ({g[0]:.6g}, {g[1]:.6g}) are "
            "in one component, but the weight forbids every route between them")
    raise NoRegraspSequence(
        f"the start ({s[0]:.6g}, {s[1]:.6g}) lies in node(s) {sorted(set(s_nodes))} of "
        f"component(s) {cs} and the goal ({g[0]:.6g}, {g[1]:.6g}) in node(s) "
        f"{sorted(set(g_nodes))} of component(s) {cg} of the switching graph")


def _least_travel(R, d_s, d_g, D, starts, goals, costs):
    """The fewest objective's steps: the least travel over the planner's candidate routes.

    Dijkstra over the point graph (piece centres, portal gates and the
    candidate switch points of :meth:`.routes.Routes.switch_points`, every
    sampled point of each overlap arc with a grasp on both sides), restricted
    to the shortest-route layers, gives the route of least travel; its align
    paths are then pulled tight inside their node
    (:func:`.tighten.shortcut`), which never adds travel, and each
    switch is moved along its overlap where that saves travel
    (:func:`.tighten.snap_switches`); an align step that no longer
    moves the fingers keeps its one point (steps still alternate).
    """
    sw = R.switch_points(candidates=True)
    chain = R.shortest(d_s, d_g, D, sw, starts, goals, costs)
    steps = snap_switches(R, R.steps(chain, sw, starts, goals, robust=False, shortcut=True))
    for k, st in enumerate(steps):   # an align step that no longer moves keeps one point
        if st["kind"] == "align" and len(st["path"]) > 1 and \
                float(np.abs(np.diff(np.asarray(st["path"], float), axis=0)).sum()) <= R.eps:
            steps[k] = dict(st, path=st["path"][:1])
    return steps


def _medial_aligns(sg, steps):
    """Re-route each align step along the L∞ medial axis where that keeps more clearance.

    :func:`icr_regrasp.medial.clearance.max_clearance_path` retracts both ends onto
    the node's Voronoi diagram and takes the widest path there; its exact
    clearance is compared with the step's and the better path is kept.
    """
    tol = sg.grasps.tolerance.length(sg.perimeter)
    firsts = [st["path"][0] for st in steps if st["kind"] == "align"]
    nodes = iter(sg.nodes_at(*np.asarray(firsts, float).T).tolist() if firsts else [])
    out = []
    for st in steps:
        node = next(nodes) if st["kind"] == "align" else -1
        if st["kind"] == "align" and len(st["path"]) > 1:
            P = np.asarray(st["path"], float)
            if node >= 0:
                path, clr = max_clearance_path(sg, P[0], P[-1], node=node)
                if path is not None and clr > st["clearance"] + tol:
                    st = dict(st, path=path.tolist(), clearance=float(clr))
        out.append(st)
    return out


def _grasp_arg(x, what):
    bad = InvalidInputError(f"{what} must be a pair of numbers (u, w), got {_shown(x)}")
    if isinstance(x, (str, bytes, dict)) or np.ndim(x) != 1:
        raise bad
    try:
        u, w = x
    except (TypeError, ValueError) as err:
        raise bad from err
    if any(isinstance(c, (bool, np.bool_, str, bytes)) for c in (u, w)):
        raise bad
    try:
        u, w = float(u), float(w)
    except (TypeError, ValueError, OverflowError) as err:
        raise bad from err
    if not (math.isfinite(u) and math.isfinite(w)):
        raise InvalidInputError(f"{what} must be finite, got ({u!r}, {w!r})")
    return (u, w)


def _shown(x) -> str:
    try:
        text = repr(x)
    except ValueError:
        text = type(x).__name__
    return text if len(text) <= 80 else text[:80] + "…"


