"""Robust queries: the widest path over the switching graph with exact switch margins.

The bottleneck (the largest smallest switch margin from start to goal) is
found by :func:`icr_regrasp.core.widest.widest_bottleneck` with lazy margins:
cheap upper bounds first, exact margins (:mod:`icr_regrasp.margins`) only for
the edges the search reaches.  Margins are cached on the graph
(``sg.cache("margins")``, one memo per method, solver and solver options:
:func:`margin_memo`) and reused by later queries.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.caches import declare_cache
from ..core.cancel import checkpoint
from ..core.errors import InternalError, NoRegraspSequence
from ..core.progress import progress_bar
from ..core.widest import widest_bottleneck
from ..graph.base import AXES
from ..margins import switch_margins
from ..margins.store import CHUNK
from ..medial.clearance import max_clearance_path, path_clearance
from ..medial.voronoi import linf_voronoi
from .routes import SwitchTable

# the cache keys this module owns on every switching graph
declare_cache("margins", "planning: exact switch margins by method and solver, then (a, b, axis); "
              "filled lazily or in batch")
declare_cache("margin_bounds", "planning: cheap upper bounds of every switch margin")
declare_cache("robust_table", "planning: switch-table rows at the known optimal squares, and the "
              "tables (with their point graphs) of the last usable sets")

__all__ = ["margin_memo", "robust_switches", "FIRST_BATCH", "labelled_recs", "labelled_upper_bounds",
           "medial_aligns"]

#: exact margins solved together when the search first needs one (then twice as many)
FIRST_BATCH = 64
_TABLES_KEPT = 8    # switch tables (with their point graphs) kept per graph, by usable set


def robust_switches(sg, R, s_nodes, g_nodes, *, margins,  # noqa: PLR0913  # keyword-only options
                    method, solver, cache=None, jobs=1, progress=False, **solver_opts):
    """Widest path over the switching graph with exact margins, then the usable edges.

    Returns the switch table restricted to edges whose margin reaches the best
    bottleneck, the set of those edges (for the breadth-first layers) and stats.
    Exact margins are computed in batches (:func:`icr_regrasp.switch_margins`),
    ``cache``, ``jobs`` and ``progress`` are passed on to it.
    """
    mem = margin_memo(sg, method, solver, solver_opts)
    recs = []
    for a, b, d in sg.graph.edges(data=True):
        for ax in d["axes"]:
            recs.append((int(a), int(b), ax))
    before = len(mem)
    solve, bar = margin_solver(sg, recs, method=method, solver=solver, cache=cache, jobs=jobs,
                               progress=progress, **solver_opts)
    exact = _Exact(mem, solve, before, _memo_key(method, solver, solver_opts))
    try:
        return _search(sg, R, recs, s_nodes, g_nodes, margins, exact)
    finally:
        if bar is not None:
            bar.close()


class _Exact:
    """The exact margins of one query: ``memo`` (record -> result, :func:`margin_memo`),
    ``solve(batch)`` fills it, ``before`` its size when the query began and ``key`` its
    method and solver (:func:`_memo_key`); ``exact(rec)`` is one record's margin.
    """

    def __init__(self, memo, solve, before, key):
        self.memo, self.solve, self.before, self.key = memo, solve, before, key

    def __call__(self, rec):
        if rec not in self.memo:
            self.solve([rec])
        return self.memo[rec]


def _search(sg, R, recs, s_nodes, g_nodes, margins, exact):
    tol = R.eps
    stats = {"margins": margins}
    cache, solve, mkey = exact.memo, exact.solve, exact.key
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
    # only the edges of the start's component can be on a path to the goal
    comps = {sg.component_of(v) for v in s_nodes}
    mine = [r for r in recs if sg.component_of(r[0]) in comps]
    B = _bottleneck(by_node.get, s_nodes, g_nodes, mine, ub, cache, solve, tol)
    if B is None:  # different components: let the caller raise
        return (_usable_table(sg, R, recs, cache, [], mkey), set(), stats)
    # edges usable at the bottleneck B: exact margins needed only where the bound
    # allows, all solved in one batch (largest bounds first)
    solve(sorted((r for r in mine if ub[r] >= B - tol and r not in cache),
                 key=lambda r: -ub[r]))
    usable = []
    for rec in mine:
        if ub[rec] >= B - tol and _value(exact(rec)) >= B - tol:
            usable.append(rec)
    stats["bottleneck"] = None if math.inf == B else float(B)
    stats["margins_computed"] = len(cache) - exact.before
    stats["margins_cached"] = len(cache)
    # the switch table of the usable rows (the exact squares where a margin is known,
    # else the sampled switch points), kept per usable set with its point graph
    return _usable_table(sg, R, recs, cache, usable, mkey), {(a, b) for a, b, _ in usable}, stats


def _usable_table(sg, R, recs, cache, usable, mkey):
    """The switch table of the ``usable`` records (in the order of ``recs``), cached.

    Each row is where its switch happens: the optimal squares' centres of a
    known positive margin, the sampled switch point otherwise; rows are kept
    per record (``sg.cache("robust_table")[mkey]["rows"]``, ``mkey`` the margins' method
    and solver) and the tables with
    their point graphs per usable set (the last few).
    """
    tables = sg.cache("robust_table").setdefault(mkey, {})   # of these margins
    rows = tables.setdefault("rows", {})
    use = set(usable)
    order = [r for r in recs if r in use]
    key = tuple(order)
    by_set = tables.setdefault("tables", {})
    if key in by_set:
        return by_set[key]
    todo = [r for r in order if r not in rows or rows[r][5] != _value(cache[r])]
    if todo:
        known = [r for r in todo if _value(cache[r]) > 0]
        sampled = [r for r in todo if _value(cache[r]) <= 0]
        rows.update(_rows_from_results(sg, known, cache))
        if sampled:
            rows.update(_rows_from_sampling(R, sampled, cache))
    ax = {name: k for k, name in enumerate(AXES)}
    vals = [rows[r] for r in order]
    t = np.array([v[4] for v in vals], float)
    table = SwitchTable(np.array([r[0] for r in order], np.int64),
                        np.array([r[1] for r in order], np.int64),
                        np.array([ax[r[2]] for r in order], np.int64),
                        np.array([v[0] for v in vals], float).reshape(-1, 2),
                        np.array([v[1] for v in vals], float).reshape(-1, 2),
                        np.array([v[2] for v in vals], np.int64),
                        np.array([v[3] for v in vals], np.int64), t, margin=t, centre=R.centre)
    R._static(table)
    if len(by_set) >= _TABLES_KEPT:
        by_set.pop(next(iter(by_set)))
    by_set[key] = table
    return table


def _rows_from_results(sg, recs, cache):
    """``{rec: (va, vb, pa, pb, margin, value)}`` at the optimal squares of known margins."""
    if not recs:
        return {}
    Gs = sg.grasps
    res = [cache[r] for r in recs]
    ca = np.array([r.center_a for r in res], float)
    cb = np.array([r.center_b for r in res], float)
    swap = np.array([x.a != r[0] for x, r in zip(res, recs)])   # stored as (b, a)
    ca[swap], cb[swap] = cb[swap].copy(), ca[swap].copy()
    ka = Gs.locate(ca[:, 0], ca[:, 1])
    kb = Gs.locate(cb[:, 0], cb[:, 1])
    if np.any(ka < 0) or np.any(kb < 0):  # pragma: no cover - the solver certifies its squares
        raise InternalError("an optimal switch square centre is not strictly force closure")
    va, vb = Gs.lift(ka, ca), Gs.lift(kb, cb)
    return {r: (va[n], vb[n], int(ka[n]), int(kb[n]), float(x.value), _value(x))
            for n, (r, x) in enumerate(zip(recs, res))}


def _rows_from_sampling(R, recs, cache):
    """``{rec: (va, vb, pa, pb, margin, value)}`` at the sampled switch points (margin NaN)."""
    base = R.switch_points()
    ax = {name: k for k, name in enumerate(AXES)}
    at = {(int(a), int(b), int(x)): n for n, (a, b, x) in enumerate(zip(base.a, base.b, base.axis))}
    out = {}
    for r in recs:
        n = at[(r[0], r[1], ax[r[2]])]
        out[r] = (base.va[n], base.vb[n], int(base.pa[n]), int(base.pb[n]), math.nan,
                  _value(cache[r]))
    return out


def _bottleneck(edges_of, s_nodes, g_nodes, recs, ub, cache, solve, tol=0.0):
    """The widest bottleneck B, solving exact margins in batches of decreasing upper bounds.

    Every edge with ``ub >= B`` is needed afterwards (the usable edges), so the
    edges are solved in the order of their bounds: after each batch, the widest
    path over the edges known exactly is the answer as soon as it reaches the
    largest bound still unsolved (a path through an unsolved edge is no wider).
    Batches grow by half of what is solved (at least FIRST_BATCH): a few large
    solver calls, at the price of at most one batch of edges beyond those needed;
    a batch leaves out the edges whose bound is below the widest path known
    (less ``tol``): no path through them can be wider, and they are never usable.
    Returns ``None`` when the nodes are not joined at all; raises
    :class:`~icr_regrasp.core.errors.NoRegraspSequence` when they are joined but every
    exact margin on the way is zero (or not a number).
    """
    if widest_bottleneck(edges_of, s_nodes, g_nodes, ub.__getitem__) is None:
        return None                                  # not joined at all
    order = sorted(recs, key=lambda r: -ub[r])
    pos = 0

    def known(rec):
        return _value(cache[rec]) if rec in cache else -math.inf

    while True:
        checkpoint()
        while pos < len(order) and order[pos] in cache:
            pos += 1
        theta = ub[order[pos]] if pos < len(order) else -math.inf
        B = widest_bottleneck(edges_of, s_nodes, g_nodes, known)
        if B is not None and theta <= B:
            return B
        if pos >= len(order):          # every margin known: no path of positive margins
            raise NoRegraspSequence(
                "no robust plan: every switch that joins the start to the goal has margin zero "
                "(no pair of squares of positive size); objective='fewest' plans one")
        size = max(FIRST_BATCH, sum(r in cache for r in recs) // 2)
        batch = order[pos:pos + size]
        if B is not None:
            batch = [r for r in batch if ub[r] >= B - tol]
        solve(batch)
        pos = min(pos + size, len(order))


def margin_solver(sg, recs, *, method, solver, cache=None, jobs=1, progress=False,
                  **solver_opts):
    """``(solve, bar)``: ``solve(batch)`` puts the exact margins of the ``batch`` records
    not known yet into their memo (:func:`margin_memo`), in one
    :func:`~icr_regrasp.switch_margins` call; ``bar`` is the query's progress bar over
    ``recs`` (None: none; close it).
    """
    mem = margin_memo(sg, method, solver, solver_opts)
    bar = _bar(progress, sum(r not in mem for r in recs))

    def solve(batch):
        todo = [r for r in dict.fromkeys(batch) if r not in mem]
        if todo:
            # in the fixed chunks of the store, so a bar or a cache never changes a margin
            res = switch_margins(sg, method=method, solver=solver, edges=todo, cache=cache,
                                 jobs=jobs, progress=bar if bar is not None else False,
                                 chunk=CHUNK, **solver_opts)
            for key, val in res.items():
                mem[(int(key[0]), int(key[1]), key[2])] = val

    return solve, bar


def margin_memo(sg, method, solver, solver_opts) -> dict:
    """The exact margins known on ``sg`` for one method, solver and set of solver options,
    ``{(a, b, axis): SwitchResult}`` (a query with another method or solver never reads
    them).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> margin_memo(sg, "lp", "clarabel", {}) is margin_memo(sg, "lp", "CLARABEL", {})
    True
    >>> margin_memo(sg, "voronoi", None, {}) is margin_memo(sg, "lp", "CLARABEL", {})
    False
    """
    return sg.cache("margins").setdefault(_memo_key(method, solver, solver_opts), {})


def _memo_key(method, solver, solver_opts):
    solver = str(solver).upper() if method == "lp" else None     # the Voronoi method has none
    return (method, solver, tuple(sorted((str(k), repr(v)) for k, v in solver_opts.items())))


def _bar(progress, total):
    """A tqdm bar on stderr for the margins of a query (``None``: none, or not a terminal)."""
    return progress_bar(total, "robust query: margins") if progress else None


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


# ------------------------------------------------ hand (labelled) graphs
def labelled_recs(sg):
    """Every edge as ``(a, b, axis)`` (the margins' keys) and, per node, its (neighbour, key)."""
    recs = [sw.key for sw in sg.switches()]
    by_node = {}
    for rec in recs:
        by_node.setdefault(rec[0], []).append((rec[1], rec))
        by_node.setdefault(rec[1], []).append((rec[0], rec))
    return recs, by_node


def labelled_upper_bounds(sg, recs):
    """Cheap upper bounds of a hand switch's margin: half its longest overlap arc (the kept
    finger's square side lies in it), ``sqrt(area) / 2`` of both nodes, and half the
    separation to spare, ``(L / 2 − d) / 2``.
    """
    bounds = sg.cache("margin_bounds")
    if "ub" not in bounds:
        g = sg.graph
        L = sg.perimeter
        eps = sg.grasps.tolerance.length(L)
        sep = 0.5 * (0.5 * L - sg.hand.min_separation)
        out = {}
        for a, b, ax in recs:
            half = max(e - s for s, e in g.edges[a, b]["overlap"]) / 2 + eps
            out[(a, b, ax)] = min(half, math.sqrt(g.nodes[a]["area"]) / 2 + eps,
                                  math.sqrt(g.nodes[b]["area"]) / 2 + eps, sep + eps)
        bounds["ub"] = out
    return bounds["ub"]


def medial_aligns(sg, steps):
    """Re-route each align step along its node's L∞ medial axis where that keeps more
    clearance (:func:`~icr_regrasp.medial.clearance.max_clearance_path` on the pair's own grasp
    space, so the path stays in ``G_fg``); every align step records its ``clearance``.
    """
    L = sg.perimeter
    tol = sg.grasps.tolerance.length(L)
    out = []
    for st in steps:
        if st["kind"] == "align" and len(st["path"]) > 1:
            view = sg.pair_view(tuple(st["fingers"]))       # the path is in the pair's order
            P = np.asarray(st["path"], float)
            v = view.node_at(*np.mod(P[0], L))
            if v is not None:
                c0 = path_clearance(view, v, P)
                st = dict(st, clearance=float(c0))
                path, c1 = max_clearance_path(view, P[0], P[-1], node=v)
                if path is not None and c1 > c0 + tol:
                    st = dict(st, path=path.tolist(), clearance=float(c1))
        out.append(st)
    return out
