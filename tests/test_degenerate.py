"""Degenerate geometry gives right answers, checked against the independent oracle.

Grasps exactly at vertices and on the seams are compared with a vertex-aware
version of the oracle (a finger exactly at a vertex may use the cone of either
incident edge, as the design says), only where the oracle is decisive: where
the cone inequalities hold or fail by more than a small margin (a grasp exactly
on the boundary of G is a marginal equilibrium and may go either way in floating
point).
"""

import math

import numpy as np
import pytest
from oracle import contact, force_closure

import icr_regrasp as ir
from icr_regrasp.geometry.shapes import rectangle, regular

DECISIVE = 1e-9   # oracle margin (fraction of L) below which a grasp is marginal
AT_VERTEX = ir.DEFAULT_TOLERANCE.rel   # the documented snap distance to a vertex (fraction of L)


def _margin(p, n1, q, n2, alpha_deg):
    """Signed margin (a length) of the cone conditions: > 0 iff force closure."""
    d = q - p
    nd = np.linalg.norm(d, axis=-1)
    cosa = math.cos(math.radians(alpha_deg))
    c1 = (d * n1).sum(-1)          # |d| cos(angle(d, n1))
    c2 = (-d * n2).sum(-1)
    comp = np.minimum(c1, c2) - cosa * nd
    expa = np.minimum(-c1, -c2) - cosa * nd
    return np.maximum(comp, expa)


def vertex_oracle(vertices, u, w, alpha_deg):
    """(force closure, decisive) with either incident edge's cone at a vertex."""
    v = np.asarray(vertices, float)
    lens = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
    L = lens.sum()
    h = 0.5 * lens.min()   # a step back onto the incoming edge (normals are constant on an edge)
    cum = np.concatenate([[0.0], np.cumsum(lens)])

    def snap(x):   # a position within rounding of a vertex (or of L) is that vertex
        x = np.mod(np.asarray(x, float), L)
        k = np.argmin(np.abs(x[..., None] - cum), axis=-1)
        near = np.abs(x - cum[k]) <= AT_VERTEX * L
        return np.where(near, cum[k] % L, x), near

    u, at_u = snap(u)
    w, at_w = snap(w)
    p, nu = contact(v, u)
    q, nw = contact(v, w)
    nu_in, nw_in = contact(v, u - h)[1], contact(v, w - h)[1]
    best = _margin(p, nu, q, nw, alpha_deg)
    for n1, use1 in ((nu, np.ones_like(at_u)), (nu_in, at_u)):
        for n2, use2 in ((nw, np.ones_like(at_w)), (nw_in, at_w)):
            m = _margin(p, n1, q, n2, alpha_deg)
            best = np.where(use1 & use2, np.maximum(best, m), best)
    return best > 0, np.abs(best) > DECISIVE * L


def special_grasps(P, rng, k=400):
    """Vertex × vertex, vertex × random and seam grasps (u = 0, w = 0, u = L - tiny)."""
    L = P.perimeter
    V = P.cumulative[:-1]
    uu, ww = np.meshgrid(V, V, indexing="ij")
    r = rng.uniform(0, L, k)
    vv = rng.choice(V, k)
    tiny = 4 * np.finfo(float).eps * L
    seam = np.array([0.0, L - tiny, -0.0])
    u = np.r_[uu.ravel(), vv, r, np.repeat(seam, k), r, np.full(k, L), np.full(k, -L)]
    w = np.r_[ww.ravel(), r, vv, np.tile(r, 3), np.repeat(seam, k)[:k], r, 2 * L + r]
    return u, w


def inside_points(G, rng, k=20000):
    """Random convex combinations of piece vertices: interior points of the pieces."""
    idx = rng.integers(0, G.num_pieces, k)
    wts = rng.dirichlet(np.ones(8), k) * (np.arange(8)[None, :] < G.counts[idx][:, None])
    wts /= wts.sum(1, keepdims=True)
    v = np.nan_to_num(G.vertices[idx])
    pts = (wts[..., None] * v).sum(1)
    return pts[:, 0], pts[:, 1]


def check_membership(P, alpha, rng, *, n_random=20000):
    """contains and is_force_closure agree with the oracle on random, in-piece and
    special grasps; returns the grasp set."""
    G = ir.grasp_set(P, alpha)
    L = P.perimeter
    u, w = rng.uniform(0, L, n_random), rng.uniform(0, L, n_random)
    if G.num_pieces:
        a, b = inside_points(G, rng)
        u, w = np.r_[u, a], np.r_[w, b]
    ref = force_closure(P.vertices, u, w, alpha)
    np.testing.assert_array_equal(G.contains(u, w), ref)
    np.testing.assert_array_equal(ir.is_force_closure(P, u, w, alpha), ref)
    su, sw = special_grasps(P, rng)
    fc, decisive = vertex_oracle(P.vertices, su, sw, alpha)
    assert decisive.mean() > 0.5
    ours = G.contains(su, sw)
    np.testing.assert_array_equal(ours[decisive], fc[decisive])
    np.testing.assert_array_equal(ir.is_force_closure(P, su, sw, alpha)[decisive], fc[decisive])
    return G


def counts(sg):
    return sg.num_nodes, sg.num_edges, sg.num_components


# ------------------------------------------------- parallel opposite edges
@pytest.mark.parametrize("verts", [rectangle(2, 1), rectangle(1, 1), regular(4), regular(6),
                                   regular(8), regular(12)], ids=["rect", "square", "reg4",
                                                                  "reg6", "reg8", "reg12"])
@pytest.mark.parametrize("alpha", [0.5, 10.0, 30.0, 60.0, 85.0])
def test_parallel_opposite_edges(verts, alpha, rng):
    check_membership(ir.Polygon(verts), alpha, rng)


def test_rectangle_bands_exact():
    # Bottom/top of the 2×1 rectangle: |u + w − 5| < tan α on the cell [0,2]×[3,5],
    # where u + w − 5 ∈ [−2, 2]: area 4 tan α − tan² α while tan α < 2, else the cell.
    P = ir.Polygon(rectangle(2, 1))
    for alpha in (0.5, 10.0, 60.0, 85.0):
        t = math.tan(math.radians(alpha))
        G = ir.grasp_set(P, alpha)
        (k,) = G.pieces_in_cell(0, 2)
        assert G.areas[k] == pytest.approx(4 * t - t * t if t < 2 else 4.0, rel=1e-12)


# ------------------------------------------ pieces collapsing to segments/points
def test_triangle_at_30_degrees_has_no_grasps(rng):
    # Equilateral triangle: n_i and −n_j are 60° apart, so at α = 30° the only
    # candidate direction is the bisector, on the boundary of both cones: every
    # piece collapses to a segment and G is empty (boundary points are not FC).
    P = ir.Polygon(regular(3))
    G = check_membership(P, 30.0, rng)
    assert G.num_pieces == 0
    assert counts(ir.switching_graph(P, 30.0)) == (0, 0, 0)
    # just above, the segments open into thin slivers that the oracle confirms
    G = check_membership(P, 30.0 + 1e-3, rng)
    assert G.num_pieces == 6 and all(p.area > 0 for p in G.pieces)
    assert not ir.grasp_set(P, 30.0 - 1e-3).num_pieces


def _segment_grasps(P, i, j, alpha, k=200):
    """Grasps with the line of action along the bisector of n_i and −n_j, from E_i to E_j."""
    ni, nj = P.normals[i], P.normals[j]
    d = (ni - nj) / np.linalg.norm(ni - nj)
    s = np.linspace(0.05, 0.95, k) * P.edge_lengths[i]
    p = P.vertices[i] + s[:, None] * P.tangents[i]
    # intersect p + t d with the line of E_j
    A = np.stack([d, -P.tangents[j]], axis=1)
    t, r = np.linalg.solve(A[None].repeat(k, 0), (P.vertices[j] - p)[..., None])[..., 0].T
    ok = (r > 0) & (r < P.edge_lengths[j]) & (t > 0)
    return (P.cumulative[i] + s)[ok], (P.cumulative[j] + r)[ok]


def test_hexagon_segments_at_30_degrees(rng):
    # Regular hexagon at α = 30°: edges two apart collapse to segments (no piece),
    # opposite (parallel) edges keep their bands.
    P = ir.Polygon(regular(6))
    G = check_membership(P, 30.0, rng)
    assert sorted(p.cell for p in G.pieces) == sorted((i, (i + 3) % 6) for i in range(6))
    assert counts(ir.switching_graph(P, 30.0)) == (6, 0, 6)
    u, w = _segment_grasps(P, 0, 2, 30.0)
    assert len(u) > 50
    assert not G.contains(u, w).any()
    assert not ir.is_force_closure(P, u, w, 30.0).any()
    # slightly larger α: the segment grasps are strictly inside a sliver
    a = 30.0 + 1e-4
    assert ir.grasp_set(P, a).contains(u, w).all()
    assert force_closure(P.vertices, u, w, a).all()


def test_band_touching_a_corner_is_empty(rng):
    # Edge 0 (y = 0, x ∈ [0, 1]) faces edge 4 (y = 1, x ∈ [1 + tan α, 3]): force
    # closure needs |x1 − x2| < tan α, met only at the corner point, not strictly.
    alpha = 20.0
    t = math.tan(math.radians(alpha))
    P = ir.Polygon([[0, 0], [1, 0], [1, -1], [3, -1], [3, 1], [1 + t, 1], [1 + t, 2], [0, 2]])
    G = check_membership(P, alpha, rng)
    assert len(G.pieces_in_cell(0, 4)) == 0 and len(G.pieces_in_cell(4, 0)) == 0
    assert len(G.pieces_in_cell(0, 6)) == 1
    assert not G.contains(P.cumulative[1], P.cumulative[5])


# ------------------------------------------------------- vertices and seams
@pytest.mark.parametrize("name", ["rectangle", "triangle", "hexagon", "lshape", "cshape",
                                  "star-40", "gear-48"])
def test_grasps_at_vertices_and_seams(small_shapes, name, rng):
    P = small_shapes[name]
    for alpha in (10.0, 45.0):
        check_membership(P, alpha, rng, n_random=2000)


def test_seam_values_are_one_place():
    P = ir.load_shape("builtin:rectangle")   # 2 × 1, v_0 at the origin, L = 6
    G = ir.grasp_set(P, 10)
    # finger 1 at the seam (the corner v_0), finger 2 straight across on the top edge
    assert G.contains(0.0, 5.0) and G.contains(6.0, 5.0) and G.contains(-6.0, 11.0)
    assert G.contains(1e-12, 5.0 - 1e-12) and G.contains(6.0 - 1e-12, 5.0 + 1e-12)
    assert not G.contains(0.0, 0.0) and not G.contains(3.0, 3.0)
    sg = ir.switching_graph(P, 10)
    assert sg.node_at(0.0, 5.0) == sg.node_at(6.0, 5.0) == sg.node_at(1e-9, 5.0)


# --------------------------------------------------------------- angles
@pytest.mark.parametrize("alpha", [0.5, 85.0])
@pytest.mark.parametrize("name", ["lshape", "cshape", "star-40", "gear-48", "blob-60"])
def test_tiny_and_large_half_angles(small_shapes, name, alpha, rng):
    check_membership(small_shapes[name], alpha, rng)


# --------------------------------------------------------- very short edges
SHORT = 1e-6


@pytest.mark.parametrize("verts", [
    # a bevelled corner: edge 2 is 1e-6 of the perimeter
    [[0, 0], [1, 0], [1, 1 - SHORT * 4 / math.sqrt(2)], [1 - SHORT * 4 / math.sqrt(2), 1], [0, 1]],
    # a tiny step in the top edge
    [[0, 0], [1, 0], [1, 1], [0.5, 1], [0.5, 1 + SHORT * 4], [0, 1 + SHORT * 4]],
    # a tiny spike: two short edges beside long ones
    [[0, 0], [1, 0], [1, 1], [0.5 + SHORT, 1], [0.5, 1 + SHORT * 2], [0.5 - SHORT, 1], [0, 1]],
], ids=["bevel", "step", "spike"])
@pytest.mark.parametrize("alpha", [0.5, 10.0, 45.0, 85.0])
def test_very_short_edges(verts, alpha, rng):
    P = ir.Polygon(verts)
    assert P.edge_lengths.min() / P.perimeter < 2e-6
    G = check_membership(P, alpha, rng)
    # grasps with a finger on the short edge(s)
    k = int(np.argmin(P.edge_lengths))
    u = rng.uniform(P.cumulative[k], P.cumulative[k + 1], 5000)
    w = rng.uniform(0, P.perimeter, 5000)
    for a, b in ((u, w), (w, u)):
        fc, decisive = vertex_oracle(P.vertices, a, b, alpha)
        assert decisive.mean() > 0.9
        np.testing.assert_array_equal(G.contains(a, b)[decisive], fc[decisive])


# ------------------------------------------------------------------ scale
@pytest.mark.parametrize("name", ["lshape", "cshape", "star-40", "gear-48", "blob-60",
                                  "hexagon"])
@pytest.mark.parametrize("scale", [1e-6, 1e6])
def test_scale_invariance(small_shapes, name, scale, rng):
    P = small_shapes[name]
    Q = P.transformed(scale=scale)
    for alpha in (10.0, 20.0):
        a, b = ir.switching_graph(P, alpha), ir.switching_graph(Q, alpha)
        assert counts(b) == counts(a)
        assert b.grasps.num_pieces == a.grasps.num_pieces
        u, w = rng.uniform(0, P.perimeter, 5000), rng.uniform(0, P.perimeter, 5000)
        np.testing.assert_array_equal(b.grasps.contains(u * scale, w * scale),
                                      a.grasps.contains(u, w))
        np.testing.assert_array_equal(b.grasps.contains(u * scale, w * scale),
                                      force_closure(Q.vertices, u * scale, w * scale, alpha))


@pytest.mark.parametrize("shift", [1e6, -1e6])
def test_far_from_the_origin(small_shapes, shift):
    P = small_shapes["star-40"]
    a = ir.switching_graph(P, 15)
    b = ir.switching_graph(P.transformed(shift=(shift, 0.5 * shift)), 15)
    assert counts(b) == counts(a)


# ------------------------------------------------------------ large inputs
def test_bounded_memory_path_agrees(small_shapes, monkeypatch):
    # Large n computes the pair products per chunk of rows instead of n × n at once;
    # force that path (and tiny chunks) on small shapes: the pieces are identical.
    import icr_regrasp.grasp.construction as grasps

    for name in ("gear-48", "cshape", "blob-60"):
        P = small_shapes[name]
        ref = ir.grasp_set(P, 20)
        with monkeypatch.context() as m:
            m.setattr(grasps, "_DENSE_BYTES", 0)
            m.setattr(grasps, "_CHUNK", 7 * P.n)
            got = ir.grasp_set(P, 20)
        np.testing.assert_array_equal(got.cells, ref.cells)
        np.testing.assert_array_equal(got.kinds, ref.kinds)
        np.testing.assert_allclose(got.areas, ref.areas, rtol=1e-12, atol=1e-15 * P.perimeter**2)
