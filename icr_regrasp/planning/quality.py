"""ε-robust queries: the widest path over the switching graph with a certified per-edge best ε.

``objective="epsilon"`` finds the plan whose worst switch grasp has the largest
Ferrari–Canny ε (:func:`icr_regrasp.epsilon_quality`).  A switch along edge
``(a, b)`` keeps one finger at a shared coordinate ``c`` of an overlap arc and
passes from a grasp of node ``a`` on the line ``coord[x] = c`` to one of node
``b`` on its line (with a hand: the kept finger's coordinate in each node's own
pair space, and the released and the placed finger at least the hand's
separation apart); its ε is the smaller of the two grasps' ε (between them
the hand holds with three contacts, never worse than either pair).  With
``f_s(c)`` the largest ε of a grasp of node ``s`` on its line (strictly force
closure, in node ``s``), the edge's value is ``max_c min(f_a(c), f_b(c))`` over
its axes and arcs.

The per-edge value is certified by branch and bound over grasp space
(:mod:`icr_regrasp.margins.epsilon`): a lower value attained by real switch grasps and an upper
bound of every switch grasp's ε, at most the gap ``δ`` apart
(``epsilon_gap=``, default :data:`~icr_regrasp.core.tolerance.EPSILON_GAP`).

The plan is the widest path over the lower values (exact,
:func:`icr_regrasp.core.widest.widest_bottleneck`), its switches the grasps that
attain them; the widest path over the upper values bounds every plan's
bottleneck, so the plan is optimal within their difference
(``stats["epsilon_gap"]``).
"""

from __future__ import annotations

import math

import numpy as np

from ..core.caches import declare_cache
from ..core.errors import NoRegraspSequence
from ..core.tolerance import EPSILON_GAP
from ..core.widest import widest_bottleneck
from ..graph.base import AXES
from ..grasp.quality import epsilon_quality
from ..margins.epsilon import certify_switches, check_gap
from .routes import SwitchTable
from .weights import edge_matrix

# the cache key this module owns on every switching graph
declare_cache("epsilon", "planning: certified per-edge best switch ε and its switch grasps, "
                         "by norm and gap")

__all__ = ["EPSILON_GAP", "check_gap", "epsilon_edge_values", "epsilon_switches", "switch_rows",
           "epsilon_bottlenecks", "epsilon_stats", "epsilon_adjacency", "epsilon_switch",
           "switch_epsilons"]


def epsilon_edge_values(sg, *, norm="L1", gap=EPSILON_GAP):
    """The certified per-edge best switch ε, cached on the graph (by norm and gap).

    ``gap=None`` is the default gap.

    Returns
    -------
    dict
        ``"records"``: the :func:`certify_switches` result; ``"lower"``,
        ``"upper"``: ``{(a, b): value}`` per switching edge (both axes, every
        arc), the best ε of a found switch grasp and an upper bound of every
        switch grasp's ε.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> v = epsilon_edge_values(sg)
    >>> all(0 < v["lower"][k] <= v["upper"][k] <= v["lower"][k] + 1e-4 for k in v["lower"])
    True
    """
    from_cache = sg.cache("epsilon")
    key = (norm, check_gap(EPSILON_GAP if gap is None else gap))
    if key not in from_cache:
        rec = certify_switches(sg, norm=norm, gap=key[1])
        lower, upper = {}, {}
        for (a, b), lo, up in zip(rec["edges"], rec["lower"].tolist(), rec["upper"].tolist()):
            lower[(a, b)] = max(lower.get((a, b), 0.0), lo)
            upper[(a, b)] = max(upper.get((a, b), 0.0), up)
        from_cache[key] = {"records": rec, "lower": lower, "upper": upper}
    return from_cache[key]


# ------------------------------------------------------------ planning
def switch_rows(sg, R, vals):
    """The switch table of a free graph's records: one row per record with a switch grasp."""
    rec = vals["records"]
    g = rec["grasp"]
    keep = np.flatnonzero(np.isfinite(g[:, 0]) & (rec["lower"] > 0))
    sws = [rec["switches"][k] for k in keep]
    A = np.array([sw.a for sw in sws], np.int64)
    B = np.array([sw.b for sw in sws], np.int64)
    AX = np.array([AXES.index(sw.axis) for sw in sws], np.int64)
    c, ya, yb = g[keep, 0], g[keep, 1], g[keep, 2]
    va = np.where(AX[:, None] == 0, np.stack([c, ya], 1), np.stack([ya, c], 1))
    vb = np.where(AX[:, None] == 0, np.stack([c, yb], 1), np.stack([yb, c], 1))
    va, vb = va.reshape(-1, 2), vb.reshape(-1, 2)
    G = sg.grasps
    pa, pb = G.locate(va[:, 0], va[:, 1]), G.locate(vb[:, 0], vb[:, 1])
    m = rec["lower"][keep]
    return SwitchTable(A, B, AX, G.lift(pa, va), G.lift(pb, vb), pa, pb, m, margin=m,
                       centre=R.centre)


def epsilon_bottlenecks(s_nodes, g_nodes, vals):
    """``(lower, upper)``: the widest paths over the per-edge lower values and upper bounds."""
    by_node = {}
    for a, b in vals["upper"]:
        by_node.setdefault(a, []).append((b, (a, b)))
        by_node.setdefault(b, []).append((a, (a, b)))
    lo = widest_bottleneck(by_node.get, s_nodes, g_nodes, lambda k: vals["lower"].get(k, 0.0))
    up = widest_bottleneck(by_node.get, s_nodes, g_nodes, lambda k: vals["upper"].get(k, 0.0))
    return lo, up, by_node


def epsilon_stats(vals, lo, up, norm):
    """The plan's ε stats: the bottleneck, its certified upper bound and the method."""
    rec = vals["records"]
    fin = lo is not None and math.isfinite(lo)
    out = {"epsilon_norm": norm,
           "epsilon_method": (f"branch and bound, gap {rec['gap']:.3g} "
                              + ("(converged)" if rec["converged"] else
                                 f"(stopped after {rec['rounds']} rounds)")),
           "epsilon_bottleneck": float(lo) if fin else None,
           "epsilon_upper_bound": float(up) if fin and up is not None else None}
    out["epsilon_gap"] = (out["epsilon_upper_bound"] - out["epsilon_bottleneck"]) if fin else None
    return out


def epsilon_switches(sg, R, s_nodes, g_nodes, *, norm="L1", gap=EPSILON_GAP):
    """Widest path over the certified per-edge lower values, then the usable switch rows.

    Returns ``(table, edge_ok, stats)`` like :func:`.robust.robust_switches`:
    the switch rows whose ε reaches the bottleneck, their edges and stats
    (``epsilon_bottleneck``, ``epsilon_upper_bound``, ``epsilon_gap``,
    ``epsilon_method``, ``epsilon_norm``).

    Raises
    ------
    NoRegraspSequence
        When the start and the goal are joined but no path has a switch grasp
        of positive ε on every edge.
    """
    vals = epsilon_edge_values(sg, norm=norm, gap=gap)
    lo, up, by_node = epsilon_bottlenecks(s_nodes, g_nodes, vals)
    stats = epsilon_stats(vals, lo, up, norm)
    table = switch_rows(sg, R, vals)
    if lo is None:
        if widest_bottleneck(by_node.get, s_nodes, g_nodes, lambda k: 1.0) is not None:
            raise NoRegraspSequence(
                "no ε-robust plan: every route from the start to the goal has a switch with no "
                "switch grasp of positive ε; objective='fewest' plans one")
        z = np.zeros(0, np.int64)
        return (SwitchTable(z, z, z, np.zeros((0, 2)), np.zeros((0, 2)), z, z, np.zeros(0),
                            margin=np.zeros(0), centre=R.centre), set(), stats)
    tol = sg.tolerance.value_rel * max(1.0, abs(lo)) if math.isfinite(lo) else 0.0
    ok = table.margin >= lo - tol
    use = SwitchTable(table.a[ok], table.b[ok], table.axis[ok], table.va[ok], table.vb[ok],
                      table.pa[ok], table.pb[ok], table.clearance[ok], margin=table.margin[ok],
                      centre=R.centre)
    return use, {(int(a), int(b)) for a, b in zip(use.a, use.b)}, stats


# ------------------------------------------------------------ a hand's graph
def epsilon_adjacency(sg, s_nodes, g_nodes, *, norm="L1", gap=EPSILON_GAP, excluded=()):
    """The widest path over the certified lower values of a hand's graph, and the adjacency
    (sparse, 1 per edge) of the edges whose value reaches it; ``(adjacency, stats)``.
    Edges in ``excluded`` (``(a, b)``, a < b: switches whose finger links cross) drop out.

    Raises
    ------
    NoRegraspSequence
        When the start and a goal are joined but no route has a switch grasp of
        positive ε on every edge.
    """
    vals = epsilon_edge_values(sg, norm=norm, gap=gap)
    if excluded:
        drop = {(min(e), max(e)) for e in excluded}
        vals = dict(vals, **{side: {k: v for k, v in vals[side].items()
                                    if (min(k), max(k)) not in drop} for side in ("lower", "upper")})
    lo, up, by_node = epsilon_bottlenecks(s_nodes, g_nodes, vals)
    stats = epsilon_stats(vals, lo, up, norm)
    n = sg.num_nodes
    if lo is None:
        if widest_bottleneck(by_node.get, s_nodes, g_nodes, lambda k: 1.0) is not None:
            raise NoRegraspSequence(
                "no ε-robust plan: every route from the start to the goal has a switch with no "
                "switch grasp of positive ε; objective='fewest' plans one")
        keep = []
    else:
        tol = sg.tolerance.value_rel * max(1.0, abs(lo)) if math.isfinite(lo) else 0.0
        keep = [k for k, v in vals["lower"].items() if v > 0 and v >= lo - tol]
    return edge_matrix(n, {k: 1.0 for a, b in keep for k in ((a, b), (b, a))}), stats


def epsilon_switch(sg, a, b, *, norm="L1", gap=EPSILON_GAP):
    """The switch from node ``a`` to node ``b`` of a hand's graph at its best switch grasp.

    Returns ``((piece, point) in a, (piece, point) in b, step)``: points in each node's
    pair space, the step a plan's switch record (``keep``, ``release``, ``place``, ``at``).
    """
    rec = epsilon_edge_values(sg, norm=norm, gap=gap)["records"]
    k = max((i for i, sw in enumerate(rec["switches"]) if {sw.a, sw.b} == {a, b}),
            key=lambda i: rec["lower"][i])
    sw = rec["switches"][k]
    c, y_a, y_b = rec["grasp"][k].tolist()
    ends = []
    for node, ax, y in ((sw.a, sw.axis, y_a), (sw.b, sw.axis_b, y_b)):
        pt = np.array([c, y] if ax == "u" else [y, c], float)
        S = sg.space_of(node)
        ends.append((int(S.grasps.locate(pt[0], pt[1])), pt))
    f = sw.fingers
    if sw.a == a:
        release, place, at = f["release"], f["place"], y_b
    else:
        ends.reverse()
        release, place, at = f["place"], f["release"], y_a
    step = {"kind": "switch", "keep": int(f["keep"]), "release": int(release),
            "place": int(place), "at": float(np.mod(at, sg.perimeter)), "margin": None,
            "squares": None}
    return ends[0], ends[1], step


def switch_epsilons(sg, steps, *, norm="L1") -> list:
    """The ε of each switch of ``steps``: the smaller of the grasps before and after it.

    The grasp before a switch is the last point of the align step before it,
    the grasp after it the first point of the next (:func:`icr_regrasp.epsilon_quality`;
    ε depends only on the two contact positions, so a hand's pair order does not matter).
    """
    out = []
    for k, st in enumerate(steps):
        if st["kind"] != "switch":
            continue
        before, after = steps[k - 1]["path"][-1], steps[k + 1]["path"][0]
        e = epsilon_quality(sg.polygon, sg.half_angle_deg, [before[0], after[0]],
                            [before[1], after[1]], norm=norm)
        out.append(float(e.min()))
    return out
