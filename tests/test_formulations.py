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
    with open(tmp_path / "compare.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["formulation"] for r in rows} >= {"lp/CLARABEL", "voronoi", "erosion"}
    assert "uncert." in out and "certificates disagree" not in out
    assert {r["uncertified"] for r in rows if r["formulation"] == "lp/CLARABEL"} == {"False"}
    assert (tmp_path / "time_vs_n.png").stat().st_size > 1000


def test_compare_counts_uncertified_results():
    from formulations.compare import _uncertified

    sg = ir.switching_graph("builtin:star-40", 20)
    L = sg.perimeter
    r = ir.optimal_switch(sg, *next(iter(sg.graph.edges())))
    assert not _uncertified(r, L, 1e-9)
    r.stats["claimed"] = r.value + 1e-6 * L          # a value its squares do not certify
    assert _uncertified(r, L, 1e-9)
    r.stats["claimed"] = r.value
    r.stats["upper"] = r.value + 1e-6 * L            # a dual bound far above the value
    assert _uncertified(r, L, 1e-9)
    r.status = "optimal_inaccurate"
    assert _uncertified(r, L, 1e-9)


def test_compare_bad_reference(tmp_path, capsys):
    assert main(["--shapes", "builtin:star-40", "--formulations", "voronoi",
                 "--out", str(tmp_path)]) == 2
    assert "reference 'lp/CLARABEL' is not among" in capsys.readouterr().err
