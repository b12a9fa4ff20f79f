"""The JSON answers of ``icr-regrasp explore``, as plain functions (no server needed).

:class:`Explorer` holds the shapes and switching graphs of one server in small
caches keyed by content (a hash of the vertices, and the half-angle), so two
tabs asking about the same shape share the work and cannot change each
other's state: a cached graph is never modified by a request, and every
computation on one graph runs under that graph's lock (the library fills its
per-graph caches lazily).  The methods take the decoded JSON body of a
request (a dict) and return a JSON-ready dict; bad input raises
:class:`ExploreError` (or an :class:`~icr_regrasp.core.errors.IcrRegraspError`),
whose message is what the page shows.

The pure functions :func:`graph_answer`, :func:`grasp_answer` and
:func:`plan_answer` turn a :class:`~icr_regrasp.graph.free.SwitchingGraph` into
those answers.  With a hand (:class:`~icr_regrasp.hand.model.Hand`, given on the
command line or uploaded as an ``icr-regrasp-hand/1`` file) the graph is the
labelled :class:`~icr_regrasp.graph.labelled.HandSwitchingGraph` and the answers
carry a ``"hand"`` object (:func:`hand_answer`: reachable arcs per finger as
boundary polylines, bases and links of planar hands, the fingers' poses);
without one ``"hand"`` is null.

Examples
--------
>>> ex = Explorer()
>>> g = ex.graph({"shape": "builtin:rectangle", "half_angle_deg": 10})
>>> g["summary"]["num_nodes"], len(g["polygon"]["vertices"])
(4, 4)
>>> a = ex.grasp({"shape_id": g["shape_id"], "half_angle_deg": 10, "u": 1.0, "w": 4.0})
>>> a["force_closure"], a["node"], round(a["icr_size"], 6)
(True, 0, 0.088163)
"""

from __future__ import annotations

import base64
import hashlib
import json
import math
import os
import re
import threading
import time
from collections import OrderedDict
from pathlib import Path

import numpy as np

import icr_regrasp as ir
from icr_regrasp.graph.base import PAIRS
from icr_regrasp.grasp.pieces import KIND_NAMES, check_size
from icr_regrasp.hand.model import FINGERS, Hand
from icr_regrasp.io.plan import read_plan
from icr_regrasp.planning import example_query

from . import DEFAULT_HALF_ANGLE, DEFAULT_SHAPE, MAX_EDGES, MAX_UPLOAD_BYTES

__all__ = [
    "BUILTINS",
    "SAMPLES",
    "SAMPLE_STEP",
    "DEFAULT_HALF_ANGLE",
    "DEFAULT_SHAPE",
    "ExploreError",
    "Explorer",
    "along_path",
    "check_answer",
    "graph_answer",
    "grasp_answer",
    "hand_answer",
    "hand_from_spec",
    "hand_id_of",
    "plan_answer",
    "poses_answer",
    "polygon_from_spec",
    "shape_id_of",
]

BUILTINS = ["star-128", "blob-256", "blob-300", "gear-200", "star-40", "gear-48", "blob-60",
            "ellipse-40", "regular-8", "rectangle", "square", "triangle"]
"""The built-in shapes the page offers (any ``builtin:NAME`` is accepted)."""

_FORMATS = ("json", "csv", "wkt", "svg")
_NAME = re.compile(r"^[a-z]+(-[0-9]{1,7})?$")


class ExploreError(ir.InvalidInputError):
    """A request the explorer cannot answer; ``status`` is the HTTP status to send."""

    def __init__(self, message, status=400, kind="BadRequest"):
        super().__init__(message)
        self.status = status
        self.kind = kind


# ----------------------------------------------------------------- shapes
def shape_id_of(polygon) -> str:
    """A content hash of the polygon's vertices (16 hex digits).

    Examples
    --------
    >>> square = ir.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])
    >>> shape_id_of(ir.load_shape("builtin:square")) == shape_id_of(square)
    True
    """
    v = np.ascontiguousarray(polygon.vertices, dtype=np.float64)
    return hashlib.sha256(v.tobytes()).hexdigest()[:16]


def polygon_from_spec(spec, *, max_edges=MAX_EDGES, max_bytes=MAX_UPLOAD_BYTES):
    r"""A :class:`~icr_regrasp.geometry.polygon.Polygon` from a client's shape description.

    ``spec`` is ``"builtin:NAME"``, ``{"builtin": NAME}``, ``{"vertices": [[x, y], ...]}``
    or ``{"text": CONTENT, "format": "json" | "csv" | "wkt" | "svg", "name": ...}``
    (``format`` may be omitted, or given through a ``filename``'s suffix).  Content
    is parsed, never a file path: a client cannot make the server read a file.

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
    >>> polygon_from_spec("shapes/mine.json")
    Traceback (most recent call last):
    ...
    icr_regrasp.explore.api.ExploreError: a shape is 'builtin:NAME' or an object with ...
    """
    if isinstance(spec, str):
        if not spec.startswith("builtin:"):
            raise ExploreError("a shape is 'builtin:NAME' or an object with 'builtin', 'vertices' "
                               "or 'text' (uploaded content); file paths are not read")
        spec = {"builtin": spec[len("builtin:"):]}
    if not isinstance(spec, dict):
        raise ExploreError(f"'shape' must be a string or an object, got {_type(spec)}")
    keys = [k for k in ("builtin", "vertices", "text") if k in spec]
    if len(keys) != 1:
        raise ExploreError("'shape' needs exactly one of 'builtin', 'vertices' and 'text'")
    name = spec.get("name")
    if name is not None and not isinstance(name, str):
        raise ExploreError(f"'shape.name' must be a string, got {_type(name)}")
    name = (name or "").strip()[:80] or None
    if keys[0] == "builtin":
        b = spec["builtin"]
        if not isinstance(b, str) or not _NAME.match(b):
            raise ExploreError(f"unknown built-in shape {b!r}; try one of {', '.join(BUILTINS)}")
        count = b.rpartition("-")[2]
        if count.isdigit() and b not in BUILTINS and int(count) > max_edges:
            raise ir.TooLargeError(f"builtin:{b} has {int(count)} edges, more than "
                                   f"max_edges={max_edges}")
        P = ir.load_shape(f"builtin:{b}")
    elif keys[0] == "vertices":
        v = spec["vertices"]
        if not isinstance(v, list):
            raise ExploreError(f"'shape.vertices' must be a list of [x, y] pairs, got {_type(v)}")
        if len(v) > max_edges:
            raise ir.TooLargeError(f"the polygon has {len(v)} vertices, more than "
                                   f"max_edges={max_edges}")
        if not all(isinstance(p, list) and len(p) == 2 and all(_is_num(c) for c in p) for p in v):
            raise ExploreError("'shape.vertices' must be a list of [x, y] number pairs")
        P = ir.Polygon(v, name=name or "drawn")
    else:
        P = _from_text(spec, name, max_bytes)
    check_size(P, max_edges)
    if name and P.name != name:
        P = ir.Polygon(P.vertices, name=name, tolerance=P.tolerance)
    return P


def _from_text(spec, name, max_bytes):
    text = spec["text"]
    if not isinstance(text, str):
        raise ExploreError(f"'shape.text' must be a string (the file's content), got {_type(text)}")
    size = len(text.encode("utf-8", "replace"))
    if size > max_bytes:
        raise ExploreError(f"the upload is {_bytes(size)}, more than the limit of "
                           f"{_bytes(max_bytes)}", status=413, kind="TooLarge")
    fmt = spec.get("format")
    filename = spec.get("filename")
    if fmt is None and isinstance(filename, str) and "." in filename:
        fmt = filename.rsplit(".", 1)[1].lower()
        fmt = {"txt": "csv", "xy": "csv"}.get(fmt, fmt)
    if fmt is None:
        fmt = _sniff(text)
    if fmt not in _FORMATS:
        raise ExploreError(f"unknown shape format {fmt!r}; expected one of {', '.join(_FORMATS)}")
    label = (filename if isinstance(filename, str) else None) or f"uploaded {fmt.upper()}"
    label = " ".join(label.split())[:80]
    stem = name or (label.rsplit(".", 1)[0] if isinstance(filename, str) else "uploaded")
    if fmt == "svg":
        body = text.lstrip()
        if not body.startswith("<"):
            raise ir.ShapeFileError(f"{label}: not SVG (it does not start with '<')")
        if re.search(r"<!(DOCTYPE|ENTITY)", body, re.IGNORECASE):
            raise ir.ShapeFileError(f"{label}: SVG with a DOCTYPE or ENTITY declaration is refused")
        try:
            return ir.read_svg(body, name=stem)
        except ir.ShapeFileError as err:
            raise ir.ShapeFileError(str(err).replace("<svg text>", label)) from None
    return ir.Polygon.from_text(text, fmt=fmt, name=stem, source=label)


def _sniff(text):
    head = text.lstrip()[:20].upper()
    if head.startswith("<"):
        return "svg"
    if head.startswith(("{", "[")):
        return "json"
    if head.startswith(("POLYGON", "LINEARRING", "MULTIPOLYGON", "LINESTRING")):
        return "wkt"
    return "csv"


# ----------------------------------------------------------------- hands
HAND_FORMAT = "icr-regrasp-hand/1"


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
    >>> P = ir.load_shape("builtin:rectangle")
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
                           f"hand's JSON object) or null, got {_type(spec)}")
    filename = spec.get("filename")
    label = " ".join(str(filename).split())[:80] if isinstance(filename, str) and filename \
        else "uploaded hand"
    if "text" in spec:
        text = spec["text"]
        if not isinstance(text, str):
            raise ExploreError(f"'hand.text' must be a string (the file's content), got {_type(text)}")
        size = len(text.encode("utf-8", "replace"))
        if size > max_bytes:
            raise ExploreError(f"the hand file is {_bytes(size)}, more than the limit of "
                               f"{_bytes(max_bytes)}", status=413, kind="TooLarge")
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise ir.InvalidInputError(f"{label}: not valid JSON: {' '.join(str(err).split())}") \
                from None
        except RecursionError:
            raise ir.InvalidInputError(f"{label}: not valid JSON: nested too deeply") from None
    else:
        data = {k: v for k, v in spec.items() if k != "filename"}
        if len(json.dumps(data, default=str)) > max_bytes:
            raise ExploreError(f"the hand is more than the limit of {_bytes(max_bytes)}",
                               status=413, kind="TooLarge")
    if not isinstance(data, dict):
        raise ir.InvalidInputError(f"{label}: a hand file holds one JSON object "
                                   f"({HAND_FORMAT}), got {_type(data)}")
    hand = Hand.from_dict(data, polygon, source=label)
    return data, label, hand


def _polyline(P, a, b):
    """Boundary points from arc length ``a`` to ``b`` (``a <= b``, in [0, L]) with the vertices between."""
    cum = P.cumulative
    inner = np.flatnonzero((cum > a) & (cum < b))
    pts = [P.point_at(a)] + [P.vertices[i % P.n] for i in inner] + [P.point_at(b)]
    return np.asarray(pts, float).tolist()


def _complement(arcs, L):
    out, x = [], 0.0
    for lo, hi in arcs:
        if lo > x:
            out.append([x, float(lo)])
        x = max(x, float(hi))
    if x < L:
        out.append([x, float(L)])
    return out


def _to_object(hand, pts):
    """Palm-frame points in the object's own frame (the inverse of the hand's pose)."""
    x, y, th = hand.kinematics.pose
    c, s = math.cos(-th), math.sin(-th)
    q = np.asarray(pts, float) - [x, y]
    return np.stack([c * q[..., 0] - s * q[..., 1], s * q[..., 0] + c * q[..., 1]], axis=-1)


def hand_answer(hand, polygon, name=None, hand_id=None) -> dict:
    """The hand as the page draws it (object frame, arc lengths of the bound object).

    ``fingers`` lists, per finger, ``reach`` (:meth:`Hand.reach_of`: sorted
    ``[lo, hi]`` arcs), ``unreach`` (the rest of ``[0, L]``), ``fraction``,
    ``everywhere`` (the finger reaches the whole boundary), ``polylines`` (one
    boundary polyline ``[[x, y], ...]`` per reachable arc, vertices included)
    and, for a planar hand, ``base`` (in the object's frame) and ``links``
    (the link lengths); ``theta`` is the pose's angle, so that a joint
    solution ``q`` places the links at ``base + Σ l_i (cos φ_i, sin φ_i)``
    with ``φ_i = q_1 + … + q_i − theta``.

    Examples
    --------
    >>> P = ir.load_shape("builtin:rectangle")
    >>> h = Hand({1: [(1.0, 2.0)]}, min_separation=0.5).bind(P)
    >>> a = hand_answer(h, P)
    >>> a["fingers"][0]["reach"], a["fingers"][0]["polylines"]
    ([[1.0, 2.0]], [[[1.0, 0.0], [2.0, 0.0]]])
    >>> a["fingers"][1]["everywhere"], a["min_separation"]
    (True, 0.5)
    """
    P = polygon
    hand = hand.bind(P)
    L = hand.perimeter
    planar = hand.kind == "planar"
    kin = hand.kinematics if planar else None
    eps = hand.tolerance.length(L)
    fingers = []
    for f in FINGERS:
        r = np.asarray(hand.reach_of(f), float)
        item = {"finger": f, "reach": r.tolist(), "unreach": _complement(r.tolist(), L),
                "fraction": float(hand.reach_fraction(f)),
                "everywhere": bool(len(r) == 1 and r[0, 0] <= eps and r[0, 1] >= L - eps),
                "polylines": [_polyline(P, a, b) for a, b in r.tolist()],
                "base": None, "links": None}
        if planar:
            item["base"] = _to_object(hand, kin.bases[f - 1]).tolist()
            item["links"] = [float(x) for x in kin.links[f - 1]]
        fingers.append(item)
    return {"hand_id": hand_id, "name": name, "kind": hand.kind, "perimeter": L,
            "min_separation": float(hand.min_separation),
            "forbidden": np.asarray(hand.forbidden, float).tolist(),
            "theta": float(kin.pose[2]) if planar else None,
            "description": hand.to_dict(), "fingers": fingers}


def _angles(hand, f, x):
    """A joint solution (radians) of finger ``f`` touching arc length ``x``, or None."""
    if hand.kind != "planar" or x is None:
        return None
    q = hand.ik(f, float(np.mod(x, hand.perimeter)))
    return None if q is None else [float(v) for v in q]


def _links(hand, f, q):
    """The joint positions (object frame) of finger ``f`` at joint angles ``q``, or None."""
    return None if q is None else _to_object(hand, hand.forward(f, q)).tolist()


def _chain(hand, f, x):
    """The joint positions (object frame) of finger ``f`` touching arc length ``x``, or None."""
    return _links(hand, f, _angles(hand, f, x))


# ----------------------------------------------------------------- answers
def _pieces(G, node=None):
    """Pieces of a grasp set as the flat arrays the page draws (``node``: per piece, or omitted)."""
    counts = G.counts[: G.num_pieces].astype(int)
    V = G.vertices
    mask = np.arange(V.shape[1])[None, :] < counts[:, None]
    coords = base64.b64encode(V[mask].astype("<f4").tobytes()).decode("ascii")
    out = {"counts": counts.tolist(), "coords": coords}
    if node is not None:
        out = {"node": np.asarray(node).astype(int).tolist(), **out}
    return out


def _label(G, ks, areas=None):
    """A point strictly inside the largest of pieces ``ks`` (the mean of its vertices)."""
    ks = np.asarray(ks, int)
    k = int(ks[np.argmax((G.areas if areas is None else areas)[ks])])
    p = np.nanmean(G.vertices[k, : int(G.counts[k])], axis=0)
    return [float(p[0]), float(p[1])]


def _polygon_answer(P):
    return {"name": P.name, "vertices": P.vertices.tolist(), "cumulative": P.cumulative.tolist(),
            "perimeter": P.perimeter, "normals": P.normals.tolist()}


def graph_answer(sg, shape_id=None, hand=None) -> dict:
    """The polygon, the graph summary and the geometry the page draws.

    ``geometry.pieces`` holds every convex piece as flat arrays: ``node[k]``,
    ``counts[k]`` (vertices of piece ``k``) and ``coords``: the ``u, w`` pairs of
    all pieces' vertices in order, as base64 of little-endian float32 (for
    drawing; compact and quick to send and decode).  ``nodes`` lists each node with its
    projections (``u_arcs``, ``w_arcs``), component, area and a ``label``
    point strictly inside it; ``edges`` the switching edges with their overlaps.

    For a :class:`~icr_regrasp.graph.labelled.HandSwitchingGraph`, ``geometry.pairs``
    holds each finger pair's pieces of ``G_fg`` (``pair``, ``offset`` (its
    first node id), ``pieces`` as above with global node ids),
    ``geometry.free_pieces`` the unconstrained pieces (``counts``, ``coords``)
    and ``geometry.pieces`` is null; nodes name their ``pair``, edges their
    ``keep`` finger, the ``pairs`` of both ends and a ``witness`` switch;
    ``hand`` is :func:`hand_answer` (pass ``hand={"name": ..., "hand_id": ...}``
    to name it).
    """
    if sg.hand is not None:              # pairs, reach and separation to show
        return _hand_graph_answer(sg, shape_id, hand or {})
    P, G, N = sg.polygon, sg.grasps, sg.nodes
    nodes = []
    wraps, node_pieces, areas = N.wraps, N.node_pieces, G.areas
    for v, d in sg.graph.nodes(data=True):
        ks = node_pieces[v]
        nodes.append({"id": int(v), "area": float(d["area"]), "component": sg.component_of(v),
                      "num_pieces": len(ks), "wraps": bool(wraps[v]),
                      "u_arcs": d["u_arcs"], "w_arcs": d["w_arcs"],
                      "degree": int(sg.graph.degree[v]), "label": _label(G, ks, areas)})
    edges = [{"a": int(a), "b": int(b), "axes": d["axes"], "u_overlap": d["u_overlap"],
              "w_overlap": d["w_overlap"]} for a, b, d in sg.graph.edges(data=True)]
    return {
        "shape_id": shape_id or shape_id_of(P),
        "polygon": _polygon_answer(P),
        "half_angle_deg": float(sg.half_angle_deg),
        "summary": {"n": P.n, "num_pieces": int(G.num_pieces), "num_nodes": sg.num_nodes,
                    "num_edges": sg.num_edges, "num_components": sg.num_components,
                    "time_nodes": sg.timings["nodes"], "time_edges": sg.timings["edges"]},
        "geometry": {"pieces": _pieces(G, N.piece_node), "nodes": nodes, "edges": edges},
        "hand": None,
    }


def _hand_graph_answer(sg, shape_id, info):
    P = sg.polygon
    pairs, nodes = [], []
    for pair in PAIRS:
        S = sg.spaces[pair]
        pairs.append({"pair": list(pair), "offset": S.offset, "num_nodes": S.num_nodes,
                      "num_pieces": int(S.grasps.num_pieces),
                      "pieces": _pieces(S.grasps, S.nodes.piece_node + S.offset)})
        wraps, node_pieces, areas = S.nodes.wraps, S.nodes.node_pieces, S.grasps.areas
        for v in range(S.num_nodes):
            gv = S.offset + v
            d = sg.graph.nodes[gv]
            ks = node_pieces[v]
            nodes.append({"id": gv, "pair": list(pair), "local": v, "area": float(d["area"]),
                          "component": sg.component_of(gv), "num_pieces": len(ks),
                          "wraps": bool(wraps[v]), "u_arcs": d["u_arcs"],
                          "w_arcs": d["w_arcs"], "degree": int(sg.graph.degree[gv]),
                          "label": _label(S.grasps, ks, areas)})
    edges = []
    for a, b, d in sg.graph.edges(data=True):
        e = {"a": int(a), "b": int(b), "keep": int(d["keep"]), "axes": [],
             "pairs": [d["fingers"][a], d["fingers"][b]], "overlap": d["overlap"]}
        if "witness" in d:
            e["witness"] = [float(x) for x in d["witness"]]
        edges.append(e)
    n_pieces = {f"{f}{g}": p["num_pieces"] for (f, g), p in zip(PAIRS, pairs)}
    return {
        "shape_id": shape_id or shape_id_of(P),
        "polygon": _polygon_answer(P),
        "half_angle_deg": float(sg.half_angle_deg),
        "summary": {"n": P.n, "num_pieces": int(sum(n_pieces.values())), "pair_pieces": n_pieces,
                    "free_pieces": int(sg.grasps.num_pieces), "num_nodes": sg.num_nodes,
                    "num_edges": sg.num_edges, "num_components": sg.num_components,
                    "time_nodes": sg.timings["nodes"], "time_edges": sg.timings["edges"]},
        "geometry": {"pieces": None, "pairs": pairs, "free_pieces": _pieces(sg.grasps),
                     "nodes": nodes, "edges": edges},
        "hand": hand_answer(sg.hand, P, info.get("name"), info.get("hand_id")),
    }


def _contact(P, x):
    e, f, px, py = P.contact(x)
    return {"at": float(np.mod(x, P.perimeter)), "edge": e, "fraction": f, "x": px, "y": py,
            "normal": P.normals[e].tolist()}


def grasp_answer(sg, u, w, fingers=None) -> dict:
    """Membership and ICR size of the grasp ``(u, w)`` (finger 1 at ``u``, finger 2 at ``w``).

    ``force_closure`` is the pieces' answer (:meth:`SwitchingGraph.node_at`),
    ``direct_test`` the cone test of :func:`icr_regrasp.is_force_closure`;
    ``icr_size`` is ``s`` with the independent contact regions ``u ± s`` and
    ``w ± s`` (``regions``).  Not being force closure is an answer, not an error.

    On a hand's graph ``fingers`` (default ``(1, 2)``) names the two fingers:
    the first at ``u``, the second at ``w``; the answer gives them in the pair's
    order (``fingers = [f, g]``, ``f < g``, ``u`` = f's position).  ``node`` is
    then the node of ``G_fg`` (null when the grasp is not force closure, not
    reachable by its fingers or too close), ``icr_size`` the size in ``G_fg``,
    and ``hand`` says which finger reaches its contact, whether the two are
    separated, and (planar hands) the links in the inverse-kinematics pose.
    """
    if sg.hand is not None:              # a grasp of named fingers, in their pair space
        return _hand_grasp_answer(sg, u, w, fingers)
    P = sg.polygon
    L = P.perimeter
    u, w = float(np.mod(u, L)), float(np.mod(w, L))
    node = sg.node_at(u, w)
    mirror = sg.node_at(w, u)
    direct = bool(ir.is_force_closure(P, u, w, sg.half_angle_deg))
    k = int(sg.grasps.locate(u, w))
    size = float(sg.icr(u, w)) if node is not None else 0.0
    size = size if math.isfinite(size) else L / 2
    out = {"u": u, "w": w, "fingers": [1, 2], "force_closure": node is not None,
           "direct_test": direct, "node": node, "mirror_node": mirror,
           "component": None if node is None else sg.component_of(node),
           "piece": None if k < 0 else k,
           "kind": None if k < 0 else KIND_NAMES[int(sg.grasps.kinds[k])],
           "icr_size": size,
           "regions": [[u - size, u + size], [w - size, w + size]] if node is not None else None,
           "contacts": [_contact(P, u), _contact(P, w)], "hand": None}
    if node is None:
        out["message"] = (f"({u:.4g}, {w:.4g}) is not force closure: the line between the "
                          "contacts is not strictly inside both friction cones")
    else:
        out["message"] = (f"({u:.4g}, {w:.4g}) is force closure: node {node} "
                          f"({out['kind']}), ICR size {size:.4g}")
    return out


def _fingers_of(fingers):
    if fingers is None:
        return (1, 2)
    if not (isinstance(fingers, (list, tuple)) and len(fingers) == 2
            and all(isinstance(f, int) and not isinstance(f, bool) for f in fingers)
            and set(fingers) <= set(FINGERS) and fingers[0] != fingers[1]):
        raise ExploreError(f"'fingers' must name two different fingers of 1, 2, 3, got "
                           f"{fingers!r}"[:200])
    return tuple(fingers)


def _hand_grasp_answer(sg, u, w, fingers):
    P, hand = sg.polygon, sg.hand
    L = P.perimeter
    f, g = _fingers_of(fingers)
    u, w = float(np.mod(u, L)), float(np.mod(w, L))
    if f > g:
        f, g, u, w = g, f, w, u
    pair = (f, g)
    node = sg.node_at(u, w, pair=pair)
    mirror = sg.node_at(w, u, pair=pair)
    direct = bool(ir.is_force_closure(P, u, w, sg.half_angle_deg))
    k = int(sg.grasps.locate(u, w))
    size = float(sg.pair_view(pair).icr(u, w)) if node is not None else 0.0
    size = size if math.isfinite(size) else L / 2
    reach = {str(f): bool(hand.reaches(f, u)), str(g): bool(hand.reaches(g, w))}
    separated = bool(hand.separated(u, w))
    out = {"u": u, "w": w, "fingers": [f, g], "force_closure": k >= 0, "direct_test": direct,
           "node": node, "mirror_node": mirror,
           "component": None if node is None else sg.component_of(node),
           "piece": None if k < 0 else k,
           "kind": None if k < 0 else KIND_NAMES[int(sg.grasps.kinds[k])],
           "icr_size": size,
           "regions": [[u - size, u + size], [w - size, w + size]] if node is not None else None,
           "contacts": [_contact(P, u), _contact(P, w)],
           "hand": {"pair": [f, g], "reach": reach, "separated": separated,
                    "admissible": node is not None,
                    "links": {str(f): _chain(hand, f, u), str(g): _chain(hand, g, w)}}}
    who = f"finger {f} at {u:.4g}, finger {g} at {w:.4g}"
    if node is not None:
        out["message"] = (f"{who}: force closure and held by the hand: node {node} "
                          f"({out['kind']}), ICR size {size:.4g} in G_{f}{g}")
    elif k < 0:
        out["message"] = (f"{who}: not force closure: the line between the contacts is not "
                          "strictly inside both friction cones")
    else:
        why = [f"finger {h} cannot reach {x:.4g}" for h, x in ((f, u), (g, w))
               if not reach[str(h)]]
        if not separated:
            why.append(f"the fingers are closer than d = {hand.min_separation:.4g}")
        out["message"] = f"{who}: force closure, but not a grasp of this hand: " + "; ".join(
            why or ["on the boundary of the hand's grasp set"])
    return out


SAMPLES = 9
"""At most this many poses per align step of a planar hand's plan (evenly spaced along it)."""
SAMPLE_STEP = 0.03
"""One more pose per this fraction of the perimeter an align path travels (L1)."""


def plan_answer(sg, start, goal, objective="fewest", *, check=True, poses=True) -> dict:
    """Plan a regrasp, describe it as the CLI prints it and check it independently.

    Returns ``plan`` (the ``icr-regrasp-plan/1`` dict), ``text``
    (:meth:`Plan.describe`, the lines ``icr-regrasp plan`` prints), ``check``
    (the verdict of :func:`icr_regrasp.check_plan`: ``ok``, ``text``,
    ``problems``), ``moments`` (per step: the fingers' positions after it and,
    for a switch, the three contacts and the ICR sizes of the grasps before
    and after) and ``seconds``.  ``check=False`` leaves the check out
    (``check`` is null; ``POST /api/check`` gives it), so a page can show the
    plan before the verdict.

    On a hand's graph the start and goal may name their fingers
    (``{1: u, 3: w}``), the plan is ``icr-regrasp-plan/2`` (it records the
    hand), the checker also re-tests the hand's reach and separation, and for
    a planar hand ``hand`` holds the links' poses: ``start`` (the links of the
    start's fingers) and, per step, ``steps[k]`` with ``links`` (the fingers in
    contact at the end of the step, or at the switch's three-finger moment) and,
    for an align step, ``samples``: joint angles at up to ``SAMPLES`` evenly
    spaced fractions ``tau`` of its path (by L1 length, as the page plays it back).
    ``poses=False`` leaves them out (``hand.poses`` is null; ``POST
    /api/poses`` gives them: :func:`poses_answer`).
    """
    hand = sg.hand
    t0 = time.perf_counter()
    plan = ir.plan_regrasp(sg, start, goal, objective=objective)
    t1 = time.perf_counter()
    report = ir.check_plan(sg.polygon, sg.half_angle_deg, plan, hand=hand) if check else None
    t2 = time.perf_counter()
    d = plan.to_dict()
    moments = _moments(sg, d)
    t3 = time.perf_counter()
    planar = hand is not None and hand.kind == "planar"
    links = _poses(hand, d) if planar and poses else None
    t4 = time.perf_counter()
    return {"plan": d, "text": plan.describe(sg.polygon),
            "check": None if report is None else _report(report),
            "moments": moments, "num_switches": plan.num_switches,
            "travel": plan.travel,
            "seconds": {"plan": t1 - t0, "check": t2 - t1, "moments": t3 - t2, "poses": t4 - t3},
            "hand": None if hand is None else {"poses": links}}


def poses_answer(sg, plan) -> dict:
    """The links' poses of a planar hand along a plan (a dict or JSON text), as in :func:`plan_answer`.

    ``{"hand": {"poses": ...}}``; null poses for an arcs hand, ``"hand": null``
    without a hand.
    """
    if sg.hand is None:
        return {"hand": None}
    d = read_plan(plan).to_dict()
    return {"hand": {"poses": _poses(sg.hand, d) if sg.hand.kind == "planar" else None}}


def check_answer(sg, plan) -> dict:
    """The independent checker's verdict on a plan (a dict or JSON text); with the graph's hand."""
    return {"check": _report(ir.check_plan(sg.polygon, sg.half_angle_deg, plan, hand=sg.hand))}


def _report(r):
    return {"ok": bool(r.ok), "text": str(r), "problems": list(r.problems),
            "num_steps": r.num_steps, "num_grasps_tested": r.num_grasps_tested,
            "num_square_points": r.num_square_points}


def _moments(sg, d):
    hand = sg.hand is not None
    pos = {f: None for f in FINGERS}
    for f, x in d["start"].items():
        pos[int(f)] = float(x)
    out, probes = [], []     # probes: (pair, u, w); the pair is None on a free graph

    def probe(f, xf, g, xg):
        if not hand:
            return (None, xf, xg)
        return ((f, g), xf, xg) if f < g else ((g, f), xg, xf)

    for st in d["steps"]:
        if st["kind"] == "align":
            f, g = st["fingers"]
            pos[f], pos[g] = (float(x) for x in st["path"][-1])
            out.append({"kind": "align", "fingers": dict(_keys(pos))})
            mid = st["path"][len(st["path"]) // 2]
            probes.append(probe(f, mid[0], g, mid[1]))
        else:
            k, r, p = st["keep"], st["release"], st["place"]
            c, xr, xp = pos[k], pos[r], float(st["at"])
            out.append({"kind": "switch", "keep_at": c, "release_at": xr, "place_at": xp,
                        "three": {str(k): c, str(r): xr, str(p): xp}})
            probes += [probe(k, c, r, xr), probe(k, c, p, xp)]
            pos[p], pos[r] = xp, None
            out[-1]["fingers"] = dict(_keys(pos))
    if not probes:
        return out
    nodes = np.full(len(probes), -1, np.int64)
    sizes = np.zeros(len(probes))
    for pair in {q[0] for q in probes}:
        idx = [j for j, q in enumerate(probes) if q[0] == pair]
        u = np.array([probes[j][1] for j in idx], float)
        w = np.array([probes[j][2] for j in idx], float)
        if pair is None:
            nodes[idx] = sg.nodes_at(u, w)
            sizes[idx] = np.asarray(sg.icr(u, w), float).reshape(-1)
        else:
            nodes[idx] = sg.spaces[pair].nodes_at(u, w)
            sizes[idx] = np.asarray(sg.pair_view(pair).icr(u, w), float).reshape(-1)
    j = 0
    for m in out:       # the probes, in order: one per align, two per switch
        if m["kind"] == "align":
            m["node"] = _node(nodes[j])
            j += 1
        else:
            m.update(from_node=_node(nodes[j]), to_node=_node(nodes[j + 1]),
                     size_before=float(sizes[j]), size_after=float(sizes[j + 1]))
            j += 2
    return out


def along_path(path, tau):
    """The point at fraction ``tau`` of a polyline's L1 length (as the page plays a path back).

    Examples
    --------
    >>> along_path([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]], 0.75)
    [2.0, 1.0]
    """
    P = np.asarray(path, float)
    if len(P) == 1 or tau <= 0:
        return P[0].tolist()
    seg = np.abs(np.diff(P, axis=0)).sum(axis=1)
    tot = float(seg.sum())
    if tau >= 1 or tot == 0:
        return P[-1].tolist()
    want = tau * tot
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    k = min(int(np.searchsorted(cum, want, side="left")) - 1, len(seg) - 1)
    k = max(k, 0)
    f = (want - cum[k]) / seg[k] if seg[k] > 0 else 1.0
    return (P[k] + f * (P[k + 1] - P[k])).tolist()


def _poses(hand, d):
    """Links of a planar hand's fingers in contact: at the start and after every step.

    An align step gets joint angles at ``n + 1`` evenly spaced fractions of
    its path, ``n`` growing with its length (one more per ``SAMPLE_STEP``
    of L, at most ``SAMPLES - 1``), so the page can play the links back smoothly.  Each
    contact's inverse kinematics is solved once.
    """
    L = hand.perimeter
    memo = {}

    def angles(f, x):
        key = (f, float(np.mod(x, L)))
        if key not in memo:
            memo[key] = _angles(hand, f, key[1])
        return memo[key]

    def chain(f, x):
        return _links(hand, f, angles(f, x))

    pos = {int(f): float(x) for f, x in d["start"].items()}
    out = {"start": {str(f): chain(f, x) for f, x in pos.items()}, "steps": []}
    for st in d["steps"]:
        if st["kind"] == "align":
            f, g = st["fingers"]
            path = np.asarray(st["path"], float)
            length = float(np.abs(np.diff(path, axis=0)).sum()) if len(path) > 1 else 0.0
            n = int(min(SAMPLES - 1, max(1, math.ceil(length / (SAMPLE_STEP * L)))))
            samples = []
            for tau in np.linspace(0.0, 1.0, n + 1).tolist():
                xf, xg = along_path(st["path"], tau)
                samples.append({"tau": tau, "angles": {str(f): angles(f, xf),
                                                       str(g): angles(g, xg)}})
            xf, xg = st["path"][-1]
            pos[f], pos[g] = float(xf), float(xg)
            out["steps"].append({"links": {str(f): chain(f, xf), str(g): chain(g, xg)},
                                 "samples": samples})
        else:
            k, r, p = st["keep"], st["release"], st["place"]
            three = {k: pos[k], r: pos[r], p: float(st["at"])}
            out["steps"].append({"links": {str(h): chain(h, x) for h, x in three.items()}})
            pos[p] = float(st["at"])
            pos.pop(r, None)
    return out


def _node(v):
    return None if v < 0 else int(v)


def _keys(pos):
    return ((str(f), x) for f, x in pos.items())


# ----------------------------------------------------------------- state
class _Entry:
    __slots__ = ("error", "hand", "lock", "sg")

    def __init__(self, hand=None):
        self.sg = None
        self.error = None
        self.hand = hand or {}      # {"hand_id", "name"} of the graph's hand ({} without one)
        self.lock = threading.RLock()


class Explorer:
    """The state of one explore server: shapes, hands and graphs in small LRU caches.

    Parameters
    ----------
    default_shape : str or Polygon
        The shape the page opens with (the server may read it from a file:
        the command line names it, not a client).
    default_half_angle : float
    hand : str, path, dict or None
        The hand the page opens with: an ``icr-regrasp-hand/1`` file (read
        here: the command line names it) or its JSON object; validated for the
        default shape.  Requests that name no hand (neither ``hand`` nor
        ``hand_id``) use it.
    hand_name : str, optional
        The name the page shows for ``hand`` (default: the file's path, or
        ``"hand"`` for a JSON object).
    max_edges : int
        Refuse polygons with more edges.
    max_upload_bytes : int
        Refuse shape and hand content (and request bodies) larger than this.
    cache_size : int
        Switching graphs kept (least recently used dropped first).
    """

    def __init__(self, default_shape=DEFAULT_SHAPE, default_half_angle=DEFAULT_HALF_ANGLE, *,
                 hand=None, hand_name=None, max_edges=MAX_EDGES, max_upload_bytes=MAX_UPLOAD_BYTES,
                 cache_size=8):
        self.max_edges = int(max_edges)
        self.max_upload_bytes = int(max_upload_bytes)
        self.cache_size = int(cache_size)
        self.default_half_angle = float(default_half_angle)
        self._lock = threading.Lock()
        self._shapes = OrderedDict()   # shape_id -> Polygon
        self._graphs = OrderedDict()   # (shape_id, angle, hand_id) -> _Entry
        self._hands = OrderedDict()    # hand_id -> (description, name)
        self._bound = OrderedDict()    # (shape_id, hand_id) -> Hand bound to that shape
        P = ir.load_shape(default_shape)
        check_size(P, self.max_edges)
        self.default_shape_id = self._remember(P)
        self.default_hand_id = None
        if hand is not None:
            if isinstance(hand, dict):
                spec = {"text": json.dumps(hand), "filename": hand_name or "hand"}
            else:
                path = Path(os.fspath(hand))
                try:
                    spec = {"text": path.read_text(encoding="utf-8"),
                            "filename": hand_name or str(hand)}
                except FileNotFoundError:
                    raise ir.InvalidInputError(f"hand file not found: {str(hand)!r}") from None
                except (OSError, UnicodeDecodeError) as err:
                    raise ir.InvalidInputError(f"cannot read hand file {str(hand)!r}: {err}") \
                        from None
            self.default_hand_id = self._remember_hand(self.default_shape_id, P, spec,
                                                       max_bytes=max(self.max_upload_bytes,
                                                                     64 << 20))

    # ---------------------------------------------------------- caches
    def _remember(self, P) -> str:
        sid = shape_id_of(P)
        with self._lock:
            self._shapes[sid] = self._shapes.pop(sid, P)
            while len(self._shapes) > max(64, 4 * self.cache_size):
                old = next(iter(self._shapes))
                if old == getattr(self, "default_shape_id", None):
                    self._shapes.move_to_end(old)
                    old = next(iter(self._shapes))
                self._shapes.pop(old)
        return sid

    def _remember_hand(self, sid, P, spec, *, max_bytes=None) -> str:
        data, name, hand = hand_from_spec(spec, P, max_bytes=max_bytes or self.max_upload_bytes)
        hid = hand_id_of(data)
        with self._lock:
            self._hands[hid] = self._hands.pop(hid, (data, name))
            while len(self._hands) > 64:
                old = next(iter(self._hands))
                if old == self.default_hand_id:
                    self._hands.move_to_end(old)
                    old = next(iter(self._hands))
                self._hands.pop(old)
            self._keep_bound((sid, hid), hand)
        return hid

    def _keep_bound(self, key, hand):
        self._bound[key] = hand
        self._bound.move_to_end(key)
        while len(self._bound) > 4 * self.cache_size:
            self._bound.popitem(last=False)

    def _polygon(self, body):
        if "shape" in body and body["shape"] is not None:
            P = polygon_from_spec(body["shape"], max_edges=self.max_edges,
                                  max_bytes=self.max_upload_bytes)
            return self._remember(P), P
        sid = body.get("shape_id", self.default_shape_id)
        if not isinstance(sid, str):
            raise ExploreError(f"'shape_id' must be a string, got {_type(sid)}")
        with self._lock:
            P = self._shapes.get(sid)
            if P is not None:
                self._shapes.move_to_end(sid)
        if P is None:
            raise ExploreError(f"unknown shape_id {sid[:40]!r}: load the shape again "
                               "(POST /api/graph with 'shape')", status=404, kind="UnknownShape")
        return sid, P

    def _hand(self, body, sid, P):
        """``(hand_id, name, Hand bound to P)`` of a request, or ``(None, None, None)``.

        ``"hand": null`` or ``"hand_id": null`` is no hand; ``"hand": {...}``
        an uploaded hand; ``"hand_id"`` one uploaded before; neither: the
        server's default hand (``--hand``), if any.
        """
        if "hand" in body:
            if body["hand"] is None:
                return None, None, None
            hid = self._remember_hand(sid, P, body["hand"])
        elif "hand_id" in body:
            hid = body["hand_id"]
            if hid is None:
                return None, None, None
            if not isinstance(hid, str):
                raise ExploreError(f"'hand_id' must be a string or null, got {_type(hid)}")
        else:
            hid = self.default_hand_id
            if hid is None:
                return None, None, None
        with self._lock:
            known = self._hands.get(hid)
            hand = self._bound.get((sid, hid))
            if known is not None:
                self._hands.move_to_end(hid)
        if known is None:
            raise ExploreError(f"unknown hand_id {hid[:40]!r}: upload the hand again "
                               "(with 'hand')", status=404, kind="UnknownHand")
        data, name = known
        if hand is None:         # the same hand on another shape: read it for that shape
            hand = Hand.from_dict(data, P, source=f"{name} (for {P.name})")
            with self._lock:
                self._keep_bound((sid, hid), hand)
        return hid, name, hand

    def _angle(self, body) -> float:
        a = body.get("half_angle_deg", self.default_half_angle)
        if not _is_num(a):
            raise ExploreError(f"'half_angle_deg' must be a number, got {_type(a)}")
        a = float(a)
        if not 0.0 < a < 90.0:
            raise ExploreError(f"'half_angle_deg' must be in (0, 90) degrees, got {a:g}")
        return round(a, 6)

    def _entry(self, body):
        """``(shape_id, entry)`` with the graph built (once, whoever asks first)."""
        if not isinstance(body, dict):
            raise ExploreError(f"the request body must be a JSON object, got {_type(body)}")
        sid, P = self._polygon(body)
        a = self._angle(body)
        hid, name, hand = self._hand(body, sid, P)
        key = (sid, a, hid)
        with self._lock:
            e = self._graphs.get(key)
            if e is None:
                e = self._graphs[key] = _Entry({"hand_id": hid, "name": name} if hid else None)
            self._graphs.move_to_end(key)
            while len(self._graphs) > self.cache_size:
                self._graphs.popitem(last=False)
        with e.lock:
            if e.sg is None:
                e.sg = ir.switching_graph(P, a, hand=hand, max_edges=self.max_edges)
        return sid, e

    # ---------------------------------------------------------- answers
    def info(self) -> dict:
        """Defaults, limits and the built-in shapes (``GET /api/info``)."""
        hand = None
        if self.default_hand_id is not None:
            data, name = self._hands[self.default_hand_id]
            hand = {"hand_id": self.default_hand_id, "name": name,
                    "kind": data.get("kind", "arcs")}
        return {"version": ir.__version__, "builtins": BUILTINS,
                "default": {"shape_id": self.default_shape_id,
                            "half_angle_deg": self.default_half_angle,
                            "hand_id": self.default_hand_id},
                "limits": {"max_edges": self.max_edges,
                           "max_upload_bytes": self.max_upload_bytes},
                "formats": list(_FORMATS), "hand": hand}

    def graph(self, body) -> dict:
        """``POST /api/graph``: build (or reuse) a graph; see :func:`graph_answer`."""
        t0 = time.perf_counter()
        sid, e = self._entry(body)
        with e.lock:
            out = graph_answer(e.sg, sid, e.hand)
        out["seconds"] = time.perf_counter() - t0
        return out

    def grasp(self, body) -> dict:
        """``POST /api/grasp``: ``u``, ``w`` (and ``fingers`` with a hand) → :func:`grasp_answer`."""
        sid, e = self._entry(body)
        u, w = _num(body, "u"), _num(body, "w")
        with e.lock:
            return dict(grasp_answer(e.sg, u, w, body.get("fingers")), shape_id=sid)

    def plan(self, body) -> dict:
        """``POST /api/plan``: ``start``, ``goal``, ``objective`` → :func:`plan_answer`."""
        sid, e = self._entry(body)
        named = e.sg.hand is not None     # a hand's grasps name their fingers
        start, goal = _grasp_arg(body, "start", named), _grasp_arg(body, "goal", named)
        objective = body.get("objective", "fewest")
        if objective not in ("fewest", "robust"):
            raise ExploreError(f"'objective' must be 'fewest' or 'robust', got {objective!r}"[:200])
        check, poses = body.get("check", True), body.get("poses", True)
        for key, v in (("check", check), ("poses", poses)):
            if not isinstance(v, bool):
                raise ExploreError(f"'{key}' must be true or false, got {_type(v)}")
        with e.lock:
            return dict(plan_answer(e.sg, start, goal, objective, check=check, poses=poses),
                        shape_id=sid)

    def check(self, body) -> dict:
        """``POST /api/check``: the checker's verdict on ``plan`` (a plan dict)."""
        sid, e = self._entry(body)
        plan = body.get("plan")
        if not isinstance(plan, (dict, str)):
            raise ExploreError("'plan' must be an icr-regrasp-plan/1 object")
        with e.lock:
            return dict(check_answer(e.sg, plan), shape_id=sid)

    def poses(self, body) -> dict:
        """``POST /api/poses``: a planar hand's links along ``plan`` (:func:`poses_answer`)."""
        sid, e = self._entry(body)
        plan = body.get("plan")
        if not isinstance(plan, (dict, str)):
            raise ExploreError("'plan' must be an icr-regrasp-plan/2 object")
        with e.lock:
            return dict(poses_answer(e.sg, plan), shape_id=sid)

    def example(self, body) -> dict:
        """``POST /api/example``: a start and a goal a few switches apart (or null).

        With a hand they name their fingers: ``{"1": u, "3": w}``.
        """
        sid, e = self._entry(body)
        with e.lock:
            if e.sg.hand is not None:
                q = example_query(e.sg, min_switches=2) or \
                    example_query(e.sg, min_switches=1)
                if q is None:
                    return {"shape_id": sid, "start": None, "goal": None}
                return {"shape_id": sid,
                        "start": {str(f): float(x) for f, x in q[0].items()},
                        "goal": {str(f): float(x) for f, x in q[1].items()}}
            q = ir.example_query(e.sg, min_switches=2) or ir.example_query(e.sg, min_switches=1)
        return {"shape_id": sid, "start": None if q is None else list(map(float, q[0])),
                "goal": None if q is None else list(map(float, q[1]))}


# ----------------------------------------------------------------- helpers
def _is_num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _num(body, key) -> float:
    if key not in body:
        raise ExploreError(f"missing field {key!r}")
    x = body[key]
    if not _is_num(x):
        raise ExploreError(f"'{key}' must be a finite number, got {_type(x)}")
    return float(x)


def _grasp_arg(body, key, named=False):
    """A grasp ``[u, w]``; with a hand also ``{"f": u, "g": w}`` naming two fingers."""
    if key not in body:
        raise ExploreError(f"missing field {key!r} (a grasp [u, w])")
    x = body[key]
    if named and isinstance(x, dict):
        if not (len(x) == 2 and all(k in ("1", "2", "3") for k in x)
                and all(_is_num(c) for c in x.values())):
            raise ExploreError(f"'{key}' must name two different fingers of 1, 2, 3 with finite "
                               f"positions, e.g. {{\"1\": 12.5, \"3\": 40.0}}")
        return {int(f): float(c) for f, c in x.items()}
    if not (isinstance(x, list) and len(x) == 2 and all(_is_num(c) for c in x)):
        hint = " or {finger: position} for two fingers" if named else ""
        raise ExploreError(f"'{key}' must be a grasp [u, w] of two finite numbers{hint}")
    return float(x[0]), float(x[1])


def _type(x) -> str:
    return "null" if x is None else {bool: "a boolean", str: "a string", list: "a list",
                                     dict: "an object"}.get(type(x), type(x).__name__)


def _bytes(n) -> str:
    return f"{n / (1 << 20):.1f} MB" if n >= (1 << 20) else f"{n / 1024:.0f} kB"
