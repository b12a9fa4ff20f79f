"""The simulation experiment on the sweep's schedulers (icr_regrasp.experiments.sim_study): rows,
resume, the process pool, the margins at a plan's contacts, Wilson intervals."""

import math

import pytest

import icr_regrasp as ir
from icr_regrasp.experiments import sim_study
from icr_regrasp.experiments.sim_study import (
    SIM_ROW_FIELDS,
    SimStudy,
    plan_switch_epsilons,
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
    ({"supports": ("wall",)}, "supports must be distinct values of"),
    ({"hands": ("free", "free")}, "hands must be distinct values of"),
    ({"hands": ("arcs",)}, r"hands must be distinct values of \('free', 'planar'\), got \('arcs',\)"),
    ({"design": "latin"}, "design must be one of"),
    ({"probes": "some"}, "probes must be one of"),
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


def test_one_factor_design_varies_one_level_at_a_time():
    st = SimStudy(noises=(0.0, 1e-3), ratios=(1.0, 0.6, 0.8), supports=("palm", "vertical"),
                  design="one-factor")
    assert st.runs() == [(0.0, 1.0, "palm"), (1e-3, 1.0, "palm"), (0.0, 0.6, "palm"),
                         (0.0, 0.8, "palm"), (0.0, 1.0, "vertical")]
    full = SimStudy(noises=(0.0, 1e-3), ratios=(1.0, 0.6, 0.8), supports=("palm", "vertical"))
    assert len(full.runs()) == 12 and set(st.runs()) <= set(full.runs())


def test_planar_hand_rows_probes_on_the_baseline_and_switch_columns(tmp_path):
    """Plans made for and simulated with the reference planar hand, beside free fingers; the
    baseline run alone is probed; per-switch ε and withstood line up with the switches."""
    st = SimStudy(queries=1, noises=(0.0, 3e-3), ratios=(1.0,), objectives=("fewest",),
                  hands=("free", "planar"), design="one-factor", probes="baseline")
    out = tmp_path / "sim.csv"
    rows = sim_sweep(["builtin:star-40"], [20], study=st, out=out, scheduler="synchronous")
    assert len(rows) == st.rows_per_query == 4
    assert [(r["hand"], r["noise"]) for r in rows] == [("free", 0.0), ("free", 3e-3),
                                                       ("planar", 0.0), ("planar", 3e-3)]
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows]
    for r in rows:
        k = len(r["switch_steps"].split())
        assert k == r["num_switches"] == len(r["switch_epsilons"].split())
        assert all(float(e) > 0 for e in r["switch_epsilons"].split())
        if r["noise"] == 0.0 and r["verdict"] != "unreachable":
            assert len(r["switch_withstood"].split()) == k      # probed
        else:
            assert r["switch_withstood"] == "" and r["withstood"] is None
    back = read_sim_results(out)
    assert [r["hand"] for r in back] == [r["hand"] for r in rows]
    # the planar hand's query is one the hand solves: start with fingers 1 and 2
    hand = ir.testing.planar_hand(ir.load_shape("builtin:star-40"))
    hg = ir.switching_graph("builtin:star-40", 20, hand=hand)
    r = rows[2]
    assert hg.node_at(r["start_u"], r["start_w"], pair=(1, 2)) is not None


def test_switch_epsilons_are_the_smaller_epsilon_of_the_two_grasps():
    sg = ir.switching_graph("builtin:star-40", 20)
    plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    eps = plan_switch_epsilons(sg.polygon, 20, plan)
    pos = {int(f): float(x) for f, x in plan.start.items()}
    want = []
    for k, st in enumerate(plan.steps):
        if st["kind"] == "align":
            f, g = st["fingers"]
            pos[f], pos[g] = st["path"][-1]
            continue
        c = pos[st["keep"]]
        want.append((k, min(ir.epsilon_quality(sg.polygon, 20, c, pos[st["release"]]),
                            ir.epsilon_quality(sg.polygon, 20, c, st["at"]))))
        del pos[st["release"]]
        pos[st["place"]] = st["at"]
    assert [k for k, _ in eps] == [k for k, _ in want]
    assert all(math.isclose(a, float(b), rel_tol=1e-12) for (_, a), (_, b) in zip(eps, want))
