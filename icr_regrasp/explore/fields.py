"""A request's fields: the explorer's error and the checks of the values a client sends.

Every route of :mod:`icr_regrasp.explore.api` takes a decoded JSON object; the
readers here check one field each (a number, a grasp, a pair of fingers, the
half-angle, an objective, a flag) and refuse a bad value with an
:class:`ExploreError` whose message names the field, which is what the page shows.

Examples
--------
>>> number_field({"u": 1}, "u"), grasp_field({"start": [1, 2.5]}, "start")
(1.0, (1.0, 2.5))
>>> grasp_field({"start": {"3": 4.0, "1": 2.0}}, "start", named=True)
{3: 4.0, 1: 2.0}
>>> number_field({"u": True}, "u")
Traceback (most recent call last):
...
icr_regrasp.explore.fields.ExploreError: 'u' must be a finite number, got a boolean
"""

from __future__ import annotations

import math

from ..core.errors import InvalidInputError
from ..core.options import OBJECTIVES
from ..hand.model import FINGERS

__all__ = [
    "ExploreError",
    "angle_field",
    "fingers_field",
    "flag_field",
    "grasp_field",
    "is_number",
    "number_field",
    "objective_field",
    "size_text",
    "type_name",
]

class ExploreError(InvalidInputError):
    """A request the explorer cannot answer; ``status`` is the HTTP status to send.

    Parameters
    ----------
    message : str
        What the page shows.
    status : int, default 400
        The HTTP status.
    kind : str, default "BadRequest"
        The error's ``type`` in the JSON answer.
    """

    def __init__(self, message, status=400, kind="BadRequest"):
        super().__init__(message)
        self.status = status
        self.kind = kind


def is_number(x) -> bool:
    """Whether ``x`` is a finite JSON number (an int or a float, not a boolean).

    Examples
    --------
    >>> [is_number(x) for x in (1, 2.5, True, float("nan"), "3")]
    [True, True, False, False, False]
    """
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def type_name(x) -> str:
    """The JSON name of ``x``'s type, for a message (``null``, ``a string``, ``an object`` …).

    Examples
    --------
    >>> type_name(None), type_name("x"), type_name({}), type_name(3)
    ('null', 'a string', 'an object', 'int')
    """
    return "null" if x is None else {bool: "a boolean", str: "a string", list: "a list",
                                     dict: "an object"}.get(type(x), type(x).__name__)


def size_text(n) -> str:
    """``n`` bytes as a message says it: ``"78 kB"``, ``"1.1 MB"``.

    Examples
    --------
    >>> size_text(80_000), size_text(1_200_000)
    ('78 kB', '1.1 MB')
    """
    return f"{n / (1 << 20):.1f} MB" if n >= (1 << 20) else f"{n / 1024:.0f} kB"


def number_field(body, key) -> float:
    """The finite number ``body[key]``, as a float.

    Raises
    ------
    ExploreError
        If the field is missing or not a finite number.
    """
    if key not in body:
        raise ExploreError(f"missing field {key!r}")
    x = body[key]
    if not is_number(x):
        raise ExploreError(f"'{key}' must be a finite number, got {type_name(x)}")
    return float(x)


def grasp_field(body, key, named=False):
    """The grasp ``body[key]``: ``[u, w]`` as ``(u, w)``; with ``named`` also ``{"f": u, "g": w}``.

    ``named`` (a hand's graph) accepts two fingers of 1, 2, 3 with their positions and
    returns ``{f: u, g: w}``.

    Raises
    ------
    ExploreError
        If the field is missing or not a grasp.
    """
    if key not in body:
        raise ExploreError(f"missing field {key!r} (a grasp [u, w])")
    x = body[key]
    if named and isinstance(x, dict):
        if not (len(x) == 2 and all(k in ("1", "2", "3") for k in x)
                and all(is_number(c) for c in x.values())):
            raise ExploreError(f"'{key}' must name two different fingers of 1, 2, 3 with finite "
                               f"positions, e.g. {{\"1\": 12.5, \"3\": 40.0}}")
        return {int(f): float(c) for f, c in x.items()}
    if not (isinstance(x, list) and len(x) == 2 and all(is_number(c) for c in x)):
        hint = " or {finger: position} for two fingers" if named else ""
        raise ExploreError(f"'{key}' must be a grasp [u, w] of two finite numbers{hint}")
    return float(x[0]), float(x[1])


def fingers_field(fingers) -> tuple:
    """The two fingers ``(f, g)`` of a hand's grasp (``f`` at ``u``), ``(1, 2)`` for ``None``.

    Raises
    ------
    ExploreError
        Unless ``fingers`` is two different fingers of 1, 2, 3.

    Examples
    --------
    >>> fingers_field(None), fingers_field([3, 1])
    ((1, 2), (3, 1))
    """
    if fingers is None:
        return (1, 2)
    if not (isinstance(fingers, (list, tuple)) and len(fingers) == 2
            and all(isinstance(f, int) and not isinstance(f, bool) for f in fingers)
            and set(fingers) <= set(FINGERS) and fingers[0] != fingers[1]):
        raise ExploreError(f"'fingers' must name two different fingers of 1, 2, 3, got "
                           f"{fingers!r}"[:200])
    return tuple(fingers)


def angle_field(body, default) -> float:
    """The half-angle ``body["half_angle_deg"]`` (``default`` if absent), rounded to 1e-6 degree.

    Raises
    ------
    ExploreError
        Unless it is a number in (0, 90).
    """
    a = body.get("half_angle_deg", default)
    if isinstance(a, float) and not math.isfinite(a):
        raise ExploreError(f"'half_angle_deg' must be finite, got {a!r}")
    if not is_number(a):
        raise ExploreError(f"'half_angle_deg' must be a number, got {type_name(a)}")
    a = float(a)
    if not 0.0 < a < 90.0:
        raise ExploreError(f"'half_angle_deg' must be in (0, 90) degrees, got {a:g}")
    return round(a, 6)


def objective_field(body) -> str:
    """The plan objective ``body["objective"]``: one of the planner's objectives (default
    ``fewest``).
    """
    objective = body.get("objective", "fewest")
    if objective not in OBJECTIVES:
        names = ", ".join(repr(o) for o in OBJECTIVES)
        raise ExploreError(f"'objective' must be one of {names}, got {objective!r}"[:200])
    return objective


def flag_field(body, key, default=True) -> bool:
    """The boolean ``body[key]`` (``default`` if absent); anything else is refused."""
    v = body.get(key, default)
    if not isinstance(v, bool):
        raise ExploreError(f"'{key}' must be true or false, got {type_name(v)}")
    return v
