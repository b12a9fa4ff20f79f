"""One storyboard and one animation, with and without a hand."""

import pytest

import icr_regrasp as ir
from icr_regrasp.testing import planar_hand

pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def hand_plan():
    P = ir.load_shape("builtin:star-40")
    sg = ir.switching_graph(P, 15, hand=planar_hand(P, 0.01, resolution=128))
    return P, ir.plan_regrasp(sg, *ir.example_query(sg, min_switches=1))


def _gids(fig):
    return {ln.get_gid() for ax in fig.axes for ln in ax.lines}


def test_a_hand_plans_storyboard_draws_the_hand(hand_plan):
    P, plan = hand_plan
    fig = ir.plot_storyboard(P, plan)
    assert {"base 1", "base 2", "base 3"} <= _gids(fig)
    assert any(g and g.startswith("links") for g in _gids(fig))


def test_a_free_plans_storyboard_draws_no_hand_unless_given_one(hand_plan):
    P, _ = hand_plan
    sg = ir.switching_graph(P, 15)
    plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    assert not any(g and g.startswith(("base", "reach")) for g in _gids(ir.plot_storyboard(P, plan)))
    h = ir.Hand({1: [(0.0, 300.0)]})
    assert "reach 1" in _gids(ir.plot_storyboard(P, plan, hand=h))
    with pytest.raises(ir.InvalidInputError, match="hand must be a Hand, got str"):
        ir.plot_storyboard(P, plan, hand="planar")


def test_a_hand_plans_animation_draws_the_hand(hand_plan, tmp_path):
    P, plan = hand_plan
    fig = ir.animate_plan(P, plan, tmp_path / "a.gif", frames_per_step=2, dpi=30)
    assert (tmp_path / "a.gif").stat().st_size > 0
    assert {"base 1", "links 1"} <= {ln.get_gid() for ln in fig.axes[0].lines}


def test_every_folded_panel_draws_the_links_of_its_own_fingers():
    """Issue 25, item 2: each panel's links are the fingers its last step ends in, each chain
    ending on that finger's contact (panels used to index states without the folding)."""
    import numpy as np

    from icr_regrasp.viz.plans import storyboard_figure

    P = ir.load_shape("builtin:star-128")
    hand = planar_hand(P)
    sg = ir.switching_graph(P, 20, hand=hand)
    plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    _, ends = storyboard_figure(P, plan.to_dict())
    fig = ir.plot_storyboard(P, plan)
    panels = [ax for ax in fig.axes if ax.has_data()]
    assert len(panels) == len(ends) < len(plan.steps)          # some steps are folded
    for ax, contacts in zip(panels, ends):
        links = {ln.get_gid(): ln for ln in ax.lines if (ln.get_gid() or "").startswith("links")}
        assert set(links) == {f"links {f}" for f in contacts}, (ax.get_title(), contacts)
        for f, x in contacts.items():
            tip = links[f"links {f}"].get_xydata()[-1]
            assert np.allclose(tip, P.point_at(x), atol=1e-6 * P.perimeter), (ax.get_title(), f)


def test_hand_pictures_have_a_legend_separate_rails_and_mark_u0():
    """Issue 25, item 16: plot_hand has a legend; the reach arcs are opaque rails outside the
    boundary, each finger at its own distance (no translucent bands mixing colours); the
    storyboard marks u = 0."""
    import numpy as np
    import shapely

    P = ir.load_shape("builtin:star-128")
    hand = planar_hand(P)
    from icr_regrasp.viz import plot_hand

    fig = plot_hand(P, hand)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert {"reach of finger 1", "reach of finger 2", "finger base"} <= set(labels)
    outline = shapely.Polygon(P.vertices).exterior
    dist = {}
    for ln in fig.axes[0].lines:
        gid = ln.get_gid() or ""
        if gid.startswith("reach"):
            assert ln.get_alpha() is None
            d = [outline.distance(shapely.Point(p)) for p in ln.get_xydata()]
            dist.setdefault(int(gid[-1]), []).append(np.median(d))
    assert sorted(dist) == [1, 2, 3]
    med = {f: np.median(v) for f, v in dist.items()}
    assert med[1] < med[2] < med[3] and med[1] > 0.01 * P.diameter
    sg = ir.switching_graph(P, 20, hand=hand)
    story = ir.plot_storyboard(P, ir.plan_regrasp(sg, *ir.example_query(sg)))
    assert all("v0" in {ln.get_gid() for ln in ax.lines} for ax in story.axes if ax.has_data())
