"""Experiments: Table I–III rows over many shapes and half-angles, in parallel.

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
* **One writer per file**: the sweep holds a lock on ``out`` (the file
  ``out.lock`` beside it) from before ``resume`` reads it until the last row
  is written; a second sweep on the same ``out`` is refused
  (:class:`~icr_regrasp.errors.OutputLockedError`).
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import importlib.util
import io
import logging
import os
import sys
import time
from pathlib import Path

import numpy as np

from ._formats import read_text_file
from .errors import IcrRegraspError, InvalidInputError, OutputLockedError, ShapeFileError
from .grasps import MAX_EDGES, check_work, half_angle
from .margins import switch_margins
from .polygon import Polygon
from .shapeio import read_shape, shape_files
from .shapes import FAMILIES, builtin, family_members
from .switching import switching_graph
from .tolerance import DEFAULT_TOLERANCE

__all__ = ["ROW_FIELDS", "SCHEDULERS", "IMAGE_SUFFIXES", "sweep", "resolve_shapes", "run_task",
           "read_results"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".gif", ".tif", ".tiff", ".webp")
"""Suffixes of raster images, which are traced with ``ir.from_image`` rather than read as shapes."""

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

_INT = {"n", "num_nodes", "num_edges", "num_components", "num_switches", "margin_infeasible"}
_FLOAT = {"perimeter", "half_angle_deg", "time_nodes", "time_edges", "margin_min",
          "margin_median", "margin_max", "time_margins"}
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


# ---------------------------------------------------------------- shapes
class _Job:
    """One shape of a sweep: a name and its vertices, or the error that loading it gave."""

    __slots__ = ("name", "vertices", "error")

    def __init__(self, name, vertices=None, error=None):
        self.name, self.vertices, self.error = str(name), vertices, error


def resolve_shapes(shapes, *, sizes=None, tolerance=DEFAULT_TOLERANCE, max_edges=None) -> list:
    """Expand shape specs into ``(name, vertices)`` jobs, in order.

    A spec is ``builtin:FAMILY`` (the family at each of ``sizes``, default
    :data:`~icr_regrasp.shapes.DEFAULT_SIZES`), ``builtin:NAME``, a folder
    (every shape file in it, see :func:`~icr_regrasp.shapeio.load_folder`), a
    shape file, a :class:`~icr_regrasp.polygon.Polygon`, or a pair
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


def read_results(path, *, max_bytes=None) -> list[dict]:
    """The complete rows of a sweep CSV, typed (ints, floats, ``None`` for empty).

    A row whose ``status`` is neither ``"ok"`` nor ``"failed"`` (cut short by
    a kill), or whose shape, half-angle or (for ``ok`` rows) counts do not
    parse, is left out (so a resumed sweep runs it again).

    Raises
    ------
    ShapeFileError
        If the file is not a sweep's CSV (its header lacks the sweep columns),
        is binary, or is malformed CSV.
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
        rows = []
        old = csv.field_size_limit()
        csv.field_size_limit(max(old, len(text) + 1))
        try:
            raws = list(reader)
        finally:
            csv.field_size_limit(old)
    except csv.Error as err:
        raise ShapeFileError(f"{label!r} is not a readable sweep CSV: {err}") from err
    for raw in raws:
        if raw.get("status") not in _STATUSES:
            continue
        row = dict.fromkeys(ROW_FIELDS)
        for k, v in raw.items():
            if k is None or k not in row or not isinstance(v, str):
                continue
            row[k] = _typed(k, v)
        if not row["shape"] or row["half_angle_deg"] is None or not np.isfinite(row["half_angle_deg"]):
            continue
        if row["status"] == "ok" and any(row[k] is None for k in _OK_NUMBERS):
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

    def __init__(self, path, *, keep=()):
        self.path = Path(path)
        tmp = self.path.with_name(self.path.name + ".tmp")
        try:
            with open(tmp, "w", newline="", encoding="utf-8") as fh:  # header + kept rows, atomically
                w = csv.DictWriter(fh, fieldnames=ROW_FIELDS, extrasaction="ignore")
                w.writeheader()
                for r in keep:
                    w.writerow(_csv_row(r))
            os.replace(tmp, self.path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        self.fh = open(self.path, "a", newline="", encoding="utf-8")
        self.w = csv.DictWriter(self.fh, fieldnames=ROW_FIELDS, extrasaction="ignore")

    def write(self, row):
        self.w.writerow(_csv_row(row))
        self.fh.flush()
        os.fsync(self.fh.fileno())

    def close(self):
        self.fh.close()


def _csv_row(row):
    return {k: ("" if row.get(k) is None else (repr(row[k]) if isinstance(row[k], float) else row[k]))
            for k in ROW_FIELDS}


def _key(name, angle):
    return (str(name), round(float(angle), 9))


# ---------------------------------------------------------------- the sweep
def sweep(shapes, half_angles, *, out=None, resume=False, client=None, scheduler=None,
          workers=None, retries=2, margins=False, sizes=None, progress=False,
          tolerance=DEFAULT_TOLERANCE, max_edges=MAX_EDGES, max_work=None) -> list[dict]:
    """Table I–III rows for every (shape, half-angle) pair, computed in parallel.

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
        Add optimal-switch margin statistics.
    sizes : list of int, optional
        The ``n`` of each family given as ``builtin:FAMILY``.
    progress : bool, default False
        Show a progress bar on stderr (tqdm's when it is installed, else a
        plain counter), when stderr is a terminal.
    max_edges : int or None, default 5000
        Shapes with more edges give failed rows (``builtin:FAMILY-N`` sizes
        beyond it are refused before anything is generated).
    max_work : int or None
        Pairs whose :func:`~icr_regrasp.grasps.estimate_work` exceeds this
        many candidate edge pairs give failed rows (``None``: no limit).

    Returns
    -------
    list of dict
        One row per pair (fields :data:`ROW_FIELDS`), in the order shapes ×
        angles; rows kept by ``resume`` included.

    Raises
    ------
    InvalidInputError
        For bad specs, an angle outside (0°, 90°), ``resume`` without
        ``out``, or a Dask scheduler address or ``client`` without Dask
        installed.
    OutputLockedError
        If another sweep is writing ``out``.
    ShapeFileError
        If ``resume`` and ``out`` exists but is not a sweep's CSV.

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
    use_dask = client is not None or (scheduler not in SCHEDULERS and
                                      (scheduler is not None or _have_dask()))
    if use_dask and not _have_dask():
        raise InvalidInputError(f"the Dask scheduler {scheduler!r} needs Dask: "
                                "pip install 'icr_regrasp[sweep]'")
    jobs = resolve_shapes(shapes, sizes=sizes, tolerance=tolerance, max_edges=max_edges)
    pairs = [(name, verts, err, a) for name, verts, err in jobs for a in angles]

    lock = _Lock(out) if out is not None else None
    try:
        return _sweep_locked(pairs, out, resume, client, scheduler, workers, retries, margins,
                             progress, {"max_edges": max_edges, "max_work": max_work}, use_dask)
    finally:
        if lock is not None:
            lock.release()


def _sweep_locked(pairs, out, resume, client, scheduler, workers, retries, margins, progress,
                  limits, use_dask):
    done = {}
    if resume and Path(out).exists():
        done = {_key(r["shape"], r["half_angle_deg"]): r
                for r in read_results(out) if r["status"] == "ok"}
    writer = _Writer(out, keep=list(done.values())) if out is not None else None
    results = dict(done)
    todo = [p for p in pairs if _key(p[0], p[3]) not in done]
    bar = _progress(len(todo), progress)

    def finish(row):
        results[_key(row["shape"], row["half_angle_deg"])] = row
        if writer is not None:
            writer.write(row)
        bar.update(1)

    try:
        runnable = []
        for name, verts, err, a in todo:
            if err is not None:
                finish(_failed_row(name, a, err))
            else:
                runnable.append((name, verts, a))
        if runnable:
            if scheduler == "synchronous":
                _run_synchronous(runnable, margins, retries, finish, limits)
            elif use_dask:
                _run_dask(runnable, margins, retries, finish, limits, client=client,
                          scheduler=scheduler, workers=workers)
            else:
                _run_pool(runnable, margins, retries, finish, limits, workers=workers)
    finally:
        bar.close()
        if writer is not None:
            writer.close()
    return [results[_key(name, a)] for name, _v, _e, a in pairs]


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


def _run_synchronous(tasks, margins, retries, finish, limits):
    for name, verts, a in tasks:
        for attempt in range(1, retries + 2):
            try:
                row = run_task(name, verts, a, margins, **limits)
                break
            except KeyboardInterrupt:
                raise
            except Exception as err:  # retried, then reported as a failed row
                if attempt == retries + 1:
                    row = _failed_row(name, a, _describe(err, attempt), n=len(verts))
        finish(row)


def _run_pool(tasks, margins, retries, finish, limits, *, workers):
    """The tasks on a local process pool (concurrent.futures), each retried ``retries`` times."""
    n = int(workers) if workers else (os.cpu_count() or 1)
    with cf.ProcessPoolExecutor(max_workers=max(1, min(n, len(tasks)))) as pool:
        futures = {pool.submit(run_task, name, verts, a, margins, **limits): (name, verts, a, 1)
                   for name, verts, a in tasks}
        try:
            while futures:
                done, _ = cf.wait(list(futures), return_when=cf.FIRST_COMPLETED)
                for fut in done:
                    name, verts, a, attempt = futures.pop(fut)
                    err = fut.exception()
                    if err is None:
                        finish(fut.result())
                    elif attempt <= retries and not isinstance(err, cf.process.BrokenProcessPool):
                        futures[pool.submit(run_task, name, verts, a, margins, **limits)] = \
                            (name, verts, a, attempt + 1)
                    else:
                        finish(_failed_row(name, a, _describe(err, attempt), n=len(verts)))
        finally:
            for fut in futures:
                fut.cancel()


def _run_dask(tasks, margins, retries, finish, limits, *, client, scheduler, workers):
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
        for name, verts, a in tasks:
            fut = client.submit(run_task, name, verts, a, margins, **limits, retries=retries,
                                pure=False,
                                key=f"icr-sweep-{name}-{a!r}-{time.monotonic_ns()}")
            futures[fut] = (name, verts, a)
        try:
            for fut in as_completed(list(futures)):
                name, verts, a = futures.pop(fut)
                if fut.status == "finished":
                    row = fut.result()
                else:
                    err = fut.exception()
                    row = _failed_row(name, a, _describe(err, retries + 1), n=len(verts))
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


