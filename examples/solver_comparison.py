"""Solver comparison: every optimal-switch formulation and LP solver on the same edges.

    python examples/solver_comparison.py [OUT_DIR]

Runs the ``formulations.compare`` workbench (installed with the package) on a
small shape at one half-angle (the full comparison: ``python -m
formulations.compare``) with OUT_DIR (default: the current folder) as its
working folder, so its table is printed and its CSV and plots land there.
"""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main(out_dir="."):
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]), MPLBACKEND="Agg")
    cmd = [sys.executable, "-m", "formulations.compare", "--shapes", "builtin:star-40",
           "--half-angles", "20"]
    print("+", " ".join(cmd[1:]))
    return subprocess.run(cmd, cwd=out, env=env).returncode


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:2]))
