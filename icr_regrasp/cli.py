"""The ``icr-regrasp`` command line: parse, make one library call, report.

Every sub-command is a function ``_cmd_NAME(args)`` registered in
:func:`_parser`; the work is done by the library, the tables are printed by
:mod:`icr_regrasp.report`.  Errors from the package become a one-line message
on stderr and exit code 2 (bad input) or 3 (no regrasp sequence), never a
traceback.
"""

from __future__ import annotations

import argparse
import errno
import importlib.util
import json
import os
import re
import sys
import time
import warnings

from . import __version__
from ._cliargs import clip as _clip
from ._cliargs import int_at_least as _int_at_least
from ._cliargs import number as _float
from ._formats import read_text_file
from .bench import run_bench, run_targets
from .checker import check_plan
from .errors import IcrRegraspError, InvalidInputError, NoRegraspSequence, PlanFormatError
from .experiments import IMAGE_SUFFIXES, sweep
from .explore import add_parser as add_explore_parser
from .grasps import MAX_EDGES, MAX_WORK, check_work, half_angle
from .hand import Hand
from .handgraph import hand_switching_graph
from .margins import DEFAULT_SOLVER, METHODS, switch_margins
from .plan import OBJECTIVES, read_plan
from .planning import ALIGNS, MARGINS, example_query, node_grasps, plan_regrasp
from .planning.handplan import example_hand_query
from .plot import (
    animate_hand_plan,
    animate_plan,
    plot_grasp_space,
    plot_hand,
    plot_hand_storyboard,
    plot_pair_space,
    plot_storyboard,
)
from .polygon import grasp_at_points
from .report import (
    HAND_MARGIN_FIELDS,
    MARGIN_FIELDS,
    NODE_FIELDS,
    format_hand,
    format_hand_margins,
    format_margins,
    format_nodes,
    format_table,
    format_tables,
    hand_margin_rows,
    margin_rows,
    node_rows,
    table_title,
    write_csv,
)
from .shapeio import load_shape
from .shapes import benchmark_names
from .sweep_plots import write_plots
from .switching import switching_graph

__all__ = ["main"]

EXIT_OK, EXIT_BAD_INPUT, EXIT_NO_SEQUENCE = 0, 2, 3
EXIT_PROBLEMS = 1          # ``check``: the plan has problems
TABLE_ANGLES = (10.0, 15.0, 20.0)
_SHAPE_HELP = "shape file (JSON, CSV, WKT, SVG) or builtin:NAME"


DEBUG_ENV = "ICR_REGRASP_DEBUG"   # set to 1: unexpected exceptions propagate (tracebacks)


def main(argv=None) -> int:
    """Run the command line; returns the exit code.

    Files are written before anything is printed; a closed stdout (``| head``)
    ends the command quietly.  Every error is one line on stderr: exit 2 for
    bad input (also for a numerical overflow, which would make the answer
    wrong), 3 for no regrasp sequence, 130 when interrupted.
    """
    parser = _parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    real_stdout = sys.stdout
    sys.stdout = _PipeGuard(real_stdout)
    try:
        return _run(args)
    finally:
        sys.stdout = real_stdout


class _PipeGuard:
    """stdout that goes quiet when the reader closes the pipe (``| head``); the command goes on.

    So the files a command writes after printing are still written, and the
    exit flush never fails.
    """

    def __init__(self, inner):
        self._inner, self._closed = inner, False

    def _quiet(self):
        self._closed = True
        _closed_stdout()

    def _guarded(self, call, *args):
        """``call(*args)`` unless the pipe is closed; a broken pipe closes it quietly."""
        if self._closed:
            return None
        try:
            return call(*args)
        except OSError as err:
            if not isinstance(err, BrokenPipeError) and err.errno != errno.EPIPE:
                raise
            self._quiet()
            return None

    def write(self, text):
        out = self._guarded(self._inner.write, text)
        return len(text) if out is None else out

    def flush(self):
        self._guarded(self._inner.flush)

    def __getattr__(self, name):
        return getattr(self._inner, name)


def _run(args):
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            code = int(args.func(args) or EXIT_OK)
        numeric = [w for w in caught if issubclass(w.category, RuntimeWarning)]
        for w in caught:
            if w not in numeric:
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        if numeric:
            _fail(f"error: numerical problem ({numeric[0].message}); the numbers of the input "
                  "are out of range for a reliable answer")
            return EXIT_BAD_INPUT
        return code
    except NoRegraspSequence as err:
        _fail(f"no regrasp sequence: {_one_line(err)}")
        return EXIT_NO_SEQUENCE
    except IcrRegraspError as err:
        _fail(f"error: {_one_line(err)}")
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        return _closed_stdout()
    except OSError as err:
        if err.errno == errno.EPIPE:
            return _closed_stdout()
        _fail(f"error: {_one_line(err)}")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        _fail("interrupted")
        return 130
    except Exception as err:  # a bug: one line, not a traceback (ICR_REGRASP_DEBUG=1 shows it)
        if os.environ.get(DEBUG_ENV):
            raise
        _fail(f"internal error: {type(err).__name__}: {_one_line(err)} "
              f"(please report it with the input; {DEBUG_ENV}=1 shows the traceback)")
        return EXIT_BAD_INPUT


def _fail(message):
    try:
        print(f"icr-regrasp: {message}", file=sys.stderr)
    except (OSError, ValueError):  # stderr closed too
        pass


def _closed_stdout():
    """stdout was closed by the reader (``| head``): stop quietly; the files are written."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())   # so that the exit flush does not fail again
    except (OSError, ValueError, AttributeError):
        pass
    return EXIT_OK


# ------------------------------------------------------------ helpers
MAX_MESSAGE = 400   # characters of an error line (echoed input is cut)
_NUMPY_REPR = re.compile(r"\bnp\.(?:float|int|uint|bool_|str_)\w*\(([^()]*)\)")
_NUMPY_ARRAY = re.compile(r"\barray\((\[[^()]*\])(?:, dtype=\w+)?\)")


def _one_line(err) -> str:
    """An error message on one line, without numpy reprs, at most :data:`MAX_MESSAGE` long."""
    text = " ".join(_NUMPY_ARRAY.sub(r"\1", _NUMPY_REPR.sub(r"\1", str(err))).split())
    return text if len(text) <= MAX_MESSAGE else text[:MAX_MESSAGE] + "… (message cut)"


_NEGATIVE = re.compile(r"^-(?:\d|\.\d|inf|nan)", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """argparse with exit code 2 and a one-line message (its default is the same code).

    Values starting with a minus sign that look like numbers (``--start -5,-2``,
    ``--half-angle -inf``) are values, not options.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"icr-regrasp: error: {_one_line(message)}\n")


def _half_angle(text):
    value = _float(text)
    try:
        half_angle(value)
    except InvalidInputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return value


def _scheduler(text):
    if not re.fullmatch(r"(tcp|tls|inproc|ucx|ws|wss)://[^\s/:]+(:\d{1,5})?/?", text):
        raise argparse.ArgumentTypeError(f"expected a Dask scheduler address like "
                                         f"tcp://HOST:PORT, got {_clip(text)!r}")
    return text


def _unique(values):
    """``values`` without repeats, in order (``--half-angles 10 10`` is one angle)."""
    return list(dict.fromkeys(values))


def _pair(text):
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected U,W (two numbers), got {text!r}")
    return (_float(parts[0]), _float(parts[1]))


def _fingers(text):
    """``U,W`` (a pair) or ``F:U,G:W`` (two named fingers, for a hand)."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected U,W or F:U,G:W, got {text!r}")
    if all(":" not in q for q in parts):
        return (_float(parts[0]), _float(parts[1]))
    out = {}
    for q in parts:
        f, _, x = q.partition(":")
        if f.strip() not in ("1", "2", "3") or not x:
            raise argparse.ArgumentTypeError(f"expected F:U with a finger 1, 2 or 3, got {q!r}")
        out[int(f)] = _float(x)
    if len(out) != 2:
        raise argparse.ArgumentTypeError(f"two different fingers needed, got {text!r}")
    return out


def _add_hand(p):
    p.add_argument("--hand", metavar="HAND.json",
                   help="plan for this hand (icr-regrasp-hand/1): finger reach, separation")


def _hand(args, poly):
    path = getattr(args, "hand", None)
    return None if path is None else Hand.from_file(path, poly)


def _add_max_edges(p):
    p.add_argument("--max-edges", type=_int_at_least(3), default=MAX_EDGES, metavar="N",
                   help=f"refuse polygons with more than N edges (default {MAX_EDGES})")
    p.add_argument("--max-work", type=_int_at_least(1), default=MAX_WORK, metavar="PAIRS",
                   help="refuse builds that would examine more than PAIRS candidate edge pairs "
                        f"(estimated before building; default {MAX_WORK})")


def _load_spec(spec, **kw):
    """:func:`load_shape` with a clear word for images (outlines come from ``ir.from_image``)."""
    if str(spec).lower().endswith(IMAGE_SUFFIXES):
        raise InvalidInputError(
            f"{spec!r} is an image; the command line reads outlines (JSON, CSV, WKT, SVG). "
            "Trace it in Python with ir.from_image(path) and save the polygon as JSON, e.g. "
            "json.dump(ir.from_image(path).to_dict(), open('shape.json', 'w'))")
    return load_shape(spec, **kw)


def _grasp_spec(text):
    """``U,W`` (arc lengths), ``F:U,G:W`` (named fingers) or ``node:N`` (a node's grasp)."""
    if text.startswith("node:"):
        try:
            return ("node", int(text[len("node:"):]))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected node:N with an integer N, got {text!r}") from None
    return _fingers(text)


def _points(text):
    parts = text.split(",")
    if len(parts) != 4:
        raise argparse.ArgumentTypeError(f"expected X1,Y1,X2,Y2 (four numbers), got {text!r}")
    v = [_float(x) for x in parts]
    return ((v[0], v[1]), (v[2], v[3]))


def _add_shape(p):
    p.add_argument("shape", help=_SHAPE_HELP)
    p.add_argument("--half-angle", type=_half_angle, default=15.0, metavar="DEG",
                   help="friction-cone half-angle in degrees (default 15)")
    _add_max_edges(p)


def _load(args):
    return _load_spec(args.shape, max_edges=getattr(args, "max_edges", MAX_EDGES))


def _graph(args):
    poly = _load(args)
    max_edges = getattr(args, "max_edges", MAX_EDGES)
    if max_edges is not None and poly.n <= max_edges:
        check_work(poly, args.half_angle, getattr(args, "max_work", MAX_WORK))
    hand = _hand(args, poly)
    if hand is not None:
        return hand_switching_graph(poly, args.half_angle, hand=hand, max_edges=max_edges)
    return switching_graph(poly, args.half_angle, max_edges=max_edges)


def _no_hand(args, what):
    if getattr(args, "hand", None) is not None:
        raise InvalidInputError(f"{what} is not available with --hand yet")


# ------------------------------------------------------------ commands
def _cmd_graph(args):
    if getattr(args, "plot", None):
        _check_figure_path(args.plot)
    sg = _graph(args)
    wrote = []   # files first: a closed stdout never loses them
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(sg.to_dict(timings=not args.no_timings), fh, indent=1)
        wrote.append(args.json)
    if args.graphml:
        _no_hand(args, "--graphml")
        sg.to_graphml(args.graphml)
        wrote.append(args.graphml)
    if getattr(args, "plot", None):
        if getattr(args, "hand", None) is None:
            wrote.append(_save_figure(plot_grasp_space(sg), args.plot, say=False))
        else:   # one picture per finger pair: FILE-12.png, FILE-13.png, FILE-23.png
            root, ext = os.path.splitext(args.plot)
            for f, g in sg.spaces:
                wrote.append(_save_figure(plot_pair_space(sg, (f, g)),
                                          f"{root}-{f}{g}{ext or '.png'}", say=False))
    print(format_table([sg.table_row()], title=f"half-angle {args.half_angle:g}°"))
    for path in wrote:
        print(f"wrote {path}")
    return EXIT_OK


def _cmd_tables(args):
    shapes = args.shapes or [f"builtin:{n}" for n in benchmark_names()]
    polys = [_load_spec(s, max_edges=args.max_edges) for s in shapes]
    angles = _unique(args.half_angles)
    for p in polys:
        for a in angles:
            if p.n <= args.max_edges:
                check_work(p, a, args.max_work)
    for k, a in enumerate(angles):
        rows = [switching_graph(p, a, max_edges=args.max_edges).table_row() for p in polys]
        print(format_table(rows, title=table_title(k, a)))
        print()
    return EXIT_OK


def _cmd_demo(args):
    shape = args.shape
    poly = _load_spec(shape, max_edges=MAX_EDGES)
    check_work(poly, args.half_angle, MAX_WORK)
    print(f"icr-regrasp demo on {shape} ({poly.n} edges, perimeter {poly.perimeter:.4g})")
    hand = _hand(args, poly)
    if hand is not None:
        return _demo_hand(args, poly, hand)
    sg = switching_graph(poly, args.half_angle)
    print(format_table([sg.table_row()], title=f"half-angle {args.half_angle:g}°"))
    plan = _demo_plan(sg)
    _demo_pictures(sg, getattr(args, "out_dir", None) or ".", plan)
    return EXIT_OK


def _demo_hand(args, poly, hand):
    """The demo with a hand: its arcs, the labelled graph, a plan, the check, the storyboard."""
    print(format_hand(hand))
    sg = hand_switching_graph(poly, args.half_angle, hand=hand)
    print(format_table([sg.table_row()], title=f"half-angle {args.half_angle:g}°, with the hand"))
    query = example_hand_query(sg, min_switches=2) or example_hand_query(sg, min_switches=1)
    if query is None:
        print("no two grasps of this hand are joined by a switch: no demo plan")
        return EXIT_OK
    start, goal = query
    print("\nregrasp from " + ", ".join(f"finger {f} at {x:.6g}" for f, x in start.items())
          + " to " + ", ".join(f"finger {f} at {x:.6g}" for f, x in goal.items()))
    plan = plan_regrasp(sg, start, goal)
    print(plan.describe(poly))
    print(f"independent check: {check_plan(poly, sg.half_angle_deg, plan)}")
    if importlib.util.find_spec("matplotlib") is None:
        print("(pictures skipped: pip install 'icr_regrasp[plot]' for the storyboard)")
        return EXIT_OK
    path = os.path.join(getattr(args, "out_dir", None) or ".", f"{poly.name}-hand-storyboard.png")
    _save_figure(plot_hand_storyboard(poly, plan), path)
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


def _add_margin_options(p, *, plan=False):
    """--method, --solver, --cache, --jobs and --no-progress (margins and robust plans)."""
    what = "robust plans: " if plan else ""
    p.add_argument("--method", choices=list(METHODS), default="lp",
                   help=f"{what}exact method: block LPs (default) or the L-infinity Voronoi search")
    p.add_argument("--solver", default=None, metavar="NAME",
                   help=f"cvxpy LP solver for --method lp, or LINPROG (default {DEFAULT_SOLVER})")
    p.add_argument("--cache", metavar="DIR",
                   help="keep the margins in DIR and reuse them in later runs")
    p.add_argument("--jobs", type=_int_at_least(1), default=1, metavar="N",
                   help="solve the margins in N processes (default 1; same results)")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar on stderr (there is none when stderr is not a terminal)")


def _margin_kwargs(args):
    return {"method": args.method, "solver": args.solver or DEFAULT_SOLVER, "cache": args.cache,
            "jobs": args.jobs, "progress": not args.no_progress}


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


def _plan_ends(args, sg):
    """Start and goal from --start/--goal, --start-xy/--goal-xy or --example."""
    if args.example:
        if any(x is not None for x in (args.start, args.goal, args.start_xy, args.goal_xy)):
            raise InvalidInputError("--example picks the start and the goal: leave out --start, "
                                    "--goal, --start-xy and --goal-xy")
        query = example_query(sg, min_switches=2) or example_query(sg, min_switches=1)
        if query is None:
            raise NoRegraspSequence("no two grasps of this shape are joined by a switch")
        start, goal = query
        print(f"example: start {start[0]:.6g},{start[1]:.6g}  goal {goal[0]:.6g},{goal[1]:.6g}")
        return start, goal
    for what in ("start", "goal"):
        given = [getattr(args, what) is not None, getattr(args, f"{what}_xy") is not None]
        if given == [False, False]:
            raise InvalidInputError(f"give --{what} U,W, --{what} node:N or --{what}-xy "
                                    f"X1,Y1,X2,Y2 (or --example)")
        if all(given):
            raise InvalidInputError(f"give --{what} or --{what}-xy, not both")
    return (_resolve_grasp(sg, "start", args.start, args.start_xy),
            _resolve_grasp(sg, "goal", args.goal, args.goal_xy))


def _cmd_plan(args):
    if getattr(args, "plot", None):
        _need_matplotlib()
        _check_figure_path(args.plot)
    sg = _graph(args)
    if getattr(args, "hand", None) is not None and (args.example or args.start_xy or args.goal_xy
                                                    or isinstance(args.start, tuple) and args.start
                                                    and args.start[0] == "node"):
        raise InvalidInputError("--example, --start-xy/--goal-xy and node:N are not available "
                                "with --hand yet: give --start F:U,G:W --goal U,W")
    start, goal = _plan_ends(args, sg)
    if getattr(args, "hand", None) is None:   # named fingers need a hand, except 1 and 2
        for what, x in (("--start", start), ("--goal", goal)):
            if isinstance(x, dict) and (what == "--goal" or set(x) != {1, 2}):
                raise InvalidInputError(f"{what} names fingers {sorted(x)}: without --hand the "
                                        "start is fingers 1 and 2 (U,W) and the goal is U,W")
        start = tuple(start.values()) if isinstance(start, dict) else start
    extra = {}
    if args.objective == "robust":
        extra = dict(_margin_kwargs(args), margins=args.margins, aligns=args.aligns)
    plan = plan_regrasp(sg, start, goal, objective=args.objective, **extra)
    wrote = []   # files first: a closed stdout never loses them
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            fh.write(plan.to_json())
        wrote.append(args.json)
    if getattr(args, "plot", None):
        if plan.hand is not None:
            wrote.append(_save_figure(plot_hand_storyboard(sg.polygon, plan), args.plot,
                                      say=False))
        else:
            story = _save_figure(plot_storyboard(sg.polygon, plan), args.plot, say=False)
            root, ext = os.path.splitext(story)
            wrote.append(story)
            wrote.append(_save_figure(plot_grasp_space(sg, plan=plan), f"{root}-grasp-space{ext}",
                                      say=False))
    print(plan.describe(sg.polygon))
    for path in wrote:
        print(f"wrote {path}")
    return EXIT_OK


def _read_plan_text(path):
    """The text of a plan file (size-limited like every input file)."""
    return read_text_file(path, "plan file", error=PlanFormatError)


def _cmd_hand(args):
    poly = _load(args)
    hand = Hand.from_file(args.hand_file, poly)
    print(format_hand(hand, title=f"{poly.name}: hand ({hand.kind}) from {args.hand_file}, "
                                  f"perimeter {poly.perimeter:.6g}, minimum separation "
                                  f"{hand.min_separation:.6g}"))
    if args.plot:
        _need_matplotlib()
        _save_figure(plot_hand(poly, hand), args.plot)
    return EXIT_OK


def _cmd_nodes(args):
    sg = _graph(args)
    rows = node_rows(node_grasps(sg), sg.polygon)
    if args.csv:   # files first: a closed stdout never loses them
        write_csv(args.csv, NODE_FIELDS, rows)
    print(format_nodes(rows, title=f"{sg.polygon.name}: {sg.num_nodes} nodes, {sg.num_edges} "
                                   f"switching edges, {sg.num_components} component(s), "
                                   f"half-angle {args.half_angle:g}°; lengths in the shape's "
                                   f"units (perimeter {sg.perimeter:.6g})"))
    if sg.num_nodes:
        print("plan from one node's grasp to another's with --start node:N --goal node:M")
    if args.csv:
        print(f"wrote {args.csv}")
    return EXIT_OK


def _cmd_check(args):
    poly = _load(args)
    plan = read_plan(_read_plan_text(args.plan))
    deg = plan.half_angle_deg
    if args.half_angle is not None and not poly.tolerance.same_value(args.half_angle, deg):
        raise InvalidInputError(
            f"--half-angle {args.half_angle:g} does not match the plan's half-angle {deg:g} deg; "
            "leave --half-angle out to check the plan at its own angle")
    report = check_plan(poly, deg, plan, hand=_hand(args, poly))
    print(report)
    return EXIT_OK if report.ok else EXIT_PROBLEMS


def _cmd_animate(args):
    _need_matplotlib()
    poly = _load(args)
    plan = read_plan(_read_plan_text(args.plan))
    deg = args.half_angle if args.half_angle is not None else plan.half_angle_deg
    hand = _hand(args, poly)
    if hand is not None or plan.hand is not None:    # the hand drawn in every frame
        animate_hand_plan(poly, plan, args.out, hand, fps=args.fps, half_angle_deg=deg,
                          dpi=args.dpi, size=args.size)
    else:
        animate_plan(poly, plan, args.out, fps=args.fps, half_angle_deg=deg, dpi=args.dpi,
                     size=args.size)
    print(f"wrote {args.out} ({len(plan.steps)} steps)")
    return EXIT_OK


# ------------------------------------------------------------ pictures
def _need_matplotlib():
    if importlib.util.find_spec("matplotlib") is None:
        raise InvalidInputError("pictures need matplotlib: pip install 'icr_regrasp[plot]'")


def _check_figure_path(path):
    """Refuse a picture path that is a folder or has an unknown suffix (before any work)."""
    if os.path.isdir(path) or path.endswith(("/", os.sep)):
        raise InvalidInputError(f"--plot needs a file name (e.g. picture.png), {path!r} is a folder")
    suffix = os.path.splitext(path)[1].lower().lstrip(".")
    if suffix and suffix not in _FIGURE_TYPES:
        raise InvalidInputError(f"cannot draw a picture as {path!r}: the suffix .{suffix} is not "
                                f"one of {', '.join('.' + t for t in _FIGURE_TYPES)}")


_FIGURE_TYPES = ("png", "svg", "pdf", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp", "svgz",
                 "pgf", "raw", "rgba")


def _save_figure(fig, path, *, say=True):
    """Save a figure (PNG, SVG, PDF … by suffix; ``.png`` added when there is none)."""
    _check_figure_path(path)
    if not os.path.splitext(path)[1]:
        path = path + ".png"
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fig.savefig(path, dpi=110)
    if say:
        print(f"wrote {path}")
    return path


def _safe_name(name) -> str:
    """A file-name stem made from a shape name: letters, digits, ``._-`` only, never a path."""
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", str(name)).strip("._")[:80]
    return stem or "shape"


def _demo_pictures(sg, out_dir, plan=None):
    """The storyboard of the demo's regrasp ``plan`` (the grasp space when there is none)."""
    if importlib.util.find_spec("matplotlib") is None:
        print("(pictures skipped: pip install 'icr_regrasp[plot]' for the storyboard)")
        return
    if sg.num_nodes == 0:
        print("no force-closure grasp: nothing to draw")
        return
    name = _safe_name(sg.polygon.name)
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
    res = switch_margins(sg, **_margin_kwargs(args))
    total = time.perf_counter() - t0
    hand = getattr(args, "hand", None) is not None
    rows = hand_margin_rows(res) if hand else margin_rows(res)
    if args.csv:   # files first: a closed stdout never loses them
        write_csv(args.csv, HAND_MARGIN_FIELDS if hand else MARGIN_FIELDS, rows)
    fmt = format_hand_margins if hand else format_margins
    what = (f"with the hand of {args.hand} (d = {sg.hand.min_separation:.6g})" if hand else
            "(edge, axis)")
    print(fmt(rows, title=f"{sg.polygon.name}: {len(rows)} switches {what}, "
                          f"half-angle {args.half_angle:g}°, method {args.method}, "
                          f"{total:.3f} s", shared_time=args.method == "lp"))
    if args.csv:
        print(f"wrote {args.csv}")
    return EXIT_OK


def _cmd_bench(args):
    if args.targets:
        run_targets(quick=args.quick, repeat=args.repeat)
    else:
        run_bench(quick=args.quick, sizes=args.sizes, repeat=args.repeat, max_work=args.max_work)
    return EXIT_OK


def _cmd_sweep(args):
    if args.resume and not args.out:
        raise InvalidInputError("--resume needs --out FILE.csv (the results to resume)")
    if args.out and os.path.isdir(args.out):
        raise InvalidInputError(f"--out needs a file name (e.g. results.csv), {args.out!r} is a folder")
    scheduler = "synchronous" if args.synchronous else args.scheduler
    t0 = time.perf_counter()
    try:
        rows = sweep(args.shapes, _unique(args.half_angles), out=args.out, resume=args.resume,
                     scheduler=scheduler, workers=args.workers, retries=args.retries,
                     margins=args.margins, sizes=args.sizes, progress=not args.no_progress,
                     max_edges=args.max_edges, max_work=args.max_work)
    except KeyboardInterrupt:
        if args.out:
            print(f"icr-regrasp: finished rows are in {args.out}; run again with --resume",
                  file=sys.stderr)
        raise
    seconds = time.perf_counter() - t0
    failed = [r for r in rows if r["status"] != "ok"]
    plots = []   # files first: a closed stdout never loses them
    if args.plots and len(failed) < len(rows):
        plots = write_plots(rows, args.plots)
    print(format_tables(rows, margins=args.margins))
    print(f"\n{len(rows)} rows ({len(rows) - len(failed)} ok, {len(failed)} failed) "
          f"in {seconds:.1f} s" + (f"; written to {args.out}" if args.out else ""))
    if args.plots:
        if len(failed) < len(rows):
            for path in plots:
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
    g.add_argument("--no-timings", action="store_true",
                   help="leave the build times out of --json (byte-identical between runs)")
    g.add_argument("--graphml", metavar="FILE", help="write the graph as GraphML")
    _add_hand(g)
    g.add_argument("--plot", metavar="FILE.png", help="draw the grasp space (pieces by node); with "
                   "--hand one picture per finger pair, FILE-12.png ...")
    g.set_defaults(func=_cmd_graph)

    t = sub.add_parser("tables", help="Tables I-III (10, 15, 20 degrees) for the benchmark shapes")
    t.add_argument("--shapes", nargs="*", metavar="SHAPE",
                   help="shape files (JSON, CSV, WKT, SVG) or builtin:NAME (default: the built-in "
                        "benchmark shapes)")
    t.add_argument("--half-angles", nargs="+", type=_half_angle, default=list(TABLE_ANGLES),
                   metavar="DEG", help="one table per half-angle, numbered I, II, III … in this "
                                       "order (default 10 15 20)")
    _add_max_edges(t)
    t.set_defaults(func=_cmd_tables)

    d = sub.add_parser("demo", help="run the main job on a built-in shape")
    d.add_argument("--shape", default="builtin:star-128", metavar="SHAPE",
                   help=_SHAPE_HELP + " (default builtin:star-128)")
    d.add_argument("--half-angle", type=_half_angle, default=20.0, metavar="DEG",
                   help="friction-cone half-angle in degrees (default 20)")
    d.add_argument("--out-dir", default=".", metavar="DIR",
                   help="where to write the storyboard picture (default: here)")
    _add_hand(d)
    d.set_defaults(func=_cmd_demo)

    pl = sub.add_parser("plan", help="plan a regrasp from a start grasp to a goal grasp")
    _add_shape(pl)
    pl.add_argument("--start", type=_grasp_spec, metavar="U,W",
                    help="start grasp: finger 1 at arc length U, finger 2 at W (finger 3 free); "
                         "or node:N for node N's representative grasp (see the nodes command); "
                         "with --hand also F:U,G:W (fingers F and G)")
    pl.add_argument("--goal", type=_grasp_spec, metavar="U,W",
                    help="goal grasp, U,W or node:N (reached with either finger on either "
                         "position); with --hand also F:U,G:W")
    pl.add_argument("--start-xy", type=_points, metavar="X1,Y1,X2,Y2",
                    help="start grasp by contact points: fingers 1 and 2 at the boundary points "
                         "nearest to (X1, Y1) and (X2, Y2)")
    pl.add_argument("--goal-xy", type=_points, metavar="X1,Y1,X2,Y2",
                    help="goal grasp by contact points")
    pl.add_argument("--example", action="store_true",
                    help="pick a far-apart start and goal automatically (as the demo does)")
    _add_hand(pl)
    pl.add_argument("--objective", choices=list(OBJECTIVES), default="fewest",
                    help="fewest switches (default) or the largest smallest switch margin")
    pl.add_argument("--margins", choices=list(MARGINS), default="lazy",
                    help="robust plans: exact margins of the edges the search needs (default) "
                         "or of every edge first")
    pl.add_argument("--aligns", choices=list(ALIGNS), default="medial",
                    help="robust plans: align paths along the medial axis (default) or through "
                         "piece centres and gates (faster)")
    _add_margin_options(pl, plan=True)
    pl.add_argument("--json", metavar="FILE",
                    help="write the plan (icr-regrasp-plan/1, /2 with a hand)")
    pl.add_argument("--plot", metavar="FILE.png",
                    help="draw the plan: its storyboard in FILE.png and (without a hand) the plan "
                         "over the grasp space in FILE-grasp-space.png")
    pl.set_defaults(func=_cmd_plan)

    nd = sub.add_parser("nodes", help="list the nodes with a representative grasp each")
    _add_shape(nd)
    nd.add_argument("--csv", metavar="FILE", help="write the table as CSV")
    nd.set_defaults(func=_cmd_nodes)

    ck = sub.add_parser("check", help="check a plan independently (exit 0 ok, 1 problems)")
    ck.add_argument("plan", help="plan JSON file (icr-regrasp-plan/1 or /2)")
    _add_shape(ck)
    ck.set_defaults(half_angle=None)   # the plan's own angle unless --half-angle is given
    ck.add_argument("--hand", metavar="HAND.json",
                    help="also check reach and separation for this hand (default: the plan's own)")
    ck.set_defaults(func=_cmd_check)

    hd = sub.add_parser("hand", help="each finger's reachable arcs for a hand file")
    hd.add_argument("shape", help=_SHAPE_HELP)
    hd.add_argument("hand_file", metavar="HAND.json", help="hand file (icr-regrasp-hand/1)")
    hd.add_argument("--plot", metavar="FILE.png", help="draw the object with the reachable arcs")
    hd.set_defaults(func=_cmd_hand)

    an = sub.add_parser("animate", help="animate a plan (GIF, or MP4 with ffmpeg)")
    an.add_argument("plan", help="plan JSON file (icr-regrasp-plan/1)")
    an.add_argument("shape", help=_SHAPE_HELP)
    an.add_argument("--half-angle", type=_half_angle, default=None, metavar="DEG",
                    help="friction-cone half-angle (default: the plan's)")
    an.add_argument("--out", required=True, metavar="FILE.gif", help="output .gif or .mp4")
    an.add_argument("--fps", type=_int_at_least(1), default=20, metavar="N",
                    help="frames per second (default 20)")
    an.add_argument("--dpi", type=_int_at_least(10), default=100,
                    help="dots per inch (default 100)")
    an.add_argument("--size", type=_pair, default=None, metavar="W,H",
                    help="frame size in inches (default: 4.5 wide, the height fitted to the "
                         "shape; pixels = inches x dpi)")
    _add_max_edges(an)
    an.add_argument("--hand", metavar="HAND.json",
                    help="draw this hand in every frame (default: the plan's own, if any)")
    an.set_defaults(func=_cmd_animate)

    mg = sub.add_parser("margins", help="optimal switch margins t* of every switching edge")
    _add_shape(mg)
    _add_margin_options(mg)
    mg.add_argument("--csv", metavar="FILE", help="write one row per edge and axis as CSV")
    _add_hand(mg)
    mg.set_defaults(func=_cmd_margins)

    b = sub.add_parser("bench", help="benchmark the graph build (medians, ratios, scaling)")
    b.add_argument("--quick", action="store_true", help="a short smoke run")
    b.add_argument("--sizes", nargs="+", type=_int_at_least(3), default=None, metavar="N",
                   help=f"polygon sizes n of the growth figure (3 … {MAX_EDGES})")
    b.add_argument("--repeat", type=_int_at_least(1), default=None, metavar="K",
                   help="timed repetitions per figure; medians are reported (default: the "
                        "benchmark's own)")
    b.add_argument("--max-work", type=_int_at_least(1), default=MAX_WORK, metavar="PAIRS",
                   help=f"refuse --sizes whose build exceeds PAIRS candidate pairs (default {MAX_WORK})")
    b.add_argument("--targets", action="store_true",
                   help="only the rows of the speed targets (margins, robust query, builds)")
    b.set_defaults(func=_cmd_bench)

    sw = sub.add_parser("sweep", help="Table I-III rows over many shapes and half-angles, in parallel")
    sw.add_argument("--shapes", nargs="+", required=True, metavar="SPEC",
                    help="folders, shape files (JSON, CSV, WKT, SVG), builtin:NAME or "
                         "builtin:FAMILY (regular, star, gear, blob, ellipse at --sizes)")
    sw.add_argument("--half-angles", nargs="+", type=_half_angle, default=list(TABLE_ANGLES),
                    metavar="DEG", help="half-angles in degrees (default 10 15 20)")
    sw.add_argument("--sizes", nargs="+", type=_int_at_least(3), default=None, metavar="N",
                    help="n for each builtin:FAMILY (default 32 64 128 256)")
    sw.add_argument("--out", metavar="FILE.csv", help="write rows here as they finish")
    sw.add_argument("--resume", action="store_true",
                    help="keep the ok rows already in --out and run only the rest")
    where = sw.add_mutually_exclusive_group()
    where.add_argument("--scheduler", type=_scheduler, metavar="tcp://HOST:PORT",
                       help="an existing Dask cluster (needs pip install 'icr_regrasp[sweep]')")
    where.add_argument("--workers", type=_int_at_least(1), metavar="N",
                       help="local worker processes: a Dask LocalCluster when Dask is installed, "
                            "else a process pool (default: the number of cores)")
    where.add_argument("--synchronous", action="store_true",
                       help="no cluster: run the tasks one by one in this process")
    sw.add_argument("--retries", type=_int_at_least(0), default=2, metavar="K",
                    help="retry a failed task K times before reporting it (default 2)")
    sw.add_argument("--margins", action="store_true",
                    help="add optimal-switch margin statistics")
    sw.add_argument("--plots", metavar="DIR", help="write the sweep plots (PNG) into DIR")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_max_edges(sw)
    sw.set_defaults(func=_cmd_sweep)
    add_explore_parser(sub)        # icr_regrasp/explore: the interactive page
    return p


def _version():
    return f"icr-regrasp {__version__}"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
