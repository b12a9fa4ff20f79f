"""What a simulated run measured, step by step, and its verdict.

:func:`measure` turns the recorded states of a run into per-step metrics and
the verdict of a :class:`SimResult`.  Per step (the start grasp, every plan
step, the final hold):

* ``moved_mm``, ``turned_deg``, ``moved_rel``: the object's pose change over
  the step (position in mm, rotation in degrees, position over the object's
  size); for an align this is its *drift*;
* ``min_force``: the smallest normal force (N) of the contacts that hold with
  the full squeeze (a finger whose force is being ramped is left out);
* ``slip_mm``: the largest tangential sliding (integrated relative speed) of a
  contact that should stick (every holding contact outside an align);
* ``lost_s``: the time with fewer than two load-carrying contacts (normal force
  above ``Thresholds.load`` × squeeze), and ``lost_run_s`` its longest
  uninterrupted stretch (MuJoCo's sphere–mesh test misses a sliding contact
  for single steps now and then; such blinks add to ``lost_s`` only);
* ``penetration_mm``: the largest penetration of any contact;
* ``withstood``: for the start grasp and after a switch, the largest
  disturbance pulse the two-finger grasp withstood, per unit squeeze
  (:data:`~icr_regrasp.sim.run.DISTURBANCE`).

The verdict is **dropped** when, in any step after the start grasp, the
contacts were lost for longer than ``Thresholds.lost`` seconds in one
stretch, or the object
moved more than ``Thresholds.moved`` × its size or turned more than
``Thresholds.turned`` degrees from its pose after the start grasp; else
**held**.  States are sampled every
:data:`~icr_regrasp.sim.run.RECORD_EVERY` steps; the time-integrated figures
use those samples.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field

import numpy as np

from .config import Thresholds
from .trajectory import PHASES

__all__ = ["Thresholds", "SimResult", "measure", "STEP_FIELDS"]

STEP_FIELDS = ("index", "kind", "duration_s", "moved_mm", "turned_deg", "moved_rel", "min_force",
               "slip_mm", "lost_s", "lost_run_s", "penetration_mm", "withstood")
"""The columns of :meth:`SimResult.step_rows` (and of ``icr-regrasp simulate --csv``)."""


@dataclass
class SimResult:
    """A simulated run of a plan: verdict, per-step metrics and the recorded states.

    Attributes
    ----------
    verdict : {"held", "dropped", "unreachable"}
        ``unreachable``: a planar hand cannot follow the plan (nothing was simulated;
        :func:`~icr_regrasp.sim.run.unreachable`).
    reason : str
        Why it was dropped (empty when held).
    steps : list of dict
        One dict per step with the fields of :data:`STEP_FIELDS`.
    disturbances : list of dict
        Per switch: ``{"step", "withstood", "pulses": [...]}``.
    states : dict of ndarray
        ``time`` (K,), ``pose`` (K, 3: x, y in m, θ in rad), ``fingers`` (K, 3, 3:
        fingertip centres, world), ``force`` (K, 3: normal force per finger),
        ``step``, ``phase`` (K,), ``finger_qpos`` (K, 3, 3: the fingers' joints, ``x, y, z``
        slides of free fingertips or a planar hand's lift and hinges ``z, q1, q2``);
        empty for an ``"unreachable"`` plan.
    trajectory : Trajectory
    options : dict
        Everything the run used (support, friction, squeeze, closed loop …).
    sim_time, wall_time : float
        Simulated and elapsed seconds (``wall_time`` excludes building the model).
    failed_step : int or None
        The plan step (0-based; ``len(plan.steps)`` for the final hold, -1 for
        the start grasp) where the object was dropped or the hand could not
        follow; None when held.
    """

    verdict: str
    reason: str
    steps: list
    disturbances: list
    states: dict = field(repr=False)
    trajectory: object = field(repr=False)
    options: dict = field(default_factory=dict, repr=False)
    sim_time: float = 0.0
    wall_time: float = 0.0
    failed_step: int | None = None

    @property
    def held(self) -> bool:
        """Whether the hand held the object all along."""
        return self.verdict == "held"

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per elapsed second (including the disturbance probes' work)."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf

    @property
    def withstood(self) -> float | None:
        """The smallest disturbance withstood after the switches (per unit squeeze), or None."""
        vals = [p["withstood"] for p in self.disturbances if p["step"] >= 0]
        return min(vals) if vals else None

    def step_rows(self) -> list:
        """The per-step metrics as a list of dicts (CSV rows)."""
        return [{k: s.get(k) for k in STEP_FIELDS} for s in self.steps]

    def to_csv(self) -> str:
        """:meth:`step_rows` as CSV text."""
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(STEP_FIELDS), lineterminator="\n")
        w.writeheader()
        for row in self.step_rows():
            w.writerow({k: ("" if v is None else (f"{v:.6g}" if isinstance(v, float) else v))
                        for k, v in row.items()})
        return buf.getvalue()

    def to_dict(self) -> dict:
        """JSON-ready summary (without the recorded states)."""
        return {"verdict": self.verdict, "reason": self.reason, "steps": self.step_rows(),
                "disturbances": self.disturbances, "options": self.options,
                "sim_time": self.sim_time, "wall_time": self.wall_time}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1)

    def summary(self) -> str:
        """A few lines a person reads: the verdict, the worst figures, the mode."""
        o = self.options
        worst = {k: max((s[k] for s in self.steps[1:] if s[k] is not None), default=0.0)
                 for k in ("moved_mm", "turned_deg", "slip_mm", "lost_s", "penetration_mm")}
        forces = [s["min_force"] for s in self.steps[1:] if s["min_force"] is not None]
        loop = "closed loop (targets from the measured object pose)" if o.get("closed_loop") else \
            "open loop (targets fixed in the world)"
        lines = [f"{self.verdict}" + (f": {self.reason}" if self.reason else ""),
                 f"support {o.get('support')}, mu {o.get('mu', 0):.3g}"
                 + (f", mu_palm {o.get('mu_palm', 0):.3g}" if o.get("support") == "palm" else "")
                 + f", squeeze {o.get('squeeze', 0):.3g} N, mass {o.get('mass', 0):.3g} kg, "
                   f"size {o.get('size', 0) * 1e3:.3g} mm, "
                   + ("planar hand, " if o.get("hand") == "planar" else "free fingertips, ") + loop,
                 f"largest step: moved {worst['moved_mm']:.3g} mm, turned {worst['turned_deg']:.3g} deg, "
                 f"slip {worst['slip_mm']:.3g} mm, contacts lost {worst['lost_s']:.3g} s, "
                 f"penetration {worst['penetration_mm']:.3g} mm"
                 + (f"; smallest holding force {min(forces):.3g} N" if forces else "")]
        if self.withstood is not None:
            lines.append(f"disturbance withstood after the switches: min {self.withstood:.3g}, per "
                         "switch " + ", ".join(f"{p['withstood']:.3g}" for p in self.disturbances
                                            if p["step"] >= 0)
                         + " (x squeeze)")
        lines.append(f"simulated {self.sim_time:.3g} s in {self.wall_time:.3g} s "
                     f"({self.real_time_factor:.3g}x real time)")
        return "\n".join(lines)


def measure(scene, plan, traj, rec, probes, *, options, wall, thresholds) -> SimResult:
    """The :class:`SimResult` of a run from its records (see the module's description)."""
    th = thresholds
    N = options["squeeze"]
    dt = traj.dt
    k = rec["k"]
    n = len(k)
    drec = dt * (k[1] - k[0]) if n > 1 else dt
    step = traj.step[k]
    phase = traj.phase[k]
    pose = rec["pose"]
    force = rec["force"]
    states = {"time": k * dt, "pose": pose, "fingers": _world(rec["fingers"], scene),
              "force": force, "step": step, "phase": phase, "finger_qpos": rec["qpos"]}
    loaded = (force > th.load * N).sum(1)
    full = traj.press[k] & traj.contact[k] & (traj.squeeze[k] >= N * (1 - 1e-9))
    stick = traj.stick[k] & traj.press[k]
    settle = PHASES.index("settle")
    ref_i = int(np.flatnonzero((step == -1) & (phase == settle))[-1]) if np.any(
        (step == -1) & (phase == settle)) else 0
    ref = pose[ref_i]
    withstood = {p["step"]: p["withstood"] for p in probes}
    rows, reason, failed = [], "", None
    ids = [-1] + list(range(len(plan.steps))) + [len(plan.steps)]
    for s in ids:
        sel = np.flatnonzero(step == s)
        if len(sel) == 0:
            continue
        a = max(int(sel[0]) - 1, 0)
        b = int(sel[-1])
        kind = "start" if s == -1 else ("hold" if s == len(plan.steps) else plan.steps[s]["kind"])
        f_ok = full[sel]
        row = {"index": s, "kind": kind, "duration_s": len(sel) * drec,
               "moved_mm": float(np.hypot(*(pose[b, :2] - pose[a, :2]))) * 1e3,
               "turned_deg": math.degrees(abs(math.remainder(pose[b, 2] - pose[a, 2], 2 * math.pi))),
               "min_force": float(force[sel][f_ok].min()) if f_ok.any() else None,
               "slip_mm": float((rec["slip_speed"][sel] * stick[sel]).sum(0).max() * drec) * 1e3,
               "lost_s": float((loaded[sel] < 2).sum() * drec) if s >= 0 else 0.0,
               "lost_run_s": _longest_run(loaded[sel] < 2) * drec if s >= 0 else 0.0,
               "penetration_mm": float(rec["penetration"][sel].max()) * 1e3,
               "withstood": withstood.get(s)}
        row["moved_rel"] = row["moved_mm"] / 1e3 / scene.size
        rows.append(row)
        if s >= 0 and not reason:
            far = np.hypot(*(pose[sel, :2] - ref[:2]).T) / scene.size
            turn = np.degrees(np.abs(np.remainder(pose[sel, 2] - ref[2] + np.pi, 2 * np.pi) - np.pi))
            where = f"step {s + 1} ({kind})" if s < len(plan.steps) else "the final hold"
            failed = s
            if row["lost_run_s"] > th.lost:
                reason = (f"in {where} fewer than two contacts carried load for "
                          f"{row['lost_run_s']:.3g} s (more than {th.lost:g} s)")
            elif far.max() > th.moved:
                reason = (f"in {where} the object moved {far.max():.3g} of its size from its pose "
                          f"after the start grasp (more than {th.moved:g})")
            elif turn.max() > th.turned:
                reason = (f"in {where} the object turned {turn.max():.3g} deg (more than "
                          f"{th.turned:g})")
            else:
                failed = None
    return SimResult(verdict="dropped" if reason else "held", reason=reason, steps=rows,
                     disturbances=list(probes), states=states, trajectory=traj, options=options,
                     sim_time=traj.duration, wall_time=wall, failed_step=failed)


def _longest_run(flags) -> int:
    """Length of the longest stretch of True values.

    Examples
    --------
    >>> _longest_run(np.array([1, 1, 0, 1, 1, 1, 0], bool))
    3
    """
    best = run = 0
    for f in flags.tolist():
        run = run + 1 if f else 0
        best = max(best, run)
    return best


def _world(fingers, scene):
    """Recorded joint positions → fingertip centres in the world."""
    out = np.array(fingers, float)
    out[..., 2] += scene.z_mid
    return out
