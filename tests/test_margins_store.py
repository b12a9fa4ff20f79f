"""Margins on disk, in processes and in chunks (icr_regrasp.margins.store)."""

import json
import os

import pytest

import icr_regrasp as ir
from icr_regrasp.margins import store
from icr_regrasp.medial import parallel


@pytest.fixture(scope="module")
def star():
    return ir.switching_graph("builtin:star-40", 15)


def _same(a, b):
    assert list(a) == list(b)
    for k in a:
        ra, rb = a[k], b[k]
        assert (ra.a, ra.b, ra.axis, ra.status) == (rb.a, rb.b, rb.axis, rb.status)
        for x, y in ((ra.value, rb.value), (ra.kept, rb.kept), *zip(ra.center_a, rb.center_a),
                     *zip(ra.center_b, rb.center_b)):
            assert repr(float(x)) == repr(float(y))        # bit for bit (nan too)


@pytest.mark.parametrize("method", ["lp", "voronoi"])
def test_jobs_2_gives_the_margins_of_jobs_1(star, method):
    one = ir.switch_margins(star, method=method, jobs=1, chunk=9)
    two = ir.switch_margins(star, method=method, jobs=2, chunk=9)   # several chunks, 2 processes
    _same(one, two)
    plain = ir.switch_margins(star, method=method)
    assert all(abs(one[k].value - plain[k].value) <= 1e-9 * star.perimeter
               for k in one if one[k].status != "infeasible")


@pytest.mark.parametrize("extra", [{}, {"chunk": 50}])
def test_voronoi_diagrams_in_forked_workers(extra, monkeypatch):
    """With several processes the Voronoi method shares the node diagrams out (forked
    workers) and searches here: the margins are those of one process, bit for bit."""
    monkeypatch.setattr(parallel, "_FORK_PIECES", 1)
    one = ir.switch_margins(ir.switching_graph("builtin:star-128", 15), method="voronoi")
    for jobs in (2, "auto"):
        sg = ir.switching_graph("builtin:star-128", 15)
        _same(one, ir.switch_margins(sg, method="voronoi", jobs=jobs, **extra))
        if parallel.parallel_build_available():
            # built for this graph (some nodes on the pieces the search reads only)
            built = set(sg.cache("voronoi")) | set(sg.cache("voronoi_pieces"))
            assert len(built) == sg.num_nodes


def test_resolve_jobs(monkeypatch):
    assert store.resolve_jobs("auto", "lp") == 1
    assert store.resolve_jobs("auto", "voronoi") >= 1
    monkeypatch.setattr(store, "parallel_build_available", lambda: False)
    assert store.resolve_jobs("auto", "voronoi") == 1       # no fork: no workers by default
    monkeypatch.undo()
    assert store.resolve_jobs(4, "lp") == 4
    for bad in (0, -2, 1.5, True, "all", None):
        with pytest.raises(ir.InvalidInputError, match="jobs must be a positive integer or 'auto'"):
            store.resolve_jobs(bad, "voronoi")


def test_cache_round_trip(star, tmp_path):
    first = ir.switch_margins(star, method="voronoi", cache=tmp_path)
    files = list(tmp_path.iterdir())
    assert len(files) == 1 and files[0].name.startswith("margins-")
    again = ir.switch_margins(star, method="voronoi", cache=tmp_path)
    _same(first, again)
    assert all(r.stats.get("cached") for r in again.values())
    # a subset is served from the file, in the order asked
    keys = list(first)[::-3]
    part = ir.switch_margins(star, method="voronoi", cache=tmp_path, edges=keys)
    assert list(part) == keys


def test_cache_keys_separate_method_solver_and_angle(star, tmp_path):
    edges = list(ir.switch_margins(star, method="voronoi"))[:3]
    ir.switch_margins(star, method="voronoi", cache=tmp_path, edges=edges)
    ir.switch_margins(star, method="lp", cache=tmp_path, edges=edges)
    ir.switch_margins(star, method="lp", solver="LINPROG", cache=tmp_path, edges=edges)
    other = ir.switching_graph("builtin:star-40", 20)
    e2 = list(ir.switch_margins(other, method="voronoi"))[:2]
    ir.switch_margins(other, method="voronoi", cache=tmp_path, edges=e2)
    assert len(list(tmp_path.glob("margins-*.json"))) == 4
    k1 = store.cache_key(star, "lp", "CLARABEL", {})
    assert k1 != store.cache_key(star, "lp", "CLARABEL", {"max_iter": 50})
    assert k1 != store.cache_key(other, "lp", "CLARABEL", {})


def test_writers_merge_and_leave_no_temporary_files(star, tmp_path):
    allk = list(ir.switch_margins(star, method="voronoi"))
    ir.switch_margins(star, method="voronoi", cache=tmp_path, edges=allk[:5])
    ir.switch_margins(star, method="voronoi", cache=tmp_path, edges=allk[5:9])
    (path,) = tmp_path.glob("margins-*.json")
    doc = json.loads(path.read_text())
    assert doc["format"] == store.FORMAT and len(doc["results"]) == 9
    assert [p.name for p in tmp_path.iterdir()] == [path.name]


@pytest.mark.parametrize("garbage", ["{not json", '{"format": "other/1"}', "[]",
                                     '{"format": "icr-regrasp-margins/1", "key": null}'])
def test_corrupt_cache_file_is_ignored_with_a_warning(star, tmp_path, garbage):
    edges = list(ir.switch_margins(star, method="voronoi"))[:4]
    ref = ir.switch_margins(star, method="voronoi", cache=tmp_path, edges=edges)
    (path,) = tmp_path.glob("margins-*.json")
    path.write_text(garbage)
    with pytest.warns(ir.CacheWarning, match="ignoring the unreadable margins cache"):
        got = ir.switch_margins(star, method="voronoi", cache=tmp_path, edges=edges)
    _same(ref, got)
    assert json.loads(path.read_text())["format"] == store.FORMAT     # rewritten


def test_bad_options(star, tmp_path):
    with pytest.raises(ir.InvalidInputError, match="jobs must be a positive integer or 'auto', got 0"):
        ir.switch_margins(star, jobs=0)
    with pytest.raises(ir.InvalidInputError, match="chunk must be a positive integer"):
        ir.switch_margins(star, progress=True, chunk=0)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ir.InvalidInputError, match="margins cache directory"):
        ir.switch_margins(star, method="voronoi", cache=os.fspath(blocker))


def test_progress_object_is_updated(star):
    class Bar:
        n = 0

        def update(self, k):
            self.n += k

    bar = Bar()
    res = ir.switch_margins(star, method="voronoi", progress=bar, chunk=7)
    assert bar.n == len(res)


def test_no_progress_bar_when_stderr_is_not_a_terminal(star, capsys):
    ir.switch_margins(star, method="voronoi", progress=True, chunk=5)
    assert capsys.readouterr().err == ""


# ------------------------------------------------------------ a cached value is a claim
TAMPER = {"up 10 %": lambda v: 1.1 * v, "down 100x": lambda v: v / 100, "all 50": lambda v: 50.0,
          "nan": lambda v: float("nan"), "negative": lambda v: -1.0}


def _tamper(path, edit, field=3):
    doc = json.loads(path.read_text())
    for row in doc["results"]:
        if isinstance(row[field], float):
            row[field] = edit(row[field])
    path.write_text(json.dumps(doc))


@pytest.mark.parametrize("method", ["lp", "voronoi"])
@pytest.mark.parametrize("how", list(TAMPER))
def test_tampered_cache_never_changes_a_margin(star, tmp_path, method, how):
    ref = ir.switch_margins(star, method=method, cache=tmp_path)
    (path,) = tmp_path.glob("margins-*.json")
    _tamper(path, TAMPER[how])
    with pytest.warns(ir.CacheWarning, match=r"the margins cache .*margins-.*\.json holds \d+ "
                      r"result\(s\) that fail their certificate"):
        got = ir.switch_margins(star, method=method, cache=tmp_path)
    _same(ref, got)
    _same(ref, ir.switch_margins(star, method=method, cache=tmp_path))   # the file repaired


def test_tampered_dual_bound_or_kept_finger_is_recomputed(star, tmp_path):
    ref = ir.switch_margins(star, method="lp", cache=tmp_path)
    (path,) = tmp_path.glob("margins-*.json")
    doc = json.loads(path.read_text())
    for row in doc["results"][:3]:
        row[8]["upper"] = 2.0 * row[3]        # a dual bound above the value: not optimal
    for row in doc["results"][3:6]:
        row[4] = row[4] + 0.5                 # the kept finger moved
    path.write_text(json.dumps(doc))
    with pytest.warns(ir.CacheWarning, match="holds 6 result"):
        got = ir.switch_margins(star, method="lp", cache=tmp_path)
    # the six solved again in a smaller batch: the same optimum, to the solver's accuracy
    assert all(abs(got[k].value - ref[k].value) <= 1e-9 * star.perimeter for k in ref)
    assert sum(not got[k].stats.get("cached") for k in got) == 6


def test_foreign_version_or_code_is_not_served(star, tmp_path, monkeypatch):
    ref = ir.switch_margins(star, method="voronoi", cache=tmp_path)
    (path,) = tmp_path.glob("margins-*.json")
    doc = json.loads(path.read_text())
    doc["key"]["version"] = "0.0.1"
    _tamper(path, TAMPER["all 50"])
    bad = json.loads(path.read_text())
    bad["key"] = doc["key"]
    path.write_text(json.dumps(bad))
    with pytest.warns(ir.CacheWarning, match="not a margins cache of this shape"):
        _same(ref, ir.switch_margins(star, method="voronoi", cache=tmp_path))
    # other code (same version): another key, another file
    monkeypatch.setattr(store, "code_fingerprint", lambda: "0" * 16)
    assert store.cache_key(star, "lp", "CLARABEL", {})["code"] == "0" * 16
    other = store.cache_path(tmp_path, store.cache_key(star, "voronoi", None, {}))
    assert other != str(path)


def test_cache_rows_off_the_graph_are_dropped(star, tmp_path):
    ref = ir.switch_margins(star, method="voronoi", cache=tmp_path)
    (path,) = tmp_path.glob("margins-*.json")
    doc = json.loads(path.read_text())
    doc["results"][0][0] = 10 ** 400          # a node that does not exist
    path.write_text(json.dumps(doc))
    _same(ref, ir.switch_margins(star, method="voronoi", cache=tmp_path))


def test_tampered_cache_never_changes_a_robust_plan(tmp_path):
    sg = ir.switching_graph("builtin:star-40", 20)
    s, g = ir.example_query(sg, min_switches=2)
    ref = ir.plan_regrasp(sg, s, g, objective="robust", method="voronoi", cache=tmp_path)
    (path,) = tmp_path.glob("margins-*.json")
    for how in ("up 10 %", "down 100x", "all 50"):
        _tamper(path, TAMPER[how])
        fresh = ir.switching_graph("builtin:star-40", 20)
        with pytest.warns(ir.CacheWarning, match="fail their certificate"):
            got = ir.plan_regrasp(fresh, s, g, objective="robust", method="voronoi",
                                  cache=tmp_path)
        assert got.robustness == ref.robustness
        assert ir.check_plan(fresh.polygon, 20, got).ok
