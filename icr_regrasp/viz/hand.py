"""Pictures of a hand: reachable arcs per finger, bases and links in the pose of each step."""

from __future__ import annotations

import numpy as np

from ..core.errors import InvalidInputError
from ..hand.binding import hand_for
from ..hand.model import Hand
from ._base import FINGER_COLORS, _as_polygon, _boundary_path, _draw_object, _grid
from .figures import piece_verts, plot_grasp_space
from .plans import plan_frames

__all__ = ["draw_hand", "plot_hand", "plot_pair_space", "draw_storyboard_hand", "hand_overlay",
           "plan_hand"]


def _to_object(hand, pts):
    """Palm-frame points back into the object's own frame (the inverse of the pose)."""
    x, y, th = hand.kinematics.pose
    c, s = np.cos(-th), np.sin(-th)
    q = np.asarray(pts, float) - [x, y]
    return np.stack([c * q[..., 0] - s * q[..., 1], s * q[..., 0] + c * q[..., 1]], axis=-1)


def draw_hand(ax, polygon, hand, contacts=None, *, arcs=True):
    """Draw ``hand`` on an axes that shows ``polygon`` in its own frame.

    Each finger's reachable arcs are drawn along the boundary in the finger's
    colour (``gid="reach f"``).  For a planar hand the bases are drawn
    (``"base f"``) and, for the fingers in ``contacts`` (``{finger: arc
    length}``), the links in an inverse-kinematics pose touching there
    (``"links f"``; a contact without a solution is marked ``"unreachable f"``).

    Examples
    --------
    >>> import matplotlib.figure
    >>> import icr_regrasp as ir
    >>> P = ir.load_shape("builtin:rectangle")
    >>> h = ir.Hand.planar(P, bases=[(1, -1), (3, 0.5), (1, 2)], links=[(1, 1)] * 3)
    >>> ax = matplotlib.figure.Figure().subplots()
    >>> draw_hand(ax, P, h, {1: 1.0})
    >>> sorted(g for g in (ln.get_gid() for ln in ax.lines) if g and g.startswith("links"))
    ['links 1']
    """
    polygon = _as_polygon(polygon)
    if not isinstance(hand, Hand):
        raise InvalidInputError(f"hand must be a Hand, got {type(hand).__name__}")
    hand = hand_for(hand, polygon)
    L = polygon.perimeter
    if arcs:
        for f in (1, 2, 3):
            r = hand.reach_of(f)
            if len(r) == 1 and r[0, 0] == 0.0 and r[0, 1] == L:
                continue                      # reaches everywhere: nothing to show
            for a, b in r:
                xy = _rail(polygon, a, b, f)
                ax.plot(xy[:, 0], xy[:, 1], color=FINGER_COLORS.get(f, "k"), linewidth=2.2,
                        solid_capstyle="butt", gid=f"reach {f}", zorder=1)
    if hand.kinematics is None:
        return
    kin = hand.kinematics
    pts = []
    for f in (1, 2, 3):
        base = _to_object(hand, kin.bases[f - 1])
        pts.append(base[None])
        ax.plot([base[0]], [base[1]], marker="s", markersize=7, color=FINGER_COLORS.get(f, "k"),
                linestyle="none", gid=f"base {f}", zorder=6)
        if contacts is None or f not in contacts:
            continue
        q = hand.ik(f, float(np.mod(contacts[f], L)))
        if q is None:
            p = polygon.point_at(contacts[f])
            ax.plot([p[0]], [p[1]], marker="x", color="red", markersize=9, gid=f"unreachable {f}",
                    zorder=7)
            continue
        chain = _to_object(hand, hand.forward(f, q))
        pts.append(chain)
        ax.plot(chain[:, 0], chain[:, 1], color=FINGER_COLORS.get(f, "k"), linewidth=2,
                marker="o", markersize=3, alpha=0.8, gid=f"links {f}", zorder=6)
    # keep the bases and links in view
    allp = np.concatenate(pts + [polygon.vertices])
    lo, hi = allp.min(0), allp.max(0)
    pad = 0.05 * float(np.max(hi - lo))
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    ax.set_xlim(min(x0, lo[0] - pad), max(x1, hi[0] + pad))
    ax.set_ylim(min(y0, lo[1] - pad), max(y1, hi[1] + pad))


#: the rails of the reachable arcs: finger f's runs outside the boundary at f times this
#: fraction of the object's diameter (separate rails, so no colours mix where reaches overlap)
RAIL_STEP = 0.022


def _rail(polygon, a, b, f):
    """The reachable arc ``[a, b]`` of finger ``f`` as its rail: the boundary path offset
    outward by ``f * RAIL_STEP`` of the diameter (shapely's offset curve, mitred).
    """
    import shapely

    xy = _boundary_path(polygon, a, b)
    if len(xy) < 2:
        return xy
    line = shapely.LineString(xy)
    # the polygon is counter-clockwise: outside is on the right, a negative offset
    off = line.offset_curve(-f * RAIL_STEP * polygon.diameter, join_style="mitre", mitre_limit=3.0)
    if off.is_empty:
        return xy
    parts = list(getattr(off, "geoms", [off]))
    return np.asarray(max(parts, key=lambda g: g.length).coords)


def plot_hand(polygon, hand, *, contacts=None, title=None):
    """One panel: the object, each finger's reachable arcs and (planar hands) bases and links.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> h = ir.Hand({1: [(0.0, 1.0)]}, min_separation=0.5)
    >>> fig = plot_hand("builtin:rectangle", h)
    >>> [ln.get_gid() for ln in fig.axes[0].lines if ln.get_gid() == "reach 1"]
    ['reach 1']
    """
    polygon = _as_polygon(polygon)
    fig, axes = _grid(1)
    ax = axes[0]
    _draw_object(ax, polygon, origin=True)
    draw_hand(ax, polygon, hand, contacts)
    h = hand_for(hand, polygon)
    ax.set_title(title or (f"{polygon.name}: reach " + ", ".join(
        f"{f}: {h.reach_fraction(f):.0%}" for f in (1, 2, 3))
        + f"; d = {h.min_separation:.3g}"), fontsize=8)
    handles = _hand_handles(fig, h)
    if handles:       # one entry a row, the figure taller by the rows
        fig.set_figheight(fig.get_figheight() + 0.16 * len(handles))
        fig.legend(handles=handles, loc="outside lower center", ncols=1, fontsize=7,
                   frameon=False)
    return fig


def draw_storyboard_hand(fig, polygon, hand, ends):
    """Draw ``hand`` into a storyboard's panels (:func:`~icr_regrasp.viz.plot_storyboard`).

    Each panel gets the reachable arcs and, for a planar hand, the links touching the
    contacts ``ends[k]`` its last (folded) step ends in; the legend names the reach
    arcs of each finger, the bases and the links.
    """
    panels = fig.axes[:len(ends)]
    for ax, contacts in zip(panels, ends):
        draw_hand(ax, polygon, hand, contacts)
    if hand.kinematics is not None and panels:   # one scale for every panel: the union of their views
        xs = np.array([ax.get_xlim() for ax in panels])
        ys = np.array([ax.get_ylim() for ax in panels])
        for ax in panels:
            ax.set_xlim(xs[:, 0].min(), xs[:, 1].max())
            ax.set_ylim(ys[:, 0].min(), ys[:, 1].max())
    if fig.legends:
        _add_hand_legend(fig, hand_for(hand, polygon))
    return fig


def _hand_handles(fig, hand):
    """Legend entries for what :func:`draw_hand` drew in ``fig``: reach arcs, bases, links."""
    from matplotlib.lines import Line2D

    gids = {ln.get_gid() for ax in fig.axes for ln in ax.lines}
    out = []
    for f in (1, 2, 3):
        if f"reach {f}" in gids:
            out.append(Line2D([], [], color=FINGER_COLORS.get(f, "k"), linewidth=2.2,
                              solid_capstyle="butt", label=f"reach of finger {f}"))
    full = [f for f in (1, 2, 3) if f"reach {f}" not in gids and hand.reach_fraction(f) == 1.0]
    if full and len(full) < 3:
        out.append(Line2D([], [], color="none", label=f"finger{'s' * (len(full) > 1)} "
                          f"{', '.join(map(str, full))}: reach{'es' * (len(full) == 1)} everywhere"))
    if any(g and g.startswith("base") for g in gids):
        out.append(Line2D([], [], color="0.3", marker="s", markersize=6, linestyle="none",
                          label="finger base"))
    if any(g and g.startswith("links") for g in gids):
        out.append(Line2D([], [], color="0.3", linewidth=2, marker="o", markersize=3, alpha=0.8,
                          label="links (a pose touching the contact)"))
    if any(g and g.startswith("unreachable") for g in gids):
        out.append(Line2D([], [], color="red", marker="x", markersize=8, linestyle="none",
                          label="no inverse-kinematics pose"))
    return out


def _add_hand_legend(fig, hand):
    """The storyboard's legend with the hand's entries added (rows made room for)."""
    extra = _hand_handles(fig, hand)
    if not extra:
        return
    old = fig.legends[0]
    handles = list(old.legend_handles)
    for h, t in zip(handles, old.get_texts()):
        h.set_label(t.get_text())
    ncols = old._ncols
    old.remove()
    rows = -(-len(handles) // ncols)
    handles += extra
    fig.set_figheight(fig.get_figheight() + 0.17 * (-(-len(handles) // ncols) - rows))
    fig.legend(handles=handles, loc="outside lower center", ncols=ncols, fontsize=7,
               frameon=False)


def plan_hand(d, polygon, hand):
    """The hand to draw a plan dict ``d`` with: ``hand``, or by default the one the plan
    records (format ``/2``), or ``None`` for a plan of free fingers.
    """
    if hand is None:
        if d.get("hand") is None:
            return None
        hand = Hand.from_dict(d["hand"], polygon, source="the plan's hand")
    if not isinstance(hand, Hand):
        raise InvalidInputError(f"hand must be a Hand, got {type(hand).__name__}")
    return hand


def hand_overlay(polygon, d, hand, *, frames_per_step=16):
    """The ``overlay`` of :func:`~icr_regrasp.viz.plans.write_animation` that draws ``hand``.

    The reachable arcs and (planar hands) the bases are drawn once, and the links of
    every finger on the object follow it in an inverse-kinematics pose.
    """
    hand = hand_for(hand, polygon)
    L = polygon.perimeter
    memo = {}    # (finger, contact) -> the links in the object's frame, or None

    def chain_of(f, u):
        key = (f, float(np.mod(u, L)))
        if key not in memo:
            q = hand.ik(f, key[1])
            memo[key] = None if q is None else _to_object(hand, hand.forward(f, q))
        return memo[key]

    def overlay(ax):
        draw_hand(ax, polygon, hand)
        if hand.kinematics is None:
            return lambda fr: []
        # every pose of the animation in view
        frames = plan_frames(polygon, d, frames_per_step=frames_per_step)
        pts = [c for fr in frames for f in (1, 2, 3) if fr["on"][f]
               for c in [chain_of(f, fr["u"][f])] if c is not None]
        if pts:
            allp = np.concatenate(pts)
            lo, hi = allp.min(0), allp.max(0)
            pad = 0.05 * float(np.max(hi - lo))
            (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
            ax.set_xlim(min(x0, lo[0] - pad), max(x1, hi[0] + pad))
            ax.set_ylim(min(y0, lo[1] - pad), max(y1, hi[1] + pad))
        links = {f: ax.plot([], [], color=FINGER_COLORS.get(f, "k"), linewidth=2, marker="o",
                            markersize=3, alpha=0.8, gid=f"links {f}", zorder=5)[0]
                 for f in (1, 2, 3)}

        def update(fr):
            for f, ln in links.items():
                chain = chain_of(f, fr["u"][f]) if fr["on"][f] else None
                if chain is None:
                    ln.set_data([], [])
                else:
                    ln.set_data(chain[:, 0], chain[:, 1])
            return list(links.values())

        return update

    return overlay


def plot_pair_space(sg, pair, *, grasp=None, ax=None, title=None):
    """The grasp space ``G_fg`` of one finger pair of a hand's graph.

    The pieces kept for the pair are coloured by node (``gid="pieces"``);
    what the hand removes from the free grasp set (unreachable for either
    finger, or the fingers too close) is shaded grey and hatched
    (``gid="removed"``, the free pieces drawn underneath).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10, hand=ir.Hand({1: [(0.0, 1.0)]}))
    >>> fig = plot_pair_space(sg, (1, 2))
    >>> sorted(c.get_gid() for c in fig.axes[0].collections if c.get_gid() in ("pieces", "removed"))
    ['pieces', 'removed']
    """
    from matplotlib.collections import PolyCollection

    f, g = (int(x) for x in pair)
    if (f, g) not in sg.spaces:
        raise InvalidInputError(f"pair must be one of {sorted(sg.spaces)}, got {pair!r}")
    view = sg.pair_view((f, g))
    fig = plot_grasp_space(view, grasp=grasp, ax=ax, title=title or (
        f"{sg.polygon.name}: fingers {f} (u) and {g} (w), {view.nodes.num_nodes} nodes"))
    a = fig.axes[0] if ax is None else ax
    base = PolyCollection(piece_verts(sg.grasps), facecolors="0.88", edgecolors="0.7",
                          hatch="////", linewidths=0.3, gid="removed", zorder=1.5)
    a.add_collection(base)
    a.set_xlabel(f"u: finger {f} (arc length)")
    a.set_ylabel(f"w: finger {g} (arc length)")
    return fig

