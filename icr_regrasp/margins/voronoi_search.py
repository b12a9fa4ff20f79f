"""The paper's switch search (Section VIII-B) over the nodes' L∞ Voronoi edges.

Along the shared coordinate ``c`` the best square of a node is centred on a
Voronoi edge, where size is linear; the optimum over an edge pair is at a
subinterval end, at the crossing of the two linear functions, or where one of
them peaks below the other (the five rules).  The exactness argument is in
:mod:`icr_regrasp.voronoi`.
"""

from __future__ import annotations

import time

import numpy as np

from ..errors import InvalidInputError
from ..voronoi import branch_values, envelope_at, linf_voronoi
from .result import SwitchResult, certify, infeasible

__all__ = ["voronoi_switch", "voronoi_margins"]

_AXIS_INDEX = {"u": 0, "w": 1}
_CHUNK = 1 << 21          # elements per vectorised block (bounds temporary memory)


def voronoi_switch(sg, a: int, b: int, axis: str = "u", **kw):
    """The optimal switch of edge ``(a, b)`` along ``axis`` by the Voronoi-edge search.

    Parameters
    ----------
    sg : SwitchingGraph
    a, b : int
        The nodes (``a`` left, ``b`` entered).
    axis : {"u", "w"}
        The shared (kept) coordinate.
    **kw
        Accepted for interface compatibility with the LP method (ignored).

    Returns
    -------
    SwitchResult
        ``stats`` has ``method="voronoi"``, ``voronoi_edges`` (the branches
        of both nodes that cross the overlap), ``pairs`` (branch pairs
        evaluated), ``num_lps`` 0 and ``seconds``.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> a, b = next(iter(sg.graph.edges))
    >>> ax = sg.graph.edges[a, b]["axes"][0]
    >>> r = voronoi_switch(sg, a, b, ax)
    >>> r.value > 0 and abs(float(sg.icr(*r.center_a)) - r.value) < 1e-9 * sg.perimeter
    True
    """
    r = _switch(sg, a, b, axis)
    return certify(sg, r)


def _switch(sg, a, b, axis):
    t0 = time.perf_counter()
    if axis not in _AXIS_INDEX:
        raise InvalidInputError(f"axis must be 'u' or 'w', not {axis!r}")
    k = _AXIS_INDEX[axis]
    a, b = int(a), int(b)
    if not sg.graph.has_edge(a, b) or axis not in sg.graph.edges[a, b]["axes"]:
        raise InvalidInputError(f"nodes {a} and {b} have no {axis}-overlap (not a switching edge "
                                f"on that axis)")
    L = sg.perimeter
    arcs = sg.graph.edges[a, b][f"{axis}_overlap"]
    ra = linf_voronoi(sg, a).branches(axis, arcs)
    rb = linf_voronoi(sg, b).branches(axis, arcs)
    eps = sg.grasps.tolerance.fc(L)
    value, c, xa, xb, npairs = _best_pair(ra, rb, L, eps)
    stats = {"method": "voronoi", "solver": None, "num_lps": 0,
             "voronoi_edges": int(len(ra) + len(rb)), "pairs": int(npairs)}
    if not value > 0:
        stats["seconds"] = time.perf_counter() - t0
        return infeasible(a, b, axis, stats)
    c = float(np.mod(c, L))
    ca = [0.0, 0.0]
    cb = [0.0, 0.0]
    ca[k], cb[k] = c, c
    ca[1 - k], cb[1 - k] = float(np.mod(xa, L)), float(np.mod(xb, L))
    stats["seconds"] = time.perf_counter() - t0
    return SwitchResult(a, b, axis, float(value), c, tuple(ca), tuple(cb), status="optimal",
                        stats=stats)


def voronoi_margins(sg, items) -> dict:
    """``{(a, b, axis): SwitchResult}`` by :func:`voronoi_switch` for each item (certified
    in one batch).
    """
    out = {}
    for a, b, ax in items:
        t0 = time.perf_counter()
        r = _switch(sg, a, b, ax)
        r.stats.setdefault("seconds", time.perf_counter() - t0)
        out[(a, b, ax)] = r
    certify(sg, list(out.values()), stacklevel=4)
    return out


def _best_pair(ra, rb, L, eps):
    """``max_c min(g_a(c), g_b(c))`` over all branch pairs, with its point.

    Returns ``(value, c, x_a, x_b, pairs_evaluated)``.
    """
    if len(ra) == 0 or len(rb) == 0:
        return 0.0, np.nan, np.nan, np.nan, 0
    # c = 0 and c = L are one line: branches that start at the seam also end-to-end at L
    shift = np.array([L, L, 0.0, 0.0, 0.0, 0.0])
    ra = np.concatenate([ra, ra[ra[:, 0] <= eps] + shift])
    rb = np.concatenate([rb, rb[rb[:, 0] <= eps] + shift])
    # incumbent (a valid lower bound): both envelopes at the ends of the top branches
    top = 32
    pts = []
    for rows in (ra, rb):
        mx = np.maximum(rows[:, 2], rows[:, 3])
        sel = np.argsort(-mx)[:top]
        pts.append(rows[sel, 0])
        pts.append(rows[sel, 1])
    pts = np.unique(np.concatenate(pts))
    va, xa = envelope_at(ra, pts, eps)
    vb, xb = envelope_at(rb, pts, eps)
    m = np.minimum(va, vb)
    i0 = int(np.argmax(m))
    best = (float(m[i0]), float(pts[i0]), float(xa[i0]), float(xb[i0]))
    # only pairs whose peaks both beat the incumbent can improve it
    ia = np.flatnonzero(np.maximum(ra[:, 2], ra[:, 3]) > best[0])
    ib = np.flatnonzero(np.maximum(rb[:, 2], rb[:, 3]) > best[0])
    npairs = 0
    if len(ia) and len(ib):
        A, B = ra[ia], rb[ib]
        step = max(1, _CHUNK // (8 * len(B)))
        for s in range(0, len(A), step):
            Ai = A[s:s + step, None, :]
            Bj = B[None, :, :]
            lo = np.maximum(Ai[..., 0], Bj[..., 0])
            hi = np.minimum(Ai[..., 1], Bj[..., 1])
            ok = lo <= hi + eps
            if not ok.any():
                continue
            ii, jj = np.nonzero(ok)
            npairs += len(ii)
            Ar, Br = A[s + ii], B[jj]
            lo, hi = lo[ii, jj], hi[ii, jj]
            lo = np.minimum(lo, hi)
            # the five rules for linear pieces: the two ends, the crossing
            al, _ = branch_values(Ar, lo)
            ah, _ = branch_values(Ar, hi)
            bl, _ = branch_values(Br, lo)
            bh, _ = branch_values(Br, hi)
            dl, dh = al - bl, ah - bh
            cross = (dl * dh < 0)
            with np.errstate(invalid="ignore", divide="ignore"):
                cx = np.where(cross, lo + (hi - lo) * dl / np.where(cross, dl - dh, 1.0), lo)
            cand = np.stack([lo, hi, np.clip(cx, lo, hi)], axis=1)      # (n, 3)
            va_, xa_ = branch_values(Ar[:, None, :], cand)
            vb_, xb_ = branch_values(Br[:, None, :], cand)
            mm = np.minimum(va_, vb_)
            flat = int(np.argmax(mm))
            r, q = divmod(flat, 3)
            if mm[r, q] > best[0]:
                best = (float(mm[r, q]), float(cand[r, q]), float(xa_[r, q]), float(xb_[r, q]))
    return best[0], best[1], best[2], best[3], npairs


# --------------------------------------------------------------- the diagram
