"""The README's picture of ``icr-regrasp explore``, made with the browser tests' own code.

Starts the explore server in a thread on a free port, opens the page in the
system's Chromium (Playwright), asks for a robust plan of the example query on
the built-in star and shows its first switch (three fingers in contact), then
writes a screenshot of the page and of each view.

    python examples/explore_screenshot.py [OUT_DIR]     # default: docs/img
"""

import sys
from pathlib import Path

from icr_regrasp.explore import shots
from icr_regrasp.explore.api import Explorer
from icr_regrasp.explore.server import ServerThread, create_app


def main(out_dir):
    missing = shots.browser_missing()
    if missing:
        print(f"{missing}: nothing to do")
        return 0
    from playwright.sync_api import sync_playwright

    with ServerThread(create_app(Explorer("builtin:star-128", 20.0))) as srv, \
            sync_playwright() as pw:
        browser = shots.launch(pw)
        try:
            page = shots.open_page(browser, srv.url)
            shots.show_plan(page, objective="robust", step=2)
            page.mouse.move(1, 1)
            for path in shots.save_views(page, out_dir, panels=False):
                print(f"wrote {path}")
        finally:
            browser.close()
    return 0


if __name__ == "__main__":
    default = Path(__file__).resolve().parent.parent / "docs" / "img"
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else default))
