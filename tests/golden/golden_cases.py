"""The golden cases: every output frozen in ``golden.json``, computed in ONE place.

``make_golden.py`` (writes ``golden.json``) and ``tests/test_golden.py`` (compares with it)
both call :func:`compute`, so the two cannot drift.  Only stable public interfaces are used,
because module paths will move:

* the package's top-level names (``import icr_regrasp as ir``: ``ir.switching_graph``,
  ``ir.load_shape``, ``ir.Hand``, ``ir.switch_margins``, ``ir.plan_regrasp``,
  ``ir.example_query``);
* the command line, ``python -m icr_regrasp ...`` in a subprocess with the repository root
  as working directory (so the local package is the one imported);
* the explorer's JSON API through its HTTP routes (Starlette's ``TestClient``).  Building
  the app needs one import below the top level: ``icr_regrasp.explore.server.create_app``
  (the only such import here; change it if the module moves).

Each case gives a *text* (a canonical JSON text of the output, or the raw bytes a command
wrote or printed) whose sha256 is stored, and a small *summary* for the failure message.

Canonical text (:func:`canon`): ``json.dumps`` with compact separators, key order kept
(the order a ``to_dict`` or a route writes is part of its output), floats by ``repr``
(bit-exact), ``NaN`` as ``NaN``.

Normalised before hashing:

* graph dicts of a *hand* graph (``HandSwitchingGraph.to_dict`` and ``graph --hand
  --json``): the ``"format"`` key is dropped (the refactor gives hand graphs a tag of their
  own); it must be ``icr-regrasp-hand-graph/1``, distinct from the free graph's tag.  Free graph
  dicts are hashed whole (the CLI's file as its raw bytes);
* switch margins: only ``a, b, axis, value, kept (= c), center_a, center_b, status`` and
  the stats keys in :data:`MARGIN_STATS` (``stats`` otherwise holds timings and
  solver internals);
* explorer answers: the keys in :data:`TIMING_KEYS` and every key starting with
  ``time_`` are removed at every depth (``seconds`` of ``/api/graph`` and the
  ``seconds`` dict of ``/api/plan``; ``summary.time_nodes``/``time_edges``);
* command-line stdout: the path of the temporary ``--json`` file is replaced by
  ``<JSON>`` (the ``wrote PATH`` line).  ``graph``'s stdout is not frozen: its table
  prints the build times.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import icr_regrasp as ir

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
GOLDEN = HERE / "golden.json"

if not Path(ir.__file__).resolve().is_relative_to(ROOT):
    raise ImportError(f"golden cases must test the checkout at {ROOT}, but icr_regrasp was "
                      f"imported from {ir.__file__}")

BENCHMARK_SHAPES = ["star-128", "blob-256", "blob-300", "gear-200"]
ANGLES = [10, 15, 20]

#: the hands, stored files made from the pre-refactor code (see make_golden.py)
HAND_FILES = {"free": HERE / "hand_free.json", "arcs": HERE / "hand_arcs.json",
              "planar": HERE / "hand_planar.json"}
#: the planar hand is bound to this shape (its file records the perimeter)
PLANAR_SHAPE = "star-128"
#: hand graphs: every hand on star-128 at 20°, the two non-planar ones also on blob-300 at 15°
HAND_GRAPHS = [(h, "star-128", 20) for h in ("free", "arcs", "planar")] + \
              [(h, "blob-300", 15) for h in ("free", "arcs")]

#: free margins: Voronoi on every shape and angle; LP on every shape and angle, too (the LP
#: is the fast method here: about 2 s for all 12)
MARGINS_VORONOI = [(s, a) for s in BENCHMARK_SHAPES for a in ANGLES]
MARGINS_LP = [(s, a) for s in BENCHMARK_SHAPES for a in ANGLES]
#: margins on hand graphs (star-128 at 20°), both methods
MARGINS_HAND = [("arcs", "star-128", 20), ("planar", "star-128", 20)]
#: stable stats keys kept from SwitchResult.stats (hand edges only)
MARGIN_STATS = ("keep", "fingers", "axis_b")

#: free plans from ir.example_query
PLAN_CASES = [("star-128", 20), ("blob-300", 15)]
OBJECTIVES = ("fewest", "robust")

#: hand plans on star-128 at 20°: start and goal (finger -> arc length), frozen inputs
#: (the ends of a long route of each hand's graph, picked once with the pre-refactor code)
HAND_QUERIES = {
    "arcs": ({1: 431.46392788628225, 3: 309.56958222465255},
             {2: 295.1550163175426, 3: 5.435533899473967}),
    "planar": ({2: 14.373252325513391, 3: 130.45416058755634},
               {2: 183.03591139735772, 3: 258.4272929969788}),
}

#: the explorer's shape and half-angle; its hands
EXPLORE_SHAPE, EXPLORE_ANGLE = "star-128", 20
EXPLORE_HANDS = (None, "arcs", "planar")

#: keys removed (recursively) from the explorer's answers, besides every ``time_*`` key
TIMING_KEYS = ("seconds", "elapsed", "batch_seconds")


class GoldenError(AssertionError):
    """An output does not have the shape a case expects (e.g. no ``format`` key)."""


# ------------------------------------------------------------------ canonical text
def canon(obj) -> str:
    """The canonical JSON text of ``obj`` (order kept, floats by repr)."""
    return json.dumps(obj, separators=(",", ":"), ensure_ascii=False, allow_nan=True)


def sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _r(x):
    """A float by repr (strings in summaries keep every bit and survive NaN)."""
    return None if x is None else repr(float(x))


def strip_timings(obj):
    """``obj`` without :data:`TIMING_KEYS` and ``time_*`` keys, at every depth."""
    if isinstance(obj, dict):
        return {k: strip_timings(v) for k, v in obj.items()
                if k not in TIMING_KEYS and not k.startswith("time_")}
    if isinstance(obj, list):
        return [strip_timings(v) for v in obj]
    return obj


def without_graph_format(d: dict, where: str) -> dict:
    """A hand graph's dict without its ``format`` key, which must be an icr-regrasp-graph tag."""
    fmt = d.get("format")
    if fmt != "icr-regrasp-hand-graph/1":
        raise GoldenError(f"{where}: 'format' should be a string starting with "
                          f"'icr-regrasp-hand-graph/1', got {fmt!r}")
    return {k: v for k, v in d.items() if k != "format"}


# ------------------------------------------------------------------------ inputs
@functools.lru_cache(maxsize=None)
def polygon(name):
    return ir.load_shape(f"builtin:{name}")


@functools.lru_cache(maxsize=None)
def hand(name, shape):
    """A stored hand read for ``shape`` (``Hand.from_file(path, polygon)``)."""
    if name == "planar" and shape != PLANAR_SHAPE:
        raise GoldenError(f"the planar hand is made for {PLANAR_SHAPE}, not {shape}")
    return ir.Hand.from_file(HAND_FILES[name], polygon(shape))


@functools.lru_cache(maxsize=None)
def graph(shape, deg, hand_name=None):
    h = None if hand_name is None else hand(hand_name, shape)
    return ir.switching_graph(polygon(shape), deg, hand=h)


# -------------------------------------------------------------------- the command line
def cli_env() -> dict:
    """The environment of the commands: this one, with the checkout first on PYTHONPATH."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    return env


def run_cli(*args) -> str:
    """stdout of ``python -m icr_regrasp ARGS`` run from the repository root (exit 0 required)."""
    proc = subprocess.run([sys.executable, "-m", "icr_regrasp", *map(str, args)], cwd=ROOT,
                          env=cli_env(), capture_output=True, text=True, encoding="utf-8",
                          timeout=600)
    if proc.returncode != 0:
        raise GoldenError(f"icr-regrasp {' '.join(map(str, args))} exited {proc.returncode}: "
                          f"{proc.stderr.strip()[-2000:]}")
    return proc.stdout


def run_cli_json(*args):
    """``(stdout, text of the --json file)``; the file's path in stdout becomes ``<JSON>``."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "out.json")
        out = run_cli(*args, "--json", path)
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    return out.replace(path, "<JSON>"), text


@functools.lru_cache(maxsize=None)
def cli_graph(shape, deg, hand_name=None):
    extra = () if hand_name is None else ("--hand", HAND_FILES[hand_name])
    return run_cli_json("graph", f"builtin:{shape}", "--half-angle", deg, "--no-timings", *extra)[1]


def _ends(q):
    return ",".join(f"{f}:{x!r}" for f, x in q.items())


@functools.lru_cache(maxsize=None)
def cli_plan(shape, deg, objective, hand_name=None):
    args = ["plan", f"builtin:{shape}", "--half-angle", deg, "--objective", objective]
    if objective == "robust":
        args.append("--no-progress")
    if hand_name is None:
        args.append("--example")
    else:
        start, goal = HAND_QUERIES[hand_name]
        args += ["--hand", HAND_FILES[hand_name], "--start", _ends(start), "--goal", _ends(goal)]
    return run_cli_json(*args)


# --------------------------------------------------------------------- summaries
def graph_summary(d):
    out = {k: d[k] for k in ("shape", "num_nodes", "num_edges", "num_components", "num_pieces")
           if k in d}
    out["first_edge"] = d["edges"][0] if d.get("edges") else None
    return out


def plan_summary(d, text=None):
    out = {"format": d.get("format"), "objective": d.get("objective"),
           "num_steps": len(d.get("steps", [])),
           "num_switches": sum(s.get("kind") == "switch" for s in d.get("steps", [])),
           "robustness": _r(d.get("robustness")), "start": d.get("start"), "goal": d.get("goal")}
    if text is not None:
        out["first_line"] = text.splitlines()[0] if text else ""
    return out


def text_summary(text):
    lines = text.splitlines()
    return {"num_lines": len(lines), "first_line": lines[0] if lines else "",
            "last_line": lines[-1] if lines else ""}


# ------------------------------------------------------------------------ the cases
def case_graph(shape, deg):
    d = graph(shape, deg).to_dict(timings=False)
    return canon(d), graph_summary(d)


def case_cli_graph(shape, deg):
    raw = cli_graph(shape, deg)
    return raw, graph_summary(json.loads(raw))


def case_hand_graph(hand_name, shape, deg):
    d = without_graph_format(graph(shape, deg, hand_name).to_dict(timings=False),
                             f"hand graph {hand_name} {shape} {deg}")
    return canon(d), graph_summary(d)


def case_cli_hand_graph(hand_name, shape, deg):
    d = without_graph_format(json.loads(cli_graph(shape, deg, hand_name)),
                             f"graph --hand {hand_name} {shape} {deg}")
    return json.dumps(d, indent=1), graph_summary(d)


def case_hand(hand_name, shape):
    """A stored hand read for a shape: its description and each finger's reachable arcs."""
    h = hand(hand_name, shape)
    d = {"description": h.to_dict(), "kind": h.kind, "min_separation": h.min_separation,
         "reach": {str(f): h.reach_of(f).tolist() for f in (1, 2, 3)}}
    return canon(d), {"kind": h.kind, "min_separation": _r(h.min_separation),
                      "num_arcs": {f: len(a) for f, a in d["reach"].items()}}


@functools.lru_cache(maxsize=None)
def margins(shape, deg, method, hand_name=None):
    res = ir.switch_margins(graph(shape, deg, hand_name), method=method)
    rows = []
    for key in sorted(res, key=lambda k: (int(k[0]), int(k[1]), str(k[2]))):
        r = res[key]
        row = {"key": [int(key[0]), int(key[1]), str(key[2])],
               "a": int(r.a), "b": int(r.b), "axis": str(r.axis), "value": _r(r.value),
               "c": _r(r.kept), "center_a": [_r(x) for x in r.center_a],
               "center_b": [_r(x) for x in r.center_b], "status": str(r.status)}
        for k in MARGIN_STATS:
            if k in r.stats:
                row[k] = r.stats[k]
        rows.append(row)
    return rows


def case_margins(shape, deg, method, hand_name=None):
    rows = margins(shape, deg, method, hand_name)
    vals = [float(r["value"]) for r in rows if r["status"] != "infeasible"]
    return canon(rows), {
        "num_margins": len(rows),
        "statuses": {s: sum(r["status"] == s for r in rows) for s in sorted({r["status"] for r in rows})},
        "first": rows[0] if rows else None,
        "min_value": _r(min(vals)) if vals else None, "max_value": _r(max(vals)) if vals else None}


@functools.lru_cache(maxsize=None)
def example(shape, deg):
    q = ir.example_query(graph(shape, deg))
    if q is None:
        raise GoldenError(f"example_query found no query on {shape} at {deg}")
    return q


def case_example(shape, deg):
    s, g = example(shape, deg)
    d = {"start": [float(x) for x in s], "goal": [float(x) for x in g]}
    return canon(d), {k: [_r(x) for x in v] for k, v in d.items()}


@functools.lru_cache(maxsize=None)
def plan(shape, deg, objective, hand_name=None):
    sg = graph(shape, deg, hand_name)
    start, goal = example(shape, deg) if hand_name is None else HAND_QUERIES[hand_name]
    p = ir.plan_regrasp(sg, start, goal, objective=objective)
    return p.to_dict(), p.describe(sg.polygon)


def case_plan(shape, deg, objective, hand_name=None):
    d, text = plan(shape, deg, objective, hand_name)
    return canon(d), plan_summary(d, text)


def case_plan_text(shape, deg, objective, hand_name=None):
    _, text = plan(shape, deg, objective, hand_name)
    return text, text_summary(text)


def case_cli_plan_json(shape, deg, objective, hand_name=None):
    _, raw = cli_plan(shape, deg, objective, hand_name)
    return raw, plan_summary(json.loads(raw))


def case_cli_plan_stdout(shape, deg, objective, hand_name=None):
    out, _ = cli_plan(shape, deg, objective, hand_name)
    return out, text_summary(out)


# ------------------------------------------------------------------- the explorer
@functools.lru_cache(maxsize=None)
def explorer_answers() -> dict:
    """Every explorer answer, in one session and a fixed order: ``{name: answer}``.

    Per hand (none, then each of :data:`EXPLORE_HANDS`): ``graph`` (the shape, with the
    hand uploaded as a file's content), ``example``, ``grasp`` (at the example's start),
    ``plan-fewest`` and ``plan-robust`` (example start to goal).
    """
    with warnings.catch_warnings():      # starlette's note on httpx versions is not ours
        warnings.simplefilter("ignore")
        from starlette.testclient import TestClient

    # the one import below the top level (the explorer's module path may move):
    from icr_regrasp.explore.server import create_app

    out = {}
    with TestClient(create_app(), base_url="http://127.0.0.1") as client:
        def post(route, body, name):
            res = client.post(f"/api/{route}", json=body)
            if res.status_code != 200:
                raise GoldenError(f"explorer {name}: POST /api/{route} answered "
                                  f"{res.status_code}: {res.text[:2000]}")
            out[name] = res.json()
            return out[name]

        for hand_name in EXPLORE_HANDS:
            tag = hand_name or "free"
            body = {"shape": f"builtin:{EXPLORE_SHAPE}", "half_angle_deg": EXPLORE_ANGLE}
            if hand_name is not None:
                path = HAND_FILES[hand_name]
                body["hand"] = {"text": path.read_text(encoding="utf-8"), "filename": path.name}
            g = post("graph", body, f"{tag}/graph")
            ref = {"shape_id": g["shape_id"], "half_angle_deg": EXPLORE_ANGLE}
            if hand_name is not None:
                ref["hand_id"] = g["hand"]["hand_id"]
            q = post("example", ref, f"{tag}/example")
            start, goal = q["start"], q["goal"]
            if isinstance(start, dict):
                (f, u), (h, w) = sorted(start.items(), key=lambda kv: int(kv[0]))
                post("grasp", {**ref, "u": u, "w": w, "fingers": [int(f), int(h)]}, f"{tag}/grasp")
            else:
                post("grasp", {**ref, "u": start[0], "w": start[1]}, f"{tag}/grasp")
            for objective in OBJECTIVES:
                post("plan", {**ref, "start": start, "goal": goal, "objective": objective},
                     f"{tag}/plan-{objective}")
    return out


def explorer_summary(name, a):
    route = name.split("/")[1]
    if route == "graph":
        s = {"shape_id": a.get("shape_id"), "summary": strip_timings(a.get("summary")),
             "hand_id": (a.get("hand") or {}).get("hand_id")}
    elif route == "example":
        s = {"start": a.get("start"), "goal": a.get("goal")}
    elif route == "grasp":
        s = {k: a.get(k) for k in ("u", "w", "fingers", "force_closure", "node", "icr_size", "message")}
    else:
        s = {"num_switches": a.get("num_switches"), "travel": a.get("travel"),
             "check": (a.get("check") or {}).get("text"),
             "first_line": (a.get("text") or "").split("\n")[0]}
    s["keys"] = list(a)
    return s


def case_explore(name):
    a = strip_timings(explorer_answers()[name])
    return canon(a), explorer_summary(name, a)


# ----------------------------------------------------------------------- registry
def _cases() -> dict:
    """``{case name: function returning (text, summary)}``, in a fixed order."""
    c = {}
    for add in (_hand_cases, _graph_cases, _margins_cases, _plan_cases, _hand_plan_cases,
                _explore_cases):
        add(c)
    return c


def _hand_cases(c):
    for h in HAND_FILES:
        shapes = [PLANAR_SHAPE] if h == "planar" else ["star-128", "blob-300"]
        for s in shapes:
            c[f"hand/{h}/{s}"] = functools.partial(case_hand, h, s)


def _graph_cases(c):
    for s in BENCHMARK_SHAPES:
        for a in ANGLES:
            c[f"graph/free/{s}/{a}"] = functools.partial(case_graph, s, a)
            c[f"cli-graph/free/{s}/{a}"] = functools.partial(case_cli_graph, s, a)
    for h, s, a in HAND_GRAPHS:
        c[f"graph/hand-{h}/{s}/{a}"] = functools.partial(case_hand_graph, h, s, a)
        c[f"cli-graph/hand-{h}/{s}/{a}"] = functools.partial(case_cli_hand_graph, h, s, a)


def _margins_cases(c):
    for s, a in MARGINS_LP:
        c[f"margins/lp/free/{s}/{a}"] = functools.partial(case_margins, s, a, "lp")
    for s, a in MARGINS_VORONOI:
        c[f"margins/voronoi/free/{s}/{a}"] = functools.partial(case_margins, s, a, "voronoi")
    for h, s, a in MARGINS_HAND:
        for m in ("lp", "voronoi"):
            c[f"margins/{m}/hand-{h}/{s}/{a}"] = functools.partial(case_margins, s, a, m, h)


def _plan_cases(c):
    for s, a in PLAN_CASES:
        c[f"example/free/{s}/{a}"] = functools.partial(case_example, s, a)
        for o in OBJECTIVES:
            c[f"plan/{o}/free/{s}/{a}/json"] = functools.partial(case_plan, s, a, o)
            c[f"plan/{o}/free/{s}/{a}/text"] = functools.partial(case_plan_text, s, a, o)
            c[f"cli-plan/{o}/free/{s}/{a}/json"] = functools.partial(case_cli_plan_json, s, a, o)
            c[f"cli-plan/{o}/free/{s}/{a}/stdout"] = functools.partial(case_cli_plan_stdout, s, a, o)


def _hand_plan_cases(c):
    for h in HAND_QUERIES:
        s, a = "star-128", 20
        for o in OBJECTIVES:
            c[f"plan/{o}/hand-{h}/{s}/{a}/json"] = functools.partial(case_plan, s, a, o, h)
            c[f"plan/{o}/hand-{h}/{s}/{a}/text"] = functools.partial(case_plan_text, s, a, o, h)
            c[f"cli-plan/{o}/hand-{h}/{s}/{a}/json"] = \
                functools.partial(case_cli_plan_json, s, a, o, h)
            c[f"cli-plan/{o}/hand-{h}/{s}/{a}/stdout"] = \
                functools.partial(case_cli_plan_stdout, s, a, o, h)


def _explore_cases(c):
    for h in EXPLORE_HANDS:
        tag = h or "free"
        for route in ("graph", "example", "grasp", "plan-fewest", "plan-robust"):
            c[f"explore/{tag}/{route}"] = functools.partial(case_explore, f"{tag}/{route}")


CASES = _cases()


def compute(name) -> dict:
    """``{"sha256": ..., "summary": ...}`` of one case, from the code."""
    text, summary = CASES[name]()
    return {"sha256": sha256(text), "summary": summary}


def load_golden() -> dict:
    with open(GOLDEN, encoding="utf-8") as fh:
        return json.load(fh)


def _json_ready(x):
    """Summaries as stored: JSON-ready, NaN-free (a NaN float becomes the string 'nan')."""
    if isinstance(x, float) and not math.isfinite(x):
        return repr(x)
    if isinstance(x, dict):
        return {str(k): _json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_ready(v) for v in x]
    return x


def normalised(record: dict) -> dict:
    """A computed record as it reads back from ``golden.json`` (keys strings, tuples lists)."""
    return json.loads(json.dumps(_json_ready(record)))
