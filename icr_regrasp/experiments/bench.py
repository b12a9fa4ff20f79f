"""Speed figures for the graph build (``icr-regrasp bench``).

Prints medians, ratios against a plain per-pair reference implementation run
in the same process, the peak memory of a large build, and the growth
exponent of the build time over n.  Benchmarks print; they never assert.
The fixtures the benchmarks share with the tests (the 300-vertex outline,
the reference hand) are in :mod:`icr_regrasp.testing`.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc

import numpy as np

from ..core.errors import InvalidInputError, TooLargeError
from ..geometry.polygon import Polygon
from ..geometry.shapes import blob
from ..graph.build import switching_graph
from ..grasp.pieces import MAX_EDGES, check_work, grasp_set
from ..io.shapefiles import load_shape
from ..margins import switch_margins
from ..planning import example_query, plan_regrasp
from ..sim.config import SimConfig
from ..sim.run import simulate_plan
from ..testing import outline_300

__all__ = ["run_bench", "run_targets", "reference_pieces", "median_time", "end_to_end",
           "sim_speed"]


def median_time(fn, repeat: int) -> float:
    """Median wall-clock seconds of ``fn()`` over ``repeat`` runs (after one warm-up)."""
    fn()
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def reference_pieces(polygon, half_angle_deg):
    """Force-closure pieces by a plain loop over every edge pair (the yardstick).

    Scalar Python: for each ordered pair (i, j) and each kind, build the four
    half-planes and clip the cell rectangle with them one at a time.  Returns
    the number of non-empty pieces and their total area.
    """
    a = math.radians(half_angle_deg)
    ca, sa = math.cos(a), math.sin(a)
    V = polygon.vertices.tolist()
    T = polygon.tangents.tolist()
    N = polygon.normals.tolist()
    lens = polygon.edge_lengths.tolist()
    n = polygon.n
    eps = polygon.tolerance.length(polygon.perimeter)  # same "thinner than eps is empty" rule
    count, area = 0, 0.0
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            dv = (V[j][0] - V[i][0], V[j][1] - V[i][1])
            cs = [(sa * N[i][0] + ca * T[i][0], sa * N[i][1] + ca * T[i][1]),
                  (sa * N[i][0] - ca * T[i][0], sa * N[i][1] - ca * T[i][1]),
                  (sa * N[j][0] + ca * T[j][0], sa * N[j][1] + ca * T[j][1]),
                  (sa * N[j][0] - ca * T[j][0], sa * N[j][1] - ca * T[j][1])]
            for kind_sign in (1.0, -1.0):
                poly = [(0.0, 0.0), (lens[i], 0.0), (lens[i], lens[j]), (0.0, lens[j])]
                for m, c in enumerate(cs):
                    sg = kind_sign * (1.0 if m < 2 else -1.0)
                    k0 = sg * (dv[0] * c[0] + dv[1] * c[1])
                    a_s = -sg * (T[i][0] * c[0] + T[i][1] * c[1])
                    a_r = sg * (T[j][0] * c[0] + T[j][1] * c[1])
                    poly = _clip_one(poly, a_s, a_r, k0)
                    if len(poly) < 3:
                        break
                if len(poly) >= 3:
                    ar = 0.5 * sum(poly[k][0] * poly[k - 1][1] - poly[k - 1][0] * poly[k][1]
                                   for k in range(len(poly)))
                    per = sum(math.dist(poly[k], poly[k - 1]) for k in range(len(poly)))
                    if 2 * abs(ar) > eps * per:
                        count += 1
                        area += abs(ar)
    return count, area


def _clip_one(poly, a_s, a_r, k0):
    out = []
    m = len(poly)
    for k in range(m):
        p, q = poly[k], poly[(k + 1) % m]
        fp = a_s * p[0] + a_r * p[1] + k0
        fq = a_s * q[0] + a_r * q[1] + k0
        if fp >= 0:
            out.append(p)
        if (fp > 0 > fq) or (fp < 0 < fq):
            t = fp / (fp - fq)
            out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
    return out


def run_bench(*, quick=False, sizes=None, repeat=None, max_work=None, out=print, targets=True):
    """Run the build benchmark and print the figures (then :func:`run_targets`).

    ``sizes`` (the n of the growth figure, each in 3 … ``MAX_EDGES``) and
    ``repeat`` (>= 1) are checked before anything runs; with ``max_work``,
    a size whose build would examine more candidate edge pairs (see
    :func:`~icr_regrasp.grasp.construction.estimate_work`) is refused before the build.

    Raises
    ------
    InvalidInputError
        For a size or repeat count out of range.
    TooLargeError
        For a size beyond ``MAX_EDGES`` or ``max_work``.
    """
    if repeat is not None and (isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1):
        raise InvalidInputError(f"repeat must be an integer >= 1, got {repeat!r}")
    if sizes is not None:
        sizes = list(sizes)
        for n in sizes:
            if isinstance(n, bool) or not isinstance(n, int) or n < 3:
                raise InvalidInputError(f"a bench size is an integer >= 3, got {n!r}")
            if n > MAX_EDGES:
                raise TooLargeError(f"bench size {n} is larger than {MAX_EDGES} edges")
        if not sizes:
            raise InvalidInputError("give at least one bench size")
        for n in sizes:   # before any timing: a refused size fails fast
            check_work(_family_blob(n), 20.0, max_work)
    repeat = repeat or (3 if quick else 15)
    out("icr-regrasp bench — medians on this machine (no assertions)")
    out("")
    # 1. the paper's tables shapes, whole build
    out(f"{'shape':<12}{'n':>6}{'alpha':>7}{'#pieces':>9}{'build ms':>10}")
    names = ["star-128", "blob-300"] if quick else ["star-128", "gear-200", "blob-256", "blob-300"]
    for name in names:
        P = load_shape(f"builtin:{name}")
        for alpha in (10.0, 15.0, 20.0):
            t = median_time(lambda P=P, alpha=alpha: switching_graph(P, alpha), repeat)
            npieces = switching_graph(P, alpha).grasps.num_pieces
            out(f"{name:<12}{P.n:>6}{alpha:>7g}{npieces:>9}{1e3 * t:>10.2f}")
    out("")
    # 2. ratio to the per-pair reference, same shape, same process

    ref_name = "star-128" if quick else "blob-300"
    P = load_shape(f"builtin:{ref_name}")
    t_ref = median_time(lambda: reference_pieces(P, 20.0), 1 if quick else 3)
    t_vec = median_time(lambda: grasp_set(P, 20.0), repeat)
    t_all = median_time(lambda: switching_graph(P, 20.0), repeat)
    cnt, _area = reference_pieces(P, 20.0)
    out(f"reference (per-pair loop, pieces only) on {ref_name} at 20°: {1e3 * t_ref:.1f} ms, "
        f"{cnt} pieces (vectorised: {grasp_set(P, 20.0).num_pieces})")
    out(f"vectorised pieces {1e3 * t_vec:.2f} ms  -> {t_ref / t_vec:.0f}x faster; "
        f"whole build (pieces+nodes+edges) {1e3 * t_all:.2f} ms -> {t_ref / t_all:.0f}x")
    out("")
    # 3. growth with n and the memory of a large build
    sizes = sizes or ([128, 256, 512] if quick else [128, 256, 512, 1024, 2048])
    ts = []
    out(f"{'n':>6}{'#pieces':>10}{'build s':>10}")
    for n in sizes:
        P = load_shape(f"builtin:blob-{n}") if n not in (256, 300) else _family_blob(n)
        t = median_time(lambda P=P: switching_graph(P, 20.0, max_edges=None), 1 if n >= 1024 else 3)
        ts.append(t)
        out(f"{n:>6}{switching_graph(P, 20.0, max_edges=None).grasps.num_pieces:>10}{t:>10.3f}")
    if len(sizes) >= 2:
        k = np.polyfit(np.log(sizes), np.log(ts), 1)[0]
        out(f"fitted exponent of build time over n = {sizes[0]}…{sizes[-1]}: {k:.2f} "
            "(pieces grow like n² on smooth outlines)")
    big = 512 if quick else 2000
    P = _family_blob(big)
    tracemalloc.start()
    switching_graph(P, 20.0, max_edges=None)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    out(f"peak traced memory of the n={big} build at 20°: {peak / 2**20:.0f} MiB")
    if targets:
        out("")
        run_targets(quick=quick, repeat=None if repeat is None else max(1, min(repeat, 5)),
                    out=out)


def end_to_end(argv, repeat):
    """Median wall-clock seconds, median CPU seconds and the largest peak RSS (MiB) of
    ``icr-regrasp ARGV``.

    Each run is a fresh interpreter (``python -m icr_regrasp``), so the imports,
    the graph build and everything the command does are counted.  The CPU time
    (user + system, of the process and its children) is the steadier figure on
    a machine shared with other jobs.  The peak RSS is the process's own high-water
    mark (``VmHWM``, read while it runs; where there is no ``/proc``, ``ru_maxrss``,
    which also counts what this process held when it started the child).
    """
    ts, cpu, rss = [], [], 0.0
    for _ in range(repeat):
        t = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", "icr_regrasp", *argv],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        hwm, status = _watch(proc.pid)
        ts.append(time.perf_counter() - t)
        _pid, status, usage = status
        cpu.append(usage.ru_utime + usage.ru_stime)
        err = proc.stderr.read().decode(errors="replace")
        proc.stderr.close()
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            raise RuntimeError(f"icr-regrasp {' '.join(argv)} failed: {err.strip()}")
        rss = max(rss, (hwm if hwm else usage.ru_maxrss) / 1024)
    return statistics.median(ts), statistics.median(cpu), rss


def _watch(pid):
    """Wait for ``pid``: its last ``VmHWM`` (KiB, 0 if unknown) and ``os.wait4``'s answer.

    The high-water mark is read every few milliseconds while the process lives (it
    only grows, so a late read holds the peak); the child's stderr is a pipe it
    may fill, so the reads never block on it.
    """
    path = f"/proc/{pid}/status"
    hwm = 0
    while True:
        got = os.wait4(pid, os.WNOHANG)
        if got[0] == pid:
            return hwm, got
        try:
            with open(path, encoding="ascii") as fh:
                for line in fh:
                    if line.startswith("VmHWM:"):
                        hwm = max(hwm, int(line.split()[1]))
                        break
        except (OSError, ValueError):
            pass
        time.sleep(0.004)


def run_targets(*, quick=False, repeat=None, out=print):
    """The speed figures of the margins, robust queries and the build, one row each.

    Margins and the robust query are timed end to end (a fresh ``icr-regrasp``
    process per run, median of ``repeat`` runs, peak RSS of the process); the
    builds in this process (median, peak traced memory).  LPs per edge are the
    median over the edge-axes of an in-process run.
    """
    repeat = repeat or (1 if quick else 5)
    angle = 15.0
    with tempfile.TemporaryDirectory() as tmp:
        shapes = ["builtin:star-40"] if quick else \
            ["builtin:star-128", "builtin:gear-200", "builtin:blob-256", "builtin:blob-300"]
        if not quick:
            path = os.path.join(tmp, "outline-300.json")
            with open(path, "w", encoding="utf-8") as fh:
                json.dump(outline_300().vertices.tolist(), fh)
            shapes.append(path)
        out(f"{'what':<68}{'shape':<14}{'edges':>6}{'median s':>10}{'CPU s':>8}{'LPs/edge':>9}"
            f"{'peak MiB':>10}")
        for method in ("lp", "voronoi"):
            for spec in shapes:
                sg = switching_graph(load_shape(spec), angle)
                name = "outline-300" if spec.endswith(".json") else sg.polygon.name
                lps = "-"
                if method == "lp":
                    res = switch_margins(sg, method="lp")
                    lps = f"{np.median([r.stats['num_lps'] for r in res.values()]):.0f}" \
                        if res else "0"
                # the default (--jobs auto: every core for the Voronoi diagrams), and one process
                for jobs in (("auto", "1") if method == "voronoi" else ("auto",)):
                    t, c, rss = end_to_end(["margins", spec, "--half-angle", f"{angle:g}",
                                            "--method", method, "--no-progress", "--jobs", jobs],
                                           repeat)
                    what = f"margins --method {method} at {angle:g}°" + \
                        (", --jobs 1" if jobs == "1" else "") + ", end to end"
                    out(f"{what:<68}{name:<14}{sg.num_edges:>6}{t:>10.2f}{c:>8.2f}{lps:>9}"
                        f"{rss:>10.0f}")
        # the first robust query on a fresh graph, end to end
        spec, deg = ("builtin:star-40", 20.0) if quick else ("builtin:gear-200", 20.0)
        sg = switching_graph(spec, deg)
        s, g = example_query(sg, min_switches=2)
        for method in ("lp", "voronoi"):
            t, c, rss = end_to_end(["plan", spec, "--half-angle", f"{deg:g}", "--start",
                                 f"{s[0]!r},{s[1]!r}", "--goal", f"{g[0]!r},{g[1]!r}",
                                 "--objective", "robust", "--method", method, "--no-progress"],
                                repeat)
            out(f"{'plan --objective robust --method ' + method + ', first query (end to end)':<68}"
                f"{sg.polygon.name:<14}{sg.num_edges:>6}{t:>10.2f}{c:>8.2f}{'-':>9}{rss:>10.0f}")
    # the builds, in this process
    P = load_shape("builtin:blob-300")
    t = median_time(lambda: switching_graph(P, 20.0), 5 if quick else 31)
    out(f"{'switching-graph build at 20° (median)':<68}{'blob-300':<14}"
        f"{switching_graph(P, 20.0).num_edges:>6}{t:>10.4f}{'-':>8}{'-':>9}{'-':>10}")
    n = 512 if quick else 2048
    P = _family_blob(n)
    t = median_time(lambda: switching_graph(P, 20.0, max_edges=None), 1 if quick else 5)
    tracemalloc.start()
    sg = switching_graph(P, 20.0, max_edges=None)
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    out(f"{f'n = {n} build at 20° (median; traced peak)':<68}{f'blob-{n}':<14}"
        f"{sg.num_edges:>6}{t:>10.3f}{'-':>8}{'-':>9}{peak:>10.0f}")
    # the simulation of a plan (MuJoCo, this process, one core)
    for disturb, (rtf, wall, steps) in sim_speed(repeat=1 if quick else 3).items():
        what = (f"simulate a {steps}-step plan, palm, probes {'on' if disturb else 'off'}: "
                f"{rtf:.1f}x real time")
        out(f"{what:<68}{'star-40':<14}{'-':>6}{wall:>10.2f}{'-':>8}{'-':>9}{'-':>10}")


def sim_speed(*, repeat=3, spec="builtin:star-40", half_angle=20.0) -> dict:
    """Real-time factor of simulating the fewest plan of :func:`example_query` (MuJoCo).

    On ``builtin:star-40`` at 20° that plan has 11 steps (5 switches, 6
    aligns).  The figure is simulated seconds per elapsed second of the
    stepping loop (the model build is left out; the disturbance probes' own
    simulated time is not counted as simulated), the median of ``repeat``
    runs, with the probes off and on.  A figure, not an assertion (the
    issue's target is 10x without the probes).

    Returns
    -------
    dict
        ``{disturb: (real-time factor, median wall seconds, plan steps)}``.
    """
    sg = switching_graph(spec, half_angle)
    plan = plan_regrasp(sg, *example_query(sg))
    out = {}
    for disturb in (False, True):
        cfg = SimConfig(disturb=disturb)
        runs = [simulate_plan(sg.polygon, plan, config=cfg) for _ in range(max(int(repeat), 1))]
        out[disturb] = (statistics.median(r.real_time_factor for r in runs),
                        statistics.median(r.wall_time for r in runs), len(plan.steps))
    return out


def _family_blob(n):

    return Polygon(blob(n), name=f"blob-{n}")
