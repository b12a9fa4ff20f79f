"""The ``icr-regrasp`` command line.

Every sub-command is a function ``_cmd_NAME(args)`` registered in
:func:`_parser`; errors from the package become a one-line message on stderr
and exit code 2 (bad input) or 3 (no regrasp sequence), never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

__all__ = ["main"]

EXIT_OK, EXIT_BAD_INPUT, EXIT_NO_SEQUENCE = 0, 2, 3
EXIT_PROBLEMS = 1          # ``check``: the plan has problems
TABLE_ANGLES = (10.0, 15.0, 20.0)


def main(argv=None) -> int:
    """Run the command line; returns the exit code."""
    parser = _parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_OK
    from .errors import IcrRegraspError, NoRegraspSequence

    try:
        return int(args.func(args) or EXIT_OK)
    except NoRegraspSequence as err:
        print(f"icr-regrasp: no regrasp sequence: {_one_line(err)}", file=sys.stderr)
        return EXIT_NO_SEQUENCE
    except IcrRegraspError as err:
        print(f"icr-regrasp: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as err:
        print(f"icr-regrasp: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("icr-regrasp: interrupted", file=sys.stderr)
        return 130


# ------------------------------------------------------------ helpers
def _one_line(err) -> str:
    """An error message on one line, whatever the library that wrote it."""
    return " ".join(str(err).split())


class _Parser(argparse.ArgumentParser):
    """argparse with exit code 2 and a one-line message (its default is the same code)."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"icr-regrasp: error: {message}\n")


def _float(text):
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def _max_edges(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 3:
        raise argparse.ArgumentTypeError(f"must be at least 3, got {value}")
    return value


def _pair(text):
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected U,W (two numbers), got {text!r}")
    return (_float(parts[0]), _float(parts[1]))


def _add_shape(p):
    p.add_argument("shape", help="shape file (JSON, CSV, WKT) or builtin:NAME")
    p.add_argument("--half-angle", type=_float, default=15.0, metavar="DEG",
                   help="friction-cone half-angle in degrees (default 15)")


def _load(args):
    from .polygon import load_shape

    return load_shape(args.shape)


def _graph(args):
    from .switching import switching_graph

    from .grasps import MAX_EDGES

    return switching_graph(_load(args), args.half_angle,
                           max_edges=getattr(args, "max_edges", MAX_EDGES))


def format_table(rows, *, title=None) -> str:
    """Rows of :meth:`SwitchingGraph.table_row` as the paper's Table I layout."""
    head = f"{'shape':<14}{'n':>6}{'#node':>8}{'#edge':>8}{'#CC':>6}{'t_nodes(ms)':>13}{'t_edges(ms)':>13}"
    lines = ([title] if title else []) + [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['shape']:<14}{r['n']:>6}{r['num_nodes']:>8}{r['num_edges']:>8}"
                     f"{r['num_components']:>6}{1e3 * r['time_nodes']:>13.1f}{1e3 * r['time_edges']:>13.1f}")
    return "\n".join(lines)


# ------------------------------------------------------------ commands
def _cmd_graph(args):
    sg = _graph(args)
    print(format_table([sg.table_row()], title=f"half-angle {args.half_angle:g}°"))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(sg.to_dict(), fh, indent=1)
        print(f"wrote {args.json}")
    if args.graphml:
        sg.to_graphml(args.graphml)
        print(f"wrote {args.graphml}")
    if getattr(args, "plot", None):
        from .plot import plot_grasp_space

        _save_figure(plot_grasp_space(sg), args.plot)
    return EXIT_OK


def _cmd_tables(args):
    from .shapes import benchmark_names
    from .switching import switching_graph
    from .polygon import load_shape

    shapes = args.shapes or [f"builtin:{n}" for n in benchmark_names()]
    polys = [load_shape(s) for s in shapes]
    for k, a in enumerate(args.half_angles):
        rows = [switching_graph(p, a, max_edges=args.max_edges).table_row() for p in polys]
        print(format_table(rows, title=f"Table {'I' * (k + 1) if k < 3 else k + 1}: half-angle {a:g}°"))
        print()
    return EXIT_OK


def _cmd_demo(args):
    from .switching import switching_graph
    from .polygon import load_shape

    shape = args.shape
    poly = load_shape(shape)
    print(f"icr-regrasp demo on {shape} ({poly.n} edges, perimeter {poly.perimeter:.4g})")
    sg = switching_graph(poly, args.half_angle)
    print(format_table([sg.table_row()], title=f"half-angle {args.half_angle:g}°"))
    plan = _demo_plan(sg)
    _demo_pictures(sg, getattr(args, "out_dir", None) or ".", plan)
    return EXIT_OK


def _demo_plan(sg):
    """Plan and print a regrasp needing at least two switches (picked automatically)."""
    from .checker import check_plan
    from .planner import example_query, plan_regrasp

    query = example_query(sg, min_switches=2) or example_query(sg, min_switches=1)
    if query is None:
        print("no two grasps of this shape are joined by a switch: no demo plan")
        return None
    start, goal = query
    print(f"\nregrasp from (u, w) = ({start[0]:.6g}, {start[1]:.6g}) to ({goal[0]:.6g}, {goal[1]:.6g})")
    plan = plan_regrasp(sg, start, goal)
    print(plan.describe(sg.polygon))
    print(f"independent check: {check_plan(sg.polygon, sg.half_angle_deg, plan)}")
    return plan


def _cmd_plan(args):
    from .planner import plan_regrasp

    sg = _graph(args)
    plan = plan_regrasp(sg, args.start, args.goal, objective=args.objective)
    print(plan.describe(sg.polygon))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            fh.write(plan.to_json())
        print(f"wrote {args.json}")
    if getattr(args, "plot", None):
        from .plot import plot_storyboard

        _need_matplotlib()
        _save_figure(plot_storyboard(sg.polygon, plan), args.plot)
    return EXIT_OK


def _cmd_check(args):
    from .checker import check_plan

    from .errors import PlanFormatError

    try:
        with open(args.plan, encoding="utf-8") as fh:
            text = fh.read()
    except UnicodeDecodeError as err:
        raise PlanFormatError(f"cannot read plan file {args.plan!r}: {err}") from err
    report = check_plan(_load(args), args.half_angle, text)
    print(report)
    return EXIT_OK if report.ok else EXIT_PROBLEMS


def _cmd_animate(args):
    from .plot import animate_plan, _plan_dict

    _need_matplotlib()
    poly = _load(args)
    plan = _plan_dict(args.plan, poly)
    deg = args.half_angle if args.half_angle is not None else plan.get("half_angle_deg")
    animate_plan(poly, plan, args.out, fps=args.fps, half_angle_deg=deg)
    print(f"wrote {args.out} ({len(plan['steps'])} steps)")
    return EXIT_OK


# ------------------------------------------------------------ pictures
def _need_matplotlib():
    import importlib.util

    from .errors import InvalidInputError

    if importlib.util.find_spec("matplotlib") is None:
        raise InvalidInputError("pictures need matplotlib: pip install 'icr_regrasp[plot]'")


def _save_figure(fig, path):
    """Save a figure (PNG, SVG, PDF … by suffix) and say where."""
    import os

    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


def _demo_grasps(sg):
    """A start and a goal grasp far apart (in graph hops) in the largest component."""
    import networkx as nx
    import numpy as np

    comp = max(sg.components, key=len)
    a = comp[0]
    hops = nx.single_source_shortest_path_length(sg.graph.subgraph(comp), a)
    b = max(comp, key=lambda v: (hops[v], -v))
    G, N = sg.grasps, sg.nodes

    def inside(v):  # vertex mean of the node's largest (convex) piece: strictly inside
        k = max(N.node_pieces[v], key=lambda k: G.areas[k])
        return tuple(float(x) for x in np.nanmean(G.vertices[k, : G.counts[k]], axis=0))

    return inside(a), inside(b)


def _demo_pictures(sg, out_dir, plan=None):
    """The storyboard of the demo's regrasp ``plan`` (the grasp space when there is none)."""
    import importlib.util
    import os

    if importlib.util.find_spec("matplotlib") is None:
        print("(pictures skipped: pip install 'icr_regrasp[plot]' for the storyboard)")
        return
    from .plot import plot_grasp_space, plot_storyboard

    if sg.num_nodes == 0:
        print("no force-closure grasp: nothing to draw")
        return
    name = sg.polygon.name
    if plan is not None:
        d = plan.to_dict() if hasattr(plan, "to_dict") else plan
        path = os.path.join(out_dir, f"{name}-storyboard.png")
        _save_figure(plot_storyboard(sg.polygon, d), path)
        print(f"the storyboard of this regrasp ({len(d['steps'])} steps) is "
              f"{os.path.abspath(path)}")
        return
    path = os.path.join(out_dir, f"{name}-grasp-space.png")
    _save_figure(plot_grasp_space(sg, grasp=_demo_grasps(sg)[0]), path)
    print(f"the grasp-space picture is {os.path.abspath(path)}")


def _cmd_margins(args):
    import csv

    from .switch import switch_margins

    sg = _graph(args)
    t0 = time.perf_counter()
    res = switch_margins(sg, method=args.method, solver=args.solver)
    total = time.perf_counter() - t0
    head = ["a", "b", "axis", "t", "c", "x_a", "x_b", "status", "num_lps", "seconds"]
    rows = []
    for (a, b, axis), r in res.items():
        (c, xa, t), (_c, xb, _t) = r.squares()
        rows.append([a, b, axis, t, c, xa, xb, r.status, r.stats.get("num_lps", ""),
                     r.stats.get("seconds", "")])
    print(f"{sg.polygon.name}: {len(rows)} switches (edge, axis), half-angle {args.half_angle:g}°, "
          f"method {args.method}, {total:.3f} s")
    print(f"{'a':>5}{'b':>5} {'axis':<5}{'t*':>12}  {'square a [c, x_a, t]':<36}"
          f"{'square b [c, x_b, t]':<36}{'LPs':>6}{'ms':>9}")
    for a, b, axis, t, c, xa, xb, st, lps, sec in rows:
        sq_a = f"[{c:.6g}, {xa:.6g}, {t:.6g}]"
        sq_b = f"[{c:.6g}, {xb:.6g}, {t:.6g}]"
        ms = f"{1e3 * sec:9.2f}" if sec != "" else f"{'':>9}"
        flag = "" if st == "optimal" else f"  ({st})"
        print(f"{a:>5}{b:>5} {axis:<5}{t:>12.6g}  {sq_a:<36}{sq_b:<36}{lps!s:>6}{ms}{flag}")
    if args.csv:
        with open(args.csv, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(head)
            w.writerows(rows)
        print(f"wrote {args.csv}")
    return EXIT_OK


def _cmd_bench(args):
    from .bench import run_bench

    run_bench(quick=args.quick, sizes=args.sizes, repeat=args.repeat)
    return EXIT_OK


def _cmd_sweep(args):
    from .errors import InvalidInputError
    from .experiments import format_tables, margins_available, sweep

    if args.resume and not args.out:
        raise InvalidInputError("--resume needs --out FILE.csv (the results to resume)")
    scheduler = "synchronous" if args.synchronous else args.scheduler
    if args.margins and not margins_available():
        print("icr-regrasp: note: icr_regrasp.switch.switch_margins is not available; "
              "the margin columns stay empty", file=sys.stderr)
    t0 = time.perf_counter()
    try:
        rows = sweep(args.shapes, args.half_angles, out=args.out, resume=args.resume,
                     scheduler=scheduler, workers=args.workers, retries=args.retries,
                     margins=args.margins, sizes=args.sizes, progress=not args.no_progress)
    except KeyboardInterrupt:
        if args.out:
            print(f"icr-regrasp: finished rows are in {args.out}; run again with --resume",
                  file=sys.stderr)
        raise
    seconds = time.perf_counter() - t0
    print(format_tables(rows, margins=args.margins))
    failed = [r for r in rows if r["status"] != "ok"]
    unavailable = sum(r.get("margin_status") == "unavailable" for r in rows)
    print(f"\n{len(rows)} rows ({len(rows) - len(failed)} ok, {len(failed)} failed) "
          f"in {seconds:.1f} s" + (f"; written to {args.out}" if args.out else ""))
    if unavailable:
        print(f"margins: switch_margins unavailable on the workers for {unavailable} rows; "
              "margin columns left empty")
    if args.plots:
        from .sweep_plots import write_plots

        if len(failed) < len(rows):
            for path in write_plots(rows, args.plots):
                print(f"wrote {path}")
        else:
            print("no plots: every row failed", file=sys.stderr)
    return EXIT_OK


def _parser():
    p = _Parser(prog="icr-regrasp",
                description="Regrasp planning for a three-fingered hand on planar polygons.")
    p.add_argument("--version", action="version", version=_version())
    sub = p.add_subparsers(parser_class=_Parser, metavar="COMMAND")

    g = sub.add_parser("graph", help="build the switching graph; print a Table I row")
    _add_shape(g)
    g.add_argument("--json", metavar="FILE", help="write the graph as JSON")
    g.add_argument("--graphml", metavar="FILE", help="write the graph as GraphML")
    g.add_argument("--max-edges", type=_max_edges, default=5000, metavar="N",
                   help="refuse polygons with more than N edges (default 5000)")
    g.add_argument("--plot", metavar="FILE.png", help="draw the grasp space (pieces by node)")
    g.set_defaults(func=_cmd_graph)

    t = sub.add_parser("tables", help="Tables I-III (10, 15, 20 degrees) for the benchmark shapes")
    t.add_argument("--shapes", nargs="*", help="shape specs (default: the built-in benchmark shapes)")
    t.add_argument("--half-angles", nargs="*", type=_float, default=list(TABLE_ANGLES), metavar="DEG")
    t.add_argument("--max-edges", type=_max_edges, default=5000, metavar="N",
                   help="refuse polygons with more than N edges (default 5000)")
    t.set_defaults(func=_cmd_tables)

    d = sub.add_parser("demo", help="run the main job on a built-in shape")
    d.add_argument("--shape", default="builtin:star-128")
    d.add_argument("--half-angle", type=_float, default=20.0, metavar="DEG")
    d.add_argument("--out-dir", default=".", metavar="DIR",
                   help="where to write the storyboard picture (default: here)")
    d.set_defaults(func=_cmd_demo)

    pl = sub.add_parser("plan", help="plan a regrasp from a start grasp to a goal grasp")
    _add_shape(pl)
    pl.add_argument("--start", type=_pair, required=True, metavar="U,W",
                    help="start grasp: finger 1 at arc length U, finger 2 at W (finger 3 free)")
    pl.add_argument("--goal", type=_pair, required=True, metavar="U,W",
                    help="goal grasp (either finger on either position)")
    pl.add_argument("--objective", choices=["fewest", "robust"], default="fewest",
                    help="fewest switches (default) or the largest smallest switch margin")
    pl.add_argument("--json", metavar="FILE", help="write the plan (icr-regrasp-plan/1)")
    pl.add_argument("--plot", metavar="FILE.png", help="draw the plan as a storyboard")
    pl.set_defaults(func=_cmd_plan)

    ck = sub.add_parser("check", help="check a plan independently (exit 0 ok, 1 problems)")
    ck.add_argument("plan", help="plan JSON file (icr-regrasp-plan/1)")
    _add_shape(ck)
    ck.set_defaults(func=_cmd_check)

    an = sub.add_parser("animate", help="animate a plan (GIF, or MP4 with ffmpeg)")
    an.add_argument("plan", help="plan JSON file (icr-regrasp-plan/1)")
    an.add_argument("shape", help="shape file (JSON, CSV, WKT) or builtin:NAME")
    an.add_argument("--half-angle", type=_float, default=None, metavar="DEG",
                    help="friction-cone half-angle (default: the plan's)")
    an.add_argument("--out", required=True, metavar="FILE.gif", help="output .gif or .mp4")
    an.add_argument("--fps", type=int, default=20, help="frames per second (default 20)")
    an.set_defaults(func=_cmd_animate)

    mg = sub.add_parser("margins", help="optimal switch margins t* of every switching edge")
    _add_shape(mg)
    mg.add_argument("--method", choices=["lp", "voronoi"], default="lp",
                    help="exact method: block LPs (default) or the L-infinity Voronoi search")
    mg.add_argument("--solver", default="CLARABEL", metavar="NAME",
                    help="cvxpy LP solver for --method lp (default CLARABEL)")
    mg.add_argument("--csv", metavar="FILE", help="write one row per edge and axis as CSV")
    mg.set_defaults(func=_cmd_margins)

    b = sub.add_parser("bench", help="benchmark the graph build (medians, ratios, scaling)")
    b.add_argument("--quick", action="store_true", help="a short smoke run")
    b.add_argument("--sizes", nargs="*", type=int, default=None)
    b.add_argument("--repeat", type=int, default=None)
    b.set_defaults(func=_cmd_bench)

    sw = sub.add_parser("sweep", help="Table I-III rows over many shapes and half-angles (on Dask)")
    sw.add_argument("--shapes", nargs="+", required=True, metavar="SPEC",
                    help="folders, shape files (JSON, CSV, WKT, SVG), builtin:NAME or "
                         "builtin:FAMILY (regular, star, gear, blob, ellipse at --sizes)")
    sw.add_argument("--half-angles", nargs="+", type=_float, default=list(TABLE_ANGLES),
                    metavar="DEG", help="half-angles in degrees (default 10 15 20)")
    sw.add_argument("--sizes", nargs="+", type=int, default=None, metavar="N",
                    help="n for each builtin:FAMILY (default 32 64 128 256)")
    sw.add_argument("--out", metavar="FILE.csv", help="write rows here as they finish")
    sw.add_argument("--resume", action="store_true",
                    help="keep the ok rows already in --out and run only the rest")
    where = sw.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="an existing Dask cluster")
    where.add_argument("--workers", type=int, metavar="N",
                       help="workers of the local Dask cluster (default: the number of cores)")
    where.add_argument("--synchronous", action="store_true",
                       help="no cluster: run the tasks one by one in this process")
    sw.add_argument("--retries", type=int, default=2, metavar="K",
                    help="retry a failed task K times before reporting it (default 2)")
    sw.add_argument("--margins", action="store_true",
                    help="add optimal-switch margin statistics (needs icr_regrasp.switch)")
    sw.add_argument("--plots", metavar="DIR", help="write the sweep plots (PNG) into DIR")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    sw.set_defaults(func=_cmd_sweep)
    from .explore import add_parser as _add_explore  # icr_regrasp/explore: the interactive page
    _add_explore(sub)
    return p


def _version():
    from . import __version__

    return f"icr-regrasp {__version__}"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
