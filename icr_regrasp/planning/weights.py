"""Switch costs from a networkx-style ``weight=`` (an edge attribute name or a callable), and
the sparse matrix of a set of edges' costs.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix

from ..core.errors import InvalidInputError

__all__ = ["edge_costs", "edge_matrix"]


def edge_costs(graph, weight) -> dict:
    """``{(a, b): cost}`` (both orders) of the edges of ``graph`` for ``weight``.

    ``weight`` is an edge attribute name (1 where an edge lacks it) or a
    callable ``weight(a, b, data)``; a callable returning ``None`` forbids the
    edge (it is left out).  Costs must be finite and ``>= 0``.

    Raises
    ------
    InvalidInputError
        For a ``weight`` that is neither, or a cost that is not a finite
        non-negative number (the message names the edge).

    Examples
    --------
    >>> import networkx as nx
    >>> g = nx.Graph([(0, 1, {"cost": 2.0}), (1, 2, {})])
    >>> edge_costs(g, "cost")
    {(0, 1): 2.0, (1, 0): 2.0, (1, 2): 1.0, (2, 1): 1.0}
    """
    if callable(weight):
        fn = weight
    elif isinstance(weight, str):
        def fn(a, b, d):
            return d.get(weight, 1)
    else:
        raise InvalidInputError(f"weight must be an edge attribute name or a callable, got {weight!r}")
    out = {}
    for a, b, d in graph.edges(data=True):
        c = fn(a, b, d)
        if c is None:
            continue
        try:
            c = float(c)
        except (TypeError, ValueError) as err:
            raise InvalidInputError(f"weight of edge ({a}, {b}) is not a number: {c!r}") from err
        if not (c >= 0 and np.isfinite(c)):
            raise InvalidInputError(f"weight of edge ({a}, {b}) must be finite and >= 0, got {c!r}")
        out[(a, b)] = out[(b, a)] = c
    return out


def edge_matrix(n, costs):
    """The ``n × n`` sparse (CSR) matrix of ``{(a, b): cost}`` (directed entries).

    Examples
    --------
    >>> edge_matrix(3, {(0, 1): 2.0, (1, 0): 2.0}).toarray().tolist()
    [[0.0, 2.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    """
    rows = np.asarray([a for a, _ in costs], np.int64)
    cols = np.asarray([b for _, b in costs], np.int64)
    return coo_matrix((np.asarray(list(costs.values()), float), (rows, cols)), shape=(n, n)).tocsr()
