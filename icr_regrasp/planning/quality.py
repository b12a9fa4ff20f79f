"""ε-robust queries: the widest path over the switching graph with a per-edge best ε.

``objective="epsilon"`` finds the plan whose worst switch grasp has the largest
Ferrari–Canny ε (:func:`icr_regrasp.epsilon_quality`) **among sampled switch
grasps**.  A switch along edge ``(a, b)`` and axis ``x`` keeps one finger at the
shared coordinate ``c`` of an overlap arc and passes from a grasp of node ``a``
to one of node ``b`` on the line ``coord[x] = c``; its ε is the smaller of the two
grasps' ε (between them the hand holds with three contacts, never worse than
either pair).

The per-edge value is computed by sampling, not optimised:
:data:`C_FRACTIONS` of each overlap arc for ``c`` (never its ends), and on each
line :data:`Y_FRACTIONS` of every piece's cross-section interval for the other
finger; a sample counts only where it is strictly force closure in its node.
The value is therefore a **lower bound** of the best ε over the edge's switch
grasps, and the plan's ε bottleneck (``stats["epsilon_bottleneck"]``) a lower
bound of the best plan's.  What is exact: the widest path over these per-edge
values (:func:`icr_regrasp.core.widest.widest_bottleneck`), i.e. the plan is
optimal among plans whose switches use the sampled grasps.  Error bound:
within one cell (both contacts on fixed edges) every wrench moves by at most
``|Δu| / ρ`` when a contact moves by ``|Δu|`` (only its torque changes), so ε is
``1/ρ``-Lipschitz in the L∞ distance of grasp space for ``norm="L1"`` (in the L1
distance for ``"Linf"``); a switch grasp within distance ``h`` of a sample of its
cell has ε at most the sample's plus ``h / ρ``.  The sampling's covering radius
``h`` over a whole overlap is not computed (a piece's cross-section moves with
``c``), so no a-priori bound is claimed; ``docs/quality.md`` measures the gap
against a denser sampling.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.caches import declare_cache
from ..core.errors import NoRegraspSequence
from ..core.widest import widest_bottleneck
from ..graph.base import AXES
from ..grasp.quality import epsilon_quality
from .routes import SwitchTable
from .tighten import cross_sections

# the cache key this module owns on every switching graph
declare_cache("epsilon", "planning: sampled switch grasps with their Ferrari–Canny ε, by norm")

__all__ = ["C_FRACTIONS", "Y_FRACTIONS", "epsilon_switches", "epsilon_edge_values"]

#: fractions of an overlap arc sampled for the shared coordinate c
C_FRACTIONS = (np.arange(24) + 0.5) / 24
#: fractions of a piece's cross-section interval sampled for the other finger
Y_FRACTIONS = (np.arange(8) + 0.5) / 8


def epsilon_edge_values(sg, R, *, norm="L1"):
    """The sampled switch grasps with their ε, cached on the graph.

    Returns
    -------
    table : SwitchTable
        One row per sampled ``c`` with a force-closure grasp on both sides:
        the best-ε grasp of each side (``margin`` holds the switch's ε, the
        smaller of the two).
    values : dict
        ``{(a, b): best ε over the rows of the edge}`` (both axes), a lower bound.
    """
    cache = sg.cache("epsilon")
    if norm not in cache:
        cache[norm] = _sample(sg, R, norm)
    return cache[norm]


def _sample(sg, R, norm):
    L = R.L
    recs = []
    for a, b, d in sg.graph.edges(data=True):
        for ax in d["axes"]:
            recs.append((int(a), int(b), AXES.index(ax), d[f"{ax}_overlap"]))
    rec_id, cs = [], []
    for r, (_a, _b, _ax, arcs) in enumerate(recs):
        for lo, hi in arcs:
            cs.append(lo + C_FRACTIONS * (hi - lo))
            rec_id.append(np.full(len(C_FRACTIONS), r))
    if not cs:
        z = np.zeros(0, np.int64)
        return SwitchTable(z, z, z, np.zeros((0, 2)), np.zeros((0, 2)), z, z, np.zeros(0),
                           margin=np.zeros(0), centre=R.centre), {}
    rec_id, cs = np.concatenate(rec_id), np.mod(np.concatenate(cs), L)
    A = np.array([r[0] for r in recs])[rec_id]
    B = np.array([r[1] for r in recs])[rec_id]
    AX = np.array([r[2] for r in recs])[rec_id]
    ea, pa_pts = _best_on_lines(sg, R, A, AX, cs, norm)
    eb, pb_pts = _best_on_lines(sg, R, B, AX, cs, norm)
    score = np.minimum(ea, eb)
    keep = np.flatnonzero(score > 0)
    G = sg.grasps
    va, vb = pa_pts[keep], pb_pts[keep]
    pa, pb = G.locate(va[:, 0], va[:, 1]), G.locate(vb[:, 0], vb[:, 1])
    table = SwitchTable(A[keep], B[keep], AX[keep], G.lift(pa, va), G.lift(pb, vb), pa, pb,
                        score[keep], margin=score[keep], centre=R.centre)
    values = {}
    for a, b, s in zip(A[keep].tolist(), B[keep].tolist(), score[keep].tolist()):
        values[(a, b)] = max(values.get((a, b), 0.0), s)
    return table, values


def _best_on_lines(sg, R, nodes, axes, cs, norm):
    """For each (node, axis, c): the best-ε force-closure grasp of the node on its line."""
    G = sg.grasps
    K = len(cs)
    best = np.zeros(K)
    pts_out = np.zeros((K, 2))
    q_all, p_all = [], []
    keys = nodes * 2 + axes
    for key in np.unique(keys):
        sel = np.flatnonzero(keys == key)
        node, ax = int(key // 2), int(key % 2)
        lo, hi = cross_sections(G, sg.nodes.node_pieces[node], ax, cs[sel])
        ci, pi = np.nonzero(hi - lo > R.eps)
        if len(ci) == 0:
            continue
        y = lo[ci, pi][:, None] + Y_FRACTIONS[None, :] * (hi - lo)[ci, pi][:, None]
        x = np.broadcast_to(cs[sel][ci][:, None], y.shape)
        pts = np.stack([x, y], axis=-1) if ax == 0 else np.stack([y, x], axis=-1)
        q_all.append(np.repeat(sel[ci], len(Y_FRACTIONS)))
        p_all.append(pts.reshape(-1, 2))
    if not q_all:
        return best, pts_out
    q, pts = np.concatenate(q_all), np.mod(np.concatenate(p_all), R.L)
    eps = epsilon_quality(sg.polygon, sg.half_angle_deg, pts[:, 0], pts[:, 1], norm=norm)
    eps = np.where(sg.nodes_at(pts[:, 0], pts[:, 1]) == nodes[q], eps, 0.0)
    order = np.lexsort((-eps, q))
    head = np.r_[True, q[order][1:] != q[order][:-1]]
    idx = order[head]
    best[q[idx]] = eps[idx]
    pts_out[q[idx]] = pts[idx]
    return best, pts_out


def epsilon_switches(sg, R, s_nodes, g_nodes, *, norm="L1"):
    """Widest path over the sampled per-edge ε, then the usable switch rows.

    Returns ``(table, edge_ok, stats)`` like :func:`.robust.robust_switches`:
    the switch table restricted to rows whose ε reaches the bottleneck, the
    edges of those rows and stats (``epsilon_bottleneck``, a lower bound, and the
    sampling).

    Raises
    ------
    NoRegraspSequence
        When the start and the goal are joined but no path has a sampled switch
        grasp of positive ε on every edge.
    """
    table, values = epsilon_edge_values(sg, R, norm=norm)
    by_node = {}
    for a, b in sg.graph.edges():
        by_node.setdefault(int(a), []).append((int(b), (int(a), int(b))))
        by_node.setdefault(int(b), []).append((int(a), (int(a), int(b))))
    stats = {"epsilon_norm": norm,
             "epsilon_sampling": f"{len(C_FRACTIONS)} c per overlap arc x {len(Y_FRACTIONS)} "
                                 "per cross-section interval (a lower bound)"}
    B = widest_bottleneck(by_node.get, s_nodes, g_nodes, lambda k: values.get(k, 0.0))
    if B is None:
        if widest_bottleneck(by_node.get, s_nodes, g_nodes, lambda k: 1.0) is not None:
            raise NoRegraspSequence(
                "no ε-robust plan: every route from the start to the goal has a switch with no "
                "sampled switch grasp of positive ε; objective='fewest' plans one")
        z = np.zeros(0, np.int64)
        return (SwitchTable(z, z, z, np.zeros((0, 2)), np.zeros((0, 2)), z, z, np.zeros(0),
                            margin=np.zeros(0), centre=R.centre), set(), stats)
    tol = sg.tolerance.value_rel * max(1.0, abs(B)) if math.isfinite(B) else 0.0
    ok = table.margin >= B - tol
    use = SwitchTable(table.a[ok], table.b[ok], table.axis[ok], table.va[ok], table.vb[ok],
                      table.pa[ok], table.pb[ok], table.clearance[ok], margin=table.margin[ok],
                      centre=R.centre)
    stats["epsilon_bottleneck"] = None if math.isinf(B) else float(B)
    return use, {(int(a), int(b)) for a, b in zip(use.a, use.b)}, stats
