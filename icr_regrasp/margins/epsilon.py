"""The certified best switch ε of every switching edge, by branch and bound.

For a switch record ``(a, b, axis)`` (:meth:`~icr_regrasp.graph.base.GraphBase.switches`)
and a shared coordinate ``c`` of its overlap arcs, ``f_s(c)`` is the largest ε
(:func:`icr_regrasp.epsilon_quality`) of a grasp of node ``s`` on its line
``coord = c`` (strictly force closure, in node ``s``); the record's value is
``max_c min(f_a(c), f_b(c))`` (with a hand, the released and the placed finger at
least the separation apart).  :func:`certify_switches` brackets it.

**The bound.**  A piece ``G_ij`` lies in one cell (first contact on edge ``i``,
second on edge ``j``).  With the cell's edge normals held fixed and the
contacts moved along the edges' *lines* (:func:`~icr_regrasp.grasp.quality.cell_epsilon`),
moving a contact by ``Δ`` moves each of its edge wrenches by at most ``|Δ|/ρ``
(``ρ`` the torque scale; only the torque changes, the lever arm moving along
the unit force's line at most ``|Δ|``), so the wrench space moves by at most
that in the Hausdorff distance (for the L∞ norm's Minkowski sum: the two
contacts' moves add), and the radius of the largest ball about the origin by no
more.  So for a box ``B`` of grasp space (half sides ``s_c``, ``s_y``, centre
``z``) that meets the piece, ``sup_{B ∩ piece} ε ≤ ε_cell(z) + max(s_c, s_y)/ρ``
for ``norm="L1"`` and ``+ (s_c + s_y)/ρ ≤ 2 max(s_c, s_y)/ρ`` for ``"Linf"``
(plus :data:`~icr_regrasp.core.tolerance.EPSILON_ZERO`, the threshold below
which ε is 0).

**Branch and bound** (:func:`certify_switches`, vectorised over all boxes of all
edges at once).  Each switch record ``(a, b, axis)`` starts with
:data:`START_INTERVALS` c-intervals per piece of an overlap arc between two of the
polygon's vertices (so that the kept contact's edge is one all over an interval:
``ε`` jumps where it passes a vertex); an interval holds, for each
side, boxes ``(piece, y-interval)`` covering the piece's slab ``{coord ∈ I}``
(its y-range from the cross sections at the ends of ``I`` cut to the piece's own
c-range and the piece's vertices inside it; a piece meeting ``I`` in a single
``c`` gives no box).  A side's bound on the interval is the largest bound of
its boxes and the interval's upper bound the smaller of the two sides'.  The
record's lower value is the best ``min(ε_a, ε_b)`` of real switch grasps found
so far: at each interval's midpoint ``c`` the box centres are evaluated with
:func:`~icr_regrasp.epsilon_quality` and count only where strictly force
closure in their node (``nodes_at``), with a hand only pairs that are
separated.  Boxes and intervals whose bound is at most the lower value plus
the gap ``δ`` are dropped (the largest dropped bound ``D`` is remembered: where
a side's best grasp lies in a dropped box, that side's ε, and so the switch's,
is at most ``D``); the others are split on their *binding* sides (the side of the
smaller bound and the side of the smaller real ε at the midpoint; the other
side's boxes stay valid, only looser): an interval in half in ``c`` when it is
wider than the binding sides' tallest box, else their tall boxes in half in
``y``.  The record's upper bound is the larger of ``D`` and its live intervals'
bounds: every switch grasp of the record has ε at most that.  With a hand the
bound ignores the separation (a relaxation: still an upper bound), so where the
separation binds the gap need not close.  It stops when no interval is left (then
``upper − lower ≤ δ`` for every record) or after :data:`MAX_ROUNDS` rounds or
:data:`MAX_BOXES` live boxes; the achieved gaps are reported either way.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import InvalidInputError
from ..core.options import as_float
from ..core.tolerance import EPSILON_GAP, EPSILON_ZERO, SLACK
from ..graph.base import AXES
from ..grasp.quality import NORMS, cell_epsilon, epsilon_quality, mass_frame

__all__ = ["START_INTERVALS", "MAX_ROUNDS", "MAX_BOXES", "certify_switches", "check_gap"]

#: c-intervals each vertex-free piece of an overlap arc starts with
START_INTERVALS = 4
#: the branch and bound stops after this many rounds (each evaluates every live box) ...
MAX_ROUNDS = 60
#: ... or when more boxes than this are live
MAX_BOXES = 400_000
# the best grasps per interval and side tried in pairs (the released and the placed finger
# must be apart: with a hand at least its separation, and never at one point)
_PAIR_CANDIDATES = 4



def check_gap(gap) -> float:
    """The gap ``δ`` as a float: finite and positive.

    Examples
    --------
    >>> check_gap(1e-3)
    0.001
    >>> check_gap(0)
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: epsilon_gap must be a positive finite number, got 0.0
    """
    g = as_float(gap, "epsilon_gap")
    if not (g > 0 and math.isfinite(g)):
        raise InvalidInputError(f"epsilon_gap must be a positive finite number, got {g!r}")
    return g


def certify_switches(sg, *, norm="L1", gap=EPSILON_GAP):
    """Branch and bound of every switch record's best ε (module docstring).

    Returns
    -------
    dict
        Per switch (``sg.switches()`` order): ``"switches"`` (the records),
        ``"edges"`` (``(a, b)``), ``"lower"`` and ``"upper"`` (arrays),
        ``"grasp"`` (``(S, 3)``: ``c``, the other finger in ``a`` and in ``b``,
        NaN where no switch grasp of positive ε was found); and ``"rounds"``,
        ``"boxes"`` (boxes evaluated), ``"converged"`` (no interval left),
        ``"gap"`` (the δ asked for).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> r = certify_switches(sg)
    >>> r["converged"], bool((r["upper"] - r["lower"] <= r["gap"]).all())
    (True, True)
    """
    if norm not in NORMS:
        raise InvalidInputError(f"norm must be one of {NORMS}, got {norm!r}")
    gap = check_gap(gap)
    sws = list(sg.switches())
    T = _PieceTable(sg)
    S = len(sws)
    low, drop, best = np.zeros(S), np.zeros(S), np.full((S, 3), np.nan)
    ivs, boxes = _start(sg, T, sws)
    rho = mass_frame(sg.polygon)[2]
    sep = np.array([0.0 if sw.separation is None else sw.separation for sw in sws])
    rounds = evaluated = 0
    live_ub = np.zeros(S)
    while len(ivs["rec"]):
        rounds += 1
        evaluated += len(boxes["iv"])
        bound, real, nodes_ok = _evaluate(sg, T, ivs, boxes, norm, rho)
        _improve(sg, ivs, boxes, real, nodes_ok, sep, low, best)
        side_lo = np.zeros((len(ivs["rec"]), 2))
        np.maximum.at(side_lo, (boxes["iv"], boxes["side"]), real)
        rec_of_box = ivs["rec"][boxes["iv"]]
        cut = bound <= low[rec_of_box] + gap
        np.maximum.at(drop, rec_of_box[cut], bound[cut])
        boxes, bound = _take(boxes, ~cut), bound[~cut]
        side_ub = np.zeros((len(ivs["rec"]), 2))
        np.maximum.at(side_ub, (boxes["iv"], boxes["side"]), bound)
        ub = side_ub.min(1)
        dead = ub <= low[ivs["rec"]] + gap
        np.maximum.at(drop, ivs["rec"][dead], ub[dead])
        live_ub = np.zeros(S)
        np.maximum.at(live_ub, ivs["rec"][~dead], ub[~dead])
        keep_box = ~dead[boxes["iv"]]
        ivs, boxes = _keep_intervals(ivs, boxes, ~dead)
        if rounds >= MAX_ROUNDS or len(boxes["iv"]) > MAX_BOXES or not len(ivs["rec"]):
            break
        ivs, boxes = _split(T, ivs, boxes, bound[keep_box], side_lo[~dead])
    upper = np.maximum(drop, live_ub)
    return {"switches": sws, "edges": [(sw.a, sw.b) for sw in sws], "lower": low,
            "upper": np.maximum(upper, low), "grasp": best, "rounds": rounds, "boxes": evaluated,
            "converged": not len(ivs["rec"]), "gap": gap}


class _PieceTable:
    """Every grasp space's pieces in one table (global piece ids) and each node's pieces."""

    def __init__(self, sg):
        verts, counts, cells, space = [], [], [], []
        self.base = {}
        self.eps = sg.tolerance.length(sg.perimeter)
        self.spaces = list(sg.spaces.values())
        off = 0
        for k, Sp in enumerate(self.spaces):
            G = Sp.grasps
            self.base[Sp.pair] = off
            verts.append(G.vertices)
            counts.append(G.counts)
            cells.append(G.cells)
            space.append(np.full(G.num_pieces, k))
            off += G.num_pieces
        self.V = np.concatenate(verts) if verts else np.zeros((0, 8, 2))
        self.counts = np.concatenate(counts).astype(np.int64)
        self.cells = np.concatenate(cells).astype(np.int64)
        self.space = np.concatenate(space).astype(np.int64)
        # each node's pieces by the edge of the contact on each axis: key (node, axis, edge)
        n = sg.polygon.n
        node_of, piece = [], []
        for v in range(sg.num_nodes):
            Sp = sg.space_of(v)
            ks = np.asarray(Sp.nodes.node_pieces[v - Sp.offset], np.int64) + self.base[Sp.pair]
            node_of.append(np.full(len(ks), v, np.int64))
            piece.append(ks)
        node_of = np.concatenate(node_of) if node_of else np.zeros(0, np.int64)
        piece = np.concatenate(piece) if piece else np.zeros(0, np.int64)
        key = np.r_[node_of * 2 * n + self.cells[piece, 0], node_of * 2 * n + n + self.cells[piece, 1]]
        order = np.argsort(key, kind="stable")
        self.n = n
        self.keys = key[order]
        self.flat = np.r_[piece, piece][order]

    def pieces_of(self, node, axis, edge):
        """``(start, count)`` in :attr:`flat` of the pieces of ``node`` whose contact on ``axis``
        lies on ``edge`` (vectorised).
        """
        key = node * 2 * self.n + axis * self.n + edge
        lo = np.searchsorted(self.keys, key, side="left")
        hi = np.searchsorted(self.keys, key, side="right")
        return lo, hi - lo


def _start(sg, T, sws):
    """The first c-intervals of every record and their boxes (every piece's slab)."""
    L = sg.perimeter
    cum = sg.polygon.cumulative
    rec, c0, c1 = [], [], []
    for r, sw in enumerate(sws):
        for lo, hi in sw.arcs:
            parts = [(lo, min(hi, L))] + ([(0.0, hi - L)] if hi > L else [])
            for p, q in parts:
                # cut at the polygon's vertices: the kept contact's edge, and with it
                # both sides' cells, is the same all over an interval
                cuts = np.unique(np.r_[p, cum[(cum > p) & (cum < q)], q])
                for x0, x1 in zip(cuts[:-1], cuts[1:]):
                    if x1 - x0 <= T.eps:
                        continue
                    e = x0 + (x1 - x0) * np.arange(START_INTERVALS + 1) / START_INTERVALS
                    rec += [r] * START_INTERVALS
                    c0.append(e[:-1])
                    c1.append(e[1:])
    ivs = {"rec": np.asarray(rec, np.int64),
           "c0": np.concatenate(c0) if c0 else np.zeros(0), "c1": np.concatenate(c1) if c1 else np.zeros(0)}
    node = np.array([[sw.a, sw.b] for sw in sws], np.int64).reshape(-1, 2)
    axis = np.array([[AXES.index(sw.axis), AXES.index(sw.axis_b)] for sw in sws],
                    np.int64).reshape(-1, 2)
    n_iv = len(ivs["rec"])
    iv = np.repeat(np.arange(n_iv), 2)
    side = np.tile([0, 1], n_iv)
    nd = node[ivs["rec"][iv], side]
    ax = axis[ivs["rec"][iv], side]
    edge = sg.polygon.edge_of(0.5 * (ivs["c0"] + ivs["c1"])[iv])[0]
    start, cnt = T.pieces_of(nd, ax, edge)
    row = np.repeat(np.arange(len(iv)), cnt)
    first = np.cumsum(cnt) - cnt
    piece = T.flat[start[row] + np.arange(len(row)) - first[row]]
    boxes = {"iv": iv[row], "side": side[row], "piece": piece, "axis": ax[row], "node": nd[row],
             "y0": np.full(len(row), -np.inf), "y1": np.full(len(row), np.inf),
             "c0": ivs["c0"][iv[row]], "c1": ivs["c1"][iv[row]]}
    return ivs, _clip(T, ivs, boxes)


def _clip(T, ivs, boxes):
    """Each box cut to its piece's slab over its interval; empty boxes dropped.

    A box's own c-range is the interval's cut to the piece's c-range: a piece that
    meets the interval in a single ``c`` only (a vertex line, where a contact's
    real cone is the next edge's) gives no box.
    """
    c0, c1, lo, hi = _slab(T, boxes["piece"], boxes["axis"], ivs["c0"][boxes["iv"]],
                           ivs["c1"][boxes["iv"]])
    y0, y1 = np.maximum(boxes["y0"], lo), np.minimum(boxes["y1"], hi)
    keep = np.isfinite(y0) & np.isfinite(y1) & (y1 >= y0) & (c1 - c0 > T.eps)
    out = _take(boxes, keep)
    out["y0"], out["y1"], out["c0"], out["c1"] = y0[keep], y1[keep], c0[keep], c1[keep]
    return out


def _slab(T, piece, axis, c0, c1):
    """Each piece's c-range cut to ``[c0, c1]`` and its y-range there (``lo > hi`` where none)."""
    V = T.V[piece]
    x = np.where(axis[:, None] == 0, V[..., 0], V[..., 1])
    y = np.where(axis[:, None] == 0, V[..., 1], V[..., 0])
    cnt = T.counts[piece]
    k = np.arange(V.shape[1])
    valid = k[None, :] < cnt[:, None]
    c0 = np.maximum(c0, np.where(valid, x, np.inf).min(1))
    c1 = np.minimum(c1, np.where(valid, x, -np.inf).max(1))
    nxt = (k[None, :] + 1) % np.maximum(cnt, 1)[:, None]
    xb, yb = np.take_along_axis(x, nxt, 1), np.take_along_axis(y, nxt, 1)
    inside = valid & (x >= c0[:, None]) & (x <= c1[:, None])
    lo = np.where(inside, y, np.inf).min(1)
    hi = np.where(inside, y, -np.inf).max(1)
    with np.errstate(invalid="ignore", divide="ignore"):
        for c in (c0, c1):
            t = (c[:, None] - x) / (xb - x)
            ok = valid & (xb != x) & (t >= 0) & (t <= 1)
            yy = y + t * (yb - y)
            lo = np.minimum(lo, np.where(ok, yy, np.inf).min(1))
            hi = np.maximum(hi, np.where(ok, yy, -np.inf).max(1))
    return c0, c1, lo, hi


def _evaluate(sg, T, ivs, boxes, norm, rho):
    """Per box: the upper bound of ε over it, the real ε at its centre and the node check."""
    c0, c1 = boxes["c0"], boxes["c1"]
    cm, ym = 0.5 * (c0 + c1), 0.5 * (boxes["y0"] + boxes["y1"])
    sc, sy = 0.5 * (c1 - c0), 0.5 * (boxes["y1"] - boxes["y0"])
    u = np.where(boxes["axis"] == 0, cm, ym)
    w = np.where(boxes["axis"] == 0, ym, cm)
    cell = T.cells[boxes["piece"]]
    P, deg = sg.polygon, sg.half_angle_deg
    e_cell = np.asarray(cell_epsilon(P, deg, cell[:, 0], cell[:, 1], u, w, norm=norm))
    lip = np.maximum(sc, sy) if norm == "L1" else sc + sy
    bound = e_cell + lip / rho + EPSILON_ZERO
    # the real grasps: the interval's midpoint c (one c for both sides of a switch)
    cm = 0.5 * (ivs["c0"] + ivs["c1"])[boxes["iv"]]
    u = np.where(boxes["axis"] == 0, cm, ym)
    w = np.where(boxes["axis"] == 0, ym, cm)
    real = np.asarray(epsilon_quality(P, deg, u, w, norm=norm))
    ok = np.zeros(len(u), bool)
    sp = T.space[boxes["piece"]]
    for k in np.unique(sp):
        sel = np.flatnonzero(sp == k)
        ok[sel] = T.spaces[k].nodes_at(u[sel], w[sel]) == boxes["node"][sel]
    return bound, np.where(ok, real, 0.0), ok


def _improve(sg, ivs, boxes, real, ok, sep, low, best):  # noqa: PLR0913, PLR0917  # the arrays
    """Raise each record's lower value by the best real switch grasp at its intervals' midpoints."""
    L = sg.perimeter
    cand = np.flatnonzero(ok & (real > 0))
    if not len(cand):
        return
    e = real[cand]
    # the candidates of each (interval, side), best first, at most _PAIR_CANDIDATES
    key = boxes["iv"][cand] * 2 + boxes["side"][cand]
    order = np.lexsort((-e, key))
    cand, e, key = cand[order], e[order], key[order]
    head = np.r_[True, key[1:] != key[:-1]]
    rank = np.arange(len(key)) - np.maximum.accumulate(np.where(head, np.arange(len(key)), 0))
    top = rank < _PAIR_CANDIDATES
    cand, e = cand[top], e[top]
    side = boxes["side"][cand]
    ia, ib = np.flatnonzero(side == 0), np.flatnonzero(side == 1)
    iva, ivb = boxes["iv"][cand[ia]], boxes["iv"][cand[ib]]
    n_iv = len(ivs["rec"])
    nb = np.bincount(ivb, minlength=n_iv)
    bstart = np.cumsum(nb) - nb                       # ib is sorted by interval
    rep = nb[iva]
    A = np.repeat(ia, rep)
    first = np.cumsum(rep) - rep
    B = ib[bstart[np.repeat(iva, rep)] + np.arange(rep.sum()) - np.repeat(first, rep)]
    if not len(A):
        return
    ya = 0.5 * (boxes["y0"] + boxes["y1"])[cand[A]]
    yb = 0.5 * (boxes["y0"] + boxes["y1"])[cand[B]]
    iv = boxes["iv"][cand[A]]
    rec = ivs["rec"][iv]
    d = np.abs(np.mod(ya - yb, L))
    d = np.minimum(d, L - d)
    apart = (d >= sep[rec]) & (d > SLACK * sg.tolerance.length(L))   # never one point
    val = np.where(apart, np.minimum(e[A], e[B]), 0.0)
    order = np.lexsort((-val, rec))
    headr = np.r_[True, rec[order][1:] != rec[order][:-1]]
    k = order[headr]
    better = val[k] > low[rec[k]]
    k = k[better]
    low[rec[k]] = val[k]
    cm = 0.5 * (ivs["c0"] + ivs["c1"])[iv[k]]
    best[rec[k]] = np.stack([cm, ya[k], yb[k]], 1)


def _split(T, ivs, boxes, bound, side_lo):
    """Split every live interval in c when wider than the tallest box of its binding sides, else
    their tall boxes in y.

    The binding sides: the side of the smaller bound and the side of the smaller real ε
    at the midpoint (``side_lo``); the other side's boxes are kept as they are (their
    bounds stay valid, only looser).
    """
    n_iv = len(ivs["rec"])
    width = ivs["c1"] - ivs["c0"]
    side_ub = np.zeros((n_iv, 2))
    np.maximum.at(side_ub, (boxes["iv"], boxes["side"]), bound)
    binding = np.argmin(side_ub, axis=1)
    limiting = np.argmin(side_lo, axis=1)
    on_binding = ((boxes["side"] == binding[boxes["iv"]])
                  | (boxes["side"] == limiting[boxes["iv"]]))
    height = boxes["y1"] - boxes["y0"]
    tall = np.zeros(n_iv)
    np.maximum.at(tall, boxes["iv"][on_binding], height[on_binding])
    in_c = width > tall
    # intervals split in c: two children, each box re-cut to its piece's slab
    par = np.flatnonzero(in_c)
    mid = 0.5 * (ivs["c0"] + ivs["c1"])
    new_id = np.full(len(width), -1)
    keep_iv = np.flatnonzero(~in_c)
    new_id[keep_iv] = np.arange(len(keep_iv))
    n0 = len(keep_iv)
    left = n0 + 2 * np.arange(len(par))
    out_iv = {"rec": np.r_[ivs["rec"][keep_iv], np.repeat(ivs["rec"][par], 2)],
              "c0": np.r_[ivs["c0"][keep_iv], np.column_stack([ivs["c0"][par], mid[par]]).ravel()],
              "c1": np.r_[ivs["c1"][keep_iv], np.column_stack([mid[par], ivs["c1"][par]]).ravel()]}
    child = np.full(len(width), -1)
    child[par] = left
    bc = in_c[boxes["iv"]]
    # boxes of unsplit intervals: the tall ones halved in y
    stay = _take(boxes, ~bc)
    h = stay["y1"] - stay["y0"]
    halve = (h >= width[stay["iv"]]) & on_binding[~bc]
    ym = 0.5 * (stay["y0"] + stay["y1"])
    one, two = _take(stay, ~halve), _take(stay, halve)
    lower, upper = dict(two), dict(two)
    lower["y1"], upper["y0"] = ym[halve], ym[halve]
    kept = _cat([one, lower, upper])
    kept["iv"] = new_id[kept["iv"]]
    moved = _take(boxes, bc)
    lchild, rchild = dict(moved), dict(moved)
    lchild["iv"] = child[moved["iv"]]
    rchild["iv"] = child[moved["iv"]] + 1
    moved = _clip(T, out_iv, _cat([lchild, rchild]))
    return out_iv, _cat([kept, moved])


def _take(d, m):
    return {k: v[m] for k, v in d.items()}


def _cat(ds):
    return {k: np.concatenate([d[k] for d in ds]) for k in ds[0]}


def _keep_intervals(ivs, boxes, keep):
    new_id = np.cumsum(keep) - 1
    ivs2 = _take(ivs, keep)
    b = _take(boxes, keep[boxes["iv"]])
    b["iv"] = new_id[b["iv"]]
    return ivs2, b
