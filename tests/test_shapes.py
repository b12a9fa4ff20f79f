"""Shape families: always simple, documented parameters, the builtin names."""

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import icr_regrasp as ir
from icr_regrasp.geometry import shapes

FAMILIES = ["regular", "star", "gear", "blob", "ellipse"]
SIZES = [3, 4, 5, 7, 8, 16, 31, 48, 64, 100, 127, 256, 1000]


def _check_ring(v, n):
    v = np.asarray(v)
    assert v.shape == (n, 2) and np.all(np.isfinite(v))
    ring = shapely.LinearRing(v)
    assert ring.is_simple and shapely.Polygon(v).is_valid  # shapely is the oracle
    x, y = v.T
    assert np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0  # counter-clockwise
    P = ir.Polygon(v)  # the library's own validation accepts it, order unchanged
    assert np.array_equal(P.vertices, v)


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("n", SIZES)
def test_families_are_simple_for_many_n(family, n):
    _check_ring(shapes.FAMILIES[family](n), n)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(3, 400), seed=st.integers(0, 10_000), harmonics=st.integers(1, 12),
       amplitude=st.floats(0, 3))
def test_blobs_are_simple_for_any_seed(n, seed, harmonics, amplitude):
    _check_ring(shapes.blob(n, seed=seed, harmonics=harmonics, amplitude=amplitude), n)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(3, 400), arms=st.integers(1, 40), depth=st.floats(0, 0.99),
       teeth=st.integers(1, 60), tooth=st.floats(0.01, 200))
def test_stars_and_gears_are_simple_for_any_parameters(n, arms, depth, teeth, tooth):
    _check_ring(shapes.star(n, arms=arms, depth=depth), n)
    _check_ring(shapes.gear(n, teeth=teeth, tooth=tooth), n)


def test_star_radii_reach_the_documented_extremes():
    v = shapes.star(200, arms=5, depth=0.3, radius=10.0)
    r = np.hypot(*v.T)
    assert r.max() == pytest.approx(13.0) and r.min() == pytest.approx(7.0)


@pytest.mark.parametrize("n,teeth", [(48, 6), (64, 8), (200, 25), (96, 4)])
def test_gear_teeth_are_regular(n, teeth):
    r = np.round(np.hypot(*shapes.gear(n, teeth=teeth, radius=5.0, tooth=1.0).T), 9)
    assert set(r) == {5.0, 6.0}
    tip = r == 6.0
    assert np.count_nonzero(tip != np.roll(tip, 1)) == 2 * teeth  # one rise and one fall per tooth
    runs = np.diff(np.flatnonzero(tip != np.roll(tip, 1)))
    assert set(runs) == {n // (2 * teeth)}  # equal widths


def test_regular_and_ellipse_geometry():
    v = shapes.regular(9)
    assert np.allclose(np.hypot(*(np.roll(v, -1, 0) - v).T), 1.0)
    e = shapes.ellipse(50, a=3.0, b=0.5)
    assert np.allclose((e[:, 0] / 3.0) ** 2 + (e[:, 1] / 0.5) ** 2, 1.0)


def test_blob_is_one_curve_sampled_at_any_n():
    assert np.allclose(shapes.blob(120, seed=7)[::3], shapes.blob(40, seed=7))
    assert not np.allclose(shapes.blob(40, seed=7), shapes.blob(40, seed=8))


@pytest.mark.parametrize("call, match", [
    (lambda: shapes.star(2), "n must be an integer >= 3"),
    (lambda: shapes.regular(4.5), "n must be an integer"),
    (lambda: shapes.gear(True), "n must be an integer"),
    (lambda: shapes.star(10, depth=1.0), "depth must be in"),
    (lambda: shapes.star(10, arms=0), "arms must be an integer >= 1"),
    (lambda: shapes.gear(10, tooth=-1), "tooth must be a finite number > 0"),
    (lambda: shapes.ellipse(10, b=0), "b must be"),
    (lambda: shapes.blob(10, amplitude=np.nan), "amplitude"),
    (lambda: shapes.rectangle(1, "x"), "height"),
    (lambda: shapes.family_members("hexagon"), "unknown shape family"),
    (lambda: shapes.family_members("star", [2]), "n must be"),
])
def test_bad_parameters_are_refused(call, match):
    with pytest.raises(ir.InvalidInputError, match=match):
        call()


@pytest.mark.parametrize("name, n", [("star-128", 128), ("blob-256", 256), ("blob-300", 300),
                                     ("gear-200", 200), ("rectangle", 4), ("square", 4),
                                     ("triangle", 3), ("regular-8", 8), ("star-64", 64),
                                     ("gear-120", 120), ("blob-500", 500), ("ellipse-40", 40)])
def test_builtin_names_keep_working(name, n):
    P = ir.load_shape(f"builtin:{name}")
    assert P.n == n and P.name == name


def test_unknown_builtin_names():
    for bad in ("star-2", "star-", "hexagon-8", "star-x"):
        with pytest.raises(ir.InvalidInputError, match="unknown built-in shape"):
            shapes.builtin(bad)


def test_family_helpers():
    assert shapes.family_members("gear") == [f"gear-{n}" for n in shapes.DEFAULT_SIZES]
    assert shapes.family_of("ellipse-12") == ("ellipse", 12)
    assert shapes.family_of("blob-256") == ("blob", 256)
    assert shapes.family_of("star-128x") == (None, None)
