"""
Experiments on a Dask cluster (``--scheduler ADDRESS``): the same numbers as a local run.

A ``distributed.LocalCluster`` of two worker processes stands in for the machines of a
cluster. ``pbd compare --suite mistakes`` runs on it as a user runs it, once undisturbed and
once with a worker process killed (SIGKILL) while jobs are still pending. The undisturbed
results file equals the one of ``--jobs 2`` except for the fields ``runner.comparable`` leaves
out (measured times, and how the run was carried out), which is also how a person compares
two results files; the killed run, without the cleanlab peer, has the same runs as the local
run's of its learners. The commands of docs/cli.md (``dask scheduler``, ``dask worker``) run a
paper experiment on a cluster of their own.
"""
from __future__ import annotations

import fcntl
import json
import os
from pathlib import Path
import pty
import re
import select
import signal
import struct
import subprocess
import sys
import tempfile
import termios
import time

import pytest

from pbd_sim.experiments.runner import comparable

pytestmark = pytest.mark.slow   # minutes of sweeps: left out of make check

# The smallest run that still has every kind of job of the suite: strategies with and
# without questions, the cleanlab peer and a corrections loop, under all five conditions.
SUITE = ["compare", "--suite", "mistakes", "--seeds", "3", "--demos", "3", "--executions", "3",
         "--learner", "robust,robust+ask,cleanlab,exact+corrections"]
JOBS = 3 * 5 * (5 + 4 + 2 + 1)     # seeds x tasks x (runs of robust, +ask, cleanlab, loop)
# The killed run leaves out cleanlab, four fifths of the suite's CPU time (gradient boosting
# in every one of its runs); its runs are the local run's of the same learners.
KILLED = ["robust", "robust+ask", "exact+corrections"]
KILLED_SUITE = [*SUITE[:-1], ",".join(KILLED)]
KILLED_JOBS = 3 * 5 * (5 + 4 + 1)
TIMEOUT = 900                      # a generous bound for one run on a loaded machine


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")  # pinned in requirements.txt
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as local:
        yield local


@pytest.fixture(scope="module")
def local_results(pbd_exe, tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    done = subprocess.run([pbd_exe, *SUITE, "--jobs", "2", "--out", str(out)],
                          capture_output=True, text=True, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    data = json.loads((out / "mistakes.json").read_text())
    assert len(data["runs"]) == JOBS
    return data


def results(out: Path) -> dict:
    return json.loads((out / "mistakes.json").read_text())


def test_a_cluster_run_gives_the_numbers_of_a_local_run(pbd_exe, cluster, local_results,
                                                        tmp_path):
    done = subprocess.run([pbd_exe, *SUITE, "--scheduler", cluster.scheduler_address,
                           "--out", str(tmp_path)], capture_output=True, text=True,
                          timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    data = results(tmp_path)
    assert comparable(data) == comparable(local_results)
    # what comparable leaves out is only what may differ: the timings and how it ran
    assert data["config"]["scheduler"] == cluster.scheduler_address
    assert data["config"]["command"].endswith(f"--scheduler {cluster.scheduler_address}")
    assert local_results["config"]["command"].endswith("--jobs 2")
    assert all(r["clock"]["updates"] >= 1 for r in data["runs"])
    assert "rerun" not in done.stdout        # nothing was lost, and the output says nothing


def test_a_worker_killed_mid_run_loses_no_result(pbd_exe, cluster, local_results, tmp_path):
    from distributed import Client
    with Client(cluster.scheduler_address, set_as_default=False) as client:
        pids = client.run(os.getpid)          # worker address -> its process
    victim = sorted(pids.values())[0]
    primary, secondary = pty.openpty()        # stderr a terminal: the progress bar is drawn
    fcntl.ioctl(secondary, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))
    child = subprocess.Popen([pbd_exe, *KILLED_SUITE, "--scheduler", cluster.scheduler_address,
                              "--out", str(tmp_path)], stdin=subprocess.DEVNULL,
                             stdout=subprocess.PIPE, stderr=secondary)
    os.close(secondary)
    stderr, killed_at = "", None
    deadline = time.monotonic() + TIMEOUT
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([primary], [], [], 5)
            if not ready:
                continue
            try:
                chunk = os.read(primary, 65536).decode(errors="replace")
            except OSError:                   # EIO: the command closed its terminal
                break
            if not chunk:
                break
            stderr += chunk
            counts = [int(k) for k in re.findall(rf"(\d+)/{KILLED_JOBS}\b", stderr)]
            # the event: the bar shows a job done, and others are still to come
            if killed_at is None and counts and 1 <= counts[-1] < KILLED_JOBS - 20:
                killed_at = counts[-1]
                os.kill(victim, signal.SIGKILL)
        stdout = child.communicate(timeout=TIMEOUT)[0].decode()
    finally:
        os.close(primary)
        if child.poll() is None:
            child.kill()
    assert killed_at is not None, f"the bar never showed a job done: {stderr[-500:]}"
    assert child.returncode == 0, stderr[-2000:]
    assert f"{KILLED_JOBS}/{KILLED_JOBS}" in stderr        # the bar counted every job
    runs = comparable(results(tmp_path))["runs"]
    assert len(runs) == KILLED_JOBS
    assert runs == [r for r in comparable(local_results)["runs"] if r["learner"] in KILLED]
    rerun = re.search(r"(\d+) jobs? (?:were|was) rerun after a worker was lost", stdout)
    assert rerun and int(rerun.group(1)) >= 1, stdout[-1000:]


def test_the_documented_cluster_commands_run_a_paper_experiment(pbd_exe, tmp_path):
    """`dask scheduler` and `dask worker tcp://HOST:PORT` (docs/cli.md), on loopback."""
    dask = Path(sys.executable).with_name("dask")
    scheduler_file = tmp_path / "scheduler.json"
    started = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                 "--no-dashboard", "--scheduler-file", str(scheduler_file)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 120
        while not scheduler_file.exists() and time.monotonic() < deadline:
            assert started[0].poll() is None, "dask scheduler exited"
            time.sleep(0.2)
        address = json.loads(scheduler_file.read_text())["address"]
        started.append(subprocess.Popen([str(dask), "worker", address, "--nworkers", "2",
                                         "--nthreads", "1", "--no-dashboard"],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                        cwd=tempfile.gettempdir()))
        from distributed import Client
        with Client(address, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=120)
        args = ["experiment", "fig4", "--seeds", "3"]
        on_cluster = subprocess.run([pbd_exe, *args, "--scheduler", address,
                                     "--out", str(tmp_path / "cluster")],
                                    capture_output=True, text=True, timeout=TIMEOUT)
        assert on_cluster.returncode == 0, on_cluster.stderr
        local = subprocess.run([pbd_exe, *args, "--jobs", "1", "--out", str(tmp_path / "local")],
                               capture_output=True, text=True, timeout=TIMEOUT)
        assert local.returncode == 0, local.stderr
        # the paper's results have no measured field: only the command differs (its --out)
        one, two = (json.loads((tmp_path / d / "fig4.json").read_text())
                    for d in ("cluster", "local"))
        assert comparable(one) == comparable(two) and one["config"]["seeds"] == 3
        assert {k for k in one if one[k] != two[k]} == {"command"}
    finally:
        for process in reversed(started):
            process.send_signal(signal.SIGINT)
        for process in reversed(started):
            try:
                process.wait(timeout=60)
            except subprocess.TimeoutExpired:
                process.kill()


@pytest.mark.parametrize("options, message", [
    (["--scheduler", "nonsense"], "--scheduler takes an address such as tcp://HOST:8786"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--jobs", "2"], "--jobs is for one machine"),
])
def test_bad_worker_options_are_refused(pbd_exe, tmp_path, options, message):
    for command in (["compare", "--seeds", "1"], ["experiment", "fig4", "--seeds", "1"]):
        bad = subprocess.run([pbd_exe, *command, *options, "--out", str(tmp_path / "x")],
                             capture_output=True, text=True, timeout=120)
        assert bad.returncode == 2 and message in bad.stderr, bad.stderr
        assert not (tmp_path / "x").exists()


def test_comparable_leaves_out_exactly_the_measured_and_how_run_fields():
    data = {"config": {"command": "./pbd compare --jobs 2", "jobs": 2, "seeds": 3,
                       "wall_seconds": 1.5},
            "headline": [{"what": "rate", "value": 0.5, "format": "pct"},
                         {"what": "robust: mean / max seconds per update",
                          "value": [0.1, 0.2], "format": "seconds"}],
            "summary": {"c": {"update_seconds": {"mean": 0.1}, "rate_after": {"4": 1.0}}},
            "runs": [{"clock": {"seconds": 0.3}, "reported": "0101"}]}
    assert comparable(data) == {"config": {"seeds": 3},
                                "headline": [{"what": "rate", "value": 0.5, "format": "pct"}],
                                "summary": {"c": {"rate_after": {"4": 1.0}}},
                                "runs": [{"reported": "0101"}]}
