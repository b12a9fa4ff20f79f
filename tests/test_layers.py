"""The package's structure is a contract: one-way layers (import-linter) and a clean lint (ruff)."""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import icr_regrasp

ROOT = Path(__file__).resolve().parent.parent
PKG = Path(icr_regrasp.__file__).resolve().parent


def _run(cmd):
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)


@pytest.mark.skipif(shutil.which("lint-imports") is None, reason="import-linter not installed")
def test_import_layers_are_kept():
    res = _run(["lint-imports", "--config", str(ROOT / "pyproject.toml")])
    assert res.returncode == 0, res.stdout + res.stderr
    assert "broken" in res.stdout and "0 broken" in res.stdout


@pytest.mark.skipif(shutil.which("ruff") is None, reason="ruff not installed")
def test_ruff_is_clean():
    res = _run([shutil.which("ruff"), "check", "icr_regrasp", "formulations", "tests", "benchmarks",
                "examples", "docs/conf.py"])
    assert res.returncode == 0, res.stdout + res.stderr


def _function_level_package_imports(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(fn):
                if isinstance(node, ast.ImportFrom) and (node.level > 0 or (
                        node.module or "").startswith("icr_regrasp")):
                    out.append(f"{path.name}:{node.lineno}")
    return out


def test_no_function_level_imports_of_the_package():
    """Heavy third-party modules may be imported lazily; the package's own modules never are
    (a function-level import would hide a cycle the layers contract forbids)."""
    found = [hit for f in sorted(PKG.rglob("*.py")) for hit in _function_level_package_imports(f)]
    assert not found, found


def test_no_module_writes_into_another_objects_dict():
    hits = [f"{f.relative_to(PKG)}" for f in PKG.rglob("*.py")
            if "__dict__[" in f.read_text(encoding="utf-8")
            or "__dict__.setdefault" in f.read_text(encoding="utf-8")]
    assert not hits, hits


def test_declared_cache(tmp_path):
    sg = icr_regrasp.switching_graph("builtin:star-40", 15)
    s, g = icr_regrasp.example_query(sg)
    icr_regrasp.plan_regrasp(sg, s, g, objective="robust")
    used = {k for k in sg.CACHE_KEYS if sg.cache(k)}
    assert {"routes", "margins", "boundaries"} <= used
    sg.clear_cache()
    assert not any(sg.cache(k) for k in sg.CACHE_KEYS)
    with pytest.raises(icr_regrasp.InternalError, match="undeclared cache key 'x'"):
        sg.cache("x")


def test_import_is_cheap():
    """``import icr_regrasp`` loads no submodule until a name is used (PEP 562)."""
    code = "import sys, icr_regrasp; print(sorted(m for m in sys.modules if m.startswith('icr_regrasp')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.stdout.strip() == "['icr_regrasp']", out.stdout + out.stderr
