"""Plan -> trajectory (icr_regrasp.sim.trajectory): primitives, offsets, export."""

import json

import numpy as np
import pytest

import icr_regrasp as ir
from icr_regrasp.sim.scene import build_scene
from icr_regrasp.sim.trajectory import PHASES, contact_targets, plan_trajectory

SQUARE = ir.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])


@pytest.fixture(scope="module")
def star():
    sg = ir.switching_graph("builtin:star-40", 20)
    plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    return build_scene(ir.load_shape("builtin:star-40"), mu=0.36), plan


def test_fingertip_centres_lie_one_radius_outside_the_boundary(star):
    sc, _ = star
    P = sc.polygon
    u = np.linspace(0, P.perimeter, 997, endpoint=False)
    c, n = contact_targets(sc, u)
    boundary = sc.to_object(P.vertices)
    import shapely

    ring = shapely.LinearRing(boundary)
    d = shapely.distance(shapely.points(c), ring)
    assert np.all(d >= sc.radius * (1 - 1e-6))            # never inside the offset curve
    assert np.median(np.abs(d - sc.radius)) < 1e-9           # on it almost everywhere
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)


def test_switch_places_then_releases(star):
    sc, plan = star
    tr = plan_trajectory(sc, plan, squeeze=0.5)
    k = next(i for i, s in enumerate(plan.steps) if s["kind"] == "switch")
    st = plan.steps[k]
    sel = tr.step == k
    place, rel = st["place"] - 1, st["release"] - 1
    ph = [PHASES[p] for p in tr.phase[sel]]
    assert ph.index("approach") < ph.index("press") < ph.index("release") < ph.index("retract")
    on_place, on_rel = tr.contact[sel, place], tr.contact[sel, rel]
    first_place = np.argmax(on_place)
    last_rel = len(on_rel) - 1 - np.argmax(on_rel[::-1])
    assert first_place < last_rel                             # three fingers touch for a while
    assert tr.squeeze[sel, place].max() == pytest.approx(0.5)
    assert (tr.contact[sel, st["keep"] - 1]).all()
    assert len(tr.probes) == 1 + plan.num_switches


def test_align_speed_and_no_stick_while_sliding():
    plan = ir.Plan(4.0, 20.0, "fewest", {"1": 1.5, "2": 3.5}, {"u": 1.8, "w": 3.2}, None,
                   [{"kind": "align", "fingers": [1, 2], "path": [[1.5, 3.5], [1.8, 3.2]]}])
    sc = build_scene(SQUARE, mu=0.36)
    tr = plan_trajectory(sc, plan, squeeze=1.0, speed=0.03)
    sel = tr.phase == PHASES.index("align")
    assert sel.sum() * tr.dt == pytest.approx(0.030 / 0.03, rel=1e-3)
    assert not tr.stick[sel].any() and tr.press[sel][:, :2].all()


def test_placement_noise_is_seeded_and_kept_through_aligns(star):
    sc, plan = star
    a = plan_trajectory(sc, plan, squeeze=0.5, noise=1e-3, rng=np.random.default_rng(1))
    b = plan_trajectory(sc, plan, squeeze=0.5, noise=1e-3, rng=np.random.default_rng(1))
    assert a.offsets == b.offsets and len(a.offsets) == 2 + plan.num_switches
    assert np.nanstd(a.offsets) == pytest.approx(1e-3 * sc.polygon.perimeter, rel=1.5)


def test_export_csv_and_json(tmp_path, star):
    sc, plan = star
    tr = plan_trajectory(sc, plan, squeeze=0.5)
    tr.write(tmp_path / "t.csv", every=20)
    tr.write(tmp_path / "t.json", every=20)
    lines = (tmp_path / "t.csv").read_text().splitlines()
    assert lines[0] == ("time,x1,y1,z1,contact1,x2,y2,z2,contact2,x3,y3,z3,contact3,step,phase")
    data = json.loads((tmp_path / "t.json").read_text())
    assert data["format"] == "icr-regrasp-trajectory/1" and len(data["rows"]) == len(lines) - 1
    with pytest.raises(ir.InvalidInputError, match="expected a .csv or .json name"):
        tr.write(tmp_path / "t.txt")
