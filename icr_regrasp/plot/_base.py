"""Drawing helpers shared by every figure: figures, the object, fingers, cones."""

from __future__ import annotations

import math

import numpy as np

from ..polygon import Polygon
from ..shapeio import load_shape

__all__ = ["FINGER_COLORS", "use_pyplot"]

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
