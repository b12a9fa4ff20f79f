"""The graph, grasp and example answers: a switching graph as the page draws and queries it.

One function per answer for every switching graph, free or with a hand: they read
the graph's interface (:mod:`icr_regrasp.graph.base`: its grasp spaces, ``node_at``
and ``icr`` with ``pair=``); where a hand's answer says more (finger pairs, reach,
separation, links) the graph's data says so (``sg.hand``, ``space.pair``).

Examples
--------
>>> import icr_regrasp as ir
>>> sg = ir.switching_graph("builtin:rectangle", half_angle_deg=10)
>>> g = graph_answer(sg)
>>> g["summary"]["num_nodes"], len(g["geometry"]["nodes"]), g["hand"]
(4, 4, None)
>>> a = grasp_answer(sg, 1.0, 4.0)
>>> a["force_closure"], a["node"], round(a["icr_size"], 6)
(True, 0, 0.088163)
"""

from __future__ import annotations

import base64
import math

import numpy as np

from ..grasp.pieces import KIND_NAMES, is_force_closure
from ..planning import example_query
from .fields import fingers_field
from .hand_view import finger_links, hand_answer
from .specs import shape_id_of

__all__ = ["example_answer", "graph_answer", "grasp_answer"]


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
    ``hand`` is :func:`~icr_regrasp.explore.hand_view.hand_answer` (pass
    ``hand={"name": ..., "hand_id": ...}`` to name it).
    """
    P = sg.polygon
    labelled = sg.hand is not None          # pairs, reach and separation to show
    spaces = sorted(sg.spaces.values(), key=lambda S: S.offset)   # in node order
    counts = [int(S.grasps.num_pieces) for S in spaces]
    nodes = [item for S in spaces for item in _node_items(sg, S)]
    edges = [_edge_item(a, b, d, labelled) for a, b, d in sg.graph.edges(data=True)]
    summary = {"n": P.n, "num_pieces": int(sum(counts))}
    if labelled:
        summary["pair_pieces"] = {"".join(map(str, S.pair)): c for S, c in zip(spaces, counts)}
        summary["free_pieces"] = int(sg.grasps.num_pieces)
    summary.update(num_nodes=sg.num_nodes, num_edges=sg.num_edges,
                   num_components=sg.num_components, time_nodes=sg.timings["nodes"],
                   time_edges=sg.timings["edges"])
    pieces = [_pieces(S.grasps, S.nodes.piece_node + S.offset) for S in spaces]
    if labelled:
        geometry = {"pieces": None,
                    "pairs": [{"pair": list(S.pair), "offset": S.offset, "num_nodes": S.num_nodes,
                               "num_pieces": c, "pieces": p}
                              for S, c, p in zip(spaces, counts, pieces)],
                    "free_pieces": _pieces(sg.grasps)}
    else:
        geometry = {"pieces": pieces[0]}
    geometry.update(nodes=nodes, edges=edges)
    info = hand or {}
    return {
        "shape_id": shape_id or shape_id_of(P),
        "polygon": _polygon_answer(P),
        "half_angle_deg": float(sg.half_angle_deg),
        "summary": summary,
        "geometry": geometry,
        "hand": hand_answer(sg.hand, P, info.get("name"), info.get("hand_id")) if labelled
        else None,
    }


def grasp_answer(sg, u, w, fingers=None) -> dict:
    """Membership and ICR size of the grasp ``(u, w)`` (finger 1 at ``u``, finger 2 at ``w``).

    ``force_closure`` is the pieces' answer (the grasp lies in a piece of the
    unconstrained grasp set; on a free graph: :meth:`~icr_regrasp.graph.base.GraphBase.node_at`
    finds a node), ``direct_test`` the cone test of :func:`icr_regrasp.is_force_closure`;
    ``icr_size`` is ``s`` with the independent contact regions ``u ± s`` and
    ``w ± s`` (``regions``).  Not being force closure is an answer, not an error.

    On a hand's graph ``fingers`` (default ``(1, 2)``) names the two fingers:
    the first at ``u``, the second at ``w``; the answer gives them in the pair's
    order (``fingers = [f, g]``, ``f < g``, ``u`` = f's position).  ``node`` is
    then the node of ``G_fg`` (null when the grasp is not force closure, not
    reachable by its fingers or too close), ``icr_size`` the size in ``G_fg``,
    and ``hand`` says which finger reaches its contact, whether the two are
    separated, and (planar hands) the links in the inverse-kinematics pose.
    A free graph's fingers are interchangeable: it ignores ``fingers``.
    """
    P, hand = sg.polygon, sg.hand
    L = P.perimeter
    u, w = float(np.mod(u, L)), float(np.mod(w, L))
    f, g = (1, 2) if hand is None else fingers_field(fingers)
    if f > g:
        f, g, u, w = g, f, w, u
    pair = None if hand is None else (f, g)
    node = sg.node_at(u, w, pair=pair)
    mirror = sg.node_at(w, u, pair=pair)
    direct = bool(is_force_closure(P, u, w, sg.half_angle_deg))
    k = int(sg.grasps.locate(u, w))       # the unconstrained piece: force closure
    size = float(sg.icr(u, w, pair=pair)) if node is not None else 0.0
    size = size if math.isfinite(size) else L / 2
    out = {"u": u, "w": w, "fingers": [f, g], "force_closure": k >= 0, "direct_test": direct,
           "node": node, "mirror_node": mirror,
           "component": None if node is None else sg.component_of(node),
           "piece": None if k < 0 else k,
           "kind": None if k < 0 else KIND_NAMES[int(sg.grasps.kinds[k])],
           "icr_size": size,
           "regions": [[u - size, u + size], [w - size, w + size]] if node is not None else None,
           "contacts": [_contact(P, u), _contact(P, w)], "hand": None}
    if hand is not None:
        reach = {str(f): bool(hand.reaches(f, u)), str(g): bool(hand.reaches(g, w))}
        out["hand"] = {"pair": [f, g], "reach": reach, "separated": bool(hand.separated(u, w)),
                       "admissible": node is not None,
                       "links": {str(f): finger_links(hand, f, u),
                                 str(g): finger_links(hand, g, w)}}
    out["message"] = _grasp_message(out, hand)
    return out


def example_answer(sg) -> dict:
    """``{"start", "goal"}``: a query a few switches apart (:func:`icr_regrasp.example_query`).

    Two switches apart if the graph has such a pair, else one, else both are null.  A
    free graph's grasps are ``[u, w]``; a hand's name their fingers: ``{"1": u, "3": w}``.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> example_answer(ir.switching_graph("builtin:rectangle", half_angle_deg=10))
    {'start': None, 'goal': None}
    """
    q = example_query(sg, min_switches=2) or example_query(sg, min_switches=1)
    if q is None:
        return {"start": None, "goal": None}
    if sg.hand is None:
        return {"start": list(map(float, q[0])), "goal": list(map(float, q[1]))}
    return {"start": {str(f): float(x) for f, x in q[0].items()},
            "goal": {str(f): float(x) for f, x in q[1].items()}}


# ----------------------------------------------------------------- pieces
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


def _node_items(sg, S):
    """The nodes of grasp space ``S`` as the page lists them (a hand's name their pair)."""
    wraps, node_pieces, areas = S.nodes.wraps, S.nodes.node_pieces, S.grasps.areas
    for v in range(S.num_nodes):
        gv = S.offset + v
        d = sg.graph.nodes[gv]
        ks = node_pieces[v]
        item = {"id": gv}
        if S.pair is not None:
            item.update(pair=list(S.pair), local=v)
        item.update(area=float(d["area"]), component=sg.component_of(gv), num_pieces=len(ks),
                    wraps=bool(wraps[v]), u_arcs=d["u_arcs"], w_arcs=d["w_arcs"],
                    degree=int(sg.graph.degree[gv]), label=_label(S.grasps, ks, areas))
        yield item


def _edge_item(a, b, d, labelled):
    """A switching edge as the page lists it.

    Free: its overlaps per axis; a hand's: the kept finger, both ends' pairs, the kept
    finger's overlap and (when decided from pieces) a witness switch.
    """
    if not labelled:
        return {"a": int(a), "b": int(b), "axes": d["axes"], "u_overlap": d["u_overlap"],
                "w_overlap": d["w_overlap"]}
    e = {"a": int(a), "b": int(b), "keep": int(d["keep"]), "axes": [],
         "pairs": [d["fingers"][a], d["fingers"][b]], "overlap": d["overlap"]}
    if "witness" in d:
        e["witness"] = [float(x) for x in d["witness"]]
    return e


def _polygon_answer(P):
    return {"name": P.name, "vertices": P.vertices.tolist(), "cumulative": P.cumulative.tolist(),
            "perimeter": P.perimeter, "normals": P.normals.tolist()}


# ----------------------------------------------------------------- grasps
def _contact(P, x):
    e, f, px, py = P.contact(x)
    return {"at": float(np.mod(x, P.perimeter)), "edge": e, "fraction": f, "x": px, "y": py,
            "normal": P.normals[e].tolist()}


def _grasp_message(a, hand):
    """The line the page shows for grasp answer ``a`` (on a hand's graph: why it is not a grasp)."""
    u, w, node, size = a["u"], a["w"], a["node"], a["icr_size"]
    if hand is None:
        if node is None:
            return (f"({u:.4g}, {w:.4g}) is not force closure: the line between the "
                    "contacts is not strictly inside both friction cones")
        return f"({u:.4g}, {w:.4g}) is force closure: node {node} ({a['kind']}), ICR size {size:.4g}"
    f, g = a["fingers"]
    who = f"finger {f} at {u:.4g}, finger {g} at {w:.4g}"
    if node is not None:
        return (f"{who}: force closure and held by the hand: node {node} "
                f"({a['kind']}), ICR size {size:.4g} in G_{f}{g}")
    if not a["force_closure"]:
        return (f"{who}: not force closure: the line between the contacts is not "
                "strictly inside both friction cones")
    reach = a["hand"]["reach"]
    why = [f"finger {h} cannot reach {x:.4g}" for h, x in ((f, u), (g, w)) if not reach[str(h)]]
    if not a["hand"]["separated"]:
        why.append(f"the fingers are closer than d = {hand.min_separation:.4g}")
    return f"{who}: force closure, but not a grasp of this hand: " + "; ".join(
        why or ["on the boundary of the hand's grasp set"])
