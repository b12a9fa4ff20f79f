"""A small parameter sweep: Table I-III rows over shapes and half-angles, with plots.

    python examples/sweep.py [OUT_DIR]

Runs :func:`icr_regrasp.experiments.sweep.sweep` over three shape sizes of two families at
three half-angles, in this process (``scheduler="synchronous"``; leave it out
to run in parallel on the machine's cores: a Dask local cluster with the
``sweep`` extra, else a process pool), writes ``sweep.csv`` and the sweep plots
into OUT_DIR (default: the current folder) and prints the tables.
"""

import sys
from pathlib import Path

from icr_regrasp.experiments.sweep import sweep
from icr_regrasp.viz.report import format_tables
from icr_regrasp.viz.sweeps import write_plots


def main(out_dir="."):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    shapes = [f"builtin:{family}-{n}" for family in ("star", "blob") for n in (32, 64, 128)]
    rows = sweep(shapes, [10, 15, 20], out=out / "sweep.csv", scheduler="synchronous")
    print(format_tables(rows))
    print(f"wrote {out / 'sweep.csv'} ({len(rows)} rows)")
    for path in write_plots(rows, out):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:2]))
