"""The simulation experiment: do robust plans survive placement noise, does a switch's margin predict it?

:func:`sim_sweep` runs, on the sweep's schedulers (this process, a local
process pool, or Dask — :mod:`~icr_regrasp.experiments.schedulers`), one task
per (shape, half-angle, query): :func:`run_sim_task` draws the shape's seeded
queries (:func:`~icr_regrasp.experiments.hand_reach.draw_queries`, the same
in every task), makes the fewest and the robust plan of its own query and
simulates each (:func:`~icr_regrasp.sim.run.simulate_plan`) under every
placement-noise level ``σ/L``, friction ratio ``μ_sim/μ_plan`` and support of
the :class:`SimStudy`.  One row per (query, plan, σ/L, ratio, support), with
the columns :data:`SIM_ROW_FIELDS`.  Rows are appended to the CSV ``out`` as
tasks finish; ``resume=True`` keeps the tasks whose rows are all there and
``ok`` and runs the others; a task that raises is retried and then reported
by one failed row.

The same query's runs share their placement-noise seed (``seed + query``), so
fewest and robust plans, ratios and supports are compared on the same draws.

Margins: a switch's ICR margin ``t`` here is the margin *at the plan's
contacts*: the smaller of the L∞ ICR sizes
(:func:`~icr_regrasp.grasp.icr.icr_size`) of the two-finger grasps before and
after the switch (kept finger with the released one, kept finger with the
placed one): every placement error below ``t`` in arc length keeps both
grasps force closure.  A plan's bottleneck is its smallest switch margin.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..core.errors import IcrRegraspError, InvalidInputError
from ..core.formats import read_text_file
from ..geometry.polygon import Polygon
from ..graph.base import PAIRS
from ..graph.build import switching_graph
from ..grasp.icr import icr_size
from ..grasp.quality import epsilon_quality
from ..planning import plan_regrasp
from ..sim.config import SimConfig
from ..sim.run import simulate_plan
from ..testing import planar_hand
from .hand_reach import draw_queries
from .inputs import resolve_shapes
from .results import OutputLock, RowWriter
from .schedulers import SCHEDULERS, Task, have_dask, run_dask, run_pool, run_synchronous

__all__ = ["HANDS", "DESIGNS", "PROBES", "SIM_ROW_FIELDS", "SimStudy", "sim_sweep", "run_sim_task",
           "read_sim_results",
           "plan_switch_margins", "plan_switch_epsilons", "wilson_interval", "solvable_queries"]

HANDS = ("free", "planar")      # the hands of a study (SimStudy.hands)
DESIGNS = ("factorial", "one-factor")
PROBES = ("all", "baseline", "none")

SIM_ROW_FIELDS = [
    "shape", "n", "perimeter", "half_angle_deg", "hand", "query", "seed", "start_u", "start_w",
    "goal_u", "goal_w", "objective", "num_steps", "num_switches", "bottleneck",
    "switch_margins", "switch_epsilons", "switch_steps", "noise", "mu_ratio", "support",
    "squeeze", "verdict", "held", "withstood", "switch_withstood", "failed_step", "failed_kind",
    "sim_time", "wall_time", "status", "error",
]
"""Columns of a simulation row (:func:`run_sim_task`), in order.

``hand`` is ``free`` (free fingertips) or ``planar`` (the reference planar
hand :func:`~icr_regrasp.testing.planar_hand`: plans made for it and
simulated with it).  ``bottleneck`` and ``switch_margins`` (space-separated, in
step order) are margins over the perimeter ``L`` (see the module's note);
``switch_epsilons`` each switch's Ferrari–Canny ε at its contacts (L1, the
smaller of its two grasps'); ``switch_steps`` the switches' step indices.
``noise`` is ``σ/L``, ``mu_ratio`` ``μ_sim/μ_plan``.
``verdict`` is ``held``, ``dropped`` or ``unreachable``; ``held`` 1 or 0;
``withstood`` the smallest disturbance withstood after a switch (× squeeze,
empty without switches or without probes), ``switch_withstood`` each
switch's (space-separated, ``nan`` for a switch not reached);
``failed_step``/``failed_kind`` the first failing step (``-1`` the start
grasp) and its kind (``start``, ``switch``, ``align``, ``hold``).
``status`` is ``ok`` or ``failed`` (``error`` holds the message).
"""


@dataclass(frozen=True)
class SimStudy:
    """What :func:`sim_sweep` varies, and how it runs.

    Attributes
    ----------
    queries : int
        Seeded random queries per (shape, half-angle).
    seed : int
        Seed of the queries; query ``i``'s runs use the noise seed ``seed + i``.
    noises : tuple of float
        Placement noise levels ``σ/L``.
    ratios : tuple of float
        Friction ratios ``μ_sim/μ_plan``.
    supports : tuple of str
        ``"palm"`` and/or ``"vertical"``.
    objectives : tuple of str
        Plan objectives (``"fewest"``, ``"robust"``).
    hands : tuple of str
        ``"free"`` (free fingertips) and/or ``"planar"`` (the reference planar
        hand of each shape, :func:`~icr_regrasp.testing.planar_hand`: its
        queries are the first ``queries`` the hand can solve, start held by
        fingers 1 and 2, goal by any two).
    design : {"factorial", "one-factor"}
        ``"factorial"``: every combination of the levels.  ``"one-factor"``:
        the baseline (the first noise, ratio and support) and each other level
        of one factor with the others at the baseline.
    probes : {"all", "baseline", "none"}
        Which runs get the disturbance probes (``"baseline"``: only the
        baseline run of each plan; the others run without, faster).
    config : SimConfig
        The physical set-up (its ``mu_ratio`` is replaced by each ratio).
    retries : int
        Times a task that raised is tried again.

    Examples
    --------
    >>> SimStudy(queries=3).rows_per_query
    16
    >>> st = SimStudy(noises=(0, 1e-3, 1e-2), ratios=(1, 0.6), supports=("palm", "vertical"),
    ...               design="one-factor", hands=("free", "planar"))
    >>> st.runs()  # doctest: +NORMALIZE_WHITESPACE
    [(0.0, 1.0, 'palm'), (0.001, 1.0, 'palm'), (0.01, 1.0, 'palm'), (0.0, 0.6, 'palm'),
     (0.0, 1.0, 'vertical')]
    >>> st.rows_per_query
    20
    >>> SimStudy(noises=(-1.0,))
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: noises must be finite numbers >= 0, got (-1.0,)
    """

    queries: int = 20
    seed: int = 0
    noises: tuple = (0.0, 1e-3, 3e-3, 1e-2)
    ratios: tuple = (1.0, 0.8)
    supports: tuple = ("palm",)
    objectives: tuple = ("fewest", "robust")
    hands: tuple = ("free",)
    design: str = "factorial"
    probes: str = "all"
    config: SimConfig = field(default_factory=SimConfig)
    retries: int = 2

    def __post_init__(self):
        for name, low in (("queries", 1), ("seed", 0), ("retries", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise InvalidInputError(f"{name} must be an integer >= {low}, got {v!r}")
        for name, zero in (("noises", True), ("ratios", False)):
            vals = tuple(float(x) for x in getattr(self, name))
            if not vals or not all(math.isfinite(x) and (x >= 0 if zero else x > 0) for x in vals):
                what = "finite numbers >= 0" if zero else "finite positive numbers"
                raise InvalidInputError(f"{name} must be {what}, got {getattr(self, name)!r}")
            object.__setattr__(self, name, vals)
        for name, allowed in (("supports", ("palm", "vertical")),
                              ("objectives", ("fewest", "robust")), ("hands", HANDS)):
            vals = tuple(getattr(self, name))
            if not vals or any(v not in allowed for v in vals) or len(set(vals)) < len(vals):
                raise InvalidInputError(f"{name} must be distinct values of {allowed}, got {vals!r}")
            object.__setattr__(self, name, vals)
        for name, allowed in (("design", DESIGNS), ("probes", PROBES)):
            if getattr(self, name) not in allowed:
                raise InvalidInputError(f"{name} must be one of {allowed}, "
                                        f"got {getattr(self, name)!r}")

    def runs(self) -> list:
        """The ``(σ/L, μ ratio, support)`` of each run of one plan, the baseline first."""
        base = (self.noises[0], self.ratios[0], self.supports[0])
        if self.design == "factorial":
            return [(n, r, s) for s in self.supports for r in self.ratios for n in self.noises]
        return ([base] + [(n, base[1], base[2]) for n in self.noises[1:]]
                + [(base[0], r, base[2]) for r in self.ratios[1:]]
                + [(base[0], base[1], s) for s in self.supports[1:]])

    @property
    def rows_per_query(self) -> int:
        """Rows of one query: hands × objectives × runs (:meth:`runs`)."""
        return len(self.hands) * len(self.objectives) * len(self.runs())


def _switch_contacts(plan):
    """``(step index, kept, released, placed)`` contact arc lengths of every switch of ``plan``."""
    pos = {int(f): float(x) for f, x in plan.start.items()}
    for k, st in enumerate(plan.steps):
        if st["kind"] == "align":
            f, g = (int(x) for x in st["fingers"])
            pos[f], pos[g] = (float(v) for v in st["path"][-1])
            continue
        keep, rel, place = int(st["keep"]), int(st["release"]), int(st["place"])
        yield k, pos[keep], pos[rel], float(st["at"])
        del pos[rel]
        pos[place] = float(st["at"])


def plan_switch_margins(sg, plan) -> list:
    """``(step index, margin)`` of every switch of ``plan`` at its contacts (absolute length).

    The margin is the smaller L∞ ICR size of the grasps (kept, released) and
    (kept, placed) at the switch (see the module's note); ``sg`` is the free
    fingers' graph of the plan's shape and angle (also for a hand's plan: the
    ICR size is a property of the two contacts).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 20)
    >>> plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    >>> m = plan_switch_margins(sg, plan)
    >>> len(m) == plan.num_switches and all(t > 0 for _, t in m)
    True
    """
    return [(k, min(float(icr_size(sg, c, x)), float(icr_size(sg, c, y))))
            for k, c, x, y in _switch_contacts(plan)]


def plan_switch_epsilons(polygon, half_angle_deg, plan) -> list:
    """``(step index, ε)`` of every switch of ``plan``: the smaller Ferrari–Canny ε (L1,
    :func:`~icr_regrasp.grasp.quality.epsilon_quality`) of its two grasps at its contacts.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 20)
    >>> plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    >>> e = plan_switch_epsilons(sg.polygon, 20, plan)
    >>> len(e) == plan.num_switches and all(x > 0 for _, x in e)
    True
    """
    sw = list(_switch_contacts(plan))
    if not sw:
        return []
    k, c, x, y = (np.array(v) for v in zip(*sw))
    e = np.minimum(epsilon_quality(polygon, half_angle_deg, c, x),
                   epsilon_quality(polygon, half_angle_deg, c, y))
    return list(zip(k.tolist(), e.tolist()))


def solvable_queries(sg, k, *, seed=0, name="", grasps=None) -> tuple:
    """The first ``k`` of the seeded queries (:func:`draw_queries`) whose start and goal connect.

    Candidates are drawn ten at a time per wanted query from the force-closure
    set ``grasps`` (default ``sg.grasps``; a hand's graph is given the free
    graph's), the same for the same shape, angle and seed.  Free fingers: a
    query is kept when a node of its start (either finger order) and a node of
    its goal lie in one component of ``sg``.  A hand's graph: its start is held
    by fingers 1 and 2 (``{1: u, 2: w}``) and its goal by any two fingers.

    Raises
    ------
    InvalidInputError
        If fewer than ``k`` of ``10 k`` candidates are solvable.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> s, g = solvable_queries(ir.switching_graph("builtin:star-40", 20), 3, name="star")
    >>> s.shape, g.shape
    ((3, 2), (3, 2))
    """
    starts, goals = draw_queries(sg.grasps if grasps is None else grasps, 10 * int(k),
                                 seed=seed, name=name)
    comp = np.full(sg.num_nodes + 1, -1, dtype=np.int64)      # comp[-1] = -1: no node
    for c, cc in enumerate(sg.components):
        comp[list(cc)] = c

    def at(space, uw, i, j):
        return comp[space.nodes_at(uw[:, i], uw[:, j])]
    orders = ((0, 1), (1, 0))
    if sg.hand is None:
        s_c = [at(sg, starts, i, j) for i, j in orders]
        g_c = [at(sg, goals, i, j) for i, j in orders]
    else:
        s_c = [at(sg.spaces[(1, 2)], starts, 0, 1)]
        g_c = [at(sg.spaces[p], goals, i, j) for p in PAIRS for i, j in orders]
    ok = np.zeros(len(starts), bool)
    for x in s_c:
        for y in g_c:
            ok |= (x >= 0) & (x == y)
    keep = np.flatnonzero(ok)[:int(k)]
    if len(keep) < k:
        raise InvalidInputError(f"only {len(keep)} of {10 * int(k)} random queries of "
                                f"{name or 'the shape'} are solvable; {k} were asked for")
    return starts[keep], goals[keep]


def run_sim_task(name, vertices, half_angle_deg, query, study) -> list:
    """The rows of one query of one shape at one half-angle (see the module's description).

    Bad input (an error of this package) gives one failed row per hand at once
    (the other hands' rows are kept); other errors propagate (the scheduler
    retries them).

    Examples
    --------
    >>> st = SimStudy(queries=2, noises=(0.0,), ratios=(1.0,), objectives=("fewest",),
    ...               config=SimConfig(disturb=False))
    >>> rows = run_sim_task("square", [[0, 0], [1, 0], [1, 1], [0, 1]], 20.0, 0, st)
    >>> len(rows), rows[0]["objective"], rows[0]["status"]
    (1, 'fewest', 'ok')
    """
    angle = float(half_angle_deg)
    try:
        poly = Polygon(vertices, name=name)
        sg = switching_graph(poly, angle)
    except IcrRegraspError as err:
        return [failed_sim_row(name, angle, query, _fixed(err), hand=h) for h in study.hands]
    rows = []
    for hname in study.hands:
        try:
            hand, plans, s, g = _plans(poly, sg, angle, hname, int(query), study)
        except IcrRegraspError as err:
            rows.append(failed_sim_row(name, angle, query, _fixed(err), hand=hname))
            continue
        case = {"hand": hname, "query": int(query), "start": s, "goal": g}
        rows.extend(_simulate_plans(poly, sg, hand, plans, case, study))
    return rows


def _fixed(err):
    return (f"{type(err).__name__}: {err} (not retried: the input gives this error every time)")


def _plans(poly, sg, angle, hname, query, study):
    """The hand, the plans by objective and the query of one hand's runs."""
    # the reference hand with the simulated fingertips' radius (in shape units): its reach
    # is computed for the fingertip centres the simulation drives
    tip = study.config.radius * poly.diameter / study.config.size
    hand = None if hname == "free" else planar_hand(poly, tip_radius=tip)
    hg = sg if hand is None else switching_graph(poly, angle, hand=hand)
    starts, goals = solvable_queries(hg, study.queries, seed=study.seed,
                                     name=f"{poly.name}@{angle!r}", grasps=sg.grasps)
    s, g = (float(x) for x in starts[query]), (float(x) for x in goals[query])
    s, g = tuple(s), tuple(g)
    start = s if hand is None else {1: s[0], 2: s[1]}
    plans = {obj: plan_regrasp(hg, start, g, objective=obj) for obj in study.objectives}
    return hand, plans, s, g


def _simulate_plans(poly, sg, hand, plans, case, study):   # noqa: PLR0913 - one task's inputs
    L, angle, query = poly.perimeter, sg.half_angle_deg, case["query"]
    s, g = case["start"], case["goal"]
    runs = study.runs()
    rows = []
    for obj, plan in plans.items():
        margins = plan_switch_margins(sg, plan)
        eps = plan_switch_epsilons(poly, angle, plan)
        base = dict.fromkeys(SIM_ROW_FIELDS)
        base.update(shape=poly.name, n=poly.n, perimeter=L, half_angle_deg=angle, hand=case["hand"],
                    query=query, seed=study.seed + query, start_u=s[0], start_w=s[1],
                    goal_u=g[0], goal_w=g[1], objective=obj, num_steps=len(plan.steps),
                    num_switches=plan.num_switches,
                    bottleneck=min(t for _, t in margins) / L if margins else None,
                    switch_margins=" ".join(f"{t / L:.6g}" for _, t in margins),
                    switch_epsilons=" ".join(f"{e:.6g}" for _, e in eps),
                    switch_steps=" ".join(str(k) for k, _ in margins), error="")
        for i, (noise, ratio, support) in enumerate(runs):
            probe = study.probes == "all" or (study.probes == "baseline" and i == 0)
            cfg = replace(study.config, mu_ratio=ratio,
                          disturb=bool(study.config.disturb and probe))
            r = simulate_plan(poly, plan, hand=hand, support=support, noise=noise,
                              seed=study.seed + query, config=cfg)
            out = _outcome(r, plan)
            got = {int(d["step"]): d["withstood"] for d in r.disturbances}
            probed = cfg.disturb and r.verdict != "unreachable"    # unreachable: not simulated
            out["switch_withstood"] = (" ".join(f"{got.get(k, math.nan):.6g}" for k, _ in margins)
                                       if probed else "")
            rows.append(dict(base, **out, noise=noise, mu_ratio=ratio, support=support))
    return rows


def _outcome(r, plan) -> dict:
    k = r.failed_step
    kind = None if k is None else ("start" if k < 0 else (
        "hold" if k >= len(plan.steps) else plan.steps[k]["kind"]))
    return {"squeeze": r.options.get("squeeze"), "verdict": r.verdict, "held": int(r.held),
            "withstood": r.withstood, "failed_step": k, "failed_kind": kind,
            "sim_time": r.sim_time, "wall_time": r.wall_time, "status": "ok"}


def failed_sim_row(name, angle, query, message, *, hand="free") -> dict:
    """The one row of a task that failed: ``status="failed"``, ``error=message``.

    Examples
    --------
    >>> failed_sim_row("square", 20, 3, "boom")["status"]
    'failed'
    """
    row = dict.fromkeys(SIM_ROW_FIELDS)
    row.update(shape=name, half_angle_deg=float(angle), hand=hand, query=int(query),
               status="failed", error=message)
    return row


def sim_sweep(shapes, half_angles, *, study=None, out=None, resume=False, scheduler=None,
              workers=None, sizes=None) -> list:
    """The simulation experiment over shapes × half-angles × queries, on the sweep's schedulers.

    Parameters
    ----------
    shapes : list
        Shape specs (:func:`~icr_regrasp.experiments.inputs.resolve_shapes`).
    half_angles : list of float
    study : SimStudy, optional
        Queries, noise levels, friction ratios, supports, objectives, set-up.
    out : path, optional
        CSV file; rows are appended as their tasks finish.
    resume : bool
        Keep the tasks of ``out`` whose rows are all ``ok`` and run the rest.
    scheduler : str or dask.distributed.Client, optional
        ``"synchronous"``, ``"processes"`` (a local pool), a Dask scheduler
        address or client; default a Dask ``LocalCluster`` when Dask is
        installed, else the process pool (as :func:`~icr_regrasp.sweep`).
    workers : int, optional
        Workers of a local pool or cluster.
    sizes : list of int, optional
        The ``n`` of ``builtin:FAMILY`` specs.

    Returns
    -------
    list of dict
        The rows (:data:`SIM_ROW_FIELDS`), by shape, angle, query.

    Examples
    --------
    >>> st = SimStudy(queries=1, noises=(0.0,), ratios=(1.0,), objectives=("fewest",),
    ...               config=SimConfig(disturb=False))
    >>> rows = sim_sweep(["builtin:square"], [20], study=st, scheduler="synchronous")
    >>> [(r["shape"], r["query"], r["verdict"]) for r in rows]
    [('square', 0, 'held')]
    """
    study = study or SimStudy()
    if resume and out is None:
        raise InvalidInputError("resume needs the CSV file given as out")
    angles = list(dict.fromkeys(float(a) for a in half_angles))
    client = scheduler if scheduler is not None and not isinstance(scheduler, str) else None
    address = scheduler if isinstance(scheduler, str) else None
    use_dask = client is not None or (address not in SCHEDULERS and (address is not None
                                                                     or have_dask()))
    if use_dask and not have_dask():
        raise InvalidInputError(f"the Dask scheduler {address!r} needs Dask")
    tasks = []
    for name, verts, err in resolve_shapes(shapes, sizes=sizes):
        if err is not None:
            raise InvalidInputError(f"{name}: {err}")
        for a in angles:
            for q in range(study.queries):
                tasks.append(Task((name, round(a, 9), q), f"sim-{name}-{a!r}-{q}", run_sim_task,
                                  (name, verts, a, q, study), {},
                                  _failer(name, a, q, study.hands)))
    lock = OutputLock(out) if out is not None else None
    try:
        done = _done_tasks(out, study) if resume and Path(out).exists() else {}
        writer = RowWriter(out, keep=[r for rs in done.values() for r in rs],
                           fields=SIM_ROW_FIELDS) if out is not None else None
        results = dict(done)

        def finish(rows):
            rows = rows if isinstance(rows, list) else [rows]
            results[_task_key(rows[0])] = rows
            for r in rows:
                if writer is not None:
                    writer.write(r)
        # query-major: a run stopped early has the first queries of every shape
        todo = sorted((t for t in tasks if t.key not in done), key=lambda t: (t.key[2], t.key[:2]))
        try:
            if todo:
                _run(todo, study.retries, finish, address, client, workers, use_dask)
        finally:
            if writer is not None:
                writer.close()
    finally:
        if lock is not None:
            lock.release()
    return [r for t in tasks for r in results.get(t.key, [])]


def _run(tasks, retries, finish, address, client, workers, use_dask):
    if address == "synchronous":
        run_synchronous(tasks, retries, finish)
    elif use_dask:
        run_dask(tasks, retries, finish, client=client, scheduler=address, workers=workers)
    else:
        run_pool(tasks, retries, finish, workers=workers)


def _failer(name, angle, query, hands):
    def failed(message):
        return [failed_sim_row(name, angle, query, message, hand=h) for h in hands]
    return failed


def _task_key(row):
    return (str(row["shape"]), round(float(row["half_angle_deg"]), 9), int(row["query"]))


def _done_tasks(out, study) -> dict:
    """Tasks of ``out`` with all their rows ``ok`` for this study's levels (kept by resume)."""
    want = {(h, o, float(n), float(r), s) for h in study.hands for o in study.objectives
            for n, r, s in study.runs()}
    groups = {}
    for r in read_sim_results(out):
        if r["status"] == "ok" and r["seed"] == study.seed + r["query"]:
            groups.setdefault(_task_key(r), []).append(r)
    return {k: rs for k, rs in groups.items()
            if {(r["hand"], r["objective"], r["noise"], r["mu_ratio"], r["support"])
                for r in rs} >= want and len(rs) >= len(want)}


_INT = {"n", "query", "seed", "num_steps", "num_switches", "held", "failed_step"}
_TEXT = {"shape", "hand", "objective", "switch_margins", "switch_epsilons", "switch_steps",
         "support", "verdict", "switch_withstood", "failed_kind", "status", "error"}
_BLANK = {"error", "switch_margins", "switch_epsilons", "switch_steps", "switch_withstood"}


def read_sim_results(path) -> list:
    """The complete rows of a simulation sweep's CSV, typed (``None`` for empty cells).

    Rows whose ``status`` is neither ``ok`` nor ``failed`` (cut short) are left out.

    Raises
    ------
    ShapeFileError
        If the file is not readable text.
    InvalidInputError
        If its header is not :data:`SIM_ROW_FIELDS`.
    """
    text = read_text_file(path, "simulation results file")
    reader = csv.DictReader(io.StringIO(text, newline=""))
    if reader.fieldnames and list(reader.fieldnames) != SIM_ROW_FIELDS:
        raise InvalidInputError(f"{os.fspath(path)!r} is not a simulation sweep's CSV "
                                "(refusing to overwrite it; choose another out)")
    rows = []
    for raw in reader:
        if raw.get("status") not in ("ok", "failed"):
            continue
        row = {}
        for k in SIM_ROW_FIELDS:
            v = raw.get(k)
            if v is None or v == "":
                row[k] = "" if k in _BLANK else None
            elif k in _TEXT:
                row[k] = v
            elif k in _INT:
                row[k] = int(v)
            else:
                row[k] = float(v)
        rows.append(row)
    return rows


def wilson_interval(successes, trials, z=1.96) -> tuple:
    """The Wilson score interval of a binomial proportion (95 % by default).

    Examples
    --------
    >>> [round(x, 4) for x in wilson_interval(8, 10)]
    [0.4902, 0.9433]
    >>> wilson_interval(0, 0)
    (0.0, 1.0)
    """
    if trials <= 0:
        return 0.0, 1.0
    p = successes / trials
    d = 1 + z * z / trials
    c = (p + z * z / (2 * trials)) / d
    h = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / d
    return max(0.0, c - h), min(1.0, c + h)
