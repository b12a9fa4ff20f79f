"""A node's size along segments against linear functions, exactly.

:func:`max_min_along` is the tool of the switch search with a hand
(:func:`icr_regrasp.margins.voronoi_switch` on a hand's graph), where the
common coordinate of two nodes is not an axis: the largest
``min(a(τ), size(p(τ)))`` along segments, found from the node's sites and its
Voronoi edges (:class:`~icr_regrasp.medial.diagram.VoronoiDiagram`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["max_min_along"]

_CHUNK = 1 << 21          # elements per vectorised block (bounds temporary memory)


def max_min_along(sg, vd, p0, p1, a0, a1, *, floor=0.0):  # noqa: PLR0915  # one vectorised pass
    """``max over τ ∈ [0, 1] of min(a(τ), size(p(τ)))`` along segments, exactly (vectorised).

    ``p(τ) = p0 + τ (p1 − p0)`` are segments in the plane of node ``vd.node``
    of ``sg`` (any real coordinates, taken mod ``L``) and ``a(τ) = a0 + τ (a1 − a0)``
    linear functions; ``size`` is the node's size (0 outside the node).

    Along a segment the size is the lower envelope of the sites' distance
    functions ``f_k`` (each convex and piecewise linear, the maximum of its six
    facet planes), so ``min(a, size)`` is largest at an end of the range where
    ``a > floor``, where ``a`` crosses a facet plane of a site (``a = f_k``
    needs ``a = `` one of ``f_k``'s planes), or at a local maximum of the
    envelope, which lies on a Voronoi edge of the node (where the minimal site
    changes); a plateau of the envelope ends at such an edge or at the range's
    end.  These candidates are evaluated by the exact distance to the sites
    near the segment (a site farther, in L∞, than ``max a`` cannot lower
    ``min(a, size)``) and by node membership.  Segments that come nowhere near an
    edge of the diagram whose size beats ``floor`` by their distance are skipped
    (``size(v) ≤ max over edges e of (s(e) − d∞(v, e))``).

    Parameters
    ----------
    sg : graph
        The graph of the node (``nodes_at``, ``grasps.tolerance``).
    vd : VoronoiDiagram
        The node's diagram (:func:`~icr_regrasp.medial.voronoi.linf_voronoi`).
    p0, p1 : array_like, shape (S, 2)
    a0, a1 : array_like, shape (S,)
    floor : float, default 0
        Only values above ``floor`` are sought.

    Returns
    -------
    value : ndarray, shape (S,)
        The maximum (0 where it does not exceed ``floor``).
    tau : ndarray, shape (S,)
        Where it is attained (NaN where ``value`` is 0).
    count : int
        Candidates evaluated.

    Examples
    --------
    >>> import icr_regrasp as ir, math
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> vd = ir.linf_voronoi(sg, 0)
    >>> # across the bottom–top band at u = 1: size peaks at tan(α)/2 on its centre line
    >>> # (the literals are this example's checks, not tolerances of the code)
    >>> v, t, _ = max_min_along(sg, vd, [[1.0, 3.5]], [[1.0, 4.5]], [1.0], [1.0])
    >>> bool(abs(v[0] - math.tan(math.radians(10)) / 2) < 1e-12), bool(abs(t[0] - 0.5) < 1e-9)
    (True, True)
    """
    p0 = np.asarray(p0, float).reshape(-1, 2)
    p1 = np.asarray(p1, float).reshape(-1, 2)
    a0 = np.asarray(a0, float).ravel()
    a1 = np.asarray(a1, float).ravel()
    S = len(p0)
    L = vd.perimeter
    tolerance = sg.grasps.tolerance
    tol = tolerance.length(L)
    value = np.zeros(S)
    tau = np.full(S, np.nan)
    if S == 0 or len(vd.sites) == 0:
        return value, tau, 0
    da = a1 - a0
    # the range of τ where a > floor
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (floor - a0) / da
    ta = np.where(da > 0, r, 0.0)
    tb = np.where(da < 0, r, 1.0)
    ta, tb = np.clip(ta, 0.0, 1.0), np.clip(tb, 0.0, 1.0)
    amax = np.maximum(a0 + ta * da, a0 + tb * da)
    live = (tb >= ta) & (amax > floor)
    sel = np.flatnonzero(live)
    if not len(sel):
        return value, tau, 0
    # each segment moved by whole periods so that its middle is in [0, L)² (the sites
    # are the node's boundary replicated by ±L around that square)
    D = p1 - p0
    mid = p0 + 0.5 * (ta + tb)[:, None] * D
    p0 = p0 - L * np.floor(mid / L)
    q0 = p0[sel] + ta[sel, None] * D[sel]
    q1 = p0[sel] + tb[sel, None] * D[sel]
    lo, hi = np.minimum(q0, q1), np.maximum(q0, q1)
    # a segment must come within s(e) − floor of a Voronoi edge e with s(e) > floor: from a
    # point of the node, steepest ascent (rate 1 per unit of L∞ length: ‖m‖₁ = 1) reaches
    # an edge, so size(v) ≤ max over edges of (s(e) − d∞(v, e))
    emin, emax = vd.replicated_edge_boxes()
    es = np.tile(vd.sizes.max(1), 9) if vd.num_edges else np.zeros(0)
    high = np.flatnonzero(es > floor)
    grow = (es[high] - floor + tol)[:, None]
    hit, _ = _near_boxes(lo, hi, np.zeros(len(sel)), emin[high] - grow, emax[high] + grow, L)
    ok = np.zeros(len(sel), bool)
    ok[hit] = True
    sel, lo, hi = sel[ok], lo[ok], hi[ok]
    if not len(sel):
        return value, tau, 0
    nrm, h, smin, smax = vd.site_facets()
    # sites near each segment: L∞ box gap at most max a (no site beyond the node's
    # largest size can be the nearest one inside the node)
    reach = np.minimum(amax[sel], vd.sizes.max(initial=0.0)) + tol
    glo, ghi = lo.min(0) - reach.max(), hi.max(0) + reach.max()
    fin = np.flatnonzero(np.all((smin <= ghi) & (smax >= glo), axis=1))
    ps, pf = _near_boxes(lo, hi, reach, smin[fin], smax[fin], L)     # ps sorted
    pf = fin[pf]
    cnt = np.bincount(ps, minlength=len(sel))
    K = max(int(cnt.max()), 1)
    slot = np.arange(len(ps)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    near = np.full((len(sel), K), -1, np.int64)
    near[ps, slot] = pf
    # candidates (index into sel, τ): the range's ends
    cs = [np.arange(len(sel)), np.arange(len(sel))]
    ct = [ta[sel], tb[sel]]
    # a crossing a facet plane of a near site
    g = sel[ps]
    num = np.einsum("nmx,nx->nm", nrm[pf], p0[g]) - h[pf] - a0[g, None]
    den = da[g, None] - np.einsum("nmx,nx->nm", nrm[pf], D[g])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num / den
    ok = (den != 0) & (t >= ta[g, None]) & (t <= tb[g, None])
    r_, m_ = np.nonzero(ok)
    cs.append(ps[r_])
    ct.append(t[r_, m_])
    # the segment crossing a Voronoi edge of the node (local maxima of the envelope)
    E9 = vd.replicated_edges()
    if len(E9):
        emin, emax = vd.replicated_edge_boxes()
        ein = np.flatnonzero(np.all((emin <= hi.max(0) + tol) & (emax >= lo.min(0) - tol),
                                    axis=1))
        i_, e_ = _near_boxes(lo, hi, np.full(len(sel), tol), emin[ein], emax[ein], L)
        e_ = ein[e_]
        if len(i_):
            i_ = np.r_[i_, i_]
            rel = tolerance.parallel_rel
            a_, b_ = i_[:len(e_)], i_[len(e_):]
            tt = np.r_[_segment_params(p0[sel[a_]], D[sel[a_]], E9[e_], tol, rel),
                       _segment_params(p0[sel[b_]], D[sel[b_]], E9[e_, ::-1], tol, rel)]
            slack = tolerance.param_slack
            ok = (tt >= ta[sel[i_]] - slack) & (tt <= tb[sel[i_]] + slack)
            cs.append(i_[ok])
            ct.append(np.clip(tt[ok], ta[sel[i_[ok]]], tb[sel[i_[ok]]]))
    cs, ct = np.concatenate(cs), np.concatenate(ct)
    # exact values: min(a, distance to the near sites), 0 outside the node
    gi = sel[cs]
    pts = p0[gi] + ct[:, None] * D[gi]
    av = a0[gi] + ct * da[gi]
    env = np.empty(len(cs))
    step = max(1, _CHUNK // (6 * K))
    for s in range(0, len(cs), step):
        idx = near[cs[s:s + step]]
        fv = np.einsum("nkmx,nx->nkm", nrm[np.maximum(idx, 0)], pts[s:s + step])
        fv = np.maximum((fv - h[np.maximum(idx, 0)]).max(-1), 0.0)
        env[s:s + step] = np.where(idx >= 0, fv, np.inf).min(-1)
    val = np.minimum(av, env)
    keep = val > floor
    if keep.any():
        k = np.flatnonzero(keep)
        inside = sg.nodes_at(np.mod(pts[k, 0], L), np.mod(pts[k, 1], L)) == vd.node
        val[k[~inside]] = 0.0
    val[~keep] = 0.0
    order = np.lexsort((-val, cs))
    first = order[np.r_[True, cs[order][1:] != cs[order][:-1]]]
    got = val[first] > 0
    value[sel[cs[first[got]]]] = val[first[got]]
    tau[sel[cs[first[got]]]] = ct[first[got]]
    return value, tau, int(len(cs))


def _near_boxes(lo, hi, margin, bmin, bmax, L, group=48):
    """Pairs ``(i, k)``: box ``i`` (``lo``, ``hi``) within L∞ gap ``margin[i]`` of box ``k``.

    Boxes ``i`` are grouped by place (a coarse grid of the square, then the
    other coordinate), each group first against all boxes ``k`` by the
    group's bounding box, then each member against the survivors: no
    ``len(lo) × len(bmin)`` temporary.  The pairs come sorted by ``i``.
    """
    n = len(lo)
    if n == 0 or len(bmin) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    mid = 0.5 * (lo + hi)
    order = np.lexsort((mid[:, 1], np.floor(mid[:, 0] / (L / 32.0))))
    out_i, out_k = [], []
    for s in range(0, n, group):
        g = order[s:s + group]
        m = margin[g].max()
        glo, ghi = lo[g].min(0) - m, hi[g].max(0) + m
        cand = np.flatnonzero(np.all((bmin <= ghi) & (bmax >= glo), axis=1))
        if not len(cand):
            continue
        gap = np.maximum(bmin[cand][None] - hi[g][:, None], lo[g][:, None] - bmax[cand][None])
        i_, k_ = np.nonzero(gap.max(-1) <= margin[g][:, None])
        out_i.append(g[i_])
        out_k.append(cand[k_])
    if not out_i:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    i_, k_ = np.concatenate(out_i), np.concatenate(out_k)
    o = np.argsort(i_, kind="stable")
    return i_[o], k_[o]


def _segment_params(p0, D, E, tol, parallel_rel):
    """Parameters ``τ`` where segments ``p0 + τ D`` meet segments ``E`` (pairwise; NaN if not).

    Collinear overlapping pairs give the parameter of ``E``'s first endpoint
    on the segment (call it again with ``E`` reversed for the other).  ``tol`` is the
    length tolerance, ``parallel_rel`` the relative one of parallel directions
    (:class:`~icr_regrasp.core.tolerance.Tolerance`).
    """
    q0 = E[:, 0]
    F = E[:, 1] - q0
    w = q0 - p0
    cr = D[:, 0] * F[:, 1] - D[:, 1] * F[:, 0]
    nD = np.abs(D).sum(1)
    nF = np.abs(F).sum(1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[:, 0] * F[:, 1] - w[:, 1] * F[:, 0]) / cr
        mu = (w[:, 0] * D[:, 1] - w[:, 1] * D[:, 0]) / cr
        par = np.abs(cr) <= parallel_rel * nD * nF
        # parallel: E's endpoints projected on the segment, if on its line
        dd = np.einsum("kx,kx->k", D, D)
        tp = np.einsum("kx,kx->k", w, D) / dd
        off = np.abs(w[:, 0] * D[:, 1] - w[:, 1] * D[:, 0]) / np.sqrt(dd)
    slack = tol / np.maximum(nF, tol)
    hit = ~par & (mu >= -slack) & (mu <= 1 + slack)
    on = par & (dd > 0) & (off <= tol)
    return np.where(hit, t, np.where(on, tp, np.nan))
