"""Shared fixtures: known-answer shapes in one place."""

import numpy as np
import pytest

import icr_regrasp as ir

BENCHMARK_SHAPES = ["star-128", "blob-256", "blob-300", "gear-200"]
ANGLES = [10.0, 15.0, 20.0]


def arc_hand(L, seed, d_frac, *, first=(0.35, 0.6), second=(0.65, 0.75), width=0.15):
    """Random reach: per finger an arc of ``first`` × L, and with probability 1/2 a second
    arc of ``width`` × L starting ``second`` × L after the first (some across the seam);
    separation ``d_frac`` × L."""
    rng = np.random.default_rng(seed)
    reach = {}
    for f in (1, 2, 3):
        s = rng.uniform(0, L)
        arcs = [(s, (s + rng.uniform(*first) * L) % L)]
        if rng.random() < 0.5:
            t = (s + rng.uniform(*second) * L) % L
            arcs.append((t, (t + width * L) % L))
        reach[f] = arcs
    return ir.Hand(reach, min_separation=d_frac * L)

# A non-convex L-shape and a "C" with a deep notch: expansive pieces exist on these.
L_SHAPE = [[0, 0], [4, 0], [4, 1], [1, 1], [1, 3], [0, 3]]
C_SHAPE = [[0, 0], [5, 0], [5, 4], [0, 4], [0, 3], [4, 3], [4, 1], [0, 1]]


@pytest.fixture(scope="session")
def benchmark_polygons():
    return {n: ir.load_shape(f"builtin:{n}") for n in BENCHMARK_SHAPES}


@pytest.fixture(scope="session")
def small_shapes():
    """Small shapes of every kind (convex, non-convex, parallel edges, wrapping nodes)."""
    return {
        "rectangle": ir.Polygon([[0, 0], [2, 0], [2, 1], [0, 1]], name="rectangle"),
        "triangle": ir.load_shape("builtin:triangle"),
        "hexagon": ir.load_shape("builtin:regular-6"),
        "lshape": ir.Polygon(L_SHAPE, name="lshape"),
        "cshape": ir.Polygon(C_SHAPE, name="cshape"),
        "star-40": ir.load_shape("builtin:star-40"),
        "gear-48": ir.load_shape("builtin:gear-48"),
        "circle-40": ir.load_shape("builtin:regular-40"),
        "blob-60": ir.load_shape("builtin:blob-60"),
    }


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
