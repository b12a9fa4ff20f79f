"""Figures of grasp space: its pieces and nodes, projections, the switching graph."""

from __future__ import annotations

import numpy as np

from ..core.errors import InvalidInputError
from ._base import (
    _figure,
    _plan_dict,
    _plan_trace,
)
from .placement import component_layout, place_labels

__all__ = ["plot_grasp_space", "plot_projections", "plot_switching_graph", "node_colouring",
           "piece_verts"]

#: Qualitative palette of the node colours (adjacent nodes never share one).
_NODE_PALETTE = "tab10"
#: A node whose pieces fit in a box this small (a fraction of L) is also drawn as a dot.
_SMALL_NODE = 0.01


def piece_verts(G, idx=None):
    """The vertices of pieces ``idx`` (all by default) of a grasp set, one array per piece."""
    idx = np.arange(G.num_pieces) if idx is None else np.asarray(idx)
    V, C = G.vertices, G.counts
    return [V[k, : C[k]] for k in idx]


def _node_boxes(sg):
    """Bounding box ``(umin, wmin, umax, wmax)`` of every node's pieces, shape (nodes, 4)."""
    G, N = sg.grasps, sg.nodes
    V, C = G.vertices, G.counts
    mask = np.arange(V.shape[1])[None, :] < C[:, None]
    lo = np.where(mask[..., None], V, np.inf).min(axis=1)
    hi = np.where(mask[..., None], V, -np.inf).max(axis=1)
    boxes = np.empty((sg.num_nodes, 4))
    for v in range(sg.num_nodes):
        idx = N.node_pieces[v]
        boxes[v, :2] = lo[idx].min(axis=0)
        boxes[v, 2:] = hi[idx].max(axis=0)
    return boxes


def node_colouring(sg, *, gap=0.02):
    """Colour index of every node: no two neighbouring nodes share one.

    Neighbours are the switching graph's edges and every pair of nodes whose
    bounding boxes come within ``gap * L`` of each other in the picture; the
    colours come from :func:`networkx.greedy_color` (largest first), so few
    are needed.

    Parameters
    ----------
    sg : SwitchingGraph
    gap : float, optional
        How close (as a fraction of the perimeter) two nodes may come before
        they count as neighbours in the picture.

    Returns
    -------
    (numpy.ndarray, networkx.Graph)
        The colour index of each node (shape ``(nodes,)``) and the adjacency
        graph it colours.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 20)
    >>> colour, adj = node_colouring(sg)
    >>> all(colour[a] != colour[b] for a, b in adj.edges)
    True
    """
    import networkx as nx

    adj = nx.Graph()
    adj.add_nodes_from(range(sg.num_nodes))
    adj.add_edges_from(sg.graph.edges)
    if sg.num_nodes:
        bx = _node_boxes(sg)
        g = gap * sg.perimeter
        near = ((bx[:, None, 0] <= bx[None, :, 2] + g) & (bx[None, :, 0] <= bx[:, None, 2] + g)
                & (bx[:, None, 1] <= bx[None, :, 3] + g) & (bx[None, :, 1] <= bx[:, None, 3] + g))
        i, j = np.nonzero(np.triu(near, 1))
        adj.add_edges_from(zip(i.tolist(), j.tolist()))
    col = nx.greedy_color(adj, strategy="largest_first")
    return np.array([col[v] for v in range(sg.num_nodes)], dtype=int), adj


def _node_palette(k):
    from matplotlib import colormaps

    name = _NODE_PALETTE if k <= 10 else "tab20"
    cmap = colormaps[name]
    return [cmap(i % cmap.N) for i in range(max(k, 1))]


def _torus_copies(u, w, t, L):
    """Shifts ``(du, dw)`` by which a square of half-side ``t`` at ``(u, w)`` meets ``[0, L]²``."""
    out = []
    for du in (-L, 0.0, L):
        for dw in (-L, 0.0, L):
            if u + du + t > 0 and u + du - t < L and w + dw + t > 0 and w + dw - t < L:
                out.append((du, dw))
    return out


def _on_torus(pts, L, *, step=None):
    """An unwrapped polyline, densified and taken mod ``L``, with NaN breaks at the seams."""
    pts = np.asarray(pts, float)
    step = step or L / 200
    dense = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:]):
        k = max(int(np.ceil(np.abs(b - a).max() / step)), 1)
        dense.append(a + (b - a) * np.linspace(0, 1, k + 1)[1:, None])
    xy = np.vstack(dense)
    m = np.mod(xy, L)
    jump = np.abs(np.diff(m, axis=0)).max(axis=1) > L / 2
    return np.insert(m, np.flatnonzero(jump) + 1, np.nan, axis=0)


def _draw_plan(ax, plan, L):
    """The plan over grasp space: align paths (solid), switches (dashed arrows), start, goal."""
    import matplotlib.patheffects as pe
    from matplotlib.patches import FancyArrowPatch

    halo = [pe.withStroke(linewidth=3.2, foreground="white")]
    trace = _plan_trace(plan)
    n_sw = 0
    for kind, _, pts in trace:
        if kind == "align":
            xy = _on_torus(pts, L)
            ax.plot(xy[:, 0], xy[:, 1], color="k", linewidth=1.6, zorder=7, gid="plan align",
                    path_effects=halo, solid_capstyle="round")
        else:
            n_sw += 1
            # a switch is a jump: drawn the short way round the torus, broken at a seam
            a = pts[0]
            b = a + (np.mod(pts[1] - a + L / 2, L) - L / 2)
            xy = _on_torus([a, b], L)
            parts = np.split(xy, np.flatnonzero(np.isnan(xy[:, 0])))
            parts = [q[np.isfinite(q[:, 0])] for q in parts]
            parts = [q for q in parts if len(q) >= 2]
            for q in parts[:-1]:
                ax.plot(q[[0, -1], 0], q[[0, -1], 1], color="k", linestyle="--", linewidth=1.0,
                        zorder=7, gid="plan switch")
            q = parts[-1]
            ax.add_patch(FancyArrowPatch(q[0], q[-1], arrowstyle="-|>", mutation_scale=10,
                                         color="k", linestyle="--", linewidth=1.0, zorder=7,
                                         gid="plan switch", shrinkA=0, shrinkB=0))
            mid = q[len(q) // 2]
            ax.annotate(f"S{n_sw}", mid, xytext=(4, 2), textcoords="offset points", fontsize=7,
                        zorder=8, gid="plan switch label", path_effects=halo)
    start = np.mod(trace[0][2][0], L) if trace else None
    end = np.mod(trace[-1][2][-1], L) if trace else None
    if start is not None:
        ax.plot([start[0]], [start[1]], marker="o", ms=7, color="k", markerfacecolor="white",
                linestyle="none", zorder=9, gid="plan start", label="plan start")
        ax.plot([end[0]], [end[1]], marker="*", ms=12, color="k", markerfacecolor="gold",
                linestyle="none", zorder=9, gid="plan goal", label="plan goal")
    return n_sw


def plot_grasp_space(sg, *, grasp=None,  # noqa: PLR0913  # keyword-only options
                     squares=None, voronoi=None, cells=None, plan=None, labels=None, ax=None,
                     title=None):
    """Grasp space ``[0, L)²``: the force-closure pieces coloured by node.

    As the paper's Fig. 2.  The square's sides are the seams (``u = 0 ≡ L``,
    ``w = 0 ≡ L``).  Nodes that touch or nearly touch in the picture, or are
    neighbours in the switching graph, never share a colour
    (:func:`node_colouring`); each node is labelled with its id.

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
    plan : dict or Plan or path, optional
        A plan for this shape to draw over the pieces: align paths solid,
        switches as dashed arrows ``S1, S2, …`` (one coordinate kept), the
        start as a circle and the end as a star.  Coordinates follow the
        fingers: ``u`` is the start's finger 1, ``w`` its finger 2, and a
        placed finger takes the released one's coordinate, so paths given in
        either finger order are drawn where they belong.  A switch is a jump,
        drawn the short way round the torus.
    labels : bool, optional
        Write each node's id on its largest piece (default: up to 400 nodes),
        largest node first, where the text overlaps no other label (or a little
        aside, still in the node's box); the nodes left out are named under
        the x axis.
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
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Rectangle

    G, P = sg.grasps, sg.polygon
    L = P.perimeter
    fig, ax = _figure(ax, figsize=(6.0, 6.0))
    where = _draw_nodes(ax, sg, labels)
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
        _draw_squares(ax, squares, L)
    if voronoi is not None:
        _draw_segments(ax, voronoi)
    if grasp is not None:
        u, w = float(grasp[0]) % L, float(grasp[1]) % L
        ax.plot([u], [w], marker="*", ms=12, color="k", markerfacecolor="gold", gid="grasp",
                zorder=6, linestyle="none")
    n_sw = None
    if plan is not None:
        n_sw = _draw_plan(ax, _plan_dict(plan, P), L)
    ax.set_xlim(-0.01 * L, 1.01 * L)
    ax.set_ylim(-0.01 * L, 1.01 * L)
    ax.set_aspect("equal")
    ax.set_xlabel("u: arc length of the first finger")
    ax.set_ylabel("w: arc length of the second finger")
    if title is None:
        title = (f"{P.name}, α = {sg.half_angle_deg:g}°: {_count(G.num_pieces, 'piece')}, "
                 f"{_count(sg.num_nodes, 'node')}")
        if n_sw is not None:
            title += f"; the plan ({_count(n_sw, 'switch', 'switches')})"
    ax.set_title(title, fontsize=9)
    if where is not None:
        _label_nodes(ax, sg, where)
    return fig


def _draw_nodes(ax, sg, labels):
    """The pieces coloured by node and a dot for each node too small to see; with ``labels``
    (default: up to 400 nodes) what :func:`_label_nodes` needs: each node's label point (its
    largest piece's centroid), its box and the pieces' areas.
    """
    from matplotlib.collections import PolyCollection

    G, N, L = sg.grasps, sg.nodes, sg.polygon.perimeter
    colour, _ = node_colouring(sg)
    palette = _node_palette(int(colour.max()) + 1 if len(colour) else 1)
    colors = [palette[colour[v]] for v in N.piece_node] if G.num_pieces else []
    pc = PolyCollection(piece_verts(G), facecolors=colors, edgecolors=colors, linewidths=0.3,
                        gid="pieces", zorder=2)
    ax.add_collection(pc)
    if labels is None:
        labels = sg.num_nodes <= 400
    if sg.num_nodes:
        area = np.asarray(G.areas, float)
        centre = np.array([_centroid(G.vertices[k, : G.counts[k]]) for k in
                           (N.node_pieces[v][int(np.argmax(area[N.node_pieces[v]]))]
                            for v in range(sg.num_nodes))])
        bx = _node_boxes(sg)
        small = np.flatnonzero((bx[:, 2:] - bx[:, :2]).max(axis=1) < _SMALL_NODE * L)
        if len(small):  # nodes too small to see as areas: a dot in their colour
            ax.scatter(centre[small, 0], centre[small, 1], s=14, zorder=3, linewidths=0,
                       c=[palette[colour[v]] for v in small], gid="small nodes")
        if labels:
            return centre, bx, area, small
    return None


#: How many unlabelled nodes the note under grasp space names.
_NOTE_NAMES = 8
#: A node whose pieces cover fewer square pixels than this (and no dot) gets no label.
_SEEN_PX2 = 30.0
#: How far (points) a small node's label may sit from its dot.
_ASIDE_PT = 10.0


def _label_nodes(ax, sg, where):
    """Each node's id at a point of its largest piece, largest node first, where it overlaps
    no other label (else a little aside, still inside the node's box); the nodes left
    out are named in a second line of the x label.
    """
    import matplotlib.patheffects as pe

    centre, bx, area, small = where
    N = sg.nodes
    size = np.array([area[N.node_pieces[v]].sum() for v in range(sg.num_nodes)])
    ax.figure.draw_without_rendering()
    k = float(np.diff(ax.transData.transform([(0, 0), (1, 0)]), axis=0)[0, 0])   # pixels per unit
    dot = np.zeros(sg.num_nodes, bool)
    dot[small] = True
    # a node too thin to see (and not drawn as a dot) is named in the note, not labelled
    seen = dot | (size * k * k >= _SEEN_PX2)
    aside = _ASIDE_PT * ax.figure.dpi / 72 / k        # a dot's label may sit this far from it
    within = np.where(dot[:, None], bx + np.array([-aside, -aside, aside, aside]), bx)
    order = [int(v) for v in np.argsort(-size, kind="stable") if seen[v]]
    hidden = [int(v) for v in np.flatnonzero(~seen)]
    halo = [pe.withStroke(linewidth=2, foreground="white")]
    base = ax.get_xlabel()
    note = ""
    for attempt in range(3):    # the note changes the layout: place again on the new one
        placed, skipped = place_labels(ax, centre, [str(v) for v in range(sg.num_nodes)],
                                       order=order, within=within, aside=dot, settle=False,
                                       gid="node label", zorder=6, path_effects=halo)
        new = _skipped_note(sorted(skipped + hidden))
        if new == note or attempt == 2:
            break
        note = new
        for t in placed:        # lay out again without them (labels are slow to draw)
            t.remove()
        ax.set_xlabel(base + (f"\n{note}" if note else ""))
        ax.figure.draw_without_rendering()
    note = new
    ax.set_xlabel(base + (f"\n{note}" if note else ""))
    return note


def _skipped_note(skipped):
    """``"not labelled (small or crowded): 3, 7, … (+5)"``, or ``""``."""
    if not skipped:
        return ""
    names = ", ".join(map(str, skipped[:_NOTE_NAMES]))
    more = f", … (+{len(skipped) - _NOTE_NAMES})" if len(skipped) > _NOTE_NAMES else ""
    return f"not labelled (small or crowded): {names}{more}"


def _draw_squares(ax, squares, L):
    """ICR squares ``(u, w, t)`` on the torus (a square across a seam reappears opposite)."""
    from matplotlib.patches import Rectangle

    sq = np.asarray(squares, dtype=float).reshape(-1, 3)
    for u, w, t in sq:
        u, w = u % L, w % L
        for du, dw in _torus_copies(u, w, t, L):
            ax.add_patch(Rectangle((u + du - t, w + dw - t), 2 * t, 2 * t, fill=False,
                                   edgecolor="k", linewidth=1.2, gid="squares", zorder=5))
        ax.plot([u], [w], marker="+", color="k", ms=6, gid="square centre", zorder=5)


def _draw_segments(ax, voronoi):
    """Segments (an array, or Voronoi diagrams' ``edges``, one or a list) in red."""
    from matplotlib.collections import LineCollection

    if hasattr(voronoi, "edges"):  # a VoronoiDiagram
        voronoi = voronoi.edges
    elif isinstance(voronoi, (list, tuple)) and voronoi and hasattr(voronoi[0], "edges"):
        voronoi = np.concatenate([np.asarray(d.edges, float).reshape(-1, 2, 2)
                                  for d in voronoi])
    seg = np.asarray(voronoi, dtype=float).reshape(-1, 2, 2)
    ax.add_collection(LineCollection(seg, colors="tab:red", linewidths=0.8, gid="voronoi",
                                     zorder=4))


def _count(k, one, many=None):
    """``"1 node"``, ``"2 nodes"``."""
    return f"{k} {one if k == 1 else (many or one + 's')}"


def _centroid(q):
    """Area centroid of a convex polygon (its vertex mean if it is degenerate)."""
    x, y = np.asarray(q, float).T
    cr = x * np.roll(y, -1) - np.roll(x, -1) * y
    a = cr.sum() / 2
    if abs(a) <= 0:
        return float(x.mean()), float(y.mean())
    return (float(((x + np.roll(x, -1)) * cr).sum() / (6 * a)),
            float(((y + np.roll(y, -1)) * cr).sum() / (6 * a)))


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

    The view is zoomed on the two nodes; their projections are drawn as bars
    below (u) and left of (w) the view, and the overlap that makes ``a`` and
    ``b`` neighbours in the switching graph is the red bar (and the pale band).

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
    fig, ax = _figure(ax, figsize=(6.4, 5.6))
    # the window: both nodes with a margin, inside the grasp space
    bx = _node_boxes(sg)[[a, b]]
    lo, hi = bx[:, :2].min(axis=0), bx[:, 2:].max(axis=0)
    span = np.minimum(np.maximum((hi - lo) * 1.15, 0.04 * L), 1.02 * L)
    mid = np.clip(0.5 * (lo + hi), span / 2 - 0.01 * L, 1.01 * L - span / 2)
    (x0, y0), (xw, yw) = mid - span / 2, span
    side = float(span.max())
    col = {a: "tab:blue", b: "tab:orange"}
    for v, name in ((a, "node a"), (b, "node b")):
        ax.add_collection(PolyCollection(piece_verts(G, N.node_pieces[v]), facecolors=col[v],
                                         edgecolors=col[v], alpha=0.7, linewidths=0.3,
                                         gid=name, zorder=2))
    ax.add_patch(Rectangle((0, 0), L, L, fill=False, edgecolor="0.2", linewidth=1.0,
                           gid="seams"))
    h = 0.025 * side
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
            ax.broken_barh(us, (y0 + y * yw / side - h * yw / side / 2, h * yw / side),
                           facecolors=c, gid=f"u {gid}")
        if ws:
            # w projections: horizontal bars of the transposed picture, i.e. vertical bars
            for s, wd in ws:
                ax.add_patch(Rectangle((x0 + (y - h / 2) * xw / side, s), h * xw / side, wd,
                                       facecolor=c, gid=f"w {gid}"))
    for s, wd in _arc_spans(edge["u_overlap"], L):
        ax.axvspan(s, s + wd, color="tab:red", alpha=0.08, gid="u overlap band", zorder=0)
    for s, wd in _arc_spans(edge["w_overlap"], L):
        ax.axhspan(s, s + wd, color="tab:red", alpha=0.08, gid="w overlap band", zorder=0)
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=col[a], label=f"node {a}"), Patch(color=col[b], label=f"node {b}"),
                       Patch(color="tab:red", label="overlap")], loc="upper left",
              bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0)
    bars = (len(rows) + 0.6) * 1.6 * h
    ax.set_xlim(x0 - bars * xw / side, x0 + xw)
    ax.set_ylim(y0 - bars * yw / side, y0 + yw)
    ax.spines[["top", "right"]].set_visible(False)
    ax.set_xticks([t for t in ax.get_xticks() if x0 <= t <= x0 + xw])
    ax.set_yticks([t for t in ax.get_yticks() if y0 <= t <= y0 + yw])
    ax.set_xlabel("u (arc length); bars: projections on the u axis")
    ax.set_ylabel("w (arc length); bars: projections on the w axis")
    if title is None:
        axes = edge.get("axes") or []
        title = (f"nodes {a} and {b}: " + (f"overlap on {' and '.join(axes)}" if axes
                                           else "no overlap (not neighbours)"))
    ax.set_title(title, fontsize=9)
    return fig


# ------------------------------------------------------ (d) switching graph
def plot_switching_graph(sg, *, ax=None, seed=0, title=None):
    """The switching graph, nodes coloured by component, size ~ area.

    Each connected component is laid out on its own and the components are
    packed in rows, largest first (:func:`~icr_regrasp.viz.placement.component_layout`),
    so they never overlap; node sizes shrink as the count grows.

    Parameters
    ----------
    sg : SwitchingGraph
    ax : matplotlib.axes.Axes, optional
    seed : int, optional
        Seed of the spring layouts (the picture is reproducible).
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
    pos = component_layout(g, seed=seed)
    nodes = list(g.nodes)
    cmap = colormaps["tab10"]
    comp = [sg.component_of(v) for v in nodes]
    area = np.array([g.nodes[v]["area"] for v in nodes], dtype=float)
    top = min(400.0, 3e4 / len(nodes))     # a node's disc stays within its share of the picture
    size = (top * (0.05 + 0.95 * np.sqrt(area / area.max())) if area.max() > 0
            else np.full(len(nodes), top / 6))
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
        title = (f"switching graph: {_count(sg.num_nodes, 'node')}, "
                 f"{_count(sg.num_edges, 'edge')}, {_count(sg.num_components, 'component')}")
    ax.set_title(title, fontsize=9)
    return fig


# ------------------------------------------------------------------- plans
