"""Bad input: every class of it gets a package exception with a clear, exact message."""

import json
import math
import os
import re

import numpy as np
import pytest
from oracle import force_closure

import icr_regrasp as ir
from icr_regrasp.core.options import MAX_EDGES
from icr_regrasp.grasp.construction import check_size


def _exact(message):
    """A ``match=`` pattern for the whole message."""
    return "^" + re.escape(message) + "$"


# ---------------------------------------------------------------- rings
@pytest.mark.parametrize("verts, message", [
    # self-intersecting (a bow tie), closed or not
    ([[0, 0], [1, 1], [1, 0], [0, 1]],
     "the ring is not simple (it crosses or touches itself): Self-intersection[0.5 0.5]"),
    ([[0, 0], [1, 1], [1, 0], [0, 1], [0, 0]],
     "the ring is not simple (it crosses or touches itself): Self-intersection[0.5 0.5]"),
    # self-touching: a vertex lies on a non-adjacent edge
    ([[0, 0], [4, 0], [4, 4], [2, 0], [0, 4]],
     "the ring is not simple (it crosses or touches itself): Ring Self-intersection[2 0]"),
    # a vertex within the tolerance of a non-adjacent edge (shapely calls it simple)
    ([[0, 0], [4, 0], [4, 4], [2, 1e-12], [0, 4]],
     "the ring touches itself: edges 0 and 3 meet (closer than 4e-10)"),
    # a ring that revisits a vertex (figure of eight through (1, 1))
    ([[0, 0], [2, 0], [2, 2], [1, 1], [0, 2], [1, 1]],
     "vertex 5 [1.0, 1.0] repeats vertex 3; only a closing vertex may repeat the first"),
    ([[0, 0], [1, 0], [1, 1], [0, 0], [0, 1]],
     "vertex 3 [0.0, 0.0] repeats vertex 0; only a closing vertex may repeat the first"),
    # fewer than 3 distinct vertices
    ([], "a polygon needs at least 3 distinct vertices, got 0"),
    ([[0, 0]], "a polygon needs at least 3 distinct vertices, got 1"),
    ([[0, 0], [1, 1]], "a polygon needs at least 3 distinct vertices, got 2"),
    ([[0, 0], [1, 1], [0, 0], [1, 1]], "a polygon needs at least 3 distinct vertices, got 2"),
    # zero-length edges (a repeated neighbour; a second closing vertex)
    ([[0, 0], [1, 0], [1, 0], [0, 1]],
     "edge 1 has zero length: vertex 1 [1.0, 0.0] repeats as vertex 2"),
    ([[0, 0], [1, 0], [0, 1], [0, 0], [0, 0]],
     "edge 3 has zero length: vertex 3 [0.0, 0.0] repeats as vertex 0"),
    # NaN and infinities
    ([[0, 0], [1, np.nan], [0, 1]], "vertex 1 is not finite: [1.0, nan]"),
    ([[0, 0], [1, 0], [np.inf, 1]], "vertex 2 is not finite: [inf, 1.0]"),
    ([[0, 0], [1, 0], [0, -np.inf]], "vertex 2 is not finite: [0.0, -inf]"),
    # zero area
    ([[0, 0], [1, 0], [2, 0]], "the polygon has zero area: all vertices lie on one line"),
    ([[0, 0], [1, 1], [2, 2], [3, 3]], "the polygon has zero area: all vertices lie on one line"),
    # wrong shapes and types
    ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "vertices must have shape (n, 2), got (3, 3)"),
    ([[[0, 0], [1, 0], [0, 1]]], "vertices must have shape (n, 2), got (1, 3, 2)"),
    (5, "vertices must have shape (n, 2), got ()"),
])
def test_bad_rings(verts, message):
    with pytest.raises(ir.InvalidPolygonError, match=_exact(message)):
        ir.Polygon(verts)


@pytest.mark.parametrize("verts, start", [
    ([["a", 0], [1, 0], [0, 1]], "vertices must be numbers in an (n, 2) array: could not convert"),
    ([[0, 0], [1], [0, 1]], "vertices must be numbers in an (n, 2) array: setting an array"),
    ([[1j, 0], [1, 0], [0, 1]], "vertices must be numbers in an (n, 2) array: float() argument"),
])
def test_non_numeric_vertices(verts, start):
    with pytest.raises(ir.InvalidPolygonError, match="^" + re.escape(start)):
        ir.Polygon(verts)


def test_polygon_errors_are_value_errors():
    with pytest.raises(ValueError, match="at least 3 distinct"):
        ir.Polygon([[0, 0], [1, 1]])


def test_clockwise_and_closed_rings_accepted():
    ccw = [[0, 0], [3, 0], [3, 1], [0, 2]]
    for ring in (ccw + [ccw[0]], [ccw[0]] + ccw[:0:-1], [ccw[0]] + ccw[:0:-1] + [ccw[0]]):
        assert ir.Polygon(ring).vertices.tolist() == ccw


# ------------------------------------------------------ collinear vertices
SQUARE = [[0, 0], [1, 0], [1, 1], [0, 1]]
SPLIT = [[0, 0], [0.5, 0], [1, 0], [1, 1], [0, 1], [0, 0.25]]   # two extra mid-edge vertices


@pytest.mark.parametrize("alpha", [5.0, 10.0, 30.0, 50.0, 80.0])
def test_collinear_vertices_are_ordinary_edges(alpha, rng):
    # Same v_0, same boundary: identical arc lengths, hence an identical grasp set.
    # The split edges give more pieces but the same nodes, edges and components.
    P, Q = ir.Polygon(SQUARE), ir.Polygon(SPLIT)
    assert Q.n == 6 and Q.perimeter == P.perimeter
    # fingers exactly on the collinear vertices (0.5 and 3.75): both incident edges
    # there have the same cone, so the plain square's answer is the answer
    mid = np.array([0.5, 3.75])
    u = np.r_[rng.uniform(0, 4, 20000), mid, mid, rng.uniform(0, 4, 100), [2.5, 1.75]]
    w = np.r_[rng.uniform(0, 4, 20000), [2.5, 1.75], mid[::-1], np.resize(mid, 100), mid]
    ref = force_closure(P.vertices, u, w, alpha)
    np.testing.assert_array_equal(ir.grasp_set(Q, alpha).contains(u, w), ref)
    np.testing.assert_array_equal(ir.grasp_set(P, alpha).contains(u, w), ref)
    a, b = ir.switching_graph(P, alpha), ir.switching_graph(Q, alpha)
    assert (b.num_nodes, b.num_edges, b.num_components) == (
        a.num_nodes, a.num_edges, a.num_components)
    assert sum(b.nodes.areas) == pytest.approx(sum(a.nodes.areas), rel=1e-12)


# --------------------------------------------------------- half-angle, mu
@pytest.mark.parametrize("bad, message", [
    (0, "half_angle_deg must be in (0, 90) degrees, got 0.0"),
    (90, "half_angle_deg must be in (0, 90) degrees, got 90.0"),
    (-5, "half_angle_deg must be in (0, 90) degrees, got -5.0"),
    (120.5, "half_angle_deg must be in (0, 90) degrees, got 120.5"),
    (float("nan"), "half_angle_deg must be in (0, 90) degrees, got nan"),
    (float("inf"), "half_angle_deg must be in (0, 90) degrees, got inf"),
    ("abc", "half_angle_deg must be a number, got 'abc'"),
    (True, "half_angle_deg must be a number, got True"),
    ([10], "half_angle_deg must be a number, got [10]"),
])
def test_bad_half_angle(bad, message):
    P = ir.load_shape("builtin:square")
    for call in (lambda: ir.half_angle(half_angle_deg=bad), lambda: ir.grasp_set(P, bad),
                 lambda: ir.switching_graph(P, bad), lambda: ir.is_force_closure(P, 0.5, 2.5, bad)):
        with pytest.raises(ir.InvalidInputError, match=_exact(message)):
            call()


@pytest.mark.parametrize("bad, message", [
    (0, "mu must be a positive finite number, got 0.0"),
    (-1, "mu must be a positive finite number, got -1.0"),
    (float("nan"), "mu must be a positive finite number, got nan"),
    (float("inf"), "mu must be a positive finite number, got inf"),
    ("x", "mu must be a number, got 'x'"),
])
def test_bad_mu(bad, message):
    P = ir.load_shape("builtin:square")
    with pytest.raises(ir.InvalidInputError, match=_exact(message)):
        ir.grasp_set(P, mu=bad)
    with pytest.raises(ir.InvalidInputError, match=_exact(message)):
        ir.switching_graph(P, mu=bad)


def test_angle_and_mu_exclusive():
    P = ir.load_shape("builtin:square")
    msg = _exact("give exactly one of half_angle_deg and mu")
    with pytest.raises(ir.InvalidInputError, match=msg):
        ir.grasp_set(P, 10, mu=0.2)
    with pytest.raises(ir.InvalidInputError, match=msg):
        ir.switching_graph(P)


def test_extreme_but_valid_angles():
    assert ir.half_angle(half_angle_deg=1e-9) > 0
    assert ir.half_angle(half_angle_deg=89.999999) < math.pi / 2
    assert ir.half_angle(mu=1e12) < math.pi / 2


# --------------------------------------------------------------- max_edges
def test_too_many_edges():
    P = ir.load_shape("builtin:regular-40")
    msg = ("polygon has 40 edges, more than max_edges=30; "
           "pass max_edges=40 or more (CLI: --max-edges) to allow it")
    with pytest.raises(ir.TooLargeError, match=_exact(msg)):
        ir.grasp_set(P, 15, max_edges=30)
    with pytest.raises(ir.TooLargeError, match=_exact(msg)):
        ir.switching_graph(P, 15, max_edges=30)
    assert ir.switching_graph(P, 15, max_edges=40).num_nodes > 0
    assert ir.grasp_set(P, 15, max_edges=None).num_pieces > 0


def test_default_limit_is_5000():
    assert MAX_EDGES == 5000
    from icr_regrasp.geometry.shapes import regular

    big = ir.Polygon(regular(5001))
    msg = ("polygon has 5001 edges, more than max_edges=5000; "
           "pass max_edges=5001 or more (CLI: --max-edges) to allow it")
    with pytest.raises(ir.TooLargeError, match=_exact(msg)):
        ir.switching_graph(big, 15)   # refused before any work is done
    check_size(ir.Polygon(regular(5000)))


@pytest.mark.parametrize("bad", [0, 2, -1, 2.5, "10", True])
def test_bad_max_edges(bad):
    with pytest.raises(ir.InvalidInputError,
                       match=_exact(f"max_edges must be an integer >= 3 or None, got {bad!r}")):
        ir.grasp_set(ir.load_shape("builtin:square"), 15, max_edges=bad)


# ---------------------------------------------------------------- files
def test_missing_file(tmp_path):
    p = tmp_path / "missing.json"
    with pytest.raises(ir.ShapeFileError, match=_exact(f"shape file not found: {str(p)!r}")):
        ir.Polygon.from_file(p)
    with pytest.raises(ir.ShapeFileError, match=_exact(f"shape file not found: {str(p)!r}")):
        ir.load_shape(str(p))


def test_directory(tmp_path):
    msg = f"shape file {str(tmp_path)!r} is a folder, not a file"
    with pytest.raises(ir.ShapeFileError, match=_exact(msg)):
        ir.load_shape(tmp_path)


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0,
                    reason="root reads files whatever their permissions")
def test_no_permission(tmp_path):
    p = tmp_path / "secret.json"
    p.write_text(json.dumps(SQUARE))
    p.chmod(0)
    try:
        msg = f"cannot read shape file {str(p)!r}: [Errno 13] Permission denied: {str(p)!r}"
        with pytest.raises(ir.ShapeFileError, match=_exact(msg)):
            ir.Polygon.from_file(p)
    finally:
        p.chmod(0o600)


def test_binary_junk(tmp_path):
    p = tmp_path / "junk.json"
    p.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00junk")
    msg = f"cannot read shape file {str(p)!r}: not UTF-8 text (invalid start byte at byte 0)"
    with pytest.raises(ir.ShapeFileError, match=_exact(msg)):
        ir.Polygon.from_file(p)


@pytest.mark.parametrize("spec, kind", [(5, "int"), (None, "NoneType"), (3.5, "float")])
def test_bad_shape_spec(spec, kind):
    msg = f"a shape is a file path, 'builtin:NAME' or a Polygon, got {kind}"
    with pytest.raises(ir.InvalidInputError, match=_exact(msg)):
        ir.load_shape(spec)


def test_unknown_format():
    with pytest.raises(ir.ShapeFileError,
                       match=_exact("unknown shape format 'xml'; expected one of "
                                    "['csv', 'json', 'wkt']")):
        ir.Polygon.from_text("<x/>", fmt="xml")


@pytest.mark.parametrize("text, message", [
    ("{not json", "<text>: not valid JSON: Expecting property name enclosed in double quotes: "
                  "line 1 column 2 (char 1)"),
    ("", "<text>: not valid JSON: Expecting value: line 1 column 1 (char 0)"),
    ("[" * 100000, "<text>: not valid JSON: nested too deeply"),
    ('{"name": "x"}', "<text>: JSON object has no 'vertices' key"),
    ('"hello"', "<text>: 'vertices' must be a list of [x, y] number pairs"),
    ('{"vertices": [[0, 0], [1, 0], [true, 1]]}',
     "<text>: 'vertices' must be a list of [x, y] number pairs"),
    ('{"vertices": [[0, 0], [1, 0], ["1", 1]]}',
     "<text>: 'vertices' must be a list of [x, y] number pairs"),
    ('{"vertices": [[0, 0], [1, 0, 5], [0, 1]]}',
     "<text>: 'vertices' must be a list of [x, y] number pairs"),
    ('{"vertices": [[0, 0], [1, 0], [' + "9" * 400 + ", 1]]}",
     "<text>: a coordinate is too large for a float: int too large to convert to float"),
    # holes and several parts, as GeoJSON-like nested lists
    ('[[[0, 0], [9, 0], [9, 9], [0, 9]], [[1, 1], [2, 1], [2, 2]]]',
     "<text>: the JSON holds 2 rings (a polygon with holes); "
     "only one simple polygon without holes is supported"),
    ('{"type": "Polygon", "coordinates": [[[0, 0], [9, 0], [9, 9], [0, 0]], '
     '[[1, 1], [2, 1], [2, 2], [1, 1]]]}',
     "<text>: the JSON holds 2 rings (a polygon with holes); "
     "only one simple polygon without holes is supported"),
    ('{"type": "MultiPolygon", "coordinates": [[[[0, 0], [1, 0], [0, 1]]], '
     '[[[5, 5], [6, 5], [5, 6]]]]}',
     "<text>: the JSON holds 2 parts (multi-part geometry); "
     "only one simple polygon without holes is supported"),
    ('{"type": "Point", "coordinates": [1, 2]}',
     "<text>: expected a GeoJSON Polygon, got type 'Point'"),
])
def test_malformed_json(text, message):
    with pytest.raises(ir.ShapeFileError, match=_exact(message)):
        ir.Polygon.from_text(text, fmt="json")


def test_json_single_ring_nestings():
    ring = [[0, 0], [3, 0], [3, 1], [0, 2]]
    for data in ([ring], {"type": "Polygon", "coordinates": [ring + [ring[0]]]},
                 {"type": "MultiPolygon", "coordinates": [[ring]]}, {"vertices": ring}):
        assert ir.Polygon.from_text(json.dumps(data)).vertices.tolist() == ring


@pytest.mark.parametrize("text, message", [
    ("", "<text>: no 'x,y' rows found"),
    ("x,y\n", "<text>: no 'x,y' rows found"),
    ("0;0\n1;0\n0;1", "<text>: line 1: expected 'x,y', got '0;0'"),
    ("0,0\n1,0\n0,1,2", "<text>: line 3: expected 'x,y', got '0,1,2'"),
    ("0,0\n1,0\nabc,1", "<text>: line 3: not numbers: 'abc,1'"),
    ("0,0\n1,0\n" + "x" * 200000, "<text>: malformed CSV: field larger than field limit (131072)"),
])
def test_malformed_csv(text, message):
    with pytest.raises(ir.ShapeFileError, match=_exact(message)):
        ir.Polygon.from_text(text, fmt="csv")


def test_csv_nan_is_a_polygon_error():
    with pytest.raises(ir.InvalidPolygonError, match=_exact("vertex 2 is not finite: [nan, 1.0]")):
        ir.Polygon.from_text("0,0\n1,0\nnan,1", fmt="csv")


@pytest.mark.parametrize("text, message", [
    ("", "<text>: malformed WKT: ParseException: Expected word but encountered end of stream"),
    ("garbage", "<text>: malformed WKT: ParseException: Unknown type: 'GARBAGE'"),
    ("POINT (1 2)", "<text>: expected one POLYGON or LINEARRING, got Point"),
    # GEOS ends this message with a newline: the message stays on one line
    ("POLYGON ((0 0))", "<text>: malformed WKT: IllegalArgumentException: "
                        "point array must contain 0 or >1 elements"),
    ("POLYGON ((0 0, 9 0, 9 9, 0 9, 0 0), (1 1, 2 1, 2 2, 1 2, 1 1))",
     "<text>: the polygon has 1 hole(s); only simple polygons without holes are supported"),
    ("MULTIPOLYGON (((0 0, 1 0, 0 1, 0 0)), ((5 5, 6 5, 5 6, 5 5)))",
     "<text>: the WKT holds 2 parts (MultiPolygon); "
     "only one simple polygon without holes is supported"),
    ("POLYGON Z ((0 0 0, 1 0 0, 0 1 0, 0 0 0))",
     "<text>: coordinates must be 2-D (x y); the WKT has a Z value"),
])
def test_malformed_wkt(text, message):
    with pytest.raises(ir.ShapeFileError, match=_exact(message)):
        ir.Polygon.from_text(text, fmt="wkt")


def test_wkt_single_part_and_bad_rings():
    assert ir.Polygon.from_text("MULTIPOLYGON (((0 0, 1 0, 0 1, 0 0)))", fmt="wkt").n == 3
    assert ir.Polygon.from_text("LINESTRING (0 0, 1 0, 0 1)", fmt="wkt").n == 3
    with pytest.raises(ir.InvalidPolygonError, match=_exact(
            "the ring is not simple (it crosses or touches itself): Self-intersection[0.5 0.5]")):
        ir.Polygon.from_text("POLYGON ((0 0, 1 1, 1 0, 0 1, 0 0))", fmt="wkt")
    with pytest.raises(ir.InvalidPolygonError,
                       match=_exact("a polygon needs at least 3 distinct vertices, got 0")):
        ir.Polygon.from_text("POLYGON EMPTY", fmt="wkt")


def test_file_source_in_message(tmp_path):
    p = tmp_path / "shape.csv"
    p.write_text("0,0\n1,0\nx,y,z\n")
    with pytest.raises(ir.ShapeFileError, match=_exact(f"{p}: line 3: expected 'x,y', got 'x,y,z'")):
        ir.Polygon.from_file(p)


# ---------------------------------------------------------------- API misuse
@pytest.fixture(scope="module")
def rect_graph():
    return ir.switching_graph("builtin:rectangle", 10)


def test_plan_regrasp_needs_a_switching_graph(rect_graph):
    P = rect_graph.polygon
    with pytest.raises(ir.InvalidInputError, match="sg must be a SwitchingGraph, got Polygon "
                                                   r"\(build it with icr_regrasp.switching_graph"):
        ir.plan_regrasp(P, (1.0, 4.0), (1.2, 3.8))
    with pytest.raises(ir.InvalidInputError, match="sg must be a SwitchingGraph, got NoneType"):
        ir.plan_regrasp(None, (1.0, 4.0), (1.2, 3.8))


@pytest.mark.parametrize("start", ["14", (True, 4), (1, False), b"14", {"u": 1, "w": 4},
                                   np.array([[1.0, 4.0]]), (1.0, 4.0, 5.0), ("1", 4)])
def test_plan_regrasp_refuses_grasps_that_are_not_two_numbers(rect_graph, start):
    with pytest.raises(ir.InvalidInputError, match="start must be a pair of numbers"):
        ir.plan_regrasp(rect_graph, start, (1.2, 3.8))


def test_check_plan_needs_a_polygon():
    from icr_regrasp.check.checker import check_plan

    with pytest.raises(ir.InvalidInputError, match="polygon must be a Polygon"):
        check_plan(None, 10, {"format": "icr-regrasp-plan/1"})


@pytest.mark.parametrize("u, w", [("a", 1), (np.array([1.0, 2.0]), np.array([4.0, 4.5])),
                                  (True, 4.0), (None, 1)])
def test_node_at_takes_one_grasp(rect_graph, u, w):
    with pytest.raises(ir.InvalidInputError, match="node_at"):
        rect_graph.node_at(u, w)


def test_nodes_at_refuses_non_numbers(rect_graph):
    with pytest.raises(ir.InvalidInputError, match="nodes_at needs numbers"):
        rect_graph.nodes_at(["a"], [1.0])
    assert rect_graph.nodes_at(np.array([1.0, 1.0]), np.array([4.0, 4.5])).tolist() == [0, -1]


def test_work_estimate_is_exact_for_the_pre_filter():
    """The estimate counts exactly the pairs the build's 2α pre-filter keeps."""
    from icr_regrasp.grasp.construction import estimate_work

    for spec, deg in (("builtin:star-128", 20), ("builtin:gear-200", 10), ("builtin:blob-300", 15),
                      ("builtin:rectangle", 10)):
        P = ir.load_shape(spec)
        nrm = P.normals
        mask = -(nrm @ nrm.T) >= np.cos(2 * np.radians(deg)) - P.tolerance.angle_slack
        np.fill_diagonal(mask, False)
        assert estimate_work(P, deg)["pairs"] == int(mask.sum())


def test_check_work_refuses_early_with_what_to_change():
    from icr_regrasp.grasp.construction import check_work

    P = ir.load_shape("builtin:gear-2000")
    with pytest.raises(ir.TooLargeError, match=r"pass max_work=890000 or more \(CLI: --max-work\)"):
        check_work(P, 20)
    assert check_work(P, 20, None)["pairs"] == 890000


def test_bench_arguments_fail_fast():
    from icr_regrasp.experiments.bench import run_bench

    with pytest.raises(ir.InvalidInputError, match="repeat must be an integer >= 1"):
        run_bench(repeat=-1)
    with pytest.raises(ir.InvalidInputError, match="a bench size is an integer >= 3, got 0"):
        run_bench(sizes=[0])
    with pytest.raises(ir.TooLargeError, match="larger than 5000 edges"):
        run_bench(sizes=[10 ** 11])
    with pytest.raises(ir.TooLargeError, match="pass max_work="):
        run_bench(sizes=[2000], max_work=1000)
