"""Sweep plots: figures, log-log axes, the fitted exponent in the legend."""

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp import sweep_plots as sp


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
    # the slope by hand from two points is the same as the fit on two points
    assert sp.fit_exponent([3, 12], [5, 80])[0] == pytest.approx(np.log(16) / np.log(4))
    with pytest.raises(ir.InvalidInputError, match="two distinct n"):
        sp.fit_exponent([8, 8, 8], [1, 2, 3])
    with pytest.raises(ir.InvalidInputError, match="two distinct n"):
        sp.fit_exponent([8, 16], [1, 0])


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
