"""Planar kinematics of a hand: fingertip workspaces, inverse kinematics, link collisions.

The computations behind :meth:`icr_regrasp.hand.model.Hand.planar`: the closed-form
annulus arcs of each fingertip's workspace on the boundary, the analytic
inverse kinematics of two-link chains (a redundant first joint sampled for
three links), joint limits, link–object collisions tested with shapely, the
closed-form "knots" where reachability may change, and the bracketing that
turns point-wise reachability into arcs rounded inward.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from ..core.cancel import checkpoint
from ..core.errors import InvalidInputError
from ..core.validate import finite_number
from .tips import tip_path

__all__ = ["FINGERS", "IK_REFINE", "PlanarChains", "PlanarKinematics", "annulus_arcs",
           "bracket", "check_kinematics"]

FINGERS = (1, 2, 3)
"""The names of the three fingers."""

_TWO_PI = 2.0 * math.pi
IK_REFINE = 9
"""``Hand.ik`` samples a redundant joint 9 times as densely as the reach computation."""

@dataclass(frozen=True)
class PlanarKinematics:
    """The kinematic description of a planar hand (kept so that it can be drawn and re-checked).

    Attributes
    ----------
    pose : tuple of float
        ``(x, y, theta)``: the object is rotated by ``theta`` (radians) about
        the origin, then translated by ``(x, y)``, into the palm frame.
    bases : tuple of (float, float)
        The base of each finger in the palm frame.
    links : tuple of tuple of float
        The link lengths of each finger (two or three links).
    joint_limits : tuple
        Per finger, per joint, ``(lo, hi)`` in radians or ``None`` (no limit).
        Joint 1 is the absolute angle of link 1 from the palm's x axis; each
        later joint is the angle of its link relative to the previous link.
    link_collision : bool
        Whether the links must stay out of the object's interior.
    resolution : int
        Grid cells per perimeter used to bracket the endpoints of R_f that
        joint limits and collisions add.
    redundancy_samples : int
        Samples of the first joint per branch in the inverse kinematics of a
        three-link finger.
    tip_radius : float
        The fingertip disc's radius: touching at ``p(u)`` the chain ends at
        ``p(u) + r·n_out`` (:mod:`~icr_regrasp.hand.tips`); 0: a point tip.
    """

    pose: tuple
    bases: tuple
    links: tuple
    joint_limits: tuple
    link_collision: bool
    resolution: int
    redundancy_samples: int
    tip_radius: float = 0.0

    @property
    def needs_bracketing(self) -> bool:
        """True when joint limits or link collisions may cut the workspace annuli."""
        limited = any(lim is not None for fl in self.joint_limits for lim in fl)
        return bool(self.link_collision or limited)



class PlanarChains:
    """The three fingers of a planar hand acting on the object placed in the palm frame.

    Parameters
    ----------
    kin : PlanarKinematics
    palm : Polygon
        The object in the palm frame.
    shrunk : shapely geometry
        The object's interior shrunk by the tolerance (prepared), for link collisions.
    eps : float
        The length tolerance.
    """

    def __init__(self, kin, palm, shrunk, eps):
        self.kin = kin
        self.palm = palm
        self.tip = tip_path(palm, kin.tip_radius)     # where the chain ends when touching
        self.shrunk = shrunk
        self.eps = float(eps)

    def forward(self, f, q) -> np.ndarray:
        """Joint positions (J + 1, 2) of finger ``f`` for one angle row ``q``."""
        return self.chain_points(f, np.asarray(q, dtype=float)[None, :])[0]

    def ik(self, f, u):
        """The best admissible joint solution at arc length ``u`` (see ``Hand.ik``), or None."""
        p = self.tip.point_at(np.array([u]))
        cand, ok, margin = self.candidates(f, p, refine=IK_REFINE)
        order = np.argsort(-np.where(ok[0], margin[0], -np.inf), kind="stable")
        order = order[ok[0, order]]
        if not len(order):
            return None
        q = cand[0, order]
        if self.kin.link_collision:
            step = 32  # candidates tested together, best margin first
            for k in range(0, len(q), step):
                clear = np.flatnonzero(self.clear(f, q[k:k + step]))
                if len(clear):
                    return tuple(float(a) for a in q[k + clear[0]])
            return None
        return tuple(float(a) for a in q[0])

    def ik_exists(self, f, u) -> np.ndarray:
        """Whether :meth:`ik` finds a solution at each arc length of ``u`` (vectorised).

        The same candidates as :meth:`ik` (``refine=IK_REFINE``) and the same test; a
        point is reachable when any candidate within the limits is collision-free,
        which does not depend on the order the candidates are tried in.  The
        collision tests run for all points at once, best margins first, in growing
        batches of columns (most points are settled by their first candidates).
        """
        u = np.asarray(u, dtype=float).reshape(-1)
        if not len(u):
            return np.zeros(0, dtype=bool)
        p = self.tip.point_at(u)
        cand, ok, margin = self.candidates(f, p, refine=IK_REFINE)
        if not self.kin.link_collision:
            return ok.any(axis=1)
        order = np.argsort(-np.where(ok, margin, -np.inf), axis=1, kind="stable")
        ok = np.take_along_axis(ok, order, axis=1)
        found = np.zeros(len(u), dtype=bool)
        C = cand.shape[1]
        c0, step = 0, 2
        while c0 < C:
            checkpoint()
            rows, cols = np.nonzero(ok[:, c0:c0 + step] & ~found[:, None])
            if not len(rows):
                if not (ok[:, c0:] & ~found[:, None]).any():
                    break
            else:
                q = cand[rows, order[rows, c0 + cols]]
                found[rows[self.clear(f, q)]] = True
            c0, step = c0 + step, min(2 * step, 32)
        return found

    def annulus(self, f):
        """The arcs where the fingertip of ``f`` is within its workspace annulus."""
        links = self.kin.links[f - 1]
        r_max = float(sum(links))
        r_min = max(0.0, 2 * max(links) - r_max)
        return annulus_arcs(self.tip, np.asarray(self.kin.bases[f - 1], float), r_min, r_max,
                            self.eps)

    def bracketed(self, f, arcs):
        """The reachable parts of ``arcs`` (joint limits, collisions): bracketed, rounded inward."""
        return bracket(lambda u: self.feasible(f, u), arcs, self.palm.perimeter / self.kin.resolution,
                       self.eps, self.knots(f))

    def candidates(self, f, p, refine=1):
        """Candidate joint solutions for tip targets ``p`` (m, 2).

        ``refine`` (odd) multiplies the samples of a redundant first joint; the
        refined samples include the unrefined ones, so a point found reachable
        without refinement is found reachable with it.

        Returns ``(angles (m, C, J), ok (m, C), margin (m, C))``: ok means
        finite and within the joint limits; angles are mapped into the limits.
        """
        kin = self.kin
        links = kin.links[f - 1]
        lim = kin.joint_limits[f - 1]
        b = np.asarray(kin.bases[f - 1])
        eps = self.eps
        if len(links) == 2:
            phi1, q2 = _two_link(b[None, :], p, links[0], links[1], eps)   # (m, 2)
            cand = np.stack([phi1, q2], axis=-1)
        else:
            l1, l2, l3 = links
            d = p - b
            r = np.hypot(d[:, 0], d[:, 1])
            phi = np.arctan2(d[:, 1], d[:, 0])
            rho_hi, rho_lo = l2 + l3, abs(l2 - l3)
            with np.errstate(divide="ignore", invalid="ignore"):
                clo = (r ** 2 + l1 ** 2 - rho_hi ** 2) / (2 * r * l1)
                chi = (r ** 2 + l1 ** 2 - rho_lo ** 2) / (2 * r * l1)
            slack = eps / np.maximum(r, eps)
            valid = (clo <= 1 + slack) & (chi >= -1 - slack)
            d0 = np.arccos(np.clip(chi, -1, 1))
            d1 = np.arccos(np.clip(clo, -1, 1))
            K = kin.redundancy_samples * refine
            t = np.concatenate([[0.0, 1.0], (np.arange(K) + 0.5) / K])
            pieces = []
            for sgn in (1.0, -1.0):
                lo_, hi_ = (phi + d0, phi + d1) if sgn > 0 else (phi - d1, phi - d0)
                for lo, hi in _clip_to_limit(lo_, hi_, lim[0]):
                    q1 = lo[:, None] + (hi - lo)[:, None] * t[None, :]
                    q1 = np.where((valid & (hi >= lo))[:, None], q1, np.nan)
                    pieces.append(q1)
            q1 = np.concatenate(pieces, axis=1)                       # (m, S)
            m, S = q1.shape
            w = b[None, None, :] + l1 * np.stack([np.cos(q1), np.sin(q1)], axis=-1)
            phi2, q3 = _two_link(w.reshape(-1, 2), np.repeat(p, S, axis=0), l2, l3, eps)
            phi2, q3 = phi2.reshape(m, S, 2), q3.reshape(m, S, 2)
            q1b = np.broadcast_to(q1[:, :, None], phi2.shape)
            cand = np.stack([q1b, phi2 - q1b, q3], axis=-1).reshape(m, 2 * S, 3)
        ok = np.all(np.isfinite(cand), axis=-1)
        margin = np.full(ok.shape, np.inf)
        out = np.empty_like(cand)
        for j, lj in enumerate(lim):
            qj, inside, mj = _fit_limit(cand[..., j], lj)
            out[..., j] = qj
            ok &= inside
            margin = np.minimum(margin, mj)
        return out, ok, margin

    def chain_points(self, f, q):
        """Joint positions (k, J + 1, 2) for angle rows ``q`` (k, J)."""
        kin = self.kin
        links = np.asarray(kin.links[f - 1])
        phi = np.cumsum(q, axis=1)
        steps = links[None, :, None] * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
        b = np.asarray(kin.bases[f - 1])
        pts = b + np.cumsum(steps, axis=1)
        return np.concatenate([np.broadcast_to(b, (len(q), 1, 2)), pts], axis=1)

    def clear(self, f, q):
        """Whether the links for angle rows ``q`` (k, J) stay out of the object's interior."""
        import shapely

        if len(q) == 0:
            return np.zeros(0, dtype=bool)
        pts = self.chain_points(f, q)
        clear = np.ones(len(q), dtype=bool)
        for j in range(pts.shape[1] - 2, -1, -1):       # the tip link first: it hits most often
            k = np.flatnonzero(clear)
            if not len(k):
                break
            segs = shapely.linestrings(np.stack([pts[k, j], pts[k, j + 1]], axis=1))
            clear[k[shapely.intersects(segs, self.shrunk)]] = False
        return clear

    def feasible(self, f, u):
        """Point-wise reachability of arc lengths ``u`` by finger ``f`` (limits and collisions)."""
        p = self.tip.point_at(np.asarray(u, dtype=float))
        cand, ok, _ = self.candidates(f, p)
        if not self.kin.link_collision:
            return ok.any(axis=1)
        found = np.zeros(len(p), dtype=bool)
        C = cand.shape[1]
        c0, step = 0, 1
        while c0 < C:  # columns in growing batches: most points are settled by the first ones
            checkpoint()
            sub = ok[:, c0:c0 + step] & ~found[:, None]
            rows, cols = np.nonzero(sub)
            if len(rows):
                clear = self.clear(f, cand[rows, c0 + cols])
                found[rows[clear]] = True
            c0, step = c0 + step, min(2 * step, 16)
        return found

    def knots(self, f):
        """Arc lengths where the reachability of a two-link finger may change (closed form).

        Every event that is a fixed angle θ of joint 1 puts the tip on the
        circle of radius l2 about ``b + l1·(cos θ, sin θ)``: joint 1 at a limit;
        with collisions, link 1 sweeping over a vertex (θ towards the vertex)
        or its end crossing an edge.  Joint 2 at a limit θ puts the tip on the
        circle of radius ``sqrt(l1² + l2² + 2·l1·l2·cos θ)`` about ``b``.  With
        collisions, link 2 parallel to the edge the tip is on (the tip on the
        circle of radius l1 about ``b ± l2·t_i``, on edge i only), and the tip
        passing a vertex, are events too.  Not covered: link 2 sweeping over
        a vertex (left to the grid).  Three-link fingers have no knots.
        """
        kin = self.kin
        links = kin.links[f - 1]
        if len(links) != 2:
            return np.zeros(0)
        palm = self.palm
        l1, l2 = links
        b = np.asarray(kin.bases[f - 1], float)
        angles, radii = [], []
        for j, lim in enumerate(kin.joint_limits[f - 1]):
            if lim is None or lim[1] - lim[0] >= _TWO_PI:
                continue
            if j == 0:
                angles += list(lim)
            else:
                radii += [math.sqrt(max(0.0, l1 * l1 + l2 * l2 + 2 * l1 * l2 * math.cos(th)))
                          for th in lim]
        out = [np.zeros(0)]
        if kin.link_collision:
            d = palm.vertices - b
            near = np.hypot(d[:, 0], d[:, 1]) <= l1
            angles += np.arctan2(d[near, 1], d[near, 0]).tolist()
            elbows = _circle_crossings(palm, [b], [l1])
            e = palm.point_at(elbows) - b if len(elbows) else np.zeros((0, 2))
            angles += np.arctan2(e[:, 1], e[:, 0]).tolist()
            out.append(palm.cumulative[:-1])
            for sgn in (1.0, -1.0):
                out.append(_circle_crossings(self.tip, b + sgn * l2 * palm.tangents,
                                             np.full(palm.n, l1), own_edge=True))
        centres = [b + l1 * np.array([math.cos(th), math.sin(th)]) for th in angles]
        out.append(_circle_crossings(self.tip, centres, [l2] * len(centres)))   # tip events
        out.append(_circle_crossings(self.tip, [b] * len(radii), radii))
        return np.concatenate(out)


#: the largest coordinate or length of a planar hand (pose, bases, links), in the object's units
MAX_LENGTH = 1e9
#: the largest ``resolution`` (grid cells per perimeter) and ``redundancy_samples``
MAX_RESOLUTION = 2**16
MAX_REDUNDANCY_SAMPLES = 256


def positions(u, what="arc length") -> np.ndarray:
    """``u`` as a float array of finite arc lengths, else :class:`InvalidInputError`."""
    try:
        out = np.asarray(u, dtype=float)
    except (TypeError, ValueError, OverflowError) as err:
        raise InvalidInputError(f"{what} must be a number or an array of numbers, "
                                f"got {u!r}") from err
    if not np.all(np.isfinite(out)):
        raise InvalidInputError(f"{what} must be finite, got {u!r}")
    return out


def _pair(x, what):
    if isinstance(x, (str, bytes)) or not hasattr(x, "__len__") or len(x) != 2:
        raise InvalidInputError(f"{what} must be an (x, y) pair, got {x!r}")
    return (finite_number(x[0], what, MAX_LENGTH), finite_number(x[1], what, MAX_LENGTH))


def check_kinematics(pose, bases, links, joint_limits, link_collision, resolution, samples,  # noqa: PLR0913
                     tip_radius=0.0):
    if isinstance(pose, (str, bytes)) or not hasattr(pose, "__len__") or len(pose) != 3:
        raise InvalidInputError(f"pose must be (x, y, theta), got {pose!r}")
    pose = tuple(finite_number(v, f"pose[{k}]", MAX_LENGTH) for k, v in enumerate(pose))
    bases = tuple(_pair(b, f"the base of finger {f}") for f, b in zip(FINGERS, _three(bases, "bases")))
    lks = [_finger_links(f, ls) for f, ls in zip(FINGERS, _three(links, "links"))]
    per_finger = [None] * 3 if joint_limits is None else _three(joint_limits, "joint_limits")
    lims = [_finger_limits(f, fl, len(lks[f - 1])) for f, fl in zip(FINGERS, per_finger)]
    if not isinstance(link_collision, (bool, np.bool_)):
        raise InvalidInputError(f"link_collision must be True or False, got {link_collision!r}")
    for v, what, least, most in ((resolution, "resolution", 16, MAX_RESOLUTION),
                                 (samples, "redundancy_samples", 1, MAX_REDUNDANCY_SAMPLES)):
        if isinstance(v, bool) or not isinstance(v, numbers.Integral) or not least <= v <= most:
            shown = v if not isinstance(v, numbers.Integral) or abs(v) < 10**30 else "a huge integer"
            raise InvalidInputError(f"{what} must be an integer in [{least}, {most}], got {shown!r}")
    r = finite_number(tip_radius, "tip_radius", MAX_LENGTH)
    if r < 0:
        raise InvalidInputError(f"tip_radius must be >= 0, got {r!r}")
    return PlanarKinematics(pose=pose, bases=bases, links=tuple(lks), joint_limits=tuple(lims),
                            link_collision=bool(link_collision), resolution=int(resolution),
                            redundancy_samples=int(samples), tip_radius=r)


def _three(x, what):
    """``x`` as a list of one entry per finger."""
    if isinstance(x, (str, bytes)) or not hasattr(x, "__len__") or len(x) != 3:
        raise InvalidInputError(f"{what} must list 3 fingers, got {x!r}")
    return list(x)


def _finger_links(f, ls):
    """Finger ``f``'s 2 or 3 link lengths, positive, as a tuple of floats."""
    if isinstance(ls, (str, bytes)) or not hasattr(ls, "__len__") or len(ls) not in (2, 3):
        raise InvalidInputError(f"finger {f} must have 2 or 3 link lengths, got {ls!r}")
    vals = tuple(finite_number(v, f"link {k + 1} of finger {f}", MAX_LENGTH) for k, v in enumerate(ls))
    for k, v in enumerate(vals):
        if v <= 0:
            raise InvalidInputError(f"link {k + 1} of finger {f} must have a positive length, "
                                    f"got {v!r}")
    return vals


def _finger_limits(f, fl, nj):
    """Finger ``f``'s joint limits: per joint of its ``nj`` a ``(lo, hi)`` pair or None."""
    if fl is None:
        return (None,) * nj
    if isinstance(fl, (str, bytes)) or not hasattr(fl, "__len__") or len(fl) != nj:
        raise InvalidInputError(f"finger {f} has {nj} joints; its joint limits must list {nj} "
                                f"(lo, hi) pairs or None, got {fl!r}")
    row = []
    for k, lj in enumerate(fl):
        if lj is None:
            row.append(None)
            continue
        what = f"the limit of joint {k + 1} of finger {f}"
        if isinstance(lj, (str, bytes)) or not hasattr(lj, "__len__") or len(lj) != 2:
            raise InvalidInputError(f"{what} must be a (lo, hi) pair, got {lj!r}")
        lo, hi = finite_number(lj[0], what), finite_number(lj[1], what)
        if lo > hi:
            raise InvalidInputError(f"{what} has lo > hi: {[lo, hi]}")
        row.append((lo, hi))
    return tuple(row)


# ---------------------------------------------------------------- kinematics
def _two_link(w, p, la, lb, eps):
    """Both analytic IK solutions of a 2-link chain from ``w`` to ``p`` (each (m, 2)).

    Returns ``(phi_a, q_b)``, each (m, 2) for elbow sign +, -: ``phi_a`` the
    absolute angle of the first link, ``q_b`` the second link's angle relative
    to it; NaN where ``p`` is out of reach by more than ``eps``.
    """
    d = p - w
    r2 = d[:, 0] ** 2 + d[:, 1] ** 2
    r = np.sqrt(r2)
    c = (r2 - la ** 2 - lb ** 2) / (2 * la * lb)
    reach = (r <= la + lb + eps) & (r >= abs(la - lb) - eps)
    qb = np.arccos(np.clip(c, -1.0, 1.0))
    qb = np.stack([qb, -qb], axis=1)
    phi = np.arctan2(d[:, 1], d[:, 0])[:, None]
    phia = phi - np.arctan2(lb * np.sin(qb), la + lb * np.cos(qb))
    phia = np.where(reach[:, None], phia, np.nan)
    qb = np.where(reach[:, None], qb, np.nan)
    return phia, qb


def _fit_limit(q, lim):
    """Map angles into a joint limit: ``(representative, inside, margin)``.

    Unlimited joints get the representative in (-π, π] and an infinite margin.
    """
    if lim is None:
        rep = np.pi - np.mod(np.pi - q, _TWO_PI)
        return rep, np.isfinite(q), np.full(q.shape, np.inf)
    lo, hi = lim
    if hi - lo >= _TWO_PI:
        rep = lo + np.mod(q - lo, _TWO_PI)
        return rep, np.isfinite(q), np.full(q.shape, np.inf)
    rep = lo + np.mod(q - lo, _TWO_PI)
    inside = np.isfinite(q) & (rep <= hi)
    margin = np.minimum(rep - lo, hi - rep)
    return rep, inside, np.where(inside, margin, -np.inf)


def _clip_to_limit(lo, hi, lim):
    """The parts of the angle intervals [lo, hi] (arrays, each ≤ π long) inside a limit."""
    if lim is None or lim[1] - lim[0] >= _TWO_PI:
        return [(lo, hi)]
    a, b = lim
    lo0 = a + np.mod(lo - a, _TWO_PI)       # shift so that lo0 ∈ [a, a + 2π)
    hi0 = lo0 + (hi - lo)
    first = (lo0, np.minimum(hi0, b))                       # empty when lo0 > b
    second = (np.full_like(lo, a), np.minimum(hi0 - _TWO_PI, b))   # wrapped below a; may be empty
    return [first, second]


def annulus_arcs(palm, b, r_min, r_max, eps):
    """Arc-length intervals where ``r_min ≤ |p(u) − b| ≤ r_max`` (closed form, per edge)."""
    A = palm.vertices
    T = palm.tangents
    lens = palm.edge_lengths
    w = A - b
    beta = np.einsum("ij,ij->i", T, w)
    gamma = np.einsum("ij,ij->i", w, w)
    out = []
    disc_o = beta ** 2 - gamma + r_max ** 2
    so = np.sqrt(np.maximum(disc_o, 0.0))
    o1 = np.maximum(-beta - so, 0.0)
    o2 = np.minimum(-beta + so, lens)
    has_o = (disc_o >= 0) & (o2 > o1)
    if r_min > 0:
        disc_i = beta ** 2 - gamma + r_min ** 2
        si = np.sqrt(np.maximum(disc_i, 0.0))
        i1, i2 = -beta - si, -beta + si
        has_i = disc_i > 0
    else:
        has_i = np.zeros(len(A), dtype=bool)
        i1 = i2 = np.zeros(len(A))
    left_hi = np.where(has_i, np.minimum(o2, i1), o2)
    right_lo = np.where(has_i, np.maximum(o1, i2), o2)
    for k in np.flatnonzero(has_o):
        base = palm.cumulative[k]
        if left_hi[k] - o1[k] > 0:
            out.append((base + o1[k], base + left_hi[k]))
        if has_i[k] and o2[k] - right_lo[k] > 0:
            out.append((base + right_lo[k], base + o2[k]))
    return out


def _circle_crossings(palm, centres, radii, *, own_edge=False):
    """Arc lengths where the boundary meets the circles ``|p − c| = r`` (closed form).

    Vectorised over edges; with ``own_edge`` circle k is met with edge k only.
    """
    A, T, lens = palm.vertices, palm.tangents, palm.edge_lengths
    C = np.asarray(centres, dtype=float).reshape(-1, 2)
    R = np.asarray(radii, dtype=float).reshape(-1)
    if not len(C):
        return np.zeros(0)
    if own_edge:
        w = A - C                                            # (n, 2): circle k vs edge k
        idx = np.arange(len(A))
    else:
        w = (A[None, :, :] - C[:, None, :]).reshape(-1, 2)   # (k * n, 2)
        idx = np.tile(np.arange(len(A)), len(C))
        R = np.repeat(R, len(A))
    beta = np.einsum("ij,ij->i", T[idx], w)
    gamma = np.einsum("ij,ij->i", w, w)
    disc = beta ** 2 - gamma + R ** 2
    sq = np.sqrt(np.maximum(disc, 0.0))
    out = []
    for s in (-beta - sq, -beta + sq):
        m = (disc >= 0) & (s > 0) & (s < lens[idx])
        out.append(palm.cumulative[idx[m]] + s[m])
    return np.concatenate(out)


def bracket(feasible, arcs, h, eps, knots=()):
    """Reachable sub-arcs of ``arcs``: grid of step ≤ h, bisection to eps, rounded inward.

    ``knots`` are arc lengths where reachability may change (e.g. joint-limit
    crossings): each is sampled, and so is the middle of every stretch between
    consecutive knots, so a stretch shorter than the grid step is not missed.
    """
    knots = np.asarray(knots, dtype=float)
    grids, owner = [], []
    for k, (a, b) in enumerate(arcs):
        n = max(8, math.ceil((b - a) / h))
        g = np.linspace(a, b, n + 1)
        inner = np.sort(knots[(knots > a) & (knots < b)])
        if len(inner):
            ends = np.concatenate([[a], inner, [b]])
            g = np.unique(np.concatenate([g, inner, 0.5 * (ends[1:] + ends[:-1])]))
        grids.append(g)
        owner.append(np.full(len(g), k))
    u = np.concatenate(grids)
    own = np.concatenate(owner)
    ok = feasible(u)
    # transitions between neighbours of the same arc
    same = own[1:] == own[:-1]
    up = np.flatnonzero(same & ~ok[:-1] & ok[1:])      # false -> true: a left end
    down = np.flatnonzero(same & ok[:-1] & ~ok[1:])    # true -> false: a right end
    bad = np.concatenate([u[up], u[down + 1]])
    good = np.concatenate([u[up + 1], u[down]])
    for _ in range(200):
        if not len(bad) or np.max(np.abs(good - bad)) <= eps:
            break
        mid = 0.5 * (good + bad)
        fm = feasible(mid)
        good = np.where(fm, mid, good)
        bad = np.where(fm, bad, mid)
    left_at = dict(zip(up.tolist(), good[:len(up)].tolist()))
    right_at = dict(zip(down.tolist(), good[len(up):].tolist()))
    out = []
    start = None
    for i in range(len(u)):
        first = i == 0 or own[i] != own[i - 1]
        last = i == len(u) - 1 or own[i + 1] != own[i]
        if ok[i] and (first or not ok[i - 1]):
            start = u[i] if first else left_at[i - 1]
        if ok[i] and (last or not ok[i + 1]):
            end = u[i] if last else right_at[i]
            if end - start > eps:
                out.append((start, end))
    return out
