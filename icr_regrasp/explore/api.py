"""The JSON answers of ``icr-regrasp explore``, as plain functions (no server needed).

:class:`Explorer` holds the shapes and switching graphs of one server in small
caches keyed by content (a hash of the vertices, and the half-angle), so two
tabs asking about the same shape share the work and cannot change each
other's state: a cached graph is never modified by a request, and every
computation on one graph runs under that graph's lock (the library fills its
per-graph caches lazily).  The methods take the decoded JSON body of a
request (a dict) and return a JSON-ready dict; bad input raises
:class:`ExploreError` (or an :class:`~icr_regrasp.errors.IcrRegraspError`),
whose message is what the page shows.

The pure functions :func:`graph_answer`, :func:`grasp_answer` and
:func:`plan_answer` turn a :class:`~icr_regrasp.switching.SwitchingGraph` into
those answers.  Every answer carries ``"hand": null`` (a hand overlay may be
added to it later).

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
import math
import re
import threading
import time
from collections import OrderedDict

import numpy as np

import icr_regrasp as ir
from icr_regrasp.grasps import KIND_NAMES, check_size

__all__ = [
    "BUILTINS",
    "DEFAULT_HALF_ANGLE",
    "DEFAULT_SHAPE",
    "ExploreError",
    "Explorer",
    "check_answer",
    "graph_answer",
    "grasp_answer",
    "plan_answer",
    "polygon_from_spec",
    "shape_id_of",
]

DEFAULT_SHAPE = "builtin:star-128"
DEFAULT_HALF_ANGLE = 20.0
MAX_EDGES = 1000             # polygons larger than this are refused (``--max-edges``)
MAX_UPLOAD_BYTES = 1 << 20   # shape uploads and request bodies (``--max-upload``)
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
    r"""A :class:`~icr_regrasp.polygon.Polygon` from a client's shape description.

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


# ----------------------------------------------------------------- answers
def graph_answer(sg, shape_id=None) -> dict:
    """The polygon, the graph summary and the geometry the page draws.

    ``geometry.pieces`` holds every convex piece as flat arrays: ``node[k]``,
    ``counts[k]`` (vertices of piece ``k``) and ``coords``: the ``u, w`` pairs of
    all pieces' vertices in order, as base64 of little-endian float32 (for
    drawing; compact and quick to send and decode).  ``nodes`` lists each node with its
    projections (``u_arcs``, ``w_arcs``), component, area and a ``label``
    point strictly inside it; ``edges`` the switching edges with their overlaps.
    """
    P, G, N = sg.polygon, sg.grasps, sg.nodes
    L = P.perimeter
    counts = G.counts[: G.num_pieces].astype(int)
    V = G.vertices
    mask = np.arange(V.shape[1])[None, :] < counts[:, None]
    coords = base64.b64encode(V[mask].astype("<f4").tobytes()).decode("ascii")
    areas = G.areas
    nodes = []
    for v, d in sg.graph.nodes(data=True):
        ks = N.node_pieces[v]
        k = int(ks[np.argmax(areas[ks])])
        label = np.nanmean(V[k, : counts[k]], axis=0)
        nodes.append({"id": int(v), "area": float(d["area"]), "component": sg.component_of(v),
                      "num_pieces": len(ks), "wraps": bool(N.wraps[v]),
                      "u_arcs": d["u_arcs"], "w_arcs": d["w_arcs"],
                      "degree": int(sg.graph.degree[v]),
                      "label": [float(label[0]), float(label[1])]})
    edges = [{"a": int(a), "b": int(b), "axes": d["axes"], "u_overlap": d["u_overlap"],
              "w_overlap": d["w_overlap"]} for a, b, d in sg.graph.edges(data=True)]
    return {
        "shape_id": shape_id or shape_id_of(P),
        "polygon": {"name": P.name, "vertices": P.vertices.tolist(),
                    "cumulative": P.cumulative.tolist(), "perimeter": L,
                    "normals": P.normals.tolist()},
        "half_angle_deg": float(sg.half_angle_deg),
        "summary": {"n": P.n, "num_pieces": int(G.num_pieces), "num_nodes": sg.num_nodes,
                    "num_edges": sg.num_edges, "num_components": sg.num_components,
                    "time_nodes": sg.timings["nodes"], "time_edges": sg.timings["edges"]},
        "geometry": {"pieces": {"node": N.piece_node.astype(int).tolist(),
                                "counts": counts.tolist(), "coords": coords},
                     "nodes": nodes, "edges": edges},
        "hand": None,
    }


def _contact(P, x):
    e, f, px, py = P.contact(x)
    return {"at": float(np.mod(x, P.perimeter)), "edge": e, "fraction": f, "x": px, "y": py,
            "normal": P.normals[e].tolist()}


def grasp_answer(sg, u, w) -> dict:
    """Membership and ICR size of the grasp ``(u, w)`` (finger 1 at ``u``, finger 2 at ``w``).

    ``force_closure`` is the pieces' answer (:meth:`SwitchingGraph.node_at`),
    ``direct_test`` the cone test of :func:`icr_regrasp.is_force_closure`;
    ``icr_size`` is ``s`` with the independent contact regions ``u ± s`` and
    ``w ± s`` (``regions``).  Not being force closure is an answer, not an error.
    """
    P = sg.polygon
    L = P.perimeter
    u, w = float(np.mod(u, L)), float(np.mod(w, L))
    node = sg.node_at(u, w)
    mirror = sg.node_at(w, u)
    direct = bool(ir.is_force_closure(P, u, w, sg.half_angle_deg))
    k = int(sg.grasps.locate(u, w))
    size = float(sg.icr(u, w)) if node is not None else 0.0
    size = size if math.isfinite(size) else L / 2
    out = {"u": u, "w": w, "force_closure": node is not None, "direct_test": direct,
           "node": node, "mirror_node": mirror,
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


def plan_answer(sg, start, goal, objective="fewest") -> dict:
    """Plan a regrasp, describe it as the CLI prints it and check it independently.

    Returns ``plan`` (the ``icr-regrasp-plan/1`` dict), ``text``
    (:meth:`Plan.describe`, the lines ``icr-regrasp plan`` prints), ``check``
    (the verdict of :func:`icr_regrasp.check_plan`: ``ok``, ``text``,
    ``problems``), ``moments`` (per step: the fingers' positions after it and,
    for a switch, the three contacts and the ICR sizes of the grasps before
    and after) and ``seconds``.
    """
    t0 = time.perf_counter()
    plan = ir.plan_regrasp(sg, start, goal, objective=objective)
    t1 = time.perf_counter()
    report = ir.check_plan(sg.polygon, sg.half_angle_deg, plan)
    t2 = time.perf_counter()
    d = plan.to_dict()
    return {"plan": d, "text": plan.describe(sg.polygon), "check": _report(report),
            "moments": _moments(sg, d), "num_switches": plan.num_switches,
            "travel": plan.travel, "seconds": {"plan": t1 - t0, "check": t2 - t1},
            "hand": None}


def check_answer(sg, plan) -> dict:
    """The independent checker's verdict on a plan (a dict or JSON text)."""
    return {"check": _report(ir.check_plan(sg.polygon, sg.half_angle_deg, plan))}


def _report(r):
    return {"ok": bool(r.ok), "text": str(r), "problems": list(r.problems),
            "num_steps": r.num_steps, "num_grasps_tested": r.num_grasps_tested,
            "num_square_points": r.num_square_points}


def _moments(sg, d):
    pos = {1: float(d["start"]["1"]), 2: float(d["start"]["2"]), 3: None}
    out, probes = [], []
    for st in d["steps"]:
        if st["kind"] == "align":
            f, g = st["fingers"]
            pos[f], pos[g] = (float(x) for x in st["path"][-1])
            out.append({"kind": "align", "fingers": dict(_keys(pos))})
            probes.append(st["path"][len(st["path"]) // 2])
        else:
            k, r, p = st["keep"], st["release"], st["place"]
            c, xr, xp = pos[k], pos[r], float(st["at"])
            out.append({"kind": "switch", "keep_at": c, "release_at": xr, "place_at": xp,
                        "three": {str(k): c, str(r): xr, str(p): xp}})
            probes += [(c, xr), (c, xp)]
            pos[p], pos[r] = xp, None
            out[-1]["fingers"] = dict(_keys(pos))
    if not probes:
        return out
    q = np.asarray(probes, float)
    nodes = sg.nodes_at(q[:, 0], q[:, 1])
    sizes = np.asarray(sg.icr(q[:, 0], q[:, 1]), float).reshape(-1)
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


def _node(v):
    return None if v < 0 else int(v)


def _keys(pos):
    return ((str(f), x) for f, x in pos.items())


# ----------------------------------------------------------------- state
class _Entry:
    __slots__ = ("error", "lock", "sg")

    def __init__(self):
        self.sg = None
        self.error = None
        self.lock = threading.RLock()


class Explorer:
    """The state of one explore server: shapes and graphs in small LRU caches.

    Parameters
    ----------
    default_shape : str or Polygon
        The shape the page opens with (the server may read it from a file:
        the command line names it, not a client).
    default_half_angle : float
    max_edges : int
        Refuse polygons with more edges.
    max_upload_bytes : int
        Refuse shape content (and request bodies) larger than this.
    cache_size : int
        Switching graphs kept (least recently used dropped first).
    """

    def __init__(self, default_shape=DEFAULT_SHAPE, default_half_angle=DEFAULT_HALF_ANGLE, *,
                 max_edges=MAX_EDGES, max_upload_bytes=MAX_UPLOAD_BYTES, cache_size=8):
        self.max_edges = int(max_edges)
        self.max_upload_bytes = int(max_upload_bytes)
        self.cache_size = int(cache_size)
        self.default_half_angle = float(default_half_angle)
        self._lock = threading.Lock()
        self._shapes = OrderedDict()   # shape_id -> Polygon
        self._graphs = OrderedDict()   # (shape_id, angle) -> _Entry
        P = ir.load_shape(default_shape)
        check_size(P, self.max_edges)
        self.default_shape_id = self._remember(P)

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
        key = (sid, a)
        with self._lock:
            e = self._graphs.get(key)
            if e is None:
                e = self._graphs[key] = _Entry()
            self._graphs.move_to_end(key)
            while len(self._graphs) > self.cache_size:
                self._graphs.popitem(last=False)
        with e.lock:
            if e.sg is None:
                e.sg = ir.switching_graph(P, a, max_edges=self.max_edges)
        return sid, e

    # ---------------------------------------------------------- answers
    def info(self) -> dict:
        """Defaults, limits and the built-in shapes (``GET /api/info``)."""
        return {"version": ir.__version__, "builtins": BUILTINS,
                "default": {"shape_id": self.default_shape_id,
                            "half_angle_deg": self.default_half_angle},
                "limits": {"max_edges": self.max_edges,
                           "max_upload_bytes": self.max_upload_bytes},
                "formats": list(_FORMATS), "hand": None}

    def graph(self, body) -> dict:
        """``POST /api/graph``: build (or reuse) a graph; see :func:`graph_answer`."""
        t0 = time.perf_counter()
        sid, e = self._entry(body)
        with e.lock:
            out = graph_answer(e.sg, sid)
        out["seconds"] = time.perf_counter() - t0
        return out

    def grasp(self, body) -> dict:
        """``POST /api/grasp``: ``u``, ``w`` → :func:`grasp_answer`."""
        sid, e = self._entry(body)
        u, w = _num(body, "u"), _num(body, "w")
        with e.lock:
            return dict(grasp_answer(e.sg, u, w), shape_id=sid)

    def plan(self, body) -> dict:
        """``POST /api/plan``: ``start``, ``goal``, ``objective`` → :func:`plan_answer`."""
        sid, e = self._entry(body)
        start, goal = _pair(body, "start"), _pair(body, "goal")
        objective = body.get("objective", "fewest")
        if objective not in ("fewest", "robust"):
            raise ExploreError(f"'objective' must be 'fewest' or 'robust', got {objective!r}"[:200])
        with e.lock:
            return dict(plan_answer(e.sg, start, goal, objective), shape_id=sid)

    def check(self, body) -> dict:
        """``POST /api/check``: the checker's verdict on ``plan`` (a plan dict)."""
        sid, e = self._entry(body)
        plan = body.get("plan")
        if not isinstance(plan, (dict, str)):
            raise ExploreError("'plan' must be an icr-regrasp-plan/1 object")
        with e.lock:
            return dict(check_answer(e.sg, plan), shape_id=sid)

    def example(self, body) -> dict:
        """``POST /api/example``: a start and a goal a few switches apart (or null)."""
        sid, e = self._entry(body)
        with e.lock:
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


def _pair(body, key):
    if key not in body:
        raise ExploreError(f"missing field {key!r} (a grasp [u, w])")
    x = body[key]
    if not (isinstance(x, list) and len(x) == 2 and all(_is_num(c) for c in x)):
        raise ExploreError(f"'{key}' must be a grasp [u, w] of two finite numbers")
    return float(x[0]), float(x[1])


def _type(x) -> str:
    return "null" if x is None else {bool: "a boolean", str: "a string", list: "a list",
                                     dict: "an object"}.get(type(x), type(x).__name__)


def _bytes(n) -> str:
    return f"{n / (1 << 20):.1f} MB" if n >= (1 << 20) else f"{n / 1024:.0f} kB"
