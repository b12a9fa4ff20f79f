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


def test_import_layers_are_kept():
    res = _run(["lint-imports", "--config", str(ROOT / "pyproject.toml")])
    assert res.returncode == 0, res.stdout + res.stderr
    assert "broken" in res.stdout and "0 broken" in res.stdout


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


def _import_module_calls(path):
    """``import_module(...)`` / ``importlib.import_module(...)`` / ``__import__(...)`` calls in a file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
            if name in ("import_module", "__import__"):
                out.append((path.relative_to(PKG).as_posix(), ast.unparse(node)))
    return out


def test_import_module_only_in_the_cli_dispatcher():
    """Modules are imported by name only where the names are the package's own and fixed: the
    command line's dispatcher (its submodules) and the PEP 562 names of ``icr_regrasp`` and
    of ``icr_regrasp.viz``."""
    calls = sorted(c for f in PKG.rglob("*.py") for c in _import_module_calls(f))
    assert calls == [("__init__.py", "import_module(f'.{mod}', __name__)"),
                     ("cli/__init__.py", "importlib.import_module(f'{__name__}.{module}')"),
                     ("viz/__init__.py", "import_module(f'.{mod}', __name__)")], calls


def _commands():
    import argparse

    from icr_regrasp.cli import _parser

    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {name: p.get_default("command") for name, p in sub.choices.items()}


def test_every_command_is_a_function_of_a_cli_submodule():
    import importlib

    commands = _commands()
    assert {"graph", "margins", "plan", "explore", "sweep"} <= set(commands)
    for name, (module, func) in commands.items():
        assert module.startswith("_") and (PKG / "cli" / f"{module}.py").is_file(), (name, module)
        mod = importlib.import_module(f"icr_regrasp.cli.{module}")
        assert func in mod.__all__ and callable(getattr(mod, func)), (name, module, func)


def _loaded_after(argv):
    """The modules loaded by a fresh interpreter that runs ``icr_regrasp.cli.main(argv)``."""
    code = ("import sys, io, contextlib\n"
            "import icr_regrasp.cli as cli\n"
            "out = io.StringIO()\n"
            "try:\n"
            "    with contextlib.redirect_stdout(out):\n"
            f"        code = cli.main({argv!r})\n"
            "except SystemExit as e:\n"
            "    code = e.code\n"
            "print(code)\n"
            "print(' '.join(sorted(sys.modules)))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    code, mods = res.stdout.splitlines()[-2:]
    return int(code or 0), set(mods.split())


HEAVY = ("cvxpy", "clarabel", "matplotlib", "starlette", "uvicorn", "anyio", "dask", "distributed",
         "tqdm", "scipy", "PIL", "httpx", "asyncio")
NOT_FOR_MARGINS = ("experiments", "testing", "explore.", "viz._base", "viz.figures", "viz.hand",
                   "viz.plans", "viz.storyboard", "viz.sweeps", "planning", "check",
                   "medial.clearance", "sim")


def test_margins_command_loads_only_what_it_uses():
    code, mods = _loaded_after(["margins", "builtin:star-40", "--method", "voronoi", "--no-progress"])
    assert code == 0
    heavy = sorted(m for m in mods if m.split(".")[0] in HEAVY)
    assert not heavy, heavy
    ours = sorted(m for m in mods if m.removeprefix("icr_regrasp.").startswith(NOT_FOR_MARGINS))
    assert not ours, ours
    assert "icr_regrasp.margins.voronoi_search" in mods      # the names above are real modules
    assert "icr_regrasp.cli._margins" in mods and "icr_regrasp.cli._graph" not in mods


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["margins", "--help"], []])
def test_help_and_version_load_no_numpy(argv):
    code, mods = _loaded_after(argv)
    assert code in (0, 2)
    assert "numpy" not in mods
    ours = {m for m in mods if m.startswith("icr_regrasp")}
    assert ours == {"icr_regrasp", "icr_regrasp.cli", "icr_regrasp.core", "icr_regrasp.core.cliargs",
                    "icr_regrasp.core.options",
                    "icr_regrasp.core.errors", "icr_regrasp.explore"}, ours


_GRAPH_CLASSES = ("SwitchingGraph", "HandSwitchingGraph", "GraphBase", "PairView", "PairGraspSet")


def test_no_isinstance_on_graph_classes_outside_the_builder():
    """Code above the graph asks the graph (``sg.hand``, ``sg.switches()`` …); only the one
    builder, :mod:`icr_regrasp.graph.build`, tests a graph's class."""
    hits = []
    for f in sorted(PKG.rglob("*.py")):
        if f.relative_to(PKG).as_posix() == "graph/build.py":
            continue
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Call) and getattr(node.func, "id", None) == "isinstance"
                    and len(node.args) == 2):
                names = {n.id for n in ast.walk(node.args[1]) if isinstance(n, ast.Name)}
                names |= {n.attr for n in ast.walk(node.args[1]) if isinstance(n, ast.Attribute)}
                if names & set(_GRAPH_CLASSES):
                    hits.append(f"{f.relative_to(PKG)}:{node.lineno}")
    assert not hits, hits


def test_no_twin_hand_functions_in_the_public_api():
    """One function per job, with and without a hand: no public ``*_hand_*`` twin of a
    function that exists without the hand."""
    public = set()
    for f in sorted(PKG.rglob("*.py")):
        tree = ast.parse(f.read_text(encoding="utf-8"))
        public |= {n.name for n in tree.body if isinstance(n, ast.FunctionDef)
                   and not n.name.startswith("_")}
    twins = sorted(n for n in public if "hand" in n.split("_")
                   and "_".join(p for p in n.split("_") if p != "hand") in public)
    assert not twins, twins


def test_every_module_has_at_most_600_lines():
    """Modules of one concern stay small enough to read (docs/architecture.rst)."""
    big = {f.relative_to(PKG).as_posix(): n for f in PKG.rglob("*.py")
           if (n := len(f.read_text(encoding="utf-8").splitlines())) > 600}
    assert not big, big


def test_every_benchmark_has_the_quick_mode_the_ci_smoke_runs():
    smoke = (ROOT / "benchmarks" / "smoke.sh").read_text(encoding="utf-8")
    skipped = {"bench_build.py", "bench_targets.py"}          # run by icr-regrasp bench
    assert all(name in smoke for name in skipped)
    missing = [b.name for b in sorted((ROOT / "benchmarks").glob("bench_*.py"))
               if b.name not in skipped and "--quick" not in b.read_text(encoding="utf-8")]
    assert not missing, missing
