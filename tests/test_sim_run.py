"""Known answers from mechanics for the MuJoCo runs (icr_regrasp.sim.run), not the simulator
checked against itself."""

import math

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.sim import SimConfig, simulate_plan
from icr_regrasp.sim.scene import GRAVITY

SQUARE = ir.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])     # 0.1 m, 0.1 kg with the defaults
MU = math.tan(math.radians(20.0))


def hold_plan(u, w):
    """A plan with no step: the start grasp (fingers 1, 2 at u, w) is held, then released."""
    return ir.Plan(4.0, 20.0, "fewest", {"1": u, "2": w}, {"u": u, "w": w}, None, [])


def align_plan(du):
    """Fingers 1 (right edge) and 2 (left edge) both slide up by ``du`` (shape units)."""
    return ir.Plan(4.0, 20.0, "fewest", {"1": 1.5, "2": 3.5}, {"u": 1.5 + du, "w": 3.5 - du}, None,
                   [{"kind": "align", "fingers": [1, 2], "path": [[1.5, 3.5], [1.5 + du, 3.5 - du]]}])


@pytest.mark.parametrize("factor, held", [(1.2, True), (0.8, False)])
def test_vertical_square_holds_iff_two_mu_n_reaches_m_g(factor, held):
    # horizontal squeeze across the square, gravity along -y: friction 2 mu N must carry m g
    threshold = 0.1 * GRAVITY / (2 * MU)
    r = simulate_plan(SQUARE, hold_plan(1.5, 3.5), support="vertical", squeeze=factor * threshold,
                      config=SimConfig(disturb=False))
    assert r.held is held, r.summary()
    if held:
        assert max(s["moved_mm"] for s in r.steps[1:]) < 0.5
    else:
        assert "fewer than two contacts" in r.reason or "moved" in r.reason


def test_grasp_outside_the_cones_slips_where_force_closure_holds():
    # the line of action of (y=0.8 right, y=0.2 left) is 31 deg from the normals, beyond 20 deg
    kw = dict(support="palm", squeeze=1.0, config=SimConfig(mu_palm=0.05), seed=0)
    fc = simulate_plan(SQUARE, hold_plan(1.5, 3.5), **kw)
    out = simulate_plan(SQUARE, hold_plan(1.8, 3.8), **kw)
    assert ir.is_force_closure(SQUARE, 1.5, 3.5, 20.0) and not ir.is_force_closure(SQUARE, 1.8, 3.8, 20.0)
    assert out.steps[0]["slip_mm"] > 1.0 and out.steps[0]["turned_deg"] > 1.0
    assert out.disturbances[0]["withstood"] <= 0.05        # not even the first, smallest pulse
    assert fc.steps[0]["slip_mm"] < 0.1
    assert fc.disturbances[0]["withstood"] >= 0.3


@pytest.mark.parametrize("squeeze, drags", [(0.3, False), (1.5, True)])
def test_palm_align_drifts_only_above_the_palm_friction(squeeze, drags):
    # mu_p m g = 0.49 N; 2 mu N = 0.22 N (below) or 1.09 N (well above)
    r = simulate_plan(SQUARE, align_plan(0.3), support="palm", squeeze=squeeze,
                      config=SimConfig(mu_palm=0.5, disturb=False))
    drift = r.steps[1]["moved_mm"]
    assert r.steps[1]["kind"] == "align"
    if drags:
        assert drift > 10.0, r.summary()             # carried along most of the 30 mm slide
    else:
        assert drift < 1.0, r.summary()


@pytest.fixture(scope="module")
def star_plan():
    sg = ir.switching_graph("builtin:star-40", 20)
    plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    assert ir.check_plan(ir.load_shape("builtin:star-40"), 20, plan).ok
    return plan


def test_a_checked_star_plan_is_held(star_plan):
    r = simulate_plan("builtin:star-40", star_plan, support="palm")
    assert r.held, r.summary()
    assert len(r.disturbances) == 1 + star_plan.num_switches
    assert r.withstood > 0


def test_same_inputs_and_seed_give_identical_results():
    kw = dict(support="palm", squeeze=1.0, noise=3e-3, config=SimConfig(disturb=True))
    a = simulate_plan(SQUARE, align_plan(0.1), seed=7, **kw)
    b = simulate_plan(SQUARE, align_plan(0.1), seed=7, **kw)
    c = simulate_plan(SQUARE, align_plan(0.1), seed=8, **kw)
    for key in a.states:
        np.testing.assert_array_equal(a.states[key], b.states[key])
    assert a.step_rows() == b.step_rows() and a.disturbances == b.disturbances
    assert a.trajectory.offsets != c.trajectory.offsets


def test_bad_inputs_are_refused():
    other = ir.Plan(5.0, 20.0, "fewest", {"1": 1.5, "2": 3.5}, {"u": 1.5, "w": 3.5}, None, [])
    with pytest.raises(ir.InvalidInputError, match="made for a shape of perimeter 5"):
        simulate_plan(SQUARE, other)
    with pytest.raises(ir.InvalidInputError, match="squeeze must be a finite positive number"):
        simulate_plan(SQUARE, hold_plan(1.5, 3.5), squeeze=-1.0)
    with pytest.raises(ir.InvalidInputError, match="noise must be"):
        simulate_plan(SQUARE, hold_plan(1.5, 3.5), noise=float("nan"))
    with pytest.raises(ir.InvalidInputError, match="an arcs hand"):
        simulate_plan(SQUARE, hold_plan(1.5, 3.5), hand=ir.Hand({1: [(0.0, 2.0)]}))
    with pytest.raises(ir.InvalidInputError, match="support must be one of"):
        simulate_plan(SQUARE, hold_plan(1.5, 3.5), support="wall")


def test_the_config_gives_the_numbers_of_the_keyword_options_it_replaced():
    # recorded with the keyword options before SimConfig grouped them (same machine, same seed):
    # support="palm", squeeze=1.0, noise=3e-3, seed=7, mu_palm=0.4, speed=0.03
    plan = align_plan(0.1)
    r = simulate_plan(SQUARE, plan, support="palm", squeeze=1.0, noise=3e-3, seed=7,
                      config=SimConfig(mu_palm=0.4, speed=0.03))
    assert r.states["pose"][-1].tolist() == pytest.approx(
        [-0.005861141653452904, 0.171479096562031, 0.05952907639749571], rel=1e-9, abs=1e-12)
    assert float(r.states["force"].sum()) == pytest.approx(320.68775807836323, rel=1e-9)
    assert [p["withstood"] for p in r.disturbances] == pytest.approx([0.8542968750000001])
