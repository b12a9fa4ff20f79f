"""Where a sweep's tasks run: in this process, on a process pool, or on a Dask cluster.

Each scheduler runs a list of :class:`Task` and hands every row to
``finish(row)`` as it arrives; a task that raises is tried again ``retries``
times and then reported by its failed row (:attr:`Task.failed`), never dropped.
"""

from __future__ import annotations

import concurrent.futures as cf
import importlib.util
import logging
import os
import time

from ..core.errors import InvalidInputError
from ..core.parallel import process_pool

__all__ = ["SCHEDULERS", "Task", "have_dask", "run_synchronous", "run_pool", "run_dask"]

SCHEDULERS = ("synchronous", "processes")
"""Named schedulers of :func:`~icr_regrasp.experiments.sweep.sweep` (any other value is a Dask
scheduler address)."""


class Task:
    """One task of a sweep: the function a worker runs, its arguments, and the row if it fails.

    Parameters
    ----------
    key : tuple
        The row's key (:func:`~icr_regrasp.experiments.results.result_key`).
    label : str
        A readable name (part of the Dask key).
    fn : callable
        The task function (``run_task``, ``run_reach_task``), called as
        ``fn(*args, **kwargs)``; it must be picklable for the process pool
        and Dask.
    args : tuple
    kwargs : dict
    failed : callable
        ``failed(message)`` gives the row reported when every attempt failed.

    Examples
    --------
    >>> t = Task(("a", 1.0), "a-1.0", max, (2, 3), {}, lambda m: {"error": m})
    >>> t.run(), t.failed("boom")
    (3, {'error': 'boom'})
    """

    __slots__ = ("key", "label", "fn", "args", "kwargs", "failed")

    def __init__(self, key, label, fn, args, kwargs, failed):
        self.key, self.label, self.fn, self.args, self.kwargs = key, label, fn, args, kwargs
        self.failed = failed   # failed(message) -> the failed row

    def run(self):
        """Run the task in this process: ``fn(*args, **kwargs)``."""
        return self.fn(*self.args, **self.kwargs)


def have_dask():
    """Whether dask.distributed can be imported (the ``sweep`` extra)."""
    try:
        return importlib.util.find_spec("dask.distributed") is not None
    except (ImportError, ValueError):  # dask missing, or a stub without a spec
        return False


def run_synchronous(tasks, retries, finish):
    """The tasks in this process, one after the other, each tried ``retries + 1`` times at most.

    Parameters
    ----------
    tasks : list of Task
    retries : int
        Times a task that raised is tried again before its failed row is reported.
    finish : callable
        Called with each row as it is made.

    Examples
    --------
    >>> rows = []
    >>> run_synchronous([Task("k", "k", divmod, (7, 2), {}, lambda m: m),
    ...                  Task("z", "z", divmod, (1, 0), {}, lambda m: m)], 0, rows.append)
    >>> rows
    [(3, 1), 'ZeroDivisionError: integer division or modulo by zero (after 1 attempt)']
    """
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


def run_pool(tasks, retries, finish, *, workers):
    """The tasks on a local process pool (concurrent.futures), each retried ``retries`` times.

    ``workers`` processes at most (default: the number of cores), never more
    than there are tasks.  Rows are handed to ``finish`` as they arrive; a
    broken pool (a worker killed) is not retried.
    """
    n = int(workers) if workers else (os.cpu_count() or 1)
    with process_pool(max(1, min(n, len(tasks)))) as pool:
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


def run_dask(tasks, retries, finish, *, client, scheduler, workers):
    """The tasks on a Dask cluster, each retried ``retries`` times by Dask.

    On ``client`` when given (it is not closed), else on the scheduler at the
    address ``scheduler``, else on a ``LocalCluster`` of ``workers``
    processes (default: the number of cores) with one thread each, closed at
    the end.  Rows are handed to ``finish`` as they arrive.

    Raises
    ------
    InvalidInputError
        If the scheduler at ``scheduler`` cannot be reached.
    """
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


def _describe(err, attempts):
    return f"{type(err).__name__}: {err} (after {attempts} attempt{'s' if attempts > 1 else ''})"


def _quiet_dask():
    """Silence distributed's loggers while an interrupted cluster shuts down."""
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)
