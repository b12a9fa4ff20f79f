"""The result of an optimal switch, and its certification by the exact size formula."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..geometry.arcs import circular_distance
from ..graph.base import AXES
from ..grasp.icr import icr_size

__all__ = ["SwitchResult", "infeasible", "certify", "certified_sizes", "switch_stats"]



@dataclass
class SwitchResult:
    """The optimal switch of one switching edge along one axis.

    Parameters
    ----------
    a, b : int
        The two nodes (``a`` is left before the switch, ``b`` entered).
    axis : {"u", "w"}
        ``"u"``: the kept finger is the first coordinate (shared ``u = c``);
        ``"w"``: the kept finger is the second coordinate (shared ``w = c``).
    value : float
        The margin ``t*`` (half-side of both squares): after :func:`certify`, the exact
        size of the two squares; ``nan`` if infeasible.
    kept : float
        The shared coordinate ``c`` in ``[0, L)``.
    center_a, center_b : tuple of float
        Square centres ``(u, w)`` in grasp-space order in nodes ``a``, ``b``.
    status : {"optimal", "optimal_inaccurate", "infeasible"}
        ``"optimal"`` only when the certificates agree with the value (see
        :func:`certify`); cvxpy's names.
    stats : dict
        ``method``, ``solver``, ``num_lps``, ``seconds``, ``certified`` (exact size of
        the squares), ``claimed`` (the method's own value), for LPs ``upper`` (the dual
        bound on the optimum) and ``polished``, and method extras.

    Examples
    --------
    >>> r = SwitchResult(0, 1, "w", 0.5, 3.0, (1.0, 3.0), (7.0, 3.0))
    >>> r.squares()
    [[3.0, 1.0, 0.5], [3.0, 7.0, 0.5]]
    """

    a: int
    b: int
    axis: str
    value: float
    kept: float
    center_a: tuple
    center_b: tuple
    status: str = "optimal"
    stats: dict = field(default_factory=dict)

    def squares(self) -> list:
        """The two squares in the plan's kept-first format ``[[c, x_a, t], [c, x_b, t]]``."""
        other = 1 if self.axis == "u" else 0
        other_b = 1 if self.stats.get("axis_b", self.axis) == "u" else 0   # hand edges
        t = float(self.value)
        c = float(self.kept)
        return [[c, float(self.center_a[other]), t], [c, float(self.center_b[other_b]), t]]


def infeasible(a, b, axis, stats) -> SwitchResult:
    """The result for an edge and axis with no switch (``value`` and squares ``nan``)."""
    nan = math.nan
    return SwitchResult(int(a), int(b), axis or "u", nan, nan, (nan, nan), (nan, nan),
                        "infeasible", dict(stats))


def certified_sizes(sg, a, b, center_a, center_b) -> np.ndarray:
    """``min(size(center_a), size(center_b))`` by the exact size formula, 0 where a centre
    is not in its node (vectorised over switches).

    With a hand's graph the size of each centre is taken in its own node's pair space
    (``hsg.pair_view(pair).icr``), and the separation to spare,
    ``(|x − y|_circ − d) / 2`` (released finger at ``x``, placed at ``y``), is part of the
    minimum; ``(a, b)`` must then be an edge.

    Parameters
    ----------
    sg : SwitchingGraph or HandSwitchingGraph
    a, b : array_like of int, shape (N,)
        The nodes the centres must lie in.
    center_a, center_b : array_like, shape (N, 2)
        Square centres ``(u, w)``.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> certified_sizes(sg, [0], [1], [[0.0, 0.0]], [[0.0, 0.0]])   # a diagonal grasp
    array([0.])
    """
    a = np.atleast_1d(np.asarray(a, np.int64))
    b = np.atleast_1d(np.asarray(b, np.int64))
    ca = np.asarray(center_a, float).reshape(-1, 2)
    cb = np.asarray(center_b, float).reshape(-1, 2)
    if len(a) == 0:
        return np.zeros(0)
    if sg.hand is not None:         # each square in its own pair space, and the separation
        return _hand_sizes(sg, a, b, ca, cb)
    u = np.r_[ca[:, 0], cb[:, 0]]
    w = np.r_[ca[:, 1], cb[:, 1]]
    ok = np.isfinite(u) & np.isfinite(w)
    sizes = np.zeros(len(u))
    nodes = np.full(len(u), -1, np.int64)
    if ok.any():
        sizes[ok] = icr_size(sg, u[ok], w[ok])
        nodes[ok] = sg.nodes_at(u[ok], w[ok])
    N = len(a)
    good = (nodes[:N] == a) & (nodes[N:] == b)
    return np.where(good, np.minimum(sizes[:N], sizes[N:]), 0.0)


def switch_stats(sg, a, b) -> dict:
    """What a result records of the switch of edge ``(a, b)``: on a hand's graph
    ``{"keep": k, "fingers": {"keep": k, "release": r, "place": p}, "axis_b": "u"|"w"}``
    (:meth:`~icr_regrasp.graph.base.Switch.stats`), nothing on a free graph or off an edge.
    """
    if a == b or not sg.graph.has_edge(a, b):
        return {}
    return sg.switch(a, b, sg.edge_axes(a, b)[0]).stats()


def _hand_sizes(hsg, a, b, ca, cb):
    """:func:`certified_sizes` on a hand's graph: each square's size in its own pair's
    ``G_fg`` (0 unless its centre is in its node), and half the separation to spare,
    ``(|x − y|_circ − d) / 2``; 0 where ``(a, b)`` is not an edge or the kept finger's
    positions of the two centres differ.
    """
    g = hsg.graph
    L = hsg.perimeter
    d = float(hsg.hand.min_separation)
    tol = hsg.grasps.tolerance.length(L)
    N = len(a)
    out = np.zeros(N)
    size = np.zeros((2, N))
    kept = np.full((2, N), np.nan)
    other = np.full((2, N), np.nan)
    edge = np.zeros(N, bool)
    groups = {}
    for m, (x, y) in enumerate(zip(a.tolist(), b.tolist())):
        if x == y or not g.has_edge(x, y):
            continue
        edge[m] = True
        sw = hsg.switch(x, y, hsg.edge_axes(x, y)[0])      # the kept finger's axis on each side
        for side, v, ax in ((0, x, sw.axis), (1, y, sw.axis_b)):
            groups.setdefault((hsg.pair_of(v), AXES.index(ax)), []).append((side, m, v))
    for (pair, ik), lst in groups.items():
        view = hsg.pair_view(pair)
        off = hsg.spaces[pair].offset
        side = np.array([s for s, _, _ in lst])
        rows = np.array([m for _, m, _ in lst])
        nodes = np.array([v for _, _, v in lst]) - off
        pts = np.where(side[:, None] == 0, ca[rows], cb[rows])
        ok = np.all(np.isfinite(pts), axis=1)
        sz = np.zeros(len(lst))
        if ok.any():
            u, w = np.mod(pts[ok, 0], L), np.mod(pts[ok, 1], L)
            inside = view.nodes_at(u, w) == nodes[ok]
            sz[ok] = np.where(inside, view.icr(u, w), 0.0)
        size[side, rows] = sz
        kept[side, rows] = pts[:, ik]
        other[side, rows] = pts[:, 1 - ik]
    sep = 0.5 * (circular_distance(other[0], other[1], L) - d)
    same = circular_distance(kept[0], kept[1], L) <= tol
    good = edge & same & np.isfinite(sep)
    out[good] = np.maximum(np.minimum(np.minimum(size[0], size[1]), sep)[good], 0.0)
    return out


def certify(sg, results, *, stacklevel=3):
    """Certify results both ways: their squares' exact size must equal their value.

    For each result (``infeasible`` ones are skipped) the exact size formula gives
    ``cert = min(size(center_a), size(center_b))`` (0 if a centre is outside its
    node), stored as ``stats["certified"]``; the method's own value is kept as
    ``stats["claimed"]``.  The value becomes ``cert``, the exact half-side of the
    returned squares.  The status stays ``"optimal"`` only if the method reported
    ``"optimal"`` and ``|claimed - cert| <= certify_rel * L``; otherwise it is
    ``"optimal_inaccurate"`` and one :class:`RuntimeWarning` per call names the
    solver, the number of such results and the worst of them.

    Parameters
    ----------
    sg : SwitchingGraph or HandSwitchingGraph
        For a hand's graph the certificate is that of :func:`certified_sizes` (each
        square in its own pair space, and the separation), and every result's
        ``stats`` get the switch's fingers (:func:`switch_stats`) where missing.
    results : SwitchResult or list of SwitchResult
        Changed in place.

    Returns
    -------
    The ``results`` argument.
    """
    many = not isinstance(results, SwitchResult)
    for r in (results if many else [results]):     # the fingers of every hand switch
        for key, val in switch_stats(sg, r.a, r.b).items():
            r.stats.setdefault(key, val)
    items = [r for r in (results if many else [results]) if r.status != "infeasible"]
    if not items:
        return results
    L = sg.perimeter
    tol = sg.grasps.tolerance.certify_rel * L
    cert = certified_sizes(sg, [r.a for r in items], [r.b for r in items],
                           [r.center_a for r in items], [r.center_b for r in items])
    flagged, bad, gap = [], [], []
    for r, cv in zip(items, cert.tolist()):
        claimed = float(r.value)
        r.stats["claimed"] = claimed
        r.stats["certified"] = cv
        if r.status != "optimal":
            flagged.append(r)
        if not abs(claimed - cv) <= tol:
            bad.append((abs(claimed - cv), r))
            r.status = "optimal_inaccurate"
        up = r.stats.get("upper", math.nan)
        if up == up and not up - cv <= tol:
            gap.append((up - cv, r))
            r.status = "optimal_inaccurate"
        r.value = cv
    if flagged or bad or gap:
        r0 = (flagged or [b for _, b in bad + gap])[0]
        who = _who(r0)
        parts = []
        if flagged:
            parts.append(f"{len(flagged)} result(s) flagged inaccurate by the solver")
        if bad:
            d, rb = max(bad, key=lambda x: x[0])
            parts.append(f"{len(bad)} result(s) whose squares' exact size differs from the "
                         f"solver's value by more than {sg.grasps.tolerance.certify_rel:g}·L "
                         f"(worst: edge ({rb.a}, {rb.b}) axis {rb.axis}, value "
                         f"{rb.stats['claimed']:.12g}, certified {rb.stats['certified']:.12g})")
        if gap:
            d, rb = max(gap, key=lambda x: x[0])
            parts.append(f"{len(gap)} result(s) whose dual upper bound exceeds the certified "
                         f"size by more than {sg.grasps.tolerance.certify_rel:g}·L (worst: edge "
                         f"({rb.a}, {rb.b}) axis {rb.axis}, bound {rb.stats['upper']:.12g}, "
                         f"certified {rb.stats['certified']:.12g})")
        warnings.warn(f"{who}: {'; '.join(parts)}; these are reported optimal_inaccurate with "
                      f"the certified size of their squares as the value", RuntimeWarning,
                      stacklevel=stacklevel)
    return results


def _who(r):
    method = r.stats.get("method", "lp")
    solver = r.stats.get("solver")
    return f"LP solver {solver}" if method == "lp" else f"{method} method"
