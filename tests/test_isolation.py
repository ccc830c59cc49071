"""
Every test and every process a test starts runs on the session's own ROS domain.

conftest.py locks a ROS_DOMAIN_ID per test session (a flock on
``$TMPDIR/pbd-ros-domain-<id>.lock``, held until the session ends) and sets it, with
localhost-only discovery and a private ROS_HOME, before any test runs. Two test
sessions at once (a second checkout's ``make test``, a benchmark) must never see each
other's nodes: once these settings were made only when the session ended, and every
graph test ran on domain 0, where two sessions' graphs answered each other's calls.
"""
import os
from pathlib import Path
import subprocess
import sys
import tempfile


def test_the_session_runs_on_its_locked_domain_and_its_children_inherit_it():
    domain = os.environ["PBD_TEST_ROS_DOMAIN_ID"]
    assert os.environ.get("ROS_DOMAIN_ID") == domain
    assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
    assert os.environ.get("ROS_HOME") == os.environ["PBD_TEST_ROS_HOME"]
    seen = subprocess.run(
        [sys.executable, "-c", "import os; print(os.environ.get('ROS_DOMAIN_ID'), "
                               "os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE'))"],
        capture_output=True, text=True, check=True).stdout.split()
    assert seen == [domain, "LOCALHOST"]


def test_the_sessions_domain_is_locked_against_another_session():
    domain = os.environ["PBD_TEST_ROS_DOMAIN_ID"]
    lock = Path(tempfile.gettempdir()) / f"pbd-ros-domain-{domain}.lock"
    # Another process (another session) cannot take the lock while this session runs.
    probe = ("import fcntl, sys\n"
             f"handle = open({str(lock)!r}, 'w')\n"
             "try:\n"
             "    fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)\n"
             "except OSError:\n"
             "    sys.exit(3)\n")
    assert subprocess.run([sys.executable, "-c", probe]).returncode == 3
