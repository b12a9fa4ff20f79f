import json

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.geometry.polygon import SIZE_RANGE


def test_rectangle_arclength():
    P = ir.Polygon([[0, 0], [2, 0], [2, 1], [0, 1]])
    assert P.perimeter == 6.0
    assert P.cumulative.tolist() == [0, 2, 3, 5, 6]
    assert np.allclose(P.normals, [[0, 1], [-1, 0], [0, -1], [1, 0]])
    assert np.allclose(P.point_at([0.5, 2.5, 4.0, 6.5]), [[0.5, 0], [2, 0.5], [1, 1], [0.5, 0]])


def test_clockwise_and_closed_rings():
    cw = ir.Polygon([[0, 0], [0, 1], [2, 1], [2, 0], [0, 0]])
    assert cw.vertices.tolist() == [[0, 0], [2, 0], [2, 1], [0, 1]]


@pytest.mark.parametrize("verts, match", [
    ([[0, 0], [1, 1]], "at least 3 distinct"),
    ([[0, 0], [1, 0], [1, 0], [0, 1]], "zero length"),
    ([[0, 0], [1, 1], [1, 0], [0, 1]], "not simple"),
    ([[0, 0], [1, np.nan], [0, 1]], "not finite"),
    ([[0, 0], [1, 0], [2, 0]], "zero area"),
    ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "shape"),
])
def test_refuses_bad_rings(verts, match):
    with pytest.raises(ir.InvalidPolygonError, match=match):
        ir.Polygon(verts)


def test_file_formats(tmp_path):
    v = [[0, 0], [3, 0], [3, 1], [0, 2]]
    (tmp_path / "a.json").write_text(json.dumps({"vertices": v}))
    (tmp_path / "b.json").write_text(json.dumps(v))
    (tmp_path / "c.csv").write_text("x,y\n" + "\n".join(f"{x},{y}" for x, y in v))
    (tmp_path / "d.wkt").write_text("POLYGON ((0 0, 3 0, 3 1, 0 2, 0 0))")
    for f in ("a.json", "b.json", "c.csv", "d.wkt"):
        P = ir.Polygon.from_file(tmp_path / f)
        assert P.vertices.tolist() == v, f


def test_file_errors(tmp_path):
    with pytest.raises(ir.ShapeFileError, match="not found"):
        ir.Polygon.from_file(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ir.ShapeFileError, match="not valid JSON"):
        ir.Polygon.from_file(tmp_path / "bad.json")
    (tmp_path / "hole.wkt").write_text(
        "POLYGON ((0 0, 9 0, 9 9, 0 9, 0 0), (1 1, 2 1, 2 2, 1 2, 1 1))")
    with pytest.raises(ir.ShapeFileError, match="hole"):
        ir.Polygon.from_file(tmp_path / "hole.wkt")


def test_builtins():
    assert ir.load_shape("builtin:star-128").n == 128
    with pytest.raises(ir.InvalidInputError, match="unknown built-in shape 'nope'"):
        ir.load_shape("builtin:nope")


# ------------------------------------------------ extreme coordinate scales
@pytest.mark.parametrize("k", [-300, -200, -160, -101, -100, -50, -10, 0, 10, 50, 99, 100, 153, 200, 300])
def test_rectangles_at_any_scale_are_right_or_refused(k):
    """A 2×1 rectangle has 4 nodes at 10°: at every scale, or a clear refusal (never 0 nodes)."""
    scale = 10.0 ** k
    verts = np.array([[0, 0], [2, 0], [2, 1], [0, 1]]) * scale
    lo, hi = SIZE_RANGE
    if not lo <= 2 * scale <= hi:
        with pytest.raises(ir.InvalidPolygonError, match="outside the supported range"):
            ir.Polygon(verts)
        return
    P = ir.Polygon(verts)
    assert P.vertices.tolist() == verts.tolist()       # the user's vertices, the user's units
    assert P.perimeter == pytest.approx(6 * scale)
    sg = ir.switching_graph(P, 10)
    assert (sg.num_nodes, sg.num_edges, sg.num_components) == (4, 0, 4)


def test_orientation_and_validation_at_unit_size():
    tiny = np.array([[0, 0], [0, 1], [2, 1], [2, 0]]) * 1e-90       # clockwise, tiny
    assert ir.Polygon(tiny).vertices.tolist() == (np.array([[0, 0], [2, 0], [2, 1], [0, 1]])
                                               * 1e-90).tolist()
    with pytest.raises(ir.InvalidPolygonError, match="not simple"):
        ir.Polygon(np.array([[0, 0], [1, 1], [1, 0], [0, 1]]) * 1e90)


def test_thin_shape_message_says_thin():
    with pytest.raises(ir.InvalidPolygonError, match="too thin for its size: its 4 distinct vertices"):
        ir.Polygon([[0, 0], [1e6, 0], [1e6, 1e-6], [0, 1e-6]])
# ------------------------------------------------------------ contacts from points
def test_nearest_boundary_point_matches_shapely():
    import shapely

    P = ir.load_shape("builtin:star-40")
    rng = np.random.default_rng(3)
    pts = rng.uniform(-80, 80, (200, 2))
    u, d = P.nearest(pts)
    ring = shapely.LinearRing(P.vertices)
    ref = np.array([ring.distance(shapely.Point(p)) for p in pts])
    assert np.allclose(d, ref, atol=1e-9 * P.perimeter)
    assert np.allclose(np.hypot(*(P.point_at(u) - pts).T), d, atol=1e-9 * P.perimeter)
    assert np.all((u >= 0) & (u < P.perimeter))


def test_grasp_at_points_round_trip_and_refusals():
    P = ir.load_shape("builtin:star-40")
    L = P.perimeter
    g = ir.grasp_at_points(P, *P.point_at([10.0, 300.0]))
    assert tuple(g) == pytest.approx((10.0, 300.0), abs=1e-9 * L) and g.distance < 1e-9 * L
    u, w = g                                     # a plain pair wherever a grasp is expected
    assert (u, w) == tuple(g)
    with pytest.raises(ir.InvalidInputError, match=r"point 2 \(0, 0\) is .* from the boundary"):
        ir.grasp_at_points(P, P.point_at(10.0), (0.0, 0.0))
    far = ir.grasp_at_points(P, P.point_at(10.0), (0.0, 0.0), max_distance=1e3)
    assert far.distances[1] > 1
    with pytest.raises(ir.InvalidInputError, match="the same nearest contact"):
        ir.grasp_at_points(P, P.point_at(10.0), P.point_at(10.0))
    with pytest.raises(ir.InvalidInputError, match="finite"):
        P.nearest([[np.nan, 0.0]])
