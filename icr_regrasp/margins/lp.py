"""The LP method: blocks of grid cells, one LP per block pair, exact bounds before any LP.

For a switching edge (a, b) with a u-overlap, the optimal switch maximises the
margin ``t`` over grasps ``v_a`` in node ``a`` and ``v_b`` in node ``b`` that
share their first coordinate ``c``, such that both axis-aligned squares of
half-side ``t`` centred at ``v_a`` and ``v_b`` lie in the grasp set (likewise
with the second coordinate shared for a w-overlap).  A square meets a block of
grid cells; for a fixed pair of blocks the problem is one LP.  Its value has a
closed form (the squares' other coordinates are independent once ``c`` is
fixed), which bounds every pair before any solver call; an enumeration radius,
doubled until it exceeds the optimum, makes the enumeration complete, and only
the pairs that can hold the optimum are handed to the solver.
``docs/formulations.md`` states the formulation and proves it exact.
Everything is vectorised over all tasks (edges) at once; the LPs are stacked
into few solver calls (:mod:`.backends`).

This module is the branch-and-bound driver (:class:`Task`, :func:`solve_tasks`);
its parts are the block grid of one axis (:mod:`.context`), the enumeration of
blocks and pairs (:mod:`.enumeration`), each block's rows and closed-form value
(:mod:`.blocks`), the stacked pair LPs (:mod:`.pair_lp`) and the polish of solved
points (:mod:`.polish`).
"""

from __future__ import annotations

import numpy as np

from ..core.cancel import checkpoint
from .backends import make_stack, unit_scale
from .blocks import pair_bounds
from .context import Context
from .enumeration import block_pairs, enumerate_blocks
from .pair_lp import alternative_bounds, concat_batches, pair_lps
from .polish import polish_tasks
from .ragged import expand

__all__ = ["Task", "solve_tasks"]


class Task:
    """One switching edge, one axis, one overlap arc.

    Two optional hooks let a caller pose the same problem on other pieces:
    ``ctx`` a :class:`~icr_regrasp.margins.context.Context` of its own (default: the
    graph's, per axis), and ``pair_rows`` a list of alternative row sets ``(G, h)`` on
    ``(c, y_a, y_b, t)`` (every ``t`` coefficient >= 0): each block pair is then solved
    once per alternative with its rows added, and the task's optimum is the best of them.
    ``common_only`` is accepted for compatibility: blocks are only ever bounded in
    pairs, so column ranges that only one of the two nodes has cost nothing.
    """

    def __init__(self, key, a, b, s, e, *, ctx=None, pair_rows=None, common_only=False):
        self.key, self.a, self.b, self.s, self.e = key, a, b, s, e
        self.ctx, self.pair_rows = ctx, pair_rows
        self.common_only = common_only
        self.tau = None
        self.best = -np.inf
        self.z = None
        self.num_lps = 0
        self.num_pairs = 0      # block pairs bounded (closed form) in the last round
        self.blocks = 0
        self.rounds = 0
        self.done = False
        self.status = "optimal"   # "optimal_inaccurate" if a solver flagged one of its LPs
        self.G = self.h = self.y = self.polished = None
        self.upper = -np.inf       # dual upper bound of every pair LP solved (nan: no duals)


def solve_tasks(sg, tasks, solver, opts):
    """Optimal switches of many tasks at once (see docs/formulations.md).

    Per round: the blocks of every pending task's radius, and every compatible pair's
    exact value from the closed form; a task whose best pair stays below its radius is
    complete.  Then the pairs that can hold the optimum (largest value first; a pair
    whose value does not exceed the incumbent by more than ``solver_rel * L`` is not
    solved) go to the solver, stacked.  Tasks with ``pair_rows`` are solved in every
    round, branch and bound on the same bounds.
    """
    stack = make_stack(solver, opts)
    tolerance = sg.grasps.tolerance
    poly = sg.polygon
    L = poly.perimeter
    stack.scale = unit_scale(L)      # every LP posed at one size: the solver's tolerances are relative
    tol = tolerance.length(L)
    slack = tolerance.solver_rel * L
    active = tolerance.active_rel * L
    # no square of half-side > L/4 lies in G (it would meet the diagonal), so tau = L/4
    # covers every switch
    tau_max = 0.25 * L
    tau0 = min(0.5 * float(poly.edge_lengths.min()) * (1 - tolerance.rel), tau_max)
    T = len(tasks)
    clist, cidx = _contexts(sg, tasks, tau0)
    A = np.array([tk.a for tk in tasks], np.int64)
    B = np.array([tk.b for tk in tasks], np.int64)
    S = np.array([tk.s for tk in tasks], float)
    E = np.array([tk.e for tk in tasks], float)
    # arcs start in [0, L) (periodic: the same squares, c shifted by a multiple of L)
    shift = np.floor(S / L) * L
    S, E = S - shift, E - shift
    tau = np.full(T, tau0)
    lb = np.full(T, -np.inf)
    alt = np.array([bool(tk.pair_rows) for tk in tasks], bool)
    best = np.full(T, -np.inf)
    upper = np.full(T, -np.inf)
    seen = {}                     # task with pair_rows -> codes of the pairs solved
    sv = _Solver(stack, tasks, clist, best, upper)
    pending = np.arange(T)
    while len(pending):
        checkpoint()
        P = _pending_pairs(clist, cidx, tasks, pending, (A, B, S, E), tau, lb)
        npair = np.bincount(P["task"], minlength=T)
        bmax = np.full(T, -np.inf)
        np.maximum.at(bmax, P["task"], P["bound"])
        for j in pending.tolist():
            tasks[j].rounds += 1
            tasks[j].num_pairs = int(npair[j])
        final = ~alt[pending] & ((bmax[pending] < tau[pending] - tol) | (tau[pending] >= tau_max))
        now = np.zeros(T, bool)
        now[pending[final | alt[pending]]] = True
        sel = np.flatnonzero(now[P["task"]])
        unsolved = _solve_pairs(sv, P, sel, seen, slack, tol)
        # exactness: every pair of squares with t <= tau was enumerated
        nxt = []
        for j in pending.tolist():
            if alt[j]:
                up = upper[j] if upper[j] != upper[j] else max(upper[j], unsolved[j])
                top = best[j] if up != up else max(best[j], up)
                if top < tau[j] - tol or tau[j] >= tau_max:
                    upper[j] = up
                    continue
                tau[j] = min(max(2 * tau[j], 1.5 * best[j]), tau_max)
                lb[j] = best[j]
            elif now[j]:
                if upper[j] == upper[j]:
                    upper[j] = max(upper[j], unsolved[j])
                continue
            else:
                tau[j] = min(max(2 * tau[j], 1.5 * bmax[j]), tau_max)
                lb[j] = bmax[j] - tol        # the best pair's exact value, less rounding
            tasks[j].tau = float(tau[j])
            nxt.append(j)
        pending = np.array(nxt, np.int64)
    _finish(tasks, best, upper, shift, active, tol)
    return stack


def _contexts(sg, tasks, tau0):
    """The distinct contexts of the tasks (their own, else the graph's of their axis) and
    each task's index in that list; every task's radius starts at ``tau0``.
    """
    ctxs, clist, cidx = {}, [], np.empty(len(tasks), np.int64)
    for i, tk in enumerate(tasks):
        ctx = tk.ctx
        if ctx is None:
            axis = tk.key[2]
            ctx = ctxs.get(axis) or ctxs.setdefault(axis, Context.of_graph(sg, axis))
        if not any(c is ctx for c in clist):
            clist.append(ctx)
        cidx[i] = next(j for j, c in enumerate(clist) if c is ctx)
        tk.tau = tau0
    return clist, cidx


def _finish(tasks, best, upper, shift, active, tol):
    """Mark the tasks done with their values, polish their best points and move them back
    by the ``shift`` of their arcs.
    """
    for j, tk in enumerate(tasks):
        tk.done = True
        tk.best = float(best[j])
        tk.upper = float(upper[j])
    polish_tasks([tk for tk in tasks if tk.z is not None], active, tol)
    for j in np.flatnonzero(shift).tolist():       # back to the task's own arc
        tk = tasks[j]
        if tk.z is not None:
            d = shift[j]
            tk.z[0] += d
            tk.h = tk.h + tk.G[:, 0] * d
            if tk.polished is not None:
                tk.polished[0] += d


class _Solver:
    """What the solver calls of the branch and bound share: the LP ``stack``, the ``tasks``
    and their contexts ``clist``, and per task the ``best`` value found and the dual
    ``upper`` bound of its LPs (both arrays updated in place).
    """

    __slots__ = ("stack", "tasks", "clist", "best", "upper")

    def __init__(self, stack, tasks, clist, best, upper):
        self.stack, self.tasks, self.clist, self.best, self.upper = stack, tasks, clist, best, upper


def _pending_pairs(clist, cidx, tasks, pending, arcs, tau, lb):
    """The pairs of this round of the ``pending`` tasks (:func:`_round_pairs`, per context),
    with the context of each; sets each task's number of blocks.  ``arcs``: the tasks'
    nodes ``A``, ``B`` and arcs ``[S, E]``.
    """
    parts = []
    for c in np.unique(cidx[pending]):
        ti = pending[cidx[pending] == c]
        pr, nblk = _round_pairs(clist[c], ti, *arcs, tau, lb)
        pr["ctx"] = np.full(len(pr["task"]), c)
        parts.append(pr)
        for j, nb in zip(ti.tolist(), nblk.tolist()):
            tasks[j].blocks = nb
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def _round_pairs(ctx, tasks_idx, A, B, S, E, tau, lb):
    """Enumerate the blocks of tasks ``tasks_idx`` (one context) and bound their pairs.

    Returns a dict of arrays over pairs: ``task``, ``ia``, ``ib`` (block table rows),
    ``boxa``, ``boxb``, ``bound``; and the number of block instances per task.
    """
    node = np.stack([A[tasks_idx], B[tasks_idx]], axis=1).ravel()
    s2, e2 = np.repeat(S[tasks_idx], 2), np.repeat(E[tasks_idx], 2)
    u, key, box = enumerate_blocks(ctx, node, s2, e2, np.repeat(tau[tasks_idx], 2),
                                   np.repeat(lb[tasks_idx], 2))
    ids = ctx.blocks(key) if len(u) else np.zeros(0, np.int64)
    ok = ids >= 0
    u, key, box, ids = u[ok], key[ok], box[ok], ids[ok]
    nblk = np.bincount(u // 2, minlength=len(tasks_idx))
    ia, ib = block_pairs(u, key[:, 1], key[:, 2])
    task = tasks_idx[u[ia] // 2]
    bound = pair_bounds(ctx.table, ids[ia], ids[ib], S[task], E[task]) if len(ia) else \
        np.zeros(0)
    return {"task": task, "ia": ids[ia], "ib": ids[ib], "boxa": box[ia], "boxb": box[ib],
            "bound": bound, "s": S[task], "e": E[task]}, nblk


def _solve_pairs(sv, P, sel, seen, slack, tol):
    """Branch and bound over the pairs ``sel`` of this round, each once per alternative
    of its task (``pair_rows``; one entry per pair without): per task the entry of the
    largest bound first, then in growing batches every entry whose bound exceeds the
    incumbent by more than ``slack``.  An entry's bound is its pair's exact value,
    and, with an alternative, at most that alternative's bound over the pair's box
    (:func:`~icr_regrasp.margins.pair_lp.alternative_bounds`).  Updates ``best``,
    ``upper`` and the tasks' best LP; returns per task the largest bound of the entries
    not solved.
    """
    tasks, best = sv.tasks, sv.best
    task = P["task"][sel]
    nalt = np.array([len(tasks[j].pair_rows) if tasks[j].pair_rows else 1
                     for j in task.tolist()], np.int64)
    ep, alt = expand(nalt)                        # entry -> position in sel, alternative
    etask = task[ep]
    bound = P["bound"][sel][ep]
    has = np.array([bool(tasks[j].pair_rows) for j in etask.tolist()], bool)
    if has.any():                                  # per alternative: its own box bound
        groups = {}
        for k in np.flatnonzero(has).tolist():
            groups.setdefault(id(tasks[etask[k]].pair_rows), []).append(k)
        for ks in groups.values():
            ks = np.array(ks)
            rows = tasks[etask[ks[0]]].pair_rows
            q = sel[ep[ks]]
            ab = alternative_bounds(rows, P["boxa"][q], P["boxb"][q], tol)
            bound[ks] = np.minimum(bound[ks], ab[alt[ks], np.arange(len(ks))])
    o = np.lexsort((np.arange(len(ep)), -bound, etask))
    ep, alt, etask, bound, has = ep[o], alt[o], etask[o], bound[o], has[o]
    done = np.zeros(len(ep), bool)
    code = [(int(a_), int(b_), int(m)) for a_, b_, m in
            zip(P["ia"][sel][ep], P["ib"][sel][ep], alt)] if has.any() else None
    for j in np.unique(etask[has]).tolist():
        if j in seen:
            m = np.flatnonzero(etask == j)
            done[m] = [code[k] in seen[j] for k in m.tolist()]
    take_n, phase = 1, 0
    while True:
        thr = np.where(best == -np.inf, 0.0, np.maximum(best, 0.0) + slack)
        cand = np.flatnonzero(~done & (bound > thr[etask]))
        if not len(cand):
            break
        ct = etask[cand]
        first = np.searchsorted(ct, ct)          # cand is grouped by task
        take = cand[np.arange(len(cand)) - first < take_n]
        done[take] = True
        _solve_batch_of_pairs(sv, P, sel[ep[take]], alt[take])
        for k in take[has[take]].tolist():
            seen.setdefault(int(etask[k]), set()).add(code[k])
        phase += 1
        take_n = 1 if phase == 1 else 2 * take_n          # 1, 1, 2, 4, ... entries per task
    unsolved = np.full(len(tasks), -np.inf)
    rest = ~done
    np.maximum.at(unsolved, etask[rest], bound[rest])
    return unsolved


def _solve_batch_of_pairs(sv, P, idx, alt):
    """Solve the pairs ``idx``, each with alternative ``alt`` of its task's ``pair_rows``
    (none without), stacked; update the tasks.
    """
    stack, tasks, clist, best, upper = sv.stack, sv.tasks, sv.clist, sv.best, sv.upper
    lp_pair = np.asarray(idx, np.int64)
    extra = []
    for j, m in zip(P["task"][lp_pair].tolist(), np.asarray(alt).tolist()):
        x = tasks[j].pair_rows[m] if tasks[j].pair_rows else None
        extra.append(None if x is None else (np.atleast_2d(np.asarray(x[0], float)),
                                             np.atleast_1d(np.asarray(x[1], float))))
    parts, order = [], []
    for c in np.unique(P["ctx"][lp_pair]):
        m = np.flatnonzero(P["ctx"][lp_pair] == c)
        q = lp_pair[m]
        parts.append(pair_lps(clist[c].table, P["ia"][q], P["ib"][q], P["boxa"][q], P["boxb"][q],
                              P["s"][q], P["e"][q],
                              [extra[k] for k in m.tolist()], clist[c].tol))
        order.append(m)
    batch = concat_batches(parts)
    order = np.concatenate(order)
    Z = stack.solve_batch(batch)
    y, st, U = stack.duals, stack.statuses, stack.bounds
    lt = P["task"][lp_pair[order]]
    tv = Z[:, -1]
    cnt = np.bincount(lt, minlength=len(tasks))
    nan = np.zeros(len(tasks), bool)
    nan[lt[np.isnan(U)]] = True
    np.maximum.at(upper, lt, np.where(np.isnan(U), -np.inf, U))
    upper[nan] = np.nan
    flagged = {int(j): s_ for j, s_ in zip(lt.tolist(), st.tolist()) if s_ != "optimal"}
    # per task the first LP of the largest t (as solved in order), if it beats the incumbent
    o = np.lexsort((np.arange(len(lt)), -tv, lt))
    win = o[np.r_[True, lt[o][1:] != lt[o][:-1]]]
    for k in win[tv[win] > best[lt[win]]].tolist():
        j = int(lt[k])
        tk = tasks[j]
        best[j] = tv[k]
        r0, r1 = batch.off[k], batch.off[k + 1]
        tk.z = Z[k].copy()
        tk.G, tk.h = batch.G[r0:r1].copy(), batch.h[r0:r1].copy()
        tk.y = None if y is None else y[r0:r1].copy()
    for j in np.flatnonzero(cnt).tolist():
        tasks[j].num_lps += int(cnt[j])
    for j, s_ in flagged.items():
        tasks[j].status = s_
