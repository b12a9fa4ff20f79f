"""The Ferrari–Canny ε over grasp space, beside the ICR size (:mod:`icr_regrasp.grasp.quality`)."""

from __future__ import annotations

import numpy as np

from ..grasp.quality import epsilon_field
from ._base import _new_figure

__all__ = ["icr_epsilon_grids", "plot_epsilon_field"]


def icr_epsilon_grids(sg, *, norm="L1", resolution=200, torque_scale=None):
    """The ICR size and ε on the same grid of cell centres of ``[0, L)²``.

    Returns
    -------
    u, w : ndarray, shape (resolution,)
    icr, eps : ndarray, shape (resolution, resolution)
        Rows along ``w`` (as an image); both 0 outside force closure.

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> u, w, icr, eps = icr_epsilon_grids(sg, resolution=30)
    >>> bool(np.array_equal(icr > 0, eps > 0))
    True
    """
    u, w, eps = epsilon_field(sg, norm=norm, resolution=resolution, torque_scale=torque_scale)
    U, W = np.meshgrid(u, w)
    icr = np.asarray(sg.icr(U, W), float)
    return u, w, icr, eps


def plot_epsilon_field(sg, *, norm="L1", resolution=200, torque_scale=None):
    """Three panels: the ICR size over grasp space, ε over grasp space, and ε against ICR.

    Both maps use the same axes as :func:`~icr_regrasp.viz.plot_grasp_space`
    (``u`` across, ``w`` up, the square's sides the seams) and the same
    colour rule: ``viridis`` from 0 to the map's own largest value, grasps
    that are not force closure white.  The third panel plots ε against the
    ICR size (as fractions of ``L``) for the grid's force-closure cells, with
    their Spearman rank correlation in the title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import icr_regrasp as ir
    >>> sg = ir.switching_graph("builtin:rectangle", 10)
    >>> fig = plot_epsilon_field(sg, resolution=30)
    >>> [a.get_gid() for a in fig.axes[:3]]
    ['icr map', 'epsilon map', 'icr vs epsilon']
    """
    from scipy.stats import spearmanr

    u, w, icr, eps = icr_epsilon_grids(sg, norm=norm, resolution=resolution,
                                       torque_scale=torque_scale)
    L = sg.perimeter
    fig = _new_figure((15.0, 4.8))
    axes = fig.subplots(1, 3)
    for ax, val, name, gid in ((axes[0], icr / L, "ICR size / L", "icr map"),
                               (axes[1], eps, f"ε ({norm})", "epsilon map")):
        img = np.ma.masked_where(val <= 0, val)
        im = ax.imshow(img, origin="lower", extent=(0, L, 0, L), cmap="viridis",
                       vmin=0.0, vmax=float(val.max()) if val.max() > 0 else 1.0,
                       interpolation="nearest")
        fig.colorbar(im, ax=ax, shrink=0.8, label=name)
        ax.set_gid(gid)
        ax.set_aspect("equal")
        ax.set_xlabel("u: arc length of the first finger")
        ax.set_ylabel("w: arc length of the second finger")
        ax.set_title(f"{sg.polygon.name}, α = {sg.half_angle_deg:g}°: {name}", fontsize=9)
    fc = eps > 0
    ax = axes[2]
    ax.set_gid("icr vs epsilon")
    ax.plot((icr / L)[fc], eps[fc], ".", ms=2, alpha=0.4, color="C0")
    rho = spearmanr((icr / L)[fc], eps[fc]).statistic if fc.sum() > 2 else float("nan")
    ax.set_xlabel("ICR size / L")
    ax.set_ylabel(f"ε ({norm})")
    ax.set_title(f"{int(fc.sum())} force-closure cells: Spearman ρ = {rho:.3f}", fontsize=9)
    return fig
