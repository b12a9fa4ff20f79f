"""The package's one way to run work in other processes.

Three jobs share it: the Voronoi diagrams of many nodes built by forked workers that
inherit the graph (:func:`map_forked`), switch margins computed by a pool whose workers
build the graph once (:func:`process_pool` with an ``initializer`` that keeps it in
:func:`worker_state`), and sweeps on a local pool.  Every worker dies with the process
that started it (Linux: a parent-death signal), so a sweep stopped by SIGTERM or SIGKILL
leaves no idle worker behind.  Results never depend on where they were computed.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal
import sys

__all__ = ["can_fork", "process_pool", "map_forked", "worker_state"]

#: what a worker process keeps: the data forked workers inherit (``"shared"``) and what a
#: pool's initializer builds once per worker (e.g. ``"sg"``, a switching graph)
_STATE: dict = {}

_PR_SET_PDEATHSIG = 1       # linux/prctl.h


def can_fork() -> bool:
    """Whether worker processes can be forked (cheap, and they inherit this process's data):
    not on macOS, where forking is unsafe with the system's libraries, nor on Windows.

    Examples
    --------
    >>> isinstance(can_fork(), bool)
    True
    """
    return "fork" in multiprocessing.get_all_start_methods() and sys.platform != "darwin"


def worker_state() -> dict:
    """The state of this worker process (see the module docstring); empty in the main process."""
    return _STATE


def process_pool(workers, *, initializer=None, initargs=(), fork=False) -> cf.ProcessPoolExecutor:
    """A :class:`concurrent.futures.ProcessPoolExecutor` of ``workers`` processes that die with
    this one and run ``initializer(*initargs)`` once each before any task.

    ``fork=True`` forks the workers (they inherit :func:`worker_state`; see :func:`can_fork`),
    else the platform's default start method is used.

    Examples
    --------
    >>> with process_pool(1) as ex:
    ...     ex.submit(max, 2, 3).result()
    3
    """
    ctx = multiprocessing.get_context("fork") if fork else None
    return cf.ProcessPoolExecutor(max_workers=max(1, int(workers)), mp_context=ctx,
                                  initializer=_start, initargs=(initializer, tuple(initargs)))


def map_forked(fn, shared, parts, *, local=None) -> list:
    """``[fn(shared, part) for part in parts]``: the first part in this process (by ``local``
    if given: e.g. a result that need not be sent back), the others in forked workers that
    inherit ``shared`` (it is never pickled; ``fn``, the parts and the results are).

    Examples
    --------
    >>> map_forked(pow, 2, [3, 4, 5]) if can_fork() else [8, 16, 32]
    [8, 16, 32]
    """
    parts = list(parts)
    local = fn if local is None else local
    if len(parts) < 2 or not can_fork():
        return [local(shared, p) for p in parts[:1]] + [fn(shared, p) for p in parts[1:]]
    _STATE["shared"] = shared
    try:
        with process_pool(len(parts) - 1, fork=True) as ex:
            futs = [ex.submit(_forked_call, fn, p) for p in parts[1:]]
            first = local(shared, parts[0])
            return [first] + [f.result() for f in futs]
    finally:
        _STATE.pop("shared", None)


def _forked_call(fn, part):  # pragma: no cover - runs in a forked worker
    return fn(_STATE["shared"], part)


def _start(initializer, initargs):  # pragma: no cover - runs in the workers
    _die_with_parent()
    if initializer is not None:
        initializer(*initargs)


def _die_with_parent():  # pragma: no cover - runs in the workers
    """Ask the kernel to end this worker when its parent ends (Linux); elsewhere a no-op."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    parent = os.getppid()
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):   # no prctl: the worker outlives a killed parent
        return
    if os.getppid() != parent:          # the parent ended before the signal was armed
        os._exit(1)
