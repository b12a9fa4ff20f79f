"""The planar hand in the scene: its fingers' geometry in the world, joint targets, the torques.

A planar hand (:meth:`~icr_regrasp.hand.model.Hand.planar`, two-link fingers)
is placed in the scene with the object where the hand's kinematics puts it:
the palm frame's point ``b`` is the object-frame point
``(R(-θ)(b - t) - centroid) · scale`` for the object's pose ``(t, θ)`` in the
palm frame, so each finger's base body is rotated by ``-θ`` and its first
hinge angle is the hand's joint 1 (the absolute angle of link 1 in the palm
frame); joint 2 is relative to link 1, as in the hand.  Each finger is a base
on a vertical slide (it lifts the finger over the object between contacts),
two hinges with the hand's joint limits, two links of the hand's lengths and
the spherical fingertip at the end of link 2: the fingertip **is** the last
link's end.  Only the fingertips collide with the object.

Joint targets (:func:`joint_targets`): on every stretch where a finger works
in the object's plane (approach, press, align, release, retract) the
fingertip-centre targets are solved by the two-link inverse kinematics on one
elbow branch — the branch :meth:`Hand.ik` picks at the stretch's contact —
and must stay within reach and the joint limits: otherwise the plan cannot be
executed by the hand and the run's verdict is ``"unreachable"``.  Between two
such stretches the finger is lifted and its joints are interpolated (the
fingertip target there is the forward kinematics of those joints), so a
change of branch happens in the air.

The controller (:class:`HandDrive`) is the fingertip controller of the free
fingers (:mod:`~icr_regrasp.sim.run`) acting through the fingers' Jacobians:
the Cartesian force ``F`` (stiff along the path, compliant along the contact
normal, the squeeze pressed in) becomes the hinge torques ``Jᵀ F`` and the
slide force along ``z``; the motors are torque limited.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.errors import InvalidInputError

__all__ = ["HandGeometry", "hand_geometry", "joint_targets", "two_link_ik", "forward_tip",
           "HandDrive"]

_TWO_PI = 2 * math.pi


@dataclass(frozen=True)
class HandGeometry:
    """A two-link planar hand in the scene's world frame (metres, radians).

    Attributes
    ----------
    hand : Hand
        The hand (its :meth:`~icr_regrasp.hand.model.Hand.ik` picks the branches).
    bases : ndarray, shape (3, 2)
        Each finger's base (world, the object at its nominal pose at the origin).
    rotation : float
        Rotation of every base body (``-θ`` of the object's pose in the palm).
    links : ndarray, shape (3, 2)
        Link lengths (m).
    limits : tuple
        Per finger, per joint, ``(lo, hi)`` or None, as in the hand.
    """

    hand: object
    bases: np.ndarray
    rotation: float
    links: np.ndarray
    limits: tuple


def hand_geometry(hand, centroid, scale) -> HandGeometry:
    """The world geometry of a planar hand for an object frame ``(centroid, scale)``.

    Raises
    ------
    InvalidInputError
        Unless every finger has two links.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> P = ir.load_shape("builtin:rectangle")          # [0, 2] x [0, 1]
    >>> h = ir.Hand.planar(P, bases=[(1, -1), (3, 0.5), (1, 2)], links=[(1, 1)] * 3,
    ...                    link_collision=False)
    >>> g = hand_geometry(h, np.array([1.0, 0.5]), 0.05)
    >>> g.bases.round(3).tolist(), g.links[0].tolist()
    ([[0.0, -0.075], [0.1, 0.0], [0.0, 0.075]], [0.05, 0.05])
    """
    kin = hand.kinematics
    if any(len(ls) != 2 for ls in kin.links):
        raise InvalidInputError("only two-link fingers are simulated; the hand has a finger with "
                                f"links {[len(ls) for ls in kin.links]}")
    x, y, th = (float(v) for v in kin.pose)
    c, s = math.cos(-th), math.sin(-th)
    b = np.asarray(kin.bases, float) - [x, y]
    local = np.stack([c * b[:, 0] - s * b[:, 1], s * b[:, 0] + c * b[:, 1]], axis=1)
    return HandGeometry(hand=hand, bases=(local - centroid) * scale, rotation=-th,
                        links=np.asarray(kin.links, float) * scale, limits=tuple(kin.joint_limits))


def two_link_ik(geo, i, p, elbow):
    """Joint angles ``(q1, q2)`` of finger ``i`` (0-based) putting its tip at world points ``p``.

    ``elbow`` (+1 or -1) is the sign of ``q2``; NaN where ``p`` is out of reach.
    ``q1`` is the hand's joint 1 (in the palm frame), in (-π, π].

    Examples
    --------
    >>> g = HandGeometry(None, np.zeros((3, 2)), 0.0, np.ones((3, 2)), ((None, None),) * 3)
    >>> np.round(two_link_ik(g, 0, np.array([[1.0, 1.0]]), 1), 6).tolist()
    [[0.0, 1.570796]]
    """
    la, lb = geo.links[i]
    d = np.atleast_2d(np.asarray(p, float))[:, :2] - geo.bases[i]
    r2 = (d ** 2).sum(1)
    c = (r2 - la ** 2 - lb ** 2) / (2 * la * lb)
    ok = np.abs(c) <= 1.0 + 1e-12
    q2 = elbow * np.arccos(np.clip(c, -1.0, 1.0))
    phi = np.arctan2(d[:, 1], d[:, 0]) - np.arctan2(lb * np.sin(q2), la + lb * np.cos(q2))
    q1 = np.remainder(phi - geo.rotation + math.pi, _TWO_PI) - math.pi
    return np.where(ok[:, None], np.stack([q1, q2], axis=1), np.nan)


def forward_tip(geo, i, q):
    """Fingertip (world, ``(m, 2)``) of finger ``i`` for joint rows ``q`` ``(m, 2)``."""
    q = np.atleast_2d(q)
    la, lb = geo.links[i]
    a = q[:, 0] + geo.rotation
    return geo.bases[i] + np.stack([la * np.cos(a) + lb * np.cos(a + q[:, 1]),
                                    la * np.sin(a) + lb * np.sin(a + q[:, 1])], axis=1)


def _in_limits(q, lim):
    """Representatives of ``q`` within ``lim`` and whether they are inside."""
    if lim is None:
        return q, np.isfinite(q)
    lo, hi = lim
    rep = lo + np.mod(q - lo, _TWO_PI)
    return rep, np.isfinite(q) & (rep <= hi + 1e-12)


def joint_targets(geo, traj, lift_z, *, obstacle=None):
    """Joint targets of every finger along ``traj`` and the first sample it cannot follow.

    Parameters
    ----------
    geo : HandGeometry
    traj : Trajectory
        Its fingertip targets; those of lifted samples are replaced (in place)
        by the forward kinematics of the interpolated joints.
    lift_z : float
        The lifted height of the trajectory.
    obstacle : shapely geometry, optional
        The object's interior (world, nominal pose): a sample of a stretch in
        the object's plane whose links meet it cannot be followed either (the
        links would sweep through the object; tested exactly at every distinct
        joint sample of those stretches).

    Returns
    -------
    joints : ndarray, shape (K, 3, 2)
        ``q1, q2`` per sample and finger: within its limits, continuous in
        time (an unlimited joint is unwrapped).
    failure : None or (int, int, str)
        ``(sample, finger, why)`` of the first target the hand cannot reach on
        its branch.
    """
    K = len(traj)
    out = np.full((K, 3, 2), np.nan)
    failure = None
    for i in range(3):
        flat = np.abs(traj.target[:, i, 2]) < 1e-12
        runs = _runs(flat)
        for a, b in runs:
            q, why = _branch(geo, i, traj, a, b)
            out[a:b, i] = q
            if why is not None:
                bad = a + int(np.flatnonzero(~np.all(np.isfinite(q), axis=1))[0])
                if failure is None or bad < failure[0]:
                    failure = (bad, i + 1, why)
                out[a:b, i] = np.where(np.isfinite(q), q, _first_finite(q))
        if obstacle is not None and runs:
            hit = _link_hit(geo, i, out[:, i], runs, obstacle)
            if hit is not None and (failure is None or hit[0] < failure[0]):
                failure = (hit[0], i + 1, hit[1])
        _fill_lifted(geo, i, out[:, i], runs, traj, lift_z)
        for j in range(2):                       # an unlimited joint turns on, not back by 2π
            if geo.limits[i] is None or geo.limits[i][j] is None:
                out[:, i, j] = np.unwrap(out[:, i, j])
    return out, failure


def _link_hit(geo, i, q, runs, obstacle):
    """``(sample, why)`` of the first in-plane sample of finger ``i`` whose links meet the
    object, or None.
    """
    import shapely

    idx = np.concatenate([np.arange(a, b) for a, b in runs])
    idx = idx[np.all(np.isfinite(q[idx]), axis=1)]
    if not len(idx):
        return None
    rows, first = np.unique(q[idx], axis=0, return_index=True)     # holds repeat their joints
    la = geo.links[i][0]
    a = rows[:, 0] + geo.rotation
    elbow = geo.bases[i] + la * np.stack([np.cos(a), np.sin(a)], axis=1)
    tip = forward_tip(geo, i, rows)
    base = np.broadcast_to(geo.bases[i], elbow.shape)
    for j, (p0, p1) in enumerate(((base, elbow), (elbow, tip))):
        meet = shapely.intersects(shapely.linestrings(np.stack([p0, p1], axis=1)), obstacle)
        if meet.any():
            k = int(idx[first[meet]].min())
            return k, f"link {j + 1} would sweep through the object"
    return None


def _runs(flags):
    idx = np.flatnonzero(np.diff(np.r_[0, flags.astype(int), 0]))
    return list(zip(idx[0::2].tolist(), idx[1::2].tolist(), strict=True))


def _branch(geo, i, traj, a, b):
    """Joints of samples ``a:b`` of finger ``i`` on the branch Hand.ik picks at its contact."""
    u = traj.u[a:b, i]
    known = np.flatnonzero(np.isfinite(u))
    ref = traj.u[a + known[0], i] if len(known) else np.nan
    sol = geo.hand.ik(i + 1, float(ref)) if np.isfinite(ref) else None
    nan = np.full((b - a, 2), np.nan)
    if sol is None:
        return nan, (f"the hand's inverse kinematics has no solution at arc length {ref:.6g}"
                     if np.isfinite(ref) else "no contact to choose a branch by")
    elbow = 1.0 if math.remainder(sol[1], _TWO_PI) >= 0 else -1.0
    q = two_link_ik(geo, i, traj.target[a:b, i], elbow)
    ok = np.all(np.isfinite(q), axis=1)
    for j in range(2):
        q[:, j], inside = _in_limits(q[:, j], geo.limits[i][j] if geo.limits[i] else None)
        ok &= inside
    q[~ok] = np.nan
    if ok.all():
        return q, None
    return q, ("a fingertip target leaves the finger's reach or joint limits on the branch "
               f"(elbow {'+' if elbow > 0 else '-'}) of its contact")


def _first_finite(q):
    good = q[np.all(np.isfinite(q), axis=1)]
    return good[0] if len(good) else np.zeros(2)


def _fill_lifted(geo, i, q, runs, traj, lift_z):
    """Joints of lifted samples: held at the ends of the stretches, interpolated when fully up."""
    K = len(q)
    if not runs:
        rest = np.array([math.atan2(-geo.bases[i][1], -geo.bases[i][0]) - geo.rotation, 0.5])
        q[:] = rest
    else:
        edges = [(0, runs[0][0], None, q[runs[0][0]])]
        edges += [(runs[j][1], runs[j + 1][0], q[runs[j][1] - 1], q[runs[j + 1][0]])
                  for j in range(len(runs) - 1)]
        edges.append((runs[-1][1], K, q[runs[-1][1] - 1], None))
        for a, b, qa, qb in edges:
            if b <= a:
                continue
            qa = qb if qa is None else qa
            qb = qa if qb is None else qb
            up = np.flatnonzero(np.abs(traj.target[a:b, i, 2] - lift_z) < 1e-9)
            q[a:b] = qa
            if len(up):
                lo, hi = a + up[0], a + up[-1] + 1
                s = np.linspace(0.0, 1.0, hi - lo)[:, None]
                q[lo:hi] = qa + s * _joint_delta(geo, i, qa, qb)
                q[hi:b] = qb
    lifted = np.abs(traj.target[:, i, 2]) >= 1e-12
    traj.target[lifted, i, :2] = forward_tip(geo, i, q[lifted])


def _joint_delta(geo, i, qa, qb):
    """``qb - qa`` the way round that stays within each joint's limit (the short way if none)."""
    d = np.asarray(qb, float) - qa
    for j in range(2):
        if geo.limits[i] is None or geo.limits[i][j] is None:
            d[j] = math.remainder(d[j], _TWO_PI)
    return d


class HandDrive:
    """Reads the fingertips of a planar hand and maps Cartesian forces to its motors."""

    def __init__(self, mujoco, model, geo):
        self.geo = geo
        jid = [[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"f{f}{a}") for a in "zab"]
               for f in (1, 2, 3)]
        self.qadr = [[int(model.jnt_qposadr[j]) for j in row] for row in jid]
        self.vadr = [[int(model.jnt_dofadr[j]) for j in row] for row in jid]
        self.links = geo.links.tolist()
        self.bases = geo.bases.tolist()
        self.rot = float(geo.rotation)

    def set_joints(self, data, joints, z):
        """Put the fingers at joint rows ``joints`` (3, 2) and lift ``z`` (3,)."""
        for i in range(3):
            qz, qa, qb = self.qadr[i]
            data.qpos[qz], data.qpos[qa], data.qpos[qb] = z[i], joints[i][0], joints[i][1]

    def tips(self, q, v):
        """Per finger ``(x, y, z, vx, vy, vz, jacobian terms)`` from plain lists ``q``, ``v``."""
        out = []
        for i in range(3):
            qz, qa, qb = self.qadr[i]
            vz, va, vb = self.vadr[i]
            la, lb = self.links[i]
            a = q[qa] + self.rot
            ab = a + q[qb]
            ca, sa, cab, sab = math.cos(a), math.sin(a), math.cos(ab), math.sin(ab)
            j11, j12 = -la * sa - lb * sab, -lb * sab     # d(x)/d(q1, q2)
            j21, j22 = la * ca + lb * cab, lb * cab       # d(y)/d(q1, q2)
            bx, by = self.bases[i]
            x, y = bx + la * ca + lb * cab, by + la * sa + lb * sab
            out.append((x, y, q[qz], j11 * v[va] + j12 * v[vb], j21 * v[va] + j22 * v[vb], v[vz],
                        (j11, j12, j21, j22)))
        return out

    def torques(self, tips, forces):
        """Motor commands (slide force, two hinge torques per finger) for fingertip forces."""
        ctrl = []
        for (_, _, _, _, _, _, (j11, j12, j21, j22)), (fx, fy, fz) in zip(tips, forces, strict=True):
            ctrl += (fz, j11 * fx + j21 * fy, j12 * fx + j22 * fy)
        return ctrl
