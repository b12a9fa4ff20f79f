"""Plots of sweep results (rows of :func:`icr_regrasp.experiments.sweep.sweep` or its CSV).

* :func:`plot_counts_vs_angle` — #node, #edge and #CC against the half-angle, one line per shape;
* :func:`plot_counts_vs_n` — the same against n, one line per (family, half-angle);
* :func:`plot_time_vs_n` — the node and edge build times against n on log–log axes, with the
  exponent ``k`` of the least-squares fit ``t ≈ c n^k`` in the legend;
* :func:`write_plots` — all three into a folder;
* :func:`plot_hand_reach`, :func:`plot_hand_reach_by_shape`, :func:`plot_hand_robustness` — the
  hand-reach experiment (``sweep(..., hands=)``) against the link length; :func:`write_reach_plots`
  writes them.

Each plot function returns a :class:`matplotlib.figure.Figure` (no pyplot
state; matplotlib is imported inside the functions).  Failed rows are left out.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..core.errors import InvalidInputError
from ..geometry.shapes import family_of

__all__ = ["fit_exponent", "plot_counts_vs_angle", "plot_counts_vs_n", "plot_time_vs_n",
           "write_plots", "COUNTS", "plot_hand_reach", "plot_hand_reach_by_shape",
           "plot_hand_robustness", "write_reach_plots"]

COUNTS = (("num_nodes", "#node"), ("num_edges", "#edge"), ("num_components", "#CC"))
"""The count columns that the count plots show, with their axis labels."""


#: the fewest distinct sizes a power law is fitted through (two points always fit exactly)
MIN_FIT_SIZES = 3


def fit_exponent(n, t):
    """Least-squares fit of ``log t = k log n + log c``; returns ``(k, c)``.

    Pairs with ``t <= 0`` are left out (they have no logarithm).

    Raises
    ------
    InvalidInputError
        If fewer than :data:`MIN_FIT_SIZES` (three) distinct ``n`` remain: a line
        through two points is no evidence of a power law.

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
    sizes = len(np.unique(n[ok]))
    if sizes < MIN_FIT_SIZES:
        raise InvalidInputError(f"fitting an exponent needs at least {MIN_FIT_SIZES} distinct n "
                                f"with time > 0, got {sizes}")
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
    :func:`fit_exponent` over all successful rows at that half-angle; with fewer
    than three sizes the points are drawn unfitted and the legend says "no fit".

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
                ax.scatter(n, t, s=10, color=colour,
                           label=f"{a:g}°: no fit (fewer than {MIN_FIT_SIZES} sizes)")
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


# ---------------------------------------------------------------- the hand-reach experiment
def _hand_rows(rows):
    rows = [r for r in rows if r.get("hand") is not None and r.get("solvable") is not None
            and r.get("queries")]
    if not rows:
        raise InvalidInputError("no hand-reach rows to plot (run the sweep with hands)")
    if not any(r.get("link") is None for r in rows) and not any(r.get("link") for r in rows):
        raise InvalidInputError("no hand-reach rows to plot (run the sweep with hands)")
    return rows


def _counts(text):
    """``"0:3 2:1"`` -> the switch counts as a flat array ``[0, 0, 0, 2]``."""
    out = []
    for item in (text or "").split():
        k, _, c = item.partition(":")
        out += [int(k)] * int(c)
    return out


def _margins(text):
    return [float(x) for x in (text or "").split()]


def _pooled(rows):
    """Totals over rows (shapes): queries, admissible, solvable, switch counts, robust margins."""
    q = sum(r["queries"] for r in rows)
    sw = np.array([k for r in rows for k in _counts(r.get("switch_counts"))], dtype=float)
    extra = np.array([k for r in rows for k in _counts(r.get("extra_counts"))], dtype=float)
    rob = np.array([m for r in rows if r.get("robust_status") == "ok"
                    for m in _margins(r.get("robust_margins"))], dtype=float)
    # the margins pool only when every row with a plan has its robust plans
    has_rob = all(r.get("robust_status") == "ok" for r in rows if r["solvable"])
    return {"solved": sum(r["solvable"] for r in rows) / q,
            "adm": sum(r["admissible"] for r in rows),
            "sol": sum(r["solvable"] for r in rows),
            "q": q, "sw": sw, "extra": extra, "rob": rob if has_rob else None}


def _hand_series(rows):
    """The pooled points: ``{(separation, angle): [(link, pooled), ...]}``, ``{angle: pooled}``.

    The first for the planar hands, the second for the free hand; shapes are
    pooled (each query counts once).
    """
    series, free = {}, {}
    keys = sorted({(r["separation"], r["half_angle_deg"]) for r in rows if r.get("link")})
    for sep, a in keys:
        links = sorted({r["link"] for r in rows if r.get("link") and r["separation"] == sep
                        and r["half_angle_deg"] == a})
        series[(sep, a)] = [(lk, _pooled([r for r in rows if r.get("link") == lk
                                          and r["separation"] == sep and r["half_angle_deg"] == a]))
                            for lk in links]
    for a in sorted({r["half_angle_deg"] for r in rows if r.get("link") is None}):
        free[a] = _pooled([r for r in rows if r.get("link") is None and r["half_angle_deg"] == a])
    return series, free


def _style(k):
    """Line style of the k-th series: later ones thinner, so lines that coincide all show."""
    return dict(color=f"C{k % 10}", marker="osD^v"[k % 5], ms=max(3.0, 6.5 - 1.5 * k),
                lw=max(0.9, 2.4 - 0.6 * k))


def _sep_label(sep, a, many_angles):
    return ("d = 0" if sep == 0 else f"d = {sep:g} L") + (f", {a:g}°" if many_angles else "")


def _link_axis(ax, rows):
    links = sorted({r["link"] for r in rows if r.get("link")})
    if 0 < len(links) <= 12:
        ax.set_xticks(links, [f"{x:g}" for x in links])
    if links:
        pad = 0.06 * max(links[-1] - links[0], links[0])
        ax.set_xlim(links[0] - pad, links[-1] + pad)
    ax.set_xlabel("link length l / object diameter D")
    ax.grid(alpha=0.3)


def _free_line(ax, free, value, many_angles, *, band=None):
    for _k, (a, p) in enumerate(free.items()):
        y = value(p)
        if y is None:
            continue
        ax.axhline(y, color="0.25", ls=(0, (5, 3)), lw=1.2, zorder=1,
                   label="free fingers" + (f", {a:g}°" if many_angles else ""))
        if band is not None and band(p) is not None:
            lo, hi = band(p)
            ax.axhspan(lo, hi, color="0.5", alpha=0.12, lw=0, zorder=0,
                       label="free fingers: quartiles" + (f", {a:g}°" if many_angles else ""))


def _quartiles(x):
    return None if x is None or not len(x) else (float(np.percentile(x, 25)),
                                                 float(np.percentile(x, 75)))


def _mean_se(x):
    """The mean and ``(mean - se, mean + se)``, ``se`` the standard error of the mean."""
    m = float(np.mean(x))
    se = float(np.std(x, ddof=1) / np.sqrt(len(x))) if len(x) > 1 else 0.0
    return m, (m - se, m + se)


def _median(x):
    return None if x is None or not len(x) else float(np.median(x))


def plot_hand_reach(rows):
    """The hand-reach experiment: solvable queries and switches against the link length.

    Four panels, shapes pooled (every query counts once), one line per
    minimum separation, the free hand as a dashed reference line: (a) the
    fraction of all queries that are solvable (and, dotted, that the hand can
    hold at start and goal); (b) the fraction of the admissible queries
    (start and goal can be held) that are solvable; (c) the median fewest
    switches of the solvable queries with their quartiles (bars; the free
    hand's shaded); (d) the mean (± its standard error) of the switches the
    hand needs beyond what free fingers need for the same queries.

    Examples
    --------
    >>> rows = [{"shape": "a", "hand": f"l={lk}", "link": lk, "separation": 0.0,
    ...          "half_angle_deg": 15.0, "queries": 10, "admissible": 5, "solvable": s,
    ...          "switch_counts": "1:2 2:1", "status": "ok"} for lk, s in ((0.4, 2), (0.6, 4))]
    >>> rows.append({"shape": "a", "hand": "free", "link": None, "separation": 0.0,
    ...              "half_angle_deg": 15.0, "queries": 10, "admissible": 10, "solvable": 10,
    ...              "switch_counts": "2:10", "status": "ok"})
    >>> fig = plot_hand_reach(rows)
    >>> [ax.get_title() for ax in fig.axes][2:]
    ['(c) switches needed (median, quartiles)', '(d) extra switches on the same queries (mean ± s.e.)']
    """
    rows = _hand_rows(rows)
    series, free = _hand_series(rows)
    many = len({a for _, a in series} | set(free)) > 1
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 8.0), layout="constrained")
    axes = list(fig.subplots(2, 2).ravel())
    ax1, ax2, ax3, ax4 = axes
    links = sorted({lk for pts in series.values() for lk, _ in pts})
    dodge = 0.022 * (links[-1] - links[0] if len(links) > 1 else 1.0)
    for k, ((sep, a), pts) in enumerate(series.items()):
        st = _style(k)
        x = np.array([lk for lk, _ in pts])
        lab = _sep_label(sep, a, many)
        ax1.plot(x, [p["solved"] for _, p in pts], label=lab, **st)
        cond = [(lk, p["sol"] / p["adm"]) for lk, p in pts if p["adm"]]
        if cond:
            ax2.plot(*zip(*cond), label=lab, **st)
        for ax, key in ((ax3, "sw"), (ax4, "extra")):
            if key == "sw":
                med = [(lk, _median(p[key]), _quartiles(p[key])) for lk, p in pts if len(p[key])]
            else:   # mostly 0 with a tail: the mean and its standard error say more
                med = [(lk, *_mean_se(p[key])) for lk, p in pts if len(p[key])]
            if med:
                xs = np.array([m[0] for m in med]) + (k - (len(series) - 1) / 2) * dodge
                ys = np.array([m[1] for m in med])
                err = np.array([[y - m[2][0], m[2][1] - y] for y, m in zip(ys, med)]).T
                ax.errorbar(xs, ys, yerr=err, capsize=2.5, elinewidth=1, label=lab, **st)
    if series:   # what the hand can hold at all (the separation hardly changes it)
        (sep, a), pts = next(iter(series.items()))
        ax1.plot([lk for lk, _ in pts], [p["adm"] / p["q"] for _, p in pts], color="0.45", ls=":",
                 lw=1.3, label="start and goal can be held" + (
                     "" if len(series) == 1 else f" ({_sep_label(sep, a, many)})"))
    _free_line(ax1, free, lambda p: p["solved"], many)
    _free_line(ax2, free, lambda p: p["sol"] / p["adm"] if p["adm"] else None, many)
    _free_line(ax3, free, lambda p: _median(p["sw"]), many, band=lambda p: _quartiles(p["sw"]))
    _free_line(ax4, free, lambda p: 0.0, many)
    for ax, label, title in ((ax1, "solvable (fraction of all queries)", "(a) queries solved"),
                             (ax2, "solvable (fraction of admissible)",
                              "(b) solved, when the hand can hold start and goal"),
                             (ax3, "fewest switches (solvable queries)",
                              "(c) switches needed (median, quartiles)"),
                             (ax4, "switches beyond the free fingers'",
                              "(d) extra switches on the same queries (mean ± s.e.)")):
        _link_axis(ax, rows)
        ax.set_ylabel(label)
        ax.set_title(title, fontsize="medium")
    ax1.set_ylim(-0.02, 1.02)
    ax2.set_ylim(-0.02, 1.02)
    from matplotlib.ticker import MaxNLocator

    for ax in (ax3, ax4):
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylim(-0.3 if ax is ax3 else -0.1, max(2.0, ax.get_ylim()[1] + 0.5))
    handles, labels = {}, []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in handles:
                handles[lab] = h
                labels.append(lab)
    fig.legend([handles[lab] for lab in labels], labels, fontsize="small", frameon=False,
               loc="outside lower center", ncols=min(len(labels), 6))
    shapes = sorted({r["shape"] for r in rows})
    qs = sorted({r["queries"] for r in rows})
    fig.suptitle(f"How much reach does a regrasp need? {len(shapes)} shapes × "
                 f"{'/'.join(map(str, qs))} random queries, planar two-link fingers")
    return fig


def plot_hand_reach_by_shape(rows):
    """The fraction of queries solvable against the link length, one panel per shape.

    One line per minimum separation; the free hand's fraction is the dashed
    line.  At most four panels a row.

    Examples
    --------
    >>> rows = [{"shape": s, "hand": "l=0.5", "link": 0.5, "separation": 0.0,
    ...          "half_angle_deg": 15.0, "queries": 10, "admissible": 4, "solvable": 3,
    ...          "status": "ok"} for s in ("a", "b")]
    >>> [ax.get_title() for ax in plot_hand_reach_by_shape(rows).axes]
    ['a', 'b']
    """
    from matplotlib.figure import Figure

    rows = _hand_rows(rows)
    shapes = list(dict.fromkeys(r["shape"] for r in rows))
    ncols = min(4, len(shapes))
    nrows = -(-len(shapes) // ncols)
    fig = Figure(figsize=(3.1 * ncols + 1.6, 2.7 * nrows + 0.5), layout="constrained")
    axes = fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False).ravel()
    for ax, s in zip(axes, shapes):
        sel = [r for r in rows if r["shape"] == s]
        series, free = _hand_series(sel)
        many = len({a for _, a in series} | set(free)) > 1
        for k, ((sep, a), pts) in enumerate(series.items()):
            ax.plot([lk for lk, _ in pts], [p["solved"] for _, p in pts],
                    label=_sep_label(sep, a, many), **_style(k))
        _free_line(ax, free, lambda p: p["solved"], many)
        ax.set_title(s, fontsize="medium")
        ax.set_ylim(-0.02, 1.02)
        _link_axis(ax, rows)
    for ax in axes[len(shapes):]:
        ax.set_visible(False)
    for k, ax in enumerate(axes[:len(shapes)]):
        if k % ncols:
            ax.set_ylabel("")
        else:
            ax.set_ylabel("solvable (fraction)")
        if k < len(shapes) - ncols:
            ax.set_xlabel("")
        else:
            ax.tick_params(labelbottom=True)   # the lowest panel of its column
    _legend(fig, axes[0])
    fig.suptitle("Queries solved against the link length, per shape")
    return fig


def plot_hand_robustness(rows):
    """The robust plans' bottleneck margin against the link length.

    The median (marker and line) and the quartiles (shaded) over the robust
    plans that switch, of the smallest switch margin over the perimeter,
    shapes pooled; one line per minimum separation and the free hand as the
    dashed reference line (its quartiles shaded grey).  Hands without robust
    results are left out (a note says so).

    Examples
    --------
    >>> rows = [{"shape": "a", "hand": "free", "link": None, "separation": 0.0,
    ...          "half_angle_deg": 15.0, "queries": 4, "admissible": 4, "solvable": 4,
    ...          "robust_status": "ok", "robust_margins": "0.01 0.02 0.03", "status": "ok"},
    ...         {"shape": "a", "hand": "l=0.5", "link": 0.5, "separation": 0.0,
    ...          "half_angle_deg": 15.0, "queries": 4, "admissible": 2, "solvable": 1,
    ...          "robust_status": "error", "status": "ok"}]
    >>> fig = plot_hand_robustness(rows)
    >>> fig.axes[0].get_ylabel()
    'bottleneck margin t* / L (median)'
    """
    rows = _hand_rows(rows)
    series, free = _hand_series(rows)
    many = len({a for _, a in series} | set(free)) > 1
    fig, (ax,) = _figure(1, width=6.4, height=3.8)
    missing = []
    links = sorted({lk for pts in series.values() for lk, _ in pts})
    dodge = 0.022 * (links[-1] - links[0] if len(links) > 1 else 1.0)
    for k, ((sep, a), pts) in enumerate(series.items()):
        med = [(lk, _median(p["rob"]), _quartiles(p["rob"])) for lk, p in pts
               if p["rob"] is not None and len(p["rob"])]
        if not any(p["rob"] is not None for _, p in pts):
            missing.append(_sep_label(sep, a, many))
        if med:
            xs = np.array([m[0] for m in med]) + (k - (len(series) - 1) / 2) * dodge
            ys = np.array([m[1] for m in med])
            err = np.array([[y - m[2][0], m[2][1] - y] for y, m in zip(ys, med)]).T
            ax.errorbar(xs, ys, yerr=err, capsize=2.5, elinewidth=1,
                        label=_sep_label(sep, a, many), **_style(k))
    _free_line(ax, free, lambda p: _median(p["rob"]), many, band=lambda p: _quartiles(p["rob"]))
    if missing:
        ax.text(0.02, 0.03, "planar hands: no robust plans in these results"
                if len(missing) == len(series) else "no robust plans for " + ", ".join(missing),
                transform=ax.transAxes, fontsize="small", color="0.35")
    _link_axis(ax, rows)
    ax.set_ylim(bottom=0)
    ax.set_ylabel("bottleneck margin t* / L (median)")
    ax.set_title("Robust plans: the smallest switch margin", fontsize="medium")
    _legend(fig, ax)
    return fig


def write_reach_plots(rows, folder, *, fmt="png", dpi=120) -> list[Path]:
    """Write the hand-reach plots into ``folder`` (created); returns the paths.

    ``hand_reach``, ``hand_reach_shapes`` and ``hand_robustness``
    (:func:`plot_hand_reach`, :func:`plot_hand_reach_by_shape`,
    :func:`plot_hand_robustness`).
    """
    out = Path(os.fspath(folder))
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fn in (("hand_reach", plot_hand_reach), ("hand_reach_shapes", plot_hand_reach_by_shape),
                     ("hand_robustness", plot_hand_robustness)):
        fig = fn(rows)
        p = out / f"{name}.{fmt}"
        fig.savefig(p, dpi=dpi)
        paths.append(p)
    return paths
