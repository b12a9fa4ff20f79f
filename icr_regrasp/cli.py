"""The ``icr-regrasp`` command line: parse, make one library call, report.

Every sub-command is a function ``_cmd_NAME(args)`` registered in
:func:`_parser`; the work is done by the library, the tables are printed by
:mod:`icr_regrasp.report`.  Errors from the package become a one-line message
on stderr and exit code 2 (bad input) or 3 (no regrasp sequence), never a
traceback.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
import time

from . import __version__
from .bench import run_bench
from .checker import check_plan
from .errors import IcrRegraspError, InvalidInputError, NoRegraspSequence, PlanFormatError
from .experiments import IMAGE_SUFFIXES, sweep
from .grasps import MAX_EDGES
from .margins import DEFAULT_SOLVER, METHODS, switch_margins
from .plan import OBJECTIVES, read_plan
from .planning import example_query, node_grasps, plan_regrasp
from .plot import animate_plan, plot_grasp_space, plot_storyboard
from .polygon import grasp_at_points
from .report import (
    MARGIN_FIELDS,
    NODE_FIELDS,
    format_margins,
    format_nodes,
    format_table,
    format_tables,
    margin_rows,
    node_rows,
    table_title,
    write_csv,
)
from .shapeio import load_shape
from .shapes import benchmark_names
from .sweep_plots import write_plots
from .switching import switching_graph
from .tolerance import DEFAULT_TOLERANCE

__all__ = ["main"]

EXIT_OK, EXIT_BAD_INPUT, EXIT_NO_SEQUENCE = 0, 2, 3
EXIT_PROBLEMS = 1          # ``check``: the plan has problems
_SHAPE_HELP = "shape file (JSON, CSV, WKT, SVG) or builtin:NAME"
TABLE_ANGLES = (10.0, 15.0, 20.0)


def main(argv=None) -> int:
    """Run the command line; returns the exit code."""
    parser = _parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args) or EXIT_OK)
    except BrokenPipeError:
        _quiet_stdout()     # the reader (| head) has gone: stop quietly
        return EXIT_OK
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
def _quiet_stdout():
    """Point stdout at /dev/null so the interpreter's final flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # pragma: no cover - no real stdout
        pass


def _load_spec(spec):
    """:func:`load_shape` with a clear word for images (outlines come from ``ir.from_image``)."""
    if str(spec).lower().endswith(IMAGE_SUFFIXES):
        raise InvalidInputError(
            f"{spec!r} is an image; the command line reads outlines (JSON, CSV, WKT, SVG). "
            "Trace it in Python with ir.from_image(path) and save the polygon as JSON, e.g. "
            "json.dump(ir.from_image(path).to_dict(), open('shape.json', 'w'))")
    return load_shape(spec)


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


def _grasp_spec(text):
    """``U,W`` (arc lengths) or ``node:N`` (that node's representative grasp)."""
    if text.startswith("node:"):
        try:
            return ("node", int(text[len("node:"):]))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected node:N with an integer N, got {text!r}") from None
    return _pair(text)


def _points(text):
    parts = text.split(",")
    if len(parts) != 4:
        raise argparse.ArgumentTypeError(f"expected X1,Y1,X2,Y2 (four numbers), got {text!r}")
    v = [_float(x) for x in parts]
    return ((v[0], v[1]), (v[2], v[3]))


def _add_max_edges(p):
    p.add_argument("--max-edges", type=_max_edges, default=MAX_EDGES, metavar="N",
                   help=f"refuse polygons with more than N edges (default {MAX_EDGES})")


def _add_shape(p):
    p.add_argument("shape", help=_SHAPE_HELP)
    p.add_argument("--half-angle", type=_float, default=15.0, metavar="DEG",
                   help="friction-cone half-angle in degrees (default 15)")


def _load(args):
    return _load_spec(args.shape)


def _graph(args):
    return switching_graph(_load(args), args.half_angle,
                           max_edges=getattr(args, "max_edges", MAX_EDGES))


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
        _save_figure(plot_grasp_space(sg), args.plot)
    return EXIT_OK


def _cmd_tables(args):
    shapes = args.shapes or [f"builtin:{n}" for n in benchmark_names()]
    polys = [_load_spec(s) for s in shapes]
    for k, a in enumerate(args.half_angles):
        rows = [switching_graph(p, a, max_edges=args.max_edges).table_row() for p in polys]
        print(format_table(rows, title=table_title(k, a)))
        print()
    return EXIT_OK


def _cmd_demo(args):
    shape = args.shape
    poly = _load_spec(shape)
    print(f"icr-regrasp demo on {shape} ({poly.n} edges, perimeter {poly.perimeter:.4g})")
    sg = switching_graph(poly, args.half_angle)
    print(format_table([sg.table_row()], title=f"half-angle {args.half_angle:g}°"))
    plan = _demo_plan(sg)
    _demo_pictures(sg, getattr(args, "out_dir", None) or ".", plan)
    return EXIT_OK


def _demo_plan(sg):
    """Plan and print a regrasp needing at least two switches (picked automatically)."""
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


def _resolve_grasp(sg, what, spec, xy):
    """The grasp of ``--start``/``--goal`` (``U,W`` or ``node:N``) or ``--start-xy``/``--goal-xy``."""
    if xy is not None:
        g = grasp_at_points(sg.polygon, *xy)
        print(f"{what}: contacts at arc lengths {g[0]:.6g} and {g[1]:.6g} "
              f"({g.distance:.3g} from the given points)")
        return g
    if isinstance(spec, tuple) and spec and spec[0] == "node":
        v = spec[1]
        if not 0 <= v < sg.num_nodes:
            raise InvalidInputError(f"--{what} node:{v}: the graph has nodes 0 to {sg.num_nodes - 1}"
                                    if sg.num_nodes else f"--{what} node:{v}: the graph has no node")
        g = node_grasps(sg)[v]
        print(f"{what}: node {v}, grasp at arc lengths {g['u']:.6g} and {g['w']:.6g} "
              f"(ICR size {g['size']:.3g})")
        return (g["u"], g["w"])
    return spec


def _cmd_plan(args):
    sg = _graph(args)
    if args.example:
        if any(x is not None for x in (args.start, args.goal, args.start_xy, args.goal_xy)):
            raise InvalidInputError("--example picks the start and the goal: leave out --start, "
                                    "--goal, --start-xy and --goal-xy")
        query = example_query(sg, min_switches=2) or example_query(sg, min_switches=1)
        if query is None:
            raise NoRegraspSequence("no two grasps of this shape are joined by a switch")
        start, goal = query
        print(f"example: start {start[0]:.6g},{start[1]:.6g}  goal {goal[0]:.6g},{goal[1]:.6g}")
    else:
        for what in ("start", "goal"):
            given = [getattr(args, what) is not None, getattr(args, f"{what}_xy") is not None]
            if given == [False, False]:
                raise InvalidInputError(f"give --{what} U,W, --{what} node:N or --{what}-xy "
                                        f"X1,Y1,X2,Y2 (or --example)")
            if all(given):
                raise InvalidInputError(f"give --{what} or --{what}-xy, not both")
        start = _resolve_grasp(sg, "start", args.start, args.start_xy)
        goal = _resolve_grasp(sg, "goal", args.goal, args.goal_xy)
    plan = plan_regrasp(sg, start, goal, objective=args.objective)
    print(plan.describe(sg.polygon))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            fh.write(plan.to_json())
        print(f"wrote {args.json}")
    if getattr(args, "plot", None):
        _need_matplotlib()
        _save_figure(plot_storyboard(sg.polygon, plan), args.plot)
    return EXIT_OK


def _cmd_nodes(args):
    sg = _graph(args)
    rows = node_rows(node_grasps(sg), sg.polygon)
    print(format_nodes(rows, title=f"{sg.polygon.name}: {sg.num_nodes} nodes, {sg.num_edges} "
                                   f"switching edges, {sg.num_components} component(s), "
                                   f"half-angle {args.half_angle:g}°; lengths in the shape's "
                                   "units (perimeter "
                                   f"{sg.perimeter:.6g})"))
    if sg.num_nodes:
        print("plan from one node's grasp to another's with --start node:N --goal node:M")
    if args.csv:
        write_csv(args.csv, NODE_FIELDS, rows)
        print(f"wrote {args.csv}")
    return EXIT_OK


def _read_plan_text(path):
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.read()
    except UnicodeDecodeError as err:
        raise PlanFormatError(f"cannot read plan file {path!r}: {err}") from err


def _cmd_check(args):
    plan = read_plan(_read_plan_text(args.plan))
    deg = plan.half_angle_deg
    if args.half_angle is not None and not DEFAULT_TOLERANCE.same_value(args.half_angle, deg):
        raise InvalidInputError(
            f"--half-angle {args.half_angle:g} does not match the plan's half-angle {deg:g} deg; "
            "leave --half-angle out to check the plan at its own angle")
    report = check_plan(_load(args), deg, plan)
    print(report)
    return EXIT_OK if report.ok else EXIT_PROBLEMS


def _cmd_animate(args):
    _need_matplotlib()
    poly = _load(args)
    plan = read_plan(_read_plan_text(args.plan))
    deg = args.half_angle if args.half_angle is not None else plan.half_angle_deg
    animate_plan(poly, plan, args.out, fps=args.fps, half_angle_deg=deg)
    print(f"wrote {args.out} ({len(plan.steps)} steps)")
    return EXIT_OK


# ------------------------------------------------------------ pictures
def _need_matplotlib():
    if importlib.util.find_spec("matplotlib") is None:
        raise InvalidInputError("pictures need matplotlib: pip install 'icr_regrasp[plot]'")


def _save_figure(fig, path):
    """Save a figure (PNG, SVG, PDF … by suffix) and say where."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


def _demo_pictures(sg, out_dir, plan=None):
    """The storyboard of the demo's regrasp ``plan`` (the grasp space when there is none)."""
    if importlib.util.find_spec("matplotlib") is None:
        print("(pictures skipped: pip install 'icr_regrasp[plot]' for the storyboard)")
        return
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
    _save_figure(plot_grasp_space(sg, grasp=example_query(sg, min_switches=0)[0]), path)
    print(f"the grasp-space picture is {os.path.abspath(path)}")


def _cmd_margins(args):
    if args.method == "voronoi" and args.solver is not None:
        print(f"icr-regrasp: warning: --solver {args.solver} is ignored by --method voronoi "
              "(it solves no LP)", file=sys.stderr)
    sg = _graph(args)
    t0 = time.perf_counter()
    res = switch_margins(sg, method=args.method, solver=args.solver or DEFAULT_SOLVER)
    total = time.perf_counter() - t0
    rows = margin_rows(res)
    print(format_margins(rows, title=f"{sg.polygon.name}: {len(rows)} switches (edge, axis), "
                                     f"half-angle {args.half_angle:g}°, method {args.method}, "
                                     f"{total:.3f} s", shared_time=args.method == "lp"))
    if args.csv:
        write_csv(args.csv, MARGIN_FIELDS, rows)
        print(f"wrote {args.csv}")
    return EXIT_OK


def _cmd_bench(args):
    run_bench(quick=args.quick, sizes=args.sizes, repeat=args.repeat)
    return EXIT_OK


def _cmd_sweep(args):
    if args.resume and not args.out:
        raise InvalidInputError("--resume needs --out FILE.csv (the results to resume)")
    scheduler = "synchronous" if args.synchronous else args.scheduler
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
    print(f"\n{len(rows)} rows ({len(rows) - len(failed)} ok, {len(failed)} failed) "
          f"in {seconds:.1f} s" + (f"; written to {args.out}" if args.out else ""))
    if args.plots:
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
    _add_max_edges(g)
    g.add_argument("--plot", metavar="FILE.png", help="draw the grasp space (pieces by node)")
    g.set_defaults(func=_cmd_graph)

    t = sub.add_parser("tables", help="Tables I-III (10, 15, 20 degrees) for the benchmark shapes")
    t.add_argument("--shapes", nargs="*", metavar="SHAPE",
                   help="shape files (JSON, CSV, WKT, SVG) or builtin:NAME (default: the built-in "
                        "benchmark shapes)")
    t.add_argument("--half-angles", nargs="*", type=_float, default=list(TABLE_ANGLES), metavar="DEG",
                   help="one table per half-angle, numbered I, II, III … in this order "
                        "(default 10 15 20)")
    _add_max_edges(t)
    t.set_defaults(func=_cmd_tables)

    d = sub.add_parser("demo", help="run the main job on a built-in shape")
    d.add_argument("--shape", default="builtin:star-128", metavar="SHAPE",
                   help=_SHAPE_HELP + " (default builtin:star-128)")
    d.add_argument("--half-angle", type=_float, default=20.0, metavar="DEG",
                   help="friction-cone half-angle in degrees (default 20)")
    d.add_argument("--out-dir", default=".", metavar="DIR",
                   help="where to write the storyboard picture (default: here)")
    d.set_defaults(func=_cmd_demo)

    pl = sub.add_parser("plan", help="plan a regrasp from a start grasp to a goal grasp")
    _add_shape(pl)
    pl.add_argument("--start", type=_grasp_spec, metavar="U,W",
                    help="start grasp: finger 1 at arc length U, finger 2 at W (finger 3 free); "
                         "or node:N for node N's representative grasp (see the nodes command)")
    pl.add_argument("--goal", type=_grasp_spec, metavar="U,W",
                    help="goal grasp, U,W or node:N (reached with either finger on either position)")
    pl.add_argument("--start-xy", type=_points, metavar="X1,Y1,X2,Y2",
                    help="start grasp by contact points: fingers 1 and 2 at the boundary points "
                         "nearest to (X1, Y1) and (X2, Y2)")
    pl.add_argument("--goal-xy", type=_points, metavar="X1,Y1,X2,Y2",
                    help="goal grasp by contact points")
    pl.add_argument("--example", action="store_true",
                    help="pick a far-apart start and goal automatically (as the demo does)")
    pl.add_argument("--objective", choices=list(OBJECTIVES), default="fewest",
                    help="fewest switches (default) or the largest smallest switch margin")
    pl.add_argument("--json", metavar="FILE", help="write the plan (icr-regrasp-plan/1)")
    pl.add_argument("--plot", metavar="FILE.png", help="draw the plan as a storyboard")
    pl.set_defaults(func=_cmd_plan)

    nd = sub.add_parser("nodes", help="list the nodes with a representative grasp each")
    _add_shape(nd)
    _add_max_edges(nd)
    nd.add_argument("--csv", metavar="FILE", help="write the table as CSV")
    nd.set_defaults(func=_cmd_nodes)

    ck = sub.add_parser("check", help="check a plan independently (exit 0 ok, 1 problems)")
    ck.add_argument("plan", help="plan JSON file (icr-regrasp-plan/1)")
    ck.add_argument("shape", help=_SHAPE_HELP)
    ck.add_argument("--half-angle", type=_float, default=None, metavar="DEG",
                    help="friction-cone half-angle in degrees (default: the plan's; a different "
                         "value is refused)")
    ck.set_defaults(func=_cmd_check)

    an = sub.add_parser("animate", help="animate a plan (GIF, or MP4 with ffmpeg)")
    an.add_argument("plan", help="plan JSON file (icr-regrasp-plan/1)")
    an.add_argument("shape", help=_SHAPE_HELP)
    an.add_argument("--half-angle", type=_float, default=None, metavar="DEG",
                    help="friction-cone half-angle (default: the plan's)")
    an.add_argument("--out", required=True, metavar="FILE.gif", help="output .gif or .mp4")
    an.add_argument("--fps", type=int, default=20, metavar="N", help="frames per second (default 20)")
    an.set_defaults(func=_cmd_animate)

    mg = sub.add_parser("margins", help="optimal switch margins t* of every switching edge")
    _add_shape(mg)
    mg.add_argument("--method", choices=list(METHODS), default="lp",
                    help="exact method: block LPs (default) or the L-infinity Voronoi search")
    mg.add_argument("--solver", default=None, metavar="NAME",
                    help=f"cvxpy LP solver for --method lp, or LINPROG (default {DEFAULT_SOLVER})")
    mg.add_argument("--csv", metavar="FILE", help="write one row per edge and axis as CSV")
    mg.set_defaults(func=_cmd_margins)

    b = sub.add_parser("bench", help="benchmark the graph build (medians, ratios, scaling)")
    b.add_argument("--quick", action="store_true", help="a short smoke run")
    b.add_argument("--sizes", nargs="*", type=int, default=None, metavar="N",
                   help="polygon sizes n of the scaling run (default: the benchmark's own)")
    b.add_argument("--repeat", type=int, default=None, metavar="K",
                   help="timed repetitions per figure; medians are reported (default: the "
                        "benchmark's own)")
    b.set_defaults(func=_cmd_bench)

    sw = sub.add_parser("sweep", help="Table I-III rows over many shapes and half-angles, in parallel")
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
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help="an existing Dask cluster (needs pip install 'icr_regrasp[sweep]')")
    where.add_argument("--workers", type=int, metavar="N",
                       help="local worker processes: a Dask LocalCluster when Dask is installed, "
                            "else a process pool (default: the number of cores)")
    where.add_argument("--synchronous", action="store_true",
                       help="no cluster: run the tasks one by one in this process")
    sw.add_argument("--retries", type=int, default=2, metavar="K",
                    help="retry a failed task K times before reporting it (default 2)")
    sw.add_argument("--margins", action="store_true",
                    help="add optimal-switch margin statistics")
    sw.add_argument("--plots", metavar="DIR", help="write the sweep plots (PNG) into DIR")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    sw.set_defaults(func=_cmd_sweep)
    return p


def _version():
    return f"icr-regrasp {__version__}"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
