"""The vectorised construction pass: the diagrams of several nodes at once.

Internal to :mod:`icr_regrasp.medial`; the method is described in
:mod:`icr_regrasp.medial.voronoi`, the kernels are in :mod:`._kernels`.
"""

from __future__ import annotations

import time

import numpy as np

from ..core.cancel import checkpoint
from ._kernels import cell_bits, creases, facets, last_max, last_min, unique_rows
from ._pieces import batch_sites, near_pieces, pad_columns, piece_geometry, pieces_box
from .diagram import VoronoiDiagram

__all__ = ["build_many", "build_batches", "empty_diagram"]

_CHUNK = 1 << 21          # elements per vectorised block (bounds temporary memory)
_PAIR_A, _PAIR_B = np.triu_indices(6, 1)        # the 15 unordered pairs of facets
_BATCH_PIECES = 128       # pieces per vectorised pass of linf_voronoi_many
_LOW = 2                  # sites per piece tried first against each crease segment
_OTHER = np.array([[k for k in range(6) if k != m] for m in range(6)])   # facets m' != m


def build_batches(sg, todo, npieces, sel=None):
    """The diagrams of ``todo`` in batches of about ``_BATCH_PIECES`` pieces (the temporaries
    stay bounded); ``sel``: ``{node: pieces}`` of restricted diagrams (:func:`build_many`).
    """
    out = {}
    s = 0
    while s < len(todo):
        checkpoint()
        e, tot = s, 0
        while e < len(todo) and (e == s or tot + npieces[e] <= _BATCH_PIECES):
            tot += npieces[e]
            e += 1
        out.update(build_many(sg, todo[s:e], sel))
        s = e
    return out


def build_many(sg, nodes, sel=None):  # noqa: PLR0915  # one vectorised pass, stages share arrays
    """The diagrams of ``nodes`` (distinct ints) in one vectorised pass: ``{node: diagram}``.

    Every step after the per-node choice of sites works on the rows (piece, site) of all
    the nodes at once; the diagrams are those of building each node alone, bit for bit
    (every operation is row-wise, and the rows of each node keep their order).  ``sel``:
    ``{node: pieces}`` (in the node's order) builds those nodes' diagrams on those pieces
    and the pieces near them (:func:`~._pieces.near_pieces`) only, with the sites chosen for all
    the node's pieces, and keeps the edges in those pieces: the rows of each piece, and
    so its edges, are those of the full build, and an edge found in two pieces (both
    sides of a portal) is kept from the same one as there.
    """
    t_start = time.perf_counter()
    G, N = sg.grasps, sg.nodes
    L = sg.perimeter
    tol = G.tolerance.length(L)           # generous slack for pruning, merging vertices
    vtol = G.tolerance.fc(L)              # strict comparisons of values (ties)
    nodes = [int(v) for v in nodes]
    pieces = [np.asarray(N.node_pieces[v], dtype=np.int64) for v in nodes]
    nbox = None
    if sel:                               # the sites within reach of all the node's pieces
        nbox = [pieces_box(G, p) for p in pieces]
        pieces = [near_pieces(G, p, sel[v], tol) if v in sel else p
                  for v, p in zip(nodes, pieces)]
    npc = np.array([len(p) for p in pieces], dtype=np.int64)
    allp = np.concatenate(pieces) if pieces else np.zeros(0, np.int64)
    geo = piece_geometry(G, allp, tol)    # all the pieces at once, as wide as the largest
    off = np.r_[0, np.cumsum(npc)]
    out = {}
    reps, site_ids, R, Fs, qp, qf = batch_sites(sg, nodes, geo, npc, L, tol, nbox)
    ks = [k for k in range(len(nodes)) if Fs[k] and len(pieces[k])]
    for k, v in enumerate(nodes):
        if not (Fs[k] and len(pieces[k])):
            out[v] = empty_diagram(v, L, reps[k], t_start, len(pieces[k]), vtol)
    if not ks:
        return out
    live = [(k, reps[k], site_ids[k]) for k in ks]
    # --- all live nodes at once: global piece and site indices (qp, qf count the live
    # nodes' pieces and sites only: the others have none)
    geo_rows = [tuple(g[off[k]:off[k + 1]] for g in geo) for k in ks]
    # columns past a piece's vertex count repeat vertex 0 (their rows of PA are null):
    # padding or dropping them changes no minimum, maximum or clipped interval
    Mk = [max(int(G.counts[pieces[k]].max()), 3) for k in ks]
    Mg = max(Mk)
    V = pad_columns([g[0][:, :m] for g, m in zip(geo_rows, Mk)], Mg, True)
    PA = pad_columns([g[1][:, :m] for g, m in zip(geo_rows, Mk)], Mg, False)
    PB = pad_columns([g[2][:, :m] for g, m in zip(geo_rows, Mk)], Mg, False)
    cen = np.concatenate([g[3] for g in geo_rows])
    diam = np.concatenate([g[5] for g in geo_rows])
    pnode = np.repeat(np.arange(len(live)), [len(pieces[k]) for k in ks])   # piece -> live
    poff = np.r_[0, np.cumsum([len(pieces[k]) for k in ks])]
    soff = np.r_[0, np.cumsum([Fs[k] for k in ks])]
    n = int(poff[-1])
    Rmin, Rmax = R.min(1), R.max(1)
    nrm, h, fok = facets(R)
    # the facet-cone rows of (site f, facet m): l_{f,m'} - l_{f,m} <= 0 for m' != m
    # (the row m' = m is null and is left out)
    cone_a = nrm[:, _OTHER, :] - nrm[:, :, None, :]                  # (F, 6, 5, 2)
    cone_b = h[:, _OTHER] - h[:, :, None]                            # (F, 6, 5)
    vals = np.einsum("qmx,qvx->qmv", nrm[qf], V[qp]) - h[qf][:, :, None]     # (Q, 6, M)
    fv = np.maximum(vals.max(1), 0.0)                                       # f at vertices
    ub = fv.max(1)                                                          # max of f on piece
    U = np.full(n, np.inf)
    np.minimum.at(U, qp, ub)
    vmin, vmax = last_min(vals), last_max(vals)                           # (Q, 6)
    lb = np.maximum(vmin.max(1), 0.0)
    keep = lb <= U[qp] + tol
    qp, qf, vals, ub, lb = qp[keep], qf[keep], vals[keep], ub[keep], lb[keep]
    vmin, vmax = vmin[keep], vmax[keep]
    fmask = fok[qf] & (vmin <= U[qp][:, None] + tol)
    # a facet can be active in the piece only if it beats each other facet somewhere
    # (each unordered pair of facets once: b - a is exactly -(a - b))
    qs = np.flatnonzero(fmask.any(1))
    dv = vals[qs][:, _PAIR_A, :] - vals[qs][:, _PAIR_B, :]               # (n, 15, M)
    up, dn_ = last_max(dv) >= -tol, last_min(dv) <= tol               # a beats b, b beats a
    beats = np.ones((len(qs), 6, 6), bool)
    beats[:, _PAIR_A, _PAIR_B] = up
    beats[:, _PAIR_B, _PAIR_A] = dn_
    fmask[qs] &= beats.all(2)
    # a cover of each piece by _CELLS boxes: a site never near the envelope in any box is
    # never minimal there (dropped); two sites, and two facets, must be near it in a common box
    bmin = np.concatenate([g[6] for g in geo_rows])
    bmax = np.concatenate([g[7] for g in geo_rows])
    nmb, actb = cell_bits(qp, qf, nrm, h, bmin, bmax, fmask, tol, n)
    size0 = np.bincount(qp, minlength=n)          # the candidates' order (see below)
    keep = nmb != 0
    qp, qf, vals, ub, lb = qp[keep], qf[keep], vals[keep], ub[keep], lb[keep]
    vmin, vmax, fmask, nmb, actb = vmin[keep], vmax[keep], fmask[keep], nmb[keep], actb[keep]
    Q = len(qp)
    # --- pairs of sites in the same piece (qp is sorted by piece)
    start = np.searchsorted(qp, np.arange(n))
    size = np.bincount(qp, minlength=n)
    rank = np.arange(Q) - start[qp]
    npart = size[qp] - 1 - rank
    I = np.repeat(np.arange(Q), npart)
    J = I + 1 + (np.arange(len(I)) - np.repeat(np.cumsum(npart) - npart, npart))
    # the two sites must be able to tie: neither is above the other on the whole piece
    ok = (lb[I] <= ub[J] + tol) & (lb[J] <= ub[I] + tol) & (nmb[I] & nmb[J] != 0)
    I, J = I[ok], J[ok]
    # facet pairs near the envelope in a common box (whose crease may meet the piece at a
    # level in [max lb, U])
    pi_, mi, mj = np.nonzero(actb[I][:, :, None] & actb[J][:, None, :] != 0)
    i, j = I[pi_], J[pi_]
    # the cheap tests first (the second is implied by the vertex test: rounding is monotone)
    im, jm = 6 * i + mi, 6 * j + mj                   # rows of the (Q * 6, ...) flat views
    vmin_f, vmax_f = vmin.reshape(-1), vmax.reshape(-1)
    a0, a1, b0, b1 = vmin_f[im], vmax_f[im], vmin_f[jm], vmax_f[jm]
    good = ((a1 >= np.maximum(lb[i], lb[j]) - tol) & (a0 - b1 <= tol) & (a1 - b0 >= -tol))
    i, j, mi, mj, im, jm = i[good], j[good], mi[good], mj[good], im[good], jm[good]
    vals_f = vals.reshape(len(vals) * 6, -1)
    diff = vals_f[im] - vals_f[jm]                                      # (n, M)
    good = (last_min(diff) <= tol) & (last_max(diff) >= -tol)
    i, j, mi, mj = i[good], j[good], mi[good], mj[good]
    ncand = np.bincount(pnode[qp[i]], minlength=len(live))
    # per piece, its _LOW sites of smallest maximum (rows into qp; -1 pads)
    o = np.lexsort((ub, qp))
    rk = np.arange(Q) - start[qp[o]]
    low = np.full((n, _LOW), -1, np.int64)
    w = rk < _LOW
    low[qp[o[w]], rk[w]] = o[w]
    # per node, the candidates grouped by the number of sites of their piece (less padding;
    # counted before the cover's pruning, which keeps the edges' order)
    order = np.lexsort((size0[qp[i]], pnode[qp[i]]))
    i, j, mi, mj = i[order], j[order], mi[order], mj[order]
    res = []
    s, nc = 0, len(i)
    while s < nc:
        checkpoint()
        g = int(size[qp[i[min(nc - 1, s + 4096)]]])
        e = min(nc, s + max(4096, _CHUNK // (12 * g)))
        res.append(creases(i[s:e], j[s:e], mi[s:e], mj[s:e], qp, qf, lb, nrm, h, Rmin, Rmax,
                            PA, PB, cen, diam, start, size, vtol, cone_a, cone_b, low))
        s = e
    res = [o for o in res if o is not None and len(o[0])]
    Qn = np.bincount(pnode[qp], minlength=len(live))
    seconds = (time.perf_counter() - t_start) / len(nodes)
    if res:
        E = np.concatenate([o[0] for o in res])
        S = np.concatenate([o[1] for o in res])
        ES = np.concatenate([o[2] for o in res])
        EP = np.concatenate([o[3] for o in res])
    else:
        E, S = np.zeros((0, 2, 2)), np.zeros((0, 2))
        ES, EP = np.zeros((0, 2), np.int64), np.zeros(0, np.int64)
    en = pnode[EP]                              # the live node of each edge (sorted)
    # vertices: endpoints merged on a tol grid, per node; an edge found twice (two facet
    # pairs of the same sites on one line, or both sides of a portal) is kept once (tiny
    # only guards the division against a zero tol: it is not a tolerance)
    ends = E.reshape(-1, 2)
    key = np.round(ends / max(tol, np.finfo(float).tiny)).astype(np.int64)
    first, inv = unique_rows(key, np.repeat(en, 2))
    vn = en[first // 2] if len(first) else np.zeros(0, np.int64)   # node of each vertex
    vstart = np.searchsorted(vn, np.arange(len(live)))
    inv = inv.reshape(-1, 2)
    inv = inv - vstart[en][:, None]             # local vertex numbers
    once, _ = unique_rows(np.sort(inv, axis=1), en)
    once = np.sort(once)
    E, S, ES, EP, inv, en = E[once], S[once], ES[once], EP[once], inv[once], en[once]
    verts = ends[first]
    eb = np.searchsorted(en, np.arange(len(live) + 1))
    vb = np.r_[vstart, len(first)]
    for t, (k, rep, site_id) in enumerate(live):
        v = nodes[k]
        a, b = eb[t], eb[t + 1]
        npk = len(pieces[k])
        stats = {"pieces": npk, "sites_per_piece": Qn[t] / npk, "candidates": int(ncand[t]),
                 "seconds": seconds}
        if a == b:
            out[v] = empty_diagram(v, L, rep, t_start, npk, vtol)
            out[v].stats.update(stats)
            continue
        out[v] = VoronoiDiagram(v, L, rep, E[a:b], S[a:b], site_id[ES[a:b] - soff[t]],
                                pieces[k][EP[a:b] - poff[t]], verts[vb[t]:vb[t + 1]],
                                inv[a:b], stats, vtol)
    return out


def empty_diagram(node, L, rep, t_start, n, vtol):
    return VoronoiDiagram(node, L, rep, np.zeros((0, 2, 2)), np.zeros((0, 2)),
                          np.zeros((0, 2), np.int64), np.zeros(0, np.int64), np.zeros((0, 2)),
                          np.zeros((0, 2), np.int64),
                          {"pieces": n, "sites_per_piece": 0.0, "candidates": 0,
                           "seconds": time.perf_counter() - t_start}, vtol)
