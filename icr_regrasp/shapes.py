"""Built-in shapes and parametric shape families.

``builtin:NAME`` names one of the shipped benchmark outlines (``star-128``,
``blob-256``, ``blob-300``, ``gear-200``) or a parametric family member
``FAMILY-N`` (``regular-8``, ``star-64``, ``gear-120``, ``blob-500``,
``ellipse-40``) or ``rectangle`` / ``square`` / ``triangle``.
"""

from __future__ import annotations

import json
from importlib import resources

import numpy as np

from .errors import InvalidInputError
from .polygon import Polygon
from .tolerance import DEFAULT_TOLERANCE

__all__ = [
    "builtin", "builtin_names", "benchmark_names",
    "regular", "star", "gear", "blob", "ellipse", "rectangle", "FAMILIES",
]


def benchmark_names() -> list[str]:
    """Names of the shipped benchmark outlines (the paper-style test shapes)."""
    folder = resources.files("icr_regrasp") / "data" / "shapes"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".json"))


def builtin_names() -> list[str]:
    """All names accepted by :func:`builtin` (families shown as ``FAMILY-N``)."""
    return benchmark_names() + ["rectangle", "square", "triangle"] + [f"{f}-N" for f in FAMILIES]


def builtin(name: str, *, tolerance=DEFAULT_TOLERANCE) -> Polygon:
    """A built-in shape by name.

    Raises
    ------
    InvalidInputError
        If the name is unknown.

    Examples
    --------
    >>> builtin("gear-200").n
    200
    >>> builtin("regular-6").perimeter
    6.0...
    """
    if name in benchmark_names():
        f = resources.files("icr_regrasp") / "data" / "shapes" / f"{name}.json"
        data = json.loads(f.read_text(encoding="utf-8"))
        return Polygon(data["vertices"], name=name, tolerance=tolerance)
    if name == "rectangle":
        return Polygon(rectangle(2.0, 1.0), name=name, tolerance=tolerance)
    if name == "square":
        return Polygon(rectangle(1.0, 1.0), name=name, tolerance=tolerance)
    if name == "triangle":
        return Polygon(regular(3), name=name, tolerance=tolerance)
    family, _, count = name.rpartition("-")
    if family in FAMILIES and count.isdigit() and int(count) >= 3:
        return Polygon(FAMILIES[family](int(count)), name=name, tolerance=tolerance)
    raise InvalidInputError(f"unknown built-in shape {name!r}; known: {', '.join(builtin_names())}")


def rectangle(width=2.0, height=1.0) -> np.ndarray:
    """Vertices of an axis-aligned rectangle with a corner at the origin."""
    return np.array([[0, 0], [width, 0], [width, height], [0, height]], dtype=float)


def regular(n: int, *, radius=None) -> np.ndarray:
    """A regular n-gon with unit side (or the given circumradius), v_0 at angle 0."""
    if radius is None:
        radius = 1.0 / (2 * np.sin(np.pi / n))
    t = 2 * np.pi * np.arange(n) / n
    return radius * np.stack([np.cos(t), np.sin(t)], axis=1)


def ellipse(n: int, *, a=2.0, b=1.0) -> np.ndarray:
    """A polygon inscribed in an ellipse with semi-axes a, b."""
    t = 2 * np.pi * np.arange(n) / n
    return np.stack([a * np.cos(t), b * np.sin(t)], axis=1)


def star(n: int, *, arms=5, depth=0.45, radius=50.0) -> np.ndarray:
    """A smooth star: radius ``radius * (1 + depth * cos(arms θ))`` sampled at n points."""
    t = 2 * np.pi * np.arange(n) / n
    r = radius * (1 + depth * np.cos(arms * t))
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


def gear(n: int, *, teeth=None, radius=50.0, tooth=6.0) -> np.ndarray:
    """A gear with square-ish teeth, n vertices (n rounded down to a multiple of 4 teeth)."""
    teeth = teeth or max(n // 8, 3)
    t = 2 * np.pi * np.arange(n) / n
    phase = (t * teeth / (2 * np.pi)) % 1.0
    r = radius + tooth * (phase < 0.5)
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


def blob(n: int, *, seed=0, harmonics=6, amplitude=0.25, radius=50.0) -> np.ndarray:
    """A Fourier blob: a star-shaped random outline with a few harmonics."""
    rng = np.random.default_rng(seed)
    t = 2 * np.pi * np.arange(n) / n
    k = np.arange(1, harmonics + 1)
    amp = amplitude * rng.standard_normal(harmonics) / k
    ph = rng.uniform(0, 2 * np.pi, harmonics)
    r = radius * (1 + (amp[None, :] * np.cos(k[None, :] * t[:, None] + ph[None, :])).sum(1))
    r = np.maximum(r, 0.2 * radius)
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


FAMILIES = {"regular": regular, "star": star, "gear": gear, "blob": blob, "ellipse": ellipse}
