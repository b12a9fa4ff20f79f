"""Finger–finger link collisions along a hand plan: which states cross, and what to exclude.

The hand planner (:func:`~icr_regrasp.planning.labelled.plan_labelled`) avoids the
collisions lazily, as a lazy PRM does: it plans on the switching graph (reach and
separation), tests the plan's states with :func:`plan_collisions` and handles what
:func:`blame` names — a switch edge: moved to its next clear alternative
(:func:`~icr_regrasp.planning.witnesses.clear_witnesses`, fewest-switch plans), or
excluded when none is left (always for robust plans, whose switches stay at their
certified squares); a goal node: dropped — and plans again, for at most
:data:`MAX_REROUTES` rounds.  Lazy, rather than screening every edge up front: the graph
has many edges and a plan uses few, a plan that is already clear comes back unchanged (no
test of an unused edge, no moved switch), and the widest path of a robust plan simply
loses the excluded edges.

The states tested (planar hands; an arcs hand has no links and nothing is tested):

* every align step: its two holding fingers at every path point, and at points
  subdividing each straight segment so that neither finger moves more than
  ``LINK_STEP_REL · L`` (:data:`~icr_regrasp.core.tolerance.LINK_STEP_REL`) between
  consecutive ones — the start and the goal are the first and last of them;
* every switch: the placed finger with the kept one and with the released one (the
  three touch at once).

Each test is :func:`~icr_regrasp.hand.fingers.links_clear` (exact segment distances
over the admissible poses, rounded inward): a state said clear is clear.  Between two
samples of a segment nothing is certified.
"""

from __future__ import annotations

import numpy as np

from ..core.tolerance import LINK_STEP_REL
from ..hand.fingers import links_clear_many

__all__ = ["plan_collisions", "blame", "describe", "dense_path", "without_edges", "crossing_message",
           "MAX_REROUTES"]

#: the planner gives up (NoRegraspSequence) after this many re-routings
MAX_REROUTES = 64


def dense_path(path, h) -> np.ndarray:
    """The points of ``path`` (n, 2) and of its segments, cut so that no coordinate moves
    more than ``h`` between consecutive points (the ends of every segment kept).

    Examples
    --------
    >>> dense_path(np.array([[0.0, 0.0], [1.0, 0.5]]), 0.25).tolist()
    [[0.0, 0.0], [0.25, 0.125], [0.5, 0.25], [0.75, 0.375], [1.0, 0.5]]
    """
    path = np.asarray(path, dtype=float).reshape(-1, 2)
    if len(path) < 2:
        return path
    n = np.maximum(1, np.ceil(np.abs(np.diff(path, axis=0)).max(axis=1) / h)).astype(np.int64)
    seg = np.repeat(np.arange(len(n)), n)
    t = (np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    pts = path[seg] + t[:, None] * (path[seg + 1] - path[seg])
    return np.vstack([pts, path[-1:]])


def _queries(steps, h):
    """Per step, ``(step index, f, g, u, w)``: the contact pairs to test."""
    out, pos = [], {}
    for i, st in enumerate(steps):
        if st["kind"] == "align":
            f, g = (int(x) for x in st["fingers"])
            P = dense_path(st["path"], h)
            out.append((i, f, g, P[:, 0], P[:, 1]))
            pos = {f: float(P[-1, 0]), g: float(P[-1, 1])}
        else:
            p, k, r = int(st["place"]), int(st["keep"]), int(st["release"])
            at = float(st["at"])
            for q in (k, r):
                out.append((i, p, q, np.array([at]), np.array([pos[q]])))
            pos = {k: pos[k], p: at}
    return out


def plan_collisions(hand, steps, *, memo=None) -> list:
    """The crossing states of a hand plan's ``steps`` (see the module documentation).

    One record per step and finger pair that crosses somewhere: ``{"step": i, "kind",
    "fingers": (f, g), "at": (u, w), "index": k, "count": n}`` — the first crossing
    state of the ``n`` tested (``k`` its index; for a switch ``n = 1``).  ``memo`` (a dict,
    kept across calls) saves re-testing the states of earlier plans.  Empty for a hand
    without kinematics.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> P = ir.load_shape("builtin:square")
    >>> h = ir.Hand.planar(P, bases=[(-2, 0), (2, 0), (0, 2)], links=[(1.5, 1.5)] * 3,
    ...                    link_collision=False)
    >>> steps = [{"kind": "align", "fingers": [1, 2], "path": [[0.5, 2.5], [0.5, 0.5]]}]
    >>> [(c["kind"], c["at"]) for c in plan_collisions(h, steps)]
    [('align', (0.5, 0.5))]
    """
    if hand.kinematics is None or not steps:
        return []
    memo = {} if memo is None else memo
    qs = _queries(steps, LINK_STEP_REL * hand.perimeter)
    todo = {}
    for _, f, g, u, w in qs:
        for x, y in zip(u.tolist(), w.tolist()):
            if (f, g, x, y) not in memo:
                todo.setdefault((f, g), {})[(x, y)] = None
    for (f, g), pts in todo.items():
        xy = np.array(list(pts), dtype=float).reshape(-1, 2)
        ok = links_clear_many(hand, f, xy[:, 0], g, xy[:, 1])
        memo.update(zip(((f, g, x, y) for x, y in xy.tolist()), ok.tolist()))
    out = []
    for i, f, g, u, w in qs:
        bad = [k for k, (x, y) in enumerate(zip(u.tolist(), w.tolist())) if not memo[(f, g, x, y)]]
        if bad:
            k = bad[0]
            out.append({"step": i, "kind": steps[i]["kind"], "fingers": (f, g),
                        "at": (float(u[k]), float(w[k])), "index": k, "count": len(u)})
    return out


def blame(route, collision):
    """What to exclude for one collision of the plan along ``route`` (its node list): a switch
    edge ``("edge", (a, b))`` with ``a < b``, the goal node ``("goal", v)``, or the start
    ``("start", None)``.

    Step ``2k`` is the align inside ``route[k]``, step ``2k + 1`` the switch to
    ``route[k + 1]``.  A crossing switch is its edge.  A crossing align is the switch that
    leaves its node (its exit is that switch's witness), or, in the last node, the switch
    that enters it; at the plan's very first state the start, at its very last (or in a
    plan without switches) the goal node.

    Examples
    --------
    >>> blame([4, 7, 9], {"step": 3, "index": 0, "count": 1})
    ('edge', (7, 9))
    >>> blame([4, 7, 9], {"step": 4, "index": 5, "count": 9})
    ('edge', (7, 9))
    >>> blame([4], {"step": 0, "index": 0, "count": 9})
    ('start', None)
    """
    i, k, n = collision["step"], collision["index"], collision["count"]
    last = len(route) - 1
    if i % 2:
        a, b = route[i // 2], route[i // 2 + 1]
        return "edge", (min(a, b), max(a, b))
    j = i // 2
    if j == 0 and k == 0:
        return "start", None
    if (j == last and k == n - 1) or last == 0:
        return "goal", route[-1]
    a, b = (route[j], route[j + 1]) if j < last else (route[j - 1], route[j])
    return "edge", (min(a, b), max(a, b))


def describe(c, steps) -> str:
    """One phrase for a collision record."""
    f, g = c["fingers"]
    u, w = c["at"]
    st = steps[c["step"]]
    what = "switch" if st["kind"] == "switch" else "align"
    return f"finger {f} at {u:.6g} and finger {g} at {w:.6g} cross (steps[{c['step']}], {what})"


def without_edges(adj, excluded):
    """The sparse adjacency ``adj`` without the (undirected) edges of ``excluded`` (a copy
    when there are any).

    Examples
    --------
    >>> from scipy.sparse import csr_matrix
    >>> without_edges(csr_matrix(np.ones((3, 3))), {(0, 2)}).toarray().tolist()
    [[1.0, 1.0, 0.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]]
    """
    if not excluded:
        return adj
    m = adj.tolil(copy=True)
    for a, b in excluded:
        m[a, b] = m[b, a] = 0
    m = m.tocsr()
    m.eliminate_zeros()
    return m


def crossing_message(start, excluded, found, rounds=None) -> str:
    """The one-line message when every route crosses links: the ``start`` (text), how many
    switches were excluded, the last few collisions ``found`` (phrases of :func:`describe`).
    """
    why = "; ".join(dict.fromkeys(found[-3:]))
    head = f"no regrasp sequence with clear finger links from the start {start}"
    if rounds is not None:
        return f"{head}: after {rounds} re-routings the plans still cross ({why})"
    return f"{head}: every route crosses them ({len(excluded)} switches excluded; {why})"
