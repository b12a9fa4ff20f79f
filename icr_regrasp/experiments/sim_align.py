"""The align window: for which squeeze does a sliding align neither drag the object nor lose it?

Two fingertips sliding along the object with friction carry it along unless
something holds it back; on a palm that is the palm's friction.  Statics
predicts the window: the fingers' friction forces (at most ``2 μ N`` for a
squeeze ``N``) must stay below the palm's (``μ_p m g``), so an align slides
cleanly when ``N < μ_p m g / (2 μ)`` (:func:`predicted_limit`) and drags the
object above it.  :func:`align_window` measures it in MuJoCo
(:func:`~icr_regrasp.sim.run.simulate_plan`): a square of the default size
held across two opposite sides by fingers 1 and 2, both sliding ``slide``
(a fraction of the side) along their sides, for each palm friction ``μ_p``
and squeeze.  A run is ``clean`` when it is held and the object moves less
than ``drift_mm`` during the align, ``drags`` when the object moves more
(whatever the verdict: in closed loop the fingertips follow the object they
drag, and it runs away), and ``lost`` when it is dropped without being
dragged (fewer than two loaded contacts).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..core.errors import InvalidInputError
from ..geometry.polygon import Polygon
from ..io.plan import Plan
from ..sim.config import SimConfig
from ..sim.run import simulate_plan
from ..sim.scene import GRAVITY

__all__ = ["ALIGN_FIELDS", "align_window", "square_align_plan", "predicted_limit", "window_of"]

ALIGN_FIELDS = ["mu_palm", "mu", "squeeze", "closed_loop", "predicted_limit", "drift_mm", "held",
                "outcome"]
"""Columns of an align-window row (:func:`align_window`)."""

_SQUARE = Polygon([[0, 0], [1, 0], [1, 1], [0, 1]], name="square")
_HALF_ANGLE = 20.0


def square_align_plan(slide) -> Plan:
    """The plan of the measurement: fingers 1 (right side) and 2 (left side) of the unit
    square both slide up by ``slide`` (a fraction of the side, centred on the sides' middles).

    Examples
    --------
    >>> p = square_align_plan(0.3)
    >>> p.steps[0]["path"]
    [[1.35, 3.65], [1.65, 3.35]]
    """
    slide = float(slide)
    if not (0 < slide < 0.8):
        raise InvalidInputError(f"slide must be in (0, 0.8) of the side, got {slide!r}")
    u0, w0 = 1.5 - slide / 2, 3.5 + slide / 2
    u1, w1 = u0 + slide, w0 - slide
    r = [[round(u0, 12), round(w0, 12)], [round(u1, 12), round(w1, 12)]]
    return Plan(4.0, _HALF_ANGLE, "fewest", {"1": r[0][0], "2": r[0][1]}, {"u": r[1][0], "w": r[1][1]},
                None, [{"kind": "align", "fingers": [1, 2], "path": r}])


def predicted_limit(mu_palm, mu, mass) -> float:
    """The squeeze (N) above which statics predicts an align drags the object:
    ``μ_p m g / (2 μ)``.

    Examples
    --------
    >>> round(predicted_limit(0.5, math.tan(math.radians(20)), 0.1), 4)
    0.6738
    """
    return float(mu_palm) * float(mass) * GRAVITY / (2.0 * float(mu))


def align_window(mu_palms, squeezes, *, slide=0.3, drift_mm=1.0, config=None) -> list:
    """Measure the align window: one run per (palm friction, squeeze).

    Parameters
    ----------
    mu_palms : sequence of float
        Palm frictions ``μ_p`` (≥ 0).
    squeezes : sequence of float
        Squeezes ``N`` (N, > 0, below the actuators' force limit).
    slide : float
        The align's length over the square's side.
    drift_mm : float
        Largest object motion (mm) during the align of a ``clean`` run.
    config : SimConfig, optional
        The set-up (its ``mu_palm`` is replaced by each ``μ_p``; disturbance
        probes are switched off).  The fingertip friction is ``tan 20°``
        unless ``config.mu`` says otherwise.

    Returns
    -------
    list of dict
        Rows with the columns :data:`ALIGN_FIELDS`, by ``μ_p`` then squeeze.

    Examples
    --------
    >>> rows = align_window([0.5], [0.2])
    >>> rows[0]["outcome"], rows[0]["squeeze"] < rows[0]["predicted_limit"]
    ('clean', True)
    """
    cfg = replace(config or SimConfig(), disturb=False)
    mus = [float(m) for m in mu_palms]
    sqs = [float(n) for n in squeezes]
    if not mus or not all(math.isfinite(m) and m >= 0 for m in mus):
        raise InvalidInputError(f"mu_palms must be finite numbers >= 0, got {mu_palms!r}")
    if not sqs or not all(math.isfinite(n) and n > 0 for n in sqs):
        raise InvalidInputError(f"squeezes must be finite positive numbers, got {squeezes!r}")
    plan = square_align_plan(slide)
    rows = []
    for mp in mus:
        c = replace(cfg, mu_palm=mp)
        for n in sqs:
            r = simulate_plan(_SQUARE, plan, support="palm", squeeze=n, config=c)
            mu, mass = r.options["mu"], r.options["mass"]
            drift = float(r.steps[1]["moved_mm"]) if len(r.steps) > 1 else math.nan
            outcome = ("drags" if not drift < drift_mm else "clean" if r.held else "lost")
            rows.append({"mu_palm": mp, "mu": mu, "squeeze": n, "closed_loop": int(c.closed_loop),
                         "predicted_limit": predicted_limit(mp, mu, mass), "drift_mm": drift,
                         "held": int(r.held), "outcome": outcome})
    return rows


def window_of(rows, mu_palm) -> tuple:
    """``(lowest, highest)`` clean squeeze measured at ``mu_palm`` (NaN, NaN when none).

    Examples
    --------
    >>> window_of([{"mu_palm": 0.5, "squeeze": 0.2, "outcome": "clean"},
    ...            {"mu_palm": 0.5, "squeeze": 0.4, "outcome": "clean"},
    ...            {"mu_palm": 0.5, "squeeze": 0.8, "outcome": "drags"}], 0.5)
    (0.2, 0.4)
    """
    ok = [r["squeeze"] for r in rows if r["mu_palm"] == mu_palm and r["outcome"] == "clean"]
    return (float(np.min(ok)), float(np.max(ok))) if ok else (math.nan, math.nan)
