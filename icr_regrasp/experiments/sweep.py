"""Experiments: Table I–III rows over many shapes and half-angles, in parallel; the hand-reach experiment.

:func:`sweep` builds the switching graph of every (shape, half-angle) pair
and returns one row per pair: ``#node``, ``#edge``, ``#CC``, the two build
times and, with ``margins=True``, statistics of the optimal-switch margins
(from :func:`icr_regrasp.margins.switch_margins`).

* **One task per (shape, angle)**, run in parallel on the machine's cores by
  default: on a dask.distributed ``LocalCluster`` (processes, one thread each)
  when Dask is installed (``pip install 'icr_regrasp[sweep]'``), else on a
  process pool of the standard library (``scheduler="processes"`` asks for
  the pool explicitly).  An existing Dask cluster is used with
  ``scheduler="tcp://HOST:PORT"`` or ``client=``; ``scheduler="synchronous"``
  runs the tasks in this process.  A task receives the shape's vertices,
  never a file path, so remote workers need no files (only ``icr_regrasp``
  installed).
* **Nothing is lost**: rows are appended to the CSV ``out`` (and flushed) as
  they finish; ``resume=True`` keeps the finished rows of an existing CSV and
  runs only the missing and the failed pairs.
* **Nothing is dropped**: a task that raises is retried ``retries`` times and
  then reported as a row with ``status="failed"`` and the error message.  Bad
  input (an invalid ring, a shape over ``max_edges`` or ``max_work``) fails the
  same way every time: it is reported at once, never retried.
* **The hand-reach experiment**: with ``hands=`` (``icr-regrasp sweep --hands``)
  one task per (shape, half-angle, hand) of a family of planar hands
  (:func:`hand_family`, :func:`make_hand`) and the free hand: the fraction of
  seeded random queries each solves, the switches they need and the robust
  plans' margins (:func:`run_hand_task`, :data:`HAND_ROW_FIELDS`), with the
  same parallelism, resume and failure rows.
* **One writer per file**: the sweep holds a lock on ``out`` (the file
  ``out.lock`` beside it) from before ``resume`` reads it until the last row
  is written; a second sweep on the same ``out`` is refused
  (:class:`~icr_regrasp.core.errors.OutputLockedError`).
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import importlib.util
import io
import logging
import math
import numbers
import os
import sys
import time
import zlib
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from ..core.errors import IcrRegraspError, InvalidInputError, OutputLockedError, ShapeFileError
from ..core.formats import read_text_file
from ..core.options import IMAGE_SUFFIXES
from ..core.tolerance import DEFAULT_TOLERANCE
from ..geometry.polygon import Polygon
from ..geometry.shapes import FAMILIES, builtin, family_members
from ..graph.base import PAIRS
from ..graph.build import switching_graph
from ..grasp.pieces import MAX_EDGES, check_work, half_angle
from ..hand.model import Hand
from ..io.shapefiles import read_shape, shape_files
from ..margins import switch_margins
from ..planning import plan_regrasp

__all__ = ["ROW_FIELDS", "HAND_ROW_FIELDS", "SCHEDULERS", "IMAGE_SUFFIXES", "sweep",
           "resolve_shapes", "run_task", "run_hand_task", "read_results", "HandSpec", "hand_family",
           "make_hand", "draw_queries", "HAND_KEYS", "BASE_ANGLES_DEG"]


SCHEDULERS = ("synchronous", "processes")
"""Named schedulers of :func:`sweep` (any other value is a Dask scheduler address)."""

ROW_FIELDS = [
    "shape", "n", "perimeter", "half_angle_deg",
    "num_nodes", "num_edges", "num_components", "time_nodes", "time_edges",
    "num_switches", "margin_min", "margin_median", "margin_max", "margin_infeasible",
    "time_margins", "margin_status", "status", "error",
]
"""Columns of a sweep row (and of the CSV), in order.

``margin_*`` are absolute lengths (divide by ``perimeter`` for relative
values); ``num_switches`` counts the (edge, axis) switches with a finite
margin, ``margin_infeasible`` those reported infeasible; ``margin_status`` is
empty (margins not asked for) or ``"ok"``.  ``status`` is ``"ok"`` or
``"failed"`` (then ``error`` holds the message).  ``status`` comes after every
number, so a row cut short by a hard kill is recognised and run again.
"""

_INT = {"n", "num_nodes", "num_edges", "num_components", "num_switches", "margin_infeasible",
        "queries", "seed", "admissible", "solvable", "switches_max", "robust_count"}
_FLOAT = {"perimeter", "half_angle_deg", "time_nodes", "time_edges", "margin_min",
          "margin_median", "margin_max", "time_margins", "link", "separation", "gap",
          "reach_mean", "switches_median", "switches_mean", "extra_median", "extra_mean",
          "robust_min", "robust_median",
          "robust_max", "time_graph", "time_fewest", "time_robust"}
_STATUSES = ("ok", "failed")


# ---------------------------------------------------------------- the task
def run_task(name, vertices, half_angle_deg, margins=False, *, max_edges=MAX_EDGES,
             max_work=None) -> dict:
    """One sweep row: build the switching graph of one shape at one half-angle.

    This is what a Dask worker runs.  Bad input (an error of this package:
    the same on every attempt) gives a failed row at once; other errors
    propagate (the caller retries and reports them); a failure of the margin
    computation keeps the counts and marks the row failed with the message.

    Examples
    --------
    >>> row = run_task("square", [[0, 0], [1, 0], [1, 1], [0, 1]], 10.0)
    >>> row["num_nodes"], row["num_edges"], row["num_components"], row["status"]
    (4, 0, 4, 'ok')
    """
    try:
        poly = Polygon(vertices, name=name)
        if max_edges is None or poly.n <= max_edges:
            check_work(poly, float(half_angle_deg), max_work)
        sg = switching_graph(poly, float(half_angle_deg), max_edges=max_edges)
    except IcrRegraspError as err:  # deterministic: retrying gives the same answer
        return _failed_row(name, half_angle_deg, f"{type(err).__name__}: {err} (not retried: "
                           "the input gives this error every time)", n=len(vertices))
    row = _empty_row(name, half_angle_deg)
    row.update(sg.table_row())
    # the requested angle names the row (the graph's own value went through radians)
    row.update(half_angle_deg=float(half_angle_deg), perimeter=poly.perimeter)
    row["status"] = "ok"
    if margins:
        try:
            row.update(_margin_stats(sg))
        except Exception as err:  # reported in the row, never hidden
            row.update(status="failed", margin_status="error",
                       error=f"margins: {type(err).__name__}: {err}")
    return row


def _margin_stats(sg) -> dict:
    t0 = time.perf_counter()
    res = switch_margins(sg)
    seconds = time.perf_counter() - t0
    vals = np.array([r.value for r in res.values() if r.status != "infeasible"], dtype=float)
    out = {"num_switches": int(len(vals)), "margin_infeasible": int(len(res) - len(vals)),
           "time_margins": seconds, "margin_status": "ok"}
    if len(vals):
        out.update(margin_min=float(vals.min()), margin_median=float(np.median(vals)),
                   margin_max=float(vals.max()))
    return out


def _empty_row(name, angle) -> dict:
    row = dict.fromkeys(ROW_FIELDS)
    row.update(shape=name, half_angle_deg=float(angle), margin_status="", error="")
    return row


def _failed_row(name, angle, message, n=None, perimeter=None) -> dict:
    row = _empty_row(name, angle)
    row.update(status="failed", error=message, n=n, perimeter=perimeter)
    return row


# ---------------------------------------------------------------- the hand-reach experiment
HAND_ROW_FIELDS = [
    "shape", "n", "perimeter", "half_angle_deg", "hand", "link", "separation", "gap",
    "reach_mean", "num_nodes", "num_edges", "num_components", "queries", "seed",
    "admissible", "solvable", "switches_median", "switches_mean", "switches_max",
    "switch_counts", "extra_median", "extra_mean", "extra_counts", "robust_count", "robust_min",
    "robust_median", "robust_max", "robust_margins", "time_graph", "time_fewest", "time_robust",
    "robust_status", "status", "error",
]
"""Columns of a hand-reach row (:func:`run_hand_task`, ``sweep(..., hands=)``), in order.

``hand`` names the hand (:attr:`HandSpec.label`); ``link`` is each link's length
over the object's diameter ``D`` (empty for the free hand), ``separation`` the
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

HAND_KEYS = ("links", "sep", "gap")
"""The keys of a hand family spec (:func:`hand_family`)."""

DEFAULT_GAP = 0.15
BASE_ANGLES_DEG = (-90.0, 30.0, 150.0)
"""Directions of the three bases from the object's centroid (finger 1 below, then counter-clockwise)."""


class HandSpec(NamedTuple):
    """One hand of the family: each link ``link·D`` (``None``: the free hand), ``d = separation·L``.

    Examples
    --------
    >>> HandSpec(0.4, 0.05).label, HandSpec(None).label
    ('l=0.4D d=0.05L gap=0.15D', 'free')
    """

    link: float | None
    separation: float = 0.0
    gap: float = DEFAULT_GAP

    @property
    def label(self) -> str:
        """The name of the hand in rows and tables."""
        if self.link is None:
            return "free"
        return f"l={self.link:g}D d={self.separation:g}L gap={self.gap:g}D"


def hand_family(spec) -> list:
    """The hands of the hand-reach experiment: the free hand, then every (link, separation).

    ``spec`` is a string ``"links=0.3,0.4 sep=0,0.1 gap=0.15"`` (items
    separated by spaces or ``;``), a list of such items (the command line's
    ``--hands``), a dict ``{"links": [...], "sep": [...], "gap": g}`` or a
    list of :class:`HandSpec`.  ``links`` (required) are the link lengths
    over the object's diameter ``D`` (both links of every finger alike),
    ``sep`` (default ``0``) the minimum separations over the perimeter ``L``
    (each in ``[0, 1/3)``), ``gap`` (default ``0.15``) how far outside the
    object's circumcircle about its centroid the bases stand, over ``D``.

    Raises
    ------
    InvalidInputError
        For an unknown key, a missing ``links``, or a value out of range.

    Examples
    --------
    >>> [h.label for h in hand_family("links=0.4,0.6 sep=0.1")]
    ['free', 'l=0.4D d=0.1L gap=0.15D', 'l=0.6D d=0.1L gap=0.15D']
    """
    if isinstance(spec, (list, tuple)) and spec and all(isinstance(h, HandSpec) for h in spec):
        out = list(spec)
    else:
        items = _spec_items(spec)
        links = _spec_numbers(items, "links", None, lambda x: x > 0, "> 0")
        seps = _spec_numbers(items, "sep", [0.0], lambda x: 0 <= x < 1 / 3, "in [0, 1/3)")
        gaps = _spec_numbers(items, "gap", [DEFAULT_GAP], lambda x: x > 0, "> 0")
        if len(gaps) != 1:
            raise InvalidInputError(f"hands: give one gap, got {gaps}")
        out = [HandSpec(None)] + [HandSpec(lk, s, gaps[0]) for s in seps for lk in links]
    if not any(h.link is None for h in out):
        out.insert(0, HandSpec(None))
    return list(dict.fromkeys(out))


def _spec_items(spec) -> dict:
    if isinstance(spec, dict):
        items = dict(spec)
    else:
        if isinstance(spec, str):
            spec = [spec]
        if not isinstance(spec, (list, tuple)) or not all(isinstance(t, str) for t in spec):
            raise InvalidInputError(f"hands must be a spec string like 'links=0.3,0.5 sep=0,0.1', "
                                    f"a dict or a list of HandSpec, got {spec!r}")
        items = {}
        for tok in " ".join(spec).replace(";", " ").split():
            key, eq, val = tok.partition("=")
            if not eq or not val:
                raise InvalidInputError(f"hands: {tok!r} is not KEY=V1,V2,... (keys: "
                                        f"{', '.join(HAND_KEYS)})")
            if key in items:
                raise InvalidInputError(f"hands: {key!r} is given twice")
            items[key] = val.split(",")
    unknown = sorted(set(map(str, items)) - set(HAND_KEYS))
    if unknown:
        raise InvalidInputError(f"hands: unknown key(s) {unknown}; the keys are "
                                f"{', '.join(HAND_KEYS)}")
    if "links" not in items:
        raise InvalidInputError("hands: give the link lengths, e.g. links=0.3,0.4,0.5 "
                                "(each link over the object's diameter)")
    return items


def _spec_numbers(items, key, default, ok, rule):
    if key not in items:
        return default
    vals = items[key]
    if isinstance(vals, (str, numbers.Real)):
        vals = [vals]
    out = []
    for v in vals:
        try:
            x = float(v)
        except (TypeError, ValueError) as err:
            raise InvalidInputError(f"hands: {key} must be numbers, got {v!r}") from err
        if isinstance(v, bool) or not math.isfinite(x) or not ok(x):
            raise InvalidInputError(f"hands: each {key} must be {rule}, got {v!r}")
        out.append(x)
    if not out:
        raise InvalidInputError(f"hands: give at least one {key}")
    return list(dict.fromkeys(out))


def make_hand(polygon, spec) -> Hand:
    """The planar hand of ``spec`` for ``polygon`` (``Hand.free()`` for the free spec).

    Three two-link fingers, both links ``spec.link · D`` long (``D`` the
    object's diameter); their bases stand at the directions
    :data:`BASE_ANGLES_DEG` from the object's centroid, at the distance
    ``R + spec.gap · D`` (``R`` the largest distance of a vertex from the
    centroid); links may not enter the object; ``d = spec.separation · L``.

    Examples
    --------
    >>> from icr_regrasp.io.shapefiles import load_shape
    >>> h = make_hand(load_shape("builtin:square"), HandSpec(0.6, 0.1))
    >>> h.kind, round(h.min_separation, 6), round(h.reach_fraction(1), 3)
    ('planar', 0.4, 0.5)
    """
    spec = HandSpec(*spec)
    if spec.link is None:
        return Hand.free(perimeter=polygon.perimeter, tolerance=polygon.tolerance)
    shp = polygon.to_shapely()
    c = np.array(shp.centroid.coords[0])
    R = float(np.max(np.linalg.norm(polygon.vertices - c, axis=1)))
    D = float(polygon.diameter)
    ang = np.radians(BASE_ANGLES_DEG)
    bases = c + (R + spec.gap * D) * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    ln = spec.link * D
    return Hand.planar(polygon, bases=bases.tolist(), links=[(ln, ln)] * 3,
                       min_separation=spec.separation * polygon.perimeter)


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


_MAX_BATCHES = 200


def run_hand_task(name, vertices, half_angle_deg, spec, queries=100, seed=0, robust=True, *,
                  max_edges=MAX_EDGES, max_work=None) -> dict:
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
    >>> row = run_hand_task("square", [[0, 0], [4, 0], [4, 4], [0, 4]], 15.0, (0.6, 0.0),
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
        return _failed_hand_row(name, half_angle_deg, spec, f"{type(err).__name__}: {err} (not "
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


def _failed_hand_row(name, angle, spec, message, n=None) -> dict:
    row = _empty_hand_row(name, angle, spec)
    row.update(status="failed", error=message, n=n)
    return row


# ---------------------------------------------------------------- shapes
class _Job:
    """One shape of a sweep: a name and its vertices, or the error that loading it gave."""

    __slots__ = ("name", "vertices", "error")

    def __init__(self, name, vertices=None, error=None):
        self.name, self.vertices, self.error = str(name), vertices, error


def resolve_shapes(shapes, *, sizes=None, tolerance=DEFAULT_TOLERANCE, max_edges=None) -> list:
    """Expand shape specs into ``(name, vertices)`` jobs, in order.

    A spec is ``builtin:FAMILY`` (the family at each of ``sizes``, default
    :data:`~icr_regrasp.geometry.shapes.DEFAULT_SIZES`), ``builtin:NAME``, a folder
    (every shape file in it, see :func:`~icr_regrasp.io.shapefiles.load_folder`), a
    shape file, a :class:`~icr_regrasp.geometry.polygon.Polygon`, or a pair
    ``(name, vertices)`` (not validated here: a bad ring fails in its task).

    Returns a list of ``(name, vertices_or_None, error_or_None)``: a file in a
    folder that cannot be read gives its error instead of vertices, so the
    sweep reports it.

    Raises
    ------
    InvalidInputError
        For an unknown ``builtin:`` name, a path that does not exist, an
        unreadable single file, or two shapes with the same name.

    Examples
    --------
    >>> [name for name, _, _ in resolve_shapes(["builtin:star", "builtin:square"], sizes=[16, 32])]
    ['star-16', 'star-32', 'square']
    """
    if isinstance(shapes, (str, os.PathLike, Polygon)):
        shapes = [shapes]
    jobs = []
    for spec in shapes:
        if isinstance(spec, Polygon):
            jobs.append(_Job(spec.name, spec.vertices))
        elif isinstance(spec, (tuple, list)) and len(spec) == 2 and isinstance(spec[0], str):
            jobs.append(_Job(spec[0], np.asarray(spec[1], dtype=float).tolist()))
        elif isinstance(spec, (str, os.PathLike)):
            s = os.fsdecode(spec)
            if s.startswith("builtin:"):
                key = s[len("builtin:"):]
                names = (family_members(key, sizes, max_edges=max_edges) if key in FAMILIES
                         else [key])
                jobs += [_Job(nm, builtin(nm, tolerance=tolerance, max_edges=max_edges).vertices)
                         for nm in names]
            elif Path(s).is_dir():
                files = shape_files(s)
                if not files:
                    raise InvalidInputError(f"no shape files in folder {s!r}")
                for f in files:
                    try:
                        jobs.append(_Job(f.stem, read_shape(f, name=f.stem, tolerance=tolerance).vertices))
                    except IcrRegraspError as err:
                        jobs.append(_Job(f.stem, error=f"{type(err).__name__}: {err}"))
            elif s.lower().endswith(IMAGE_SUFFIXES):
                raise InvalidInputError(
                    f"{s!r} is an image; a sweep reads outlines (JSON, CSV, WKT, SVG): trace it "
                    "with ir.from_image(path) and pass the polygon (or save it as JSON)")
            elif Path(s).exists():
                P = read_shape(s, tolerance=tolerance)
                jobs.append(_Job(P.name, P.vertices))
            else:
                raise InvalidInputError(f"no such shape file or folder: {s!r} "
                                        "(use builtin:NAME or builtin:FAMILY for built-in shapes)")
        else:
            raise InvalidInputError(f"a sweep shape is a spec string, a Polygon or (name, vertices), "
                                    f"got {type(spec).__name__}")
    seen, dups = set(), set()
    for j in jobs:
        (dups if j.name in seen else seen).add(j.name)
    if dups:
        raise InvalidInputError(
            f"two shapes share the name(s) {sorted(dups)}; rows are keyed by name: give each shape "
            "once (e.g. leave out builtin:NAME when its family or a folder already has it, or "
            "rename one of the files)")
    return [(j.name, None if j.vertices is None else np.asarray(j.vertices).tolist(), j.error)
            for j in jobs]


# ---------------------------------------------------------------- CSV
_REQUIRED = ("shape", "half_angle_deg", "status")
_OK_NUMBERS = ("n", "num_nodes", "num_edges", "num_components")
_HAND_OK_NUMBERS = ("n", "num_nodes", "num_edges", "queries", "admissible", "solvable")


def read_results(path, *, max_bytes=None, fields=None) -> list[dict]:
    """The complete rows of a sweep CSV, typed (ints, floats, ``None`` for empty).

    A row whose ``status`` is neither ``"ok"`` nor ``"failed"`` (cut short by
    a kill), or whose shape, half-angle or (for ``ok`` rows) counts do not
    parse, is left out (so a resumed sweep runs it again).  A CSV of the
    hand-reach experiment (a ``hand`` column) gives rows of
    :data:`HAND_ROW_FIELDS`; ``fields`` (:data:`ROW_FIELDS` or
    :data:`HAND_ROW_FIELDS`) insists on one kind.

    Raises
    ------
    ShapeFileError
        If the file is not a sweep's CSV (its header lacks the sweep columns),
        is of the other kind than ``fields``, is binary, or is malformed CSV.
    TooLargeError
        If the file is larger than the input size limit (64 MiB by default).
    """
    text = read_text_file(path, "sweep results file", max_bytes=max_bytes)
    label = str(path)
    if not text.strip():   # an empty file holds no rows
        return []
    if "\x00" in text:
        raise ShapeFileError(f"{label!r} is not a sweep's CSV (it holds binary data)")
    reader = csv.DictReader(io.StringIO(text, newline=""))
    try:
        header = reader.fieldnames or []
        missing = [f for f in _REQUIRED if f not in header]
        if missing:
            raise ShapeFileError(
                f"{label!r} is not a sweep's CSV: its first line lacks the column(s) "
                f"{', '.join(missing)} (refusing to overwrite it; choose another --out)")
        is_hand = "hand" in header
        if fields is not None and is_hand != (list(fields) == HAND_ROW_FIELDS):
            kind = "the hand-reach experiment's (hands)" if is_hand else "a graph sweep's (no hands)"
            raise ShapeFileError(
                f"{label!r} holds {kind} rows, not the rows of this sweep (refusing to overwrite "
                "it; choose another --out)")
        fields = HAND_ROW_FIELDS if is_hand else ROW_FIELDS
        rows = []
        old = csv.field_size_limit()
        csv.field_size_limit(max(old, len(text) + 1))
        try:
            raws = list(reader)
        finally:
            csv.field_size_limit(old)
    except csv.Error as err:
        raise ShapeFileError(f"{label!r} is not a readable sweep CSV: {err}") from err
    ok_numbers = _HAND_OK_NUMBERS if is_hand else _OK_NUMBERS
    for raw in raws:
        if raw.get("status") not in _STATUSES:
            continue
        row = dict.fromkeys(fields)
        for k, v in raw.items():
            if k is None or k not in row or not isinstance(v, str):
                continue
            row[k] = _typed(k, v)
        if not row["shape"] or row["half_angle_deg"] is None or not np.isfinite(row["half_angle_deg"]):
            continue
        if is_hand and not row["hand"]:
            continue
        if row["status"] == "ok" and any(row[k] is None for k in ok_numbers):
            continue
        rows.append(row)
    return rows


def _typed(key, text):
    if text is None:
        return None
    if key in _INT or key in _FLOAT:
        if text == "":
            return None
        try:
            return int(text) if key in _INT else float(text)
        except ValueError:
            return None
    return text


class _Lock:
    """An exclusive lock on the results file ``path`` (the file ``path.lock``, flock'ed).

    The operating system releases it when the process ends, however it ends.
    The lock file is removed on release; a writer that locked a lock file
    removed meanwhile tries again, so two writers never both hold the lock.
    """

    def __init__(self, path):
        self.path = Path(str(path) + ".lock")
        self.fd = None
        try:
            import fcntl
        except ImportError:  # no flock (Windows): no lock
            return
        for _ in range(100):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                raise OutputLockedError(
                    f"another sweep is writing {str(path)!r} (it holds {str(self.path)!r}); "
                    "wait for it to finish or choose another --out") from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self.fd = fd
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
                return
            os.close(fd)  # the file was removed by the writer that just finished: again
        raise OutputLockedError(f"cannot lock {str(self.path)!r}")

    def release(self):
        if self.fd is not None:
            try:
                os.unlink(self.path)
            except FileNotFoundError:
                pass
            os.close(self.fd)
            self.fd = None


class _Writer:
    """Appends rows to the CSV, flushed to disk after each row."""

    def __init__(self, path, *, keep=(), fields=None):
        self.path = Path(path)
        self.fields = fields = list(ROW_FIELDS if fields is None else fields)
        tmp = self.path.with_name(self.path.name + ".tmp")
        try:
            with open(tmp, "w", newline="", encoding="utf-8") as fh:  # header + kept rows, atomically
                w = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
                w.writeheader()
                for r in keep:
                    w.writerow(_csv_row(r, fields))
            os.replace(tmp, self.path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        self.fh = open(self.path, "a", newline="", encoding="utf-8")
        self.w = csv.DictWriter(self.fh, fieldnames=fields, extrasaction="ignore")

    def write(self, row):
        self.w.writerow(_csv_row(row, self.fields))
        self.fh.flush()
        os.fsync(self.fh.fileno())

    def close(self):
        self.fh.close()


def _csv_row(row, fields=ROW_FIELDS):
    return {k: ("" if row.get(k) is None else (repr(row[k]) if isinstance(row[k], float) else row[k]))
            for k in fields}


def _key(name, angle, hand=None):
    key = (str(name), round(float(angle), 9))
    return key if hand is None else key + (str(hand),)


def _row_key(row):
    return _key(row["shape"], row["half_angle_deg"], row.get("hand") if "hand" in row else None)


class _Task:
    """One task of a sweep: the function a worker runs, its arguments, and the row if it fails."""

    __slots__ = ("key", "label", "fn", "args", "kwargs", "failed")

    def __init__(self, key, label, fn, args, kwargs, failed):
        self.key, self.label, self.fn, self.args, self.kwargs = key, label, fn, args, kwargs
        self.failed = failed   # failed(message) -> the failed row

    def run(self):
        return self.fn(*self.args, **self.kwargs)


# ---------------------------------------------------------------- the sweep
def sweep(shapes, half_angles, *, out=None, resume=False, client=None, scheduler=None,
          workers=None, retries=2, margins=False, sizes=None, progress=False,
          tolerance=DEFAULT_TOLERANCE, max_edges=MAX_EDGES, max_work=None, hands=None,
          queries=100, seed=0, robust=True) -> list[dict]:
    """Table I–III rows for every (shape, half-angle) pair, computed in parallel.

    With ``hands``, the hand-reach experiment instead (:func:`run_hand_task`):
    one row per (shape, half-angle, hand) with the fraction of random queries
    that hand solves, the switches they need and the robust plans' margins.

    Parameters
    ----------
    shapes : list
        Shape specs, see :func:`resolve_shapes`.
    half_angles : list of float
        Friction-cone half-angles in degrees.
    out : path, optional
        CSV file; rows are appended as they finish.  Without ``resume`` an
        existing file is replaced.
    resume : bool, default False
        Keep the ``ok`` rows already in ``out`` and run only the other pairs
        (failed rows and rows cut short are run again).
    client : dask.distributed.Client, optional
        Use this client (it is not closed).
    scheduler : str, optional
        ``"tcp://HOST:PORT"`` of a running Dask cluster (needs the ``sweep``
        extra), ``"processes"`` for a local process pool of the standard
        library, or ``"synchronous"`` to run every task in this process, one
        after the other.  Default: a Dask ``LocalCluster`` when Dask is
        installed, else the process pool.
    workers : int, optional
        Workers of the local cluster or pool started when neither ``client``
        nor a scheduler address is given (default: the number of cores).
    retries : int, default 2
        Times a failed task is tried again before it is reported.
    margins : bool, default False
        Add optimal-switch margin statistics (not with ``hands``).
    sizes : list of int, optional
        The ``n`` of each family given as ``builtin:FAMILY``.
    progress : bool, default False
        Show a progress bar on stderr (tqdm's when it is installed, else a
        plain counter), when stderr is a terminal.
    max_edges : int or None, default 5000
        Shapes with more edges give failed rows (``builtin:FAMILY-N`` sizes
        beyond it are refused before anything is generated).
    max_work : int or None
        Pairs whose :func:`~icr_regrasp.grasp.pieces.estimate_work` exceeds this
        many candidate edge pairs give failed rows (``None``: no limit).
    hands : str, list of str, dict or list of HandSpec, optional
        The hand family of the hand-reach experiment (:func:`hand_family`);
        the rows then have the fields :data:`HAND_ROW_FIELDS`.
    queries, seed, robust
        With ``hands``: random queries per (shape, half-angle) (the same for
        every hand), the seed they are drawn with, and whether robust plans
        are made too (see :func:`run_hand_task`).

    Returns
    -------
    list of dict
        One row per pair (fields :data:`ROW_FIELDS`; with ``hands`` one per
        (shape, angle, hand), fields :data:`HAND_ROW_FIELDS`), in the order
        shapes × angles (× hands); rows kept by ``resume`` included.

    Raises
    ------
    InvalidInputError
        For bad specs, an angle outside (0°, 90°), ``resume`` without
        ``out``, a Dask scheduler address or ``client`` without Dask
        installed, or a bad hand family.
    OutputLockedError
        If another sweep is writing ``out``.
    ShapeFileError
        If ``resume`` and ``out`` exists but is not a sweep's CSV (of the
        same kind: with or without ``hands``).

    Examples
    --------
    >>> rows = sweep(["builtin:square", "builtin:star-32"], [10, 20], scheduler="synchronous")
    >>> [(r["shape"], r["half_angle_deg"], r["num_components"]) for r in rows]
    [('square', 10.0, 4), ('square', 20.0, 4), ('star-32', 10.0, 18), ('star-32', 20.0, 6)]
    """
    try:
        angles = list(dict.fromkeys(float(a) for a in half_angles))  # a repeat is one angle
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"half_angles must be numbers: {err}") from err
    if not angles:
        raise InvalidInputError("give at least one half-angle")
    for a in angles:
        half_angle(a)  # validates (0, 90)
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise InvalidInputError(f"retries must be an integer >= 0, got {retries!r}")
    if resume and out is None:
        raise InvalidInputError("resume needs the CSV file given as out")
    if scheduler is not None and client is not None:
        raise InvalidInputError("give either client or scheduler, not both")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise InvalidInputError(f"workers must be an integer >= 1, got {workers!r}")
    if out is not None and Path(out).is_dir():
        raise InvalidInputError(f"out must be a file, {os.fspath(out)!r} is a folder")
    family = None
    if hands is not None:
        if margins:
            raise InvalidInputError("margins go with the graph sweep, not with hands")
        family = hand_family(hands)
        queries = _count(queries, "queries", 1)
        seed = _count(seed, "seed", 0)
    use_dask = client is not None or (scheduler not in SCHEDULERS and
                                      (scheduler is not None or _have_dask()))
    if use_dask and not _have_dask():
        raise InvalidInputError(f"the Dask scheduler {scheduler!r} needs Dask: "
                                "pip install 'icr_regrasp[sweep]'")
    jobs = resolve_shapes(shapes, sizes=sizes, tolerance=tolerance, max_edges=max_edges)
    limits = {"max_edges": max_edges, "max_work": max_work}
    tasks, errors = [], {}
    for name, verts, err in jobs:
        for a in angles:
            if family is None:
                t = _Task(_key(name, a), f"{name}-{a!r}", run_task, (name, verts, a, margins),
                          limits, _failer(_failed_row, name, a, verts))
                tasks.append(t)
                if err is not None:
                    errors[t.key] = err
                continue
            for spec in family:
                t = _Task(_key(name, a, spec.label), f"{name}-{a!r}-{spec.label}", run_hand_task,
                          (name, verts, a, tuple(spec), queries, seed, robust), limits,
                          _failer(_failed_hand_row, name, a, verts, spec))
                tasks.append(t)
                if err is not None:
                    errors[t.key] = err
    fields = ROW_FIELDS if family is None else HAND_ROW_FIELDS

    def keep(row):   # a finished row is kept by resume when it answers this sweep's question
        return row["status"] == "ok" and (family is None or (
            row["queries"] == queries and row["seed"] == seed
            and (not robust or row["robust_status"] == "ok")))

    lock = _Lock(out) if out is not None else None
    try:
        return _sweep_locked(tasks, errors, out, resume, client, scheduler, workers, retries,
                             progress, use_dask, fields, keep)
    finally:
        if lock is not None:
            lock.release()


def _count(x, what, low):
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or x < low:
        raise InvalidInputError(f"{what} must be an integer >= {low}, got {x!r}")
    return int(x)


def _failer(make, name, angle, verts, *extra):
    n = None if verts is None else len(verts)

    def failed(message):
        return make(name, angle, *extra, message, n=n)
    return failed


def _sweep_locked(tasks, errors, out, resume, client, scheduler, workers, retries, progress,
                  use_dask, fields, keep):
    done = {}
    if resume and Path(out).exists():
        done = {_row_key(r): r for r in read_results(out, fields=fields) if keep(r)}
    writer = _Writer(out, keep=list(done.values()), fields=fields) if out is not None else None
    results = dict(done)
    todo = [t for t in tasks if t.key not in done]
    bar = _progress(len(todo), progress)

    def finish(row):
        results[_row_key(row)] = row
        if writer is not None:
            writer.write(row)
        bar.update(1)

    try:
        runnable = []
        for t in todo:
            if t.key in errors:
                finish(t.failed(errors[t.key]))
            else:
                runnable.append(t)
        if runnable:
            if scheduler == "synchronous":
                _run_synchronous(runnable, retries, finish)
            elif use_dask:
                _run_dask(runnable, retries, finish, client=client, scheduler=scheduler,
                          workers=workers)
            else:
                _run_pool(runnable, retries, finish, workers=workers)
    finally:
        bar.close()
        if writer is not None:
            writer.close()
    return [results[t.key] for t in tasks]


def _have_dask():
    """Whether dask.distributed can be imported (the ``sweep`` extra)."""
    try:
        return importlib.util.find_spec("dask.distributed") is not None
    except (ImportError, ValueError):  # dask missing, or a stub without a spec
        return False


def _progress(total, show):
    """tqdm's bar when tqdm is installed, else a plain counter on stderr."""
    if show:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return _Counter(total, show=sys.stderr.isatty())
        return tqdm(total=total, desc="sweep", unit="task", file=sys.stderr, dynamic_ncols=True,
                    disable=not sys.stderr.isatty())
    return _Counter(total, show=False)


class _Counter:
    """A progress counter for a terminal without tqdm (``sweep k/n`` on one line)."""

    def __init__(self, total, *, show=True):
        self.total, self.n, self.show = total, 0, show and total > 0

    def update(self, k=1):
        self.n += k
        if self.show:
            print(f"\rsweep {self.n}/{self.total}", end="", file=sys.stderr, flush=True)

    def close(self):
        if self.show and self.n:
            print(file=sys.stderr, flush=True)


def _describe(err, attempts):
    return f"{type(err).__name__}: {err} (after {attempts} attempt{'s' if attempts > 1 else ''})"


def _run_synchronous(tasks, retries, finish):
    for t in tasks:
        for attempt in range(1, retries + 2):
            try:
                row = t.run()
                break
            except KeyboardInterrupt:
                raise
            except Exception as err:  # retried, then reported as a failed row
                if attempt == retries + 1:
                    row = t.failed(_describe(err, attempt))
        finish(row)


def _run_pool(tasks, retries, finish, *, workers):
    """The tasks on a local process pool (concurrent.futures), each retried ``retries`` times."""
    n = int(workers) if workers else (os.cpu_count() or 1)
    with cf.ProcessPoolExecutor(max_workers=max(1, min(n, len(tasks)))) as pool:
        futures = {pool.submit(t.fn, *t.args, **t.kwargs): (t, 1) for t in tasks}
        try:
            while futures:
                done, _ = cf.wait(list(futures), return_when=cf.FIRST_COMPLETED)
                for fut in done:
                    t, attempt = futures.pop(fut)
                    err = fut.exception()
                    if err is None:
                        finish(fut.result())
                    elif attempt <= retries and not isinstance(err, cf.process.BrokenProcessPool):
                        futures[pool.submit(t.fn, *t.args, **t.kwargs)] = (t, attempt + 1)
                    else:
                        finish(t.failed(_describe(err, attempt)))
        finally:
            for fut in futures:
                fut.cancel()


def _run_dask(tasks, retries, finish, *, client, scheduler, workers):
    from dask.distributed import Client, LocalCluster, as_completed

    own_cluster = own_client = None
    try:
        if client is None:
            if scheduler is not None:
                try:
                    client = own_client = Client(scheduler, timeout="10s")
                except (OSError, ValueError, TypeError) as err:
                    raise InvalidInputError(f"cannot reach the Dask scheduler {scheduler!r}: "
                                            f"{type(err).__name__}: {err}") from err
            else:
                n = int(workers) if workers else (os.cpu_count() or 1)
                own_cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=":0", silence_logs=logging.CRITICAL)
                client = own_client = Client(own_cluster)
        futures = {}
        for t in tasks:
            fut = client.submit(t.fn, *t.args, **t.kwargs, retries=retries, pure=False,
                                key=f"icr-sweep-{t.label}-{time.monotonic_ns()}")
            futures[fut] = t
        try:
            for fut in as_completed(list(futures)):
                t = futures.pop(fut)
                if fut.status == "finished":
                    row = fut.result()
                else:
                    row = t.failed(_describe(fut.exception(), retries + 1))
                fut.release()
                finish(row)
        finally:
            if futures:
                client.cancel(list(futures))
    except KeyboardInterrupt:
        _quiet_dask()  # workers and the scheduler report the interruption: not to the user
        raise
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


def _quiet_dask():
    """Silence distributed's loggers while an interrupted cluster shuts down."""
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


