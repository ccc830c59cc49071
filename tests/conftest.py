"""
Fixtures shared by every test folder (keep this small and general).

ROS isolation: each pytest session takes a DDS domain of its own, so that test runs
happening at once on this machine never see each other's nodes. The domain is claimed
with an exclusive lock file (/tmp/pbd-ros-domain-<id>.lock) held for the whole
session, and discovery is kept on this host (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST)
and announced every 250 ms instead of 3 s (tests/fastdds-tests.xml, unless
FASTRTPS_DEFAULT_PROFILES_FILE names a profile file already).
Both are set in os.environ before any test imports rclpy, so the test process and
every child process it starts use them. A set PBD_TEST_ROS_DOMAIN_ID is used instead of
claiming one (so a pytest run started by a test shares its parent's domain). A test
that runs a second graph beside the first takes another domain with :func:`free_ros_domain`.

ROS_HOME (where ROS 2 tools and the teaching sessions keep their files, ~/.ros by
default) is a temporary folder of the session, unless PBD_TEST_ROS_HOME names one: tests
never write to the real ~/.ros.

With pytest-xdist (``-n N``) every worker is a session of its own: the controller, which
runs no test, claims nothing, so that its workers (which inherit its os.environ when they
start) each claim their own domain and ROS_HOME and never see each other's nodes.
"""
from __future__ import annotations

import contextlib
import faulthandler
import gc
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import pytest

# How make test's xdist workers share the work (tests/xdist_schedule.py); its hooks are
# this conftest's.
from xdist_schedule import (controller_configure, controller_finish,  # noqa: F401
                            pytest_configure_node, pytest_xdist_make_scheduler,
                            record_duration, worker_collected)

# The test peers (small ROS programs the tests start, and what they share) live in
# tests/peers; tests import their helpers (sample_messages) from there too.
PEERS = Path(__file__).resolve().parent / "peers"
sys.path.insert(0, str(PEERS))

# The test sessions' Fast DDS settings: quicker discovery announcements (see the file)
FASTDDS_PROFILE = Path(__file__).resolve().parent / "fastdds-tests.xml"
# tests/peers is on the path only from here on
from ros_domains import claim_ros_domain  # noqa: E402, I100

# pytest rewrites the asserts of each test module it imports and caches the result in
# __pycache__ (gitignored), but not where bytecode writing is off (PYTHONDONTWRITEBYTECODE,
# which containers often set): then every pytest process (each xdist worker, each pytest a
# test starts) rewrote the 160 test modules anew, 5-6 s of CPU each. On for this process
# only: what the tests start keeps the environment's setting.
sys.dont_write_bytecode = False

# One BLAS thread and one OpenMP thread in each process of the suite. NumPy's OpenBLAS
# otherwise starts a thread per core in every process at import and keeps them spinning
# after each call; here three xdist workers and the nodes, peers and commands they start
# (about 800 processes a run) share two cores, so those threads only take CPU from the
# tests (measured: results/speed/test-suite.md, "One BLAS thread per process"; the
# cleanlab peer's gradient boosting runs on OpenMP). Set before any test imports NumPy, so
# that the workers and every child process start with it; a value already set is kept.
for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ.setdefault(name, "1")


def hands_tests_to_workers(config) -> bool:
    """Tell whether this is an xdist controller (``-n N``, N > 0): its workers run the tests."""
    return (not hasattr(config, "workerinput") and not config.getoption("collectonly")
            and getattr(config.option, "dist", "no") != "no"
            and bool(getattr(config.option, "tx", None)))


class ForkedLintGuard:
    """
    Keep flake8's forked checkers from collecting what the test process made before.

    flake8 checks files in a pool of processes forked from the test process. An xdist
    worker that has run graph tests holds rclpy, DDS and pybullet objects; a forked child
    whose garbage collector finalizes one of them can crash (seen once in a ``make test``
    profile: "Segmentation fault ... Garbage-collecting" in flake8's _mp_run, and the pool
    waited for the lost work for minutes). ``gc.freeze()`` before the fork, as the gc docs
    advise, leaves those objects to the parent: the children never collect them. A plugin,
    not a fixture, so that it reaches the packages' own lint tests (ros2_ws/src/*/test) too.
    """

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_call(self, item):
        if item.get_closest_marker("flake8") is None:
            yield
            return
        gc.collect()
        gc.freeze()
        try:
            yield
        finally:
            gc.unfreeze()


def pytest_configure(config):
    config.addinivalue_line("markers", "dds: starts ROS nodes or talks over DDS "
                                       "(left out of make check)")
    config.addinivalue_line("markers", "slow: runs a sweep or a cluster for minutes "
                                       "(left out of make check)")
    config.pluginmanager.register(ForkedLintGuard(), "pbd-forked-lint-guard")
    if hands_tests_to_workers(config):
        controller_configure(config)
        return
    if "PBD_TEST_ROS_DOMAIN_ID" not in os.environ:
        os.environ["PBD_TEST_ROS_DOMAIN_ID"] = str(claim_ros_domain())
    if "PBD_TEST_ROS_HOME" not in os.environ:
        os.environ["PBD_TEST_ROS_HOME"] = tempfile.mkdtemp(prefix="pbd-test-ros-home-")
        config.pbd_own_ros_home = os.environ["PBD_TEST_ROS_HOME"]
    os.environ["ROS_HOME"] = os.environ["PBD_TEST_ROS_HOME"]
    os.environ["ROS_DOMAIN_ID"] = os.environ["PBD_TEST_ROS_DOMAIN_ID"]
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_STATIC_PEERS", None)
    # Fast DDS 2.x reads this variable (3.x: FASTDDS_DEFAULT_PROFILES_FILE, its new name)
    for name in ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE"):
        os.environ.setdefault(name, str(FASTDDS_PROFILE))


# Folders whose every test runs ROS nodes over DDS (or a browser on them), and the
# fixtures that start nodes or peers: their tests are marked ``dds``, which ``make check``
# (the quick subset of the edit loop) leaves out.
DDS_FOLDERS = ("graph", "console", "pbd_msgs")
DDS_FIXTURES = {"ros_node", "spin_until", "graph_client", "free_ros_domain", "spawn",
                "module_spawn"}
TESTS = Path(__file__).resolve().parent


def pytest_collection_modifyitems(config, items):
    """Mark ``dds`` the tests of the DDS folders and those using a DDS fixture."""
    for item in items:
        path = Path(str(item.fspath)).resolve()
        in_dds_folder = path.parent.name in DDS_FOLDERS and path.parent.parent == TESTS
        if in_dds_folder or set(item.fixturenames) & DDS_FIXTURES:
            item.add_marker(pytest.mark.dds)
    worker_collected(config, items)


def pytest_runtest_logreport(report):
    record_duration(report)


# A test that hangs would hold make test (and CI) until its limit. One way it happened: Fast
# DDS deadlocked for good in a participant's teardown, in the garbage collection of a test
# process (DomainParticipant::set_listener spinning on a discovery callback that waited on
# it; see eProsima/Fast-DDS#6513). faulthandler's watchdog is a C thread, so it fires
# while the main thread is stuck in C: it prints every thread's stack and ends the process
# after TEST_LIMIT s, and xdist reports the test's worker as crashed and goes on.
TEST_LIMIT = 1200.0     # s: the slowest test here takes a few minutes on a loaded machine


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    faulthandler.dump_traceback_later(TEST_LIMIT, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()


def pytest_sessionfinish(session):
    controller_finish(session.config)


def pytest_unconfigure(config):
    # The session's ROS_HOME goes with it (a pytest started by a test shares it, and
    # leaves it to the session that made it).
    own = getattr(config, "pbd_own_ros_home", None)
    if own:
        shutil.rmtree(own, ignore_errors=True)


class Child:
    """
    A child process whose stdout and stderr go to one file, read back at will.

    A file, not a pipe, so that a chatty child can never block on a full pipe while
    the test is waiting for something else.
    """

    def __init__(self, cmd, log_path: Path, env=None, cwd=None):
        self.cmd = [str(c) for c in cmd]
        self.log_path = log_path
        self._log = open(log_path, "wb")
        self.popen = subprocess.Popen(self.cmd, stdin=subprocess.DEVNULL, stdout=self._log,
                                      stderr=subprocess.STDOUT, env=env, cwd=cwd)

    @property
    def pid(self) -> int:
        return self.popen.pid

    def output(self) -> str:
        return self.log_path.read_text(encoding="utf-8", errors="replace")

    def wait_for_output(self, text: str, timeout: float = 30.0) -> str:
        """Wait until ``text`` appears in the output; fail with the output so far."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            out = self.output()
            if text in out:
                return out
            if self.popen.poll() is not None:
                out = self.output()
                if text in out:
                    return out
                raise AssertionError(f"{self.cmd} exited ({self.popen.returncode}) before "
                                     f"printing {text!r}; output:\n{out}")
            time.sleep(0.05)
        raise AssertionError(f"{self.cmd} did not print {text!r} in {timeout} s; "
                             f"output:\n{self.output()}")

    def wait(self, timeout: float = 60.0) -> int:
        """Return the exit code; fail (and kill it) if it does not exit in ``timeout``."""
        try:
            return self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            self.stop()
            raise AssertionError(f"{self.cmd} still running after {timeout} s; "
                                 f"output:\n{self.output()}") from None

    def send_signal(self, signum: int) -> None:
        if self.popen.poll() is None:
            self.popen.send_signal(signum)

    def kill(self) -> None:
        """SIGKILL it (a crash, nothing saved on the way out); fail unless it dies of that."""
        self.popen.send_signal(signal.SIGKILL)
        assert self.popen.wait(30) == -signal.SIGKILL, self.popen.returncode

    def stop(self, grace: float = 10.0) -> int:
        """SIGINT, then SIGKILL after ``grace`` seconds; returns the exit code."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
            try:
                self.popen.wait(grace)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait()
        self._log.close()
        return self.popen.returncode


@contextlib.contextmanager
def _spawner(directory: Path):
    children: list[Child] = []

    def start(cmd, env=None, cwd=None) -> Child:
        log = directory / f"child-{len(children)}-{Path(str(cmd[0])).name}.log"
        child = Child(cmd, log, env=env, cwd=cwd)
        children.append(child)
        return child

    start.python = lambda script, *args, **kw: start([sys.executable, script, *args], **kw)
    try:
        yield start
    finally:
        for child in reversed(children):
            child.stop()


@pytest.fixture
def harness(tmp_path) -> Path:
    """
    Return ``tmp_path`` holding a copy of this conftest and the modules it imports.

    For a test that runs a pytest of its own there (a fixture, not an import: tests/graph
    has a conftest module of its own name).
    """
    here = Path(__file__).resolve().parent
    (tmp_path / "peers").mkdir(exist_ok=True)
    for name in ("conftest.py", "xdist_schedule.py", "peers/ros_domains.py"):
        (tmp_path / name).write_text((here / name).read_text())
    return tmp_path


@pytest.fixture(scope="session")
def free_ros_domain() -> int:
    """Lock a second ROS_DOMAIN_ID for this session like its own (for a second graph)."""
    return claim_ros_domain()


@pytest.fixture
def spawn(tmp_path):
    """
    Start child processes with this session's environment; all stopped at teardown.

    ``spawn(cmd, env=None, cwd=None)`` returns a :class:`Child`; ``cmd`` is a list.
    ``spawn.python(script, *args)`` runs a Python script with this interpreter.
    """
    with _spawner(tmp_path) as start:
        yield start


@pytest.fixture(scope="module")
def module_spawn(tmp_path_factory):
    """:func:`spawn` for children that serve every test of a module."""
    with _spawner(tmp_path_factory.mktemp("children")) as start:
        yield start


@pytest.fixture(scope="session")
def pbd_exe() -> str:
    """
    Find the installed ``pbd`` console script (what ``ros2 run pbd_tools pbd`` runs).

    Tests run it rather than ./pbd so that they use the build they were started with
    (./pbd would first rebuild the workspace if its sources changed).
    """
    from ament_index_python.packages import get_package_prefix
    exe = Path(get_package_prefix("pbd_tools")) / "lib" / "pbd_tools" / "pbd"
    assert exe.is_file(), f"{exe} missing: run scripts/bootstrap.sh and source scripts/env.sh"
    return str(exe)


@pytest.fixture(scope="module")
def ros_node():
    """Make an rclpy node in a context of its own for the tests of one module."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f"pytest_{os.getpid()}", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    node.executor_for_tests = executor
    node.spin_until = spinner(node)
    try:
        yield node
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()


def spinner(node):
    """
    Make ``spin(condition, timeout=30)``: spin ``node`` (a :func:`ros_node`) until told.

    ``spin`` spins until ``condition()`` is true (returns True) or ``timeout`` seconds
    pass (returns False).
    """
    def spin(condition, timeout: float = 30.0) -> bool:
        end = time.monotonic() + timeout
        while not condition():
            if time.monotonic() >= end:
                return False
            node.executor_for_tests.spin_once(timeout_sec=0.05)
        return True
    return spin


@pytest.fixture
def spin_until(ros_node):
    """:func:`spinner` of the module's ``ros_node``."""
    return spinner(ros_node)
