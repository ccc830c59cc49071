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


PROBE = """
import os
from pathlib import Path


def test_probe():
    worker = os.environ["PYTEST_XDIST_WORKER"]
    Path(os.environ["PROBE_OUT"], worker).write_text(
        os.environ["ROS_DOMAIN_ID"] + " " + os.environ["ROS_HOME"])
"""


def test_each_xdist_worker_claims_a_domain_and_a_ros_home_of_its_own(harness):
    tmp_path = harness   # with the conftest and what it imports
    # pytest -n 2: the controller claims nothing, so the workers it starts (which inherit
    # its environment) claim one each. Run outside this session (no PBD_TEST_* set).
    (tmp_path / "test_probe.py").write_text(PROBE)
    out = tmp_path / "seen"
    out.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PBD_TEST_", "ROS_"))}
    env["PROBE_OUT"] = str(out)
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          "-n", "2", "--dist", "each", str(tmp_path / "test_probe.py")],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    seen = {p.name: p.read_text().split(" ") for p in out.iterdir()}
    assert sorted(seen) == ["gw0", "gw1"], seen
    (domain0, home0), (domain1, home1) = seen["gw0"], seen["gw1"]
    assert domain0 != domain1 and home0 != home1
    assert os.environ["ROS_DOMAIN_ID"] not in (domain0, domain1)
