"""
The experiment runner: the seeds' generators, the job list, its progress and its workers.

Every suite (:mod:`.paper`, :mod:`.beyond`, :mod:`.mistakes`) makes its list of jobs, pure
functions of their arguments, and hands it to :meth:`Workers.run`, which returns the results
in job order whoever computed them and wherever:

- ``Workers(processes=N)``: on this machine, in N forked processes (1: in this process);
- ``Workers(scheduler="tcp://host:8786")``: on the workers of a Dask distributed cluster.
  Dask reschedules the jobs of a worker that is lost mid-sweep on the others; jobs are pure,
  so a rerun computes the same result, and :meth:`Workers.note` says how many were rerun
  (read from the scheduler's ``remove-worker`` events: the jobs the worker was running or
  held results of).

Either way the jobs are counted on one progress bar (:mod:`pbd_sim.progress`) as they finish.

Every random draw of the suites comes from the generators made here, so the streams are
defined in one place: :func:`task_rng` for the (seed, task) runs of beyond and mistakes,
:func:`paper_rng` for the paper's experiments. A results file of a cluster run equals that of
a local run of the same command except for the fields :data:`NOT_RESULTS` names (measured
times, and how the run was carried out): :func:`comparable` removes exactly those.
"""
from __future__ import annotations

import argparse
import re
from typing import Any, Callable, Sequence
import uuid

import numpy as np

from .. import matching_task as mt
from ..progress import bar

# --------------------------------------------------------------------------- generators

# The streams of one (seed, task) run: default_rng([seed, task index, *suffix]).
TASK_STREAMS: dict[str, tuple[int, ...]] = {
    "scenes": (),               # the random instructor's scenes (beyond and mistakes alike)
    "proposal pool": (1,),      # beyond's active learners: the candidate scenes
    "column order": (2,),       # beyond's exact-shuffled control: the permutation
    "placement errors": (3,),   # mistakes: which placements go wrong
    "misreadings": (4,),        # mistakes: which attribute values the camera misreads
    "execution scenes": (5,),   # mistakes: the scenes of the corrections loop's executions
}
# The paper's experiments: default_rng(SeedSequence([seed_base, id, seed, *more])).
PAPER_EXPERIMENT_IDS = {"fig4": 4, "fig5": 5, "table2": 2}


def task_rng(seed: int, task: str, stream: str = "scenes") -> np.random.Generator:
    """Return the generator of one stream (:data:`TASK_STREAMS`) of one (seed, task)."""
    return np.random.default_rng([seed, list(mt.TASKS).index(task), *TASK_STREAMS[stream]])


def paper_rng(seed_base: int, experiment: str, seed: int, *more: int) -> np.random.Generator:
    """Return the generator of one seed of one paper experiment (``more``: its sub-streams)."""
    return np.random.default_rng(np.random.SeedSequence(
        [seed_base, PAPER_EXPERIMENT_IDS[experiment], seed, *more]))


# --------------------------------------------------------------------------- results

# Fields of a results file that a second run of the same command need not reproduce: times
# measured while it ran, and how it was carried out (the command line, the workers).
MEASURED = ("clock", "update_seconds", "seconds_per_run", "wall_seconds", "render_ms",
            "perceive_ms")
HOW_RUN = ("command", "jobs", "scheduler")
NOT_RESULTS = frozenset(MEASURED + HOW_RUN)


def comparable(results: Any) -> Any:
    """
    Return a results file's data without the fields of :data:`NOT_RESULTS`, at any depth.

    A headline item of ``"format": "seconds"`` (a measured time) is left out as well. Two runs of
    one command, on any workers, give equal ``comparable`` data.
    """
    if isinstance(results, dict):
        return {k: comparable(v) for k, v in results.items() if k not in NOT_RESULTS}
    if isinstance(results, list):
        return [comparable(v) for v in results
                if not (isinstance(v, dict) and v.get("format") == "seconds")]
    return results


# --------------------------------------------------------------------------- workers

_ADDRESS = re.compile(r"^(tcp|tls|ws|wss)://[A-Za-z0-9_.\-\[\]:]{1,200}$")


def check_scheduler_address(text: str) -> str:
    """Return ``text`` if it is a scheduler address like ``tcp://host:8786``, else ValueError."""
    if not _ADDRESS.match(text):
        raise ValueError(f"--scheduler takes an address such as tcp://HOST:8786, not "
                         f"{text[:40]!r}{'...' if len(text) > 40 else ''}")
    return text


class ClusterError(RuntimeError):
    """The Dask cluster could not be reached, or lost a job for good."""


class Workers:
    """
    Where the jobs of a sweep run, and what happened to them there.

    ``processes``: forked worker processes on this machine; ``scheduler``: the address of a
    Dask scheduler instead. ``lost_workers`` and ``rerun_jobs`` count, over every sweep run
    on these workers, the cluster workers lost while they held jobs and those jobs.
    """

    def __init__(self, processes: int = 1, scheduler: str | None = None):
        self.processes = max(1, int(processes))
        self.scheduler = None if scheduler is None else check_scheduler_address(scheduler)
        self.lost_workers: list[str] = []
        self.rerun_jobs = 0
        self.cluster_size = 0      # the cluster's worker threads when the last sweep started

    def note(self) -> str | None:
        """Return what the cluster did to the sweeps in words (None: nothing to say)."""
        if not self.lost_workers:
            return None
        lost = len(self.lost_workers)
        return (f"{self.rerun_jobs} job{'s were' if self.rerun_jobs != 1 else ' was'} rerun "
                f"after {'a worker was' if lost == 1 else f'{lost} workers were'} lost "
                f"({', '.join(self.lost_workers[:3])}{', ...' if lost > 3 else ''}); "
                "every result is in")

    def run(self, fn: Callable, jobs: Sequence, *, desc: str = "", unit: str = "run",
            chunksize: int = 1) -> list:
        """
        Return ``[fn(job) for job in jobs]``, computed on these workers, in job order.

        ``fn`` must be a module-level function (the workers import it) and pure. The jobs are
        counted on a progress bar named ``desc`` as they finish; ``chunksize`` jobs go to a
        local process at a time.
        """
        jobs = list(jobs)
        with bar(len(jobs), desc, unit) as shown:
            if self.scheduler:
                return self._on_cluster(fn, jobs, desc, shown)
            if self.processes <= 1 or len(jobs) <= 1:
                out = []
                for job in jobs:
                    out.append(fn(job))
                    shown.update()
                return out
            from multiprocessing import get_context
            with get_context("fork").Pool(self.processes) as pool:
                out = []
                for result in pool.imap(fn, jobs, chunksize=chunksize):
                    out.append(result)
                    shown.update()
                return out

    def _on_cluster(self, fn: Callable, jobs: list, desc: str, shown) -> list:
        """Run the jobs on the cluster; count the jobs of lost workers, which Dask reruns."""
        from distributed import as_completed, Client   # only a cluster run needs them
        try:
            client = Client(self.scheduler, timeout=20, set_as_default=False)
        except (OSError, TimeoutError) as e:
            raise ClusterError(f"cannot reach the Dask scheduler at {self.scheduler}: "
                               f"{str(e)[:200]}") from e
        with client:
            self.cluster_size = sum(w["nthreads"] for w in
                                    client.scheduler_info()["workers"].values())
            removals: list[dict] = []
            # The scheduler sends its events and the results on one stream, in order: a
            # worker's removal is seen here before the result of any job rerun after it.
            client.subscribe_topic("all", lambda event: removals.append(event[1]))
            token = uuid.uuid4().hex[:12]
            keys = [f"pbd-{desc or 'job'}-{i:06d}-{token}" for i in range(len(jobs))]
            index = {k: i for i, k in enumerate(keys)}
            out: list = [None] * len(jobs)
            for future, result in as_completed(client.map(fn, jobs, key=keys),
                                               loop=client.loop, with_results=True,
                                               raise_errors=False):
                if future.status == "error":
                    raise ClusterError(f"job {index[future.key] + 1} of {len(jobs)} failed on "
                                       f"the cluster: {str(result)[:300]}") from result
                out[index[future.key]] = result
                shown.update()
            client.unsubscribe_topic("all")
            removals += [msg for _, msg in client.get_events("all")]   # none missed
        self._count_reruns(removals, set(keys))
        return out

    def _count_reruns(self, events: list, keys: set) -> None:
        """Add the workers removed while they held some of ``keys``, and those jobs."""
        rerun, seen = set(), set()
        for msg in events:
            if not isinstance(msg, dict) or msg.get("action") != "remove-worker":
                continue
            held = keys & (set(msg.get("processing-tasks", ()))
                           | set(msg.get("lost-computed-tasks", ())))
            once = (msg.get("worker"), msg.get("stimulus_id"))
            if held and once not in seen:
                seen.add(once)
                rerun |= held
                self.lost_workers.append(str(msg.get("worker")))
        self.rerun_jobs += len(rerun)


# --------------------------------------------------------------------------- options

def add_worker_arguments(parser: argparse.ArgumentParser, default_jobs: int | str) -> None:
    """Add the options that say where a command's jobs run: --jobs and --scheduler."""
    parser.add_argument("--jobs", type=int, default=None,
                        help=f"worker processes on this machine (default {default_jobs})")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run the jobs on the workers of the Dask cluster whose "
                             "scheduler is at ADDRESS (tcp://HOST:8786) instead")


def workers_from(args: argparse.Namespace, default_jobs: int) -> Workers:
    """Return the workers --jobs or --scheduler chose (ValueError: both, or a bad address)."""
    if args.scheduler is not None:
        if args.jobs is not None:
            raise ValueError("--jobs is for one machine; with --scheduler the cluster's "
                             "workers run the jobs")
        return Workers(scheduler=args.scheduler)
    return Workers(processes=default_jobs if args.jobs is None else args.jobs)
