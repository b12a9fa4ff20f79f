"""The state of one explore server: shapes, hands and switching graphs in small LRU caches.

:class:`Explorer` keys its caches by content (a hash of the vertices, the
half-angle, a hash of the hand), so two tabs asking about the same shape share
the work and cannot change each other's state: a cached graph is never modified
by a request, and every computation on one graph runs under that graph's lock
(the library fills its per-graph caches lazily).  Its methods, one per route,
take the decoded JSON body of a request (a dict) and return a JSON-ready dict
(:mod:`icr_regrasp.explore.answers`, :mod:`icr_regrasp.explore.plans`).
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict

from .. import __version__
from ..graph.build import switching_graph
from ..grasp.pieces import check_size
from ..hand.model import Hand
from ..io.shapefiles import SHAPE_FORMATS, load_shape
from . import DEFAULT_HALF_ANGLE, DEFAULT_SHAPE, MAX_EDGES, MAX_UPLOAD_BYTES
from .answers import example_answer, graph_answer, grasp_answer
from .fields import (
    ExploreError,
    angle_field,
    flag_field,
    grasp_field,
    number_field,
    objective_field,
    type_name,
)
from .plans import check_answer, plan_answer, poses_answer
from .specs import BUILTINS, hand_file_spec, hand_from_spec, hand_id_of, polygon_from_spec, shape_id_of

__all__ = ["Explorer"]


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

    Examples
    --------
    >>> ex = Explorer("builtin:rectangle", 10)
    >>> ex.info()["default"]["half_angle_deg"], ex.graph({})["summary"]["num_nodes"]
    (10.0, 4)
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
        P = load_shape(default_shape)
        check_size(P, self.max_edges)
        self.default_shape_id = self._remember(P)
        self.default_hand_id = None
        if hand is not None:
            self.default_hand_id = self._remember_hand(
                self.default_shape_id, P, hand_file_spec(hand, hand_name),
                max_bytes=max(self.max_upload_bytes, 64 << 20))

    # ---------------------------------------------------------- the routes
    def info(self) -> dict:
        """Defaults, limits and the built-in shapes (``GET /api/info``)."""
        hand = None
        if self.default_hand_id is not None:
            data, name = self._hands[self.default_hand_id]
            hand = {"hand_id": self.default_hand_id, "name": name,
                    "kind": data.get("kind", "arcs")}
        return {"version": __version__, "builtins": BUILTINS,
                "default": {"shape_id": self.default_shape_id,
                            "half_angle_deg": self.default_half_angle,
                            "hand_id": self.default_hand_id},
                "limits": {"max_edges": self.max_edges,
                           "max_upload_bytes": self.max_upload_bytes},
                "formats": list(SHAPE_FORMATS), "hand": hand}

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
        u, w = number_field(body, "u"), number_field(body, "w")
        with e.lock:
            return dict(grasp_answer(e.sg, u, w, body.get("fingers")), shape_id=sid)

    def plan(self, body) -> dict:
        """``POST /api/plan``: ``start``, ``goal``, ``objective`` → :func:`plan_answer`."""
        sid, e = self._entry(body)
        named = e.sg.hand is not None     # a hand's grasps name their fingers
        start, goal = grasp_field(body, "start", named), grasp_field(body, "goal", named)
        objective = objective_field(body)
        check, poses = flag_field(body, "check"), flag_field(body, "poses")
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

        With a hand they name their fingers: ``{"1": u, "3": w}`` (:func:`example_answer`).
        """
        sid, e = self._entry(body)
        with e.lock:
            return {"shape_id": sid, **example_answer(e.sg)}

    # ---------------------------------------------------------- the caches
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
        """``(shape_id, Polygon)`` of a request: ``shape`` (read and kept) or ``shape_id``."""
        if "shape" in body and body["shape"] is not None:
            P = polygon_from_spec(body["shape"], max_edges=self.max_edges,
                                  max_bytes=self.max_upload_bytes)
            return self._remember(P), P
        sid = body.get("shape_id", self.default_shape_id)
        if not isinstance(sid, str):
            raise ExploreError(f"'shape_id' must be a string, got {type_name(sid)}")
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
                raise ExploreError(f"'hand_id' must be a string or null, got {type_name(hid)}")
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

    def _entry(self, body):
        """``(shape_id, entry)`` with the graph built (once, whoever asks first)."""
        if not isinstance(body, dict):
            raise ExploreError(f"the request body must be a JSON object, got {type_name(body)}")
        sid, P = self._polygon(body)
        a = angle_field(body, self.default_half_angle)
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
                e.sg = switching_graph(P, a, hand=hand, max_edges=self.max_edges)
        return sid, e


class _Entry:
    """One cached graph: built once under its lock, with the name and id of its hand."""

    __slots__ = ("error", "hand", "lock", "sg")

    def __init__(self, hand=None):
        self.sg = None
        self.error = None
        self.hand = hand or {}      # {"hand_id", "name"} of the graph's hand ({} without one)
        self.lock = threading.RLock()
