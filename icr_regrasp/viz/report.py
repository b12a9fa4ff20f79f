"""Every text table of the package: Tables I–III and the switch margins.

The command line and the experiments print through these functions, so a
table has one layout wherever it appears.
"""

from __future__ import annotations

import csv
import os

from ..grasp.quality import epsilon_quality

__all__ = ["format_hand", "table_title", "format_table", "format_tables", "margin_rows",
           "margin_fields", "format_margins", "format_nodes", "node_rows", "write_csv",
           "MARGIN_FIELDS", "NODE_FIELDS", "HAND_NODE_FIELDS", "HAND_MARGIN_FIELDS"]

#: columns of :func:`format_nodes`'s rows (and of ``icr-regrasp nodes --csv``)
NODE_FIELDS = ["node", "component", "degree", "u", "w", "size", "epsilon", "x1", "y1", "x2", "y2"]
#: the same with a hand (``nodes --hand``): ``fingers`` is ``"F,G"``, ``u`` finger F's position
HAND_NODE_FIELDS = ["node", "fingers", "component", "degree", "u", "w", "size", "epsilon",
                    "x1", "y1", "x2", "y2"]

#: columns of :func:`margin_rows` (and of ``icr-regrasp margins --csv``)
MARGIN_FIELDS = ["a", "b", "axis", "t", "c", "x_a", "x_b", "epsilon", "epsilon_upper", "status",
                 "num_lps", "seconds"]
_ROMAN = ("I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX", "X")


def table_title(k, half_angle_deg) -> str:
    """The title of the ``k``-th table (0-based) of a series: ``Table II: half-angle 15°``.

    Examples
    --------
    >>> table_title(1, 15.0)
    'Table II: half-angle 15°'
    """
    num = _ROMAN[k] if k < len(_ROMAN) else str(k + 1)
    return f"Table {num}: half-angle {half_angle_deg:g}°"


def format_table(rows, *, title=None, margins=False) -> str:
    """Rows (:meth:`SwitchingGraph.table_row` or sweep rows) in the paper's Table I layout.

    With ``margins``, the columns ``#sw`` (switches with a margin) and the
    smallest, median and largest margin relative to the perimeter are added.
    A failed sweep row shows its error.

    Examples
    --------
    >>> row = {"shape": "square", "n": 4, "num_nodes": 4, "num_edges": 0, "num_components": 4,
    ...        "time_nodes": 0.001, "time_edges": 0.0002}
    >>> print(format_table([row]))
    shape               n   #node   #edge   #CC  t_nodes(ms)  t_edges(ms)
    ---------------------------------------------------------------------
    square              4       4       0     4          1.0          0.2
    """
    head = (f"{'shape':<16}{'n':>5}{'#node':>8}{'#edge':>8}{'#CC':>6}"
            f"{'t_nodes(ms)':>13}{'t_edges(ms)':>13}")
    if margins:
        head += f"{'#sw':>6}{'t*min/L':>10}{'t*med/L':>10}{'t*max/L':>10}"
    out = ([title] if title else []) + [head, "-" * len(head)]
    for r in rows:
        failed = r.get("status", "ok") != "ok"
        if failed and r.get("num_nodes") is None:
            out.append(f"{r['shape']:<16}  FAILED: {r['error']}")
            continue
        line = (f"{r['shape']:<16}{r['n']:>5}{r['num_nodes']:>8}{r['num_edges']:>8}"
                f"{r['num_components']:>6}{1e3 * r['time_nodes']:>13.1f}"
                f"{1e3 * r['time_edges']:>13.1f}")
        if margins:
            L = r["perimeter"]
            rel = [("" if r.get(f) is None else f"{r[f] / L:.3e}")
                   for f in ("margin_min", "margin_median", "margin_max")]
            sw = "" if r.get("num_switches") is None else r["num_switches"]
            line += f"{sw:>6}" + "".join(f"{x:>10}" for x in rel)
        if failed:
            line += f"  FAILED: {r['error']}"
        out.append(line)
    return "\n".join(out)


def format_tables(rows, *, margins=False) -> str:
    """Rows as Tables I, II, III …: one table per half-angle, in the order the angles come.

    Rows of the hand-reach experiment (``sweep(..., hands=)``, with ``reach_mean``) are
    laid out as its own tables (:func:`_reach_table`).
    """
    if rows and all("link" in r for r in rows):
        return _reach_tables(rows)
    angles = list(dict.fromkeys(r["half_angle_deg"] for r in rows))
    parts = [format_table([r for r in rows if r["half_angle_deg"] == a],
                          title=table_title(k, a), margins=margins)
             for k, a in enumerate(angles)]
    return "\n\n".join(parts)


#: the columns of :func:`margin_rows` of a hand's switches (kept finger at c, released at x,
#: placed at y)
HAND_MARGIN_FIELDS = ["a", "b", "keep", "release", "place", "t", "c", "x", "y", "epsilon",
                      "epsilon_upper", "status", "num_lps", "seconds"]


def _labelled(results) -> bool:
    """Whether ``results`` are the switches of a hand's graph (they name their fingers)."""
    return any("fingers" in r.stats for r in results.values())


def margin_fields(results) -> list:
    """The columns of :func:`margin_rows` for ``results``: :data:`MARGIN_FIELDS`, or
    :data:`HAND_MARGIN_FIELDS` for a hand's switches.
    """
    return HAND_MARGIN_FIELDS if _labelled(results) else MARGIN_FIELDS


def margin_rows(results, *, epsilon=None) -> list:
    """One row per switch of ``{(a, b, axis): SwitchResult}``, columns :func:`margin_fields`.

    Free switches give ``a, b, axis, t, c, x_a, x_b, epsilon, epsilon_upper, status,
    num_lps, seconds``; a hand's switches (their results name the fingers) give ``a, b,
    keep, release, place, t, c (kept), x (released), y (placed), epsilon, epsilon_upper,
    status, num_lps, seconds``.  ``epsilon`` and ``epsilon_upper`` are the switch's
    certified best switch ε (the ε of a real switch grasp, and an upper bound of every
    switch grasp's) from ``epsilon=``, a :func:`icr_regrasp.margins.certify_switches`
    result (empty without it).

    Examples
    --------
    >>> from icr_regrasp.margins import SwitchResult
    >>> r = SwitchResult(0, 5, "u", 0.5, 1.0, (1.0, 3.0), (4.0, 1.0), "optimal",
    ...                  {"fingers": {"keep": 1, "release": 2, "place": 3}, "axis_b": "w"})
    >>> margin_rows({(0, 5, "u"): r})[0][:9]
    [0, 5, 1, 2, 3, 0.5, 1.0, 3.0, 4.0]
    """
    rows = []
    labelled = _labelled(results)
    eps = {}
    if epsilon is not None:
        for sw, lo, up in zip(epsilon["switches"], epsilon["lower"].tolist(),
                              epsilon["upper"].tolist()):
            eps[sw.key] = eps[(sw.b, sw.a, sw.axis_b)] = (lo, up)
    for (a, b, axis), r in results.items():
        (c, xa, t), (_c, xb, _t) = r.squares()
        e = list(eps.get((a, b, axis), ("", "")))
        if labelled:
            f = r.stats.get("fingers", {})
            rows.append([a, b, f.get("keep", ""), f.get("release", ""), f.get("place", ""), t, c,
                         xa, xb, *e, r.status, r.stats.get("num_lps", ""),
                         r.stats.get("seconds", "")])
        else:
            rows.append([a, b, axis, t, c, xa, xb, *e, r.status, r.stats.get("num_lps", ""),
                         r.stats.get("seconds", "")])
    return rows


def _eps_cells(lo, up) -> str:
    """The ``ε`` and ``ε ≤`` cells of a margins row (blank where not computed)."""
    if lo == "":
        return f"{'':>9}{'':>9}"
    return f"{lo:>9.4g}{up:>9.4g}"


def _hand_margins(rows, *, title, shared_time=False) -> str:
    """The margins table of a hand's switches: which finger is kept (at ``c``), released
    (at ``x``) and placed (at ``y``), and ``t*``.

    Examples
    --------
    >>> rows = [[0, 5, 1, 2, 3, 0.5, 1.0, 3.0, 4.0, 0.05, 0.0501, "optimal", 4, 0.002]]
    >>> format_margins(rows, title="t").splitlines()[2].split()
    ['0', '5', '1', '2', '3', '0.5', '1', '3', '4', '0.05', '0.0501', '4', '2.00']
    """
    label = "ms share" if shared_time else "ms"
    out = [title, f"{'a':>5}{'b':>5}{'keep':>6}{'rel.':>6}{'place':>6}{'t*':>12}{'c (kept)':>12}"
                  f"{'x (rel.)':>12}{'y (placed)':>12}{'ε':>9}{'ε ≤':>9}{'LPs':>6}{label:>9}"]
    for a, b, k, r, p, t, c, x, y, lo, up, st, lps, sec in rows:
        ms = f"{1e3 * sec:9.2f}" if sec != "" else f"{'':>9}"
        flag = "" if st == "optimal" else f"  ({st})"
        out.append(f"{a:>5}{b:>5}{k!s:>6}{r!s:>6}{p!s:>6}{t:>12.6g}{c:>12.6g}{x:>12.6g}"
                   f"{y:>12.6g}{_eps_cells(lo, up)}{lps!s:>6}{ms}{flag}")
    if shared_time and rows:
        out.append("ms share: the time of the stacked LP solves divided evenly among the switches")
    return "\n".join(out)


def format_margins(rows, *, title, shared_time=False) -> str:
    """The margins table of :func:`margin_rows` under a title line.

    The last column is each switch's own time (``ms``, the Voronoi method), or
    with ``shared_time`` (the LP method, whose LPs are stacked into few solver
    calls) the batch's time divided evenly among its switches (``ms share``),
    which a footnote says.  Lengths are in the shape's units.  Rows of a hand's
    switches (:data:`HAND_MARGIN_FIELDS`) are shown with their fingers.

    Examples
    --------
    The columns ``ε`` and ``ε ≤`` are the switch's certified best switch Ferrari–Canny
    ε (L1; attained by a real switch grasp) and its upper bound (no switch grasp's
    ε is larger).

    >>> rows = [[0, 1, "u", 0.5, 1.0, 2.0, 3.0, 0.05, 0.0501, "optimal", 4, 0.002]]
    >>> print(format_margins(rows, title="t", shared_time=True).splitlines()[-1])
    ms share: the time of the stacked LP solves divided evenly among the switches
    """
    if rows and len(rows[0]) == len(HAND_MARGIN_FIELDS):
        return _hand_margins(rows, title=title, shared_time=shared_time)
    label = "ms share" if shared_time else "ms"
    out = [title, f"{'a':>5}{'b':>5} {'axis':<5}{'t*':>12}  {'square a [c, x_a, t]':<36}"
                  f"{'square b [c, x_b, t]':<36}{'ε':>9}{'ε ≤':>9}{'LPs':>6}{label:>9}"]
    for a, b, axis, t, c, xa, xb, lo, up, st, lps, sec in rows:
        sq_a = f"[{c:.6g}, {xa:.6g}, {t:.6g}]"
        sq_b = f"[{c:.6g}, {xb:.6g}, {t:.6g}]"
        ms = f"{1e3 * sec:9.2f}" if sec != "" else f"{'':>9}"
        flag = "" if st == "optimal" else f"  ({st})"
        out.append(f"{a:>5}{b:>5} {axis:<5}{t:>12.6g}  {sq_a:<36}{sq_b:<36}{_eps_cells(lo, up)}"
                   f"{lps!s:>6}{ms}{flag}")
    if shared_time and rows:
        out.append("ms share: the time of the stacked LP solves divided evenly among the switches")
    return "\n".join(out)


def node_rows(grasps, polygon, half_angle_deg) -> list:
    """Rows of :data:`NODE_FIELDS` from :func:`icr_regrasp.planning.node_grasps` (with x, y);
    of :data:`HAND_NODE_FIELDS` when the grasps name their fingers (a hand's graph).

    ``epsilon`` is the Ferrari–Canny ε (L1, :func:`icr_regrasp.epsilon_quality`) of the
    node's representative grasp.
    """
    grasps = list(grasps)
    eps = epsilon_quality(polygon, half_angle_deg, [g["u"] for g in grasps],
                          [g["w"] for g in grasps]) if grasps else []
    rows = []
    for g, e in zip(grasps, eps):
        (x1, y1), (x2, y2) = polygon.point_at([g["u"], g["w"]]).tolist()
        fingers = [] if "fingers" not in g else [",".join(str(int(f)) for f in g["fingers"])]
        rows.append([g["node"], *fingers, g["component"], g["degree"], g["u"], g["w"], g["size"],
                     float(e), x1, y1, x2, y2])
    return rows


def format_nodes(rows, *, title) -> str:
    """The nodes table: each node's representative grasp, its ICR size, ε, component and degree.

    ``rows`` come from :func:`node_rows`.  Arc lengths ``u, w``, the size and
    the contact points are in the shape's units; ``eps`` is the grasp's
    Ferrari–Canny ε (L1, dimensionless).

    Examples
    --------
    >>> print(format_nodes([[0, 0, 1, 1.0, 4.0, 0.088, 0.1, 1.0, 0.0, 1.0, 1.0]], title="rect"))
    rect
     node  comp  deg           u           w      size       eps   finger 1 (x, y)       finger 2 (x, y)
        0     0    1           1           4     0.088       0.1   (1, 0)                (1, 1)

    With a hand (rows of :data:`HAND_NODE_FIELDS`) a ``fingers`` column names the
    node's two fingers, ``u`` is the first one's position and ``w`` the second's, and
    the ``grasp`` column is what ``--start``/``--goal`` take (``F:U,G:W``).

    >>> print(format_nodes([[0, "1,3", 0, 1, 1.0, 4.0, 0.088, 0.1, 1.0, 0.0, 1.0, 1.0]],
    ...                    title="h"))
    h
     node  fingers  comp  deg           u           w      size       eps   grasp (--start/--goal)
        0      1,3     0    1           1           4     0.088       0.1   1:1.0,3:4.0
    """
    if rows and len(rows[0]) == len(HAND_NODE_FIELDS):
        out = [title, f"{'node':>5}{'fingers':>9}{'comp':>6}{'deg':>5}{'u':>12}{'w':>12}"
                      f"{'size':>10}{'eps':>10}   grasp (--start/--goal)"]
        for v, fs, c, deg, u, w, size, eps, *_xy in rows:
            f, g = fs.split(",")
            out.append(f"{v:>5}{fs:>9}{c:>6}{deg:>5}{u:>12.6g}{w:>12.6g}{size:>10.4g}{eps:>10.4g}   "
                       f"{f}:{float(u)!r},{g}:{float(w)!r}")
        return "\n".join(out)
    out = [title, f"{'node':>5}{'comp':>6}{'deg':>5}{'u':>12}{'w':>12}{'size':>10}{'eps':>10}   "
                  f"{'finger 1 (x, y)':<22}{'finger 2 (x, y)'}"]
    for v, c, deg, u, w, size, eps, x1, y1, x2, y2 in rows:
        p1, p2 = f"({x1:.6g}, {y1:.6g})", f"({x2:.6g}, {y2:.6g})"
        out.append(f"{v:>5}{c:>6}{deg:>5}{u:>12.6g}{w:>12.6g}{size:>10.4g}{eps:>10.4g}   "
                   f"{p1:<22}{p2}".rstrip())
    return "\n".join(out)


def write_csv(path, head, rows) -> None:
    """Write a header and rows as CSV (the folder is created when missing)."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        w.writerows(rows)


def format_hand(hand, *, title=None) -> str:
    """Each finger's reachable arcs and the fraction of the boundary it reaches (a bound hand).

    Examples
    --------
    >>> from icr_regrasp.hand.model import Hand
    >>> print(format_hand(Hand({1: [(5, 1)]}, min_separation=0.5, perimeter=6)))
    hand (arcs), perimeter 6, minimum separation 0.5
    finger  reach  arcs
         1  0.333  [0, 1] [5, 6]
         2  1.000  [0, 6]
         3  1.000  [0, 6]
    """
    head = title or (f"hand ({hand.kind}), perimeter {hand.perimeter:.6g}, "
                     f"minimum separation {hand.min_separation:.6g}")
    lines = [head, "finger  reach  arcs"]
    for f in (1, 2, 3):
        arcs = " ".join(f"[{a:.6g}, {b:.6g}]" for a, b in hand.reach_of(f)) or "(none)"
        lines.append(f"{f:>6}  {hand.reach_fraction(f):.3f}  {arcs}")
    if len(hand.forbidden):
        lines.append("forbidden: " + " ".join(f"[{a:.6g}, {b:.6g}]" for a, b in hand.forbidden))
    return "\n".join(lines)



def _reach_table(rows, *, title=None) -> str:
    """Rows of the hand-reach experiment (``sweep(..., hands=)``) as one table.

    Columns: the hand (``l/D``: each link over the object's diameter,
    ``free`` for the free hand; ``d/L``: the minimum separation over the
    perimeter), the mean reach fraction of the fingers, the labelled graph's
    size, the fractions of the queries that are admissible (start and goal
    can be held) and solvable, the median and mean fewest switches of the
    solvable ones and (``+sw``) the mean of the switches they need beyond what
    free fingers need for the same queries, the median bottleneck margin of
    the robust plans over ``L`` (``-``: not asked for or not available) and
    the distribution of the switches (``switches:queries``).

    Examples
    --------
    >>> row = {"shape": "square", "link": 0.6, "separation": 0.0, "reach_mean": 0.5,
    ...        "num_nodes": 12, "num_edges": 12, "queries": 20, "admissible": 10,
    ...        "solvable": 8, "switches_median": 1.0, "switches_mean": 1.25, "extra_mean": 0.25,
    ...        "robust_median": None, "switch_counts": "1:6 2:2", "status": "ok"}
    >>> print(_reach_table([row]))
    shape            l/D   d/L  reach  #node  #edge   adm  solved  sw med  sw mean   +sw   t*med/L  switches
    --------------------------------------------------------------------------------------------------------
    square           0.6     0    50%     12     12  0.50    0.40       1     1.25  0.25         -  1:6 2:2
    """
    head = (f"{'shape':<14}{'l/D':>6}{'d/L':>6}{'reach':>7}{'#node':>7}{'#edge':>7}{'adm':>6}"
            f"{'solved':>8}{'sw med':>8}{'sw mean':>9}{'+sw':>6}{'t*med/L':>10}  switches")
    out = ([title] if title else []) + [head, "-" * len(head)]
    for r in rows:
        hand = "free" if r.get("link") is None else f"{r['link']:g}"
        sep = "" if r.get("separation") is None else f"{r['separation']:g}"
        if r.get("status", "ok") != "ok" and r.get("solvable") is None:
            out.append(f"{r['shape']:<14}{hand:>6}{sep:>6}  FAILED: {r['error']}")
            continue
        q = r["queries"]
        med = "-" if r.get("switches_median") is None else f"{r['switches_median']:g}"
        mean = "-" if r.get("switches_mean") is None else f"{r['switches_mean']:.2f}"
        extra = "-" if r.get("extra_mean") is None else f"{r['extra_mean']:.2f}"
        rob = "-" if r.get("robust_median") is None else f"{r['robust_median']:.2e}"
        out.append(f"{r['shape']:<14}{hand:>6}{sep:>6}{r['reach_mean']:>7.0%}{r['num_nodes']:>7}"
                   f"{r['num_edges']:>7}{r['admissible'] / q:>6.2f}{r['solvable'] / q:>8.2f}"
                   f"{med:>8}{mean:>9}{extra:>6}{rob:>10}  {r.get('switch_counts') or '-'}")
    return "\n".join(out)


def _reach_tables(rows) -> str:
    """Hand-reach rows as one table per half-angle, with the number of queries in the title."""
    angles = list(dict.fromkeys(r["half_angle_deg"] for r in rows))
    parts = []
    for k, a in enumerate(angles):
        sel = [r for r in rows if r["half_angle_deg"] == a]
        qs = sorted({r["queries"] for r in sel if r.get("queries")})
        per = f", {'/'.join(map(str, qs))} random queries per shape" if qs else ""
        parts.append(_reach_table(sel, title=f"{table_title(k, a)}: hand reach{per}"))
    return "\n\n".join(parts)
