"""Sweep plots: figures, log-log axes, the fitted exponent in the legend."""

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.viz import sweeps as sp


def _rows():
    rows = []
    for fam, c in (("star", 1.0), ("gear", 2.0)):
        for n in (16, 32, 64, 128):
            for a in (10.0, 20.0):
                rows.append({"shape": f"{fam}-{n}", "n": n, "half_angle_deg": a,
                             "num_nodes": int(c * n), "num_edges": int(c * n * a / 10),
                             "num_components": 1, "time_nodes": 1e-5 * n ** 1.5 * (a / 10),
                             "time_edges": 3e-6 * n ** 1.2, "status": "ok"})
    rows.append({"shape": "broken", "status": "failed", "half_angle_deg": 10.0, "n": None})
    return rows


def test_fit_exponent_recovers_a_power_law():
    n = np.array([10, 20, 40, 80, 160], dtype=float)
    noise = np.exp(np.array([0.01, -0.02, 0.015, -0.01, 0.0]))
    k, c = sp.fit_exponent(n, 2e-4 * n ** 1.7 * noise)
    assert k == pytest.approx(1.7, abs=0.02) and c == pytest.approx(2e-4, rel=0.1)
    # the slope by hand from three points on a line is the fit's
    assert sp.fit_exponent([3, 12, 48], [5, 80, 1280])[0] == pytest.approx(np.log(16) / np.log(4))
    with pytest.raises(ir.InvalidInputError, match="at least 3 distinct n with time > 0, got 1"):
        sp.fit_exponent([8, 8, 8], [1, 2, 3])
    # issue 25, item 16: two sizes are refused (a line always passes through two points)
    with pytest.raises(ir.InvalidInputError, match="at least 3 distinct n with time > 0, got 2"):
        sp.fit_exponent([3, 12], [5, 80])
    with pytest.raises(ir.InvalidInputError, match="got 2"):
        sp.fit_exponent([8, 16, 32], [1, 2, 0])


def test_time_vs_n_flags_two_sizes():
    rows = [{"shape": f"s-{n}", "n": n, "half_angle_deg": 15.0, "time_nodes": 1e-4 * n ** 2,
             "time_edges": 1e-5 * n, "status": "ok"} for n in (16, 32)]
    fig = sp.plot_time_vs_n(rows)
    assert [ax.get_legend_handles_labels()[1] for ax in fig.axes] == \
        [["15°: no fit (fewer than 3 sizes)"]] * 2


def test_counts_vs_angle_draws_one_line_per_shape():
    fig = sp.plot_counts_vs_angle(_rows())
    assert [ax.get_ylabel() for ax in fig.axes] == ["#node", "#edge", "#CC"]
    ax = fig.axes[1]
    assert len(ax.get_lines()) == 8  # failed row left out
    line = {ln.get_label(): ln for ln in ax.get_lines()}["gear-32"]
    assert line.get_xdata().tolist() == [10.0, 20.0] and line.get_ydata().tolist() == [64, 128]


def test_counts_vs_n_groups_by_family_and_angle():
    fig = sp.plot_counts_vs_n(_rows())
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert labels == ["gear, 10°", "gear, 20°", "star, 10°", "star, 20°"]
    assert fig.axes[0].get_xscale() == "log"
    line = fig.axes[0].get_lines()[0]
    assert line.get_xdata().tolist() == [16, 32, 64, 128]


def test_time_vs_n_is_log_log_with_the_exponent_in_the_legend():
    fig = sp.plot_time_vs_n(_rows())
    nodes, edges = fig.axes
    assert nodes.get_xscale() == nodes.get_yscale() == "log"
    assert nodes.get_legend_handles_labels()[1] == ["10°: t ∝ n^1.50", "20°: t ∝ n^1.50"]
    assert edges.get_legend_handles_labels()[1] == ["10°: t ∝ n^1.20", "20°: t ∝ n^1.20"]


def test_write_plots(tmp_path):
    paths = sp.write_plots(_rows(), tmp_path / "plots")
    assert [p.name for p in paths] == ["counts_vs_angle.png", "counts_vs_n.png", "time_vs_n.png"]
    from PIL import Image

    for p in paths:
        arr = np.asarray(Image.open(p).convert("L"))
        assert arr.std() > 5  # something is drawn


def test_no_rows_to_plot():
    with pytest.raises(ir.InvalidInputError, match="no successful sweep rows"):
        sp.plot_time_vs_n([{"shape": "x", "status": "failed"}])


def test_plots_of_a_real_sweep():
    rows = ir.sweep(["builtin:star"], [10, 20], sizes=[16, 32, 48], scheduler="synchronous")
    fig = sp.plot_time_vs_n(rows)
    k = sp.fit_exponent([r["n"] for r in rows if r["half_angle_deg"] == 10],
                        [r["time_nodes"] for r in rows if r["half_angle_deg"] == 10])[0]
    assert fig.axes[0].get_legend_handles_labels()[1][0] == f"10°: t ∝ n^{k:.2f}"


def _inside(inner, outer):
    return (inner.x0 >= outer.x0 - 0.5 and inner.y0 >= outer.y0 - 0.5
            and inner.x1 <= outer.x1 + 0.5 and inner.y1 <= outer.y1 + 0.5)


@pytest.mark.parametrize("fn", [sp.plot_counts_vs_angle, sp.plot_counts_vs_n, sp.plot_time_vs_n])
def test_sweep_plot_legends_sit_outside_the_data_and_nothing_is_clipped(fn):
    fig = fn(_rows())
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    r = fig.canvas.get_renderer()
    page = fig.bbox
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert legends
    for lg in legends:
        box = lg.get_window_extent(r)
        assert _inside(box, page)                       # not clipped
        for ax in fig.axes:                             # and over no panel's data
            assert not box.overlaps(ax.get_window_extent(r))
    for ax in fig.axes:
        assert _inside(ax.get_tightbbox(r), page)       # tick and axis labels not clipped


def test_count_axes_have_integer_ticks_and_the_angles_as_ticks():
    rows = _rows()
    fig = sp.plot_counts_vs_angle(rows)
    cc = fig.axes[2]
    assert all(float(t).is_integer() for t in cc.get_yticks())
    assert list(fig.axes[0].get_xticks()) == [10.0, 20.0]


def test_time_axis_labels_are_plain_numbers():
    fig = sp.plot_time_vs_n(_rows())
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    labels = [t.get_text() for ax in fig.axes for t in ax.get_yticklabels() if t.get_text()]
    assert labels and all("times" not in s and "\\" not in s and "$" not in s for s in labels)
    for s in labels:
        float(s)


def _compare_rows():
    rows = []
    for name, err in (("lp/CLARABEL", 0.0), ("lp/HIGHS", 1e-12), ("voronoi", 0.0)):
        for n in (16, 32):
            for k in range(5):
                rows.append({"formulation": name, "n": n, "seconds": 1e-3 * n * (k + 1),
                             "error_rel": err * (k + 1)})
    return rows


def test_compare_error_plot_leaves_out_the_self_comparison_and_shows_exact_agreement():
    compare = pytest.importorskip("formulations.compare")
    fig = compare.error_figure(_compare_rows(), reference="lp/CLARABEL")
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["lp/HIGHS", "voronoi"]
    zero = ax.get_xticks()[0]
    assert ax.get_xticklabels()[0].get_text() == "0"
    xs = np.concatenate([c.get_offsets()[:, 0] for c in ax.collections])
    assert (xs == zero).sum() == 10                       # voronoi: exact on every edge
    assert np.allclose(sorted(xs[xs != zero]), np.log10(1e-12 * np.arange(1, 6)).repeat(2))


def test_compare_time_plot_has_its_legend_outside(tmp_path):
    compare = pytest.importorskip("formulations.compare")
    fig = compare.time_figure(_compare_rows())
    assert fig.legends and fig.axes[0].get_legend() is None
    paths = compare.write_plots(_compare_rows(), tmp_path)
    assert all(p.stat().st_size > 1000 for p in paths)


# ---------------------------------------------------------------- the hand-reach experiment
def _hand_rows(robust=False):
    """Two shapes, links 0.4 / 0.8, separations 0 / 0.1, and the free hand."""
    rows = []
    for shape, q in (("a", 10), ("b", 30)):
        rows.append({"shape": shape, "hand": "free", "link": None, "separation": 0.0,
                     "half_angle_deg": 15.0, "queries": q, "admissible": q, "solvable": q,
                     "switch_counts": f"1:{q // 2} 3:{q - q // 2}", "status": "ok",
                     "robust_status": "ok", "robust_margins": "0.01 0.02 0.03"})
        for lk in (0.4, 0.8):
            for sep in (0.0, 0.1):
                adm = int(q * lk)
                sol = adm if sep == 0 else adm // 2
                rows.append({"shape": shape, "hand": f"l={lk} d={sep}", "link": lk,
                             "separation": sep, "half_angle_deg": 15.0, "queries": q,
                             "admissible": adm, "solvable": sol,
                             "switch_counts": f"0:{sol // 2} 2:{sol - sol // 2}" if sol else "",
                             "extra_counts": ("0:1 1:2" if lk == 0.4 else "0:3") if sol else "",
                             "status": "ok", "robust_status": "ok" if robust else "error",
                             "robust_margins": "0.005 0.006" if robust and sol else ""})
    rows.append({"shape": "c", "hand": "free", "status": "failed", "half_angle_deg": 15.0,
                 "solvable": None, "queries": None})
    return rows


def _line(ax, label):
    return {ln.get_label(): ln for ln in ax.get_lines()}[label]


def test_hand_reach_pools_the_shapes_per_separation():
    fig = sp.plot_hand_reach(_hand_rows())
    solved, cond, switches, extra = fig.axes
    d0 = _line(solved, "d = 0")
    assert d0.get_xdata().tolist() == [0.4, 0.8]
    # every query counts once: (4 + 12) / 40 and (8 + 24) / 40
    assert d0.get_ydata().tolist() == pytest.approx([16 / 40, 32 / 40])
    assert _line(solved, "d = 0.1 L").get_ydata().tolist() == pytest.approx([8 / 40, 16 / 40])
    assert _line(cond, "d = 0.1 L").get_ydata().tolist() == pytest.approx([8 / 16, 16 / 32])
    assert _line(solved, "start and goal can be held (d = 0)").get_ydata().tolist() == \
        pytest.approx([16 / 40, 32 / 40])
    free = [ln for ln in solved.get_lines() if ln.get_label() == "free fingers"]
    assert len(free) == 1 and free[0].get_ydata()[0] == pytest.approx(1.0)
    # switches: the pooled median of 0, 0, 2, 2 ... and the free hand's (1 x 20, 3 x 20) median
    bars = {c.get_label(): c for c in switches.containers}
    assert sorted(bars) == ["d = 0", "d = 0.1 L"]
    # d = 0: sol 16 at l = 0.4 -> 8 x 0, 8 x 2 switches: median 1; quartiles 0 and 2
    assert bars["d = 0"].lines[0].get_ydata().tolist() == pytest.approx([1.0, 1.0])
    assert _line(switches, "free fingers").get_ydata()[0] == pytest.approx(2.0)
    assert all(float(t).is_integer() for t in switches.get_yticks())
    assert [ax.get_xlabel() for ax in fig.axes] == ["link length l / object diameter D"] * 4
    # extra switches over the free fingers: 0, 1, 1 twice at l = 0.4 (pooled) -> mean 2/3
    bars = {c.get_label(): c for c in extra.containers}
    assert bars["d = 0"].lines[0].get_ydata().tolist() == pytest.approx([2 / 3, 0.0])
    assert _line(extra, "free fingers").get_ydata()[0] == 0.0
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[:2] == ["d = 0", "d = 0.1 L"] and "free fingers: quartiles" in labels


def test_hand_reach_by_shape_has_a_panel_per_shape():
    fig = sp.plot_hand_reach_by_shape(_hand_rows())
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in visible] == ["a", "b"]
    assert _line(visible[1], "d = 0").get_ydata().tolist() == pytest.approx([12 / 30, 24 / 30])


def test_hand_robustness_with_and_without_robust_plans():
    fig = sp.plot_hand_robustness(_hand_rows(robust=False))
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.texts] == ["planar hands: no robust plans in these results"]
    assert _line(ax, "free fingers").get_ydata()[0] == pytest.approx(0.02)
    fig = sp.plot_hand_robustness(_hand_rows(robust=True))
    ax = fig.axes[0]
    assert not ax.texts
    bars = {c.get_label(): c for c in ax.containers}
    assert bars["d = 0"].lines[0].get_ydata().tolist() == pytest.approx([0.0055, 0.0055])
    assert ax.get_ylabel() == "bottleneck margin t* / L (median)"


@pytest.mark.parametrize("fn", [sp.plot_hand_reach, sp.plot_hand_reach_by_shape,
                                sp.plot_hand_robustness])
def test_hand_plot_legends_sit_outside_the_data_and_nothing_is_clipped(fn):
    fig = fn(_hand_rows(robust=True))
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    r = fig.canvas.get_renderer()
    page = fig.bbox
    legends = list(fig.legends)
    assert legends
    for lg in legends:
        box = lg.get_window_extent(r)
        assert _inside(box, page)
        for ax in fig.axes:
            if ax.get_visible():
                assert not box.overlaps(ax.get_window_extent(r))
    for ax in fig.axes:
        if ax.get_visible():
            assert _inside(ax.get_tightbbox(r), page)


def test_write_reach_plots(tmp_path):
    paths = sp.write_reach_plots(_hand_rows(), tmp_path / "plots")
    assert [p.name for p in paths] == ["hand_reach.png", "hand_reach_shapes.png",
                                       "hand_robustness.png"]
    from PIL import Image

    for p in paths:
        assert np.asarray(Image.open(p).convert("L")).std() > 5


def test_no_hand_rows_to_plot():
    with pytest.raises(ir.InvalidInputError, match="no hand-reach rows"):
        sp.plot_hand_reach(_rows())
    with pytest.raises(ir.InvalidInputError, match="no hand-reach rows"):
        sp.plot_hand_robustness([{"shape": "x", "hand": "free", "status": "failed",
                                  "solvable": None, "queries": None}])


def test_plots_of_a_real_hand_sweep():
    rows = ir.sweep(["builtin:star-40"], [15.0], hands="links=0.4,0.7 sep=0,0.1", queries=12,
                    scheduler="synchronous")
    fig = sp.plot_hand_reach(rows)
    planar = [r for r in rows if r["link"] == 0.7 and r["separation"] == 0]
    assert _line(fig.axes[0], "d = 0").get_ydata()[-1] == pytest.approx(planar[0]["solvable"] / 12)
    sp.plot_hand_robustness(rows)
