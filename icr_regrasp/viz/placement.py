"""Where marks go in a picture: graph layouts by component, labels that do not overlap.

:func:`component_layout` lays out each connected component of a graph on its
own and packs the components in rows, largest first, so that no two
components share any part of the picture.  :func:`place_labels` writes labels
greedily in a given order (for instance by node size), each where its text box
overlaps no label already written, and reports the ones it left out.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["component_layout", "place_labels"]

#: Offsets (points) tried, in order, for a label whose own place is taken.
_OFFSETS = ((0, 0), (0, 7), (0, -7), (9, 0), (-9, 0), (8, 6), (-8, 6), (8, -6), (-8, -6))
#: Margin (fraction of a component's box) between a component and its box's sides.
_PAD = 0.08


def component_layout(g, *, seed=0):
    """Node positions with every connected component in a box of its own.

    Each component gets a spring layout of its own, scaled into a square box
    whose side grows like the square root of its node count; the boxes are
    packed in rows from the top, largest component first, into roughly a square.  Boxes
    never overlap, so neither do the components.

    Parameters
    ----------
    g : networkx.Graph
    seed : int, optional
        Seed of the spring layouts (the layout is reproducible).

    Returns
    -------
    dict
        ``node -> (x, y)`` (numpy arrays), all in ``[0, 1]²``.

    Examples
    --------
    >>> import networkx as nx
    >>> g = nx.disjoint_union(nx.cycle_graph(6), nx.path_graph(3))
    >>> pos = component_layout(g)
    >>> big = np.array([pos[v] for v in range(6)])
    >>> small = np.array([pos[v] for v in range(6, 9)])
    >>> bool((big.max(0) < small.min(0)).any() or (small.max(0) < big.min(0)).any())   # apart
    True
    """
    import networkx as nx

    comps = sorted((sorted(c) for c in nx.connected_components(g)), key=lambda c: (-len(c), c[0]))
    if not comps:
        return {}
    sides = np.sqrt([len(c) for c in comps])
    width = max(sides[0], 1.15 * math.sqrt(float((sides ** 2).sum())))
    corner, x, y, row = [], 0.0, 0.0, 0.0
    for s in sides:                       # rows of boxes, a new row when this one is full
        if x > 0 and x + s > width:
            x, y, row = 0.0, y + row, 0.0
        corner.append((x, y))
        x, row = x + s, max(row, s)
    corner = np.array(corner)
    extent = max(float((corner[:, 0] + sides).max()), float((corner[:, 1] + sides).max()))
    pos = {}
    for c, s, (cx, cy) in zip(comps, sides, corner):
        if len(c) == 1:
            unit = np.full((1, 2), 0.5)
        else:
            p = nx.spring_layout(g.subgraph(c), seed=seed, k=1.5 / math.sqrt(len(c)))
            xy = np.array([p[v] for v in c], float)
            lo, span = xy.min(axis=0), float(np.ptp(xy, axis=0).max()) or 1.0
            unit = (xy - lo) / span + (1 - np.ptp(xy, axis=0) / span) / 2
            unit = _PAD + (1 - 2 * _PAD) * unit
        xy = (np.array([cx, extent - cy - s]) + s * unit) / extent   # first row on top
        pos.update(zip(c, xy))
    return pos


def place_labels(ax, points, texts, *, order=None, within=None, aside=None, fontsize=6,  # noqa: PLR0913
                 settle=True, **kw):
    """Write ``texts[i]`` at ``points[i]`` unless its box would overlap a label written before.

    The labels are taken in ``order`` (default: as given).  Each is tried at its
    point, then at a few small offsets; an offset place counts only if it stays
    inside ``within[i]`` (a data box ``(x0, y0, x1, y1)``, for instance the
    node's own).  Text extents come from the figure's renderer, after its
    layout is settled, so the boxes are the ones drawn.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    points : array_like, shape (k, 2)
        Data coordinates of the labels' places.
    texts : sequence of str
    order : sequence of int, optional
    within : array_like, shape (k, 4), optional
        Where an offset label may go; without it only the labels' own places count.
    aside : array_like of bool, shape (k,), optional
        Labels that never cover their point (a dot's label): offsets only.
    fontsize : float, optional
    settle : bool, optional
        Lay the figure out first (default); ``False`` when the caller just did.
    **kw
        More :meth:`~matplotlib.axes.Axes.annotate` options (``gid``, ``zorder``, …).

    Returns
    -------
    placed : list of matplotlib.text.Annotation
    skipped : list of int
        The labels left out, in ``order``.

    Examples
    --------
    >>> from icr_regrasp.viz._base import _figure
    >>> fig, ax = _figure(None, figsize=(2, 2))
    >>> placed, skipped = place_labels(ax, [(0.5, 0.5), (0.5, 0.5), (0.1, 0.9)], ["a", "b", "c"])
    >>> [t.get_text() for t in placed], skipped
    (['a', 'c'], [1])
    """
    pts = np.asarray(points, float).reshape(-1, 2)
    order = range(len(pts)) if order is None else order
    fig = ax.figure
    if settle:
        fig.draw_without_rendering()               # settle the layout: transforms are final
    renderer = fig.canvas.get_renderer()
    to_px, px = ax.transData, fig.dpi / 72.0
    boxes = np.empty((0, 4))
    placed, skipped = [], []
    for i in order:
        t = ax.annotate(texts[i], tuple(pts[i]), xytext=(0, 0), textcoords="offset points",
                        fontsize=fontsize, ha="center", va="center", annotation_clip=True, **kw)
        t.set_in_layout(False)
        e = t.get_window_extent(renderer)          # measured once; an offset only shifts it
        for dx, dy in _OFFSETS[1:] if aside is not None and aside[i] else _OFFSETS:
            if (dx or dy) and not _offset_within(to_px, fig.dpi, pts[i], (dx, dy),
                                                 None if within is None else within[i]):
                continue
            b = np.array([e.x0 + dx * px, e.y0 + dy * px, e.x1 + dx * px, e.y1 + dy * px])
            hit = ((boxes[:, 0] < b[2]) & (b[0] < boxes[:, 2]) & (boxes[:, 1] < b[3])
                   & (b[1] < boxes[:, 3]))
            if not hit.any():
                t.xyann = (dx, dy)
                boxes = np.vstack([boxes, b])
                placed.append(t)
                break
        else:
            t.remove()
            skipped.append(int(i))
    return placed, skipped


def _offset_within(to_px, dpi, p, off, box):
    """Whether point ``p`` moved by ``off`` (points) stays inside the data ``box``."""
    if box is None:
        return False
    q = to_px.inverted().transform(to_px.transform(p) + np.asarray(off) * dpi / 72.0)
    return bool(box[0] <= q[0] <= box[2] and box[1] <= q[1] <= box[3])
