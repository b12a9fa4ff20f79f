"""Run a plan in MuJoCo: the fingertip controller, the recording and the disturbance probes.

:func:`simulate_plan` is the entry point: it builds the scene
(:mod:`~icr_regrasp.sim.scene`) and the trajectory
(:mod:`~icr_regrasp.sim.trajectory`), steps the simulation with the controller
below, probes the two-finger grasp after each switch with disturbance pulses,
and measures the run (:mod:`~icr_regrasp.sim.metrics`).

The controller, per finger and per step (``docs/simulation.md``):

* a finger in **position** mode follows its target with stiffness ``kp`` (N/m,
  critically damped for the fingertip's mass);
* a **pressing** finger has the same stiffness along the contact's tangent and
  out of the plane, and a softer spring ``kp_normal`` along the inward normal
  whose target lies ``squeeze / kp_normal`` inside the surface: at rest it
  presses with the squeeze (a compliant fingertip; the actuators are force
  limited, :func:`~icr_regrasp.sim.scene.build_scene`'s ``force_limit``);
* targets are object-frame points mapped to the world by a pose: in **open
  loop** always the object's nominal pose (where it starts, at the origin); in
  **closed loop** the measured pose for fingers that move to or along the
  object, and the nominal pose for fingers that hold it (so the hand holds the
  object where it should be); after an align the nominal pose becomes the pose
  the align left the object in.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..core.errors import InvalidInputError
from ..hand.model import Hand
from ..io.plan import Plan, read_plan
from ..io.shapefiles import load_shape
from .config import SimConfig
from .hand import HandDrive, joint_targets
from .metrics import SimResult, measure
from .scene import FINGERS, build_scene, import_mujoco
from .trajectory import PHASES, lift_height, plan_trajectory

__all__ = ["simulate_plan", "default_squeeze", "DISTURBANCE", "GAINS", "RECORD_EVERY",
           "check_plan_shape", "check_sim_hand", "unreachable"]

GAINS = {"kp": 3000.0, "kp_normal": 300.0}
"""Controller stiffnesses (N/m): position and tangential ``kp``, normal ``kp_normal``."""

RECORD_EVERY = 5
"""States are recorded every this many simulation steps (5 ms at the default step)."""

DISTURBANCE = {"first": 0.05, "growth": 1.5, "levels": 10, "pulse": 0.05, "recover": 0.15}
"""Disturbance pulses: magnitudes ``first * growth**j`` (× squeeze) for ``j < levels``, each
a ``pulse`` s long followed by ``recover`` s without it."""


def default_squeeze(scene) -> float:
    """The squeeze used when none is given (N).

    ``vertical``: twice the holding threshold ``m g / (2 μ)``; ``palm``: half
    the align-window limit ``μ_p m g / (2 μ)`` (aligns slide without dragging).

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sc = build_scene(ir.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]]), mu=0.5, support="vertical")
    >>> round(default_squeeze(sc), 4)
    1.962
    """
    w = scene.weight
    if scene.support == "vertical":
        return 2.0 * w / (2.0 * scene.mu)
    return 0.5 * scene.mu_palm * w / (2.0 * scene.mu)


def object_interior(scene):
    """The object's interior at its nominal pose (world, metres), shrunk by the polygon's
    length tolerance: what a planar hand's links must not enter.
    """
    import shapely

    P = scene.polygon
    eps = P.tolerance.length(P.perimeter) * scene.scale
    return shapely.Polygon((P.vertices - scene.centroid) * scene.scale).buffer(-eps)


def check_plan_shape(polygon, plan) -> None:
    """Refuse a plan made for another shape (its perimeter differs from the shape's).

    Raises
    ------
    InvalidInputError
        If the perimeters differ by more than the length tolerance.
    """
    L = polygon.perimeter
    if abs(plan.perimeter - L) > polygon.tolerance.length(L) * 1e3:
        raise InvalidInputError(
            f"the plan was made for a shape of perimeter {plan.perimeter:.6g}, not for "
            f"{polygon.name!r} (perimeter {L:.6g})")


def simulate_plan(polygon, plan, *, hand=None, support="palm", squeeze=None, noise=0.0, seed=0,
                  config=None) -> SimResult:
    """Execute ``plan`` on ``polygon`` in MuJoCo and measure whether the hand holds the object.

    Parameters
    ----------
    polygon : Polygon or str
        The shape (or a spec for :func:`~icr_regrasp.io.shapefiles.load_shape`).
    plan : Plan, dict, str
        The plan (validated with :func:`~icr_regrasp.io.plan.read_plan`).
    hand : Hand, optional
        A two-link planar hand (:meth:`~icr_regrasp.hand.model.Hand.planar`):
        its fingers carry the fingertips, joint targets from :meth:`Hand.ik`
        on one branch per contact (:mod:`~icr_regrasp.sim.hand`).  None or a
        free hand: free fingertips.  A plan the hand cannot follow gets the
        verdict ``"unreachable"`` (nothing is simulated).
    support : {"palm", "vertical"}
    squeeze : float, optional
        Normal force of each holding finger (N); default :func:`default_squeeze`.
    noise : float
        Placement noise ``σ/L`` (see :func:`~icr_regrasp.sim.trajectory.plan_trajectory`).
    seed : int
        Seeds the placement noise and the disturbance directions: the same
        inputs and seed give identical results.
    config : SimConfig, optional
        The physical set-up and the controller
        (:class:`~icr_regrasp.sim.config.SimConfig`: fingertip friction
        ``mu`` — default ``tan`` of the plan's half-angle — and ``mu_ratio``,
        palm friction, size, thickness, density, fingertip radius, step, force
        limit, align speed, stand-off, closed or open loop, disturbance
        probes, the verdict's thresholds); default ``SimConfig()``.

    Returns
    -------
    SimResult

    Raises
    ------
    InvalidInputError
        For a plan made for another shape, an arcs hand that is not free, a
        planar hand of another shape, a negative or non-finite squeeze or noise.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sq = ir.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])
    >>> plan = ir.Plan(4.0, 20.0, "fewest", {"1": 0.5, "2": 2.5}, {"u": 0.5, "w": 2.5}, None, [])
    >>> r = simulate_plan(sq, plan, support="vertical", config=ir.SimConfig(disturb=False))
    >>> r.held, r.verdict
    (True, 'held')
    """
    cfg = config or SimConfig()
    polygon = load_shape(polygon)
    plan = read_plan(plan) if not isinstance(plan, Plan) else plan
    check_plan_shape(polygon, plan)
    hand = check_sim_hand(polygon, hand)
    mu = cfg.mu_ratio * (math.tan(math.radians(plan.half_angle_deg)) if cfg.mu is None else cfg.mu)
    noise = _finite("noise", noise, zero=True)
    scene = build_scene(polygon, mu=mu, support=support, config=cfg, hand=hand)
    if squeeze is None:
        squeeze = default_squeeze(scene)
    squeeze = _finite("squeeze", squeeze)
    if squeeze >= cfg.force_limit:
        raise InvalidInputError(f"squeeze {squeeze:g} N must be below the actuators' force limit "
                                f"{cfg.force_limit:g} N")
    rng = np.random.default_rng([int(seed), 0])
    traj = plan_trajectory(scene, plan, squeeze=squeeze, speed=cfg.speed, standoff=cfg.standoff,
                           noise=noise, rng=rng)
    options = {"support": scene.support, "mu": scene.mu, "mu_palm": scene.mu_palm,
               "squeeze": squeeze, "noise": noise, "seed": int(seed),
               "closed_loop": bool(cfg.closed_loop), "speed": cfg.speed, "size": scene.size,
               "thickness": scene.thickness, "density": scene.density, "mass": scene.mass,
               "radius": scene.radius, "standoff": cfg.standoff, "timestep": cfg.timestep,
               "num_parts": scene.num_parts, "gains": dict(GAINS), "config": cfg.to_dict(),
               "hand": "free" if scene.hand is None else "planar"}
    if scene.hand is not None:
        traj.joints, failure = joint_targets(scene.hand, traj, lift_height(scene),
                                             obstacle=object_interior(scene))
        if failure is not None:
            return unreachable(plan, traj, failure, options)
    rec, probes, wall = _simulate(scene, traj, closed_loop=bool(cfg.closed_loop),
                                  disturb=bool(cfg.disturb),
                                  rng=np.random.default_rng([int(seed), 1]), squeeze=squeeze)
    return measure(scene, plan, traj, rec, probes, options=options, wall=wall,
                   thresholds=cfg.thresholds)


def check_sim_hand(polygon, hand):
    """The hand a run simulates: None (free fingertips) or a two-link planar hand of ``polygon``.

    Raises
    ------
    InvalidInputError
        For an arcs hand that is not free (it has reach arcs but no links),
        or a planar hand made for another shape.
    """
    if hand is None:
        return None
    if not isinstance(hand, Hand):
        raise InvalidInputError(f"hand must be a Hand, got {type(hand).__name__}")
    if hand.kind != "planar":
        if hand.is_free:
            return None
        raise InvalidInputError("an arcs hand (reach arcs, no links) cannot be simulated: use free "
                                "fingers (no hand) or a planar hand (Hand.planar)")
    L = polygon.perimeter
    if abs(hand.perimeter - L) > polygon.tolerance.length(L) * 1e3:
        raise InvalidInputError(f"the planar hand was made for a shape of perimeter "
                                f"{hand.perimeter:.6g}, not for {polygon.name!r} (perimeter {L:.6g})")
    return hand


def unreachable(plan, traj, failure, options) -> SimResult:
    """The result of a plan the planar hand cannot follow (nothing is simulated).

    The verdict is ``"unreachable"``; the reason names the step, its kind and
    the finger (:func:`~icr_regrasp.sim.hand.joint_targets`).
    """
    k, finger, why = failure
    s = int(traj.step[k])
    kind = "the start grasp" if s < 0 else (
        "the final hold" if s >= len(plan.steps) else f"step {s + 1} ({plan.steps[s]['kind']})")
    reason = f"the hand cannot follow {kind}: finger {finger}: {why}"
    return SimResult(verdict="unreachable", reason=reason, steps=[], disturbances=[], states={},
                     trajectory=traj, options=options, sim_time=0.0, wall_time=0.0,
                     failed_step=s)


# ---------------------------------------------------------------- the loop
def _finite(name, value, *, zero=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not zero):
        what = "a finite number >= 0" if zero else "a finite positive number"
        raise InvalidInputError(f"{name} must be {what}, got {value!r}")
    return v


class _Sim:
    """The model, its data, the index arrays and the controller."""

    def __init__(self, scene, closed_loop):
        mujoco = import_mujoco()
        self.mj = mujoco
        self.m = scene.model()
        self.d = mujoco.MjData(self.m)
        self.sc, self.closed = scene, closed_loop
        m = self.m
        self.drive = None if scene.hand is None else HandDrive(mujoco, m, scene.hand)
        names = "xyz" if self.drive is None else "zab"
        jid = [[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"f{f}{a}") for a in names]
               for f in FINGERS]
        self.fq = np.array([[m.jnt_qposadr[j] for j in row] for row in jid])
        self.fv = np.array([[m.jnt_dofadr[j] for j in row] for row in jid])
        self.fq_list, self.fv_list = self.fq.tolist(), self.fv.tolist()
        self.palm = scene.support == "palm"
        self.body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
        self.tips = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"tip{f}") for f in FINGERS])
        self.g0 = np.array(m.opt.gravity)
        self.gscale = None
        mf = scene.options["finger_mass"]
        self.kp, self.kn = GAINS["kp"], GAINS["kp_normal"]
        self.kd, self.kdn = 2 * math.sqrt(self.kp * mf), 2 * math.sqrt(self.kn * mf)
        self.flim = scene.options["force_limit"]
        self.nominal = (0.0, 0.0, 0.0)

    def pose(self):
        q = self.d.qpos
        if self.palm:
            w, x, y, z = q[3:7]
            return np.array([q[0], q[1], math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))])
        return np.array(q[0:3])

    def twist(self):
        v = self.d.qvel
        return np.array([v[0], v[1], v[5]]) if self.palm else np.array(v[0:3])

    def set_gravity(self, s):
        if s != self.gscale:
            self.m.opt.gravity[:] = self.g0 * s
            self.gscale = s

    def tip_states(self, q, v):
        """Per finger ``(x, y, z, vx, vy, vz, …)`` of the fingertip centre (world, z from the mid-plane)."""
        if self.drive is not None:
            return self.drive.tips(q, v)
        return [(q[a], q[b], q[c], v[va], v[vb], v[vc])
                for (a, b, c), (va, vb, vc) in zip(self.fq_list, self.fv_list, strict=True)]

    def tip_arrays(self):
        """Fingertip centres and velocities, arrays (3, 3) each."""
        st = np.array([t[:6] for t in self.tip_states(self.d.qpos.tolist(), self.d.qvel.tolist())])
        return st[:, :3], st[:, 3:]

    def control(self, traj, k):
        """Actuator forces for sample ``k`` of the trajectory (plain floats: this runs every step)."""
        d = self.d
        q, v = d.qpos.tolist(), d.qvel.tolist()
        tips = self.tip_states(q, v)
        if self.palm:
            w, x, y, z = q[3:7]
            meas = (q[0], q[1], math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
        else:
            meas = (q[0], q[1], q[2])
        nom = self.nominal
        closed = self.closed
        tgt, nl = traj.target[k].tolist(), traj.normal[k].tolist()
        hold, press, sq = traj.holding[k].tolist(), traj.press[k].tolist(), traj.squeeze[k].tolist()
        cm, sm = math.cos(meas[2]), math.sin(meas[2])
        cN, sN = math.cos(nom[2]), math.sin(nom[2])
        cn, sn = (cm, sm) if closed else (cN, sN)          # the contact normals' frame
        kp, kd, kn, kdn, lim = self.kp, self.kd, self.kn, self.kdn, self.flim
        out = []
        for i in range(3):
            ref, c, s = (meas, cm, sm) if closed and not hold[i] else (nom, cN, sN)
            tx, ty, tz = tgt[i]
            wx = ref[0] + c * tx - s * ty
            wy = ref[1] + s * tx + c * ty
            px, py, pz, vx, vy, vz = tips[i][:6]
            ex, ey, ez = wx - px, wy - py, tz - pz
            fx, fy, fz = kp * ex - kd * vx, kp * ey - kd * vy, kp * ez - kd * vz
            if press[i]:
                nx, ny = cn * nl[i][0] - sn * nl[i][1], sn * nl[i][0] + cn * nl[i][1]
                en = ex * nx + ey * ny + sq[i] / kn         # the target pressed in by squeeze / kn
                fn = kn * en - kdn * (vx * nx + vy * ny) - (fx * nx + fy * ny)
                fx, fy = fx + fn * nx, fy + fn * ny
            norm = math.sqrt(fx * fx + fy * fy + fz * fz)
            if norm > lim:
                fx, fy, fz = fx * lim / norm, fy * lim / norm, fz * lim / norm
            out.append((fx, fy, fz))
        d.ctrl[:] = [c for f in out for c in f] if self.drive is None else self.drive.torques(tips, out)

    def finger_contacts(self):
        """Normal force (N) on each fingertip and the largest penetration (m) of any contact."""
        d = self.d
        nf = np.zeros(3)
        n = d.ncon
        if n == 0:
            return nf, 0.0
        con = d.contact
        geom = np.asarray(con.geom[:n])
        addr = np.asarray(con.efc_address[:n])
        efc = np.r_[np.asarray(d.efc_force), 0.0]          # a contact left out of the solve: 0
        force = efc[np.where(addr >= 0, addr, -1)]
        for i, tip in enumerate(self.tips):
            hit = (geom[:, 0] == tip) | (geom[:, 1] == tip)
            nf[i] = float(force[hit].sum())
        pen = float(max(0.0, -np.min(np.asarray(con.dist[:n]))))   # contacts within the margin: > 0
        return nf, pen

    def slip_speed(self, traj, k):
        """Tangential speed of each fingertip relative to the object's surface under it (m/s)."""
        p = self.pose()
        tw = self.twist()
        pos, vel = self.tip_arrays()
        pos, vel = pos[:, :2], vel[:, :2]
        r = pos - p[None, :2]
        vo = tw[None, :2] + tw[2] * np.stack([-r[:, 1], r[:, 0]], axis=1)
        rel = vel - vo
        c, s = math.cos(p[2]), math.sin(p[2])
        nl = traj.normal[k]
        n = np.stack([c * nl[:, 0] - s * nl[:, 1], s * nl[:, 0] + c * nl[:, 1]], axis=1)
        rel = rel - (rel * n).sum(1)[:, None] * n
        return np.linalg.norm(rel, axis=1)


def _simulate(scene, traj, *, closed_loop, disturb, rng, squeeze):
    sim = _Sim(scene, closed_loop)
    mj, m, d = sim.mj, sim.m, sim.d
    # the fingers start at their first targets
    if sim.drive is None:
        d.qpos[sim.fq] = traj.target[0]
    else:
        sim.drive.set_joints(d, traj.joints[0], traj.target[0, :, 2])
    mj.mj_forward(m, d)
    K = len(traj)
    nrec = (K + RECORD_EVERY - 1) // RECORD_EVERY
    rec = {"k": np.zeros(nrec, int), "pose": np.zeros((nrec, 3)), "fingers": np.zeros((nrec, 3, 3)),
           "force": np.zeros((nrec, 3)), "qpos": np.zeros((nrec, 3, 3)),
           "slip_speed": np.zeros((nrec, 3)), "penetration": np.zeros(nrec)}
    probes = []
    probe_at = dict(traj.probes) if disturb else {}
    wall = time.perf_counter()
    align = PHASES.index("align")
    j = 0
    for k in range(K):
        sim.set_gravity(float(traj.gravity[k]))
        sim.control(traj, k)
        mj.mj_step(m, d)
        if closed_loop and k + 1 < K and (traj.phase[k] == align) != (traj.phase[k + 1] == align):
            if traj.phase[k + 1] == align:
                before = sim.pose()
            else:                       # the nominal pose moves by what the align did to the object
                x, y, th = sim.nominal
                dx, dy, dth = sim.pose() - before
                sim.nominal = (x + dx, y + dy, th + dth)
        if k % RECORD_EVERY == 0:
            f, pen = sim.finger_contacts()
            rec["k"][j] = k
            rec["pose"][j] = sim.pose()
            rec["fingers"][j] = sim.tip_arrays()[0]
            rec["qpos"][j] = d.qpos[sim.fq]
            rec["force"][j] = f
            rec["slip_speed"][j] = sim.slip_speed(traj, k)
            rec["penetration"][j] = pen
            j += 1
        if k in probe_at:
            probes.append(_probe(sim, traj, k, probe_at[k], rng, squeeze))
    return rec, probes, time.perf_counter() - wall


def _probe(sim, traj, k, step, rng, squeeze):
    """Pulses of growing magnitude on a copy of the state at sample ``k``; the run goes on unchanged."""
    mj, m, d = sim.mj, sim.m, sim.d
    spec = mj.mjtState.mjSTATE_INTEGRATION
    saved = np.empty(mj.mj_stateSize(m, spec))
    mj.mj_getState(m, d, saved, spec)
    nominal = sim.nominal
    dt = m.opt.timestep
    rho = sim.sc.size / 2
    tol_pos, tol_rot = 0.01 * sim.sc.size, math.radians(1.0)
    cfg = DISTURBANCE
    best, tried = 0.0, []
    for j in range(cfg["levels"]):
        level = cfg["first"] * cfg["growth"] ** j
        w = rng.normal(size=3)
        w /= np.linalg.norm(w)
        mj.mj_setState(m, d, saved, spec)
        before = sim.pose()
        wrench = np.zeros(6)
        wrench[0:2] = level * squeeze * w[:2]
        wrench[5] = level * squeeze * w[2] * rho
        for i in range(int(round((cfg["pulse"] + cfg["recover"]) / dt))):
            d.xfrc_applied[sim.body] = wrench if i * dt < cfg["pulse"] else 0.0
            sim.control(traj, k)
            mj.mj_step(m, d)
        d.xfrc_applied[sim.body] = 0.0
        after = sim.pose()
        f, _ = sim.finger_contacts()
        moved = float(np.hypot(*(after[:2] - before[:2])))
        turned = abs(math.remainder(after[2] - before[2], 2 * math.pi))
        ok = moved <= tol_pos and turned <= tol_rot and int((f > 0.1 * squeeze).sum()) >= 2
        tried.append({"level": level, "direction": w.tolist(), "moved_mm": moved * 1e3,
                      "turned_deg": math.degrees(turned), "withstood": ok})
        if not ok:
            break
        best = level
    mj.mj_setState(m, d, saved, spec)
    sim.nominal = nominal
    return {"step": int(step), "sample": int(k), "withstood": best, "pulses": tried}
