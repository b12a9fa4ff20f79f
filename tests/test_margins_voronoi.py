"""The batched Voronoi search of many free edges (voronoi_margins) against the search of
one edge at a time (_switch), bit for bit."""

import math
from functools import lru_cache

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.core.errors import InvalidInputError
from icr_regrasp.margins import voronoi_batch as vb
from icr_regrasp.margins import voronoi_search as vs
from icr_regrasp.margins.result import certify
from icr_regrasp.medial.voronoi import linf_voronoi, linf_voronoi_many


@lru_cache(maxsize=None)
def graph(name, alpha):
    sg = ir.switching_graph(f"builtin:{name}", alpha)
    linf_voronoi_many(sg, range(sg.num_nodes))
    return sg


def _items(sg):
    return [(a, b, ax) for a, b, d in sg.graph.edges(data=True) for ax in d["axes"]]


def _per_edge(sg, items):
    """The search one edge at a time, certified in one batch."""
    out = {}
    for a, b, ax in items:
        out[(a, b, ax)] = vs._switch(sg, a, b, ax)
    certify(sg, list(out.values()))
    return out


def _same(r, q):
    """Bit for bit: value, point, centres, status and the stats but the time."""
    def key(x):
        st = {k: v for k, v in x.stats.items() if k != "seconds"}
        return repr((x.a, x.b, x.axis, x.value, x.kept, x.center_a, x.center_b, x.status,
                     sorted(st.items())))
    return key(r) == key(q)


@pytest.mark.parametrize("name,alpha", [("star-40", 10.0), ("star-40", 15.0), ("star-40", 20.0),
                                        ("regular-9", 15.0), ("regular-9", 20.0),
                                        ("star-128", 15.0), ("blob-256", 20.0),
                                        ("blob-300", 15.0), ("gear-200", 10.0)])
def test_batched_equals_per_edge(name, alpha):
    sg = graph(name, alpha)
    items = _items(sg)
    got = vs.voronoi_margins(sg, items)
    want = _per_edge(sg, items)
    assert list(got) == list(want)
    bad = [k for k in items if not _same(got[k], want[k])]
    assert not bad, bad[:5]
    assert all(got[k].stats["seconds"] >= 0 for k in items)


def test_batched_subsets_order_and_duplicates():
    sg = graph("gear-200", 10.0)
    items = _items(sg)
    rng = np.random.default_rng(3)
    pick = [items[i] for i in rng.choice(len(items), 40, replace=False)]
    got = vs.voronoi_margins(sg, pick + pick[:5])      # a repeated edge: one result
    assert list(got) == pick
    want = _per_edge(sg, pick)
    assert all(_same(got[k], want[k]) for k in pick)
    # each edge alone gives the same as in the batch (a few edges: one by one)
    for k in pick[:6]:
        one = vb.free_margins(sg, [k])
        certify(sg, list(one.values()))
        assert _same(one[k], got[k])
        assert _same(vs.voronoi_margins(sg, [k])[k], got[k])
        assert _same(vs.voronoi_switch(sg, *k), got[k])


def test_batched_reversed_and_default_axis():
    sg = graph("star-40", 15.0)
    items = _items(sg)
    flipped = [(b, a, ax) for a, b, ax in items]
    got = vs.voronoi_margins(sg, flipped)
    want = _per_edge(sg, flipped)
    assert all(_same(got[k], want[k]) for k in flipped)
    a, b, ax = next(k for k in items if k[2] == "u")
    r = vb.free_margins(sg, [(a, b, None)])[(a, b, None)]
    certify(sg, r)
    assert r.axis == "u" and _same(r, vs.voronoi_switch(sg, a, b, "u"))


def test_batched_empty_and_infeasible_items():
    sg = graph("regular-9", 15.0)
    assert vs.voronoi_margins(sg, []) == {}
    sg10 = graph("rectangle", 10.0)
    assert vs.voronoi_margins(sg10, []) == {}
    # an infeasible result keeps its stats and nan squares
    items = _items(sg)
    res = vs.voronoi_margins(sg, items)
    for r in res.values():
        if r.status == "infeasible":
            assert math.isnan(r.value) and r.stats["pairs"] >= 0


@pytest.mark.parametrize("search", [vs.voronoi_margins, vb.free_margins])
def test_batched_errors_as_per_edge(search):
    sg = graph("star-40", 15.0)
    items = _items(sg)
    a, b, ax = items[0]
    with pytest.raises(InvalidInputError, match="axis must be 'u' or 'w', not 'x'"):
        search(sg, items + [(a, b, "x")])
    non = next((x, y) for x in range(sg.num_nodes) for y in range(sg.num_nodes)
               if x != y and not sg.graph.has_edge(x, y))
    with pytest.raises(InvalidInputError, match=f"nodes {non[0]} and {non[1]} have no u-overlap"):
        search(sg, items + [(non[0], non[1], "u")])
    other = next(((x, y, z) for x, y, d in sg.graph.edges(data=True) for z in "uw"
                  if z not in d["axes"]), None)
    if other is not None:
        with pytest.raises(InvalidInputError, match=f"have no {other[2]}-overlap"):
            search(sg, items + [other])


@pytest.mark.parametrize("name,alpha", [("star-40", 15.0), ("gear-200", 20.0)])
def test_block_rows_are_the_branches(name, alpha):
    sg = graph(name, alpha)
    keys = [(v, ax) for v in range(sg.num_nodes) for ax in "uw"]
    rows, n = vb._block_rows(sg, keys)
    want = [linf_voronoi(sg, v).branches(ax) for v, ax in keys]
    assert n.tolist() == [len(w) for w in want]
    assert np.array_equal(rows, np.concatenate(want)) and rows.tobytes() == \
        np.concatenate(want).tobytes()


def test_first_max_and_ragged():
    owner, local = vb._ragged([2, 0, 3])
    assert owner.tolist() == [0, 0, 2, 2, 2] and local.tolist() == [0, 1, 0, 1, 2]
    best, first = vb._first_max(np.array([1.0, 3.0, 3.0, -np.inf, 2.0]),
                                np.array([0, 0, 0, 2, 2]), 3)
    assert best.tolist() == [3.0, -np.inf, 2.0] and first.tolist() == [1, -1, 4]
    b, f = vb._first_max(np.zeros(0), np.zeros(0, np.int64), 2)
    assert b.tolist() == [-np.inf, -np.inf] and f.tolist() == [-1, -1]


def test_hand_graph_keeps_the_per_edge_search():
    hsg = ir.switching_graph("builtin:star-40", 15, hand=ir.Hand(min_separation=5.0))
    items = [(a, b, None) for a, b in list(hsg.graph.edges)[:8]]
    got = vs.voronoi_margins(hsg, items)
    for (a, b, _), r in got.items():
        q = vs.voronoi_switch(hsg, a, b)
        assert (r.value, r.center_a, r.center_b, r.status) == (q.value, q.center_a,
                                                                q.center_b, q.status)


def test_batched_in_small_chunks(monkeypatch):
    sg = graph("gear-200", 10.0)
    items = _items(sg)
    whole = vs.voronoi_margins(sg, items)
    monkeypatch.setattr(vb, "_ROWS", 64)            # a few edges per chunk
    parts = vs.voronoi_margins(sg, items)
    assert list(parts) == list(whole)
    assert all(_same(parts[k], whole[k]) for k in items)


@pytest.mark.parametrize("name,alpha", [("blob-256", 10.0), ("star-40", 15.0)])
def test_restricted_diagrams_give_the_same_margins(name, alpha, monkeypatch):
    """Building only the pieces the search reads changes no result, batched or edge by edge."""
    on = ir.switching_graph(f"builtin:{name}", alpha)
    items = _items(on)
    got = vs.voronoi_margins(on, items)
    few = vs.voronoi_margins(ir.switching_graph(f"builtin:{name}", alpha), items[:3])
    monkeypatch.setattr(vs, "_RESTRICT", False)
    off = ir.switching_graph(f"builtin:{name}", alpha)
    want = vs.voronoi_margins(off, items)
    assert off.cache("voronoi_pieces") == {}
    if name == "blob-256":                  # some nodes need only some of their pieces
        assert on.cache("voronoi_pieces")
        assert all(d.pieces is not None for d in on.cache("voronoi_pieces").values())
    assert list(got) == list(want)
    assert all(_same(got[k], want[k]) for k in items)
    assert all(_same(few[k], want[k]) for k in items[:3])


def test_needed_pieces_meet_the_overlaps():
    sg = ir.switching_graph("builtin:blob-256", 10.0)
    items = _items(sg)
    need = vs.needed_pieces(sg, items)
    assert set(need) == {int(v) for a, b, _ in items for v in (a, b)}
    assert sum(map(len, need.values())) < sum(len(sg.nodes.node_pieces[v]) for v in need)
    # every branch the search reads lies in a needed piece
    for a, b, ax in items:
        arcs = sg.graph.edges[a, b][f"{ax}_overlap"]
        for v in (a, b):
            full = linf_voronoi(sg, v)
            rows = full.branches(ax)
            keep = np.zeros(len(rows), bool)
            for lo, hi in vs.split_at_seam(arcs, sg.perimeter):
                keep |= (rows[:, 1] >= lo) & (rows[:, 0] <= hi)
            assert np.isin(full.edge_piece[keep], need[v]).all()
    assert vs.needed_pieces(sg, [(0, 0, "u"), (items[0][0], items[0][1], "x")]) == {}
