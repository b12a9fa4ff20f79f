"""The LP method: branch and bound over blocks of grid cells, one LP per block pair.

For a switching edge (a, b) with a u-overlap, the optimal switch maximises the
margin ``t`` over grasps ``v_a`` in node ``a`` and ``v_b`` in node ``b`` that
share their first coordinate ``c``, such that both axis-aligned squares of
half-side ``t`` centred at ``v_a`` and ``v_b`` lie in the grasp set (likewise
with the second coordinate shared for a w-overlap).  A square meets a block of
grid cells; for a fixed block the problem is one LP, and a branch and bound
over blocks, with single-block LPs as upper bounds and an enumeration radius
that is doubled until it exceeds the optimum, finds the exact optimum.
``docs/formulations.md`` states the formulation and proves it exact.
Independent LPs are stacked into one solver call (:mod:`.backends`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InternalError
from .backends import make_stack

__all__ = ["Task", "solve_tasks"]

_TOP_FIRST = 2          # pairs per task solved before pruning by the incumbent


class _Context:
    """Per-(graph, axis) geometry: pieces seen with x = shared coordinate."""

    def __init__(self, polygon, tolerance, cells, halfplanes, piece_node, axis):
        """Pieces ``halfplanes`` (P, M, 3), at most one per grid cell ``cells`` (P, 2) of a
        node ``piece_node`` (P,), on the polygon's edge grid; ``axis`` the shared one.
        """
        poly = polygon
        self.n, self.L = poly.n, poly.perimeter
        self.cum = poly.cumulative
        self._cum = self.cum.tolist()
        self.tol = tolerance.length(self.L)
        swap = axis == "w"
        cells = cells[:, ::-1] if swap else cells
        H = halfplanes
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
        node = np.asarray(piece_node)
        n = self.n
        key = (node.astype(np.int64) * n + cells[:, 0]) * n + cells[:, 1]
        order = np.argsort(key, kind="stable")
        self.order, self.key = order, key[order]
        self._rows = {}
        self._full_rows = {}
        self._blocks = {}
        self._cols = {}
        self._mask = {}
        self.pending = []          # (item, task, block key) whose rows are still to build
        self.Xrows = self.X(np.arange(2 * n + 2)).tolist()     # X(k) for rows k in 0 .. 2n+1

    @classmethod
    def of_graph(cls, sg, axis):
        """The context of a switching graph's own pieces and nodes."""
        gs = sg.grasps
        return cls(sg.polygon, gs.tolerance, gs.cells, gs.halfplanes, sg.nodes.piece_node, axis)

    def X(self, k):
        if isinstance(k, (int, np.integer)):
            return self._cum[k % self.n] + (k // self.n) * self.L
        k = np.asarray(k)
        return self.cum[k % self.n] + (k // self.n) * self.L

    def columns(self, node, i0, i1):
        """Cached for the columns ``i0..i1``: the runs of rows where every column holds a
        piece of ``node`` (unwrapped, within ``0 .. 2n-1``), and per unwrapped row whether
        all its cells are whole force-closure cells; None if no row.
        """
        key = (node, i0 % self.n, i1 - i0)
        if key not in self._cols:
            rows, full = self._masks(node, i0 % self.n, i1 - i0)
            r = np.flatnonzero(rows)
            self._cols[key] = None if len(r) == 0 else (_runs(r, self.n), full.tolist() * 2)
        return self._cols[key]

    def _masks(self, node, c0, w):
        """Row masks of columns ``c0 .. c0 + w``: rows with a piece of ``node`` in every
        column, and those whose cells are all whole (cached by prefix).
        """
        key = (node, c0, w)
        if key not in self._mask:
            n = self.n
            col = (c0 + w) % n
            rows = np.zeros(n, bool)
            rows[self.rows_of(node, col)] = True
            full = np.zeros(n, bool)
            full[self.full_rows_of(node, col)] = True
            if w > 0:
                prow, pfull = self._masks(node, c0, w - 1)
                rows &= prow
                full &= pfull
            self._mask[key] = (rows, full & rows)
        return self._mask[key]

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

    def flush(self):
        """Build the rows of every block waiting in :attr:`pending` in one vectorised
        pass, fill their items; returns the items of blocks that admit no square.
        """
        if not self.pending:
            return set()
        keys = list({key for _, _, key in self.pending if key not in self._blocks})
        if keys:
            for key, rows in zip(keys, _block_rows_batch(self, keys)):
                self._blocks[key] = rows
        dead = set()
        for item, task, key in self.pending:
            rows = self._blocks[key]
            if rows is None:
                dead.add(id(item))
                task._v[key] = []
                task.blocks -= 1
            else:
                item[0] = np.concatenate([rows[0], _ARC_G])
                item[1] = np.concatenate([rows[1], [-task.s, task.e]])
        self.pending = []
        return dead

    def pieces_at(self, node, cols, rows):
        """Pieces of ``node`` in fundamental cells (cols, rows): (first, count) arrays."""
        k = (np.int64(node) * self.n + cols) * self.n + rows
        lo = np.searchsorted(self.key, k, side="left")
        hi = np.searchsorted(self.key, k, side="right")
        return lo, hi - lo


def _runs(rows, n):
    """Maximal runs of consecutive rows on the circle of n rows, as unwrapped (start, end).

    ``rows`` never covers the whole circle: the diagonal cell of the column holds no
    piece (a grasp with both fingers on one edge is never force closure).
    """
    if len(rows) == 0:
        return []
    if len(rows) >= n:
        raise InternalError(f"a column holds pieces in all {n} rows, the diagonal cell included")
    brk = np.flatnonzero(np.diff(rows) != 1)
    starts = np.concatenate([rows[:1], rows[brk + 1]])
    ends = np.concatenate([rows[brk], rows[-1:]])
    runs = list(zip(starts.tolist(), ends.tolist()))
    if len(runs) > 1 and runs[0][0] == 0 and runs[-1][1] == n - 1:
        first = runs.pop(0)
        runs[-1] = (runs[-1][0], first[1] + n)
    return runs


_BOUND = np.array([[-1.0, 0, 1], [1, 0, 1], [0, -1, 1], [0, 1, 1]])


def _block_rows_batch(ctx, keys):
    """Rows (G, h) with G @ (x, y, t) <= h of each block ``(node, i0, i1, j0, j1)``'s LP,
    or None where the block admits no square (vectorised over all blocks and cells).

    A cell of a simple polygon holds at most one piece (docs/formulations.md), so a
    block's pieces are determined by its cells.
    """
    K = np.array(keys, dtype=np.int64).reshape(-1, 5)
    node, i0, i1, j0, j1 = K.T
    n, L = ctx.n, ctx.L
    ni, nj = i1 - i0 + 1, j1 - j0 + 1
    nc = ni * nj
    b = np.repeat(np.arange(len(K)), nc)
    q = np.arange(len(b)) - np.repeat(np.cumsum(nc) - nc, nc)
    IX = i0[b] + q // nj[b]
    IY = j0[b] + q % nj[b]
    first, count = ctx.pieces_at(node[b], IX % n, IY % n)
    if np.any(count > 1):
        m = int(np.flatnonzero(count > 1)[0])
        raise InternalError(f"cell ({IX[m] % n}, {IY[m] % n}) holds {count[m]} pieces of node "
                            f"{node[b[m]]}; a cell of a simple polygon holds at most one")
    bad = np.bincount(b[count == 0], minlength=len(K)) > 0
    p = ctx.order[np.minimum(first, len(ctx.order) - 1)]
    X0, X1 = ctx.X(IX)[:, None], ctx.X(IX + 1)[:, None]
    Y0, Y1 = ctx.X(IY)[:, None], ctx.X(IY + 1)[:, None]
    sx, sy = (IX // n)[:, None] * L, (IY // n)[:, None] * L
    first_x, last_x = (IX == i0[b])[:, None], (IX == i1[b])[:, None]
    first_y, last_y = (IY == j0[b])[:, None], (IY == j1[b])[:, None]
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
    viol = (keep & (ct == 0) & (k < -ctx.tol)).any(axis=1)
    bad |= np.bincount(b[viol], minlength=len(K)) > 0
    use = keep & (ct != 0)
    rb = np.broadcast_to(b[:, None], use.shape)[use]
    Gm = np.stack([-cx[use], -cy[use], -ct[use]], axis=1)
    km = k[use]
    cut = np.cumsum(np.bincount(rb, minlength=len(K)))[:-1]
    bh = np.stack([-ctx.X(i0), ctx.X(i1 + 1), -ctx.X(j0), ctx.X(j1 + 1)], axis=1)
    out = []
    for m, (g, kk) in enumerate(zip(np.split(Gm, cut), np.split(km, cut))):
        out.append(None if bad[m] else (np.concatenate([g, _BOUND]), np.concatenate([kk, bh[m]])))
    return out


def _floor(G, h, z0):
    """A value of t feasible at (x, y...) = z0 for rows G z <= h (every t coefficient >= 0)."""
    gt = G[:, -1]
    rest = h - G[:, :-1] @ z0
    pos = gt > 0
    lim = rest[pos] / gt[pos]
    return float(lim.min()) if len(lim) else 0.0


def _polish(G, h, z, y, active, feas):
    """The solved LP's point moved onto its active rows, or None.

    A row is active when its slack is at most ``active`` times its dual
    (``active = Tolerance.active_rel * L``): at an interior-point solution slack and
    dual are complementary, at a simplex vertex the basis rows have zero slack.
    Without duals, rows with slack at most ``active`` count.  The point moves by the
    least-squares (minimum-norm) correction that makes those rows equalities: the
    exact vertex when they determine one, else the nearest point of their face.  The
    result must satisfy every row within ``feas``; whether it is kept is decided by
    the exact size of its squares (:func:`~icr_regrasp.margins.result.certify`).
    """
    slack = h - G @ z
    act = slack <= (active if y is None else active * np.maximum(y, 0.0))
    if not act.any():
        return None
    A = G[act]
    zz = z + np.linalg.lstsq(A, h[act] - A @ z, rcond=None)[0]
    if not np.all(np.isfinite(zz)) or np.max(G @ zz - h) > feas:
        return None
    return zz


class Task:
    """One switching edge, one axis, one overlap arc.

    Two optional hooks let a caller pose the same branch and bound on other pieces:
    ``ctx`` a :class:`_Context` of its own (default: the graph's, per axis), and
    ``pair_rows`` a list of alternative row sets ``(G, h)`` on ``(c, y_a, y_b, t)``
    (every ``t`` coefficient >= 0): each block pair is then solved once per
    alternative with its rows added, and the task's optimum is the best of them.
    ``common_only`` skips the single-block LPs of column ranges that only one of the
    two nodes has (no pair can use them; they are solved if a later round pairs them).
    """

    def __init__(self, key, a, b, s, e, *, ctx=None, pair_rows=None, common_only=False):
        self.key, self.a, self.b, self.s, self.e = key, a, b, s, e
        self.ctx, self.pair_rows = ctx, pair_rows
        self.common_only = common_only
        self.tau = None
        self.best = -np.inf
        self.z = None
        self.num_lps = 0
        self.blocks = 0
        self.rounds = 0
        self.done = False
        self.status = "optimal"   # "optimal_inaccurate" if a solver flagged one of its LPs
        self.G = self.h = self.y = self.polished = None
        self.upper = -np.inf       # dual upper bound of every pair LP solved (nan: no duals)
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
    cols = ctx.columns(node, i0, i1)
    if cols is None:
        return []
    runs, full = cols
    X = ctx.Xrows                 # rows of runs lie in 0 .. 2n-1
    two_tau = 2 * task.tau
    # the largest half-side a square centred in the arc fits into the columns
    xl, xr = ctx.X(i0), ctx.X(i1 + 1)
    xc = min(max(0.5 * (xl + xr), task.s), task.e)
    xfit = min(xc - xl, xr - xc)
    out, seen = [], set()
    for r0, r1 in runs:
        for j0 in range(r0, r1 + 1):
            j1 = j0
            xj = X[j0 + 1]
            while j1 <= r1 and (j1 == j0 or X[j1] - xj <= two_tau):
                # dominance: when the last row and the next one are whole force-closure
                # cells, the block extended by that row allows every square of this one
                # (no rows change but the looser bound); likewise downwards
                a0, a1 = j0, j1
                while a1 + 1 <= r1 and full[a1] and full[a1 + 1]:
                    a1 += 1
                while a0 - 1 >= r0 and full[a0] and full[a0 - 1]:
                    a0 -= 1
                j1 += 1
                key = (node, i0, i1, a0, a1)
                if key in seen:
                    continue
                seen.add(key)
                # a square in the block is no larger than half the block: skip blocks that
                # cannot beat the incumbent of an earlier round
                ya, yb = X[a0], X[a1 + 1]
                if min(xfit, 0.5 * (yb - ya)) <= task.best:
                    continue
                lst = task._v.get(key)
                if lst is None:
                    # rows built later for all blocks at once (_Context.flush)
                    item = [None, None, None, (max(xl, task.s), min(xr, task.e), ya, yb), None]
                    ctx.pending.append((item, task, key))
                    lst = task._v[key] = [item]
                    task.blocks += 1
                out.extend(lst)
    return out


_ARC_G = np.array([[-1.0, 0, 0], [1, 0, 0]])


def _pair_problem(ga, ha, gb, hb, extra=None):
    """Rows on (c, y_a, y_b, t) from two block row sets on (x, y, t) (and ``extra`` rows)."""
    A = np.zeros((len(ha), 4))
    A[:, 0], A[:, 1], A[:, 3] = ga[:, 0], ga[:, 1], ga[:, 2]
    B = np.zeros((len(hb), 4))
    B[:, 0], B[:, 2], B[:, 3] = gb[:, 0], gb[:, 1], gb[:, 2]
    if extra is None:
        return np.vstack([A, B]), np.r_[ha, hb]
    return np.vstack([A, B, extra[0]]), np.r_[ha, hb, extra[1]]


def _alive(blocks, dead):
    """``{(i0, i1): items}`` without the items of blocks that admit no square."""
    out = {}
    for rk, lst in blocks.items():
        keep = [it for it in lst if id(it) not in dead]
        if keep:
            out[rk] = keep
    return out


def _box(ba, bb, fl):
    """Bounds (lo, hi) on every feasible z of a block LP (bb None) or a pair LP, from the
    block boxes (x0, x1, y0, y1) and the floor ``t >= fl``: ``x - t >= X(i0)`` and
    ``t >= fl`` give ``x >= X(i0) + min(fl, 0)``, ``y +- t`` within the rows gives
    ``2 t <= y1 - y0``.
    """
    m = min(fl, 0.0)
    if bb is None:
        lo = np.array([ba[0] + m, ba[2] + m, fl])
        hi = np.array([ba[1] - m, ba[3] - m, 0.5 * (ba[3] - ba[2])])
    else:
        lo = np.array([max(ba[0], bb[0]) + m, ba[2] + m, bb[2] + m, fl])
        hi = np.array([min(ba[1], bb[1]) - m, ba[3] - m, bb[3] - m,
                       0.5 * min(ba[3] - ba[2], bb[3] - bb[2])])
    return lo, np.maximum(hi, lo)


def _pair_bounds(pair_rows, ba, bb, tol):
    """Upper bounds on ``t`` of every block pair under each alternative of ``pair_rows``.

    ``ba`` (nA) and ``bb`` (nB) are the blocks' boxes ``(x0, x1, y0, y1)``; over the
    pair's box (``c`` in both column ranges, ``y_a``, ``y_b`` in their rows) a row
    ``g·z <= h`` gives ``t <= (h - least of g·(c, y_a, y_b)) / g_t`` (``g_t > 0``) or no
    ``t`` at all (``g_t = 0`` and the least exceeds ``h``).  Returns (alternatives, nA, nB).
    """
    ba = np.asarray(ba, float).reshape(-1, 4)
    bb = np.asarray(bb, float).reshape(-1, 4)
    clo = np.maximum(ba[:, None, 0], bb[None, :, 0])
    chi = np.minimum(ba[:, None, 1], bb[None, :, 1])
    out = []
    for G, h in pair_rows:
        bound = np.full(clo.shape, np.inf)
        for g, hh in zip(np.asarray(G, float).tolist(), np.asarray(h, float).tolist()):
            least = ((g[0] * clo if g[0] > 0 else g[0] * chi)
                     + (g[1] * ba[:, None, 2] if g[1] > 0 else g[1] * ba[:, None, 3])
                     + (g[2] * bb[None, :, 2] if g[2] > 0 else g[2] * bb[None, :, 3]))
            room = hh + tol - least
            if g[3] > 0:
                bound = np.minimum(bound, room / g[3])
            else:
                bound = np.where(room >= 0, bound, -np.inf)
        out.append(bound)
    return np.stack(out)


def _with_floor(G, h, z0, tol):
    """Append ``t >= floor`` with a floor feasible at ``z0`` (every t coefficient is >= 0)."""
    fl = _floor(G, h, np.asarray(z0, float)) - tol
    row = np.zeros((1, G.shape[1]))
    row[0, -1] = -1.0
    return np.concatenate([G, row]), np.concatenate([h, [-fl]])


def solve_tasks(sg, tasks, solver, opts):
    """Branch and bound over blocks for many tasks at once (see docs/formulations.md)."""
    ctxs = {}
    tolerance = sg.grasps.tolerance
    stack = make_stack(solver, opts)
    poly = sg.polygon
    tol = tolerance.length(poly.perimeter)
    active = tolerance.active_rel * poly.perimeter
    # no square of half-side > L/4 lies in G (it would meet the diagonal), so tau = L/4
    # covers every switch
    tau_max = 0.25 * poly.perimeter
    tau0 = 0.5 * float(poly.edge_lengths.min()) * (1 - tolerance.rel)
    for tk in tasks:
        tk.tau = min(tau0, tau_max)
    pending = list(tasks)
    while pending:
        # 1. enumerate blocks, single-block LPs (upper bounds V)
        enum = {}
        todo, todo_owner = [], []
        for tk in pending:
            ctx = tk.ctx
            if ctx is None:
                axis = tk.key[2]
                ctx = ctxs.get(axis) or ctxs.setdefault(axis, _Context.of_graph(sg, axis))
            else:
                ctxs.setdefault(id(ctx), ctx)
            enum[id(tk)] = (_enumerate(ctx, tk, tk.a), _enumerate(ctx, tk, tk.b))
        dead = set()
        for ctx in ctxs.values():
            dead |= ctx.flush()
        for tk in pending:
            ea, eb = enum[id(tk)]
            if dead:
                ea, eb = _alive(ea, dead), _alive(eb, dead)
                enum[id(tk)] = (ea, eb)
            if tk.common_only:     # only column ranges that both nodes have can pair
                common = ea.keys() & eb.keys()
                ea = {k: v for k, v in ea.items() if k in common}
                eb = {k: v for k, v in eb.items() if k in common}
                enum[id(tk)] = (ea, eb)
            for lst in list(ea.values()) + list(eb.values()):
                for item in lst:
                    if item[2] is None:
                        todo.append(item)
                        todo_owner.append(tk)
                        tk.num_lps += 1
        if todo:
            probs = [_with_floor(G, h, ((bx[0] + bx[1]) / 2, (bx[2] + bx[3]) / 2), tol)
                     for G, h, _, bx, _ in todo]
            boxes = [_box(item[3], None, -hh[-1]) for item, (_, hh) in zip(todo, probs)]
            for item, z, U in zip(todo, stack.solve(probs, boxes), stack.bounds):
                item[2] = float(z[-1])
                item[4] = U if U == U else item[2]
            for tk, st in zip(todo_owner, stack.statuses):
                if st != "optimal":
                    tk.status = st
        # 2. candidate pairs per task, sorted by the upper bound min(V_a, V_b)
        cands = {}
        for tk in pending:
            ea, eb = enum[id(tk)]
            lst = []
            for rk in ea.keys() & eb.keys():
                A, B = ea[rk], eb[rk]
                va = np.array([it[4] for it in A])
                vb = np.array([it[4] for it in B])
                ub = np.minimum(va[:, None], vb[None, :])
                if tk.pair_rows:   # each alternative's own bound from the pair's box
                    alt = _pair_bounds(tk.pair_rows, [it[3] for it in A], [it[3] for it in B],
                                       tol)
                    ub = np.minimum(ub, alt.max(axis=0))
                    ia, ib = np.nonzero(ub > max(tk.best, 0.0))
                    for p, q in zip(ia.tolist(), ib.tolist()):
                        lst.append((float(ub[p, q]), A[p], B[q], alt[:, p, q].tolist()))
                    continue
                ia, ib = np.nonzero(ub > max(tk.best, 0.0))
                for p, q in zip(ia.tolist(), ib.tolist()):
                    lst.append((float(ub[p, q]), A[p], B[q]))
            lst.sort(key=lambda x: -x[0])
            cands[id(tk)] = lst
        # 3. the best few pairs of every task first, then all pairs above the incumbent
        for phase in (0, 1):
            batch, owner, boxes = [], [], []
            for tk in pending:
                lst = cands[id(tk)]
                if phase == 0:
                    take, cands[id(tk)] = lst[:_TOP_FIRST], lst[_TOP_FIRST:]
                else:
                    take = [c for c in lst if c[0] > tk.best]
                for cand in take:
                    A, B = cand[1], cand[2]
                    z0 = ((A[3][0] + A[3][1]) / 2, (A[3][2] + A[3][3]) / 2, (B[3][2] + B[3][3]) / 2)
                    for m, extra in enumerate(tk.pair_rows or (None,)):
                        if extra is not None and cand[3][m] <= max(tk.best, 0.0):
                            continue          # this alternative cannot beat the incumbent
                        batch.append(_with_floor(*_pair_problem(A[0], A[1], B[0], B[1], extra),
                                                 z0, tol))
                        owner.append(tk)
                        boxes.append(_box(A[3], B[3], -batch[-1][1][-1]))
            if not batch:
                continue
            zs = stack.solve(batch, boxes)
            for tk, (G, h), z, y, st, U in zip(owner, batch, zs, stack.duals, stack.statuses,
                                               stack.bounds):
                tk.num_lps += 1
                tk.upper = max(tk.upper, U) if U == U else np.nan
                if st != "optimal":
                    tk.status = st
                if z[-1] > tk.best:
                    tk.best, tk.z, tk.G, tk.h, tk.y = float(z[-1]), z, G, h, y
        # 4. exactness: every pair of squares with t <= tau was enumerated
        nxt = []
        for tk in pending:
            tk.rounds += 1
            # with duals the test uses the upper bound of every pair (solved or pruned)
            top = tk.best if tk.upper != tk.upper else max(tk.best, tk.upper)
            if top < tk.tau - tol or tk.tau >= tau_max:
                tk.done = True
            else:
                tk.tau = min(max(2 * tk.tau, 1.5 * tk.best), tau_max)
                nxt.append(tk)
        pending = nxt
    for tk in tasks:
        if tk.z is not None:
            tk.polished = _polish(tk.G, tk.h, tk.z, tk.y, active, tol)
    return stack
