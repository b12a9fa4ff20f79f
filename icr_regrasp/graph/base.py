"""The switching-graph interface: what every switching graph answers, with or without a hand.

Code above the graph asks the graph — its grasp spaces, its switches, its hand —
and never tests its class.  A free graph (:class:`~icr_regrasp.graph.free.SwitchingGraph`)
is one grasp space whose fingers are interchangeable; a hand's labelled graph
(:class:`~icr_regrasp.graph.labelled.HandSwitchingGraph`) has one space per finger
pair.  Both answer:

* :attr:`~GraphBase.hand` — the :class:`~icr_regrasp.hand.model.Hand`, ``None`` when free;
* :attr:`~GraphBase.spaces`, :meth:`~GraphBase.space_of`, :meth:`~GraphBase.pair_of` and
  :meth:`~GraphBase.node_view` — the grasp spaces (``{None: space}`` when free) and,
  for a node, the graph of its own space and its id there (what the size formula, the
  L∞ Voronoi diagram and the clearance read);
* :meth:`~GraphBase.node_at`, :meth:`~GraphBase.nodes_at`, :meth:`~GraphBase.icr` with
  one signature ``(u, w, *, pair=None)``;
* :meth:`~GraphBase.switches`, :meth:`~GraphBase.switch` and :meth:`~GraphBase.edge_axes`
  — one :class:`Switch` record per switching edge and axis: the real differences between a
  free and a labelled switch are data (``switch.separation is None``, ``switch.fingers``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import networkx as nx
import numpy as np

from ..core.caches import CACHE_KEYS
from ..core.errors import InternalError, InvalidInputError
from ..grasp.icr import icr_size

__all__ = ["AXES", "PAIRS", "GraphBase", "GraspSpace", "NodeLookup", "Switch", "check_pair"]

AXES = ("u", "w")
"""The two coordinates of grasp space: ``u`` (the first finger's position) and ``w``."""

PAIRS = ((1, 2), (1, 3), (2, 3))
"""The finger pairs ``(f, g)``, ``f < g``: in ``G_fg`` u is f's position and w is g's."""


@dataclass(frozen=True)
class Switch:
    """One switching edge and axis, oriented from node ``a`` to node ``b``.

    Attributes
    ----------
    a, b : int
        The node the grasp leaves and the node it enters.
    axis : {"u", "w"}
        The kept finger's coordinate in ``a``'s grasp space.
    axis_b : {"u", "w"}
        The kept finger's coordinate in ``b``'s grasp space (``axis`` when free).
    arcs : list of [start, end]
        The kept finger's positions where the switch is possible (arcs on ``[0, L)``;
        an arc across the seam has ``end > L``).
    separation : float or None
        The hand's minimum separation of the released and the placed finger;
        ``None`` for a free graph (no separation, fingers interchangeable).
    fingers : dict or None
        ``{"keep": k, "release": r, "place": p}`` on a hand's graph; ``None`` when free.
    """

    a: int
    b: int
    axis: str
    axis_b: str
    arcs: list
    separation: float | None = None
    fingers: dict | None = None

    @property
    def key(self) -> tuple:
        """``(a, b, axis)``: the key of this switch's margin."""
        return (self.a, self.b, self.axis)

    def stats(self) -> dict:
        """What a margin result records of the switch: its fingers and ``axis_b`` (hand only)."""
        if self.fingers is None:
            return {}
        return {"keep": self.fingers["keep"], "fingers": dict(self.fingers), "axis_b": self.axis_b}


class GraspSpace:
    """One grasp space: its pieces, its nodes and its first global node id.

    ``pair`` is the finger pair ``(f, g)`` of a hand's space (u: f's position), or
    ``None`` for the one space of a free graph.
    """

    def __init__(self, pair, grasps, nodes, offset):
        self.pair = None if pair is None else tuple(pair)
        self.grasps = grasps
        self.nodes = nodes
        self.offset = int(offset)

    @property
    def num_nodes(self) -> int:
        return self.nodes.num_nodes

    def nodes_at(self, u, w) -> np.ndarray:
        """Global node ids holding grasps ``(u, w)`` of this space, -1 where none."""
        k = self.grasps.locate(u, w)
        if not len(self.nodes.piece_node):       # no grasp at all in this space
            return np.full(np.shape(k), -1, dtype=np.int64)
        return np.where(k >= 0, self.nodes.piece_node[np.maximum(k, 0)] + self.offset, -1)


class GraphBase:
    """What every switching graph is and answers (see the module docstring).

    Made with the polygon, the unconstrained pieces ``grasps``, ``graph`` (a
    :class:`networkx.Graph` on nodes ``0 … m-1``), ``timings``, the grasp spaces and the
    hand; subclasses implement :meth:`space_of`, :meth:`node_view`, :meth:`edge_axes` and
    :meth:`_switch`.
    """

    #: the declared cache keys, each with what it holds (:mod:`icr_regrasp.core.caches`:
    #: every layer that keeps data on a graph declares its own keys)
    CACHE_KEYS = CACHE_KEYS

    #: the hand (``None``: free fingers)
    hand = None

    def __init__(self, polygon, grasps, graph, timings, spaces, hand=None):
        self.polygon = polygon
        self.grasps = grasps
        self.graph = graph
        self.timings = timings
        self.hand = hand
        self._spaces = spaces
        self._cache = {}

    @property
    def spaces(self) -> dict:
        """``{pair: GraspSpace}``: one space per finger pair, or ``{None: space}`` when free."""
        return self._spaces

    def cache(self, key: str) -> dict:
        """The cache dict of ``key`` (one of :attr:`CACHE_KEYS`), created empty on first use.

        Examples
        --------
        >>> import icr_regrasp as ir
        >>> sg = ir.switching_graph("builtin:rectangle", half_angle_deg=10)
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

    # ------------------------------------------------------------ the graph
    @property
    def perimeter(self) -> float:
        return self.polygon.perimeter

    @property
    def half_angle_deg(self) -> float:
        return self.grasps.half_angle_deg

    @property
    def tolerance(self):
        """The :class:`~icr_regrasp.core.tolerance.Tolerance` the graph was built with."""
        return self.grasps.tolerance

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

    # ------------------------------------------------------------ spaces
    def pair_of(self, node: int):
        """The finger pair ``(f, g)`` of a node's space, ``None`` when free."""
        return self.space_of(node).pair

    def space_of(self, node: int) -> GraspSpace:
        """The :class:`GraspSpace` holding a (global) node."""
        raise NotImplementedError

    def node_view(self, node: int):
        """``(view, local)``: the graph of the node's own grasp space and the node's id there.

        The view has ``polygon``, ``grasps``, ``nodes``, ``icr``, ``nodes_at`` and a declared
        cache: what the size formula, the L∞ Voronoi diagram and the clearance read.  A free
        graph is its own view (``(self, node)``).
        """
        raise NotImplementedError

    def _space(self, pair) -> GraspSpace:
        raise NotImplementedError

    def node_at(self, u, w, *, pair=None):
        """The node holding grasp ``(u, w)``, or ``None`` if it is not (strictly) force closure.

        ``pair=(f, g)`` names the fingers at ``u`` and ``w`` (required with a hand; a free
        graph's fingers are interchangeable and it accepts any pair).

        Examples
        --------
        >>> import icr_regrasp as ir
        >>> sg = ir.switching_graph("builtin:rectangle", half_angle_deg=10)
        >>> sg.node_at(1.0, 4.0), sg.node_at(1.0, 4.5)
        (0, None)
        >>> hg = ir.switching_graph("builtin:rectangle", 10, hand=ir.Hand.free())
        >>> hg.node_at(1.0, 4.0, pair=(1, 3)), hg.node_at(1.0, 4.5, pair=(2, 3))
        (4, None)
        """
        v = int(self.nodes_at(_scalar(u, "u"), _scalar(w, "w"), pair=pair))
        return None if v < 0 else v

    def nodes_at(self, u, w, *, pair=None) -> np.ndarray:
        """Vectorised :meth:`node_at`: node ids, -1 where not force closure."""
        u, w = _grasp_arrays(u, w)
        return self._space(pair).nodes_at(u, w)

    def icr(self, u, w, *, pair=None):
        """ICR size at grasp(s) ``(u, w)`` (of ``pair`` with a hand): half-side of the largest
        square in the grasp space, 0 outside.

        Examples
        --------
        >>> import icr_regrasp as ir
        >>> sg = ir.switching_graph("builtin:rectangle", half_angle_deg=10)
        >>> round(float(sg.icr(1.0, 4.0)), 6)
        0.088163
        """
        space = self._space(pair)
        view, _ = self.node_view(space.offset) if space.num_nodes else (None, None)
        if view is None:
            out = np.zeros(np.broadcast(np.asarray(u, float), np.asarray(w, float)).shape)
        else:
            out = icr_size(view, u, w)
        return float(out) if np.ndim(out) == 0 else out

    # ------------------------------------------------------------ switches
    def edge_axes(self, a: int, b: int) -> list:
        """The axes (``"u"``/``"w"``, the kept finger's in ``a``'s space) of the edge ``(a, b)``."""
        raise NotImplementedError

    def switch(self, a: int, b: int, axis: str) -> Switch:
        """The :class:`Switch` of edge ``(a, b)`` on ``axis`` (one of :meth:`edge_axes`)."""
        return self._switch(int(a), int(b), axis)

    def switches(self, items=None):
        """One :class:`Switch` per switching edge and axis (or per ``(a, b, axis)`` of ``items``).

        Examples
        --------
        >>> import icr_regrasp as ir
        >>> sg = ir.switching_graph("builtin:star-40", 15)
        >>> sws = list(sg.switches())
        >>> len(sws) == sum(len(d["axes"]) for _, _, d in sg.graph.edges(data=True))
        True
        >>> sws[0].separation is None, sws[0].fingers is None
        (True, True)
        """
        if items is None:
            items = ((a, b, ax) for a, b in self.graph.edges() for ax in self.edge_axes(a, b))
        for a, b, ax in items:
            yield self._switch(int(a), int(b), ax)

    def _switch(self, a, b, axis) -> Switch:
        raise NotImplementedError


class NodeLookup:
    """Node lookup and sizes on one grasp space whose nodes are connected sets of pieces.

    For graphs with ``grasps`` and ``nodes`` and a single space (a free graph's own view,
    a hand's per-pair views): ``node_at``/``nodes_at``/``icr`` on local node ids.
    """

    def node_at(self, u, w, *, pair=None):
        k = int(self.grasps.locate(_scalar(u, "u"), _scalar(w, "w")))
        return None if k < 0 else int(self.nodes.piece_node[k])

    def nodes_at(self, u, w, *, pair=None) -> np.ndarray:
        u, w = _grasp_arrays(u, w)
        k = self.grasps.locate(u, w)
        if not len(self.nodes.piece_node):       # no force-closure grasp at all
            return np.full(np.shape(k), -1, dtype=np.int64)
        return np.where(k >= 0, self.nodes.piece_node[np.maximum(k, 0)], -1)

    def icr(self, u, w, *, pair=None):
        out = icr_size(self, u, w)
        return float(out) if np.ndim(out) == 0 else out


def check_pair(pair):
    """``pair`` as a sorted finger pair ``(f, g)`` of two different fingers of 1, 2, 3.

    Examples
    --------
    >>> check_pair([3, 1])
    (1, 3)
    >>> check_pair((2, 2))
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: a finger pair is two different fingers of 1, 2, 3, got (2, 2)
    """
    try:
        f, g = (int(x) for x in pair)
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"a finger pair is two fingers (f, g), got {pair!r}") from err
    if f not in (1, 2, 3) or g not in (1, 2, 3) or f == g:
        raise InvalidInputError(f"a finger pair is two different fingers of 1, 2, 3, got {pair!r}")
    return (min(f, g), max(f, g))


def _grasp_arrays(u, w):
    """``u, w`` as float arrays of one shape (for ``nodes_at``)."""
    try:
        return np.broadcast_arrays(np.asarray(u, dtype=float), np.asarray(w, dtype=float))
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"nodes_at needs numbers or arrays of numbers of one shape: "
                                f"{err}") from err


def _scalar(x, what) -> float:
    """``x`` as a float for ``node_at`` (one grasp; arrays go to ``nodes_at``)."""
    if isinstance(x, (bool, np.bool_, str, bytes)) or np.ndim(x) != 0:
        raise InvalidInputError(f"node_at takes one grasp: {what} must be a number, got "
                                f"{type(x).__name__} (use nodes_at for arrays)")
    try:
        return float(x)
    except (TypeError, ValueError, OverflowError) as err:
        raise InvalidInputError(f"node_at: {what} must be a number, got {type(x).__name__}") from err
