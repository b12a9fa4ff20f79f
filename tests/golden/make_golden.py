"""(Re)generate the golden data in ``tests/golden/`` from the code.

    python tests/golden/make_golden.py                 # golden.json from the stored hands
    python tests/golden/make_golden.py --rewrite-hands # also remake the three hand files

Run from the repository root with the package under test importable (the local
checkout).  The cases and how each output is normalised are in ``golden_cases.py``,
shared with ``tests/test_golden.py``.

The hand files are *inputs*: they are written only when missing or with
``--rewrite-hands``, from the pre-refactor helpers (``tests/conftest.arc_hand`` and
``icr_regrasp.bench.planar_hand``), so that regenerating ``golden.json`` later reads the
same hands.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
# the checkout's own package first (a script's sys.path[0] is its folder, not the cwd), then
# the shared cases
sys.path[:0] = [str(HERE.parents[1]), str(HERE)]

import golden_cases as gc  # noqa: E402

import icr_regrasp as ir  # noqa: E402

#: the arc hand: tests/conftest.arc_hand(L of star-128, seed, d_frac) (the "arcs-d" hand of
#: tests/test_margins_hand.py), stored unbound so that it reads for other shapes too
ARC_SEED, ARC_D_FRAC = 2, 0.03


def write_hands():
    sys.path.insert(0, str(HERE.parent))          # tests/: conftest's arc_hand
    from conftest import arc_hand

    from icr_regrasp.bench import planar_hand

    P = ir.load_shape(f"builtin:{gc.PLANAR_SHAPE}")
    hands = {"free": ir.Hand.free(),
             "arcs": arc_hand(ir.load_shape("builtin:star-128").perimeter, ARC_SEED, ARC_D_FRAC),
             "planar": planar_hand(P)}
    for name, h in hands.items():
        path = gc.HAND_FILES[name]
        h.to_json(path)
        back = ir.Hand.from_file(path, P if name == "planar" else None)
        if back != h:
            raise SystemExit(f"{path}: the hand does not read back as written")
        if name == "planar":
            for f in (1, 2, 3):
                if back.reach_of(f).tolist() != h.reach_of(f).tolist():
                    raise SystemExit(f"{path}: finger {f}'s reach differs when read back")
        print(f"wrote {path.relative_to(gc.ROOT)}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rewrite-hands", action="store_true",
                   help="remake the hand files from the code (they are inputs: only before a refactor)")
    p.add_argument("--only", metavar="PREFIX", help="recompute only the cases starting with PREFIX "
                                                     "(the others are kept from golden.json)")
    args = p.parse_args(argv)
    print(f"icr_regrasp from {ir.__file__}")
    if args.rewrite_hands or not all(path.exists() for path in gc.HAND_FILES.values()):
        write_hands()
    old = gc.load_golden()["cases"] if args.only and gc.GOLDEN.exists() else {}
    cases, times = {}, {}
    t_all = time.perf_counter()
    for name in gc.CASES:
        if args.only and not name.startswith(args.only) and name in old:
            cases[name] = old[name]
            continue
        t = time.perf_counter()
        cases[name] = gc.normalised(gc.compute(name))
        group = name.split("/")[0]
        times[group] = times.get(group, 0.0) + time.perf_counter() - t
    data = {"about": "golden outputs of icr_regrasp before the refactor; see golden_cases.py "
                     "for the cases and the normalisation; regenerate with make_golden.py",
            "version": ir.__version__, "stripped_timing_keys": [*gc.TIMING_KEYS, "time_*"],
            "cases": cases}
    gc.GOLDEN.write_text(json.dumps(data, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    for group, t in times.items():
        print(f"{group:<12}{t:8.2f} s")
    print(f"{len(cases)} cases in {time.perf_counter() - t_all:.1f} s; "
          f"wrote {gc.GOLDEN.relative_to(gc.ROOT)}")


if __name__ == "__main__":
    main()
