"""A plan as an executable fingertip trajectory, sampled at the simulation step.

:func:`plan_trajectory` turns a :class:`~icr_regrasp.io.plan.Plan` into
per-sample fingertip targets in the **object frame** (see
:mod:`icr_regrasp.sim.scene`), with the mode of each finger: position control,
or pressing along the contact's inward normal with a normal-force limit (the
squeeze).  The primitives:

* **start**: fingers of the start grasp approach from a stand-off along their
  inward normals, press to the squeeze; in ``vertical`` mode gravity is then
  ramped in (it is off while the start grasp is made);
* **switch**: the placed finger travels lifted above the object, comes down at
  its stand-off, approaches along the inward normal and presses to the squeeze
  (three fingers press); the released finger's force ramps to zero, it
  retracts along its normal to the stand-off and lifts;
* **align**: the two fingers follow the plan's path (arc lengths, straight in
  the unwrapped coordinates) at ``speed`` (m/s, of the faster finger), keeping
  the squeeze.

A fingertip centre on contact ``u`` is ``p(u) + r n_out(u)`` on the offset
curve (:func:`contact_targets`), so a fingertip passing a corner goes round it.  :meth:`Trajectory.rows` and
:meth:`Trajectory.write` export it (time, fingertip positions, contact flags
per finger) to drive another simulator or a robot.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import InvalidInputError
from .scene import FINGERS

__all__ = ["PHASES", "Trajectory", "plan_trajectory", "contact_targets", "TIMING", "lift_height"]

PHASES = ("start", "settle", "travel", "descend", "approach", "press", "release", "retract",
          "lift", "align", "hold")
"""Phase names; :attr:`Trajectory.phase` holds their indices."""

TIMING = {"approach": 0.2, "press": 0.2, "three": 0.1, "release": 0.15, "retract": 0.1,
          "lift": 0.1, "descend": 0.1, "settle": 0.2, "gravity": 0.3, "hold": 0.2,
          "travel_speed": 0.3, "min_move": 0.05}
"""Durations (s) of the primitives' phases and the lifted travel speed (m/s)."""


@dataclass
class Trajectory:
    """Per-sample fingertip targets of a plan (object frame, metres, seconds).

    Attributes
    ----------
    dt : float
        Sample interval (the simulation step).
    target : ndarray, shape (K, 3, 3)
        Fingertip-centre target of fingers 1, 2, 3: ``x, y`` in the object frame
        and ``z`` above the object's mid-plane.
    normal : ndarray, shape (K, 3, 2)
        Inward contact normal (object frame) of a finger in contact, else 0.
    squeeze : ndarray, shape (K, 3)
        Normal-force limit (N) of a pressing finger.
    press : ndarray of bool, shape (K, 3)
        The finger presses (force-limited along the normal) rather than
        following its target exactly.
    holding : ndarray of bool, shape (K, 3)
        The finger holds the object (its target is tied to the object's
        nominal pose); moving fingers track the measured pose in closed loop.
    contact, stick : ndarray of bool, shape (K, 3)
        Planned contact, and contact that should not slip (not in an align).
    u : ndarray, shape (K, 3)
        Arc length of the planned contact (shape units, NaN when off).
    step, phase : ndarray of int, shape (K,)
        Plan step (-1 for the start grasp) and phase index into :data:`PHASES`.
    gravity : ndarray, shape (K,)
        Scale of gravity (0 to 1; ramped in after the start grasp in ``vertical``).
    probes : list of (int, int)
        ``(sample, step)`` where a two-finger grasp is probed with disturbance
        pulses: the start grasp (step -1) and the grasp after each switch.
    offsets : dict
        The placement errors drawn (arc length per placement, shape units).
    joints : ndarray, shape (K, 3, 2), or None
        A planar hand's joint targets ``q1, q2`` (radians, the hand's
        convention) per finger (:func:`~icr_regrasp.sim.hand.joint_targets`);
        None for free fingertips.
    """

    dt: float
    target: np.ndarray
    normal: np.ndarray
    squeeze: np.ndarray
    press: np.ndarray
    holding: np.ndarray
    contact: np.ndarray
    stick: np.ndarray
    u: np.ndarray
    step: np.ndarray
    phase: np.ndarray
    gravity: np.ndarray
    probes: list = field(default_factory=list)
    offsets: list = field(default_factory=list)
    joints: np.ndarray | None = None

    @property
    def duration(self) -> float:
        """Length of the trajectory in seconds."""
        return len(self.step) * self.dt

    def __len__(self) -> int:
        return len(self.step)

    def rows(self, every=10, *, origin=(0.0, 0.0, 0.0)):
        """Export rows: time, then per finger ``x, y, z`` and the contact flag.

        With a planar hand (:attr:`joints`) each finger's joint targets
        ``q1_f, q2_f`` (radians) and its lift ``z_f`` come too.

        Positions are world coordinates for the object at ``origin`` (its
        nominal pose ``(x, y, θ)``, the open-loop frame).

        Examples
        --------
        >>> import icr_regrasp as ir
        >>> from icr_regrasp.sim.scene import build_scene
        >>> sc = build_scene(ir.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]]), mu=0.4)
        >>> plan = ir.Plan(4.0, 20.0, "fewest", {"1": 0.5, "2": 2.5}, {"u": 0.5, "w": 2.5},
        ...                None, [])
        >>> rows = plan_trajectory(sc, plan, squeeze=1.0).rows(every=100)
        >>> list(rows[0])[:5]
        ['time', 'x1', 'y1', 'z1', 'contact1']
        >>> rows[-1]["contact3"]
        0
        """
        x0, y0, th = origin
        c, s = math.cos(th), math.sin(th)
        k = np.arange(0, len(self), max(int(every), 1))
        t = self.target[k]
        wx = x0 + c * t[..., 0] - s * t[..., 1]
        wy = y0 + s * t[..., 0] + c * t[..., 1]
        out = []
        for j, kk in enumerate(k):
            row = {"time": round(float(kk * self.dt), 9)}
            for i, f in enumerate(FINGERS):
                row[f"x{f}"] = float(wx[j, i])
                row[f"y{f}"] = float(wy[j, i])
                row[f"z{f}"] = float(t[j, i, 2])
                row[f"contact{f}"] = int(self.contact[kk, i])
                if self.joints is not None:
                    row[f"q1_{f}"] = float(self.joints[kk, i, 0])
                    row[f"q2_{f}"] = float(self.joints[kk, i, 1])
            row["step"] = int(self.step[kk])
            row["phase"] = PHASES[int(self.phase[kk])]
            out.append(row)
        return out

    def write(self, path, every=10, *, origin=(0.0, 0.0, 0.0)):
        """Write :meth:`rows` as CSV (``.csv``) or JSON (``.json``)."""
        text = self.to_text(os.fspath(path), every, origin=origin)
        with open(path, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)

    def to_text(self, path, every=10, *, origin=(0.0, 0.0, 0.0)) -> str:
        """The text :meth:`write` writes for ``path`` (its suffix picks CSV or JSON)."""
        rows = self.rows(every, origin=origin)
        if str(path).lower().endswith(".json"):
            return json.dumps({"format": "icr-regrasp-trajectory/1", "units": "m, s",
                               "frame": "world, object at its nominal pose", "rows": rows})
        if not str(path).lower().endswith(".csv"):
            raise InvalidInputError(f"trajectory file {path!r}: expected a .csv or .json name")
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
        return buf.getvalue()


def lift_height(scene) -> float:
    """Height (m above the mid-plane) of a lifted fingertip: clear of the object's top by 5 mm.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> from icr_regrasp.sim.scene import build_scene
    >>> round(lift_height(build_scene(ir.load_shape("builtin:rectangle"), mu=0.4)), 6)
    0.019
    """
    return scene.thickness / 2 + scene.radius + 0.005


def contact_targets(scene, u):
    """Fingertip centres and inward normals (object frame) of contacts at arc lengths ``u``.

    The centre is ``p(u) + r n_out`` on the offset curve of the boundary at
    distance ``r``.  Round a convex vertex the centre goes round the vertex
    on the arc of radius ``r`` while ``u`` crosses a window of a quarter
    radius (at most a quarter of the edge) on either side; at a
    reflex vertex the centre stays in the notch (touching both edges, the
    normal their bisector) for the contacts closer to the vertex than a
    fingertip can reach.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> from icr_regrasp.sim.scene import build_scene
    >>> sc = build_scene(ir.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]]), mu=0.4,
    ...                  config=ir.SimConfig(radius=0.005))
    >>> c, n = contact_targets(sc, [0.5, 1.0])
    >>> np.round(c * 1000, 3).tolist(), np.round(n, 3).tolist()
    ([[0.0, -55.0], [53.536, -53.536]], [[0.0, 1.0], [-0.707, 0.707]])
    """
    P = scene.polygon
    u = np.asarray(u, float)
    i, s = P.edge_of(u)
    n, t, lengths, V = P.normals, P.tangents, P.edge_lengths, P.vertices
    r = scene.radius / scene.scale                     # the radius in shape units
    p = P.point_at(u)
    nn = n[i].copy()
    centre = p - r * nn
    for side in (0, 1):                                # 0: the vertex at the edge's start, 1: its end
        a, b = ((i - 1) % P.n, i) if side == 0 else (i, (i + 1) % P.n)   # edge a, then edge b
        v = V[b]
        dist = s if side == 0 else lengths[i] - s       # along the edge to that vertex
        cross = t[a, 0] * t[b, 1] - t[a, 1] * t[b, 0]
        turn = np.arctan2(cross, (t[a] * t[b]).sum(-1))
        w = np.minimum(0.25 * r, lengths[i] / 4)
        convex = (turn > 0) & (dist < w)
        lam = np.where(side == 0, 0.5 - 0.5 * dist / w, 0.5 + 0.5 * dist / w)[..., None]
        blend = (1 - lam) * n[a] + lam * n[b]
        blend /= np.linalg.norm(blend, axis=-1, keepdims=True)
        bis = n[a] + n[b]
        bis /= np.maximum(np.linalg.norm(bis, axis=-1, keepdims=True), 1e-300)
        reach = r * np.tan(np.abs(turn) / 2)
        reflex = (turn < 0) & (dist < reach)
        notch = v - r * (n[a] + n[b]) / (1 + (n[a] * n[b]).sum(-1))[..., None]
        nn = np.where(convex[..., None], blend, np.where(reflex[..., None], bis, nn))
        centre = np.where(convex[..., None], v - r * blend, np.where(reflex[..., None], notch, centre))
    return (centre - scene.centroid) * scene.scale, nn


def plan_trajectory(scene, plan, *, squeeze, speed=0.02, standoff=0.005, noise=0.0, rng=None,
                    timing=None) -> Trajectory:
    """The executable trajectory of ``plan`` in ``scene``.

    Parameters
    ----------
    scene : Scene
    plan : Plan
    squeeze : float
        Normal force of each holding finger (N).
    speed : float
        Align speed of the faster finger along the boundary (m/s).
    standoff : float
        Distance (m) from which a finger approaches along its inward normal,
        and to which a released finger retracts.
    noise : float
        Placement noise ``σ/L``: each placement (start and switch) lands at
        ``u + N(0, σ)`` in arc length, ``σ = noise * L``; the finger keeps that
        error through the align steps that follow.
    rng : numpy.random.Generator, optional
        Needed when ``noise > 0``.
    timing : dict, optional
        Overrides of :data:`TIMING`.

    Returns
    -------
    Trajectory
    """
    tm = dict(TIMING, **(timing or {}))
    b = _Builder(scene, squeeze, standoff, tm)
    L = scene.polygon.perimeter
    sigma = float(noise) * L

    def err():
        e = float(rng.normal(0.0, sigma)) if sigma > 0 else 0.0
        b.offsets.append(e)
        return e

    start = {int(f): float(x) for f, x in plan.start.items()}
    first = {}                                   # first placement of the start's free finger
    for st in plan.steps:
        if st["kind"] == "switch" and int(st["place"]) not in start:
            first.setdefault(int(st["place"]), float(st["at"]))
    b.begin({f: x + err() for f, x in start.items()}, first)
    for k, st in enumerate(plan.steps):
        if st["kind"] == "switch":
            b.switch(k, int(st["keep"]), int(st["release"]), int(st["place"]), float(st["at"]) + err())
        else:
            f, g = (int(x) for x in st["fingers"])
            b.align(k, f, g, np.asarray(st["path"], float), speed)
    b.hold(len(plan.steps), tm["hold"])
    return b.result()


# ---------------------------------------------------------------- the builder
_STATE = {"target": "pos", "normal": "nrm", "squeeze": "sq", "press": "press", "holding": "hold_",
          "contact": "on", "stick": "stick", "u": "u"}


class _Builder:
    """Appends blocks of samples; keeps every finger's current state between blocks."""

    def __init__(self, scene, squeeze, standoff, tm):
        self.sc, self.N, self.d, self.tm = scene, float(squeeze), float(standoff), tm
        self.dt = scene.options["timestep"]
        self.lift_z = lift_height(scene)
        self.blocks, self.probes, self.offsets = [], [], []
        self.k = 0
        self.pos = np.zeros((3, 3))
        self.nrm = np.zeros((3, 2))
        self.sq = np.zeros(3)
        self.press = np.zeros(3, bool)
        self.hold_ = np.zeros(3, bool)
        self.on = np.zeros(3, bool)
        self.stick = np.zeros(3, bool)
        self.u = np.full(3, np.nan)
        self.g = 0.0 if scene.support == "vertical" else 1.0

    # -- one block: per-finger overrides as functions of s in [0, 1]
    def emit(self, T, step, phase, moves=None, gravity=None):
        n = max(int(round(T / self.dt)), 1)
        s = (np.arange(n) + 1) / n
        blk = {"target": np.repeat(self.pos[None], n, 0), "normal": np.repeat(self.nrm[None], n, 0),
               "squeeze": np.repeat(self.sq[None], n, 0), "press": np.repeat(self.press[None], n, 0),
               "holding": np.repeat(self.hold_[None], n, 0), "contact": np.repeat(self.on[None], n, 0),
               "stick": np.repeat(self.stick[None], n, 0), "u": np.repeat(self.u[None], n, 0),
               "step": np.full(n, step, np.int16), "phase": np.full(n, PHASES.index(phase), np.int8),
               "gravity": np.full(n, self.g)}
        for f, fn in (moves or {}).items():
            i = f - 1
            for key, val in fn(s).items():
                blk[key][:, i] = val
            for key, attr in _STATE.items():
                getattr(self, attr)[i] = blk[key][-1, i]
        if gravity is not None:
            blk["gravity"] = gravity(s)
            self.g = float(blk["gravity"][-1])
        self.blocks.append(blk)
        self.k += n

    def hold(self, step, T):
        self.emit(T, step, "hold")

    def touch(self, u):
        c, n = contact_targets(self.sc, np.atleast_1d(u))
        return np.c_[c, np.zeros(len(c))], n

    def stand(self, f, c, n):
        """The stand-off point of finger ``f`` before touching at centre ``c`` (inward normal
        ``n``): ``standoff`` out along the normal, or — for a planar hand's finger whose
        workspace annulus that point leaves — the farthest of ``standoff / 2^k`` (k ≤ 4)
        inside it, else the contact centre itself (it then comes down from above).
        """
        out = c - self.d * np.r_[n, 0]
        geo = self.sc.hand
        if geo is None:
            return out
        b, (la, lb) = np.asarray(geo.bases[f - 1], float), geo.links[f - 1]
        lo, hi = abs(la - lb), la + lb
        for k in range(5):
            p = c - self.d * 0.5 ** k * np.r_[n, 0]
            r = float(np.hypot(*(p[:2] - b)))
            if lo < r < hi:
                return p
        return c.copy()

    # -- the start grasp
    def begin(self, start, first):
        for f in FINGERS:
            i = f - 1
            if f in start:
                c, n = self.touch(start[f])
                self.pos[i] = self.stand(f, c[0], n[0])
                self.nrm[i] = n[0]
                self.u[i] = start[f]
            else:
                x = first.get(f)
                c, n = self.touch(x) if x is not None else (np.zeros((1, 3)), np.zeros((1, 2)))
                self.pos[i] = self.stand(f, c[0], n[0]) if x is not None else c[0]
                self.pos[i, 2] = self.lift_z
        moves = {f: self._approach(f, start[f]) for f in start}
        self.emit(self.tm["approach"], -1, "start", moves)
        self.emit(self.tm["press"], -1, "start", {f: self._ramp(f, 0.0, self.N) for f in start})
        if self.sc.support == "vertical":
            self.emit(self.tm["gravity"], -1, "start", gravity=lambda s: s)
        self.emit(self.tm["settle"], -1, "settle")
        self.probes.append((self.k - 1, -1))

    def _approach(self, f, u):
        c, n = self.touch(u)
        a = self.pos[f - 1].copy()
        return lambda s: {"target": a + s[:, None] * (c[0] - a), "normal": n[0], "u": u}

    def _ramp(self, f, f0, f1, *, stick=True):
        return lambda s: {"press": True, "squeeze": f0 + s * (f1 - f0), "contact": True,
                          "holding": True, "stick": stick}

    # -- primitives
    def switch(self, k, keep, rel, place, at):
        tm, i = self.tm, place - 1
        c, n = self.touch(at)
        stand = self.stand(place, c[0], n[0])
        above = stand + np.r_[0.0, 0.0, self.lift_z]
        a = self.pos[i].copy()
        dist = float(np.linalg.norm(above - a))
        if dist > 1e-12:
            self.emit(max(dist / tm["travel_speed"], tm["min_move"]), k, "travel",
                      {place: lambda s: {"target": a + s[:, None] * (above - a)}})
        self.emit(tm["descend"], k, "descend",
                  {place: lambda s: {"target": above + s[:, None] * (stand - above)}})
        self.emit(tm["approach"], k, "approach",
                  {place: lambda s: {"target": stand + s[:, None] * (c[0] - stand), "normal": n[0],
                                     "u": at}})
        self.emit(tm["press"], k, "press", {place: self._ramp(place, 0.0, self.N)})
        self.emit(tm["three"], k, "press")
        self.emit(tm["release"], k, "release", {rel: self._ramp(rel, self.N, 0.0, stick=False)})
        j = rel - 1
        r0 = self.pos[j].copy()
        out = self.stand(rel, r0, self.nrm[j])
        self.emit(tm["retract"], k, "retract",
                  {rel: lambda s: {"target": r0 + s[:, None] * (out - r0), "press": False,
                                   "squeeze": 0.0, "contact": False, "holding": False,
                                   "stick": False}})
        up = out + np.r_[0.0, 0.0, self.lift_z]
        self.emit(tm["lift"], k, "lift",
                  {rel: lambda s: {"target": out + s[:, None] * (up - out), "normal": 0.0,
                                   "u": np.nan}})
        self.emit(tm["settle"], k, "settle")
        self.probes.append((self.k - 1, k))

    def align(self, k, f, g, path, speed):
        tm = self.tm
        L = self.sc.polygon.perimeter           # the fingers keep their placement errors
        ef, eg = (math.remainder(self.u[h - 1] - path[0, j], L) for j, h in enumerate((f, g)))
        seg = np.abs(np.diff(path, axis=0)).max(axis=1) if len(path) > 1 else np.zeros(0)
        cum = np.r_[0.0, np.cumsum(seg)]
        travel = cum[-1] * self.sc.scale
        if travel <= 0:
            self.emit(tm["min_move"], k, "align",
                      {f: lambda s: {"stick": True}, g: lambda s: {"stick": True}})
            return
        T = max(travel / float(speed), tm["min_move"])

        def mover(col, e):
            def fn(s):
                uu = np.interp(s * cum[-1], cum, path[:, col]) + e
                c, n = self.touch(uu)
                return {"target": c, "normal": n, "u": uu, "stick": False, "holding": False}
            return fn
        self.emit(T, k, "align", {f: mover(0, ef), g: mover(1, eg)})
        for h in (f, g):
            self.stick[h - 1] = self.hold_[h - 1] = True

    def result(self) -> Trajectory:
        cat = {key: np.concatenate([b[key] for b in self.blocks]) for key in self.blocks[0]}
        return Trajectory(dt=self.dt, probes=list(self.probes), offsets=list(self.offsets), **cat)
