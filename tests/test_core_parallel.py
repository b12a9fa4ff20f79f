"""The one parallel executor: forked workers that inherit data, pools whose workers die with
their parent."""

import os
import signal
import subprocess
import sys
import time

import pytest

from icr_regrasp.core.parallel import map_forked, process_pool, worker_state

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _scaled(shared, part):
    return [shared * x for x in part]


def _state_keys(_):
    return sorted(worker_state())


def test_map_forked_gives_the_results_of_this_process_in_order():
    parts = [[1, 2], [3], [4, 5, 6]]
    assert map_forked(_scaled, 10, parts) == [[10, 20], [30], [40, 50, 60]]
    assert map_forked(_scaled, 10, [[7]]) == [[70]]
    assert map_forked(_scaled, 10, []) == []
    assert "shared" not in worker_state()           # nothing left behind here


def _remember(value):
    worker_state()["value"] = value


def _recall(_):
    return worker_state()["value"]


def test_a_pools_initializer_builds_the_workers_state_once():
    with process_pool(2, initializer=_remember, initargs=(41,)) as ex:
        assert list(ex.map(_recall, range(4))) == [41] * 4
    assert "value" not in worker_state()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="parent-death signal: Linux")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_pool_workers_die_with_their_parent(sig):
    code = ("import os, time\n"
            "from icr_regrasp.core.parallel import process_pool\n"
            "ex = process_pool(1)\n"
            "print(ex.submit(os.getpid).result(), flush=True)\n"
            "time.sleep(60)\n")
    env = dict(os.environ, PYTHONPATH=ROOT)
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                              env=env, cwd=ROOT)
    worker = int(parent.stdout.readline())
    os.kill(worker, 0)                               # alive while the parent is
    parent.send_signal(sig)
    parent.wait(timeout=10)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        os.kill(worker, signal.SIGKILL)
        pytest.fail(f"worker {worker} outlived its parent ({sig!r})")

