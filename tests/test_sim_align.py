"""The align window (icr_regrasp.experiments.sim_align) against statics: an align slides cleanly
below the squeeze mu_p m g / (2 mu) and drags the object above it."""

import pytest

import icr_regrasp as ir
from icr_regrasp.experiments.sim_align import (
    align_window,
    predicted_limit,
    square_align_plan,
    window_of,
)


@pytest.mark.parametrize("mu_palm", [0.3, 0.8])
def test_the_window_ends_near_the_static_limit(mu_palm):
    mu, mass = 0.36397023426620234, 0.1          # tan 20°; the default 0.1 m square weighs 0.1 kg
    limit = predicted_limit(mu_palm, mu, mass)
    rows = align_window([mu_palm], [0.7 * limit, 1.4 * limit])
    assert [r["outcome"] for r in rows] == ["clean", "drags"], rows
    assert rows[0]["predicted_limit"] == pytest.approx(limit, rel=1e-6)
    assert rows[0]["drift_mm"] < 1.0 < rows[1]["drift_mm"]
    assert window_of(rows, mu_palm) == (rows[0]["squeeze"], rows[0]["squeeze"])


def test_the_plan_slides_both_fingers_along_opposite_sides():
    p = square_align_plan(0.2)
    sq = ir.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])
    assert ir.check_plan(sq, 20, p).ok
    assert p.steps[0]["path"] == [[1.4, 3.6], [1.6, 3.4]]


@pytest.mark.parametrize("kw, message", [
    ({"mu_palms": [-0.1], "squeezes": [0.1]}, r"mu_palms must be finite numbers >= 0, got \[-0.1\]"),
    ({"mu_palms": [0.5], "squeezes": [0.0]}, r"squeezes must be finite positive numbers, got \[0.0\]"),
    ({"mu_palms": [0.5], "squeezes": [0.1], "slide": 0.9}, r"slide must be in \(0, 0.8\)"),
])
def test_bad_inputs_are_refused(kw, message):
    with pytest.raises(ir.InvalidInputError, match=message):
        align_window(**kw)
