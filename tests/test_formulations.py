"""The formulations/ workbench: one interface, all formulations agree."""

import csv

import pytest

import icr_regrasp as ir
from formulations import Formulation, available
from formulations.compare import main
from formulations.erosion import erosion_switch


def test_available_lists_every_family():
    names = [f.name for f in available()]
    assert "lp/CLARABEL" in names and "linprog/HIGHS" in names
    assert "voronoi" in names and "erosion" in names


@pytest.mark.parametrize("family,solver", [("lp", "HIGHS"), ("linprog", "LINPROG"), ("voronoi", None)])
def test_formulations_agree_with_clarabel(family, solver):
    sg = ir.switching_graph("builtin:star-40", 20)
    edges = [(a, b, ax) for a, b, d in sg.graph.edges(data=True) for ax in d["axes"]][::3]
    ref = Formulation("lp/CLARABEL", "lp", "CLARABEL").solve(sg, edges)
    got = Formulation(f"{family}/{solver}", family, solver).solve(sg, edges)
    for e in edges:
        assert got[e].status == "optimal"
        assert abs(got[e].value - ref[e].value) <= 1e-9 * sg.perimeter, e


def test_erosion_bisection_brackets_the_optimum():
    sg = ir.switching_graph("builtin:star-40", 15)
    a, b, d = next(iter(sg.graph.edges(data=True)))
    ax = d["axes"][0]
    ref = ir.optimal_switch(sg, a, b, axis=ax)
    r = erosion_switch(sg, a, b, ax, rel=1e-7)
    assert r.value == pytest.approx(ref.value, abs=2e-7 * sg.perimeter)
    # the recovered centres are real squares of (almost) that size
    assert r.stats["certified"] >= r.value - 1e-6 * sg.perimeter


def test_compare_cli(tmp_path, capsys):
    rc = main(["--shapes", "builtin:star-40", "--half-angles", "20", "--sample", "4",
               "--solvers", "CLARABEL", "HIGHS", "--erosion-sample", "2", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0
    assert "all formulations agree" in out
    for name in ("lp/CLARABEL", "lp/HIGHS", "linprog/HIGHS", "voronoi", "erosion"):
        assert name in out
    rows = list(csv.DictReader(open(tmp_path / "compare.csv")))
    assert {r["formulation"] for r in rows} >= {"lp/CLARABEL", "voronoi", "erosion"}
    assert (tmp_path / "time_vs_n.png").stat().st_size > 1000


def test_compare_bad_reference(tmp_path, capsys):
    assert main(["--shapes", "builtin:star-40", "--formulations", "voronoi",
                 "--out", str(tmp_path)]) == 2
    assert "reference 'lp/CLARABEL' is not among" in capsys.readouterr().err
