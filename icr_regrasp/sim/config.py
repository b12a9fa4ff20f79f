"""The physical set-up of a simulated regrasp, in one frozen record.

:class:`SimConfig` groups what stays the same across the runs of a study —
the object's size and material, the fingertips, the friction coefficients, the
controller's speed and stand-off, the integrator's step and the verdict's
thresholds — so that :func:`~icr_regrasp.sim.run.simulate_plan` and
:func:`~icr_regrasp.sim.scene.build_scene` keep only the few options that vary
from run to run (the hand, the support, the squeeze, the placement noise and
its seed).  Change one field with :func:`dataclasses.replace`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..core.errors import InvalidInputError

__all__ = ["SimConfig", "Thresholds", "check_positive"]


@dataclass(frozen=True)
class Thresholds:
    """The documented thresholds of the verdict (:mod:`~icr_regrasp.sim.metrics`).

    Attributes
    ----------
    lost : float
        Longest uninterrupted time (s) with fewer than two load-carrying contacts.
    moved : float
        Largest displacement from the pose after the start grasp, over the size.
    turned : float
        Largest rotation from that pose (degrees).
    load : float
        A contact carries load when its normal force exceeds ``load`` × squeeze.
    """

    lost: float = 0.1
    moved: float = 0.25
    turned: float = 45.0
    load: float = 0.1


@dataclass(frozen=True)
class SimConfig:
    """The physical set-up and the controller of a simulated run (SI units).

    Attributes
    ----------
    mu : float or None
        Fingertip–object friction; None: ``tan`` of the plan's half-angle
        (:func:`~icr_regrasp.sim.run.simulate_plan`).  ``mu_ratio`` scales it.
    mu_ratio : float
        ``μ_sim / μ_plan``: the simulated fingertip friction over ``mu`` (a
        friction mismatch; default 1).
    mu_palm : float
        Object–palm friction (``palm`` support only; 0 allowed).
    size : float
        The polygon's diameter in metres (default 0.1).
    thickness, density : float
        Prism height (m, default 0.02) and density (kg/m³, default 500): a
        0.1 m square weighs 0.1 kg.
    radius : float
        Fingertip radius (m, default 0.004).
    finger_mass : float
        Mass of each fingertip body (kg); gravity on it is compensated.
    timestep : float
        Simulation step (s).
    force_limit : float
        Largest actuator force per fingertip (N).
    gravity_dir : (float, float)
        ``vertical`` support only: the direction of gravity in the object's plane.
    contact_time : float
        Time constant of the contacts' soft constraint (s, MuJoCo's ``solref``):
        smaller is stiffer.
    speed : float
        Align speed of the faster finger (m/s).
    standoff : float
        Approach and retract distance (m).
    closed_loop : bool
        Targets from the measured object pose (True) or fixed in the world (False).
    disturb : bool
        Probe the two-finger grasp after each switch with disturbance pulses.
    thresholds : Thresholds
        The verdict's thresholds (:class:`~icr_regrasp.sim.metrics.Thresholds`).

    Examples
    --------
    >>> import dataclasses
    >>> cfg = dataclasses.replace(SimConfig(), mu_palm=0.3)
    >>> cfg.mu_palm, cfg.size, cfg.closed_loop
    (0.3, 0.1, True)
    >>> SimConfig(radius=-1.0)
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: radius must be a finite positive number, got -1.0
    """

    mu: float | None = None
    mu_ratio: float = 1.0
    mu_palm: float = 0.5
    size: float = 0.1
    thickness: float = 0.02
    density: float = 500.0
    radius: float = 0.004
    finger_mass: float = 0.02
    timestep: float = 0.001
    force_limit: float = 20.0
    gravity_dir: tuple = (0.0, -1.0)
    contact_time: float = 0.01
    speed: float = 0.02
    standoff: float = 0.005
    closed_loop: bool = True
    disturb: bool = True
    thresholds: Thresholds = field(default_factory=Thresholds)

    def __post_init__(self):
        for name in ("mu_ratio", "size", "thickness", "density", "radius", "finger_mass",
                     "timestep", "force_limit", "contact_time", "speed", "standoff"):
            check_positive(name, getattr(self, name))
        check_positive("mu_palm", self.mu_palm, zero=True)
        if self.mu is not None:
            check_positive("mu", self.mu)
        g = np.asarray(self.gravity_dir, float)
        if g.shape != (2,) or not np.all(np.isfinite(g)) or np.hypot(*g) == 0:
            raise InvalidInputError(
                f"gravity_dir must be a non-zero (x, y) direction, got {self.gravity_dir!r}")
        object.__setattr__(self, "gravity_dir", tuple(float(x) for x in g))

    def to_dict(self) -> dict:
        """The fields as plain numbers (thresholds as a dict).

        Examples
        --------
        >>> SimConfig().to_dict()["thresholds"]["lost"]
        0.1
        """
        out = asdict(self)
        out["gravity_dir"] = list(self.gravity_dir)
        return out


def check_positive(name, value, *, zero=False):
    """Refuse a value that is not a finite positive number (or ``>= 0`` with ``zero``).

    Examples
    --------
    >>> check_positive("speed", 0.0)
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: speed must be a finite positive number, got 0.0
    """
    try:
        ok = math.isfinite(value) and (value >= 0 if zero else value > 0)
    except TypeError:
        ok = False
    if not ok:
        what = "a finite number >= 0" if zero else "a finite positive number"
        raise InvalidInputError(f"{name} must be {what}, got {value!r}")
