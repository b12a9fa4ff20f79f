"""Start-up benchmark of the command line: ``python benchmarks/bench_startup.py [--quick]``.

Fresh interpreters, run in turn (so a busy machine slows them alike): the bare
interpreter (``python -c pass``, the reference), ``icr-regrasp --version``,
``icr-regrasp --help``, the import phase of ``icr-regrasp margins`` (the
parser's modules and the command's own, before any work) and the whole
``icr-regrasp margins builtin:star-40 --method voronoi`` command.  Prints the
median wall-clock seconds, the median over the reference, and the third-party
packages that the margins command loads.
"""
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MARGINS = ["margins", "builtin:star-40", "--method", "voronoi", "--no-progress"]
CASES = [
    ("python -c pass (reference)", ["-c", "pass"]),
    ("icr-regrasp --version", ["-m", "icr_regrasp", "--version"]),
    ("icr-regrasp --help", ["-m", "icr_regrasp", "--help"]),
    ("margins: import phase", ["-c", "import icr_regrasp.cli, icr_regrasp.cli._margins"]),
    ("margins star-40 voronoi", ["-m", "icr_regrasp", *MARGINS]),
]
LOADED = ("import sys, io, contextlib, icr_regrasp.cli as c\n"
          "with contextlib.redirect_stdout(io.StringIO()):\n"
          f"    c.main({MARGINS!r})\n"
          "print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))\n")


def _env():
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)
    return dict(os.environ, PYTHONPATH=path)


def main(quick=False, out=print):
    runs = 3 if quick else 9
    env = _env()
    times = {name: [] for name, _ in CASES}
    for _ in range(runs):
        for name, args in CASES:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, *args], env=env, check=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
            times[name].append(time.perf_counter() - t0)
    ref = statistics.median(times[CASES[0][0]])
    out(f"start-up, fresh processes, median of {runs} (PYTHONDONTWRITEBYTECODE="
        f"{os.environ.get('PYTHONDONTWRITEBYTECODE', '')!r})")
    out(f"{'what':<30}{'wall s':>8}{'× ref':>8}")
    for name, _ in CASES:
        med = statistics.median(times[name])
        out(f"{name:<30}{med:8.3f}{med / ref:8.1f}")
    res = subprocess.run([sys.executable, "-c", LOADED], env=env, check=True, capture_output=True,
                         text=True)
    third = sorted(m for m in res.stdout.split() if m in THIRD_PARTY)
    out("third-party packages loaded by margins --method voronoi: " + ", ".join(third))


THIRD_PARTY = {"numpy", "scipy", "networkx", "shapely", "cvxpy", "clarabel", "matplotlib", "PIL",
               "starlette", "uvicorn", "anyio", "dask", "distributed", "tqdm", "highspy", "ecos",
               "scs", "skimage", "contourpy"}

if __name__ == "__main__":
    main(quick="--quick" in sys.argv[1:])
