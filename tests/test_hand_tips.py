"""Round fingertips (icr_regrasp.hand.tips): the links reach p(u) + r n_out; reach arcs in closed
form against hand-computed circle-segment roots; files, the checker and the simulation agree."""

import math

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.hand.tips import TipPath

RECT = "builtin:rectangle"          # [0, 2] x [0, 1]
BASES = [(1, -1), (3, 0.5), (1, 2)]


@pytest.mark.parametrize("r", [0.0, 0.1, 0.25, 0.5])
def test_reach_of_a_round_tip_is_the_annulus_of_the_moved_edges(r):
    h = ir.Hand.planar(RECT, bases=BASES, links=[(1, 1)] * 3, link_collision=False, tip_radius=r)
    # finger 1 at (1, -1): bottom edge centres (x, -r) all within 2; the right side's (2 + r, y)
    # within 2 while (1 + r)^2 + (y + 1)^2 <= 4, the left side's likewise
    y = math.sqrt(4 - (1 + r) ** 2) - 1
    want = [[0.0, 2.0 + y], [6.0 - y, 6.0]]
    assert np.allclose(h.reach_of(1), want, atol=1e-9), (h.reach_of(1), want)


def test_ik_puts_the_chain_end_at_the_tip_centre():
    h = ir.Hand.planar(RECT, bases=BASES, links=[(1, 1)] * 3, tip_radius=0.25)
    for f, u in ((1, 0.7), (2, 2.5), (3, 4.4)):
        q = h.ik(f, u)
        assert q is not None
        P = h.palm_polygon
        i, _ = P.edge_of(u)
        want = P.point_at(u) - 0.25 * P.normals[i]          # normals are inward
        assert np.allclose(h.forward(f, q)[-1], want, atol=1e-9)


def test_the_tip_path_moves_every_edge_out_by_r():
    P = ir.load_shape("builtin:star-40")
    T = TipPath(P, 0.3)
    u = np.linspace(0, P.perimeter, 97, endpoint=False)
    d = np.hypot(*(T.point_at(u) - P.point_at(u)).T)
    assert np.allclose(d, 0.3)
    import shapely
    shp = P.to_shapely()
    inside = shapely.contains_xy(shp, *T.point_at(u).T)
    assert not inside.any()                                     # always outside the object


def test_tip_radius_is_kept_in_the_file_and_validated():
    h = ir.Hand.planar(RECT, bases=BASES, links=[(1, 1)] * 3, tip_radius=0.2)
    d = h.to_dict()
    assert d["tip_radius"] == 0.2
    back = ir.Hand.from_dict(d, RECT)
    assert back.kinematics.tip_radius == 0.2 and np.allclose(back.reach_of(2), h.reach_of(2))
    plain = ir.Hand.planar(RECT, bases=BASES, links=[(1, 1)] * 3)
    assert "tip_radius" not in plain.to_dict()                  # older files stay the same
    with pytest.raises(ir.InvalidInputError, match=r"tip_radius must be >= 0, got -0.1"):
        ir.Hand.planar(RECT, bases=BASES, links=[(1, 1)] * 3, tip_radius=-0.1)
    with pytest.raises(ir.InvalidInputError, match="tip_radius must be finite"):
        ir.Hand.planar(RECT, bases=BASES, links=[(1, 1)] * 3, tip_radius=float("nan"))


def test_the_simulation_uses_the_hands_fingertips():
    from icr_regrasp.sim.scene import build_scene
    from icr_regrasp.testing import planar_hand
    P = ir.load_shape("builtin:star-40")
    tip = 0.004 * P.diameter / 0.1                  # 4 mm at the default 0.1 m size
    sc = build_scene(P, mu=0.4, hand=planar_hand(P, tip_radius=tip, resolution=64))
    assert sc.radius == pytest.approx(0.004) and sc.config.radius == pytest.approx(0.004)
    sc = build_scene(P, mu=0.4, hand=planar_hand(P, tip_radius=2 * tip, resolution=64))
    assert sc.radius == pytest.approx(0.008)
