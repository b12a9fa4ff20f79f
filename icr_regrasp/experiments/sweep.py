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
  (:func:`~icr_regrasp.experiments.hand_specs.hand_family`,
  :func:`~icr_regrasp.experiments.hand_specs.make_hand`) and the free hand: the fraction of
  seeded random queries each solves, the switches they need and the robust
  plans' margins (:func:`~icr_regrasp.experiments.hand_reach.run_reach_task`,
  :data:`~icr_regrasp.experiments.hand_reach.HAND_ROW_FIELDS`), with the same
  parallelism, resume and failure rows.
* **One writer per file**: the sweep holds a lock on ``out`` (the file
  ``out.lock`` beside it) from before ``resume`` reads it until the last row
  is written; a second sweep on the same ``out`` is refused
  (:class:`~icr_regrasp.core.errors.OutputLockedError`).

This module runs a sweep; its parts live beside it: the graph task
(:mod:`~icr_regrasp.experiments.tasks`), the hand-reach task and its hand
family (:mod:`~icr_regrasp.experiments.hand_reach`,
:mod:`~icr_regrasp.experiments.hand_specs`), the shape specs
(:mod:`~icr_regrasp.experiments.inputs`), the results file
(:mod:`~icr_regrasp.experiments.results`) and the schedulers
(:mod:`~icr_regrasp.experiments.schedulers`).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

from ..core.errors import InvalidInputError
from ..core.tolerance import DEFAULT_TOLERANCE
from ..grasp.pieces import MAX_EDGES, half_angle
from .hand_reach import HAND_ROW_FIELDS, failed_reach_row, run_reach_task
from .hand_specs import hand_family
from .inputs import resolve_shapes
from .results import OutputLock, RowWriter, read_results, result_key, row_key
from .schedulers import SCHEDULERS, Task, have_dask, run_dask, run_pool, run_synchronous
from .tasks import ROW_FIELDS, failed_row, run_task

# run_task and run_reach_task are looked up in this module when sweep() makes its tasks
# (the tests replace them here)

__all__ = ["sweep"]


def sweep(shapes, half_angles, *, out=None,  # noqa: PLR0913  # keyword-only options
          resume=False, client=None, scheduler=None, workers=None, retries=2, margins=False,
          sizes=None, progress=False,
          tolerance=DEFAULT_TOLERANCE, max_edges=MAX_EDGES, max_work=None, hands=None,
          queries=100, seed=0, robust=True) -> list[dict]:
    """Table I–III rows for every (shape, half-angle) pair, computed in parallel.

    With ``hands``, the hand-reach experiment instead
    (:func:`~icr_regrasp.experiments.hand_reach.run_reach_task`): one row per
    (shape, half-angle, hand) with the fraction of random queries that hand
    solves, the switches they need and the robust plans' margins.

    Parameters
    ----------
    shapes : list
        Shape specs, see :func:`~icr_regrasp.experiments.inputs.resolve_shapes`.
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
        Pairs whose :func:`~icr_regrasp.grasp.construction.estimate_work` exceeds this
        many candidate edge pairs give failed rows (``None``: no limit).
    hands : str, list of str, dict or list of HandSpec, optional
        The hand family of the hand-reach experiment
        (:func:`~icr_regrasp.experiments.hand_specs.hand_family`); the rows
        then have the fields
        :data:`~icr_regrasp.experiments.hand_reach.HAND_ROW_FIELDS`.
    queries, seed, robust
        With ``hands``: random queries per (shape, half-angle) (the same for
        every hand), the seed they are drawn with, and whether robust plans
        are made too (see
        :func:`~icr_regrasp.experiments.hand_reach.run_reach_task`).

    Returns
    -------
    list of dict
        One row per pair (fields
        :data:`~icr_regrasp.experiments.tasks.ROW_FIELDS`; with ``hands`` one
        per (shape, angle, hand), fields
        :data:`~icr_regrasp.experiments.hand_reach.HAND_ROW_FIELDS`), in the
        order shapes × angles (× hands); rows kept by ``resume`` included.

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
    angles = _angles(half_angles)
    _check_run(retries, resume, out, client, scheduler, workers)
    family = None
    if hands is not None:
        if margins:
            raise InvalidInputError("margins go with the graph sweep, not with hands")
        family = hand_family(hands)
        queries = _count(queries, "queries", 1)
        seed = _count(seed, "seed", 0)
    use_dask = client is not None or (scheduler not in SCHEDULERS and
                                      (scheduler is not None or have_dask()))
    if use_dask and not have_dask():
        raise InvalidInputError(f"the Dask scheduler {scheduler!r} needs Dask: "
                                "pip install 'icr_regrasp[sweep]'")
    jobs = resolve_shapes(shapes, sizes=sizes, tolerance=tolerance, max_edges=max_edges)
    limits = {"max_edges": max_edges, "max_work": max_work}
    reach = {"queries": queries, "seed": seed, "robust": robust}
    tasks, errors = _make_tasks(jobs, angles, family, margins, limits, reach)
    fields = ROW_FIELDS if family is None else HAND_ROW_FIELDS

    def keep(row):   # a finished row is kept by resume when it answers this sweep's question
        return row["status"] == "ok" and (family is None or (
            row["queries"] == queries and row["seed"] == seed
            and (not robust or row["robust_status"] == "ok")))

    runner = _Runner(client, scheduler, workers, retries, use_dask)
    lock = OutputLock(out) if out is not None else None
    try:
        return _sweep_locked(tasks, errors, out, resume, runner, progress, fields, keep)
    finally:
        if lock is not None:
            lock.release()


def _angles(half_angles):
    """The half-angles as floats, each once, in order; checked to lie in (0°, 90°)."""
    try:
        angles = list(dict.fromkeys(float(a) for a in half_angles))  # a repeat is one angle
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"half_angles must be numbers: {err}") from err
    if not angles:
        raise InvalidInputError("give at least one half-angle")
    for a in angles:
        half_angle(a)  # validates (0, 90)
    return angles


def _check_run(retries, resume, out, client, scheduler, workers):
    """The options of how a sweep runs and where it writes."""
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


def _make_tasks(jobs, angles, family, margins, limits, reach):
    """The tasks of every (shape, angle) (× hand of ``family``) in order, and ``{key: error}``
    of the shapes that could not be read.  ``reach``: the hand-reach tasks' options.
    """
    tasks, errors = [], {}
    for name, verts, err in jobs:
        for a in angles:
            if family is None:
                t = Task(result_key(name, a), f"{name}-{a!r}", run_task, (name, verts, a, margins),
                         limits, _failer(failed_row, name, a, verts))
                tasks.append(t)
                if err is not None:
                    errors[t.key] = err
                continue
            for spec in family:
                t = Task(result_key(name, a, spec.label), f"{name}-{a!r}-{spec.label}",
                         run_reach_task, (name, verts, a, tuple(spec)), {**reach, **limits},
                         _failer(failed_reach_row, name, a, verts, spec))
                tasks.append(t)
                if err is not None:
                    errors[t.key] = err
    return tasks, errors


class _Runner:
    """How a sweep's tasks run: in this process, on Dask or on a process pool."""

    def __init__(self, client, scheduler, workers, retries, use_dask):
        self.client, self.scheduler, self.workers = client, scheduler, workers
        self.retries, self.use_dask = retries, use_dask

    def __call__(self, runnable, finish):
        if self.scheduler == "synchronous":
            run_synchronous(runnable, self.retries, finish)
        elif self.use_dask:
            run_dask(runnable, self.retries, finish, client=self.client, scheduler=self.scheduler,
                     workers=self.workers)
        else:
            run_pool(runnable, self.retries, finish, workers=self.workers)


def _count(x, what, low):
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or x < low:
        raise InvalidInputError(f"{what} must be an integer >= {low}, got {x!r}")
    return int(x)


def _failer(make, name, angle, verts, *extra):
    n = None if verts is None else len(verts)

    def failed(message):
        return make(name, angle, *extra, message, n=n)
    return failed


def _sweep_locked(tasks, errors, out, resume, runner, progress, fields, keep):
    done = {}
    if resume and Path(out).exists():
        done = {row_key(r): r for r in read_results(out, fields=fields) if keep(r)}
    writer = RowWriter(out, keep=list(done.values()), fields=fields) if out is not None else None
    results = dict(done)
    todo = [t for t in tasks if t.key not in done]
    bar = _progress(len(todo), progress)

    def finish(row):
        results[row_key(row)] = row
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
            runner(runnable, finish)
    finally:
        bar.close()
        if writer is not None:
            writer.close()
    return [results[t.key] for t in tasks]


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
