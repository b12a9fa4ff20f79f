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
    (["graph", "{dir}"], "cannot read shape file '{dir}': [Errno 21] Is a directory: '{dir}'"),
    (["graph", "{junk}"], "cannot read shape file '{junk}': 'utf-8' codec can't decode byte 0x89 "
                          "in position 0: invalid start byte"),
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
     "half_angle_deg must be in (0, 90) degrees, got 95.0"),
    (["graph", "builtin:square", "--half-angle", "0"],
     "half_angle_deg must be in (0, 90) degrees, got 0.0"),
    (["graph", "builtin:square", "--half-angle", "nan"],
     "half_angle_deg must be in (0, 90) degrees, got nan"),
    (["graph", "builtin:square", "--half-angle"], "argument --half-angle: expected one argument"),
    (["graph", "builtin:star-40", "--max-edges", "30"],
     "polygon has 40 edges, more than max_edges=30; pass max_edges=40 or more "
     "(CLI: --max-edges) to allow it"),
    (["graph", "builtin:square", "--max-edges", "abc"], "argument --max-edges: not an integer: 'abc'"),
    (["graph", "builtin:square", "--max-edges", "2"], "argument --max-edges: must be at least 3, got 2"),
    (["graph"], "the following arguments are required: shape"),
    (["tables", "--shapes", "{missing}"], "shape file not found: '{missing}'"),
    (["tables", "--shapes", "builtin:square", "--half-angles", "abc"],
     "argument --half-angles: not a number: 'abc'"),
    (["tables", "--shapes", "builtin:square", "--half-angles", "10", "90"],
     "half_angle_deg must be in (0, 90) degrees, got 90.0"),
    (["tables", "--shapes", "builtin:star-40", "--max-edges", "39"],
     "polygon has 40 edges, more than max_edges=39; pass max_edges=40 or more "
     "(CLI: --max-edges) to allow it"),
    (["demo", "--shape", "{bowtie}"],
     "the ring is not simple (it crosses or touches itself): Self-intersection[0.5 0.5]"),
    (["demo", "--half-angle", "100"], "half_angle_deg must be in (0, 90) degrees, got 100.0"),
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
    _one_line_error(err, f"cannot read plan file '{junk}': 'utf-8' codec can't decode byte 0x89 "
                         "in position 0: invalid start byte")
    missing = tmp_path / "missing.json"
    code, _out, err = _run(capsys, "check", str(missing), "builtin:rectangle", "--half-angle", "10")
    assert code == 2
    _one_line_error(err, f"[Errno 2] No such file or directory: '{missing}'")


# ------------------------------------------------------------ margins and robust-plan options
@pytest.mark.parametrize("argv, message", [
    (["margins", "builtin:star-40", "--jobs", "0"], "argument --jobs: must be at least 1, got 0"),
    (["margins", "builtin:star-40", "--jobs", "x"], "argument --jobs: not an integer: 'x'"),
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
                        ("cached", ["--cache", str(cache)])]:
        csv = tmp_path / f"{name}.csv"
        code, out, err = _run(capsys, "margins", "builtin:star-40", "--method", "voronoi",
                              "--csv", str(csv), "--no-progress", *extra)
        assert code == 0 and "Traceback" not in err and err == ""
        rows[name] = [line.rsplit(",", 1)[0] for line in csv.read_text().splitlines()]
    assert rows["one"] == rows["two"] == rows["cached"]          # seconds aside
    assert len(list(cache.glob("margins-*.json"))) == 1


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
