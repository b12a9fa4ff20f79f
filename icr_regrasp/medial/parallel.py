"""Diagrams built by forked worker processes.

:func:`build_shared` decides, for :func:`icr_regrasp.medial.voronoi.linf_voronoi_many`,
between this process and ``jobs - 1`` forked workers: the workers inherit the graph
(set in a module global just before the fork), build their share of the nodes and
send the diagrams back without their sites, which are rebuilt here from the same
boundaries.  The diagrams do not depend on where they were built.
"""

from __future__ import annotations

import numpy as np

from ..core.parallel import can_fork, map_forked
from ..geometry.torus import replicate
from ..grasp.icr import node_boundary
from ._construct import build_batches
from .diagram import VoronoiDiagram

__all__ = ["parallel_build_available", "build_shared"]

_FORK_PIECES = 1500       # fewer pieces than this are built in this process whatever jobs is


def parallel_build_available() -> bool:
    """Whether :func:`~icr_regrasp.medial.voronoi.linf_voronoi_many` can share its work out
    with ``jobs > 1``: processes fork (:func:`icr_regrasp.core.parallel.can_fork`; the workers
    inherit the graph).

    Examples
    --------
    >>> isinstance(parallel_build_available(), bool)
    True
    """
    return can_fork()


def build_shared(sg, todo, npieces, jobs, sel=None):
    """The diagrams of the nodes ``todo``, built here or shared out: ``{node: VoronoiDiagram}``.

    With ``jobs > 1``, at least ``_FORK_PIECES`` pieces in all and processes that fork
    (:func:`parallel_build_available`), this process and ``jobs - 1`` forked workers
    each build a share of about as many pieces; otherwise all are built here.  The
    diagrams are the same either way.

    Parameters
    ----------
    sg : SwitchingGraph
        The graph, or a pair view of a hand's graph.
    todo : list of int
        Distinct nodes.
    npieces : list of int
        The number of pieces built for each node (its weight in the shares).
    jobs : int
        Processes, this one included.
    sel : dict, optional
        ``{node: pieces}``: those nodes are built on those pieces (and the pieces near
        them), for :func:`~icr_regrasp.medial.voronoi.linf_voronoi_many` to restrict.
    """
    if jobs > 1 and sum(npieces) >= _FORK_PIECES and parallel_build_available():
        return _build_forked(sg, todo, npieces, jobs, sel)
    return build_batches(sg, todo, npieces, sel)


def _build_forked(sg, todo, npieces, jobs, sel=None):
    """:func:`~._construct.build_batches` shared out by pieces: the first share here, the
    others in forked workers (which inherit ``sg``, :func:`~icr_regrasp.core.parallel.map_forked`);
    the diagrams come back without their sites, which are rebuilt here from the same
    boundaries.
    """
    node_boundary(sg, todo[0])                    # computed once, before the fork
    cum = np.cumsum(npieces)
    cut = np.searchsorted(cum, cum[-1] * np.arange(1, jobs) / jobs, side="right")
    cut = np.unique(np.r_[0, cut, len(todo)])
    parts = [(todo[a:b], npieces[a:b], sel) for a, b in zip(cut[:-1], cut[1:]) if b > a]
    if len(parts) < 2:                  # one node, or one outweighing the others: no share
        return build_batches(sg, todo, npieces, sel)
    first, *rest = map_forked(_build_sent, sg, parts, local=_build_part)
    out = first
    for part in rest:
        for v, fields in part.items():
            out[v] = VoronoiDiagram(v, sg.perimeter, replicate(node_boundary(sg, v), sg.perimeter),
                                    *fields)
    return out


def _build_part(sg, part):
    """The diagrams of one share ``(todo, npieces, sel)``."""
    return build_batches(sg, *part)


def _build_sent(sg, part):  # pragma: no cover - runs in a forked worker
    """The diagrams of one share without their sites (rebuilt by the receiver)."""
    return {v: (d.edges, d.sizes, d.edge_sites, d.edge_piece, d.vertices, d.edge_vertices,
                d.stats, d.eps) for v, d in _build_part(sg, part).items()}
