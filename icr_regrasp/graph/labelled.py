"""Hand-aware grasp sets and switching graph: fingers labelled, reach and separation exact.

With a :class:`~icr_regrasp.hand.model.Hand` the fingers are no longer
interchangeable.  For each pair of fingers ``f < g`` (``u`` = f's position,
``w`` = g's) the grasp space is
``G_fg = {(u, w) ∈ G : u ∈ R_f, w ∈ R_g, |u − w|_circ ≥ d}``.  Every convex
piece of ``G`` is clipped, exactly and for all pieces at once, by the rectangles
``R_f × R_g`` (:meth:`Hand.pair_boxes`) and by the two linear cases of the
separation band (``d ≤ u − w ≤ L − d`` and ``d ≤ w − u ≤ L − d``, which
together are ``|u − w|_circ ≥ d`` on ``[0, L]²``), so ``G_fg`` is again a
union of convex pieces: a :class:`~icr_regrasp.grasp.pairs.PairGraspSet`, whose
nodes come from the same portal rule (:mod:`icr_regrasp.grasp.pairs`).  A node of the
labelled graph is a pair and a connected set of ``G_fg``.

The switching edges (a separated switch between two pair spaces) are found by
:mod:`icr_regrasp.graph.labelled_edges`.
"""

from __future__ import annotations

import time

import networkx as nx

from ..core.caches import declare_cache
from ..core.errors import InvalidInputError
from ..grasp.pairs import PairNodeSet, pair_grasp_set
from ..grasp.pieces import MAX_EDGES, grasp_set
from .base import PAIRS, GraphBase, GraspSpace, NodeLookup, Switch, check_pair
from .free import build_free_graph
from .labelled_edges import free_edges, separated_edges

__all__ = ["HandSwitchingGraph", "PairView", "build_labelled_graph"]

#: the cache keys of the graph layer
_FREE = declare_cache("free", "graph: the unconstrained switching graph of the same "
                                "object (free hands use it)")
_VIEWS = declare_cache("views", "graph: one PairView per finger pair (sizes, Voronoi "
                                 "diagrams, clearance per pair)")


class HandSwitchingGraph(GraphBase):
    """The labelled switching graph of a polygon for a hand.

    Build it with :func:`icr_regrasp.switching_graph` (``hand=``).

    Attributes
    ----------
    polygon : Polygon
    hand : Hand
        Bound to the polygon.
    grasps : GraspSet
        The unconstrained pieces of ``G``.
    spaces : dict
        ``{(f, g): GraspSpace}`` for the pairs of :data:`~icr_regrasp.graph.base.PAIRS`.
    graph : networkx.Graph
        Nodes ``0 … m-1`` (the pairs' nodes in the order of ``PAIRS``) with
        ``pair`` (``[f, g]``), ``fingers`` (same), ``local`` (the node's id in
        its pair space), ``area``, ``u_arcs``, ``w_arcs``, ``pieces``; edges with
        ``keep`` (the kept finger), ``fingers`` (``{node: [f, g]}``: the pair
        of each end), ``overlap`` (the arcs of the kept finger's position
        where a separated switch exists) and, when decided from pieces,
        ``witness`` (``[c, x, y]``: kept, the lower node's other finger,
        the higher node's other finger).
    timings : dict
        ``{"nodes": seconds, "edges": seconds}``.
    """

    #: the tag of :meth:`to_dict`'s output
    FORMAT = "icr-regrasp-hand-graph/1"

    def __init__(self, polygon, hand, grasps, spaces, graph, timings):
        super().__init__(polygon, grasps, graph, timings, spaces, hand)

    def space_of(self, node: int) -> GraspSpace:
        return self._spaces[tuple(self.graph.nodes[node]["pair"])]

    def _space(self, pair) -> GraspSpace:
        if pair is None:
            raise InvalidInputError("a hand's graph has one grasp space per finger pair: "
                                    "name the fingers at u and w with pair=(f, g)")
        return self._spaces[check_pair(pair)]

    def node_view(self, node: int):
        S = self.space_of(node)
        return self.pair_view(S.pair), int(node) - S.offset

    def free_graph(self):
        """The unconstrained :class:`~icr_regrasp.graph.free.SwitchingGraph` of the same object
        (built on first use and kept; a free hand's queries are answered on it).
        """
        cache = self.cache(_FREE)
        if "graph" not in cache:
            cache["graph"] = build_free_graph(
                self.polygon, self.half_angle_deg, tolerance=self.grasps.tolerance, max_edges=None)
        return cache["graph"]

    def pair_view(self, pair) -> "PairView":
        """The grasp space of ``pair`` as a graph of its own (local) nodes, kept.

        The size formula, the L∞ Voronoi diagram and the clearance of a node work on it
        unchanged: ``view.icr(u, w)`` is the size of a grasp of the pair in ``G_fg``
        (the largest square that stays reachable and separated), and local node
        ``v`` of the view is the global node ``v + space.offset``.

        Examples
        --------
        >>> import icr_regrasp as ir
        >>> sg = ir.switching_graph("builtin:rectangle", 10, hand=ir.Hand.free())
        >>> v = sg.pair_view((1, 3))
        >>> v.node_at(1.0, 4.0) + sg.spaces[(1, 3)].offset == sg.node_at(1.0, 4.0, pair=(1, 3))
        True
        >>> bool(abs(v.icr(1.0, 4.0) - sg.free_graph().icr(1.0, 4.0)) < 1e-12)
        True
        """
        f, g = check_pair(pair)
        views = self.cache(_VIEWS)
        if (f, g) not in views:
            views[(f, g)] = PairView(self.polygon, self._spaces[(f, g)])
        return views[(f, g)]

    def icr(self, u, w, *, pair=None):
        """ICR size at grasp(s) ``(u, w)`` of ``pair`` in its space ``G_fg``, 0 outside."""
        return self.pair_view(self._space(pair).pair).icr(u, w)

    def edge_axes(self, a: int, b: int) -> list:
        if a == b or not self.graph.has_edge(a, b):
            raise InvalidInputError(f"({a}, {b}) is not a switching edge of this graph")
        k = self.graph.edges[a, b]["keep"]
        return ["u" if self.graph.nodes[a]["pair"][0] == k else "w"]

    def _switch(self, a, b, axis) -> Switch:
        if axis not in self.edge_axes(a, b):
            raise InvalidInputError(f"nodes {a} and {b} switch on the kept finger's axis "
                                    f"{self.edge_axes(a, b)[0]!r}, not {axis!r}")
        e = self.graph.edges[a, b]
        k = int(e["keep"])
        pa, pb = self.graph.nodes[a]["pair"], self.graph.nodes[b]["pair"]
        r = int(next(f for f in pa if f != k))
        p = int(next(f for f in pb if f != k))
        return Switch(a, b, axis, "u" if pb[0] == k else "w", e["overlap"],
                      float(self.hand.min_separation), {"keep": k, "release": r, "place": p})

    def to_dict(self, *, timings=True) -> dict:
        """A JSON-ready description of the labelled graph (``timings=False``: without the times)."""
        g = self.graph
        out = {
            "format": self.FORMAT,
            "shape": self.polygon.name,
            "perimeter": self.perimeter,
            "half_angle_deg": self.half_angle_deg,
            "hand": self.hand.to_dict(),
            "num_vertices": self.polygon.n,
            "num_pieces": {f"{f}{h}": s.grasps.num_pieces for (f, h), s in self.spaces.items()},
            "num_nodes": self.num_nodes,
            "num_edges": self.num_edges,
            "num_components": self.num_components,
            "time_nodes": self.timings["nodes"],
            "time_edges": self.timings["edges"],
            "nodes": [{"id": v, "pair": d["pair"], "area": d["area"], "u_arcs": d["u_arcs"],
                       "w_arcs": d["w_arcs"], "num_pieces": len(d["pieces"]),
                       "component": self.component_of(v)} for v, d in g.nodes(data=True)],
            "edges": [{"a": a, "b": b, "keep": d["keep"], "pair_a": d["fingers"][a],
                       "pair_b": d["fingers"][b], "overlap": d["overlap"]}
                      for a, b, d in g.edges(data=True)],
        }
        if not timings:
            del out["time_nodes"], out["time_edges"]
        return out

    def __repr__(self) -> str:
        return (f"HandSwitchingGraph({self.polygon.name!r}, half_angle_deg={self.half_angle_deg:.6g}, "
                f"nodes={self.num_nodes}, edges={self.num_edges}, components={self.num_components}, "
                f"{self.hand!r})")


class PairView(NodeLookup, GraphBase):
    """One pair space ``G_fg`` seen as a graph of its local nodes (no switching edges).

    It has what the size formula (:func:`~icr_regrasp.grasp.icr.icr_size`), the L∞
    Voronoi diagram and the clearance of a node read from a graph: ``polygon``,
    ``grasps`` (the clipped pieces), ``nodes``, ``nodes_at``/``node_at`` (local
    ids), ``icr`` and a declared cache.  Made by :meth:`HandSwitchingGraph.pair_view`.
    """

    def __init__(self, polygon, space):
        self.polygon = polygon
        self.space = space
        self.pair = space.pair
        self.grasps = space.grasps
        self.nodes = space.nodes
        self.graph = nx.empty_graph(space.num_nodes)
        self._cache = {}


def build_labelled_graph(polygon, half_angle_deg=None, *, hand, mu=None, tolerance=None,
                     max_edges=MAX_EDGES) -> HandSwitchingGraph:
    """Build the labelled pieces, nodes and switching graph of ``polygon`` for ``hand``.

    Called by :func:`icr_regrasp.graph.build.switching_graph`, which checks the
    inputs and binds the hand to the polygon (:meth:`Hand.bind`) first.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10, hand=ir.Hand.free())
    >>> sg.num_nodes, sg.num_edges   # the 4 free nodes once per pair; each joins its copies
    (12, 12)
    """
    t0 = time.perf_counter()
    G = grasp_set(polygon, half_angle_deg, mu=mu, tolerance=tolerance, max_edges=max_edges)
    L = polygon.perimeter
    eps = G.tolerance.length(L)
    spaces, off = {}, 0
    graph = nx.Graph()
    shared = {}   # pairs with the same reach rectangles share their pieces and nodes
    for pair in PAIRS:
        boxes = hand.pair_boxes(*pair)
        key = boxes.tobytes()
        if key not in shared:
            PG = pair_grasp_set(G, hand, *pair, boxes=boxes)
            shared[key] = (PG, PairNodeSet(PG))
        PG, N = shared[key]
        S = spaces[pair] = GraspSpace(pair, PG, N, off)
        areas, ua, wa = N.areas, N.u_arcs, N.w_arcs
        for v in range(N.num_nodes):
            graph.add_node(off + v, pair=list(pair), fingers=list(pair), local=v,
                           area=float(areas[v]), u_arcs=[list(a) for a in ua[v]],
                           w_arcs=[list(a) for a in wa[v]], pieces=N.node_pieces[v].tolist())
        off += S.num_nodes
    t1 = time.perf_counter()
    d = hand.min_separation
    if d == 0:
        free_edges(graph, spaces, L, eps)
    else:
        separated_edges(graph, spaces, d, off, L, eps)
    t2 = time.perf_counter()
    return HandSwitchingGraph(polygon, hand, G, spaces, graph, {"nodes": t1 - t0, "edges": t2 - t1})
