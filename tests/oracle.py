"""Independent reference implementations used only by the tests.

Nothing here imports the library's algorithms: the force-closure test is
written from the cone definition with plain trigonometry, the node partition
from a sampled grid, the switching edges from a brute-force pair check.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage


def contact(vertices, u):
    """Point and inward normal at arc length u (pure numpy, independent code)."""
    v = np.asarray(vertices, float)
    seg = np.roll(v, -1, axis=0) - v
    lens = np.linalg.norm(seg, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(lens)])
    u = np.mod(np.asarray(u, float), cum[-1])
    i = np.minimum(np.searchsorted(cum, u, side="right") - 1, len(v) - 1)
    t = seg[i] / lens[i][..., None]
    p = v[i] + (u - cum[i])[..., None] * t
    normal = np.stack([-t[..., 1], t[..., 0]], axis=-1)
    return p, normal


def force_closure(vertices, u, w, alpha_deg):
    """Two-finger frictional force closure by angles: the line of action makes an
    angle strictly less than α with both inward normals, fingers pushing towards
    (compressive) or pulling away from (expansive) each other."""
    p, n1 = contact(vertices, u)
    q, n2 = contact(vertices, w)
    d = q - p
    nd = np.linalg.norm(d, axis=-1)
    cosa = math.cos(math.radians(alpha_deg))
    with np.errstate(invalid="ignore", divide="ignore"):
        c1 = (d * n1).sum(-1) / nd      # cos of angle between d and n1
        c2 = (-d * n2).sum(-1) / nd
    comp = (c1 > cosa) & (c2 > cosa)
    expa = (-c1 > cosa) & (-c2 > cosa)
    return (comp | expa) & (nd > 0)


def grid_components(vertices, alpha_deg, m):
    """Label the force-closure cells of an m×m sample grid on the torus
    (8-connectivity, wrap-around).  Returns (labels, centres u)."""
    v = np.asarray(vertices, float)
    L = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1).sum()
    c = (np.arange(m) + 0.3819660113) * L / m  # irrational offset: never exactly on a vertex
    U, W = np.meshgrid(c, c, indexing="ij")
    fc = force_closure(v, U, W, alpha_deg)
    return mask_components(fc), c   # wrap-around: labels joined across the seams


def brute_force_edges(arcs_per_node, L, eps):
    """Switching edges by checking every pair of nodes (the sweep's oracle)."""

    def covers(arcs, x):
        return any((a <= x <= b) or (a <= x + L <= b) for a, b in arcs)

    def overlap_len(A, B):
        # sample-free exact: intersect each arc pair on the unrolled line
        tot = 0.0
        for a0, a1 in A:
            for b0, b1 in B:
                for sh in (-L, 0.0, L):
                    tot += max(0.0, min(a1, b1 + sh) - max(a0, b0 + sh))
        return tot

    edges = set()
    m = len(arcs_per_node)
    for a in range(m):
        for b in range(a + 1, m):
            if overlap_len(arcs_per_node[a], arcs_per_node[b]) > eps:
                edges.add((a, b))
    return edges


def mask_components(mask):
    """Label a boolean m×m grid on the torus (8-connectivity, wrap-around), 0 = outside."""
    lab, k = ndimage.label(mask, structure=np.ones((3, 3)))
    m = mask.shape[0]
    parent = list(range(k + 1))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    def join(a, b):
        if a and b:
            ra, rb = find(a), find(b)
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)

    for t in range(m):
        for dt in (-1, 0, 1):
            join(lab[m - 1, t], lab[0, (t + dt) % m])
            join(lab[t, m - 1], lab[(t + dt) % m, 0])
    roots = np.array([find(x) for x in range(k + 1)])
    return roots[lab]


def in_arcs(arcs, L, u):
    """Whether arc lengths u lie on closed arcs [(s, e), ...] (s > e wraps), by comparisons."""
    u = np.mod(np.asarray(u, float), L)
    out = np.zeros(u.shape, bool)
    for s, e in arcs:
        out |= ((u >= s) & (u <= e)) if s <= e else ((u >= s) | (u <= e))
    return out
