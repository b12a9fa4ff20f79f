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

import networkx as nx

from ..core.errors import InvalidInputError
from ..geometry.arcs import merge_on_circle
from ..grasp.nodes import NodeSet
from ..grasp.pieces import MAX_EDGES, grasp_set
from .base import AXES, GraphBase, GraspSpace, Switch, check_pair

__all__ = ["SwitchingGraph", "build_free_graph", "sweep_overlaps"]


def sweep_overlaps(arcs, L, eps):
    """Pairs of labels whose arcs overlap in positive length, by a sweep.

    Parameters
    ----------
    arcs : list of list of (start, end)
        Arcs per label, as returned by :func:`icr_regrasp.geometry.arcs.merge_arcs`.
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


class SwitchingGraph(GraphBase):
    """Grasp pieces, nodes and the switching graph of a polygon.

    Build it with :func:`icr_regrasp.switching_graph`.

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

    #: the tag of :meth:`to_dict`'s output
    FORMAT = "icr-regrasp-graph/1"

    def __init__(self, polygon, grasps, nodes, graph, timings):
        super().__init__(polygon, grasps, graph, timings, {None: GraspSpace(None, grasps, nodes, 0)})
        self.nodes = nodes

    def space_of(self, node: int) -> GraspSpace:
        return self._spaces[None]

    def _space(self, pair) -> GraspSpace:
        if pair is not None:
            check_pair(pair)          # any pair: the fingers are interchangeable
        return self._spaces[None]

    def node_view(self, node: int):
        return self, int(node)

    def edge_axes(self, a: int, b: int) -> list:
        if a == b or not self.graph.has_edge(a, b):
            raise InvalidInputError(f"({a}, {b}) is not a switching edge of this graph")
        return list(self.graph.edges[a, b]["axes"])

    def _switch(self, a, b, axis) -> Switch:
        d = self.graph.edges[a, b] if self.graph.has_edge(a, b) else {"axes": ()}
        if axis not in d["axes"]:
            raise InvalidInputError(f"nodes {a} and {b} have no {axis}-overlap (not a switching "
                                    f"edge on that axis)")
        return Switch(a, b, axis, axis, d[f"{axis}_overlap"])

    def to_dict(self, *, timings=True) -> dict:
        """A JSON-ready description of the graph (see the CLI's ``--json``).

        ``timings=False`` leaves out ``time_nodes`` and ``time_edges`` (the only
        fields that differ between two builds of one graph), so the output of
        two runs can be compared byte for byte.
        """
        g = self.graph
        out = {
            "format": self.FORMAT,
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


def build_free_graph(polygon, half_angle_deg=None, *, mu=None, tolerance=None,
                     max_edges=MAX_EDGES) -> SwitchingGraph:
    """Build the pieces, the nodes and the switching graph of a polygon (free fingers).

    Called by :func:`icr_regrasp.graph.build.switching_graph`, whose parameters (but
    ``hand``) these are, with ``polygon`` a :class:`~icr_regrasp.geometry.polygon.Polygon`.

    Returns
    -------
    SwitchingGraph

    Examples
    --------
    >>> from icr_regrasp.io.shapefiles import load_shape
    >>> sg = build_free_graph(load_shape("builtin:rectangle"), half_angle_deg=10)
    >>> sg.num_nodes, sg.num_edges, sg.num_components
    (4, 0, 4)
    """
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
