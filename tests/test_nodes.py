import numpy as np
import pytest
from oracle import grid_components
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

import icr_regrasp as ir
from icr_regrasp.grasp.nodes import _component_roots


def _partition_agrees(sg, labels, centres):
    """Every grid component lies in one node, and no node is split between two
    large grid components.  Samples near the boundary are skipped."""
    U, W = np.meshgrid(centres, centres, indexing="ij")
    nodes = sg.nodes_at(U, W)
    fc = labels > 0
    np.testing.assert_array_equal(nodes >= 0, fc)
    pairs = set(zip(labels[fc].tolist(), nodes[fc].tolist()))
    by_label, by_node = {}, {}
    for lab, nd in pairs:
        by_label.setdefault(lab, set()).add(nd)
        by_node.setdefault(nd, set()).add(lab)
    return by_label, by_node


@pytest.mark.parametrize("name,alpha", [("star-40", 15), ("gear-48", 20), ("blob-60", 15),
                                        ("regular-40", 10), ("star-128", 20)])
def test_partition_matches_sampled_grid(name, alpha):
    P = ir.load_shape(f"builtin:{name}")
    sg = ir.switching_graph(P, alpha)
    labels, c = grid_components(P.vertices, alpha, 700)
    by_label, by_node = _partition_agrees(sg, labels, c)
    # a grid component never spans two nodes (nodes do not touch in area)
    assert all(len(v) == 1 for v in by_label.values()), by_label
    # a node with a fat interior is one grid component; thin necks may split on a grid
    areas = sg.nodes.areas
    cell = (P.perimeter / 700) ** 2
    for nd, labs in by_node.items():
        if areas[nd] > 400 * cell:
            counts = [(labels == lab).sum() for lab in labs]
            assert sorted(counts)[-2:][0] * cell < 0.05 * areas[nd] or len(labs) == 1


def test_rectangle_nodes_are_the_four_pieces():
    sg = ir.switching_graph(ir.load_shape("builtin:rectangle"), 10)
    assert sg.num_nodes == 4 and sg.num_edges == 0 and sg.num_components == 4


def test_circle_node_wraps():
    # A regular 40-gon: the antipodal grasps form one band around the torus.
    sg = ir.switching_graph(ir.load_shape("builtin:regular-40"), 10)
    assert sg.num_nodes == 1
    assert sg.nodes.wraps.tolist() == [True]
    assert sg.graph.nodes[0]["u_arcs"] == [[0.0, sg.perimeter]]


def test_node_geometry_area():
    sg = ir.switching_graph(ir.load_shape("builtin:star-40"), 15)
    for v in range(sg.num_nodes):
        assert sg.nodes.node_geometry(v).area == pytest.approx(sg.nodes.areas[v], rel=1e-9)


@pytest.mark.parametrize("seed", range(20))
def test_component_roots_against_scipy(seed):
    """The vectorised union-find gives scipy's components (an independent oracle), each
    labelled by its smallest vertex."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    m = int(rng.integers(0, 2 * n))
    a, b = rng.integers(0, n, m), rng.integers(0, n, m)
    roots = _component_roots(n, a, b)
    k, lab = connected_components(coo_matrix((np.ones(m), (a, b)), shape=(n, n)), directed=False)
    # the same partition, and each label is the component's smallest vertex
    first = np.full(k, n)
    np.minimum.at(first, lab, np.arange(n))
    assert np.array_equal(roots, first[lab])
