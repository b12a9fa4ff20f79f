"""How much reach does a regrasp need?  Planar hands of growing link length against free fingers.

    python examples/hand_reach.py [OUT_DIR] [--full]

Runs the hand-reach experiment (:func:`icr_regrasp.experiments.sweep.sweep` with ``hands=``):
for every shape, random start-goal queries drawn from its force-closure grasps are planned
for the free hand and for planar hands whose two-link fingers stand around the object,
with each link a fraction of the object's diameter and a few minimum separations between
the fingers.  Prints the table and writes ``hand_reach.csv`` and the plots into OUT_DIR
(default: the current folder).

By default a small run (two shapes, 30 queries, in this process) that takes one to two
minutes on one core (it says so when it starts and shows a progress bar on a terminal);
``--full`` runs the experiment of the documentation (seven shapes, 100 queries, in
parallel), the same as::

    icr-regrasp sweep --shapes builtin:blob-256 builtin:blob-300 builtin:gear-200 \\
        builtin:star-128 builtin:star-64 builtin:gear-64 builtin:rectangle --half-angles 15 \\
        --hands links=0.3,0.4,0.5,0.6,0.8,1 sep=0,0.05,0.1 --queries 100 --workers 2 \\
        --out hand_reach.csv --plots OUT_DIR
"""

import sys
from pathlib import Path

from icr_regrasp.experiments.sweep import sweep
from icr_regrasp.viz.report import format_tables
from icr_regrasp.viz.sweeps import write_reach_plots

FULL = dict(shapes=["builtin:blob-256", "builtin:blob-300", "builtin:gear-200",
                    "builtin:star-128", "builtin:star-64", "builtin:gear-64", "builtin:rectangle"],
            hands="links=0.3,0.4,0.5,0.6,0.8,1 sep=0,0.05,0.1", queries=100, workers=2)
QUICK = dict(shapes=["builtin:star-40", "builtin:blob-256"], hands="links=0.4,0.6,0.8 sep=0,0.1",
             queries=30, scheduler="synchronous")


def main(out_dir=".", *flags):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    run = dict(FULL if "--full" in flags else QUICK)
    shapes = run.pop("shapes")
    print(f"hand reach: {len(shapes)} shapes, hands {run['hands']}, {run['queries']} queries each; "
          + ("this takes tens of minutes" if "--full" in flags else "this takes a minute or two"),
          flush=True)
    rows = sweep(shapes, [15], out=out / "hand_reach.csv", progress=True, **run)
    print(format_tables(rows))
    print(f"wrote {out / 'hand_reach.csv'} ({len(rows)} rows)")
    for path in write_reach_plots(rows, out):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    sys.exit(main(*args[:1], *[a for a in sys.argv[1:] if a.startswith("--")]))
