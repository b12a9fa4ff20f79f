"""Text formats of a polygon's outline: JSON, CSV and WKT, parsed to vertices.

These parsers turn text into a list of ``[x, y]`` vertices (and a name when
the file has one); :class:`~icr_regrasp.geometry.polygon.Polygon` validates the ring.
SVG, folders, images and ``builtin:`` names are read by
:mod:`icr_regrasp.io.shapefiles`.
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

import numpy as np

from .errors import ShapeFileError, TooLargeError

__all__ = ["FORMATS", "MAX_FILE_BYTES", "format_of", "max_file_bytes", "parse_text", "read_text_file"]

FORMATS = ("json", "csv", "wkt")

MAX_FILE_BYTES = 64 * 2**20
"""Default size limit of an input file (shape, plan, sweep CSV): 64 MiB.

Override it with ``max_bytes=`` where a reader takes it, or for every reader
(and the command line) with the environment variable
``ICR_REGRASP_MAX_FILE_BYTES`` (a number of bytes; ``0`` means no limit).
"""

_MAX_BYTES_ENV = "ICR_REGRASP_MAX_FILE_BYTES"


def max_file_bytes(max_bytes=None):
    """The file size limit in force: ``max_bytes``, else the environment's, else the default.

    ``None`` is returned for no limit (``max_bytes=0`` or the variable set to ``0``).

    Examples
    --------
    >>> max_file_bytes(1000)
    1000
    """
    if max_bytes is None:
        text = os.environ.get(_MAX_BYTES_ENV, "").strip()
        if not text:
            return MAX_FILE_BYTES
        try:
            max_bytes = int(text)
        except ValueError:
            raise TooLargeError(f"{_MAX_BYTES_ENV} must be a number of bytes, "
                                f"got {text[:40]!r}") from None
    if isinstance(max_bytes, bool) or not isinstance(max_bytes, int) or max_bytes < 0:
        raise TooLargeError(f"max_bytes must be an integer >= 0, got {max_bytes!r}")
    return max_bytes or None


def read_text_file(path, what="file", *, max_bytes=None, error=ShapeFileError) -> str:
    """The UTF-8 text of a file, refused beyond the size limit (see :data:`MAX_FILE_BYTES`).

    Raises
    ------
    ShapeFileError (or ``error``)
        If the file is missing, unreadable or not UTF-8 text.
    TooLargeError
        If the file is larger than the limit.
    """
    limit = max_file_bytes(max_bytes)
    label = str(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read() if limit is None else fh.read(limit + 1)
    except FileNotFoundError as err:
        raise error(f"{what} not found: {label!r}") from err
    except IsADirectoryError as err:
        raise error(f"{what} {label!r} is a folder, not a file") from err
    except OSError as err:
        raise error(f"cannot read {what} {label!r}: {err.strerror or err}") from err
    if limit is not None and len(data) > limit:
        raise TooLargeError(f"{what} {label!r} is larger than the limit of {limit} bytes; set "
                            f"{_MAX_BYTES_ENV} to a larger number of bytes (0: no limit) to read it")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise error(f"cannot read {what} {label!r}: not UTF-8 text ({err.reason} at byte "
                    f"{err.start})") from err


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
    except ValueError as err:  # e.g. an integer with more digits than Python converts
        raise ShapeFileError(f"{source}: not valid JSON: {_one_line(err)[:200]}") from err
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


def _is_number(cell):
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _csv_rows(text, source):
    """The ``x,y`` rows; only a first line holding no number at all is a header."""
    rows = []
    first = True
    for k, row in enumerate(csv.reader(io.StringIO(text))):
        cells = [c.strip() for c in row if c.strip() != ""]
        if not cells or cells[0].startswith("#"):
            continue
        shown = _clip_text(",".join(row))
        if first and not any(_is_number(c) or any("0" <= ch <= "9" for ch in c) for c in cells):
            first = False  # a header line such as "x,y"
            continue
        first = False
        if len(cells) != 2:
            raise ShapeFileError(f"{source}: line {k + 1}: expected 'x,y', got {shown!r}")
        try:
            rows.append([float(cells[0]), float(cells[1])])
        except ValueError as err:
            raise ShapeFileError(f"{source}: line {k + 1}: not numbers: {shown!r}") from err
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


def _clip_text(text, limit=80):
    """``text`` cut to ``limit`` characters (an echoed input never floods a message)."""
    return text if len(text) <= limit else text[:limit] + "…"


def _one_line(err) -> str:
    """A library's error message on one line (GEOS ends its messages with a newline)."""
    return " ".join(str(err).split())
