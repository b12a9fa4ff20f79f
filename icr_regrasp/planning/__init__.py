"""Regrasp planning over the switching graph.

* :mod:`.query` — :func:`plan_regrasp` and :func:`example_query`;
* :mod:`.routes` — piece centres, portal gates, switch points, the point graph;
* :mod:`.tighten` — fewest-switch plans tightened: align paths pulled tight, switches moved;
* :mod:`.robust` — the widest path with lazy exact switch margins.
"""

from .query import ALIGNS, MARGINS, example_query, node_grasps, plan_regrasp

__all__ = ["plan_regrasp", "example_query", "node_grasps", "MARGINS", "ALIGNS"]
