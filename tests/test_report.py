"""The text tables: one margins table and one set of sweep tables, with and without a hand."""

import pytest

import icr_regrasp as ir
from icr_regrasp.viz.report import (
    HAND_MARGIN_FIELDS,
    MARGIN_FIELDS,
    format_margins,
    format_tables,
    margin_fields,
    margin_rows,
)


def test_the_margins_table_of_a_free_and_a_hand_graph():
    P = ir.load_shape("builtin:star-40")
    free = ir.switch_margins(ir.switching_graph(P, 15), method="voronoi")
    hand = ir.switch_margins(ir.switching_graph(P, 15, hand=ir.Hand({1: [(0.0, 400.0)]},
                                                                   min_separation=2.0)),
                             method="voronoi")
    assert margin_fields(free) == MARGIN_FIELDS and margin_fields(hand) == HAND_MARGIN_FIELDS
    rf, rh = margin_rows(free), margin_rows(hand)
    assert len(rf) == len(free) and all(len(r) == len(MARGIN_FIELDS) for r in rf)
    assert len(rh) == len(hand) and all(len(r) == len(HAND_MARGIN_FIELDS) for r in rh)
    tf = format_margins(rf, title="free").splitlines()
    th = format_margins(rh, title="hand").splitlines()
    assert "axis" in tf[1] and "keep" not in tf[1]
    assert "keep" in th[1] and "place" in th[1]
    assert len(tf) == len(rf) + 2 and len(th) == len(rh) + 2
    # without a certified ε the two ε cells are blank
    assert all(r[-5:-3] == ["", ""] for r in rf + rh)


def test_the_margins_table_has_the_certified_switch_epsilon():
    P = ir.load_shape("builtin:star-40")
    for hand in (None, ir.Hand({1: [(0.0, 400.0)]}, min_separation=2.0)):
        sg = ir.switching_graph(P, 15, hand=hand)
        res = ir.switch_margins(sg, method="voronoi")
        eps = ir.margins.certify_switches(sg)
        by_key = {sw.key: (lo, up) for sw, lo, up in zip(eps["switches"], eps["lower"], eps["upper"])}
        rows = margin_rows(res, epsilon=eps)
        fields = margin_fields(res)
        assert fields[-5:-3] == ["epsilon", "epsilon_upper"]
        for key, row in zip(res, rows):
            lo, up = by_key.get(key) or by_key[(key[1], key[0], sg.switch(*key).axis_b)]
            assert row[-5:-3] == [lo, up] and 0 < lo <= up
            # the gap closes unless the hand's separation binds (the bound ignores it)
            assert up <= lo + eps["gap"] or (hand is not None and not eps["converged"])
        lines = format_margins(rows, title="t").splitlines()
        head = lines[1].split()
        k = head.index("ε")
        assert head[k + 1: k + 3] == ["ε", "≤"]
        assert float(lines[2].split()[-4]) == pytest.approx(rows[0][-5], rel=1e-3)
        assert float(lines[2].split()[-3]) == pytest.approx(rows[0][-4], rel=1e-3)


def test_sweep_tables_of_graph_rows_and_of_hand_reach_rows():
    row = {"shape": "square", "n": 4, "half_angle_deg": 10.0, "num_nodes": 4, "num_edges": 0,
           "num_components": 4, "time_nodes": 0.001, "time_edges": 0.0002}
    assert format_tables([row]).startswith("Table I: half-angle 10°")
    reach = {"shape": "square", "half_angle_deg": 10.0, "link": 0.6, "separation": 0.0,
             "reach_mean": 0.5, "num_nodes": 12, "num_edges": 12, "queries": 20,
             "admissible": 10, "solvable": 8, "switches_median": 1.0, "switches_mean": 1.25,
             "extra_mean": 0.25, "robust_median": None, "switch_counts": "1:6 2:2",
             "status": "ok"}
    text = format_tables([reach])
    assert "hand reach, 20 random queries per shape" in text and "l/D" in text
