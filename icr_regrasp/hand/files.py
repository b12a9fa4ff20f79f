"""A hand's description: its parts checked, and the ``icr-regrasp-hand/1`` file format.

The checks (:func:`check_finger`, :func:`check_arc_list`, :func:`check_reach_mapping`)
are those of the arguments that describe an arcs hand, before the arcs are
normalised.  In a file (a JSON object) an arcs hand records its reachable arcs per
finger (normalised once the hand is bound), a planar hand its kinematic
description (pose, bases, links, joint limits, collisions, sampling); both record
the forbidden arcs, the minimum separation and, when bound, the perimeter of the
object they were made for.  Angles are degrees in a file (``angle_unit`` may say
radians) and radians in Python.  Reading checks the format, the kind and the keys,
and names the source in every error; the values are checked by the class that
makes the hand (:class:`~icr_regrasp.hand.model.Hand`, passed in as ``cls``).
"""

from __future__ import annotations

import json
import math
import numbers
import os
from pathlib import Path

import numpy as np

from ..core.errors import InvalidInputError
from ..core.formats import read_text_file
from ..core.tolerance import DEFAULT_TOLERANCE
from ..core.validate import finite_number, is_number
from ..io.shapefiles import load_shape
from .kinematics import FINGERS

__all__ = ["HAND_FORMAT", "check_finger", "check_arc_list", "check_reach_mapping", "to_dict",
           "to_json", "from_dict", "from_json", "from_file"]

HAND_FORMAT = "icr-regrasp-hand/1"
"""The ``format`` field of a hand file."""


def check_finger(f) -> int:
    """The finger ``f`` (1, 2 or 3) as an int; :class:`InvalidInputError` for anything else."""
    if isinstance(f, (bool, np.bool_)) or not isinstance(f, numbers.Integral) or int(f) not in FINGERS:
        raise InvalidInputError(f"unknown finger {f!r}; the fingers are 1, 2, 3")
    return int(f)


def check_arc_list(arcs, what) -> tuple:
    """``arcs`` as a tuple of ``(start, end)`` floats (``()`` for None), each finite.

    ``what`` names the list in the errors (:class:`InvalidInputError`).
    """
    if arcs is None:
        return ()
    if isinstance(arcs, (str, bytes)) or not hasattr(arcs, "__iter__"):
        raise InvalidInputError(f"{what} must be a list of (start, end) pairs, got {arcs!r}")
    out = []
    for k, a in enumerate(list(arcs)):
        if isinstance(a, (str, bytes)) or not hasattr(a, "__len__") or len(a) != 2:
            raise InvalidInputError(f"arc {k} of {what} must be a (start, end) pair, got {a!r}")
        s = finite_number(a[0], f"the start of arc {k} of {what}")
        e = finite_number(a[1], f"the end of arc {k} of {what}")
        out.append((s, e))
    return tuple(out)


def check_reach_mapping(reach) -> dict:
    """``{finger: arcs}`` checked: fingers among 1, 2, 3, arcs by :func:`check_arc_list` or None.

    ``{}`` for None; :class:`InvalidInputError` for anything else than a mapping.
    """
    if reach is None:
        return {}
    if not hasattr(reach, "items"):
        raise InvalidInputError(
            f"reach must be a mapping {{finger: [(start, end), ...]}}, got {type(reach).__name__}")
    out = {}
    for f, arcs in reach.items():
        f = check_finger(f)
        out[f] = None if arcs is None else check_arc_list(arcs, f"finger {f}")
    return out


def to_dict(hand) -> dict:
    """``hand`` as an ``icr-regrasp-hand/1`` JSON-ready dict (angles in degrees).

    See :meth:`~icr_regrasp.hand.model.Hand.to_dict`.
    """
    out = {"format": HAND_FORMAT, "kind": hand.kind}
    k = hand.kinematics
    if k is None:
        if not hand.is_bound:
            reach = {str(f): [list(a) for a in arcs]
                     for f, arcs in sorted(hand.given_reach.items()) if arcs is not None}
            forbidden = [list(a) for a in hand.given_forbidden]
        else:
            reach = {str(f): hand.base_reach_of(f).tolist()
                     for f in FINGERS if hand.given_reach.get(f) is not None}
            forbidden = hand.forbidden.tolist()
        out["reach"] = reach
    else:
        x, y, th = k.pose
        out["angle_unit"] = "degrees"
        out["pose"] = [x, y, math.degrees(th)]
        out["bases"] = [list(b) for b in k.bases]
        out["links"] = [list(ls) for ls in k.links]
        lims = [None if all(lj is None for lj in fl) else
                [None if lj is None else [math.degrees(lj[0]), math.degrees(lj[1])]
                 for lj in fl] for fl in k.joint_limits]
        out["joint_limits"] = None if all(fl is None for fl in lims) else lims
        out["link_collision"] = k.link_collision
        out["resolution"] = k.resolution
        out["redundancy_samples"] = k.redundancy_samples
        if k.tip_radius:                     # written only when set: older files stay the same
            out["tip_radius"] = k.tip_radius
        forbidden = (hand.forbidden.tolist() if hand.is_bound
                     else [list(a) for a in hand.given_forbidden])
    out["forbidden"] = forbidden
    out["min_separation"] = hand.min_separation
    if hand.is_bound:
        out["perimeter"] = hand.perimeter
    return out


def to_json(hand, path=None) -> str:
    """``hand`` as JSON text, one field a line; also written to ``path`` when given.

    See :meth:`~icr_regrasp.hand.model.Hand.to_json`.
    """
    fields = [f"  {json.dumps(k)}: {json.dumps(v)}" for k, v in to_dict(hand).items()]
    text = "{\n" + ",\n".join(fields) + "\n}"
    if path is not None:
        Path(os.fspath(path)).write_text(text + "\n", encoding="utf-8")
    return text


def from_dict(cls, data, polygon=None, *, source="<dict>", tolerance=None):
    """The hand (made by ``cls``) an ``icr-regrasp-hand/1`` dict describes.

    Bound to ``polygon`` when given; a planar hand needs it, and a ``perimeter``
    recorded in the data must match the polygon's.  Errors are
    :class:`~icr_regrasp.core.errors.InvalidInputError` starting with ``source``.
    """
    def bad(msg):
        return InvalidInputError(f"{source}: {msg}")

    kind = _check_keys(data, bad)
    poly = None if polygon is None else load_shape(polygon)
    tol = tolerance if tolerance is not None else (poly.tolerance if poly is not None
                                                   else DEFAULT_TOLERANCE)
    recorded = data.get("perimeter")
    if recorded is not None:
        recorded = finite_number(recorded, f"{source}: perimeter")
        if not recorded > 0:
            raise bad(f"perimeter must be > 0, got {recorded!r}")
    if recorded is not None and poly is not None and (
            abs(recorded - poly.perimeter) > tol.length(poly.perimeter)):
        raise bad(f"the hand was made for an object of perimeter {recorded!r}, "
                  f"this object's is {poly.perimeter:.12g}")
    try:
        if kind == "arcs":
            return _arcs_hand(cls, data, poly, recorded, tol, bad)
        return _planar_hand(cls, data, poly, tol, bad)
    except InvalidInputError as err:
        if str(err).startswith(f"{source}:"):
            raise
        raise bad(str(err)) from err


def _check_keys(data, bad):
    """The kind of hand ``data`` describes, after checking its format and keys."""
    if not isinstance(data, dict):
        raise bad(f"a hand file holds a JSON object, got {type(data).__name__}")
    fmt = data.get("format")
    if fmt != HAND_FORMAT:
        raise bad(f"format must be {HAND_FORMAT!r}, got {fmt!r}")
    kind = data.get("kind", "arcs")
    known = {"format", "kind", "forbidden", "min_separation", "perimeter"}
    if kind == "arcs":
        known |= {"reach"}
    elif kind == "planar":
        known |= {"angle_unit", "pose", "bases", "links", "joint_limits", "link_collision",
                  "resolution", "redundancy_samples", "tip_radius"}
    else:
        raise bad(f"kind must be 'arcs' or 'planar', got {kind!r}")
    extra = sorted(set(data) - known)
    if extra:
        raise bad(f"unknown keys for a {kind!r} hand: {extra}")
    return kind


def _arcs_hand(cls, data, poly, recorded, tol, bad):
    """The arcs hand of ``data`` (bound to ``poly``, else to the recorded perimeter if any)."""
    reach = data.get("reach", {})
    if not isinstance(reach, dict):
        raise bad(f"reach must be an object {{\"1\": [[start, end], ...]}}, got {reach!r}")
    mapping = {}
    for key, arcs in reach.items():
        if key not in ("1", "2", "3"):
            raise bad(f"unknown finger {key!r} in reach; the fingers are \"1\", \"2\", \"3\"")
        mapping[int(key)] = arcs
    L = poly.perimeter if poly is not None else (
        recorded if is_number(recorded) else None)
    return cls(mapping, forbidden=data.get("forbidden", ()),
               min_separation=data.get("min_separation", 0.0), perimeter=L, tolerance=tol)


def _planar_hand(cls, data, poly, tol, bad):
    """The planar hand of ``data`` on ``poly`` (angles in the file's unit)."""
    if poly is None:
        raise bad("a planar hand needs the object: from_file(path, polygon)")
    unit = data.get("angle_unit", "degrees")
    if unit not in ("degrees", "radians"):
        raise bad(f"angle_unit must be 'degrees' or 'radians', got {unit!r}")
    conv = math.radians if unit == "degrees" else float
    for key in ("pose", "bases", "links"):
        if key not in data:
            raise bad(f"a planar hand needs {key!r}")
    pose = data["pose"]
    if isinstance(pose, list) and len(pose) == 3 and all(is_number(v) for v in pose):
        pose = [pose[0], pose[1], conv(pose[2])]
    lims = data.get("joint_limits")
    if isinstance(lims, list):
        lims = [[(conv(lj[0]), conv(lj[1]))
                 if isinstance(lj, list) and len(lj) == 2 and all(is_number(v) for v in lj)
                 else lj for lj in fl] if isinstance(fl, list) else fl for fl in lims]
    return cls.planar(poly, pose=pose, bases=data["bases"], links=data["links"],
                      joint_limits=lims, link_collision=data.get("link_collision", True),
                      forbidden=data.get("forbidden", ()),
                      min_separation=data.get("min_separation", 0.0),
                      resolution=data.get("resolution", 2048),
                      redundancy_samples=data.get("redundancy_samples", 16),
                      tip_radius=data.get("tip_radius", 0.0), tolerance=tol)


def from_json(cls, text, polygon=None, *, source="<json>", tolerance=None):
    """The hand (made by ``cls``) an ``icr-regrasp-hand/1`` JSON text describes (see :func:`from_dict`)."""
    try:
        data = json.loads(text, object_pairs_hook=_no_duplicates)
    except json.JSONDecodeError as err:
        raise InvalidInputError(f"{source}: not valid JSON: {' '.join(str(err).split())}") \
            from err
    except RecursionError as err:
        raise InvalidInputError(f"{source}: not valid JSON: nested too deeply") from err
    except InvalidInputError as err:             # a key given twice
        raise InvalidInputError(f"{source}: {err}") from err
    return cls.from_dict(data, polygon, source=source, tolerance=tolerance)


def _no_duplicates(pairs):
    """A JSON object as a dict; a key given twice is an error (not "the last one wins")."""
    out = {}
    for k, v in pairs:
        if k in out:
            raise InvalidInputError(f"the key {k!r} is given twice")
        out[k] = v
    return out


def from_file(cls, path, polygon=None, *, tolerance=None):
    """The hand (made by ``cls``) a hand file describes (see :func:`from_dict`).

    The file is refused beyond the input size limit (``ICR_REGRASP_MAX_FILE_BYTES``,
    :data:`~icr_regrasp.core.formats.MAX_FILE_BYTES`) before it is read.
    """
    p = Path(os.fspath(path))
    text = read_text_file(p, "hand file", error=InvalidInputError)
    try:
        return cls.from_json(text, polygon, source=str(p), tolerance=tolerance)
    except InvalidInputError as err:
        if str(err).startswith(f"{p}:"):
            raise
        raise InvalidInputError(f"{p}: {err}") from err
