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

from importlib import import_module

# public name -> the module of this package that defines it (loaded on first use, PEP 562,
# so that a command printing a table never loads the plotting modules)
_EXPORTS = {
    "_base": ["FINGER_COLORS", "LINE_OF_ACTION", "use_pyplot"],
    "grasps": ["plot_grasp", "plot_grasps"],
    "figures": ["plot_grasp_space", "node_colouring", "plot_projections", "plot_switching_graph"],
    "storyboard": ["plot_storyboard", "animate_plan"],
    "plans": ["plan_frames"],
    "hand": ["draw_hand", "plot_hand", "plot_pair_space"],
    "quality": ["plot_epsilon_field", "icr_epsilon_grids"],
}
_WHERE = {name: mod for mod, names in _EXPORTS.items() for name in names}

__all__ = [name for names in _EXPORTS.values() for name in names]


def __getattr__(name):
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + __all__)
