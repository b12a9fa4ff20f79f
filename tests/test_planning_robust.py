"""The widest-path search with lazy exact margins ends, whatever the margins are."""

import math

import pytest

import icr_regrasp as ir
from icr_regrasp.margins import SwitchResult
from icr_regrasp.margins.result import infeasible
from icr_regrasp.planning.robust import margin_memo


@pytest.fixture(scope="module")
def query():
    sg = ir.switching_graph("builtin:star-40", 15)
    return sg, ir.example_query(sg)


def _zero(sw):
    return infeasible(sw.a, sw.b, sw.axis, {"method": "lp"})


def _negative(sw):
    return SwitchResult(sw.a, sw.b, sw.axis, -1.0, 0.0, (0.0, 0.0), (0.0, 0.0), "optimal",
                        {"method": "lp"})


def _nan(sw):
    return SwitchResult(sw.a, sw.b, sw.axis, math.nan, 0.0, (0.0, 0.0), (0.0, 0.0), "optimal",
                        {"method": "lp"})


@pytest.mark.parametrize("bad", [_zero, _negative, _nan])
def test_a_robust_query_whose_margins_are_all_zero_ends_with_a_clear_error(query, bad):
    sg, (s, g) = query
    sg.clear_cache()
    mem = margin_memo(sg, "lp", "CLARABEL", {})
    for sw in sg.switches():
        mem[sw.key] = bad(sw)
    with pytest.raises(ir.NoRegraspSequence, match="every switch that joins .* has margin zero"):
        ir.plan_regrasp(sg, s, g, objective="robust")
    assert ir.plan_regrasp(sg, s, g).num_switches >= 2          # fewest still plans
    sg.clear_cache()


def test_a_solver_stopped_after_one_iteration_never_hangs_the_query(query):
    pytest.importorskip("scs")
    sg, (s, g) = query
    sg.clear_cache()
    try:
        plan = ir.plan_regrasp(sg, s, g, objective="robust", solver="SCS", max_iters=1)
    except ir.NoRegraspSequence as err:
        assert "margin zero" in str(err)
    else:
        assert plan.robustness is None or plan.robustness >= 0
    sg.clear_cache()


def test_a_hand_graphs_robust_query_with_zero_margins_ends_too():
    sg = ir.switching_graph("builtin:star-40", 15, hand=ir.Hand({1: [(0.0, 400.0)]},
                                                                min_separation=2.0))
    s, g = ir.example_query(sg)
    mem = margin_memo(sg, "lp", "CLARABEL", {})
    for sw in sg.switches():
        mem[sw.key] = _zero(sw)
    with pytest.raises(ir.NoRegraspSequence, match="margin zero"):
        ir.plan_regrasp(sg, s, g, objective="robust")
