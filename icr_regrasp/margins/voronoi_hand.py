"""The Voronoi switch search of a hand's separated switches (DESIGN.md "Hand constraints").

``max t`` s.t. ``size_a(c, x) ≥ t``, ``size_b(c, y) ≥ t`` and ``|x − y|_circ ≥ d + 2t``:
the best of three candidate families (docs/formulations.md, "The Voronoi search with a
hand").
"""

from __future__ import annotations

import time

import numpy as np

from ..core.errors import InvalidInputError
from ..geometry.arcs import split_at_seam
from ..medial.along import max_min_along
from ..medial.branches import branch_values, envelope_at
from ..medial.voronoi import linf_voronoi
from .result import SwitchResult, infeasible
from .voronoi_pairs import AXIS_INDEX, best_pair, unique

__all__ = ["hand_switch"]

def _circ(z, L):
    """Circular distance of differences ``z`` on ``[0, L)``."""
    r = np.mod(np.abs(z), L)
    return np.minimum(r, L - r)


def _hand_edge(hsg, a, b, axis):
    """The fingers, views, local nodes and kept axes of hand edge ``(a, b)``."""
    for v in (a, b):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise InvalidInputError(f"nodes must be integers, got {v!r}")
    a, b = int(a), int(b)
    want = hsg.edge_axes(a, b)[0]          # refuses a non-edge
    if axis is None:
        axis = want
    if axis not in AXIS_INDEX:
        raise InvalidInputError(f"axis must be 'u' or 'w', not {axis!r}")
    sw = hsg.switch(a, b, want)
    k = sw.fingers["keep"]
    if axis != want:
        raise InvalidInputError(f"the switch of edge ({a}, {b}) keeps finger {k}, which is "
                                f"{want} in node {a}'s pair {list(hsg.pair_of(a))}, not {axis}")
    (va, la), (vb, lb) = hsg.node_view(a), hsg.node_view(b)
    return {"a": a, "b": b, "keep": k, "release": sw.fingers["release"],
            "place": sw.fingers["place"], "axis": axis, "axis_b": sw.axis_b,
            "ia": AXIS_INDEX[axis], "ib": AXIS_INDEX[sw.axis_b],
            "view_a": va, "view_b": vb, "la": la, "lb": lb, "arcs": [list(x) for x in sw.arcs]}


def hand_switch(hsg, a, b, axis):
    """The exact optimal switch of a hand edge (DESIGN.md "Hand constraints").

    ``max t`` s.t. ``size_a(c, x) ≥ t``, ``size_b(c, y) ≥ t`` and
    ``|x − y|_circ ≥ d + 2t``: the best of three candidate families (see
    docs/formulations.md, "The Voronoi search with a hand"): pairs of branches
    of both nodes with the separation evaluated along them, and, for each node,
    its Voronoi edges with the other square placed at ``d + 2t`` on either side.
    """
    t0 = time.perf_counter()
    E = _hand_edge(hsg, a, b, axis)
    a, b = E["a"], E["b"]
    va, vb = E["view_a"], E["view_b"]
    Da, Db = linf_voronoi(va, E["la"]), linf_voronoi(vb, E["lb"])
    L = hsg.perimeter
    d = float(hsg.hand.min_separation)
    eps = hsg.grasps.tolerance.fc(L)
    pad = hsg.grasps.tolerance.length(L)
    arcs = [(lo - pad, hi + pad) for lo, hi in E["arcs"]]
    ra = Da.branches(E["axis"], arcs)
    rb = Db.branches(E["axis_b"], arcs)
    stats = {"method": "voronoi", "solver": None, "num_lps": 0,
             "voronoi_edges": int(len(ra) + len(rb)), "keep": E["keep"],
             "fingers": {"keep": E["keep"], "release": E["release"], "place": E["place"]},
             "axis_b": E["axis_b"]}
    # an upper bound: the best pair of branches without the separation; if its point is
    # separated enough, it is the optimum
    ub, c, x, y, npairs = best_pair(ra, rb, L, eps)
    best = (0.0, np.nan, np.nan, np.nan)
    family = None
    ncand = 0
    if ub > 0 and 0.5 * (_circ(x - y, L) - d) >= ub:
        best, family = (ub, c, x, y), "free"
    elif ub > 0:
        # the free optimum's point is a feasible switch: its value seeds the incumbent
        seed = min(ub, 0.5 * (_circ(x - y, L) - d))
        if seed > 0:
            best, family = (float(seed), c, x, y), "free"
        v, c, x, y, n2 = _best_pair_separated(ra, rb, L, eps, d, best[0])
        npairs += n2
        if v > best[0]:
            best, family = (v, c, x, y), "branches"
        if best[0] < ub - pad:
            for side in ("a", "b"):
                v, c, x, y, n3 = _best_on_edges(E, side, Da, Db, L, d, arcs, best[0])
                ncand += n3
                if v > best[0]:
                    best, family = (v, c, x, y), f"edges_{side}"
    stats.update(pairs=int(npairs), candidates=int(ncand), family=family, free_bound=float(ub))
    value, c, x, y = best
    if not value > 0:
        stats["seconds"] = time.perf_counter() - t0
        return infeasible(a, b, E["axis"], stats)
    ia, ib = E["ia"], E["ib"]
    c = float(np.mod(c, L))
    ca, cb = [0.0, 0.0], [0.0, 0.0]
    ca[ia], cb[ib] = c, c
    ca[1 - ia], cb[1 - ib] = float(np.mod(x, L)), float(np.mod(y, L))
    stats["separation_binding"] = bool(0.5 * (_circ(x - y, L) - d) <= value + pad)
    stats["seconds"] = time.perf_counter() - t0
    return SwitchResult(a, b, E["axis"], float(value), c, tuple(ca), tuple(cb),
                        status="optimal", stats=stats)


def _best_pair_separated(ra, rb, L, eps, d, floor=0.0):
    """``max_c min(A_i(c), B_j(c), σ(X_i(c) − Y_j(c)))`` over all branch pairs ``(i, j)``.

    ``σ(z) = (|z|_circ − d) / 2`` is piecewise linear in ``c`` (its pieces change where
    ``z ∈ (L/2)ℤ``; ``z = X − Y ∈ [−L, L]``).  For one pair on its common interval
    the optimum is at an end, at a crossing of two of the three functions (each
    crossing with ``σ`` computed for each of its four linear pieces on ``[−L, L]``),
    or at a break of ``σ``.  Only values above ``floor`` are sought; a pair is evaluated
    only if its peaks and the largest ``σ`` over it beat the incumbent.  Returns
    ``(value, c, x, y, pairs_evaluated)``.
    """
    if len(ra) == 0 or len(rb) == 0:
        return 0.0, np.nan, np.nan, np.nan, 0
    shift = np.array([L, L, 0.0, 0.0, 0.0, 0.0])
    ra = np.concatenate([ra, ra[ra[:, 0] <= eps] + shift])
    rb = np.concatenate([rb, rb[rb[:, 0] <= eps] + shift])
    best = _separated_incumbent(ra, rb, L, eps, d, floor)
    ia = np.flatnonzero(np.maximum(ra[:, 2], ra[:, 3]) > best[0])
    ib = np.flatnonzero(np.maximum(rb[:, 2], rb[:, 3]) > best[0])
    npairs = 0
    if not (len(ia) and len(ib)):
        return best + (0,)
    A, B = ra[ia], rb[ib]
    # rows' ranges of the other coordinate: a pair whose x and y ranges are never
    # d + 2·best apart is not evaluated
    xr = np.stack([np.minimum(A[:, 4], A[:, 5]), np.maximum(A[:, 4], A[:, 5])], 1)
    yr = np.stack([np.minimum(B[:, 4], B[:, 5]), np.maximum(B[:, 4], B[:, 5])], 1)
    pa_, pb_ = np.maximum(A[:, 2], A[:, 3]), np.maximum(B[:, 2], B[:, 3])
    for ii, jj in _overlapping(A[:, 0], A[:, 1], B[:, 0], B[:, 1], eps):
        zlo, zhi = xr[ii, 0] - yr[jj, 1], xr[ii, 1] - yr[jj, 0]
        half = np.floor(zhi / L - 0.5) >= np.ceil(zlo / L - 0.5)
        far = np.where(half, 0.5 * L, np.maximum(_circ(zlo, L), _circ(zhi, L)))
        ok = (np.minimum(pa_[ii], pb_[jj]) > best[0]) & (0.5 * (far - d) > best[0])
        ii, jj = ii[ok], jj[ok]
        if not len(ii):
            continue
        best, n = _separated_pairs(A[ii], B[jj], L, d, best)
        npairs += n
    return best + (npairs,)


def _separated_incumbent(ra, rb, L, eps, d, floor):
    """The incumbent of :func:`_best_pair_separated`: both envelopes at the ends of the top
    branches, ``(value, c, x, y)`` (``(floor, nan, nan, nan)`` if none beats ``floor``).
    """
    top = 32
    pts = []
    for rows in (ra, rb):
        mx = np.maximum(rows[:, 2], rows[:, 3])
        sel = np.argsort(-mx)[:top]
        pts.extend([rows[sel, 0], rows[sel, 1]])
    pts = unique(np.concatenate(pts))
    va, xa, vb, xb = envelope_at(np.concatenate([ra, rb]), pts, eps, split=len(ra))
    m = np.minimum(np.minimum(va, vb), 0.5 * (_circ(xa - xb, L) - d))
    m = np.where(np.isfinite(m), m, 0.0)
    i0 = int(np.argmax(m))
    if m[i0] > floor:
        return (float(m[i0]), float(pts[i0]), float(xa[i0]), float(xb[i0]))
    return (float(floor), np.nan, np.nan, np.nan)


def _separated_pairs(Ar, Br, L, d, best):
    """The branch pairs ``(Ar[k], Br[k])`` of :func:`_best_pair_separated` on their common
    intervals: the best ``(value, c, x, y)`` (``best`` unless one beats it) and the number
    of pairs evaluated (those whose largest ``σ`` beats ``best``).
    """
    # the pieces of |z|_circ on [-L, L]: z + L, -z, z, L - z  (coefficient, constant)
    pk = np.array([1.0, -1.0, 1.0, -1.0])
    pc = np.array([L, 0.0, 0.0, L])
    lo = np.maximum(Ar[:, 0], Br[:, 0])
    hi = np.minimum(Ar[:, 1], Br[:, 1])
    lo = np.minimum(lo, hi)
    al, xl = branch_values(Ar, lo)
    ah, xh = branch_values(Ar, hi)
    bl, yl = branch_values(Br, lo)
    bh, yh = branch_values(Br, hi)
    zl, zh = xl - yl, xh - yh
    # the largest σ over the pair: L/2 if z passes an odd multiple of L/2, else an end
    z0, z1 = np.minimum(zl, zh), np.maximum(zl, zh)
    half = np.floor(z1 / L - 0.5) >= np.ceil(z0 / L - 0.5)
    smax = 0.5 * (np.where(half, 0.5 * L, np.maximum(_circ(zl, L), _circ(zh, L))) - d)
    go = smax > best[0]
    if not go.all():
        Ar, Br, lo, hi = Ar[go], Br[go], lo[go], hi[go]
        al, ah, bl, bh, zl, zh = al[go], ah[go], bl[go], bh[go], zl[go], zh[go]
    if not len(lo):
        return best, 0
    lam = [np.zeros(len(lo)), np.ones(len(lo)), _crossing(al - bl, ah - bh)]
    for k_, c_ in zip(pk, pc):
        sl, sh = 0.5 * (k_ * zl + c_ - d), 0.5 * (k_ * zh + c_ - d)
        lam.append(_crossing(al - sl, ah - sh))
        lam.append(_crossing(bl - sl, bh - sh))
    for zk in (-0.5 * L, 0.5 * L):
        lam.append(_crossing(zl - zk, zh - zk))
    lam = np.stack(lam, axis=1)                                    # (n, 13)
    cand = lo[:, None] + lam * (hi - lo)[:, None]
    va_, xa_ = branch_values(Ar[:, None, :], cand)
    vb_, xb_ = branch_values(Br[:, None, :], cand)
    mm = np.minimum(np.minimum(va_, vb_), 0.5 * (_circ(xa_ - xb_, L) - d))
    flat = int(np.argmax(mm))
    r, q = divmod(flat, mm.shape[1])
    if mm[r, q] > best[0]:
        best = (float(mm[r, q]), float(cand[r, q]), float(xa_[r, q]), float(xb_[r, q]))
    return best, len(lo)


def _overlapping(a0, a1, b0, b1, eps, *, group=64, block=1 << 15):
    """Index pairs ``(i, j)`` of intervals ``[a0_i, a1_i]`` and ``[b0_j, b1_j]`` that meet
    (within ``eps``), in blocks of about ``block`` pairs.

    The ``a`` intervals are sorted and taken ``group`` at a time; each group meets the
    ``b`` intervals that start before its end (a sorted search) and end after its start.
    """
    if len(a0) == 0 or len(b0) == 0:
        return
    oa = np.argsort(0.5 * (a0 + a1), kind="stable")
    ob = np.argsort(b0, kind="stable")
    bs = b0[ob]
    out_i, out_j, n = [], [], 0
    for s in range(0, len(oa), group):
        g = oa[s:s + group]
        glo, ghi = a0[g].min() - eps, a1[g].max() + eps
        cand = ob[:np.searchsorted(bs, ghi, side="right")]
        cand = cand[b1[cand] >= glo]
        if not len(cand):
            continue
        ok = (a0[g][:, None] <= b1[cand][None, :] + eps) & (b0[cand][None, :] <= a1[g][:, None]
                                                            + eps)
        i_, j_ = np.nonzero(ok)
        out_i.append(g[i_])
        out_j.append(cand[j_])
        n += len(i_)
        if n >= block:
            yield np.concatenate(out_i), np.concatenate(out_j)
            out_i, out_j, n = [], [], 0
    if out_i:
        yield np.concatenate(out_i), np.concatenate(out_j)


def _crossing(dl, dh):
    """Where a linear function with values ``dl``, ``dh`` at 0 and 1 is 0 (0 if it is not)."""
    cross = dl * dh < 0
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(cross, dl / np.where(cross, dl - dh, 1.0), 0.0)


def _best_on_edges(E, side, Da, Db, L, d, arcs, floor):
    """The best switch with one square centred on a Voronoi edge of one node and the
    other square at ``d + 2t`` from it, on either side, ``t`` the first square's size.

    ``side="a"``: ``x`` on an edge of node a, ``y = x ∓ (d + 2 s_a)``; the other node's size
    along that segment by :func:`icr_regrasp.medial.along.max_min_along`.  The other node's
    best size on the lines an edge spans bounds its value
    (:meth:`~icr_regrasp.medial.diagram.VoronoiDiagram.line_upper`); edges whose bound does not
    beat ``floor`` are skipped.  Returns ``(value, c, x, y,
    candidates)``.
    """
    if side == "a":
        D1, D2, v2, i1, i2 = Da, Db, E["view_b"], E["ia"], E["ib"]
    else:
        D1, D2, v2, i1, i2 = Db, Da, E["view_a"], E["ib"], E["ia"]
    none = (0.0, np.nan, np.nan, np.nan, 0)
    if D1.num_edges == 0 or D2.num_edges == 0:
        return none
    e, s = D1.edges, D1.sizes
    c0, c1 = e[:, 0, i1], e[:, 1, i1]
    keep = np.maximum(s[:, 0], s[:, 1]) > floor
    clo, chi = np.minimum(c0, c1), np.maximum(c0, c1)
    meet = np.zeros(len(e), bool)
    for lo, hi in split_at_seam(arcs, L):
        meet |= (chi >= lo) & (clo <= hi)
    keep &= meet
    k = np.flatnonzero(keep)
    if len(k):
        k = k[D2.line_upper("u" if i2 == 0 else "w", clo[k], chi[k]) > floor]
    if not len(k):
        return none
    c0, c1, x0, x1 = c0[k], c1[k], e[k, 0, 1 - i1], e[k, 1, 1 - i1]
    s0, s1 = s[k, 0], s[k, 1]
    best = none[:4]
    total = 0
    for sgn in (1.0, -1.0):
        y0, y1 = x0 - sgn * (d + 2 * s0), x1 - sgn * (d + 2 * s1)
        q0 = np.zeros((len(k), 2))
        q1 = np.zeros((len(k), 2))
        q0[:, i2], q1[:, i2] = c0, c1
        q0[:, 1 - i2], q1[:, 1 - i2] = y0, y1
        val, tau, n = max_min_along(v2, D2, q0, q1, s0, s1, floor=max(best[0], floor))
        total += n
        if not (val > 0).any():
            continue
        j = np.flatnonzero(val > 0)
        tj = tau[j]
        c = c0[j] + tj * (c1[j] - c0[j])
        x = x0[j] + tj * (x1[j] - x0[j])
        y = y0[j] + tj * (y1[j] - y0[j])
        v = np.minimum(val[j], 0.5 * (_circ(x - y, L) - d))
        i = int(np.argmax(v))
        if v[i] > max(best[0], floor):
            best = (float(v[i]), float(c[i]), float(x[i]), float(y[i]))
    if side == "b":   # (c, y on b's edge, x) -> (c, x, y)
        best = (best[0], best[1], best[3], best[2])
    return best + (total,)
