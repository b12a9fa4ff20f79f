"""Fuzzing the shape readers (hypothesis): any input gives a Polygon, a ShapeFileError or
an InvalidPolygonError, never another exception."""

import json

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import icr_regrasp as ir

FUZZ = settings(max_examples=150, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])
ALLOWED = (ir.ShapeFileError, ir.InvalidPolygonError)


def _parse(text, fmt):
    try:
        P = ir.Polygon.from_text(text, fmt=fmt)
    except ALLOWED as err:
        assert str(err) and "\n" not in str(err)   # a one-line message, always
        return None
    assert isinstance(P, ir.Polygon) and P.n >= 3
    assert np.all(np.isfinite(P.vertices))
    return P


# --------------------------------------------------------- raw text / bytes
@FUZZ
@given(text=st.text(max_size=300), fmt=st.sampled_from(["json", "csv", "wkt"]))
def test_random_text(text, fmt):
    _parse(text, fmt)


@FUZZ
@given(raw=st.binary(max_size=300), fmt=st.sampled_from(["json", "csv", "wkt"]))
def test_random_bytes_decoded(raw, fmt):
    _parse(raw.decode("latin-1"), fmt)


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(raw=st.binary(max_size=200), suffix=st.sampled_from([".json", ".csv", ".wkt", ".txt", ""]))
def test_random_files(tmp_path_factory, raw, suffix):
    p = tmp_path_factory.mktemp("fuzz") / f"shape{suffix}"
    p.write_bytes(raw)
    try:
        ir.load_shape(p)
    except ALLOWED:
        pass


# ----------------------------------------------- structured, near-valid input
numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**400, 10**400),
                    st.booleans(), st.none(), st.text(max_size=3))
pairs = st.lists(numbers, min_size=0, max_size=3)
json_values = st.recursive(
    st.one_of(numbers, pairs),
    lambda inner: st.one_of(st.lists(inner, max_size=6),
                            st.dictionaries(st.sampled_from(["vertices", "name", "type",
                                                             "coordinates", "x"]), inner,
                                            max_size=3)),
    max_leaves=40)


@FUZZ
@given(value=json_values)
def test_json_structures(value):
    try:
        text = json.dumps(value)
    except (ValueError, OverflowError):
        return
    _parse(text, "json")


@FUZZ
@given(ring=st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)), min_size=0,
                     max_size=12),
       wrap=st.sampled_from(["vertices", "bare", "geojson", "nested", "multi"]))
def test_json_rings(ring, wrap):
    ring = [list(p) for p in ring]
    value = {"vertices": {"vertices": ring}, "bare": ring,
             "geojson": {"type": "Polygon", "coordinates": [ring]},
             "nested": [ring, ring], "multi": {"type": "MultiPolygon", "coordinates": [[ring]]}}[wrap]
    _parse(json.dumps(value), "json")


@FUZZ
@given(rows=st.lists(st.lists(st.one_of(st.floats(allow_nan=True).map(repr), st.text(max_size=4)),
                              min_size=0, max_size=3), max_size=12),
       sep=st.sampled_from([",", ";", "\t", ", "]))
def test_csv_rows(rows, sep):
    _parse("\n".join(sep.join(r) for r in rows), "csv")


coord = st.one_of(st.floats(-1e3, 1e3, allow_nan=False).map(lambda x: f"{x:.6g}"),
                  st.sampled_from(["nan", "inf", "-inf", "1e999", "x", ""]))


@FUZZ
@given(points=st.lists(st.tuples(coord, coord), min_size=0, max_size=10),
       head=st.sampled_from(["POLYGON ((", "LINESTRING (", "LINEARRING (", "MULTIPOLYGON (((",
                             "POLYGON Z ((", "POINT (", "GEOMETRYCOLLECTION (POLYGON ((", "POLYGON (("]),
       close=st.booleans(), tail=st.sampled_from(["))", ")", ")))", "", "), (0 0, 1 0, 0 1, 0 0))"]))
def test_wkt_like(points, head, close, tail):
    body = [f"{x} {y}" for x, y in points]
    if close and body:
        body.append(body[0])
    _parse(head + ", ".join(body) + tail, "wkt")
