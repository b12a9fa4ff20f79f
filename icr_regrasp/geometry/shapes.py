"""Built-in shapes and parametric shape families.

``builtin:NAME`` names one of the shipped benchmark outlines (``star-128``,
``blob-256``, ``blob-300``, ``gear-200``) or a parametric family member
``FAMILY-N`` (``regular-8``, ``star-64``, ``gear-120``, ``blob-500``,
``ellipse-40``) or ``rectangle`` / ``square`` / ``triangle``.

Every family is a *radial* outline ``r(θ) > 0`` sampled at ``n`` equally
spaced angles ``θ_k = 2πk/n``: the polygon is star-shaped about the origin
with angular gaps ``2π/n < π``, so it is a simple polygon for every ``n >= 3``
and every admissible parameter (the tests check this with shapely for many
``n`` and seeds).  Each family function returns the ``(n, 2)`` vertex array,
counter-clockwise, ``v_0`` at angle 0.
"""

from __future__ import annotations

import json
import numbers
import re
from importlib import resources

import numpy as np

from ..core.errors import InvalidInputError, TooLargeError
from ..core.tolerance import DEFAULT_TOLERANCE
from .polygon import Polygon

__all__ = [
    "builtin", "builtin_names", "benchmark_names", "family_of", "family_members",
    "regular", "star", "gear", "blob", "ellipse", "rectangle", "FAMILIES", "DEFAULT_SIZES",
]

DEFAULT_SIZES = (32, 64, 128, 256)
"""The sizes ``n`` that ``builtin:FAMILY`` expands to when no sizes are given."""


def benchmark_names() -> list[str]:
    """Names of the shipped benchmark outlines (the paper-style test shapes).

    Examples
    --------
    >>> benchmark_names()
    ['blob-256', 'blob-300', 'gear-200', 'star-128']
    """
    folder = resources.files("icr_regrasp") / "data" / "shapes"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".json"))


def builtin_names() -> list[str]:
    """All names accepted by :func:`builtin` (families shown as ``FAMILY-N``)."""
    return benchmark_names() + ["rectangle", "square", "triangle"] + [f"{f}-N" for f in FAMILIES]


def builtin(name: str, *, tolerance=DEFAULT_TOLERANCE, max_edges=None) -> Polygon:
    """A built-in shape by name.

    ``FAMILY-N`` takes ``N`` in ASCII digits.  With ``max_edges``, a family
    member with more edges is refused before its vertices are generated.

    Raises
    ------
    InvalidInputError
        If the name is unknown.
    TooLargeError
        If ``N`` exceeds ``max_edges``.

    Examples
    --------
    >>> builtin("gear-200").n
    200
    >>> builtin("regular-6").perimeter
    6.0...
    """
    if not isinstance(name, str):
        raise InvalidInputError(f"a built-in shape name is a string, got {type(name).__name__}")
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
    family, n = family_of(name)
    if family is not None and n >= 3:
        if max_edges is not None and n > max_edges:
            raise TooLargeError(f"builtin:{name} has {n} edges, more than max_edges={max_edges}; "
                                f"pass max_edges={n} or more (CLI: --max-edges) to allow it")
        return Polygon(FAMILIES[family](n), name=name, tolerance=tolerance)
    shown = name if len(name) <= 60 else name[:60] + "…"
    raise InvalidInputError(f"unknown built-in shape {shown!r}; known: {', '.join(builtin_names())}")


def family_of(name: str):
    """The family of a shape name ``FAMILY-N`` and its ``n``, or ``(None, None)``.

    Examples
    --------
    >>> family_of("star-64"), family_of("blob-256"), family_of("rectangle")
    (('star', 64), ('blob', 256), (None, None))
    """
    family, _, count = str(name).rpartition("-")
    if family in FAMILIES and _DIGITS.fullmatch(count):
        return family, int(count)
    return None, None


_DIGITS = re.compile(r"[0-9]{1,18}")   # ASCII digits only (not '³' or '٣'); at most 10**18


def family_members(family: str, sizes=None, *, max_edges=None) -> list[str]:
    """The built-in names ``FAMILY-N`` for each ``N`` in ``sizes`` (default :data:`DEFAULT_SIZES`).

    Raises
    ------
    InvalidInputError
        If the family is unknown or a size is not an integer >= 3.
    TooLargeError
        If a size exceeds ``max_edges`` (checked before anything is generated).

    Examples
    --------
    >>> family_members("star", [16, 32])
    ['star-16', 'star-32']
    """
    if family not in FAMILIES:
        raise InvalidInputError(f"unknown shape family {family!r}; known: {', '.join(FAMILIES)}")
    sizes = DEFAULT_SIZES if sizes is None else sizes
    out = []
    for n in sizes:
        name = f"{family}-{_count(n)}"
        if max_edges is not None and int(n) > max_edges:
            raise TooLargeError(f"builtin:{name} has {n} edges, more than max_edges={max_edges}; "
                                f"pass max_edges={n} or more (CLI: --max-edges) to allow it")
        out.append(name)
    return out


def rectangle(width=2.0, height=1.0) -> np.ndarray:
    """Vertices of an axis-aligned rectangle with a corner at the origin.

    Examples
    --------
    >>> rectangle(2, 1).tolist()
    [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]
    """
    _positive(width=width, height=height)
    return np.array([[0, 0], [width, 0], [width, height], [0, height]], dtype=float)


def regular(n: int, *, radius=None) -> np.ndarray:
    """A regular n-gon with unit side (or the given circumradius), v_0 at angle 0.

    Examples
    --------
    >>> v = regular(4)
    >>> round(float(np.hypot(*(v[1] - v[0]))), 12)
    1.0
    """
    n = _count(n)
    if radius is None:
        radius = 1.0 / (2 * np.sin(np.pi / n))
    _positive(radius=radius)
    return _radial(n, np.full(n, float(radius)))


def ellipse(n: int, *, a=2.0, b=1.0) -> np.ndarray:
    """A convex polygon inscribed in an ellipse with semi-axes ``a`` (x) and ``b`` (y).

    Examples
    --------
    >>> ellipse(4).round(12).tolist()
    [[2.0, 0.0], [0.0, 1.0], [-2.0, 0.0], [-0.0, -1.0]]
    """
    n = _count(n)
    _positive(a=a, b=b)
    t = _angles(n)
    return np.stack([a * np.cos(t), b * np.sin(t)], axis=1)


def star(n: int, *, arms=5, depth=0.45, radius=50.0) -> np.ndarray:
    """A smooth star: ``r(θ) = radius * (1 + depth * cos(arms θ))`` sampled at n angles.

    Parameters
    ----------
    n : int
        Number of vertices (>= 3).
    arms : int, default 5
        Number of arms (>= 1).
    depth : float, default 0.45
        Relative arm depth, ``0 <= depth < 1`` (so that ``r > 0``).
    radius : float, default 50

    Examples
    --------
    >>> v = star(10, arms=5, depth=0.5, radius=2.0)
    >>> np.hypot(v[:, 0], v[:, 1]).round(12)[:2].tolist()
    [3.0, 1.0]
    """
    n = _count(n)
    arms = _count(arms, "arms", low=1)
    _positive(radius=radius)
    if not 0 <= depth < 1:
        raise InvalidInputError(f"star depth must be in [0, 1), got {depth!r}")
    t = _angles(n)
    return _radial(n, radius * (1 + depth * np.cos(arms * t)))


def gear(n: int, *, teeth=None, radius=50.0, tooth=6.0) -> np.ndarray:
    """A gear: radius ``radius`` at the roots and ``radius + tooth`` on the teeth.

    Sample ``k`` lies on a tooth when the first half of its tooth period
    holds it; with ``n`` a multiple of ``2 * teeth`` the teeth are regular.

    Parameters
    ----------
    n : int
        Number of vertices (>= 3).
    teeth : int, optional
        Number of teeth (default ``max(n // 8, 3)``, so 8 samples per tooth).
    radius, tooth : float
        Root radius and tooth height (both > 0).

    Examples
    --------
    >>> v = gear(16, teeth=2, radius=1.0, tooth=1.0)
    >>> np.hypot(v[:, 0], v[:, 1]).round(12)[:8].tolist()
    [2.0, 2.0, 2.0, 2.0, 1.0, 1.0, 1.0, 1.0]
    """
    n = _count(n)
    teeth = max(n // 8, 3) if teeth is None else _count(teeth, "teeth", low=1)
    _positive(radius=radius, tooth=tooth)
    # integer arithmetic: the phase of sample k is (k * teeth mod n) / n, exact
    phase = (np.arange(n) * teeth) % n
    r = radius + tooth * (2 * phase < n)
    return _radial(n, r.astype(float))


def blob(n: int, *, seed=0, harmonics=6, amplitude=0.25, radius=50.0) -> np.ndarray:
    """A Fourier blob: a random radial outline with a few harmonics.

    ``r(θ) = radius * (1 + Σ_k a_k cos(kθ + φ_k))`` with ``a_k ~ amplitude * N(0, 1) / k``
    and uniform phases, clipped below at ``0.2 * radius`` so that ``r > 0``.
    The outline depends on ``seed`` only (not on ``n``), so ``blob(n)`` for
    growing ``n`` samples the same curve more finely.

    Examples
    --------
    >>> blob(50, seed=3).shape
    (50, 2)
    >>> bool(np.allclose(blob(64, seed=1)[::2], blob(32, seed=1)))
    True
    """
    n = _count(n)
    harmonics = _count(harmonics, "harmonics", low=1)
    _positive(radius=radius)
    if not (np.isfinite(amplitude) and amplitude >= 0):
        raise InvalidInputError(f"blob amplitude must be finite and >= 0, got {amplitude!r}")
    rng = np.random.default_rng(seed)
    t = _angles(n)
    k = np.arange(1, harmonics + 1)
    amp = amplitude * rng.standard_normal(harmonics) / k
    ph = rng.uniform(0, 2 * np.pi, harmonics)
    r = radius * (1 + (amp[None, :] * np.cos(k[None, :] * t[:, None] + ph[None, :])).sum(1))
    r = np.maximum(r, 0.2 * radius)
    return _radial(n, r)


FAMILIES = {"regular": regular, "star": star, "gear": gear, "blob": blob, "ellipse": ellipse}


# ---------------------------------------------------------------- helpers
def _count(n, what="n", low=3) -> int:
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or int(n) < low:
        raise InvalidInputError(f"{what} must be an integer >= {low}, got {n!r}")
    return int(n)


def _positive(**values) -> None:
    for key, val in values.items():
        try:
            ok = bool(np.isfinite(val) and val > 0)
        except TypeError:
            ok = False
        if not ok:
            raise InvalidInputError(f"{key} must be a finite number > 0, got {val!r}")


def _angles(n: int) -> np.ndarray:
    return 2 * np.pi * np.arange(n) / n


def _radial(n: int, r: np.ndarray) -> np.ndarray:
    t = _angles(n)
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)
