"""Figures of plans: the storyboard, animation frames and the animation."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError, PlanFormatError
from ..grasps import half_angle
from ..plan import Plan, read_plan
from ._base import (
    _FREE,
    FINGER_COLORS,
    _as_polygon,
    _boundary_path,
    _draw_cone,
    _draw_finger,
    _draw_object,
    _grid,
    _parking,
)

__all__ = ["plot_storyboard", "plan_frames", "animate_plan"]


def _plan_dict(plan, polygon=None) -> dict:
    """The plan as a dict in the plan format, checked lightly."""
    if isinstance(plan, Path) or (isinstance(plan, str) and not plan.lstrip().startswith("{")):
        try:
            plan = Path(plan).read_text(encoding="utf-8")
        except (OSError, ValueError) as err:
            raise PlanFormatError(f"cannot read plan {str(plan)!r}: {err}") from err
    if hasattr(plan, "to_dict") and not isinstance(plan, Plan):
        plan = plan.to_dict()          # plan-like objects
    plan = read_plan(plan).to_dict()
    if polygon is not None:
        L = polygon.perimeter
        if not polygon.tolerance.same_value(float(plan["perimeter"]), L):
            raise PlanFormatError(f"the plan is for a perimeter of {float(plan['perimeter']):.6g},"
                                  f" this shape has {L:.6g}: wrong shape?")
    return plan


def _states(plan):
    """Finger arc lengths before each step and after the last, as dicts finger -> u."""
    start = {int(k): float(v) for k, v in plan["start"].items()}
    if len(start) != 2:
        raise PlanFormatError(f"plan start must hold two fingers, got {sorted(start)}")
    states = [dict(start)]
    cur = dict(start)
    for k, st in enumerate(plan["steps"]):
        if st["kind"] == "align":
            f1, f2 = (int(f) for f in st["fingers"])
            if {f1, f2} != set(cur):
                raise PlanFormatError(f"step {k}: align moves fingers {f1}, {f2} but "
                                      f"{sorted(cur)} are grasping")
            end = st["path"][-1]
            cur = {f1: float(end[0]), f2: float(end[1])}
        else:
            keep, rel, place = int(st["keep"]), int(st["release"]), int(st["place"])
            if keep not in cur or rel not in cur or place in cur:
                raise PlanFormatError(f"step {k}: switch keep {keep}, release {rel}, place "
                                      f"{place} does not fit grasping fingers {sorted(cur)}")
            cur = {keep: cur[keep], place: float(st["at"])}
        states.append(dict(cur))
    return states


def _step_title(k, st):
    if st["kind"] == "align":
        f = st["fingers"]
        return f"{k + 1}. align fingers {f[0]} and {f[1]}"
    t = f"{k + 1}. switch: keep {st['keep']}, release {st['release']}, place {st['place']}"
    if st.get("margin") is not None:
        t += f"\n(margin {float(st['margin']):.3g})"
    return t


def _draw_region(ax, polygon, c, t, color):
    """An independent contact region: the boundary within ±t of arc length c."""
    xy = _boundary_path(polygon, c - t, c + t)
    ax.plot(xy[:, 0], xy[:, 1], color=color, linewidth=8, alpha=0.5, solid_capstyle="butt",
            gid="contact region", zorder=4)


def _draw_step(ax, polygon, st, before, after, alpha):
    """One storyboard panel."""
    from matplotlib.patches import FancyArrowPatch

    _draw_object(ax, polygon)
    park = _parking(polygon)
    if st["kind"] == "align":
        f1, f2 = (int(f) for f in st["fingers"])
        path = np.asarray(st["path"], dtype=float).reshape(-1, 2)
        start = {f1: before[f1], f2: before[f2]}
        for col, f in ((0, f1), (1, f2)):
            pts = [polygon.point_at(start[f])]
            seq = np.r_[start[f], path[:, col]]
            for a, b in zip(seq[:-1], seq[1:]):
                pts.append(_boundary_path(polygon, a, b))
            xy = np.vstack(pts)
            ax.plot(xy[:, 0], xy[:, 1], color=FINGER_COLORS.get(f, "k"), linewidth=2.5,
                    gid=f"path {f}", zorder=5)
            _draw_finger(ax, polygon.point_at(start[f]), f, hollow=True, size=6)
            _draw_finger(ax, polygon.point_at(after[f]), f)
        free = ({1, 2, 3} - {f1, f2}).pop()
        _draw_finger(ax, park, free, free=True)
    else:
        keep, rel, place = int(st["keep"]), int(st["release"]), int(st["place"])
        pk, pr, pp = (polygon.point_at(x) for x in (before[keep], before[rel], after[place]))
        ax.plot([pk[0], pr[0]], [pk[1], pr[1]], linestyle=":", color="0.45", linewidth=1,
                gid="line of action before", zorder=3)
        ax.plot([pk[0], pp[0]], [pk[1], pp[1]], linestyle="-", color="tab:green", linewidth=1,
                gid="line of action", zorder=3)
        sq = st.get("squares")
        if sq:
            (c, wa, t), (_, wb, _) = sq
            _draw_region(ax, polygon, c, t, FINGER_COLORS.get(keep, "k"))
            _draw_region(ax, polygon, wa, t, FINGER_COLORS.get(rel, "k"))
            _draw_region(ax, polygon, wb, t, FINGER_COLORS.get(place, "k"))
        _draw_finger(ax, pk, keep)
        _draw_finger(ax, pr, rel, hollow=True)
        _draw_finger(ax, pp, place)
        for a, b, f, gid in ((pr, park, rel, "release"), (park, pp, place, "place")):
            ax.add_patch(FancyArrowPatch(a, b, arrowstyle="-|>", mutation_scale=10,
                                         color=FINGER_COLORS.get(f, "k"), linewidth=1,
                                         connectionstyle="arc3,rad=0.2", gid=gid, zorder=6))
        ax.plot([park[0]], [park[1]], marker="s", ms=5, color=_FREE, gid="parking")
    if alpha is not None:
        fs = sorted(after)
        for f in fs:
            _draw_cone(ax, polygon, after[f], alpha, FINGER_COLORS.get(f, "k"), scale=0.12)
    ax.set_title(_step_title(st.get("_index", 0), st), fontsize=8)


def plot_storyboard(polygon, plan, *, half_angle_deg=None, ncols=None, title=None):
    """A regrasp plan as a storyboard: one panel per step.

    Align panels show the paths of the two contacts along the boundary (hollow
    marker: where they start, filled: where they end) and the free finger off
    the object (grey).  Switch panels show the kept finger, the released one
    (hollow, arrow away), the placed one (arrow in), the line of action before
    (dotted) and after (solid) and, for robust plans, the independent contact
    regions ``±t`` around the three contacts.  Fingers 1, 2, 3 have the colours
    of :data:`FINGER_COLORS`; friction cones are drawn at the grasp each step
    ends in.

    Parameters
    ----------
    polygon : Polygon or str
        The object the plan is for.
    plan : dict or Plan or path
        A plan in the ``icr-regrasp-plan/1`` format (a dict, an object with
        ``to_dict()``, or a JSON file path).
    half_angle_deg : float, optional
        Cone half-angle (default: the plan's ``half_angle_deg``).
    ncols : int, optional
        Panels per row (default up to 4).
    title : str, optional
        A title over the panels.

    Returns
    -------
    matplotlib.figure.Figure
        With one axes per step (one axes showing the start if there are no steps).

    Raises
    ------
    PlanFormatError
        If the plan is malformed or made for another shape.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> P = ir.load_shape("builtin:rectangle")          # 2 x 1, perimeter 6
    >>> plan = {"format": "icr-regrasp-plan/1", "perimeter": 6.0, "half_angle_deg": 10,
    ...         "objective": "fewest", "start": {"1": 1.0, "2": 4.0},
    ...         "goal": {"u": 1.2, "w": 3.9}, "robustness": None,
    ...         "steps": [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.2, 3.8]]},
    ...                   {"kind": "switch", "keep": 1, "release": 2, "place": 3, "at": 3.9,
    ...                    "margin": None, "squares": None}]}
    >>> len(plot_storyboard(P, plan).axes)
    2
    """
    polygon = _as_polygon(polygon)
    plan = _plan_dict(plan, polygon)
    deg = half_angle_deg if half_angle_deg is not None else plan.get("half_angle_deg")
    alpha = half_angle(deg) if deg is not None else None
    states = _states(plan)
    steps = plan["steps"]
    fig, axes = _grid(len(steps), ncols=ncols)
    if not steps:
        ax = axes[0]
        _draw_object(ax, polygon)
        for f, x in states[0].items():
            _draw_finger(ax, polygon.point_at(x), f)
        ax.set_title("the start is the goal: nothing to do", fontsize=8)
    for k, (ax, st) in enumerate(zip(axes, steps)):
        _draw_step(ax, polygon, dict(st, _index=k), states[k], states[k + 1], alpha)
    if title is None:
        n_sw = sum(s["kind"] == "switch" for s in steps)
        title = (f"{polygon.name}: {len(steps)} step{'s' * (len(steps) != 1)}, {n_sw} finger "
                 f"switch{'es' * (n_sw != 1)}")
        if plan.get("robustness") is not None:
            title += f", robustness {float(plan['robustness']):.3g}"
    fig.suptitle(title, fontsize=10)
    return fig


# --------------------------------------------------------------- animation
def plan_frames(polygon, plan, *, frames_per_step=16, hold=4):
    """The frames of a plan's animation: finger positions in the plane.

    Parameters
    ----------
    polygon : Polygon or str
    plan : dict or Plan
    frames_per_step : int, optional
        Frames for each align or switch step (an align step that does not
        move gets two).
    hold : int, optional
        Extra frames at the start and the end.

    Returns
    -------
    list of dict
        Each frame is ``{"fingers": {f: (x, y)}, "on": {f: bool}, "step": k,
        "caption": str}`` (``on`` False for a finger off the object).

    Examples
    --------
    >>> plan = {"format": "icr-regrasp-plan/1", "perimeter": 6.0, "half_angle_deg": 10,
    ...         "objective": "fewest", "start": {"1": 1.0, "2": 4.0},
    ...         "goal": {"u": 1.2, "w": 3.8}, "robustness": None,
    ...         "steps": [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.2, 3.8]]}]}
    >>> fr = plan_frames("builtin:rectangle", plan, frames_per_step=5, hold=1)
    >>> len(fr), sorted(fr[0]["fingers"])
    (7, [1, 2, 3])
    """
    polygon = _as_polygon(polygon)
    plan = _plan_dict(plan, polygon)
    states = _states(plan)
    park = _parking(polygon)
    n = max(int(frames_per_step), 2)

    def frame(pos, on, k, caption):
        return {"fingers": {f: tuple(map(float, p)) for f, p in pos.items()}, "on": dict(on),
                "step": k, "caption": caption}

    def at_rest(state):
        pos = {f: (polygon.point_at(state[f]) if f in state else park) for f in (1, 2, 3)}
        return pos, {f: f in state for f in (1, 2, 3)}

    out = [frame(*at_rest(states[0]), -1, "start")] * max(int(hold), 0)
    for k, st in enumerate(plan["steps"]):
        cap = _step_title(k, st).replace("\n", " ")
        before = states[k]
        if st["kind"] == "align":
            f1, f2 = (int(f) for f in st["fingers"])
            pts = np.vstack([[before[f1], before[f2]], np.asarray(st["path"], float).reshape(-1, 2)])
            seg = np.abs(np.diff(pts, axis=0)).max(axis=1)
            cum = np.r_[0.0, np.cumsum(seg)]
            if cum[-1] > 0:
                s = np.linspace(0.0, cum[-1], n)
                uu, ww = np.interp(s, cum, pts[:, 0]), np.interp(s, cum, pts[:, 1])
            else:  # nothing moves: a short pause
                uu, ww = np.full(2, pts[-1, 0]), np.full(2, pts[-1, 1])
            free = ({1, 2, 3} - {f1, f2}).pop()
            for a, b in zip(uu, ww):
                pos = {f1: polygon.point_at(a), f2: polygon.point_at(b), free: park}
                out.append(frame(pos, {f1: True, f2: True, free: False}, k, cap))
        else:
            keep, rel, place = int(st["keep"]), int(st["release"]), int(st["place"])
            pk, pr = polygon.point_at(before[keep]), polygon.point_at(before[rel])
            pp = polygon.point_at(float(st["at"]))
            half = n // 2
            for t in np.linspace(0.0, 1.0, half):  # the free finger comes in
                pos = {keep: pk, rel: pr, place: park + t * (pp - park)}
                out.append(frame(pos, {keep: True, rel: True, place: t >= 1.0}, k, cap))
            for t in np.linspace(0.0, 1.0, n - half):  # the released finger lifts off
                pos = {keep: pk, rel: pr + t * (park - pr), place: pp}
                out.append(frame(pos, {keep: True, rel: t <= 0.0, place: True}, k, cap))
    out += [frame(*at_rest(states[-1]), len(plan["steps"]) - 1, "goal")] * max(int(hold), 0)
    return out


def animate_plan(polygon, plan, path, *, fps=20, half_angle_deg=None, frames_per_step=16,
                 dpi=80):
    """Write an animation of a plan: the fingers slide along align paths and switch.

    Parameters
    ----------
    polygon : Polygon or str
    plan : dict or Plan or path
        A plan in the ``icr-regrasp-plan/1`` format.
    path : str or Path
        Output file: ``.gif`` (Pillow) or ``.mp4`` (needs ``ffmpeg`` on PATH).
    fps : int, optional
        Frames per second.
    half_angle_deg : float, optional
        Unused except for the title (default: the plan's).
    frames_per_step : int, optional
    dpi : int, optional

    Returns
    -------
    matplotlib.figure.Figure
        The figure the frames were drawn in (showing the last frame).

    Raises
    ------
    InvalidInputError
        For an unsupported file type, or ``.mp4`` without ffmpeg.
    PlanFormatError
        If the plan is malformed.
    """
    from matplotlib import animation

    path = Path(path)
    ext = path.suffix.lower()
    if ext not in (".gif", ".mp4"):
        raise InvalidInputError(f"cannot write an animation as {ext or 'a file without suffix'!r};"
                                " use .gif or .mp4")
    if ext == ".mp4" and (shutil.which("ffmpeg") is None
                          or not animation.writers.is_available("ffmpeg")):
        raise InvalidInputError("writing .mp4 needs ffmpeg on PATH (not found); write a .gif "
                                "instead")
    polygon = _as_polygon(polygon)
    plan = _plan_dict(plan, polygon)
    frames = plan_frames(polygon, plan, frames_per_step=frames_per_step)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4.5, 4.8))  # no layout engine: it would re-run on every frame
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.86))
    _draw_object(ax, polygon)
    deg = half_angle_deg if half_angle_deg is not None else plan.get("half_angle_deg")
    dots, labels = {}, {}
    for f in (1, 2, 3):
        (dots[f],) = ax.plot([], [], marker="o", ms=10, linestyle="none", zorder=6,
                             color=FINGER_COLORS[f], gid=f"finger {f}")
        labels[f] = ax.text(0, 0, str(f), fontsize=8, color=FINGER_COLORS[f], zorder=7)
    (line,) = ax.plot([], [], color="tab:green", linewidth=1, zorder=3, gid="line of action")
    cap = ax.set_title("", fontsize=8)
    off = 0.03 * polygon.diameter

    def draw(i):
        fr = frames[i]
        on = [f for f in (1, 2, 3) if fr["on"][f]]
        for f in (1, 2, 3):
            x, y = fr["fingers"][f]
            dots[f].set_data([x], [y])
            dots[f].set_markerfacecolor(FINGER_COLORS[f] if fr["on"][f] else "white")
            labels[f].set_position((x + off, y + off))
        if len(on) >= 2:
            p, q = (fr["fingers"][f] for f in on[:2])
            line.set_data([p[0], q[0]], [p[1], q[1]])
        else:
            line.set_data([], [])
        head = f"{polygon.name}" + (f", α = {float(deg):g}°" if deg is not None else "")
        cap.set_text(f"{head}\n{fr['caption']}")
        return [*dots.values(), *labels.values(), line, cap]

    anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    writer = (animation.PillowWriter(fps=fps) if ext == ".gif"
              else animation.FFMpegWriter(fps=fps))
    path.parent.mkdir(parents=True, exist_ok=True)
    anim.save(str(path), writer=writer, dpi=dpi)
    return fig

