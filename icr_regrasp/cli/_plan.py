"""``plan``: a regrasp plan from a start grasp to a goal grasp (printed, written, drawn)."""

from __future__ import annotations

import os

from ..core.errors import InvalidInputError, NoRegraspSequence
from ..geometry.polygon import grasp_at_points
from ..planning import example_query, node_grasps, plan_regrasp
from ..viz import plot_grasp_space, plot_storyboard
from . import EXIT_OK
from ._build import build_graph
from ._common import check_figure_path, margin_kwargs, need_matplotlib, save_figure

__all__ = ["cmd_plan"]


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
        if "fingers" in g:          # a hand's node names its two fingers
            f, h = g["fingers"]
            print(f"{what}: node {v}, fingers {f}:{g['u']!r},{h}:{g['w']!r} "
                  f"(ICR size {g['size']:.3g})")
            return {int(f): g["u"], int(h): g["w"]}
        print(f"{what}: node {v}, grasp at arc lengths {g['u']:.6g} and {g['w']:.6g} "
              f"(ICR size {g['size']:.3g})")
        return (g["u"], g["w"])
    return spec


def _shown(grasp):
    """A grasp as ``--start``/``--goal`` take it: ``U,W`` or ``F:U,G:W``."""
    if isinstance(grasp, dict):      # a hand's example: the digits to paste it back exactly
        return ",".join(f"{f}:{float(x)!r}" for f, x in sorted(grasp.items()))
    return f"{grasp[0]:.6g},{grasp[1]:.6g}"     # free examples are comfortable at 6 digits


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
        print(f"example: start {_shown(start)}  goal {_shown(goal)}")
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


def cmd_plan(args):
    if getattr(args, "plot", None):
        need_matplotlib()
        check_figure_path(args.plot)
    sg = build_graph(args)
    start, goal = _plan_ends(args, sg)
    if getattr(args, "hand", None) is None:   # named fingers need a hand, except 1 and 2
        for what, x in (("--start", start), ("--goal", goal)):
            if isinstance(x, dict) and (what == "--goal" or set(x) != {1, 2}):
                raise InvalidInputError(f"{what} names fingers {sorted(x)}: without --hand the "
                                        "start is fingers 1 and 2 (U,W) and the goal is U,W")
        start = tuple(start.values()) if isinstance(start, dict) else start
    extra = {}
    if args.objective == "robust":
        extra = dict(margin_kwargs(args), margins=args.margins, aligns=args.aligns)
    plan = plan_regrasp(sg, start, goal, objective=args.objective, **extra)
    wrote = []   # files first: a closed stdout never loses them
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            fh.write(plan.to_json())
        wrote.append(args.json)
    if getattr(args, "plot", None):
        if plan.hand is not None:       # the storyboard draws the plan's hand
            wrote.append(save_figure(plot_storyboard(sg.polygon, plan), args.plot, say=False))
        else:
            story = save_figure(plot_storyboard(sg.polygon, plan), args.plot, say=False)
            root, ext = os.path.splitext(story)
            wrote.append(story)
            wrote.append(save_figure(plot_grasp_space(sg, plan=plan), f"{root}-grasp-space{ext}",
                                      say=False))
    print(plan.describe(sg.polygon))
    if plan.stats.get("epsilon_switches"):
        st = plan.stats
        line = f"smallest switch ε (L1): {min(st['epsilon_switches']):.4g}"
        if st.get("epsilon_upper_bound") is not None:
            line += (f"; no plan's exceeds {st['epsilon_upper_bound']:.4g} (gap "
                     f"{st['epsilon_gap']:.2g}, {st['epsilon_method']})")
        print(line)
    for path in wrote:
        print(f"wrote {path}")
    return EXIT_OK
