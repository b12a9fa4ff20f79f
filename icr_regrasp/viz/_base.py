"""Drawing helpers shared by every figure: figures, the object, fingers, cones."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..core.errors import PlanFormatError
from ..core.tolerance import PROBE_REL, SCORE_TIE
from ..geometry.polygon import Polygon
from ..io.plan import Plan, read_plan
from ..io.shapefiles import load_shape

__all__ = ["FINGER_COLORS", "LINE_OF_ACTION", "use_pyplot"]

#: Colours of fingers 1, 2 and 3.
FINGER_COLORS = {1: "tab:blue", 2: "tab:orange", 3: "tab:green"}
_FREE = "0.6"
_OBJECT_FACE, _OBJECT_EDGE = "0.88", "0.25"
#: Colour of the line of action (no finger uses it).
LINE_OF_ACTION = "tab:purple"
_PAD = 0.22  # margin around the object, as a fraction of its diameter


_USE_PYPLOT = [False]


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
    plan = read_plan(plan)
    if polygon is not None:
        plan.check_shape(polygon)
    return plan.to_dict()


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


def _plan_trace(plan):
    """A plan as a path in grasp space: ``(kind, step, points)`` pieces, points ``(k, 2)``.

    The coordinates are *slots*: the start's finger 1 is ``u`` and finger 2 is
    ``w``; a placed finger takes the released finger's slot, so a switch keeps
    one coordinate and an align path given in either finger order (``[2, 1]``
    is ``(w, u)``) lands where it belongs.  Values stay unwrapped.
    """
    start = {int(k): float(v) for k, v in plan["start"].items()}
    slot = dict(zip(sorted(start), (0, 1)))
    cur = np.array([start[f] for f in sorted(start, key=slot.get)])
    out = []
    for k, st in enumerate(plan["steps"]):
        if st["kind"] == "align":
            f1, f2 = (int(f) for f in st["fingers"])
            path = np.asarray(st["path"], dtype=float).reshape(-1, 2)
            pts = np.empty_like(path)
            pts[:, slot[f1]], pts[:, slot[f2]] = path[:, 0], path[:, 1]
            pts = np.vstack([cur, pts])
            out.append(("align", k, pts))
            cur = pts[-1].copy()
        else:
            rel, place = int(st["release"]), int(st["place"])
            slot[place] = slot.pop(rel)
            nxt = cur.copy()
            nxt[slot[place]] = float(st["at"])
            out.append(("switch", k, np.vstack([cur, nxt])))
            cur = nxt
    return out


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


def _grid(n, *, ncols=None, size=3.2, aspect=1.0):
    """A figure with ``n`` axes on a grid (unused grid cells are not created).

    ``aspect`` is a panel's width over its height (the panels keep their area).
    """
    n = max(int(n), 1)
    ncols = int(ncols or _fit_columns(n, aspect))
    nrows = math.ceil(n / ncols)
    pw, ph = size * math.sqrt(aspect), size / math.sqrt(aspect)
    fig = _new_figure((pw * ncols, (ph + 0.35) * nrows + 0.3))
    axes = [fig.add_subplot(nrows, ncols, k + 1) for k in range(n)]
    return fig, axes


#: The page a grid of panels is fitted to: width over height, and at most so many columns.
_PAGE_ASPECT, _MAX_COLUMNS = 1.6, 5


def _fit_columns(n, aspect):
    """Columns for ``n`` panels of width/height ``aspect``: a page-shaped grid, few empty cells.

    Examples
    --------
    >>> _fit_columns(1, 1.0), _fit_columns(4, 1.0), _fit_columns(5, 1.0), _fit_columns(9, 1.0)
    (1, 2, 3, 5)
    >>> _fit_columns(3, 4.0), _fit_columns(4, 0.25)
    (1, 4)
    """
    best = None
    for ncols in range(1, min(n, _MAX_COLUMNS) + 1):
        nrows = math.ceil(n / ncols)
        shape = abs(math.log(ncols * aspect / (nrows * (1 + 0.35 / 3.2)) / _PAGE_ASPECT))
        empty = (nrows * ncols - n) / n
        score = shape + 1.5 * empty
        if best is None or score < best[0] - SCORE_TIE:
            best = (score, ncols)
    return best[1]


def _panel_aspect(polygon):
    """Width over height of a panel showing the object with its margin."""
    lo, hi = polygon.vertices.min(0), polygon.vertices.max(0)
    pad = 2 * _PAD * polygon.diameter
    return float((hi[0] - lo[0] + pad) / (hi[1] - lo[1] + pad))


def _as_polygon(polygon):

    return polygon if isinstance(polygon, Polygon) else load_shape(polygon)


def _draw_object(ax, polygon, *, origin=False):
    """The object, filled; axes fitted to it.  ``origin`` marks ``u = 0`` (vertex ``v_0``)."""
    from matplotlib.patches import Polygon as MplPolygon

    patch = MplPolygon(polygon.vertices, closed=True, facecolor=_OBJECT_FACE,
                       edgecolor=_OBJECT_EDGE, linewidth=1.0, gid="object", zorder=1)
    ax.add_patch(patch)
    if origin:
        v0 = polygon.vertices[0]
        ax.plot([v0[0]], [v0[1]], marker="o", ms=3, color=_OBJECT_EDGE, zorder=2, gid="v0")
        ax.annotate("u = 0", v0, xytext=(-4, -4), textcoords="offset points", ha="right",
                    va="top", fontsize=6, color=_OBJECT_EDGE, zorder=2, gid="v0 label")
    lo, hi = polygon.vertices.min(0), polygon.vertices.max(0)
    pad = _PAD * polygon.diameter
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    return patch


def _normal_at(polygon, u):
    i, _ = polygon.edge_of(float(u))
    return polygon.normals[int(i)]


#: Probe distance (a fraction of the diameter) telling on which side of the boundary a ray
#: from a contact starts.
_PROBE = PROBE_REL


def _ray_room(polygon, p, d, reach, *, inside=True):
    """How far the ray ``p + s d`` (``0 < s <= reach``) runs before it meets the boundary again.

    ``p`` is on the boundary; points of the boundary at ``p`` itself (within the
    length tolerance) do not count.  Returns ``reach`` when the ray meets
    nothing, and 0 when the ray does not start into the object (``inside``)
    or out of it (``inside=False``).
    """
    import shapely

    d = np.asarray(d, float) / np.linalg.norm(d)
    probe = p + _PROBE * polygon.diameter * d
    if shapely.Polygon(polygon.vertices).covers(shapely.Point(probe)) != inside:
        return 0.0  # the ray leaves on the wrong side at once (a contact at a corner)
    ray = shapely.LineString([p, p + reach * d])
    hit = ray.intersection(shapely.LinearRing(polygon.vertices))
    pts = shapely.get_coordinates(hit)
    if len(pts) == 0:
        return float(reach)
    s = (pts - p) @ d
    s = s[s > polygon.tolerance.length(polygon.perimeter)]
    return float(s.min()) if len(s) else float(reach)


#: A cone (or an approach arrow) takes at most this fraction of the room along its rays,
#: so that in a thin part the two cones of a grasp across it never meet or poke through.
_ROOM_SHARE = 0.45


def _cone_triangle(polygon, u, alpha, *, scale=0.18):
    """The friction cone at ``u`` as a triangle ``(apex, left, right)`` inside the object.

    Its axis is the inward normal; its length is ``scale`` times the object's
    diameter, shortened to :data:`_ROOM_SHARE` of the room along the axis and
    along both sides (the local feature size), then until the triangle lies in
    the object.
    """
    import shapely

    p = polygon.point_at(float(u))
    n = _normal_at(polygon, u)
    c, s = math.cos(alpha), math.sin(alpha)
    left = np.array([c * n[0] - s * n[1], s * n[0] + c * n[1]])
    right = np.array([c * n[0] + s * n[1], -s * n[0] + c * n[1]])
    r = scale * polygon.diameter
    room = min(_ray_room(polygon, p, n, 4 * r),
               c * _ray_room(polygon, p, left, 4 * r / c),
               c * _ray_room(polygon, p, right, 4 * r / c))
    r = min(r, _ROOM_SHARE * room)
    shape = polygon.to_shapely()
    tol = polygon.tolerance.length(polygon.perimeter)
    for _ in range(12):  # a vertex poking in between the rays: shrink until inside
        tri = np.array([p, p + r * left / c, p + r * right / c])
        if shapely.Polygon(tri).difference(shape).area <= tol * r:
            break
        r *= 0.7
    return tri


def _draw_cone(ax, polygon, u, alpha, color, *, scale=0.18):
    """A friction cone at ``u``: a wedge of half-angle ``alpha`` around the inward normal."""
    from matplotlib.patches import Polygon as MplPolygon

    tri = _cone_triangle(polygon, u, alpha, scale=scale)
    patch = MplPolygon(tri, closed=True, facecolor=color, alpha=0.25, edgecolor=color,
                       linewidth=0.8, gid="cone", zorder=3)
    ax.add_patch(patch)
    return patch


#: Diameter (points) of a finger's disc with its edge, as drawn by :func:`_draw_finger`.
_FINGER_POINTS = 10.5


def _approach(polygon, u, *, scale=0.16):
    """``(near, far)``: a short straight approach to the contact at ``u`` from outside.

    Along the outward normal, at most ``scale`` times the diameter and
    :data:`_ROOM_SHARE` of the free room there, so it never crosses the object.
    """
    p = polygon.point_at(float(u))
    out = -_normal_at(polygon, u)
    r = scale * polygon.diameter
    r = min(r, 2 * _ROOM_SHARE * _ray_room(polygon, p, out, 4 * r, inside=False))
    gap = 0.08 * r
    return p + gap * out, p + r * out


def _draw_finger(ax, xy, finger, *, free=False, hollow=False, size=9, outward=None):
    """A finger at ``xy``; with ``outward`` (a unit vector) its disc touches the boundary there.

    The disc is then shifted by its radius along ``outward`` (in points, so at
    any zoom), so the finger sits against the object instead of over it, and
    a thin part stays visible; its data position stays the contact point.
    """
    from matplotlib.transforms import ScaledTranslation

    color = _FREE if free else FINGER_COLORS.get(int(finger), "k")
    transform, label = ax.transData, np.array([6.0, 6.0])
    if outward is not None:
        d = np.asarray(outward, float) / np.linalg.norm(outward)
        r = (size + 1.5) / 2  # points: the radius with the edge
        transform = transform + ScaledTranslation(*(d * r / 72), ax.figure.dpi_scale_trans)
        side = np.array([-d[1], d[0]])  # beside the disc, clear of an approach arrow
        label = d * r + side * (r + 5) + np.array([0.0, -3.0])
    (line,) = ax.plot([xy[0]], [xy[1]], marker="o", ms=size, linestyle="none", color=color,
                      markerfacecolor="white" if hollow else color, markeredgecolor=color,
                      markeredgewidth=1.5, zorder=6, gid=f"finger {int(finger)}",
                      transform=transform)
    if not hollow:
        ax.annotate(str(int(finger)), xy, xytext=tuple(label), textcoords="offset points",
                    fontsize=8, color=color, zorder=7, ha="center" if outward is not None
                    else "left", gid=f"finger {int(finger)} label")
    return line


def _outward(polygon, u):
    """The outward unit normal at arc length ``u``."""
    return -_normal_at(polygon, u)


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
