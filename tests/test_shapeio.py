"""Folders of shape files, the SVG reader and silhouette images."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely

import icr_regrasp as ir
from icr_regrasp.core.formats import format_of
from icr_regrasp.io import images, svg
from icr_regrasp.io import shapefiles as shapeio

SQUARE_UP = [[0.0, 0.0], [2.0, 0.0], [2.0, -1.0], [0.0, -1.0]]  # y flipped, as given


def _svg(body):
    return f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">{body}</svg>'


def _same_ring(P, expected):
    """Same polygon as ``expected`` (any start, any orientation), up to rounding (shapely)."""
    a, b = shapely.Polygon(P.vertices), shapely.Polygon(expected)
    return a.symmetric_difference(b).area < 1e-9 * b.area and len(P.vertices) == len(expected)


# ------------------------------------------------------------------ SVG paths
@pytest.mark.parametrize("d", [
    "M 0 0 L 2 0 L 2 1 L 0 1 Z",
    "M0,0 H2 V1 H0 z",
    "m 0 0 l 2 0 l 0 1 l -2 0 z",
    "m0 0 h2 v1 h-2 z",
    "M0 0 2 0 2 1 0 1Z",           # implicit line-tos after M
    "m0 0 2 0 0 1 -2 0z",          # relative implicit line-tos
    "M 0 0 L 2 0 L 2 1 L 0 1 L 0 0 Z",  # explicit closing point
    "M-1e0 0 m1 0 l2e0,0 .0 1 -2-0",   # compact numbers, open subpath, relative m
])
def test_svg_line_commands(d):
    P = ir.read_svg(_svg(f'<path d="{d}"/>'))
    assert P.n == 4 and _same_ring(P, [[0, 0], [2, 0], [2, -1], [0, -1]])


def test_svg_polygon_polyline_rect_and_transforms():
    assert _same_ring(ir.read_svg(_svg('<polygon points="0,0 2,0 2,1 0,1"/>')), SQUARE_UP)
    assert _same_ring(ir.read_svg(_svg('<polyline points="0 0, 2 0, 2 1, 0 1"/>')), SQUARE_UP)
    assert _same_ring(ir.read_svg(_svg('<rect x="0" y="0" width="2" height="1"/>')), SQUARE_UP)
    P = ir.read_svg(_svg('<g transform="translate(10, 20)"><path transform="scale(3 2)" '
                         'd="M0 0 h2 v1 h-2 z"/></g>'))
    assert _same_ring(P, [[10, -20], [16, -20], [16, -22], [10, -22]])
    Q = ir.read_svg(_svg('<path transform="rotate(90)" d="M0 0 h2 v1 h-2 z"/>'))
    assert _same_ring(Q, [[0, 0], [0, -2], [-1, -2], [-1, 0]])
    M = ir.read_svg(_svg('<path transform="matrix(1 0 0 1 5 0)" d="M0 0 h2 v1 h-2 z"/>'))
    assert _same_ring(M, [[5, 0], [7, 0], [7, -1], [5, -1]])


def test_svg_cubic_circle_is_flattened_onto_the_circle():
    k = 0.5522847498 * 10  # the usual four-cubic circle of radius 10
    d = (f"M 10 0 C 10 {k} {k} 10 0 10 C {-k} 10 -10 {k} -10 0 "
         f"C -10 {-k} {-k} -10 0 -10 C {k} -10 10 {-k} 10 0 Z")
    P = ir.read_svg(_svg(f'<path d="{d}"/>'), curve_segments=12)
    assert P.n == 48
    r = np.hypot(*P.vertices.T)
    assert np.all(np.abs(r - 10) < 0.003)           # the cubic circle's known error is 0.027 %
    assert P.to_shapely().area == pytest.approx(np.pi * 100, rel=0.01)


def test_svg_quadratic_points_lie_on_the_parabola():
    rings = svg.svg_path_rings("M 0 0 Q 1 2 2 0 Z", curve_segments=10)
    x, y = rings[0].T
    assert len(x) == 11 and np.allclose(y, x * (2 - x))  # B(t) = (2t, 4t(1-t))


def test_svg_smooth_curves_reflect_the_control_point():
    s = svg.svg_path_rings("M0 0 C 0 1 1 1 1 0 S 2 -1 2 0 Z")
    c = svg.svg_path_rings("M0 0 C 0 1 1 1 1 0 C 1 -1 2 -1 2 0 Z")
    assert np.allclose(s[0], c[0])
    t = svg.svg_path_rings("M0 0 Q 1 1 2 0 T 4 0 Z")
    q = svg.svg_path_rings("M0 0 Q 1 1 2 0 Q 3 -1 4 0 Z")
    assert np.allclose(t[0], q[0])
    rel = svg.svg_path_rings("m0 0 c 0 1 1 1 1 0 s 1 -1 1 0 z")
    assert np.allclose(rel[0], s[0])


def test_svg_arcs():
    P = ir.read_svg(_svg('<path d="M 10 0 A 10 10 0 0 1 -10 0 A 10 10 0 0 1 10 0 Z"/>'),
                    curve_segments=32)
    assert np.allclose(np.hypot(*P.vertices.T), 10)
    assert P.to_shapely().area == pytest.approx(np.pi * 100, rel=0.01)
    # a half-disc: the large-arc/sweep flags choose which half
    up = svg.svg_path_rings("M -5 0 A 5 5 0 0 1 5 0 Z")[0]
    down = svg.svg_path_rings("M -5 0 A 5 5 0 0 0 5 0 Z")[0]
    assert up[:, 1].min() < -4.9 and down[:, 1].max() > 4.9
    # radii too small are scaled up (SVG rule): still a half circle of radius 5
    small = svg.svg_path_rings("M -5 0 a 1 1 0 0 1 10 0 z")[0]
    assert np.allclose(np.hypot(*small.T), 5)


@pytest.mark.parametrize("body, match", [
    ('<path d="M0 0 h1 v1 z"/><path d="M5 5 h1 v1 z"/>', "2 outlines"),
    ('<path d="M0 0 h9 v9 h-9 z M2 2 h1 v1 h-1 z"/>', "2 sub-paths"),
    ('<path d="M0 0 h1 v1 X z"/>', "unexpected character"),
    ('<path d="0 0 h1 v1 z"/>', "must start with a command"),
    ('<path d="M0 0 L 1"/>', "needs 2 numbers"),
    ('<circle r="4"/>', "no closed outline"),
    ('<defs><path d="M0 0 h1 v1 z"/></defs>', "no closed outline"),
    ('<path transform="spin(3)" d="M0 0 h1 v1 z"/>', "unknown SVG transform"),
])
def test_svg_refusals(body, match):
    with pytest.raises(ir.ShapeFileError, match=match):
        ir.read_svg(_svg(body))


def test_svg_id_chooses_and_bad_rings_are_refused(tmp_path):
    two = _svg('<path id="a" d="M0 0 h1 v1 z"/><path id="b" d="M5 5 h2 v2 h-2 z"/>')
    assert ir.read_svg(two, id="b").n == 4
    with pytest.raises(ir.ShapeFileError, match="no outline element with id 'c'"):
        ir.read_svg(two, id="c")
    with pytest.raises(ir.InvalidPolygonError, match="not simple"):
        ir.read_svg(_svg('<path d="M0 0 L1 1 L1 0 L0 1 Z"/>'))
    (tmp_path / "bad.svg").write_text("<svg><path d='M0 0'")
    with pytest.raises(ir.ShapeFileError, match="bad.svg: not valid SVG"):
        ir.read_svg(tmp_path / "bad.svg")
    with pytest.raises(ir.ShapeFileError, match="not found"):
        ir.read_svg(tmp_path / "missing.svg")


# ------------------------------------------------------------------ one format rule
@pytest.mark.parametrize("text, suffix, fmt", [
    ("0,0\n1,0\n0,1", ".csv", "csv"), ("0,0\n1,0\n0,1", ".TXT", "csv"),
    ("0,0\n1,0\n0,1", ".xy", "csv"), ("[[0, 0]]", ".Json", "json"),
    ("POLYGON ((0 0, 1 0, 0 1, 0 0))", ".wkt", "wkt"), ("0,0", ".svg", "svg"),
    ("<svg/>", ".csv", "csv"),                     # a known ending decides, whatever the content
    ("  <svg/>", "", "svg"), ("<svg/>", ".dat", "svg"),      # else the first characters do
    ('{"vertices": []}', "", "json"), ("[[0, 0]]", ".dat", "json"),
    ("linearring (0 0, 1 0, 0 1, 0 0)", "", "wkt"), ("MULTIPOLYGON (((0 0, 1 0, 0 1)))", "", "wkt"),
    ("0 0\n1 0", "", "csv"), ("", "", "csv"),
])
def test_shape_format_is_one_rule(text, suffix, fmt):
    assert shapeio.shape_format(text, suffix) == fmt
    if fmt != "svg":       # the library's JSON/CSV/WKT rule, with the SVG rule put first
        assert format_of(Path("shape" + suffix), text) == fmt


def test_files_are_read_in_the_format_the_rule_names(tmp_path):
    svg = _svg('<rect x="0" y="0" width="2" height="1"/>')
    for name in ("card", "card.dat", "card.SVG"):       # SVG content: no or an unknown ending
        (tmp_path / name).write_text(svg)
        for P in (ir.load_shape(tmp_path / name), shapeio.read_shape(tmp_path / name)):
            assert P.name == Path(name).stem and _same_ring(P, SQUARE_UP), name
    (tmp_path / "tri").write_text('{"vertices": [[0, 0], [3, 0], [0, 2]]}')
    assert ir.load_shape(tmp_path / "tri").vertices.tolist() == [[0, 0], [3, 0], [0, 2]]
    (tmp_path / "bad").write_text("<svg><path d='M0 0'")
    with pytest.raises(ir.ShapeFileError, match=r"bad: not valid SVG/XML"):
        ir.load_shape(tmp_path / "bad")
    (tmp_path / "svg.csv").write_text(svg)                 # the ending wins: not CSV rows
    with pytest.raises(ir.ShapeFileError, match=r"svg\.csv: line 1: expected 'x,y'"):
        ir.load_shape(tmp_path / "svg.csv")


# ------------------------------------------------------------------ folders
def test_load_folder_reads_every_format(tmp_path):
    v = [[0, 0], [3, 0], [3, 1], [0, 2]]
    (tmp_path / "a.json").write_text(json.dumps({"vertices": v, "name": "inner-name"}))
    (tmp_path / "b.csv").write_text("x,y\n" + "\n".join(f"{x},{y}" for x, y in v))
    (tmp_path / "c.wkt").write_text("POLYGON ((0 0, 3 0, 3 1, 0 2, 0 0))")
    (tmp_path / "d.svg").write_text(_svg('<polygon points="0,0 3,0 3,-1 0,-2"/>'))
    (tmp_path / "README.md").write_text("not a shape")
    (tmp_path / "sub").mkdir()
    polys = ir.load_folder(tmp_path)
    assert [P.name for P in polys] == ["a", "b", "c", "d"]  # named by file, sorted
    for P in polys:
        assert _same_ring(P, v)


def test_load_folder_errors(tmp_path):
    with pytest.raises(ir.ShapeFileError, match="no shape files"):
        ir.load_folder(tmp_path)
    with pytest.raises(ir.ShapeFileError, match="not a folder"):
        ir.load_folder(tmp_path / "nope")
    (tmp_path / "x.json").write_text("{oops")
    with pytest.raises(ir.ShapeFileError, match="x.json: not valid JSON"):
        ir.load_folder(tmp_path)


# ------------------------------------------------------------------ images
def _disk(h=120, w=140, cx=70.0, cy=60.0, rx=40.0, ry=40.0):
    yy, xx = np.mgrid[:h, :w]
    return ((xx - cx) / rx) ** 2 + ((yy - cy) / ry) ** 2 < 1


@pytest.mark.parametrize("n", [16, 64, 200])
def test_image_disk(n):
    P = ir.from_image(_disk(), n=n)
    g = P.to_shapely()
    assert P.n == n
    inscribed = 0.5 * n * 40 ** 2 * np.sin(2 * np.pi / n)  # area of the inscribed regular n-gon
    assert g.area == pytest.approx(inscribed, rel=0.02)
    assert g.centroid.x == pytest.approx(70, abs=0.2)
    assert g.centroid.y == pytest.approx(-60, abs=0.2)   # y is minus the row
    assert np.allclose(np.hypot(P.vertices[:, 0] - 70, P.vertices[:, 1] + 60), 40, atol=0.8)


def test_image_ellipse_and_pixel_size():
    P = ir.from_image(_disk(rx=50, ry=20), n=120, pixel_size=0.5)
    x0, y0, x1, y1 = P.to_shapely().bounds
    assert (x1 - x0) == pytest.approx(50, abs=1.0) and (y1 - y0) == pytest.approx(20, abs=1.0)


def test_image_file_dark_on_light_and_the_contour_fallback(tmp_path, monkeypatch):
    from PIL import Image

    img = np.where(_disk(), 0, 255).astype(np.uint8)  # black disk on white paper
    Image.fromarray(img).save(tmp_path / "disk.png")
    P = ir.from_image(tmp_path / "disk.png", n=64)
    assert P.name == "disk"
    ref = ir.from_image(_disk(), n=64)
    assert P.to_shapely().symmetric_difference(ref.to_shapely()).area < 1.0
    monkeypatch.setitem(sys.modules, "skimage", None)  # no scikit-image: contourpy is used
    fallback = ir.from_image(_disk(), n=64)
    assert fallback.to_shapely().symmetric_difference(ref.to_shapely()).area < 1.0


def test_image_takes_the_largest_region_and_ignores_holes():
    m = _disk() | _disk(cx=130, cy=110, rx=5, ry=5)
    m[55:65, 65:75] = False  # a hole
    P = ir.from_image(m, n=64)
    assert P.to_shapely().centroid.x == pytest.approx(70, abs=0.3)
    assert P.to_shapely().area > 0.95 * np.pi * 40 ** 2


def test_image_errors(tmp_path):
    with pytest.raises(ir.InvalidInputError, match="constant"):
        ir.from_image(np.ones((10, 10)))
    with pytest.raises(ir.InvalidInputError, match="2-D array"):
        ir.from_image(np.ones(10))
    with pytest.raises(ir.InvalidInputError, match="n must be"):
        ir.from_image(_disk(), n=2)
    with pytest.raises(ir.ShapeFileError, match="not found"):
        ir.from_image(tmp_path / "none.png")
    (tmp_path / "junk.png").write_bytes(b"not an image")
    with pytest.raises(ir.ShapeFileError, match="cannot read image"):
        ir.from_image(tmp_path / "junk.png")


def test_resample_ring_is_even_in_arc_length():
    pts = images.resample_ring([[0, 0], [4, 0], [4, 2], [0, 2], [0, 0]], 12)
    assert np.allclose(np.hypot(*np.diff(np.vstack([pts, pts[:1]]), axis=0).T), 1.0)


# ------------------------------------------------ hardening
def test_csv_header_only_without_numbers():
    from icr_regrasp import Polygon, ShapeFileError

    assert Polygon.from_text("x,y\n0,0\n1,0\n0,1\n", fmt="csv").n == 3
    with pytest.raises(ShapeFileError, match=r"line 1: not numbers: '0,O'"):
        Polygon.from_text("0,O\n1,0\n1,1\n0,1\n", fmt="csv")
    with pytest.raises(ShapeFileError, match=r"line 2: not numbers: 'x,y'"):
        Polygon.from_text("0,0\nx,y\n1,0\n0,1\n", fmt="csv")


def test_svg_nesting_of_any_depth():
    from icr_regrasp.io.svg import read_svg

    svg = "<svg>" + '<g transform="translate(1 0)">' * 5000 + '<rect width="2" height="1"/>' \
        + "</g>" * 5000 + "</svg>"
    P = read_svg(svg)
    assert P.n == 4 and P.vertices[:, 0].min() == 5000.0


def test_builtin_digits_are_ascii_and_sizes_are_checked_before_generation():
    from icr_regrasp import InvalidInputError, TooLargeError, load_shape

    for name in ("star-³", "star-٣", "star-3.0", "star-+3"):
        with pytest.raises(InvalidInputError, match="unknown built-in shape"):
            load_shape(f"builtin:{name}")
    with pytest.raises(TooLargeError, match="has 100000000000 edges, more than max_edges=5000"):
        load_shape("builtin:gear-100000000000", max_edges=5000)


def test_file_size_limit(tmp_path):
    from icr_regrasp import Polygon, TooLargeError

    p = tmp_path / "sq.csv"
    p.write_text("0,0\n1,0\n1,1\n0,1\n")
    with pytest.raises(TooLargeError, match="larger than the limit of 8 bytes"):
        Polygon.from_file(p, max_bytes=8)
    assert Polygon.from_file(p, max_bytes=0).n == 4     # 0: no limit
