"""The hand family of the hand-reach experiment: hand specs and the planar hands they make.

A :class:`HandSpec` names one hand relative to the object (link lengths over
its diameter, the minimum separation over its perimeter, how far outside it
the bases stand); :func:`hand_family` parses a family of them (``--hands``)
and :func:`make_hand` builds the :class:`~icr_regrasp.hand.model.Hand` of a
spec for one polygon.
"""

from __future__ import annotations

import math
import numbers
from typing import NamedTuple

import numpy as np

from ..core.errors import InvalidInputError
from ..hand.model import Hand

__all__ = ["HandSpec", "hand_family", "make_hand", "HAND_KEYS", "DEFAULT_GAP", "BASE_ANGLES_DEG"]

HAND_KEYS = ("links", "sep", "gap")
"""The keys of a hand family spec (:func:`hand_family`)."""

DEFAULT_GAP = 0.15
"""How far outside the object's circumcircle the bases stand by default, over its diameter."""

BASE_ANGLES_DEG = (-90.0, 30.0, 150.0)
"""Directions of the three bases from the object's centroid (finger 1 below, then counter-clockwise)."""


class HandSpec(NamedTuple):
    """One hand of the family: each link ``link·D`` (``None``: the free hand), ``d = separation·L``.

    Examples
    --------
    >>> HandSpec(0.4, 0.05).label, HandSpec(None).label
    ('l=0.4D d=0.05L gap=0.15D', 'free')
    """

    link: float | None
    separation: float = 0.0
    gap: float = DEFAULT_GAP

    @property
    def label(self) -> str:
        """The name of the hand in rows and tables."""
        if self.link is None:
            return "free"
        return f"l={self.link:g}D d={self.separation:g}L gap={self.gap:g}D"


def hand_family(spec) -> list:
    """The hands of the hand-reach experiment: the free hand, then every (link, separation).

    ``spec`` is a string ``"links=0.3,0.4 sep=0,0.1 gap=0.15"`` (items
    separated by spaces or ``;``), a list of such items (the command line's
    ``--hands``), a dict ``{"links": [...], "sep": [...], "gap": g}`` or a
    list of :class:`HandSpec`.  ``links`` (required) are the link lengths
    over the object's diameter ``D`` (both links of every finger alike),
    ``sep`` (default ``0``) the minimum separations over the perimeter ``L``
    (each in ``[0, 1/3)``), ``gap`` (default ``0.15``) how far outside the
    object's circumcircle about its centroid the bases stand, over ``D``.

    Raises
    ------
    InvalidInputError
        For an unknown key, a missing ``links``, or a value out of range.

    Examples
    --------
    >>> [h.label for h in hand_family("links=0.4,0.6 sep=0.1")]
    ['free', 'l=0.4D d=0.1L gap=0.15D', 'l=0.6D d=0.1L gap=0.15D']
    """
    if isinstance(spec, (list, tuple)) and spec and all(isinstance(h, HandSpec) for h in spec):
        out = list(spec)
    else:
        items = _spec_items(spec)
        links = _spec_numbers(items, "links", None, lambda x: x > 0, "> 0")
        seps = _spec_numbers(items, "sep", [0.0], lambda x: 0 <= x < 1 / 3, "in [0, 1/3)")
        gaps = _spec_numbers(items, "gap", [DEFAULT_GAP], lambda x: x > 0, "> 0")
        if len(gaps) != 1:
            raise InvalidInputError(f"hands: give one gap, got {gaps}")
        out = [HandSpec(None)] + [HandSpec(lk, s, gaps[0]) for s in seps for lk in links]
    if not any(h.link is None for h in out):
        out.insert(0, HandSpec(None))
    return list(dict.fromkeys(out))


def make_hand(polygon, spec) -> Hand:
    """The planar hand of ``spec`` for ``polygon`` (``Hand.free()`` for the free spec).

    Three two-link fingers, both links ``spec.link · D`` long (``D`` the
    object's diameter); their bases stand at the directions
    :data:`BASE_ANGLES_DEG` from the object's centroid, at the distance
    ``R + spec.gap · D`` (``R`` the largest distance of a vertex from the
    centroid); links may not enter the object; ``d = spec.separation · L``.

    Examples
    --------
    >>> from icr_regrasp.io.shapefiles import load_shape
    >>> h = make_hand(load_shape("builtin:square"), HandSpec(0.6, 0.1))
    >>> h.kind, round(h.min_separation, 6), round(h.reach_fraction(1), 3)
    ('planar', 0.4, 0.5)
    """
    spec = HandSpec(*spec)
    if spec.link is None:
        return Hand.free(perimeter=polygon.perimeter, tolerance=polygon.tolerance)
    shp = polygon.to_shapely()
    c = np.array(shp.centroid.coords[0])
    R = float(np.max(np.linalg.norm(polygon.vertices - c, axis=1)))
    D = float(polygon.diameter)
    ang = np.radians(BASE_ANGLES_DEG)
    bases = c + (R + spec.gap * D) * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    ln = spec.link * D
    return Hand.planar(polygon, bases=bases.tolist(), links=[(ln, ln)] * 3,
                       min_separation=spec.separation * polygon.perimeter)


def _spec_items(spec) -> dict:
    if isinstance(spec, dict):
        items = dict(spec)
    else:
        if isinstance(spec, str):
            spec = [spec]
        if not isinstance(spec, (list, tuple)) or not all(isinstance(t, str) for t in spec):
            raise InvalidInputError(f"hands must be a spec string like 'links=0.3,0.5 sep=0,0.1', "
                                    f"a dict or a list of HandSpec, got {spec!r}")
        items = {}
        for tok in " ".join(spec).replace(";", " ").split():
            key, eq, val = tok.partition("=")
            if not eq or not val:
                raise InvalidInputError(f"hands: {tok!r} is not KEY=V1,V2,... (keys: "
                                        f"{', '.join(HAND_KEYS)})")
            if key in items:
                raise InvalidInputError(f"hands: {key!r} is given twice")
            items[key] = val.split(",")
    unknown = sorted(set(map(str, items)) - set(HAND_KEYS))
    if unknown:
        raise InvalidInputError(f"hands: unknown key(s) {unknown}; the keys are "
                                f"{', '.join(HAND_KEYS)}")
    if "links" not in items:
        raise InvalidInputError("hands: give the link lengths, e.g. links=0.3,0.4,0.5 "
                                "(each link over the object's diameter)")
    return items


def _spec_numbers(items, key, default, ok, rule):
    if key not in items:
        return default
    vals = items[key]
    if isinstance(vals, (str, numbers.Real)):
        vals = [vals]
    out = []
    for v in vals:
        try:
            x = float(v)
        except (TypeError, ValueError) as err:
            raise InvalidInputError(f"hands: {key} must be numbers, got {v!r}") from err
        if isinstance(v, bool) or not math.isfinite(x) or not ok(x):
            raise InvalidInputError(f"hands: each {key} must be {rule}, got {v!r}")
        out.append(x)
    if not out:
        raise InvalidInputError(f"hands: give at least one {key}")
    return list(dict.fromkeys(out))
