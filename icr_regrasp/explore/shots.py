"""Drive the explore page in a real browser (Playwright + the system's Chromium).

Used by the browser tests, by ``examples/explore_screenshot.py`` (the README's
picture) and by ``benchmarks/bench_explore.py`` (first paint).  Playwright is
imported only when a browser is launched.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
from pathlib import Path

__all__ = [
    "BROWSER_ARGS",
    "PANELS",
    "browser_missing",
    "chromium_path",
    "launch",
    "open_page",
    "save_views",
    "show_plan",
    "to_screen",
    "wait_for_poses",
]

BROWSER_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--no-first-run"]
PANELS = {"object": "#panel-object", "grasp-space": "#panel-space",
          "switching-graph": "#panel-graph", "plan": "#panel-plan"}


def chromium_path():
    """The Chromium to drive: ``$ICR_CHROMIUM``, ``/usr/bin/chromium`` or ``chromium`` on PATH."""
    for p in (os.environ.get("ICR_CHROMIUM"), "/usr/bin/chromium", shutil.which("chromium"),
              shutil.which("chromium-browser")):
        if p and os.path.exists(p):
            return p
    return None


def browser_missing():
    """Why the page cannot be driven here (a sentence), or ``None`` when it can."""
    if importlib.util.find_spec("playwright") is None:
        return "the playwright Python package is not installed (pip install 'icr_regrasp[test]')"
    if chromium_path() is None:
        return "no Chromium found (/usr/bin/chromium; apt-get install chromium, or set ICR_CHROMIUM)"
    return None


def launch(pw):
    """A headless Chromium from a started ``sync_playwright()``."""
    return pw.chromium.launch(executable_path=chromium_path(), args=BROWSER_ARGS)


def open_page(browser, url, *, width=1400, height=1000, timeout=20000):
    """A new page on ``url``, waited for until the first graph is drawn."""
    page = browser.new_page(viewport={"width": width, "height": height})
    page.goto(url)
    page.wait_for_selector("body[data-ready='1']", timeout=timeout)
    return page


def to_screen(page, svg_id, x, y):
    """Page coordinates of the point ``(x, y)`` of an SVG view's own coordinates."""
    return page.evaluate(
        """([id, x, y]) => { const s = document.getElementById(id);
            const p = s.createSVGPoint(); p.x = x; p.y = y;
            const q = p.matrixTransform(s.getScreenCTM()); return [q.x, q.y]; }""",
        [svg_id, x, y])


def show_plan(page, *, objective="robust", step=2, timeout=60000):
    """Ask for the example query's plan and show step ``step`` of it."""
    page.click("#example")
    page.wait_for_function("() => window.explore.start && window.explore.grasp "
                           "&& window.explore.grasp.answer", timeout=timeout)
    page.check(f"input[name=objective][value={objective}]")
    page.click("#plan")
    page.wait_for_selector("#verdict.ok, #verdict.bad", timeout=timeout)
    wait_for_poses(page, timeout=timeout)
    for _ in range(step):
        page.click("#forward")


def wait_for_poses(page, *, timeout=60000):
    """Wait until a planar hand's links along the shown plan have arrived (no-op otherwise)."""
    page.wait_for_function("() => { const e = window.explore; return !e.plan || !e.hand || "
                           "e.hand.kind !== 'planar' || (e.plan.hand && e.plan.hand.poses); }",
                           timeout=timeout)


def save_views(page, folder, prefix="explore", *, panels=True):
    """Screenshots of the whole page and (``panels``) of each view; returns the paths written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = [folder / f"{prefix}.png"]
    page.screenshot(path=str(out[0]), full_page=True)
    for name, sel in (PANELS.items() if panels else ()):
        p = folder / f"{prefix}-{name}.png"
        page.locator(sel).screenshot(path=str(p))
        out.append(p)
    return out
