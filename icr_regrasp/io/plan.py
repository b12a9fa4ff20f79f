"""Regrasp plans and their file formats ``icr-regrasp-plan/1`` and ``/2``.

:class:`Plan` is what the planner returns and what the checker, the pictures
and the command line read; the format (DESIGN.md, "Plans") is written by
:meth:`Plan.to_dict` and read and validated by :meth:`Plan.from_dict` — the
one reader of plan files in the package.

Format ``/2`` adds the hand: ``"hand"`` (an ``icr-regrasp-hand/1`` dict or
null), a start naming any two fingers (``{"1": u, "3": w}``) and a goal that
may name its fingers (``{"2": u, "3": w}``) instead of ``{"u": u, "w": w}``.  A
plan that records a hand is written as ``/2``; one without a hand, starting
with fingers 1 and 2 and an unnamed goal, is written as ``/1`` (it is one),
so that readers of ``/1`` keep reading it.  Both are read.

Both formats may carry ``"shape"``, the fingerprint of the shape the plan was
made for (:attr:`~icr_regrasp.geometry.polygon.Polygon.fingerprint`): optional,
so plans without it (older files) read as before, and readers that do not know
it ignore it.  :meth:`Plan.check_shape` refuses a plan for another shape.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import PlanFormatError, ShapeMismatchError
from ..core.options import OBJECTIVES
from ..core.tolerance import DEFAULT_TOLERANCE, LOW_CLEARANCE_REL

__all__ = ["PLAN_FORMAT", "PLAN_FORMAT_HAND", "PLAN_FORMATS", "OBJECTIVES", "Plan", "read_plan",
           "same_grasp"]

PLAN_FORMAT = "icr-regrasp-plan/1"
PLAN_FORMAT_HAND = "icr-regrasp-plan/2"
PLAN_FORMATS = (PLAN_FORMAT, PLAN_FORMAT_HAND)


@dataclass
class Plan:
    """A regrasp plan in the ``icr-regrasp-plan/1`` format (DESIGN.md, "Plans").

    Attributes
    ----------
    perimeter, half_angle_deg : float
        The object's perimeter ``L`` and the friction-cone half-angle.
    objective : {"fewest", "robust"}
    start : dict
        ``{"1": u, "2": w}``: finger 1 at ``u``, finger 2 at ``w``, finger 3 free.
    goal : dict
        ``{"u": u, "w": w}``: the two grasping fingers end on these positions
        (either finger on either position).
    robustness : float or None
        The smallest switch margin (robust plans with a switch), else ``None``.
    steps : list of dict
        ``{"kind": "align", "fingers": [f, g], "path": [[x_f, x_g], ...],
        "clearance": s}`` or ``{"kind": "switch", "keep": k, "release": r,
        "place": p, "at": x, "margin": t | None, "squares": [[c, x_r, t],
        [c, x, t]] | None}``.  Empty only when the start already is the goal
        grasp (:func:`same_grasp`).
    stats : dict
        Query statistics (not written to JSON).
    hand : dict or None
        The hand the plan was made for (``icr-regrasp-hand/1`` dict), format ``/2``.
    shape : dict or None
        The fingerprint of the shape the plan was made for (``{"vertices": n,
        "perimeter": L, "sha256": ...}``, :attr:`Polygon.fingerprint
        <icr_regrasp.geometry.polygon.Polygon.fingerprint>`), or ``None`` (not recorded).

    Examples
    --------
    >>> p = Plan(6.0, 10.0, "fewest", {"1": 1.0, "2": 4.0}, {"u": 1.5, "w": 3.5}, None,
    ...          [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.5, 3.5]]}])
    >>> p.num_switches, p.travel
    (0, 1.0)
    >>> Plan.from_json(p.to_json()) == p
    True
    """

    perimeter: float
    half_angle_deg: float
    objective: str
    start: dict
    goal: dict
    robustness: float | None
    steps: list
    stats: dict = field(default_factory=dict, compare=False, repr=False)
    hand: dict | None = None
    shape: dict | None = None

    @property
    def num_switches(self) -> int:
        """Number of finger switches."""
        return sum(1 for s in self.steps if s["kind"] == "switch")

    @property
    def travel(self) -> float:
        """Total finger travel: ``sum |Δ|`` of both fingers along every align path."""
        tot = 0.0
        for s in self.steps:
            if s["kind"] == "align" and len(s["path"]) > 1:
                tot += float(np.abs(np.diff(np.asarray(s["path"], float), axis=0)).sum())
        return tot

    @property
    def min_clearance(self) -> float | None:
        """The smallest clearance of the align steps (``None`` without one)."""
        cs = [s["clearance"] for s in self.steps
              if s["kind"] == "align" and s.get("clearance") is not None]
        return float(min(cs)) if cs else None

    def notes(self) -> list:
        """Remarks a user should read with the plan (an empty list when there are none).

        A fewest-switch plan whose smallest align clearance is below
        ``LOW_CLEARANCE_REL * L`` (:mod:`icr_regrasp.core.tolerance`) runs close to
        the edge of force closure; the note says so and suggests the robust
        objective.

        Examples
        --------
        >>> p = Plan(6.0, 10.0, "fewest", {"1": 1.0, "2": 4.0}, {"u": 1.5, "w": 3.5}, None,
        ...          [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.5, 3.5]],
        ...            "clearance": 1e-4}])
        >>> print(p.notes()[0])
        note: the smallest clearance 0.0001 is 1.7e-05 of the perimeter ...
        """
        out = []
        clr = self.min_clearance
        if self.objective == "fewest" and clr is not None and clr < LOW_CLEARANCE_REL * self.perimeter:
            out.append(f"note: the smallest clearance {clr:.3g} is {clr / self.perimeter:.2g} of the "
                       f"perimeter (below {LOW_CLEARANCE_REL:g}·L): the fingers pass close to the edge "
                       "of force closure; --objective robust (objective='robust') keeps them further "
                       "inside")
        return out

    def to_dict(self) -> dict:
        """The JSON-ready plan (exactly the DESIGN.md fields, plus step extras)."""
        v1 = self.hand is None and set(self.start) == {"1", "2"} and set(self.goal) == {"u", "w"}
        out = {"format": PLAN_FORMAT if v1 else PLAN_FORMAT_HAND, "perimeter": float(self.perimeter),
               "half_angle_deg": float(self.half_angle_deg), "objective": self.objective,
               "start": {k: float(v) for k, v in self.start.items()},
               "goal": {k: float(v) for k, v in self.goal.items()},
               "robustness": None if self.robustness is None else float(self.robustness),
               "steps": [dict(s) for s in self.steps]}
        if not v1:
            out["hand"] = self.hand
        if self.shape is not None:
            out["shape"] = dict(self.shape)
        return out

    def check_shape(self, polygon) -> None:
        """Refuse a plan made for another shape than ``polygon`` (one line, the values).

        The perimeter must agree (within the polygon's tolerance), and when the
        plan records its shape's fingerprint, also the vertex count and hash.

        Raises
        ------
        ShapeMismatchError
            If the plan is for another shape.

        Examples
        --------
        >>> import icr_regrasp as ir
        >>> sg = ir.switching_graph("builtin:star-40", 15)
        >>> plan = ir.plan_regrasp(sg, *ir.example_query(sg))
        >>> plan.check_shape(sg.polygon)
        >>> plan.check_shape(ir.load_shape("builtin:star-64"))
        Traceback (most recent call last):
        ...
        icr_regrasp.core.errors.ShapeMismatchError: the plan is for another shape: ...
        """
        fp = polygon.fingerprint
        mine = self.shape or {"perimeter": self.perimeter}
        same_l = polygon.tolerance.same_value(float(mine["perimeter"]), fp["perimeter"])
        if same_l and all(mine.get(k, fp[k]) == fp[k] for k in ("vertices", "sha256")):
            return
        raise ShapeMismatchError(f"the plan is for another shape: it was made for {_told(mine)}; "
                                 f"{getattr(polygon, 'name', 'this shape')} has {_told(fp)}")

    def to_json(self, *, indent=1) -> str:
        """The plan as JSON text."""
        return json.dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_dict(cls, data) -> "Plan":
        """Read and validate a plan dict.

        Raises
        ------
        PlanFormatError
            If a field is missing or malformed; the message names the field.
        """
        return read_plan(data)

    @classmethod
    def from_json(cls, text) -> "Plan":
        """Read and validate a plan from JSON text (see :meth:`from_dict`).

        Examples
        --------
        >>> Plan.from_json('{"format": "icr-regrasp-plan/3"}')
        Traceback (most recent call last):
        ...
        icr_regrasp.core.errors.PlanFormatError: format: expected 'icr-regrasp-plan/1' or ...
        """
        try:
            data = json.loads(text)
        except RecursionError as err:
            raise PlanFormatError("not valid JSON: nested too deeply") from err
        except (ValueError, TypeError) as err:  # JSONDecodeError, or a too-long integer
            raise PlanFormatError(f"not valid JSON: {_short(err)}") from err
        return read_plan(data)

    def __str__(self) -> str:
        """The plan's text (:meth:`describe` without the shape: contacts as arc lengths)."""
        return self.describe(None)

    def describe(self, polygon) -> str:
        """A numbered list a person can follow (contacts as edge + fraction and x, y).

        With ``polygon=None`` the contacts are given as arc lengths.  A finger that
        does not move during an align step "stays on" its contact; one that ends
        where it started (as shown) "slides away and back to" it.

        Examples
        --------
        >>> p = Plan(6.0, 10.0, "fewest", {"1": 1.0, "2": 4.0}, {"u": 1.5, "w": 4.0}, None,
        ...          [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.5, 4.0]]}])
        >>> print(p)
        plan (fewest): 0 switch(es), travel 0.5; perimeter 6, half-angle 10 deg
        start: finger 1 on arc length 1, finger 2 on arc length 4, finger 3 free
          1. align fingers 1 and 2 (2 path points):
               finger 1 slides from arc length 1 to arc length 1.5
               finger 2 stays on arc length 4
        goal reached: grasp at arc lengths 1.5 and 4
        """
        def where(x):
            if polygon is None:
                return f"arc length {x:.6g}"
            e, f, px, py = polygon.contact(x)
            return f"edge {e} at {f:.3f} (x={px:.4g}, y={py:.4g})"

        def moves(path, i, name):
            col = [q[i] for q in path]
            if min(col) == max(col):
                return f"       finger {name} stays on {where(col[0])}"
            a, b = where(col[0]), where(col[-1])
            if a == b:         # it moves out of the way and back (the same place when shown)
                return f"       finger {name} slides away and back to {a}"
            return f"       finger {name} slides from {a} to {b}"

        L = self.perimeter
        head = (f"plan ({self.objective}): {self.num_switches} switch(es), travel {self.travel:.4g}"
                + ("" if self.robustness is None else f", robustness {self.robustness:.4g}")
                + f"; perimeter {L:.6g}, half-angle {self.half_angle_deg:g} deg")
        (f1, x1), (f2, x2) = sorted(self.start.items())
        f3 = ({"1", "2", "3"} - {f1, f2}).pop()
        lines = [head, f"start: finger {f1} on {where(x1)}, finger {f2} on {where(x2)}, "
                       f"finger {f3} free"]
        if not self.steps:
            lines.append("already at the goal: nothing to do")
        for k, s in enumerate(self.steps, 1):
            if s["kind"] == "align" and len(s["path"]) == 1:
                f, g = s["fingers"]
                clr = s.get("clearance")
                extra = "" if clr is None else f" (clearance {clr:.3g})"
                lines.append(f"{k:>3}. fingers {f} and {g} stay where they are{extra}")
            elif s["kind"] == "align":
                f, g = s["fingers"]
                clr = s.get("clearance")
                extra = "" if clr is None else f", clearance {clr:.3g}"
                lines.append(
                    f"{k:>3}. align fingers {f} and {g} ({len(s['path'])} path points{extra}):\n"
                    + moves(s["path"], 0, f) + "\n" + moves(s["path"], 1, g))
            else:
                m = s.get("margin")
                extra = "" if m is None else f" (margin {m:.3g})"
                lines.append(
                    f"{k:>3}. switch{extra}: keep finger {s['keep']}, place finger {s['place']} on "
                    f"{where(s['at'])}, then release finger {s['release']}")
        if self.steps and set(self.goal) == {"u", "w"}:
            lines.append(f"goal reached: grasp at arc lengths {self.goal['u']:.6g} and "
                         f"{self.goal['w']:.6g}")
        elif self.steps:
            lines.append("goal reached: " + ", ".join(f"finger {f} at {x:.6g}"
                                                      for f, x in sorted(self.goal.items())))
        lines += self.notes()
        return "\n".join(lines)


def same_grasp(a, b, perimeter, *, tolerance=DEFAULT_TOLERANCE) -> bool:
    """Whether grasps ``a`` and ``b`` (pairs of arc lengths) hold the same two points.

    Either order counts (the goal is reached with either finger on either
    position); positions are compared on the circle of length ``perimeter``
    up to ``tolerance.length(perimeter)``.

    Examples
    --------
    >>> same_grasp((1.0, 4.0), (4.0, 7.0), 6.0)
    True
    >>> same_grasp((1.0, 4.0), (1.0, 4.5), 6.0)
    False
    """
    eps = tolerance.length(perimeter)

    def same(x, y):
        return abs(math.remainder(float(x) - float(y), perimeter)) <= eps

    (a0, a1), (b0, b1) = a, b
    return (same(a0, b0) and same(a1, b1)) or (same(a0, b1) and same(a1, b0))


def read_plan(data) -> Plan:
    """A :class:`Plan` from a plan, its dict or its JSON text (validated).

    Raises
    ------
    PlanFormatError
        If a field is missing or malformed; the message names the field.
    """
    if isinstance(data, Plan):
        return data
    if isinstance(data, (str, bytes, bytearray)):
        return Plan.from_json(data)
    return _parse_plan(data)


def _short(value, limit=80) -> str:
    """``value`` as text cut to ``limit`` characters (echoed input never floods a message)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10 ** 40:
        return f"an integer of {len(str(abs(value)))} digits"
    text = " ".join(str(value).split())
    return text if len(text) <= limit else text[:limit] + "…"


def _shown(value) -> str:
    """A short ``repr`` of a value from a plan file, for messages."""
    if isinstance(value, int) and not isinstance(value, bool):
        return _short(value)
    try:
        return _short(repr(value))
    except ValueError:  # e.g. a container holding an integer too long to print
        return f"a {type(value).__name__}"


def _num(x, where, *, positive=False):
    try:
        ok = not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)
    except OverflowError:  # an integer too large for a float
        ok = False
    if not ok:
        raise PlanFormatError(f"{where}: expected a finite number, got {_shown(x)}")
    if positive and x <= 0:
        raise PlanFormatError(f"{where}: expected a positive number, got {x!r}")
    return float(x)


def _finger(x, where):
    if isinstance(x, bool) or x not in (1, 2, 3):
        raise PlanFormatError(f"{where}: expected a finger 1, 2 or 3, got {_shown(x)}")
    return int(x)


def _parse_plan(data) -> Plan:
    fmt = _check_header(data)
    L = _num(data["perimeter"], "perimeter", positive=True)
    a = _num(data["half_angle_deg"], "half_angle_deg", positive=True)
    if a >= 90:
        raise PlanFormatError(f"half_angle_deg: expected a value in (0, 90), got {_shown(a)}")
    obj = data["objective"]
    if obj not in OBJECTIVES:
        raise PlanFormatError(f"objective: expected one of {list(OBJECTIVES)}, got {_shown(obj)}")
    start, goal, hand = _check_ends(fmt, data)
    start = {k: _num(start[k], f"start.{k}") for k in sorted(start)}
    goal = {k: _num(goal[k], f"goal.{k}") for k in sorted(goal)}
    rob = data["robustness"]
    rob = None if rob is None else _num(rob, "robustness")
    steps = data["steps"]
    if not isinstance(steps, list):
        raise PlanFormatError(f"steps: expected a list of steps, got {type(steps).__name__}")
    if not steps and not same_grasp((start["1"], start["2"]), (goal["u"], goal["w"]), L):
        raise PlanFormatError("steps: an empty list is allowed only when the start is the goal "
                              f"grasp; start {start['1']:.12g}, {start['2']:.12g} differs from goal "
                              f"{goal['u']:.12g}, {goal['w']:.12g}")
    out = [_parse_step(st, f"steps[{k}]") for k, st in enumerate(steps)]
    return Plan(L, a, obj, start, goal, rob, out, hand=hand, shape=_parse_shape(data))


def _told(fp):
    """A fingerprint in words: ``vertices 128, perimeter 1234.5, sha256 …``."""
    return ", ".join(f"{k} {fp[k]:.12g}" if k == "perimeter" else f"{k} {fp[k]}"
                     for k in ("vertices", "perimeter", "sha256") if k in fp)


def _parse_shape(data):
    """The optional ``"shape"`` fingerprint of a plan (None when absent or null)."""
    shape = data.get("shape")
    if shape is None:
        return None
    if not isinstance(shape, dict) or set(shape) != {"vertices", "perimeter", "sha256"}:
        raise PlanFormatError('shape: expected {"vertices": n, "perimeter": L, "sha256": hex} or '
                              f"null, got {_shown(shape)}")
    n, h = shape["vertices"], shape["sha256"]
    if isinstance(n, bool) or not isinstance(n, int) or n < 3:
        raise PlanFormatError(f"shape.vertices: expected an integer >= 3, got {_shown(n)}")
    if not isinstance(h, str) or not h or len(h) > 64:
        raise PlanFormatError(f"shape.sha256: expected a hex digest, got {_shown(h)}")
    return {"vertices": n, "perimeter": _num(shape["perimeter"], "shape.perimeter", positive=True),
            "sha256": h}


def _check_header(data):
    """The plan's format, after checking that ``data`` is an object with every key of a plan."""
    if not isinstance(data, dict):
        raise PlanFormatError(f"plan: expected a JSON object, got {type(data).__name__}")
    fmt = data.get("format")
    if fmt not in PLAN_FORMATS:
        raise PlanFormatError(f"format: expected {PLAN_FORMAT!r} or {PLAN_FORMAT_HAND!r}, "
                              f"got {_shown(fmt)}")
    for key in ("perimeter", "half_angle_deg", "objective", "start", "goal", "robustness", "steps"):
        if key not in data:
            raise PlanFormatError(f"{key}: missing")
    return fmt


def _check_ends(fmt, data):
    """``(start, goal, hand)`` of a plan, their keys checked for its format (``/1``: fingers 1
    and 2 and no hand; ``/2``: any two fingers and a hand dict or None).
    """
    start, goal = data["start"], data["goal"]
    hand = None
    if fmt == PLAN_FORMAT:
        if not isinstance(start, dict) or set(start) != {"1", "2"}:
            raise PlanFormatError(f"start: expected {{\"1\": u, \"2\": w}}, got {_shown(start)}")
        if not isinstance(goal, dict) or set(goal) != {"u", "w"}:
            raise PlanFormatError(f"goal: expected {{\"u\": u, \"w\": w}}, got {_shown(goal)}")
    else:
        two = ({"1", "2"}, {"1", "3"}, {"2", "3"})
        if not isinstance(start, dict) or set(start) not in two:
            raise PlanFormatError("start: expected two fingers {\"f\": u, \"g\": w}, got "
                                  f"{_shown(start)}")
        if not isinstance(goal, dict) or (set(goal) != {"u", "w"} and set(goal) not in two):
            raise PlanFormatError(f"goal: expected {{\"u\": u, \"w\": w}} or two fingers "
                                  f"{{\"f\": u, \"g\": w}}, got {_shown(goal)}")
        if "hand" not in data:
            raise PlanFormatError("hand: missing (a hand dict or null)")
        hand = data["hand"]
        if hand is not None and not isinstance(hand, dict):
            raise PlanFormatError(f"hand: expected a hand object or null, got {_shown(hand)}")
    return start, goal, hand


def _parse_step(st, w):
    """One step of a plan (``w`` names it), checked, with its numbers as floats."""
    if not isinstance(st, dict):
        raise PlanFormatError(f"{w}: expected an object, got {_shown(st)}")
    kind = st.get("kind")
    if kind == "align":
        return _parse_align(st, w)
    if kind == "switch":
        return _parse_switch(st, w)
    raise PlanFormatError(f"{w}.kind: expected 'align' or 'switch', got {_shown(kind)}")


def _parse_align(st, w):
    f = st.get("fingers")
    if not isinstance(f, list) or len(f) != 2:
        raise PlanFormatError(f"{w}.fingers: expected two fingers, got {_shown(f)}")
    f = [_finger(f[0], f"{w}.fingers[0]"), _finger(f[1], f"{w}.fingers[1]")]
    if f[0] == f[1]:
        raise PlanFormatError(f"{w}.fingers: two different fingers needed, got {_shown(f)}")
    path = st.get("path")
    if not isinstance(path, list) or not path:
        raise PlanFormatError(f"{w}.path: expected a non-empty list of [u, w] points")
    pts = []
    for m, p in enumerate(path):
        if not isinstance(p, list) or len(p) != 2:
            raise PlanFormatError(f"{w}.path[{m}]: expected [u, w], got {_shown(p)}")
        pts.append([_num(p[0], f"{w}.path[{m}][0]"), _num(p[1], f"{w}.path[{m}][1]")])
    new = dict(st)
    new.update(fingers=f, path=pts)
    if "clearance" in st and st["clearance"] is not None:
        new["clearance"] = _num(st["clearance"], f"{w}.clearance")
    return new


def _parse_switch(st, w):
    for key in ("keep", "release", "place", "at", "margin", "squares"):
        if key not in st:
            raise PlanFormatError(f"{w}.{key}: missing")
    ks = [_finger(st[key], f"{w}.{key}") for key in ("keep", "release", "place")]
    if len(set(ks)) != 3:
        raise PlanFormatError(f"{w}: keep, release and place must be three different "
                              f"fingers, got {ks}")
    new = dict(st)
    new.update(keep=ks[0], release=ks[1], place=ks[2], at=_num(st["at"], f"{w}.at"))
    new["margin"] = None if st["margin"] is None else _num(st["margin"], f"{w}.margin")
    sq = st["squares"]
    if sq is not None:
        if not isinstance(sq, list) or len(sq) != 2 or not all(
                isinstance(s, list) and len(s) == 3 for s in sq):
            raise PlanFormatError(f"{w}.squares: expected [[c, x_a, t], [c, x_b, t]], "
                                  f"got {_shown(sq)}")
        sq = [[_num(v, f"{w}.squares[{i}][{j}]") for j, v in enumerate(s)]
              for i, s in enumerate(sq)]
    new["squares"] = sq
    return new
