"""The MuJoCo scene (icr_regrasp.sim.scene): units, mass, convex parts, friction per pair."""

import numpy as np
import pytest
import shapely

import icr_regrasp as ir
from icr_regrasp.sim import SimConfig
from icr_regrasp.sim.scene import build_scene, convex_parts


@pytest.mark.parametrize("spec", ["builtin:star-40", "builtin:rectangle"])
def test_convex_parts_tile_the_polygon(spec):
    P = ir.load_shape(spec)
    parts = convex_parts(P.vertices)
    polys = [shapely.Polygon(p) for p in parts]
    assert all(abs(p.convex_hull.area - p.area) <= 1e-9 * p.area for p in polys)
    union = shapely.union_all(polys)
    assert abs(union.area - P.to_shapely().area) <= 1e-9 * union.area
    assert sum(p.area for p in polys) == pytest.approx(P.to_shapely().area, rel=1e-12)


def test_mass_and_size_in_metres_and_mujoco_agrees():
    P = ir.load_shape("builtin:star-40")
    sc = build_scene(P, mu=0.3, support="palm",
                     config=SimConfig(size=0.1, thickness=0.02, density=500.0))
    area = P.to_shapely().area * sc.scale ** 2
    assert sc.size == pytest.approx(0.1)
    assert sc.mass == pytest.approx(area * 0.02 * 500.0)
    m = sc.model()
    import mujoco

    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
    assert m.body_mass[body] == pytest.approx(sc.mass, rel=1e-6)   # MuJoCo integrates the parts
    assert sc.num_parts == len(convex_parts(P.vertices)) > 1


def test_friction_is_set_per_pair_with_elliptic_cones():
    sc = build_scene(ir.load_shape("builtin:rectangle"), mu=0.36, support="palm",
                     config=SimConfig(mu_palm=0.7))
    m = sc.model()
    import mujoco

    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    fr = np.sort(np.unique(np.round(m.pair_friction[:, 0], 9)))
    assert fr.tolist() == [0.36, 0.7]
    assert set(m.pair_dim.tolist()) == {3}
    assert m.pair_friction.shape[0] == sc.num_parts * 4           # three fingertips and the palm
    assert (m.geom_contype == 0).all() and (m.geom_conaffinity == 0).all()   # pairs only


def test_vertical_mode_has_gravity_in_the_plane_and_no_palm():
    sc = build_scene(ir.load_shape("builtin:rectangle"), mu=0.36, support="vertical")
    m = sc.model()
    assert m.opt.gravity.tolist() == pytest.approx([0.0, -9.81, 0.0])
    assert "palm" not in sc.xml and sc.z_mid == 0.0


@pytest.mark.parametrize("kw, message", [
    ({"mu": 0.0}, "mu must be a finite positive number, got 0.0"),
    ({"mu": 0.3, "support": "ceiling"}, "support must be one of"),
])
def test_bad_scene_options(kw, message):
    with pytest.raises(ir.InvalidInputError, match=message):
        build_scene(ir.load_shape("builtin:rectangle"), **kw)


@pytest.mark.parametrize("kw, message", [
    ({"thickness": float("inf")}, "thickness must be a finite positive number"),
    ({"mu_palm": -1}, "mu_palm must be a finite number >= 0"),
    ({"mu": 0.0}, "mu must be a finite positive number"),
    ({"mu_ratio": float("nan")}, "mu_ratio must be a finite positive number"),
    ({"gravity_dir": (0.0, 0.0)}, "gravity_dir must be a non-zero"),
])
def test_bad_config_options(kw, message):
    with pytest.raises(ir.InvalidInputError, match=message):
        SimConfig(**kw)
