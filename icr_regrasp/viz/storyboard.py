"""A plan as pictures: the storyboard and the animation, with or without a hand.

One function for each picture: a plan that records a hand (format ``/2``), or a
``hand=`` given, gets the hand drawn in every panel or frame
(:mod:`icr_regrasp.viz.hand`); a plan of free fingers is drawn as it is.
"""

from __future__ import annotations

from ._base import _as_polygon
from .hand import draw_storyboard_hand, hand_overlay, plan_hand
from .plans import _plan_dict, storyboard_figure, write_animation

__all__ = ["plot_storyboard", "animate_plan"]


def plot_storyboard(polygon, plan, *, hand=None, half_angle_deg=None, ncols=None, title=None,
                    legend=True, fold=True):
    """A regrasp plan as a storyboard: one panel per step.

    Align panels show the paths of the two contacts along the boundary (hollow
    marker: where they start, filled: where they end) and the free finger off the
    object (grey).  Switch panels show the kept finger, the released one (hollow,
    arrow out along the normal), the placed one (arrow in), the line of action before
    (dotted) and after (solid) and, for robust plans, the independent contact regions
    ``±t`` around the three contacts as bold arcs of the boundary.  Fingers 1, 2, 3
    have the colours of :data:`~icr_regrasp.viz.FINGER_COLORS` and the line of action
    :data:`~icr_regrasp.viz.LINE_OF_ACTION`; friction cones are drawn at the grasp each
    panel ends in.  An align step that moves nothing visibly (less than 5 % of the
    object's size) is folded into the next panel and named in its title.

    With a hand — the one the plan records, or ``hand=`` — each panel also shows
    the reachable arcs and, for a planar hand, the links touching the contacts the
    panel's last step ends in; the legend names them.

    Parameters
    ----------
    polygon : Polygon or str
    plan : dict or Plan or path
        A plan in the ``icr-regrasp-plan/1`` or ``/2`` format.
    hand : Hand, optional
        The hand to draw (default: the plan's, if it records one).
    half_angle_deg : float, optional
        Cone half-angle (default: the plan's).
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
    matplotlib.figure.Figure
        With one axes per panel (one axes showing the start if there are no steps);
        the legend is ``fig.legends[0]``.

    Raises
    ------
    PlanFormatError
        If the plan is malformed or made for another shape.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> P = ir.load_shape("builtin:rectangle")          # 2 x 1, perimeter 6
    >>> h = ir.Hand({1: [(0.5, 4.5)], 2: [(3.0, 5.5)]})
    >>> plan = ir.plan_regrasp(ir.switching_graph(P, 10, hand=h), {1: 1.0, 2: 4.0}, (1.2, 3.8))
    >>> fig = plot_storyboard(P, plan)
    >>> [t.get_text() for t in fig.legends[0].get_texts()][-3:]
    ['reach of finger 1', 'reach of finger 2', 'finger 3: reaches everywhere']
    """
    polygon = _as_polygon(polygon)
    d = _plan_dict(plan, polygon)
    h = plan_hand(d, polygon, hand)
    fig, ends = storyboard_figure(polygon, d, half_angle_deg=half_angle_deg, ncols=ncols,
                                  title=title, legend=legend, fold=fold)
    if h is not None:
        draw_storyboard_hand(fig, polygon, h, ends)
    return fig


def animate_plan(polygon, plan, path, *, hand=None,  # noqa: PLR0913  # keyword-only options
                 fps=20, half_angle_deg=None, frames_per_step=16, dpi=100, size=None):
    """Write an animation of a plan: the fingers slide along align paths and switch.

    Fingers on the object are filled and carry their friction cones; a finger off
    the object is hollow (it approaches and leaves its contact along the normal, see
    :func:`~icr_regrasp.viz.plan_frames`); the line of action joins the two grasping
    fingers.  With a hand (the plan's, or ``hand=``) its reachable arcs and (planar
    hands) bases are drawn once, and the links of every finger on the object follow
    it in an inverse-kinematics pose.

    Parameters
    ----------
    polygon : Polygon or str
    plan : dict or Plan or path
        A plan in the ``icr-regrasp-plan/1`` or ``/2`` format.
    path : str or Path
        Output file: ``.gif`` (Pillow) or ``.mp4`` (needs ``ffmpeg`` on PATH).
    hand : Hand, optional
        The hand to draw (default: the plan's, if it records one).
    fps : int, optional
        Frames per second.
    half_angle_deg : float, optional
        Cone half-angle (default: the plan's).
    frames_per_step : int, optional
    dpi : int, optional
        Dots per inch of the frames.
    size : (float, float), optional
        Width and height of the frames in inches (pixels = inches × dpi); default
        4.5 inches wide (4.5 high for a tall object) with the height fitted to the
        object.

    Returns
    -------
    matplotlib.figure.Figure
        The figure the frames were drawn in (showing the last frame).

    Raises
    ------
    InvalidInputError
        For an unsupported file type, a bad size or dpi, or ``.mp4`` without ffmpeg.
    PlanFormatError
        If the plan is malformed.
    """
    polygon = _as_polygon(polygon)
    d = _plan_dict(plan, polygon)
    h = plan_hand(d, polygon, hand)
    overlay = None if h is None else hand_overlay(polygon, d, h, frames_per_step=frames_per_step)
    return write_animation(polygon, d, path, fps=fps, half_angle_deg=half_angle_deg,
                           frames_per_step=frames_per_step, dpi=dpi, size=size, overlay=overlay)
