"""More ways to get a polygon: a folder of shape files, SVG, a silhouette image.

* :func:`shape_format` names a shape file's format (by its name's ending, else its content);
* :func:`load_folder` reads every JSON, CSV, WKT and SVG file of a folder;
* :func:`read_svg` takes the one closed outline of an SVG file: a ``<path>``
  (``M L H V Z`` absolute and relative, with ``C S Q T A`` curves flattened
  to line segments), a ``<polygon>``, a ``<polyline>`` or a ``<rect>``, with
  the ``transform`` attributes of the element and its ancestors applied;
* :func:`from_image` traces the outline of a binary silhouette image and
  resamples it to ``n`` edges of equal arc length.

SVG and image coordinates have y pointing down; both readers flip y
(``y -> -y``) so that the polygon looks like the picture.  The standard
library parses the XML; the SVG path grammar, its curves and arcs are
written by hand (no maintained pip package that is installed here flattens
SVG paths).  Contours come from scikit-image when it is installed (the
optional extra ``image``) and otherwise from contourpy, the marching-squares
library that matplotlib ships with.
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..core.errors import InvalidInputError, InvalidPolygonError, ShapeFileError
from ..core.formats import FORMATS, format_of, read_text_file
from ..core.tolerance import DEFAULT_TOLERANCE
from ..geometry.polygon import Polygon
from ..geometry.shapes import builtin

__all__ = ["SHAPE_FORMATS", "SHAPE_SUFFIXES", "load_shape", "shape_format", "shape_files",
           "read_shape", "load_folder", "read_svg", "svg_path_rings", "from_image", "resample_ring"]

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
        return _svg_polygon(text, str(p), name=name, tolerance=tolerance)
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


# ---------------------------------------------------------------- SVG
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_TOKEN = re.compile(rf"([MmLlHhVvZzCcSsQqTtAa])|({_NUMBER})|([\s,]+)|(.)")
_ARGS = {"M": 2, "L": 2, "H": 1, "V": 1, "Z": 0, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7}
_SKIP = {"defs", "clipPath", "mask", "symbol", "marker", "pattern", "title", "desc", "metadata"}


def svg_path_rings(d: str, *, curve_segments=16, source="<path>") -> list[np.ndarray]:
    """The subpaths of an SVG path ``d`` string as point arrays, curves flattened.

    Each ``M``/``m`` starts a subpath; ``Z``/``z`` closes it.  Cubic and
    quadratic Béziers (``C S Q T``) and elliptical arcs (``A``) are replaced
    by ``curve_segments`` chords each (uniform in the curve parameter).
    Coordinates are as in the file (y down).

    Raises
    ------
    ShapeFileError
        On a malformed path (unknown character, missing numbers).

    Examples
    --------
    >>> [r.tolist() for r in svg_path_rings("M 0 0 L 2 0 V 1 h -2 z m 5 5 l 1 0 0 1 z")]
    [[[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]], [[5.0, 5.0], [6.0, 5.0], [6.0, 6.0]]]
    >>> len(svg_path_rings("M0 0 Q 1 1 2 0 Z", curve_segments=4)[0])
    5
    """
    segs = int(curve_segments)
    if segs < 1:
        raise InvalidInputError(f"curve_segments must be >= 1, got {curve_segments!r}")
    tokens = _path_tokens(d, source)
    pen = _Pen(segs)
    k, cmd = 0, None
    while k < len(tokens):
        if isinstance(tokens[k], str):
            cmd = tokens[k]
            k += 1
        elif cmd is None:
            raise ShapeFileError(f"{source}: path data must start with a command (M), got a number")
        nargs = _ARGS[cmd.upper()]
        if cmd.upper() == "Z":
            pen.close_path()
            cmd = None
            continue
        args = tokens[k:k + nargs]
        if len(args) < nargs or any(isinstance(a, str) for a in args):
            raise ShapeFileError(f"{source}: command {cmd!r} needs {nargs} numbers")
        k += nargs
        cmd = pen.draw(cmd, args)
    pen.close()
    return pen.rings


def _path_tokens(d, source):
    """The commands (letters) and numbers (floats) of an SVG path ``d`` string."""
    tokens = []
    for m in _TOKEN.finditer(d or ""):
        cmd, num, _space, other = m.groups()
        if other is not None:
            raise ShapeFileError(f"{source}: unexpected character {other!r} in path data")
        if cmd:
            tokens.append(cmd)
        elif num:
            tokens.append(float(num))
    return tokens


class _Pen:
    """Draws an SVG path command by command: the rings so far, the ring being drawn, the
    current point, the subpath's start and the last command's control point.
    """

    def __init__(self, segs):
        self.segs = segs
        self.rings, self.ring = [], []
        self.cur = np.zeros(2)
        self.start = np.zeros(2)
        self.prev_ctrl, self.prev_cmd = None, ""

    def close(self):
        """End the ring being drawn (kept if it has two points or more)."""
        if len(self.ring) > 1:
            self.rings.append(np.array(self.ring, dtype=float))
        self.ring = []

    def close_path(self):
        """``Z``: end the ring; the current point goes back to the subpath's start."""
        self.close()
        self.cur = self.start.copy()
        self.prev_ctrl, self.prev_cmd = None, "Z"

    def draw(self, cmd, args):
        """Draw one command (not ``Z``) with its numbers; returns the command that further
        numbers repeat (a move-to's are line-tos).
        """
        up, rel = cmd.upper(), cmd.islower()
        base = self.cur if rel else np.zeros(2)
        ctrl = None
        if up != "M" and not self.ring:  # drawing right after Z continues from the subpath start
            self.ring = [self.cur.copy()]
        if up == "M":
            self.close()
            self.cur = base + args
            self.start = self.cur.copy()
            self.ring = [self.cur.copy()]
            cmd = "l" if rel else "L"  # further pairs are implicit line-tos
        elif up in ("L", "H", "V", "T"):
            ctrl = self._line(up, rel, args, base)
        elif up in ("C", "S", "Q"):
            ctrl = self._curve(up, args, base)
        else:  # A
            rx, ry, phi, large, sweep = args[:5]
            end = base + args[5:7]
            self.ring.extend(_arc(self.cur, end, rx, ry, phi, large, sweep, self.segs))
            self.cur = end
        self.prev_ctrl, self.prev_cmd = ctrl, up
        return cmd

    def _line(self, up, rel, args, base):
        """``L H V`` (a point) and ``T`` (a quadratic with the reflected control point)."""
        cur, ctrl = self.cur, None
        if up == "H":
            cur = np.array([args[0] + (cur[0] if rel else 0.0), cur[1]])
        elif up == "V":
            cur = np.array([cur[0], args[0] + (cur[1] if rel else 0.0)])
        elif up == "L":
            cur = base + args
        else:  # T: quadratic with the reflected control point
            q = 2 * cur - self.prev_ctrl if self.prev_cmd in ("Q", "T") else cur.copy()
            end = base + args
            self.ring.extend(_bezier([cur, q, end], self.segs))
            cur, ctrl = end, q
        if up != "T":
            self.ring.append(cur.copy())
        self.cur = cur
        return ctrl

    def _curve(self, up, args, base):
        """``C S Q``: a cubic or quadratic Bézier, flattened."""
        cur = self.cur
        a = np.asarray(args, dtype=float).reshape(-1, 2) + base
        if up == "S":
            c1 = 2 * cur - self.prev_ctrl if self.prev_cmd in ("C", "S") else cur.copy()
            pts = [cur, c1, a[0], a[1]]
        else:
            pts = [cur, *a]
        self.ring.extend(_bezier(pts, self.segs))
        self.cur = pts[-1]
        return pts[-2]


def read_svg(source, *, id=None, name=None, curve_segments=16,
             tolerance=DEFAULT_TOLERANCE) -> Polygon:
    """The one closed outline of an SVG file (or SVG text) as a :class:`Polygon`.

    Parameters
    ----------
    source : path or str
        An ``.svg`` file, or SVG text (a string starting with ``<``).
    id : str, optional
        Take the element with this ``id`` (needed when the file has several).
    name : str, optional
        The polygon's name (default: the file name without suffix, or the id).
    curve_segments : int, default 16
        Chords per curve segment (Bézier or arc).

    Raises
    ------
    ShapeFileError
        If the file is unreadable, not SVG, has no outline, several outlines
        (and no ``id``), or an outline with several sub-paths (holes).
    InvalidPolygonError
        If the outline is not a simple polygon.

    Examples
    --------
    >>> svg = '<svg><path d="M 10 10 l 20 0 l 0 10 l -20 0 Z"/></svg>'
    >>> read_svg(svg).vertices.tolist()     # y flipped: the picture's up is +y
    [[10.0, -10.0], [10.0, -20.0], [30.0, -20.0], [30.0, -10.0]]
    >>> read_svg('<svg><polygon points="0,0 4,0 0,3"/></svg>').perimeter
    12.0
    """
    text, label = _svg_text(source)
    return _svg_polygon(text, label, id=id, name=name, curve_segments=curve_segments, tolerance=tolerance)


def _svg_polygon(text, label, *, id=None, name=None, curve_segments=16,
                 tolerance=DEFAULT_TOLERANCE) -> Polygon:
    """:func:`read_svg` on SVG text; ``label`` names it in messages (a path, or ``<svg text>``)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        raise ShapeFileError(f"{label}: not valid SVG/XML: {err}") from err
    found = []  # (element id, rings)
    _walk(root, np.eye(3), found, id, int(curve_segments), label)
    if id is not None:
        found = [f for f in found if f[0] == id]
        if not found:
            raise ShapeFileError(f"{label}: no outline element with id {id!r}")
    found = [f for f in found if f[1]]
    if not found:
        raise ShapeFileError(f"{label}: no closed outline (<path>, <polygon>, <polyline>, <rect>) found")
    if len(found) > 1:
        ids = [f[0] for f in found]
        raise ShapeFileError(f"{label}: the SVG holds {len(found)} outlines (ids {ids}); "
                             "pass id= to choose one")
    elem_id, rings = found[0]
    if len(rings) > 1:
        raise ShapeFileError(f"{label}: the outline has {len(rings)} sub-paths (holes or several "
                             "parts); only one simple polygon without holes is supported")
    ring = rings[0] * np.array([1.0, -1.0])
    ring = _drop_repeats(ring, tolerance)
    default = Path(label).stem if label != "<svg text>" else (elem_id or "svg")
    return Polygon(ring, name=name or default, tolerance=tolerance)


def _svg_text(source):
    if isinstance(source, str) and source.lstrip().startswith("<"):
        return source, "<svg text>"
    p = Path(os.fspath(source))
    return read_text_file(p, "shape file"), str(p)


def _walk(root, matrix, found, want_id, segs, label):
    """Visit the elements in document order (an explicit stack: any nesting depth)."""
    stack = [(root, matrix)]
    while stack:
        elem, m = stack.pop()
        m = _visit(elem, m, found, segs, label)
        if m is not None:
            stack.extend((child, m) for child in reversed(list(elem)))


def _visit(elem, matrix, found, segs, label):
    """Record the outline of one element; its children's matrix, or ``None`` to skip them."""
    if not isinstance(elem.tag, str):  # comments, processing instructions
        return None
    tag = elem.tag.rsplit("}", 1)[-1]
    if tag in _SKIP:
        return None
    matrix = matrix @ _transform(elem.get("transform", ""), label)
    rings = None
    try:
        if tag == "path":
            rings = svg_path_rings(elem.get("d", ""), curve_segments=segs, source=label)
        elif tag in ("polygon", "polyline"):
            nums = [float(x) for x in re.findall(_NUMBER, elem.get("points", ""))]
            if len(nums) % 2:
                raise ShapeFileError(f"{label}: <{tag}> points must be x,y pairs")
            rings = [np.array(nums, dtype=float).reshape(-1, 2)] if nums else []
        elif tag == "rect":
            x, y, w, h = (_length(elem.get(k, "0"), label) for k in ("x", "y", "width", "height"))
            rings = [np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]])] if w > 0 and h > 0 else []
    except ValueError as err:
        raise ShapeFileError(f"{label}: malformed <{tag}>: {err}") from err
    if rings is not None:
        with np.errstate(over="ignore", invalid="ignore"):  # non-finite values: Polygon refuses
            rings = [r @ matrix[:2, :2].T + matrix[:2, 2] for r in rings if len(r) >= 3]
        found.append((elem.get("id"), rings))
    return matrix


def _length(text, label):
    m = re.fullmatch(rf"\s*({_NUMBER})\s*(px)?\s*", text)
    if not m:
        raise ShapeFileError(f"{label}: unsupported length {text!r} (use plain numbers)")
    return float(m.group(1))


def _transform(text, label) -> np.ndarray:
    """The 3x3 matrix of an SVG ``transform`` list (matrix, translate, scale, rotate, skewX/Y)."""
    out = np.eye(3)
    for fn, body in re.findall(r"([A-Za-z]+)\s*\(([^)]*)\)", text or ""):
        a = [float(x) for x in re.findall(_NUMBER, body)]
        try:
            if fn == "matrix":
                m = np.array([[a[0], a[2], a[4]], [a[1], a[3], a[5]], [0, 0, 1]])
            elif fn == "translate":
                m = np.array([[1, 0, a[0]], [0, 1, a[1] if len(a) > 1 else 0.0], [0, 0, 1]])
            elif fn == "scale":
                sy = a[1] if len(a) > 1 else a[0]
                m = np.diag([a[0], sy, 1.0])
            elif fn == "rotate":
                t = np.radians(a[0])
                c, s = np.cos(t), np.sin(t)
                m = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
                if len(a) == 3:
                    sh = np.array([[1, 0, a[1]], [0, 1, a[2]], [0, 0, 1]])
                    m = sh @ m @ np.linalg.inv(sh)
            elif fn == "skewX":
                m = np.array([[1, np.tan(np.radians(a[0])), 0], [0, 1, 0], [0, 0, 1]])
            elif fn == "skewY":
                m = np.array([[1, 0, 0], [np.tan(np.radians(a[0])), 1, 0], [0, 0, 1]])
            else:
                raise ShapeFileError(f"{label}: unknown SVG transform {fn!r}")
        except IndexError:
            raise ShapeFileError(f"{label}: SVG transform {fn}({body}) has too few numbers") from None
        out = out @ m
    return out


def _bezier(points, segs) -> list:
    """Points at parameters 1/segs … 1 of a Bézier curve (de Casteljau via Bernstein)."""
    from scipy.special import comb

    p = np.asarray(points, dtype=float)
    deg = len(p) - 1
    t = np.arange(1, segs + 1)[:, None] / segs
    k = np.arange(deg + 1)[None, :]
    w = comb(deg, k) * t ** k * (1 - t) ** (deg - k)
    return list(w @ p)


def _arc(p0, p1, rx, ry, phi, large, sweep, segs) -> list:
    """Points of an SVG elliptical arc (endpoint parametrisation, SVG 1.1 appendix F.6.5)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    rx, ry = abs(rx), abs(ry)
    if rx == 0 or ry == 0 or np.allclose(p0, p1):
        return [p1.copy()]
    c, s = np.cos(np.radians(phi)), np.sin(np.radians(phi))
    R = np.array([[c, -s], [s, c]])
    x1, y1 = R.T @ ((p0 - p1) / 2)
    lam = (x1 / rx) ** 2 + (y1 / ry) ** 2
    if lam > 1:  # radii too small: scale up (F.6.6)
        rx, ry = rx * np.sqrt(lam), ry * np.sqrt(lam)
    num = rx * rx * ry * ry - rx * rx * y1 * y1 - ry * ry * x1 * x1
    den = rx * rx * y1 * y1 + ry * ry * x1 * x1
    f = np.sqrt(max(num, 0.0) / den) * (-1 if bool(large) == bool(sweep) else 1)
    cx1, cy1 = f * rx * y1 / ry, -f * ry * x1 / rx
    centre = R @ [cx1, cy1] + (p0 + p1) / 2
    th0 = np.arctan2((y1 - cy1) / ry, (x1 - cx1) / rx)
    th1 = np.arctan2((-y1 - cy1) / ry, (-x1 - cx1) / rx)
    dth = th1 - th0
    if sweep and dth < 0:
        dth += 2 * np.pi
    elif not sweep and dth > 0:
        dth -= 2 * np.pi
    t = th0 + dth * np.arange(1, segs + 1) / segs
    pts = np.stack([rx * np.cos(t), ry * np.sin(t)], axis=1) @ R.T + centre
    pts[-1] = p1
    return list(pts)


def _drop_repeats(ring, tolerance):
    """Drop consecutive repeated points (and a closing repeat of the first)."""
    scale = float(np.ptp(ring, axis=0).max()) if len(ring) else 0.0
    eps = tolerance.geometry_rel * max(scale, np.finfo(float).tiny)
    step = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
    return ring[step > eps] if len(ring) > 1 else ring


# ---------------------------------------------------------------- images
def from_image(image, n=128, *, threshold=None, invert=None, pixel_size=1.0, name=None,
               tolerance=DEFAULT_TOLERANCE) -> Polygon:
    """A polygon with ``n`` edges tracing a binary silhouette image.

    The image is thresholded, the outer contour of its largest region is
    traced (marching squares at the 0.5 level of the mask, sub-pixel), and
    the contour is resampled to ``n`` points equally spaced in arc length.
    Holes and smaller regions are ignored.

    Parameters
    ----------
    image : path or array_like
        An image file (read with Pillow, converted to grey) or a 2-D array
        (bool or numbers; an RGB(A) array is averaged over its channels).
    n : int, default 128
        Number of edges of the polygon.
    threshold : float, optional
        Pixels above it are foreground (default: halfway between the
        image's minimum and maximum).
    invert : bool, optional
        Swap foreground and background.  By default the side that covers
        most of the image border is taken as the background, so dark-on-light
        and light-on-dark silhouettes both work.
    pixel_size : float, default 1
        Length of one pixel.  x is the column, y is minus the row (the picture's up is +y).

    Raises
    ------
    InvalidInputError
        If the image is not 2-D, is constant, or has no foreground.
    ShapeFileError
        If the image file cannot be read.
    InvalidPolygonError
        If the resampled ring is not simple (``n`` too small for a thin neck).

    Examples
    --------
    >>> yy, xx = np.mgrid[:80, :80]
    >>> disk = (xx - 40) ** 2 + (yy - 40) ** 2 < 30 ** 2
    >>> P = from_image(disk, n=64)
    >>> P.n, round(P.to_shapely().area / (np.pi * 30 ** 2), 2)
    (64, 0.99)
    """
    n = int(n)
    if n < 3:
        raise InvalidInputError(f"n must be an integer >= 3, got {n}")
    arr, label = _image_array(image)
    lo, hi = float(arr.min()), float(arr.max())
    if not hi > lo:
        raise InvalidInputError(f"{label}: the image is constant; no silhouette to trace")
    mask = arr > (0.5 * (lo + hi) if threshold is None else float(threshold))
    if invert is None:
        border = np.concatenate([mask[0], mask[-1], mask[1:-1, 0], mask[1:-1, -1]])
        invert = bool(border.mean() > 0.5)
    if invert:
        mask = ~mask
    if not mask.any():
        raise InvalidInputError(f"{label}: the silhouette is empty (no foreground pixel)")
    padded = np.pad(mask, 1).astype(float)
    contours = _contours(padded)  # (k, 2) arrays of (col, row) in the padded image
    areas = [abs(_area(c)) for c in contours]
    ring = contours[int(np.argmax(areas))]
    ring = ring - 1.0  # undo the padding
    xy = np.stack([ring[:, 0], -ring[:, 1]], axis=1) * float(pixel_size)
    verts = resample_ring(xy, n)
    try:
        return Polygon(verts, name=name or (label if label != "<array>" else "image"),
                       tolerance=tolerance)
    except InvalidPolygonError as err:
        raise InvalidPolygonError(f"{label}: the outline resampled to n={n} is not simple ({err}); "
                                  "try a larger n") from err


def resample_ring(points, n) -> np.ndarray:
    """``n`` points equally spaced in arc length along a closed ring, starting at its first point.

    Examples
    --------
    >>> resample_ring([[0, 0], [2, 0], [2, 2], [0, 2]], 8).tolist()
    [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0], [0.0, 2.0], [0.0, 1.0]]
    """
    p = np.asarray(points, dtype=float)
    if len(p) > 1 and np.array_equal(p[0], p[-1]):
        p = p[:-1]
    closed = np.vstack([p, p[:1]])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])
    t = s[-1] * np.arange(int(n)) / int(n)
    return np.stack([np.interp(t, s, closed[:, 0]), np.interp(t, s, closed[:, 1])], axis=1)


def _image_array(image):
    if isinstance(image, (str, os.PathLike)):
        from PIL import Image, UnidentifiedImageError

        p = Path(os.fspath(image))
        try:
            with Image.open(p) as im:
                arr = np.asarray(im.convert("L"), dtype=float)
        except FileNotFoundError as err:
            raise ShapeFileError(f"image file not found: {str(p)!r}") from err
        except (OSError, UnidentifiedImageError) as err:
            raise ShapeFileError(f"cannot read image {str(p)!r}: {err}") from err
        return arr, p.stem
    arr = np.asarray(image)
    if arr.ndim == 3 and arr.shape[2] in (3, 4):
        arr = arr[..., :3].astype(float).mean(axis=2)
    if arr.ndim != 2 or min(arr.shape) < 2:
        raise InvalidInputError(f"an image must be a 2-D array (or RGB), got shape {arr.shape}")
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError("the image has non-finite values")
    return arr, "<array>"


def _contours(z) -> list[np.ndarray]:
    """Closed 0.5-level contours of a padded mask as (col, row) arrays."""
    try:
        from skimage import measure
    except ImportError:
        measure = None
    if measure is not None:
        return [c[:, ::-1] for c in measure.find_contours(z, 0.5) if len(c) >= 4]
    import contourpy

    gen = contourpy.contour_generator(z=z, line_type=contourpy.LineType.Separate)
    return [np.asarray(c, dtype=float) for c in gen.lines(0.5) if len(c) >= 4]


def _area(c):
    x, y = c[:, 0], c[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
