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
    assert csv_path.read_text().splitlines()[0] == "node,component,degree,u,w,size,x1,y1,x2,y2"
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
