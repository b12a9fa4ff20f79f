"""A hand as the page draws it: reachable arcs, a planar hand's bases and links, its poses.

:func:`hand_answer` is the ``"hand"`` object of a graph answer (per finger the reachable
arcs as boundary polylines; for a planar hand the bases and link lengths, in the
object's frame); :func:`plan_poses` the links of a planar hand along a plan, as the
page plays it back (:func:`along_path`).

Examples
--------
>>> along_path([[0.0, 0.0], [2.0, 0.0]], 0.5)
[1.0, 0.0]
"""

from __future__ import annotations

import math

import numpy as np

from ..hand.binding import hand_for
from ..hand.model import FINGERS

__all__ = ["SAMPLES", "SAMPLE_STEP", "along_path", "finger_links", "hand_answer", "plan_poses"]

SAMPLES = 9
"""At most this many poses per align step of a planar hand's plan (evenly spaced along it)."""
SAMPLE_STEP = 0.03
"""One more pose per this fraction of the perimeter an align path travels (L1)."""


def hand_answer(hand, polygon, name=None, hand_id=None) -> dict:
    """The hand as the page draws it (object frame, arc lengths of the bound object).

    ``fingers`` lists, per finger, ``reach`` (:meth:`Hand.reach_of`: sorted
    ``[lo, hi]`` arcs), ``unreach`` (the rest of ``[0, L]``), ``fraction``,
    ``everywhere`` (the finger reaches the whole boundary), ``polylines`` (one
    boundary polyline ``[[x, y], ...]`` per reachable arc, vertices included)
    and, for a planar hand, ``base`` (in the object's frame) and ``links``
    (the link lengths); ``theta`` is the pose's angle, so that a joint
    solution ``q`` places the links at ``base + Σ l_i (cos φ_i, sin φ_i)``
    with ``φ_i = q_1 + … + q_i − theta``.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> P = ir.load_shape("builtin:rectangle")
    >>> h = ir.Hand({1: [(1.0, 2.0)]}, min_separation=0.5).bind(P)
    >>> a = hand_answer(h, P)
    >>> a["fingers"][0]["reach"], a["fingers"][0]["polylines"]
    ([[1.0, 2.0]], [[[1.0, 0.0], [2.0, 0.0]]])
    >>> a["fingers"][1]["everywhere"], a["min_separation"]
    (True, 0.5)
    """
    P = polygon
    hand = hand_for(hand, P)
    L = hand.perimeter
    planar = hand.kinematics is not None
    kin = hand.kinematics if planar else None
    eps = hand.tolerance.length(L)
    fingers = []
    for f in FINGERS:
        r = np.asarray(hand.reach_of(f), float)
        item = {"finger": f, "reach": r.tolist(), "unreach": _complement(r.tolist(), L),
                "fraction": float(hand.reach_fraction(f)),
                "everywhere": bool(len(r) == 1 and r[0, 0] <= eps and r[0, 1] >= L - eps),
                "polylines": [_polyline(P, a, b) for a, b in r.tolist()],
                "base": None, "links": None}
        if planar:
            item["base"] = _to_object(hand, kin.bases[f - 1]).tolist()
            item["links"] = [float(x) for x in kin.links[f - 1]]
        fingers.append(item)
    return {"hand_id": hand_id, "name": name, "kind": hand.kind, "perimeter": L,
            "min_separation": float(hand.min_separation),
            "forbidden": np.asarray(hand.forbidden, float).tolist(),
            "theta": float(kin.pose[2]) if planar else None,
            "description": hand.to_dict(), "fingers": fingers}


def finger_links(hand, f, x):
    """The joint positions (object frame) of finger ``f`` touching arc length ``x``, or None.

    ``None`` for a hand that is not planar, for ``x=None``, or where no joint solution
    reaches ``x``.
    """
    return _links(hand, f, _angles(hand, f, x))


def plan_poses(hand, d):
    """Links of a planar hand's fingers in contact: at the start and after every step.

    ``d`` is a plan's dict (``icr-regrasp-plan/2``).  An align step gets joint angles at
    ``n + 1`` evenly spaced fractions of its path, ``n`` growing with its length (one
    more per :data:`SAMPLE_STEP` of L, at most ``SAMPLES - 1``), so the page can play the
    links back smoothly.  Each contact's inverse kinematics is solved once.
    """
    L = hand.perimeter
    memo = {}

    def angles(f, x):
        key = (f, float(np.mod(x, L)))
        if key not in memo:
            memo[key] = _angles(hand, f, key[1])
        return memo[key]

    def chain(f, x):
        return _links(hand, f, angles(f, x))

    pos = {int(f): float(x) for f, x in d["start"].items()}
    out = {"start": {str(f): chain(f, x) for f, x in pos.items()}, "steps": []}
    for st in d["steps"]:
        if st["kind"] == "align":
            f, g = st["fingers"]
            path = np.asarray(st["path"], float)
            length = float(np.abs(np.diff(path, axis=0)).sum()) if len(path) > 1 else 0.0
            n = int(min(SAMPLES - 1, max(1, math.ceil(length / (SAMPLE_STEP * L)))))
            samples = []
            for tau in np.linspace(0.0, 1.0, n + 1).tolist():
                xf, xg = along_path(st["path"], tau)
                samples.append({"tau": tau, "angles": {str(f): angles(f, xf),
                                                       str(g): angles(g, xg)}})
            xf, xg = st["path"][-1]
            pos[f], pos[g] = float(xf), float(xg)
            out["steps"].append({"links": {str(f): chain(f, xf), str(g): chain(g, xg)},
                                 "samples": samples})
        else:
            k, r, p = st["keep"], st["release"], st["place"]
            three = {k: pos[k], r: pos[r], p: float(st["at"])}
            out["steps"].append({"links": {str(h): chain(h, x) for h, x in three.items()}})
            pos[p] = float(st["at"])
            pos.pop(r, None)
    return out


def along_path(path, tau):
    """The point at fraction ``tau`` of a polyline's L1 length (as the page plays a path back).

    Examples
    --------
    >>> along_path([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]], 0.75)
    [2.0, 1.0]
    """
    P = np.asarray(path, float)
    if len(P) == 1 or tau <= 0:
        return P[0].tolist()
    seg = np.abs(np.diff(P, axis=0)).sum(axis=1)
    tot = float(seg.sum())
    if tau >= 1 or tot == 0:
        return P[-1].tolist()
    want = tau * tot
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    k = min(int(np.searchsorted(cum, want, side="left")) - 1, len(seg) - 1)
    k = max(k, 0)
    f = (want - cum[k]) / seg[k] if seg[k] > 0 else 1.0
    return (P[k] + f * (P[k + 1] - P[k])).tolist()


def _polyline(P, a, b):
    """Boundary points from arc length ``a`` to ``b`` (``a <= b``, in [0, L]) with the vertices between."""
    cum = P.cumulative
    inner = np.flatnonzero((cum > a) & (cum < b))
    pts = [P.point_at(a)] + [P.vertices[i % P.n] for i in inner] + [P.point_at(b)]
    return np.asarray(pts, float).tolist()


def _complement(arcs, L):
    """The rest of ``[0, L]`` outside sorted, disjoint ``arcs``."""
    out, x = [], 0.0
    for lo, hi in arcs:
        if lo > x:
            out.append([x, float(lo)])
        x = max(x, float(hi))
    if x < L:
        out.append([x, float(L)])
    return out


def _to_object(hand, pts):
    """Palm-frame points in the object's own frame (the inverse of the hand's pose)."""
    x, y, th = hand.kinematics.pose
    c, s = math.cos(-th), math.sin(-th)
    q = np.asarray(pts, float) - [x, y]
    return np.stack([c * q[..., 0] - s * q[..., 1], s * q[..., 0] + c * q[..., 1]], axis=-1)


def _angles(hand, f, x):
    """A joint solution (radians) of finger ``f`` touching arc length ``x``, or None."""
    if hand.kinematics is None or x is None:
        return None
    q = hand.ik(f, float(np.mod(x, hand.perimeter)))
    return None if q is None else [float(v) for v in q]


def _links(hand, f, q):
    """The joint positions (object frame) of finger ``f`` at joint angles ``q``, or None."""
    return None if q is None else _to_object(hand, hand.forward(f, q)).tolist()
