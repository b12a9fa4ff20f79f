"""Text formats of a polygon's outline: JSON, CSV and WKT, parsed to vertices.

These parsers turn text into a list of ``[x, y]`` vertices (and a name when
the file has one); :class:`~icr_regrasp.polygon.Polygon` validates the ring.
SVG, folders, images and ``builtin:`` names are read by
:mod:`icr_regrasp.shapeio`.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from .errors import ShapeFileError

__all__ = ["FORMATS", "format_of", "parse_text"]

FORMATS = ("json", "csv", "wkt")


def parse_text(text, fmt, source="<text>"):
    r"""Vertices and name (or ``None``) from the text of a JSON, CSV or WKT file.

    Raises
    ------
    ShapeFileError
        If ``fmt`` is unknown or the text is malformed (the message names ``source``).

    Examples
    --------
    >>> parse_text("0,0\n1,0\n0,1", "csv")
    ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], None)
    """
    parsers = {"json": _parse_json, "csv": _parse_csv, "wkt": _parse_wkt}
    if fmt not in parsers:
        raise ShapeFileError(f"unknown shape format {fmt!r}; expected one of {sorted(parsers)}")
    return parsers[fmt](text, source)


def format_of(p: Path, text: str) -> str:
    """The format of a shape file, from its name ending or else its first characters."""
    ext = p.suffix.lower()
    if ext == ".json":
        return "json"
    if ext in (".csv", ".txt", ".xy"):
        return "csv"
    if ext == ".wkt":
        return "wkt"
    head = text.lstrip()[:20].upper()
    if head.startswith(("{", "[")):
        return "json"
    if head.startswith(("POLYGON", "LINEARRING", "MULTIPOLYGON", "LINESTRING")):
        return "wkt"
    return "csv"


def _parse_json(text, source):
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ShapeFileError(f"{source}: not valid JSON: {_one_line(err)}") from err
    except RecursionError as err:
        raise ShapeFileError(f"{source}: not valid JSON: nested too deeply") from err
    name = None
    if isinstance(data, dict):
        name = data.get("name") if isinstance(data.get("name"), str) else None
        if "vertices" in data:
            data = data["vertices"]
        elif "coordinates" in data:  # GeoJSON-like {"type": "Polygon", "coordinates": [ring]}
            kind = data.get("type")
            if kind not in ("Polygon", "LineString", "LinearRing", "MultiPolygon"):
                raise ShapeFileError(f"{source}: expected a GeoJSON Polygon, got type {kind!r}")
            data = data["coordinates"]
        else:
            raise ShapeFileError(f"{source}: JSON object has no 'vertices' key")
    data = _single_ring(data, source)
    if not isinstance(data, list) or not all(
            isinstance(p, (list, tuple)) and len(p) == 2
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in p)
            for p in data):
        raise ShapeFileError(f"{source}: 'vertices' must be a list of [x, y] number pairs")
    try:
        return [[float(x), float(y)] for x, y in data], name
    except OverflowError as err:
        raise ShapeFileError(f"{source}: a coordinate is too large for a float: {err}") from err


def _depth(x):
    """Nesting depth of the first element chain of a JSON value (a pair is 1)."""
    d = 0
    while isinstance(x, list) and x:
        d, x = d + 1, x[0]
    return d


def _single_ring(data, source):
    """Unwrap ``[ring]`` / ``[[ring]]`` (GeoJSON nesting); refuse holes and several parts."""
    for level, what in ((3, "rings"), (4, "parts")):
        if _depth(data) == level:
            if len(data) != 1:
                detail = ("a polygon with holes" if what == "rings" else "multi-part geometry")
                raise ShapeFileError(
                    f"{source}: the JSON holds {len(data)} {what} ({detail}); "
                    "only one simple polygon without holes is supported")
            data = data[0]
            if what == "parts":
                return _single_ring(data, source)
    return data


def _parse_csv(text, source):
    try:
        return _csv_rows(text, source), None
    except csv.Error as err:
        raise ShapeFileError(f"{source}: malformed CSV: {_one_line(err)}") from err


def _csv_rows(text, source):
    rows = []
    for k, row in enumerate(csv.reader(io.StringIO(text))):
        cells = [c.strip() for c in row if c.strip() != ""]
        if not cells or cells[0].startswith("#"):
            continue
        if len(cells) != 2:
            raise ShapeFileError(f"{source}: line {k + 1}: expected 'x,y', got {','.join(row)!r}")
        try:
            rows.append([float(cells[0]), float(cells[1])])
        except ValueError as err:
            if not rows:  # a header line
                continue
            raise ShapeFileError(f"{source}: line {k + 1}: not numbers: {','.join(row)!r}") from err
    if not rows:
        raise ShapeFileError(f"{source}: no 'x,y' rows found")
    return rows


def _parse_wkt(text, source):
    import shapely  # imported here: shapely's first import costs ~0.1 s
    from shapely.errors import ShapelyError

    try:
        with np.errstate(invalid="ignore"):
            g = shapely.from_wkt(text.strip())
    except (ShapelyError, ValueError) as err:
        raise ShapeFileError(f"{source}: malformed WKT: {_one_line(err)}") from err
    if g is None:
        raise ShapeFileError(f"{source}: malformed WKT: no geometry")
    if g.geom_type in ("MultiPolygon", "GeometryCollection", "MultiLineString"):
        parts = len(g.geoms)
        if parts != 1:
            raise ShapeFileError(f"{source}: the WKT holds {parts} parts ({g.geom_type}); "
                                 "only one simple polygon without holes is supported")
        g = g.geoms[0]
    if g.geom_type == "Polygon":
        if len(g.interiors):
            raise ShapeFileError(f"{source}: the polygon has {len(g.interiors)} hole(s); "
                                 "only simple polygons without holes are supported")
        coords = np.asarray(g.exterior.coords)
    elif g.geom_type in ("LinearRing", "LineString"):
        coords = np.asarray(g.coords)
    else:
        raise ShapeFileError(f"{source}: expected one POLYGON or LINEARRING, got {g.geom_type}")
    if g.has_z:
        raise ShapeFileError(f"{source}: coordinates must be 2-D (x y); the WKT has a Z value")
    return coords, None


def _one_line(err) -> str:
    """A library's error message on one line (GEOS ends its messages with a newline)."""
    return " ".join(str(err).split())
