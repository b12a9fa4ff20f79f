import math

import numpy as np
import pytest
from conftest import ANGLES, BENCHMARK_SHAPES
from oracle import force_closure

import icr_regrasp as ir


@pytest.mark.parametrize("name", BENCHMARK_SHAPES)
@pytest.mark.parametrize("alpha", ANGLES)
def test_membership_matches_direct_test(benchmark_polygons, name, alpha, rng):
    P = benchmark_polygons[name]
    G = ir.grasp_set(P, alpha)
    u = rng.uniform(0, P.perimeter, 20000)
    w = rng.uniform(0, P.perimeter, 20000)
    # also sample near the pieces, where the set is thin
    k = rng.integers(0, G.num_pieces, 5000)
    b = G.bounds[k]
    u = np.r_[u, rng.uniform(b[:, 0], b[:, 2])]
    w = np.r_[w, rng.uniform(b[:, 1], b[:, 3])]
    ours = G.contains(u, w)
    ref = force_closure(P.vertices, u, w, alpha)
    assert ours.sum() > 100
    np.testing.assert_array_equal(ours, ref)
    np.testing.assert_array_equal(ir.is_force_closure(P, u, w, alpha), ref)


def test_small_shapes_membership(small_shapes, rng):
    for name, P in small_shapes.items():
        for alpha in (5.0, 20.0, 40.0):
            G = ir.grasp_set(P, alpha)
            u = rng.uniform(0, P.perimeter, 20000)
            w = rng.uniform(0, P.perimeter, 20000)
            np.testing.assert_array_equal(G.contains(u, w),
                                          force_closure(P.vertices, u, w, alpha), err_msg=name)


def test_rectangle_known_pieces():
    # Rectangle 2×1, α = 10°. Only opposite edges can hold the object: bottom/top
    # (cells (0,2), (2,0)) and right/left ((1,3), (3,1)).  Bottom–top: finger 1 at
    # x = u, finger 2 at x = 5 - w; force closure iff |x1 - x2| < tan α · 1, i.e.
    # |u + w - 5| < tan α: a band of width 2 tan α / √2 clipped to [0,2]×[3,5],
    # area = 2·2·tanα − tan²α (the square minus two corner triangles).
    P = ir.Polygon([[0, 0], [2, 0], [2, 1], [0, 1]])
    G = ir.grasp_set(P, 10)
    t = math.tan(math.radians(10))
    assert sorted(p.cell for p in G.pieces) == [(0, 2), (1, 3), (2, 0), (3, 1)]
    areas = {p.cell: p.area for p in G.pieces}
    assert areas[(0, 2)] == pytest.approx(2 * 2 * t - t * t, rel=1e-12)
    # right–left: height 1, gap 2: |y1 - y2| < 2 tan α on [0,1]²: area 2·(2t) − (2t)²...
    # = 1 − (1 − 2t)² when 2t < 1
    assert areas[(1, 3)] == pytest.approx(1 - (1 - 2 * t) ** 2, rel=1e-12)
    assert all(p.kind == "compressive" for p in G.pieces)


def test_expansive_pieces_on_nonconvex():
    # The C shape: fingers inside the notch pushing outwards on the inner edges
    from conftest import C_SHAPE

    G = ir.grasp_set(ir.Polygon(C_SHAPE), 15)
    kinds = {p.kind for p in G.pieces}
    assert kinds == {"compressive", "expansive"}


def test_pieces_are_convex_and_ccw(benchmark_polygons):
    G = ir.grasp_set(benchmark_polygons["gear-200"], 15)
    for p in G.pieces[:500]:
        v = p.vertices
        e = np.roll(v, -1, 0) - v
        cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
        assert np.all(cross >= -1e-9 * G.polygon.perimeter)


@pytest.mark.parametrize("bad", [0, 90, -5, 120, float("nan")])
def test_bad_half_angle(bad):
    with pytest.raises(ir.InvalidInputError, match="half_angle_deg must be in"):
        ir.grasp_set(ir.load_shape("builtin:square"), bad)


def test_bad_mu():
    with pytest.raises(ir.InvalidInputError, match="mu must be a positive"):
        ir.grasp_set(ir.load_shape("builtin:square"), mu=0)
    with pytest.raises(ir.InvalidInputError, match="exactly one"):
        ir.grasp_set(ir.load_shape("builtin:square"))


def test_mu_equals_half_angle():
    P = ir.load_shape("builtin:star-40")
    a = ir.grasp_set(P, mu=math.tan(math.radians(15)))
    b = ir.grasp_set(P, 15)
    assert a.num_pieces == b.num_pieces


@pytest.mark.parametrize("alpha", [5.0, 10.0, 20.0, 29.0])
def test_regular_hexagon_known_answer(alpha):
    # Unit-side regular hexagon: only opposite (parallel) edges i, i+3 can hold it
    # while α < 30° (other normals differ by ≥ 60° > 2α).  Opposite edges are
    # h = √3 apart and run in opposite senses, so with s, r the offsets along
    # them the contacts face each other when s + r = 1; force closure iff
    # |s + r − 1| < δ = h·tan α.  On [0,1]² that band has area 1 − (1 − δ)²
    # (δ < 1).  Each piece is its own node; projections of distinct nodes meet
    # only at vertices, so there are no switching edges: (6, 0, 6).
    P = ir.load_shape("builtin:regular-6")
    sg = ir.switching_graph(P, alpha)
    G = sg.grasps
    assert sorted(p.cell for p in G.pieces) == [(i, (i + 3) % 6) for i in range(6)]
    d = math.sqrt(3) * math.tan(math.radians(alpha))
    for p in G.pieces:
        assert p.area == pytest.approx(1 - (1 - d) ** 2, rel=1e-9)
    assert (sg.num_nodes, sg.num_edges, sg.num_components) == (6, 0, 6)
