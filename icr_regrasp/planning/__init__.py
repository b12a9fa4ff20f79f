"""Regrasp planning over the switching graph, free or with a hand.

* :mod:`.query` — :func:`plan_regrasp` (free fingers, and the entry point for every graph);
* :mod:`.labelled` — plans on a hand's labelled graph (reach and separation);
* :mod:`.examples` — :func:`example_query` and :func:`node_grasps`;
* :mod:`.routes` — piece centres, portal gates, switch points, the point graph;
* :mod:`.tighten` — fewest-switch plans tightened: align paths pulled tight, switches moved;
* :mod:`.robust` — the widest path with lazy exact switch margins.
"""

from .examples import example_query, node_grasps
from .query import ALIGNS, MARGINS, plan_regrasp

__all__ = ["plan_regrasp", "example_query", "node_grasps", "MARGINS", "ALIGNS"]
