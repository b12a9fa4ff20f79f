"""Tests of the optimal switch (block LPs): certificates, brute force, erosion, known answers."""

import math
import warnings

import numpy as np
import oracle
import pytest

import icr_regrasp as ir
from icr_regrasp.margins import backends

# A "T": bottom edge y = 0 (x in [0, 4]); left shoulder y = 1 over x in [0, 1]; a tower of
# height 3 over x in [1, 3]; right shoulder y = 1 over x in [3, 4].
T_SHAPE = [[0, 0], [4, 0], [4, 1], [3, 1], [3, 3], [1, 3], [1, 1], [0, 1]]
# a rectilinear shape (two steps)
RECTI = [[0, 0], [0, 2], [1, 2], [1, 4], [2, 4], [2, 3], [4, 3], [4, 2], [3, 2], [3, 1], [1, 1],
         [1, 0]]


@pytest.fixture(scope="module")
def tee():
    return ir.switching_graph(ir.Polygon(T_SHAPE, name="tee"), 10)


@pytest.fixture(scope="module")
def star40():
    return ir.switching_graph("builtin:star-40", 15)


@pytest.fixture(scope="module")
def star40_margins(star40):
    return ir.switch_margins(star40)


@pytest.fixture(scope="module")
def blob60():
    return ir.switching_graph("builtin:blob-60", 20)


def _tee_nodes(sg):
    cum = sg.polygon.cumulative
    a = sg.node_at(0.5, cum[6] + 0.5)       # bottom x shoulder-left: band |x - x'| < tan α
    b = sg.node_at(2.0, cum[4] + 1.0)       # bottom x tower top: band |x - x'| < 3 tan α
    return a, b


def test_known_answer_tee(tee):
    # Hand-solved: with the first finger at x = c on the bottom and r the arc length along
    # the left shoulder (x' = 1 - r), node a is {|c + r - 1| < δ, 0 <= r <= 1}, δ = tan α,
    # whose largest square has half-side δ/2 (a 45° band of L∞ width δ).  Along the tower
    # top (x' = 3 - r_b, r_b in [0, 2]) node b at c < 1 allows t <= (3δ - 1 + c)/3 (the
    # square pushed against r_b = 2), which reaches δ/2 at c = 1 - 1.5 δ.  Node a keeps δ/2
    # while r = 1 - c >= δ/2.  So t* = tan(α)/2, attained for c in [1 - 1.5 δ, 1 - δ/2].
    a, b = _tee_nodes(tee)
    assert tee.graph.has_edge(a, b)
    d = math.tan(math.radians(10))
    res = ir.optimal_switch(tee, a, b, axis="u")
    tol = 1e-9 * tee.perimeter
    assert res.status == "optimal"
    assert res.value == pytest.approx(d / 2, abs=tol)
    assert 1 - 1.5 * d - tol <= res.kept <= 1 - d / 2 + tol
    assert res.center_a[0] == res.center_b[0] == res.kept
    assert tee.node_at(*res.center_a) == a and tee.node_at(*res.center_b) == b
    # the other direction of the same edge gives the same margin
    assert ir.optimal_switch(tee, b, a).value == pytest.approx(d / 2, abs=tol)


def test_squares_format(tee):
    a, b = _tee_nodes(tee)
    res = ir.optimal_switch(tee, a, b)
    (c1, xa, t1), (c2, xb, t2) = res.squares()
    assert c1 == c2 == res.kept and t1 == t2 == res.value
    assert (xa, xb) == (res.center_a[1], res.center_b[1])


def _certify(sg, key, res):
    a, b, axis = key
    L = sg.perimeter
    tol = 1e-9 * L
    assert res.status == "optimal"
    t = res.value
    assert t > 0
    k = 0 if axis == "u" else 1
    assert res.center_a[k] == res.center_b[k] == res.kept
    arcs = sg.graph.edges[a, b][f"{axis}_overlap"]
    assert any(s - tol <= res.kept <= e + tol or s - tol <= res.kept + L <= e + tol
               for s, e in arcs)
    assert sg.node_at(*res.center_a) == a and sg.node_at(*res.center_b) == b
    sizes = ir.icr_size(sg, [res.center_a[0], res.center_b[0]], [res.center_a[1], res.center_b[1]])
    assert sizes.min() >= t - tol
    # dense direct force-closure check of both squares, shrunk by 1e-9 L
    h = t - 1e-9 * L
    g = np.linspace(-h, h, 41)
    U, W = np.meshgrid(g, g, indexing="ij")
    verts = sg.polygon.vertices
    for cu, cw in (res.center_a, res.center_b):
        assert oracle.force_closure(verts, cu + U, cw + W, sg.half_angle_deg).all()


# ------------------------------------------------------------- the margin contract
@pytest.mark.parametrize("method,solver", [("lp", "CLARABEL"), ("lp", "LINPROG"),
                                           ("voronoi", None)])
def test_margin_contract(small_shapes, method, solver):
    """Every method keeps one contract: same keys, same values (1e-9 L), certified squares
    in the right nodes on the shared coordinate, 'infeasible' only with nan, stats named."""
    sg = ir.switching_graph(small_shapes["gear-48"], 20)
    ref = ir.switch_margins(sg)
    opts = {} if solver is None else {"solver": solver}
    res = ir.switch_margins(sg, method=method, **opts)
    assert set(res) == set(ref)
    L = sg.perimeter
    for key, r in res.items():
        assert isinstance(r, ir.SwitchResult) and (r.a, r.b, r.axis) == key
        assert r.stats["method"] == method and "seconds" in r.stats and "num_lps" in r.stats
        assert r.status in ("optimal", "optimal_inaccurate", "infeasible")
        if r.status == "infeasible":
            assert math.isnan(r.value) and ref[key].status == "infeasible"
            continue
        assert r.value == pytest.approx(ref[key].value, abs=1e-9 * L)
        _certify(sg, key, r)
        one = ir.optimal_switch(sg, key[0], key[1], axis=key[2], method=method, **opts)
        assert one.value == pytest.approx(r.value, abs=1e-9 * L)


def test_all_edges_certified_star40(star40, star40_margins):
    assert len(star40_margins) == sum(len(d["axes"]) for _, _, d in star40.graph.edges(data=True))
    for key, res in star40_margins.items():
        _certify(star40, key, res)
        assert res.stats["method"] == "lp" and res.stats["num_lps"] >= 1


@pytest.mark.parametrize("name,angle", [("lshape", 20), ("cshape", 25), ("gear-48", 15)])
def test_sampled_edges_certified(small_shapes, name, angle):
    sg = ir.switching_graph(small_shapes[name], angle)
    keys = [(a, b, ax) for a, b, d in sg.graph.edges(data=True) for ax in d["axes"]][:12]
    if not keys:
        pytest.skip("no switching edge")
    res = ir.switch_margins(sg, edges=keys)
    for key in keys:
        _certify(sg, key, res[key])


def _brute(sg, a, b, axis, m_c=48, m_w=4000):
    """max over sampled c of min(max_w size_a, max_w size_b) by the exact size formula."""
    L = sg.perimeter
    best = 0.0
    for s, e in sg.graph.edges[a, b][f"{axis}_overlap"]:
        cs = np.linspace(s, e, m_c + 2)[1:-1]
        ws = (np.arange(m_w) + 0.5) * L / m_w
        C, W = np.meshgrid(cs, ws, indexing="ij")
        U, V = (C, W) if axis == "u" else (W, C)
        size = ir.icr_size(sg, U, V)
        nodes = sg.nodes_at(U, V)
        fa = np.where(nodes == a, size, 0).max(1)
        fb = np.where(nodes == b, size, 0).max(1)
        best = max(best, float(np.minimum(fa, fb).max()))
    return best


@pytest.mark.parametrize("which", [0, 7, 19, 33])
def test_optimal_against_brute_force(star40, star40_margins, which):
    keys = sorted(star40_margins)
    key = keys[which % len(keys)]
    res = star40_margins[key]
    sample = _brute(star40, *key)
    tol = 1e-9 * star40.perimeter
    assert res.value >= sample - tol                       # never below a feasible sample
    assert res.value <= sample * 1.05 + 0.01                # and close to the best sample


def test_brute_force_blob(blob60):
    keys = [(a, b, ax) for a, b, d in blob60.graph.edges(data=True) for ax in d["axes"]][:4]
    res = ir.switch_margins(blob60, edges=keys)
    for key in keys:
        sample = _brute(blob60, *key, m_c=32, m_w=3000)
        assert res[key].value >= sample - 1e-9 * blob60.perimeter
        assert res[key].value <= sample * 1.05 + 0.02


# ------------------------------------------------------------- erosion and bisection
@pytest.mark.parametrize("shape,angle,count", [("star-40", 15, 3), ("gear-48", 20, 3)])
def test_erosion_bisection(shape, angle, count):
    # DESIGN.md's cross-check 2 (shapely erosion of both nodes by the L∞ square,
    # bisection on t), from the formulations workbench; it shares no code with the LPs
    from formulations.erosion import erosion_switch

    sg = ir.switching_graph(f"builtin:{shape}", angle)
    L = sg.perimeter
    keys = [(a, b, ax) for a, b, d in sg.graph.edges(data=True) for ax in d["axes"]
            if not (sg.nodes.wraps[a] or sg.nodes.wraps[b])][::7][:count]
    res = ir.switch_margins(sg, edges=keys)
    for a, b, ax in keys:
        ero = erosion_switch(sg, a, b, ax, rel=1e-6)
        assert ero.status == "optimal"
        assert res[(a, b, ax)].value == pytest.approx(ero.value, abs=3e-6 * L)


# ------------------------------------------------------------- solvers and errors
@pytest.mark.parametrize("solver", ["HIGHS", "ECOS"])
def test_other_solvers_agree(tee, solver):
    a, b = _tee_nodes(tee)
    ref = ir.optimal_switch(tee, a, b)
    res = ir.optimal_switch(tee, a, b, solver=solver)
    assert res.stats["solver"] == solver
    assert res.value == pytest.approx(ref.value, abs=1e-8 * tee.perimeter)


def test_scs_is_certified(tee):
    a, b = _tee_nodes(tee)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = ir.optimal_switch(tee, a, b, solver="SCS", eps_abs=1e-9, eps_rel=1e-9)
    assert res.value == res.stats["certified"]
    assert res.value == pytest.approx(math.tan(math.radians(10)) / 2, abs=1e-6)


class _OvershootingStack(backends.LinprogStack):
    """A fake back-end: scipy's answers with every t a little too large, flagged inaccurate."""

    def _solve_chunk(self, probs):
        out = super()._solve_chunk(probs)
        self.chunk_status = "optimal_inaccurate"
        return [z + np.r_[np.zeros(len(z) - 1), 1e-3 / self.scale] for z in out]   # object units


class _SilentStack(backends.LinprogStack):
    """A fake back-end: every t off by ``SHIFT`` (no duals), and still reported optimal."""

    SHIFT = -1e-3

    def _solve_chunk(self, probs):
        out = super()._solve_chunk(probs)
        self.chunk_duals = None
        return [z + np.r_[np.zeros(len(z) - 1), self.SHIFT / self.scale] for z in out]   # object units


class _SilentOver(_SilentStack):
    SHIFT = 1e-3


backends.register_backend("FAKE_OVERSHOOT", _OvershootingStack)
backends.register_backend("FAKE_UNDER", _SilentStack)
backends.register_backend("FAKE_OVER", _SilentOver)


def test_inaccurate_warns_and_is_verified(tee):
    a, b = _tee_nodes(tee)
    with pytest.warns(RuntimeWarning, match="FAKE_OVERSHOOT: 1 result.* flagged inaccurate"):
        res = ir.optimal_switch(tee, a, b, solver="FAKE_OVERSHOOT")
    assert res.status == "optimal_inaccurate"
    assert res.value == res.stats["certified"]
    # the polished vertex certifies the exact answer even though the solver's t was off
    assert res.value == pytest.approx(math.tan(math.radians(10)) / 2, abs=1e-12)


@pytest.mark.parametrize("solver,sign", [("FAKE_UNDER", -1), ("FAKE_OVER", 1)])
def test_certified_both_ways(tee, solver, sign, monkeypatch):
    # a solver that says "optimal" while its t is below (or above) the exact size of its own
    # squares is caught in either direction: status, a warning naming it, the certified value
    from icr_regrasp.margins import polish

    monkeypatch.setattr(polish, "polish_vertices", lambda *args: None)  # (the polish would repair it)
    a, b = _tee_nodes(tee)
    with pytest.warns(RuntimeWarning, match=f"LP solver {solver}: 1 result.*differs"):
        res = ir.optimal_switch(tee, a, b, axis="u", solver=solver)
    assert res.status == "optimal_inaccurate"
    assert sign * (res.stats["claimed"] - res.stats["certified"]) > 0.5e-3
    assert res.value == res.stats["certified"]
    sizes = ir.icr_size(tee, [res.center_a[0], res.center_b[0]], [res.center_a[1], res.center_b[1]])
    assert res.value == min(sizes)


@pytest.mark.parametrize("solver", ["FAKE_UNDER", "FAKE_OVER"])
def test_polish_repairs_a_shifted_vertex(tee, solver):
    # without duals the rows within active_rel·L of the point are made equalities; the
    # polished vertex is kept only because its squares certify it
    a, b = _tee_nodes(tee)
    if solver == "FAKE_UNDER":        # below every row: no row is active, nothing to polish
        with pytest.warns(RuntimeWarning, match="differs"):
            res = ir.optimal_switch(tee, a, b, axis="u", solver=solver)
    else:
        res = ir.optimal_switch(tee, a, b, axis="u", solver=solver)
        assert res.status == "optimal" and res.stats["polished"]
        assert res.value == pytest.approx(math.tan(math.radians(10)) / 2, abs=1e-12)
    assert res.value == res.stats["certified"]


def test_optimal_means_certified(star40, star40_margins):
    # "optimal" only when the method's own value and its squares' exact size agree to
    # certify_rel * L; the value reported is that exact size
    tol = star40.grasps.tolerance.certify_rel * star40.perimeter
    for res in star40_margins.values():
        assert res.status == "optimal"
        assert abs(res.stats["claimed"] - res.stats["certified"]) <= tol
        assert res.value == res.stats["certified"]


def test_certified_sizes_outside_node(star40):
    from icr_regrasp.margins.result import certified_sizes

    a, b = next(iter(star40.graph.edges()))
    out = certified_sizes(star40, [a, a], [b, b], [[0.0, 0.0], [np.nan, 1.0]], [[1.0, 1.0]] * 2)
    assert out.tolist() == [0.0, 0.0]


def test_dual_bounds_hold_for_inexact_duals():
    # max t s.t. t <= 1, x + t <= 3 on the box |x| <= 5, |t| <= 1: any y >= 0 bounds t* = 1
    G = np.array([[0.0, 1.0], [1.0, 1.0]])
    h = np.array([1.0, 3.0])
    box = (np.array([-5.0, -1.0]), np.array([5.0, 1.0]))
    ys = [np.array([1.0, 0.0]), np.array([0.9, 0.05]), np.array([0.0, 1.0]), np.array([-1.0, 2.0])]
    U = backends.dual_bounds([(G, h)] * len(ys), ys, [box] * len(ys))
    assert U[0] == 1.0 and np.all(U >= 1.0)


def test_every_lp_has_its_dual_bound(star40, star40_margins):
    # "optimal" results: the dual bound over every pair LP is within certify_rel·L of the value
    tol = star40.grasps.tolerance.certify_rel * star40.perimeter
    for res in star40_margins.values():
        assert res.value <= res.stats["upper"] + 1e-15 * star40.perimeter
        assert res.stats["upper"] - res.value <= tol


def test_polish_never_lowers_the_issue_example():
    # a rectilinear shape with collinear vertices: the optimum of this switch is 0.5 exactly
    # (a polish over rows that are not truly active used to lower it to 0.49999999822)
    P = np.roll(np.array(RECTI, float), -5, axis=0)
    sg = ir.switching_graph(ir.Polygon(P), 35)
    for solver in ("CLARABEL", "HIGHS", "LINPROG", "ECOS"):
        res = ir.switch_margins(sg, solver=solver, edges=[(7, 13, "w")])[(7, 13, "w")]
        assert res.status == "optimal"
        assert abs(res.value - 0.5) <= 1e-11 * sg.perimeter, solver


def test_internal_errors_for_impossible_cells():
    from icr_regrasp.margins import blocks, enumeration

    with pytest.raises(ir.InternalError, match="all 5 rows"):
        enumeration.circular_runs(np.arange(5), 5)
    assert enumeration.circular_runs(np.array([0, 1, 3, 4]), 5) == [(3, 6)]

    class TwoPieces:
        n, L = 4, 4.0

        def pieces_at(self, node, cols, rows):
            return np.zeros(len(cols), np.int64), np.full(len(cols), 2)

    with pytest.raises(ir.InternalError, match="holds 2 pieces"):
        blocks.block_rows(TwoPieces(), [(0, 0, 0, 1, 1)])


def test_solver_error_names_solver(tee):
    a, b = _tee_nodes(tee)
    with pytest.raises(ir.SolverError, match="NOSUCHSOLVER"):
        ir.optimal_switch(tee, a, b, solver="NOSUCHSOLVER")
    with pytest.raises(ir.SolverError, match="CLARABEL"):
        ir.optimal_switch(tee, a, b, no_such_option=3)


def test_bad_edges(tee):
    a, b = _tee_nodes(tee)
    with pytest.raises(ir.InvalidInputError, match="not a switching edge"):
        ir.optimal_switch(tee, a, a)
    with pytest.raises(ir.InvalidInputError, match="axis"):
        ir.optimal_switch(tee, a, b, axis="x")
    with pytest.raises(ir.InvalidInputError, match="method"):
        ir.optimal_switch(tee, a, b, method="simplex")
    res = ir.optimal_switch(tee, a, b, axis="w")       # this edge overlaps only along u
    assert res.status == "infeasible" and math.isnan(res.value)


def test_margins_subset_matches_full(star40, star40_margins):
    keys = sorted(star40_margins)[:3]
    sub = ir.switch_margins(star40, edges=keys)
    for k in keys:
        assert sub[k].value == pytest.approx(star40_margins[k].value, abs=1e-9 * star40.perimeter)
    pairs = ir.switch_margins(star40, edges=[keys[0][:2]])
    assert set(pairs) == {(keys[0][0], keys[0][1], ax)
                          for ax in star40.graph.edges[keys[0][:2]]["axes"]}


def test_cli_margins(tmp_path, capsys):
    from icr_regrasp.cli import main

    out = tmp_path / "m.csv"
    assert main(["margins", "builtin:star-40", "--half-angle", "15", "--csv", str(out)]) == 0
    text = capsys.readouterr().out
    assert "switches" in text and "LPs" in text
    rows = out.read_text().splitlines()
    assert rows[0].split(",")[:4] == ["a", "b", "axis", "t"]
    assert len(rows) == 61
    assert main(["margins", "builtin:star-40", "--solver", "NOSUCHSOLVER"]) == 2
    assert "NOSUCHSOLVER" in capsys.readouterr().err
