"""Golden regression tests: today's outputs, frozen, must come out again bit for bit.

The cases, the inputs (the hand files in ``tests/golden/``) and the normalisation are in
``tests/golden/golden_cases.py``, shared with ``tests/golden/make_golden.py``, which wrote
``tests/golden/golden.json``.  Only public interfaces are used: ``import icr_regrasp as
ir`` names, ``python -m icr_regrasp`` and the explorer's HTTP routes.  A failure names the
case and shows the stored and the new summary; after an intended change, regenerate with
``python tests/golden/make_golden.py`` (``--only PREFIX`` for some cases).
"""

import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "golden"))

import golden_cases as gc  # noqa: E402

import icr_regrasp as ir  # noqa: E402


@pytest.fixture(scope="module")
def golden():
    if not gc.GOLDEN.exists():
        pytest.fail(f"{gc.GOLDEN} is missing: run python tests/golden/make_golden.py")
    return gc.load_golden()["cases"]


def test_the_checkout_itself_is_tested():
    """In this process and in the commands' subprocesses, icr_regrasp is the checkout's."""
    assert Path(ir.__file__).resolve().is_relative_to(gc.ROOT), ir.__file__
    out = subprocess.run([sys.executable, "-c", "import icr_regrasp; print(icr_regrasp.__file__)"],
                         cwd=gc.ROOT, env=gc.cli_env(), capture_output=True, text=True, check=True)
    assert Path(out.stdout.strip()).resolve().is_relative_to(gc.ROOT), out.stdout


def test_the_golden_file_has_every_case(golden):
    missing = [n for n in gc.CASES if n not in golden]
    extra = [n for n in golden if n not in gc.CASES]
    assert not missing and not extra, (f"golden.json and golden_cases.py disagree: missing "
                                       f"{missing}, not a case any more {extra}")


def test_the_hand_files_are_there():
    for name, path in gc.HAND_FILES.items():
        assert path.exists(), f"hand file {name!r} is missing: {path}"


def _diff(old, new):
    if not isinstance(old, dict) or not isinstance(new, dict):
        return "the summary" if old != new else "nothing in the summary"
    keys = [k for k in dict.fromkeys([*old, *new]) if old.get(k) != new.get(k)]
    return ", ".join(keys) if keys else "nothing in the summary (only the hashed text)"


@pytest.mark.parametrize("name", list(gc.CASES))
def test_golden(name, golden):
    if name not in golden:
        pytest.fail(f"golden case {name!r} is not in golden.json: run make_golden.py")
    try:
        now = gc.normalised(gc.compute(name))
    except Exception as err:  # noqa: BLE001 - name the case, whatever went wrong
        pytest.fail(f"golden case {name!r}: computing it failed: {type(err).__name__}: {err}")
    old = golden[name]
    if now != old:
        pytest.fail(f"golden case {name!r} changed (differs in: {_diff(old['summary'], now['summary'])})\n"
                    f"  sha256 stored {old['sha256']}\n"
                    f"         now    {now['sha256']}\n"
                    f"  summary stored {old['summary']}\n"
                    f"          now    {now['summary']}", pytrace=False)
