"""The simulation experiment on the sweep's schedulers (icr_regrasp.experiments.sim_study): rows,
resume, the process pool, the margins at a plan's contacts, Wilson intervals."""

import math

import pytest

import icr_regrasp as ir
from icr_regrasp.experiments import sim_study
from icr_regrasp.experiments.sim_study import (
    SIM_ROW_FIELDS,
    SimStudy,
    plan_switch_margins,
    read_sim_results,
    sim_sweep,
    wilson_interval,
)
from icr_regrasp.sim import SimConfig

TINY = SimStudy(queries=2, noises=(0.0, 1e-3), ratios=(1.0,), objectives=("fewest",),
                config=SimConfig(disturb=False))


def test_rows_per_query_plan_and_level_and_resume_runs_only_what_is_missing(tmp_path, monkeypatch):
    out = tmp_path / "sim.csv"
    rows = sim_sweep(["builtin:star-40"], [20], study=TINY, out=out, scheduler="synchronous")
    assert len(rows) == 2 * TINY.rows_per_query == 4
    assert all(r["status"] == "ok" for r in rows) and {r["noise"] for r in rows} == {0.0, 1e-3}
    assert {r["seed"] for r in rows if r["query"] == 1} == {1}     # the query's common seed
    back = read_sim_results(out)
    assert [list(r) for r in back][0] == SIM_ROW_FIELDS and len(back) == 4
    assert [r["held"] for r in back] == [r["held"] for r in rows]
    # drop query 1's rows (a sweep cut short): resume runs that task only
    lines = out.read_text().splitlines()
    out.write_text("\n".join(lines[:3]) + "\n")
    calls = []
    real = sim_study.run_sim_task

    def counted(*args, **kw):
        calls.append(args[3])
        return real(*args, **kw)
    monkeypatch.setattr(sim_study, "run_sim_task", counted)
    again = sim_sweep(["builtin:star-40"], [20], study=TINY, out=out, resume=True,
                      scheduler="synchronous")
    assert calls == [1]
    assert [(r["query"], r["noise"], r["held"]) for r in again] == \
        [(r["query"], r["noise"], r["held"]) for r in rows]
    assert len(read_sim_results(out)) == 4


def test_the_process_pool_gives_the_rows_of_this_process():
    st = SimStudy(queries=1, noises=(3e-3,), ratios=(0.8,), objectives=("fewest",),
                  config=SimConfig(disturb=False))
    a = sim_sweep(["builtin:star-40"], [20], study=st, scheduler="synchronous")
    b = sim_sweep(["builtin:star-40"], [20], study=st, scheduler="processes", workers=1)
    drop = ("wall_time",)
    assert [{k: v for k, v in r.items() if k not in drop} for r in a] == \
        [{k: v for k, v in r.items() if k not in drop} for r in b]
    assert a[0]["mu_ratio"] == 0.8


def test_a_switch_margin_is_the_placement_error_its_two_grasps_tolerate():
    sg = ir.switching_graph("builtin:star-40", 20)
    plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    (k, t), *_ = plan_switch_margins(sg, plan)
    st = plan.steps[k]
    pos = {int(f): float(x) for f, x in plan.start.items()}
    for s in plan.steps[:k]:
        if s["kind"] == "align":
            pos.update(zip((int(f) for f in s["fingers"]), (float(v) for v in s["path"][-1])))
    keep, rel, at = pos[int(st["keep"])], pos[int(st["release"])], float(st["at"])
    P = sg.polygon
    # every corner of the L-infinity square of half-side 0.99 t keeps both grasps force closure
    for du in (-0.99 * t, 0.99 * t):
        for dw in (-0.99 * t, 0.99 * t):
            assert ir.is_force_closure(P, keep + du, rel + dw, 20.0)
            assert ir.is_force_closure(P, keep + du, at + dw, 20.0)


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(5, 10)
    assert lo == pytest.approx(0.2366, abs=1e-4) and hi == pytest.approx(0.7634, abs=1e-4)
    lo, hi = wilson_interval(10, 10)
    assert hi == 1.0 and lo == pytest.approx(0.7225, abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    assert math.isclose(sum(wilson_interval(3, 7)) / 2, (3 + 1.96 ** 2 / 2) / (7 + 1.96 ** 2))


@pytest.mark.parametrize("kw, message", [
    ({"noises": (float("nan"),)}, "noises must be finite numbers >= 0"),
    ({"ratios": (0.0,)}, "ratios must be finite positive numbers"),
    ({"supports": ("wall",)}, "supports must be some of"),
    ({"queries": 0}, "queries must be an integer >= 1"),
])
def test_bad_studies_are_refused(kw, message):
    with pytest.raises(ir.InvalidInputError, match=message):
        SimStudy(**kw)


def test_resume_without_out_and_a_foreign_csv_are_refused(tmp_path):
    with pytest.raises(ir.InvalidInputError, match="resume needs the CSV"):
        sim_sweep(["builtin:square"], [20], study=TINY, resume=True)
    other = tmp_path / "other.csv"
    other.write_text("shape,half_angle_deg,status\nsquare,20,ok\n")
    with pytest.raises(ir.InvalidInputError, match="not a simulation sweep's CSV"):
        sim_sweep(["builtin:square"], [20], study=TINY, out=other, resume=True,
                  scheduler="synchronous")
