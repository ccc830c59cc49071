"""
How ``make test`` hands the tests to its pytest-xdist workers, the longest first.

Whole modules where their tests must stay together, single tests where they need not.

``--dist loadscope`` alone sends every module to one worker as one unit of work, so that a
graph started once for a module (a module-scoped fixture) serves all its tests, in order.
A module whose tests each start their own graph (tests/graph/test_chaos_small.py: eight
teaching runs of half a minute each) then runs on one worker while the others idle, and
xdist queues the units by their number of tests, so these long modules of few tests
come last, as the run's tail. The scheduler here changes both:

- **Units.** A module stays one unit when one of its tests uses a fixture wider than a test
  but narrower than the session (module-, package- or class-scoped: a graph, a test node,
  a peer), which its tests share. Every other module is spread: each of its tests is a unit
  of its own, on whichever worker is free (session-scoped fixtures, such as the ROS domain,
  every worker has of its own). The workers find this out when they collect (they know
  the fixtures) and leave it in a file for the controller, which schedules (it collects
  nothing).
- **Order.** The longest units first (LPT scheduling), each unit's length the sum of its
  tests' durations in the previous run (kept in pytest's cache, ``.pytest_cache``), or, for
  a test never timed here (a fresh clone), those of ``tests/durations.json`` (a whole run on
  a quiet machine, committed: without it a fresh clone's main phase took 645 s against
  529 s with the cache), or else an estimate: longer for a test that talks over DDS (the
  ``dds`` mark) than for one that does not.

Nothing here changes what a test does; only where and when it runs. The tests of a spread
module run in any order, some at once on two workers (each with its own ROS domain): they
must not depend on each other, as tests that share no fixture should not. Any other
``--dist`` mode is xdist's own.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
import tempfile

import pytest

PLAN_KEY = "pbd_plan_file"     # workerinput: where the workers leave their plan
CACHE_KEY = "pbd/durations"    # pytest cache: seconds per test id, from the last timed run
TIMED = Path(__file__).with_name("durations.json")   # committed: seconds per test id
# Estimates for a test never timed here (seconds): a DDS test starts processes.
GUESS_DDS_S, GUESS_OTHER_S = 8.0, 0.5
SHARED_SCOPES = {"class", "module", "package"}
_durations: dict[str, float] | None = None   # the controller's timings of this run


def module_of(nodeid: str) -> str:
    return nodeid.split("::", 1)[0]


def shares_a_fixture(item) -> bool:
    """Tell whether ``item`` uses a fixture that lives longer than a test but not the session."""
    defs = getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {})
    return any(chain and chain[-1].scope in SHARED_SCOPES for chain in defs.values())


def plan_of(items) -> dict:
    """Return what the controller needs of the collection: modules that share, DDS tests."""
    return {"shared": sorted({module_of(i.nodeid) for i in items if shares_a_fixture(i)}),
            "dds": sorted(i.nodeid for i in items if i.get_closest_marker("dds"))}


def controller_configure(config) -> None:
    """On the xdist controller: name the file its workers leave their plan in."""
    global _durations
    _durations = {}
    if config.getoption("dist", "no") == "loadscope":
        handle, path = tempfile.mkstemp(prefix="pbd-xdist-plan-", suffix=".json")
        os.close(handle)
        os.unlink(path)
        config.pbd_plan_file = path


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node) -> None:
    """Tell each worker (not the pytest runs its tests start) where to leave the plan."""
    path = getattr(node.config, "pbd_plan_file", None)
    if path:
        node.workerinput[PLAN_KEY] = path


def worker_collected(config, items) -> None:
    """On a worker, after collection (every worker collects the same): leave the plan."""
    path = getattr(config, "workerinput", {}).get(PLAN_KEY)
    if not path:
        return
    part = f"{path}.{os.getpid()}"
    Path(part).write_text(json.dumps(plan_of(items)), encoding="utf-8")
    os.replace(part, path)


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    if config.getoption("dist", "no") != "loadscope" or not hasattr(config, "pbd_plan_file"):
        return None
    from xdist.scheduler import LoadScopeScheduling

    class LongestFirst(LoadScopeScheduling):
        """loadscope with per-test units for modules that share nothing, longest first."""

        _plan = None

        def plan(self) -> dict:
            if self._plan is None:
                try:
                    self._plan = json.loads(Path(config.pbd_plan_file).read_text("utf-8"))
                except (OSError, ValueError):   # no worker left one: every module shares
                    self._plan = {"shared": None, "dds": []}
                shared = self._plan["shared"]
                self._plan["shared"] = None if shared is None else set(shared)
                self._plan["dds"] = set(self._plan["dds"])
            return self._plan

        def _split_scope(self, nodeid: str) -> str:
            shared = self.plan()["shared"]
            if shared is not None and module_of(nodeid) not in shared:
                return nodeid
            return super()._split_scope(nodeid)

        def _assign_work_unit(self, node) -> None:
            if not getattr(self, "_ordered", False):
                self._ordered = True
                self._longest_first()
            super()._assign_work_unit(node)

        def _longest_first(self) -> None:
            known = known_durations(getattr(config, "cache", None))
            dds = self.plan()["dds"]

            def seconds(nodeid: str) -> float:
                if nodeid in known:
                    return known[nodeid]
                return GUESS_DDS_S if nodeid in dds else GUESS_OTHER_S

            for scope in sorted(self.workqueue,
                                key=lambda s: -sum(map(seconds, self.workqueue[s]))):
                self.workqueue.move_to_end(scope)

    return LongestFirst(config, log)


def known_durations(cache) -> dict[str, float]:
    """Seconds per test id: this checkout's last run over the committed run's."""
    known = {}
    try:
        known.update(json.loads(TIMED.read_text()))
    except (OSError, ValueError):      # a missing or broken file: the estimates serve
        pass
    if cache is not None:
        known.update(cache.get(CACHE_KEY, {}))
    return known


def record_duration(report) -> None:
    """On the controller: add up each test's setup, call and teardown."""
    if _durations is not None:
        _durations[report.nodeid] = _durations.get(report.nodeid, 0.0) + report.duration


def controller_finish(config) -> None:
    """Keep the durations for the next run's order; remove the plan file."""
    path = getattr(config, "pbd_plan_file", None)
    if path:
        Path(path).unlink(missing_ok=True)
    if _durations and getattr(config, "cache", None) is not None:
        known = config.cache.get(CACHE_KEY, {})
        known.update({k: round(v, 2) for k, v in _durations.items()})
        config.cache.set(CACHE_KEY, known)
