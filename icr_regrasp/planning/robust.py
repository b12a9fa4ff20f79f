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
import sys

import numpy as np

from .._graphs import widest_bottleneck
from ..errors import InternalError
from ..margins import switch_margins
from ..margins.store import CHUNK
from ..voronoi import linf_voronoi
from .routes import SwitchTable

__all__ = ["robust_switches", "FIRST_BATCH"]

#: exact margins solved together when the search first needs one (then twice as many)
FIRST_BATCH = 64


def robust_switches(sg, R, s_nodes, g_nodes, *, margins, method, solver, cache=None, jobs=1,
                    progress=False, **solver_opts):
    """Widest path over the switching graph with exact margins, then the usable edges.

    Returns the switch table restricted to edges whose margin reaches the best
    bottleneck, the set of those edges (for the breadth-first layers) and stats.
    Exact margins are computed in batches (:func:`icr_regrasp.switch_margins`),
    ``cache``, ``jobs`` and ``progress`` are passed on to it.
    """
    mem = sg.cache("margins")
    tol = R.eps
    recs = []
    for a, b, d in sg.graph.edges(data=True):
        for ax in d["axes"]:
            recs.append((int(a), int(b), ax))
    stats = {"margins": margins}
    before = len(mem)
    bar = _bar(progress, sum(r not in mem for r in recs))

    def solve(batch):
        """Exact margins of the ``batch`` records not known yet, in one call."""
        todo = [r for r in dict.fromkeys(batch) if r not in mem]
        if todo:
            # in the fixed chunks of the store, so a bar or a cache never changes a margin
            res = switch_margins(sg, method=method, solver=solver, edges=todo, cache=cache,
                                 jobs=jobs, progress=bar if bar is not None else False,
                                 chunk=CHUNK, **solver_opts)
            for key, val in res.items():
                mem[(int(key[0]), int(key[1]), key[2])] = val

    def margin(rec):
        if rec not in mem:
            solve([rec])
        return mem[rec]

    try:
        return _search(sg, R, recs, s_nodes, g_nodes, margins, mem, solve, margin, tol, stats,
                       before)
    finally:
        if bar is not None:
            bar.close()


def _search(sg, R, recs, s_nodes, g_nodes, margins, cache, solve, margin, tol, stats, before):
    if margins == "batch":
        solve(recs)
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
    B = _bottleneck(by_node.get, s_nodes, g_nodes, recs, ub, cache, solve)
    if B is None:  # different components: let the caller raise
        return R.switch_points(), set(), stats
    # edges usable at the bottleneck B: exact margins needed only where the bound
    # allows, all solved in one batch (largest bounds first)
    solve(sorted((r for r in recs if ub[r] >= B - tol and r not in cache),
                 key=lambda r: -ub[r]))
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


def _bottleneck(edges_of, s_nodes, g_nodes, recs, ub, cache, solve):
    """The widest bottleneck B, solving exact margins in batches of decreasing upper bounds.

    Every edge with ``ub >= B`` is needed afterwards (the usable edges), so the
    edges are solved in the order of their bounds: after each batch, the widest
    path over the edges known exactly is the answer as soon as it reaches the
    largest bound still unsolved (a path through an unsolved edge is no wider).
    Batches grow by half of what is solved (at least FIRST_BATCH): a few large
    solver calls, at the price of at most one batch of edges beyond those needed.
    """
    if widest_bottleneck(edges_of, s_nodes, g_nodes, ub.__getitem__) is None:
        return None                                  # not joined at all
    order = sorted(recs, key=lambda r: -ub[r])
    pos = 0

    def known(rec):
        return _value(cache[rec]) if rec in cache else -math.inf

    while True:
        while pos < len(order) and order[pos] in cache:
            pos += 1
        theta = ub[order[pos]] if pos < len(order) else -math.inf
        B = widest_bottleneck(edges_of, s_nodes, g_nodes, known)
        if (B is not None and B >= theta) or pos == len(order):
            return B
        size = max(FIRST_BATCH, sum(r in cache for r in recs) // 2)
        solve(order[pos:pos + size])
        pos += size


def _bar(progress, total):
    """A tqdm bar on stderr for the margins of a query (``None``: none, or not a terminal)."""
    if not progress or total == 0 or not sys.stderr.isatty():
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc="robust query: margins", unit="edge", file=sys.stderr,
                leave=False)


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


