"""Sweeps: Dask cluster vs synchronous, failures reported, resume after an interruption."""

import csv
import importlib
import json
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from conftest import L_SHAPE

import icr_regrasp as ir
from icr_regrasp.cli import main
from icr_regrasp.experiments import hand_reach, hand_specs, inputs, schedulers, tasks
from icr_regrasp.experiments import results as res
from icr_regrasp.viz.report import format_tables

# the sweep module: run_task and run_reach_task are looked up there when a sweep makes its tasks,
# so a test replaces them on it
sw = importlib.import_module("icr_regrasp.experiments.sweep")

BOWTIE = ("bowtie", [[0, 0], [1, 1], [1, 0], [0, 1]])
SHAPES = ["builtin:square", "builtin:star-32", ("lshape", L_SHAPE), "builtin:gear-32"]
ANGLES = [10.0, 20.0]
COUNTS = ("n", "num_nodes", "num_edges", "num_components")


@pytest.fixture(scope="module")
def client():
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=50)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def _expected(spec, angle):
    """The library's own graph for one pair, built directly (no sweep machinery)."""
    P = ir.Polygon(spec[1], name=spec[0]) if isinstance(spec, tuple) else ir.load_shape(spec)
    return ir.switching_graph(P, angle).table_row()


def test_cluster_and_synchronous_agree_and_failures_are_reported(client, tmp_path):
    shapes = SHAPES + [BOWTIE]
    dist = ir.sweep(shapes, ANGLES, client=client, retries=1, out=tmp_path / "d.csv")
    sync = ir.sweep(shapes, ANGLES, scheduler="synchronous", retries=1)
    assert [(r["shape"], r["half_angle_deg"]) for r in dist] == \
        [(r["shape"], r["half_angle_deg"]) for r in sync]
    assert len(dist) == len(shapes) * len(ANGLES)
    for d, s in zip(dist, sync):
        assert [d[k] for k in COUNTS + ("status",)] == [s[k] for k in COUNTS + ("status",)]
    for spec, d in zip([s for s in shapes for _ in ANGLES], dist):
        if spec is BOWTIE:
            assert d["status"] == "failed" and d["num_nodes"] is None
            assert "InvalidPolygonError" in d["error"] and "not simple" in d["error"]
            assert "not retried" in d["error"]   # bad input fails the same way every time
        else:
            ref = _expected(spec, d["half_angle_deg"])
            assert [d[k] for k in COUNTS] == [ref[k] for k in COUNTS] and d["status"] == "ok"
            assert d["time_nodes"] > 0 and d["time_edges"] > 0
    on_disk = res.read_results(tmp_path / "d.csv")
    assert sorted((r["shape"], r["half_angle_deg"], r["num_edges"], r["status"]) for r in on_disk) == \
        sorted((r["shape"], r["half_angle_deg"], r["num_edges"], r["status"]) for r in dist)


def test_a_task_failing_once_is_retried_on_the_cluster(client, tmp_path, monkeypatch):
    marker = tmp_path / "failed-once"
    real = sw.run_task

    def flaky(name, vertices, angle, margins=False, **limits):  # pickled by value for the workers
        import os

        if name == "star-32" and not os.path.exists(marker):
            open(marker, "w").close()
            raise RuntimeError("transient worker trouble")
        return real(name, vertices, angle, margins, **limits)

    monkeypatch.setattr(sw, "run_task", flaky)
    rows = ir.sweep(["builtin:star-32", "builtin:square"], [15.0], client=client, retries=1)
    assert marker.exists() and [r["status"] for r in rows] == ["ok", "ok"]

    def always(name, vertices, angle, margins=False, **limits):
        raise RuntimeError(f"broken {name}")

    monkeypatch.setattr(sw, "run_task", always)
    rows = ir.sweep(["builtin:square"], [15.0], client=client, retries=2)
    assert rows[0]["status"] == "failed"
    assert rows[0]["error"] == "RuntimeError: broken square (after 3 attempts)"


def test_own_local_cluster(tmp_path):
    rows = ir.sweep(["builtin:star-32", "builtin:square"], [10.0], workers=2)
    assert [r["num_components"] for r in rows] == \
        [_expected(s, 10.0)["num_components"] for s in ("builtin:star-32", "builtin:square")]


def test_synchronous_retries(monkeypatch):
    calls = []
    real = sw.run_task

    def flaky(name, vertices, angle, margins=False, **limits):
        calls.append(name)
        if calls.count(name) == 1:
            raise RuntimeError("first try fails")
        return real(name, vertices, angle, margins, **limits)

    monkeypatch.setattr(sw, "run_task", flaky)
    rows = ir.sweep(["builtin:square"], [10.0], scheduler="synchronous", retries=1)
    assert rows[0]["status"] == "ok" and calls == ["square", "square"]
    calls.clear()
    rows = ir.sweep(["builtin:square"], [10.0], scheduler="synchronous", retries=0)
    assert rows[0]["status"] == "failed"
    assert rows[0]["error"] == "RuntimeError: first try fails (after 1 attempt)"


def _pairs(path):
    with open(path, newline="") as fh:
        return [(r["shape"], float(r["half_angle_deg"]), r["status"]) for r in csv.DictReader(fh)]


def test_interrupted_sweep_resumes_with_only_the_missing_rows(tmp_path, monkeypatch):
    out = tmp_path / "results.csv"
    real = sw.run_task
    calls = []

    def interrupt_third(name, vertices, angle, margins=False, **limits):
        calls.append((name, angle))
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(name, vertices, angle, margins, **limits)

    monkeypatch.setattr(sw, "run_task", interrupt_third)
    shapes = ["builtin:square", "builtin:star-32", "builtin:triangle"]
    with pytest.raises(KeyboardInterrupt):
        ir.sweep(shapes, ANGLES, out=out, scheduler="synchronous")
    assert _pairs(out) == [("square", 10.0, "ok"), ("square", 20.0, "ok")]  # nothing lost
    with open(out, "a") as fh:  # a row cut short by a hard kill
        fh.write("star-32,32,554.7,10.0,3")

    def counting(name, vertices, angle, margins=False, **limits):
        calls.append((name, angle))
        return real(name, vertices, angle, margins, **limits)

    calls.clear()
    monkeypatch.setattr(sw, "run_task", counting)
    rows = ir.sweep(shapes, ANGLES, out=out, resume=True, scheduler="synchronous")
    assert sorted(calls) == [("star-32", 10.0), ("star-32", 20.0),
                             ("triangle", 10.0), ("triangle", 20.0)]
    assert [(r["shape"], r["half_angle_deg"]) for r in rows] == \
        [(s, a) for s in ("square", "star-32", "triangle") for a in ANGLES]
    assert sorted(_pairs(out)) == sorted((r["shape"], r["half_angle_deg"], "ok") for r in rows)
    # resuming a complete file runs nothing
    calls.clear()
    again = ir.sweep(shapes, ANGLES, out=out, resume=True, scheduler="synchronous")
    assert calls == [] and [r["num_edges"] for r in again] == [r["num_edges"] for r in rows]


def test_resume_runs_failed_rows_again_and_keeps_other_rows(tmp_path, monkeypatch):
    out = tmp_path / "r.csv"
    monkeypatch.setattr(sw, "run_task", lambda *a, **k: (_ for _ in ()).throw(OSError("disk")))
    ir.sweep(["builtin:square"], [10.0], out=out, scheduler="synchronous", retries=0)
    assert _pairs(out) == [("square", 10.0, "failed")]
    monkeypatch.undo()
    ir.sweep(["builtin:triangle"], [10.0], out=tmp_path / "other.csv", scheduler="synchronous")
    with open(out, "a") as fh, open(tmp_path / "other.csv") as other:
        fh.write(other.read().splitlines()[1] + "\n")  # a row of another shape
    rows = ir.sweep(["builtin:square"], [10.0], out=out, resume=True, scheduler="synchronous")
    assert rows[0]["status"] == "ok"
    assert sorted(_pairs(out)) == [("square", 10.0, "ok"), ("triangle", 10.0, "ok")]


def test_without_resume_the_file_is_replaced(tmp_path):
    out = tmp_path / "r.csv"
    out.write_text("junk\n")
    ir.sweep(["builtin:square"], [10.0], out=out, scheduler="synchronous")
    assert _pairs(out) == [("square", 10.0, "ok")]


def test_specs_folders_and_families(tmp_path):
    (tmp_path / "good.wkt").write_text("POLYGON ((0 0, 4 0, 4 1, 1 1, 1 3, 0 3, 0 0))")
    (tmp_path / "broken.json").write_text("{not json")
    rows = ir.sweep([tmp_path, "builtin:star"], [15.0], sizes=[16, 24], scheduler="synchronous")
    assert [r["shape"] for r in rows] == ["broken", "good", "star-16", "star-24"]
    broken = rows[0]
    assert broken["status"] == "failed" and "ShapeFileError" in broken["error"]
    assert rows[1]["num_nodes"] == _expected(("good", L_SHAPE), 15.0)["num_nodes"]
    assert [r["n"] for r in rows[2:]] == [16, 24]


@pytest.mark.parametrize("kwargs, match", [
    (dict(shapes=["builtin:nope-3"]), "unknown built-in shape"),
    (dict(shapes=["/no/such/dir"]), "no such shape file or folder"),
    (dict(shapes=["builtin:square", ("square", [[0, 0], [1, 0], [0, 1]])]), "share the name"),
    (dict(half_angles=[95]), r"in \(0, 90\)"),
    (dict(half_angles=[]), "at least one half-angle"),
    (dict(resume=True), "resume needs"),
    (dict(retries=-1), "retries must be"),
    (dict(shapes=[42]), "a sweep shape is"),
])
def test_bad_arguments(kwargs, match):
    args = dict(shapes=["builtin:square"], half_angles=[10.0], scheduler="synchronous") | kwargs
    with pytest.raises(ir.InvalidInputError, match=match):
        ir.sweep(args.pop("shapes"), args.pop("half_angles"), **args)


# ------------------------------------------------------------------ margins
def _fake_switch(monkeypatch, values=None, error=None):
    def switch_margins(sg, **kw):
        if error:
            raise error
        return {(0, k, "u"): types.SimpleNamespace(value=v, status=st) for k, (v, st) in enumerate(values)}

    monkeypatch.setattr(tasks, "switch_margins", switch_margins)


def test_margin_statistics(monkeypatch):
    _fake_switch(monkeypatch, [(0.5, "optimal"), (0.1, "optimal_inaccurate"), (0.3, "optimal"),
                               (0.0, "infeasible"), (0.9, "optimal")])
    r = ir.sweep(["builtin:star-32"], [20.0], scheduler="synchronous", margins=True)[0]
    assert (r["num_switches"], r["margin_infeasible"]) == (4, 1)
    assert (r["margin_min"], r["margin_median"], r["margin_max"]) == (0.1, 0.4, 0.9)
    assert r["margin_status"] == "ok" and r["time_margins"] >= 0 and r["status"] == "ok"


def test_margins_failing(monkeypatch):
    _fake_switch(monkeypatch, error=ir.SolverError("CLARABEL failed"))
    r = ir.sweep(["builtin:star-32"], [20.0], scheduler="synchronous", margins=True)[0]
    assert r["status"] == "failed" and r["num_nodes"] == _expected("builtin:star-32", 20.0)["num_nodes"]
    assert r["error"] == "margins: SolverError: CLARABEL failed"


def test_real_margins_match_switch_margins():
    from icr_regrasp.margins import switch_margins

    r = ir.sweep(["builtin:star-32"], [20.0], scheduler="synchronous", margins=True)[0]
    vals = [x.value for x in switch_margins(ir.switching_graph("builtin:star-32", 20.0)).values()
            if x.status != "infeasible"]
    assert r["num_switches"] == len(vals)
    assert r["margin_min"] == pytest.approx(min(vals)) and r["margin_max"] == pytest.approx(max(vals))


# ------------------------------------------------------------------ CLI and tables
def test_cli_sweep(tmp_path, capsys):
    out, plots = tmp_path / "res.csv", tmp_path / "plots"
    rc = main(["sweep", "--shapes", "builtin:star", "builtin:square", "--sizes", "16", "32",
               "--half-angles", "10", "20", "--synchronous", "--out", str(out),
               "--plots", str(plots), "--no-progress"])
    text = capsys.readouterr().out
    assert rc == 0 and "Table I: half-angle 10°" in text and "Table II: half-angle 20°" in text
    assert "6 rows (6 ok, 0 failed)" in text
    assert len(res.read_results(out)) == 6
    assert sorted(p.name for p in plots.iterdir()) == ["counts_vs_angle.png", "counts_vs_n.png",
                                                       "time_vs_n.png"]
    rc = main(["sweep", "--shapes", "builtin:square", "--half-angles", "10", "--synchronous",
               "--out", str(out), "--resume", "--no-progress"])
    assert rc == 0 and "1 rows (1 ok, 0 failed)" in capsys.readouterr().out


@pytest.mark.parametrize("argv, match", [
    (["--shapes", "builtin:square", "--resume"], "--resume needs --out"),
    (["--shapes", "nowhere.json"], "no such shape file"),
])
def test_cli_sweep_errors(argv, match, capsys):
    assert main(["sweep", *argv, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv, match", [
    (["--shapes", "builtin:square", "--workers", "2", "--synchronous"], "not allowed with"),
    (["--half-angles", "10"], "required"),
])
def test_cli_sweep_usage_errors(argv, match, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["sweep", *argv])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and match in err and len(err.strip().splitlines()) == 1


def test_format_tables_shows_failures():
    rows = ir.sweep(["builtin:square", BOWTIE], [10.0], scheduler="synchronous", retries=0)
    text = format_tables(rows, margins=True)
    assert "square" in text and "bowtie" in text and "FAILED: InvalidPolygonError" in text
    assert "t*min/L" in text


# ---------------------------------------------------------------- hardening
def test_a_second_writer_on_one_out_is_refused(tmp_path, capsys):
    out = tmp_path / "r.csv"
    first = res.OutputLock(out)              # a sweep is running on r.csv
    try:
        with pytest.raises(ir.OutputLockedError, match="another sweep is writing"):
            ir.sweep(["builtin:square"], [10.0], out=out, scheduler="synchronous")
        with pytest.raises(ir.OutputLockedError):   # resume reads under the lock too
            ir.sweep(["builtin:square"], [10.0], out=out, resume=True, scheduler="synchronous")
        code = main(["sweep", "--shapes", "builtin:square", "--synchronous", "--no-progress",
                     "--out", str(out)])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and "another sweep is writing" in err
    finally:
        first.release()
    rows = ir.sweep(["builtin:square"], [10.0], out=out, scheduler="synchronous")
    assert rows[0]["status"] == "ok" and not (tmp_path / "r.csv.lock").exists()


def test_two_concurrent_sweeps_never_lose_rows(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "r.csv"
    cmd = [sys.executable, "-m", "icr_regrasp", "sweep", "--shapes", "builtin:star",
           "--sizes", "16", "24", "32", "40", "--half-angles", "10", "15", "20", "--synchronous",
           "--no-progress", "--out", str(out)]
    procs = [subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    codes = sorted(c for c, _ in results)
    assert codes in ([0, 0], [0, 2])
    for c, err in results:
        assert "Traceback" not in err
        if c == 2:
            assert "another sweep is writing" in err and err.count("\n") == 1
    assert len(res.read_results(out)) == 12


@pytest.mark.parametrize("content, match", [
    ("0,0\n1,0\n0,1\n", "is not a sweep's CSV"),                          # the user's shape CSV
    (b"\x89PNG\r\n\x1a\n\x00\x00", "not UTF-8 text"),                      # binary
    ("shape,half_angle_deg,status\n\x00x,1,ok\n", "binary data"),
])
def test_resume_refuses_a_file_that_is_not_a_sweep_csv(tmp_path, content, match):
    out = tmp_path / "r.csv"
    (out.write_bytes if isinstance(content, bytes) else out.write_text)(content)
    before = out.read_bytes()
    with pytest.raises(ir.ShapeFileError, match=match):
        ir.sweep(["builtin:square"], [10.0], out=out, resume=True, scheduler="synchronous")
    assert out.read_bytes() == before   # untouched


def test_resume_of_an_empty_file_runs_everything(tmp_path):
    out = tmp_path / "r.csv"
    out.write_text("")
    rows = ir.sweep(["builtin:square"], [10.0], out=out, resume=True, scheduler="synchronous")
    assert rows[0]["status"] == "ok" and len(res.read_results(out)) == 1


def test_resume_survives_bad_rows_and_huge_fields(tmp_path):
    out = tmp_path / "r.csv"
    ir.sweep(["builtin:square", "builtin:triangle"], [10.0], out=out, scheduler="synchronous")
    with open(out, "a") as fh:
        fh.write("star-32,,,,,,,,,,,,,,,,ok,\n")                      # missing fields
        fh.write("star-32,x,y,10.0,a,b,c,,,,,,,,,,ok,\n")              # non-numeric fields
        fh.write(",,,,,,,,,,,,,,,,ok,\n")                              # no shape
        fh.write("big," + "9" * 200_000 + ",,,,,,,,,,,,,,,failed,\n")   # a huge field
    for _ in range(2):   # a bad row never re-crashes a later resume
        rows = ir.sweep(["builtin:square", "builtin:triangle", "builtin:star-32"], [10.0],
                        out=out, resume=True, scheduler="synchronous")
        assert [r["status"] for r in rows] == ["ok", "ok", "ok"]
    assert sorted(r["shape"] for r in res.read_results(out)) == ["square", "star-32", "triangle"]


def test_bad_input_is_not_retried(monkeypatch):
    calls = []
    real = tasks.switching_graph

    def counting(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(tasks, "switching_graph", counting)
    big = ("big", ir.load_shape("builtin:star-40").vertices.tolist())
    rows = ir.sweep([BOWTIE, big], [10.0],
                    scheduler="synchronous", retries=2, max_edges=30)
    assert [r["status"] for r in rows] == ["failed", "failed"]
    assert all("not retried" in r["error"] for r in rows)
    assert "max_edges=30" in rows[1]["error"] and calls == [1]   # one attempt, not 3


def test_work_limit_gives_a_failed_row_before_building():
    rows = ir.sweep(["builtin:star-64"], [20.0], scheduler="synchronous", max_work=10)
    assert rows[0]["status"] == "failed" and "pass max_work=" in rows[0]["error"]


def test_out_folder_and_workers_are_refused(tmp_path):
    with pytest.raises(ir.InvalidInputError, match="is a folder"):
        ir.sweep(["builtin:square"], [10.0], out=tmp_path, scheduler="synchronous")
    assert not list(tmp_path.glob("*.tmp"))


# ------------------------------------------------------------ a plain install: no Dask, no tqdm
@pytest.fixture
def no_dask_no_tqdm(monkeypatch):
    """Make dask, distributed and tqdm unimportable, as after a plain ``pip install .``."""
    for name in ("dask", "dask.distributed", "distributed", "tqdm", "tqdm.auto"):
        monkeypatch.setitem(__import__("sys").modules, name, None)
    assert not schedulers.have_dask()


def test_sweep_runs_on_a_process_pool_without_dask(no_dask_no_tqdm, tmp_path, capsys,
                                                    monkeypatch):
    import sys

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)   # the counter shows on terminals
    shapes = ["builtin:square", "builtin:star-32", BOWTIE]
    rows = ir.sweep(shapes, ANGLES, retries=1, progress=True, out=tmp_path / "p.csv")
    sync = ir.sweep(shapes, ANGLES, scheduler="synchronous", retries=1)
    assert [[r[k] for k in COUNTS + ("shape", "status")] for r in rows] == \
        [[r[k] for k in COUNTS + ("shape", "status")] for r in sync]
    bow = [r for r in rows if r["shape"] == "bowtie"]
    assert all(r["status"] == "failed" and "not retried" in r["error"] for r in bow)
    assert "sweep 6/6" in capsys.readouterr().err          # the plain counter stands in for tqdm
    assert len(res.read_results(tmp_path / "p.csv")) == len(rows)
    again = ir.sweep(shapes, ANGLES, scheduler="processes", workers=1, retries=0)
    assert [r["num_nodes"] for r in again] == [r["num_nodes"] for r in rows]


def test_dask_scheduler_without_dask_says_what_to_install(no_dask_no_tqdm):
    with pytest.raises(ir.InvalidInputError, match=r"needs Dask: pip install 'icr_regrasp\[sweep\]'"):
        ir.sweep(["builtin:square"], [10.0], scheduler="tcp://127.0.0.1:8786")
    with pytest.raises(ir.InvalidInputError, match="workers must be an integer >= 1"):
        ir.sweep(["builtin:square"], [10.0], workers=0)


def test_duplicate_angles_are_one_row():
    rows = ir.sweep(["builtin:square"], [10, 10.0, 20], scheduler="synchronous")
    assert [r["half_angle_deg"] for r in rows] == [10.0, 20.0]


def test_unreachable_scheduler_is_bad_input():
    with pytest.raises(ir.InvalidInputError, match="cannot reach the Dask scheduler"):
        ir.sweep(["builtin:square"], [10.0], scheduler="tcp://127.0.0.1:9")


def test_dask_sweep_interrupted_by_sigint_to_the_parent_is_quiet(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "r.csv"
    cmd = [sys.executable, "-m", "icr_regrasp", "sweep", "--shapes", "builtin:blob", "--sizes",
           "200", "300", "400", "500", "600", "700", "800", "900", "--half-angles", "10", "15",
           "20", "--workers", "1", "--no-progress", "--margins", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if out.exists() and len(out.read_text().splitlines()) >= 2:   # one row finished
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)   # to the parent only, not to its workers
    err = proc.communicate(timeout=120)[1]
    assert "Traceback" not in err, err
    if proc.returncode == 130:
        assert err.splitlines()[-1] == "icr-regrasp: interrupted" and len(err.splitlines()) <= 2
    assert res.read_results(out)   # the finished rows are kept


def test_cli_sweep_without_dask(no_dask_no_tqdm, capsys, tmp_path):
    rc = main(["sweep", "--shapes", "builtin:square", "builtin:star-32", "--half-angles", "10", "20",
               "--no-progress", "--out", str(tmp_path / "s.csv")])
    out, err = capsys.readouterr()
    assert rc == 0 and "Table I: half-angle 10°" in out and "Table II: half-angle 20°" in out
    assert "4 rows (4 ok, 0 failed)" in out and err == ""
    rc = main(["sweep", "--shapes", "builtin:square", "--scheduler", "tcp://127.0.0.1:8786"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "pip install 'icr_regrasp[sweep]'" in err


def test_name_clash_says_how_to_resolve_it(tmp_path):
    (tmp_path / "star-32.json").write_text(json.dumps(ir.load_shape("builtin:star-32").to_dict()))
    with pytest.raises(ir.InvalidInputError,
                       match=r"share the name\(s\) \['star-32'\].*give each shape once"):
        inputs.resolve_shapes([str(tmp_path), "builtin:star"], sizes=[32])


def test_tables_and_sweep_number_the_tables_alike(capsys):
    assert main(["tables", "--shapes", "builtin:square", "--half-angles", "20", "10"]) == 0
    tables = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("Table")]
    assert main(["sweep", "--shapes", "builtin:square", "--half-angles", "20", "10",
                 "--synchronous", "--no-progress"]) == 0
    swept = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("Table")]
    assert tables == swept == ["Table I: half-angle 20°", "Table II: half-angle 10°"]


# ------------------------------------------------------------------ the hand-reach experiment
HSHAPES = ["builtin:star-40", "builtin:rectangle"]
HANDS = "links=0.4,0.7 sep=0,0.1"


def _untimed(rows):
    return [{k: v for k, v in r.items() if not k.startswith("time_")} for r in rows]


def _hand_sweep(**kw):
    args = dict(hands=HANDS, queries=24, seed=3, robust=False, scheduler="synchronous") | kw
    return ir.sweep(args.pop("shapes", HSHAPES), args.pop("angles", [15.0]), **args)


@pytest.mark.parametrize("spec", [
    "links=0.4,0.7 sep=0,0.1", ["links=0.4,0.7", "sep=0,0.1"], "links=0.4,0.7;sep=0,0.1;gap=0.15",
    {"links": [0.4, 0.7], "sep": [0, 0.1]}, {"links": ["0.4", 0.7, 0.4], "sep": ["0", "0.1"]},
])
def test_hand_family_spellings(spec):
    labels = [h.label for h in hand_specs.hand_family(spec)]
    assert labels == ["free", "l=0.4D d=0L gap=0.15D", "l=0.7D d=0L gap=0.15D",
                      "l=0.4D d=0.1L gap=0.15D", "l=0.7D d=0.1L gap=0.15D"]
    specs = hand_specs.hand_family(spec)
    assert hand_specs.hand_family(specs) == specs
    assert hand_specs.hand_family(specs[1:]) == specs   # the free hand is added


@pytest.mark.parametrize("spec, match", [
    ("sep=0.1", "give the link lengths"),
    ("links=0.4 foo=1", r"unknown key\(s\) \['foo'\]"),
    ("links=0.4,x", "links must be numbers, got 'x'"),
    ("links=0,0.4", "each links must be > 0, got '0'"),
    ("links=nan", "each links must be > 0"),
    ("links=0.4 sep=0.34", r"each sep must be in \[0, 1/3\), got '0.34'"),
    ("links=0.4 sep=-0.1", r"each sep must be in \[0, 1/3\)"),
    ("links=0.4 gap=0.1,0.2", "give one gap"),
    ("links=0.4 links=0.5", "'links' is given twice"),
    ("links", "is not KEY=V1,V2"),
    ("links=", "is not KEY=V1,V2"),
    (42, "hands must be a spec string"),
    ({"links": []}, "give at least one links"),
    ({"links": [True]}, "each links must be > 0"),
])
def test_bad_hand_family(spec, match):
    with pytest.raises(ir.InvalidInputError, match=match):
        hand_specs.hand_family(spec)
    with pytest.raises(ir.InvalidInputError, match=match):
        ir.sweep(["builtin:square"], [15.0], hands=spec, scheduler="synchronous")


@pytest.mark.parametrize("kwargs, match", [
    (dict(queries=0), "queries must be an integer >= 1"),
    (dict(queries=2.5), "queries must be an integer >= 1"),
    (dict(seed=-1), "seed must be an integer >= 0"),
    (dict(margins=True), "margins go with the graph sweep"),
])
def test_bad_hand_sweep_arguments(kwargs, match):
    with pytest.raises(ir.InvalidInputError, match=match):
        _hand_sweep(**kwargs)


def test_hand_rows_count_the_queries_of_each_hand():
    rows = _hand_sweep()
    assert [(r["shape"], r["hand"]) for r in rows] == [
        (s, h.label) for s in ("star-40", "rectangle") for h in hand_specs.hand_family(HANDS)]
    for r in rows:
        assert r["status"] == "ok" and r["queries"] == 24 and r["seed"] == 3
        assert 0 <= r["solvable"] <= r["admissible"] <= r["queries"]
        assert r["robust_status"] == "" and r["robust_median"] is None   # not asked for
        counts = [int(c) for k, c in (x.split(":") for x in r["switch_counts"].split())]
        assert sum(counts) == r["solvable"]
        if r["solvable"]:
            assert r["switches_max"] == max(int(x.split(":")[0]) for x in r["switch_counts"].split())
    free = [r for r in rows if r["hand"] == "free"]
    assert all(r["admissible"] == r["queries"] and r["reach_mean"] == 1.0 and r["link"] is None
               for r in free)
    # the free fingers' plans need no switch beyond the free fingers' breadth-first count
    assert all(r["extra_counts"] == f"0:{r['solvable']}" for r in free if r["solvable"])
    assert all(r["extra_median"] >= 0 for r in rows if r["solvable"])
    star = {r["hand"]: r for r in rows if r["shape"] == "star-40"}
    # a longer link reaches more; a separation only removes grasps and switches
    assert star["l=0.7D d=0L gap=0.15D"]["reach_mean"] > star["l=0.4D d=0L gap=0.15D"]["reach_mean"]
    assert star["l=0.7D d=0.1L gap=0.15D"]["solvable"] <= star["l=0.7D d=0L gap=0.15D"]["solvable"]
    assert star["l=0.7D d=0L gap=0.15D"]["solvable"] <= star["free"]["solvable"]
    assert star["l=0.7D d=0L gap=0.15D"]["solvable"] > 0
    assert _untimed(_hand_sweep()) == _untimed(rows)          # seeded: the same queries, the same answers
    other = _hand_sweep(seed=4)
    assert [r["switch_counts"] for r in other] != [r["switch_counts"] for r in rows]


def test_hand_rows_agree_with_the_planner_query_by_query():
    """Independent of the sweep's shortcut (components): plan every query and count the plans."""
    P = ir.load_shape("builtin:star-40")
    G = ir.switching_graph(P, 15.0).grasps
    starts, goals = hand_reach.draw_queries(G, 24, seed=3, name="star-40@15.0")
    assert np.all(G.locate(starts[:, 0], starts[:, 1]) >= 0)
    assert np.all(G.locate(goals[:, 0], goals[:, 1]) >= 0)
    rows = {r["hand"]: r for r in _hand_sweep(shapes=["builtin:star-40"])}
    free = ir.switching_graph(P, 15.0)
    for spec in hand_specs.hand_family(HANDS):
        hand = hand_specs.make_hand(P, spec)
        hg = ir.switching_graph(P, 15.0, hand=hand)
        switches, extra = [], []
        for s, g in zip(starts, goals):
            try:
                k = ir.plan_regrasp(hg, {1: s[0], 2: s[1]}, tuple(g)).num_switches
            except ir.NoRegraspSequence:
                continue
            switches.append(k)
            extra.append(k - ir.plan_regrasp(free, tuple(s), tuple(g)).num_switches)
        r = rows[spec.label]
        assert r["solvable"] == len(switches), spec.label
        if switches:
            assert r["switches_median"] == np.median(switches)
            assert r["switches_mean"] == pytest.approx(np.mean(switches))
            assert r["extra_mean"] == pytest.approx(np.mean(extra)) and min(extra) >= 0
            assert r["extra_counts"] == hand_reach._histogram(extra)
        assert (r["num_nodes"], r["num_edges"]) == (hg.num_nodes, hg.num_edges)
        assert r["reach_mean"] == pytest.approx(np.mean([hand.reach_fraction(f) for f in (1, 2, 3)]))


def test_make_hand_places_the_bases_around_the_object():
    P = ir.load_shape("builtin:star-40")
    h = hand_specs.make_hand(P, hand_specs.HandSpec(0.5, 0.05, 0.2))
    kin = h.kinematics
    assert h.min_separation == pytest.approx(0.05 * P.perimeter)
    assert all(np.allclose(lk, [0.5 * P.diameter] * 2) for lk in kin.links)
    shp = P.to_shapely()
    c = np.array(shp.centroid.coords[0])
    R = np.max(np.linalg.norm(P.vertices - c, axis=1))
    dist = np.linalg.norm(np.asarray(kin.bases) - c, axis=1)
    assert np.allclose(dist, R + 0.2 * P.diameter)
    ang = np.degrees(np.arctan2(*(np.asarray(kin.bases) - c)[:, ::-1].T))
    assert np.allclose(ang, hand_specs.BASE_ANGLES_DEG)
    assert hand_specs.make_hand(P, hand_specs.HandSpec(None)).is_free


def test_robust_column():
    rows = _hand_sweep(shapes=["builtin:star-40"], hands="links=0.7", robust=True, queries=12)
    free, planar = rows
    assert free["robust_status"] == "ok" and free["robust_count"] > 0
    P = ir.load_shape("builtin:star-40")
    G = ir.switching_graph(P, 15.0).grasps
    starts, goals = hand_reach.draw_queries(G, 12, seed=3, name="star-40@15.0")
    hg = ir.switching_graph(P, 15.0, hand=ir.Hand.free())
    ms = []
    for s, g in zip(starts, goals):
        try:
            plan = ir.plan_regrasp(hg, {1: s[0], 2: s[1]}, tuple(g), objective="robust")
        except ir.NoRegraspSequence:
            continue
        if plan.robustness is not None:
            ms.append(plan.robustness / P.perimeter)
    assert free["robust_count"] == len(ms)
    assert free["robust_median"] == pytest.approx(np.median(ms))
    assert [float(x) for x in free["robust_margins"].split()] == pytest.approx(ms, rel=1e-5)
    # a planar hand: the robust plans fill the column where the planner makes them; where it
    # cannot, the row keeps its fewest-switch columns and says why
    assert planar["status"] == "ok" and planar["solvable"] is not None
    assert planar["robust_status"] in ("ok", "error")
    if planar["robust_status"] == "error":
        assert planar["error"].startswith("robust: ") and planar["robust_median"] is None


def test_hand_sweep_resume(tmp_path, monkeypatch):
    out = tmp_path / "hands.csv"
    real = sw.run_reach_task
    calls = []

    def interrupt_fourth(*args, **kw):
        calls.append((args[0], args[3]))
        if len(calls) == 4:
            raise KeyboardInterrupt
        return real(*args, **kw)

    monkeypatch.setattr(sw, "run_reach_task", interrupt_fourth)
    with pytest.raises(KeyboardInterrupt):
        _hand_sweep(out=out)
    kept = res.read_results(out)
    assert len(kept) == 3 and all(r["hand"] for r in kept)

    def counting(*args, **kw):
        calls.append((args[0], args[3]))
        return real(*args, **kw)

    monkeypatch.setattr(sw, "run_reach_task", counting)
    calls.clear()
    rows = _hand_sweep(out=out, resume=True)
    assert len(calls) == 10 - 3 and len(rows) == 10
    assert sorted(r["hand"] for r in res.read_results(out)) == sorted(r["hand"] for r in rows)
    assert _untimed(rows) == _untimed(_hand_sweep())  # resumed rows are the rows of one run
    calls.clear()
    _hand_sweep(out=out, resume=True)
    assert calls == []                               # complete: nothing to run
    _hand_sweep(out=out, resume=True, seed=5, shapes=["builtin:rectangle"])
    assert len(calls) == 5                           # other queries: run again
    calls.clear()
    _hand_sweep(out=out, resume=True, seed=5, shapes=["builtin:rectangle"], robust=True)
    assert len(calls) == 5                           # robust asked for: the rows without it again
    # the two kinds of CSV are never mixed up
    with pytest.raises(ir.ShapeFileError, match="hand-reach experiment's"):
        ir.sweep(["builtin:square"], [10.0], out=out, resume=True, scheduler="synchronous")
    plain = tmp_path / "plain.csv"
    ir.sweep(["builtin:square"], [10.0], out=plain, scheduler="synchronous")
    with pytest.raises(ir.ShapeFileError, match="a graph sweep's"):
        _hand_sweep(out=plain, resume=True)


def test_hand_rows_of_bad_shapes_fail_once():
    rows = _hand_sweep(shapes=["builtin:triangle", BOWTIE], hands="links=0.5", retries=2)
    assert [r["status"] for r in rows] == ["failed"] * 4
    tri = rows[0]
    assert "force-closure set of triangle" in tri["error"] and "not retried" in tri["error"]
    assert "not retried" in rows[2]["error"] and rows[2]["hand"] == "free"


def test_hand_sweep_on_a_process_pool(tmp_path):
    rows = _hand_sweep(scheduler="processes", workers=2, out=tmp_path / "p.csv")
    assert _untimed(rows) == _untimed(_hand_sweep())


def test_cli_hand_sweep(tmp_path, capsys):
    out, plots = tmp_path / "h.csv", tmp_path / "plots"
    rc = main(["sweep", "--shapes", *HSHAPES, "--half-angles", "15", "--hands", "links=0.4,0.7",
               "sep=0,0.1", "--queries", "24", "--seed", "3", "--synchronous", "--out", str(out),
               "--plots", str(plots), "--no-progress"])
    text = capsys.readouterr().out
    assert rc == 0 and "Table I: half-angle 15°: hand reach, 24 random queries per shape" in text
    assert "10 rows (10 ok, 0 failed)" in text and "l/D" in text and "t*med/L" in text
    assert len(res.read_results(out)) == 10
    assert sorted(p.name for p in plots.iterdir()) == ["hand_reach.png", "hand_reach_shapes.png",
                                                       "hand_robustness.png"]
    rows = res.read_results(out)
    free = [r for r in rows if r["hand"] == "free"]
    assert all(r["robust_status"] == "ok" for r in free)
    if any(r["robust_status"] == "error" for r in rows):
        assert "no robust plans for" in text
    rc = main(["sweep", "--shapes", "builtin:rectangle", "--half-angles", "15", "--hands",
               "links=0.4,0.7", "sep=0,0.1", "--queries", "24", "--seed", "3", "--no-robust",
               "--synchronous", "--out", str(out), "--resume", "--no-progress"])
    assert rc == 0 and "5 rows (5 ok, 0 failed)" in capsys.readouterr().out


@pytest.mark.parametrize("argv, match", [
    (["--hands", "links=0.4,x"], "hands: links must be numbers, got 'x'"),
    (["--hands", "sep=0.1"], "hands: give the link lengths"),
    (["--hands", "links=0.4", "gap=-1"], "each gap must be > 0"),
    (["--hands", "links=0.4", "--margins"], "margins go with the graph sweep"),
    (["--queries", "5"], "--queries, --seed and --no-robust go with --hands"),
    (["--no-robust"], "go with --hands"),
])
def test_cli_hand_sweep_errors(argv, match, capsys):
    assert main(["sweep", "--shapes", "builtin:square", "--synchronous", *argv,
                 "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_cli_hand_sweep_usage_errors(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["sweep", "--shapes", "builtin:square", "--hands", "links=0.4", "--queries", "0"])
    assert exc.value.code == 2 and "--queries" in capsys.readouterr().err


def test_hand_sweep_on_the_cluster(client, tmp_path):
    rows = _hand_sweep(client=client, scheduler=None, out=tmp_path / "d.csv")
    assert _untimed(rows) == _untimed(_hand_sweep())
    assert _untimed(res.read_results(tmp_path / "d.csv", fields=hand_reach.HAND_ROW_FIELDS)) != []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="workers end with their parent")
@pytest.mark.parametrize("how, sig", [("pool", "SIGTERM"), ("pool", "SIGKILL"), ("dask", "SIGKILL")])
def test_a_sweep_killed_by_a_signal_resumes_without_lost_or_doubled_rows(tmp_path, how, sig):
    import signal
    import subprocess
    import time

    sizes = [200, 300, 400, 500, 600]
    angles = [10.0, 15.0, 20.0]
    out = tmp_path / "r.csv"
    if how == "pool":
        cmd = [sys.executable, "-c",
               "import icr_regrasp as ir; ir.sweep(['builtin:blob'], %r, sizes=%r, out=%r, "
               "scheduler='processes', workers=2, margins=True)" % (angles, sizes, str(out))]
    else:
        cmd = [sys.executable, "-m", "icr_regrasp", "sweep", "--shapes", "builtin:blob", "--sizes",
               *map(str, sizes), "--half-angles", *map(str, angles), "--workers", "2",
               "--no-progress", "--margins", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            cwd=str(Path(__file__).resolve().parent.parent))
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if out.exists() and len(out.read_text().splitlines()) >= 2:   # a row is written
            break
        time.sleep(0.1)
    proc.send_signal(getattr(signal, sig))          # the parent only: its workers end with it
    proc.communicate(timeout=60)
    assert len(res.read_results(out)) < 15           # it was stopped before the end
    rows = ir.sweep(["builtin:blob"], angles, sizes=sizes, out=out, resume=True, margins=True,
                    scheduler="synchronous")         # the lock is not held by orphans
    keys = [(r["shape"], float(r["half_angle_deg"])) for r in res.read_results(out)]
    assert len(keys) == len(set(keys)) == 15         # none lost, none doubled
    assert len(rows) == 15 and all(r["status"] == "ok" for r in rows)
