"""Pictures: grasps, grasp space, projections, the switching graph, plans.

Every function returns a :class:`matplotlib.figure.Figure`; those that draw
one panel also accept ``ax=`` to draw into an existing axes.  Figures are built
without :mod:`matplotlib.pyplot` (no global figure registry, no GUI backend), so
they work headless; save them with ``fig.savefig("file.png")``, or call
:func:`use_pyplot` first to get pyplot-managed figures (``plt.show()``).  matplotlib
is imported inside the functions so that ``import icr_regrasp`` stays cheap.

Artists carry a ``gid`` naming what they show (``"object"``, ``"cone"``,
``"line of action"``, ``"pieces"``, ``"cells"``, ``"seams"``, ``"grasp"``,
``"squares"``, ``"voronoi"``, ``"finger 1"``, ``"node label"``, ``"plan align"``,
``"plan switch"``, ``"release"``, ``"place"``, ``"contact region"`` …), which is
what the tests read.

Examples
--------
>>> import icr_regrasp as ir
>>> from icr_regrasp.viz import plot_grasp_space
>>> sg = ir.switching_graph("builtin:rectangle", 10)
>>> fig = plot_grasp_space(sg, grasp=(1.0, 4.0))
>>> [c.get_gid() for c in fig.axes[0].collections][:1]
['pieces']
"""

from ._base import FINGER_COLORS, LINE_OF_ACTION, use_pyplot
from .figures import (
           node_colouring,
           plot_grasp,
           plot_grasp_space,
           plot_grasps,
           plot_projections,
           plot_switching_graph,
)
from .hand import draw_hand, plot_hand, plot_pair_space
from .plans import plan_frames
from .storyboard import animate_plan, plot_storyboard

__all__ = ["FINGER_COLORS", "LINE_OF_ACTION", "use_pyplot", "plot_grasp", "plot_grasps",
           "plot_grasp_space", "node_colouring", "plot_projections", "plot_switching_graph",
           "plot_storyboard", "animate_plan", "plan_frames", "draw_hand", "plot_hand",
           "plot_pair_space"]
