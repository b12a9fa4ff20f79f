"""Figures of grasps on the object: the two contacts, their friction cones, the line of action."""

from __future__ import annotations

from ..core.errors import InvalidInputError
from ..grasp.closure import half_angle, is_force_closure
from ._base import (
    FINGER_COLORS,
    LINE_OF_ACTION,
    _as_polygon,
    _draw_cone,
    _draw_finger,
    _draw_object,
    _figure,
    _grid,
    _outward,
    _panel_aspect,
)

__all__ = ["plot_grasp", "plot_grasps"]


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
    fig, ax = _figure(ax, figsize=(4.5 * min(_panel_aspect(polygon), 1.6) ** 0.5,
                                   4.5 / min(_panel_aspect(polygon), 1.6) ** 0.5))
    _draw_object(ax, polygon, origin=True)
    fc = bool(is_force_closure(polygon, float(u), float(w), half_angle_deg))
    p, q = polygon.point_at(float(u)), polygon.point_at(float(w))
    for pos, f in zip((u, w), fingers):
        _draw_cone(ax, polygon, pos, alpha, FINGER_COLORS.get(int(f), "k"))
    d = q - p
    ext = 0.15 * d
    ax.plot([p[0] - ext[0], q[0] + ext[0]], [p[1] - ext[1], q[1] + ext[1]],
            linestyle="--" if not fc else "-", color=LINE_OF_ACTION if fc else "tab:red",
            linewidth=1.2, zorder=4, gid="line of action")
    for xy, pos, f in zip((p, q), (u, w), fingers):
        _draw_finger(ax, xy, f, outward=_outward(polygon, pos))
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
    fig, axes = _grid(len(grasps), ncols=ncols, aspect=_panel_aspect(polygon))
    for k, (ax, (u, w)) in enumerate(zip(axes, grasps)):
        plot_grasp(polygon, u, w, half_angle_deg, ax=ax,
                   title=None if titles is None else titles[k])
    return fig
