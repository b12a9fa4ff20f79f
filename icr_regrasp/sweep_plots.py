"""Plots of sweep results (rows of :func:`icr_regrasp.experiments.sweep` or its CSV).

* :func:`plot_counts_vs_angle` — #node, #edge and #CC against the half-angle, one line per shape;
* :func:`plot_counts_vs_n` — the same against n, one line per (family, half-angle);
* :func:`plot_time_vs_n` — the node and edge build times against n on log–log axes, with the
  exponent ``k`` of the least-squares fit ``t ≈ c n^k`` in the legend;
* :func:`write_plots` — all three into a folder.

Each plot function returns a :class:`matplotlib.figure.Figure` (no pyplot
state; matplotlib is imported inside the functions).  Failed rows are left out.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .errors import InvalidInputError
from .shapes import family_of

__all__ = ["fit_exponent", "plot_counts_vs_angle", "plot_counts_vs_n", "plot_time_vs_n",
           "write_plots", "COUNTS"]

COUNTS = (("num_nodes", "#node"), ("num_edges", "#edge"), ("num_components", "#CC"))
"""The count columns that the count plots show, with their axis labels."""


def fit_exponent(n, t):
    """Least-squares fit of ``log t = k log n + log c``; returns ``(k, c)``.

    Pairs with ``t <= 0`` are left out (they have no logarithm).

    Raises
    ------
    InvalidInputError
        If fewer than two distinct ``n`` remain.

    Examples
    --------
    >>> n = np.array([10, 20, 40, 80])
    >>> k, c = fit_exponent(n, 3.0 * n ** 1.5)
    >>> round(k, 6), round(c, 6)
    (1.5, 3.0)
    """
    n = np.asarray(n, dtype=float)
    t = np.asarray(t, dtype=float)
    ok = np.isfinite(n) & np.isfinite(t) & (n > 0) & (t > 0)
    if len(np.unique(n[ok])) < 2:
        raise InvalidInputError("fitting an exponent needs at least two distinct n with time > 0")
    k, logc = np.polyfit(np.log(n[ok]), np.log(t[ok]), 1)
    return float(k), float(np.exp(logc))


def _ok(rows):
    rows = [r for r in rows if r.get("status") == "ok"]
    if not rows:
        raise InvalidInputError("no successful sweep rows to plot")
    return rows


def _figure(ncols, width=4.0, height=3.4):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width * ncols, height), layout="constrained")
    return fig, [fig.add_subplot(1, ncols, k + 1) for k in range(ncols)]


def _scale_counts(ax, values):
    """Counts: integer ticks; symmetric-log y when they span more than two decades."""
    from matplotlib.ticker import MaxNLocator, NullFormatter

    v = np.asarray([x for x in values if x is not None], dtype=float)
    if len(v) and v.max() > 100 * max(v[v > 0].min() if np.any(v > 0) else 1.0, 1.0):
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_ylim(bottom=0)
        ax.yaxis.set_minor_formatter(NullFormatter())
    else:
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        if len(v) and v.max() - v.min() < 2:  # a flat line: show the integers around it
            ax.set_ylim(max(v.min() - 1, -0.05), v.max() + 1)


def _n_axis(ax, ns):
    """Log x axis labelled with the sizes themselves (when there are few)."""
    from matplotlib.ticker import NullFormatter

    ax.set_xscale("log")
    ns = sorted({int(n) for n in ns if n})
    if 0 < len(ns) <= 12:
        ax.set_xticks(ns, [str(n) for n in ns])
        ax.set_xticks([], minor=True)
    ax.xaxis.set_minor_formatter(NullFormatter())


def _time_axis(ax, values):
    """Log y axis of seconds with plain labels: 1-2-5 steps over a narrow range, else decades."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    ax.set_yscale("log")
    v = np.asarray([x for x in values if x is not None and x > 0], dtype=float)
    narrow = len(v) and np.log10(v.max() / v.min()) < 2
    ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0) if narrow else (1.0,)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y:g}"))
    ax.yaxis.set_minor_formatter(NullFormatter())


def _legend(fig, ax, max_entries=40):
    """One legend for the figure, right of the panels (outside the data)."""
    handles, labels = ax.get_legend_handles_labels()
    if labels:
        fig.legend(handles[:max_entries], labels[:max_entries], fontsize="small",
                   loc="outside right upper", ncols=2 if len(labels) > 16 else 1,
                   frameon=False)


def _axes_legend(ax):
    """A legend under one panel (outside its data)."""
    handles, labels = ax.get_legend_handles_labels()
    if labels:
        ax.legend(handles, labels, fontsize="small", loc="upper center",
                  bbox_to_anchor=(0.5, -0.2), ncols=1, frameon=False)


def plot_counts_vs_angle(rows):
    """#node, #edge and #CC against the half-angle, one line per shape.

    Examples
    --------
    >>> rows = [{"shape": "a", "n": 8, "half_angle_deg": a, "num_nodes": 4 + a, "num_edges": a,
    ...          "num_components": 1, "status": "ok"} for a in (10.0, 20.0)]
    >>> fig = plot_counts_vs_angle(rows)
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['#node', '#edge', '#CC']
    """
    rows = _ok(rows)
    fig, axes = _figure(3)
    from matplotlib import colormaps

    shapes = list(dict.fromkeys(r["shape"] for r in rows))
    cmap = colormaps["tab20"]
    for ax, (key, label) in zip(axes, COUNTS):
        for k, s in enumerate(shapes):
            pts = sorted((r["half_angle_deg"], r[key]) for r in rows if r["shape"] == s)
            x, y = np.array(pts, dtype=float).T
            ax.plot(x, y, marker="o", ms=3, lw=1, color=cmap(k % 20),
                    ls="-" if k < 20 else "--", label=s)
        angles = sorted({float(r["half_angle_deg"]) for r in rows})
        if len(angles) <= 12:
            ax.set_xticks(angles, [f"{a:g}" for a in angles])
        ax.set_xlabel("half-angle α (°)")
        ax.set_ylabel(label)
        _scale_counts(ax, [r[key] for r in rows])
        ax.grid(alpha=0.3)
    _legend(fig, axes[0])
    fig.suptitle("Switching graph against the friction half-angle")
    return fig


def _group(row):

    fam, _ = family_of(row["shape"])
    return fam or "other"


def plot_counts_vs_n(rows):
    """#node, #edge and #CC against n, one line per (shape family, half-angle).

    Shapes named ``FAMILY-N`` are grouped by family; the rest are ``other``.

    Examples
    --------
    >>> rows = [{"shape": f"star-{n}", "n": n, "half_angle_deg": 10.0, "num_nodes": n,
    ...          "num_edges": 2 * n, "num_components": 1, "status": "ok"} for n in (16, 32)]
    >>> fig = plot_counts_vs_n(rows)
    >>> fig.axes[0].get_legend_handles_labels()[1]
    ['star, 10°']
    """
    rows = _ok(rows)
    fig, axes = _figure(3)
    keys = sorted({(_group(r), r["half_angle_deg"]) for r in rows})
    fams = sorted({f for f, _ in keys})
    angles = sorted({a for _, a in keys})
    styles = ("-", "--", ":", "-.")
    for ax, (key, label) in zip(axes, COUNTS):
        for fam, a in keys:  # colour: family; line style and marker: half-angle
            pts = sorted((r["n"], r[key]) for r in rows
                         if _group(r) == fam and r["half_angle_deg"] == a)
            x, y = np.array(pts, dtype=float).T
            k = angles.index(a)
            ax.plot(x, y, marker="osD^v"[k % 5], ms=3, lw=1, ls=styles[k % 4],
                    color=f"C{fams.index(fam) % 10}", label=f"{fam}, {a:g}°")
        _n_axis(ax, [r["n"] for r in rows])
        ax.set_xlabel("n (edges)")
        ax.set_ylabel(label)
        _scale_counts(ax, [r[key] for r in rows])
        ax.grid(alpha=0.3, which="both")
    _legend(fig, axes[0])
    fig.suptitle("Switching graph against the number of edges")
    return fig


def plot_time_vs_n(rows):
    """Node and edge build times against n (log–log), fitted exponent per half-angle.

    The legend of each line reads ``α: t ∝ n^k`` with ``k`` from
    :func:`fit_exponent` over all successful rows at that half-angle.

    Examples
    --------
    >>> rows = [{"shape": f"s-{n}", "n": n, "half_angle_deg": 15.0, "time_nodes": 1e-4 * n ** 2,
    ...          "time_edges": 1e-5 * n, "status": "ok"} for n in (16, 32, 64)]
    >>> fig = plot_time_vs_n(rows)
    >>> [ax.get_legend_handles_labels()[1] for ax in fig.axes]
    [['15°: t ∝ n^2.00'], ['15°: t ∝ n^1.00']]
    """
    rows = _ok(rows)
    fig, axes = _figure(2)
    angles = sorted({r["half_angle_deg"] for r in rows})
    for ax, (key, title) in zip(axes, (("time_nodes", "pieces + nodes"),
                                       ("time_edges", "switching edges"))):
        for k, a in enumerate(angles):
            sel = [r for r in rows if r["half_angle_deg"] == a and r.get(key) is not None]
            n = np.array([r["n"] for r in sel], dtype=float)
            t = np.array([r[key] for r in sel], dtype=float)
            colour = f"C{k % 10}"
            try:
                ex, c = fit_exponent(n, t)
            except InvalidInputError:
                ax.scatter(n, t, s=10, color=colour, label=f"{a:g}°")
                continue
            ax.scatter(n, t, s=10, color=colour)
            xs = np.geomspace(n[n > 0].min(), n.max(), 50)
            ax.plot(xs, c * xs ** ex, color=colour, lw=1, label=f"{a:g}°: t ∝ n^{ex:.2f}")
        _n_axis(ax, [r["n"] for r in rows])
        _time_axis(ax, [r.get(key) for r in rows])
        ax.set_xlabel("n (edges)")
        ax.set_ylabel("time (s)")
        ax.set_title(title)
        ax.grid(alpha=0.3, which="major")
        _axes_legend(ax)
    fig.suptitle("Build time against n")
    return fig


def write_plots(rows, folder, *, fmt="png", dpi=120) -> list[Path]:
    """Write the three sweep plots into ``folder`` (created); returns the paths."""
    out = Path(os.fspath(folder))
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fn in (("counts_vs_angle", plot_counts_vs_angle), ("counts_vs_n", plot_counts_vs_n),
                     ("time_vs_n", plot_time_vs_n)):
        fig = fn(rows)
        p = out / f"{name}.{fmt}"
        fig.savefig(p, dpi=dpi)
        paths.append(p)
    return paths
