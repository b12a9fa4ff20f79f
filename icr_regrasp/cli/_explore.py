"""``explore``: the interactive page (options in :func:`icr_regrasp.explore.add_parser`)."""

from __future__ import annotations

from ..explore.command import run

__all__ = ["cmd_explore"]


def cmd_explore(args):
    return run(args)
