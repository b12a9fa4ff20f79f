"""SVG outlines: the one closed outline of an SVG file as a polygon.

:func:`read_svg` takes a ``<path>`` (``M L H V Z`` absolute and relative, with ``C S Q T A``
curves flattened to line segments), a ``<polygon>``, a ``<polyline>`` or a ``<rect>``,
with the ``transform`` attributes of the element and its ancestors applied.  SVG
coordinates have y pointing down; the reader flips y (``y -> -y``) so that the polygon
looks like the picture.  The standard library parses the XML; the SVG path grammar, its
curves and arcs are written by hand (no maintained pip package that is installed here
flattens SVG paths).
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..core.errors import InvalidInputError, ShapeFileError
from ..core.formats import read_text_file
from ..core.tolerance import DEFAULT_TOLERANCE
from ..geometry.polygon import Polygon

__all__ = ["read_svg", "svg_path_rings", "svg_polygon", "svg_text"]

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
    text, label = svg_text(source)
    return svg_polygon(text, label, id=id, name=name, curve_segments=curve_segments, tolerance=tolerance)


def svg_polygon(text, label, *, id=None, name=None, curve_segments=16,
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


def svg_text(source):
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
