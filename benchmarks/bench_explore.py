"""Server-side speed of ``icr-regrasp explore`` on a 300-edge shape, and the page's first paint.

Prints medians:

* graph rebuild (a half-angle slider change) on builtin:blob-300 through the API
  function :meth:`Explorer.graph` — the switching graph and the answer the page
  draws — and the same with its JSON encoding (what the server sends); target ≤ 100 ms;
* a fewest-switch plan, warm (the graph built and queried once before): the
  planner alone and the whole ``/api/plan`` answer (plan, CLI text, independent
  check); target ≤ 20 ms;
* with a planar hand (three two-link fingers around the object, ``d = 0.02 L``):
  the rebuild (the labelled graph and the answer with the hand overlay; the
  hand's reach is computed once per shape and kept) and a warm fewest plan
  with named fingers: the planner alone, the whole ``/api/plan`` answer
  with its parts (the independent check with the hand's reach re-tested by
  inverse kinematics, the links' poses for the playback) and the page's
  request (``"check": false, "poses": false``: the page asks for the verdict
  and the poses next, so the plan is drawn first); same targets;
* first paint of the page in Chromium (Playwright's performance timing:
  first-contentful-paint, and the time until the first graph is drawn);
  target ≤ 1 s.  Skipped, with the reason, when no browser is available.

    python benchmarks/bench_explore.py [--quick]
"""

import argparse
import json
import os
import statistics
import time

import icr_regrasp as ir
from icr_regrasp.explore import shots
from icr_regrasp.explore.api import Explorer
from icr_regrasp.planning import example_query
from icr_regrasp.testing import planar_hand

SHAPE = "builtin:blob-300"


def _median_ms(fn, repeat):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(out)


def rebuilds(repeat):
    ex = Explorer(SHAPE, 20.0, cache_size=2)
    ex.graph({"half_angle_deg": 20.0})                 # imports and first use
    rows = []
    for base in (15.0, 20.0):
        angles = iter([base + 1e-4 * k for k in range(1, 4 * repeat + 2)])   # always a cache miss
        api = _median_ms(lambda a=angles: ex.graph({"half_angle_deg": next(a)}), repeat)
        enc = _median_ms(lambda a=angles: json.dumps(ex.graph({"half_angle_deg": next(a)})), repeat)
        n = ex.graph({"half_angle_deg": base})["summary"]["num_pieces"]
        rows.append((base, n, api, enc))
    return rows


def plans(repeat):
    ex = Explorer(SHAPE, 15.0)
    sg = ir.switching_graph(SHAPE, 15.0)
    start, goal = ir.example_query(sg)
    ir.plan_regrasp(sg, start, goal)
    body = {"half_angle_deg": 15.0, "start": list(start), "goal": list(goal), "objective": "fewest"}
    ex.plan(body)
    lib = _median_ms(lambda: ir.plan_regrasp(sg, start, goal), repeat)
    api = _median_ms(lambda: json.dumps(ex.plan(body)), repeat)
    return lib, api, ir.plan_regrasp(sg, start, goal).num_switches


def hand_file(poly, d_frac=0.02):
    """The hand file (``icr-regrasp-hand/1`` dict) of three two-link fingers around ``poly``."""
    d = planar_hand(poly, d_frac, resolution=1024).to_dict()
    d.pop("perimeter")
    return d


def hand_rows(repeat):
    poly = ir.load_shape(SHAPE)
    spec = hand_file(poly)
    t0 = time.perf_counter()
    ex = Explorer(SHAPE, 15.0, hand=spec, cache_size=2)
    t_hand = 1e3 * (time.perf_counter() - t0)
    ex.graph({"half_angle_deg": 15.0})
    angles = iter([15.0 + 1e-4 * k for k in range(1, 4 * repeat + 2)])
    api = _median_ms(lambda: ex.graph({"half_angle_deg": next(angles)}), repeat)
    enc = _median_ms(lambda: json.dumps(ex.graph({"half_angle_deg": next(angles)})), repeat)
    g = ex.graph({"half_angle_deg": 15.0})
    sg = ir.switching_graph(poly, 15.0, hand=ir.Hand.from_dict(spec, poly))
    start, goal = example_query(sg)
    ir.plan_regrasp(sg, start, goal)
    body = {"half_angle_deg": 15.0, "start": {str(f): x for f, x in start.items()},
            "goal": {str(f): x for f, x in goal.items()}, "objective": "fewest"}
    ex.plan(body)
    lib = _median_ms(lambda: ir.plan_regrasp(sg, start, goal), repeat)
    answers = []

    def whole():
        answers.append(ex.plan(body))
        json.dumps(answers[-1])

    whole_ms = _median_ms(whole, repeat)
    lean = dict(body, check=False, poses=False)
    page_ms = _median_ms(lambda: json.dumps(ex.plan(lean)), repeat)
    d = ex.plan(lean)["plan"]
    poses_ms = _median_ms(lambda: json.dumps(ex.poses({"half_angle_deg": 15.0, "plan": d})), repeat)
    parts = {k: 1e3 * statistics.median(a["seconds"][k] for a in answers)
             for k in ("plan", "check", "moments", "poses")}
    return {"hand_ms": t_hand, "api": api, "enc": enc, "nodes": g["summary"]["num_nodes"],
            "pieces": g["summary"]["num_pieces"], "lib": lib, "whole": whole_ms, "page": page_ms,
            "poses": poses_ms, "parts": parts,
            "switches": answers[-1]["num_switches"], "steps": len(answers[-1]["plan"]["steps"])}


def first_paint(repeat):
    missing = shots.browser_missing()
    if missing:
        return missing
    from playwright.sync_api import sync_playwright

    from icr_regrasp.explore.server import ServerThread, create_app

    fcp, ready = [], []
    with ServerThread(create_app(Explorer("builtin:star-128", 20.0))) as srv, \
            sync_playwright() as pw:
        browser = shots.launch(pw)
        try:
            shots.open_page(browser, srv.url).close()          # warm the server's graph
            for _ in range(repeat):
                page = shots.open_page(browser, srv.url)
                fcp.append(page.evaluate(
                    "() => performance.getEntriesByName('first-contentful-paint')[0].startTime"))
                ready.append(page.evaluate("() => performance.now()"))
                page.close()
        finally:
            browser.close()
    return statistics.median(fcp), statistics.median(ready)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    args = ap.parse_args(argv)
    repeat = 3 if args.quick else 11
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"icr-regrasp explore: medians of {repeat} runs ({os.cpu_count()} cores, "
          f"load average {load:.1f}: figures grow with other work on the machine)")
    for deg, n, api, enc in rebuilds(repeat):
        print(f"graph rebuild, {SHAPE} at {deg:g}° ({n} pieces): API answer {api:.1f} ms, "
              f"with JSON encoding {enc:.1f} ms   (target <= 100 ms)")
    lib, api, k = plans(repeat)
    print(f"fewest plan, warm, {SHAPE} at 15° ({k} switches): planner {lib:.1f} ms, "
          f"whole /api/plan answer (text, check) {api:.1f} ms   (target <= 20 ms)")
    h = hand_rows(repeat)
    p = h["parts"]
    print(f"with a planar hand, {SHAPE} at 15° (hand read in {h['hand_ms']:.0f} ms once; "
          f"{h['nodes']} labelled nodes, {h['pieces']} pieces in the three pair spaces): "
          f"graph rebuild API answer {h['api']:.1f} ms, with JSON encoding {h['enc']:.1f} ms   "
          "(target <= 100 ms)")
    print(f"  fewest plan with named fingers, warm ({h['switches']} switches, {h['steps']} steps): "
          f"planner {h['lib']:.1f} ms; whole /api/plan answer {h['whole']:.1f} ms = plan "
          f"{p['plan']:.1f} + check with the hand {p['check']:.1f} + moments {p['moments']:.1f} "
          f"+ link poses {p['poses']:.1f} ms (+ text, JSON)")
    print(f"  the page's plan request (without the check and the poses, which it asks for next) "
          f"{h['page']:.1f} ms   (target <= 20 ms); /api/poses {h['poses']:.1f} ms")
    fp = first_paint(max(2, repeat // 2))
    if isinstance(fp, str):
        print(f"first paint: skipped ({fp})")
    else:
        print(f"first paint of the page (builtin:star-128): first-contentful-paint {fp[0]:.0f} ms, "
              f"graph drawn after {fp[1]:.0f} ms   (target <= 1000 ms)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
