"""Figures render headless and show what they should (pieces, nodes, cones, panels)."""

import io
import json

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import icr_regrasp as ir  # noqa: E402
from icr_regrasp import viz as plot  # noqa: E402
from icr_regrasp.core.errors import InvalidInputError, PlanFormatError  # noqa: E402
from icr_regrasp.viz import _base, figures, plans  # noqa: E402


def hand_plan(sg, *, robust=True):
    """A valid plan made by hand: align (1, 2), switch keep 1 / release 2 / place 3, align (1, 3).

    The switch sits on a u-overlap of a switching edge; every grasp is checked
    with the library's own ``nodes_at``.
    """
    L = sg.perimeter
    ws = np.linspace(0, L, 2000, endpoint=False)
    for a, b, d in sg.graph.edges(data=True):
        for s, e in d["u_overlap"]:
            c = 0.5 * (s + e) % L
            na = sg.nodes_at(np.full_like(ws, c), ws)
            ia, ib = np.flatnonzero(na == a), np.flatnonzero(na == b)
            if len(ia) == 0 or len(ib) == 0:
                continue
            wa, wb = float(ws[ia[len(ia) // 2]]), float(ws[ib[len(ib) // 2]])
            u0 = c
            for du in np.linspace(0.2, 0.01, 20) * (e - s):
                us = np.linspace(c - du, c, 30)
                if np.all(sg.nodes_at(us, np.full_like(us, wa)) == a):
                    u0 = float(c - du)
                    break
            wb2 = wb
            for dw in np.linspace(0.05, 0.001, 20) * L:
                wsx = np.linspace(wb, wb + dw, 30)
                if np.all(sg.nodes_at(np.full_like(wsx, c), wsx) == b):
                    wb2 = float(wb + dw)
                    break
            t = 0.005 * L if robust else None
            return {"format": "icr-regrasp-plan/1", "perimeter": L,
                    "half_angle_deg": sg.half_angle_deg, "objective": "fewest",
                    "start": {"1": u0, "2": wa}, "goal": {"u": c, "w": wb2},
                    "robustness": t,
                    "steps": [
                        {"kind": "align", "fingers": [1, 2], "path": [[u0, wa], [c, wa]]},
                        {"kind": "switch", "keep": 1, "release": 2, "place": 3, "at": wb,
                         "margin": t, "squares": [[c, wa, t], [c, wb, t]] if robust else None},
                        {"kind": "align", "fingers": [1, 3], "path": [[c, wb], [c, wb2]]}]}
    raise AssertionError("no u-overlap edge to make a plan from")


@pytest.fixture(scope="module")
def star():
    return ir.switching_graph("builtin:star-40", 20)


@pytest.fixture(scope="module")
def star_plan(star):
    return hand_plan(star)


def _by_gid(ax, gid, kind="collections"):
    return [a for a in getattr(ax, kind) if a.get_gid() == gid]


def _rendered(fig):
    """The figure as an RGBA array (also proves it draws without error)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=40)
    buf.seek(0)
    from PIL import Image

    return np.asarray(Image.open(buf).convert("RGB"))


def _not_blank(fig):
    img = _rendered(fig)
    assert img.shape[0] > 20 and img.shape[1] > 20
    colours = np.unique(img.reshape(-1, 3), axis=0)
    assert len(colours) > 10
    return img


# ------------------------------------------------------------------ grasps
def test_plot_grasp_draws_object_two_cones_and_line_of_action():
    P = ir.Polygon([[0, 0], [2, 0], [2, 1], [0, 1]], name="rect")
    fig = plot.plot_grasp(P, 1.0, 4.0, 10)
    ax = fig.axes[0]
    assert len(_by_gid(ax, "cone", "patches")) == 2
    assert len(_by_gid(ax, "object", "patches")) == 1
    assert len(_by_gid(ax, "line of action", "lines")) == 1
    assert "force closure" in ax.get_title() and "not" not in ax.get_title()
    assert len(_by_gid(ax, "finger 1", "lines")) == len(_by_gid(ax, "finger 2", "lines")) == 1
    _not_blank(fig)


def test_plot_grasp_cone_is_a_wedge_of_the_half_angle_around_the_inward_normal():
    P = ir.Polygon([[0, 0], [2, 0], [2, 1], [0, 1]])
    cone = _by_gid(plot.plot_grasp(P, 1.0, 4.0, 30).axes[0], "cone", "patches")[0]
    apex, left, right = cone.get_xy()[:3]
    assert np.allclose(apex, [1.0, 0.0])
    for side in (left, right):
        d = side - apex
        angle = np.degrees(np.arctan2(abs(d[0]), d[1]))  # from the inward normal (0, 1)
        assert angle == pytest.approx(30.0)


def test_plot_grasp_says_when_not_force_closure():
    fig = plot.plot_grasp("builtin:rectangle", 1.0, 4.5, 10)
    assert "not force closure" in fig.axes[0].get_title()


def test_plot_grasps_one_panel_per_grasp_into_given_axes():
    fig = plot.plot_grasps("builtin:rectangle", [(1, 4), (1, 4.5), (0.5, 3.5)], 10, ncols=2)
    assert len(fig.axes) == 3
    assert all(len(_by_gid(ax, "cone", "patches")) == 2 for ax in fig.axes)
    with pytest.raises(InvalidInputError, match="at least one grasp"):
        plot.plot_grasps("builtin:rectangle", [], 10)


def test_plot_grasp_into_existing_axes(star):
    fig = plot.plot_grasps(star.polygon, [(1, 2)], 20)
    again = plot.plot_grasp(star.polygon, 3.0, 100.0, 20, ax=fig.axes[0])
    assert again is fig and len(fig.axes) == 1


# ------------------------------------------------------------- grasp space
@pytest.mark.parametrize("spec,angle", [("builtin:rectangle", 10), ("builtin:star-40", 20),
                                        ("builtin:blob-60", 15), ("builtin:gear-48", 10)])
def test_grasp_space_draws_every_piece_coloured_by_node(spec, angle):
    sg = ir.switching_graph(spec, angle)
    fig = plot.plot_grasp_space(sg)
    ax = fig.axes[0]
    (pieces,) = _by_gid(ax, "pieces")
    assert len(pieces.get_paths()) == sg.grasps.num_pieces
    face = np.round(pieces.get_facecolors(), 6)
    # every piece has its node's colour: pieces of one node share it
    node_colour = {}
    for k, v in enumerate(sg.nodes.piece_node):
        node_colour.setdefault(int(v), tuple(face[k]))
        assert node_colour[int(v)] == tuple(face[k])
    # neighbours in the switching graph never share a colour, nor do touching nodes
    for a, b in sg.graph.edges:
        assert node_colour[a] != node_colour[b]
    colour, adj = figures.node_colouring(sg)
    for a, b in adj.edges:
        assert node_colour[a] != node_colour[b]
    assert len(set(node_colour.values())) == len(set(colour.tolist())) <= 10
    # one label per node, at a point of the node's own piece
    texts = [t for t in ax.texts if t.get_gid() == "node label"]
    assert sorted(int(t.get_text()) for t in texts) == list(range(sg.num_nodes))
    assert len(_by_gid(ax, "seams", "patches")) == 1
    assert ax.get_xlim()[1] == pytest.approx(1.01 * sg.perimeter)
    _not_blank(fig)


def test_node_colouring_separates_nodes_that_come_close_in_the_picture():
    shapely = pytest.importorskip("shapely")
    sg = ir.switching_graph("builtin:star-40", 20)
    colour, _ = figures.node_colouring(sg, gap=0.02)
    G, N = sg.grasps, sg.nodes
    union = [shapely.unary_union([shapely.Polygon(q) for q in figures.piece_verts(G, N.node_pieces[v])])
             for v in range(sg.num_nodes)]
    for a in range(sg.num_nodes):
        for b in range(a + 1, sg.num_nodes):
            if union[a].distance(union[b]) <= 0.02 * sg.perimeter:
                assert colour[a] != colour[b], (a, b)


def test_grasp_space_labels_and_small_nodes_are_optional(star):
    ax = plot.plot_grasp_space(star, labels=False).axes[0]
    assert not [t for t in ax.texts if t.get_gid() == "node label"]


def test_grasp_space_of_a_larger_shape_is_one_collection():
    sg = ir.switching_graph("builtin:blob-300", 15)
    (pieces,) = _by_gid(plot.plot_grasp_space(sg).axes[0], "pieces")
    assert len(pieces.get_paths()) == sg.grasps.num_pieces > 1000


def test_grasp_space_marks_grasp_squares_cells_and_voronoi(star):
    L = star.perimeter
    seg = np.array([[[1.0, 2.0], [3.0, 4.0]], [[5.0, 5.0], [6.0, 7.0]]])
    fig = plot.plot_grasp_space(star, grasp=(L + 5.0, 20.0),
                                squares=[(100.0, 200.0, 3.0), (1.0, 200.0, 3.0)],
                                voronoi=seg, cells=True)
    ax = fig.axes[0]
    (g,) = _by_gid(ax, "grasp", "lines")
    assert np.allclose(g.get_xydata(), [[5.0, 20.0]])  # taken mod L
    sq = _by_gid(ax, "squares", "patches")
    assert len(sq) == 3  # the second square crosses the seam u = 0 and is drawn twice
    assert {round(p.get_width(), 9) for p in sq} == {6.0}
    (vor,) = _by_gid(ax, "voronoi")
    assert len(vor.get_segments()) == 2
    (cells,) = _by_gid(ax, "cells")
    assert len(cells.get_segments()) == 2 * (star.polygon.n - 1)


def test_grasp_space_cells_default_off_for_many_edges():
    sg = ir.switching_graph("builtin:blob-60", 15)
    assert not _by_gid(plot.plot_grasp_space(sg).axes[0], "cells")


# ------------------------------------------------------------- projections
def test_projections_show_both_nodes_their_bars_and_the_overlap(star):
    a, b, d = next(iter(star.graph.edges(data=True)))
    fig = plot.plot_projections(star, a, b)
    ax = fig.axes[0]
    na, nb = _by_gid(ax, "node a")[0], _by_gid(ax, "node b")[0]
    assert len(na.get_paths()) == len(star.nodes.node_pieces[a])
    assert len(nb.get_paths()) == len(star.nodes.node_pieces[b])
    assert _by_gid(ax, "u proj a") and _by_gid(ax, "u proj b")
    assert _by_gid(ax, "w proj a", "patches") and _by_gid(ax, "w proj b", "patches")
    ov = _by_gid(ax, "u overlap") + _by_gid(ax, "w overlap", "patches")
    assert ov
    assert "overlap on" in ax.get_title()
    _not_blank(fig)


def test_projections_of_non_neighbours_and_bad_node(star):
    g = star.graph
    pair = next((a, b) for a in g for b in g if a < b and not g.has_edge(a, b))
    fig = plot.plot_projections(star, *pair)
    assert "no overlap" in fig.axes[0].get_title()
    assert not _by_gid(fig.axes[0], "u overlap")
    with pytest.raises(InvalidInputError, match="no node"):
        plot.plot_projections(star, 0, star.num_nodes)


def test_arc_spans_split_at_the_seam():
    assert figures._arc_spans([(8.0, 12.0)], 10.0) == [(8.0, 2.0), (0.0, 2.0)]
    assert figures._arc_spans([(0.0, 10.0)], 10.0) == [(0.0, 10.0)]


# --------------------------------------------------------- switching graph
def test_switching_graph_nodes_edges_and_components(star):
    fig = plot.plot_switching_graph(star)
    ax = fig.axes[0]
    (nodes,) = _by_gid(ax, "graph nodes")
    assert len(nodes.get_offsets()) == star.num_nodes
    colours = {tuple(c) for c in np.round(nodes.get_facecolors(), 6)}
    assert len(colours) == star.num_components
    sizes = nodes.get_sizes()
    assert sizes.max() > sizes.min()
    (edges,) = _by_gid(ax, "graph edges")
    assert len(edges.get_paths()) == star.num_edges
    assert f"{star.num_components} components" in ax.get_title()
    _not_blank(fig)


# ------------------------------------------------------------- storyboard
def test_storyboard_one_panel_per_step(star, star_plan):
    fig = plot.plot_storyboard(star.polygon, star_plan, fold=False)
    assert len(fig.axes) == len(star_plan["steps"]) == 3
    align, switch, align2 = fig.axes
    assert _by_gid(align, "path 1", "lines") and _by_gid(align, "path 2", "lines")
    assert "align fingers 1 and 2" in align.get_title()
    assert "keep 1, release 2, place 3" in switch.get_title()
    assert _by_gid(switch, "release", "patches") and _by_gid(switch, "place", "patches")
    assert len(_by_gid(switch, "contact region", "lines")) == 3
    assert _by_gid(align2, "path 3", "lines")
    # the free finger is drawn off the object, greyed
    (free,) = _by_gid(align, "finger 3", "lines")
    assert free.get_color() == _base._FREE
    assert not star.polygon.to_shapely().contains(
        __import__("shapely").Point(free.get_xydata()[0]))
    # cones at the grasp each step ends in
    assert all(len(_by_gid(ax, "cone", "patches")) == 2 for ax in fig.axes)
    # every panel marks u = 0 (issue 25, item 16: where arc lengths start)
    assert all(_by_gid(ax, "v0", "lines") for ax in fig.axes)
    _not_blank(fig)


def test_storyboard_accepts_objects_and_files_and_draws_empty_plans(star, star_plan, tmp_path):
    class Plan:
        def to_dict(self):
            return star_plan

    assert len(plot.plot_storyboard(star.polygon, Plan(), fold=False).axes) == 3
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(star_plan))
    assert len(plot.plot_storyboard(star.polygon, path, fold=False).axes) == 3
    with pytest.raises(PlanFormatError, match="empty list is allowed only when the start is the goal"):
        plot.plot_storyboard(star.polygon, dict(star_plan, steps=[]))


def test_storyboard_follows_a_path_across_the_seam():
    P = ir.load_shape("builtin:rectangle")  # perimeter 6
    plan = {"format": "icr-regrasp-plan/1", "perimeter": 6.0, "half_angle_deg": 10.0,
            "objective": "fewest", "start": {"1": 5.9, "2": 2.6}, "goal": {"u": 0.1, "w": 2.4},
            "robustness": None,
            "steps": [{"kind": "align", "fingers": [1, 2], "path": [[5.9, 2.6], [6.1, 2.4]]}]}
    (line,) = _by_gid(plot.plot_storyboard(P, plan).axes[0], "path 1", "lines")
    xy = line.get_xydata()
    assert np.allclose(xy[0], P.point_at(5.9)) and np.allclose(xy[-1], P.point_at(0.1))
    assert any(np.allclose(p, [0.0, 0.0]) for p in xy)  # passes the vertex v_0
    assert np.ptp(xy[:, 0]) < 0.2  # short way round, not around the whole object


@pytest.mark.parametrize("change,match", [
    ({"format": "other"}, "format: expected 'icr-regrasp-plan/1'"),
    ({"perimeter": 1.0}, "the plan is for another shape"),
    ({"steps": [{"kind": "hop"}]}, "kind: expected 'align' or 'switch'"),
    ({"steps": [{"kind": "switch", "keep": 1}]}, r"steps\[0\].release: missing"),
    ({"steps": [{"kind": "switch", "keep": 1, "release": 3, "place": 2, "at": 1.0, "margin": None,
                 "squares": None}]}, "does not fit"),
    ({"steps": [{"kind": "align", "fingers": [1, 3], "path": [[1, 2]]}]}, "are grasping"),
])
def test_storyboard_rejects_bad_plans(star, star_plan, change, match):
    with pytest.raises(PlanFormatError, match=match):
        plot.plot_storyboard(star.polygon, dict(star_plan, **change))
    with pytest.raises(PlanFormatError, match="expected a JSON object, got list"):
        plot.plot_storyboard(star.polygon, [1, 2])


def test_storyboard_with_a_real_plan(star):
    sp = hand_plan(star)
    start = (sp["start"]["1"], sp["start"]["2"])
    goal = (sp["goal"]["u"], sp["goal"]["w"])
    plan = ir.plan_regrasp(star, start=start, goal=goal, objective="fewest")
    d = plan.to_dict()
    fig = plot.plot_storyboard(star.polygon, plan)
    panels = plans._panels(star.polygon, d["steps"], _base._states(d)) if d["steps"] else [0]
    assert len(fig.axes) == len(panels) <= max(1, len(d["steps"]))
    assert len(plot.plot_storyboard(star.polygon, plan, fold=False).axes) == max(1, len(d["steps"]))


# -------------------------------------------------------------- animation
RECT_PLAN = {"format": "icr-regrasp-plan/1", "perimeter": 6.0, "half_angle_deg": 10.0,
             "objective": "fewest", "start": {"1": 1.0, "2": 4.0}, "goal": {"u": 1.0, "w": 4.1},
             "robustness": None,
             "steps": [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.2, 3.8]]},
                       {"kind": "switch", "keep": 1, "release": 2, "place": 3, "at": 3.9,
                        "margin": None, "squares": None},
                       {"kind": "align", "fingers": [1, 3], "path": [[1.2, 3.9], [1.0, 4.1]]},
                       {"kind": "align", "fingers": [1, 3], "path": [[1.0, 4.1]]}]}


def test_plan_frames_slide_and_switch():
    P = ir.load_shape("builtin:rectangle")
    assert ir.is_force_closure(P, [1.0, 1.2, 1.2, 1.0], [4.0, 3.8, 3.9, 4.1], 10).all()
    fr = plot.plan_frames(P, RECT_PLAN, frames_per_step=6, hold=2)
    assert len(fr) == 2 + 3 * 6 + 2 + 2  # the last align does not move: two frames
    assert fr[0]["on"] == {1: True, 2: True, 3: False}
    assert fr[-1]["on"] == {1: True, 2: False, 3: True}
    assert np.allclose(fr[-1]["fingers"][3], P.point_at(4.1))
    assert np.allclose(fr[-1]["fingers"][1], P.point_at(1.0))
    # the align slides along the boundary: finger 1 on the bottom edge, 2 on the top
    slide = [f for f in fr if f["step"] == 0]
    assert np.allclose([f["fingers"][1][1] for f in slide], 0.0)
    assert np.allclose([f["fingers"][2][1] for f in slide], 1.0)
    assert slide[-1]["fingers"][1][0] == pytest.approx(1.2)
    # during the switch finger 1 never moves, 3 comes in, then 2 leaves
    sw = [f for f in fr if f["step"] == 1]
    assert len({f["fingers"][1] for f in sw}) == 1
    assert sw[0]["on"] == {1: True, 2: True, 3: False}
    assert sw[-1]["on"] == {1: True, 2: False, 3: True}


def test_animate_plan_writes_a_gif(star, star_plan, tmp_path):
    from PIL import Image

    out = tmp_path / "sub" / "plan.gif"
    fig = plot.animate_plan(star.polygon, star_plan, out, fps=10, frames_per_step=4)
    assert fig.axes and out.exists()
    with Image.open(out) as im:
        # Pillow merges identical consecutive frames (the held start and goal)
        n = len(plot.plan_frames(star.polygon, star_plan, frames_per_step=4))
        assert 4 <= im.n_frames <= n


def test_animate_plan_refuses_unknown_types_and_mp4_without_ffmpeg(star, star_plan, tmp_path,
                                                                 monkeypatch):
    with pytest.raises(InvalidInputError, match="use .gif or .mp4"):
        plot.animate_plan(star.polygon, star_plan, tmp_path / "a.avi")
    monkeypatch.setattr(plans.shutil, "which", lambda name: None)
    with pytest.raises(InvalidInputError, match="needs ffmpeg"):
        plot.animate_plan(star.polygon, star_plan, tmp_path / "a.mp4")


def test_import_is_cheap():
    import subprocess
    import sys

    code = ("import sys, icr_regrasp.viz; "
            "print(any(m.startswith('matplotlib') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# --------------------------------------------------------------------- CLI
def test_cli_graph_plot_writes_a_png(tmp_path, capsys):
    from icr_regrasp.cli import main

    out = tmp_path / "pics" / "gs.png"
    assert main(["graph", "builtin:star-40", "--half-angle", "20", "--plot", str(out)]) == 0
    assert out.stat().st_size > 1000
    assert f"wrote {out}" in capsys.readouterr().out


def test_cli_animate_writes_a_gif_and_reports_bad_plans(star, star_plan, tmp_path, capsys):
    from icr_regrasp.cli import main

    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(star_plan))
    out = tmp_path / "plan.gif"
    assert main(["animate", str(plan), "builtin:star-40", "--out", str(out), "--fps", "5"]) == 0
    assert out.exists() and "3 steps" in capsys.readouterr().out
    assert main(["animate", str(plan), "builtin:star-128", "--out", str(out)]) == 2
    assert "the plan is for another shape" in capsys.readouterr().err
    plan.write_text("{not json")
    assert main(["animate", str(plan), "builtin:star-40", "--out", str(out)]) == 2
    assert "not valid JSON" in capsys.readouterr().err
    plan.write_text(json.dumps(star_plan))
    assert main(["animate", str(plan), "builtin:star-40", "--out", str(tmp_path / "a.txt")]) == 2
    assert "use .gif or .mp4" in capsys.readouterr().err


def test_cli_demo_writes_a_picture_and_says_where(tmp_path, capsys):
    from icr_regrasp.cli import main

    assert main(["demo", "--shape", "builtin:star-40", "--out-dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    pngs = list(tmp_path.glob("*.png"))
    assert len(pngs) == 1 and str(pngs[0]) in out
    if "storyboard" not in pngs[0].name:
        assert "planner is not available" in out or "no demo plan" in out


def test_grasp_space_takes_voronoi_diagrams(star):
    class Diagram:
        def __init__(self, k):
            self.edges = np.full((k, 2, 2), 1.0)

    (vor,) = _by_gid(plot.plot_grasp_space(star, voronoi=Diagram(3)).axes[0], "voronoi")
    assert len(vor.get_segments()) == 3
    (vor,) = _by_gid(plot.plot_grasp_space(star, voronoi=[Diagram(2), Diagram(4)]).axes[0],
                     "voronoi")
    assert len(vor.get_segments()) == 6


def test_grasp_space_with_a_real_voronoi_diagram(star):
    vd = ir.linf_voronoi(star, 0)
    (vor,) = _by_gid(plot.plot_grasp_space(star, voronoi=vd).axes[0], "voronoi")
    assert len(vor.get_segments()) == vd.num_edges


def test_cli_plan_plot_writes_a_storyboard(tmp_path, capsys):
    from icr_regrasp.cli import _parser, main

    assert hasattr(_parser().parse_args(["plan", "x", "--start", "1,2", "--goal", "3,4"]), "plot")
    sg = ir.switching_graph("builtin:star-40", 20)
    plan = hand_plan(sg)
    start = f"{plan['start']['1']},{plan['start']['2']}"
    goal = f"{plan['goal']['u']},{plan['goal']['w']}"
    out = tmp_path / "story.png"
    assert main(["plan", "builtin:star-40", "--half-angle", "20", "--start", start, "--goal", goal,
                 "--plot", str(out)]) == 0
    assert out.stat().st_size > 1000 and f"wrote {out}" in capsys.readouterr().out


# ------------------------------------------------ pictures fit for a paper
def comb():
    """A comb: a spine 1.5 thick with five teeth 0.8 wide (thin parts everywhere)."""
    pts = [(0, 0), (10, 0), (10, 6), (9.2, 6), (9.2, 1.5)]
    for x in (7.2, 5.2, 3.2):
        pts += [(x + 0.8, 1.5), (x + 0.8, 6), (x, 6), (x, 1.5)]
    pts += [(0.8, 1.5), (0.8, 6), (0, 6)]
    return ir.Polygon(pts, name="comb")


@pytest.fixture(scope="module")
def comb_sg():
    return ir.switching_graph(comb(), 20)


@pytest.fixture(scope="module")
def comb_plan(comb_sg):
    return ir.plan_regrasp(comb_sg, *ir.example_query(comb_sg), objective="robust").to_dict()


@pytest.mark.parametrize("shape", [comb(), ir.Polygon([[0, 0], [20, 0], [20, 1], [0, 1]]),
                                   "builtin:star-128", "builtin:gear-48"])
def test_cones_stay_inside_the_object_even_in_thin_parts(shape):
    shapely = pytest.importorskip("shapely")
    P = plot._base._as_polygon(shape)
    body = P.to_shapely()
    for u in np.linspace(0, P.perimeter, 97, endpoint=False):
        for scale in (0.12, 0.18):
            tri = _base._cone_triangle(P, u, np.radians(20), scale=scale)
            cone = shapely.Polygon(tri)
            assert cone.difference(body).area <= 1e-9 * P.perimeter * P.diameter
            # and leaves room: at most a share of the way across the part along the normal
            n = _base._normal_at(P, u)
            tip = (tri[1] + tri[2]) / 2
            room = _base._ray_room(P, tri[0], n, 10 * P.diameter)
            assert np.linalg.norm(tip - tri[0]) <= _base._ROOM_SHARE * room * (1 + 1e-9)


def test_release_and_place_arrows_do_not_cross_the_object(comb_sg, comb_plan):
    shapely = pytest.importorskip("shapely")
    P = comb_sg.polygon
    interior = P.to_shapely().buffer(-1e-9 * P.perimeter)
    fig = plot.plot_storyboard(P, comb_plan, fold=False)
    arrows = [a for ax in fig.axes for a in ax.patches if a.get_gid() in ("release", "place")]
    assert len(arrows) == 2 * sum(s["kind"] == "switch" for s in comb_plan["steps"]) > 0
    for a in arrows:
        seg = shapely.LineString(a._posA_posB)
        assert not seg.intersects(interior)
        assert seg.length > 0


def test_storyboard_line_of_action_uses_no_finger_colour_and_has_a_legend(comb_sg, comb_plan):
    from matplotlib.colors import to_rgba

    fig = plot.plot_storyboard(comb_sg.polygon, comb_plan)
    fingers = {to_rgba(c) for c in plot.FINGER_COLORS.values()}
    lines = [ln for ax in fig.axes for ln in _by_gid(ax, "line of action", "lines")]
    assert len(lines) == len(fig.axes)
    assert all(to_rgba(ln.get_color()) not in fingers for ln in lines)
    (legend,) = fig.legends
    labels = [t.get_text() for t in legend.get_texts()]
    assert {"finger 1", "finger 2", "finger 3", "line of action"} <= set(labels)
    assert any("contact region" in t for t in labels) and any("cone" in t for t in labels)


def test_contact_regions_show_even_when_tiny(star):
    sp = hand_plan(star)
    sw = dict(sp["steps"][1], margin=1e-6 * star.perimeter)
    sw["squares"] = [[c, w, 1e-6 * star.perimeter] for c, w, _ in sw["squares"]]
    sp = dict(sp, steps=[sp["steps"][0], sw, sp["steps"][2]], robustness=sw["margin"])
    fig = plot.plot_storyboard(star.polygon, sp, fold=False)
    regions = _by_gid(fig.axes[1], "contact region", "lines")
    (finger,) = _by_gid(fig.axes[1], "finger 1", "lines")
    assert len(regions) == 3
    for r in regions:  # round ends as wide as a finger's disc: a visible dot at least
        assert r.get_solid_capstyle() == "round"
        assert r.get_linewidth() >= finger.get_markersize()


def test_storyboard_folds_steps_where_nothing_visibly_moves(star):
    sp = hand_plan(star)
    (u0, wa), (c, _) = sp["steps"][0]["path"]
    tiny = 1e-4 * star.perimeter
    steps = [{"kind": "align", "fingers": [1, 2], "path": [[u0, wa], [u0 + tiny, wa]]},
             {"kind": "align", "fingers": [1, 2], "path": [[u0 + tiny, wa], [c, wa]]},
             *sp["steps"][1:]]
    sp = dict(sp, steps=steps)
    fig = plot.plot_storyboard(star.polygon, sp)
    titles = [ax.get_title() for ax in fig.axes]
    panels = plans._panels(star.polygon, steps, _base._states(sp))
    assert len(fig.axes) == len(panels) < len(steps)
    assert any("1. fingers 1 and 2 align slightly" in t for t in titles)
    assert len(plot.plot_storyboard(star.polygon, sp, fold=False).axes) == len(steps)


@pytest.mark.parametrize("shape,cols", [(ir.Polygon([[0, 0], [20, 0], [20, 1], [0, 1]]), 1),
                                        (ir.Polygon([[0, 0], [1, 0], [1, 20], [0, 20]]), 3)])
def test_storyboard_grid_follows_the_shape(shape, cols):
    L = shape.perimeter
    steps = [{"kind": "align", "fingers": [1, 2], "path": [[0.1 * L, 0.6 * L], [0.1 * L, 0.6 * L]]}
             ] * 3
    plan = {"format": "icr-regrasp-plan/1", "perimeter": L, "half_angle_deg": 10.0,
            "objective": "fewest", "start": {"1": 0.1 * L, "2": 0.6 * L},
            "goal": {"u": 0.1 * L, "w": 0.6 * L}, "robustness": None, "steps": steps}
    fig = plot.plot_storyboard(shape, plan, fold=False)
    ncols = fig.axes[0].get_subplotspec().get_gridspec().ncols
    assert ncols == cols


def test_plot_grasp_explains_the_arc_length_origin():
    ax = plot.plot_grasp("builtin:rectangle", 1.0, 4.0, 10).axes[0]
    assert _by_gid(ax, "v0", "lines")
    assert [t.get_text() for t in ax.texts if t.get_gid() == "v0 label"] == ["u = 0"]


def test_plan_trace_follows_the_fingers_through_switches_and_mirror_order():
    plan = {"start": {"1": 1.0, "2": 4.0},
            "steps": [{"kind": "align", "fingers": [2, 1], "path": [[4.0, 1.0], [3.8, 1.2]]},
                      {"kind": "switch", "keep": 2, "release": 1, "place": 3, "at": 0.5},
                      {"kind": "align", "fingers": [3, 2], "path": [[0.5, 3.8], [0.4, 3.9]]}]}
    trace = _base._plan_trace(plan)
    assert [k for k, _, _ in trace] == ["align", "switch", "align"]
    assert np.allclose(trace[0][2], [[1.0, 4.0], [1.0, 4.0], [1.2, 3.8]])   # (u, w) = (f1, f2)
    assert np.allclose(trace[1][2], [[1.2, 3.8], [0.5, 3.8]])               # 3 takes 1's u
    assert np.allclose(trace[2][2][-1], [0.4, 3.9])


def test_grasp_space_draws_the_plan_where_its_grasps_are(star):
    sp = hand_plan(star)
    # the same plan with its last align written in the mirror order (w, u)
    last = sp["steps"][2]
    mirror = dict(last, fingers=[3, 1], path=[[w, u] for u, w in last["path"]])
    for plan in (sp, dict(sp, steps=[*sp["steps"][:2], mirror])):
        ax = plot.plot_grasp_space(star, plan=plan).axes[0]
        aligns = _by_gid(ax, "plan align", "lines")
        assert len(aligns) == 2
        pts = np.vstack([ln.get_xydata() for ln in aligns])
        pts = pts[np.isfinite(pts).all(axis=1)]
        nodes = star.nodes_at(pts[:, 0], pts[:, 1])
        assert (nodes >= 0).all()        # every drawn point of an align path is a grasp
        (sw,) = _by_gid(ax, "plan switch", "patches")
        a, b = sw._posA_posB
        assert a[0] == pytest.approx(b[0])  # the kept finger's coordinate stays
        (goal,) = _by_gid(ax, "plan goal", "lines")
        assert np.allclose(goal.get_xydata()[0], np.mod(last["path"][-1], star.perimeter))
        assert "1 switch" in ax.get_title()


def test_plot_helpers_on_the_torus():
    xy = figures._on_torus([[9.0, 5.0], [11.0, 5.0]], 10.0, step=0.5)
    assert np.isnan(xy).any()                       # broken at the seam
    finite = xy[np.isfinite(xy).all(axis=1)]
    assert finite[:, 0].min() >= 0 and finite[:, 0].max() < 10
    assert figures._count(1, "component") == "1 component"
    assert figures._count(2, "switch", "switches") == "2 switches"


def test_projections_zoom_on_the_two_nodes(star):
    a, b = next(iter(star.graph.edges))
    ax = plot.plot_projections(star, a, b).axes[0]
    x0, x1 = ax.get_xlim()
    bx = figures._node_boxes(star)[[a, b]]
    assert x1 - x0 < 0.9 * star.perimeter
    assert x0 <= bx[:, 0].min() and bx[:, 2].max() <= x1
    assert all(x0 <= t <= x1 for t in ax.get_xticks())
    assert ax.get_legend() is not None


def test_switching_graph_title_grammar():
    sg = ir.switching_graph("builtin:rectangle", 10)
    sg1 = ir.switching_graph("builtin:star-40", 20)
    t = plot.plot_switching_graph(sg).axes[0].get_title()
    assert "0 edges" in t and "4 components" in t
    t1 = plot.plot_switching_graph(sg1).axes[0].get_title()
    if sg1.num_components == 1:
        assert "1 component" in t1 and "components" not in t1


def test_animation_frames_never_pass_through_the_object(comb_sg, comb_plan):
    shapely = pytest.importorskip("shapely")
    P = comb_sg.polygon
    interior = P.to_shapely().buffer(-1e-9 * P.perimeter)
    frames = plot.plan_frames(P, comb_plan, frames_per_step=8, hold=1)
    for f in (1, 2, 3):
        track = [(fr["fingers"][f], fr["on"][f], fr["u"][f]) for fr in frames]
        for xy, on, u in track:
            if on:   # on the object: exactly at its arc length, on the boundary
                assert np.allclose(xy, P.point_at(u))
            else:
                assert not interior.contains(shapely.Point(xy))
        # an off-object finger moves in straight steps that stay outside
        for (p, on_p, _), (q, on_q, _) in zip(track[:-1], track[1:]):
            if not (on_p and on_q) and p != q and np.hypot(*np.subtract(p, q)) < P.diameter:
                assert not shapely.LineString([p, q]).intersects(interior)


def test_animate_plan_draws_cones_and_takes_dpi_and_size(star, star_plan, tmp_path):
    from PIL import Image

    out = tmp_path / "plan.gif"
    fig = plot.animate_plan(star.polygon, star_plan, out, frames_per_step=2, dpi=50,
                            size=(4.0, 3.0))
    assert len(_by_gid(fig.axes[0], "cone", "patches")) == 3
    assert sum(p.get_visible() for p in _by_gid(fig.axes[0], "cone", "patches")) == 2
    with Image.open(out) as im:
        assert im.size == (200, 150)
    with pytest.raises(InvalidInputError, match="size must be"):
        plot.animate_plan(star.polygon, star_plan, out, size=3)
    with pytest.raises(InvalidInputError, match="must be positive"):
        plot.animate_plan(star.polygon, star_plan, out, dpi=0)


def test_cli_plan_plot_also_draws_the_plan_over_grasp_space(tmp_path, capsys):
    from icr_regrasp.cli import main

    sg = ir.switching_graph("builtin:star-40", 20)
    plan = hand_plan(sg)
    start = f"{plan['start']['1']},{plan['start']['2']}"
    goal = f"{plan['goal']['u']},{plan['goal']['w']}"
    out = tmp_path / "story.png"
    assert main(["plan", "builtin:star-40", "--half-angle", "20", "--start", start, "--goal", goal,
                 "--plot", str(out)]) == 0
    gs = tmp_path / "story-grasp-space.png"
    assert gs.stat().st_size > 1000 and f"wrote {gs}" in capsys.readouterr().out


def test_cli_animate_dpi_and_size(star, star_plan, tmp_path):
    from PIL import Image

    from icr_regrasp.cli import main

    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(star_plan))
    out = tmp_path / "plan.gif"
    assert main(["animate", str(plan), "builtin:star-40", "--out", str(out), "--dpi", "40",
                 "--size", "5,4"]) == 0
    with Image.open(out) as im:
        assert im.size == (200, 160)


def test_writing_an_animation_reports_progress(star, star_plan, tmp_path, monkeypatch):
    """Issue 25, item 14: one bar update per frame (on a terminal; here a stand-in bar)."""
    from icr_regrasp.viz import plans

    seen = []

    class Bar:
        def update(self, k):
            seen.append(k)

        def close(self):
            seen.append("closed")

    monkeypatch.setattr(plans, "progress_bar", lambda total, desc, unit: seen.append(total) or Bar())
    ir.animate_plan(star.polygon, star_plan, tmp_path / "a.gif", frames_per_step=2, dpi=30)
    total = seen[0]
    assert total > 0 and seen[1:] == [1] * total + ["closed"]
