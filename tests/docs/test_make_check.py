"""
``make check`` (docs/architecture.md): the quick subset runs no DDS test.

The test collects what the Makefile's own ``check`` command would run (``make -n check``
prints it) and checks the selection: the learning core, simulator and tools tests are in
it, nothing of tests/graph, tests/console or tests/pbd_msgs, and no test that starts
nodes or peers.
"""
from __future__ import annotations

import os
from pathlib import Path
import re
import subprocess

REPO = Path(__file__).resolve().parents[2]


def test_make_check_runs_the_core_simulator_and_unit_tests_and_no_dds_test():
    env = {**os.environ, "MAKEFLAGS": ""}
    shown = subprocess.run(["make", "-n", "--no-print-directory", "check"], cwd=REPO, env=env,
                           capture_output=True, text=True, check=True).stdout
    command = [line for line in shown.splitlines() if "python -m pytest" in line]
    assert len(command) == 1, shown
    assert re.search(r"-m \"?not dds and not slow\"?", command[0]) and "-n " in command[0], \
        command[0]
    # The same selection, collected only (in this session's environment, sourced already).
    # (-q once: one node id a line)
    pytest_args = re.sub(r"(^| )-q\b", " ", command[0].split("python -m pytest", 1)[1])
    listed = subprocess.run(f"python -m pytest {pytest_args} -p no:cacheprovider "
                            "--collect-only -q -n 0", shell=True, cwd=REPO, env=env,
                            capture_output=True, text=True, timeout=600)
    assert listed.returncode == 0, listed.stdout + listed.stderr
    ids = [line for line in listed.stdout.splitlines() if "::" in line]
    folders = {i.split("::")[0].rsplit("/", 1)[0] for i in ids}
    assert {"tests/pbd_learner", "tests/pbd_sim", "tests/pbd_tools", "tests"} == folders
    assert len(ids) > 300, len(ids)
    # Tests that start peers over DDS are left out (they use the spawn fixture), the
    # command-line tests that need none are in.
    assert "tests/pbd_learner/test_subset_command.py::test_subset_reads_the_latched_model" \
        not in ids
    assert "tests/pbd_sim/test_judge_command.py::test_judge_accepted_then_refused" not in ids
    # the cluster runs of the experiments take minutes: marked slow, left out
    assert not [i for i in ids if i.startswith("tests/pbd_sim/test_experiment_cluster.py")]
    assert {"tests/pbd_learner/test_subset_command.py",
            "tests/pbd_tools/test_session_folders.py"} <= {i.split("::")[0] for i in ids}
