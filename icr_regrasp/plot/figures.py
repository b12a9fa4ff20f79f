"""Figures of the object and of grasp space: grasps, pieces, projections, the switching graph."""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidInputError
from ..grasps import half_angle, is_force_closure
from ._base import (
    FINGER_COLORS,
    _as_polygon,
    _draw_cone,
    _draw_finger,
    _draw_object,
    _figure,
    _grid,
)

__all__ = ["plot_grasp", "plot_grasps", "plot_grasp_space", "plot_projections",
           "plot_switching_graph"]


def plot_grasp(polygon, u, w, half_angle_deg, *, ax=None, fingers=(1, 2), title=None):
    """The object, two contacts, their friction cones and the line of action.

    As the panels of the paper's Fig. 4: the cones are wedges of half-angle α
    around the inward normals; the grasp is force closure iff the line of
    action lies strictly inside both cones with opposite senses.

    Parameters
    ----------
    polygon : Polygon or str
        The object (or a shape spec).
    u, w : float
        Arc lengths of the two contacts.
    half_angle_deg : float
        Friction-cone half-angle α in degrees.
    ax : matplotlib.axes.Axes, optional
        Draw into this axes instead of a new figure.
    fingers : tuple of int, optional
        Finger numbers of the two contacts (for colours and labels).
    title : str, optional
        Default: the grasp and whether it is force closure.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> P = ir.Polygon([[0, 0], [2, 0], [2, 1], [0, 1]])
    >>> fig = plot_grasp(P, 1.0, 4.0, 10)
    >>> sum(p.get_gid() == "cone" for p in fig.axes[0].patches)
    2
    """
    polygon = _as_polygon(polygon)
    alpha = half_angle(half_angle_deg)
    fig, ax = _figure(ax, figsize=(4.5, 4.5))
    _draw_object(ax, polygon)
    fc = bool(is_force_closure(polygon, float(u), float(w), half_angle_deg))
    p, q = polygon.point_at(float(u)), polygon.point_at(float(w))
    for pos, f in zip((u, w), fingers):
        _draw_cone(ax, polygon, pos, alpha, FINGER_COLORS.get(int(f), "k"))
    d = q - p
    ext = 0.15 * d
    ax.plot([p[0] - ext[0], q[0] + ext[0]], [p[1] - ext[1], q[1] + ext[1]],
            linestyle="--" if not fc else "-", color="tab:green" if fc else "tab:red",
            linewidth=1.2, zorder=4, gid="line of action")
    for xy, f in zip((p, q), fingers):
        _draw_finger(ax, xy, f)
    if title is None:
        title = f"(u, w) = ({float(u):.3g}, {float(w):.3g}): " + ("force closure" if fc
                                                               else "not force closure")
    ax.set_title(title, fontsize=9)
    return fig


def plot_grasps(polygon, grasps, half_angle_deg, *, ncols=None, titles=None):
    """Several grasps, one :func:`plot_grasp` panel each.

    Parameters
    ----------
    polygon : Polygon or str
    grasps : sequence of (u, w)
    half_angle_deg : float
    ncols : int, optional
        Panels per row (default up to 4).
    titles : sequence of str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = plot_grasps("builtin:rectangle", [(1.0, 4.0), (1.0, 4.5)], 10)
    >>> len(fig.axes)
    2
    """
    polygon = _as_polygon(polygon)
    grasps = [tuple(map(float, g)) for g in grasps]
    if not grasps:
        raise InvalidInputError("plot_grasps needs at least one grasp (u, w)")
    fig, axes = _grid(len(grasps), ncols=ncols)
    for k, (ax, (u, w)) in enumerate(zip(axes, grasps)):
        plot_grasp(polygon, u, w, half_angle_deg, ax=ax,
                   title=None if titles is None else titles[k])
    return fig


# ---------------------------------------------------------- (b) grasp space
def _node_colors(node_ids):
    from matplotlib import colormaps

    cmap = colormaps["tab20"]
    return cmap(np.asarray(node_ids) % 20)


def _piece_verts(G, idx=None):
    idx = np.arange(G.num_pieces) if idx is None else np.asarray(idx)
    V, C = G.vertices, G.counts
    return [V[k, : C[k]] for k in idx]


def _torus_copies(u, w, t, L):
    """Shifts ``(du, dw)`` by which a square of half-side ``t`` at ``(u, w)`` meets ``[0, L]²``."""
    out = []
    for du in (-L, 0.0, L):
        for dw in (-L, 0.0, L):
            if u + du + t > 0 and u + du - t < L and w + dw + t > 0 and w + dw - t < L:
                out.append((du, dw))
    return out


def plot_grasp_space(sg, *, grasp=None, squares=None, voronoi=None, cells=None, ax=None,
                     title=None):
    """Grasp space ``[0, L)²``: the force-closure pieces coloured by node.

    As the paper's Fig. 2.  The square's sides are the seams (``u = 0 ≡ L``,
    ``w = 0 ≡ L``).

    Parameters
    ----------
    sg : SwitchingGraph
    grasp : (u, w), optional
        A grasp to mark.
    squares : sequence of (u, w, t), optional
        ICR squares: axis-aligned, centre ``(u, w)``, half-side ``t`` (drawn on
        the torus, so a square crossing a seam reappears on the other side).
    voronoi : array_like, shape (k, 2, 2), or VoronoiDiagram(s), optional
        Segments to draw, for instance L∞ Voronoi edges: an array of
        segments, or objects with an ``edges`` array (one or a list).
    cells : bool, optional
        Draw the cell lines ``u = L_i`` and ``w = L_j`` (default: when the
        polygon has at most 40 edges).
    ax : matplotlib.axes.Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        The pieces are one :class:`~matplotlib.collections.PolyCollection`
        with ``gid="pieces"`` (one polygon per piece).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> fig = plot_grasp_space(sg, squares=[(1.0, 4.0, 0.1)])
    >>> pieces = [c for c in fig.axes[0].collections if c.get_gid() == "pieces"][0]
    >>> len(pieces.get_paths()) == sg.grasps.num_pieces
    True
    """
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.patches import Rectangle

    G, N, P = sg.grasps, sg.nodes, sg.polygon
    L = P.perimeter
    fig, ax = _figure(ax, figsize=(6.0, 6.0))
    colors = _node_colors(N.piece_node)
    pc = PolyCollection(_piece_verts(G), facecolors=colors, edgecolors=colors, linewidths=0.3,
                        gid="pieces", zorder=2)
    ax.add_collection(pc)
    if cells is None:
        cells = P.n <= 40
    if cells:
        cum = P.cumulative[1:-1]
        segs = [[(c, 0), (c, L)] for c in cum] + [[(0, c), (L, c)] for c in cum]
        ax.add_collection(LineCollection(segs, colors="0.8", linewidths=0.4, gid="cells",
                                         zorder=1))
    ax.add_patch(Rectangle((0, 0), L, L, fill=False, edgecolor="0.2", linewidth=1.0,
                           gid="seams", zorder=3))
    if squares is not None:
        sq = np.asarray(squares, dtype=float).reshape(-1, 3)
        for u, w, t in sq:
            u, w = u % L, w % L
            for du, dw in _torus_copies(u, w, t, L):
                ax.add_patch(Rectangle((u + du - t, w + dw - t), 2 * t, 2 * t, fill=False,
                                       edgecolor="k", linewidth=1.2, gid="squares", zorder=5))
            ax.plot([u], [w], marker="+", color="k", ms=6, gid="square centre", zorder=5)
    if voronoi is not None:
        if hasattr(voronoi, "edges"):  # a VoronoiDiagram
            voronoi = voronoi.edges
        elif isinstance(voronoi, (list, tuple)) and voronoi and hasattr(voronoi[0], "edges"):
            voronoi = np.concatenate([np.asarray(d.edges, float).reshape(-1, 2, 2)
                                      for d in voronoi])
        seg = np.asarray(voronoi, dtype=float).reshape(-1, 2, 2)
        ax.add_collection(LineCollection(seg, colors="tab:red", linewidths=0.8, gid="voronoi",
                                         zorder=4))
    if grasp is not None:
        u, w = float(grasp[0]) % L, float(grasp[1]) % L
        ax.plot([u], [w], marker="*", ms=12, color="k", markerfacecolor="gold", gid="grasp",
                zorder=6, linestyle="none")
    ax.set_xlim(-0.01 * L, 1.01 * L)
    ax.set_ylim(-0.01 * L, 1.01 * L)
    ax.set_aspect("equal")
    ax.set_xlabel("u (first finger, arc length)")
    ax.set_ylabel("w (second finger, arc length)")
    if title is None:
        title = (f"{P.name}, α = {sg.half_angle_deg:g}°: {G.num_pieces} pieces, "
                 f"{sg.num_nodes} nodes")
    ax.set_title(title, fontsize=9)
    return fig


# --------------------------------------------------------- (c) projections
def _arc_spans(arcs, L):
    """Arcs ``(start, end)`` (end may exceed L) as ``(x, width)`` spans inside ``[0, L]``."""
    spans = []
    for s, e in arcs:
        s, e = float(s), float(e)
        if e - s >= L:
            spans.append((0.0, L))
        elif e > L:
            spans += [(s, L - s), (0.0, e - L)]
        else:
            spans.append((s, e - s))
    return spans


def plot_projections(sg, a, b, *, ax=None, title=None):
    """Two nodes, their projections on the u and w axes and their overlap (paper Fig. 1).

    The projections are drawn as bars below (u) and left of (w) the square;
    the overlap that makes ``a`` and ``b`` neighbours in the switching graph is
    the red bar.

    Parameters
    ----------
    sg : SwitchingGraph
    a, b : int
        Node ids.
    ax : matplotlib.axes.Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 20)
    >>> a, b = next(iter(sg.graph.edges))
    >>> fig = plot_projections(sg, a, b)
    >>> sorted({c.get_gid() for c in fig.axes[0].collections})[:2]
    ['node a', 'node b']
    """
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Rectangle

    a, b = int(a), int(b)
    for v in (a, b):
        if not 0 <= v < sg.num_nodes:
            raise InvalidInputError(f"no node {v}; the graph has nodes 0..{sg.num_nodes - 1}")
    G, N, L = sg.grasps, sg.nodes, sg.perimeter
    fig, ax = _figure(ax, figsize=(6.0, 6.0))
    col = {a: "tab:blue", b: "tab:orange"}
    for v, name in ((a, "node a"), (b, "node b")):
        ax.add_collection(PolyCollection(_piece_verts(G, N.node_pieces[v]), facecolors=col[v],
                                         edgecolors=col[v], alpha=0.7, linewidths=0.3,
                                         gid=name, zorder=2))
    ax.add_patch(Rectangle((0, 0), L, L, fill=False, edgecolor="0.2", linewidth=1.0,
                           gid="seams"))
    h = 0.025 * L
    g = sg.graph
    edge = g.edges[a, b] if g.has_edge(a, b) else {"u_overlap": [], "w_overlap": []}
    rows = [(a, g.nodes[a]["u_arcs"], g.nodes[a]["w_arcs"], col[a], "proj a"),
            (b, g.nodes[b]["u_arcs"], g.nodes[b]["w_arcs"], col[b], "proj b"),
            (None, edge["u_overlap"], edge["w_overlap"], "tab:red", "overlap")]
    for k, (_, ua, wa, c, gid) in enumerate(rows):
        y = -(k + 1) * 1.6 * h
        us = _arc_spans(ua, L)
        ws = _arc_spans(wa, L)
        if us:
            ax.broken_barh(us, (y - h / 2, h), facecolors=c, gid=f"u {gid}")
        if ws:
            # w projections: horizontal bars of the transposed picture, i.e. vertical bars
            for s, wd in ws:
                ax.add_patch(Rectangle((y - h / 2, s), h, wd, facecolor=c, gid=f"w {gid}"))
    for s, wd in _arc_spans(edge["u_overlap"], L):
        ax.axvspan(s, s + wd, color="tab:red", alpha=0.08, gid="u overlap band", zorder=0)
    for s, wd in _arc_spans(edge["w_overlap"], L):
        ax.axhspan(s, s + wd, color="tab:red", alpha=0.08, gid="w overlap band", zorder=0)
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=col[a], label=f"node {a}"), Patch(color=col[b], label=f"node {b}"),
                       Patch(color="tab:red", label="overlap")], loc="upper right", fontsize=7)
    lo = -(len(rows) + 0.6) * 1.6 * h
    ax.set_xlim(lo, 1.01 * L)
    ax.set_ylim(lo, 1.01 * L)
    ax.set_aspect("equal")
    ax.set_xlabel("u")
    ax.set_ylabel("w")
    if title is None:
        axes = edge.get("axes") or []
        title = (f"nodes {a} and {b}: " + (f"overlap on {' and '.join(axes)}" if axes
                                           else "no overlap (not neighbours)"))
    ax.set_title(title, fontsize=9)
    return fig


# ------------------------------------------------------ (d) switching graph
def plot_switching_graph(sg, *, ax=None, seed=0, title=None):
    """The switching graph, nodes coloured by component, size ~ area.

    Parameters
    ----------
    sg : SwitchingGraph
    ax : matplotlib.axes.Axes, optional
    seed : int, optional
        Seed of the spring layout (the picture is reproducible).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        The nodes are one PathCollection with ``gid="graph nodes"``.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 20)
    >>> fig = plot_switching_graph(sg)
    >>> nodes = [c for c in fig.axes[0].collections if c.get_gid() == "graph nodes"][0]
    >>> len(nodes.get_offsets()) == sg.num_nodes
    True
    """
    import networkx as nx
    from matplotlib import colormaps

    fig, ax = _figure(ax, figsize=(6.0, 6.0))
    g = sg.graph
    if g.number_of_nodes() == 0:
        ax.text(0.5, 0.5, "no force-closure grasps", ha="center", va="center",
                transform=ax.transAxes)
        ax.set_axis_off()
        return fig
    pos = nx.spring_layout(g, seed=seed, k=1.5 / math.sqrt(g.number_of_nodes()))
    nodes = list(g.nodes)
    cmap = colormaps["tab10"]
    comp = [sg.component_of(v) for v in nodes]
    area = np.array([g.nodes[v]["area"] for v in nodes], dtype=float)
    size = 20 + 380 * np.sqrt(area / area.max()) if area.max() > 0 else np.full(len(nodes), 60)
    if g.number_of_edges():
        ec = nx.draw_networkx_edges(g, pos, ax=ax, edge_color="0.6", width=0.6)
        ec.set_gid("graph edges")
    pc = nx.draw_networkx_nodes(g, pos, nodelist=nodes, ax=ax, node_size=size,
                                node_color=[cmap(c % 10) for c in comp], edgecolors="0.2",
                                linewidths=0.4)
    pc.set_gid("graph nodes")
    if g.number_of_nodes() <= 60:
        nx.draw_networkx_labels(g, pos, ax=ax, font_size=6)
    ax.set_axis_off()
    if title is None:
        title = (f"switching graph: {sg.num_nodes} nodes, {sg.num_edges} edges, "
                 f"{sg.num_components} components")
    ax.set_title(title, fontsize=9)
    return fig


# ------------------------------------------------------------------- plans
