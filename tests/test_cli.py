"""The command line on bad input: exit code 2 and one line on stderr, never a traceback."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from icr_regrasp.cli import main

ROOT = Path(__file__).resolve().parents[1]
BOWTIE = [[0, 0], [1, 1], [1, 0], [0, 1]]


def _run(capsys, *argv):
    """Run the CLI in-process: (exit code, stdout, stderr)."""
    try:
        code = main(list(argv))
    except SystemExit as err:   # argparse exits
        code = err.code
    out, err = capsys.readouterr()
    return code, out, err


def _one_line_error(err, message):
    assert "Traceback" not in err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert err == f"icr-regrasp: error: {message}\n"


@pytest.fixture
def files(tmp_path):
    f = {}
    f["bowtie"] = tmp_path / "bowtie.json"
    f["bowtie"].write_text(json.dumps(BOWTIE))
    f["junk"] = tmp_path / "junk.json"
    f["junk"].write_bytes(b"\x89PNG\r\n\x1a\n\xff\x00")
    f["bad_json"] = tmp_path / "bad.json"
    f["bad_json"].write_text("{not json")
    f["holes"] = tmp_path / "holes.wkt"
    f["holes"].write_text("POLYGON ((0 0, 9 0, 9 9, 0 9, 0 0), (1 1, 2 1, 2 2, 1 2, 1 1))")
    f["multi"] = tmp_path / "multi.wkt"
    f["multi"].write_text("MULTIPOLYGON (((0 0, 1 0, 0 1, 0 0)), ((5 5, 6 5, 5 6, 5 5)))")
    f["csv"] = tmp_path / "nan.csv"
    f["csv"].write_text("x,y\n0,0\n1,0\nnan,1\n")
    f["square"] = tmp_path / "square.csv"
    f["square"].write_text("0,0\n1,0\n1,1\n0,1\n")
    f["dir"] = tmp_path
    return f


@pytest.mark.parametrize("argv, message", [
    (["graph", "{missing}"], "shape file not found: '{missing}'"),
    (["graph", "{dir}"], "shape file '{dir}' is a folder, not a file"),
    (["graph", "{junk}"], "cannot read shape file '{junk}': not UTF-8 text (invalid start byte at "
                          "byte 0)"),
    (["graph", "{bad_json}"], "{bad_json}: not valid JSON: Expecting property name enclosed in "
                              "double quotes: line 1 column 2 (char 1)"),
    (["graph", "{bowtie}"],
     "the ring is not simple (it crosses or touches itself): Self-intersection[0.5 0.5]"),
    (["graph", "{holes}"], "{holes}: the polygon has 1 hole(s); "
                           "only simple polygons without holes are supported"),
    (["graph", "{multi}"], "{multi}: the WKT holds 2 parts (MultiPolygon); "
                           "only one simple polygon without holes is supported"),
    (["graph", "{csv}"], "vertex 2 is not finite: [nan, 1.0]"),
    (["graph", "builtin:nope"], "unknown built-in shape 'nope'; known: "),
    (["graph", "builtin:square", "--half-angle", "abc"],
     "argument --half-angle: not a number: 'abc'"),
    (["graph", "builtin:square", "--half-angle", "95"],
     "argument --half-angle: half_angle_deg must be in (0, 90) degrees, got 95.0"),
    (["graph", "builtin:square", "--half-angle", "0"],
     "argument --half-angle: half_angle_deg must be in (0, 90) degrees, got 0.0"),
    (["graph", "builtin:square", "--half-angle", "nan"],
     "argument --half-angle: half_angle_deg must be in (0, 90) degrees, got nan"),
    (["graph", "builtin:square", "--half-angle"], "argument --half-angle: expected one argument"),
    (["graph", "builtin:star-40", "--max-edges", "30"],
     "builtin:star-40 has 40 edges, more than max_edges=30; pass max_edges=40 or more "
     "(CLI: --max-edges) to allow it"),
    (["graph", "builtin:square", "--max-edges", "abc"], "argument --max-edges: not an integer: 'abc'"),
    (["graph", "builtin:square", "--max-edges", "2"], "argument --max-edges: must be at least 3, got 2"),
    (["graph"], "the following arguments are required: shape"),
    (["tables", "--shapes", "{missing}"], "shape file not found: '{missing}'"),
    (["tables", "--shapes", "builtin:square", "--half-angles", "abc"],
     "argument --half-angles: not a number: 'abc'"),
    (["tables", "--shapes", "builtin:square", "--half-angles", "10", "90"],
     "argument --half-angles: half_angle_deg must be in (0, 90) degrees, got 90.0"),
    (["tables", "--shapes", "builtin:star-40", "--max-edges", "39"],
     "builtin:star-40 has 40 edges, more than max_edges=39; pass max_edges=40 or more "
     "(CLI: --max-edges) to allow it"),
    (["demo", "--shape", "{bowtie}"],
     "the ring is not simple (it crosses or touches itself): Self-intersection[0.5 0.5]"),
    (["demo", "--half-angle", "100"],
     "argument --half-angle: half_angle_deg must be in (0, 90) degrees, got 100.0"),
    (["demo", "--half-angle", "x"], "argument --half-angle: not a number: 'x'"),
])
def test_bad_input_exit_2(capsys, files, argv, message):
    paths = {k: str(v) for k, v in files.items()}
    paths["missing"] = str(files["dir"] / "missing.json")
    argv = [a.format(**paths) for a in argv]
    message = message.format(**paths)
    code, _out, err = _run(capsys, *argv)
    assert code == 2
    if message.endswith(": "):   # a list of names follows
        assert err.startswith(f"icr-regrasp: error: {message}") and err.count("\n") == 1
    else:
        _one_line_error(err, message)


def test_unknown_command(capsys):
    code, _out, err = _run(capsys, "frobnicate")
    assert code == 2
    assert re.fullmatch(r"icr-regrasp: error: argument COMMAND: invalid choice: 'frobnicate' "
                        r"\(choose from .*'graph'.*\)\n", err)


def test_unwritable_output(capsys, files):
    target = files["dir"] / "no" / "such" / "dir" / "g.json"
    code, out, err = _run(capsys, "graph", "builtin:square", "--json", str(target))
    assert code == 2
    _one_line_error(err, f"[Errno 2] No such file or directory: '{target}'")


def test_good_input_still_works(capsys, files, tmp_path):
    out_json = tmp_path / "g.json"
    code, out, err = _run(capsys, "graph", str(files["square"]), "--half-angle", "10",
                          "--json", str(out_json), "--max-edges", "4")
    assert code == 0 and err == ""
    data = json.loads(out_json.read_text())
    assert (data["num_nodes"], data["num_edges"], data["num_components"]) == (4, 0, 4)
    code, out, err = _run(capsys, "tables", "--shapes", "builtin:square", "--half-angles", "10")
    assert code == 0 and err == "" and "square" in out


def test_real_entry_point_no_traceback(tmp_path):
    bad = tmp_path / "bowtie.json"
    bad.write_text(json.dumps(BOWTIE))
    for argv in (["graph", str(bad)], ["graph", "builtin:square", "--half-angle", "abc"]):
        r = subprocess.run([sys.executable, "-m", "icr_regrasp", *argv], capture_output=True,
                           text=True, cwd=ROOT, timeout=120)
        assert r.returncode == 2
        assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1
        assert r.stderr.startswith("icr-regrasp: error: ")


def test_check_unreadable_plan_file(capsys, tmp_path):
    # the plan-format and start/goal messages belong to the planner's tests; here only
    # that a binary or missing plan file is bad input, not a traceback
    junk = tmp_path / "junk.json"
    junk.write_bytes(b"\x89PNG\r\n\x1a\n\xff\x00")
    code, _out, err = _run(capsys, "check", str(junk), "builtin:rectangle", "--half-angle", "10")
    assert code == 2
    _one_line_error(err, f"cannot read plan file '{junk}': not UTF-8 text (invalid start byte "
                         "at byte 0)")
    missing = tmp_path / "missing.json"
    code, _out, err = _run(capsys, "check", str(missing), "builtin:rectangle", "--half-angle", "10")
    assert code == 2
    _one_line_error(err, f"plan file not found: '{missing}'")


# ------------------------------------------------------------ hardening (every class a test)
def _err_line(capsys, *argv, code=2):
    got, out, err = _run(capsys, *argv)
    assert got == code, (got, out, err)
    assert "Traceback" not in err and err.count("\n") == 1, err
    return err


def test_closed_stdout_keeps_the_file_and_exits_quietly(tmp_path):
    out = tmp_path / "p.json"
    cmd = [sys.executable, "-m", "icr_regrasp", "plan", "builtin:star-128", "--half-angle", "20",
           "--start", "1,2", "--goal", "3,4", "--json", str(out)]
    # the shell's `| head -0`: the reader closes the pipe before anything is printed
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipe" not in err
    assert proc.returncode in (0, 2, 3)
    if proc.returncode == 0:
        assert json.loads(out.read_text())["format"] == "icr-regrasp-plan/1"


def test_files_are_written_before_printing(capsys, tmp_path, monkeypatch):
    out = tmp_path / "g.json"
    import builtins

    real_print = builtins.print

    def closed(*a, **k):
        if k.get("file") is None:
            raise BrokenPipeError(32, "Broken pipe")
        real_print(*a, **k)

    monkeypatch.setattr(builtins, "print", closed)
    monkeypatch.setattr("icr_regrasp.cli._closed_stdout", lambda: 0)
    code = main(["graph", "builtin:square", "--half-angle", "10", "--json", str(out)])
    assert code == 0 and json.loads(out.read_text())["num_nodes"] == 4


def test_graph_json_without_timings_is_byte_identical(capsys, tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for p in (a, b):
        assert _run(capsys, "graph", "builtin:star-128", "--half-angle", "20", "--json", str(p),
                    "--no-timings")[0] == 0
    assert a.read_bytes() == b.read_bytes()
    assert "time_nodes" not in json.loads(a.read_text())


def test_negative_numbers_need_no_equals_sign(capsys):
    code, out, err = _run(capsys, "plan", "builtin:rectangle", "--half-angle", "10",
                          "--start", "-5,-2", "--goal", "1.2,3.8")   # -5, -2 is 1, 4 mod 6
    assert code == 0 and "plan (fewest)" in out
    err = _err_line(capsys, "graph", "builtin:square", "--half-angle", "-inf")
    assert "half_angle_deg must be in (0, 90) degrees, got -inf" in err


@pytest.mark.parametrize("argv, message", [
    (["graph", "builtin:star-³"], "unknown built-in shape 'star-³'"),
    (["graph", "builtin:star-٣"], "unknown built-in shape 'star-٣'"),
    (["graph", "builtin:star-10000000"], "builtin:star-10000000 has 10000000 edges, more than "
                                         "max_edges=5000"),
    (["graph", "builtin:star-99999999999"], "more than max_edges=5000"),
    (["graph", "builtin:square", "--half-angle", "10", "--plot", "out.xyz"],
     "the suffix .xyz is not one of"),
    (["graph", "builtin:gear-2000", "--half-angle", "20"],
     "gear-2000 at half-angle 20°: the build would examine 890000 candidate edge pairs"),
    (["graph", "builtin:gear-2000", "--half-angle", "20", "--max-work", "10"],
     "pass max_work=890000 or more (CLI: --max-work)"),
    (["animate", "{plan}", "builtin:rectangle", "--out", "a.gif", "--fps", "0"],
     "argument --fps: must be at least 1, got 0"),
    (["animate", "{plan}", "builtin:rectangle", "--out", "a.gif", "--fps", "-1"],
     "argument --fps: must be at least 1, got -1"),
    (["animate", "{plan}", "builtin:rectangle", "--out", "a.gif", "--half-angle", "95"],
     "argument --half-angle: half_angle_deg must be in (0, 90) degrees, got 95.0"),
    (["sweep", "--shapes", "builtin:square", "--scheduler", "not a url"],
     "argument --scheduler: expected a Dask scheduler address"),
    (["sweep", "--shapes", "builtin:square", "--workers", "0"],
     "argument --workers: must be at least 1, got 0"),
    (["bench", "--repeat=-1"], "argument --repeat: must be at least 1, got -1"),
    (["bench", "--sizes", "0"], "argument --sizes: must be at least 3, got 0"),
    (["bench", "--sizes", "100000000000"], "bench size 100000000000 is larger than 5000 edges"),
    (["tables", "--half-angles"], "argument --half-angles: expected at least one argument"),
    (["sweep", "--shapes", "builtin:square", "--out", "{dir}", "--synchronous"],
     "--out needs a file name (e.g. results.csv)"),
    (["graph", "builtin:square", "--half-angle", "10", "--plot", "{dir}"],
     "--plot needs a file name (e.g. picture.png)"),
    (["sweep", "--shapes", "builtin:star", "--sizes", "10000000", "--synchronous"],
     "builtin:star-10000000 has 10000000 edges, more than max_edges=5000"),
])
def test_listed_inputs_give_one_line(capsys, tmp_path, argv, message):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(_PLAN))
    argv = [a.format(plan=plan, dir=tmp_path) for a in argv]
    err = _err_line(capsys, *argv)
    assert message in err, err


_PLAN = {"format": "icr-regrasp-plan/1", "perimeter": 6.0, "half_angle_deg": 10.0,
         "objective": "fewest", "start": {"1": 1.0, "2": 4.0}, "goal": {"u": 3.8, "w": 1.2},
         "robustness": None,
         "steps": [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.2, 3.8]]}]}


@pytest.mark.parametrize("edit, message", [
    ({"half_angle_deg": 0}, "half_angle_deg: expected a positive number"),
    ({"half_angle_deg": 90}, "half_angle_deg: expected a value in (0, 90)"),
    ({"half_angle_deg": True}, "half_angle_deg: expected a finite number, got True"),
    ({"objective": "best"}, "objective: expected one of"),
    ({"steps": []}, "steps: an empty list is allowed only when the start is the goal"),
    ({"steps": [{"kind": "switch", "keep": "1", "release": 2, "place": 3, "at": 1.0,
                 "margin": None, "squares": None}]}, "steps[0].keep: expected a finger"),
    ({"perimeter": 10 ** 400}, "perimeter: expected a finite number, got an integer of 401 digits"),
])
def test_animate_and_check_use_the_one_plan_reader(capsys, tmp_path, edit, message):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(_PLAN | edit))
    for cmd in (["animate", str(plan), "builtin:rectangle", "--out", str(tmp_path / "a.gif")],
                ["check", str(plan), "builtin:rectangle", "--half-angle", "10"]):
        err = _err_line(capsys, *cmd)
        assert message in err, err
    bad = tmp_path / "nan.json"
    bad.write_text(json.dumps(_PLAN).replace('"at"', '"at"').replace("1.2, 3.8", "NaN, 3.8"))
    assert "expected a finite number, got nan" in _err_line(
        capsys, "check", str(bad), "builtin:rectangle", "--half-angle", "10")


def test_huge_integers_and_deep_nesting(capsys, tmp_path):
    shape = tmp_path / "big.json"
    shape.write_text("[[" + "9" * 5000 + ", 0], [1, 0], [0, 1]]")
    assert "not valid JSON" in _err_line(capsys, "graph", str(shape))
    plan = tmp_path / "big-plan.json"
    plan.write_text(json.dumps(_PLAN).replace("6.0", "9" * 5000))
    assert "not valid JSON" in _err_line(capsys, "check", str(plan), "builtin:rectangle")
    svg = tmp_path / "deep.svg"
    svg.write_text("<svg>" + "<g>" * 1000 + '<rect width="2" height="1"/>' + "</g>" * 1000
                   + "</svg>")
    code, out, err = _run(capsys, "graph", str(svg), "--half-angle", "10")
    assert code == 0 and "Traceback" not in err


def test_file_size_cap(capsys, tmp_path, monkeypatch):
    shape = tmp_path / "square.csv"
    shape.write_text("0,0\n1,0\n1,1\n0,1\n")
    monkeypatch.setenv("ICR_REGRASP_MAX_FILE_BYTES", "10")
    err = _err_line(capsys, "graph", str(shape))
    assert "is larger than the limit of 10 bytes; set ICR_REGRASP_MAX_FILE_BYTES" in err
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(_PLAN))
    assert "larger than the limit" in _err_line(capsys, "check", str(plan), "builtin:rectangle")
    monkeypatch.setenv("ICR_REGRASP_MAX_FILE_BYTES", "0")   # 0: no limit
    assert _run(capsys, "graph", str(shape), "--half-angle", "10")[0] == 0


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="needs /dev/zero")
def test_endless_file_is_refused(capsys):
    assert "larger than the limit" in _err_line(capsys, "graph", "/dev/zero")


def test_demo_names_stay_inside_out_dir(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    evil = tmp_path / "evil.json"
    outside = tmp_path / "outside"
    evil.write_text(json.dumps({"name": f"../outside/{tmp_path}/x\nrm -rf",
                                "vertices": [[0, 0], [2, 0], [2, 1], [0, 1]]}))
    out_dir = tmp_path / "pictures"
    code, out, err = _run(capsys, "demo", "--shape", str(evil), "--half-angle", "10",
                          "--out-dir", str(out_dir))
    assert code == 0 and not outside.exists()
    written = [p for p in tmp_path.rglob("*.png")]
    assert written and all(p.parent == out_dir for p in written)
    assert all("\n" not in p.name and ".." not in p.name for p in written)


def test_plot_without_suffix_says_the_real_file(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    target = tmp_path / "space"
    code, out, err = _run(capsys, "graph", "builtin:square", "--half-angle", "10",
                          "--plot", str(target))
    assert code == 0 and f"wrote {target}.png" in out and (tmp_path / "space.png").exists()


def test_messages_are_capped_and_free_of_numpy_reprs(capsys, tmp_path):
    from icr_regrasp.cli import MAX_MESSAGE, _one_line

    assert _one_line("got np.float64(1.5) and np.int64(3)") == "got 1.5 and 3"
    assert _one_line("got array([1., 2.]) and array([1, 2], dtype=int8)") == "got [1., 2.] and [1, 2]"
    assert len(_one_line("x" * 10 ** 5)) <= MAX_MESSAGE + 20
    shape = tmp_path / "long.csv"
    shape.write_text("0,0\n" + "1," * 100000 + "\n")
    err = _err_line(capsys, "graph", str(shape))
    assert len(err) < 600


def test_runtime_warnings_are_not_an_exit_0(capsys, monkeypatch):
    import warnings

    def noisy(args):
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=2)
        return 0

    monkeypatch.setattr("icr_regrasp.cli._graph.cmd_graph", noisy)
    err = _err_line(capsys, "graph", "builtin:square")
    assert "numerical problem (overflow encountered in multiply)" in err


def test_unexpected_exception_is_one_line(capsys, monkeypatch):
    def broken(args):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr("icr_regrasp.cli._graph.cmd_graph", broken)
    monkeypatch.delenv("ICR_REGRASP_DEBUG", raising=False)
    err = _err_line(capsys, "graph", "builtin:square")
    assert err.startswith("icr-regrasp: internal error: ZeroDivisionError: division by zero")


def test_sweep_duplicate_angles_and_max_edges(capsys, tmp_path):
    out = tmp_path / "r.csv"
    code, text, err = _run(capsys, "sweep", "--shapes", "builtin:square", "--half-angles", "10",
                           "10", "--synchronous", "--no-progress", "--out", str(out))
    assert code == 0 and "1 rows (1 ok, 0 failed)" in text
    code, text, err = _run(capsys, "sweep", "--shapes", "builtin:star-40", "--half-angles", "10",
                           "--synchronous", "--no-progress", "--max-edges", "30")
    assert code == 2 and "pass max_edges=40 or more (CLI: --max-edges)" in err
    assert not list(tmp_path.glob("*.tmp"))


def test_tables_duplicate_angles(capsys):
    code, out, err = _run(capsys, "tables", "--shapes", "builtin:square", "--half-angles", "10", "10")
    assert code == 0 and out.count("square") == 1


def test_stdout_closed_midway_still_writes_the_files(tmp_path):
    pytest.importorskip("matplotlib")
    cmd = [sys.executable, "-m", "icr_regrasp", "demo", "--shape", "builtin:star-40",
           "--out-dir", str(tmp_path)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    proc.stdout.readline()             # `| head -1`: one line, then the reader is gone
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0 and err == ""
    assert list(tmp_path.glob("*.png"))   # the picture written after the pipe closed


# ------------------------------------------------------------ margins and robust-plan options
@pytest.mark.parametrize("argv, message", [
    (["margins", "builtin:star-40", "--jobs", "0"], "argument --jobs: must be at least 1, got 0"),
    (["margins", "builtin:star-40", "--jobs", "x"], "argument --jobs: not an integer: 'x' (or auto)"),
    (["plan", "builtin:star-40", "--start", "1,2", "--goal", "3,4", "--margins", "some"],
     "argument --margins: invalid choice: 'some' (choose from lazy, batch)"),
])
def test_margin_option_errors(capsys, argv, message):
    code, _out, err = _run(capsys, *argv)
    assert code == 2
    assert err.startswith("icr-regrasp: error: ") and message.split("(")[0] in err


def test_margins_jobs_and_cache(capsys, tmp_path):
    cache = tmp_path / "cache"
    rows = {}
    for name, extra in [("one", ["--jobs", "1", "--cache", str(cache)]), ("two", ["--jobs", "2"]),
                        ("auto", ["--jobs", "auto"]), ("cached", ["--cache", str(cache)])]:
        csv = tmp_path / f"{name}.csv"
        code, out, err = _run(capsys, "margins", "builtin:star-40", "--method", "voronoi",
                              "--csv", str(csv), "--no-progress", *extra)
        assert code == 0 and "Traceback" not in err and err == ""
        rows[name] = [line.rsplit(",", 1)[0] for line in csv.read_text().splitlines()]
    assert rows["one"] == rows["two"] == rows["auto"] == rows["cached"]   # seconds aside
    assert len(list(cache.glob("margins-*.json"))) == 1


@pytest.mark.parametrize("garbage", ["{not json", '{"format": "icr-regrasp-margins/1", "key"', "[1, 2]",
                                     '{"format": "other/1", "key": {}, "results": []}'])
def test_a_bad_cache_file_is_a_warning_and_the_run_succeeds(capsys, tmp_path, garbage):
    argv = ("margins", "builtin:star-40", "--method", "voronoi", "--no-progress",
            "--cache", str(tmp_path))
    code, ref, _ = _run(capsys, *argv)
    (path,) = tmp_path.glob("margins-*.json")
    path.write_text(garbage)
    code, out, err = _run(capsys, *argv)
    strip = re.compile(r"\s+[\d.e+-]+( s)?\s*$")           # the seconds aside
    assert code == 0
    assert [strip.sub("", ln) for ln in out.splitlines()] == [strip.sub("", ln) for ln in ref.splitlines()]
    assert re.fullmatch(r"icr-regrasp: warning: ignoring the unreadable margins cache \S+: .*\n", err)
    assert json.loads(path.read_text())["results"]                    # rewritten


def test_a_tampered_cache_does_not_change_the_table(capsys, tmp_path):
    argv = ("margins", "builtin:star-40", "--no-progress", "--cache", str(tmp_path))
    _code, ref, _ = _run(capsys, *argv)
    (path,) = tmp_path.glob("margins-*.json")
    doc = json.loads(path.read_text())
    for row in doc["results"]:
        row[3] = 50.0
    path.write_text(json.dumps(doc))
    code, out, err = _run(capsys, *argv)
    assert code == 0 and "fail their certificate" in err and str(path) in err
    assert len(err.splitlines()) == 1
    strip = re.compile(r"\s+[\d.e+-]+( s)?\s*$")           # the seconds aside
    assert [strip.sub("", ln) for ln in out.splitlines()] == [strip.sub("", ln) for ln in ref.splitlines()]


def test_plan_robust_options(capsys, tmp_path):
    import icr_regrasp as ir

    sg = ir.switching_graph("builtin:star-40", 20)
    s, g = ir.example_query(sg, min_switches=2)
    base = ["plan", "builtin:star-40", "--half-angle", "20", "--start", f"{s[0]!r},{s[1]!r}",
            "--goal", f"{g[0]!r},{g[1]!r}", "--objective", "robust", "--no-progress"]
    robust = []
    for extra in (["--method", "voronoi", "--margins", "batch", "--aligns", "graph"],
                  ["--method", "voronoi", "--cache", str(tmp_path)],
                  ["--method", "voronoi", "--cache", str(tmp_path), "--aligns", "graph"]):
        out = tmp_path / "p.json"
        code, _o, err = _run(capsys, *base, *extra, "--json", str(out))
        assert code == 0 and err == ""
        robust.append(json.loads(out.read_text())["robustness"])
    assert robust[0] == pytest.approx(robust[1], abs=1e-9 * sg.perimeter) and robust[1] == robust[2]
    assert list(tmp_path.glob("margins-*.json"))


# ------------------------------------------------------------ what a new user trips over
def test_no_command_prints_help_and_exits_2(capsys):
    code, out, err = _run(capsys)
    assert code == 2 and "usage: icr-regrasp" in err and "COMMAND" in err and out == ""


def test_every_option_has_help_text():
    from icr_regrasp.cli import _parser

    top = _parser()
    sub = next(a for a in top._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, parser in sub.choices.items():
        for action in parser._actions:
            if action.dest == "help":
                continue
            assert action.help, f"{name} {action.option_strings or action.dest} has no help text"


def test_image_given_to_the_cli_says_so(capsys, tmp_path):
    png = tmp_path / "photo.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n\x00")
    code, _out, err = _run(capsys, "graph", str(png))
    assert code == 2 and "is an image" in err and "ir.from_image" in err and "utf-8" not in err
    code, _out, err = _run(capsys, "sweep", "--shapes", str(png), "--synchronous")
    assert code == 2 and "is an image" in err and err.count("\n") == 1


def test_broken_pipe_is_quiet():
    proc = subprocess.Popen([sys.executable, "-m", "icr_regrasp", "nodes", "builtin:gear-200",
                             "--half-angle", "20"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            cwd=ROOT, env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
    proc.stdout.readline()
    proc.stdout.close()           # the reader goes away, as `| head -1` does
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0
    assert "Broken pipe" not in err and "Traceback" not in err, err


def test_check_uses_the_plans_own_half_angle(capsys, tmp_path):
    path = tmp_path / "p20.json"
    code, _out, _err = _run(capsys, "plan", "builtin:star-40", "--half-angle", "20", "--example",
                            "--json", str(path))
    assert code == 0
    code, out, _err = _run(capsys, "check", str(path), "builtin:star-40")
    assert code == 0 and out.startswith("OK")
    code, out, _err = _run(capsys, "check", str(path), "builtin:star-40", "--half-angle", "20")
    assert code == 0 and out.startswith("OK")
    code, _out, err = _run(capsys, "check", str(path), "builtin:star-40", "--half-angle", "15")
    _one_line_error(err, "--half-angle 15 does not match the plan's half-angle 20 deg; leave "
                         "--half-angle out to check the plan at its own angle")
    assert code == 2


def test_start_equal_to_goal_is_already_there(capsys, tmp_path):
    path = tmp_path / "same.json"
    code, out, _err = _run(capsys, "plan", "builtin:rectangle", "--half-angle", "10",
                           "--start", "1,4", "--goal", "4,1", "--json", str(path))
    assert code == 0 and "already at the goal" in out and "align" not in out
    assert json.loads(path.read_text())["steps"] == []
    code, out, _err = _run(capsys, "check", str(path), "builtin:rectangle")
    assert code == 0 and out.startswith("OK: 0 steps")


def test_margins_voronoi_warns_about_a_solver_and_lp_labels_its_times(capsys):
    code, out, err = _run(capsys, "margins", "builtin:star-40", "--half-angle", "20",
                          "--method", "voronoi", "--solver", "HIGHS")
    assert code == 0 and "--solver HIGHS is ignored by --method voronoi" in err
    assert "ms share" not in out
    code, out, err = _run(capsys, "margins", "builtin:star-40", "--half-angle", "20")
    assert code == 0 and err == "" and "ms share" in out
    assert out.rstrip().endswith("divided evenly among the switches")


def test_margins_lists_the_certified_switch_epsilon(capsys, tmp_path):
    import icr_regrasp as ir

    path = tmp_path / "m.csv"
    code, out, _err = _run(capsys, "margins", "builtin:star-40", "--half-angle", "15",
                           "--method", "voronoi", "--no-progress", "--csv", str(path))
    assert code == 0 and "ε ≤" in out.splitlines()[1]
    head, *rows = path.read_text().splitlines()
    fields = head.split(",")
    assert fields[-5:-3] == ["epsilon", "epsilon_upper"]
    sg = ir.switching_graph("builtin:star-40", 15)
    want = ir.margins.certify_switches(sg)
    by_key = {(sw.a, sw.b, sw.axis): (lo, up)
              for sw, lo, up in zip(want["switches"], want["lower"], want["upper"])}
    for row in rows:
        cells = row.split(",")
        lo, up = float(cells[-5]), float(cells[-4])
        assert (lo, up) == pytest.approx(by_key[(int(cells[0]), int(cells[1]), cells[2])])
        assert 0 < lo <= up <= lo + want["gap"]


def test_highs_banner_stays_off_stdout():
    pytest.importorskip("highspy")
    res = subprocess.run([sys.executable, "-m", "icr_regrasp", "margins", "builtin:star-32",
                          "--half-angle", "20", "--solver", "HIGHS"], capture_output=True, text=True,
                         cwd=ROOT, env={**__import__("os").environ, "PYTHONPATH": str(ROOT)},
                         timeout=300)
    assert res.returncode == 0 and "HiGHS" not in res.stdout and "Running" not in res.stdout
    assert res.stdout.startswith("star-32:")


def test_nodes_lists_a_grasp_per_node_and_plans_use_them(capsys, tmp_path):
    import icr_regrasp as ir

    csv_path = tmp_path / "nodes.csv"
    code, out, _err = _run(capsys, "nodes", "builtin:star-40", "--half-angle", "20",
                           "--csv", str(csv_path))
    sg = ir.switching_graph("builtin:star-40", 20)
    lines = out.splitlines()
    assert code == 0 and lines[0].startswith(f"star-40: {sg.num_nodes} nodes")
    assert "shape's units" in lines[0]
    rows = [ln.split() for ln in lines[2:2 + sg.num_nodes]]
    assert [int(r[0]) for r in rows] == list(range(sg.num_nodes))
    for r in rows:
        v, comp, deg, u, w, size = int(r[0]), int(r[1]), int(r[2]), *map(float, r[3:6])
        assert sg.node_at(u, w) == v and comp == sg.component_of(v) and deg == sg.graph.degree(v)
        assert size == pytest.approx(sg.icr(u, w), rel=1e-3) and size > 0
    assert csv_path.read_text().splitlines()[0] == "node,component,degree,u,w,size,epsilon,x1,y1,x2,y2"
    comp = max(sg.components, key=len)
    a, b = comp[0], comp[-1]
    code, out, _err = _run(capsys, "plan", "builtin:star-40", "--half-angle", "20",
                           "--start", f"node:{a}", "--goal", f"node:{b}")
    assert code == 0 and f"start: node {a}" in out and f"goal: node {b}" in out
    code, _out, err = _run(capsys, "plan", "builtin:star-40", "--half-angle", "20",
                           "--start", "node:999", "--goal", f"node:{b}")
    assert code == 2 and f"the graph has nodes 0 to {sg.num_nodes - 1}" in err


def test_start_by_contact_points(capsys):
    import icr_regrasp as ir

    sg = ir.switching_graph("builtin:star-40", 20)
    s, g = ir.example_query(sg)
    (x1, y1), (x2, y2) = sg.polygon.point_at([s[0], s[1]]) + 0.01
    code, out, _err = _run(capsys, "plan", "builtin:star-40", "--half-angle", "20",
                           "--start-xy", f"{x1},{y1},{x2},{y2}", "--goal", f"{g[0]},{g[1]}")
    assert code == 0 and "start: contacts at arc lengths" in out and "from the given points" in out
    code, _out, err = _run(capsys, "plan", "builtin:star-40", "--half-angle", "20",
                           "--start-xy", "0,0,1,1", "--goal", f"{g[0]},{g[1]}")
    assert code == 2 and "from the boundary, farther than" in err
    code, _out, err = _run(capsys, "plan", "builtin:star-40", "--half-angle", "20")
    assert code == 2 and "give --start U,W, --start node:N or --start-xy" in err
    code, _out, err = _run(capsys, "plan", "builtin:star-40", "--half-angle", "20", "--example",
                           "--start", "1,2")
    assert code == 2 and "--example picks the start and the goal" in err


def test_messages_show_plain_numbers(capsys, tmp_path):
    import copy

    import icr_regrasp as ir

    sg = ir.switching_graph("builtin:star-40", 15)
    d = ir.plan_regrasp(sg, *ir.example_query(sg)).to_dict()
    for k, st in enumerate(d["steps"]):        # every kind of problem the checker reports
        e = copy.deepcopy(d)
        if st["kind"] == "align":
            e["steps"][k]["path"][0][0] += 5.0
            e["steps"][k]["path"][-1][1] += 50.0
        else:
            e["steps"][k].update(at=st["at"] + 30.0, margin=1.0, squares=[[1.0, 2.0, 1.0], [1.0, 3.0, 1.0]])
        e["goal"]["u"] += 3.0
        e["robustness"] = 2.0
        path = tmp_path / f"bad{k}.json"
        path.write_text(json.dumps(e))
        code, out, err = _run(capsys, "check", str(path), "builtin:star-40")
        assert code == 1 and "PROBLEMS" in out
        assert "np." not in out + err and "float64" not in out + err, out


def test_real_entry_point_output_and_exit_codes(capsys, tmp_path):
    """The program ends without the interpreter's teardown, yet prints and writes all of
    what main() does, and exits with its code."""
    argv = ["margins", "builtin:star-40", "--half-angle", "20", "--method", "voronoi",
            "--no-progress", "--jobs", "1"]
    csv = tmp_path / "m.csv"
    r = subprocess.run([sys.executable, "-m", "icr_regrasp", *argv, "--csv", str(csv)],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    code, out, err = _run(capsys, *argv, "--csv", str(tmp_path / "m2.csv"))
    strip = re.compile(r"[0-9.]+ s$|\s+\S+$", re.M)      # the timing columns, the paths

    assert r.returncode == code == 0 and r.stderr == err == ""
    assert strip.sub("", r.stdout) == strip.sub("", out)
    assert csv.read_text().count("\n") == (tmp_path / "m2.csv").read_text().count("\n") > 10
    for extra, want in ((["--half-angle", "x"], 2), (["--method", "nope"], 2)):
        r = subprocess.run([sys.executable, "-m", "icr_regrasp", "margins", "builtin:star-40",
                            *extra], capture_output=True, text=True, cwd=ROOT, timeout=120)
        assert r.returncode == want and r.stderr.startswith("icr-regrasp: error: ")


@pytest.mark.parametrize("jobs", ["99999999999999999999", "1025", "0"])
def test_jobs_beyond_the_limit_is_one_line_of_bad_input(capsys, jobs):
    with pytest.raises(SystemExit) as exc:
        main(["margins", "builtin:star-40", "--half-angle", "15", "--jobs", jobs])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "argument --jobs: must be at" in err and "Traceback" not in err


def test_check_refuses_a_plan_for_another_shape(capsys, tmp_path):
    """Issue 25, item 5: a star-40 plan checked against star-64 is bad input, not 8 problems."""
    path = tmp_path / "p.json"
    assert _run(capsys, "plan", "builtin:star-40", "--half-angle", "20", "--example",
                "--json", str(path))[0] == 0
    code, out, err = _run(capsys, "check", str(path), "builtin:star-64")
    assert code == 2 and out == ""
    assert "Traceback" not in err and err.count("\n") == 1
    assert re.match(r"icr-regrasp: error: the plan is for another shape: it was made for "
                    r"vertices 40, perimeter [0-9.]+, sha256 [0-9a-f]{16}; star-64 has vertices 64",
                    err), err


def test_force_closure_messages_name_the_angle_and_the_default(capsys):
    """Issue 25, item 13: leaving --half-angle off is no longer a silent trap."""
    code, _out, err = _run(capsys, "plan", "builtin:star-40", "--start", "1,2", "--goal", "3,4")
    assert code == 2
    _one_line_error(err, "the start grasp (u, w) = (1.0, 2.0) is not strictly force closure at "
                         "half-angle 15 deg (--half-angle 15 is the default: give --half-angle DEG "
                         "for another angle, e.g. --half-angle 20 as in the README's examples)")
    code, _out, err = _run(capsys, "plan", "builtin:star-40", "--half-angle", "15",
                           "--start", "1,2", "--goal", "3,4")
    assert code == 2 and err.endswith("is not strictly force closure at half-angle 15 deg\n")


@pytest.fixture(scope="module")
def hand_file(tmp_path_factory):
    """The planar hand of docs/hand.md on star-128, as a file."""
    import numpy as np

    import icr_regrasp as ir
    P = ir.load_shape("builtin:star-128")
    hand = ir.Hand.planar(P, pose=(0.0, 0.0, 0.0), bases=[(0, -160), (150, 90), (-150, 90)],
                          links=[(110, 90), (110, 90), (100, 80, 40)],
                          joint_limits=[[(0, np.pi), np.radians([-150, 150])], None, None],
                          link_collision=True, forbidden=[(730.0, 10.0)], min_separation=5.0)
    path = tmp_path_factory.mktemp("hand") / "hand.json"
    hand.to_json(path)
    return str(path)


def test_a_hand_user_picks_start_and_goal_like_a_free_user(capsys, hand_file):
    """Issue 25, item 6: nodes --hand, --example, node:N and --start-xy with --hand."""
    base = ("builtin:star-128", "--half-angle", "20", "--hand", hand_file)
    code, out, _err = _run(capsys, "nodes", *base)
    assert code == 0 and "with the hand" in out
    # node 2, not 3: node 3's only switch out makes the links cross (no plan from there)
    row = next(x for x in out.splitlines()[2:] if x.split()[0] == "2").split()
    assert row[1] in ("1,2", "1,3", "2,3") and re.fullmatch(r"\d:[0-9.]+,\d:[0-9.]+", row[-1])
    code, out, _err = _run(capsys, "plan", *base, "--start", "node:2", "--goal", "node:20")
    assert code == 0 and f"start: node 2, fingers {row[-1]} (ICR size" in out
    code, out, _err = _run(capsys, "plan", *base, "--example")
    assert code == 0
    m = re.match(r"example: start (\S+)  goal (\S+)\n", out)
    assert m, out
    code, again, _err = _run(capsys, "plan", *base, "--start", m[1], "--goal", m[2])
    assert code == 0 and again == out[out.index("\n") + 1:]       # the shown numbers are the query
    code, out, _err = _run(capsys, "plan", *base, "--start-xy", "24.7,-47.7,54.86,-10.2",
                           "--goal", "node:20")
    assert code == 0 and "start: contacts at arc lengths" in out and "finger 1 on" in out
