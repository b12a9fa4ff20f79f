"""The LP method's internals: enumeration, closed-form pair values, the Task hooks."""

import warnings

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.margins import backends, blocks, enumeration, lp, pair_lp
from icr_regrasp.margins.context import Context


@pytest.fixture(scope="module")
def star40():
    return ir.switching_graph("builtin:star-40", 15)


@pytest.fixture(scope="module")
def blob60():
    return ir.switching_graph("builtin:blob-60", 20)


def _tasks(sg, **kw):
    out = []
    for a, b, d in sg.graph.edges(data=True):
        for ax in d["axes"]:
            for s, e in d[f"{ax}_overlap"]:
                out.append(lp.Task((a, b, ax), a, b, float(s), float(e), **kw))
    return out


def _opts(sg, solver="CLARABEL"):
    return backends.solver_defaults(solver, sg.grasps.tolerance, sg.perimeter)


# ------------------------------------------------------------ an independent enumeration
def _loop_blocks(ctx, node, s, e, tau):
    """The blocks of docs/formulations.md by plain loops (cell by cell, no numpy tricks)."""
    n, X, tol = ctx.n, ctx.X, ctx.tol
    occ = {}
    for p, (c, r) in enumerate(ctx.cells.tolist()):
        occ.setdefault((c, r), []).append(p)
    node_of = {}
    order_inv = np.empty(len(ctx.order), np.int64)
    order_inv[ctx.order] = np.arange(len(ctx.order))
    for code in ctx.key.tolist():
        nd, rest = divmod(code, n * n)
        node_of.setdefault(nd, set()).add(divmod(rest, n))
    mine = node_of.get(node, set())
    full = {tuple(ctx.cells[p]) for p in range(len(ctx.cells)) if ctx.full[p]}
    full_mine = {c for c in mine if c in full}
    ks, ke = ctx.cell_of(s), ctx.cell_of(e)
    i0 = ks
    while i0 - 1 >= ks - n and X(ks) - X(i0) <= 2 * tau:
        i0 -= 1
    out = set()
    for a0 in range(i0, ke + 1):
        if X(a0) >= e - tol:
            break
        a1 = a0
        while not (a1 > a0 and X(a1) - X(a0 + 1) > 2 * tau) and a1 - a0 < n:
            if X(a1 + 1) > s + tol:
                cols = [(a0 + d) % n for d in range(a1 - a0 + 1)]
                rows = [r for r in range(n) if all((c, r) in mine for c in cols)]
                isfull = {r: all((c, r) in full_mine for c in cols) for r in rows}
                for r0, r1 in enumeration.circular_runs(np.array(rows, np.int64), n):
                    F = lambda r, isfull=isfull: isfull[r % n]  # noqa: E731
                    for j0 in range(r0, r1 + 1):
                        j1 = j0
                        while j1 <= r1 and (j1 == j0 or X(j1) - X(j0 + 1) <= 2 * tau):
                            b0, b1 = j0, j1
                            while b1 + 1 <= r1 and F(b1) and F(b1 + 1):
                                b1 += 1
                            while b0 - 1 >= r0 and F(b0) and F(b0 - 1):
                                b0 -= 1
                            out.add((node, a0, a1, b0, b1))
                            j1 += 1
            a1 += 1
    return out


@pytest.mark.parametrize("mult", [1.0, 4.0])
def test_enumeration_matches_loops(blob60, mult):
    sg = blob60
    tau = mult * 0.5 * float(sg.polygon.edge_lengths.min())
    for ax in ("u", "w"):
        ctx = Context.of_graph(sg, ax)
        tasks = [t for t in _tasks(sg) if t.key[2] == ax]
        node = np.array([[t.a, t.b] for t in tasks], np.int64).ravel()
        s2 = np.repeat([t.s for t in tasks], 2)
        e2 = np.repeat([t.e for t in tasks], 2)
        u, key, _ = enumeration.enumerate_blocks(ctx, node, s2, e2, np.full(len(node), tau),
                                                 np.full(len(node), -np.inf))
        for k, (nd, s, e) in enumerate(zip(node.tolist(), s2, e2)):
            got = {tuple(x) for x in key[u == k].tolist()}
            assert got == _loop_blocks(ctx, nd, s, e, tau)


# ------------------------------------------------------------ closed form = LP value
def test_pair_bound_is_the_lp_value(star40):
    # every compatible pair of the first round: the closed form is the pair LP's optimum
    sg = star40
    L = sg.perimeter
    tasks = _tasks(sg)
    ctx = Context.of_graph(sg, "u")
    ti = np.array([k for k, t in enumerate(tasks) if t.key[2] == "u"])
    A = np.array([t.a for t in tasks])
    B = np.array([t.b for t in tasks])
    S = np.array([t.s for t in tasks])
    E = np.array([t.e for t in tasks])
    tau = np.full(len(tasks), 2.0 * float(sg.polygon.edge_lengths.min()))
    P, _ = lp._round_pairs(ctx, ti, A, B, S, E, tau, np.full(len(tasks), -np.inf))
    assert len(P["task"]) > 50
    batch = pair_lp.pair_lps(ctx.table, P["ia"], P["ib"], P["boxa"], P["boxb"], S[P["task"]],
                             E[P["task"]], [None] * len(P["task"]), ctx.tol)
    for solver in ("CLARABEL", "LINPROG"):
        st = backends.make_stack(solver, _opts(sg, solver))
        t = st.solve_batch(batch)[:, -1]
        pos = P["bound"] > 0
        assert np.abs(t - P["bound"])[pos].max() <= 1e-9 * L, solver
        # the dual bound of every LP holds, and is tight
        assert np.all(st.bounds >= t - 1e-12 * L)


def test_envelope_known_lines():
    # t <= x, t <= 2 - x, t <= 0.9 (the roof), t <= 5 - x (never lowest on [0, 2])
    alpha = np.array([[0.0, 2.0, 0.9, 5.0, 0.9]])
    beta = np.array([[1.0, -1.0, 0.0, -1.0, 0.0]])
    keep = blocks.envelope(alpha, beta, np.array([0.0]), np.array([2.0]))
    assert keep.tolist() == [[True, True, True, False, False]]    # equal lines: the first


# ------------------------------------------------------------ the Task hooks
def _solve(sg, tasks, solver="CLARABEL"):
    lp.solve_tasks(sg, tasks, solver, _opts(sg, solver))
    return np.array([t.best for t in tasks])


def test_hook_explicit_context(star40):
    ref = _solve(star40, _tasks(star40))
    ctxs = {ax: Context.of_graph(star40, ax) for ax in ("u", "w")}
    tasks = _tasks(star40)
    for t in tasks:
        t.ctx = ctxs[t.key[2]]
    got = _solve(star40, tasks)
    assert np.array_equal(got, ref)
    # contexts built from the piece arrays directly
    gs = star40.grasps
    ctx = Context(star40.polygon, gs.tolerance, gs.cells, gs.halfplanes,
                  star40.nodes.piece_node, "u")
    one = [t for t in _tasks(star40) if t.key[2] == "u"][:5]
    again = [lp.Task(t.key, t.a, t.b, t.s, t.e, ctx=ctx) for t in one]
    assert np.array_equal(_solve(star40, again), _solve(star40, one))


@pytest.mark.parametrize("solver", ["CLARABEL", "LINPROG"])
def test_hook_pair_rows(star40, solver):
    base = _tasks(star40)[:12]
    ref = _solve(star40, base, solver)
    L = star40.perimeter
    empty = (np.zeros((0, 4)), np.zeros(0))
    same = [lp.Task(t.key, t.a, t.b, t.s, t.e, pair_rows=[empty]) for t in base]
    assert np.allclose(_solve(star40, same, solver), ref, atol=1e-11 * L, rtol=0)
    caps = 0.5 * ref
    capped = [lp.Task(t.key, t.a, t.b, t.s, t.e,
                      pair_rows=[(np.array([[0.0, 0, 0, 1]]), np.array([c]))])
              for t, c in zip(base, caps)]
    got = _solve(star40, capped, solver)
    assert np.allclose(got, caps, atol=1e-11 * L, rtol=0)
    assert all(t.num_lps >= 1 for t in capped)
    # alternatives: the best of them
    both = [lp.Task(t.key, t.a, t.b, t.s, t.e,
                    pair_rows=[(np.array([[0.0, 0, 0, 1]]), np.array([c])), empty])
            for t, c in zip(base, caps)]
    assert np.allclose(_solve(star40, both, solver), ref, atol=1e-11 * L, rtol=0)


def test_arc_shifted_by_the_perimeter(star40):
    L = star40.perimeter
    base = _tasks(star40)[:6]
    ref = _solve(star40, base)
    moved = [lp.Task(t.key, t.a, t.b, t.s + L, t.e + L) for t in base]
    assert np.allclose(_solve(star40, moved), ref, atol=1e-11 * L, rtol=0)
    for t, m in zip(base, moved):
        assert m.z[0] == pytest.approx(t.z[0] + L, abs=1e-9 * L)
        assert t.s + L - 1e-9 * L <= m.z[0] <= t.e + L + 1e-9 * L


def test_no_pieces_is_infeasible(star40):
    # a context without pieces: no block, no LP, status stays, value -inf
    gs = star40.grasps
    ctx = Context(star40.polygon, gs.tolerance, gs.cells[:0], gs.halfplanes[:0],
                  star40.nodes.piece_node[:0], "u")
    t = _tasks(star40)[0]
    task = lp.Task(t.key, t.a, t.b, t.s, t.e, ctx=ctx)
    lp.solve_tasks(star40, [task], "CLARABEL", _opts(star40))
    assert task.best == -np.inf and task.z is None and task.num_lps == 0


def test_batch_round_trip():
    G = np.array([[0.0, 1.0], [1.0, 1.0]])
    h = np.array([1.0, 3.0])
    b = backends.Batch.from_list([(G, h), (2 * G, h)])
    assert [p[0].tolist() for p in b.problems()] == [G.tolist(), (2 * G).tolist()]
    assert b.sparse().shape == (4, 4)
    st = backends.make_stack("LINPROG", {})
    z = st.solve([(G, h), (G[:, 1:], h[:1])])          # mixed numbers of variables
    assert [len(v) for v in z] == [2, 1] and z[1][0] == pytest.approx(1.0)


# ------------------------------------------------------------ margins scale with the shape
def _nearly_degenerate(seed):
    """A random star-shaped outline with edges of 1e-6·L and near-collinear triples."""
    rng = np.random.default_rng(seed)
    n = 18
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(0.6, 1.0, n)
    P = np.c_[r * np.cos(ang), r * np.sin(ang)]
    L = np.sum(np.linalg.norm(np.roll(P, -1, 0) - P, axis=1))
    out = []
    for i in range(n):
        p, q = P[i], P[(i + 1) % n]
        d = (q - p) / np.linalg.norm(q - p)
        out.append(p)
        if i % 4 == 0:
            out.append(p + 1e-6 * L * d)                                   # an edge of 1e-6·L
        elif i % 4 == 2:
            out.append(0.5 * (p + q) + 1e-7 * L * np.array([-d[1], d[0]]))   # nearly collinear
    return np.array(out)


@pytest.mark.parametrize("seed", [1, 2])
def test_lp_margins_are_invariant_under_scaling(seed):
    """Issue 22 item 3: at 1e-4 the LPs were solved with absolute tolerances (262 inaccurate
    statuses, up to 5.7e-8·L off); every LP is now posed at one size."""
    V = _nearly_degenerate(seed)
    rel = {}
    for s in (1e-4, 1e-2, 1.0, 1e2, 1e4):
        P = ir.Polygon(V * s, name=f"scaled-{s:g}")
        sg = ir.switching_graph(P, 20)
        with warnings.catch_warnings():
            warnings.simplefilter("error")                 # no inaccurate result, no warning
            lp = ir.switch_margins(sg, method="lp")
        vor = ir.switch_margins(sg, method="voronoi")
        L = P.perimeter
        assert [r.status for r in lp.values()] == [vor[k].status for k in lp]
        for k, r in lp.items():
            if r.status != "infeasible":
                assert abs(r.value - vor[k].value) <= 1e-12 * L, (s, k)
        rel[s] = [r.value / L for r in lp.values()]
    for s, vals in rel.items():
        np.testing.assert_allclose(vals, rel[1.0], rtol=0, atol=1e-12, err_msg=f"scale {s:g}")
