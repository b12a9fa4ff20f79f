"""Switch margins in chunks: on disk, in parallel processes, with a progress bar.

:func:`stored_margins` is what :func:`icr_regrasp.switch_margins` runs when it
is given ``cache=``, ``jobs=`` or ``progress=``.  The edges are cut into
chunks of a fixed size (:data:`CHUNK` edge-axes, in the order given) and each
chunk is solved by one call of the plain computation; the chunks do not
depend on the number of processes, so the margins are the same, bit for bit,
whatever ``jobs`` is.

The disk cache holds one JSON file per key: the shape (a hash of its
vertices and tolerance), the half-angle, the method, the solver and its
options, the library version and a fingerprint of the code that computes
margins (:func:`code_fingerprint`; a cache written by other code is never
served).  A file is written to a temporary name and renamed into place
(concurrent writers never leave a torn file; each merges what is on disk
before writing); an unreadable or foreign file is ignored with a
:class:`~icr_regrasp.core.errors.CacheWarning` and rewritten.

A value read from disk is a claim, not a fact: every cached result is
certified on load as a fresh one is (:func:`certified_rows`: the exact size of
its squares must be its value and, for LPs, the dual bound must not exceed
it); what fails is recomputed, with a ``CacheWarning`` naming the file.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import pathlib
import tempfile
import warnings

import numpy as np

from .. import __version__
from ..core.cancel import checkpoint
from ..core.errors import CacheWarning, InvalidInputError
from ..core.parallel import process_pool, worker_state
from ..core.progress import progress_bar
from ..graph.build import switching_graph
from ..medial.parallel import parallel_build_available
from .result import SwitchResult, certified_sizes, switch_stats
from .voronoi_search import prebuild

__all__ = ["stored_margins", "resolve_jobs", "cache_key", "cache_path", "load_cached", "CHUNK",
           "FORMAT", "code_fingerprint", "certified_rows"]

#: edge-axes solved by one call (one stacked batch of LPs)
CHUNK = 512
#: the format tag of a cache file
FORMAT = "icr-regrasp-margins/1"
#: the subpackages whose code decides a margin (their sources make the fingerprint)
MARGIN_CODE = ("core", "geometry", "grasp", "graph", "hand", "margins", "medial")


def resolve_jobs(jobs, method) -> int:
    """The number of processes ``jobs`` asks for.

    ``"auto"``: the cores this process may run on with the Voronoi method where
    processes fork (its node diagrams are shared out between forked processes), else 1
    (the LP method's stacked solves gain nothing from more processes at these sizes,
    and workers that rebuild the graph cost more than they save).

    Raises
    ------
    InvalidInputError
        If ``jobs`` is neither a positive integer nor ``"auto"``.

    Examples
    --------
    >>> resolve_jobs(3, "lp"), resolve_jobs("auto", "lp")
    (3, 1)
    >>> resolve_jobs("auto", "voronoi") >= 1
    True
    """
    if isinstance(jobs, str) and jobs == "auto":
        if method != "voronoi" or not parallel_build_available():
            return 1
        try:
            return max(1, len(os.sched_getaffinity(0)))
        except AttributeError:                 # no sched_getaffinity (macOS, Windows)
            return max(1, os.cpu_count() or 1)
    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)) or jobs < 1:
        raise InvalidInputError(f"jobs must be a positive integer or 'auto', got {jobs!r}")
    return int(jobs)


def cache_key(sg, method, solver, solver_opts) -> dict:
    """What a cached margin depends on, as a JSON-able dict.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> k = cache_key(ir.switching_graph("builtin:star-40", 15), "lp", "CLARABEL", {})
    >>> sorted(k)
    ['code', 'half_angle_deg', 'method', 'shape', 'solver', 'solver_opts', 'version']
    """
    P = sg.polygon
    tol = sg.grasps.tolerance
    h = hashlib.sha256(np.ascontiguousarray(P.vertices, dtype=float).tobytes())
    h.update(repr(tol).encode())
    out = {"shape": h.hexdigest(), "half_angle_deg": repr(float(sg.half_angle_deg)),
           "method": method, "solver": solver if method == "lp" else None,
           "solver_opts": {str(k): repr(v) for k, v in sorted(solver_opts.items())},
           "version": __version__, "code": code_fingerprint()}
    if sg.hand is not None:   # a hand's margins depend on the whole hand
        doc = json.dumps(sg.hand.to_dict(), sort_keys=True, default=repr)
        out["hand"] = hashlib.sha256(doc.encode()).hexdigest()
    return out


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """A hash of the source of the code that computes margins (:data:`MARGIN_CODE`).

    Part of every cache key, so that a cache written by other code (an older or a
    patched copy of the same version) is never served.

    Examples
    --------
    >>> len(code_fingerprint())
    16
    """
    root = pathlib.Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for sub in MARGIN_CODE:
        for f in sorted((root / sub).glob("*.py")):
            h.update(f"{sub}/{f.name}\0".encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def certified_rows(sg, results) -> list:
    """Which of ``results`` (read from a cache) carry a valid certificate, as booleans.

    The certificate of a fresh result (:func:`~icr_regrasp.margins.result.certify`):
    the status is ``"optimal"``, the value is finite and equals the exact size of the
    two squares (:func:`~icr_regrasp.margins.result.certified_sizes`) within
    ``certify_rel * L``, and an LP's dual bound ``stats["upper"]`` exceeds that size by at
    most as much.  Infeasible results carry no certificate and are recomputed.
    """
    results = list(results)
    if not results:
        return []
    tol = sg.grasps.tolerance.certify_rel * sg.perimeter
    nan2 = (math.nan, math.nan)
    ok_c = [_finite(r.center_a) and _finite(r.center_b) for r in results]
    cert = certified_sizes(sg, [r.a for r in results], [r.b for r in results],
                           [r.center_a if ok else nan2 for r, ok in zip(results, ok_c)],
                           [r.center_b if ok else nan2 for r, ok in zip(results, ok_c)])
    out = []
    for r, cv, ok in zip(results, cert.tolist(), ok_c):
        value = r.value if isinstance(r.value, float) else math.nan
        up = r.stats.get("upper", math.nan)
        up = up if isinstance(up, (int, float)) and not isinstance(up, bool) else math.inf
        kept = r.center_a[0 if r.axis == "u" else 1] if ok else math.nan
        out.append(r.status == "optimal" and math.isfinite(value) and cv > 0
                   and abs(value - cv) <= tol and (up != up or up - cv <= tol)
                   and r.kept == kept)
    return out


def _finite(c):
    return (isinstance(c, tuple) and len(c) == 2
            and all(isinstance(v, float) and math.isfinite(v) for v in c))


def _on_graph(sg, key):
    a, b, _ = key
    return 0 <= a < sg.num_nodes and 0 <= b < sg.num_nodes


def _trusted(sg, path, have) -> dict:
    """``have`` without the results that fail their certificate (a warning names the file).

    Results not reported ``"optimal"`` when they were written are recomputed quietly.
    """
    have = {k: r for k, r in have.items() if _on_graph(sg, k)}
    good = certified_rows(sg, have.values())
    out = {}
    for (k, r), ok in zip(have.items(), good):
        if ok:
            r.stats.update(switch_stats(sg, r.a, r.b))    # the fingers: the graph's, not the file's
            out[k] = r
    bad = [(k, r) for (k, r), ok in zip(have.items(), good) if not ok and r.status == "optimal"]
    if bad:
        (a, b, ax), r = bad[0]
        warnings.warn(f"the margins cache {path} holds {len(bad)} result(s) that fail their "
                      f"certificate (e.g. edge ({a}, {b}) axis {ax}: value {r.value!r}); "
                      "they are computed afresh", CacheWarning, stacklevel=4)
    return out


def cache_path(directory, key) -> str:
    """The file of ``key`` in ``directory``."""
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:24]
    return os.path.join(os.fspath(directory), f"margins-{digest}.json")


def load_cached(path, key) -> dict:
    """The results stored at ``path`` for ``key`` (``{}`` if absent; a warning if unreadable)."""
    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
        if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("key") != key:
            raise ValueError("not a margins cache of this shape, angle, method and solver")
        out = {}
        for row in doc["results"]:
            r = _from_row(row)
            out[(r.a, r.b, r.axis)] = r
        return out
    except FileNotFoundError:
        return {}
    except (OSError, ValueError, KeyError, TypeError, IndexError, OverflowError) as err:
        warnings.warn(f"ignoring the unreadable margins cache {path}: {err}", CacheWarning,
                      stacklevel=3)
        return {}


def stored_margins(sg, items, compute, *, method,  # noqa: PLR0913  # keyword-only options
                   solver, cache=None, jobs=1, progress=False, chunk=CHUNK, **solver_opts) -> dict:
    """``{(a, b, axis): SwitchResult}`` for ``items``, through the cache, in chunks.

    Parameters
    ----------
    sg : SwitchingGraph
    items : list of (a, b, axis)
    compute : callable
        ``compute(sg, method=, solver=, edges=chunk, **solver_opts)`` → dict: the
        plain computation (:func:`icr_regrasp.switch_margins` without these options).
    cache : str or path, optional
        A directory for the cache files (created if missing).
    jobs : int or "auto", default 1
        Processes (:func:`resolve_jobs`).  With the Voronoi method on a platform that
        forks (Linux) the node diagrams are shared out between this process and forked
        workers and the search runs here; otherwise each worker process rebuilds the
        graph once and solves whole chunks.  ``1``: this process.
    progress : bool or object
        ``True``: a tqdm bar on stderr (not when stderr is not a terminal); or any
        object with ``update(n)`` (e.g. a caller's bar).
    chunk : int
        Edge-axes per call.

    Examples
    --------
    >>> import icr_regrasp as ir, tempfile
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> d = tempfile.mkdtemp()
    >>> a = ir.switch_margins(sg, method="voronoi", cache=d)
    >>> b = ir.switch_margins(sg, method="voronoi", cache=d)   # read back from the file
    >>> all(a[k].value == b[k].value for k in a)
    True
    """
    jobs = resolve_jobs(jobs, method)
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise InvalidInputError(f"chunk must be a positive integer, got {chunk!r}")
    items = [(int(a), int(b), ax) for a, b, ax in items]
    key = path = None
    have = {}
    if cache is not None:
        try:
            os.makedirs(os.fspath(cache), exist_ok=True)
        except (OSError, TypeError) as err:
            raise InvalidInputError(f"cannot use {cache!r} as a margins cache directory: "
                                    f"{err}") from err
        key = cache_key(sg, method, solver, solver_opts)
        path = cache_path(cache, key)
        have = _trusted(sg, path, load_cached(path, key))
    todo = list(dict.fromkeys(it for it in items if it not in have))
    bar, own = _bar(progress, len(todo), f"margins ({method})")
    new = {}
    try:
        chunks = [todo[k:k + chunk] for k in range(0, len(todo), chunk)]
        if method == "voronoi" and (jobs == 1 or parallel_build_available()):
            # the pieces every chunk reads, built once (by jobs processes); the search here
            prebuild(sg, todo, jobs=jobs)
            jobs = 1
        for res, n in _run(sg, chunks, compute, method, solver, solver_opts, jobs):
            new.update(res)
            if bar is not None:
                bar.update(n)
    finally:
        if own:
            bar.close()
    if path is not None and new:
        _write(path, key, new)
    have.update(new)
    return {it: have[it] for it in items}


# ---------------------------------------------------------------- helpers
def _bar(progress, total, desc):
    """``(bar, owned)``: a tqdm bar when asked for and stderr is a terminal, or the caller's."""
    if progress is None or progress is False:
        return None, False
    if progress is not True:
        return progress, False
    bar = progress_bar(total, desc)
    return bar, bar is not None


def _run(sg, chunks, compute, method, solver, opts, jobs):
    """Yield ``(results, len(chunk))`` per chunk, in order."""
    if jobs == 1 or len(chunks) <= 1:
        for ch in chunks:
            checkpoint()
            yield compute(sg, method=method, solver=solver, edges=ch, **opts), len(ch)
        return
    G = sg.grasps
    init = (sg.polygon, float(sg.half_angle_deg), G.tolerance, sg.hand)
    with process_pool(min(int(jobs), len(chunks)), initializer=_init, initargs=init) as ex:
        futs = [ex.submit(_work, compute, method, solver, opts, ch) for ch in chunks]
        for fut, ch in zip(futs, chunks):
            checkpoint()
            yield fut.result(), len(ch)


def _init(polygon, half_angle_deg, tolerance, hand=None):  # pragma: no cover - in the workers
    # the same graph (with a hand, the same labelled pieces, node ids and edges)
    worker_state()["sg"] = switching_graph(polygon, half_angle_deg, hand=hand, tolerance=tolerance,
                                    max_edges=None)


def _work(compute, method, solver, opts, ch):  # pragma: no cover - runs in the workers
    return compute(worker_state()["sg"], method=method, solver=solver, edges=ch, **opts)


def _num(x):
    x = float(x)
    return x if math.isfinite(x) else repr(x)


def _unnum(x):
    return float(x)


def _to_row(r):
    stats = {str(k): (v.item() if isinstance(v, np.generic) else v) for k, v in r.stats.items()}
    return [int(r.a), int(r.b), r.axis, _num(r.value), _num(r.kept),
            [_num(v) for v in r.center_a], [_num(v) for v in r.center_b], r.status, stats]


def _from_row(row):
    a, b, ax, value, kept, ca, cb, status, stats = row
    if ax not in ("u", "w") or not isinstance(stats, dict):
        raise ValueError(f"bad row {row!r}")
    return SwitchResult(int(a), int(b), ax, _unnum(value), _unnum(kept),
                        tuple(_unnum(v) for v in ca), tuple(_unnum(v) for v in cb),
                        str(status), dict(stats, cached=True))


def _write(path, key, new):
    """Merge ``new`` into the file at ``path``: write a temporary file, then rename it."""
    with warnings.catch_warnings():      # the reader has been warned already
        warnings.simplefilter("ignore", CacheWarning)
        old = load_cached(path, key) if os.path.exists(path) else {}
    old.update(new)
    doc = {"format": FORMAT, "key": key, "results": [_to_row(r) for r in old.values()]}
    folder = os.path.dirname(path) or "."
    fd, tmp = tempfile.mkstemp(prefix=".margins-", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(doc, fh, default=_json_default)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _json_default(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, (tuple, set)):
        return list(x)
    return repr(x)
