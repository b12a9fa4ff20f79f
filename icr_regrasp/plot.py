"""Pictures: grasps, grasp space, projections, the switching graph, plans.

Every function returns a :class:`matplotlib.figure.Figure`; those that draw
one panel also accept ``ax=`` to draw into an existing axes.  Figures are built
without :mod:`matplotlib.pyplot` (no global figure registry, no GUI backend), so
they work headless; save them with ``fig.savefig("file.png")``, or call
:func:`use_pyplot` first to get pyplot-managed figures (``plt.show()``).  matplotlib
is imported inside the functions so that ``import icr_regrasp`` stays cheap.

Artists carry a ``gid`` naming what they show (``"object"``, ``"cone"``,
``"line of action"``, ``"pieces"``, ``"cells"``, ``"seams"``, ``"grasp"``,
``"squares"``, ``"voronoi"``, ``"finger 1"`` …), which is what the tests read.

Examples
--------
>>> import icr_regrasp as ir
>>> from icr_regrasp.plot import plot_grasp_space
>>> sg = ir.switching_graph("builtin:rectangle", 10)
>>> fig = plot_grasp_space(sg, grasp=(1.0, 4.0))
>>> [c.get_gid() for c in fig.axes[0].collections][:1]
['pieces']
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np

from .errors import InvalidInputError, PlanFormatError
from .grasps import half_angle, is_force_closure
from .plan import Plan, read_plan
from .polygon import Polygon
from .shapeio import load_shape

__all__ = ["FINGER_COLORS", "use_pyplot", "plot_grasp", "plot_grasps", "plot_grasp_space", "plot_projections",
           "plot_switching_graph", "plot_storyboard", "animate_plan", "plan_frames"]

#: Colours of fingers 1, 2 and 3.
FINGER_COLORS = {1: "tab:blue", 2: "tab:orange", 3: "tab:green"}
_FREE = "0.6"
_OBJECT_FACE, _OBJECT_EDGE = "0.88", "0.25"


_USE_PYPLOT = [False]


# ------------------------------------------------------------------ basics
def use_pyplot(flag=True) -> bool:
    """Register new figures with :mod:`matplotlib.pyplot` (for ``plt.show()``, notebooks).

    By default the figures are standalone (Agg canvas, no pyplot state), which
    suits scripts and servers; after ``use_pyplot()`` they are made with
    :func:`matplotlib.pyplot.figure`, so ``plt.show()`` shows them.

    Parameters
    ----------
    flag : bool, optional
        True to use pyplot, False for standalone figures.

    Returns
    -------
    bool
        The previous setting.

    Examples
    --------
    >>> previous = use_pyplot(False)
    >>> previous
    False
    """
    old = _USE_PYPLOT[0]
    _USE_PYPLOT[0] = bool(flag)
    return old


def _new_figure(figsize, layout="constrained"):
    if _USE_PYPLOT[0]:
        import matplotlib.pyplot as plt

        return plt.figure(figsize=figsize, layout=layout)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def _figure(ax=None, *, figsize=(6.0, 6.0)):
    """``(fig, ax)``: the given axes' figure, or a new figure."""
    if ax is not None:
        return ax.figure, ax
    fig = _new_figure(figsize)
    return fig, fig.add_subplot()


def _grid(n, *, ncols=None, size=3.2):
    """A figure with ``n`` axes on a grid (unused grid cells are not created)."""
    n = max(int(n), 1)
    ncols = int(ncols or min(n, 4))
    nrows = math.ceil(n / ncols)
    fig = _new_figure((size * ncols, size * nrows + 0.3))
    axes = [fig.add_subplot(nrows, ncols, k + 1) for k in range(n)]
    return fig, axes


def _as_polygon(polygon):

    return polygon if isinstance(polygon, Polygon) else load_shape(polygon)


def _draw_object(ax, polygon, *, label=True):
    from matplotlib.patches import Polygon as MplPolygon

    patch = MplPolygon(polygon.vertices, closed=True, facecolor=_OBJECT_FACE,
                       edgecolor=_OBJECT_EDGE, linewidth=1.0, gid="object", zorder=1)
    ax.add_patch(patch)
    v0 = polygon.vertices[0]
    ax.plot([v0[0]], [v0[1]], marker="o", ms=3, color=_OBJECT_EDGE, zorder=2, gid="v0")
    lo, hi = polygon.vertices.min(0), polygon.vertices.max(0)
    pad = 0.22 * polygon.diameter
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    return patch


def _normal_at(polygon, u):
    i, _ = polygon.edge_of(float(u))
    return polygon.normals[int(i)]


def _draw_cone(ax, polygon, u, alpha, color, *, scale=0.18):
    """A friction cone at ``u``: a wedge of half-angle ``alpha`` around the inward normal."""
    from matplotlib.patches import Polygon as MplPolygon

    p = polygon.point_at(float(u))
    n = _normal_at(polygon, u)
    r = scale * polygon.diameter
    c, s = math.cos(alpha), math.sin(alpha)
    left = np.array([c * n[0] - s * n[1], s * n[0] + c * n[1]])
    right = np.array([c * n[0] + s * n[1], -s * n[0] + c * n[1]])
    tri = np.array([p, p + r * left / c, p + r * right / c])
    patch = MplPolygon(tri, closed=True, facecolor=color, alpha=0.25, edgecolor=color,
                       linewidth=0.8, gid="cone", zorder=3)
    ax.add_patch(patch)
    return patch


def _draw_finger(ax, xy, finger, *, free=False, hollow=False, size=9):
    color = _FREE if free else FINGER_COLORS.get(int(finger), "k")
    (line,) = ax.plot([xy[0]], [xy[1]], marker="o", ms=size, linestyle="none", color=color,
                      markerfacecolor="white" if hollow else color, markeredgecolor=color,
                      markeredgewidth=1.5, zorder=6, gid=f"finger {int(finger)}")
    if not hollow:
        ax.annotate(str(int(finger)), xy, xytext=(6, 6), textcoords="offset points",
                    fontsize=8, color=color, zorder=7)
    return line


def _parking(polygon):
    """Where a free finger is drawn: off the object, upper right."""
    hi = polygon.vertices.max(0)
    d = polygon.diameter
    return np.array([hi[0] + 0.12 * d, hi[1] + 0.12 * d])


def _boundary_path(polygon, a, b, *, samples=None):
    """Points on the boundary from arc length ``a`` to ``b`` (unwrapped, either direction)."""
    a, b = float(a), float(b)
    L = polygon.perimeter
    if samples is None:
        # include every vertex passed so the drawn path follows the boundary exactly
        cum = polygon.cumulative[:-1]
        lo, hi = min(a, b), max(a, b)
        k0, k1 = math.floor(lo / L), math.floor(hi / L)
        vs = np.concatenate([cum + k * L for k in range(k0, k1 + 1)])
        vs = vs[(vs > lo) & (vs < hi)]
        t = np.concatenate([[a], vs if b >= a else vs[::-1], [b]])
    else:
        t = np.linspace(a, b, samples)
    return polygon.point_at(t)


# --------------------------------------------------------------- (a) grasps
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
def _plan_dict(plan, polygon=None) -> dict:
    """The plan as a dict in the plan format, checked lightly."""
    if isinstance(plan, Path) or (isinstance(plan, str) and not plan.lstrip().startswith("{")):
        try:
            plan = Path(plan).read_text(encoding="utf-8")
        except (OSError, ValueError) as err:
            raise PlanFormatError(f"cannot read plan {str(plan)!r}: {err}") from err
    if hasattr(plan, "to_dict") and not isinstance(plan, Plan):
        plan = plan.to_dict()          # plan-like objects
    plan = read_plan(plan).to_dict()
    if polygon is not None:
        L = polygon.perimeter
        if not polygon.tolerance.same_value(float(plan["perimeter"]), L):
            raise PlanFormatError(f"the plan is for a perimeter of {float(plan['perimeter']):.6g},"
                                  f" this shape has {L:.6g}: wrong shape?")
    return plan


def _states(plan):
    """Finger arc lengths before each step and after the last, as dicts finger -> u."""
    start = {int(k): float(v) for k, v in plan["start"].items()}
    if len(start) != 2:
        raise PlanFormatError(f"plan start must hold two fingers, got {sorted(start)}")
    states = [dict(start)]
    cur = dict(start)
    for k, st in enumerate(plan["steps"]):
        if st["kind"] == "align":
            f1, f2 = (int(f) for f in st["fingers"])
            if {f1, f2} != set(cur):
                raise PlanFormatError(f"step {k}: align moves fingers {f1}, {f2} but "
                                      f"{sorted(cur)} are grasping")
            end = st["path"][-1]
            cur = {f1: float(end[0]), f2: float(end[1])}
        else:
            keep, rel, place = int(st["keep"]), int(st["release"]), int(st["place"])
            if keep not in cur or rel not in cur or place in cur:
                raise PlanFormatError(f"step {k}: switch keep {keep}, release {rel}, place "
                                      f"{place} does not fit grasping fingers {sorted(cur)}")
            cur = {keep: cur[keep], place: float(st["at"])}
        states.append(dict(cur))
    return states


def _step_title(k, st):
    if st["kind"] == "align":
        f = st["fingers"]
        return f"{k + 1}. align fingers {f[0]} and {f[1]}"
    t = f"{k + 1}. switch: keep {st['keep']}, release {st['release']}, place {st['place']}"
    if st.get("margin") is not None:
        t += f"\n(margin {float(st['margin']):.3g})"
    return t


def _draw_region(ax, polygon, c, t, color):
    """An independent contact region: the boundary within ±t of arc length c."""
    xy = _boundary_path(polygon, c - t, c + t)
    ax.plot(xy[:, 0], xy[:, 1], color=color, linewidth=8, alpha=0.5, solid_capstyle="butt",
            gid="contact region", zorder=4)


def _draw_step(ax, polygon, st, before, after, alpha):
    """One storyboard panel."""
    from matplotlib.patches import FancyArrowPatch

    _draw_object(ax, polygon)
    park = _parking(polygon)
    if st["kind"] == "align":
        f1, f2 = (int(f) for f in st["fingers"])
        path = np.asarray(st["path"], dtype=float).reshape(-1, 2)
        start = {f1: before[f1], f2: before[f2]}
        for col, f in ((0, f1), (1, f2)):
            pts = [polygon.point_at(start[f])]
            seq = np.r_[start[f], path[:, col]]
            for a, b in zip(seq[:-1], seq[1:]):
                pts.append(_boundary_path(polygon, a, b))
            xy = np.vstack(pts)
            ax.plot(xy[:, 0], xy[:, 1], color=FINGER_COLORS.get(f, "k"), linewidth=2.5,
                    gid=f"path {f}", zorder=5)
            _draw_finger(ax, polygon.point_at(start[f]), f, hollow=True, size=6)
            _draw_finger(ax, polygon.point_at(after[f]), f)
        free = ({1, 2, 3} - {f1, f2}).pop()
        _draw_finger(ax, park, free, free=True)
    else:
        keep, rel, place = int(st["keep"]), int(st["release"]), int(st["place"])
        pk, pr, pp = (polygon.point_at(x) for x in (before[keep], before[rel], after[place]))
        ax.plot([pk[0], pr[0]], [pk[1], pr[1]], linestyle=":", color="0.45", linewidth=1,
                gid="line of action before", zorder=3)
        ax.plot([pk[0], pp[0]], [pk[1], pp[1]], linestyle="-", color="tab:green", linewidth=1,
                gid="line of action", zorder=3)
        sq = st.get("squares")
        if sq:
            (c, wa, t), (_, wb, _) = sq
            _draw_region(ax, polygon, c, t, FINGER_COLORS.get(keep, "k"))
            _draw_region(ax, polygon, wa, t, FINGER_COLORS.get(rel, "k"))
            _draw_region(ax, polygon, wb, t, FINGER_COLORS.get(place, "k"))
        _draw_finger(ax, pk, keep)
        _draw_finger(ax, pr, rel, hollow=True)
        _draw_finger(ax, pp, place)
        for a, b, f, gid in ((pr, park, rel, "release"), (park, pp, place, "place")):
            ax.add_patch(FancyArrowPatch(a, b, arrowstyle="-|>", mutation_scale=10,
                                         color=FINGER_COLORS.get(f, "k"), linewidth=1,
                                         connectionstyle="arc3,rad=0.2", gid=gid, zorder=6))
        ax.plot([park[0]], [park[1]], marker="s", ms=5, color=_FREE, gid="parking")
    if alpha is not None:
        fs = sorted(after)
        for f in fs:
            _draw_cone(ax, polygon, after[f], alpha, FINGER_COLORS.get(f, "k"), scale=0.12)
    ax.set_title(_step_title(st.get("_index", 0), st), fontsize=8)


def plot_storyboard(polygon, plan, *, half_angle_deg=None, ncols=None, title=None):
    """A regrasp plan as a storyboard: one panel per step.

    Align panels show the paths of the two contacts along the boundary (hollow
    marker: where they start, filled: where they end) and the free finger off
    the object (grey).  Switch panels show the kept finger, the released one
    (hollow, arrow away), the placed one (arrow in), the line of action before
    (dotted) and after (solid) and, for robust plans, the independent contact
    regions ``±t`` around the three contacts.  Fingers 1, 2, 3 have the colours
    of :data:`FINGER_COLORS`; friction cones are drawn at the grasp each step
    ends in.

    Parameters
    ----------
    polygon : Polygon or str
        The object the plan is for.
    plan : dict or Plan or path
        A plan in the ``icr-regrasp-plan/1`` format (a dict, an object with
        ``to_dict()``, or a JSON file path).
    half_angle_deg : float, optional
        Cone half-angle (default: the plan's ``half_angle_deg``).
    ncols : int, optional
        Panels per row (default up to 4).
    title : str, optional
        A title over the panels.

    Returns
    -------
    matplotlib.figure.Figure
        With one axes per step (one axes showing the start if there are no steps).

    Raises
    ------
    PlanFormatError
        If the plan is malformed or made for another shape.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> P = ir.load_shape("builtin:rectangle")          # 2 x 1, perimeter 6
    >>> plan = {"format": "icr-regrasp-plan/1", "perimeter": 6.0, "half_angle_deg": 10,
    ...         "objective": "fewest", "start": {"1": 1.0, "2": 4.0},
    ...         "goal": {"u": 1.2, "w": 3.9}, "robustness": None,
    ...         "steps": [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.2, 3.8]]},
    ...                   {"kind": "switch", "keep": 1, "release": 2, "place": 3, "at": 3.9,
    ...                    "margin": None, "squares": None}]}
    >>> len(plot_storyboard(P, plan).axes)
    2
    """
    polygon = _as_polygon(polygon)
    plan = _plan_dict(plan, polygon)
    deg = half_angle_deg if half_angle_deg is not None else plan.get("half_angle_deg")
    alpha = half_angle(deg) if deg is not None else None
    states = _states(plan)
    steps = plan["steps"]
    fig, axes = _grid(len(steps), ncols=ncols)
    if not steps:
        ax = axes[0]
        _draw_object(ax, polygon)
        for f, x in states[0].items():
            _draw_finger(ax, polygon.point_at(x), f)
        ax.set_title("the start is the goal: nothing to do", fontsize=8)
    for k, (ax, st) in enumerate(zip(axes, steps)):
        _draw_step(ax, polygon, dict(st, _index=k), states[k], states[k + 1], alpha)
    if title is None:
        n_sw = sum(s["kind"] == "switch" for s in steps)
        title = (f"{polygon.name}: {len(steps)} step{'s' * (len(steps) != 1)}, {n_sw} finger "
                 f"switch{'es' * (n_sw != 1)}")
        if plan.get("robustness") is not None:
            title += f", robustness {float(plan['robustness']):.3g}"
    fig.suptitle(title, fontsize=10)
    return fig


# --------------------------------------------------------------- animation
def plan_frames(polygon, plan, *, frames_per_step=16, hold=4):
    """The frames of a plan's animation: finger positions in the plane.

    Parameters
    ----------
    polygon : Polygon or str
    plan : dict or Plan
    frames_per_step : int, optional
        Frames for each align or switch step (an align step that does not
        move gets two).
    hold : int, optional
        Extra frames at the start and the end.

    Returns
    -------
    list of dict
        Each frame is ``{"fingers": {f: (x, y)}, "on": {f: bool}, "step": k,
        "caption": str}`` (``on`` False for a finger off the object).

    Examples
    --------
    >>> plan = {"format": "icr-regrasp-plan/1", "perimeter": 6.0, "half_angle_deg": 10,
    ...         "objective": "fewest", "start": {"1": 1.0, "2": 4.0},
    ...         "goal": {"u": 1.2, "w": 3.8}, "robustness": None,
    ...         "steps": [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.2, 3.8]]}]}
    >>> fr = plan_frames("builtin:rectangle", plan, frames_per_step=5, hold=1)
    >>> len(fr), sorted(fr[0]["fingers"])
    (7, [1, 2, 3])
    """
    polygon = _as_polygon(polygon)
    plan = _plan_dict(plan, polygon)
    states = _states(plan)
    park = _parking(polygon)
    n = max(int(frames_per_step), 2)

    def frame(pos, on, k, caption):
        return {"fingers": {f: tuple(map(float, p)) for f, p in pos.items()}, "on": dict(on),
                "step": k, "caption": caption}

    def at_rest(state):
        pos = {f: (polygon.point_at(state[f]) if f in state else park) for f in (1, 2, 3)}
        return pos, {f: f in state for f in (1, 2, 3)}

    out = [frame(*at_rest(states[0]), -1, "start")] * max(int(hold), 0)
    for k, st in enumerate(plan["steps"]):
        cap = _step_title(k, st).replace("\n", " ")
        before = states[k]
        if st["kind"] == "align":
            f1, f2 = (int(f) for f in st["fingers"])
            pts = np.vstack([[before[f1], before[f2]], np.asarray(st["path"], float).reshape(-1, 2)])
            seg = np.abs(np.diff(pts, axis=0)).max(axis=1)
            cum = np.r_[0.0, np.cumsum(seg)]
            if cum[-1] > 0:
                s = np.linspace(0.0, cum[-1], n)
                uu, ww = np.interp(s, cum, pts[:, 0]), np.interp(s, cum, pts[:, 1])
            else:  # nothing moves: a short pause
                uu, ww = np.full(2, pts[-1, 0]), np.full(2, pts[-1, 1])
            free = ({1, 2, 3} - {f1, f2}).pop()
            for a, b in zip(uu, ww):
                pos = {f1: polygon.point_at(a), f2: polygon.point_at(b), free: park}
                out.append(frame(pos, {f1: True, f2: True, free: False}, k, cap))
        else:
            keep, rel, place = int(st["keep"]), int(st["release"]), int(st["place"])
            pk, pr = polygon.point_at(before[keep]), polygon.point_at(before[rel])
            pp = polygon.point_at(float(st["at"]))
            half = n // 2
            for t in np.linspace(0.0, 1.0, half):  # the free finger comes in
                pos = {keep: pk, rel: pr, place: park + t * (pp - park)}
                out.append(frame(pos, {keep: True, rel: True, place: t >= 1.0}, k, cap))
            for t in np.linspace(0.0, 1.0, n - half):  # the released finger lifts off
                pos = {keep: pk, rel: pr + t * (park - pr), place: pp}
                out.append(frame(pos, {keep: True, rel: t <= 0.0, place: True}, k, cap))
    out += [frame(*at_rest(states[-1]), len(plan["steps"]) - 1, "goal")] * max(int(hold), 0)
    return out


def animate_plan(polygon, plan, path, *, fps=20, half_angle_deg=None, frames_per_step=16,
                 dpi=80):
    """Write an animation of a plan: the fingers slide along align paths and switch.

    Parameters
    ----------
    polygon : Polygon or str
    plan : dict or Plan or path
        A plan in the ``icr-regrasp-plan/1`` format.
    path : str or Path
        Output file: ``.gif`` (Pillow) or ``.mp4`` (needs ``ffmpeg`` on PATH).
    fps : int, optional
        Frames per second.
    half_angle_deg : float, optional
        Unused except for the title (default: the plan's).
    frames_per_step : int, optional
    dpi : int, optional

    Returns
    -------
    matplotlib.figure.Figure
        The figure the frames were drawn in (showing the last frame).

    Raises
    ------
    InvalidInputError
        For an unsupported file type, or ``.mp4`` without ffmpeg.
    PlanFormatError
        If the plan is malformed.
    """
    from matplotlib import animation

    path = Path(path)
    ext = path.suffix.lower()
    if ext not in (".gif", ".mp4"):
        raise InvalidInputError(f"cannot write an animation as {ext or 'a file without suffix'!r};"
                                " use .gif or .mp4")
    if ext == ".mp4" and (shutil.which("ffmpeg") is None
                          or not animation.writers.is_available("ffmpeg")):
        raise InvalidInputError("writing .mp4 needs ffmpeg on PATH (not found); write a .gif "
                                "instead")
    polygon = _as_polygon(polygon)
    plan = _plan_dict(plan, polygon)
    frames = plan_frames(polygon, plan, frames_per_step=frames_per_step)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4.5, 4.8))  # no layout engine: it would re-run on every frame
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.86))
    _draw_object(ax, polygon)
    deg = half_angle_deg if half_angle_deg is not None else plan.get("half_angle_deg")
    dots, labels = {}, {}
    for f in (1, 2, 3):
        (dots[f],) = ax.plot([], [], marker="o", ms=10, linestyle="none", zorder=6,
                             color=FINGER_COLORS[f], gid=f"finger {f}")
        labels[f] = ax.text(0, 0, str(f), fontsize=8, color=FINGER_COLORS[f], zorder=7)
    (line,) = ax.plot([], [], color="tab:green", linewidth=1, zorder=3, gid="line of action")
    cap = ax.set_title("", fontsize=8)
    off = 0.03 * polygon.diameter

    def draw(i):
        fr = frames[i]
        on = [f for f in (1, 2, 3) if fr["on"][f]]
        for f in (1, 2, 3):
            x, y = fr["fingers"][f]
            dots[f].set_data([x], [y])
            dots[f].set_markerfacecolor(FINGER_COLORS[f] if fr["on"][f] else "white")
            labels[f].set_position((x + off, y + off))
        if len(on) >= 2:
            p, q = (fr["fingers"][f] for f in on[:2])
            line.set_data([p[0], q[0]], [p[1], q[1]])
        else:
            line.set_data([], [])
        head = f"{polygon.name}" + (f", α = {float(deg):g}°" if deg is not None else "")
        cap.set_text(f"{head}\n{fr['caption']}")
        return [*dots.values(), *labels.values(), line, cap]

    anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    writer = (animation.PillowWriter(fps=fps) if ext == ".gif"
              else animation.FFMpegWriter(fps=fps))
    path.parent.mkdir(parents=True, exist_ok=True)
    anim.save(str(path), writer=writer, dpi=dpi)
    return fig
