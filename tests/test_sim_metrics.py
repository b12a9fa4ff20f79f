"""Metrics and verdict (icr_regrasp.sim.metrics): thresholds, rows, CSV."""

import math

import pytest

import icr_regrasp as ir
from icr_regrasp.sim import SimConfig, Thresholds, simulate_plan
from icr_regrasp.sim.metrics import STEP_FIELDS

SQUARE = ir.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])
PLAN = ir.Plan(4.0, 20.0, "fewest", {"1": 1.5, "2": 3.5}, {"u": 1.5, "w": 3.5}, None, [])


def test_rows_and_csv_have_the_documented_fields():
    r = simulate_plan(SQUARE, PLAN, support="palm", squeeze=0.5, config=SimConfig(disturb=False))
    assert [s["kind"] for s in r.steps] == ["start", "hold"]
    assert list(r.step_rows()[0]) == list(STEP_FIELDS)
    head = r.to_csv().splitlines()[0]
    assert head == ",".join(STEP_FIELDS)
    assert r.steps[1]["min_force"] == pytest.approx(0.5, rel=0.1)    # the squeeze is what presses
    assert r.steps[1]["lost_s"] == 0 and r.steps[1]["penetration_mm"] < 0.5
    assert "palm" in r.summary() and "closed loop" in r.summary()
    assert r.to_dict()["verdict"] == "held"


def test_the_verdict_follows_its_thresholds():
    weak = 0.5 * 0.1 * 9.81 / (2 * math.tan(math.radians(20)))
    r = simulate_plan(SQUARE, PLAN, support="vertical", squeeze=weak, config=SimConfig(disturb=False))
    assert r.verdict == "dropped" and r.reason.startswith("in the final hold")
    lax = Thresholds(lost=10.0, moved=100.0, turned=180.0)
    r2 = simulate_plan(SQUARE, PLAN, support="vertical", squeeze=weak,
                       config=SimConfig(disturb=False, thresholds=lax))
    assert r2.verdict == "held"


def test_open_loop_is_reported():
    r = simulate_plan(SQUARE, PLAN, support="palm", squeeze=0.5,
                      config=SimConfig(disturb=False, closed_loop=False))
    assert r.options["closed_loop"] is False and "open loop" in r.summary()
