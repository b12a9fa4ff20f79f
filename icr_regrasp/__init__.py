"""icr_regrasp — regrasp planning on planar polygons with switching graphs.

The data flows one way: polygon → grasp pieces → nodes → switching graph →
margins → plans → output.  Names are resolved lazily (PEP 562) so that
``import icr_regrasp`` and ``icr-regrasp --help`` stay fast; heavy modules
(cvxpy, matplotlib, dask) are imported only by the functions that use them.
"""

from importlib import import_module

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS = {
    "core.errors": ["IcrRegraspError", "InvalidInputError", "InvalidPolygonError", "NoRegraspSequence",
               "NotForceClosure", "PlanFormatError", "PlanCheckError", "ShapeFileError",
               "ShapeMismatchError", "SolverError", "TooLargeError", "OutputLockedError", "InternalError",
               "CacheWarning", "Cancelled"],
    "core.tolerance": ["Tolerance", "DEFAULT_TOLERANCE"],
    "geometry.polygon": ["Polygon", "GraspPoints", "grasp_at_points"],
    "geometry.arcs": ["circular_distance"],
    "hand.model": ["Hand"],
    "hand.kinematics": ["PlanarKinematics"],
    "grasp.pieces": ["GraspSet", "Piece", "grasp_set"],
    "grasp.closure": ["half_angle", "is_force_closure"],
    "grasp.quality": ["epsilon_quality", "epsilon_field"],
    "grasp.nodes": ["NodeSet", "connected_nodes"],
    "graph.free": ["SwitchingGraph"],
    "graph.labelled": ["HandSwitchingGraph"],
    "graph.build": ["switching_graph"],
    "viz": ["plot_grasp", "plot_grasps", "plot_grasp_space", "plot_projections",
             "plot_switching_graph", "plot_storyboard", "animate_plan", "plot_epsilon_field"],
    "grasp.icr": ["icr_size", "node_boundary", "linf_distance_to_segments"],
    "margins": ["SwitchResult", "optimal_switch", "switch_margins", "voronoi_switch"],
    "medial.diagram": ["VoronoiDiagram"],
    "medial.voronoi": ["linf_voronoi"],
    "medial.clearance": ["max_clearance_path", "path_clearance"],
    "io.plan": ["Plan"],
    "planning": ["plan_regrasp", "example_query", "node_grasps"],
    "check.checker": ["CheckReport", "check_plan"],
    "experiments.sweep": ["sweep"],
    "experiments.sim_study": ["sim_sweep", "SimStudy"],
    "sim": ["simulate_plan", "SimConfig", "SimResult"],
    "experiments.results": ["read_results"],
    "io.shapefiles": ["load_shape", "load_folder"],
    "io.svg": ["read_svg"],
    "io.images": ["from_image"],
}
_WHERE = {name: mod for mod, names in _EXPORTS.items() for name in names}

__all__ = sorted(_WHERE)


def __getattr__(name):
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module 'icr_regrasp' has no attribute {name!r}")
    value = getattr(import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + __all__)
