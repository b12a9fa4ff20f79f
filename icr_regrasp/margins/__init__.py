"""Switch margins: the optimal finger switch of every switching edge.

:func:`optimal_switch` and :func:`switch_margins` choose a method
(``"lp"``: exact block LPs through cvxpy, Clarabel by default, or scipy's
linprog; ``"voronoi"``: the paper's Voronoi-edge search) and return
:class:`SwitchResult` objects.  The package's parts:

* :mod:`.result` — :class:`SwitchResult` and the certification of every
  result's squares by the exact size formula;
* :mod:`.backends` — the solver back-ends (stacked LPs, status map);
* :mod:`.lp` — the branch and bound over blocks of grid cells;
* :mod:`.handlp` — the same LPs on a hand's grasp spaces (one context per reach case);
* :mod:`.voronoi_search` — the Section VIII-B search;
* :mod:`.epsilon` — the certified best switch Ferrari–Canny ε of every switch
  (:func:`certify_switches`, branch and bound; the ε-robust planner's edge values).
"""

from __future__ import annotations

import time

import numpy as np

from ..core.errors import InvalidInputError, check_option
from ..core.options import METHODS
from ..medial.parallel import parallel_build_available
from .backends import DEFAULT_SOLVER, LINPROG, solver_defaults
from .epsilon import certify_switches
from .handlp import hand_tasks
from .lp import Task, solve_tasks
from .result import AXES, SwitchResult, certified_sizes, certify, infeasible
from .store import CHUNK, resolve_jobs, stored_margins
from .voronoi_search import voronoi_margins, voronoi_switch

__all__ = ["SwitchResult", "optimal_switch", "switch_margins", "voronoi_switch", "certify_switches",
           "METHODS", "LINPROG", "DEFAULT_SOLVER"]



def optimal_switch(sg, a: int, b: int, *, axis=None, method="lp", solver=DEFAULT_SOLVER,
                   **solver_opts) -> SwitchResult:
    """The exact optimal switch of the switching edge ``(a, b)``.

    Parameters
    ----------
    sg : switching graph
        Free or with a hand (:func:`icr_regrasp.switching_graph`).  With a hand's graph
        (:mod:`icr_regrasp.graph.labelled`) the squares lie in their
        nodes' own pair spaces and the released and placed fingers' sides are at least
        the hand's ``min_separation`` apart (:mod:`icr_regrasp.margins.handlp`); the
        edge has one axis, the kept finger's in node ``a``'s pair, and
        ``stats["fingers"]`` names the kept, released and placed fingers.
    a, b : int
        Nodes joined by a switching edge; ``center_a`` lies in ``a``.
    axis : {"u", "w"}, optional
        The shared coordinate; by default the better of the edge's overlapping axes.
    method : {"lp", "voronoi"}, default "lp"
        ``"lp"``: branch and bound over block LPs (:mod:`icr_regrasp.margins.lp`);
        ``"voronoi"``: the L∞ Voronoi-edge search (:func:`voronoi_switch`).
    solver : str, default "CLARABEL"
        Any installed cvxpy LP solver (``"CLARABEL"``, ``"HIGHS"``, ``"ECOS"``, ``"SCS"``, …),
        or ``"LINPROG"``: the same LPs solved by :func:`scipy.optimize.linprog`
        (HiGHS) directly, without cvxpy.
    **solver_opts
        Clarabel settings for ``"CLARABEL"`` (its matrices are assembled directly),
        ``linprog`` options for ``"LINPROG"``, else passed to ``cvxpy.Problem.solve``.

    Returns
    -------
    SwitchResult
        ``status`` is ``"infeasible"`` (value ``nan``) when the requested axis
        does not overlap.

    Raises
    ------
    InvalidInputError
        If ``(a, b)`` is not a switching edge or an option is unknown.
    SolverError
        If the solver fails (the message names it).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> a, b = next(iter(sg.graph.edges()))
    >>> res = optimal_switch(sg, a, b)
    >>> res.status, res.value > 0
    ('optimal', True)
    >>> bool(min(sg.icr(*res.center_a), sg.icr(*res.center_b)) >= res.value - 1e-9 * sg.perimeter)
    True
    """
    axes = _edge_axes(sg, a, b, axis)
    res = switch_margins(sg, method=method, solver=solver, edges=[(a, b, ax) for ax in axes]
                         if axes else [], **solver_opts) if axes else {}
    if not res:
        return infeasible(a, b, axis, {"method": method, "solver": solver, "num_lps": 0,
                                       "seconds": 0.0})
    out = [res[(a, b, ax)] for ax in axes]
    return max(out, key=lambda r: -np.inf if r.status == "infeasible" else r.value)


def switch_margins(sg, *, method="lp", solver=DEFAULT_SOLVER, edges=None, cache=None, jobs=1,
                   progress=False, chunk=None, **solver_opts) -> dict:
    """Optimal switches of all (or the given) switching edges and their axes.

    Parameters
    ----------
    sg : switching graph (free or with a hand)
        As in :func:`optimal_switch`.
    method, solver, **solver_opts
        As in :func:`optimal_switch`.
    edges : iterable, optional
        Pairs ``(a, b)`` (every overlapping axis) or triples ``(a, b, axis)``;
        default all edges of ``sg.graph``.
    cache : str or path, optional
        A directory where the margins are kept across runs
        (:mod:`icr_regrasp.margins.store`); only the missing ones are computed.
    jobs : int or "auto", default 1
        Processes; the margins do not depend on it.  ``"auto"``: every core for the
        Voronoi method's node diagrams where processes fork (Linux), else one process
        (:func:`icr_regrasp.margins.store.resolve_jobs`).
    progress : bool, default False
        A progress bar on stderr (when stderr is a terminal).
    chunk : int, optional
        With ``cache``, ``jobs`` or ``progress``: edge-axes per solver call
        (default :data:`icr_regrasp.margins.store.CHUNK`); giving it chunks the
        work even without them.

    Returns
    -------
    dict
        ``{(a, b, axis): SwitchResult}``.  With the LP method the LPs of all
        edges are stacked into a few solver calls; ``stats["seconds"]`` is the
        edge's share of the batch time and ``stats["batch_seconds"]`` the total.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> m = switch_margins(sg)
    >>> len(m) == sum(len(d["axes"]) for _, _, d in sg.graph.edges(data=True))
    True
    """
    check_option("method", method, METHODS)
    items = _items(sg, edges)
    jobs = resolve_jobs(jobs, method)
    if (method == "voronoi" and jobs > 1 and parallel_build_available() and cache is None
            and not progress and chunk is None):
        return voronoi_margins(sg, items, jobs=jobs)
    if cache is not None or jobs != 1 or progress or chunk is not None:  # see .store
        if method == "lp" and isinstance(solver, str):
            solver = solver.upper()
        return stored_margins(sg, items, switch_margins, method=method, solver=solver,
                              cache=cache, jobs=jobs, progress=progress,
                              chunk=CHUNK if chunk is None else chunk, **solver_opts)
    if method == "voronoi":
        return voronoi_margins(sg, items)
    if not isinstance(solver, str) or not solver:
        raise InvalidInputError(f"solver must be a cvxpy solver name, got {solver!r}")
    solver = solver.upper()
    opts = solver_defaults(solver, sg.grasps.tolerance, sg.perimeter)
    opts.update(solver_opts)
    t0 = time.perf_counter()
    L = sg.perimeter
    switches = list(sg.switches(items))
    # a separated switch (a hand's) is posed per reach case with the separation rows
    tasks = hand_tasks(sg, [sw for sw in switches if sw.separation is not None])
    for sw in switches:
        if sw.separation is None:
            tasks.extend(Task(sw.key, sw.a, sw.b, float(s), float(e)) for s, e in sw.arcs)
    stack = solve_tasks(sg, tasks, solver, opts) if tasks else None
    total = time.perf_counter() - t0
    share = total / max(len(items), 1)
    by_key = {}
    for tk in tasks:
        by_key.setdefault(tk.key, []).append(tk)
    out, todo = {}, []
    for sw in switches:
        a, b, ax = sw.key
        mine = by_key.get(sw.key, [])
        best = max(mine, key=lambda tk: tk.best) if mine else None
        stats = {"method": "lp", "solver": solver, "num_lps": sum(tk.num_lps for tk in mine),
                 "num_solves": stack.solves if stack else 0, "blocks": sum(tk.blocks for tk in mine),
                 "rounds": max((tk.rounds for tk in mine), default=0), "seconds": share,
                 "batch_seconds": total}
        stats.update(sw.stats())
        if best is None or best.z is None or not best.best > 0:
            out[(a, b, ax)] = infeasible(a, b, ax, stats)
            continue
        status = "optimal" if all(tk.status == "optimal" for tk in mine) else "optimal_inaccurate"
        # the dual bound of the edge: the largest over its arcs (nan if a solver gave no duals)
        ups = [max(tk.upper, tk.best) for tk in mine]
        stats["upper"] = float(max(ups)) if all(u == u for u in ups) else float("nan")
        cands = [best.z] + ([best.polished] if best.polished is not None else [])
        todo.append(((a, b, ax), [_result(a, b, ax, z, L, status, stats) for z in cands]))
    out.update(_choose(sg, todo))
    return {key: out[key] for key in items}


def _result(a, b, ax, z, L, status, stats):
    c, ya, yb, t = (float(v) for v in z)
    ca = (c % L, ya % L) if ax == "u" else (ya % L, c % L)
    axb = stats.get("axis_b", ax)
    cb = (c % L, yb % L) if axb == "u" else (yb % L, c % L)
    stats = dict(stats, polished=False)
    return SwitchResult(a, b, ax, t, c % L, ca, cb, status, stats)


def _choose(sg, todo):
    """Per switch, the solver's point or its polished vertex: the one whose squares certify
    its value, and of those the larger certified size; then :func:`certify` once.
    """
    flat = [r for _, rs in todo for r in rs]
    cert = certified_sizes(sg, [r.a for r in flat], [r.b for r in flat],
                           [r.center_a for r in flat], [r.center_b for r in flat])
    tol = sg.grasps.tolerance.certify_rel * sg.perimeter
    out, k = {}, 0
    for key, rs in todo:
        cs = cert[k:k + len(rs)]
        k += len(rs)
        agree = np.abs(np.array([r.value for r in rs]) - cs) <= tol
        score = np.where(agree, cs, cs - np.inf)
        i = int(np.argmax(score)) if agree.any() else int(np.argmax(cs))
        rs[i].stats["polished"] = i > 0
        out[key] = rs[i]
    certify(sg, list(out.values()), stacklevel=4)
    return out


# ---------------------------------------------------------------- helpers
def _edge_axes(sg, a, b, axis):
    for v in (a, b):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise InvalidInputError(f"nodes must be integers, got {v!r}")
    axes = sg.edge_axes(a, b)       # refuses a non-edge; with a hand one axis, the kept finger's
    if axis is None:
        return axes
    check_option("axis", axis, AXES)
    return [axis] if axis in axes else []


def _items(sg, edges):
    if edges is None:
        return [sw.key for sw in sg.switches()]
    items = []
    for e in edges:
        e = tuple(e)
        if len(e) == 2:
            items.extend((e[0], e[1], ax) for ax in _edge_axes(sg, e[0], e[1], None))
        elif len(e) == 3:
            items.extend((e[0], e[1], ax) for ax in _edge_axes(sg, e[0], e[1], e[2]))
        else:
            raise InvalidInputError(f"edges must be pairs (a, b) or triples (a, b, axis), got {e!r}")
    return items
