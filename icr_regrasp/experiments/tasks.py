"""The graph sweep's task: the switching graph of one shape at one half-angle, as one row.

:func:`run_task` is what a worker of :func:`~icr_regrasp.experiments.sweep.sweep`
runs for each (shape, half-angle) pair; its row has the columns
:data:`ROW_FIELDS`.  :func:`failed_row` is the row of a pair that could not be
computed.
"""

from __future__ import annotations

import time

import numpy as np

from ..core.errors import IcrRegraspError
from ..geometry.polygon import Polygon
from ..graph.build import switching_graph
from ..grasp.pieces import MAX_EDGES, check_work
from ..margins import switch_margins

__all__ = ["ROW_FIELDS", "run_task", "failed_row"]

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
        return failed_row(name, half_angle_deg, f"{type(err).__name__}: {err} (not retried: "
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


def failed_row(name, angle, message, n=None, perimeter=None) -> dict:
    """The row of a pair that failed: ``status="failed"`` and ``error=message``, no counts.

    Examples
    --------
    >>> row = failed_row("square", 10, "RuntimeError: boom", n=4)
    >>> row["status"], row["error"], row["n"], row["num_nodes"]
    ('failed', 'RuntimeError: boom', 4, None)
    """
    row = _empty_row(name, angle)
    row.update(status="failed", error=message, n=n, perimeter=perimeter)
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
