"""Fuzzing the shape readers (hypothesis): any input gives a Polygon, a ShapeFileError or
an InvalidPolygonError, never another exception."""

import contextlib
import json

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import icr_regrasp as ir

FUZZ = settings(max_examples=150, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])
ALLOWED = (ir.ShapeFileError, ir.InvalidPolygonError)


def _parse(text, fmt):
    try:
        P = ir.Polygon.from_text(text, fmt=fmt)
    except ALLOWED as err:
        assert str(err) and "\n" not in str(err)   # a one-line message, always
        return None
    assert isinstance(P, ir.Polygon) and P.n >= 3
    assert np.all(np.isfinite(P.vertices))
    return P


# --------------------------------------------------------- raw text / bytes
@FUZZ
@given(text=st.text(max_size=300), fmt=st.sampled_from(["json", "csv", "wkt"]))
def test_random_text(text, fmt):
    _parse(text, fmt)


@FUZZ
@given(raw=st.binary(max_size=300), fmt=st.sampled_from(["json", "csv", "wkt"]))
def test_random_bytes_decoded(raw, fmt):
    _parse(raw.decode("latin-1"), fmt)


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(raw=st.binary(max_size=200), suffix=st.sampled_from([".json", ".csv", ".wkt", ".txt", ""]))
def test_random_files(tmp_path_factory, raw, suffix):
    p = tmp_path_factory.mktemp("fuzz") / f"shape{suffix}"
    p.write_bytes(raw)
    with contextlib.suppress(ALLOWED):
        ir.load_shape(p)


# ----------------------------------------------- structured, near-valid input
numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**400, 10**400),
                    st.booleans(), st.none(), st.text(max_size=3))
pairs = st.lists(numbers, min_size=0, max_size=3)
json_values = st.recursive(
    st.one_of(numbers, pairs),
    lambda inner: st.one_of(st.lists(inner, max_size=6),
                            st.dictionaries(st.sampled_from(["vertices", "name", "type",
                                                             "coordinates", "x"]), inner,
                                            max_size=3)),
    max_leaves=40)


@FUZZ
@given(value=json_values)
def test_json_structures(value):
    try:
        text = json.dumps(value)
    except (ValueError, OverflowError):
        return
    _parse(text, "json")


@FUZZ
@given(ring=st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)), min_size=0,
                     max_size=12),
       wrap=st.sampled_from(["vertices", "bare", "geojson", "nested", "multi"]))
def test_json_rings(ring, wrap):
    ring = [list(p) for p in ring]
    value = {"vertices": {"vertices": ring}, "bare": ring,
             "geojson": {"type": "Polygon", "coordinates": [ring]},
             "nested": [ring, ring], "multi": {"type": "MultiPolygon", "coordinates": [[ring]]}}[wrap]
    _parse(json.dumps(value), "json")


@FUZZ
@given(rows=st.lists(st.lists(st.one_of(st.floats(allow_nan=True).map(repr), st.text(max_size=4)),
                              min_size=0, max_size=3), max_size=12),
       sep=st.sampled_from([",", ";", "\t", ", "]))
def test_csv_rows(rows, sep):
    _parse("\n".join(sep.join(r) for r in rows), "csv")


coord = st.one_of(st.floats(-1e3, 1e3, allow_nan=False).map(lambda x: f"{x:.6g}"),
                  st.sampled_from(["nan", "inf", "-inf", "1e999", "x", ""]))


@FUZZ
@given(points=st.lists(st.tuples(coord, coord), min_size=0, max_size=10),
       head=st.sampled_from(["POLYGON ((", "LINESTRING (", "LINEARRING (", "MULTIPOLYGON (((",
                             "POLYGON Z ((", "POINT (", "GEOMETRYCOLLECTION (POLYGON ((", "POLYGON (("]),
       close=st.booleans(), tail=st.sampled_from(["))", ")", ")))", "", "), (0 0, 1 0, 0 1, 0 0))"]))
def test_wkt_like(points, head, close, tail):
    body = [f"{x} {y}" for x, y in points]
    if close and body:
        body.append(body[0])
    _parse(head + ", ".join(body) + tail, "wkt")


# ----------------------------------------------- the command line, end to end
# Hypothesis over files, numbers and argument lists, with a fixed budget
# (derandomized, a bounded number of examples of bounded cost): every run ends
# with an exit code in {0, 1, 2, 3}, never a traceback, and at most one line on
# stderr for exit 2.  Unexpected exceptions propagate (ICR_REGRASP_DEBUG=1), so
# the test sees them instead of the CLI's last-resort one-line message.
import io  # noqa: E402
import os  # noqa: E402
import tempfile  # noqa: E402

from icr_regrasp.cli import main  # noqa: E402

CLI_FUZZ = settings(max_examples=int(os.environ.get("CLI_FUZZ_N", 200)), deadline=None, derandomize=True,
                    suppress_health_check=list(HealthCheck))
_DIR = tempfile.mkdtemp(prefix="icr-cli-fuzz-")

cli_numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10 ** 30, 10 ** 30).map(str),
    st.sampled_from(["0", "-1", "-5,-2", "1,4", "95", "-inf", "nan", "1e308", "1e-320", "10",
                     "20", "", "abc", "³", "٣", "1,2,3", "9" * 500, ",", "0x10"]))
pair_values = st.one_of(st.tuples(cli_numbers, cli_numbers).map(",".join), cli_numbers)
builtins_ = st.sampled_from(["builtin:square", "builtin:rectangle", "builtin:triangle",
                             "builtin:star-32", "builtin:gear-40", "builtin:star-³",
                             "builtin:star-٣", "builtin:star-99999999999", "builtin:nope",
                             "builtin:gear-2000", "builtin:blob-2", "builtin:", "builtin:star"])
file_bodies = st.one_of(
    st.binary(max_size=200),
    st.text(max_size=200).map(str.encode),
    st.sampled_from([b"0,0\n1,0\n1,1\n0,1\n", b"x,y\n0,0\n2,0\n2,1\n0,1\n", b"0,O\n1,0\n0,1\n",
                     b"[[0,0],[1,1],[1,0],[0,1]]", b"[[" + b"9" * 5000 + b",0],[1,0],[0,1]]",
                     b"<svg>" + b"<g>" * 1200 + b'<rect width="2" height="1"/>' + b"</g>" * 1200
                     + b"</svg>", b"POLYGON ((0 0, 2 0, 2 1, 0 1, 0 0))", b"\x00" * 100,
                     json.dumps({"name": "../../x\n", "vertices": [[0, 0], [2, 0], [2, 1],
                                                                   [0, 1]]}).encode(),
                     json.dumps({"format": "icr-regrasp-plan/1", "perimeter": 6.0,
                                 "half_angle_deg": 10.0, "objective": "fewest",
                                 "start": {"1": 1.0, "2": 4.0}, "goal": {"u": 3.8, "w": 1.2},
                                 "robustness": None, "steps": [
                                     {"kind": "align", "fingers": [1, 2],
                                      "path": [[1.0, 4.0], [1.2, 3.8]]}]}).encode(),
                     b'{"format": "icr-regrasp-plan/1", "perimeter": 1' + b"0" * 400 + b"}",
                     b"shape,half_angle_deg,status\n" + b"x" * 1000 + b",1,ok\n"]))
suffixes = st.sampled_from([".json", ".csv", ".wkt", ".svg", ".txt", ""])


@st.composite
def cli_files(draw):
    path = os.path.join(_DIR, f"f{draw(st.integers(0, 5))}{draw(suffixes)}")
    with open(path, "wb") as fh:
        fh.write(draw(file_bodies))
    return path


def _shape(draw):
    return draw(st.one_of(builtins_, cli_files(), st.just(_DIR), st.just("/no/such/file")))


@st.composite
def cli_argv(draw):
    cmd = draw(st.sampled_from(["graph", "plan", "check", "tables", "sweep", "animate", "bench",
                                "demo", "margins", "nope", None]))
    options = []

    def maybe(flag, values):
        if draw(st.booleans()):
            options.extend([flag, draw(values)] if values is not None else [flag])

    if cmd is None:
        return draw(st.lists(st.one_of(cli_numbers, st.sampled_from(["--version", "-h", "--x"])),
                             max_size=3))
    if cmd in ("graph", "plan", "margins"):
        options = [cmd, _shape(draw)]
        maybe("--half-angle", cli_numbers)
        maybe("--max-edges", cli_numbers)
        maybe("--max-work", st.sampled_from(["1", "0", "100", "50000", "x"]))
        if cmd == "graph":
            maybe("--json", st.sampled_from([os.path.join(_DIR, "g.json"), _DIR,
                                             "/no/such/dir/g.json"]))
            maybe("--no-timings", None)
            maybe("--plot", st.sampled_from(["out.xyz", _DIR, _DIR + "/"]))
        if cmd == "plan":
            maybe("--start", pair_values)
            maybe("--goal", pair_values)
            maybe("--json", st.sampled_from([os.path.join(_DIR, "p.json"), _DIR]))
            maybe("--objective", st.sampled_from(["fewest", "best"]))
        if cmd == "margins":
            options[1] = draw(st.sampled_from(["builtin:square", "builtin:triangle",
                                               "builtin:star-³", _DIR]))
            maybe("--method", st.sampled_from(["lp", "voronoi", "simplex"]))
    elif cmd in ("check", "animate"):
        options = [cmd, draw(cli_files()), _shape(draw)]
        maybe("--half-angle", cli_numbers)
        if cmd == "animate":
            options += ["--out", draw(st.sampled_from(["a.xyz", _DIR, "a"]))]
            maybe("--fps", cli_numbers)
    elif cmd == "tables":
        options = [cmd, "--shapes", _shape(draw)]
        maybe("--half-angles", cli_numbers)
        maybe("--max-edges", cli_numbers)
    elif cmd == "sweep":
        options = [cmd, "--shapes", _shape(draw), "--no-progress", "--synchronous"]
        maybe("--half-angles", cli_numbers)
        maybe("--sizes", st.sampled_from(["16", "0", "99999999999", "x"]))
        maybe("--out", st.one_of(cli_files(), st.just(_DIR), st.just(os.path.join(_DIR, "r.csv"))))
        maybe("--resume", None)
        maybe("--retries", cli_numbers)
        maybe("--max-work", st.sampled_from(["1", "100", "x"]))
    elif cmd == "bench":  # only arguments that are refused before any timing
        options = [cmd, draw(st.sampled_from(["--repeat=-1", "--repeat=0", "--repeat=x",
                                              "--sizes"]))]
        if options[1] == "--sizes":
            options.append(draw(st.sampled_from(["0", "2", "-1", "99999999999", "x"])))
    elif cmd == "demo":
        options = [cmd, "--shape", draw(st.sampled_from(["builtin:star-³", "/no/such",
                                                          "builtin:gear-2000"]))]
        maybe("--half-angle", cli_numbers)
    else:
        options = [cmd]
    return options


@CLI_FUZZ
@given(argv=cli_argv())
def test_cli_never_prints_a_traceback(argv):
    out, err = io.StringIO(), io.StringIO()
    old = os.environ.get("ICR_REGRASP_DEBUG")
    os.environ["ICR_REGRASP_DEBUG"] = "1"
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exc:   # argparse (usage errors, --help, --version)
                code = exc.code or 0
    finally:
        if old is None:
            del os.environ["ICR_REGRASP_DEBUG"]
        else:
            os.environ["ICR_REGRASP_DEBUG"] = old
    text = err.getvalue()
    assert code in (0, 1, 2, 3), (argv, code, text)
    assert "Traceback" not in text, (argv, text)
    if code == 2 and argv:           # no command at all: the usage help, on stderr
        assert text.count("\n") <= 1, (argv, text)
