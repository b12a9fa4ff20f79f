"""The optimal finger switch of a switching edge, as exact LPs over convex pieces.

For a switching edge (a, b) with a u-overlap, the optimal switch maximises the
margin ``t`` over grasps ``v_a`` in node ``a`` and ``v_b`` in node ``b`` that
share their first coordinate ``c``, such that both axis-aligned squares of
half-side ``t`` centred at ``v_a`` and ``v_b`` lie in the grasp set (likewise
with the second coordinate shared for a w-overlap).  A square meets a block of
grid cells; for a fixed block the problem is one LP (cvxpy, Clarabel by
default), and a branch and bound over blocks, with single-block LPs as upper
bounds and an enumeration radius that is doubled until it exceeds the optimum,
finds the exact optimum.  ``docs/formulations.md`` states the formulation and
proves it exact.  Independent LPs are stacked into one solver call.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from .errors import InvalidInputError, SolverError

__all__ = ["SwitchResult", "optimal_switch", "switch_margins"]

AXES = ("u", "w")
METHODS = ("lp", "voronoi")
LINPROG = "LINPROG"   # solver name: scipy.optimize.linprog (HiGHS) directly, no cvxpy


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
        The margin ``t*`` (half-side of both squares); ``nan`` if infeasible.
    kept : float
        The shared coordinate ``c`` in ``[0, L)``.
    center_a, center_b : tuple of float
        Square centres ``(u, w)`` in grasp-space order in nodes ``a``, ``b``.
    status : {"optimal", "optimal_inaccurate", "infeasible"}
        Solver status, as cvxpy reports it.
    stats : dict
        ``method``, ``solver``, ``num_lps``, ``seconds`` and method extras.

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
        t = float(self.value)
        c = float(self.kept)
        return [[c, float(self.center_a[other]), t], [c, float(self.center_b[other]), t]]


def optimal_switch(sg, a: int, b: int, *, axis=None, method="lp", solver="CLARABEL",
                   **solver_opts) -> SwitchResult:
    """The exact optimal switch of the switching edge ``(a, b)``.

    Parameters
    ----------
    sg : SwitchingGraph
    a, b : int
        Nodes joined by a switching edge; ``center_a`` lies in ``a``.
    axis : {"u", "w"}, optional
        The shared coordinate; by default the better of the edge's overlapping axes.
    method : {"lp", "voronoi"}, default "lp"
        ``"lp"``: branch and bound over block LPs (this module);
        ``"voronoi"``: the L∞ Voronoi-edge search of :mod:`icr_regrasp.voronoi`.
    solver : str, default "CLARABEL"
        Any installed cvxpy LP solver (``"CLARABEL"``, ``"HIGHS"``, ``"ECOS"``, ``"SCS"``, …),
        or ``"LINPROG"``: the same LPs solved by :func:`scipy.optimize.linprog`
        (HiGHS) directly, without cvxpy.
    **solver_opts
        Passed to ``cvxpy.Problem.solve``.

    Returns
    -------
    SwitchResult
        ``status`` is ``"infeasible"`` (value ``nan``) when the requested axis
        does not overlap.

    Raises
    ------
    InvalidInputError
        If ``(a, b)`` is not a switching edge or an option is unknown.
    SolverError
        If the solver fails (the message names it).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> a, b = next(iter(sg.graph.edges()))
    >>> res = optimal_switch(sg, a, b)
    >>> res.status, res.value > 0
    ('optimal', True)
    >>> bool(min(sg.icr(*res.center_a), sg.icr(*res.center_b)) >= res.value - 1e-9 * sg.perimeter)
    True
    """
    axes = _edge_axes(sg, a, b, axis)
    res = switch_margins(sg, method=method, solver=solver, edges=[(a, b, ax) for ax in axes]
                         if axes else [], **solver_opts) if axes else {}
    if not res:
        return _infeasible(a, b, axis, method, solver)
    out = [res[(a, b, ax)] for ax in axes]
    return max(out, key=lambda r: -np.inf if r.status == "infeasible" else r.value)


def switch_margins(sg, *, method="lp", solver="CLARABEL", edges=None, **solver_opts) -> dict:
    """Optimal switches of all (or the given) switching edges and their axes.

    Parameters
    ----------
    sg : SwitchingGraph
    method, solver, **solver_opts
        As in :func:`optimal_switch`.
    edges : iterable, optional
        Pairs ``(a, b)`` (every overlapping axis) or triples ``(a, b, axis)``;
        default all edges of ``sg.graph``.

    Returns
    -------
    dict
        ``{(a, b, axis): SwitchResult}``.  With the LP method the LPs of all
        edges are stacked into a few solver calls; ``stats["seconds"]`` is the
        edge's share of the batch time and ``stats["batch_seconds"]`` the total.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:star-40", 15)
    >>> m = switch_margins(sg)
    >>> len(m) == sum(len(d["axes"]) for _, _, d in sg.graph.edges(data=True))
    True
    """
    if method not in METHODS:
        raise InvalidInputError(f"method must be one of {METHODS}, got {method!r}")
    items = _items(sg, edges)
    if method == "voronoi":
        return _voronoi_margins(sg, items)
    if not isinstance(solver, str) or not solver:
        raise InvalidInputError(f"solver must be a cvxpy solver name, got {solver!r}")
    solver = solver.upper()
    opts = dict(solver_opts)
    if solver == "CLARABEL":
        for k, v in _CLARABEL_DEFAULTS.items():
            opts.setdefault(k, v)
    t0 = time.perf_counter()
    L = sg.perimeter
    tasks = []
    for a, b, ax in items:
        d = sg.graph.edges[a, b]
        for s, e in d[f"{ax}_overlap"]:
            tasks.append(_Task((a, b, ax), a, b, float(s), float(e)))
    stack = _solve_tasks(sg, tasks, solver, opts) if tasks else None
    total = time.perf_counter() - t0
    share = total / max(len(items), 1)
    out = {}
    for a, b, ax in items:
        mine = [tk for tk in tasks if tk.key == (a, b, ax)]
        best = max(mine, key=lambda tk: tk.best) if mine else None
        stats = {"method": "lp", "solver": solver, "num_lps": sum(tk.num_lps for tk in mine),
                 "num_solves": stack.solves if stack else 0, "blocks": sum(tk.blocks for tk in mine),
                 "rounds": max((tk.rounds for tk in mine), default=0), "seconds": share,
                 "batch_seconds": total}
        if best is None or best.z is None or not best.best > 0:
            out[(a, b, ax)] = SwitchResult(a, b, ax, math.nan, math.nan, (math.nan, math.nan),
                                           (math.nan, math.nan), "infeasible", stats)
            continue
        c, ya, yb, t = (float(v) for v in best.z)
        ca = (c % L, ya % L) if ax == "u" else (ya % L, c % L)
        cb = (c % L, yb % L) if ax == "u" else (yb % L, c % L)
        out[(a, b, ax)] = _verified(sg, SwitchResult(a, b, ax, t, c % L, ca, cb,
                                                     stack.status, stats))
    return out


# ---------------------------------------------------------------- helpers
def _edge_axes(sg, a, b, axis):
    for v in (a, b):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise InvalidInputError(f"nodes must be integers, got {v!r}")
    if not sg.graph.has_edge(a, b) or a == b:
        raise InvalidInputError(f"({a}, {b}) is not a switching edge of this graph")
    axes = list(sg.graph.edges[a, b]["axes"])
    if axis is None:
        return axes
    if axis not in AXES:
        raise InvalidInputError(f"axis must be 'u', 'w' or None, got {axis!r}")
    return [axis] if axis in axes else []


def _items(sg, edges):
    if edges is None:
        return [(a, b, ax) for a, b, d in sg.graph.edges(data=True) for ax in d["axes"]]
    items = []
    for e in edges:
        e = tuple(e)
        if len(e) == 2:
            items.extend((e[0], e[1], ax) for ax in _edge_axes(sg, e[0], e[1], None))
        elif len(e) == 3:
            items.extend((e[0], e[1], ax) for ax in _edge_axes(sg, e[0], e[1], e[2]))
        else:
            raise InvalidInputError(f"edges must be pairs (a, b) or triples (a, b, axis), got {e!r}")
    return items


def _infeasible(a, b, axis, method, solver):
    return SwitchResult(a, b, axis or "u", math.nan, math.nan, (math.nan, math.nan),
                        (math.nan, math.nan), "infeasible",
                        {"method": method, "solver": solver, "num_lps": 0, "seconds": 0.0})


def _verified(sg, res):
    """Check both squares with the exact size formula; warn when the solver was inaccurate."""
    from .icr import icr_size

    tol = sg.grasps.tolerance.length(sg.perimeter)
    sizes = icr_size(sg, np.array([res.center_a[0], res.center_b[0]]),
                     np.array([res.center_a[1], res.center_b[1]]))
    nodes = sg.nodes_at(np.array([res.center_a[0], res.center_b[0]]),
                        np.array([res.center_a[1], res.center_b[1]]))
    cert = float(sizes.min()) if nodes[0] == res.a and nodes[1] == res.b else 0.0
    res.stats["certified"] = cert
    if res.status == "optimal_inaccurate":
        warnings.warn(f"LP solver {res.stats['solver']} reported an inaccurate solution for "
                      f"edge ({res.a}, {res.b}) axis {res.axis}; the squares were checked with "
                      f"the exact size formula", RuntimeWarning, stacklevel=3)
    if cert < res.value - 10 * tol:
        if res.status == "optimal":
            warnings.warn(f"LP solver {res.stats['solver']}: squares of edge ({res.a}, {res.b}) "
                          f"axis {res.axis} fail the exact size check ({cert:.6g} < "
                          f"{res.value:.6g}); margin reduced to the certified value",
                          RuntimeWarning, stacklevel=3)
        res.status = "optimal_inaccurate"
        res.value = cert
    return res


def _voronoi_margins(sg, items):
    try:
        from .voronoi import voronoi_switch
    except ImportError as err:
        raise InvalidInputError("method='voronoi' needs icr_regrasp.voronoi.voronoi_switch, "
                                f"which is not available ({err})") from err
    out = {}
    for a, b, ax in items:
        t0 = time.perf_counter()
        r = voronoi_switch(sg, a, b, ax)
        r.stats.setdefault("seconds", time.perf_counter() - t0)
        out[(a, b, ax)] = r
    return out


# ---------------------------------------------------------------------------
# the LP method
#
# Notation (docs/formulations.md): the shared coordinate is x (u for axis "u",
# w for axis "w"), the other one y.  Cells of the periodic grid are indexed by
# unwrapped integers k (edge k mod n, copy k // n); X(k) = L_{k mod n} + (k // n) L.
# A *block* is a rectangle of cells [i0..i1] x [j0..j1] all holding a piece of
# the node (one chosen piece per cell).  Its LP, in the variables (x, y, t):
#   block bounds    x - t >= X(i0),  x + t <= X(i1 + 1),  same for y;
#   shared arc      s <= x <= e;
#   per cell, per force-closure half-plane a x + b y + c >= 0 of its piece: the
#   worst corner of the box [lo_x, hi_x] x [lo_y, hi_y] satisfies it, where
#   lo_x = x - t in the first column and X(i) elsewhere, hi_x = x + t in the last
#   column and X(i + 1) elsewhere (likewise in y).
# Every coefficient of t is <= 0 in ">= 0" form, so t -> -inf is always feasible
# once the rows without t (fixed corners) are checked: each sub-LP is feasible and
# bounded, hence many of them can be stacked into one solve.

_CLARABEL_DEFAULTS = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}
_TOP_FIRST = 2          # pairs per task solved before pruning by the incumbent
_CHUNK_ROWS = 60000     # rows per stacked solve


class _Context:
    """Per-(graph, axis) geometry: pieces seen with x = shared coordinate."""

    def __init__(self, sg, axis):
        G, P = sg.grasps, sg.polygon
        self.n, self.L = P.n, P.perimeter
        self.cum = P.cumulative
        self._cum = self.cum.tolist()
        self.tol = G.tolerance.length(self.L)
        swap = axis == "w"
        cells = G.cells[:, ::-1] if swap else G.cells
        H = G.halfplanes
        hx, hy = (H[..., 1], H[..., 0]) if swap else (H[..., 0], H[..., 1])
        hc = H[..., 2]
        nrm = np.abs(hx) + np.abs(hy)
        nrm = np.where(nrm > 0, nrm, 1.0)
        self.hx, self.hy, self.hc = hx / nrm, hy / nrm, hc / nrm
        x0, x1 = self.cum[cells[:, 0]], self.cum[cells[:, 0] + 1]
        y0, y1 = self.cum[cells[:, 1]], self.cum[cells[:, 1] + 1]
        corners = [(x0, y0), (x1, y0), (x0, y1), (x1, y1)]
        vals = np.stack([self.hx * cx[:, None] + self.hy * cy[:, None] + self.hc
                         for cx, cy in corners])
        self.redundant = np.all(vals >= 0, axis=0)          # (P, 4): holds on the whole cell
        self.full = self.redundant.all(axis=1)               # the piece is its whole cell
        self.cells = cells
        node = sg.nodes.piece_node
        n = self.n
        key = (node.astype(np.int64) * n + cells[:, 0]) * n + cells[:, 1]
        order = np.argsort(key, kind="stable")
        self.order, self.key = order, key[order]
        self._rows = {}
        self._full_rows = {}
        self._blocks = {}

    def X(self, k):
        if isinstance(k, (int, np.integer)):
            return self._cum[k % self.n] + (k // self.n) * self.L
        k = np.asarray(k)
        return self.cum[k % self.n] + (k // self.n) * self.L

    def cell_of(self, x):
        """Unwrapped index of the cell [X(k), X(k+1)) holding coordinate x."""
        q = math.floor(x / self.L)
        r = x - q * self.L
        k = int(np.searchsorted(self.cum, r, side="right")) - 1
        return min(max(k, 0), self.n - 1) + q * self.n

    def rows_of(self, node, col):
        """Sorted fundamental rows of the cells in column ``col`` holding a piece of ``node``."""
        key = (node, col)
        if key not in self._rows:
            base = (np.int64(node) * self.n + col) * self.n
            lo, hi = np.searchsorted(self.key, [base, base + self.n])
            self._rows[key] = np.unique(self.key[lo:hi] - base)
        return self._rows[key]

    def full_rows_of(self, node, col):
        """Rows of column ``col`` whose cell is entirely force closure (one full piece of ``node``)."""
        key = (node, col)
        if key not in self._full_rows:
            base = (np.int64(node) * self.n + col) * self.n
            lo, hi = np.searchsorted(self.key, [base, base + self.n])
            sel = self.full[self.order[lo:hi]]
            self._full_rows[key] = np.unique(self.key[lo:hi][sel] - base)
        return self._full_rows[key]

    def block(self, node, i0, i1, j0, j1):
        """Cached rows of a block without the arc rows (see :func:`_block_rows`)."""
        key = (node, i0, i1, j0, j1)
        if key not in self._blocks:
            self._blocks[key] = _block_rows(self, node, i0, i1, j0, j1)
        return self._blocks[key]

    def pieces_at(self, node, cols, rows):
        """Pieces of ``node`` in fundamental cells (cols, rows): (first, count) arrays."""
        k = (np.int64(node) * self.n + cols) * self.n + rows
        lo = np.searchsorted(self.key, k, side="left")
        hi = np.searchsorted(self.key, k, side="right")
        return lo, hi - lo


def _runs(rows, n, span):
    """Maximal runs of consecutive rows on the circle of n rows, as unwrapped (start, end)."""
    if len(rows) == 0:
        return []
    if len(rows) == n:
        return [(r, r + span) for r in range(n)]   # whole circle: every start, bounded length
    brk = np.flatnonzero(np.diff(rows) != 1)
    starts = np.r_[rows[0], rows[brk + 1]]
    ends = np.r_[rows[brk], rows[-1]]
    runs = list(zip(starts.tolist(), ends.tolist()))
    if len(runs) > 1 and runs[0][0] == 0 and runs[-1][1] == n - 1:
        first = runs.pop(0)
        runs[-1] = (runs[-1][0], first[1] + n)
    return runs


def _block_rows(ctx, node, i0, i1, j0, j1):
    """Rows (G, h) with G @ (x, y, t) <= h for every piece choice of one block; [] if none."""
    ii = np.arange(i0, i1 + 1)
    jj = np.arange(j0, j1 + 1)
    IX, IY = np.meshgrid(ii, jj, indexing="ij")
    IX, IY = IX.ravel(), IY.ravel()
    n, L = ctx.n, ctx.L
    first, count = ctx.pieces_at(node, IX % n, IY % n)
    if np.any(count == 0):
        return []
    choices = [first]
    for m in np.flatnonzero(count > 1):      # a cell with two pieces of the node: either one
        choices = [np.where(np.arange(len(first)) == m, c + d, c) for c in choices for d in (0, 1)]
    X0, X1 = ctx.X(IX)[:, None], ctx.X(IX + 1)[:, None]
    Y0, Y1 = ctx.X(IY)[:, None], ctx.X(IY + 1)[:, None]
    sx, sy = (IX // n)[:, None] * L, (IY // n)[:, None] * L
    first_x, last_x = (IX == i0)[:, None], (IX == i1)[:, None]
    first_y, last_y = (IY == j0)[:, None], (IY == j1)[:, None]
    bound = np.array([[-1.0, 0, 1], [1, 0, 1], [0, -1, 1], [0, 1, 1]])
    bh = np.array([-float(ctx.X(i0)), float(ctx.X(i1 + 1)), -float(ctx.X(j0)),
                   float(ctx.X(j1 + 1))])
    out = []
    for sel in choices:
        p = ctx.order[sel]
        hx, hy = ctx.hx[p], ctx.hy[p]
        hc = ctx.hc[p] - hx * sx - hy * sy
        xvar = np.where(hx > 0, first_x, np.where(hx < 0, last_x, False))
        yvar = np.where(hy > 0, first_y, np.where(hy < 0, last_y, False))
        xfix = np.where(hx > 0, X0, X1)
        yfix = np.where(hy > 0, Y0, Y1)
        cx = np.where(xvar, hx, 0.0)
        cy = np.where(yvar, hy, 0.0)
        ct = -(np.abs(cx) + np.abs(cy))
        k = hc + np.where(xvar, 0.0, hx * xfix) + np.where(yvar, 0.0, hy * yfix)
        keep = ~ctx.redundant[p]
        const = keep & (ct == 0)
        if np.any(k[const] < -ctx.tol):
            continue                      # a fixed corner outside the piece: no square here
        use = keep & (ct != 0)
        Gm = np.stack([-cx[use], -cy[use], -ct[use]], axis=1)
        out.append((np.vstack([Gm, bound]), np.r_[k[use], bh]))
    return out


def _floor(G, h, z0):
    """A value of t feasible at (x, y...) = z0 for rows G z <= h (every t coefficient >= 0)."""
    gt = G[:, -1]
    rest = h - G[:, :-1] @ z0
    pos = gt > 0
    lim = rest[pos] / gt[pos]
    return float(lim.min()) if len(lim) else 0.0


class _Stack:
    """Many independent LPs max t_k s.t. G_k z_k <= h_k, stacked into one cvxpy solve."""

    def __init__(self, solver, opts):
        self.solver, self.opts = solver, opts
        self.solves = 0
        self.status = "optimal"

    def solve(self, problems):
        """``problems``: list of (G, h) with t the last variable.  Returns list of z."""
        out = []
        start = 0
        while start < len(problems):
            rows, stop = 0, start
            while stop < len(problems) and (rows == 0 or rows + len(problems[stop][1]) <= _CHUNK_ROWS):
                rows += len(problems[stop][1])
                stop += 1
            out.extend(self._solve_chunk(problems[start:stop]))
            start = stop
        return out

    def _solve_chunk(self, probs):
        import cvxpy as cp

        Gs, h, off = _assemble(probs)
        z = cp.Variable(int(off[-1]))
        tidx = off[1:] - 1
        prob = cp.Problem(cp.Maximize(cp.sum(z[tidx])), [Gs @ z <= h])
        opts = dict(self.opts)
        try:
            prob.solve(solver=self.solver, **opts)
        except cp.error.SolverError as err:
            raise SolverError(f"LP solver {self.solver} failed: {err}") from err
        except (ValueError, TypeError) as err:
            raise SolverError(f"LP solver {self.solver} rejected the problem or its options "
                              f"{sorted(opts)}: {err}") from err
        self.solves += 1
        st = prob.status
        if st == cp.OPTIMAL_INACCURATE:
            self.status = "optimal_inaccurate"
        elif st != cp.OPTIMAL or z.value is None:
            # every stacked LP is feasible and bounded by construction
            raise SolverError(f"LP solver {self.solver} returned status {st!r} on a feasible, "
                              f"bounded problem")
        zv = z.value
        return [zv[off[k]:off[k + 1]] for k in range(len(probs))]


class _LinprogStack(_Stack):
    """The same stacked LPs solved by :func:`scipy.optimize.linprog` (HiGHS), without cvxpy.

    Chosen with ``solver="LINPROG"``; ``**solver_opts`` go to linprog's
    ``options`` (e.g. ``presolve=False``, ``dual_feasibility_tolerance=1e-10``).
    """

    def _solve_chunk(self, probs):
        from scipy.optimize import linprog

        Gs, h, off = _assemble(probs)
        c = np.zeros(int(off[-1]))
        c[off[1:] - 1] = -1.0
        opts = dict(self.opts)
        method = opts.pop("method", "highs")
        try:
            res = linprog(c, A_ub=Gs, b_ub=h, bounds=(None, None), method=method,
                          options=opts or None)
        except (ValueError, TypeError) as err:
            raise SolverError(f"LP solver LINPROG ({method}) rejected the problem or its options "
                              f"{sorted(opts)}: {err}") from err
        self.solves += 1
        if res.status != 0 or res.x is None:
            raise SolverError(f"LP solver LINPROG ({method}) returned status {res.status} "
                              f"({res.message}) on a feasible, bounded problem")
        return [res.x[off[k]:off[k + 1]] for k in range(len(probs))]


def _assemble(probs):
    """Block-diagonal stack of problems (G_k, h_k): one CSR matrix, the rhs, variable offsets."""
    from scipy import sparse

    nv = np.array([G.shape[1] for G, _ in probs])
    nr = np.array([len(hh) for _, hh in probs])
    off = np.r_[0, np.cumsum(nv)]
    roff = np.r_[0, np.cumsum(nr)]
    # one COO matrix for the block-diagonal stack (scipy.sparse.block_diag is slow
    # for many tiny blocks)
    vals = np.concatenate([G.ravel() for G, _ in probs])
    rows = np.concatenate([np.repeat(np.arange(roff[k], roff[k + 1]), nv[k])
                           for k in range(len(probs))])
    cols = np.concatenate([np.tile(np.arange(off[k], off[k + 1]), nr[k])
                           for k in range(len(probs))])
    nzm = vals != 0
    Gs = sparse.csr_matrix((vals[nzm], (rows[nzm], cols[nzm])), shape=(roff[-1], off[-1]))
    h = np.concatenate([hh for _, hh in probs])
    return Gs, h, off


def _polish(G, h, z, tol):
    """Exact vertex from the active rows of a solved LP, if it is feasible and no worse."""
    slack = h - G @ z
    act = slack <= max(1e3 * tol, 1e-7)
    if act.sum() < G.shape[1]:
        return z
    A = G[act]
    if np.linalg.matrix_rank(A) < G.shape[1]:
        return z
    zz = np.linalg.lstsq(A, h[act], rcond=None)[0]
    if np.all(G @ zz <= h + tol * 1e-3) and zz[-1] >= z[-1] - tol:
        return zz
    return z


class _Task:
    """One switching edge, one axis, one overlap arc."""

    def __init__(self, key, a, b, s, e):
        self.key, self.a, self.b, self.s, self.e = key, a, b, s, e
        self.tau = None
        self.best = -np.inf
        self.z = None
        self.num_lps = 0
        self.blocks = 0
        self.rounds = 0
        self.done = False
        self._v = {}            # block key -> (G, h, V)


def _enumerate(ctx, task, node):
    """Blocks of ``node`` for the task's arc and tau: {(i0, i1): [(jkey, G, h), ...]}."""
    s, e, tau, tol = task.s, task.e, task.tau, ctx.tol
    out = {}
    ks, ke = ctx.cell_of(s), ctx.cell_of(e)
    # i0 as far left as a block with X(i1) - X(i0+1) <= 2 tau reaching past s allows
    i0 = ks
    while i0 - 1 >= ks - ctx.n and float(ctx.X(ks) - ctx.X(i0)) <= 2 * tau:
        i0 -= 1
    for a0 in range(i0, ke + 1):
        if float(ctx.X(a0)) >= e - tol:
            break
        a1 = a0
        while True:
            if a1 > a0 and float(ctx.X(a1) - ctx.X(a0 + 1)) > 2 * tau:
                break
            if a1 - a0 >= ctx.n:
                break
            if float(ctx.X(a1 + 1)) > s + tol:
                lst = _node_blocks(ctx, task, node, a0, a1)
                if lst:
                    out[(a0, a1)] = lst
            a1 += 1
    return out


def _node_blocks(ctx, task, node, i0, i1):
    n, tau = ctx.n, task.tau
    rows = None
    for col in range(i0, i1 + 1):
        r = ctx.rows_of(node, col % n)
        rows = r if rows is None else np.intersect1d(rows, r, assume_unique=True)
        if len(rows) == 0:
            return []
    span = 1
    while span < n and float(ctx.X(span) - ctx.X(1)) <= 2 * tau:
        span += 1
    # the largest half-side a square centred in the arc fits into the columns
    xl, xr = float(ctx.X(i0)), float(ctx.X(i1 + 1))
    xc = min(max(0.5 * (xl + xr), task.s), task.e)
    xfit = min(xc - xl, xr - xc)
    full = set(np.intersect1d(
        rows, _common(ctx.full_rows_of(node, col % n) for col in range(i0, i1 + 1))).tolist())
    arc = (np.array([[-1.0, 0, 0], [1, 0, 0]]), np.array([-task.s, task.e]))
    out, seen = [], set()
    for r0, r1 in _runs(rows, n, span):
        for j0 in range(r0, r1 + 1):
            if j0 - r0 >= n:
                break
            j1 = j0
            while j1 <= r1 and (j1 == j0 or float(ctx.X(j1) - ctx.X(j0 + 1)) <= 2 * tau):
                # dominance: when the last row and the next one are whole force-closure
                # cells, the block extended by that row allows every square of this one
                # (no rows change but the looser bound); likewise downwards
                a0, a1 = j0, j1
                while a1 + 1 <= r1 and (a1 % n) in full and ((a1 + 1) % n) in full:
                    a1 += 1
                while a0 - 1 >= r0 and (a0 % n) in full and ((a0 - 1) % n) in full:
                    a0 -= 1
                j1 += 1
                key = (node, i0, i1, a0, a1)
                if key in seen:
                    continue
                seen.add(key)
                # a square in the block is no larger than half the block: skip blocks that
                # cannot beat the incumbent of an earlier round
                if min(xfit, 0.5 * (ctx.X(a1 + 1) - ctx.X(a0))) <= task.best:
                    continue
                if key not in task._v:
                    box = (max(xl, task.s), min(xr, task.e), float(ctx.X(a0)), float(ctx.X(a1 + 1)))
                    task._v[key] = [[np.vstack([G, arc[0]]), np.r_[h, arc[1]], None, box]
                                    for G, h in ctx.block(node, i0, i1, a0, a1)]
                    task.blocks += len(task._v[key])
                out.extend(task._v[key])
    return out


def _common(arrays):
    out = None
    for a in arrays:
        out = a if out is None else np.intersect1d(out, a, assume_unique=True)
    return out


def _pair_problem(ga, ha, gb, hb):
    """Rows on (c, y_a, y_b, t) from two block row sets on (x, y, t)."""
    A = np.zeros((len(ha), 4))
    A[:, 0], A[:, 1], A[:, 3] = ga[:, 0], ga[:, 1], ga[:, 2]
    B = np.zeros((len(hb), 4))
    B[:, 0], B[:, 2], B[:, 3] = gb[:, 0], gb[:, 1], gb[:, 2]
    return np.vstack([A, B]), np.r_[ha, hb]


def _with_floor(G, h, z0, tol):
    """Append ``t >= floor`` with a floor feasible at ``z0`` (every t coefficient is >= 0)."""
    fl = _floor(G, h, np.asarray(z0, float)) - tol
    row = np.zeros((1, G.shape[1]))
    row[0, -1] = -1.0
    return np.vstack([G, row]), np.r_[h, -fl]


def _solve_tasks(sg, tasks, solver, opts):
    """Branch and bound over blocks for many tasks at once (see docs/formulations.md)."""
    ctxs = {}
    stack = _LinprogStack(solver, opts) if solver == LINPROG else _Stack(solver, opts)
    P = sg.polygon
    tol = sg.grasps.tolerance.length(P.perimeter)
    tau0 = 0.5 * float(P.edge_lengths.min()) * (1 - sg.grasps.tolerance.rel)
    for tk in tasks:
        tk.tau = min(tau0, 0.5 * P.perimeter)
    pending = list(tasks)
    while pending:
        # 1. enumerate blocks, single-block LPs (upper bounds V)
        enum = {}
        todo = []
        for tk in pending:
            axis = tk.key[2]
            ctx = ctxs.get(axis) or ctxs.setdefault(axis, _Context(sg, axis))
            ea = _enumerate(ctx, tk, tk.a)
            eb = _enumerate(ctx, tk, tk.b)
            enum[id(tk)] = (ea, eb)
            for lst in list(ea.values()) + list(eb.values()):
                for item in lst:
                    if item[2] is None:
                        todo.append(item)
                        tk.num_lps += 1
        if todo:
            probs = [_with_floor(G, h, ((bx[0] + bx[1]) / 2, (bx[2] + bx[3]) / 2), tol)
                     for G, h, _, bx in todo]
            for item, z in zip(todo, stack.solve(probs)):
                item[2] = float(z[-1])
        # 2. candidate pairs per task, sorted by the upper bound min(V_a, V_b)
        cands = {}
        for tk in pending:
            ea, eb = enum[id(tk)]
            lst = []
            for rk in ea.keys() & eb.keys():
                A, B = ea[rk], eb[rk]
                va = np.array([it[2] for it in A])
                vb = np.array([it[2] for it in B])
                ub = np.minimum(va[:, None], vb[None, :])
                ia, ib = np.nonzero(ub > max(tk.best, 0.0))
                for p, q in zip(ia.tolist(), ib.tolist()):
                    lst.append((float(ub[p, q]), A[p], B[q]))
            lst.sort(key=lambda x: -x[0])
            cands[id(tk)] = lst
        # 3. the best few pairs of every task first, then all pairs above the incumbent
        for phase in (0, 1):
            batch, owner = [], []
            for tk in pending:
                lst = cands[id(tk)]
                if phase == 0:
                    take, cands[id(tk)] = lst[:_TOP_FIRST], lst[_TOP_FIRST:]
                else:
                    take = [c for c in lst if c[0] > tk.best]
                for ub, A, B in take:
                    z0 = ((A[3][0] + A[3][1]) / 2, (A[3][2] + A[3][3]) / 2, (B[3][2] + B[3][3]) / 2)
                    batch.append(_with_floor(*_pair_problem(A[0], A[1], B[0], B[1]), z0, tol))
                    owner.append(tk)
            if not batch:
                continue
            for tk, (G, h), z in zip(owner, batch, stack.solve(batch)):
                tk.num_lps += 1
                if z[-1] > tk.best:
                    tk.best, tk.z, tk.G, tk.h = float(z[-1]), z, G, h
        # 4. exactness: every pair of squares with t <= tau was enumerated
        nxt = []
        for tk in pending:
            tk.rounds += 1
            if tk.best < tk.tau - tol or tk.tau >= 0.5 * P.perimeter:
                tk.done = True
            else:
                tk.tau = min(max(2 * tk.tau, 1.5 * tk.best), 0.5 * P.perimeter)
                nxt.append(tk)
        pending = nxt
    for tk in tasks:
        if tk.z is not None:
            tk.z = _polish(tk.G, tk.h, tk.z, ctxs[tk.key[2]].tol)
            tk.best = float(tk.z[-1])
    return stack
