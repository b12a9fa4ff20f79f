"""Layouts by component and labels that do not overlap (``icr_regrasp.viz.placement``)."""

import matplotlib

matplotlib.use("Agg")

import networkx as nx  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import icr_regrasp as ir  # noqa: E402
from icr_regrasp import viz as plot  # noqa: E402
from icr_regrasp.viz._base import _figure  # noqa: E402
from icr_regrasp.viz.placement import component_layout, place_labels  # noqa: E402


def _apart(B):
    """Whether the boxes ``(x0, y0, x1, y1)`` (rows of B) are pairwise disjoint."""
    B = np.asarray(B, float)
    ok = ((B[:, None, 2] <= B[None, :, 0]) | (B[None, :, 2] <= B[:, None, 0])
          | (B[:, None, 3] <= B[None, :, 1]) | (B[None, :, 3] <= B[:, None, 1]))
    np.fill_diagonal(ok, True)
    return bool(ok.all())


def _component_boxes(g, pos):
    out = []
    for c in nx.connected_components(g):
        xy = np.array([pos[v] for v in c])
        out.append([*xy.min(axis=0), *xy.max(axis=0)])
    return out


@pytest.mark.parametrize("spec, deg", [("builtin:gear-120", 20), ("builtin:gear-200", 6)])
def test_components_lie_in_boxes_of_their_own(spec, deg):
    sg = ir.switching_graph(spec, deg)                 # 330 nodes in 3 components; 196 in 49
    pos = component_layout(sg.graph, seed=1)
    assert set(pos) == set(sg.graph.nodes)
    xy = np.array(list(pos.values()))
    assert xy.min() >= 0 and xy.max() <= 1
    assert _apart(_component_boxes(sg.graph, pos))
    # the largest component gets the largest box, where the layout spreads it out
    comps = sorted(nx.connected_components(sg.graph), key=len, reverse=True)
    B = np.array(_component_boxes(sg.graph, pos))
    xy = [np.array([pos[v] for v in c]) for c in comps]
    side = [float(np.ptp(p, axis=0).max()) for p in xy]
    assert side[0] == max(side) and len(B) == sg.num_components


def test_a_spring_layout_of_the_whole_graph_mixes_components():
    """The oracle that the test above can fail: one spring layout overlaps components."""
    sg = ir.switching_graph("builtin:gear-200", 6)
    pos = nx.spring_layout(sg.graph, seed=1)
    assert not _apart(_component_boxes(sg.graph, pos))


def test_switching_graph_picture_keeps_components_apart():
    sg = ir.switching_graph("builtin:gear-200", 6)
    ax = plot.plot_switching_graph(sg).axes[0]
    (nodes,) = [c for c in ax.collections if c.get_gid() == "graph nodes"]
    xy = nodes.get_offsets()
    pos = dict(zip(sg.graph.nodes, xy))
    assert _apart(_component_boxes(sg.graph, pos))


def test_place_labels_skips_what_would_overlap_and_moves_within_the_box():
    fig, ax = _figure(None, figsize=(3, 3))
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 10)
    pts = [(5, 5), (5, 5), (5, 5), (1, 9)]
    boxes = [(4, 4, 6, 6), (0, 0, 10, 10), (5, 5, 5, 5), (0, 0, 10, 10)]
    placed, skipped = place_labels(ax, pts, ["1", "2", "3", "4"], within=boxes, fontsize=6)
    assert [t.get_text() for t in placed] == ["1", "2", "4"] and skipped == [2]
    assert placed[1].xyann != (0, 0)               # moved aside, inside its (large) box
    assert placed[0].xyann == (0, 0) and placed[2].xyann == (0, 0)


@pytest.mark.parametrize("spec, deg", [("builtin:gear-200", 6), ("builtin:star-128", 10)])
def test_grasp_space_labels_never_overlap(spec, deg, tmp_path):
    sg = ir.switching_graph(spec, deg)                 # 196 and 130 nodes, many of them tiny
    fig = plot.plot_grasp_space(sg)
    path = tmp_path / f"labels-{sg.polygon.name}.png"
    fig.savefig(path, dpi=100)                         # the boxes as drawn in the file
    ax = fig.axes[0]
    r = fig.canvas.get_renderer()
    texts = [t for t in ax.texts if t.get_gid() == "node label"]
    B = np.array([[e.x0, e.y0, e.x1, e.y1] for e in (t.get_window_extent(r) for t in texts)])
    assert len(texts) >= 0.5 * sg.num_nodes
    assert _apart(B)
    # every node is labelled or named in the note under the axis
    named = {int(t.get_text()) for t in texts}
    note = ax.get_xlabel().split("\n")
    assert len(note) == 2 and note[1].startswith("not labelled (small or crowded): ")
    shown = [int(x) for x in note[1].split(": ")[1].split(", ") if x.isdigit()]
    more = int(note[1].rsplit("(+", 1)[1].rstrip(")")) if "(+" in note[1] else 0
    assert not named & set(shown) and len(named) + len(shown) + more == sg.num_nodes


def test_the_old_labels_overlapped():
    """The oracle that the test above can fail: every label at its point overlaps others."""
    sg = ir.switching_graph("builtin:gear-200", 6)
    fig = plot.plot_grasp_space(sg, labels=False)
    ax = fig.axes[0]
    fig.draw_without_rendering()
    r = fig.canvas.get_renderer()
    G, N = sg.grasps, sg.nodes
    B = []
    for v in range(sg.num_nodes):
        k = N.node_pieces[v][0]
        t = ax.annotate(str(v), tuple(G.vertices[k, : G.counts[k]].mean(axis=0)), fontsize=6,
                        ha="center", va="center")
        e = t.get_window_extent(r)
        B.append([e.x0, e.y0, e.x1, e.y1])
    assert not _apart(B)
