"""Figures of plans: the storyboard, animation frames and the animation."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from ..core.errors import InvalidInputError
from ..core.progress import progress_bar
from ..grasp.closure import half_angle
from ._base import (
    _FINGER_POINTS,
    _FREE,
    FINGER_COLORS,
    LINE_OF_ACTION,
    _approach,
    _as_polygon,
    _boundary_path,
    _cone_triangle,
    _draw_cone,
    _draw_finger,
    _draw_object,
    _grid,
    _outward,
    _panel_aspect,
    _parking,
    _plan_dict,
    _states,
)

__all__ = ["storyboard_figure", "plan_frames", "write_animation"]


def _step_title(k, st):
    if st["kind"] == "align":
        f = sorted(int(x) for x in st["fingers"])
        return f"{k + 1}. align fingers {f[0]} and {f[1]}"
    t = f"{k + 1}. switch: keep {st['keep']}, release {st['release']}, place {st['place']}"
    if st.get("margin") is not None:
        t += f" (margin {float(st['margin']):.3g})"
    return t


#: An align step whose contacts move less than this fraction of the object's
#: diameter in the plane is folded into a neighbouring panel of the storyboard.
_VISIBLE_MOVE = 0.05


def _align_travel(polygon, st, before):
    """Largest distance a contact of an align step travels in the plane."""
    f1, f2 = (int(f) for f in st["fingers"])
    path = np.asarray(st["path"], dtype=float).reshape(-1, 2)
    out = 0.0
    for col, f in ((0, f1), (1, f2)):
        seq = np.r_[before[f], path[:, col]]
        xy = np.vstack([_boundary_path(polygon, x, y) for x, y in zip(seq[:-1], seq[1:])]) \
            if len(seq) > 1 else polygon.point_at(seq)
        out = max(out, float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum()))
    return out


def _panels(polygon, steps, states):
    """Group the steps into panels: ``(main, folded)`` with indices of steps.

    An align step that moves nothing visibly (:data:`_VISIBLE_MOVE`) is folded
    into the next panel (the previous one at the end of the plan).
    """
    still = [st["kind"] == "align"
             and _align_travel(polygon, st, states[k]) < _VISIBLE_MOVE * polygon.diameter
             for k, st in enumerate(steps)]
    if all(still):
        return [(k, []) for k in range(len(steps))]
    panels, pending = [], []
    for k in range(len(steps)):
        if still[k]:
            pending.append(k)
        else:
            panels.append((k, pending))
            pending = []
    if pending:
        main, folded = panels[-1]
        panels[-1] = (main, folded + pending)
    return panels


def _fold_note(main, folded, steps):
    """Title lines naming the folded steps: ``"(1. fingers 1, 2 align slightly)"``."""
    lines = []
    for k in folded:
        f = sorted(int(x) for x in steps[k]["fingers"])
        lines.append(f"({'then ' if k > main else ''}{k + 1}. fingers {f[0]} and {f[1]} "
                     "align slightly)")
    return "".join("\n" + x for x in lines)


#: Line width (points) of a contact region: as wide as a finger's disc, so a region too
#: small to see at the object's scale still shows as a dot where the finger touches.
_REGION_WIDTH = 9


def _draw_region(ax, polygon, c, t, color):
    """An independent contact region: the boundary within ±t of arc length c.

    Drawn as a bold arc with round ends, so that a region too small to see
    at the scale of the object still shows as a dot at the contact.
    """
    xy = _boundary_path(polygon, c - t, c + t)
    ax.plot(xy[:, 0], xy[:, 1], color=color, linewidth=_REGION_WIDTH, alpha=0.35,
            solid_capstyle="round",
            gid="contact region", zorder=4)


def _draw_step(ax, polygon, st, before, after, alpha, end):
    """One storyboard panel: the step ``st`` from ``before`` to ``after``; cones at ``end``."""
    from matplotlib.patches import FancyArrowPatch

    _draw_object(ax, polygon, origin=True)
    park = _parking(polygon)
    if st["kind"] == "align":
        f1, f2 = (int(f) for f in st["fingers"])
        path = np.asarray(st["path"], dtype=float).reshape(-1, 2)
        start = {f1: before[f1], f2: before[f2]}
        for col, f in ((0, f1), (1, f2)):
            pts = [polygon.point_at(start[f])[None]]
            seq = np.r_[start[f], path[:, col]]
            for a, b in zip(seq[:-1], seq[1:]):
                pts.append(_boundary_path(polygon, a, b))
            xy = np.vstack(pts)
            ax.plot(xy[:, 0], xy[:, 1], color=FINGER_COLORS.get(f, "k"), linewidth=2.5,
                    gid=f"path {f}", zorder=5, solid_capstyle="round")
            _draw_finger(ax, polygon.point_at(start[f]), f, hollow=True, size=6,
                         outward=_outward(polygon, start[f]))
            _draw_finger(ax, polygon.point_at(after[f]), f, outward=_outward(polygon, after[f]))
        p, q = polygon.point_at(after[f1]), polygon.point_at(after[f2])
        ax.plot([p[0], q[0]], [p[1], q[1]], color=LINE_OF_ACTION, linewidth=1, zorder=3,
                gid="line of action")
        free = ({1, 2, 3} - {f1, f2}).pop()
        _draw_finger(ax, park, free, free=True)
    else:
        keep, rel, place = int(st["keep"]), int(st["release"]), int(st["place"])
        pk, pr, pp = (polygon.point_at(x) for x in (before[keep], before[rel], after[place]))
        ax.plot([pk[0], pr[0]], [pk[1], pr[1]], linestyle=":", color="0.45", linewidth=1,
                gid="line of action before", zorder=3)
        ax.plot([pk[0], pp[0]], [pk[1], pp[1]], linestyle="-", color=LINE_OF_ACTION,
                linewidth=1, gid="line of action", zorder=3)
        sq = st.get("squares")
        if sq:
            (c, wa, t), (_, wb, _) = sq
            _draw_region(ax, polygon, c, t, FINGER_COLORS.get(keep, "k"))
            _draw_region(ax, polygon, wa, t, FINGER_COLORS.get(rel, "k"))
            _draw_region(ax, polygon, wb, t, FINGER_COLORS.get(place, "k"))
        _draw_finger(ax, pk, keep, outward=_outward(polygon, before[keep]))
        _draw_finger(ax, pr, rel, hollow=True, outward=_outward(polygon, before[rel]))
        _draw_finger(ax, pp, place, outward=_outward(polygon, after[place]))
        for u, f, gid in ((before[rel], rel, "release"), (after[place], place, "place")):
            near, far = _approach(polygon, u)
            a, b = (near, far) if gid == "release" else (far, near)
            # the arrow starts (release) or ends (place) clear of the finger's disc
            gap = _FINGER_POINTS + 1
            ax.add_patch(FancyArrowPatch(a, b, arrowstyle="-|>", mutation_scale=9,
                                         color=FINGER_COLORS.get(f, "k"), linewidth=1.2,
                                         shrinkA=gap if gid == "release" else 0,
                                         shrinkB=gap if gid == "place" else 0,
                                         gid=gid, zorder=6))
    if alpha is not None:
        for f in sorted(end):
            _draw_cone(ax, polygon, end[f], alpha, FINGER_COLORS.get(f, "k"), scale=0.12)


def _legend_handles(kinds, robust, cones, fingers=(1, 2, 3)):
    """Legend entries for what the panels show (``kinds``: the kinds of step drawn)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    dot = dict(marker="o", linestyle="none", ms=7)
    h = [Line2D([], [], color=FINGER_COLORS[f], label=f"finger {f}", **dot) for f in fingers]
    h.append(Line2D([], [], color="0.3", markerfacecolor="white", label="where it was", **dot))
    if "align" in kinds:
        h += [Line2D([], [], color=_FREE, label="free finger (off the object)", **dot),
              Line2D([], [], color="0.3", linewidth=2.5, label="contact path (align)")]
    h.append(Line2D([], [], color=LINE_OF_ACTION, linewidth=1, label="line of action"))
    if "switch" in kinds:
        h += [Line2D([], [], color="0.45", linestyle=":", linewidth=1,
                     label="line of action before the switch"),
              Line2D([], [], color="0.3", marker=r"$\rightarrow$", linestyle="none", ms=9,
                     label="released (out) / placed (in)")]
    if robust:
        h.append(Line2D([], [], color="0.3", linewidth=7, alpha=0.35, solid_capstyle="round",
                        label="contact region ±t (bold arc)"))
    if cones:
        h.append(Patch(facecolor="0.3", alpha=0.25, edgecolor="0.3",
                       label="friction cones (end of step)"))
    return h


def storyboard_figure(polygon, plan, *, half_angle_deg=None, ncols=None, title=None,
                      legend=True, fold=True):
    """A regrasp plan as a storyboard (the drawing of :func:`~icr_regrasp.viz.plot_storyboard`).

    Align panels show the paths of the two contacts along the boundary (hollow
    marker: where they start, filled: where they end) and the free finger off
    the object (grey).  Switch panels show the kept finger, the released one
    (hollow, arrow out along the normal), the placed one (arrow in), the line of
    action before (dotted) and after (solid) and, for robust plans, the
    independent contact regions ``±t`` around the three contacts as bold arcs
    of the boundary.  Fingers 1, 2, 3 have the colours of
    :data:`FINGER_COLORS` and the line of action :data:`LINE_OF_ACTION`;
    friction cones are drawn at the grasp each panel ends in, scaled to the
    room inside the object so they never poke through a thin part.  An align
    step that moves nothing visibly (less than 5 % of the object's size) is
    folded into the next panel and named in its title.  The grid of panels is
    fitted to the object's aspect ratio and the number of panels.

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
        Panels per row (default: fitted to the object and the number of panels).
    title : str, optional
        A title over the panels.
    legend : bool, optional
        A legend under the panels (default True).
    fold : bool, optional
        Fold align steps that move nothing visibly into a neighbouring panel
        (default True); False draws one panel per step.

    Returns
    -------
    fig : matplotlib.figure.Figure
        With one axes per panel (one axes showing the start if there are no
        steps); the legend is ``fig.legends[0]``.
    ends : list of dict
        Per panel, the contacts ``{finger: arc length}`` its last (folded) step ends in.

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
    >>> fig, ends = storyboard_figure(P, plan)
    >>> len(fig.axes), ends[-1]
    (2, {1: 1.2, 3: 3.9})
    """
    polygon = _as_polygon(polygon)
    plan = _plan_dict(plan, polygon)
    deg = half_angle_deg if half_angle_deg is not None else plan.get("half_angle_deg")
    alpha = half_angle(deg) if deg is not None else None
    states = _states(plan)
    steps = plan["steps"]
    if not steps:
        panels = []
    elif fold:
        panels = _panels(polygon, steps, states)
    else:
        panels = [(k, []) for k in range(len(steps))]
    fig, axes = _grid(len(panels), ncols=ncols, aspect=_panel_aspect(polygon))
    kinds = {steps[m]["kind"] for m, _ in panels}
    robust = any(steps[m].get("squares") for m, _ in panels)
    used = sorted({f for state in states for f in state})
    handles = _legend_handles(kinds, robust, alpha is not None, used) if legend and steps else []
    ncol_legend = max(2, min(len(handles), int(fig.get_figwidth() / 2.2)))
    if handles:  # room for the legend: its rows at the width of the figure
        fig.set_figheight(fig.get_figheight() + 0.17 * -(-len(handles) // ncol_legend) + 0.1)
    if not steps:
        ax = axes[0]
        _draw_object(ax, polygon, origin=True)
        for f, x in states[0].items():
            _draw_finger(ax, polygon.point_at(x), f, outward=_outward(polygon, x))
        ax.set_title("the start is the goal: nothing to do", fontsize=8)
    ends = []
    for ax, (main, folded) in zip(axes, panels):
        st = steps[main]
        last = max([main, *folded])
        _draw_step(ax, polygon, st, states[main], states[main + 1], alpha, states[last + 1])
        ends.append(states[last + 1])
    titles = [_step_title(m, steps[m]) + _fold_note(m, folded, steps) for m, folded in panels]
    lines = max((t.count("\n") for t in titles), default=0)
    if lines:  # room for the extra title lines of every row
        rows = axes[0].get_subplotspec().get_gridspec().nrows
        fig.set_figheight(fig.get_figheight() + 0.14 * lines * rows)
    for ax, t in zip(axes, titles):  # titles of one height: the layout then makes room for all
        ax.set_title("\n" * (lines - t.count("\n")) + t, fontsize=8)
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncols=ncol_legend, fontsize=7,
                   frameon=False)
    if title is None:
        n_sw = sum(s["kind"] == "switch" for s in steps)
        title = (f"{polygon.name}: {len(steps)} step{'s' * (len(steps) != 1)}, {n_sw} finger "
                 f"switch{'es' * (n_sw != 1)}")
        if deg is not None:
            title += f", α = {float(deg):g}°"
        if plan.get("robustness") is not None:
            title += f", robustness {float(plan['robustness']):.3g}"
    fig.suptitle(title, fontsize=10)
    return fig, ends


# --------------------------------------------------------------- animation
def plan_frames(polygon, plan, *, frames_per_step=16, hold=4):
    """The frames of a plan's animation: finger positions in the plane.

    In an align step the two grasping fingers slide along the boundary (their
    arc lengths move along the step's path).  In a switch the free finger
    comes down onto its contact along the outward normal, then the released
    finger leaves along its normal and goes back off the object; a finger
    off the object never passes through it.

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
        Each frame is ``{"fingers": {f: (x, y)}, "on": {f: bool}, "u": {f: arc
        length or None}, "step": k, "caption": str}`` (``on`` False and ``u``
        None for a finger off the object).

    Examples
    --------
    >>> plan = {"format": "icr-regrasp-plan/1", "perimeter": 6.0, "half_angle_deg": 10,
    ...         "objective": "fewest", "start": {"1": 1.0, "2": 4.0},
    ...         "goal": {"u": 1.2, "w": 3.8}, "robustness": None,
    ...         "steps": [{"kind": "align", "fingers": [1, 2], "path": [[1.0, 4.0], [1.2, 3.8]]}]}
    >>> fr = plan_frames("builtin:rectangle", plan, frames_per_step=5, hold=1)
    >>> len(fr), sorted(fr[0]["fingers"]), fr[0]["u"][3] is None
    (7, [1, 2, 3], True)
    """
    polygon = _as_polygon(polygon)
    plan = _plan_dict(plan, polygon)
    states = _states(plan)
    park = _parking(polygon)
    n = max(int(frames_per_step), 2)

    def frame(pos, us, k, caption):
        return {"fingers": {f: tuple(map(float, p)) for f, p in pos.items()},
                "on": {f: us.get(f) is not None for f in (1, 2, 3)},
                "u": {f: (None if us.get(f) is None else float(us[f])) for f in (1, 2, 3)},
                "step": k, "caption": caption}

    def at_rest(state):
        pos = {f: (polygon.point_at(state[f]) if f in state else park) for f in (1, 2, 3)}
        return pos, dict(state)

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
                out.append(frame(pos, {f1: a, f2: b}, k, cap))
        else:
            keep, rel, place = int(st["keep"]), int(st["release"]), int(st["place"])
            uk, ur, up = before[keep], before[rel], float(st["at"])
            pk, pr, pp = (polygon.point_at(x) for x in (uk, ur, up))
            _, far_in = _approach(polygon, up)
            _, far_out = _approach(polygon, ur)
            half = n // 2
            for t in np.linspace(0.0, 1.0, half):  # the free finger comes down onto its contact
                pos = {keep: pk, rel: pr, place: far_in + t * (pp - far_in)}
                out.append(frame(pos, {keep: uk, rel: ur, place: up if t >= 1.0 else None},
                                 k, cap))
            for t in np.linspace(0.0, 1.0, n - half):  # the released finger lifts off
                pos = {keep: pk, rel: pr + t * (far_out - pr), place: pp}
                out.append(frame(pos, {keep: uk, rel: ur if t <= 0.0 else None, place: up},
                                 k, cap))
    out += [frame(*at_rest(states[-1]), len(plan["steps"]) - 1, "goal")] * max(int(hold), 0)
    return out


def write_animation(polygon, plan, path, *, fps=20,  # noqa: PLR0913  # keyword-only options
                    half_angle_deg=None, frames_per_step=16, dpi=100, size=None, overlay=None):
    """Write an animation of a plan (the drawing of :func:`~icr_regrasp.viz.animate_plan`).

    Parameters
    ----------
    polygon, plan, path, fps, half_angle_deg, frames_per_step, dpi, size
        As in :func:`~icr_regrasp.viz.animate_plan`.
    overlay : callable, optional
        ``overlay(ax)`` draws extra artists once (after the object) and returns
        ``update(frame)``, called for every frame of :func:`plan_frames`, which
        returns the artists it changed (e.g. a hand's links,
        :func:`~icr_regrasp.viz.hand.hand_overlay`).

    Returns and raises as :func:`~icr_regrasp.viz.animate_plan`.
    """
    from matplotlib import animation

    path = Path(path)
    ext = path.suffix.lower()
    if ext not in (".gif", ".mp4"):
        raise InvalidInputError(f"cannot write an animation as {ext or 'a file without suffix'!r};"
                                " use .gif or .mp4")
    polygon = _as_polygon(polygon)
    width, height = _frame_size(polygon, size, dpi)
    if ext == ".mp4" and (shutil.which("ffmpeg") is None
                          or not animation.writers.is_available("ffmpeg")):
        raise InvalidInputError("writing .mp4 needs ffmpeg on PATH (not found); write a .gif "
                                "instead")
    plan = _plan_dict(plan, polygon)
    frames = plan_frames(polygon, plan, frames_per_step=frames_per_step)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))  # no layout engine: it would re-run on every frame
    FigureCanvasAgg(fig)
    top = 1.0 - min(0.5, 0.45 / height)  # room for a two-line caption
    ax = fig.add_axes((0.02, 0.02, 0.96, top - 0.03))
    _draw_object(ax, polygon)
    update = overlay(ax) if overlay is not None else None
    deg = half_angle_deg if half_angle_deg is not None else plan.get("half_angle_deg")
    alpha = half_angle(deg) if deg is not None else None
    dots, labels, cones = _finger_artists(ax)
    (line,) = ax.plot([], [], color=LINE_OF_ACTION, linewidth=1, zorder=3, gid="line of action")
    cap = ax.set_title("", fontsize=8)
    off = 0.03 * polygon.diameter
    memo = {}

    def cone(u):
        if u not in memo:
            memo[u] = _cone_triangle(polygon, u, alpha, scale=0.12)
        return memo[u]

    def draw(i):
        fr = frames[i]
        on = [f for f in (1, 2, 3) if fr["on"][f]]
        for f in (1, 2, 3):
            x, y = fr["fingers"][f]
            dots[f].set_data([x], [y])
            dots[f].set_markerfacecolor(FINGER_COLORS[f] if fr["on"][f] else "white")
            labels[f].set_position((x + off, y + off))
            if alpha is not None and fr["on"][f]:
                cones[f].set_xy(cone(fr["u"][f]))
                cones[f].set_visible(True)
            else:
                cones[f].set_visible(False)
        if len(on) >= 2:
            p, q = (fr["fingers"][f] for f in on[:2])
            line.set_data([p[0], q[0]], [p[1], q[1]])
        else:
            line.set_data([], [])
        head = f"{polygon.name}" + (f", α = {float(deg):g}°" if deg is not None else "")
        cap.set_text(f"{head}\n{fr['caption']}")
        extra = list(update(fr)) if update is not None else []
        return [*dots.values(), *labels.values(), *cones.values(), line, cap, *extra]

    anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    writer = (animation.PillowWriter(fps=fps) if ext == ".gif"
              else animation.FFMpegWriter(fps=fps))
    path.parent.mkdir(parents=True, exist_ok=True)
    bar = progress_bar(len(frames), f"writing {path.name}", unit="frame")   # on a terminal only
    try:
        anim.save(str(path), writer=writer, dpi=dpi,
                  progress_callback=None if bar is None else (lambda i, n: bar.update(1)))
    finally:
        if bar is not None:
            bar.close()
    return fig


def _frame_size(polygon, size, dpi):
    """``(width, height)`` of the frames in inches: ``size``, by default 4.5 wide (or 5 high)
    with the height fitted to the shape; checked positive, and ``dpi`` too.
    """
    if size is None:
        aspect = _panel_aspect(polygon)
        size = (4.5, 4.5 / aspect + 0.5) if aspect >= 1 else (4.5 * aspect, 5.0)
    try:
        width, height = (float(x) for x in size)
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"size must be (width, height) in inches, got {size!r}") from err
    if not (width > 0 and height > 0 and float(dpi) > 0):
        raise InvalidInputError(f"size and dpi must be positive, got size {size!r}, dpi {dpi!r}")
    return width, height


def _finger_artists(ax):
    """Each finger's dot, label and friction cone (hidden), as dicts by finger."""
    from matplotlib.patches import Polygon as MplPolygon

    dots, labels, cones = {}, {}, {}
    for f in (1, 2, 3):
        (dots[f],) = ax.plot([], [], marker="o", ms=10, linestyle="none", zorder=6,
                             color=FINGER_COLORS[f], markeredgewidth=1.5, gid=f"finger {f}")
        labels[f] = ax.text(0, 0, str(f), fontsize=8, color=FINGER_COLORS[f], zorder=7)
        cones[f] = ax.add_patch(MplPolygon(np.zeros((3, 2)), closed=True,
                                           facecolor=FINGER_COLORS[f], alpha=0.25,
                                           edgecolor=FINGER_COLORS[f], linewidth=0.8,
                                           gid="cone", zorder=3, visible=False))
    return dots, labels, cones
