"""Property-based tests (hypothesis, fixed budget) over random simple polygons.

* membership agrees with the independent oracle (decisive grasps; see test_degenerate);
* node / edge / component counts are invariant under rigid motions, scaling and the
  choice of the first vertex;
* a larger half-angle never removes a force-closure grasp;
* every plan passes the independent checker (only once ``ir.plan_regrasp`` exists).
"""

import math

import numpy as np
import pytest
import shapely
import shapely.errors
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from oracle import force_closure
from test_degenerate import inside_points, vertex_oracle

import icr_regrasp as ir

BUDGET = settings(max_examples=25, deadline=None, derandomize=True,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@st.composite
def star_polygons(draw, max_n=24):
    """Star-shaped polygons: random radii at sorted random angles (simple by construction)."""
    n = draw(st.integers(3, max_n))
    gaps = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n)))
    theta = np.cumsum(gaps) / gaps.sum() * 2 * np.pi
    assume(np.all(np.diff(np.r_[theta[-1] - 2 * np.pi, theta]) < 0.95 * np.pi))
    r = np.array(draw(st.lists(st.floats(0.3, 1.0), min_size=n, max_size=n)))
    return _polygon(np.stack([r * np.cos(theta), r * np.sin(theta)], axis=1))


@st.composite
def nonconvex_polygons(draw, max_points=30):
    """Concave hulls of random point sets: non-convex, generally not star-shaped."""
    m = draw(st.integers(6, max_points))
    pts = draw(st.lists(st.tuples(st.floats(0, 1), st.floats(0, 1)), min_size=m, max_size=m,
                        unique=True))
    ratio = draw(st.floats(0.05, 0.5))
    try:
        hull = shapely.concave_hull(shapely.MultiPoint(pts), ratio=ratio)
    except shapely.errors.GEOSException:   # degenerate point sets (e.g. all collinear)
        assume(False)
    assume(hull.geom_type == "Polygon" and not hull.interiors)
    return _polygon(np.asarray(hull.exterior.coords))


def _polygon(v):
    try:
        P = ir.Polygon(v)
    except ir.InvalidPolygonError:
        assume(False)
    assume(P.edge_lengths.min() > 1e-4 * P.perimeter)   # keep the grid of cells reasonable
    return P


polygons = st.one_of(star_polygons(), nonconvex_polygons())
angles = st.floats(2.0, 60.0)


def _counts(sg):
    return sg.num_nodes, sg.num_edges, sg.num_components


@BUDGET
@given(P=polygons, alpha=angles, seed=st.integers(0, 2**32 - 1))
def test_membership_matches_oracle(P, alpha, seed):
    rng = np.random.default_rng(seed)
    G = ir.grasp_set(P, alpha)
    L = P.perimeter
    u, w = rng.uniform(0, L, 3000), rng.uniform(0, L, 3000)
    if G.num_pieces:
        a, b = inside_points(G, rng, 3000)
        u, w = np.r_[u, a], np.r_[w, b]
    ref = force_closure(P.vertices, u, w, alpha)
    fc, decisive = vertex_oracle(P.vertices, u, w, alpha)
    np.testing.assert_array_equal(fc[decisive], ref[decisive])   # the two oracles agree
    np.testing.assert_array_equal(G.contains(u, w)[decisive], ref[decisive])
    np.testing.assert_array_equal(ir.is_force_closure(P, u, w, alpha)[decisive], ref[decisive])
    if G.num_pieces:   # interior points of the pieces are force closure
        inner = decisive[3000:]
        assert ref[3000:][inner].all()


@BUDGET
@given(P=polygons, alpha=angles, angle=st.floats(-math.pi, math.pi),
       scale=st.sampled_from([1e-3, 0.37, 1.0, 12.5, 1e3]),
       shift=st.tuples(st.floats(-100, 100), st.floats(-100, 100)), data=st.data())
def test_counts_invariant(P, alpha, angle, scale, shift, data):
    first = data.draw(st.integers(0, P.n - 1))
    ref = ir.switching_graph(P, alpha)
    moved = P.transformed(angle=angle, scale=scale, shift=shift, first=first)
    got = ir.switching_graph(moved, alpha)
    assert _counts(got) == _counts(ref)
    assert got.grasps.num_pieces == ref.grasps.num_pieces
    np.testing.assert_allclose(sorted(got.nodes.areas / scale**2), sorted(ref.nodes.areas),
                               rtol=1e-6, atol=1e-9 * ref.perimeter**2)


@BUDGET
@given(P=polygons, alpha=st.floats(1.0, 80.0), more=st.floats(0.01, 9.0),
       seed=st.integers(0, 2**32 - 1))
def test_larger_half_angle_keeps_grasps(P, alpha, more, seed):
    rng = np.random.default_rng(seed)
    G, H = ir.grasp_set(P, alpha), ir.grasp_set(P, alpha + more)
    L = P.perimeter
    u, w = rng.uniform(0, L, 4000), rng.uniform(0, L, 4000)
    if G.num_pieces:
        a, b = inside_points(G, rng, 4000)
        u, w = np.r_[u, a], np.r_[w, b]
    fc = G.contains(u, w)
    assert H.contains(u, w)[fc].all()
    assert ir.is_force_closure(P, u, w, alpha + more)[ir.is_force_closure(P, u, w, alpha)].all()
    assert H.areas.sum() >= G.areas.sum() * (1 - 1e-12)


@settings(max_examples=10, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(P=polygons, alpha=st.floats(10.0, 40.0), seed=st.integers(0, 2**32 - 1))
def test_every_plan_passes_the_checker(P, alpha, seed):
    rng = np.random.default_rng(seed)
    sg = ir.switching_graph(P, alpha)
    assume(sg.grasps.num_pieces > 0)
    u, w = inside_points(sg.grasps, rng, 200)
    nodes = sg.nodes_at(u, w)
    ok = np.flatnonzero(nodes >= 0)
    assume(len(ok) >= 2)
    for a, b in rng.choice(ok, size=(5, 2)):
        start, goal = (float(u[a]), float(w[a])), (float(u[b]), float(w[b]))
        # the goal is reached with either finger on either position
        mirror = sg.node_at(goal[1], goal[0])
        same = sg.component_of(int(nodes[a])) in {
            sg.component_of(int(nodes[b])), sg.component_of(mirror)}
        if not same:
            with pytest.raises(ir.NoRegraspSequence):
                ir.plan_regrasp(sg, start=start, goal=goal)
            continue
        plan = ir.plan_regrasp(sg, start=start, goal=goal)
        report = ir.check_plan(P, alpha, plan)
        assert report.ok, str(report)
