r"""Shape and hand specs: what a client sends for a shape or a hand, read as content.

A shape is ``"builtin:NAME"``, drawn vertices or an uploaded file's content
(:func:`polygon_from_spec`); a hand is an ``icr-regrasp-hand/1`` file's content or its
JSON object (:func:`hand_from_spec`).  Content is parsed, never a file path: a
client cannot make the server read a file.  The format of an upload is the
library's one rule (:func:`icr_regrasp.io.shapefiles.shape_format`); uploads
add their own limits (size, SVG without DOCTYPE or ENTITY declarations).
:func:`shape_id_of` and :func:`hand_id_of` are content hashes: the keys of the
explorer's caches.

Examples
--------
>>> P = polygon_from_spec({"text": "0,0\n2,0\n2,1\n0,1", "filename": "box.csv"})
>>> Q = polygon_from_spec({"vertices": [[0, 0], [2, 0], [2, 1], [0, 1]]})
>>> P.name, Q.name, shape_id_of(P) == shape_id_of(Q)      # one content, one id
('box', 'drawn', True)
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

import numpy as np

from ..core.errors import InvalidInputError, ShapeFileError, TooLargeError
from ..geometry.polygon import Polygon
from ..grasp.pieces import check_size
from ..hand.files import HAND_FORMAT
from ..hand.model import Hand
from ..io.shapefiles import SHAPE_FORMATS, SHAPE_SUFFIXES, load_shape, shape_format
from ..io.svg import read_svg
from . import MAX_EDGES, MAX_UPLOAD_BYTES
from .fields import ExploreError, is_number, size_text, type_name

__all__ = [
    "BUILTINS",
    "hand_file_spec",
    "hand_from_spec",
    "hand_id_of",
    "polygon_from_spec",
    "shape_id_of",
]

BUILTINS = ["star-128", "blob-256", "blob-300", "gear-200", "star-40", "gear-48", "blob-60",
            "ellipse-40", "regular-8", "rectangle", "square", "triangle"]
"""The built-in shapes the page offers (any ``builtin:NAME`` is accepted)."""

_NAME = re.compile(r"^[a-z]+(-[0-9]{1,7})?$")


# ----------------------------------------------------------------- shapes
def shape_id_of(polygon) -> str:
    """A content hash of the polygon's vertices (16 hex digits).

    Examples
    --------
    >>> square = Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])
    >>> shape_id_of(load_shape("builtin:square")) == shape_id_of(square)
    True
    """
    v = np.ascontiguousarray(polygon.vertices, dtype=np.float64)
    return hashlib.sha256(v.tobytes()).hexdigest()[:16]


def polygon_from_spec(spec, *, max_edges=MAX_EDGES, max_bytes=MAX_UPLOAD_BYTES):
    r"""A :class:`~icr_regrasp.geometry.polygon.Polygon` from a client's shape description.

    ``spec`` is ``"builtin:NAME"``, ``{"builtin": NAME}``, ``{"vertices": [[x, y], ...]}``
    or ``{"text": CONTENT, "format": "json" | "csv" | "wkt" | "svg", "name": ...}``
    (``format`` may be omitted: a ``filename``'s ending, else the content, names it, by
    :func:`~icr_regrasp.io.shapefiles.shape_format`; an ending that is no shape file's
    is refused).  Content is parsed, never a file path: a client cannot make the
    server read a file.

    Raises
    ------
    ExploreError
        On a malformed description, content over ``max_bytes`` (status 413).
    TooLargeError
        If the polygon has more than ``max_edges`` edges.
    ShapeFileError, InvalidPolygonError
        If the content is not one simple polygon.

    Examples
    --------
    >>> polygon_from_spec({"text": "0,0\n2,0\n2,1\n0,1", "format": "csv"}).perimeter
    6.0
    >>> polygon_from_spec({"text": '<svg><rect width="3" height="2"/></svg>'}).n
    4
    >>> polygon_from_spec("shapes/mine.json")
    Traceback (most recent call last):
    ...
    icr_regrasp.explore.fields.ExploreError: a shape is 'builtin:NAME' or an object with ...
    """
    if isinstance(spec, str):
        if not spec.startswith("builtin:"):
            raise ExploreError("a shape is 'builtin:NAME' or an object with 'builtin', 'vertices' "
                               "or 'text' (uploaded content); file paths are not read")
        spec = {"builtin": spec[len("builtin:"):]}
    if not isinstance(spec, dict):
        raise ExploreError(f"'shape' must be a string or an object, got {type_name(spec)}")
    keys = [k for k in ("builtin", "vertices", "text") if k in spec]
    if len(keys) != 1:
        raise ExploreError("'shape' needs exactly one of 'builtin', 'vertices' and 'text'")
    name = spec.get("name")
    if name is not None and not isinstance(name, str):
        raise ExploreError(f"'shape.name' must be a string, got {type_name(name)}")
    name = (name or "").strip()[:80] or None
    if keys[0] == "builtin":
        b = spec["builtin"]
        if not isinstance(b, str) or not _NAME.match(b):
            raise ExploreError(f"unknown built-in shape {b!r}; try one of {', '.join(BUILTINS)}")
        count = b.rpartition("-")[2]
        if count.isdigit() and b not in BUILTINS and int(count) > max_edges:
            raise TooLargeError(f"builtin:{b} has {int(count)} edges, more than "
                                f"max_edges={max_edges}")
        P = load_shape(f"builtin:{b}")
    elif keys[0] == "vertices":
        v = spec["vertices"]
        if not isinstance(v, list):
            raise ExploreError(f"'shape.vertices' must be a list of [x, y] pairs, got {type_name(v)}")
        if len(v) > max_edges:
            raise TooLargeError(f"the polygon has {len(v)} vertices, more than "
                                f"max_edges={max_edges}")
        if not all(isinstance(p, list) and len(p) == 2 and all(is_number(c) for c in p) for p in v):
            raise ExploreError("'shape.vertices' must be a list of [x, y] number pairs")
        P = Polygon(v, name=name or "drawn")
    else:
        P = _from_text(spec, name, max_bytes)
    check_size(P, max_edges)
    if name and P.name != name:
        P = Polygon(P.vertices, name=name, tolerance=P.tolerance)
    return P


def _from_text(spec, name, max_bytes):
    """The polygon of an upload ``{"text": ..., "format"?, "filename"?}``."""
    text = spec["text"]
    if not isinstance(text, str):
        raise ExploreError(f"'shape.text' must be a string (the file's content), got {type_name(text)}")
    size = len(text.encode("utf-8", "replace"))
    if size > max_bytes:
        raise ExploreError(f"the upload is {size_text(size)}, more than the limit of "
                           f"{size_text(max_bytes)}", status=413, kind="TooLarge")
    fmt = spec.get("format")
    filename = spec.get("filename")
    if fmt is None:
        fmt = _upload_format(text, filename)
    if fmt not in SHAPE_FORMATS:
        raise ExploreError(f"unknown shape format {fmt!r}; expected one of "
                           f"{', '.join(SHAPE_FORMATS)}")
    label = (filename if isinstance(filename, str) else None) or f"uploaded {fmt.upper()}"
    label = " ".join(label.split())[:80]
    stem = name or (label.rsplit(".", 1)[0] if isinstance(filename, str) else "uploaded")
    if fmt == "svg":
        body = text.lstrip()
        if not body.startswith("<"):
            raise ShapeFileError(f"{label}: not SVG (it does not start with '<')")
        if re.search(r"<!(DOCTYPE|ENTITY)", body, re.IGNORECASE):
            raise ShapeFileError(f"{label}: SVG with a DOCTYPE or ENTITY declaration is refused")
        try:
            return read_svg(body, name=stem)
        except ShapeFileError as err:
            raise ShapeFileError(str(err).replace("<svg text>", label)) from None
    return Polygon.from_text(text, fmt=fmt, name=stem, source=label)


def _upload_format(text, filename):
    """The format of an upload that names none: by its file name's ending, else its content.

    A known ending (:data:`~icr_regrasp.io.shapefiles.SHAPE_SUFFIXES`) or none goes to
    :func:`~icr_regrasp.io.shapefiles.shape_format`; any other ending is returned as the
    format's name, which :func:`polygon_from_spec` refuses (a ``.docx`` is not guessed at).
    """
    suffix = ""
    if isinstance(filename, str) and "." in filename:
        suffix = "." + filename.rsplit(".", 1)[1].lower()
        if suffix not in SHAPE_SUFFIXES:
            return suffix[1:]
    return shape_format(text, suffix)


# ----------------------------------------------------------------- hands
def hand_id_of(data) -> str:
    """A content hash of a hand description (16 hex digits; key order does not matter).

    Examples
    --------
    >>> a = hand_id_of({"format": "icr-regrasp-hand/1", "min_separation": 1})
    >>> a == hand_id_of({"min_separation": 1, "format": "icr-regrasp-hand/1"})
    True
    """
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def hand_from_spec(spec, polygon, *, max_bytes=MAX_UPLOAD_BYTES):
    """``(description, name, hand)`` from a client's hand: content, never a path.

    ``spec`` is ``{"text": CONTENT, "filename": ...}`` (the content of an
    ``icr-regrasp-hand/1`` JSON file) or the hand's JSON object itself
    (``{"format": "icr-regrasp-hand/1", ...}``).  The hand is read with
    :meth:`Hand.from_dict` for ``polygon`` (a planar hand's reach is computed
    for it), so every invalid value is refused with the library's message,
    prefixed by the file's name.  ``description`` is the parsed JSON object
    (kept to bind the same hand to other shapes).

    Raises
    ------
    ExploreError
        A malformed description, content over ``max_bytes`` (status 413).
    InvalidInputError
        A hand the library refuses (its message names the bad value).

    Examples
    --------
    >>> P = load_shape("builtin:rectangle")
    >>> d, name, h = hand_from_spec({"text": '{"format": "icr-regrasp-hand/1", '
    ...                              '"reach": {"1": [[0, 3]]}}', "filename": "h.json"}, P)
    >>> name, h.reach_of(1).tolist()
    ('h.json', [[0.0, 3.0]])
    >>> hand_from_spec({"text": '{"format": "icr-regrasp-hand/1", "min_separation": -1}',
    ...                 "filename": "bad.json"}, P)
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: bad.json: min_separation must be ...
    """
    if not isinstance(spec, dict):
        raise ExploreError(f"'hand' must be an object (a hand file's content as 'text', or the "
                           f"hand's JSON object) or null, got {type_name(spec)}")
    filename = spec.get("filename")
    label = " ".join(str(filename).split())[:80] if isinstance(filename, str) and filename \
        else "uploaded hand"
    if "text" in spec:
        text = spec["text"]
        if not isinstance(text, str):
            raise ExploreError(f"'hand.text' must be a string (the file's content), got "
                               f"{type_name(text)}")
        size = len(text.encode("utf-8", "replace"))
        if size > max_bytes:
            raise ExploreError(f"the hand file is {size_text(size)}, more than the limit of "
                               f"{size_text(max_bytes)}", status=413, kind="TooLarge")
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise InvalidInputError(f"{label}: not valid JSON: {' '.join(str(err).split())}") \
                from None
        except RecursionError:
            raise InvalidInputError(f"{label}: not valid JSON: nested too deeply") from None
    else:
        data = {k: v for k, v in spec.items() if k != "filename"}
        if len(json.dumps(data, default=str)) > max_bytes:
            raise ExploreError(f"the hand is more than the limit of {size_text(max_bytes)}",
                               status=413, kind="TooLarge")
    if not isinstance(data, dict):
        raise InvalidInputError(f"{label}: a hand file holds one JSON object "
                                f"({HAND_FORMAT}), got {type_name(data)}")
    hand = Hand.from_dict(data, polygon, source=label)
    return data, label, hand


def hand_file_spec(hand, name=None) -> dict:
    """The spec (``{"text", "filename"}``) of the server's own hand: a file or a JSON object.

    ``hand`` is a path the command line names (read here: it is not a client's) or the
    hand's JSON object; ``name`` is what the page shows (default: the path, or ``"hand"``).

    Raises
    ------
    InvalidInputError
        If the file is missing or unreadable.

    Examples
    --------
    >>> hand_file_spec({"format": "icr-regrasp-hand/1"})
    {'text': '{"format": "icr-regrasp-hand/1"}', 'filename': 'hand'}
    """
    if isinstance(hand, dict):
        return {"text": json.dumps(hand), "filename": name or "hand"}
    path = Path(os.fspath(hand))
    try:
        return {"text": path.read_text(encoding="utf-8"), "filename": name or str(hand)}
    except FileNotFoundError:
        raise InvalidInputError(f"hand file not found: {str(hand)!r}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise InvalidInputError(f"cannot read hand file {str(hand)!r}: {err}") from None
