"""The switching graph: nodes joined when their projections overlap.

Nodes ``a`` and ``b`` are joined iff their projections on the u axis, or on
the w axis, overlap in an arc of positive length.  The overlaps are found
with the paper's sweep over interval endpoints (endpoints sorted, a heap of
the active intervals keyed by the high endpoint): ``O(m log m + m k)``.
Arcs that cross the seam are split into two intervals of ``[0, L]`` first.
"""

from __future__ import annotations

import heapq
import time
from functools import cached_property

import networkx as nx
import numpy as np

from ..core.errors import InternalError, InvalidInputError
from ..geometry.arcs import merge_on_circle
from ..geometry.polygon import Polygon
from ..grasp.icr import icr_size
from ..grasp.nodes import NodeSet
from ..grasp.pieces import MAX_EDGES, grasp_set
from ..io.shapefiles import load_shape

__all__ = ["GraphBase", "NodeLookup", "SwitchingGraph", "switching_graph", "sweep_overlaps", "AXES"]

AXES = ("u", "w")


def sweep_overlaps(arcs, L, eps):
    """Pairs of labels whose arcs overlap in positive length, by a sweep.

    Parameters
    ----------
    arcs : list of list of (start, end)
        Arcs per label, as returned by :func:`icr_regrasp.geometry.torus.merge_arcs`.
    L : float
        Circumference of the circle.
    eps : float
        Overlaps of length ``<= eps`` do not count.

    Returns
    -------
    dict
        ``{(a, b): [(start, end), ...]}`` with ``a < b``, the overlap arcs
        merged (an overlap across the seam is one arc with ``end > L``).

    Examples
    --------
    >>> sweep_overlaps([[(0.0, 2.0)], [(1.0, 3.0)], [(9.0, 10.5)]], 10.0, 1e-9)
    {(0, 1): [(1.0, 2.0)], (0, 2): [(0.0, 0.5)]}
    """
    items = []
    for lab, alist in enumerate(arcs):
        for s, e in alist:
            if e > L + eps:
                items.append((s, L, lab))
                items.append((0.0, e - L, lab))
            else:
                items.append((s, min(e, L), lab))
    items = [it for it in items if it[1] - it[0] > eps]
    items.sort()
    active = []  # heap of (hi, lo, label)
    pieces = {}
    for lo, hi, lab in items:
        while active and active[0][0] <= lo + eps:
            heapq.heappop(active)
        for ahi, _alo, alab in active:
            if alab != lab:
                top = min(hi, ahi)
                if top - lo > eps:
                    key = (alab, lab) if alab < lab else (lab, alab)
                    pieces.setdefault(key, []).append((lo, top))
        heapq.heappush(active, (hi, lo, lab))
    out = {}
    for key in sorted(pieces):
        out[key] = merge_on_circle(pieces[key], L, eps)
    return out


class GraphBase:
    """What every switching graph shares: the polygon, the graph, components, one declared cache.

    Subclasses set :attr:`CACHE_KEYS` and the attributes ``polygon``,
    ``grasps`` and ``graph`` (a :class:`networkx.Graph` on nodes ``0 … m-1``).
    """

    #: the keys of the declared cache and what each holds (set by each subclass)
    CACHE_KEYS: dict = {}

    def cache(self, key: str) -> dict:
        """The cache dict of ``key`` (one of :attr:`CACHE_KEYS`), created empty on first use.

        Examples
        --------
        >>> sg = switching_graph(load_shape("builtin:rectangle"), half_angle_deg=10)
        >>> sg.cache("voronoi")
        {}
        >>> sg.cache("nonsense")
        Traceback (most recent call last):
        ...
        icr_regrasp.core.errors.InternalError: undeclared cache key 'nonsense'; declared: ...
        """
        if key not in self.CACHE_KEYS:
            raise InternalError(f"undeclared cache key {key!r}; declared: {sorted(self.CACHE_KEYS)}")
        return self._cache.setdefault(key, {})

    def clear_cache(self, key=None) -> None:
        """Empty the cache (every key, or only ``key``)."""
        if key is None:
            self._cache.clear()
        else:
            self.cache(key).clear()

    @property
    def perimeter(self) -> float:
        return self.polygon.perimeter

    @property
    def half_angle_deg(self) -> float:
        return self.grasps.half_angle_deg

    @property
    def num_nodes(self) -> int:
        return self.graph.number_of_nodes()

    @property
    def num_edges(self) -> int:
        return self.graph.number_of_edges()

    @cached_property
    def components(self) -> list:
        """Connected components of the switching graph, as sorted lists of nodes."""
        return sorted((sorted(c) for c in nx.connected_components(self.graph)), key=lambda c: c[0])

    @property
    def num_components(self) -> int:
        return len(self.components)

    @cached_property
    def _component_of(self) -> dict:
        return {v: k for k, comp in enumerate(self.components) for v in comp}

    def component_of(self, node: int) -> int:
        """Index (into :attr:`components`) of the component holding ``node``."""
        return self._component_of[node]

    def table_row(self) -> dict:
        """The paper's Table I row: #node, #edge, #CC and the two times (seconds)."""
        return {"shape": self.polygon.name, "n": self.polygon.n,
                "half_angle_deg": self.half_angle_deg, "num_nodes": self.num_nodes,
                "num_edges": self.num_edges, "num_components": self.num_components,
                "time_nodes": self.timings["nodes"], "time_edges": self.timings["edges"]}


class NodeLookup:
    """Node lookup and sizes of a graph whose nodes are connected sets of pieces.

    For classes with ``grasps`` (a :class:`~icr_regrasp.grasp.pieces.GraspSet`) and
    ``nodes`` (a :class:`~icr_regrasp.grasp.nodes.NodeSet`): :class:`SwitchingGraph`
    and the per-pair views of a hand's graph.
    """

    def node_at(self, u, w):
        """The node holding grasp ``(u, w)``, or ``None`` if it is not force closure.

        Examples
        --------
        >>> sg = switching_graph(load_shape("builtin:rectangle"), half_angle_deg=10)
        >>> sg.node_at(1.0, 4.0), sg.node_at(1.0, 4.5)
        (0, None)
        """
        k = int(self.grasps.locate(_scalar(u, "u"), _scalar(w, "w")))
        return None if k < 0 else int(self.nodes.piece_node[k])

    def nodes_at(self, u, w) -> np.ndarray:
        """Vectorised :meth:`node_at`: node ids, -1 where not force closure."""
        try:
            u, w = np.broadcast_arrays(np.asarray(u, dtype=float), np.asarray(w, dtype=float))
        except (TypeError, ValueError) as err:
            raise InvalidInputError(f"nodes_at needs numbers or arrays of numbers of one shape: "
                                    f"{err}") from err
        k = self.grasps.locate(u, w)
        if not len(self.nodes.piece_node):       # no force-closure grasp at all
            return np.full(np.shape(k), -1, dtype=np.int64)
        return np.where(k >= 0, self.nodes.piece_node[np.maximum(k, 0)], -1)

    def icr(self, u, w):
        """ICR size at grasp(s) ``(u, w)``: half-side of the largest square in the grasp set
        (``G``; ``G_fg`` for a hand's pair view), 0 outside.

        Examples
        --------
        >>> sg = switching_graph(load_shape("builtin:rectangle"), half_angle_deg=10)
        >>> round(float(sg.icr(1.0, 4.0)), 6)
        0.088163
        """
        out = icr_size(self, u, w)
        return float(out) if np.ndim(out) == 0 else out


class SwitchingGraph(NodeLookup, GraphBase):
    """Grasp pieces, nodes and the switching graph of a polygon.

    Build it with :func:`switching_graph`.

    Attributes
    ----------
    polygon : Polygon
    grasps : GraspSet
        The convex force-closure pieces.
    nodes : NodeSet
        The connected sets.
    graph : networkx.Graph
        Nodes ``0 … m-1`` with attributes ``area``, ``u_arcs``, ``w_arcs``,
        ``pieces`` (``nodes.wraps`` tells which wind around the torus); edges with
        ``axes`` (``["u"]``, ``["w"]`` or
        both) and ``u_overlap`` / ``w_overlap`` (lists of arcs).
    timings : dict
        ``{"nodes": seconds, "edges": seconds}`` (pieces + nodes; the sweep).

    Notes
    -----
    Results derived from the graph (node boundaries, Voronoi diagrams, the
    planner's route data, switch margins …) are memoised in one declared
    cache, :meth:`cache`, under the keys of :attr:`CACHE_KEYS`;
    :meth:`clear_cache` empties it (e.g. to time a cold query).  The graph
    itself is never changed after it is built.
    """

    #: the keys of the declared cache and what each holds
    CACHE_KEYS = {
        "boundaries": "icr: boundary segments of each node",
        "voronoi": "voronoi: the L∞ Voronoi diagram of each node",
        "voronoi_pieces": "voronoi: diagrams of nodes restricted to some of their pieces "
                          "(with those pieces), for the switch search",
        "node_geometry": "clearance: each node's boundary indexed for exact L∞ distances",
        "clearance_paths": "clearance: maximum-clearance paths by node and end points (bounded)",
        "clearance_networks": "clearance: each node's diagram as a weighted graph",
        "routes": "planning: centres, gates, switch points and the point graph",
        "margins": "planning: exact switch margins by (a, b, axis), filled lazily or in batch",
        "margin_bounds": "planning: cheap upper bounds of every switch margin",
        "robust_table": "planning: switch-table rows at the known optimal squares, and the "
                        "tables (with their point graphs) of the last usable sets",
    }

    def __init__(self, polygon, grasps, nodes, graph, timings):
        self.polygon = polygon
        self.grasps = grasps
        self.nodes = nodes
        self.graph = graph
        self.timings = timings
        self._cache = {}

    def to_dict(self, *, timings=True) -> dict:
        """A JSON-ready description of the graph (see the CLI's ``--json``).

        ``timings=False`` leaves out ``time_nodes`` and ``time_edges`` (the only
        fields that differ between two builds of one graph), so the output of
        two runs can be compared byte for byte.
        """
        g = self.graph
        out = {
            "format": "icr-regrasp-graph/1",
            "shape": self.polygon.name,
            "perimeter": self.perimeter,
            "half_angle_deg": self.half_angle_deg,
            "num_vertices": self.polygon.n,
            "num_pieces": self.grasps.num_pieces,
            "num_nodes": self.num_nodes,
            "num_edges": self.num_edges,
            "num_components": self.num_components,
            "time_nodes": self.timings["nodes"],
            "time_edges": self.timings["edges"],
            "nodes": [{"id": v, "area": d["area"], "u_arcs": d["u_arcs"], "w_arcs": d["w_arcs"],
                       "num_pieces": len(d["pieces"]), "wraps": bool(self.nodes.wraps[v]),
                       "component": self.component_of(v)}
                      for v, d in g.nodes(data=True)],
            "edges": [{"a": a, "b": b, "axes": d["axes"], "u_overlap": d["u_overlap"],
                       "w_overlap": d["w_overlap"]} for a, b, d in g.edges(data=True)],
        }
        if not timings:
            del out["time_nodes"], out["time_edges"]
        return out

    def to_graphml(self, path) -> None:
        """Write the graph as GraphML (list attributes become JSON strings)."""
        import json

        h = nx.Graph()
        for v, d in self.graph.nodes(data=True):
            h.add_node(v, area=d["area"], u_arcs=json.dumps(d["u_arcs"]),
                       w_arcs=json.dumps(d["w_arcs"]), num_pieces=len(d["pieces"]))
        for a, b, d in self.graph.edges(data=True):
            h.add_edge(a, b, axes=",".join(d["axes"]), u_overlap=json.dumps(d["u_overlap"]),
                       w_overlap=json.dumps(d["w_overlap"]))
        nx.write_graphml(h, path)

    def __repr__(self) -> str:
        return (f"SwitchingGraph({self.polygon.name!r}, half_angle_deg={self.half_angle_deg:.6g}, "
                f"nodes={self.num_nodes}, edges={self.num_edges}, components={self.num_components})")


def _scalar(x, what) -> float:
    """``x`` as a float for :meth:`SwitchingGraph.node_at` (one grasp; arrays go to ``nodes_at``)."""
    if isinstance(x, (bool, np.bool_, str, bytes)) or np.ndim(x) != 0:
        raise InvalidInputError(f"node_at takes one grasp: {what} must be a number, got "
                                f"{type(x).__name__} (use nodes_at for arrays)")
    try:
        return float(x)
    except (TypeError, ValueError, OverflowError) as err:
        raise InvalidInputError(f"node_at: {what} must be a number, got {type(x).__name__}") from err


def switching_graph(polygon, half_angle_deg=None, *, mu=None, tolerance=None,
                    max_edges=MAX_EDGES) -> SwitchingGraph:
    """Build the pieces, the nodes and the switching graph of a polygon.

    Parameters
    ----------
    polygon : Polygon or str
        The object, or a shape spec (file path or ``builtin:NAME``).
    half_angle_deg : float, optional
        Friction-cone half-angle α in degrees.
    mu : float, optional
        Friction coefficient μ = tan α (instead of ``half_angle_deg``).
    tolerance : Tolerance, optional
    max_edges : int or None, default 5000
        Refuse polygons with more edges than this before any work is done
        (raises :class:`~icr_regrasp.core.errors.TooLargeError`); ``None``: no limit.

    Returns
    -------
    SwitchingGraph

    Examples
    --------
    >>> sg = switching_graph(load_shape("builtin:rectangle"), half_angle_deg=10)
    >>> sg.num_nodes, sg.num_edges, sg.num_components
    (4, 0, 4)
    """
    if not isinstance(polygon, Polygon):
        polygon = load_shape(polygon)
    t0 = time.perf_counter()
    G = grasp_set(polygon, half_angle_deg, mu=mu, tolerance=tolerance, max_edges=max_edges)
    N = NodeSet(G)
    u_arcs, w_arcs = N.u_arcs, N.w_arcs
    t1 = time.perf_counter()
    L = polygon.perimeter
    eps = G.tolerance.length(L)
    ou = sweep_overlaps(u_arcs, L, eps)
    ow = sweep_overlaps(w_arcs, L, eps)
    graph = nx.Graph()
    areas = N.areas
    for v in range(N.num_nodes):
        graph.add_node(v, area=float(areas[v]), u_arcs=[list(a) for a in u_arcs[v]],
                       w_arcs=[list(a) for a in w_arcs[v]], pieces=N.node_pieces[v].tolist())
    for key in sorted(set(ou) | set(ow)):
        axes = [ax for ax, o in zip(AXES, (ou, ow)) if key in o]
        graph.add_edge(*key, axes=axes, u_overlap=[list(a) for a in ou.get(key, [])],
                       w_overlap=[list(a) for a in ow.get(key, [])])
    t2 = time.perf_counter()
    return SwitchingGraph(polygon, G, N, graph, {"nodes": t1 - t0, "edges": t2 - t1})
