"""The erosion-and-bisection formulation (DESIGN.md, cross-check 2).

``P ⊖ S_t`` (the grasps of a node with ICR size at least ``t``) is the node
minus the union, over its boundary segments, of ``conv(segment ± (t, t))`` —
the region within L∞ distance ``t`` of the boundary.  ``t*`` is the largest
``t`` for which the projections of the eroded ``P_a`` and ``P_b`` on the shared
axis overlap; it is found by bisection (shapely does the polygon algebra),
then the centres are recovered at the final ``t`` and certified by
:func:`icr_regrasp.grasp.icr.icr_size`.  Shapely's negative buffer is a Euclidean
offset, not this erosion, so the Minkowski sums are built by hand.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["lifted_node", "eroded", "erosion_switch"]

_CORNERS = np.array([(1, 1), (1, -1), (-1, 1), (-1, -1)], dtype=float)


def lifted_node(sg, node):
    """The node as one shapely geometry in a planar lift (``NodeSet.offsets``)."""
    import shapely

    G, N = sg.grasps, sg.nodes
    L = sg.perimeter
    polys = [shapely.Polygon(G.vertices[k, :G.counts[k]] + N.offsets[k] * L)
             for k in N.node_pieces[node]]
    return shapely.union_all(polys).buffer(0)


def eroded(geom, t):
    """``geom ⊖ S_t``: points at L∞ distance more than ``t`` from its boundary."""
    import shapely

    polys = [geom] if geom.geom_type == "Polygon" else list(geom.geoms)
    segs = []
    for poly in polys:
        for ring in [poly.exterior, *poly.interiors]:
            c = np.asarray(ring.coords)
            segs.append(np.stack([c[:-1], c[1:]], axis=1))
    segs = np.concatenate(segs)
    pts = (segs[:, :, None, :] + t * _CORNERS[None, None]).reshape(len(segs), 8, 2)
    hulls = shapely.convex_hull(shapely.multipoints(pts))
    return geom.difference(shapely.union_all(hulls))


def _intervals(geom, k):
    parts = [] if geom.is_empty else ([geom] if geom.geom_type == "Polygon" else list(geom.geoms))
    return [(p.bounds[k], p.bounds[k + 2], p) for p in parts if p.area > 0]


def _overlap(ia, ib, L):
    """Best shared interval of two projection lists on the circle (shifted by multiples of L)."""
    best = None
    for a0, a1, pa in ia:
        for b0, b1, pb in ib:
            for sh in (-2 * L, -L, 0.0, L, 2 * L):
                lo, hi = max(a0, b0 + sh), min(a1, b1 + sh)
                if hi > lo and (best is None or hi - lo > best[1] - best[0]):
                    best = (lo, hi, pa, pb, sh)
    return best


def erosion_switch(sg, a, b, axis, *, rel=1e-7):
    """Optimal switch of edge ``(a, b)`` on ``axis`` by erosion and bisection.

    Returns a :class:`icr_regrasp.margins.SwitchResult` whose value is the
    bisection's lower end (within ``rel · L`` of ``t*``); nodes that wind
    around the torus have no planar lift and give status ``"unsupported"``.
    """
    from icr_regrasp.margins import SwitchResult

    t0 = time.perf_counter()
    L = sg.perimeter
    stats = {"method": "erosion", "solver": "shapely", "num_lps": 0}
    if sg.nodes.wraps[a] or sg.nodes.wraps[b]:
        stats["seconds"] = time.perf_counter() - t0
        return SwitchResult(a, b, axis, float("nan"), float("nan"), (np.nan, np.nan),
                            (np.nan, np.nan), "unsupported", stats)
    k = 0 if axis == "u" else 1
    ga, gb = lifted_node(sg, a), lifted_node(sg, b)
    lo, hi, steps = 0.0, 0.5 * L, 0
    found = None
    while hi - lo > rel * L:
        mid = 0.5 * (lo + hi)
        ov = _overlap(_intervals(eroded(ga, mid), k), _intervals(eroded(gb, mid), k), L)
        steps += 1
        if ov is not None:
            lo, found = mid, ov
        else:
            hi = mid
    stats.update(seconds=time.perf_counter() - t0, bisection_steps=steps)
    if found is None:
        return SwitchResult(a, b, axis, float("nan"), float("nan"), (np.nan, np.nan),
                            (np.nan, np.nan), "infeasible", stats)
    # recover the centres at t = lo: the middle of the shared interval, then the
    # middle of each eroded part's section on that line
    import shapely

    c = 0.5 * (found[0] + found[1])
    centres = []
    for part, shift in ((found[2], 0.0), (found[3], found[4])):
        cc = c - shift
        line = (shapely.LineString([(cc, -4 * L), (cc, 4 * L)]) if k == 0
                else shapely.LineString([(-4 * L, cc), (4 * L, cc)]))
        sec = part.intersection(line)
        y = (sec.bounds[1] + sec.bounds[3]) / 2 if k == 0 else (sec.bounds[0] + sec.bounds[2]) / 2
        centres.append((cc, y) if k == 0 else (y, cc))
    ca = (centres[0][0] % L, centres[0][1] % L)
    cb = (centres[1][0] % L, centres[1][1] % L)
    stats["certified"] = float(min(sg.icr(*ca), sg.icr(*cb)))
    return SwitchResult(a, b, axis, float(lo), float(c % L), ca, cb, "optimal", stats)
