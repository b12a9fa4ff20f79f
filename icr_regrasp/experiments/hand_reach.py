"""The hand-reach experiment's task: random queries of one shape and half-angle, planned for one hand.

:func:`run_reach_task` is what a worker of
:func:`~icr_regrasp.experiments.sweep.sweep` runs (with ``hands=``) for each
(shape, half-angle, hand): the fraction of seeded random queries
(:func:`draw_queries`) the hand can hold and solve, the switches they need
(and need beyond free fingers) and the robust plans' margins, as one row with
the columns :data:`HAND_ROW_FIELDS`.
"""

from __future__ import annotations

import time
import zlib

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from ..core.errors import IcrRegraspError, InvalidInputError
from ..geometry.polygon import Polygon
from ..graph.base import PAIRS
from ..graph.build import switching_graph
from ..grasp.pieces import MAX_EDGES, check_work
from ..planning import plan_regrasp
from .hand_specs import HandSpec, make_hand

__all__ = ["HAND_ROW_FIELDS", "run_reach_task", "draw_queries", "failed_reach_row"]

HAND_ROW_FIELDS = [
    "shape", "n", "perimeter", "half_angle_deg", "hand", "link", "separation", "gap",
    "reach_mean", "num_nodes", "num_edges", "num_components", "queries", "seed",
    "admissible", "solvable", "switches_median", "switches_mean", "switches_max",
    "switch_counts", "extra_median", "extra_mean", "extra_counts", "robust_count", "robust_min",
    "robust_median", "robust_max", "robust_margins", "time_graph", "time_fewest", "time_robust",
    "robust_status", "status", "error",
]
"""Columns of a hand-reach row (:func:`run_reach_task`, ``sweep(..., hands=)``), in order.

``hand`` names the hand (:attr:`~icr_regrasp.experiments.hand_specs.HandSpec.label`);
``link`` is each link's length over the object's diameter ``D`` (empty for the
free hand), ``separation`` the
minimum separation over the perimeter ``L``, ``gap`` the bases' distance outside
the object's circumcircle over ``D``; ``reach_mean`` the mean of the three
fingers' reach fractions.  Of the ``queries`` random queries (drawn with
``seed``), ``admissible`` have a start and a goal the hand can hold and
``solvable`` have a plan.  ``switches_*`` describe the fewest-switch plans of
the solvable queries, ``switch_counts`` their distribution (``"0:3 1:9 2:4"``:
3 plans without a switch, ...); ``extra_*`` the switches each of them needs
beyond what free fingers need for the same query.  ``robust_*`` are the bottleneck margins (the
smallest switch margin, :attr:`~icr_regrasp.io.plan.Plan.robustness`) of the
robust plans that switch, over ``L``; ``robust_count`` counts them and
``robust_margins`` lists them; ``robust_status`` is empty (not asked for),
``"ok"`` or ``"error"``.
"""


def run_reach_task(name, vertices, half_angle_deg, spec, *,  # noqa: PLR0913  # keyword-only options
                   queries=100, seed=0, robust=True, max_edges=MAX_EDGES, max_work=None) -> dict:
    """One hand-reach row: the queries of one shape and half-angle, planned for one hand.

    The queries (:func:`draw_queries`, the same for every hand) start with
    fingers 1 and 2 (``{1: u, 2: w}``) and end in a goal held by any two
    fingers (``(u, w)``).  A query is *admissible* when the hand can hold
    its start and its goal, *solvable* when they lie in one component of the
    hand's switching graph; each solvable one is planned with
    ``objective="fewest"`` and, with ``robust``, ``objective="robust"``
    (:func:`~icr_regrasp.plan_regrasp`).  Bad input gives a failed row at
    once.  When a robust plan cannot be made the row keeps its other columns
    with ``robust_status="error"`` and the message in ``error``; a resumed
    sweep that asks for robust plans runs such rows again.

    Examples
    --------
    >>> row = run_reach_task("square", [[0, 0], [4, 0], [4, 4], [0, 4]], 15.0, (0.6, 0.0),
    ...                     queries=20, robust=False)
    >>> row["hand"], row["queries"], row["admissible"] <= 20, row["status"]
    ('l=0.6D d=0L gap=0.15D', 20, True, 'ok')
    """
    spec = HandSpec(*spec)
    try:
        poly = Polygon(vertices, name=name)
        if max_edges is None or poly.n <= max_edges:
            check_work(poly, float(half_angle_deg), max_work)
        t0 = time.perf_counter()
        free = switching_graph(poly, float(half_angle_deg), max_edges=max_edges)
        starts, goals = draw_queries(free.grasps, queries, seed=seed,
                                     name=f"{name}@{float(half_angle_deg)!r}")
        hand = make_hand(poly, spec)
        hg = switching_graph(poly, float(half_angle_deg), hand=hand, max_edges=max_edges)
        t_graph = time.perf_counter() - t0
    except IcrRegraspError as err:  # deterministic: retrying gives the same answer
        return failed_reach_row(name, half_angle_deg, spec, f"{type(err).__name__}: {err} (not "
                               "retried: the input gives this error every time)", n=len(vertices))
    L = poly.perimeter
    row = _empty_hand_row(name, half_angle_deg, spec)
    row.update(n=poly.n, perimeter=L, queries=int(queries), seed=int(seed), time_graph=t_graph,
               num_nodes=hg.num_nodes, num_edges=hg.num_edges,
               num_components=hg.num_components,
               reach_mean=float(np.mean([hand.reach_fraction(f) for f in (1, 2, 3)])))
    adm, sol = _solvable(hg, starts, goals)
    row.update(admissible=int(adm.sum()), solvable=int(sol.sum()))
    todo = np.flatnonzero(sol)
    t0 = time.perf_counter()
    sw = np.array([plan_regrasp(hg, {1: starts[i, 0], 2: starts[i, 1]}, tuple(goals[i])).num_switches
                   for i in todo], dtype=int)
    row["time_fewest"] = time.perf_counter() - t0
    if len(sw):
        free_sw = _free_switches(free, starts[todo], goals[todo])
        if not np.all(np.isfinite(free_sw)):   # a hand's plan is a plan of free fingers
            raise RuntimeError(f"{int(np.sum(~np.isfinite(free_sw)))} queries the hand solves are "
                               "not solvable for free fingers")
        extra = sw - free_sw.astype(int)
        row.update(switches_median=float(np.median(sw)), switches_mean=float(sw.mean()),
                   switches_max=int(sw.max()), switch_counts=_histogram(sw),
                   extra_median=float(np.median(extra)), extra_mean=float(extra.mean()),
                   extra_counts=_histogram(extra))
    row["status"] = "ok"
    if robust:
        try:
            row.update(_robust_stats(hg, starts[todo], goals[todo]))
        except Exception as err:  # reported in the row, never hidden
            row.update(robust_status="error", error=f"robust: {type(err).__name__}: {err}")
    return row


def draw_queries(grasps, k, *, seed=0, name="") -> tuple:
    """``k`` starts and ``k`` goals drawn uniformly from the force-closure set ``grasps``.

    Rejection sampling on the torus ``[0, L)²`` with a generator seeded by
    ``(seed, name)``: the same shape and seed give the same queries.  Returns
    two ``(k, 2)`` arrays.

    Raises
    ------
    InvalidInputError
        If the force-closure set is empty (or too small to hit).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> G = ir.switching_graph("builtin:square", 15).grasps
    >>> s, g = draw_queries(G, 5, seed=1, name="square")
    >>> s.shape, bool(np.all(G.locate(s[:, 0], s[:, 1]) >= 0))
    ((5, 2), True)
    """
    L = grasps.polygon.perimeter
    rng = np.random.default_rng([int(seed), zlib.crc32(str(name).encode())])
    got, need = [], 2 * int(k)
    for _ in range(_MAX_BATCHES):
        if need <= 0:
            break
        uw = rng.uniform(0.0, L, size=(max(256, 4 * need), 2))
        ok = uw[grasps.locate(uw[:, 0], uw[:, 1]) >= 0][:need]
        got.append(ok)
        need -= len(ok)
    if need > 0:
        raise InvalidInputError(f"the force-closure set of {name or 'the shape'} is empty or too "
                                "small to draw queries from")
    pts = np.concatenate(got)
    return pts[0::2].copy(), pts[1::2].copy()


def failed_reach_row(name, angle, spec, message, n=None) -> dict:
    """The row of a (shape, angle, hand) that failed: ``status="failed"``, ``error=message``.

    Examples
    --------
    >>> row = failed_reach_row("square", 10, (None,), "RuntimeError: boom")
    >>> row["hand"], row["status"], row["admissible"]
    ('free', 'failed', None)
    """
    row = _empty_hand_row(name, angle, spec)
    row.update(status="failed", error=message, n=n)
    return row


_MAX_BATCHES = 200   # draw_queries' rejection-sampling rounds at most


def _histogram(values) -> str:
    """``"0:3 2:1"``: the value 0 three times, 2 once (non-negative integers)."""
    counts = np.bincount(np.asarray(values, dtype=int))
    return " ".join(f"{k}:{c}" for k, c in enumerate(counts) if c)


def _free_switches(sg, starts, goals) -> np.ndarray:
    """The fewest switches of each query for free fingers: breadth-first distances on ``sg``.

    The start ``(u, w)`` lies in the nodes of ``(u, w)`` and ``(w, u)``, the
    goal likewise; the free planner's switch count is the least distance
    between them (:func:`~icr_regrasp.plan_regrasp`, ``objective="fewest"``).
    """
    n = sg.num_nodes
    ed = np.array(list(sg.graph.edges()), dtype=np.int64).reshape(-1, 2)
    adj = csr_matrix((np.ones(2 * len(ed)), (np.r_[ed[:, 0], ed[:, 1]], np.r_[ed[:, 1], ed[:, 0]])),
                     shape=(n, n))
    s_nodes = np.stack([sg.nodes_at(starts[:, 0], starts[:, 1]),
                        sg.nodes_at(starts[:, 1], starts[:, 0])], axis=1)
    g_nodes = np.stack([sg.nodes_at(goals[:, 0], goals[:, 1]),
                        sg.nodes_at(goals[:, 1], goals[:, 0])], axis=1)
    src = np.unique(s_nodes[s_nodes >= 0])
    dist = shortest_path(adj, unweighted=True, directed=False, indices=src)
    row = {int(v): k for k, v in enumerate(src)}
    out = np.full(len(starts), np.inf)
    for i, (ss, gg) in enumerate(zip(s_nodes, g_nodes)):
        for a in ss[ss >= 0]:
            for b in gg[gg >= 0]:
                out[i] = min(out[i], dist[row[int(a)], b])
    return out


def _solvable(hg, starts, goals):
    """Per query: the start and the goal can be held (admissible); they are connected (solvable)."""
    comp = np.full(hg.num_nodes + 1, -1, dtype=np.int64)   # comp[-1] = -1: no node
    for k, cc in enumerate(hg.components):
        comp[list(cc)] = k
    s_node = hg.spaces[(1, 2)].nodes_at(starts[:, 0], starts[:, 1])
    s_comp = np.where(s_node >= 0, comp[s_node], -1)
    g_comps = []
    for pair in PAIRS:
        for a, b in ((0, 1), (1, 0)):
            v = hg.spaces[pair].nodes_at(goals[:, a], goals[:, b])
            g_comps.append(np.where(v >= 0, comp[v], -1))
    g_comps = np.stack(g_comps)
    adm = (s_node >= 0) & np.any(g_comps >= 0, axis=0)
    sol = adm & np.any(g_comps == s_comp[None, :], axis=0)
    return adm, sol


def _robust_stats(hg, starts, goals) -> dict:
    t0 = time.perf_counter()
    L = hg.perimeter
    ms = []
    for s, g in zip(starts, goals):
        plan = plan_regrasp(hg, {1: s[0], 2: s[1]}, tuple(g), objective="robust")
        if plan.robustness is not None:
            ms.append(plan.robustness / L)
    out = {"robust_count": len(ms), "robust_status": "ok", "time_robust": time.perf_counter() - t0,
           "robust_margins": " ".join(f"{m:.6g}" for m in ms)}
    if ms:
        out.update(robust_min=float(np.min(ms)), robust_median=float(np.median(ms)),
                   robust_max=float(np.max(ms)))
    return out


def _empty_hand_row(name, angle, spec) -> dict:
    spec = HandSpec(*spec)
    row = dict.fromkeys(HAND_ROW_FIELDS)
    row.update(shape=name, half_angle_deg=float(angle), hand=spec.label, link=spec.link,
               separation=float(spec.separation), gap=None if spec.link is None else spec.gap,
               switch_counts="", extra_counts="", robust_margins="", robust_status="", error="")
    return row
