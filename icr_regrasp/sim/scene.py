"""The MuJoCo scene of a simulated regrasp, built from the library's own objects.

:func:`build_scene` turns a :class:`~icr_regrasp.geometry.polygon.Polygon` into
an MJCF model: the polygon scaled to metres and extruded to a prism (split into
convex parts, because MuJoCo collides convex hulls), three spherical fingertips
on slide joints, and the support — a palm (``"palm"``) or none, with gravity in
the object's plane (``"vertical"``).

Conventions (``docs/simulation.md``):

* **object frame**: the polygon's area centroid is the origin, lengths are
  shape units × :attr:`Scene.scale` (metres); by default the polygon's
  diameter (largest extent of its bounding box) becomes ``size = 0.1`` m;
* the object's mid-plane is at height :attr:`Scene.z_mid`; the fingertip
  centres move in that plane (``x``, ``y``) and can lift out of it (``z``);
* mass = area × thickness × density (MuJoCo integrates it from the convex
  parts; :attr:`Scene.mass` is the closed form);
* friction is set per contact pair: fingertip–object ``mu``, object–palm
  ``mu_palm``, elliptic cones; fingertips do not touch each other or the palm.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace

import numpy as np
import shapely

from ..core.errors import check_option
from ..geometry.polygon import Polygon
from .config import SimConfig, check_positive
from .hand import HandGeometry, hand_geometry

__all__ = ["SUPPORTS", "GRAVITY", "Scene", "build_scene", "convex_parts", "object_frame",
           "import_mujoco"]

SUPPORTS = ("palm", "vertical")
GRAVITY = 9.81
"""Gravitational acceleration, m/s²."""

FINGERS = (1, 2, 3)


@dataclass(frozen=True)
class Scene:
    """A regrasp scene: the MJCF text and the numbers needed to drive and measure it.

    Attributes
    ----------
    xml : str
        The MJCF model.
    polygon : Polygon
        The object in shape units.
    scale : float
        Metres per shape unit.
    centroid : ndarray, shape (2,)
        The polygon's area centroid in shape units (the object frame's origin).
    size : float
        The object's diameter in metres (``polygon.diameter * scale``).
    thickness, density, mass : float
        Prism height (m), density (kg/m³), mass (kg).
    radius : float
        Fingertip radius (m).
    mu, mu_palm : float
        Fingertip–object and object–palm friction coefficients.
    support : {"palm", "vertical"}
    z_mid : float
        Height of the object's mid-plane (the fingertips' plane), m.
    num_parts : int
        Convex collision parts of the prism.
    config : SimConfig
        The set-up the scene was built with.
    hand : HandGeometry or None
        The planar hand's fingers in the world (:mod:`~icr_regrasp.sim.hand`),
        None for free fingertips.
    options : dict
        The remaining build options (timestep, gains, force limit).
    """

    xml: str
    polygon: Polygon
    scale: float
    centroid: np.ndarray
    size: float
    thickness: float
    density: float
    mass: float
    radius: float
    mu: float
    mu_palm: float
    support: str
    z_mid: float
    num_parts: int
    config: SimConfig = field(default_factory=SimConfig)
    hand: HandGeometry | None = None
    options: dict = field(default_factory=dict)

    @property
    def weight(self) -> float:
        """``m g`` in newtons."""
        return self.mass * GRAVITY

    def to_object(self, points) -> np.ndarray:
        """Shape-unit points → object-frame metres (``(p - centroid) * scale``)."""
        return (np.asarray(points, float) - self.centroid) * self.scale

    def model(self):
        """The compiled :class:`mujoco.MjModel` (MuJoCo is imported here)."""
        return import_mujoco().MjModel.from_xml_string(self.xml)


def import_mujoco():
    """The :mod:`mujoco` module, imported with ``MUJOCO_GL=egl`` unless another back-end is set.

    MuJoCo picks its OpenGL back-end when it is first imported; EGL renders
    off-screen without a display (``docs/simulation.md``).
    """
    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco

    return mujoco


def object_frame(polygon, size=0.1):
    """Centroid (shape units) and scale (m per unit) of the object frame.

    Examples
    --------
    >>> c, s = object_frame(Polygon([[0, 0], [2, 0], [2, 1], [0, 1]]), size=0.1)
    >>> c.tolist(), s
    ([1.0, 0.5], 0.05)
    """
    c = shapely.Polygon(polygon.vertices).centroid
    return np.array([c.x, c.y]), float(size) / polygon.diameter


def convex_parts(vertices) -> list:
    """Split a simple polygon into convex parts (triangles merged while convex).

    A constrained Delaunay triangulation (``shapely``) whose triangles are merged
    greedily across shared edges as long as the union stays convex
    (Hertel–Mehlhorn: at most four times the optimal number of parts).

    Parameters
    ----------
    vertices : array_like, shape (n, 2)

    Returns
    -------
    list of ndarray
        Each part's vertices, counter-clockwise; together they tile the polygon.

    Examples
    --------
    >>> len(convex_parts([[0, 0], [1, 0], [1, 1], [0, 1]]))           # convex: one part
    1
    >>> parts = convex_parts([[0, 0], [2, 0], [2, 2], [1, 1], [0, 2]])  # a notch
    >>> len(parts), round(sum(shapely.Polygon(p).area for p in parts), 9)
    (2, 3.0)
    """
    poly = shapely.Polygon(np.asarray(vertices, float))
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(poly))
    parts = [shapely.orient_polygons(t) for t in tris if t.area > 0]
    merged = True
    while merged:
        merged = False
        for i in range(len(parts)):
            for j in range(i + 1, len(parts)):
                shared = parts[i].boundary.intersection(parts[j].boundary)
                if shared.length <= 0:
                    continue
                union = shapely.union(parts[i], parts[j])
                if union.geom_type == "Polygon" and _is_convex(union):
                    parts[i] = shapely.orient_polygons(shapely.simplify(union, 0.0))
                    del parts[j]
                    merged = True
                    break
            if merged:
                break
    return [np.asarray(p.exterior.coords)[:-1] for p in parts]


def build_scene(polygon, *, mu, support="palm", config=None, hand=None) -> Scene:
    """The MJCF scene of ``polygon`` with three fingertips, free or on a planar hand.

    Parameters
    ----------
    polygon : Polygon
    mu : float
        Fingertip–object friction (``tan α`` of the plan by default in
        :func:`~icr_regrasp.sim.run.simulate_plan`; ``config.mu`` is not read here).
    support : {"palm", "vertical"}
        ``palm``: the object lies on a horizontal palm (friction
        ``config.mu_palm``), gravity into the palm.  ``vertical``: no palm,
        gravity in the object's plane along ``config.gravity_dir``; the object
        moves in its plane only (``x``, ``y``, rotation).
    config : SimConfig, optional
        The physical set-up (:class:`~icr_regrasp.sim.config.SimConfig`: size,
        thickness, density, fingertip radius and mass, step, force limit,
        contact stiffness); default ``SimConfig()``.
    hand : Hand, optional
        A planar hand (:meth:`~icr_regrasp.hand.model.Hand.planar`, two-link
        fingers) whose fingers carry the fingertips
        (:mod:`~icr_regrasp.sim.hand`); None or a free hand: free fingertips.
        A planar hand with a ``tip_radius`` sets the fingertips' radius (the
        config's ``radius`` is replaced), so that the fingertips simulated are
        those the hand's reach was computed for.

    Returns
    -------
    Scene

    Raises
    ------
    InvalidInputError
        If ``mu`` is not finite and positive, or ``support`` is unknown.

    Examples
    --------
    >>> sc = build_scene(Polygon([[0, 0], [1, 0], [1, 1], [0, 1]]), mu=0.4, support="vertical")
    >>> round(sc.mass, 6), sc.num_parts, round(sc.size, 3)
    (0.1, 1, 0.1)
    >>> build_scene(Polygon([[0, 0], [1, 0], [1, 1], [0, 1]]), mu=float("nan"))
    Traceback (most recent call last):
    ...
    icr_regrasp.core.errors.InvalidInputError: mu must be a finite positive number, got nan
    """
    cfg = config or SimConfig()
    check_option("support", support, SUPPORTS)
    check_positive("mu", mu)
    mu_palm, size, thickness, density = cfg.mu_palm, cfg.size, cfg.thickness, cfg.density
    radius, finger_mass, timestep = cfg.radius, cfg.finger_mass, cfg.timestep
    force_limit, contact_time = cfg.force_limit, cfg.contact_time
    centroid, scale = object_frame(polygon, size)
    kin = None if hand is None or hand.is_free else hand.kinematics
    if kin is not None and kin.tip_radius > 0:     # the hand's own round fingertips, in metres
        cfg = replace(cfg, radius=kin.tip_radius * scale)
        radius = cfg.radius
    parts = convex_parts(polygon.vertices)
    area = float(shapely.Polygon(polygon.vertices).area) * scale ** 2
    mass = area * thickness * density
    palm = support == "palm"
    z_mid = thickness / 2 if palm else 0.0
    g = np.asarray(cfg.gravity_dir, float)
    g = g / np.hypot(*g) * GRAVITY
    gravity = f"0 0 {-GRAVITY:g}" if palm else f"{g[0]:.12g} {g[1]:.12g} 0"
    meshes, geoms, pairs = [], [], []
    soft = f'solref="{contact_time:.12g} 1" solimp="0.95 0.99 0.0005"'
    h = thickness / 2
    for k, part in enumerate(parts):
        local = (part - centroid) * scale
        verts = [(x, y, z) for z in (-h, h) for x, y in local]
        meshes.append(f'<mesh name="part{k}" vertex="{_nums(np.ravel(verts))}"/>')
        geoms.append(f'<geom name="part{k}" type="mesh" mesh="part{k}" density="{density:.12g}" '
                     f'contype="0" conaffinity="0" rgba="0.85 0.6 0.3 1"/>')
        for f in FINGERS:
            pairs.append(f'<pair geom1="tip{f}" geom2="part{k}" condim="3" '
                         f'friction="{mu:.12g} {mu:.12g} 0.005 0.0001 0.0001" {soft}/>')
        if palm:
            pairs.append(f'<pair geom1="palm" geom2="part{k}" condim="3" '
                         f'friction="{mu_palm:.12g} {mu_palm:.12g} 0.005 0.0001 0.0001" {soft}/>')
    joints = ('<freejoint name="object"/>' if palm else
              '<joint name="ox" type="slide" axis="1 0 0"/><joint name="oy" type="slide" axis="0 1 0"/>'
              '<joint name="oz" type="hinge" axis="0 0 1"/>')
    geo = None if hand is None or hand.is_free else hand_geometry(hand, centroid, scale)
    if geo is not None:
        fingers, actuators = _hand_fingers(geo, z_mid, cfg)
    else:
        fingers, actuators = _free_fingers(z_mid, cfg)
    ground = ('<geom name="palm" type="plane" size="1 1 0.01" contype="0" conaffinity="0" '
              'rgba="0.45 0.5 0.55 1"/>' if palm else "")
    xml = (
        '<mujoco model="icr_regrasp">'
        '<compiler angle="radian" inertiafromgeom="true"/>'
        f'<option timestep="{timestep:.12g}" gravity="{gravity}" cone="elliptic" impratio="10" '
        'integrator="implicitfast"/>'
        '<visual><global offwidth="640" offheight="480"/>'
        '<headlight ambient="0.25 0.25 0.25" diffuse="0.35 0.35 0.35" specular="0 0 0"/></visual>'
        f'<asset>{"".join(meshes)}</asset>'
        '<worldbody><light pos="0 0 1" dir="0 0 -1" directional="true" diffuse="0.4 0.4 0.4" '
        'specular="0 0 0"/>'
        f'{ground}<body name="object" pos="0 0 {z_mid:.12g}">{joints}{"".join(geoms)}</body>'
        f'{"".join(fingers)}</worldbody>'
        f'<contact>{"".join(pairs)}</contact>'
        f'<actuator>{"".join(actuators)}</actuator></mujoco>')
    return Scene(xml=xml, polygon=polygon, scale=scale, centroid=centroid,
                 size=polygon.diameter * scale, thickness=float(thickness), density=float(density),
                 mass=mass, radius=float(radius), mu=float(mu), mu_palm=float(mu_palm),
                 support=support, z_mid=z_mid, num_parts=len(parts), config=cfg, hand=geo,
                 options={"timestep": float(timestep), "force_limit": float(force_limit),
                          "contact_time": float(contact_time),
                          "finger_mass": float(finger_mass),
                          "gravity_dir": None if palm else (g / GRAVITY).tolist()})


_RGBA = {1: "0.85 0.2 0.2 1", 2: "0.2 0.45 0.85 1", 3: "0.2 0.65 0.3 1"}


def _free_fingers(z_mid, cfg):
    """Fingertip bodies on three slide joints each, driven by force-limited motors."""
    radius, finger_mass, force_limit = cfg.radius, cfg.finger_mass, cfg.force_limit
    fingers, actuators = [], []
    kd = 2.0 * math.sqrt(finger_mass)   # joint damping scale; the controller adds its own
    for f in FINGERS:
        fingers.append(
            f'<body name="finger{f}" pos="0 0 {z_mid:.12g}" gravcomp="1">'
            + "".join(f'<joint name="f{f}{a}" type="slide" axis="{ax}" damping="{kd:.6g}"/>'
                      for a, ax in (("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1")))
            + f'<geom name="tip{f}" type="sphere" size="{radius:.12g}" mass="{finger_mass:.12g}" '
              f'contype="0" conaffinity="0" rgba="{_RGBA[f]}"/></body>')
        actuators += [f'<motor name="m{f}{a}" joint="f{f}{a}" ctrllimited="true" '
                      f'ctrlrange="{-force_limit:.12g} {force_limit:.12g}"/>' for a in "xyz"]
    return fingers, actuators


def _hand_fingers(geo, z_mid, cfg):
    """Two-link fingers of a planar hand: a lifting slide, two hinges, the fingertip at the end."""
    radius, finger_mass, force_limit = cfg.radius, cfg.finger_mass, cfg.force_limit
    fingers, actuators = [], []
    thin = 0.3 * radius
    for f in FINGERS:
        i = f - 1
        (bx, by), (la, lb) = geo.bases[i], geo.links[i]
        lim = geo.limits[i] or (None, None)
        rng = ['' if lj is None else f' limited="true" range="{lj[0]:.12g} {lj[1]:.12g}"'
               for lj in lim]
        hinge = 'type="hinge" axis="0 0 1" damping="1e-4" armature="1e-5"'
        link = f'contype="0" conaffinity="0" mass="{0.25 * finger_mass:.12g}" rgba="0.3 0.3 0.35 1"'
        fingers.append(
            f'<body name="finger{f}" pos="{bx:.12g} {by:.12g} {z_mid:.12g}" '
            f'euler="0 0 {geo.rotation:.12g}" gravcomp="1">'
            f'<joint name="f{f}z" type="slide" axis="0 0 1" damping="1e-3"/>'
            f'<geom type="cylinder" size="{2 * radius:.12g} {thin:.12g}" {link}/>'
            f'<body name="link{f}a" gravcomp="1"><joint name="f{f}a" {hinge}{rng[0]}/>'
            f'<geom type="capsule" fromto="0 0 0 {la:.12g} 0 0" size="{thin:.12g}" {link}/>'
            f'<body name="link{f}b" pos="{la:.12g} 0 0" gravcomp="1">'
            f'<joint name="f{f}b" {hinge}{rng[1]}/>'
            f'<geom type="capsule" fromto="0 0 0 {lb:.12g} 0 0" size="{thin:.12g}" {link}/>'
            f'<geom name="tip{f}" type="sphere" pos="{lb:.12g} 0 0" size="{radius:.12g}" '
            f'mass="{finger_mass:.12g}" contype="0" conaffinity="0" rgba="{_RGBA[f]}"/>'
            '</body></body></body>')
        torque = force_limit * (la + lb)
        actuators.append(f'<motor name="m{f}z" joint="f{f}z" ctrllimited="true" '
                         f'ctrlrange="{-force_limit:.12g} {force_limit:.12g}"/>')
        actuators += [f'<motor name="m{f}{a}" joint="f{f}{a}" ctrllimited="true" '
                      f'ctrlrange="{-torque:.12g} {torque:.12g}"/>' for a in "ab"]
    return fingers, actuators


# ---------------------------------------------------------------- helpers
def _is_convex(poly) -> bool:
    hull = poly.convex_hull
    return abs(hull.area - poly.area) <= 1e-9 * max(hull.area, 1e-300)


def _nums(values) -> str:
    return " ".join(f"{v:.12g}" for v in values)
