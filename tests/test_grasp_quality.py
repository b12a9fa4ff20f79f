"""The Ferrari–Canny ε (icr_regrasp.grasp.quality): a closed form, invariances, the
force-closure set, and two oracles (Qhull's facets, and an LP per direction).
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial import ConvexHull
from test_properties import star_polygons

import icr_regrasp as ir
from icr_regrasp.grasp.quality import edge_wrenches, epsilon_grid, mass_frame

BUDGET = settings(max_examples=20, deadline=None, derandomize=True,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
NORMS = ("L1", "Linf")


def _rectangle(a, b):
    return ir.Polygon([[-a / 2, -b / 2], [a / 2, -b / 2], [a / 2, b / 2], [-a / 2, b / 2]])


def _generators(P, alpha, u, w, norm, torque_scale=None):
    a = edge_wrenches(P, alpha, u, torque_scale=torque_scale)
    b = edge_wrenches(P, alpha, w, torque_scale=torque_scale)
    if norm == "L1":
        return np.vstack([a, b])
    A, B = np.vstack([np.zeros(3), a]), np.vstack([np.zeros(3), b])
    return (A[:, None, :] + B[None, :, :]).reshape(-1, 3)


def _hull_eps(G):
    """Oracle 1: Qhull's facets (unit normals, offsets): the least distance to a facet plane."""
    h = ConvexHull(G)
    return max(0.0, float((-h.equations[:, 3]).min()))


def _ray_gauge(G, d):
    """Oracle 2: ``max t`` with ``t d`` in the hull of ``G`` (an LP), for a unit direction ``d``."""
    g = len(G)
    # variables (t, λ_1..λ_g): maximise t, t d = Σ λ G, Σ λ = 1, λ ≥ 0
    A_eq = np.zeros((4, g + 1))
    A_eq[:3, 0] = d
    A_eq[:3, 1:] = -G.T
    A_eq[3, 1:] = 1.0
    res = linprog(np.r_[-1.0, np.zeros(g)], A_eq=A_eq, b_eq=[0, 0, 0, 1],
                  bounds=[(None, None)] + [(0, None)] * g, method="highs",
                  options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10})
    assert res.status == 0
    return -res.fun


def test_antipodal_rectangle_closed_form():
    r"""Opposite midpoints of the sides of length ``a`` of an ``a × b`` rectangle.

    Centroid at the origin, ``ρ² = (a² + b²) / 12``.  Bottom contact ``(0, -b/2)``,
    ``n = (0, 1)``, ``t = (1, 0)``: edge forces ``(±s, c)`` (``s = sin α``,
    ``c = cos α``), torques ``x f_y - y f_x = ±b s / 2``.  Top contact ``(0, b/2)``,
    ``n = (0, -1)``, ``t = (-1, 0)``: forces ``(∓s, -c)``, torques ``±b s / 2``.  With
    ``k = b s / (2ρ)`` the four wrenches are ``(s, c, k)``, ``(-s, c, -k)``,
    ``(-s, -c, k)``, ``(s, -c, -k)``: alternate corners of the box ``[±s]×[±c]×[±k]``.
    Each facet is one of the planes ``±x/s ± y/c ± z/k = -1`` with an odd number of
    minus signs in front (check: ``(-s, c, -k)``, ``(-s, -c, k)`` and ``(s, -c, -k)``
    all satisfy ``x/s + y/c + z/k = -1``), all at distance
    ``ε_L1 = 1 / sqrt(1/s² + 1/c² + 1/k²)`` from the origin.
    """
    for a, b, alpha in [(4.0, 2.0, 30.0), (3.0, 1.0, 10.0), (1.0, 5.0, 60.0)]:
        P = _rectangle(a, b)
        s, c = math.sin(math.radians(alpha)), math.cos(math.radians(alpha))
        k = b * s / (2 * math.sqrt((a * a + b * b) / 12))
        want = 1 / math.sqrt(1 / s**2 + 1 / c**2 + 1 / k**2)
        got = ir.epsilon_quality(P, alpha, a / 2, 1.5 * a + b, norm="L1")
        assert got == pytest.approx(want, rel=1e-12, abs=0)
        # the same grasp with the fingers swapped
        assert ir.epsilon_quality(P, alpha, 1.5 * a + b, a / 2) == pytest.approx(want, rel=1e-12)


def test_mass_frame_rectangle_and_triangle():
    A, c, r = mass_frame(_rectangle(4, 2).transformed(shift=(3, -1)))
    assert (A, *c.tolist()) == pytest.approx((8.0, 3.0, -1.0))
    assert r * r == pytest.approx(20 / 12)
    # right triangle with legs 3, 4: J about the centroid = A (a² + b²) / 18
    A, c, r = mass_frame(ir.Polygon([[0, 0], [3, 0], [0, 4]]))
    assert (A, *c.tolist()) == pytest.approx((6.0, 1.0, 4 / 3))
    assert r * r == pytest.approx(25 / 18)


@pytest.mark.parametrize("norm", NORMS)
def test_invariant_under_rotation_shift_and_first_vertex(norm):
    sg_poly = ir.switching_graph("builtin:star-40", 15).polygon
    rng = np.random.default_rng(3)
    L = sg_poly.perimeter
    u, w = rng.uniform(0, L, 400), rng.uniform(0, L, 400)
    e = ir.epsilon_quality(sg_poly, 15, u, w, norm=norm)
    assert (e > 0).sum() > 10
    Q = sg_poly.transformed(angle=0.7, shift=(5.0, -2.0))
    assert np.allclose(ir.epsilon_quality(Q, 15, u, w, norm=norm), e, rtol=0, atol=1e-12)
    first = 7                                   # v_0 moves to old vertex 7: arc lengths shift
    R = sg_poly.transformed(first=first)
    d = sg_poly.cumulative[first]
    assert np.allclose(ir.epsilon_quality(R, 15, u - d, w - d, norm=norm), e, atol=1e-12)


@pytest.mark.parametrize("norm", NORMS)
def test_scaling(norm):
    """Scale-free with the default torque scale (a length that scales with the object);
    with a fixed torque scale only the torque axis changes."""
    P = ir.switching_graph("builtin:star-40", 15).polygon
    rng = np.random.default_rng(4)
    L = P.perimeter
    u, w = rng.uniform(0, L, 300), rng.uniform(0, L, 300)
    e = ir.epsilon_quality(P, 15, u, w, norm=norm)
    S = P.transformed(scale=3.5)
    assert np.allclose(ir.epsilon_quality(S, 15, 3.5 * u, 3.5 * w, norm=norm), e, atol=1e-12)
    rho = mass_frame(P)[2]
    e1 = ir.epsilon_quality(P, 15, u, w, norm=norm, torque_scale=rho)
    assert np.array_equal(e1, e)
    e2 = ir.epsilon_quality(S, 15, 3.5 * u, 3.5 * w, norm=norm, torque_scale=3.5 * rho)
    assert np.allclose(e2, e, atol=1e-12)
    assert np.array_equal(ir.epsilon_quality(S, 15, 3.5 * u, 3.5 * w, norm=norm,
                                             torque_scale=rho) > 0, e > 0)


def _away_from_boundary(P, u, w, alpha, band):
    """Grasps whose verdict is the same at the eight neighbours ``band`` away."""
    ref = ir.is_force_closure(P, u, w, alpha)
    ok = np.ones(u.shape, bool)
    for du in (-band, 0, band):
        for dw in (-band, 0, band):
            ok &= ir.is_force_closure(P, u + du, w + dw, alpha) == ref
    return ok, ref


@pytest.mark.parametrize("shape,alpha", [("builtin:star-40", 15), ("builtin:rectangle", 10),
                                         ("builtin:blob-300", 20)])
@pytest.mark.parametrize("norm", NORMS)
def test_positive_exactly_on_force_closure(shape, alpha, norm):
    P = ir.switching_graph(shape, alpha).polygon
    L = P.perimeter
    rng = np.random.default_rng(5)
    u, w = rng.uniform(0, L, 20000), rng.uniform(0, L, 20000)
    ok, fc = _away_from_boundary(P, u, w, alpha, 1e-9 * L)
    e = ir.epsilon_quality(P, alpha, u, w, norm=norm)
    assert fc[ok].sum() > 20
    assert np.array_equal(e[ok] > 0, fc[ok])


@pytest.mark.parametrize("norm", NORMS)
def test_against_qhull_and_lp_oracles(norm):
    P = ir.switching_graph("builtin:star-40", 15).polygon
    L = P.perimeter
    rng = np.random.default_rng(6)
    u, w = rng.uniform(0, L, 4000), rng.uniform(0, L, 4000)
    fc = ir.is_force_closure(P, u, w, 15)
    idx = np.flatnonzero(fc)[:40]
    e = ir.epsilon_quality(P, 15, u[idx], w[idx], norm=norm)
    dirs = rng.normal(size=(300, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    for k, ek in zip(idx, e):
        G = _generators(P, 15, u[k], w[k], norm)
        assert ek == pytest.approx(_hull_eps(G), abs=1e-12)
        # the LP's ray along each of Qhull's facet normals: each ≥ ε, the least = ε
        normals = ConvexHull(G).equations[:, :3]
        gauges = [_ray_gauge(G, n) for n in normals]   # outward unit normals
        assert min(gauges) == pytest.approx(ek, abs=1e-9)
        # and no sampled direction leaves the hull before ε (the ball is inside)
        assert min(_ray_gauge(G, d) for d in dirs[:30]) >= ek - 1e-9


@given(P=star_polygons(), alpha=st.floats(5, 60), x=st.floats(0, 1), y=st.floats(0, 1),
       norm=st.sampled_from(NORMS))
@BUDGET
def test_property_matches_qhull_and_symmetric(P, alpha, x, y, norm):
    L = P.perimeter
    u, w = x * L, y * L
    e = ir.epsilon_quality(P, alpha, u, w, norm=norm)
    assert e == pytest.approx(ir.epsilon_quality(P, alpha, w, u, norm=norm), abs=1e-12)
    assert 0 <= e <= 1
    if e > 1e-9:
        assert e == pytest.approx(_hull_eps(_generators(P, alpha, u, w, norm)), abs=1e-12)
    if e > 1e-9:          # clearly positive: force closure
        assert bool(ir.is_force_closure(P, [u], [w], alpha)[0])


@given(P=star_polygons(), alpha=st.floats(5, 60), x=st.floats(0, 1), y=st.floats(0, 1))
@BUDGET
def test_property_linf_contains_l1(P, alpha, x, y):
    """The L1 set lies inside the L∞ set (a convex combination of the 4 wrenches is a sum of
    each contact's part, each with coefficients summing to at most 1)."""
    L = P.perimeter
    e1 = ir.epsilon_quality(P, alpha, x * L, y * L, norm="L1")
    e2 = ir.epsilon_quality(P, alpha, x * L, y * L, norm="Linf")
    assert e2 >= e1 - 1e-12


def test_vectorised_shapes_and_grid():
    P = _rectangle(4, 2)
    e = ir.epsilon_quality(P, 30, np.full((3, 4), 2.0), 8.0)
    assert e.shape == (3, 4) and np.allclose(e, e[0, 0])
    assert isinstance(ir.epsilon_quality(P, 30, 2.0, 8.0), float)
    u, w, E = epsilon_grid(P, 30, resolution=30)
    assert E.shape == (30, 30) and np.allclose(E, E.T, atol=1e-12)
    sg = ir.switching_graph("builtin:rectangle", 10)
    _, _, F = ir.epsilon_field(sg, resolution=20, norm="Linf")
    assert F.shape == (20, 20) and F.max() > 0


@pytest.mark.parametrize("kwargs,match", [
    (dict(norm="L2"), r"norm must be one of \['L1', 'Linf'\], got 'L2'"),
    (dict(torque_scale=0.0), r"torque_scale must be a positive finite length, got 0.0"),
    (dict(torque_scale="x"), r"torque_scale must be a number, got 'x'"),
])
def test_errors(kwargs, match):
    with pytest.raises(ir.InvalidInputError, match=match):
        ir.epsilon_quality(_rectangle(4, 2), 30, 2.0, 8.0, **kwargs)


def test_error_grasps_and_angle():
    P = _rectangle(4, 2)
    with pytest.raises(ir.InvalidInputError, match=r"grasps must be finite, got \(u, w\) = \(nan"):
        ir.epsilon_quality(P, 30, [1.0, math.nan], 8.0)
    with pytest.raises(ir.InvalidInputError, match=r"u and w do not broadcast: shapes \(2,\) and \(3,\)"):
        ir.epsilon_quality(P, 30, [1.0, 2.0], [1.0, 2.0, 3.0])
    with pytest.raises(ir.InvalidInputError, match=r"u and w must be numbers"):
        ir.epsilon_quality(P, 30, "a", 8.0)
    with pytest.raises(ir.InvalidInputError, match=r"half_angle_deg must be in \(0, 90\) degrees, got 95.0"):
        ir.epsilon_quality(P, 95, 2.0, 8.0)
    with pytest.raises(ir.InvalidInputError, match=r"resolution must be a positive integer, got 2.5"):
        epsilon_grid(P, 30, resolution=2.5)


def test_epsilon_picture():
    sg = ir.switching_graph("builtin:rectangle", 10)
    fig = ir.plot_epsilon_field(sg, resolution=40)
    gids = [a.get_gid() for a in fig.axes]
    assert gids[:3] == ["icr map", "epsilon map", "icr vs epsilon"]
    u, w, icr, eps = ir.viz.icr_epsilon_grids(sg, resolution=40)
    assert np.array_equal(icr > 0, eps > 0)


# ------------------------------------------------------------ cell_epsilon
@pytest.mark.parametrize("norm, k", [("L1", 1.0), ("Linf", 2.0)])
def test_cell_epsilon_is_epsilon_inside_and_lipschitz_along_the_edge_lines(norm, k):
    """Inside its cell cell_epsilon is epsilon_quality; moved along the edges' lines (also
    beyond their ends) it changes by at most k/ρ times the L∞ distance (the branch and bound's
    bound, icr_regrasp.margins.epsilon)."""
    from icr_regrasp.grasp.quality import cell_epsilon, mass_frame

    P = ir.load_shape("builtin:star-40")
    rho = mass_frame(P)[2]
    rng = np.random.default_rng(7)
    cum, lens = P.cumulative, P.edge_lengths
    i, j = rng.integers(0, P.n, 4000), rng.integers(0, P.n, 4000)
    u = cum[i] + rng.uniform(0, 1, 4000) * lens[i]
    w = cum[j] + rng.uniform(0, 1, 4000) * lens[j]
    inside = ir.epsilon_quality(P, 20, u, w, norm=norm)
    assert np.allclose(cell_epsilon(P, 20, i, j, u, w, norm=norm), inside, rtol=0, atol=1e-14)
    du, dw = rng.uniform(-3, 3, (2, 4000))                 # off the edges' ends too
    a = cell_epsilon(P, 20, i, j, u, w, norm=norm)
    b = cell_epsilon(P, 20, i, j, u + du, w + dw, norm=norm)
    assert (inside > 0).sum() > 100
    assert (np.abs(a - b) <= k * np.maximum(np.abs(du), np.abs(dw)) / rho + 1e-12).all()
    # and the bound is not loose by orders of magnitude: some pair comes within 20 %
    ratio = np.abs(a - b) / (k * np.maximum(np.abs(du), np.abs(dw)) / rho)
    assert ratio.max() > 0.2
