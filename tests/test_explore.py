"""``icr-regrasp explore``: the JSON API against the library, its errors, and the page in Chromium.

API tests use Starlette's TestClient (no browser).  Browser tests drive the
page with Playwright and the system's Chromium (``/usr/bin/chromium``); they
skip with the reason when either is missing, unless ``ICR_EXPLORE_REQUIRE_BROWSER=1``
(CI), where a missing browser is a failure.  Screenshots of every view go
into ``$ICR_EXPLORE_ARTIFACTS`` (default: a pytest temporary folder).
"""

import base64
import json
import logging
import math
import os
import re
import subprocess
import sys
import threading
import warnings
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

pytest.importorskip("httpx", reason="the API tests use Starlette's TestClient, which needs httpx")

with warnings.catch_warnings():      # starlette's note on httpx versions is not ours
    warnings.simplefilter("ignore")
    from starlette.testclient import TestClient

import icr_regrasp as ir
from icr_regrasp.cli import main
from icr_regrasp.explore import shots
from icr_regrasp.explore.api import Explorer, polygon_from_spec
from icr_regrasp.explore.server import ServerThread, create_app
from icr_regrasp.testing import hand_bases

ROOT = Path(__file__).resolve().parents[1]
LOCAL = ["127.0.0.1", "localhost"]


@pytest.fixture(scope="module")
def explorer():
    return Explorer("builtin:star-128", 20.0, max_edges=1000, max_upload_bytes=64 * 1024)


@pytest.fixture(scope="module")
def client(explorer):
    with TestClient(create_app(explorer, allowed_hosts=LOCAL), base_url="http://127.0.0.1",
                    raise_server_exceptions=False) as c:
        yield c


@pytest.fixture(scope="module")
def star():
    return ir.switching_graph("builtin:star-128", 20)


def _err(res, status, kind, pattern):
    assert res.status_code == status, res.text
    body = res.json()
    assert set(body) == {"error"} and body["error"]["type"] == kind, body
    assert re.search(pattern, body["error"]["message"]), body["error"]["message"]
    assert "Traceback" not in res.text
    return body["error"]["message"]


# ============================================================ the API against the library
def test_info_names_defaults_and_limits(client, explorer):
    info = client.get("/api/info").json()
    assert info["default"] == {"shape_id": explorer.default_shape_id, "half_angle_deg": 20.0,
                               "hand_id": None}
    assert info["limits"] == {"max_edges": 1000, "max_upload_bytes": 64 * 1024}
    assert "star-128" in info["builtins"] and info["hand"] is None


@pytest.mark.parametrize("shape, deg", [("builtin:star-128", 20), ("builtin:gear-48", 15),
                                        ("builtin:rectangle", 10)])
def test_graph_answer_is_the_librarys_graph(client, shape, deg):
    g = client.post("/api/graph", json={"shape": shape, "half_angle_deg": deg}).json()
    sg = ir.switching_graph(shape, deg)
    s = g["summary"]
    assert (s["n"], s["num_pieces"], s["num_nodes"], s["num_edges"], s["num_components"]) == \
        (sg.polygon.n, sg.grasps.num_pieces, sg.num_nodes, sg.num_edges, sg.num_components)
    assert np.allclose(g["polygon"]["vertices"], sg.polygon.vertices)
    assert g["polygon"]["perimeter"] == pytest.approx(sg.perimeter, rel=1e-15)
    pieces = g["geometry"]["pieces"]
    assert pieces["node"] == sg.nodes.piece_node.tolist()
    assert pieces["counts"] == sg.grasps.counts.tolist()
    xy = np.frombuffer(base64.b64decode(pieces["coords"]), "<f4").reshape(-1, 2)
    V = sg.grasps.vertices
    want = V[np.arange(V.shape[1])[None, :] < sg.grasps.counts[:, None]]
    assert xy.shape == want.shape and np.allclose(xy, want, rtol=1e-6, atol=1e-6 * sg.perimeter)
    # every node's label point lies in that node, so the page can name it
    for nd in g["geometry"]["nodes"]:
        assert sg.node_at(*nd["label"]) == nd["id"]
        assert nd["u_arcs"] == sg.graph.nodes[nd["id"]]["u_arcs"]
    edges = {(e["a"], e["b"]): e["axes"] for e in g["geometry"]["edges"]}
    assert edges == {(a, b): d["axes"] for a, b, d in sg.graph.edges(data=True)}
    assert g["hand"] is None


def test_grasp_answers_match_node_at_icr_and_the_direct_test(client, explorer, star):
    rng = np.random.default_rng(3)
    L = star.perimeter
    s, g = ir.example_query(star)
    grasps = [s, g, (s[1], s[0])] + [tuple(x) for x in rng.uniform(0, L, (25, 2))]
    sid = explorer.default_shape_id
    n_fc = 0
    for u, w in grasps:
        a = client.post("/api/grasp", json={"shape_id": sid, "half_angle_deg": 20,
                                            "u": u, "w": w}).json()
        assert a["node"] == star.node_at(u, w)
        assert a["mirror_node"] == star.node_at(w, u)
        assert a["direct_test"] == bool(ir.is_force_closure(star.polygon, u, w, 20))
        assert a["force_closure"] == (a["node"] is not None)
        if a["force_closure"]:
            n_fc += 1
            assert a["icr_size"] == pytest.approx(star.icr(u, w), rel=1e-12)
            t = a["icr_size"]
            assert a["regions"] == [pytest.approx([u - t, u + t]), pytest.approx([w - t, w + t])]
            assert a["message"].startswith(f"({u:.4g}, {w:.4g}) is force closure: node {a['node']}")
        else:
            assert a["icr_size"] == 0 and a["regions"] is None
            assert "is not force closure" in a["message"]
        e, _f, x, _y = star.polygon.contact(u)
        assert a["contacts"][0]["edge"] == e and a["contacts"][0]["x"] == pytest.approx(x)
    assert n_fc >= 3


@pytest.mark.parametrize("objective", ["fewest", "robust"])
def test_plan_answer_is_the_librarys_plan_and_the_checker_agrees(client, objective):
    shape, deg = "builtin:gear-48", 20
    sg = ir.switching_graph(shape, deg)
    start, goal = ir.example_query(sg)
    a = client.post("/api/plan", json={"shape": shape, "half_angle_deg": deg, "start": list(start),
                                       "goal": list(goal), "objective": objective}).json()
    plan = ir.plan_regrasp(sg, start, goal, objective=objective)
    assert a["plan"] == json.loads(plan.to_json())
    assert a["text"] == plan.describe(sg.polygon)          # what `icr-regrasp plan` prints
    report = ir.check_plan(sg.polygon, deg, plan)
    assert a["check"]["ok"] is report.ok is True
    assert a["check"]["text"] == str(report)
    assert a["num_switches"] == plan.num_switches >= 2
    assert len(a["moments"]) == len(plan.steps)
    for st, m in zip(plan.steps, a["moments"]):
        assert m["kind"] == st["kind"]
        if st["kind"] == "switch":
            assert m["place_at"] == st["at"] and m["three"][str(st["place"])] == st["at"]
            assert m["size_before"] == pytest.approx(sg.icr(m["keep_at"], m["release_at"]))
            assert m["from_node"] == sg.node_at(m["keep_at"], m["release_at"])
            if objective == "robust":
                assert min(m["size_before"], m["size_after"]) >= st["margin"] * (1 - 1e-6)


def test_check_endpoint_finds_a_broken_plan(client):
    sg = ir.switching_graph("builtin:rectangle", 10)
    plan = ir.plan_regrasp(sg, (1.0, 4.0), (1.2, 3.8)).to_dict()
    ok = client.post("/api/check", json={"shape": "builtin:rectangle", "half_angle_deg": 10,
                                         "plan": plan}).json()
    assert ok["check"]["ok"] is True
    plan["steps"][0]["path"][-1] = [1.2, 4.2]
    bad = client.post("/api/check", json={"shape": "builtin:rectangle", "half_angle_deg": 10,
                                          "plan": plan}).json()["check"]
    assert bad["ok"] is False and bad["text"].startswith("PROBLEMS")
    assert bad["problems"] == ir.check_plan(sg.polygon, 10, plan).problems


def test_example_query_is_the_librarys(client, star):
    q = client.post("/api/example", json={}).json()
    assert (tuple(q["start"]), tuple(q["goal"])) == ir.example_query(star)


@pytest.mark.parametrize("spec, name, n", [
    ({"text": "0,0\n2,0\n2,1\n0,1\n", "filename": "box.csv"}, "box", 4),
    ({"text": '{"vertices": [[0,0],[3,0],[0,2]]}', "format": "json"}, "uploaded", 3),
    ({"text": "POLYGON ((0 0, 4 0, 4 1, 0 1, 0 0))", "filename": "bar.wkt"}, "bar", 4),
    ({"text": '<svg><path d="M 0 0 h 3 v 2 h -3 z"/></svg>', "filename": "card.svg"}, "card", 4),
    ({"text": ' <svg><path d="M 0 0 h 5 v 2 h -5 z"/></svg>'}, "uploaded", 4),
    ({"text": "0,0\n7,0\n7,1\n0,1\n", "filename": "box"}, "box", 4),
    ({"vertices": [[0, 0], [2, 0], [1, 1.5]], "name": "tri"}, "tri", 3),
])
def test_uploads_are_content_in_any_format(client, spec, name, n):
    g = client.post("/api/graph", json={"shape": spec, "half_angle_deg": 15}).json()
    assert g["polygon"]["name"] == name and g["summary"]["n"] == n


@pytest.mark.parametrize("text, filename", [
    ("0,0\n2,0\n2,1\n0,1\n", "box.txt"), ("0,0\n2,0\n2,1\n0,1\n", "box"),
    ('{"vertices": [[0,0],[3,0],[0,2]], "name": "inner"}', "tri"),
    ("POLYGON ((0 0, 4 0, 4 1, 0 1, 0 0))", "bar"),
    ('<svg><rect width="3" height="2"/></svg>', "card"),
    ('<svg><rect width="3" height="2"/></svg>', "card.SVG"),
])
def test_an_upload_is_read_as_its_file_would_be(tmp_path, text, filename):
    """One format rule (the library's shape_format) for uploads and files: same polygon, name."""
    (tmp_path / filename).write_text(text)
    P, Q = polygon_from_spec({"text": text, "filename": filename}), ir.load_shape(tmp_path / filename)
    assert (P.name, P.vertices.tolist()) == (Q.name, Q.vertices.tolist())


# ============================================================ bad input: one clear message
def test_bad_upload_says_why(client):
    _err(client.post("/api/graph", json={"shape": {"text": "{not json", "filename": "x.json"}}),
         422, "ShapeFileError", r"^x\.json: not valid JSON: Expecting property name")
    _err(client.post("/api/graph", json={"shape": {"text": "0,0\n1,1\n1,0\n0,1\n",
                                                  "format": "csv"}}),
         422, "InvalidPolygonError", r"not simple|intersect|self")
    _err(client.post("/api/graph", json={"shape": {"text": "<svg><g/></svg>", "format": "svg"}}),
         422, "ShapeFileError", r"no closed outline")
    _err(client.post("/api/graph", json={"shape": {
        "text": '<!DOCTYPE svg [<!ENTITY a "aaaa">]><svg><path d="M0 0h1v1z"/></svg>',
        "format": "svg"}}), 422, "ShapeFileError", r"DOCTYPE or ENTITY declaration is refused")
    _err(client.post("/api/graph", json={"shape": {"text": "x", "format": "docx"}}),
         400, "BadRequest", r"unknown shape format 'docx'")
    _err(client.post("/api/graph", json={"shape": {"text": "0,0\n1,0\n0,1", "filename": "x.docx"}}),
         400, "BadRequest", r"unknown shape format 'docx'")    # an ending no shape file has


def test_huge_uploads_and_polygons_are_refused(client):
    big = "0,0\n" * 20000                          # 80 kB > the 64 kB limit
    _err(client.post("/api/graph", json={"shape": {"text": big, "format": "csv"}}),
         413, "TooLarge", r"^the upload is 78 kB, more than the limit of 64 kB$")
    _err(client.post("/api/graph", content=b'{"shape": "' + b"x" * 200_000 + b'"}',
                     headers={"content-type": "application/json"}),
         413, "TooLarge", r"more than the limit of \d+")
    _err(client.post("/api/graph", json={"shape": "builtin:blob-5000"}),
         413, "TooLargeError", r"builtin:blob-5000 has 5000 edges, more than max_edges=1000")
    ring = [[np.cos(t), np.sin(t)] for t in np.linspace(0, 2 * np.pi, 1200, endpoint=False)]
    _err(client.post("/api/graph", json={"shape": {"vertices": ring}}),
         413, "TooLargeError", r"1200 vertices, more than max_edges=1000")


def test_no_file_path_is_ever_read(client, tmp_path):
    f = tmp_path / "secret.json"
    f.write_text('{"vertices": [[0,0],[1,0],[0,1]]}')
    for spec in (str(f), {"builtin": "../../etc/passwd"}, {"builtin": str(f)}):
        _err(client.post("/api/graph", json={"shape": spec}), 400, "BadRequest",
             r"file paths are not read|unknown built-in shape")
    with pytest.raises(Exception, match="file paths are not read"):
        polygon_from_spec(str(f))


def test_not_force_closure_and_no_sequence_are_clear(client, explorer):
    sid = explorer.default_shape_id
    _err(client.post("/api/plan", json={"shape_id": sid, "start": [1.0, 2.0], "goal": [3.0, 4.0]}),
         422, "NotForceClosure",
         r"^the start grasp \(u, w\) = \(1\.0, 2\.0\) is not strictly force closure at half-angle 20 deg$")
    # the rectangle's bottom-top and left-right grasps: no switch joins them
    _err(client.post("/api/plan", json={"shape": "builtin:rectangle", "half_angle_deg": 10,
                                        "start": [1.0, 4.0], "goal": [2.5, 5.5]}),
         409, "NoRegraspSequence", r"^the start \(1, 4\) lies in node\(s\) .* of component\(s\)")


@pytest.mark.parametrize("body, status, kind, pattern", [
    (b"{not json", 400, "BadJSON", r"^the request body is not valid JSON: Expecting property name"),
    (b"[1, 2]", 400, "BadJSON", r"must be a JSON object"),
    (b"\xff\xfe", 400, "BadJSON", r"not valid JSON"),
    (b'{"u": 1}', 400, "BadRequest", r"^missing field 'w'$"),
    (b'{"u": "1", "w": 2}', 400, "BadRequest", r"^'u' must be a finite number, got a string$"),
    (b'{"u": 1, "w": 2, "half_angle_deg": 95}', 400, "BadRequest", r"must be in \(0, 90\) degrees"),
    (b'{"u": 1, "w": 2, "shape_id": "0123"}', 404, "UnknownShape", r"unknown shape_id '0123'"),
    (b'{"u": 1, "w": 2, "shape": 5}', 400, "BadRequest", r"'shape' must be a string or an object"),
])
def test_bad_queries_get_a_json_error(client, body, status, kind, pattern):
    _err(client.post("/api/grasp", content=body, headers={"content-type": "application/json"}),
         status, kind, pattern)


def test_bad_plan_requests(client):
    _err(client.post("/api/plan", json={"start": [1, 2]}), 400, "BadRequest", r"missing field 'goal'")
    _err(client.post("/api/plan", json={"start": [1, 2], "goal": [1, "x"]}), 400, "BadRequest",
         r"'goal' must be a grasp \[u, w\]")
    _err(client.post("/api/plan", json={"start": [1, 2], "goal": [3, 4], "objective": "fast"}),
         400, "BadRequest", r"'objective' must be one of 'fewest', 'robust'")
    _err(client.post("/api/check", json={"plan": {"format": "x"}}), 422, "PlanFormatError", r"format")


def test_routes_hosts_and_the_one_log_line(client, caplog):
    _err(client.get("/api/nothing"), 404, "NotFound", r"no API route /api/nothing")
    _err(client.get("/api/plan"), 405, "MethodNotAllowed", r"GET is not allowed")
    assert client.get("/").text.startswith("<!doctype html>")
    assert 'from "./views.js"' in client.get("/static/app.js").text   # a plain ES module
    assert client.get("/static/app.js").headers["content-type"].startswith(("text/javascript",
                                                                              "application/javascript"))
    other = TestClient(client.app, base_url="http://evil.example")
    assert other.get("/api/info").status_code == 400          # DNS rebinding: host refused
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="icr_regrasp.explore"):
        client.post("/api/graph", json={"shape": {"text": "{bad", "format": "json"}})
    lines = [r.getMessage() for r in caplog.records if r.name == "icr_regrasp.explore"]
    assert len(lines) == 1 and "\n" not in lines[0]
    assert lines[0].startswith("POST /api/graph -> 422 ShapeFileError: uploaded JSON: not valid JSON")
    assert all(r.exc_info is None for r in caplog.records)


def test_non_finite_numbers_become_null():
    class Odd(Explorer):
        def example(self, body):
            return {"start": [float("nan"), 1.0], "goal": None, "x": float("inf")}

    with TestClient(create_app(Odd())) as c:
        assert c.post("/api/example", json={}).json() == {"start": [None, 1.0], "goal": None,
                                                           "x": None}


def test_internal_errors_keep_the_server_serving(explorer, caplog):
    class Broken(Explorer):
        def grasp(self, body):
            raise RuntimeError("boom")

    with TestClient(create_app(Broken()), raise_server_exceptions=False) as c, \
            caplog.at_level(logging.ERROR, logger="icr_regrasp.explore"):
        _err(c.post("/api/grasp", json={}), 500, "InternalError", r"^internal error \(RuntimeError: boom\)$")
        assert c.get("/api/info").status_code == 200
    assert [r.getMessage() for r in caplog.records] == [
        "POST /api/grasp -> 500 InternalError: internal error (RuntimeError: boom)"]


def test_concurrent_tabs_do_not_disturb_each_other(client, explorer):
    """Two shapes and two angles at once, many times: every answer is the library's."""
    want = {}
    jobs = [("builtin:star-128", 20.0), ("builtin:star-128", 16.0), ("builtin:gear-48", 20.0),
            ("builtin:star-40", 12.0)]
    for shape, deg in jobs:
        sg = ir.switching_graph(shape, deg)
        q = ir.example_query(sg, min_switches=1)
        want[(shape, deg)] = (sg.num_nodes, q, sg.node_at(*q[0]), sg.icr(*q[0]),
                              ir.plan_regrasp(sg, *q).to_dict())
    errors = []

    def tab(shape, deg):
        try:
            for _ in range(4):
                nn, q, node, size, plan = want[(shape, deg)]
                g = client.post("/api/graph", json={"shape": shape, "half_angle_deg": deg}).json()
                assert g["summary"]["num_nodes"] == nn
                a = client.post("/api/grasp", json={"shape_id": g["shape_id"], "half_angle_deg": deg,
                                                    "u": q[0][0], "w": q[0][1]}).json()
                assert a["node"] == node and a["icr_size"] == pytest.approx(size)
                p = client.post("/api/plan", json={"shape_id": g["shape_id"], "half_angle_deg": deg,
                                                   "start": list(q[0]), "goal": list(q[1])}).json()
                assert p["plan"] == json.loads(json.dumps(plan)) and p["check"]["ok"]
        except Exception as err:  # noqa: BLE001 - reported below
            errors.append(f"{shape} {deg}: {err!r}")

    threads = [threading.Thread(target=tab, args=j) for j in jobs * 2]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []


# ============================================================ the command line
def test_explore_is_a_cli_command(capsys):
    with pytest.raises(SystemExit) as ex:
        main(["explore", "--help"])
    assert ex.value.code == 0
    out = capsys.readouterr().out
    for opt in ("--half-angle", "--hand", "--port", "--no-browser", "--host", "--max-edges", "[shape]"):
        assert opt in out
    assert main(["explore", "missing-shape.json", "--no-browser"]) == 2
    assert capsys.readouterr().err == "icr-regrasp: error: shape file not found: 'missing-shape.json'\n"
    assert main(["explore", "--half-angle", "95", "--no-browser"]) == 2
    assert "(0, 90) degrees" in capsys.readouterr().err


def test_explore_serves_on_a_free_port_and_warns_off_localhost():
    import httpx

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "icr_regrasp", "explore", "builtin:star-40",
                             "--port", "0", "--no-browser", "--host", "0.0.0.0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = proc.stdout.readline()
        m = re.search(r"serving builtin:star-40 at 20 deg on (http://127\.0\.0\.1:(\d+)/)", line)
        assert m, line
        r = httpx.get(m.group(1) + "api/info", timeout=10)
        assert r.status_code == 200 and r.json()["default"]["half_angle_deg"] == 20.0
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=20)
    assert "warning: listening on 0.0.0.0: anyone who can reach this machine" in err
    assert "Traceback" not in err


def test_browser_missing_says_why(monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "playwright" else real(name, *a))
    assert shots.browser_missing().startswith("the playwright Python package is not installed")
    monkeypatch.setattr(importlib.util, "find_spec", real)
    monkeypatch.setattr(shots, "chromium_path", lambda: None)
    assert shots.browser_missing().startswith("no Chromium found")


# ============================================================ in a real browser
MISSING = shots.browser_missing()
REQUIRE = os.environ.get("ICR_EXPLORE_REQUIRE_BROWSER") == "1"


@pytest.fixture(scope="module")
def artefacts(tmp_path_factory):
    d = os.environ.get("ICR_EXPLORE_ARTIFACTS")
    path = Path(d) if d else tmp_path_factory.mktemp("explore-screenshots")
    path.mkdir(parents=True, exist_ok=True)
    return path


@pytest.fixture(scope="module")
def served():
    if MISSING:
        if REQUIRE:
            pytest.fail(f"browser tests required but {MISSING}")
        pytest.skip(f"browser tests skipped: {MISSING}")
    from playwright.sync_api import sync_playwright

    ex = Explorer("builtin:star-128", 20.0)
    with ServerThread(create_app(ex, allowed_hosts=LOCAL)) as srv, sync_playwright() as pw:
        browser = shots.launch(pw)
        try:
            yield srv, browser
        finally:
            browser.close()


@pytest.fixture
def page(served):
    srv, browser = served
    pg = shots.open_page(browser, srv.url)
    problems = []
    pg.on("pageerror", lambda e: problems.append(str(e)))
    yield pg
    pg.close()
    assert problems == [], problems


def _box(page, sel):
    return page.locator(sel).bounding_box()


def _inside(inner, outer, slack=1.0):
    return (inner["x"] >= outer["x"] - slack and inner["y"] >= outer["y"] - slack
            and inner["x"] + inner["width"] <= outer["x"] + outer["width"] + slack
            and inner["y"] + inner["height"] <= outer["y"] + outer["height"] + slack)


def test_page_draws_the_three_views(page, star):
    assert "star-128: 128 edges" in page.inner_text("#summary")
    assert f"{star.num_nodes} nodes, {star.num_edges} switching edges" in page.inner_text("#summary")
    assert page.locator("#space-pieces path").count() == star.num_nodes
    assert page.locator("#graph-nodes circle").count() == star.num_nodes
    assert page.locator("#graph-edges line").count() == star.num_edges
    assert page.locator("#hand-layer").count() == 1
    view = _box(page, "#object-view")
    outline = _box(page, "#object-outline")
    assert _inside(outline, view) and outline["width"] > 0.4 * view["width"] * 0.5
    space = _box(page, "#space-view")
    for v in (0, star.num_nodes - 1):
        assert _inside(_box(page, f"#space-pieces path[data-node='{v}']"), space)
    # a node's label sits on its pieces: the page hit-tests the label point to that node
    nd = page.evaluate("() => window.explore.data.geometry.nodes[5]")
    x, y = shots.to_screen(page, "space-view", nd["label"][0], star.perimeter - nd["label"][1])
    hit = page.evaluate("([x, y]) => document.elementsFromPoint(x, y).map(e => e.dataset.node)"
                        ".filter(v => v !== undefined)", [x, y])
    assert hit[0] == "5"


def test_clicking_two_boundary_points_sets_a_grasp(page, star):
    P = star.polygon
    (u, w), _ = ir.example_query(star)
    for x in (u, w):
        px, py = P.point_at(x)
        page.mouse.click(*shots.to_screen(page, "object-view", px, -py))
    page.wait_for_function("() => window.explore.grasp && window.explore.grasp.answer")
    a = page.evaluate("() => window.explore.grasp.answer")
    assert abs(a["u"] - u) < 0.5 and abs(a["w"] - w) < 0.5        # within a pixel or so
    assert a["node"] == star.node_at(a["u"], a["w"]) is not None
    assert a["icr_size"] == pytest.approx(star.icr(a["u"], a["w"]), rel=1e-9)
    info = page.inner_text("#grasp-info")
    assert info.startswith("force closure") and f"node {a['node']}" in info
    shown = float(re.search(r"ICR size ([0-9.e+-]+)", info).group(1))
    assert shown == pytest.approx(a["icr_size"], rel=1e-3)
    # the fingers are drawn where the contacts are, with cones and ICR arcs
    for k, x in ((1, a["u"]), (2, a["w"])):
        px, py = P.point_at(x)
        sx, sy = shots.to_screen(page, "object-view", px, -py)
        b = _box(page, f"#object-fingers circle[data-finger='{k}']")
        assert abs(b["x"] + b["width"] / 2 - sx) < 2 and abs(b["y"] + b["height"] / 2 - sy) < 2
    assert page.locator("#object-cones path").count() == 2
    assert page.locator("#object-regions path").count() == 2
    assert page.locator("#object-actions line.bad").count() == 0
    # the same grasp is marked in grasp space, with its ICR square
    gx, gy = shots.to_screen(page, "space-view", a["u"], star.perimeter - a["w"])
    b = _box(page, "#space-grasp")
    assert abs(b["x"] + b["width"] / 2 - gx) < 2 and abs(b["y"] + b["height"] / 2 - gy) < 2
    assert page.locator("#space-overlay rect.square").count() >= 1
    # dragging finger 2 slides it along the boundary and updates the answer
    b = _box(page, "#object-fingers circle[data-finger='2']")
    page.mouse.move(b["x"] + b["width"] / 2, b["y"] + b["height"] / 2)
    page.mouse.down()
    qx, qy = P.point_at(a["w"] + 2.0)
    page.mouse.move(*shots.to_screen(page, "object-view", qx, -qy), steps=5)
    page.mouse.up()
    page.wait_for_function("() => window.explore.grasp.answer && "
                           f"Math.abs(window.explore.grasp.answer.w - {a['w']}) > 0.5")
    b2 = page.evaluate("() => window.explore.grasp.answer")
    assert b2["u"] == pytest.approx(a["u"]) and b2["w"] == pytest.approx(a["w"] + 2.0, abs=0.6)
    assert b2["node"] == star.node_at(b2["u"], b2["w"])


def test_the_wheel_zooms_grasp_space_about_the_cursor(page, star):
    (u, w), _ = ir.example_query(star)
    L = star.perimeter
    page.mouse.click(*shots.to_screen(page, "space-view", u, L - w))
    page.wait_for_function("() => window.explore.grasp && window.explore.grasp.answer")
    a = page.evaluate("() => window.explore.grasp.answer")
    def square():   # the on-screen side of the ICR square (without its outline)
        return page.evaluate("() => document.querySelector('#space-overlay rect.square')"
                             ".getBoundingClientRect().width")

    w0 = square()
    cross = _box(page, "#space-grasp")
    assert page.locator("#space-reset").is_hidden()
    for _ in range(6):
        page.mouse.wheel(0, -100)
    page.wait_for_function("() => window.explore.space.zoom > 3.8")
    z = page.evaluate("() => window.explore.space.zoom")
    assert z == pytest.approx(1.25 ** 6)
    assert square() == pytest.approx(w0 * z, rel=0.02)            # the square grows with the zoom
    b = _box(page, "#space-grasp")                           # the grasp stays under the cursor
    assert abs(b["x"] - cross["x"]) < 3 and abs(b["width"] - cross["width"]) < 1
    gx, gy = shots.to_screen(page, "space-view", a["u"], L - a["w"])
    assert abs(b["x"] + b["width"] / 2 - gx) < 1.5 and abs(b["y"] + b["height"] / 2 - gy) < 1.5
    assert page.inner_text("#space-reset").startswith("reset zoom (3.8×)")
    page.click("#space-reset")
    assert page.evaluate("() => window.explore.space.zoom") == 1
    assert page.locator("#space-reset").is_hidden()
    assert square() == pytest.approx(w0, rel=0.02)
    # the object view zooms the same way: the boundary grows, the finger marks do not
    f1 = _box(page, "#object-fingers circle[data-finger='1']")
    outline = _box(page, "#object-outline")
    page.mouse.move(f1["x"] + f1["width"] / 2, f1["y"] + f1["height"] / 2)
    for _ in range(4):
        page.mouse.wheel(0, -100)
    page.wait_for_function("() => window.explore.object.zoom > 2.4")
    f2 = _box(page, "#object-fingers circle[data-finger='1']")
    assert f2["width"] == pytest.approx(f1["width"], abs=1)
    assert abs(f2["x"] - f1["x"]) < 3 and abs(f2["y"] - f1["y"]) < 3     # still under the cursor
    assert _box(page, "#object-outline")["width"] > 2 * outline["width"]
    page.click("#object-reset")
    assert page.evaluate("() => window.explore.object.zoom") == 1


def test_a_grasp_that_is_not_force_closure(page, star):
    P = star.polygon
    u = 5.0
    w = u + 1.0                            # two contacts on the same edge: never force closure
    for x in (u, w):
        px, py = P.point_at(x)
        page.mouse.click(*shots.to_screen(page, "object-view", px, -py))
    page.wait_for_function("() => window.explore.grasp && window.explore.grasp.answer")
    assert page.inner_text("#grasp-info").startswith("not force closure")
    assert page.locator("#object-actions line.bad").count() == 1
    page.click("#set-start")
    assert page.locator("#message.error").inner_text().startswith("the start must be force closure")


def test_hovering_a_graph_node_highlights_its_grasp_set(page):
    page.hover("#graph-nodes circle[data-node='7']")
    assert "dim" in page.get_attribute("#space-pieces", "class")
    assert "hl" in page.get_attribute("#space-pieces path[data-node='7']", "class")
    assert page.locator("#object-node-arcs path").count() >= 1
    assert page.inner_text("#graph-info").startswith("node 7:")
    page.mouse.move(1, 1)
    assert "dim" not in page.get_attribute("#space-pieces", "class")


def test_robust_plan_clicked_stepped_checked_and_downloaded(page, artefacts):
    page.select_option("#builtin", "star-40")
    page.wait_for_function("() => window.explore.data.polygon.name === 'star-40'")
    sg = ir.switching_graph("builtin:star-40", 20)
    L = sg.perimeter
    start, goal = ir.example_query(sg)
    _click_start_and_goal(page, L, start, goal)
    s = page.evaluate("() => window.explore.start")
    g = page.evaluate("() => window.explore.goal")
    px = 2 * L / _box(page, "#space-view")["height"]        # two pixels of grasp space
    assert np.allclose(s, start, atol=px) and np.allclose(g, goal, atol=px)
    page.check("input[name=objective][value=robust]")
    _plan_with_the_busy_badge(page)
    plan = ir.plan_regrasp(sg, tuple(s), tuple(g), objective="robust")
    report = ir.check_plan(sg.polygon, 20, plan)
    assert page.inner_text("#verdict") == f"independent check: {report}"
    assert page.get_attribute("#verdict", "class") == "ok"
    assert page.inner_text("#plan-steps").rstrip("\n") == plan.describe(sg.polygon)
    n = len(plan.steps)
    assert page.inner_text("#step-label") == f"start ({n} steps)"
    page.click("#forward")
    pre = _box(page, "#plan-steps")
    heads = page.locator("#plan-steps span[data-step]")
    assert heads.count() == n
    for k in range(n):          # every step's line starts at the left, none pushed off-screen
        assert heads.nth(k).bounding_box()["x"] < pre["x"] + 40
    page.click("#first")
    _step_through_the_robust_plan(page, sg, plan, artefacts)
    page.click("#forward")                                  # stays on the last step
    assert page.inner_text("#step-label").startswith(f"step {n} / {n}")
    page.click("#back")
    assert page.inner_text("#step-label").startswith(f"step {n - 1} / {n}")
    page.click("#first")
    assert page.inner_text("#step-label") == f"start ({n} steps)"
    # the route is highlighted in the graph, the trajectory drawn in grasp space
    assert page.locator("#graph-nodes circle.route").count() >= plan.num_switches + 1
    assert page.locator("#space-overlay path.trajectory").count() >= len(plan.steps)
    # download: the plan JSON, which the checker accepts
    href = page.get_attribute("#download", "href")
    text = page.evaluate("(h) => fetch(h).then(r => r.text())", href)
    assert json.loads(text) == json.loads(plan.to_json())
    assert ir.check_plan(sg.polygon, 20, text).ok
    # play runs to the end
    page.click("#play")
    page.wait_for_function(f"() => window.explore.pos === {n} && !window.explore.playing",
                           timeout=60000)


def _click_start_and_goal(page, L, start, goal):
    """Click the start grasp in grasp space (set by the button) and the goal (by its key)."""
    for which, (u, w) in (("start", start), ("goal", goal)):
        page.mouse.click(*shots.to_screen(page, "space-view", u, L - w))
        page.wait_for_function("() => window.explore.grasp && window.explore.grasp.answer")
        if which == "start":
            page.click("#set-start")
        else:
            page.keyboard.press("g")                     # the goal by its key


def _plan_with_the_busy_badge(page):
    """Ask for the plan, slowed down so that the busy badge shows, and wait for the verdict."""
    def slow(route):      # the busy badge shows for requests over ~0.2 s: make this one slow
        threading.Event().wait(0.8)
        route.continue_()

    page.route("**/api/plan", slow)
    page.click("#plan")
    page.wait_for_selector("#busy:not([hidden])", timeout=5000)
    page.wait_for_selector("#verdict.ok, #verdict.bad", timeout=60000)
    assert page.locator("#busy").is_hidden()
    page.unroute("**/api/plan")


def _step_through_the_robust_plan(page, sg, plan, artefacts):
    """Step forward through every step: the label, the current line and the fingers drawn
    where the step leaves them (three at a switch, with their cones and squares).
    """
    n = len(plan.steps)
    shown_switch = False
    for k in range(1, n + 1):
        page.click("#forward")
        st = plan.steps[k - 1]
        label = page.inner_text("#step-label")
        assert label.startswith(f"step {k} / {n}: {st['kind']}")
        assert page.inner_text("#plan-steps .cur").lstrip().startswith(f"{k}. {st['kind']}")
        fingers = page.locator("#object-fingers circle")
        if st["kind"] == "switch":
            assert fingers.count() == 3                   # the three-finger moment
            assert page.locator("#object-cones path").count() == 3
            assert page.locator("#space-overlay rect.square").count() >= 2
            # the placed finger is drawn at the switch's contact
            _assert_finger_at(page, sg.polygon, st["place"], st["at"])
            if not shown_switch:
                shots.save_views(page, artefacts, prefix="explore-robust-switch")
                shown_switch = True
        else:
            assert fingers.count() == 2
            _assert_finger_at(page, sg.polygon, st["fingers"][0], st["path"][-1][0])
    assert shown_switch


def _assert_finger_at(page, P, f, x):
    """Finger f's drawn dot is on the contact at arc length x (within 2 pixels)."""
    px, py = P.point_at(x)
    sx, sy = shots.to_screen(page, "object-view", px, -py)
    b = _box(page, f"#object-fingers circle[data-finger='{f}']")
    assert abs(b["x"] + b["width"] / 2 - sx) < 2 and abs(b["y"] + b["height"] / 2 - sy) < 2


def test_bad_upload_shows_the_message_and_the_page_keeps_working(page, artefacts):
    page.set_input_files("#upload", files=[{"name": "broken.json", "mimeType": "application/json",
                                            "buffer": b'{"vertices": [[0, 0], [1, 1], [1, 0], [0, 1]]}'}])
    msg = page.locator("#message.error")
    msg.wait_for()
    assert msg.inner_text().startswith("not a valid polygon: ")      # words, not class names
    page.set_input_files("#upload", files=[{"name": "junk.csv", "mimeType": "text/csv",
                                            "buffer": b"a;b\nc;d\n"}])
    page.wait_for_function("() => document.getElementById('message').textContent.includes('junk.csv')")
    assert page.inner_text("#message").startswith("cannot read the shape: junk.csv: ")
    assert "Error" not in page.inner_text("#message")
    shots.save_views(page, artefacts, prefix="explore-bad-upload")
    assert page.inner_text("#summary").startswith("star-128: 128 edges")    # still the old shape
    page.set_input_files("#upload", files=[{"name": "card.svg", "mimeType": "image/svg+xml",
                                            "buffer": b'<svg><rect x="0" y="0" width="30" '
                                                      b'height="20"/></svg>'}])
    page.wait_for_function("() => window.explore.data.polygon.name === 'card'")
    assert page.inner_text("#message") == "loaded card.svg"
    assert page.inner_text("#summary").startswith("card: 4 edges")


def test_slider_rebuilds_and_drawing_a_polygon(page):
    page.evaluate("() => { const s = document.getElementById('angle'); s.value = 15; "
                  "s.dispatchEvent(new Event('input')); s.dispatchEvent(new Event('change')); }")
    page.wait_for_function("() => window.explore.data.half_angle_deg === 15")
    sg = ir.switching_graph("builtin:star-128", 15)
    assert f"{sg.num_nodes} nodes, {sg.num_edges} switching edges" in page.inner_text("#summary")
    assert page.inner_text("#angle-value") == "15°"
    page.click("#draw")
    for x, y in [(-40, -30), (40, -30), (40, 30), (-40, 30)]:
        page.mouse.click(*shots.to_screen(page, "object-view", x, -y))
    assert page.locator("#object-draw circle").count() == 4
    page.click("#draw-finish")
    page.wait_for_function("() => window.explore.data.polygon.name === 'drawn'")
    assert page.inner_text("#summary").startswith("drawn: 4 edges")
    assert page.inner_text("#message") == "drew a polygon with 4 vertices"


def test_screenshots_of_every_view(page, artefacts):
    shots.show_plan(page, objective="fewest", step=2)
    paths = shots.save_views(page, artefacts)
    for p in paths:
        assert p.stat().st_size > 5000, p
    print(f"screenshots in {artefacts}")


# ============================================================ with a hand
def _planar_hand(P, *, pose=(0.0, 0.0, 0.0), d_frac=0.02):
    """Three two-link fingers around the object (bases given in the object's frame, then placed)."""
    obj, r = hand_bases(P)
    x, y, th = pose
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    bases = [tuple(R @ b + [x, y]) for b in obj]
    hand = ir.Hand.planar(P, pose=pose, bases=bases, links=[(1.1 * r, 0.9 * r)] * 3,
                          min_separation=d_frac * P.perimeter, resolution=1024)
    d = hand.to_dict()
    d.pop("perimeter")            # a file for the shape, not for one perimeter
    return hand, d, np.array(obj)


@pytest.fixture(scope="module")
def planar():
    P = ir.load_shape("builtin:star-128")
    _, d, obj_bases = _planar_hand(P, pose=(12.0, -7.0, 0.4))
    hand = ir.Hand.from_dict(d, P)            # the hand the file describes, read as the server does
    return {"P": P, "hand": hand, "dict": d, "bases": obj_bases, "text": json.dumps(d),
            "sg": ir.switching_graph(P, 20, hand=hand)}


def _hand_body(planar, **kw):
    return dict({"shape": "builtin:star-128", "half_angle_deg": 20,
                 "hand": {"text": planar["text"], "filename": "planar-hand.json"}}, **kw)


def test_hand_graph_answer_is_the_librarys_labelled_graph(client, planar):
    g = client.post("/api/graph", json=_hand_body(planar)).json()
    sg, hand, P = planar["sg"], planar["hand"], planar["P"]
    L = P.perimeter
    h = g["hand"]
    assert h["name"] == "planar-hand.json" and h["kind"] == "planar" and h["hand_id"]
    assert h["min_separation"] == pytest.approx(hand.min_separation, rel=1e-15)
    s = g["summary"]
    assert (s["num_nodes"], s["num_edges"], s["num_components"]) == \
        (sg.num_nodes, sg.num_edges, sg.num_components)
    assert s["free_pieces"] == sg.grasps.num_pieces
    for fi in h["fingers"]:
        f = fi["finger"]
        assert fi["reach"] == hand.reach_of(f).tolist()                    # exactly the library's
        assert fi["fraction"] == pytest.approx(hand.reach_fraction(f))
        assert len(fi["polylines"]) == len(fi["reach"])
        for (a, b), pts in zip(fi["reach"], fi["polylines"]):
            assert np.allclose(pts[0], P.point_at(a), atol=1e-9 * L)
            assert np.allclose(pts[-1], P.point_at(b), atol=1e-9 * L)
            inner = [P.vertices[i % P.n] for i in np.flatnonzero((P.cumulative > a) & (P.cumulative < b))]
            assert np.allclose(pts[1:-1], np.reshape(inner, (-1, 2)))
        assert sum(b - a for a, b in fi["unreach"]) == pytest.approx(L * (1 - fi["fraction"]), abs=1e-9 * L)
        # the bases in the object's frame (the pose undone), the links' lengths
        assert np.allclose(fi["base"], planar["bases"][f - 1], atol=1e-9 * L)
        assert fi["links"] == list(hand.kinematics.links[f - 1])
    assert h["theta"] == pytest.approx(0.4)
    # each pair's pieces are G_fg's, with global node ids; every label lies in its node
    for q in g["geometry"]["pairs"]:
        S = sg.spaces[tuple(q["pair"])]
        assert q["offset"] == S.offset
        assert q["pieces"]["node"] == (S.nodes.piece_node + S.offset).tolist()
        assert q["pieces"]["counts"] == S.grasps.counts[: S.grasps.num_pieces].tolist()
    assert g["geometry"]["pieces"] is None
    for nd in g["geometry"]["nodes"]:
        assert sg.graph.nodes[nd["id"]]["pair"] == nd["pair"]
        assert sg.node_at(*nd["label"], pair=tuple(nd["pair"])) == nd["id"]
    edges = {(e["a"], e["b"]): e["keep"] for e in g["geometry"]["edges"]}
    assert edges == {(a, b): d["keep"] for a, b, d in sg.graph.edges(data=True)}
    # a slider change keeps the hand (by its id): the graph at another angle, same hand
    g15 = client.post("/api/graph", json={"shape_id": g["shape_id"], "half_angle_deg": 15,
                                          "hand_id": h["hand_id"]}).json()
    sg15 = ir.switching_graph(P, 15, hand=hand)
    assert g15["hand"]["hand_id"] == h["hand_id"] and g15["summary"]["num_nodes"] == sg15.num_nodes
    assert g15["summary"]["num_edges"] == sg15.num_edges
    # "no hand" is the free graph again
    free = client.post("/api/graph", json={"shape_id": g["shape_id"], "half_angle_deg": 20,
                                           "hand_id": None}).json()
    assert free["hand"] is None and free["summary"]["num_nodes"] == ir.switching_graph(P, 20).num_nodes


def test_hand_grasp_answers_name_fingers_and_place_links(client, planar):
    sg, hand, P = planar["sg"], planar["hand"], planar["P"]
    L = P.perimeter
    hid = client.post("/api/graph", json=_hand_body(planar)).json()["hand"]["hand_id"]
    rng = np.random.default_rng(5)
    grasps = []
    for v in list(sg.graph.nodes)[:12]:                 # a grasp inside each of some nodes ...
        d = sg.graph.nodes[v]
        S = sg.spaces[tuple(d["pair"])]
        k = d["pieces"][0]
        grasps.append((tuple(d["pair"]), *np.nanmean(S.grasps.vertices[k, :S.grasps.counts[k]], 0)))
    grasps += [((1, 3), *rng.uniform(0, L, 2)) for _ in range(8)]     # ... and anywhere
    held = 0
    for pair, u, w in grasps:
        body = {"shape": "builtin:star-128", "half_angle_deg": 20, "hand_id": hid, "u": u, "w": w,
                "fingers": list(pair)}
        a = client.post("/api/grasp", json=body).json()
        assert a["fingers"] == list(pair) and a["node"] == sg.node_at(u, w, pair=pair)
        assert a["hand"]["reach"] == {str(pair[0]): bool(hand.reaches(pair[0], u)),
                                      str(pair[1]): bool(hand.reaches(pair[1], w))}
        assert a["hand"]["separated"] == bool(hand.separated(u, w))
        if a["node"] is not None:
            held += 1
            assert a["icr_size"] == pytest.approx(sg.pair_view(pair).icr(u, w), rel=1e-12)
            assert "held by the hand" in a["message"]
        for f, x in zip(pair, (u, w)):
            chain = a["hand"]["links"][str(f)]
            if hand.ik(f, x) is None:
                assert chain is None
                continue
            assert np.allclose(chain[0], planar["bases"][f - 1], atol=1e-9 * L)
            assert np.allclose(chain[-1], P.point_at(x), atol=1e-7 * L)     # the tip on the contact
            lens = np.hypot(*np.diff(np.asarray(chain), axis=0).T)
            assert np.allclose(lens, hand.kinematics.links[f - 1])
        # the fingers may come in either order: the answer is in the pair's order
        b = client.post("/api/grasp", json=dict(body, u=w, w=u, fingers=list(pair[::-1]))).json()
        assert (b["u"], b["w"], b["node"]) == (a["u"], a["w"], a["node"])
    assert held >= 10


def test_hand_plan_is_the_librarys_with_named_fingers_and_the_checker_agrees(client, planar):
    sg, hand, P = planar["sg"], planar["hand"], planar["P"]
    L = P.perimeter
    body = _hand_body(planar)
    q = client.post("/api/example", json=body).json()
    from icr_regrasp.planning import example_query

    s, g = example_query(sg)
    assert q["start"] == {str(f): x for f, x in s.items()} and q["goal"] == {str(f): x for f, x in g.items()}
    a = client.post("/api/plan", json=dict(body, start=q["start"], goal=q["goal"])).json()
    plan = ir.plan_regrasp(sg, s, g, objective="fewest")
    assert a["plan"] == json.loads(plan.to_json()) and a["plan"]["format"] == "icr-regrasp-plan/2"
    assert a["text"] == plan.describe(P)
    report = ir.check_plan(P, 20, plan, hand=hand)
    assert a["check"]["ok"] is report.ok is True and a["check"]["text"] == str(report)
    assert a["num_switches"] == plan.num_switches >= 2
    poses = a["hand"]["poses"]
    assert len(poses["steps"]) == len(plan.steps)
    for f, x in s.items():
        assert np.allclose(poses["start"][str(f)][-1], P.point_at(x), atol=1e-7 * L)
    for st, m, ps in zip(plan.steps, a["moments"], poses["steps"]):
        if st["kind"] == "align":
            f, g2 = st["fingers"]
            assert m["node"] == sg.node_at(*st["path"][len(st["path"]) // 2], pair=(f, g2))
            for h, x in zip((f, g2), st["path"][-1]):
                assert np.allclose(ps["links"][str(h)][-1], P.point_at(x), atol=1e-7 * L)
            assert ps["samples"][0]["tau"] == 0 and ps["samples"][-1]["tau"] == 1
            q0 = hand.ik(f, np.mod(st["path"][0][0], L))
            assert ps["samples"][0]["angles"][str(f)] == pytest.approx(q0)
        else:
            assert set(ps["links"]) == {"1", "2", "3"}
            assert np.allclose(ps["links"][str(st["place"])][-1], P.point_at(st["at"]), atol=1e-7 * L)
            k, r = st["keep"], st["release"]
            pair = (min(k, r), max(k, r))
            uw = (m["keep_at"], m["release_at"]) if k < r else (m["release_at"], m["keep_at"])
            assert m["from_node"] == sg.node_at(*uw, pair=pair)
            assert m["size_before"] == pytest.approx(sg.pair_view(pair).icr(*uw))
    # the same poses from /api/poses (the page asks for the plan without them, then for them)
    lean = client.post("/api/plan", json=dict(body, start=q["start"], goal=q["goal"], check=False,
                                              poses=False)).json()
    assert lean["check"] is None and lean["hand"] == {"poses": None} and lean["plan"] == a["plan"]
    assert client.post("/api/poses", json=dict(body, plan=lean["plan"])).json()["hand"] == a["hand"]
    # a goal held by any two fingers
    b = client.post("/api/plan", json=dict(body, start=q["start"], goal=list(g.values()))).json()
    assert b["plan"] == json.loads(ir.plan_regrasp(sg, s, tuple(g.values())).to_json())
    # robust with a hand: the library's answer, or its message when it has none yet
    try:
        want = ir.plan_regrasp(sg, s, g, objective="robust")
    except ir.InvalidInputError as err:
        _err(client.post("/api/plan", json=dict(body, start=q["start"], goal=q["goal"],
                                                objective="robust")),
             422, "InvalidInputError", "^" + re.escape(str(err)) + "$")
    else:
        r = client.post("/api/plan", json=dict(body, start=q["start"], goal=q["goal"],
                                               objective="robust")).json()
        assert r["plan"] == json.loads(want.to_json()) and r["check"]["ok"]
    # the checker with the hand: a contact moved out of finger 1's reach is refused
    d = plan.to_dict()
    out = hand.reach_of(1)
    gap = next(x for x in np.linspace(0, L, 400) if not hand.reaches(1, x))
    broken = json.loads(json.dumps(d))
    for st in broken["steps"]:
        if st["kind"] == "switch" and st["place"] == 1:
            st["at"] = float(gap)
            break
    else:
        pytest.skip("no switch places finger 1")
    c = client.post("/api/check", json=dict(body, plan=broken)).json()["check"]
    assert c["ok"] is False and c["problems"] == ir.check_plan(P, 20, broken, hand=hand).problems
    assert any("finger 1" in p for p in c["problems"]) and len(out)


def test_an_arcs_hand_with_a_wrapping_arc_and_forbidden_places(client):
    text = json.dumps({"format": "icr-regrasp-hand/1", "kind": "arcs",
                       "reach": {"1": [[500.0, 60.0]], "2": [[40.0, 330.0]]},
                       "forbidden": [[200.0, 215.0]], "min_separation": 4.0})
    body = {"shape": "builtin:star-40", "half_angle_deg": 20, "hand": {"text": text, "filename": "arcs.json"}}
    g = client.post("/api/graph", json=body).json()
    P = ir.load_shape("builtin:star-40")
    hand = ir.Hand.from_json(text, P)
    sg = ir.switching_graph(P, 20, hand=hand)
    assert g["hand"]["kind"] == "arcs" and g["hand"]["theta"] is None
    assert g["summary"]["num_nodes"] == sg.num_nodes and g["summary"]["num_edges"] == sg.num_edges
    fingers = g["hand"]["fingers"]
    assert [f["reach"] for f in fingers] == [hand.reach_of(f).tolist() for f in (1, 2, 3)]
    assert fingers[0]["reach"][0][0] == 0.0 and fingers[0]["reach"][-1][1] == P.perimeter  # split at the seam
    assert [f["everywhere"] for f in fingers] == [False, False, False]        # 3: all but the forbidden arc
    assert fingers[2]["unreach"] == [pytest.approx([200.0, 215.0])]
    assert all(f["base"] is None and f["links"] is None for f in fingers)
    assert g["hand"]["forbidden"] == [[200.0, 215.0]]
    q = client.post("/api/example", json=body).json()
    a = client.post("/api/grasp", json=dict(body, u=q["start"][min(q["start"])],
                                            w=q["start"][max(q["start"])],
                                            fingers=sorted(int(f) for f in q["start"]))).json()
    assert a["node"] is not None and a["hand"]["links"] == {f: None for f in q["start"]}
    p = client.post("/api/plan", json=dict(body, start=q["start"], goal=q["goal"])).json()
    s = {int(f): x for f, x in q["start"].items()}
    gl = {int(f): x for f, x in q["goal"].items()}
    assert p["plan"] == json.loads(ir.plan_regrasp(sg, s, gl).to_json()) and p["check"]["ok"]
    assert p["hand"] == {"poses": None}


def test_bad_hands_get_one_clear_message(client, planar, tmp_path):
    up = {"shape": "builtin:star-128", "half_angle_deg": 20}

    def hand(text, name="bad-hand.json"):
        return dict(up, hand={"text": text, "filename": name})

    _err(client.post("/api/graph", json=hand("{not json")), 422, "InvalidInputError",
         r"^bad-hand\.json: not valid JSON: Expecting property name")
    _err(client.post("/api/graph", json=hand('{"format": "icr-regrasp-plan/1"}')), 422,
         "InvalidInputError", r"^bad-hand\.json: .*format")
    _err(client.post("/api/graph", json=hand('{"format": "icr-regrasp-hand/1", "min_separation": -2}')),
         422, "InvalidInputError", r"^bad-hand\.json: min_separation must be >= 0, got -2")
    _err(client.post("/api/graph", json=hand('[1, 2]')), 422, "InvalidInputError",
         r"^bad-hand\.json: a hand file holds one JSON object")
    bad_base = dict(planar["dict"], bases=[[0.0, 0.0]] + planar["dict"]["bases"][1:])
    _err(client.post("/api/graph", json=hand(json.dumps(bad_base))), 422, "InvalidInputError",
         r"^bad-hand\.json: .*base.*inside")
    # every numeric hand parameter is bounded before any work (a 250-byte upload cannot cost
    # minutes or gigabytes)
    for key, value, match in (("resolution", 10**7, r"resolution must be an integer in \[16, 65536\]"),
                              ("redundancy_samples", 10**9,
                               r"redundancy_samples must be an integer in \[1, 256\]")):
        big = dict(planar["dict"], **{key: value})
        _err(client.post("/api/graph", json=hand(json.dumps(big))), 422, "InvalidInputError",
             r"^bad-hand\.json: .*" + match)
    _err(client.post("/api/graph", json=hand(" " * 70_000)), 413, "TooLarge",
         r"^the hand file is 68 kB, more than the limit of 64 kB$")
    _err(client.post("/api/graph", json=dict(up, hand=5)), 400, "BadRequest", r"'hand' must be an object")
    _err(client.post("/api/graph", json=dict(up, hand_id="feed")), 404, "UnknownHand",
         r"unknown hand_id 'feed'")
    # a hand made for one shape, asked for another that it does not fit
    g = client.post("/api/graph", json=_hand_body(planar)).json()
    _err(client.post("/api/graph", json={"shape": "builtin:rectangle", "hand_id": g["hand"]["hand_id"]}),
         422, "InvalidInputError", r"^planar-hand\.json \(for rectangle\): min_separation must be < L/3")
    _err(client.post("/api/grasp", json={"shape": "builtin:star-128", "half_angle_deg": 20, "u": 1,
                                         "w": 2, "hand_id": g["hand"]["hand_id"], "fingers": [2, 2]}),
         400, "BadRequest", r"'fingers' must name two different fingers of 1, 2, 3")
    _err(client.post("/api/plan", json={"shape": "builtin:star-128", "half_angle_deg": 20,
                                        "hand_id": g["hand"]["hand_id"], "start": {"1": 3.0, "4": 5.0},
                                        "goal": [1, 2]}),
         400, "BadRequest", r"'start' must name two different fingers")
    assert client.get("/api/info").status_code == 200           # and the server keeps serving


def test_explore_opens_with_a_hand_file(tmp_path, planar, capsys):
    path = tmp_path / "hand.json"
    path.write_text(planar["text"])
    ex = Explorer("builtin:star-128", 20.0, hand=str(path))
    info = ex.info()
    assert info["hand"]["name"] == str(path) and info["default"]["hand_id"] == info["hand"]["hand_id"]
    g = ex.graph({})                                     # no hand named: the server's
    assert g["hand"]["hand_id"] == info["hand"]["hand_id"]
    assert g["summary"]["num_nodes"] == planar["sg"].num_nodes
    assert ex.graph({"hand_id": None})["hand"] is None
    assert main(["explore", "--hand", str(tmp_path / "none.json"), "--no-browser"]) == 2
    assert capsys.readouterr().err == f"icr-regrasp: error: hand file not found: '{tmp_path / 'none.json'}'\n"
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "icr-regrasp-hand/1", "min_separation": 1e9}')
    assert main(["explore", "--hand", str(bad), "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"icr-regrasp: error: {bad}: min_separation must be < L/3") and err.count("\n") == 1


def _path_points(d):
    """The points of an SVG path's ``d`` made of M/L commands (y back up: the views draw -y)."""
    return [(float(x), -float(y)) for x, y in re.findall(r"[ML](-?[0-9.]+),(-?[0-9.]+)", d)]


def _upload_hand(page, text, name):
    page.set_input_files("#hand-upload", files=[{"name": name, "mimeType": "application/json",
                                                 "buffer": text.encode()}])


def test_hand_arcs_links_and_a_fewest_plan_with_named_fingers(page, planar, artefacts):
    P, hand, sg = planar["P"], planar["hand"], planar["sg"]
    _upload_hand(page, planar["text"], "planar-hand.json")
    page.wait_for_function("() => window.explore.data.hand !== null")
    assert page.inner_text("#message") == "loaded the hand planar-hand.json"
    assert page.input_value("#hand-select") == page.evaluate("() => window.explore.handId")
    assert f"{sg.num_nodes} nodes, {sg.num_edges} switching edges" in page.inner_text("#summary")
    _assert_the_hand_is_drawn(page, planar)
    s, g = _example_with_the_links(page, P, sg)
    # a fewest plan: the steps name the fingers; the checker tests the hand too
    page.check("input[name=objective][value=fewest]")
    page.click("#plan")
    page.wait_for_selector("#verdict.ok, #verdict.bad", timeout=60000)
    shots.wait_for_poses(page)
    plan = ir.plan_regrasp(sg, s, g)
    assert page.inner_text("#verdict") == f"independent check: {ir.check_plan(P, 20, plan, hand=hand)}"
    assert page.get_attribute("#verdict", "class") == "ok"
    assert page.inner_text("#plan-steps").rstrip("\n") == plan.describe(P)
    n = len(plan.steps)
    _step_through_the_hand_plan(page, P, plan, artefacts)
    _assert_links_between_the_ends(page, P, hand, plan)
    # play runs to the end (links interpolated between the samples)
    page.click("#first")
    page.click("#play")
    page.wait_for_function(f"() => window.explore.pos === {n} && !window.explore.playing", timeout=90000)
    # robust with a hand: the planner's plan, or its message where it has none yet
    page.check("input[name=objective][value=robust]")
    page.click("#plan")
    page.wait_for_function("() => document.getElementById('verdict').className === 'ok' || "
                           "document.getElementById('message').className === 'error'", timeout=120000)
    try:
        robust = ir.plan_regrasp(sg, s, g, objective="robust")
    except ir.InvalidInputError as err:
        assert page.inner_text("#message") == str(err)
        assert page.inner_text("#plan-steps") == ""
    else:
        assert page.inner_text("#plan-steps").rstrip("\n") == robust.describe(P)
    _no_hand_then_the_hand_again(page)


def _assert_the_hand_is_drawn(page, planar):
    """The legend, the reachable arcs, the bases and the hand's grasp space with its pairs."""
    P, hand, sg = planar["P"], planar["hand"], planar["sg"]
    legend = page.inner_text("#hand-legend")
    assert legend.startswith("hand planar-hand.json (planar)")
    for f in (1, 2, 3):
        assert f"finger {f} {round(100 * hand.reach_fraction(f))} %" in legend
    # the reachable arcs: one rail per arc of each finger, where the library puts them
    rails = page.locator("#hand-reach path.reach")
    assert rails.count() == sum(len(hand.reach_of(f)) for f in (1, 2, 3))
    for k in range(rails.count()):
        el = rails.nth(k)
        f, a, b = (float(el.get_attribute(x)) for x in ("data-finger", "data-a", "data-b"))
        assert [a, b] in hand.reach_of(int(f)).tolist()
        pts = _path_points(el.get_attribute("d"))     # the arc along the boundary (then masked
        assert np.allclose(pts[0], P.point_at(a), atol=2e-3)      # to a rail just outside it)
        assert np.allclose(pts[-1], P.point_at(b), atol=2e-3)
        assert el.get_attribute("mask") == f"url(#reach-mask-{int(f)})"
    # the bases (object frame)
    for f in (1, 2, 3):
        bx = _box(page, f"#hand-bases rect[data-finger='{f}']")
        sx, sy = shots.to_screen(page, "object-view", *(planar["bases"][f - 1] * [1, -1]))
        assert abs(bx["x"] + bx["width"] / 2 - sx) < 1.5 and abs(bx["y"] + bx["height"] / 2 - sy) < 1.5
    # the grasp space shows G_12 with the removed regions hatched; the pair buttons switch it
    assert page.locator("#space-removed rect").count() == sum(
        len(d["unreach"]) for d in page.evaluate("() => window.explore.hand.fingers.slice(0, 2)"))
    assert page.locator("#space-pieces path").count() == sg.spaces[(1, 2)].num_nodes
    page.click("#pair-tools button[data-pair='23']")
    assert page.locator("#space-pieces path").count() == sg.spaces[(2, 3)].num_nodes
    assert page.text_content("#space-u-label").startswith("u: finger 2")


def _example_with_the_links(page, P, sg):
    """An example query, its start grasp drawn with the links in their IK pose; the start
    and the goal as ``{finger: position}``.
    """
    page.click("#example")
    page.wait_for_function("() => window.explore.grasp && window.explore.grasp.answer")
    a = page.evaluate("() => window.explore.grasp.answer")
    assert a["node"] == sg.node_at(a["u"], a["w"], pair=tuple(a["fingers"])) is not None
    assert page.inner_text("#grasp-info").startswith("held by the hand")
    assert page.locator("#hand-links path").count() == 2
    for f, x in zip(a["fingers"], (a["u"], a["w"])):
        _assert_tip_at(page, P, f, x)
    start = page.evaluate("() => [window.explore.start, window.explore.startPair]")
    goal = page.evaluate("() => [window.explore.goal, window.explore.goalPair]")
    s = dict(zip(start[1], start[0]))
    g = dict(zip(goal[1], goal[0]))
    assert page.inner_text("#start-value") == (f"finger {start[1][0]} at {_fmt(start[0][0])}, "
                                               f"finger {start[1][1]} at {_fmt(start[0][1])}")
    return s, g


def _step_through_the_hand_plan(page, P, plan, artefacts):
    """Every step: the label, the links (three at a switch), the holding pair's grasp space
    and the fingertips where the step leaves them.
    """
    n = len(plan.steps)
    shot = False
    for k in range(1, n + 1):
        page.click("#forward")
        st = plan.steps[k - 1]
        assert page.inner_text("#step-label").startswith(f"step {k} / {n}: {st['kind']}")
        if st["kind"] == "switch":
            ends = {st["keep"]: None, st["release"]: None, st["place"]: st["at"]}
            assert page.locator("#hand-links path").count() == 3
            pair = sorted((st["keep"], st["place"]))
            if not shot:
                page.mouse.move(1, 1)
                shots.save_views(page, artefacts, prefix="explore-hand")
                shot = True
        else:
            ends = dict(zip(st["fingers"], st["path"][-1]))
            assert page.locator("#hand-links path").count() == 2
            pair = st["fingers"]
        # grasp space follows the holding pair
        assert page.evaluate("() => window.explore.space.pair") == list(pair)
        for f, x in ends.items():
            if x is not None:
                _assert_tip_at(page, P, f, x)
    assert shot


def _assert_links_between_the_ends(page, P, hand, plan):
    """Between an align step's ends the links come from interpolated joint angles: the links
    keep their lengths and the fingertip stays close to the sliding contact.
    """
    from icr_regrasp.explore.api import along_path

    k, st = max(((k, st) for k, st in enumerate(plan.steps) if st["kind"] == "align"),
                key=lambda x: abs(np.diff(np.asarray(x[1]["path"]), axis=0)).sum())
    page.evaluate(f"() => window.explore.go({k + 1}, 0.5)")
    for f, x in zip(st["fingers"], along_path(st["path"], 0.5)):
        chain = page.evaluate(f"() => window.explore.display().links.find(l => l.finger === {f}).chain")
        lens = np.hypot(*np.diff(np.asarray(chain), axis=0).T)
        assert np.allclose(lens, hand.kinematics.links[f - 1])
        assert np.hypot(*np.subtract(chain[-1], P.point_at(x))) < 0.02 * P.perimeter


def _no_hand_then_the_hand_again(page):
    """"No hand" gives the free page again; the hand again from the menu; a shape it does not
    fit is shown without it, with a message.
    """
    page.select_option("#hand-select", "")
    page.wait_for_function("() => window.explore.data.hand === null")
    free = ir.switching_graph("builtin:star-128", 20)
    assert f"{free.num_nodes} nodes, {free.num_edges} switching edges" in page.inner_text("#summary")
    assert page.locator("#hand-reach path.reach").count() == 0 and page.locator("#pair-tools").is_hidden()
    hid = page.evaluate("() => [...window.explore.hands.keys()][0]")
    page.select_option("#hand-select", hid)
    page.wait_for_function("() => window.explore.data.hand !== null")
    assert page.inner_text("#message") == "hand planar-hand.json"
    page.select_option("#builtin", "rectangle")
    page.wait_for_function("() => window.explore.data.polygon.name === 'rectangle'")
    assert page.evaluate("() => window.explore.data.hand") is None
    assert page.inner_text("#message.error").startswith(
        "the hand planar-hand.json does not fit this shape (planar-hand.json (for rectangle): ")
    assert page.inner_text("#message").endswith("; showing it without a hand")


def _assert_tip_at(page, P, f, x):
    """Finger f's drawn fingertip is on the contact at arc length x (within 1.5 pixels)."""
    tip = _box(page, f"#hand-links circle.tip[data-finger='{f}']")
    sx, sy = shots.to_screen(page, "object-view", *(np.array(P.point_at(x)) * [1, -1]))
    assert abs(tip["x"] + tip["width"] / 2 - sx) < 1.5 and abs(tip["y"] + tip["height"] / 2 - sy) < 1.5


def _fmt(x):
    return f"{x:.5g}"


def test_a_bad_hand_file_shows_the_message_and_the_server_keeps_serving(page, served, artefacts):
    _upload_hand(page, '{"format": "icr-regrasp-hand/1", "reach": {"4": [[0, 1]]}}', "broken-hand.json")
    msg = page.locator("#message.error")
    msg.wait_for()
    assert msg.inner_text().startswith("broken-hand.json: ")
    assert "finger" in msg.inner_text()
    assert page.evaluate("() => window.explore.data.hand") is None          # still no hand
    assert page.input_value("#hand-select") == ""
    shots.save_views(page, artefacts, prefix="explore-bad-hand", panels=False)
    import httpx

    assert httpx.get(served[0].url + "api/info", timeout=10).status_code == 200
    page.select_option("#builtin", "star-40")                      # and the page keeps working
    page.wait_for_function("() => window.explore.data.polygon.name === 'star-40'")


# ------------------------------------------------------------ other pages may not call the server
def test_cross_origin_and_non_json_posts_are_refused(client):
    """Issue 25 item 11: a "simple request" from any web page was answered 200."""
    body = json.dumps({"shape": "builtin:star-40", "half_angle_deg": 15})
    _err(client.post("/api/graph", content=body, headers={"origin": "http://evil.example",
                                                          "content-type": "application/json"}),
         403, "CrossOrigin", r"^requests from http://evil.example are refused")
    _err(client.post("/api/graph", content=body, headers={"content-type": "text/plain"}),
         415, "UnsupportedMediaType", r"Content-Type: application/json, got 'text/plain'")
    ok = client.post("/api/graph", content=body, headers={"origin": "http://127.0.0.1",
                                                          "content-type": "application/json"})
    assert ok.status_code == 200


def test_a_nan_half_angle_must_be_finite(client):
    body = '{"shape": "builtin:star-40", "half_angle_deg": NaN}'
    _err(client.post("/api/graph", content=body, headers={"content-type": "application/json"}),
         400, "BadRequest", r"'half_angle_deg' must be finite, got nan")


def test_a_client_disconnect_is_logged_as_such(explorer, caplog, monkeypatch):
    from starlette.requests import ClientDisconnect

    from icr_regrasp.explore import server

    async def gone(request, limit):
        raise ClientDisconnect()

    monkeypatch.setattr(server, "_body", gone)
    from starlette.testclient import TestClient
    with TestClient(server.create_app(explorer), base_url="http://127.0.0.1") as c, \
            caplog.at_level("INFO", logger="icr_regrasp.explore"):
        r = c.post("/api/graph", json={"shape": "builtin:star-40"})
    assert r.status_code == 499
    assert "the client disconnected" in caplog.text and "InternalError" not in caplog.text


def test_a_slow_client_is_closed_after_the_header_timeout(explorer, monkeypatch):
    import socket
    import time

    from icr_regrasp.explore import server

    monkeypatch.setattr(server, "HEADER_TIMEOUT", 0.5)
    with ServerThread(create_app(explorer, allowed_hosts=LOCAL)) as srv:
        slow = socket.create_connection((srv.host, srv.port), timeout=5)
        slow.sendall(b"GET /api/shapes HTTP/1.1\r\nHost: 127.0.0.1\r\n")   # never ends its head
        t0 = time.monotonic()
        assert slow.recv(1024) == b""                  # closed by the server
        assert time.monotonic() - t0 < 4
        slow.close()
        ok = socket.create_connection((srv.host, srv.port), timeout=5)   # others are served
        ok.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
        assert ok.recv(64).startswith(b"HTTP/1.1 200")
        ok.close()


def _css_rgb(page, sel, prop):
    return page.evaluate("([s, p]) => getComputedStyle(document.querySelector(s))[p]", [sel, prop])


def test_one_colour_per_finger_on_the_page_and_in_the_pictures(page, star):
    """Issue 25, item 12: the page's fingers and line of action have the pictures' colours."""
    from matplotlib.colors import to_rgb

    from icr_regrasp.viz._base import FINGER_COLORS, LINE_OF_ACTION

    def rgb(c):
        return "rgb({}, {}, {})".format(*(round(255 * x) for x in to_rgb(c)))

    (u, w), _ = ir.example_query(star)
    for x in (u, w):
        px, py = star.polygon.point_at(x)
        page.mouse.click(*shots.to_screen(page, "object-view", px, -py))
    page.wait_for_function("() => window.explore.grasp && window.explore.grasp.answer")
    for f in (1, 2):
        assert _css_rgb(page, f"#object-fingers circle[data-finger='{f}']", "fill") == \
            rgb(FINGER_COLORS[f])
    style = page.evaluate("() => getComputedStyle(document.documentElement)"
                          ".getPropertyValue('--f3').trim()")
    assert style == "#2ca02c" and rgb(FINGER_COLORS[3]) == "rgb(44, 160, 44)"
    assert page.locator("#object-actions line.bad").count() == 0
    assert _css_rgb(page, "#object-actions line", "stroke") == rgb(LINE_OF_ACTION)


def test_drawing_ends_on_a_short_finish_and_on_a_shape_change(page):
    """Issue 25, item 8: finish with fewer than 3 vertices leaves the drawing mode (it used to
    stay, adding vertices on every click); choosing a shape ends it too."""
    page.click("#draw")
    for x, y in [(-40, -30), (40, -30)]:
        page.mouse.click(*shots.to_screen(page, "object-view", x, -y))
    page.click("#draw-finish")
    assert page.inner_text("#message") == ("a polygon needs at least 3 vertices, got 2: drawing "
                                           "cancelled")
    assert page.evaluate("() => window.explore.drawing") is None
    assert page.locator("#draw-tools").is_hidden()
    assert page.locator("#object-draw circle").count() == 0
    page.click("#draw")
    page.mouse.click(*shots.to_screen(page, "object-view", -40, 30))
    page.select_option("#builtin", "star-40")
    page.wait_for_function("() => window.explore.data.polygon.name === 'star-40'")
    assert page.evaluate("() => window.explore.drawing") is None
    assert page.locator("#draw-tools").is_hidden()


def test_a_shape_change_leaves_no_stale_zoom_button_or_hover_text(page, star):
    """Issue 25, item 10 (stale state): the reset-zoom buttons and hover texts belong to the
    graph that was shown."""
    box = _box(page, "#space-view")
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    for _ in range(3):
        page.mouse.wheel(0, -100)
    page.wait_for_function("() => window.explore.space.zoom > 1.9")
    assert page.locator("#space-reset").is_visible()
    assert page.inner_text("#space-info").startswith("(u, w) = ")
    ob = _box(page, "#object-view")
    page.mouse.move(ob["x"] + ob["width"] / 2, ob["y"] + ob["height"] / 2)
    for _ in range(3):
        page.mouse.wheel(0, -100)
    page.wait_for_function("() => window.explore.object.zoom > 1.9")
    page.select_option("#builtin", "star-40")
    page.wait_for_function("() => window.explore.data.polygon.name === 'star-40'")
    assert page.locator("#space-reset").is_hidden() and page.locator("#object-reset").is_hidden()
    assert page.inner_text("#space-info") == ""
    assert "hover:" not in page.inner_text("#grasp-info")


def test_a_free_plan_is_one_connected_path_in_grasp_space(page, star):
    """Issue 25, item 9: every piece of the drawn plan starts where the previous one ended (an
    align path whose fingers come in the other order used to be drawn mirrored, as a second,
    disconnected piece); the axes name the grasping fingers, not fingers 1 and 2."""
    L = star.perimeter
    start, goal = ir.example_query(star)
    _click_start_and_goal(page, L, start, goal)
    page.click("#plan")
    page.wait_for_selector("#verdict.ok, #verdict.bad", timeout=60000)
    pieces = page.evaluate("() => window.explore.trajectory()")
    plan = page.evaluate("() => window.explore.plan.plan")
    assert sum(st["kind"] == "switch" for st in plan["steps"]) >= 2

    def gap(a, b):
        return max(abs(math.remainder(x - y, L)) for x, y in zip(a, b))

    for prev, cur in zip(pieces[:-1], pieces[1:]):
        assert gap(prev["points"][-1], cur["points"][0]) < 1e-6 * L, (prev, cur)
    assert page.text_content("#space-u-label") == "u: one grasping finger (arc length)"
    assert page.text_content("#space-w-label") == "w: the other grasping finger"


def test_a_tiny_icr_square_is_framed_visibly(page, star):
    """Issue 25, item 10: an ICR square of a few hundredths of a pixel gets a frame of a fixed
    screen size around it, centred on the grasp."""
    L = star.perimeter
    rows = ir.node_grasps(star)
    tiny = min(rows, key=lambda r: r["size"])
    page.evaluate("([u, w]) => window.explore.setGrasp(u, w)", [tiny["u"], tiny["w"]])
    page.wait_for_function("() => window.explore.grasp && window.explore.grasp.answer")
    a = page.evaluate("() => window.explore.grasp.answer")
    assert a["node"] is not None
    px = _box(page, "#space-view")["width"] / (1.13 * L)        # screen pixels per unit
    if 2 * a["icr_size"] * px >= 8:
        pytest.skip("the smallest node's square is large enough to see")
    frames = page.locator("#space-overlay rect.square-marker")
    assert frames.count() >= 1
    b = frames.first.bounding_box()
    gx, gy = shots.to_screen(page, "space-view", a["u"], L - a["w"])
    assert b["width"] >= 8 and abs(b["x"] + b["width"] / 2 - gx) < 2


class _SlowExplorer(Explorer):
    """An explorer whose plan runs long, in checkpointed blocks, and says how it ended."""

    def __init__(self):
        super().__init__()
        self.ended = threading.Event()
        self.how = None

    def plan(self, body):
        import time

        from icr_regrasp.core.cancel import checkpoint
        try:
            for _ in range(3000):                       # 30 s unless abandoned
                time.sleep(0.01)
                checkpoint()
            self.how = "finished"
        except ir.Cancelled:
            self.how = "cancelled"
            raise
        finally:
            self.ended.set()
        return {}


def test_the_work_of_a_client_that_disconnects_is_abandoned(caplog):
    import socket
    import time

    ex = _SlowExplorer()
    with ServerThread(create_app(ex, allowed_hosts=LOCAL)) as srv, \
            caplog.at_level("INFO", logger="icr_regrasp.explore"):
        body = b'{"shape": "builtin:square"}'
        c = socket.create_connection((srv.host, srv.port), timeout=5)
        c.sendall(b"POST /api/plan HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                  b"Content-Length: %d\r\n\r\n%s" % (len(body), body))
        time.sleep(0.3)                                  # the work has started
        c.close()                                        # the page was closed
        t0 = time.monotonic()
        assert ex.ended.wait(10), "the work went on after the client left"
        assert ex.how == "cancelled" and time.monotonic() - t0 < 5
        # the server goes on serving
        import urllib.request
        with urllib.request.urlopen(f"http://127.0.0.1:{srv.port}/api/info", timeout=10) as r:
            assert r.status == 200
    assert "its work is abandoned" in caplog.text and "InternalError" not in caplog.text


def test_a_client_that_waits_gets_its_answer_from_checkpointed_work(explorer):
    from starlette.testclient import TestClient

    from icr_regrasp.explore import server
    with TestClient(server.create_app(explorer), base_url="http://127.0.0.1") as c:
        r = c.post("/api/graph", json={"shape": "builtin:star-40", "half_angle_deg": 20})
    assert r.status_code == 200 and r.json()["summary"]


def _load(page, shape, deg):
    page.evaluate("([s, a]) => { window.explore.angle = a; "
                  "return window.explore.loadGuarded({ shape: { builtin: s } }); }", [shape, deg])
    page.wait_for_function("([s, a]) => window.explore.data.polygon.name === s && "
                           "window.explore.data.half_angle_deg === a", arg=[shape, deg])


def _graph_circles(page):
    """``(node, component, cx, cy, r)`` of every node the graph view shows."""
    return page.evaluate(
        "() => [...document.querySelectorAll('#graph-nodes circle')]"
        ".filter(c => getComputedStyle(c).display !== 'none')"
        ".map(c => [Number(c.dataset.node), Number(c.dataset.component), Number(c.getAttribute('cx')),"
        " Number(c.getAttribute('cy')), Number(c.getAttribute('r'))])")


@pytest.mark.parametrize("shape, deg", [("gear-120", 20), ("gear-200", 6)])
def test_a_large_graph_lays_components_apart_and_filters_them(page, shape, deg):
    sg = ir.switching_graph(f"builtin:{shape}", deg)      # 330 nodes in 3 components; 196 in 49
    _load(page, shape, deg)
    c = _graph_circles(page)
    assert len(c) == sg.num_nodes
    assert all(k == sg.component_of(v) for v, k, *_ in c)
    # each component's box (its nodes' discs) is disjoint from every other's
    boxes = {}
    for _, k, x, y, r in c:
        b = boxes.get(k, [np.inf, np.inf, -np.inf, -np.inf])
        boxes[k] = [min(b[0], x - r), min(b[1], y - r), max(b[2], x + r), max(b[3], y + r)]
    assert len(boxes) == sg.num_components
    B = np.array(list(boxes.values()))
    apart = ((B[:, None, 2] < B[None, :, 0]) | (B[None, :, 2] < B[:, None, 0])
             | (B[:, None, 3] < B[None, :, 1]) | (B[None, :, 3] < B[:, None, 1]))
    np.fill_diagonal(apart, True)
    assert apart.all()
    # the discs stay inside the view box, a few pixels across on screen
    x0, y0, w, h = map(float, page.get_attribute("#graph-view", "viewBox").split())
    assert all(x0 <= x - r and x + r <= x0 + w and y0 <= y - r and y + r <= y0 + h for *_, x, y, r in c)
    ppu = _box(page, "#graph-view")["height"] / h
    assert 2 <= c[0][4] * ppu <= 10
    # the filter: the selected node's component, then the plan's nodes
    v = min(max(nx.connected_components(sg.graph), key=len))      # a node of the largest
    page.dispatch_event(f"#graph-nodes circle[data-node='{v}']", "click")
    page.wait_for_function(f"() => window.explore.grasp && window.explore.grasp.answer "
                           f"&& window.explore.grasp.answer.node === {v}")
    page.select_option("#graph-filter", "component")
    shown = _graph_circles(page)
    size = sum(1 for u in range(sg.num_nodes) if sg.component_of(u) == sg.component_of(v))
    assert len(shown) == size < sg.num_nodes
    assert {k for _, k, *_ in shown} == {sg.component_of(v)}
    assert page.inner_text("#graph-info").startswith(f"component {sg.component_of(v)} of node {v}: "
                                                     f"{size} of {sg.num_nodes} nodes shown")
    # the view fits the component: its nodes get labels, and no two labels overlap
    labels = page.evaluate(_LABEL_BOXES.replace("#space-labels", "#graph-labels"))
    assert len(labels) >= min(size, 20) and _disjoint(labels)
    page.select_option("#graph-filter", "all")
    assert len(_graph_circles(page)) == sg.num_nodes


def test_the_graph_filter_shows_the_plans_nodes(page, star):
    page.select_option("#graph-filter", "plan")
    assert len(_graph_circles(page)) == star.num_nodes       # no plan yet: every node
    assert page.inner_text("#graph-info").startswith("no plan yet: all nodes shown")
    page.click("#example")
    page.wait_for_function("() => window.explore.start && window.explore.goal")
    page.click("#plan")
    page.wait_for_selector("#verdict.ok", timeout=20000)
    route = page.evaluate("() => window.explore.planRoute()")
    shown = _graph_circles(page)
    assert len(route) >= 2 and {v for v, *_ in shown} == set(route)
    assert page.inner_text("#graph-info").startswith(f"the plan's {len(set(route))} nodes of "
                                                     f"{star.num_nodes} shown")
    page.select_option("#graph-filter", "all")
    assert len(_graph_circles(page)) == star.num_nodes


_OVERFLOW = """() => {
  const panel = document.getElementById("panel-plan"), box = panel.getBoundingClientRect();
  const bad = [];
  for (const e of [panel, ...panel.querySelectorAll("*")]) {
    if (getComputedStyle(e).display !== "inline" && e.scrollWidth > e.clientWidth) {
      bad.push(`${e.id || e.tagName} scrolls sideways: ${e.scrollWidth} > ${e.clientWidth}`);
    }
    for (const r of e.getClientRects()) {           // every line box of every element
      if (r.width && (r.left < box.left - 0.5 || r.right > box.right + 0.5)) {
        bad.push(`${e.id || e.tagName} "${e.textContent.slice(0, 40)}" at ${r.left}..${r.right}`);
      }
    }
  }
  return bad;
}"""


@pytest.mark.parametrize("width, height", [(900, 700), (1280, 800), (720, 700)])
def test_a_long_hand_plan_stays_inside_the_plan_panel(served, planar, width, height):
    srv, browser = served
    page = shots.open_page(browser, srv.url, width=width, height=height)
    try:
        _upload_hand(page, planar["text"], "a-planar-hand-with-three-two-link-fingers.json")
        page.wait_for_function("() => window.explore.data.hand !== null")
        page.click("#example")
        page.wait_for_function("() => window.explore.start && window.explore.goal")
        page.check("input[name=objective][value=fewest]")
        page.click("#plan")
        page.wait_for_selector("#verdict.ok", timeout=20000)
        n = page.evaluate("() => window.explore.plan.plan.steps.length")
        lines = page.inner_text("#plan-steps").splitlines()
        assert n >= 9 and max(map(len, lines)) >= 100             # many steps, long lines
        for _ in range(2):
            page.click("#forward")
        assert page.evaluate(_OVERFLOW) == []
        # the steps' text is the plan's, every line's start at the panel's left
        assert page.locator("#plan-steps span").count() == len(lines)
    finally:
        page.close()


_LABEL_BOXES = """() => [...document.querySelectorAll('#space-labels text')]
  .filter(t => getComputedStyle(t).display !== 'none')
  .map(t => { const r = t.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; })"""


def _disjoint(B):
    B = np.asarray(B, float).reshape(-1, 4)
    ok = ((B[:, None, 2] <= B[None, :, 0]) | (B[None, :, 2] <= B[:, None, 0])
          | (B[:, None, 3] <= B[None, :, 1]) | (B[None, :, 3] <= B[:, None, 1]))
    np.fill_diagonal(ok, True)
    return bool(ok.all())


def test_grasp_space_labels_do_not_overlap_at_any_zoom(page):
    sg = ir.switching_graph("builtin:gear-200", 6)        # 196 nodes, many small and close
    _load(page, "gear-200", 6)
    assert page.locator("#space-labels text").count() == sg.num_nodes
    B = page.evaluate(_LABEL_BOXES)
    assert 0.3 * sg.num_nodes <= len(B) < sg.num_nodes and _disjoint(B)
    # the largest nodes are labelled first
    big = max(range(sg.num_nodes), key=lambda v: sg.graph.nodes[v]["area"])
    assert page.locator(f"#space-labels text[data-node='{big}']").is_visible()
    view = _box(page, "#space-view")
    page.mouse.move(view["x"] + view["width"] / 2, view["y"] + view["height"] / 2)
    for _ in range(4):
        page.mouse.wheel(0, -100)
    page.wait_for_function("() => window.explore.space.zoom > 2.4")
    inside = [b for b in page.evaluate(_LABEL_BOXES) if _inside(
        {"x": b[0], "y": b[1], "width": b[2] - b[0], "height": b[3] - b[1]}, view)]
    assert _disjoint(page.evaluate(_LABEL_BOXES))
    assert len(page.evaluate(_LABEL_BOXES)) > len(B) and inside     # zoomed in: more room
