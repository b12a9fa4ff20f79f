"""Plans executed in a physics engine (MuJoCo): scene, trajectory, run, measurements.

``mujoco`` is imported only when a model is compiled, so importing this package
is cheap.  The entry point is :func:`~icr_regrasp.sim.run.simulate_plan`;
``docs/simulation.md`` describes what is simulated and how it is judged.
"""

from .config import SimConfig, Thresholds
from .metrics import SimResult
from .run import default_squeeze, simulate_plan
from .scene import Scene, build_scene, convex_parts
from .trajectory import Trajectory, contact_targets, plan_trajectory

__all__ = ["simulate_plan", "SimConfig", "SimResult", "Thresholds", "default_squeeze", "Scene", "build_scene",
           "convex_parts", "Trajectory", "plan_trajectory", "contact_targets"]
