"""Robust queries: the widest path over the switching graph with exact switch margins.

The bottleneck (the largest smallest switch margin from start to goal) is
found by :func:`icr_regrasp._graphs.widest_bottleneck` with lazy margins:
cheap upper bounds first, exact margins (:mod:`icr_regrasp.margins`) only for
the edges the search reaches.  Margins are cached on the graph
(``sg.cache("margins")``) and reused by later queries.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .._graphs import widest_bottleneck
from ..errors import InternalError
from ..margins import optimal_switch, switch_margins
from ..voronoi import linf_voronoi
from .routes import SwitchTable

__all__ = ["robust_switches"]


def robust_switches(sg, R, s_nodes, g_nodes, *, margins, method, solver, **solver_opts):
    """Widest path over the switching graph with exact margins, then the usable edges.

    Returns the switch table restricted to edges whose margin reaches the best
    bottleneck, the set of those edges (for the breadth-first layers) and stats.
    """
    cache = sg.cache("margins")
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
            for v in range(sg.num_nodes):
                linf_voronoi(sg, v)
    bounds = sg.cache("margin_bounds")
    if "ub" not in bounds:
        bounds["ub"] = _margin_upper_bounds(sg, recs)
    ub = bounds["ub"]
    by_node = {}
    for rec in recs:
        by_node.setdefault(rec[0], []).append((rec[1], rec))
        by_node.setdefault(rec[1], []).append((rec[0], rec))
    # widest path (max bottleneck) with lazy exact margins: an edge is weighed
    # exactly only when its upper bound reaches the top of the search's heap
    B = widest_bottleneck(by_node.get, s_nodes, g_nodes, lambda r: _value(margin(r)),
                          bound=ub.__getitem__)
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
    tables = sg.cache("robust_table")
    full = tables.get("table")
    if full is None or full[2] != len(cache):
        known = frozenset(r for r in recs if r in cache and _value(cache[r]) > 0)
        full = (known, _table_from_results(sg, R, recs, cache, known), len(cache))
        tables["table"] = full
    use = set(usable)
    R._static(full[1])                       # built once, shared by the masked copies
    table = dataclasses.replace(full[1], ok=np.array([r in use for r in recs], bool))
    return table, {(a, b) for a, b, _ in usable}, stats


def _value(res):
    v = float(res.value)
    return v if np.isfinite(v) and res.status != "infeasible" else -math.inf


def _margin_upper_bounds(sg, recs):
    """Cheap upper bounds of the switch margin: half the longest overlap arc, and
    ``sqrt(area)/2`` of both nodes (a square of side ``2t`` has area ``4t²``).
    """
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
            raise InternalError("an optimal switch square centre is not strictly force closure")
        rows = np.array(rows)
        va[rows], vb[rows] = sg.grasps.lift(ka, ca), sg.grasps.lift(kb, cb)
        pa[rows], pb[rows] = ka, kb
        t[rows] = [float(r.value) for r in res]
    return SwitchTable(base.a, base.b, base.axis, va, vb, pa, pb, t, margin=t, centre=R.centre)


