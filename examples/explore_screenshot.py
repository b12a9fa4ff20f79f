"""The README's pictures of ``icr-regrasp explore``, made with the browser tests' own code.

Starts the explore server in a thread on a free port, opens the page in the
system's Chromium (Playwright), asks for a plan of the example query on the
built-in star and shows its first switch (three fingers in contact), then
writes a screenshot of the page:

* ``explore.png``: three free fingers, a robust plan;
* ``explore_hand.png``: the planar hand of the hands guide (``docs/hand.md``):
  each finger's reachable arcs, the bases and the links in their
  inverse-kinematics pose, the grasp space of the holding pair with what the
  hand removes hatched, and a fewest-switch plan with named fingers.

    python examples/explore_screenshot.py [OUT_DIR] [--only explore|explore_hand]
"""

import argparse
import sys
from pathlib import Path

from icr_regrasp.explore import shots
from icr_regrasp.explore.api import Explorer
from icr_regrasp.explore.server import ServerThread, create_app

HAND = {        # the planar hand of docs/hand.md, made for builtin:star-128
    "format": "icr-regrasp-hand/1",
    "kind": "planar",
    "angle_unit": "degrees",
    "pose": [0.0, 0.0, 0.0],
    "bases": [[0.0, -160.0], [150.0, 90.0], [-150.0, 90.0]],
    "links": [[110.0, 90.0], [110.0, 90.0], [100.0, 80.0, 40.0]],
    "joint_limits": [[[0.0, 180.0], [-150.0, 150.0]], None, None],
    "link_collision": True,
    "forbidden": [[730.0, 10.0]],
    "min_separation": 5.0,
}

PICTURES = {"explore": (None, "robust"), "explore_hand": (HAND, "fewest")}


def picture(pw, out_dir, name):
    hand, objective = PICTURES[name]
    ex = Explorer("builtin:star-128", 20.0, hand=hand, hand_name="hand.json")
    with ServerThread(create_app(ex)) as srv:
        browser = shots.launch(pw)
        try:
            page = shots.open_page(browser, srv.url)
            shots.show_plan(page, objective=objective, step=2)
            page.mouse.move(1, 1)
            return shots.save_views(page, out_dir, prefix=name, panels=False)
        finally:
            browser.close()


def main(out_dir, only=None):
    missing = shots.browser_missing()
    if missing:
        print(f"{missing}: nothing to do")
        return 0
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        for name in ([only] if only else PICTURES):
            for path in picture(pw, out_dir, name):
                print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    default = Path(__file__).resolve().parent.parent / "docs" / "img"
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", nargs="?", type=Path, default=default)
    ap.add_argument("--only", choices=sorted(PICTURES), help="write only this picture")
    args = ap.parse_args()
    sys.exit(main(args.out_dir, args.only))
