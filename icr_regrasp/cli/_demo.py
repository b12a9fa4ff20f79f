"""``demo``: the main job on a built-in shape (graph, plan, check, storyboard)."""

from __future__ import annotations

import importlib.util
import os

from ..check.checker import check_plan
from ..core.options import MAX_EDGES, MAX_WORK
from ..graph.build import switching_graph
from ..grasp.construction import check_work
from ..planning import example_query, plan_regrasp
from ..viz import plot_grasp_space, plot_storyboard
from ..viz.report import format_hand, format_table
from . import EXIT_OK
from ._common import hand_of, load_spec, safe_name, save_figure

__all__ = ["cmd_demo"]


def cmd_demo(args):
    shape = args.shape
    poly = load_spec(shape, max_edges=MAX_EDGES)
    check_work(poly, args.half_angle, MAX_WORK)
    print(f"icr-regrasp demo on {shape} ({poly.n} edges, perimeter {poly.perimeter:.4g})")
    hand = hand_of(args, poly)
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
    sg = switching_graph(poly, args.half_angle, hand=hand)
    print(format_table([sg.table_row()], title=f"half-angle {args.half_angle:g}°, with the hand"))
    query = example_query(sg, min_switches=2) or example_query(sg, min_switches=1)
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
    save_figure(plot_storyboard(poly, plan), path)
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


def _demo_pictures(sg, out_dir, plan=None):
    """The storyboard of the demo's regrasp ``plan`` (the grasp space when there is none)."""
    if importlib.util.find_spec("matplotlib") is None:
        print("(pictures skipped: pip install 'icr_regrasp[plot]' for the storyboard)")
        return
    if sg.num_nodes == 0:
        print("no force-closure grasp: nothing to draw")
        return
    name = safe_name(sg.polygon.name)
    if plan is not None:
        d = plan.to_dict() if hasattr(plan, "to_dict") else plan
        path = os.path.join(out_dir, f"{name}-storyboard.png")
        save_figure(plot_storyboard(sg.polygon, d), path)
        print(f"the storyboard of this regrasp ({len(d['steps'])} steps) is "
              f"{os.path.abspath(path)}")
        return
    path = os.path.join(out_dir, f"{name}-grasp-space.png")
    save_figure(plot_grasp_space(sg, grasp=example_query(sg, min_switches=0)[0]), path)
    print(f"the grasp-space picture is {os.path.abspath(path)}")
