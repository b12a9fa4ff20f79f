"""The certified best switch ε (margins.epsilon): a dense brute-force oracle never beats the
upper bound, the lower value is the ε of a real switch grasp (recomputed), the gap closes."""

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.graph.base import AXES
from icr_regrasp.margins.epsilon import MAX_ROUNDS, certify_switches, check_gap


@pytest.fixture(scope="module")
def star():
    sg = ir.switching_graph("builtin:star-40", 15)
    return sg, certify_switches(sg)


def _line_best(sg, node, axis, cs, ys, norm):
    """The largest ε over grasps of ``node`` on the lines ``coord[axis] = c`` (a grid of ys)."""
    C, Y = np.meshgrid(cs, ys, indexing="ij")
    u, w = (C, Y) if axis == 0 else (Y, C)
    e = ir.epsilon_quality(sg.polygon, sg.half_angle_deg, u, w, norm=norm)
    inside = sg.space_of(node).nodes_at(u, w) == node
    return np.where(inside, e, 0.0).max(1)


def _brute(sg, sw, cs, ys, norm="L1"):
    """The best switch ε of a sampled grid of the switch's lines (no separation)."""
    fa = _line_best(sg, sw.a, AXES.index(sw.axis), cs, ys, norm)
    fb = _line_best(sg, sw.b, AXES.index(sw.axis_b), cs, ys, norm)
    return np.minimum(fa, fb).max()


def test_dense_sampling_never_exceeds_the_upper_bound(star):
    sg, r = star
    L = sg.perimeter
    ys = (np.arange(1500) + 0.5) * (L / 1500)
    for k, sw in enumerate(r["switches"]):
        cs = np.concatenate([np.linspace(lo, hi, 40)[1:-1] for lo, hi in sw.arcs]) % L
        assert _brute(sg, sw, cs, ys) <= r["upper"][k] + 1e-12, (k, sw)


def test_dense_sampling_near_the_best_grasp_never_exceeds_the_upper_bound(star):
    """Around each certified switch grasp (where the supremum is nearly attained) a fine grid."""
    sg, r = star
    L = sg.perimeter
    for k in np.argsort(-r["lower"])[:12]:
        sw = r["switches"][k]
        c, ya, yb = r["grasp"][k]
        cs = (c + np.linspace(-0.5, 0.5, 41)) % L
        ys = np.concatenate([y + np.linspace(-1.0, 1.0, 401) for y in (ya, yb)]) % L
        assert _brute(sg, sw, cs, ys) <= r["upper"][k] + 1e-12


def test_the_lower_value_is_a_real_switch_grasp(star):
    sg, r = star
    P, deg, L = sg.polygon, sg.half_angle_deg, sg.perimeter
    assert (r["lower"] > 0).all()
    for k, sw in enumerate(r["switches"]):
        c, ya, yb = r["grasp"][k]
        assert any(lo - 1e-9 <= c <= hi + 1e-9 or lo - 1e-9 <= c + L <= hi + 1e-9
                   for lo, hi in sw.arcs)
        ga = (c, ya) if sw.axis == "u" else (ya, c)
        gb = (c, yb) if sw.axis_b == "u" else (yb, c)
        assert sg.node_at(*ga) == sw.a and sg.node_at(*gb) == sw.b
        assert ir.is_force_closure(P, *ga, deg) and ir.is_force_closure(P, *gb, deg)
        e = min(ir.epsilon_quality(P, deg, *ga), ir.epsilon_quality(P, deg, *gb))
        assert e == pytest.approx(r["lower"][k], rel=1e-12)


def test_the_gap_closes(star):
    _sg, r = star
    assert r["converged"] and r["rounds"] < MAX_ROUNDS
    assert (r["upper"] >= r["lower"]).all()
    assert (r["upper"] - r["lower"] <= r["gap"]).all()


def test_a_smaller_gap_only_tightens():
    sg = ir.switching_graph("builtin:star-40", 15)
    coarse, fine = certify_switches(sg, gap=1e-2), certify_switches(sg, gap=1e-5)
    assert coarse["converged"] and fine["converged"]
    assert (fine["upper"] - fine["lower"] <= 1e-5).all()
    assert (coarse["upper"] - coarse["lower"] <= 1e-2).all()
    # both bracket the same values
    assert (fine["lower"] <= coarse["upper"] + 1e-12).all()
    assert (coarse["lower"] <= fine["upper"] + 1e-12).all()


def test_linf_norm_brackets_too():
    sg = ir.switching_graph("builtin:rectangle", 10)
    r = certify_switches(sg, norm="Linf")
    assert r["converged"] and (r["upper"] - r["lower"] <= r["gap"]).all()
    L = sg.perimeter
    ys = (np.arange(800) + 0.5) * (L / 800)
    for k, sw in enumerate(r["switches"]):
        cs = np.concatenate([np.linspace(lo, hi, 60)[1:-1] for lo, hi in sw.arcs]) % L
        assert _brute(sg, sw, cs, ys, "Linf") <= r["upper"][k] + 1e-12


def test_a_hand_keeps_the_released_and_the_placed_finger_apart():
    d = 30.0
    sg = ir.switching_graph("builtin:star-40", 15, hand=ir.Hand(min_separation=d))
    r = certify_switches(sg, gap=1e-3)
    L = sg.perimeter
    found = np.isfinite(r["grasp"][:, 0])
    assert found.any()
    y = r["grasp"][found, 1:]
    dist = np.abs(np.remainder(y[:, 0] - y[:, 1] + L / 2, L) - L / 2)
    assert (dist >= d).all()
    assert (r["upper"] >= r["lower"]).all()
    # the upper bound ignores the separation, so it is above the unseparated grid's best too
    ys = (np.arange(600) + 0.5) * (L / 600)
    for k in range(0, len(r["switches"]), 15):
        sw = r["switches"][k]
        cs = np.concatenate([np.linspace(lo, hi, 20)[1:-1] for lo, hi in sw.arcs]) % L
        assert _brute(sg, sw, cs, ys) <= r["upper"][k] + 1e-12
    assert r["converged"] or (r["upper"] - r["lower"]).max() > r["gap"]   # reported honestly


def test_bad_options():
    sg = ir.switching_graph("builtin:rectangle", 10)
    with pytest.raises(ir.InvalidInputError, match="epsilon_gap must be a positive finite number, got -1"):
        certify_switches(sg, gap=-1)
    with pytest.raises(ir.InvalidInputError, match="norm must be one of .*got 'L2'"):
        certify_switches(sg, norm="L2")
    assert check_gap(0.5) == 0.5
