"""Regrasp plans: queries over the switching graph and concrete steps.

A plan moves a three-fingered hand from a start grasp to a goal grasp with
two primitives (DESIGN.md, "Plans"): *finger aligning* (the two grasping
fingers slide inside one node) and *finger switching* (along a switching
edge, the free finger is placed so that it grasps with the kept finger, then
the other finger is released).

How a query is answered (``objective="fewest"``):

1. Breadth-first search over the switching graph from the start's two nodes
   (the grasp ``(u, w)`` and its mirror ``(w, u)``) and from the goal's two
   nodes gives the fewest switches ``D`` and the nodes on some shortest route.
2. Every piece has a *centre* (its L∞ Chebyshev centre, the centre of the
   largest axis-aligned square inside the piece), every portal a *gate* (the
   point of largest ICR size among a few on the shared segment), every
   switching edge and axis a *switch point* pair ``(c, w_a)``, ``(c, w_b)``
   (the best clearance over sampled ``c`` in the overlap, away from its ends).
   Align paths run centre → gate → centre … inside the pieces, so each
   straight segment lies in one closed convex piece and joins a point of the
   interior of ``G`` to a piece's interior point: the whole segment is
   strictly force closure.
3. Dijkstra (scipy) over these points, restricted to the breadth-first
   layers, minimises the total finger travel (sum of ``|Δu| + |Δw|`` along
   the align paths) among the routes with ``D`` switches.

``objective="robust"`` first maximises the smallest switch margin (widest
path over the switching graph with the exact margins of
:mod:`icr_regrasp.switch`), then the switches and the travel as above, with
the switches placed at their optimal squares; each align step is then
re-routed along the node's L∞ medial axis (:mod:`icr_regrasp.clearance`)
whenever that keeps more clearance, which makes it a maximum-clearance path.

All per-graph data (centres, gates, switch points, the point graph) is built
on the first query and cached on the :class:`SwitchingGraph`.
"""

from __future__ import annotations

import dataclasses
import heapq
import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .errors import (InvalidInputError, NoRegraspSequence, NotForceClosure,
                     PlanFormatError)

__all__ = ["PLAN_FORMAT", "Plan", "plan_regrasp", "example_query", "path_clearance"]

PLAN_FORMAT = "icr-regrasp-plan/1"
OBJECTIVES = ("fewest", "robust")
_AXES = ("u", "w")
# fractions of an overlap arc tried for the shared coordinate c (never its ends)
_C_FRACTIONS = np.array([0.5, 0.375, 0.625, 0.25, 0.75, 0.125, 0.875])
# fractions of a portal segment tried for its gate
_GATE_FRACTIONS = np.array([0.5, 0.3, 0.7, 0.15, 0.85])


# =================================================================== the plan
@dataclass
class Plan:
    """A regrasp plan in the ``icr-regrasp-plan/1`` format (DESIGN.md, "Plans").

    Attributes
    ----------
    perimeter, half_angle_deg : float
        The object's perimeter ``L`` and the friction-cone half-angle.
    objective : {"fewest", "robust"}
    start : dict
        ``{"1": u, "2": w}``: finger 1 at ``u``, finger 2 at ``w``, finger 3 free.
    goal : dict
        ``{"u": u, "w": w}``: the two grasping fingers end on these positions
        (either finger on either position).
    robustness : float or None
        The smallest switch margin (robust plans with a switch), else ``None``.
    steps : list of dict
        ``{"kind": "align", "fingers": [f, g], "path": [[x_f, x_g], ...],
        "clearance": s}`` or ``{"kind": "switch", "keep": k, "release": r,
        "place": p, "at": x, "margin": t | None, "squares": [[c, x_r, t],
        [c, x, t]] | None}``.
    stats : dict
        Query statistics (not written to JSON).

    Examples
    --------
    >>> p = Plan(6.0, 10.0, "fewest", {"1": 1.0, "2": 4.0}, {"u": 1.5, "w": 3.5}, None,
    ...          [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.5, 3.5]]}])
    >>> p.num_switches, p.travel
    (0, 1.0)
    >>> Plan.from_json(p.to_json()) == p
    True
    """

    perimeter: float
    half_angle_deg: float
    objective: str
    start: dict
    goal: dict
    robustness: float | None
    steps: list
    stats: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def num_switches(self) -> int:
        """Number of finger switches."""
        return sum(1 for s in self.steps if s["kind"] == "switch")

    @property
    def travel(self) -> float:
        """Total finger travel: ``sum |Δ|`` of both fingers along every align path."""
        tot = 0.0
        for s in self.steps:
            if s["kind"] == "align" and len(s["path"]) > 1:
                tot += float(np.abs(np.diff(np.asarray(s["path"], float), axis=0)).sum())
        return tot

    def to_dict(self) -> dict:
        """The JSON-ready plan (exactly the DESIGN.md fields, plus step extras)."""
        return {"format": PLAN_FORMAT, "perimeter": float(self.perimeter),
                "half_angle_deg": float(self.half_angle_deg), "objective": self.objective,
                "start": {k: float(v) for k, v in self.start.items()},
                "goal": {k: float(v) for k, v in self.goal.items()},
                "robustness": None if self.robustness is None else float(self.robustness),
                "steps": [dict(s) for s in self.steps]}

    def to_json(self, *, indent=1) -> str:
        """The plan as JSON text."""
        return json.dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_dict(cls, data) -> "Plan":
        """Read and validate a plan dict.

        Raises
        ------
        PlanFormatError
            If a field is missing or malformed; the message names the field.
        """
        return _parse_plan(data)

    @classmethod
    def from_json(cls, text) -> "Plan":
        """Read and validate a plan from JSON text (see :meth:`from_dict`).

        Examples
        --------
        >>> Plan.from_json('{"format": "icr-regrasp-plan/2"}')
        Traceback (most recent call last):
        ...
        icr_regrasp.errors.PlanFormatError: format: expected 'icr-regrasp-plan/1', got 'icr-regrasp-plan/2'
        """
        try:
            data = json.loads(text)
        except (json.JSONDecodeError, TypeError) as err:
            raise PlanFormatError(f"not valid JSON: {err}") from err
        except RecursionError as err:
            raise PlanFormatError("not valid JSON: nested too deeply") from err
        return _parse_plan(data)

    def describe(self, polygon) -> str:
        """A numbered list a person can follow (contacts as edge + fraction and x, y)."""
        def where(x):
            e, f, px, py = polygon.contact(x)
            return f"edge {e} at {f:.3f} (x={px:.4g}, y={py:.4g})"

        L = self.perimeter
        head = (f"plan ({self.objective}): {self.num_switches} switch(es), travel {self.travel:.4g}"
                + ("" if self.robustness is None else f", robustness {self.robustness:.4g}")
                + f"; perimeter {L:.6g}, half-angle {self.half_angle_deg:g} deg")
        lines = [head, f"start: finger 1 on {where(self.start['1'])}, finger 2 on "
                       f"{where(self.start['2'])}, finger 3 free"]
        for k, s in enumerate(self.steps, 1):
            if s["kind"] == "align":
                f, g = s["fingers"]
                (a0, b0), (a1, b1) = s["path"][0], s["path"][-1]
                clr = s.get("clearance")
                extra = "" if clr is None else f", clearance {clr:.3g}"
                lines.append(
                    f"{k:>3}. align fingers {f} and {g} ({len(s['path'])} path points{extra}):\n"
                    f"       finger {f} slides from {where(a0)} to {where(a1)}\n"
                    f"       finger {g} slides from {where(b0)} to {where(b1)}")
            else:
                m = s.get("margin")
                extra = "" if m is None else f" (margin {m:.3g})"
                lines.append(
                    f"{k:>3}. switch{extra}: keep finger {s['keep']}, place finger {s['place']} on "
                    f"{where(s['at'])}, then release finger {s['release']}")
        lines.append(f"goal reached: grasp at arc lengths {self.goal['u']:.6g} and {self.goal['w']:.6g}")
        return "\n".join(lines)


# ================================================================ the query
def plan_regrasp(sg, start, goal, *, objective="fewest", weight=None, margins="lazy",
                 aligns="medial", method="lp", solver="CLARABEL", **solver_opts) -> Plan:
    """Plan a regrasp from ``start`` to ``goal`` on a switching graph.

    Parameters
    ----------
    sg : SwitchingGraph
    start : (float, float)
        ``(u, w)``: finger 1 at arc length ``u``, finger 2 at ``w``, finger 3 free.
    goal : (float, float)
        The goal grasp; reached with either finger on either position.
    objective : {"fewest", "robust"}
        ``"fewest"``: fewest switches, then least travel.  ``"robust"``: the
        largest smallest switch margin, then fewest switches, then least travel.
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
    """
    t0 = time.perf_counter()
    if objective not in OBJECTIVES:
        raise InvalidInputError(f"objective must be one of {list(OBJECTIVES)}, got {objective!r}")
    if margins not in ("lazy", "batch"):
        raise InvalidInputError(f"margins must be 'lazy' or 'batch', got {margins!r}")
    if aligns not in ("medial", "graph"):
        raise InvalidInputError(f"aligns must be 'medial' or 'graph', got {aligns!r}")
    if weight is not None and objective != "fewest":
        raise InvalidInputError(f"weight= goes with objective='fewest', not {objective!r}")
    s = _grasp_arg(start, "start")
    g = _grasp_arg(goal, "goal")
    R = _routes(sg)
    L = sg.perimeter
    found = sg.grasps.locate([s[0], s[1], g[0], g[1]], [s[1], s[0], g[1], g[0]])
    sp, gp = [int(k) for k in found[:2]], [int(k) for k in found[2:]]
    if sp[0] < 0:
        raise NotForceClosure(f"the start grasp (u, w) = ({s[0]!r}, {s[1]!r}) is not strictly "
                              "force closure")
    if gp[0] < 0:
        raise NotForceClosure(f"the goal grasp (u, w) = ({g[0]!r}, {g[1]!r}) is not strictly "
                              "force closure")
    pn = sg.nodes.piece_node
    s_nodes, g_nodes = [int(pn[k]) for k in sp], [int(pn[k]) for k in gp]
    stats = {"objective": objective}
    if objective == "fewest":
        edge_ok = None
        sw = R.switch_points()
    else:
        sw, edge_ok, rstats = _robust_switches(sg, R, s_nodes, g_nodes, margins=margins,
                                               method=method, solver=solver, **solver_opts)
        stats.update(rstats)
    costs = None
    if weight is not None:
        costs = _edge_costs(sg, weight)
        edge_ok = set(costs)
    d_s, d_g = R.layers(s_nodes, g_nodes, edge_ok, costs)
    D = float(np.min(d_s[g_nodes]))
    if not np.isfinite(D):
        cs = sorted({sg.component_of(v) for v in s_nodes})
        cg = sorted({sg.component_of(v) for v in g_nodes})
        if costs is not None and set(cs) & set(cg):
            raise NoRegraspSequence(
                f"the start ({s[0]:.6g}, {s[1]:.6g}) and the goal ({g[0]:.6g}, {g[1]:.6g}) are "
                "in one component, but the weight forbids every route between them")
        raise NoRegraspSequence(
            f"the start ({s[0]:.6g}, {s[1]:.6g}) lies in node(s) {sorted(set(s_nodes))} of "
            f"component(s) {cs} and the goal ({g[0]:.6g}, {g[1]:.6g}) in node(s) "
            f"{sorted(set(g_nodes))} of component(s) {cg} of the switching graph")
    lifted = _lift_many(sg, np.array(sp + gp), np.array([s, s[::-1], g, g[::-1]], float))
    starts = [(sp[0], (1, 2), lifted[0]), (sp[1], (2, 1), lifted[1])]
    goals = [(gp[0], lifted[2]), (gp[1], lifted[3])]
    chain = R.shortest(d_s, d_g, D, sw, starts, goals, costs)
    steps = R.steps(chain, sw, starts, goals, robust=objective == "robust")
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


def _edge_costs(sg, weight):
    """``{(a, b): cost}`` (both orders) from a networkx-style ``weight`` (name or callable)."""
    if callable(weight):
        fn = weight
    elif isinstance(weight, str):
        def fn(a, b, d):
            return d.get(weight, 1)
    else:
        raise InvalidInputError(f"weight must be an edge attribute name or a callable, got {weight!r}")
    out = {}
    for a, b, d in sg.graph.edges(data=True):
        c = fn(a, b, d)
        if c is None:
            continue
        try:
            c = float(c)
        except (TypeError, ValueError) as err:
            raise InvalidInputError(f"weight of edge ({a}, {b}) is not a number: {c!r}") from err
        if not (c >= 0 and np.isfinite(c)):
            raise InvalidInputError(f"weight of edge ({a}, {b}) must be finite and >= 0, got {c!r}")
        out[(a, b)] = out[(b, a)] = c
    return out


def _medial_aligns(sg, steps):
    """Re-route each align step along the L∞ medial axis where that keeps more clearance.

    :func:`icr_regrasp.clearance.max_clearance_path` retracts both ends onto
    the node's Voronoi diagram and takes the widest path there; its exact
    clearance is compared with the step's and the better path is kept.
    """
    from .clearance import max_clearance_path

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


def example_query(sg, *, min_switches=2):
    """A start and a goal in one component needing at least ``min_switches`` switches.

    Picks the component with the longest breadth-first distance, a node at
    each end, and the best-clearance piece centre of each node; returns
    ``(start, goal)`` or ``None`` if no pair is that far apart.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> s, g = example_query(sg)
    >>> plan_regrasp(sg, s, g).num_switches >= 2
    True
    """
    from scipy.sparse.csgraph import shortest_path

    R = _routes(sg)
    if sg.num_nodes == 0:
        return None
    dist = shortest_path(R.adj, unweighted=True, directed=False)
    dist[~np.isfinite(dist)] = -1
    a = int(np.unravel_index(np.argmax(dist), dist.shape)[0])
    sa = R.best_point(a)
    for x in np.argsort(-dist[a], kind="stable")[:10]:   # the farthest nodes first
        if dist[a, x] < min_switches:
            break
        ga = R.best_point(int(x))
        if plan_regrasp(sg, sa, ga).num_switches >= min_switches:
            return sa, ga
    return None


# ============================================================ cached routes
def _routes(sg) -> "_Routes":
    R = sg.__dict__.get("_planner_routes")
    if R is None:
        R = _Routes(sg)
        sg.__dict__["_planner_routes"] = R
    return R


class _Routes:
    """Per-graph data of the planner: centres, gates, switch points, the point graph."""

    def __init__(self, sg):
        from scipy.sparse import csr_matrix

        t0 = time.perf_counter()
        self.sg = sg
        G, N = sg.grasps, sg.nodes
        L = sg.perimeter
        self.L = L
        self.eps = G.tolerance.length(L)
        P = G.num_pieces
        self.P = P
        self.centre, self.radius = _chebyshev_centres(G)
        pt = N.portals
        self.Q = len(pt)
        self.pa = pt[:, 0].astype(np.int64)
        self.pb = pt[:, 1].astype(np.int64)
        axis = pt[:, 2].astype(np.int64)
        # gates: the best-clearance point among a few on each portal
        other = pt[:, 4:5] + _GATE_FRACTIONS[None, :] * (pt[:, 5:6] - pt[:, 4:5])  # (Q, F)
        line = np.broadcast_to(pt[:, 3:4], other.shape)
        gu = np.where(axis[:, None] == 0, line, other)
        gw = np.where(axis[:, None] == 0, other, line)
        clr = _clearance_by_node(sg, np.repeat(N.piece_node[self.pa], len(_GATE_FRACTIONS)),
                                 np.stack([gu.ravel(), gw.ravel()], 1)).reshape(gu.shape)
        best = np.argmax(clr, axis=1) if self.Q else np.zeros(0, np.int64)
        rows = np.arange(self.Q)
        self.gate_a = np.stack([gu[rows, best], gw[rows, best]], axis=1) if self.Q else np.zeros((0, 2))
        self.gate_clear = clr[rows, best] if self.Q else np.zeros(0)
        seam = pt[:, 3] >= L - self.eps
        self.gate_b = self.gate_a.copy()
        self.gate_b[seam, axis[seam]] -= L
        # the point graph: centres 0..P-1, gates P..P+Q-1 (undirected)
        C = self.centre
        wa = np.abs(self.gate_a - C[self.pa]).sum(1)
        wb = np.abs(self.gate_b - C[self.pb]).sum(1)
        q = P + rows
        self.base_r = np.r_[self.pa, q, self.pb, q]
        self.base_c = np.r_[q, self.pa, q, self.pb]
        self.base_w = np.r_[wa, wa, wb, wb]
        self.vnode = np.r_[N.piece_node, N.piece_node[self.pa]] if P else np.zeros(0, np.int64)
        # node adjacency of the switching graph
        m = sg.num_nodes
        ed = np.array(list(sg.graph.edges()), dtype=np.int64).reshape(-1, 2)
        self.adj = csr_matrix((np.ones(2 * len(ed)), (np.r_[ed[:, 0], ed[:, 1]],
                                                       np.r_[ed[:, 1], ed[:, 0]])), shape=(m, m))
        self._switch = None
        self._nbrs = None
        # exact clearance of the centre-gate segments (same order as base_w)
        nodes_q = N.piece_node[self.pa].astype(np.int64)
        ca = _segment_clearance_by_node(sg, nodes_q, C[self.pa], self.gate_a)
        cb = _segment_clearance_by_node(sg, nodes_q, C[self.pb], self.gate_b)
        self.gate_seg_clear = np.r_[ca, ca, cb, cb]
        self.seconds = {"routes": time.perf_counter() - t0}

    # ------------------------------------------------------------ switches
    def switch_points(self):
        """Best-clearance switch points of every edge and axis (sampled), cached."""
        if self._switch is None:
            t0 = time.perf_counter()
            self._switch = _SwitchTable.from_sampling(self)
            self.seconds["switch_points"] = time.perf_counter() - t0
        return self._switch

    def best_point(self, node):
        """The centre of the node's piece with the largest ICR size there."""
        ks = self.sg.nodes.node_pieces[node]
        c = self.centre[ks]
        s = np.asarray(self.sg.icr(c[:, 0], c[:, 1]))
        k = int(np.argmax(s))
        return (float(np.mod(c[k, 0], self.L)), float(np.mod(c[k, 1], self.L)))

    # ---------------------------------------------------------------- BFS
    def layers(self, s_nodes, g_nodes, edge_ok=None, costs=None):
        """Distances from the start nodes and from the goal nodes.

        Switch counts (breadth first), or with ``costs`` (``{(a, b): cost}``,
        both orders) the least total cost (scipy's Dijkstra).
        """
        if costs is not None:
            from scipy.sparse import coo_matrix
            from scipy.sparse.csgraph import dijkstra

            n = self.sg.num_nodes
            keys = list(costs)
            a = np.array([k[0] for k in keys], np.int64)
            b = np.array([k[1] for k in keys], np.int64)
            # zero costs would vanish from a sparse matrix: a tiny positive stands in
            c = np.maximum(np.array([costs[k] for k in keys], float), np.finfo(float).tiny)
            m = coo_matrix((c, (a, b)), shape=(n, n)).tocsr()
            d_s = dijkstra(m, directed=True, indices=sorted(set(s_nodes)), min_only=True)
            d_g = dijkstra(m.T.tocsr(), directed=True, indices=sorted(set(g_nodes)), min_only=True)
            return d_s, d_g
        if edge_ok is None:
            nbrs = self.nbrs
        else:
            nbrs = [[] for _ in range(self.sg.num_nodes)]
            for a, b in edge_ok:
                nbrs[a].append(b)
                nbrs[b].append(a)
        return _bfs(nbrs, set(s_nodes)), _bfs(nbrs, set(g_nodes))

    @property
    def nbrs(self):
        if self._nbrs is None:
            self._nbrs = [list(self.sg.graph.neighbors(v)) for v in range(self.sg.num_nodes)]
        return self._nbrs

    # ------------------------------------------------------------ Dijkstra
    def _static(self, sw):
        """The point graph for one switch table, as a CSR matrix built once.

        Vertices: piece centres, gates, directed switch vertices (a→b, b→a),
        a source joined to every centre and every centre joined to a sink (those
        weights are infinite until a query sets its start and goal).  Also the
        exact clearance of every static segment, per CSR entry.
        """
        if sw.static is not None:
            return sw.static
        from scipy.sparse import coo_matrix

        P, Q, C = self.P, self.Q, self.centre
        S = len(sw.a)
        V = P + Q + 2 * S
        src, snk = V, V + 1
        vid = P + Q + np.arange(2 * S)
        pa, pb = np.r_[sw.pa, sw.pb], np.r_[sw.pb, sw.pa]
        va, vb = np.r_[sw.va, sw.vb].reshape(-1, 2), np.r_[sw.vb, sw.va].reshape(-1, 2)
        ks = np.arange(P)
        rows = np.r_[self.base_r, pa, vid, np.full(P, src), ks]
        cols = np.r_[self.base_c, vid, pb, ks, np.full(P, snk)]
        w = np.r_[self.base_w, np.abs(va - C[pa]).sum(1), np.abs(vb - C[pb]).sum(1),
                  np.full(2 * P, np.inf)]
        # exact clearance of the static segments
        nodes = self.sg.nodes.piece_node
        sw_p0 = np.r_[C[sw.pa], C[sw.pb]].reshape(-1, 2)
        sw_p1 = np.r_[sw.va, sw.vb].reshape(-1, 2)
        sw_n = nodes[np.r_[sw.pa, sw.pb]].astype(np.int64)
        sclr = _segment_clearance_by_node(self.sg, sw_n, sw_p0, sw_p1)
        sa_, sb_ = sclr[:S], sclr[S:]
        clr = np.r_[self.gate_seg_clear, np.r_[sa_, sb_], np.r_[sb_, sa_], np.full(2 * P, np.inf)]
        m = coo_matrix((np.arange(1, len(rows) + 1, dtype=float), (rows, cols)),
                       shape=(V + 2, V + 2)).tocsr()
        m.sort_indices()
        perm = m.data.astype(np.int64) - 1          # CSR entry -> COO entry
        row_of = np.repeat(np.arange(V + 2), np.diff(m.indptr))
        vnode = np.r_[self.vnode, np.zeros(2 * S + 2, np.int64)]
        st = {"V": V, "indptr": m.indptr, "indices": m.indices, "data": w[perm],
              "clear": clr[perm], "rows": row_of, "cols": m.indices.astype(np.int64),
              "vnode": vnode, "src_pos": m.indptr[src] + np.arange(P),
              "snk_pos": None, "va": va, "vb": vb, "pa": pa, "pb": pb}
        # position of entry (k -> sink) for each centre k: the last entry of row k
        st["snk_pos"] = m.indptr[1:P + 1] - 1
        st["keys"] = row_of * (V + 2) + st["cols"]     # sorted: CSR order
        sw.static = st
        return st

    def shortest(self, d_s, d_g, D, sw, starts, goals, costs=None):
        """Least-travel vertex chain with exactly ``D`` switches (Dijkstra on the layers).

        With ``costs`` the layers are those of the least total switch cost ``D``.
        """
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import dijkstra

        st = self._static(sw)
        P, Q = self.P, self.Q
        V = st["V"]
        sa, sb = np.r_[sw.a, sw.b], np.r_[sw.b, sw.a]
        if costs is None:
            on = np.isfinite(d_s) & np.isfinite(d_g) & (d_s + d_g == D)
            ok_sw = on[sa] & on[sb] & (d_s[sb] == d_s[sa] + 1)
        else:  # real-valued costs: equal up to rounding
            tol = self.sg.grasps.tolerance.rel * max(1.0, abs(D))
            on = np.isfinite(d_s) & np.isfinite(d_g) & (np.abs(d_s + d_g - D) <= tol)
            c = np.array([costs.get((int(x), int(y)), np.inf) for x, y in zip(sa, sb)])
            ok_sw = on[sa] & on[sb] & np.isfinite(c) & (np.abs(d_s[sb] - d_s[sa] - c) <= tol)
        if sw.ok is not None:
            ok_sw &= np.r_[sw.ok, sw.ok]
        allowed = np.r_[on[st["vnode"][:P + Q]], ok_sw, True, True]
        data = st["data"].copy()
        data[~(allowed[st["rows"]] & allowed[st["cols"]])] = np.inf
        for k, _f, v in starts:
            data[st["src_pos"][k]] = np.abs(v - self.centre[k]).sum()
        for k, v in goals:
            data[st["snk_pos"][k]] = np.abs(v - self.centre[k]).sum()
        mat = csr_matrix((data, st["indices"], st["indptr"]), shape=(V + 2, V + 2))
        dist, pred = dijkstra(mat, directed=True, indices=V, return_predecessors=True)
        if not np.isfinite(dist[V + 1]):  # pragma: no cover - BFS said reachable
            raise NoRegraspSequence("no route through the pieces (internal inconsistency)")
        chain = [V + 1]
        while chain[-1] != V:
            chain.append(int(pred[chain[-1]]))
        chain.reverse()
        return chain

    def steps(self, chain, sw, starts, goals, *, robust):
        """Turn a vertex chain into align and switch steps (with their clearances)."""
        st_ = self._static(sw)
        P, Q, L = self.P, self.Q, self.L
        S = len(sw.a)
        first = chain[1]
        k0, fingers, v0 = next((k, f, v) for k, f, v in starts if k == first)
        free = ({1, 2, 3} - set(fingers)).pop()
        fingers = list(fingers)
        steps = []
        cur, shift = k0, np.zeros(2)
        pts = [np.asarray(v0, float), self.centre[cur] + shift]
        ends = [(cur, np.asarray(v0, float), self.centre[cur].copy())]   # segments to measure
        clr = math.inf
        # static clearance of every consecutive pair of the chain (one lookup for all)
        ch = np.asarray(chain[1:], np.int64)
        pos = np.searchsorted(st_["keys"], ch[:-1] * (st_["V"] + 2) + ch[1:])
        pair_clr = st_["clear"][np.minimum(pos, len(st_["keys"]) - 1)].tolist()
        for i, x in enumerate(chain[2:]):
            if x < P + Q + 2 * S:
                clr = min(clr, pair_clr[i])
            if x < P:
                continue
            if x < P + Q:
                q = x - P
                if cur == self.pa[q]:
                    pts.append(self.gate_a[q] + shift)
                    shift = shift + self.gate_a[q] - self.gate_b[q]
                    cur = int(self.pb[q])
                else:
                    pts.append(self.gate_b[q] + shift)
                    shift = shift + self.gate_b[q] - self.gate_a[q]
                    cur = int(self.pa[q])
                pts.append(self.centre[cur] + shift)
                continue
            if x < P + Q + 2 * S:
                s = x - P - Q
                e = s % S
                va, vb, pb = st_["va"][s], st_["vb"][s], int(st_["pb"][s])
                pts.append(va + shift)
                steps.append(self._align(fingers, pts, cur, clr, ends))
                ax = int(sw.axis[e])
                keep, release = (fingers[0], fingers[1]) if ax == 0 else (fingers[1], fingers[0])
                oth = 1 - ax
                stp = {"kind": "switch", "keep": keep, "release": release, "place": free,
                       "at": float(np.mod(vb[oth], L)), "margin": None, "squares": None}
                if robust:
                    t = float(sw.margin[e])
                    c = float(np.mod(va[ax], L))
                    stp["margin"] = t
                    stp["squares"] = [[c, float(np.mod(va[oth], L)), t],
                                      [c, float(np.mod(vb[oth], L)), t]]
                steps.append(stp)
                fingers[oth], free = free, release
                cur, shift = pb, np.zeros(2)
                pts = [np.asarray(vb, float), self.centre[cur].copy()]
                ends, clr = [], math.inf     # the segment (vb, centre) comes with the next pair
                continue
            # the sink
            gv = next(v for k, v in goals if k == cur)
            pts.append(np.asarray(gv, float) + shift)
            ends.append((cur, self.centre[cur].copy(), np.asarray(gv, float)))
        steps.append(self._align(fingers, pts, cur, clr, ends))
        return steps

    def _align(self, fingers, pts, piece, clr, ends):
        """An align step; ``clr`` covers the static segments, ``ends`` are measured now."""
        if ends:
            nodes = np.full(len(ends), int(self.sg.nodes.piece_node[piece]))
            p0 = np.array([e[1] for e in ends])
            p1 = np.array([e[2] for e in ends])
            clr = min(clr, float(_segment_clearance_by_node(self.sg, nodes, p0, p1).min()))
        path = np.asarray(pts, float)
        keep = np.r_[True, np.any(np.abs(np.diff(path, axis=0)) > 0, axis=1)]
        path = path[keep]
        path = path - self.L * np.floor(path[0] / self.L)
        return {"kind": "align", "fingers": [int(fingers[0]), int(fingers[1])],
                "path": path.tolist(), "clearance": float(clr)}


def _bfs(nbrs, sources):
    """Breadth-first hop counts from a set of sources (inf where unreachable)."""
    dist = np.full(len(nbrs), np.inf)
    frontier = list(sources)
    for v in frontier:
        dist[v] = 0
    d = 0
    while frontier:
        d += 1
        nxt = []
        for v in frontier:
            for w in nbrs[v]:
                if dist[w] == np.inf:
                    dist[w] = d
                    nxt.append(w)
        frontier = nxt
    return dist


def _segment_clearance_by_node(sg, nodes, p0, p1):
    """Exact clearance of each segment ``p0[k] p1[k]`` w.r.t. the boundary of ``nodes[k]``."""
    L = sg.perimeter
    out = np.zeros(len(p0))
    if len(p0) == 0:
        return out
    base = np.floor(p0 / L) * L
    p0, p1 = p0 - base, p1 - base
    order = np.argsort(nodes, kind="stable")
    cuts = np.flatnonzero(np.diff(nodes[order])) + 1
    for idx in np.split(order, cuts):
        out[idx] = _node_geom(sg, int(nodes[idx[0]])).segment_clearance(p0[idx], p1[idx])
    return out


@dataclass
class _SwitchTable:
    """One row per switching edge and axis: where the switch happens."""

    a: np.ndarray       # nodes
    b: np.ndarray
    axis: np.ndarray    # 0 = u (kept finger first), 1 = w
    va: np.ndarray      # (S, 2) grasp in node a, in piece pa's cell copy
    vb: np.ndarray
    pa: np.ndarray      # pieces
    pb: np.ndarray
    clearance: np.ndarray
    margin: np.ndarray | None = None
    ok: np.ndarray | None = None
    centre: np.ndarray | None = None
    static: dict | None = None

    @classmethod
    def from_sampling(cls, R):
        sg = R.sg
        L = R.L
        recs = []
        for a, b, d in sg.graph.edges(data=True):
            for ax in d["axes"]:
                recs.append((a, b, _AXES.index(ax), d[f"{ax}_overlap"]))
        S = len(recs)
        if S == 0:
            z = np.zeros(0, np.int64)
            return cls(z, z, z, np.zeros((0, 2)), np.zeros((0, 2)), z, z, np.zeros(0),
                       centre=R.centre)
        # candidate shared coordinates c (away from the overlap ends and the vertices)
        rec_id, cs = [], []
        for r, (_a, _b, _ax, arcs) in enumerate(recs):
            for lo, hi in arcs:
                cs.append(lo + _C_FRACTIONS * (hi - lo))
                rec_id.append(np.full(len(_C_FRACTIONS), r))
        rec_id, cs = np.concatenate(rec_id), np.mod(np.concatenate(cs), L)
        cum = sg.polygon.cumulative
        near_v = np.abs(cs[:, None] - cum[None, :]).min(1) <= R.eps
        A = np.array([r[0] for r in recs])
        B = np.array([r[1] for r in recs])
        AX = np.array([r[2] for r in recs])
        best_a = _best_on_lines(R, A[rec_id], AX[rec_id], cs)
        best_b = _best_on_lines(R, B[rec_id], AX[rec_id], cs)
        score = np.minimum(best_a[0], best_b[0])
        score[near_v] = np.minimum(score[near_v], 0.5 * score[near_v])  # prefer off vertices
        order = np.lexsort((-score, rec_id))
        firsts = order[np.searchsorted(rec_id[order], np.arange(S))]
        va = best_a[1][firsts]
        vb = best_b[1][firsts]
        Gs = sg.grasps
        pa = Gs.locate(va[:, 0], va[:, 1])
        pb = Gs.locate(vb[:, 0], vb[:, 1])
        va = _lift_many(sg, pa, va)
        vb = _lift_many(sg, pb, vb)
        return cls(A, B, AX, va, vb, pa, pb, np.minimum(best_a[0], best_b[0])[firsts],
                   centre=R.centre)


def _best_on_lines(R, nodes, axes, cs):
    """For each (node, axis, c): the best-clearance grasp of the node on the line coord[axis] = c.

    Candidates are the midpoints and quarter points of each piece's interval on
    the line; returns ``(clearance, points (K, 2))`` (clearance 0 if none).
    """
    sg = R.sg
    G = sg.grasps
    K = len(cs)
    out_c = np.zeros(K)
    out_p = np.zeros((K, 2))
    cand_q, cand_pts = [], []
    keys = nodes * 2 + axes
    for key in np.unique(keys):
        sel = np.flatnonzero(keys == key)
        node, ax = int(key // 2), int(key % 2)
        ks = sg.nodes.node_pieces[node]
        lo, hi = _cross_sections(G, ks, ax, cs[sel])           # (n_c, n_p)
        good = hi - lo > R.eps
        ci, pi = np.nonzero(good)
        if len(ci) == 0:
            continue
        fr = np.array([0.5, 0.25, 0.75])
        y = lo[ci, pi][:, None] + fr[None, :] * (hi - lo)[ci, pi][:, None]
        x = np.broadcast_to(cs[sel][ci][:, None], y.shape)
        pts = np.stack([x, y], axis=-1) if ax == 0 else np.stack([y, x], axis=-1)
        cand_q.append(np.repeat(sel[ci], len(fr)))
        cand_pts.append(pts.reshape(-1, 2))
    if not cand_q:
        return out_c, out_p
    q = np.concatenate(cand_q)
    pts = np.concatenate(cand_pts)
    clr = _clearance_by_node(sg, nodes[q], pts)
    node_here = sg.nodes_at(pts[:, 0], pts[:, 1])
    clr = np.where(node_here == nodes[q], clr, 0.0)
    order = np.lexsort((-clr, q))
    qs = q[order]
    head = np.r_[True, qs[1:] != qs[:-1]]
    idx = order[head]
    out_c[q[idx]] = clr[idx]
    out_p[q[idx]] = pts[idx]
    return out_c, out_p


def _cross_sections(G, pieces, axis, cs):
    """Interval ``[lo, hi]`` of each piece on the line ``coord[axis] = c`` (NaN if none)."""
    V = G.vertices[pieces]                    # (p, 8, 2)
    cnt = G.counts[pieces]
    M = V.shape[1]
    k = np.arange(M)
    valid = k[None, :] < cnt[:, None]
    nxt = (k[None, :] + 1) % np.maximum(cnt, 1)[:, None]
    W = np.take_along_axis(V, nxt[..., None], axis=1)
    xa, xb = V[..., axis][None], W[..., axis][None]
    ya, yb = V[..., 1 - axis][None], W[..., 1 - axis][None]
    c = cs[:, None, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (c - xa) / (xb - xa)
        ok = valid[None] & (xb != xa) & (t >= 0) & (t <= 1)
        y = ya + t * (yb - ya)
    lo = np.where(ok, y, np.inf).min(-1)
    hi = np.where(ok, y, -np.inf).max(-1)
    bad = ~np.isfinite(lo)
    lo[bad], hi[bad] = np.nan, np.nan
    return lo, hi


# ============================================================== robust mode
def _robust_switches(sg, R, s_nodes, g_nodes, *, margins, method, solver, **solver_opts):
    """Widest path over the switching graph with exact margins, then the usable edges.

    Returns the switch table restricted to edges whose margin reaches the best
    bottleneck, the set of those edges (for the breadth-first layers) and stats.
    """
    from .switch import optimal_switch, switch_margins

    cache = sg.__dict__.setdefault("_planner_margins", {})
    L = R.L
    tol = R.eps
    recs = []
    for a, b, d in sg.graph.edges(data=True):
        for ax in d["axes"]:
            recs.append((int(a), int(b), ax))
    stats = {"margins": margins}
    before = len(cache)

    def margin(rec):
        if rec not in cache:
            a, b, ax = rec
            cache[rec] = optimal_switch(sg, a, b, axis=ax, method=method, solver=solver,
                                        **solver_opts)
        return cache[rec]

    if margins == "batch":
        todo = [r for r in recs if r not in cache]
        if todo:
            res = switch_margins(sg, method=method, solver=solver,
                                 edges=sorted({(a, b) for a, b, _ in todo}), **solver_opts)
            for key, val in res.items():
                cache[(int(key[0]), int(key[1]), key[2])] = val
            # the robust align paths run on the nodes' Voronoi diagrams: build them too
            from .voronoi import linf_voronoi

            for v in range(sg.num_nodes):
                linf_voronoi(sg, v)
    ub = sg.__dict__.get("_planner_margin_ub")
    if ub is None:
        ub = sg.__dict__["_planner_margin_ub"] = _margin_upper_bounds(sg, recs)
    by_node = {}
    for rec in recs:
        by_node.setdefault(rec[0], []).append(rec)
        by_node.setdefault(rec[1], []).append(rec)
    # widest path (max bottleneck) with lazy exact margins: an edge is pushed with its
    # upper bound and its exact margin is computed only when it reaches the top of the
    # heap (then pushed again with the exact key); keys only decrease along a path, so
    # the first exact pop of a node is its best bottleneck
    done, cand = {}, {}
    heap, tick = [], 0
    for v in set(s_nodes):
        heap.append((-math.inf, tick, v, None, True))
        tick += 1
    heapq.heapify(heap)
    goal = set(g_nodes)
    B = None
    while heap:
        negk, _t, v, rec, exact = heapq.heappop(heap)
        key = -negk
        if v in done:
            continue
        if not exact:
            u = rec[0] if rec[1] == v else rec[1]
            k2 = min(done[u], _value(margin(rec)))
            if k2 > cand.get(v, -math.inf):
                cand[v] = k2
                heapq.heappush(heap, (-k2, tick, v, rec, True))
                tick += 1
            continue
        done[v] = key
        if v in goal:
            B = key
            break
        for r in by_node.get(v, []):
            w = r[1] if r[0] == v else r[0]
            if w in done:
                continue
            bound = min(key, ub[r])
            if bound <= cand.get(w, -math.inf) or bound <= 0:
                continue
            heapq.heappush(heap, (-bound, tick, w, r, False))
            tick += 1
    if B is None:  # different components: let the caller raise
        return R.switch_points(), set(), stats
    # edges usable at the bottleneck B: exact margins needed only where the bound allows
    usable = []
    for rec in recs:
        if ub[rec] >= B - tol and _value(margin(rec)) >= B - tol:
            usable.append(rec)
    stats["bottleneck"] = None if B == math.inf else float(B)
    stats["margins_computed"] = len(cache) - before
    stats["margins_cached"] = len(cache)
    # one table over every edge and axis (the exact squares where a margin is known,
    # else the sampled switch points), rebuilt only when new margins arrive; the
    # usable rows are selected by a mask so the point graph is built once
    full = sg.__dict__.get("_planner_robust_table")
    if full is None or full[2] != len(cache):
        known = frozenset(r for r in recs if r in cache and _value(cache[r]) > 0)
        full = (known, _table_from_results(sg, R, recs, cache, known), len(cache))
        sg.__dict__["_planner_robust_table"] = full
    use = set(usable)
    R._static(full[1])                       # built once, shared by the masked copies
    table = dataclasses.replace(full[1], ok=np.array([r in use for r in recs], bool))
    return table, {(a, b) for a, b, _ in usable}, stats


def _value(res):
    v = float(res.value)
    return v if np.isfinite(v) and res.status != "infeasible" else -math.inf


def _margin_upper_bounds(sg, recs):
    """Cheap upper bounds of the switch margin: half the longest overlap arc, and
    ``sqrt(area)/2`` of both nodes (a square of side ``2t`` has area ``4t²``)."""
    g = sg.graph
    out = {}
    for a, b, ax in recs:
        arcs = g.edges[a, b][f"{ax}_overlap"]
        half = max(e - s for s, e in arcs) / 2
        out[(a, b, ax)] = min(half, math.sqrt(g.nodes[a]["area"]) / 2,
                              math.sqrt(g.nodes[b]["area"]) / 2)
    return out


def _table_from_results(sg, R, recs, cache, known):
    """The switch table with the optimal squares of the ``known`` rows (sampled elsewhere)."""
    Gs = sg.grasps
    base = R.switch_points()
    rows = [i for i, r in enumerate(recs) if r in known]
    va, vb = base.va.copy(), base.vb.copy()
    pa, pb = base.pa.copy(), base.pb.copy()
    t = np.full(len(recs), np.nan)
    if rows:
        res = [cache[recs[i]] for i in rows]
        ca = np.array([r.center_a for r in res], float)
        cb = np.array([r.center_b for r in res], float)
        swap = np.array([r.a != recs[i][0] for i, r in zip(rows, res)])   # stored as (b, a)
        ca[swap], cb[swap] = cb[swap].copy(), ca[swap].copy()
        ka = Gs.locate(ca[:, 0], ca[:, 1])
        kb = Gs.locate(cb[:, 0], cb[:, 1])
        if np.any(ka < 0) or np.any(kb < 0):  # pragma: no cover - the solver certifies its squares
            raise InvalidInputError("an optimal switch square centre is not strictly force closure")
        rows = np.array(rows)
        va[rows], vb[rows] = _lift_many(sg, ka, ca), _lift_many(sg, kb, cb)
        pa[rows], pb[rows] = ka, kb
        t[rows] = [float(r.value) for r in res]
    return _SwitchTable(base.a, base.b, base.axis, va, vb, pa, pb, t, margin=t, centre=R.centre)


# ================================================================ geometry
def _chebyshev_centres(G):
    """L∞ Chebyshev centre of every piece: the centre of the largest axis-aligned square.

    Maximise ``t`` s.t. ``α_m·v + β_m − t‖α_m‖₁ ≥ 0`` for the four force-closure
    half-planes and the four cell sides: a 3-variable LP with 8 constraints per
    piece, solved for all pieces at once by enumerating the 56 vertex triples
    (written by hand: no library solves thousands of tiny LPs in one call).
    """
    P = G.num_pieces
    if P == 0:
        return np.zeros((0, 2)), np.zeros(0)
    cum = G.polygon.cumulative
    H = G.halfplanes                                   # a u + b w + c > 0
    i, j = G.cells[:, 0], G.cells[:, 1]
    box = np.zeros((P, 4, 3))
    box[:, 0] = np.stack([np.ones(P), np.zeros(P), -cum[i]], 1)
    box[:, 1] = np.stack([-np.ones(P), np.zeros(P), cum[i + 1]], 1)
    box[:, 2] = np.stack([np.zeros(P), np.ones(P), -cum[j]], 1)
    box[:, 3] = np.stack([np.zeros(P), -np.ones(P), cum[j + 1]], 1)
    A = np.concatenate([H, box], axis=1)               # (P, 8, 3)
    n1 = np.abs(A[..., :2]).sum(-1, keepdims=True)
    A = np.where(n1 > 0, A / np.where(n1 > 0, n1, 1.0), A)
    # rows of the equality system: α·v − t = −β   (variables u, w, t)
    M = np.concatenate([A[..., :2], -np.ones((P, 8, 1))], axis=-1)
    rhs = -A[..., 2]
    tri = np.array([(p, q, r) for p in range(8) for q in range(p + 1, 8) for r in range(q + 1, 8)])
    Ms = M[:, tri]                                     # (P, 56, 3, 3)
    bs = rhs[:, tri]                                   # (P, 56, 3)
    # Cramer's rule on all triples at once (rows are normalised, so |det| is O(1))
    c0, c1, c2 = Ms[..., 0], Ms[..., 1], Ms[..., 2]    # columns, each (P, 56, 3)
    det = np.einsum("...k,...k->...", c0, np.cross(c1, c2))
    okd = det != 0          # singular triples are no vertex; near-singular ones fail `feas`
    dd = np.where(okd, det, 1.0)
    x = np.stack([np.einsum("...k,...k->...", bs, np.cross(c1, c2)),
                  np.einsum("...k,...k->...", c0, np.cross(bs, c2)),
                  np.einsum("...k,...k->...", c0, np.cross(c1, bs))], axis=-1) / dd[..., None]
    slack = np.einsum("pmk,ptk->ptm", A[..., :2], x[..., :2]) + A[..., 2][:, None, :] \
        - x[..., 2:3]
    tol = G.tolerance.length(G.polygon.perimeter)
    feas = okd & np.all(slack >= -tol, axis=-1) & (x[..., 2] > 0)
    score = np.where(feas, x[..., 2], -np.inf)
    k = np.argmax(score, axis=1)
    best = x[np.arange(P), k]
    bad = ~np.isfinite(score[np.arange(P), k])
    if np.any(bad):  # pragma: no cover - positive-area pieces always have a vertex
        v = G.vertices[bad]
        best[bad, :2] = np.nanmean(v, axis=1)
        best[bad, 2] = 0.0
    return best[:, :2].copy(), best[:, 2].copy()


def _lift_many(sg, ks, v):
    L = sg.perimeter
    G = sg.grasps
    cum = sg.polygon.cumulative
    mid = 0.5 * (G.origins[ks] + np.stack([cum[G.cells[ks, 0] + 1], cum[G.cells[ks, 1] + 1]], 1))
    return v + L * np.round((mid - v) / L)


def path_clearance(sg, node, path) -> float:
    """Smallest ICR size along a polyline inside a node (exact).

    ``size`` is the L∞ distance to the node's boundary; along a segment its
    minimum is the L∞ distance between the segment and the nearest boundary
    segment, which for two segments that do not meet is attained at an
    endpoint of one of them (the Minkowski difference of two segments is a
    parallelogram whose boundary is made of such endpoint-to-segment pairs).
    The boundary is replicated by ``±L`` (the torus).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> c = path_clearance(sg, 0, [[1.0, 4.0], [1.0, 4.0]])
    >>> abs(c - sg.icr(1.0, 4.0)) < 1e-12
    True
    """
    L = sg.perimeter
    path = np.asarray(path, float).reshape(-1, 2)
    path = path - np.floor(path[0] / L) * L
    if len(path) == 1:
        path = np.vstack([path, path])
    return float(_node_geom(sg, node).segment_clearance(path[:-1], path[1:]).min())


def segment_clearance(sg, node, p0, p1) -> float:
    """Smallest ICR size over segments ``p0[k] p1[k]`` inside one node (exact).

    Each segment may use its own unwrapped coordinates; see :func:`path_clearance`.
    """
    p0 = np.asarray(p0, float).reshape(-1, 2)
    p1 = np.asarray(p1, float).reshape(-1, 2)
    nodes = np.full(len(p0), int(node), dtype=np.int64)
    return float(_segment_clearance_by_node(sg, nodes, p0, p1).min())


def _clearance_by_node(sg, nodes, pts):
    """L∞ distance of each point to the boundary of the given node (exact)."""
    out = np.zeros(len(pts))
    if len(pts) == 0:
        return out
    order = np.argsort(nodes, kind="stable")
    cuts = np.flatnonzero(np.diff(nodes[order])) + 1
    for idx in np.split(order, cuts):
        out[idx] = _node_geom(sg, int(nodes[idx[0]])).point_clearance(pts[idx])
    return out


def _node_geom(sg, node) -> "_NodeGeom":
    cache = sg.__dict__.setdefault("_planner_node_geom", {})
    g = cache.get(node)
    if g is None:
        from .icr import node_boundary

        g = cache[node] = _NodeGeom(node_boundary(sg, node), sg.perimeter,
                                    sg.grasps.tolerance.length(sg.perimeter))
    return g


class _NodeGeom:
    """A node's boundary replicated by ``±L``, indexed for exact L∞ distance queries.

    The L∞ distance to the nearest boundary *endpoint* (a k-d tree with the
    ∞-norm) bounds the distance ``r`` to the boundary from above; only the
    segments whose bounding boxes meet the query's box grown by ``r`` (an
    STRtree query) can be nearer, and those are measured exactly.
    """

    def __init__(self, segs, L, eps):
        import shapely
        from scipy.spatial import cKDTree

        shifts = L * np.array([(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1)], float)
        self.rep = (segs[None] + shifts[:, None, None, :]).reshape(-1, 2, 2)
        self.eps = eps
        self.tree = shapely.STRtree(shapely.linestrings(self.rep))
        self.kd = cKDTree(self.rep.reshape(-1, 2))

    def _pairs(self, lo, hi, r):
        import shapely

        boxes = shapely.box(lo[:, 0] - r, lo[:, 1] - r, hi[:, 0] + r, hi[:, 1] + r)
        return self.tree.query(boxes)

    def point_clearance(self, pts):
        """L∞ distance from each point to the boundary (exact)."""
        pts = np.asarray(pts, float).reshape(-1, 2)
        r = self.kd.query(pts, p=np.inf)[0]
        qi, si = self._pairs(pts, pts, r + self.eps)
        out = r.copy()
        np.minimum.at(out, qi, _pair_point_seg(pts[qi], self.rep[si]))
        return out

    def segment_clearance(self, p0, p1):
        """L∞ distance from each segment ``p0[k] p1[k]`` to the boundary (exact)."""
        r = np.minimum(self.kd.query(p0, p=np.inf)[0], self.kd.query(p1, p=np.inf)[0])
        qi, si = self._pairs(np.minimum(p0, p1), np.maximum(p0, p1), r + self.eps)
        s = self.rep[si]
        a, b = p0[qi], p1[qi]
        ab = np.stack([a, b], 1)
        d = np.minimum.reduce([_pair_point_seg(a, s), _pair_point_seg(b, s),
                               _pair_point_seg(s[:, 0], ab), _pair_point_seg(s[:, 1], ab)])
        d[_pair_cross(ab, s)] = 0.0
        out = r.copy()
        np.minimum.at(out, qi, d)
        return out


def _pair_cross(p, q):
    """True where segment p[k] properly crosses segment q[k] (touching gives distance 0 anyway)."""
    def orient(a, b, c):
        return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])

    d1, d2 = orient(p[:, 0], p[:, 1], q[:, 0]), orient(p[:, 0], p[:, 1], q[:, 1])
    d3, d4 = orient(q[:, 0], q[:, 1], p[:, 0]), orient(q[:, 0], q[:, 1], p[:, 1])
    return (d1 * d2 < 0) & (d3 * d4 < 0)


def _pair_point_seg(pts, segs):
    """L∞ distance from point k to segment k (both (K, ...)): (K,)."""
    a, b = segs[:, 0], segs[:, 1]
    e = b - a
    m_e = np.stack([-e[:, 1], e[:, 0]], axis=1)
    m_e = m_e / np.maximum(np.abs(m_e).sum(1, keepdims=True), np.finfo(float).tiny)
    g = np.maximum(np.abs(pts - np.clip(pts, np.minimum(a, b), np.maximum(a, b))).max(1), 0.0)
    # facets ±x̂, ±ŷ: the box distance above; facets ±m_e:
    pa = np.einsum("kd,kd->k", m_e, pts - a)
    return np.maximum(g, np.abs(pa))


# ================================================================ parsing
def _grasp_arg(x, what):
    try:
        u, w = x
        u, w = float(u), float(w)
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"{what} must be a pair of numbers (u, w), got {x!r}") from err
    if not (math.isfinite(u) and math.isfinite(w)):
        raise InvalidInputError(f"{what} must be finite, got ({u!r}, {w!r})")
    return (u, w)


def _num(x, where, *, positive=False):
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        raise PlanFormatError(f"{where}: expected a finite number, got {x!r}")
    if positive and x <= 0:
        raise PlanFormatError(f"{where}: expected a positive number, got {x!r}")
    return float(x)


def _finger(x, where):
    if isinstance(x, bool) or x not in (1, 2, 3):
        raise PlanFormatError(f"{where}: expected a finger 1, 2 or 3, got {x!r}")
    return int(x)


def _parse_plan(data) -> Plan:
    if isinstance(data, Plan):
        return data
    if not isinstance(data, dict):
        raise PlanFormatError(f"plan: expected a JSON object, got {type(data).__name__}")
    if data.get("format") != PLAN_FORMAT:
        raise PlanFormatError(f"format: expected {PLAN_FORMAT!r}, got {data.get('format')!r}")
    for key in ("perimeter", "half_angle_deg", "objective", "start", "goal", "robustness", "steps"):
        if key not in data:
            raise PlanFormatError(f"{key}: missing")
    L = _num(data["perimeter"], "perimeter", positive=True)
    a = _num(data["half_angle_deg"], "half_angle_deg", positive=True)
    if a >= 90:
        raise PlanFormatError(f"half_angle_deg: expected a value in (0, 90), got {a!r}")
    obj = data["objective"]
    if obj not in OBJECTIVES:
        raise PlanFormatError(f"objective: expected one of {list(OBJECTIVES)}, got {obj!r}")
    start, goal = data["start"], data["goal"]
    if not isinstance(start, dict) or set(start) != {"1", "2"}:
        raise PlanFormatError(f"start: expected {{\"1\": u, \"2\": w}}, got {start!r}")
    if not isinstance(goal, dict) or set(goal) != {"u", "w"}:
        raise PlanFormatError(f"goal: expected {{\"u\": u, \"w\": w}}, got {goal!r}")
    start = {k: _num(start[k], f"start.{k}") for k in ("1", "2")}
    goal = {k: _num(goal[k], f"goal.{k}") for k in ("u", "w")}
    rob = data["robustness"]
    rob = None if rob is None else _num(rob, "robustness")
    steps = data["steps"]
    if not isinstance(steps, list) or not steps:
        raise PlanFormatError("steps: expected a non-empty list of steps")
    out = []
    for k, st in enumerate(steps):
        w = f"steps[{k}]"
        if not isinstance(st, dict):
            raise PlanFormatError(f"{w}: expected an object, got {st!r}")
        kind = st.get("kind")
        if kind == "align":
            f = st.get("fingers")
            if not isinstance(f, list) or len(f) != 2:
                raise PlanFormatError(f"{w}.fingers: expected two fingers, got {f!r}")
            f = [_finger(f[0], f"{w}.fingers[0]"), _finger(f[1], f"{w}.fingers[1]")]
            if f[0] == f[1]:
                raise PlanFormatError(f"{w}.fingers: two different fingers needed, got {f!r}")
            path = st.get("path")
            if not isinstance(path, list) or not path:
                raise PlanFormatError(f"{w}.path: expected a non-empty list of [u, w] points")
            pts = []
            for m, p in enumerate(path):
                if not isinstance(p, list) or len(p) != 2:
                    raise PlanFormatError(f"{w}.path[{m}]: expected [u, w], got {p!r}")
                pts.append([_num(p[0], f"{w}.path[{m}][0]"), _num(p[1], f"{w}.path[{m}][1]")])
            new = dict(st)
            new.update(fingers=f, path=pts)
            if "clearance" in st and st["clearance"] is not None:
                new["clearance"] = _num(st["clearance"], f"{w}.clearance")
            out.append(new)
        elif kind == "switch":
            for key in ("keep", "release", "place", "at", "margin", "squares"):
                if key not in st:
                    raise PlanFormatError(f"{w}.{key}: missing")
            ks = [_finger(st[key], f"{w}.{key}") for key in ("keep", "release", "place")]
            if len(set(ks)) != 3:
                raise PlanFormatError(f"{w}: keep, release and place must be three different "
                                      f"fingers, got {ks}")
            new = dict(st)
            new.update(keep=ks[0], release=ks[1], place=ks[2], at=_num(st["at"], f"{w}.at"))
            new["margin"] = None if st["margin"] is None else _num(st["margin"], f"{w}.margin")
            sq = st["squares"]
            if sq is not None:
                if not isinstance(sq, list) or len(sq) != 2 or not all(
                        isinstance(s, list) and len(s) == 3 for s in sq):
                    raise PlanFormatError(f"{w}.squares: expected [[c, x_a, t], [c, x_b, t]], "
                                          f"got {sq!r}")
                sq = [[_num(v, f"{w}.squares[{i}][{j}]") for j, v in enumerate(s)]
                      for i, s in enumerate(sq)]
            new["squares"] = sq
            out.append(new)
        else:
            raise PlanFormatError(f"{w}.kind: expected 'align' or 'switch', got {kind!r}")
    return Plan(L, a, obj, start, goal, rob, out)
