"""``check``: a plan checked independently of the planner."""

from __future__ import annotations

from ..check.checker import check_plan
from ..core.errors import InvalidInputError
from ..io.plan import read_plan
from . import EXIT_OK, EXIT_PROBLEMS
from ._common import hand_of, load, read_plan_text

__all__ = ["cmd_check"]


def cmd_check(args):
    poly = load(args)
    plan = read_plan(read_plan_text(args.plan))
    deg = plan.half_angle_deg
    if args.half_angle is not None and not poly.tolerance.same_value(args.half_angle, deg):
        raise InvalidInputError(
            f"--half-angle {args.half_angle:g} does not match the plan's half-angle {deg:g} deg; "
            "leave --half-angle out to check the plan at its own angle")
    report = check_plan(poly, deg, plan, hand=hand_of(args, poly),
                        finger_links=getattr(args, "finger_links", True))
    print(report)
    return EXIT_OK if report.ok else EXIT_PROBLEMS
