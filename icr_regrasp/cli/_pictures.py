"""``hand`` (a hand's reachable arcs, drawn on request) and ``animate`` (a plan's animation)."""

from __future__ import annotations

from ..hand.model import Hand
from ..io.plan import read_plan
from ..viz import animate_plan, plot_hand
from ..viz.report import format_hand
from . import EXIT_OK
from ._common import hand_of, load, need_matplotlib, read_plan_text, save_figure

__all__ = ["cmd_hand", "cmd_animate"]


def cmd_hand(args):
    poly = load(args)
    hand = Hand.from_file(args.hand_file, poly)
    print(format_hand(hand, title=f"{poly.name}: hand ({hand.kind}) from {args.hand_file}, "
                                  f"perimeter {poly.perimeter:.6g}, minimum separation "
                                  f"{hand.min_separation:.6g}"))
    if args.plot:
        need_matplotlib()
        save_figure(plot_hand(poly, hand), args.plot)
    return EXIT_OK


def cmd_animate(args):
    need_matplotlib()
    poly = load(args)
    plan = read_plan(read_plan_text(args.plan))
    deg = args.half_angle if args.half_angle is not None else plan.half_angle_deg
    hand = hand_of(args, poly)
    # with a hand (--hand, or the plan's) the hand is drawn in every frame
    animate_plan(poly, plan, args.out, hand=hand, fps=args.fps, half_angle_deg=deg,
                 dpi=args.dpi, size=args.size)
    print(f"wrote {args.out} ({len(plan.steps)} steps)")
    return EXIT_OK
