"""Hands: reachable arcs, forbidden arcs, separation, planar kinematics, the hand JSON format."""

import itertools
import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import icr_regrasp as ir
from icr_regrasp.core.errors import InvalidInputError
from icr_regrasp.geometry.arcs import circular_distance
from icr_regrasp.hand.files import HAND_FORMAT
from icr_regrasp.hand.model import Hand

L_SHAPE = [[0, 0], [4, 0], [4, 1], [1, 1], [1, 3], [0, 3]]   # perimeter 14


@pytest.fixture(scope="module")
def rect():
    return ir.load_shape("builtin:rectangle")                 # [0, 2] x [0, 1], L = 6


@pytest.fixture(scope="module")
def lshape():
    return ir.Polygon(L_SHAPE, name="lshape")


# ------------------------------------------------------------------ free hand
def test_free_hand_reaches_everywhere():
    h = Hand.free()
    assert h.is_free and not h.is_bound and h.kind == "arcs"
    b = h.bind(6.0)
    assert b.is_free and b.perimeter == 6.0 and b.min_separation == 0.0
    for f in (1, 2, 3):
        assert b.reach_of(f).tolist() == [[0.0, 6.0]]
        assert b.reach_fraction(f) == 1.0
        assert b.reaches(f, np.linspace(-7, 13, 41)).all()
    assert Hand(None, perimeter=6.0).is_free
    assert Hand({1: [(0, 6)], 2: [(3, 3 - 1e-12)]}, perimeter=6.0).is_free   # full arcs
    assert not Hand({1: [(0, 5)]}, perimeter=6.0).is_free
    assert not Hand(min_separation=0.1).is_free
    assert b.pair_boxes(1, 2).tolist() == [[0.0, 6.0, 0.0, 6.0]]


def test_free_hand_binds_to_a_polygon(rect):
    assert Hand.free().bind(rect).reach_of(2).tolist() == [[0.0, 6.0]]
    h = Hand.free(perimeter=6.0)
    assert h.bind(rect) is h


# -------------------------------------------------------------- normalisation
def test_arcs_are_sorted_merged_and_split_at_the_seam():
    h = Hand({1: [(5.0, 1.0), (2.0, 3.0), (2.5, 4.0)],
              2: [(1.0, 2.0), (2.0, 2.5)],            # touching arcs merge
              3: [(4.0, 4.0), (6.0, 0.5)]},           # a point is dropped; end L ≡ 0
             perimeter=6.0)
    assert h.reach_of(1).tolist() == [[0.0, 1.0], [2.0, 4.0], [5.0, 6.0]]
    assert h.reach_of(2).tolist() == [[1.0, 2.5]]
    assert h.reach_of(3).tolist() == [[0.0, 0.5]]
    assert h.reaches(1, [6.0, 0.0, -0.5, 1.5, 4.0, 11.5]).tolist() == [
        True, True, True, False, True, True]
    assert h.reaches(2, 2.5) is True and h.reaches(2, 2.6) is False
    assert h.reach_fraction(1) == pytest.approx(4 / 6)


def test_arcs_within_tolerance_of_each_other_or_of_the_ends_merge():
    L = 6.0
    eps = ir.DEFAULT_TOLERANCE.length(L)
    h = Hand({1: [(eps / 2, 1.0), (1.0 + eps / 2, 2.0), (3.0, L + eps / 2)]}, perimeter=L)
    assert h.reach_of(1).tolist() == [[0.0, 2.0], [3.0, L]]


def test_reach_arrays_are_read_only_and_the_hand_is_immutable():
    h = Hand({1: [(1, 2)]}, perimeter=6.0)
    with pytest.raises(ValueError):
        h.reach_of(1)[0, 0] = 0.0
    with pytest.raises(AttributeError):
        h._d = 1.0
    with pytest.raises(AttributeError):
        h.min_separation = 1.0


def test_forbidden_arcs_are_removed_from_every_finger():
    h = Hand({1: [(0.0, 3.0)], 2: [(5.0, 2.0)]}, forbidden=[(5.5, 0.5), (1.0, 1.5)],
             perimeter=6.0)
    assert h.reach_of(1).tolist() == [[0.5, 1.0], [1.5, 3.0]]
    assert h.reach_of(2).tolist() == [[0.5, 1.0], [1.5, 2.0], [5.0, 5.5]]
    assert h.reach_of(3).tolist() == [[0.5, 1.0], [1.5, 5.5]]
    assert h.base_reach_of(1).tolist() == [[0.0, 3.0]]
    assert h.forbidden.tolist() == [[0.0, 0.5], [1.0, 1.5], [5.5, 6.0]]
    assert not h.reaches(3, [0.25, 1.25, 5.75]).any()
    assert Hand(forbidden=[(0, 6)], perimeter=6).reach_of(1).shape == (0, 2)


def test_pair_boxes_are_the_products_of_the_arcs():
    h = Hand({1: [(5, 1)], 2: [(2, 3)]}, perimeter=6)
    assert h.pair_boxes(1, 2).tolist() == [[0, 1, 2, 3], [5, 6, 2, 3]]
    assert h.pair_boxes(2, 1).tolist() == [[2, 3, 0, 1], [2, 3, 5, 6]]
    assert Hand(forbidden=[(0, 6)], perimeter=6).pair_boxes(1, 3).shape == (0, 4)


arc = st.tuples(st.floats(0, 10), st.floats(0, 10))


@settings(max_examples=60, deadline=None)
@given(reach=st.lists(arc, max_size=5), forbidden=st.lists(arc, max_size=3))
def test_normalised_arcs_are_the_same_set(reach, forbidden):
    L = 10.0
    h = Hand({1: reach}, forbidden=forbidden, perimeter=L)
    r = h.reach_of(1)
    assert np.all(r[:, 1] > r[:, 0]) and np.all(r[1:, 0] > r[:-1, 1])   # sorted, disjoint
    assert np.all(r >= 0) and np.all(r <= L)

    def member(arcs, u):
        out = np.zeros(len(u), bool)
        for s, e in arcs:
            out |= (s <= u) & (u <= e) if s <= e else (u >= s) | (u <= e)
        return out

    u = np.linspace(0, L, 2001)[:-1] + 0.00123    # avoid the endpoints
    want = member(reach, u) & ~member(forbidden, u)      # [] reaches nothing
    got = h.reaches(1, u)
    # pieces of zero length are dropped; everything else agrees
    assert np.array_equal(got, want)


# ----------------------------------------------------------------- separation
def test_circular_distance_and_separation():
    assert circular_distance(1.0, 9.0, 10.0) == 2.0
    assert circular_distance(-1.0, 21.0, 10.0) == 2.0
    np.testing.assert_allclose(circular_distance([0, 3], [5, 9], 10), [5, 4])
    h = Hand(min_separation=1.5, perimeter=6.0)
    assert h.separated(0.5, 5.5) is False
    assert h.separated([0.5, 0.5], [2.0, 1.5]).tolist() == [True, False]


def test_separation_is_checked_against_the_perimeter():
    Hand(min_separation=1.99, perimeter=6.0)
    with pytest.raises(InvalidInputError, match=r"min_separation must be < L/3 = 2.*got 2\.0"):
        Hand(min_separation=2.0, perimeter=6.0)
    unbound = Hand(min_separation=2.5)
    with pytest.raises(InvalidInputError, match="min_separation must be < L/3"):
        unbound.bind(6.0)
    assert unbound.bind(14.0).min_separation == 2.5


# -------------------------------------------------------------------- errors
@pytest.mark.parametrize("kwargs, match", [
    ({"reach": {4: [(0, 1)]}}, r"unknown finger 4; the fingers are 1, 2, 3"),
    ({"reach": {0: [(0, 1)]}}, r"unknown finger 0"),
    ({"reach": {"1": [(0, 1)]}}, r"unknown finger '1'"),
    ({"reach": {True: [(0, 1)]}}, r"unknown finger True"),
    ({"reach": [(0, 1)]}, r"reach must be a mapping"),
    ({"reach": {1: [(0, 1, 2)]}}, r"arc 0 of finger 1 must be a \(start, end\) pair"),
    ({"reach": {1: "01"}}, r"finger 1 must be a list of \(start, end\) pairs"),
    ({"reach": {1: [(0, float("nan"))]}}, r"the end of arc 0 of finger 1 must be finite, got nan"),
    ({"reach": {2: [(float("inf"), 1)]}}, r"the start of arc 0 of finger 2 must be finite"),
    ({"reach": {2: [(0, "a")]}}, r"must be a number, got 'a'"),
    ({"reach": {1: [(0, 1), (-0.5, 2)]}, "perimeter": 6.0},
     r"arc 1 of finger 1 \[-0.5, 2.0\] is outside \[0, L\] = \[0, 6\]"),
    ({"reach": {3: [(5, 6.5)]}, "perimeter": 6.0}, r"arc 0 of finger 3 \[5.0, 6.5\] is outside"),
    ({"forbidden": [(7, 1)], "perimeter": 6.0}, r"arc 0 of forbidden arcs \[7.0, 1.0\] is outside"),
    ({"forbidden": [(0, float("nan"))]}, r"forbidden arcs must be finite"),
    ({"min_separation": -0.1}, r"min_separation must be >= 0, got -0.1"),
    ({"min_separation": float("nan")}, r"min_separation must be finite, got nan"),
    ({"min_separation": None}, r"min_separation must be a number, got None"),
    ({"perimeter": 0.0}, r"perimeter must be > 0, got 0.0"),
    ({"perimeter": float("inf")}, r"perimeter must be finite"),
    ({"tolerance": 1e-9}, r"tolerance must be a Tolerance"),
])
def test_bad_arcs_hands_are_refused(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        Hand(**kwargs)


def test_queries_need_a_bound_hand_and_a_known_finger():
    h = Hand({1: [(0, 1)]})
    with pytest.raises(InvalidInputError, match=r"reach_of needs a hand bound to an object"):
        h.reach_of(1)
    with pytest.raises(InvalidInputError, match=r"unknown finger 5"):
        h.bind(6.0).reach_of(5)
    with pytest.raises(InvalidInputError, match=r"ik needs a planar hand"):
        h.bind(6.0).ik(1, 0.5)


# ----------------------------------------------------------- planar: oracle
def oracle_reach(palm, base, links, limits, collision, u):
    """Independent point-wise reachability of a 2-link finger at arc lengths ``u``.

    Law-of-cosines IK (both elbows), limits by trying q + 2πk, and collision
    by the DE-9IM relation of each link with the object (the tip link stopped
    just short of the fingertip, which lies on the boundary).
    """
    P = palm.to_shapely()
    L = palm.perimeter
    l1, l2 = links
    out = np.zeros(len(u), bool)
    for k, p in enumerate(palm.point_at(u)):
        d = p - base
        r = math.hypot(*d)
        if r > l1 + l2 + 1e-12 * L or r < abs(l1 - l2) - 1e-12 * L:
            continue
        c = min(1.0, max(-1.0, (r * r - l1 * l1 - l2 * l2) / (2 * l1 * l2)))
        for q2 in (math.acos(c), -math.acos(c)):
            q1 = math.atan2(d[1], d[0]) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
            if limits is not None and not all(
                    lim is None or any(lim[0] <= q + 2 * math.pi * j <= lim[1] for j in range(-3, 4))
                    for q, lim in zip((q1, q2), limits)):
                continue
            if collision:
                e = base + l1 * np.array([math.cos(q1), math.sin(q1)])
                trim = p + (e - p) * 1e-7
                if any(shapely.relate(shapely.LineString([a, b]), P)[0] != "F"
                       for a, b in ((base, e), (e, trim))):
                    continue
            out[k] = True
            break
    return out


PLANAR_CASES = {
    "annulus": {"bases": [(2.5, 2.5), (5, -1), (-1, 4)], "links": [(2, 1.5), (2.5, 2), (3, 1)],
                    "link_collision": False},
    "collision": {"bases": [(2.5, 2.5), (5, -1), (-1, 4)], "links": [(2, 1.5), (2.5, 2), (3, 1)]},
    "limits": {"bases": [(2.5, 2.5), (5, -1), (-1, 4)], "links": [(2, 1.5), (2.5, 2), (3, 1)],
                   "joint_limits": [[(-math.pi, 0.5), (-2.5, 2.5)], [None, (0.3, 2.8)],
                                 [(-1.5, 0.2), None]]},
    "posed": {"pose": (0.5, -0.25, 0.4), "bases": [(2.5, 2.7), (5, -1), (-1.5, 4)],
                  "links": [(2, 1.5), (2.5, 2), (3, 1)],
                  "joint_limits": [None, [(0.5, 3.0), (-2.8, 2.8)], None]},
}


@pytest.fixture(scope="module")
def planar_hands(lshape):
    return {k: Hand.planar(lshape, resolution=512, **kw) for k, kw in PLANAR_CASES.items()}


@pytest.mark.parametrize("case", sorted(PLANAR_CASES))
def test_planar_reach_agrees_with_pointwise_ik(case, planar_hands):
    h = planar_hands[case]
    kw = PLANAR_CASES[case]
    L = h.perimeter
    u = (np.arange(1400) + 0.37) * (L / 1400)           # dense, off the vertices
    lims = kw.get("joint_limits")
    delta = 1e-6 * L
    for f in (1, 2, 3):
        base = np.array(kw["bases"][f - 1], float)
        args = (h.palm_polygon, base, kw["links"][f - 1], None if lims is None else lims[f - 1],
                kw.get("link_collision", True))
        truth = oracle_reach(*args, u)
        got = h.reaches(f, u)
        # conservative: every sample inside a returned arc is reachable
        assert not np.any(got & ~truth), (f, u[got & ~truth])
        # complete up to the bracketing: no reachable sample is left out
        assert not np.any(truth & ~got), (f, u[truth & ~got])
        arcs = h.reach_of(f)
        assert len(arcs)
        # each endpoint is a transition of the oracle (reachable inside, not outside),
        # except where an arc continues across the seam
        lo, hi = arcs[:, 0], arcs[:, 1]
        inside = np.concatenate([lo + delta, hi - delta])
        assert oracle_reach(*args, inside).all()
        seam = arcs[0, 0] == 0.0 and arcs[-1, 1] == L
        outside = [x - delta for x in lo if not (seam and x == 0.0)] + \
                  [x + delta for x in hi if not (seam and x == L)]
        assert not oracle_reach(*args, np.array(outside)).any()


# Found by random search: a joint-1 limit cuts a gap narrower than a grid step (star),
# and a reachable stretch narrower than a grid step between collisions (L-shape).
NARROW_CASES = {
    "limit-gap": ("star", 3, {
        "bases": [(2.508, -2.971), (3.186, -0.474), (-1.997, -3.222)],
        "links": [(2.829, 2.269), (2.719, 0.936), (1.6512637267205834, 2.3085875925826187)],
        "joint_limits": [None, None, [(1.0734187973081672, 2.8273961358582387), None]],
        "link_collision": False}),
    "collision-sliver": ("lshape", 1, {
        "bases": [(-1.3714809434338795, 2.5791123691094686), (5.226, 3.712), (5.067, 0.737)],
        "links": [(2.501586939947403, 0.670358546314646), (1.102, 1.582), (1.903, 1.943)],
        "joint_limits": [[(-3.2235596470916272, 1.632274059371598),
                       (2.546073255778686, 3.377504266764761)], None, None]}),
}


@pytest.mark.parametrize("case", sorted(NARROW_CASES))
def test_closed_form_events_resolve_features_finer_than_the_grid(case, lshape):
    shape, f, kw = NARROW_CASES[case]
    poly = lshape if shape == "lshape" else ir.load_shape("builtin:star-40").transformed(scale=0.03)
    h = Hand.planar(poly, resolution=16, **kw)        # grid step L/16, far coarser than the feature
    L = h.perimeter
    u = (np.arange(3000) + 0.37) * (L / 3000)
    lims = kw.get("joint_limits")
    truth = oracle_reach(h.palm_polygon, np.array(kw["bases"][f - 1]), kw["links"][f - 1],
                         None if lims is None else lims[f - 1], kw.get("link_collision", True), u)
    got = h.reaches(f, u)
    assert np.array_equal(got, truth)
    widths = np.diff(h.reach_of(f), axis=1).ravel()
    gaps = np.diff(h.reach_of(f).ravel())[1::2]
    assert min(widths.min(), gaps.min() if len(gaps) else L) < L / 16 / 1.4


def test_random_two_link_hands_agree_with_the_oracle(lshape):
    rng = np.random.default_rng(2026)
    hex2 = ir.load_shape("builtin:regular-6").transformed(scale=2)
    S = {id(p): p.to_shapely() for p in (lshape, hex2)}
    for trial in range(6):
        poly = (lshape, hex2)[trial % 2]
        lo, hi = poly.vertices.min(0) - 2, poly.vertices.max(0) + 2
        bases = []
        while len(bases) < 3:
            b = rng.uniform(lo, hi)
            if S[id(poly)].distance(shapely.Point(b)) > 1e-3:
                bases.append(tuple(b))
        links = [tuple(rng.uniform(0.5, 3, 2)) for _ in range(3)]
        lims = [[None if rng.random() < 0.3 else (a, a + rng.uniform(0.5, 5))
                 for a in rng.uniform(-4, 4, 2)] for _ in range(3)]
        coll = trial % 3 != 2
        h = Hand.planar(poly, bases=bases, links=links, joint_limits=lims, link_collision=coll,
                        resolution=64)
        u = (np.arange(500) + rng.random()) * (h.perimeter / 500)
        for f in (1, 2, 3):
            truth = oracle_reach(h.palm_polygon, np.array(bases[f - 1]), links[f - 1],
                                 lims[f - 1], coll, u)
            assert np.array_equal(h.reaches(f, u), truth), (trial, f)


def test_planar_reach_on_the_star_agrees_with_pointwise_ik():
    P = ir.load_shape("builtin:star-128")
    kw = {"pose": (10.0, 20.0, 0.3), "bases": [(0, -130), (140, 90), (-150, 80)],
          "links": [(110, 90), (120, 60), (100, 100)],
          "joint_limits": [[(0, math.pi), (-2.6, 2.6)], None, [None, (0.2, 3.0)]]}
    h = Hand.planar(P, resolution=256, **kw)
    L = h.perimeter
    u = (np.arange(900) + 0.41) * (L / 900)
    for f in (1, 2, 3):
        truth = oracle_reach(h.palm_polygon, np.array(kw["bases"][f - 1], float),
                             kw["links"][f - 1], kw["joint_limits"][f - 1], True, u)
        assert 0.05 < truth.mean() < 0.95
        assert np.array_equal(h.reaches(f, u), truth), f


def test_planar_annulus_endpoints_are_closed_form(planar_hands):
    h = planar_hands["annulus"]
    palm = h.palm_polygon
    for f in (1, 2, 3):
        b = np.array(h.kinematics.bases[f - 1])
        l1, l2 = h.kinematics.links[f - 1]
        for x in h.reach_of(f).ravel():
            if x in (0.0, h.perimeter) or np.any(np.isclose(x, palm.cumulative)):
                continue
            r = np.linalg.norm(palm.point_at(x) - b)
            assert min(abs(r - (l1 + l2)), abs(r - abs(l1 - l2))) <= 1e-12 * h.perimeter


@pytest.mark.parametrize("case", sorted(PLANAR_CASES))
def test_ik_lands_on_the_contact_within_limits_and_clear_of_the_object(case, planar_hands):
    h = planar_hands[case]
    kw = PLANAR_CASES[case]
    P = h.palm_polygon.to_shapely()
    tol = 1e-9 * h.perimeter
    for f in (1, 2, 3):
        arcs = h.reach_of(f)
        us = np.concatenate([arcs.ravel(), [np.mean(a) for a in arcs]])
        for u in us:
            q = h.ik(f, u)
            assert q is not None, (f, u)
            pts = h.forward(f, q)
            assert np.linalg.norm(pts[-1] - h.palm_polygon.point_at(u)) <= tol
            lims = (kw.get("joint_limits") or [None] * 3)[f - 1]
            for qj, lim in zip(q, lims or [None] * len(q)):
                if lim is not None:
                    assert lim[0] <= qj <= lim[1]
            if kw.get("link_collision", True):
                for a, b in itertools.pairwise(pts):
                    inner = shapely.LineString([a, b]).intersection(P.buffer(-tol * 10))
                    assert inner.length <= tol * 10
    # a point no finger reaches has no solution
    far = Hand.planar(h.polygon, bases=[(-5, -5), (9, 9), (9, -5)], links=[(1, 1)] * 3,
                      pose=kw.get("pose", (0, 0, 0)))
    assert far.reach_of(1).shape == (0, 2) and far.ik(1, 2.0) is None


def test_object_pose_rotates_then_translates(lshape):
    th = 0.7
    h = Hand.planar(lshape, pose=(3.0, -2.0, th), bases=[(10, 10)] * 3, links=[(1, 1)] * 3)
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    np.testing.assert_allclose(h.palm_polygon.vertices, lshape.vertices @ R.T + [3.0, -2.0])
    np.testing.assert_allclose(h.palm_polygon.cumulative, lshape.cumulative)
    assert h.perimeter == lshape.perimeter
    assert h.kinematics.pose == (3.0, -2.0, th)


def test_three_link_fingers_reach_their_annulus_and_solve_near_its_edge():
    P = ir.load_shape("builtin:regular-6")
    links = [(1, 1, 0.8), (0.5, 2, 0.5), (1.5, 0.3, 0.4)]
    bases = [(0, -2), (2, 1), (-2, 1)]
    h = Hand.planar(P, bases=bases, links=links, link_collision=False)
    L = h.perimeter
    u = np.linspace(0, L, 1201)
    for f in (1, 2, 3):
        r = np.hypot(*(h.palm_polygon.point_at(u) - bases[f - 1]).T)
        r_max = sum(links[f - 1])
        r_min = max(0.0, 2 * max(links[f - 1]) - r_max)
        assert np.array_equal(h.reaches(f, u), (r >= r_min) & (r <= r_max))
        arcs = h.reach_of(f)
        near_edges = np.concatenate([arcs.ravel(), arcs[:, 0] + 1e-9 * L, arcs[:, 1] - 1e-9 * L])
        for x in np.concatenate([near_edges, u[h.reaches(f, u)][::10]]):
            q = h.ik(f, x)
            assert q is not None and len(q) == 3
            assert np.linalg.norm(h.forward(f, q)[-1] - h.palm_polygon.point_at(x)) <= 1e-9 * L


def test_three_link_fingers_with_limits_and_collisions_are_certified():
    """Every sample of R_f has an IK solution, checked independently (FK, limits, shapely)."""
    P = ir.load_shape("builtin:regular-6")
    lims = [[(0, math.pi), (-1, 1), (-1, 1)], None, [(2, 4), (-2, 0), None]]
    h = Hand.planar(P, bases=[(0, -2), (2, 1), (-2, 1)],
                    links=[(1, 1, 0.8), (0.5, 2, 0.5), (1.5, 0.3, 0.4)], joint_limits=lims,
                    resolution=256, redundancy_samples=8)
    L = h.perimeter
    S = h.palm_polygon.to_shapely()
    u = (np.arange(240) + 0.5) * (L / 240)          # off the vertices (links through a vertex
    #                                                 touch it only up to rounding)
    for f in (1, 2):
        assert h.reach_fraction(f) > 0.05
        for x in u[h.reaches(f, u)]:
            q = h.ik(f, x)
            assert q is not None
            pts = h.forward(f, q)
            assert np.linalg.norm(pts[-1] - h.palm_polygon.point_at(x)) <= 1e-9 * L
            for qj, lim in zip(q, lims[f - 1] or [None] * 3):
                assert lim is None or lim[0] <= qj <= lim[1]
            trim = pts[-1] + (pts[-2] - pts[-1]) * 1e-7
            segs = [*itertools.pairwise(pts[:-1]), (pts[-2], trim)]
            assert all(shapely.relate(shapely.LineString([a, b]), S)[0] == "F" for a, b in segs)


def test_planar_hand_with_forbidden_arcs_and_separation(lshape):
    h = Hand.planar(lshape, forbidden=[(13.0, 1.0)], min_separation=0.5,
                    **PLANAR_CASES["annulus"])
    free = Hand.planar(lshape, **PLANAR_CASES["annulus"])
    for f in (1, 2, 3):
        np.testing.assert_array_equal(h.base_reach_of(f), free.reach_of(f))
        assert not h.reaches(f, [13.5, 0.0, 0.5]).any()
    assert h.min_separation == 0.5 and h.kind == "planar" and not h.is_free


@pytest.mark.parametrize("kwargs, match", [
    ({"links": [(1, -1), (1, 1), (1, 1)]}, r"link 2 of finger 1 must have a positive length, got -1"),
    ({"links": [(1, 1), (0, 1), (1, 1)]}, r"link 1 of finger 2 must have a positive length"),
    ({"links": [(1, 1), (1, 1)]}, r"links must list 3 fingers"),
    ({"links": [(1, 1), (1,), (1, 1)]}, r"finger 2 must have 2 or 3 link lengths, got \(1,\)"),
    ({"links": [(1, 1), (1, 1), (1, 1, 1, 1)]}, r"finger 3 must have 2 or 3 link lengths"),
    ({"links": [(1, float("nan")), (1, 1), (1, 1)]}, r"link 2 of finger 1 must be finite, got nan"),
    ({"bases": [(5, 5), (5, 5)]}, r"bases must list 3 fingers"),
    ({"bases": [(5, 5), (5, 5), (5,)]}, r"the base of finger 3 must be an \(x, y\) pair"),
    ({"bases": [(5, 5), (5, float("inf")), (5, 5)]}, r"the base of finger 2 must be finite"),
    ({"bases": [(5, 5), (0.5, 0.5), (5, 5)]},
     r"the base of finger 2 \[0.5, 0.5\] is inside the object"),
    ({"bases": [(2.0, 0.5), (5, 5), (5, 5)]}, r"the base of finger 1 \[2.0, 0.5\] is inside"),
    ({"bases": [(5, 5), (5, 5), (5, 5)], "pose": (4, 4, 0)}, r"the base of finger 1 .* is inside"),
    ({"pose": (0, 0)}, r"pose must be \(x, y, theta\)"),
    ({"pose": (0, 0, float("nan"))}, r"pose\[2\] must be finite"),
    ({"joint_limits": [None, None]}, r"joint_limits must list 3 fingers"),
    ({"joint_limits": [[(0, 1)], None, None]}, r"finger 1 has 2 joints; its joint limits must"),
    ({"joint_limits": [[(1, 0), None], None, None]},
     r"the limit of joint 1 of finger 1 has lo > hi: \[1.0, 0.0\]"),
    ({"joint_limits": [None, [None, (0, float("nan"))], None]},
     r"the limit of joint 2 of finger 2 must be finite"),
    ({"link_collision": "yes"}, r"link_collision must be True or False"),
    ({"resolution": 4}, r"resolution must be an integer in \[16, 65536\], got 4"),
    ({"redundancy_samples": 0}, r"redundancy_samples must be an integer in \[1, 256\]"),
    ({"min_separation": 2.0}, r"min_separation must be < L/3 = 2"),
    ({"min_separation": -1.0}, r"min_separation must be >= 0"),
    ({"forbidden": [(0, 7)]}, r"arc 0 of forbidden arcs \[0.0, 7.0\] is outside"),
])
def test_bad_planar_hands_are_refused(kwargs, match, rect):
    base = {"bases": [(1, -1), (3, 0.5), (1, 2)], "links": [(1, 1)] * 3}
    with pytest.raises(InvalidInputError, match=match):
        Hand.planar(rect, **{**base, **kwargs})


def test_planar_queries_check_their_arguments(planar_hands):
    h = planar_hands["annulus"]
    with pytest.raises(InvalidInputError, match=r"unknown finger 0"):
        h.ik(0, 1.0)
    with pytest.raises(InvalidInputError, match=r"u must be finite, got nan"):
        h.ik(1, float("nan"))
    with pytest.raises(InvalidInputError, match=r"finger 1 has 2 joints; expected 2 finite angles"):
        h.forward(1, (0.1, 0.2, 0.3))
    with pytest.raises(InvalidInputError, match=r"ik needs a planar hand"):
        Hand.free(perimeter=6).ik(1, 1.0)


def test_a_planar_hand_binds_to_another_object(rect, planar_hands):
    h = planar_hands["annulus"]
    assert h.bind(h.polygon) is h and h.bind(h.perimeter) is h
    r = Hand.planar(rect, bases=[(1, -1), (3, 0.5), (1, 2)], links=[(1, 1)] * 3,
                    link_collision=False)
    big = r.bind(rect.transformed(scale=1.2))
    assert big.perimeter == pytest.approx(7.2) and big.kinematics == r.kinematics
    with pytest.raises(InvalidInputError, match=r"needs the polygon itself"):
        r.bind(7.2)


# ---------------------------------------------------------------------- JSON
def test_arcs_hand_json_round_trip(tmp_path, rect):
    h = Hand({1: [(5, 1)], 3: [(2, 4)]}, forbidden=[(3, 3.5)], min_separation=0.25,
             perimeter=6.0)
    d = h.to_dict()
    assert d == {"format": HAND_FORMAT, "kind": "arcs",
                 "reach": {"1": [[0.0, 1.0], [5.0, 6.0]], "3": [[2.0, 4.0]]},
                 "forbidden": [[3.0, 3.5]], "min_separation": 0.25, "perimeter": 6.0}
    path = tmp_path / "hand.json"
    h.to_json(path)
    back = Hand.from_file(path, rect)
    assert back.to_dict() == d and back == h and hash(back) == hash(h)
    assert back != h.bind(12.0) and back != Hand.free(perimeter=6.0)
    for f in (1, 2, 3):
        np.testing.assert_array_equal(back.reach_of(f), h.reach_of(f))
    assert Hand.from_json(json.dumps(d)).perimeter == 6.0          # the recorded perimeter
    unbound = Hand({2: [(5, 1)]}, min_separation=0.5)
    assert Hand.from_dict(unbound.to_dict()).to_dict() == unbound.to_dict()
    assert Hand.from_dict(unbound.to_dict(), rect).reach_of(2).tolist() == [[0, 1], [5, 6]]


def test_planar_hand_json_round_trip_in_degrees(tmp_path, lshape, planar_hands):
    h = planar_hands["limits"]
    d = h.to_dict()
    assert d["kind"] == "planar" and d["angle_unit"] == "degrees"
    assert d["joint_limits"][0][0] == pytest.approx([-180.0, math.degrees(0.5)])
    assert d["joint_limits"][1][0] is None
    path = tmp_path / "hand.json"
    h.to_json(path)
    back = Hand.from_file(path, lshape)
    for f in (1, 2, 3):
        np.testing.assert_allclose(back.reach_of(f), h.reach_of(f), atol=1e-9 * h.perimeter)
    for a, b in zip(back.kinematics.joint_limits, h.kinematics.joint_limits):
        for x, y in zip(a, b):
            assert (x is None and y is None) or np.allclose(x, y, rtol=1e-14)
    posed = planar_hands["posed"]
    assert posed.to_dict()["pose"] == pytest.approx([0.5, -0.25, math.degrees(0.4)])
    rad = {**posed.to_dict(), "angle_unit": "radians", "pose": [0.5, -0.25, 0.4],
           "joint_limits": [None, [[0.5, 3.0], [-2.8, 2.8]], None]}
    np.testing.assert_allclose(Hand.from_dict(rad, lshape).reach_of(2), posed.reach_of(2),
                               atol=1e-9 * posed.perimeter)


@pytest.mark.parametrize("data, match", [
    ([], r"a hand file holds a JSON object, got list"),
    ({"format": "icr-regrasp-hand/2"}, r"format must be 'icr-regrasp-hand/1', got 'icr-regrasp-hand/2'"),
    ({"format": HAND_FORMAT, "kind": "magic"}, r"kind must be 'arcs' or 'planar', got 'magic'"),
    ({"format": HAND_FORMAT, "reech": {}}, r"unknown keys for a 'arcs' hand: \['reech'\]"),
    ({"format": HAND_FORMAT, "reach": {"4": [[0, 1]]}}, r"unknown finger '4' in reach"),
    ({"format": HAND_FORMAT, "reach": [[0, 1]]}, r"reach must be an object"),
    ({"format": HAND_FORMAT, "reach": {"1": [[0, 7]]}}, r"arc 0 of finger 1 \[0.0, 7.0\] is outside"),
    ({"format": HAND_FORMAT, "reach": {"1": [[0, "x"]]}}, r"must be a number, got 'x'"),
    ({"format": HAND_FORMAT, "min_separation": 3}, r"min_separation must be < L/3"),
    ({"format": HAND_FORMAT, "perimeter": 7.0}, r"made for an object of perimeter 7.0"),
    ({"format": HAND_FORMAT, "kind": "planar", "bases": [], "links": []}, r"needs 'pose'"),
    ({"format": HAND_FORMAT, "kind": "planar", "pose": [0, 0, 0], "bases": [[5, 5]] * 3,
      "links": [[1, 1]] * 3, "angle_unit": "grad"}, r"angle_unit must be 'degrees' or 'radians'"),
    ({"format": HAND_FORMAT, "kind": "planar", "pose": [0, 0, 0], "bases": [[5, 5]] * 3,
      "links": [[1, -1]] * 3}, r"link 2 of finger 1 must have a positive length"),
])
def test_bad_hand_files_are_refused(data, match, rect, tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(InvalidInputError, match=match) as info:
        Hand.from_file(path, rect)
    assert str(info.value).startswith(str(path)) and "\n" not in str(info.value)


def test_unreadable_hand_files_are_refused(tmp_path, rect):
    with pytest.raises(InvalidInputError, match=r"hand file not found"):
        Hand.from_file(tmp_path / "nope.json", rect)
    p = tmp_path / "broken.json"
    p.write_text("{not json")
    with pytest.raises(InvalidInputError, match=r"broken.json: not valid JSON"):
        Hand.from_file(p, rect)
    planar = {"format": HAND_FORMAT, "kind": "planar", "pose": [0, 0, 0],
              "bases": [[5, 5]] * 3, "links": [[1, 1]] * 3}
    with pytest.raises(InvalidInputError, match=r"a planar hand needs the object"):
        Hand.from_dict(planar)


def test_hands_pickle_and_copy(planar_hands):
    import copy
    import pickle

    for h in (Hand({1: [(5, 1)]}, forbidden=[(2, 3)], perimeter=6.0), Hand.free(),
              planar_hands["limits"]):
        for back in (pickle.loads(pickle.dumps(h)), copy.deepcopy(h)):
            assert back == h and back.kind == h.kind
            if h.is_bound:
                np.testing.assert_array_equal(back.reach_of(1), h.reach_of(1))
                assert not back.reach_of(1).flags.writeable
            if h.kind == "planar":
                assert back.ik(1, 5.0) == h.ik(1, 5.0)
            with pytest.raises(AttributeError):
                back._d = 3.0


def test_hand_is_exported():
    assert ir.Hand is Hand and ir.circular_distance is circular_distance


# ------------------------------------------------------------------ one hand, one object
def test_a_hand_made_for_another_object_is_refused_everywhere(rect, lshape):
    """Issue 22 item 2: a bound hand is never re-bound silently."""
    hand = Hand({1: [(0.5, 1.5)]}, perimeter=200)
    with pytest.raises(InvalidInputError, match=r"the hand was made for an object of perimeter "
                       r"200, this object's is 6 \(move it with hand.bind\(polygon\)\)"):
        ir.switching_graph(rect, 15, hand=hand)
    sg = ir.switching_graph(rect, 15, hand=Hand.free(perimeter=6))
    plan = ir.plan_regrasp(sg, *ir.example_query(sg))
    with pytest.raises(InvalidInputError, match="made for an object of perimeter 200"):
        ir.check_plan(rect, 15, plan, hand=hand)
    assert ir.switching_graph(rect, 15, hand=hand.bind(rect)).hand.perimeter == 6   # explicit
    assert ir.switching_graph(rect, 15, hand=Hand({1: [(0.5, 1.5)]})).hand.perimeter == 6


def test_a_planar_hand_made_for_another_shape_is_refused(rect):
    square = ir.Polygon([[0, 0], [1.5, 0], [1.5, 1.5], [0, 1.5]], name="square")   # L = 6 too
    kw = {"bases": [(1, -1), (3, 0.5), (1, 2)], "links": [(1, 1), (1, 1), (1, 1)],
          "link_collision": False}
    hand = Hand.planar(rect, **kw)
    with pytest.raises(InvalidInputError, match="the planar hand was made for another shape"):
        ir.switching_graph(square, 15, hand=hand)
    same = ir.switching_graph(ir.load_shape("builtin:rectangle"), 15, hand=hand)
    assert same.hand is hand                                   # the same object, loaded again
    moved = hand.bind(square)                                  # explicit: recomputed
    assert ir.switching_graph(square, 15, hand=moved).hand is moved


# ------------------------------------------------------------------ bounded, one-line input
PLANAR_KW = {"bases": [(1, -1), (3, 0.5), (1, 2)], "links": [(1, 1), (1, 1), (1, 1)],
             "link_collision": False}


@pytest.mark.parametrize("change, message", [
    ({"resolution": 10**7}, r"resolution must be an integer in \[16, 65536\], got 10000000"),
    ({"redundancy_samples": 10**9}, r"redundancy_samples must be an integer in \[1, 256\]"),
    ({"links": [(1e300, 1)] * 3}, r"link 1 of finger 1 must be at most 1e\+09 in size"),
    ({"links": [(10**400, 1)] * 3}, r"link 1 of finger 1 must be finite, got an integer of 401 digits"),
    ({"bases": [(1e300, 0)] * 3}, r"the base of finger 1 must be at most 1e\+09 in size"),
])
def test_every_planar_parameter_is_bounded_before_work_starts(rect, change, message):
    """Issue 22 items 6 and 11: unbounded parameters cost minutes and gigabytes, or crashed."""
    with pytest.raises(InvalidInputError, match=message):
        Hand.planar(rect, **{**PLANAR_KW, **change})


def _hand_file(tmp_path, text):
    p = tmp_path / "hand.json"
    p.write_text(text)
    return p


@pytest.mark.parametrize("text, message", [
    ('{"format": "icr-regrasp-hand/1", "min_separation": 1, "min_separation": 2}',
     "the key 'min_separation' is given twice"),
    ('{"format": "icr-regrasp-hand/1", "perimeter": NaN}', "perimeter must be finite, got nan"),
    ('{"format": "icr-regrasp-hand/1", "min_separation": 1' + "0" * 400 + "}",
     "min_separation must be finite"),
])
def test_hand_file_values_are_refused_in_one_line(rect, tmp_path, text, message):
    p = _hand_file(tmp_path, text)
    with pytest.raises(InvalidInputError, match=message) as info:
        Hand.from_file(p, rect)
    assert str(info.value).startswith(str(p)) and "\n" not in str(info.value)


def test_hand_files_obey_the_input_size_cap(rect, tmp_path, monkeypatch):
    """Issue 22 item 7: a 66 MB hand file was read whole."""
    p = _hand_file(tmp_path, '{"format": "icr-regrasp-hand/1"' + " " * 5000 + "}")
    monkeypatch.setenv("ICR_REGRASP_MAX_FILE_BYTES", "1000")
    with pytest.raises(ir.TooLargeError, match=r"hand file .* is larger than the limit of 1000 bytes"):
        Hand.from_file(p, rect)
    monkeypatch.delenv("ICR_REGRASP_MAX_FILE_BYTES")
    assert Hand.from_file(p, rect).perimeter == 6


def test_an_arc_typed_from_the_printed_perimeter_is_accepted():
    P = ir.load_shape("builtin:star-40")
    L = P.perimeter
    printed = float(f"{L:.6g}")
    assert printed > L + P.tolerance.length(L)          # the case the issue met
    h = Hand({1: [(0.0, printed)]}).bind(P)
    assert h.reach_of(1).tolist() == [[0.0, L]]
    with pytest.raises(InvalidInputError, match=r"is outside \[0, L\] = \[0, 563\.09\d+\]"):
        Hand({1: [(0.0, 1.01 * L)]}).bind(P)


def test_reaches_refuses_what_is_not_an_arc_length(rect):
    h = Hand({1: [(0.5, 1.5)]}).bind(rect)
    with pytest.raises(InvalidInputError, match="arc length must be a number or an array of "
                       "numbers, got 'a'"):
        h.reaches(1, "a")


@pytest.mark.parametrize("reach", [{1: [], 2: [], 3: []}, "tiny links"])
def test_a_hand_that_reaches_nothing_has_an_empty_graph(reach):
    """Issue 22 item 9: an empty hand is a valid hand with an empty graph, never IndexError."""
    P = ir.load_shape("builtin:star-40")
    if reach == "tiny links":
        hand = Hand.planar(P, bases=[(0, -400), (400, 0), (0, 400)], links=[(1e-300, 1e-300)] * 3)
    else:
        hand = Hand(reach)
    sg = ir.switching_graph(P, 15, hand=hand)
    assert (sg.num_nodes, sg.num_edges) == (0, 0)
    assert ir.switch_margins(sg) == {}
    assert ir.example_query(sg) is None
    assert sg.nodes_at([1.0], [50.0], pair=(1, 2)).tolist() == [-1]
    with pytest.raises(ir.NotForceClosure, match="not strictly force closure"):
        ir.plan_regrasp(sg, (1.0, 100.0), (50.0, 200.0))
