"""The Sphinx docs build with warnings as errors (as in CI) and hold the API reference."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("sphinx")
pytest.importorskip("numpydoc")
pytest.importorskip("myst_parser")
pytest.importorskip("matplotlib")

DOCS = Path(__file__).resolve().parent.parent / "docs"


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("html")
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
           "-d", str(out / ".doctrees"), str(DOCS), str(out)]
    res = subprocess.run(cmd, capture_output=True, text=True,
                         env={**os.environ, "MPLBACKEND": "Agg"})
    assert res.returncode == 0, f"sphinx failed:\n{res.stdout}\n{res.stderr}"
    return out


def test_docs_build_without_warnings(built):
    for page in ("index", "install", "quickstart", "concepts", "cli", "python", "formats",
                 "pictures", "design", "solvers", "performance", "api"):
        assert (built / f"{page}.html").exists(), page


def test_api_reference_documents_every_module(built):
    import pkgutil

    import icr_regrasp

    html = (built / "api.html").read_text(encoding="utf-8")
    for m in pkgutil.iter_modules(icr_regrasp.__path__):
        if not m.name.startswith("_"):
            assert f'id="module-icr_regrasp.{m.name}"' in html, m.name
    assert 'id="icr_regrasp.viz.storyboard.plot_storyboard"' in html
    assert 'id="icr_regrasp.graph.build.switching_graph"' in html


def test_pictures_are_drawn_and_cli_help_is_included(built):
    images = list((built / "_images").glob("*.png"))
    assert len(images) >= 5
    cli = (built / "cli.html").read_text(encoding="utf-8")
    assert "icr-regrasp animate" in cli and "--plot" in cli
    perf = (built / "performance.html").read_text(encoding="utf-8")
    assert "star-128" in perf and "#node" in perf


def test_the_architecture_page_lists_every_module():
    import pathlib

    import icr_regrasp

    pkg = pathlib.Path(icr_regrasp.__file__).parent
    text = (pathlib.Path(__file__).parent.parent / "docs" / "architecture.rst").read_text(
        encoding="utf-8")
    missing = []
    for f in sorted(pkg.rglob("*.py")):
        rel = f.relative_to(pkg).with_suffix("")
        parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
        if not parts or parts[-1] == "__main__":
            continue
        if f"``{'.'.join(parts)}``" not in text:
            missing.append(".".join(parts))
    assert not missing, missing


def test_math_renders_offline(built):
    """Issue 25, item 17: the pages load MathJax from the built docs, not from the web."""
    pytest.importorskip("sphinx-mathjax-offline")
    html = (built / "concepts.html").read_text(encoding="utf-8")
    assert "_static/mathjax/tex-chtml.js" in html and "cdn.jsdelivr" not in html
    assert (built / "_static" / "mathjax" / "tex-chtml.js").stat().st_size > 100_000
