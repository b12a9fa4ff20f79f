"""The planar hand in the MuJoCo scene (icr_regrasp.sim.hand): its geometry against the hand
model's own kinematics, joint targets on one branch, plans it holds and plans it cannot follow."""

import math

import numpy as np
import pytest
import shapely

import icr_regrasp as ir
from icr_regrasp.sim import SimConfig, simulate_plan
from icr_regrasp.sim.hand import forward_tip, joint_targets
from icr_regrasp.sim.scene import build_scene, import_mujoco
from icr_regrasp.sim.trajectory import lift_height, plan_trajectory
from icr_regrasp.testing import planar_hand

SQUARE = ir.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])
QUIET = SimConfig(disturb=False)


def _palm_to_world(sc, pose, p):
    x, y, th = pose
    c, s = math.cos(-th), math.sin(-th)
    d = np.asarray(p, float) - [x, y]
    obj = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
    return (obj - sc.centroid) * sc.scale


def test_the_fingertip_is_the_last_links_end_of_the_hands_kinematics():
    pose = (0.3, -0.2, 0.4)
    h = ir.Hand.planar(ir.load_shape("builtin:rectangle"), bases=[(1, -1.5), (4, 1), (1, 3)],
                       links=[(1.2, 1.0), (1.5, 0.8), (1.1, 1.1)], pose=pose,
                       joint_limits=[[None, (0.1, 2.5)], None, [(-3.0, 3.0), None]],
                       link_collision=False)
    sc = build_scene(h.polygon, mu=0.3, hand=h)
    mujoco = import_mujoco()
    m = sc.model()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    for f in (1, 2, 3):
        q = (rng.uniform(-3, 3), rng.uniform(0.2, 2.4))
        for a, v in zip("ab", q, strict=True):
            d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"f{f}{a}")]] = v
        mujoco.mj_forward(m, d)
        tip = d.geom_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"tip{f}")]
        want = _palm_to_world(sc, pose, h.forward(f, q)[-1])
        np.testing.assert_allclose(tip[:2], want, atol=1e-12)
    limited = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "f1b")
    assert m.jnt_limited[limited] and m.jnt_range[limited].tolist() == pytest.approx([0.1, 2.5])
    assert not m.jnt_limited[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "f1a")]


@pytest.fixture(scope="module")
def star_hand_plan():
    P = ir.load_shape("builtin:star-40")
    h = planar_hand(P)
    sg = ir.switching_graph(P, 20, hand=h)
    # a fixed query (not example_query, which may change): 19 steps, 9 switches
    plan = ir.plan_regrasp(sg, {1: 342.7876884248953, 2: 184.5502978037124},
                           {1: 447.5702083342317, 2: 115.52135453511121})
    assert ir.check_plan(P, 20, plan).ok
    return P, h, plan


def test_a_checked_star_plan_with_the_planar_hand_is_held(star_hand_plan):
    P, h, plan = star_hand_plan
    r = simulate_plan(P, plan, hand=h)
    assert r.held, r.summary()
    assert r.options["hand"] == "planar"
    assert len(r.disturbances) == 1 + plan.num_switches and r.withstood > 0
    # the joint targets put the fingertips where the plan's contacts are (the hand's own ik)
    traj = r.trajectory
    for f in (1, 2, 3):
        on = np.flatnonzero(traj.contact[:, f - 1])[::500]
        geo = build_scene(P, mu=r.options["mu"], hand=h).hand
        for k in on:
            np.testing.assert_allclose(forward_tip(geo, f - 1, traj.joints[k, f - 1])[0],
                                       traj.target[k, f - 1, :2], atol=1e-9)


def test_no_link_enters_the_object_while_its_fingertip_is_in_contact(star_hand_plan):
    P, h, plan = star_hand_plan
    sc = build_scene(P, mu=0.36, hand=h)
    traj = plan_trajectory(sc, plan, squeeze=0.15)
    q, _ = joint_targets(sc.hand, traj, lift_height(sc))
    geo = sc.hand
    inner = shapely.Polygon((P.vertices - sc.centroid) * sc.scale).buffer(-1e-4)
    for i in range(3):
        k = np.flatnonzero(traj.contact[:, i])[::25]
        a = q[k, i, 0] + geo.rotation
        elbow = geo.bases[i] + geo.links[i][0] * np.stack([np.cos(a), np.sin(a)], axis=1)
        tip = forward_tip(geo, i, q[k, i])
        links = shapely.linestrings(np.stack([np.broadcast_to(geo.bases[i], elbow.shape), elbow,
                                              tip], axis=1))
        assert not shapely.intersects(links, inner).any(), i + 1


def test_the_joint_targets_stay_on_one_branch_while_in_contact(star_hand_plan):
    P, h, plan = star_hand_plan
    sc = build_scene(P, mu=0.36, hand=h)
    traj = plan_trajectory(sc, plan, squeeze=0.15)
    q, failure = joint_targets(sc.hand, traj, lift_height(sc))
    assert failure is None
    flat = np.abs(traj.target[:, :, 2]) < 1e-12
    for i in range(3):
        runs = np.split(np.arange(len(traj)), np.flatnonzero(np.diff(flat[:, i].astype(int))) + 1)
        for run in runs:
            if flat[run[0], i]:
                assert len(np.unique(np.sign(q[run, i, 1]))) == 1     # one elbow per contact
        moved = np.linalg.norm(np.diff(traj.target[:, i, :2], axis=0), axis=1)
        jump = np.abs(np.diff(q[:, i], axis=0)).max(axis=1)
        assert jump[moved < 5e-4].max() < 0.05         # continuous where the target is


def test_a_plan_the_hand_cannot_follow_is_unreachable_not_a_crash():
    h = planar_hand(SQUARE)                  # finger 2 reaches arc lengths [1, 2.93] only
    plan = ir.Plan(4.0, 20.0, "fewest", {"1": 0.5, "2": 2.5}, {"u": 0.5, "w": 2.99}, None,
                   [{"kind": "align", "fingers": [1, 2], "path": [[0.5, 2.5], [0.5, 2.99]]}])
    r = simulate_plan(SQUARE, plan, hand=h, config=QUIET)
    assert r.verdict == "unreachable" and not r.held
    assert r.reason.startswith("the hand cannot follow step 1 (align): finger 2")
    assert r.steps == [] and "unreachable" in r.summary()
    start_out = ir.Plan(4.0, 20.0, "fewest", {"1": 0.5, "2": 3.5}, {"u": 0.5, "w": 3.5}, None, [])
    r = simulate_plan(SQUARE, start_out, hand=h, config=QUIET)
    assert r.verdict == "unreachable" and "the start grasp: finger 2" in r.reason


def test_the_square_held_by_the_hand_and_its_joint_trajectory():
    h = planar_hand(SQUARE)
    plan = ir.Plan(4.0, 20.0, "fewest", {"1": 0.5, "2": 2.5}, {"u": 0.5, "w": 2.5}, None, [])
    r = simulate_plan(SQUARE, plan, hand=h, support="vertical", config=QUIET)
    assert r.held, r.summary()
    row = r.trajectory.rows(every=200)[-1]
    assert {"q1_1", "q2_1", "q1_3"} <= set(row)


def test_hands_that_cannot_be_simulated_are_refused():
    plan = ir.Plan(4.0, 20.0, "fewest", {"1": 0.5, "2": 2.5}, {"u": 0.5, "w": 2.5}, None, [])
    with pytest.raises(ir.InvalidInputError, match="an arcs hand"):
        simulate_plan(SQUARE, plan, hand=ir.Hand({1: [(0.0, 2.0)]}))
    with pytest.raises(ir.InvalidInputError, match="made for a shape of perimeter 6"):
        simulate_plan(SQUARE, plan, hand=planar_hand(ir.load_shape("builtin:rectangle")))
    with pytest.raises(ir.InvalidInputError, match="hand must be a Hand"):
        simulate_plan(SQUARE, plan, hand="planar")
    three = ir.Hand.planar(SQUARE, bases=[(0.5, -1), (2, 0.5), (0.5, 2)],
                           links=[(0.5, 0.5, 0.5)] * 3, link_collision=False)
    with pytest.raises(ir.InvalidInputError, match="only two-link fingers"):
        simulate_plan(SQUARE, plan, hand=three)


def test_links_that_would_sweep_through_the_object_make_a_plan_unreachable():
    """A hand made without link collisions reaches the top of the rectangle from below only
    through the object: the simulation refuses to drive it there (it tests the links at every
    in-plane joint sample); the same contacts the links can reach from outside are held."""
    R = ir.Polygon([[0, 0], [2, 0], [2, 1], [0, 1]])
    kw = dict(bases=[(1, -1), (3, 0.5), (-1, 0.5)], links=[(1.5, 1.5)] * 3)
    through = ir.Hand.planar(R, link_collision=False, **kw)
    assert through.reaches(1, 4.0) and through.ik(1, 4.0) is not None
    plan = ir.Plan(6.0, 20.0, "fewest", {"1": 4.0, "2": 1.0}, {"u": 4.0, "w": 1.0}, None, [])
    r = ir.simulate_plan(R, plan, hand=through, config=ir.SimConfig(disturb=False))
    assert r.verdict == "unreachable" and r.failed_step == -1
    assert "finger 1: link 1 would sweep through the object" in r.reason
    ok = ir.Hand.planar(R, **kw)
    plan = ir.Plan(6.0, 20.0, "fewest", {"1": 1.0, "2": 4.0}, {"u": 1.0, "w": 4.0}, None, [])
    assert ir.simulate_plan(R, plan, hand=ok, config=ir.SimConfig(disturb=False)).verdict == "held"
