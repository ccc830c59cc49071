"""
make test's scheduler (tests/xdist_schedule.py) in a pytest run of its own, on two workers.

A module whose tests share a module-scoped fixture runs on one worker, in order; the tests
of a module that shares nothing are spread over both workers; the durations of a run are
kept in pytest's cache for the next run's order.
"""
import json
import os
from pathlib import Path
import subprocess
import sys

SPREAD = """
import os
from pathlib import Path
import time

import pytest


@pytest.mark.parametrize("k", range(6))
def test_spread(k):
    out = Path(os.environ["PROBE_OUT"])
    (out / f"spread-{k}").write_text(os.environ["PYTEST_XDIST_WORKER"])
    # each waits (bounded) until a test of this module has run on the other worker too:
    # on one worker they would all run one after the other, and the first one fails
    end = time.monotonic() + 60
    while len({p.read_text() for p in out.glob("spread-*")}) < 2:
        assert time.monotonic() < end, "the module's tests all ran on one worker"
        time.sleep(0.05)
"""
SHARED = """
import os
from pathlib import Path

import pytest

ORDER = []


@pytest.fixture(scope="module")
def graph():
    return object()


@pytest.mark.parametrize("k", range(6))
def test_shared(graph, k):
    ORDER.append(k)
    assert ORDER == list(range(k + 1))   # in order, all in this process
    Path(os.environ["PROBE_OUT"], f"shared-{k}").write_text(os.environ["PYTEST_XDIST_WORKER"])
"""


def test_shared_modules_stay_on_one_worker_and_the_others_are_spread(harness):
    tmp_path = harness   # with the conftest and what it imports
    (tmp_path / "test_spread.py").write_text(SPREAD)
    (tmp_path / "test_shared.py").write_text(SHARED)
    out = tmp_path / "seen"
    out.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PBD_TEST_", "ROS_"))}
    env["PROBE_OUT"] = str(out)
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-n", "2", "--dist",
                          "loadscope", "test_spread.py", "test_shared.py"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    seen = {p.name: p.read_text() for p in out.iterdir()}
    assert len(seen) == 12, seen
    assert len({w for n, w in seen.items() if n.startswith("shared-")}) == 1, seen
    assert {w for n, w in seen.items() if n.startswith("spread-")} == {"gw0", "gw1"}, seen
    cached = tmp_path / ".pytest_cache" / "v" / "pbd" / "durations"
    durations = json.loads(cached.read_text())
    assert len(durations) == 12 and all(s >= 0 for s in durations.values()), durations


def test_the_committed_durations_time_tests_of_this_tree_and_come_under_the_cache(tmp_path):
    sys.path.insert(0, str(Path(__file__).parent))
    import xdist_schedule

    committed = json.loads(xdist_schedule.TIMED.read_text())
    assert committed and all(isinstance(v, (int, float)) and v >= 0
                             for v in committed.values())
    # the ids are this tree's: each names a test file that exists
    files = {k.split("::", 1)[0] for k in committed}
    root = Path(__file__).resolve().parents[1]
    assert all((root / f).is_file() for f in files), sorted(f for f in files
                                                            if not (root / f).is_file())

    class Cache:
        def get(self, key, default):
            assert key == xdist_schedule.CACHE_KEY
            return {next(iter(committed)): 1234.0}

    known = xdist_schedule.known_durations(Cache())
    assert known[next(iter(committed))] == 1234.0 and len(known) == len(committed)
    assert xdist_schedule.known_durations(None) == committed
