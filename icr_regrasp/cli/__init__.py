"""The ``icr-regrasp`` command line: parse, make one library call, report.

This module holds :func:`main`, the parser and the error handling, and
imports only light modules (no numpy), so ``icr-regrasp --help`` answers at
once.  Every sub-command is a function ``cmd_NAME(args)`` in a submodule
(``_graph``, ``_tables``, ``_nodes``, ``_plan``, ``_check``, ``_margins``,
``_pictures``, ``_demo``, ``_sweep``, ``_bench``, ``_explore``; shared helpers
in ``_common`` and ``_build``), registered in :func:`_parser` by module and
function name and imported only when it runs, so each command imports what it
uses.  The work is done by the library, the tables are printed by
:mod:`icr_regrasp.viz.report`.  Errors from the package become a one-line message
on stderr and exit code 2 (bad input) or 3 (no regrasp sequence), never a
traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import importlib
import os
import re
import sys
import threading
import warnings

from .. import __version__
from ..core.cliargs import (
    contact_points,
    grasp_pair,
    grasp_spec,
    half_angle,
    jobs,
    scheduler_address,
)
from ..core.cliargs import int_at_least as _int_at_least
from ..core.cliargs import number as _float
from ..core.errors import CacheWarning, IcrRegraspError, NoRegraspSequence, NotForceClosure
from ..core.options import (
    ALIGNS,
    DEFAULT_SOLVER,
    MARGINS,
    MAX_EDGES,
    MAX_WORK,
    METHODS,
    OBJECTIVES,
)
from ..explore import add_parser as add_explore_parser

__all__ = ["main", "run"]

EXIT_OK, EXIT_BAD_INPUT, EXIT_NO_SEQUENCE = 0, 2, 3
EXIT_PROBLEMS = 1          # ``check``: the plan has problems
TABLE_ANGLES = (10.0, 15.0, 20.0)
_SHAPE_HELP = "shape file (JSON, CSV, WKT, SVG) or builtin:NAME"


DEBUG_ENV = "ICR_REGRASP_DEBUG"   # set to 1: unexpected exceptions propagate (tracebacks)


def run(argv=None):
    """The ``icr-regrasp`` program: :func:`main`, then exit with its code.

    When the command leaves no other thread and no child process behind, the
    interpreter's teardown is skipped (the streams are flushed and the process
    ends at once): freeing every graph, diagram and array a large command built
    takes about a tenth of a second, which a user waits for for nothing.
    """
    code = main(argv)
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):   # a closed pipe or stream: nothing more to say
            stream.flush()
    mp = sys.modules.get("multiprocessing")
    if threading.active_count() == 1 and (mp is None or not mp.active_children()):
        if "logging" in sys.modules:
            sys.modules["logging"].shutdown()
        os._exit(code)
    sys.exit(code)


def main(argv=None) -> int:
    """Run the command line; returns the exit code.

    Files are written before anything is printed; a closed stdout (``| head``)
    ends the command quietly.  Every error is one line on stderr: exit 2 for
    bad input (also for a numerical overflow, which would make the answer
    wrong), 3 for no regrasp sequence, 130 when interrupted.
    """
    parser = _parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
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
        return _run_command(args)
    except NoRegraspSequence as err:
        _fail(f"no regrasp sequence: {_one_line(err)}")
        return EXIT_NO_SEQUENCE
    except IcrRegraspError as err:
        hint = _default_hint(args) if isinstance(err, NotForceClosure) else ""
        _fail(f"error: {_one_line(err)}{hint}")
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


def _run_command(args):
    """Run the sub-command; a numerical warning (RuntimeWarning) makes it a failure.

    A cache warning (:class:`~icr_regrasp.core.errors.CacheWarning`) is one line on
    stderr and the command succeeds.
    """
    command = _command_of(args)    # its module is imported here, outside the warnings record
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        code = int(command(args) or EXIT_OK)
    numeric = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    for w in caught:
        if issubclass(w.category, CacheWarning):
            _fail(f"warning: {_one_line(w.message)}")
        elif w not in numeric:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    if numeric:
        _fail(f"error: numerical problem ({numeric[0].message}); the numbers of the input "
              "are out of range for a reliable answer")
        return EXIT_BAD_INPUT
    return code


def _command_of(args):
    """The function of the sub-command: ``cmd_NAME`` of its submodule, imported now."""
    module, name = args.command
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)


def _register(p, module, name):
    """Run sub-command ``p`` by ``icr_regrasp.cli.MODULE.NAME(args)`` (loaded when it runs)."""
    p.set_defaults(command=(module, name))


def _fail(message):
    with contextlib.suppress(OSError, ValueError):   # stderr closed too
        print(f"icr-regrasp: {message}", file=sys.stderr)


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


class DefaultAngle(float):
    """A ``--half-angle`` the user did not give: the option's default (messages say so)."""


def _default_hint(args):
    """`` (the default …)`` when the command ran at the default half-angle, else ``""``."""
    deg = getattr(args, "half_angle", None)
    if not isinstance(deg, DefaultAngle):
        return ""
    return (f" (--half-angle {deg:g} is the default: give --half-angle DEG for another angle, "
            "e.g. --half-angle 20 as in the README's examples)")






def _add_hand(p):
    p.add_argument("--hand", metavar="HAND.json",
                   help="plan for this hand (icr-regrasp-hand/1): finger reach, separation")


def _add_max_edges(p):
    p.add_argument("--max-edges", type=_int_at_least(3), default=MAX_EDGES, metavar="N",
                   help=f"refuse polygons with more than N edges (default {MAX_EDGES})")
    p.add_argument("--max-work", type=_int_at_least(1), default=MAX_WORK, metavar="PAIRS",
                   help="refuse builds that would examine more than PAIRS candidate edge pairs "
                        f"(estimated before building; default {MAX_WORK})")




def _add_shape(p):
    p.add_argument("shape", help=_SHAPE_HELP)
    p.add_argument("--half-angle", type=half_angle, default=DefaultAngle(15.0), metavar="DEG",
                   help="friction-cone half-angle in degrees (default 15)")
    _add_max_edges(p)





def _add_margin_options(p, *, plan=False):
    """--method, --solver, --cache, --jobs and --no-progress (margins and robust plans)."""
    what = "robust plans: " if plan else ""
    p.add_argument("--method", choices=list(METHODS), default="lp",
                   help=f"{what}exact method: block LPs (default) or the L-infinity Voronoi search")
    p.add_argument("--solver", default=None, metavar="NAME",
                   help=f"cvxpy LP solver for --method lp, or LINPROG (default {DEFAULT_SOLVER})")
    p.add_argument("--cache", metavar="DIR",
                   help="keep the margins in DIR and reuse them in later runs")
    p.add_argument("--jobs", type=jobs, default="auto", metavar="N",
                   help="processes for the margins: a number, or auto (the default: every "
                        "core for the Voronoi method's node diagrams, one process for the "
                        "LPs); the results do not depend on it")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar on stderr (there is none when stderr is not a terminal)")


def _parser():
    p = _Parser(prog="icr-regrasp",
                description="Regrasp planning for a three-fingered hand on planar polygons.")
    p.add_argument("--version", action="version", version=_version())
    sub = p.add_subparsers(parser_class=_Parser, metavar="COMMAND")
    for add in (_add_graph_command, _add_tables_command, _add_demo_command, _add_plan_command,
                _add_nodes_command, _add_check_command, _add_hand_command, _add_animate_command,
                _add_margins_command, _add_bench_command, _add_sweep_command, _add_simulate):
        add(sub)           # in this order in the help
    _register(add_explore_parser(sub), "_explore", "cmd_explore")   # the interactive page
    return p


def _add_graph_command(sub):
    """The ``graph`` sub-command."""
    g = sub.add_parser("graph", help="build the switching graph; print a Table I row")
    _add_shape(g)
    g.add_argument("--json", metavar="FILE", help="write the graph as JSON")
    g.add_argument("--no-timings", action="store_true",
                   help="leave the build times out of --json (byte-identical between runs)")
    g.add_argument("--graphml", metavar="FILE", help="write the graph as GraphML")
    _add_hand(g)
    g.add_argument("--plot", metavar="FILE.png", help="draw the grasp space (pieces by node); with "
                   "--hand one picture per finger pair, FILE-12.png ...")
    _register(g, "_graph", "cmd_graph")


def _add_tables_command(sub):
    """The ``tables`` sub-command."""
    t = sub.add_parser("tables", help="Tables I-III (10, 15, 20 degrees) for the benchmark shapes")
    t.add_argument("--shapes", nargs="*", metavar="SHAPE",
                   help="shape files (JSON, CSV, WKT, SVG) or builtin:NAME (default: the built-in "
                        "benchmark shapes)")
    t.add_argument("--half-angles", nargs="+", type=half_angle, default=list(TABLE_ANGLES),
                   metavar="DEG", help="one table per half-angle, numbered I, II, III … in this "
                                       "order (default 10 15 20)")
    _add_max_edges(t)
    _register(t, "_tables", "cmd_tables")


def _add_demo_command(sub):
    """The ``demo`` sub-command."""
    d = sub.add_parser("demo", help="run the main job on a built-in shape")
    d.add_argument("--shape", default="builtin:star-128", metavar="SHAPE",
                   help=_SHAPE_HELP + " (default builtin:star-128)")
    d.add_argument("--half-angle", type=half_angle, default=DefaultAngle(20.0), metavar="DEG",
                   help="friction-cone half-angle in degrees (default 20)")
    d.add_argument("--out-dir", default=".", metavar="DIR",
                   help="where to write the storyboard picture (default: here)")
    _add_hand(d)
    _register(d, "_demo", "cmd_demo")


def _add_plan_command(sub):
    """The ``plan`` sub-command."""
    pl = sub.add_parser("plan", help="plan a regrasp from a start grasp to a goal grasp")
    _add_shape(pl)
    pl.add_argument("--start", type=grasp_spec, metavar="U,W",
                    help="start grasp: finger 1 at arc length U, finger 2 at W (finger 3 free); "
                         "or node:N for node N's representative grasp (see the nodes command); "
                         "with --hand also F:U,G:W (fingers F and G)")
    pl.add_argument("--goal", type=grasp_spec, metavar="U,W",
                    help="goal grasp, U,W or node:N (reached with either finger on either "
                         "position); with --hand also F:U,G:W")
    pl.add_argument("--start-xy", type=contact_points, metavar="X1,Y1,X2,Y2",
                    help="start grasp by contact points: fingers 1 and 2 at the boundary points "
                         "nearest to (X1, Y1) and (X2, Y2)")
    pl.add_argument("--goal-xy", type=contact_points, metavar="X1,Y1,X2,Y2",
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
    _register(pl, "_plan", "cmd_plan")


def _add_nodes_command(sub):
    """The ``nodes`` sub-command."""
    nd = sub.add_parser("nodes", help="list the nodes with a representative grasp each (with "
                                      "--hand: each node's fingers and a grasp as --start takes it)")
    _add_shape(nd)
    _add_hand(nd)
    nd.add_argument("--csv", metavar="FILE", help="write the table as CSV")
    _register(nd, "_nodes", "cmd_nodes")


def _add_check_command(sub):
    """The ``check`` sub-command."""
    ck = sub.add_parser("check", help="check a plan independently (exit 0 ok, 1 problems)")
    ck.add_argument("plan", help="plan JSON file (icr-regrasp-plan/1 or /2)")
    _add_shape(ck)
    ck.set_defaults(half_angle=None)   # the plan's own angle unless --half-angle is given
    ck.add_argument("--hand", metavar="HAND.json",
                    help="also check reach and separation for this hand (default: the plan's own)")
    ck.add_argument("--no-finger-links", dest="finger_links", action="store_false",
                    help="with a planar hand, skip the test that fingers in contact at once have "
                         "links that do not cross (tested by default)")
    _register(ck, "_check", "cmd_check")


def _add_hand_command(sub):
    """The ``hand`` sub-command."""
    hd = sub.add_parser("hand", help="each finger's reachable arcs for a hand file")
    hd.add_argument("shape", help=_SHAPE_HELP)
    hd.add_argument("hand_file", metavar="HAND.json", help="hand file (icr-regrasp-hand/1)")
    hd.add_argument("--plot", metavar="FILE.png", help="draw the object with the reachable arcs")
    _register(hd, "_pictures", "cmd_hand")


def _add_animate_command(sub):
    """The ``animate`` sub-command."""
    an = sub.add_parser("animate", help="animate a plan (GIF, or MP4 with ffmpeg)")
    an.add_argument("plan", help="plan JSON file (icr-regrasp-plan/1)")
    an.add_argument("shape", help=_SHAPE_HELP)
    an.add_argument("--half-angle", type=half_angle, default=None, metavar="DEG",
                    help="friction-cone half-angle (default: the plan's)")
    an.add_argument("--out", required=True, metavar="FILE.gif", help="output .gif or .mp4")
    an.add_argument("--fps", type=_int_at_least(1), default=20, metavar="N",
                    help="frames per second (default 20)")
    an.add_argument("--dpi", type=_int_at_least(10), default=100,
                    help="dots per inch (default 100)")
    an.add_argument("--size", type=grasp_pair, default=None, metavar="W,H",
                    help="frame size in inches (default: 4.5 wide, the height fitted to the "
                         "shape; pixels = inches x dpi)")
    _add_max_edges(an)
    an.add_argument("--hand", metavar="HAND.json",
                    help="draw this hand in every frame (default: the plan's own, if any)")
    _register(an, "_pictures", "cmd_animate")


def _add_margins_command(sub):
    """The ``margins`` sub-command."""
    mg = sub.add_parser("margins", help="optimal switch margins t* of every switching edge")
    _add_shape(mg)
    _add_margin_options(mg)
    mg.add_argument("--csv", metavar="FILE", help="write one row per edge and axis as CSV")
    _add_hand(mg)
    _register(mg, "_margins", "cmd_margins")


def _add_bench_command(sub):
    """The ``bench`` sub-command."""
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
    _register(b, "_bench", "cmd_bench")


def _add_sweep_command(sub):
    """The ``sweep`` sub-command."""
    sw = sub.add_parser("sweep", help="Table I-III rows over many shapes and half-angles, in parallel")
    sw.add_argument("--shapes", nargs="+", required=True, metavar="SPEC",
                    help="folders, shape files (JSON, CSV, WKT, SVG), builtin:NAME or "
                         "builtin:FAMILY (regular, star, gear, blob, ellipse at --sizes)")
    sw.add_argument("--half-angles", nargs="+", type=half_angle, default=list(TABLE_ANGLES),
                    metavar="DEG", help="half-angles in degrees (default 10 15 20)")
    sw.add_argument("--sizes", nargs="+", type=_int_at_least(3), default=None, metavar="N",
                    help="n for each builtin:FAMILY (default 32 64 128 256)")
    sw.add_argument("--out", metavar="FILE.csv", help="write rows here as they finish")
    sw.add_argument("--resume", action="store_true",
                    help="keep the ok rows already in --out and run only the rest")
    where = sw.add_mutually_exclusive_group()
    where.add_argument("--scheduler", type=scheduler_address, metavar="tcp://HOST:PORT",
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
    sw.add_argument("--hands", nargs="+", metavar="KEY=V,...",
                    help="the hand-reach experiment: planar hands with links=L1,L2,... (each link "
                         "over the object's diameter), sep=D1,... (minimum separations over the "
                         "perimeter, default 0), gap=G (bases outside the object, over the "
                         "diameter, default 0.15), and the free hand")
    sw.add_argument("--queries", type=_int_at_least(1), metavar="N",
                    help="--hands: random start-goal queries per shape and half-angle (default 100)")
    sw.add_argument("--seed", type=_int_at_least(0), metavar="S",
                    help="--hands: the seed of the queries (default 0)")
    sw.add_argument("--no-robust", action="store_true",
                    help="--hands: no robust plans (only the fewest-switch plans)")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_max_edges(sw)
    _register(sw, "_sweep", "cmd_sweep")


def _add_simulate(sub):
    """``simulate``: a plan executed in MuJoCo (exit 0 held, 1 dropped or unreachable)."""
    sm = sub.add_parser("simulate", help="run a plan in a physics engine (MuJoCo): exit 0 held, "
                                         "1 dropped")
    sm.add_argument("plan", help="plan JSON file (icr-regrasp-plan/1 or /2)")
    sm.add_argument("shape", help=_SHAPE_HELP)
    sm.add_argument("--hand", metavar="HAND.json",
                    help="a planar hand file (Hand.planar, two-link fingers): its fingers carry the "
                         "fingertips (default: free fingertips)")
    sm.add_argument("--support", choices=["palm", "vertical"], default="palm",
                    help="the object lies on a palm (default) or hangs in a vertical plane")
    sm.add_argument("--mu", type=_float, default=None, metavar="MU",
                    help="fingertip friction (default: tan of the plan's half-angle)")
    sm.add_argument("--mu-palm", type=_float, default=0.5, metavar="MU",
                    help="palm friction (default 0.5)")
    sm.add_argument("--squeeze", type=_float, default=None, metavar="N",
                    help="normal force of each holding finger in newtons (default: vertical twice "
                         "m g / (2 mu), palm half of mu_palm m g / (2 mu))")
    sm.add_argument("--noise", type=_float, default=0.0, metavar="SIGMA",
                    help="placement noise: standard deviation of each placement over the perimeter")
    sm.add_argument("--trials", type=_int_at_least(1), default=1, metavar="K",
                    help="runs with seeds S, S+1, ... (default 1)")
    sm.add_argument("--seed", type=_int_at_least(0), default=0, metavar="S",
                    help="seed of the noise and the disturbances (default 0)")
    sm.add_argument("--open-loop", action="store_true",
                    help="targets fixed in the world (default: from the measured object pose)")
    sm.add_argument("--no-disturb", action="store_true",
                    help="no disturbance pulses after the switches")
    sm.add_argument("--video", metavar="FILE.gif", help="write a video of the run (.gif, or .mp4 "
                                                       "with ffmpeg)")
    sm.add_argument("--csv", metavar="FILE", help="write the per-step metrics as CSV")
    sm.add_argument("--trajectory", metavar="FILE.csv", help="write the fingertip trajectory "
                                                             "(.csv or .json)")
    sm.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_max_edges(sm)
    _register(sm, "_simulate", "cmd_simulate")


def _version():
    return f"icr-regrasp {__version__}"
