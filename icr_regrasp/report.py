"""Every text table of the package: Tables I–III and the switch margins.

The command line and the experiments print through these functions, so a
table has one layout wherever it appears.
"""

from __future__ import annotations

import csv
import os

__all__ = ["format_hand", "table_title", "format_table", "format_tables", "margin_rows", "format_margins",
           "write_csv", "MARGIN_FIELDS"]

#: columns of :func:`margin_rows` (and of ``icr-regrasp margins --csv``)
MARGIN_FIELDS = ["a", "b", "axis", "t", "c", "x_a", "x_b", "status", "num_lps", "seconds"]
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
    """Rows as Tables I, II, III …: one table per half-angle, in the order the angles come."""
    angles = list(dict.fromkeys(r["half_angle_deg"] for r in rows))
    parts = [format_table([r for r in rows if r["half_angle_deg"] == a],
                          title=table_title(k, a), margins=margins)
             for k, a in enumerate(angles)]
    return "\n\n".join(parts)


def margin_rows(results) -> list:
    """One row per (edge, axis) of ``{(a, b, axis): SwitchResult}``, columns :data:`MARGIN_FIELDS`."""
    rows = []
    for (a, b, axis), r in results.items():
        (c, xa, t), (_c, xb, _t) = r.squares()
        rows.append([a, b, axis, t, c, xa, xb, r.status, r.stats.get("num_lps", ""),
                     r.stats.get("seconds", "")])
    return rows


def format_margins(rows, *, title) -> str:
    """The margins table of :func:`margin_rows` under a title line.

    ``ms`` is each switch's own time for the Voronoi method and its share of the
    stacked solves for the LP method.
    """
    out = [title, f"{'a':>5}{'b':>5} {'axis':<5}{'t*':>12}  {'square a [c, x_a, t]':<36}"
                  f"{'square b [c, x_b, t]':<36}{'LPs':>6}{'ms':>9}"]
    for a, b, axis, t, c, xa, xb, st, lps, sec in rows:
        sq_a = f"[{c:.6g}, {xa:.6g}, {t:.6g}]"
        sq_b = f"[{c:.6g}, {xb:.6g}, {t:.6g}]"
        ms = f"{1e3 * sec:9.2f}" if sec != "" else f"{'':>9}"
        flag = "" if st == "optimal" else f"  ({st})"
        out.append(f"{a:>5}{b:>5} {axis:<5}{t:>12.6g}  {sq_a:<36}{sq_b:<36}{lps!s:>6}{ms}{flag}")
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
    >>> from icr_regrasp.hand import Hand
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

