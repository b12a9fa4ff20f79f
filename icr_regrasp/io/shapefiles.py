"""Shape files: a shape spec, file or folder read as a polygon, by one format rule.

* :func:`load_shape` takes a shape spec (``builtin:NAME`` or a file path);
* :func:`shape_format` names a shape file's format (by its name's ending, else its content);
* :func:`load_folder` reads every JSON, CSV, WKT and SVG file of a folder
  (SVG by :func:`icr_regrasp.io.svg.read_svg`; images are traced with
  :func:`icr_regrasp.io.images.from_image`).
"""

from __future__ import annotations

import os
from pathlib import Path

from ..core.errors import InvalidInputError, ShapeFileError
from ..core.formats import FORMATS, format_of, read_text_file
from ..core.tolerance import DEFAULT_TOLERANCE
from ..geometry.polygon import Polygon
from ..geometry.shapes import builtin
from .svg import svg_polygon

__all__ = ["SHAPE_FORMATS", "SHAPE_SUFFIXES", "load_shape", "shape_format", "shape_files",
           "read_shape", "load_folder"]

SHAPE_FORMATS = (*FORMATS, "svg")
"""The formats of a shape file's content: ``json``, ``csv``, ``wkt`` and ``svg``."""

SHAPE_SUFFIXES = (".json", ".csv", ".txt", ".xy", ".wkt", ".svg")
"""File name endings that :func:`load_folder` reads (other files are ignored)."""


def load_shape(spec, *, tolerance=DEFAULT_TOLERANCE, max_edges=None) -> Polygon:
    """Load a shape given as a file path, ``builtin:NAME`` or a :class:`Polygon`.

    A file is read by :func:`read_shape` (its format by :func:`shape_format`).
    ``max_edges`` refuses a ``builtin:FAMILY-N`` with more edges before it is
    generated (files are refused above 64 MiB, see
    :data:`~icr_regrasp.core.formats.MAX_FILE_BYTES`).

    Examples
    --------
    >>> load_shape("builtin:star-128").n
    128
    """
    if isinstance(spec, Polygon):
        return spec
    try:
        s = os.fsdecode(spec)
    except TypeError as err:
        raise InvalidInputError(
            f"a shape is a file path, 'builtin:NAME' or a Polygon, got {type(spec).__name__}") from err
    if s.startswith("builtin:"):
        return builtin(s[len("builtin:"):], tolerance=tolerance, max_edges=max_edges)
    return read_shape(s, tolerance=tolerance)


def shape_format(text, suffix="") -> str:
    r"""The format (``json``, ``csv``, ``wkt`` or ``svg``) of a shape file's content.

    The one rule of every reader (:func:`read_shape`, :func:`load_shape`, the explorer's
    uploads): a known name ending ``suffix`` (one of :data:`SHAPE_SUFFIXES`, any case, with
    its dot) decides; else the first characters do: ``<`` is SVG, the rest is as
    :func:`~icr_regrasp.core.formats.format_of` says (``{`` or ``[`` JSON, a WKT keyword,
    anything else CSV).

    Examples
    --------
    >>> shape_format("0,0\n1,0", ".TXT"), shape_format("<svg/>", ".csv"), shape_format(" <svg/>")
    ('csv', 'csv', 'svg')
    """
    ext = suffix.lower()
    known = ext in SHAPE_SUFFIXES
    if ext == ".svg" or (not known and text.lstrip().startswith("<")):
        return "svg"
    return format_of(Path("shape" + ext if known else "shape"), text)


# ---------------------------------------------------------------- folders
def shape_files(path) -> list[Path]:
    """The shape files of a folder (by :data:`SHAPE_SUFFIXES`), sorted by name.

    Raises
    ------
    ShapeFileError
        If ``path`` is not a folder.
    """
    folder = Path(os.fspath(path))
    if not folder.is_dir():
        raise ShapeFileError(f"not a folder: {str(folder)!r}")
    return sorted(p for p in folder.iterdir()
                  if p.is_file() and p.suffix.lower() in SHAPE_SUFFIXES)


def read_shape(path, *, name=None, tolerance=DEFAULT_TOLERANCE) -> Polygon:
    """Read one shape file in the format :func:`shape_format` names.

    SVG as :func:`read_svg` reads it, JSON, CSV and WKT as :meth:`Polygon.from_file`
    does (with its errors); the polygon is named ``name``, else as the file names it,
    else after the file.
    """
    p = Path(os.fspath(path))
    text = read_text_file(p, "shape file")
    fmt = shape_format(text, p.suffix)
    if fmt == "svg":
        return svg_polygon(text, str(p), name=name, tolerance=tolerance)
    return Polygon.from_text(text, fmt=fmt, name=name or p.stem, tolerance=tolerance, source=str(p))


def load_folder(path, *, tolerance=DEFAULT_TOLERANCE) -> list[Polygon]:
    """Every shape in a folder (JSON, CSV, WKT, SVG), sorted by file name.

    Each polygon is named after its file (without the suffix), even when the
    file holds a name of its own, so the names are unique within the folder.

    Raises
    ------
    ShapeFileError
        If the folder does not exist, holds no shape file, or a file is
        malformed (the message names the file).
    InvalidPolygonError
        If a file holds a ring that is not a simple polygon.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "tri.wkt").write_text("POLYGON ((0 0, 1 0, 0 1, 0 0))")
    >>> _ = (d / "sq.svg").write_text('<svg><path d="M0 0 h1 v1 h-1 z"/></svg>')
    >>> [(P.name, P.n) for P in load_folder(d)]
    [('sq', 4), ('tri', 3)]
    """
    files = shape_files(path)
    if not files:
        raise ShapeFileError(f"no shape files ({', '.join(SHAPE_SUFFIXES)}) in {str(path)!r}")
    out = []
    for f in files:
        P = read_shape(f, name=f.stem, tolerance=tolerance)
        out.append(P if P.name == f.stem else Polygon(P.vertices, name=f.stem, tolerance=tolerance))
    return out
