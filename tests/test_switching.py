
import numpy as np
import pytest
from conftest import ANGLES, BENCHMARK_SHAPES
from oracle import brute_force_edges

import icr_regrasp as ir


@pytest.mark.parametrize("name", BENCHMARK_SHAPES)
@pytest.mark.parametrize("alpha", ANGLES)
def test_sweep_equals_brute_force(benchmark_polygons, name, alpha):
    sg = ir.switching_graph(benchmark_polygons[name], alpha)
    eps = sg.grasps.tolerance.length(sg.perimeter)
    g = sg.graph
    u = brute_force_edges([g.nodes[v]["u_arcs"] for v in g], sg.perimeter, eps)
    w = brute_force_edges([g.nodes[v]["w_arcs"] for v in g], sg.perimeter, eps)
    assert set(map(tuple, g.edges())) == u | w
    for a, b, d in g.edges(data=True):
        assert ("u" in d["axes"]) == ((a, b) in u)
        assert ("w" in d["axes"]) == ((a, b) in w)


def test_projection_arcs_contain_pieces(benchmark_polygons):
    sg = ir.switching_graph(benchmark_polygons["gear-200"], 15)
    L = sg.perimeter
    b = sg.grasps.bounds
    for k in range(0, sg.grasps.num_pieces, 7):
        arcs = sg.graph.nodes[int(sg.nodes.piece_node[k])]["u_arcs"]
        mid = 0.5 * (b[k, 0] + b[k, 2])
        assert any(a <= mid <= e or a <= mid + L <= e for a, e in arcs)


@pytest.mark.parametrize("name", ["star-40", "gear-48", "blob-60"])
def test_invariance(name):
    P = ir.load_shape(f"builtin:{name}")
    ref = ir.switching_graph(P, 15).table_row()
    for kw in (dict(angle=0.7), dict(scale=37.0), dict(shift=(1e3, -5.0)), dict(first=11),
               dict(angle=2.0, scale=0.01, first=3)):
        row = ir.switching_graph(P.transformed(**kw), 15).table_row()
        for key in ("num_nodes", "num_edges", "num_components"):
            assert row[key] == ref[key], (kw, key)


def test_to_dict_fields(tmp_path):
    sg = ir.switching_graph("builtin:star-128", 15)
    d = sg.to_dict()
    for key in ("perimeter", "half_angle_deg", "num_vertices", "num_pieces", "num_nodes",
                "num_edges", "num_components", "nodes", "edges", "time_nodes", "time_edges"):
        assert key in d
    assert len(d["edges"]) == sg.num_edges
    sg.to_graphml(tmp_path / "g.graphml")
    assert (tmp_path / "g.graphml").stat().st_size > 100


def test_node_at_outside_is_none():
    sg = ir.switching_graph("builtin:rectangle", 10)
    assert sg.node_at(1.0, 1.5) is None
    assert sg.node_at(1.0, 4.0) is not None
    assert sg.node_at(1.0 + 6.0, 4.0 - 12.0) == sg.node_at(1.0, 4.0)  # taken mod L


@pytest.mark.parametrize("spec,alpha", [("builtin:blob-60", 20.0), ("builtin:gear-48", 15.0)])
def test_build_in_row_chunks_is_bit_identical(monkeypatch, spec, alpha):
    """Large polygons are processed in chunks of edge rows; the pieces, nodes and graph
    do not depend on the chunking."""
    from icr_regrasp.grasp import construction as grasps

    ref = ir.switching_graph(spec, alpha)
    monkeypatch.setattr(grasps, "_CHUNK", 7 * ir.load_shape(spec).n)   # 7 rows per chunk
    new = ir.switching_graph(spec, alpha)
    for name in ("cells", "kinds", "counts", "whole"):
        assert np.array_equal(getattr(ref.grasps, name), getattr(new.grasps, name))
    for name in ("local", "halfplanes"):
        assert np.array_equal(getattr(ref.grasps, name), getattr(new.grasps, name), equal_nan=True)
    assert np.array_equal(ref.nodes.piece_node, new.nodes.piece_node)
    assert sorted(ref.graph.edges(data=True)) == sorted(new.graph.edges(data=True))
