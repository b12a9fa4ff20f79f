"""Every script in examples/ runs (a smoke test, each in a fresh temporary folder)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def _run(script, cwd, *args):
    env = dict(os.environ, MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    return subprocess.run([sys.executable, str(script), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_the_four_examples_are_there():
    names = {p.stem for p in EXAMPLES}
    assert {"quick_start", "optimal_regrasp", "solver_comparison", "sweep"} <= names


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs(script, tmp_path):
    res = _run(script, tmp_path, "out")
    assert res.returncode == 0, f"{script.name} failed:\n{res.stdout}\n{res.stderr}"
    assert res.stdout.strip(), f"{script.name} printed nothing"
    written = [p for p in (tmp_path / "out").rglob("*")] if (tmp_path / "out").exists() else []
    if "nothing to do" not in res.stdout:
        assert written, f"{script.name} wrote nothing into its output folder"
        for line in res.stdout.splitlines():
            if line.startswith("wrote "):
                path = Path(line[len("wrote "):].split(" (")[0])
                path = path if path.is_absolute() else tmp_path / path
                assert path.exists() and path.stat().st_size > 0, line


def test_quick_start_writes_its_pictures(tmp_path):
    res = _run(ROOT / "examples" / "quick_start.py", tmp_path)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "star-128-grasp-space.png").stat().st_size > 1000
    assert "star-128" in res.stdout and "#node" in res.stdout


def test_optimal_regrasp_prints_for_people(tmp_path):
    """Issue 25, item 15: rounded numbers and the plan's text, not reprs and Python lists."""
    res = _run(ROOT / "examples" / "optimal_regrasp.py", tmp_path, "out")
    assert res.returncode == 0, res.stderr
    line = next(x for x in res.stdout.splitlines() if x.startswith("robust plan:"))
    assert re.fullmatch(r"robust plan: \d+ steps, \d+ switches, robustness [0-9.e-]{1,9}", line), line
    assert "[" not in res.stdout and re.search(r"align fingers [123] and [123] \(", res.stdout)
